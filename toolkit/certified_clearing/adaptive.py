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
The certified duration is the first time the validated tube
(:func:`~toolkit.certified_clearing.enclosure.largest_certified`) leaves the entry set, to
``tol``. Cost per step: O(N²) (the enclosure) + O(N) exact checks.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from toolkit.certified_clearing.enclosure import TubeStep, TubeSystem, largest_certified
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


def certified_duration(certificate: Certificate, system: TubeSystem, max_duration: float,
                       step: float = 1e-3, tol: float = 1e-6) -> tuple[float, EntryCheck]:
    """The largest certified fault duration (s, to ``tol``) and the check just beyond it.

    ``system`` is the fault-on tube's data with the P_m range of the limits
    (:class:`~toolkit.certified_clearing.enclosure.TubeSystem`, machines in certificate order).
    Returns 0 when the region does not hold or even the fault instant's state is outside the
    entry set, ``max_duration`` when the whole range is inside.
    """
    n = len(certificate.machines)
    if certificate.region is None or not certificate.region.holds:
        return 0.0, EntryCheck(False, np.full(n, np.inf))
    d0 = system.delta0[system.dynamic]

    def check(box: TubeStep) -> EntryCheck:
        angle = np.maximum(np.abs(d0 - box.delta_lo), np.abs(d0 - box.delta_hi))
        speed = np.maximum(np.abs(box.omega_lo), np.abs(box.omega_hi))
        return entry_check(certificate, angle, speed, box.sliding)

    tau, beyond = largest_certified(system, lambda box: check(box).inside, max_duration,
                                    step, tol)
    return tau, check(beyond)
