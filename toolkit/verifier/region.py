"""The certified region of the loop with its P_m limits: every check, exactly (trusted base).

Per controlled machine i the certificate has ``P_i``, the gains ``k = (k1, k2)``, the bound
``C_i`` (regional: valid while every ``|delta_ij - delta_ij^r| <= Theta``), ``C_max``,
``epsilon``, ``beta`` and the reference power ``P_ei^r`` (within its error ``e_i``). The region
section states levels ``c_i`` and claims, for ``Omega = {V_j <= c_j for every j}`` with
``V_j = x^T P_j x / 2 + (C_hat_j - C_j)^2 / 2 + (dP_hat_j - dP_mj)^2 / 2``:

1. **Angles.** On Omega, ``x^T P x <= 2 c`` gives ``|x1_i| <= r_i = sqrt(2 c_i (P_i^-1)_11)``, so
   ``|delta_ij - delta_ij^r| = |x1_j - x1_i| <= r_i + r_j``; the largest pair sum (a fixed node has
   ``r = 0``) is below Theta, so the regional ``C_i`` bounds ``|f_i|`` on Omega.
2. **Demand.** The demanded power is ``P_m = P_m^d + k1 x1 + k2 x2 + C_hat g + dP_hat
   = P_ei^r + k^T x + C_hat g + psi`` with ``psi = dP_hat - dP_m``, ``|g| <= 1`` and
   ``0 <= C_hat <= C_max`` (``C_hat`` starts in ``[0, C_max)`` and only grows, projected at
   ``C_max``). With ``phi = C_hat - C_i`` and Cauchy-Schwarz on ``(x, phi, psi)`` in the metric
   of ``V``: ``|P_m - P_ei^r| <= min(C_i + sqrt(2 c (k^T P^-1 k + 2)),
   C_max + sqrt(2 c (k^T P^-1 k + 1)))``, plus ``e_i``. That interval lies strictly inside
   ``(pm_min, pm_max)``, ``pm_max = pm_max_ratio P_m^d``: on Omega the limits clip nothing and
   the anti-windup weight is 1, so the applied law is the theorem's (proofs: saturation-inside).
3. **Invariance.** On Omega Theorem 1's bound ``dV_i/dt <= -x^T Q'_i x + epsilon C_max
   e^(-beta (t - t0))`` holds, so ``V_i(t) < V_i(t0) + epsilon C_max / beta`` up to the first
   exit from Omega; a state at t0 with every ``V_i <= entry_level_i = c_i - epsilon C_max /
   beta`` therefore never leaves Omega (the strict inequality contradicts reaching its
   boundary), and converges to the desired point (proofs: integration-bound, limit-argument).

Every square root is rounded up (``sqrt_up``), every comparison is exact and strict where the
argument needs it. What the section buys is stated by its radii: the angle, speed and adaptive
errors the entry set admits.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

from toolkit.verifier.exact import PI_LOW, positive_definite, sqrt_up
from toolkit.verifier.formulas import inverse_2x2
from toolkit.verifier.schema import (
    Certificate,
    Condition,
    MachineCertificate,
    ObligationStatus,
    RegionMachine,
    SaturatedRegion,
)

__all__ = ["REGION_CLAIM", "REGION_OBLIGATION", "RegionLevels", "demand_deviation",
           "region_conditions", "region_failure_lines", "region_machine", "region_section"]

#: the proof obligation the region relies on, with the status grac proofs gives it
REGION_OBLIGATION = ("saturation-inside", "proved")

REGION_CLAIM = (
    "Every state at t0 with V_i <= entry_level_i for every controlled machine stays for all "
    "t >= t0 in Omega = {V_i <= level_i for every i} and converges to the desired point: on "
    "Omega every |delta_ij - delta_ij^r| is below Theta (so the regional C_i holds) and the "
    "demanded P_m lies strictly inside [pm_min, pm_max_ratio P_m^d], so the limits and the "
    "anti-windup rule are inactive and the applied law is Theorem 1's (proofs: "
    "saturation-inside, integration-bound, limit-argument). t0 is the instant the smoothing "
    "epsilon e^(-beta (t - t0)) starts from epsilon (the clearing time)."
)


#: the machine conditions about the certificate's own trajectory (its initial state at t0),
#: which the region, a claim about a set of initial states, does not rely on; the region needs
#: instead C_hat in [0, C_max) before the disturbance (C_hat then stays in [0, C_max])
TRAJECTORY_CONDITIONS = frozenset({
    "0 <= C_hat(t0) < C_max", "V_i(t0) from the initial state", "V_i(t) bound",
    "state bounds from the Lyapunov bound", "mechanical power demand bound"})


def _f(value: Fraction) -> str:
    return f"{float(value):.6g}"


def demand_deviation(P: Sequence[Sequence[Fraction]], k1: Fraction, k2: Fraction,
                     C: Fraction, C_max: Fraction, level: Fraction, error: Fraction) -> Fraction:
    """The bound of ``|P_m - P_ei^r|`` (pu) on ``{V_i <= level}`` (item 2 of the module)."""
    Pinv = inverse_2x2(P)
    k = (k1, k2)
    kPk = sum(k[r] * Pinv[r][c] * k[c] for r in range(2) for c in range(2))
    through_phi = C + sqrt_up(2 * level * (kPk + 2))
    through_cap = C_max + sqrt_up(2 * level * (kPk + 1))
    return min(through_phi, through_cap) + error


class RegionLevels:
    """The radii of one machine's level set ``{V_i <= level}`` (``P`` positive definite)."""

    def __init__(self, P: Sequence[Sequence[Fraction]], level: Fraction) -> None:
        Pinv = inverse_2x2(P)
        self.x1 = sqrt_up(2 * level * Pinv[0][0])
        self.x2 = sqrt_up(2 * level * Pinv[1][1])
        self.adaptive = sqrt_up(2 * level)


def region_machine(certificate: Certificate, m: MachineCertificate, pm_min: Fraction,
                   pm_max_ratio: Fraction, level: Fraction) -> RegionMachine:
    """One machine's region entry, every field derived from ``level`` and the certificate."""
    error = certificate.network.P_ref_error[m.index]
    radii = RegionLevels(m.P, level)
    deviation = demand_deviation(m.P, m.k1, m.k2, m.bound.C, m.C_max, level, error)
    entry = level - m.epsilon * m.C_max / m.beta
    return RegionMachine(
        machine=m.machine, bus=m.bus, unit=m.unit, pm_min=pm_min, pm_max=pm_max_ratio * m.pm_d,
        level=level, entry_level=entry, x1_radius=radii.x1, x2_radius=radii.x2,
        adaptive_radius=radii.adaptive, demand_low=m.P_ref - deviation,
        demand_high=m.P_ref + deviation, initial_inside=m.transient.V0 <= entry,
    )


def _max_pair(radius: list[Fraction]) -> Fraction:
    top = sorted(radius, reverse=True)[:2] + [Fraction(0), Fraction(0)]
    return top[0] + top[1] if len(radius) > 1 else Fraction(0)


def region_section(certificate: Certificate, claim: str, pm_min: Fraction,
                   pm_max_ratio: Fraction, obligation_status: str,
                   levels: Sequence[Fraction]) -> SaturatedRegion:
    """The region section for ``levels`` (one per machine, certificate order), with its
    conditions and verdict recomputed here."""
    machines = [region_machine(certificate, m, pm_min, pm_max_ratio, level)
                for m, level in zip(certificate.machines, levels, strict=True)]
    draft = SaturatedRegion(
        claim=claim, pm_min=pm_min, pm_max_ratio=pm_max_ratio,
        obligation=ObligationStatus(id=REGION_OBLIGATION[0], status=obligation_status),
        machines=machines, max_pair_radius=Fraction(0), conditions=[], holds=False)
    draft = draft.model_copy(update={"max_pair_radius": _pair_radius(certificate, draft)})
    conditions = region_conditions(certificate, draft)
    return draft.model_copy(update={"conditions": conditions,
                                    "holds": all(c.passed for c in conditions)})


def _pair_radius(certificate: Certificate, region: SaturatedRegion) -> Fraction:
    n = len(certificate.network.buses)
    radius = [Fraction(0)] * n
    for machine, entry in zip(certificate.machines, region.machines, strict=False):
        if 0 <= machine.index < n:
            radius[machine.index] = entry.x1_radius
    return _max_pair(radius)


def region_conditions(certificate: Certificate, region: SaturatedRegion) -> list[Condition]:
    """Every check of the region section, recomputed from the certificate's numbers."""
    out: list[Condition] = []

    def add(name: str, passed: bool, detail: str) -> None:
        out.append(Condition(name=name, passed=bool(passed), detail=detail))

    network = certificate.network
    add("region: claim", region.claim == REGION_CLAIM, "the claim this format certifies")
    add("region: proof obligation",
        (region.obligation.id, region.obligation.status) == REGION_OBLIGATION,
        f"{REGION_OBLIGATION[0]}: {REGION_OBLIGATION[1]}")
    add("region: a regional bound", network.theta_deg is not None and network.theta_deg > 0,
        "the region needs the bounds C_i of a region |delta_ij - delta_ij^r| <= Theta")
    add("region: limits", region.pm_max_ratio > 0, f"{_f(region.pm_min)} pu <= P_m <= "
        f"{_f(region.pm_max_ratio)} P_m^d")
    matched = [m.machine for m in certificate.machines] == [e.machine for e in region.machines]
    add("region: one entry per machine", matched and
        [(m.bus, m.unit) for m in certificate.machines]
        == [(e.bus, e.unit) for e in region.machines],
        f"{len(region.machines)} entries for {len(certificate.machines)} machines")
    if not matched:
        return out
    for m, e in zip(certificate.machines, region.machines, strict=True):
        tag = f"region: bus {m.label}"
        theorem = [c for c in m.conditions if c.name not in TRAJECTORY_CONDITIONS]
        add(f"{tag}: the theorem's conditions", bool(theorem) and all(c.passed for c in theorem)
            and 0 <= m.transient.C_hat_start < m.C_max,
            "every condition of the machine but its own trajectory's passes, and "
            f"0 <= C_hat before the fault = {_f(m.transient.C_hat_start)} < C_max")
        ok_p = positive_definite(m.P) and m.beta > 0 and e.level > 0
        add(f"{tag}: level", ok_p, f"level c = {_f(e.level)} > 0 with P_i positive definite")
        if not ok_p:
            continue
        expected = region_machine(certificate, m, region.pm_min, region.pm_max_ratio, e.level)
        add(f"{tag}: derived fields", e == expected,
            f"entry level c - eps C_max / beta = {_f(expected.entry_level)}, radii |x1| <= "
            f"{_f(expected.x1_radius)} rad, |x2| <= {_f(expected.x2_radius)} rad/s, adaptive "
            f"errors <= {_f(expected.adaptive_radius)} pu, initial state inside: "
            f"{expected.initial_inside}")
        add(f"{tag}: entry set not empty", expected.entry_level > 0,
            f"c = {_f(e.level)} > eps C_max / beta = {_f(m.epsilon * m.C_max / m.beta)}")
        add(f"{tag}: demand inside the limits",
            expected.pm_min < expected.demand_low and expected.demand_high < expected.pm_max,
            f"demanded P_m in [{_f(expected.demand_low)}, {_f(expected.demand_high)}] pu, "
            f"limits [{_f(expected.pm_min)}, {_f(expected.pm_max)}] pu "
            f"(P_ei^r = {_f(m.P_ref)} pu, C_i = {_f(m.bound.C)} pu, C_max = {_f(m.C_max)} pu)")
    recomputed = _pair_radius(certificate, region)
    theta_low = (network.theta_deg or Fraction(0)) * PI_LOW / 180
    add("region: angles inside Theta", region.max_pair_radius == recomputed
        and recomputed < theta_low,
        f"max r_i + r_j = {_f(recomputed)} rad < Theta = {_f(theta_low)} rad")
    return out


def region_failure_lines(certificate: Certificate) -> list[str]:
    """One line per failed region condition as recorded (for the failure list)."""
    region = certificate.region
    if region is None:
        return []
    return [f"{c.name}: {c.detail}" for c in region.conditions if not c.passed]
