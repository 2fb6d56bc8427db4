"""The certified region of the loop with P_m limits: choose the levels, the trusted base checks.

The region is ``Omega = {V_i <= c_i for every controlled machine i}``; what it must satisfy is
:mod:`toolkit.verifier.region` (angles within Theta, the demanded P_m strictly inside the
limits, a non-empty entry set). Both constraints are monotone in each ``c_i``, so the largest
levels have a closed form, computed here in floating point and then shrunk by a relative
``1e-9`` and rounded down to a dyadic rational so that the exact checks (square roots rounded
up) pass:

- demand: ``min(C_i + sqrt(2 c (k^T P^-1 k + 2)), C_max + sqrt(2 c (k^T P^-1 k + 1))) + e_i
  <= h_i`` with the headroom ``h_i = min(P_ei^r - pm_min, pm_max_ratio P_m^d - P_ei^r)``: ``c``
  at most the larger of ``(h - e - C)^2 / (2 (kPk + 2))`` (if ``h - e > C``) and
  ``(h - e - C_max)^2 / (2 (kPk + 1))`` (if ``h - e > C_max``), 0 when neither;
- angles: every pair ``r_i + r_j < Theta`` with ``r_i = sqrt(2 c_i (P^-1)_11)``. Every machine
  gets ``r_i <= Theta / 2``; the one whose demand allows the largest radius then takes what
  the others leave, ``Theta - max_{j != i} r_j`` (for a dense reduced network, where every
  pair is coupled, this allocation is the one that maximises the smallest level).

Cost: O(N log N) for N machines on top of the certificate.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from toolkit.bounds.exact_arithmetic import dyadic_down
from toolkit.errors import InputError
from toolkit.verifier.core import finalise
from toolkit.verifier.numbers import decimal_of
from toolkit.verifier.region import REGION_CLAIM, REGION_OBLIGATION, region_section
from toolkit.verifier.schema import Certificate

__all__ = ["PmLimits", "region_levels", "region_obligation_status", "with_region"]

#: relative shrink of the floating-point levels before the exact checks
SHRINK = 1e-9


class PmLimits:
    """The mechanical power limits ``pm_min <= P_m <= pm_max_ratio P_m^d`` (pu, ratio)."""

    def __init__(self, pm_min: float = 0.0, pm_max_ratio: float = 1.05) -> None:
        if not (math.isfinite(pm_min) and math.isfinite(pm_max_ratio)):
            raise InputError("the P_m limits must be finite numbers")
        if pm_max_ratio <= 0:
            raise InputError(f"the upper P_m limit ratio must be positive (got {pm_max_ratio:g})")
        self.pm_min = float(pm_min)
        self.pm_max_ratio = float(pm_max_ratio)

    def __repr__(self) -> str:
        return f"PmLimits(pm_min={self.pm_min!r}, pm_max_ratio={self.pm_max_ratio!r})"


def region_levels(certificate: Certificate, limits: PmLimits) -> list[Fraction]:
    """The levels ``c_i`` (certificate order of the machines), largest by the closed form.

    A machine whose headroom is below its bound ``C_i`` (or whose reference power is outside
    the limits) gets level 0: the region is then empty and the certificate says so.
    """
    theta_deg = certificate.network.theta_deg
    if theta_deg is None:
        raise InputError("a certified region needs regional bounds (a region Theta)")
    theta = float(theta_deg) * math.pi / 180 * (1 - 1e-12)
    demand, inverse11 = [], []
    for m in certificate.machines:
        P = np.array([[float(v) for v in row] for row in m.P])
        Pinv = np.linalg.inv(P)
        k = np.array([float(m.k1), float(m.k2)])
        kPk = float(k @ Pinv @ k)
        error = float(certificate.network.P_ref_error[m.index])
        p_ref = float(m.P_ref)
        headroom = min(p_ref - limits.pm_min, limits.pm_max_ratio * float(m.pm_d) - p_ref) \
            - error
        C, C_max = float(m.bound.C), float(m.C_max)
        level = 0.0
        if headroom > C:
            level = max(level, (headroom - C) ** 2 / (2 * (kPk + 2)))
        if headroom > C_max:
            level = max(level, (headroom - C_max) ** 2 / (2 * (kPk + 1)))
        demand.append(level)
        inverse11.append(float(Pinv[0, 0]))
    radius = np.sqrt(2 * np.asarray(demand) * np.asarray(inverse11))
    allotted = np.minimum(radius, theta / 2)
    if radius.size > 1:
        widest = int(np.argmax(radius))
        others = float(np.max(np.delete(allotted, widest)))
        allotted[widest] = min(radius[widest], theta - others)
    else:
        allotted = np.minimum(radius, theta)
    levels = []
    for c_demand, r, inv in zip(demand, allotted, inverse11, strict=True):
        c = min(c_demand, r * r / (2 * inv)) * (1 - SHRINK)
        levels.append(dyadic_down(c, 80) if c > 0 else Fraction(0))
    return levels


def with_region(certificate: Certificate, limits: PmLimits, obligation_status: str,
                levels: list[Fraction] | None = None) -> Certificate:
    """The certificate with its region section (``levels`` by default the largest), finalised.

    ``obligation_status`` is the status grac proofs gives ``saturation-inside`` (the region
    cites it; anything but ``proved`` fails the region's obligation check).
    """
    levels = region_levels(certificate, limits) if levels is None else levels
    region = region_section(certificate, REGION_CLAIM, decimal_of(limits.pm_min),
                            decimal_of(limits.pm_max_ratio), obligation_status, levels)
    return finalise(certificate.model_copy(update={"region": region}))


def region_obligation_status(use_cache: bool = True) -> str:
    """The status grac proofs gives ``saturation-inside``."""
    from toolkit.symbolic.cache import obligation_statuses

    return obligation_statuses([REGION_OBLIGATION[0]], use_cache=use_cache).get(
        REGION_OBLIGATION[0], "missing")
