"""Self-consistency of a regional certificate: the certified angle bounds stay in the region.

A regional bound C_i holds while |delta_ij - delta_ij^r| <= Theta for every pair. With the
desired point at the reference state, delta_ij - delta_ij^r = x1_j - x1_i, so the certified
|x1_i| <= r_i give |delta_ij - delta_ij^r| <= r_i + r_j (r = 0 for an infinite bus). If that is
below Theta for every pair and the initial state is inside the region, the trajectory can never
reach the region's boundary (it would have to cross the strictly smaller certified set first), so
the regional bound holds for all t >= t0 and the certificate is self-consistent.
"""

from __future__ import annotations

from fractions import Fraction

from toolkit.certificates.numbers import PI_LOW
from toolkit.certificates.schema import Certificate, Regional


def regional_section(certificate: Certificate) -> Regional | None:
    """The regional self-consistency section, or None for a global certificate."""
    network = certificate.network
    if network.theta_deg is None:
        return None
    n = len(network.buses)
    radius = [Fraction(0)] * n
    start = [Fraction(0)] * n
    for machine in certificate.machines:
        if 0 <= machine.index < n:
            radius[machine.index] = machine.transient.x1_max
            start[machine.index] = machine.transient.x1_0
    pairs = [(a, b) for a in range(n) for b in range(a)]
    excursion = max((radius[a] + radius[b] for a, b in pairs), default=Fraction(0))
    initial = max((abs(start[a] - start[b]) for a, b in pairs), default=Fraction(0))
    theta_low = network.theta_deg * PI_LOW / 180  # below Theta in rad
    return Regional(
        theta_deg=network.theta_deg,
        max_pair_excursion=excursion,
        initial_pair_excursion=initial,
        self_consistent=bool(excursion < theta_low and initial < theta_low),
    )
