"""The certified fault duration of the adaptive loop: the fault-on enclosure inside the region.

A region certificate (:mod:`toolkit.certificates.region`, checked by the trusted base) of the
post-fault network says: every state at the clearing time with ``V_i <= entry_level_i`` for
every machine stays in the region and converges. A fault duration ``τ`` is certified when the
fault-on enclosure (:mod:`toolkit.certified_clearing.enclosure`, any P_m within the limits
during the fault) at ``τ`` lies in that entry set, decided exactly in rationals:

- ``x1 = δ^0 - δ`` and ``x2 = -ω`` lie in ``[-a, a] x [-b, b]``, where ``x^T P x / 2`` is at
  most ``(P11 a² + 2 |P12| a b + P22 b²) / 2`` (a convex form is largest at a vertex);
- ``C_hat`` lies in ``[C_hat_start, min(C_max, C_hat_start + I)]`` and ``dP_hat`` in
  ``dP_hat_start ± I``, with ``I`` the bound of ``∫|s|`` over the fault (the adaptive laws
  integrate at most ``|s|``, with or without anti-windup);

so ``V_i(τ)`` is at most the sum of the three parts' maxima (``dP_m`` within its error).
The enclosure grows with ``τ``, so the certified durations form an interval ``[0, τ*]``; ``τ*``
is found by bisection to ``tol``. Cost per step: O(N²) (the enclosure) + O(N) exact checks.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from toolkit.certified_clearing.enclosure import fault_on_enclosure
from toolkit.verifier.schema import Certificate

__all__ = ["EntryCheck", "certified_duration", "entry_check"]


@dataclass(frozen=True)
class EntryCheck:
    """Whether the enclosure at one fault duration lies in the region's entry set.

    Attributes
    ----------
    inside : bool
        Every machine's bound of ``V_i`` is at most its entry level.
    ratio : numpy.ndarray
        Per machine, the bound of ``V_i`` over the entry level (float; > 1 outside).
    """

    inside: bool
    ratio: np.ndarray


def _q(value: float) -> Fraction:
    return Fraction(float(value))


def entry_check(certificate: Certificate, angle: np.ndarray, speed: np.ndarray,
                sliding: np.ndarray) -> EntryCheck:
    """Decide exactly whether the box ``(angle, speed, sliding)`` lies in the entry set.

    ``angle``, ``speed`` and ``sliding`` are per controlled machine (certificate order): the
    bounds of ``|x1|`` (rad), ``|x2|`` (rad/s) and ``∫|s|`` (rad s).
    """
    region = certificate.region
    if region is None:
        raise ValueError("the certificate has no region")
    error = certificate.network.P_ref_error
    inside, ratio = True, []
    for slot, (m, entry) in enumerate(zip(certificate.machines, region.machines, strict=True)):
        a, b, integral = _q(angle[slot]), _q(speed[slot]), _q(sliding[slot])
        P = m.P
        quad = (P[0][0] * a * a + 2 * abs(P[0][1]) * a * b + P[1][1] * b * b) / 2
        t = m.transient
        c_top = min(m.C_max, t.C_hat_start + integral)
        phi = max(abs(t.C_hat_start - m.bound.C), abs(c_top - m.bound.C))
        psi = abs(t.dP_hat_start - m.dP_m) + integral + error[m.index]
        bound = quad + phi * phi / 2 + psi * psi / 2
        level = entry.entry_level
        ok = level > 0 and bound <= level
        inside = inside and ok
        ratio.append(float(bound / level) if level > 0 else float("inf"))
    return EntryCheck(inside, np.array(ratio))


def certified_duration(certificate: Certificate, fault_on_G: np.ndarray,
                       fault_on_B: np.ndarray, E: np.ndarray, M: np.ndarray,
                       tau_md: np.ndarray, delta0: np.ndarray, dynamic: np.ndarray,
                       pm_lo: np.ndarray, pm_hi: np.ndarray, max_duration: float,
                       tol: float = 1e-4) -> tuple[float, EntryCheck]:
    """The largest certified fault duration (s, to ``tol``) and the check just above it.

    ``M`` and ``delta0`` cover every node (case order), ``tau_md``, ``pm_lo`` and ``pm_hi`` the
    dynamic machines. Returns 0 when even the fault-free state at the clearing (``τ = 0``) is
    outside the entry set or the region does not hold, ``max_duration`` when that is inside.
    """
    Md = np.asarray(M, dtype=float)[dynamic]

    def check(tau: float) -> EntryCheck:
        box = fault_on_enclosure(fault_on_G, fault_on_B, E, M, delta0, pm_lo, pm_hi, tau,
                                 dynamic)
        return entry_check(certificate, box.angle, box.speed,
                           box.sliding_integral(Md, tau_md))

    if certificate.region is None or not certificate.region.holds:
        return 0.0, EntryCheck(False, np.full(len(certificate.machines), np.inf))
    zero = check(0.0)
    if not zero.inside:
        return 0.0, zero
    top = check(max_duration)
    if top.inside:
        return float(max_duration), top
    lo, hi, above = 0.0, float(max_duration), top
    while hi - lo > tol:
        mid = (lo + hi) / 2
        result = check(mid)
        if result.inside:
            lo = mid
        else:
            hi, above = mid, result
    return lo, above
