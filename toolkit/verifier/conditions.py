"""Every condition of a certificate, recomputed from the file's numbers (trusted base).

Standard library only. Two kinds of check:

- exact: a rational identity or inequality (positive definiteness by exact Sylvester minors, a
  bound recomputed from its dual multipliers, square roots by ``v^2 >= a``, cosines and sines
  as rationals with error bounds) -- soundness rests on these;
- consistency: a number whose exact value is irrational and that the certificate records only
  for information (M from H and pi, the paper's rate, the feasible states' powers) recomputed
  in floating point or with pi enclosed, within a stated relative tolerance.

The same functions decide the conditions when a certificate is written (``certify`` calls
:func:`toolkit.verifier.core.finalise`) and when it is verified.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction

from toolkit.verifier.claims import CITABLE_STATUSES, REQUIRED_OBLIGATIONS
from toolkit.verifier.exact import PI_HIGH, PI_LOW, positive_definite, round_dyadic
from toolkit.verifier.formulas import (
    generalised_min_eigenvalue,
    lyapunov_matrix,
    lyapunov_value,
    paper_rate,
    power_range,
    q_prime,
    reference_powers,
    transient_bounds,
)
from toolkit.verifier.schema import (
    Certificate,
    Condition,
    ExactEvidence,
    MachineCertificate,
    NetworkData,
    RegionalEvidence,
    WindowEvidence,
    node_units,
)
from toolkit.verifier.sprocedure import (
    MAX_SDP_NODES,
    RegionModel,
    constraint_count,
    multipliers_admissible,
    region_model,
    side_bound,
)
from toolkit.verifier.window import WindowData, window_bounds, window_data

__all__ = [
    "FLOAT_RTOL",
    "ROUNDING_RTOL",
    "REFERENCE_BITS",
    "Context",
    "rounded_reference_powers",
    "network_conditions",
    "machine_conditions",
    "obligations_condition",
]

#: relative tolerance of the consistency checks of numbers computed in floating point
FLOAT_RTOL = Fraction(1, 10**9)
#: relative tolerance on square roots and on the V_1 dissipation rate, which are rounded outward
ROUNDING_RTOL = Fraction(1, 10**8)
#: the grid of the recorded reference powers (2^-REFERENCE_BITS pu)
REFERENCE_BITS = 64
#: the grid on which error bounds are rounded up (2^-ERROR_BITS pu)
ERROR_BITS = 96


def _f(value: Fraction | float) -> str:
    return f"{float(value):.6g}"


def close(value: Fraction, reference: float, rtol: Fraction = FLOAT_RTOL) -> bool:
    """|value - reference| <= rtol max(1, |reference|) (reference a float, taken exactly)."""
    if not math.isfinite(reference):
        return False
    ref = Fraction(reference)
    return abs(value - ref) <= rtol * max(Fraction(1), abs(ref))


def pi_interval_contains(value: Fraction, numerator: Fraction, factor: Fraction,
                         rtol: Fraction = FLOAT_RTOL) -> bool:
    """value = numerator / (factor pi) within rtol, with pi enclosed rigorously."""
    if factor <= 0:
        return False
    low, high = numerator / (factor * PI_HIGH), numerator / (factor * PI_LOW)
    if low > high:
        low, high = high, low
    slack = rtol * max(abs(low), abs(high), Fraction(1, 10**30))
    return low - slack <= value <= high + slack


def _ceil_dyadic(value: Fraction, bits: int = ERROR_BITS) -> Fraction:
    scale = 1 << bits
    return Fraction(-((-value.numerator * scale) // value.denominator), scale)


def rounded_reference_powers(network: NetworkData
                             ) -> tuple[list[Fraction], list[Fraction], list[Fraction]]:
    """``(P_ref, Q_ref, P_ref_error)`` as a certificate records them (pu).

    :func:`toolkit.verifier.formulas.reference_powers` rounded to the 2^-64 grid; the error
    bound adds the rounding and is itself rounded up.
    """
    P, Q, R = reference_powers(network.G, network.B, network.E_ref, network.delta_ref)
    P_out = [round_dyadic(p, REFERENCE_BITS) for p in P]
    Q_out = [round_dyadic(q, REFERENCE_BITS) for q in Q]
    err = [_ceil_dyadic(r + abs(p - po)) for r, p, po in zip(R, P, P_out, strict=True)]
    return P_out, Q_out, err


@dataclass
class Context:
    """Network-wide quantities computed once per certificate."""

    certificate: Certificate
    _references: tuple | None = None
    _region: RegionModel | None = None
    _window: WindowData | None = None
    notes: dict = field(default_factory=dict)

    @property
    def references(self) -> tuple[list[Fraction], list[Fraction], list[Fraction]]:
        if self._references is None:
            self._references = rounded_reference_powers(self.certificate.network)
        return self._references

    @property
    def region(self) -> RegionModel:
        if self._region is None:
            nw = self.certificate.network
            assert nw.theta_deg is not None
            self._region = region_model(nw.G, nw.B, nw.E_ref, nw.delta_ref, nw.E_min,
                                        nw.E_max, nw.fixed, nw.theta_deg)
        return self._region

    @property
    def window(self) -> WindowData:
        if self._window is None:
            nw = self.certificate.network
            self._window = window_data(nw.G, nw.B, nw.delta_ref, nw.E_min, nw.E_max)
        return self._window


def _shapes_ok(network: NetworkData) -> bool:
    n = len(network.buses)
    return (
        n > 0 and len(network.G) == n and len(network.B) == n
        and all(len(r) == n for r in network.G) and all(len(r) == n for r in network.B)
        and all(len(v) == n for v in (network.E_ref, network.delta_ref, network.E_min,
                                      network.E_max, network.fixed, network.P_ref,
                                      network.Q_ref, network.P_ref_error))
        and len(network.units) in (0, n)
    )


def network_conditions(context: Context) -> list[Condition]:
    """Conditions on the network section and on the certificate as a whole."""
    certificate = context.certificate
    network = certificate.network
    n = len(network.buses)
    shapes = _shapes_ok(network)
    out = [Condition(name="network data shapes", passed=shapes, detail=f"{n} nodes")]
    if not shapes:
        return out
    case = certificate.case
    units = node_units(network.buses, network.units)
    labelled = (
        network.buses == case.buses and len(case.units) in (0, n)
        and units == node_units(case.buses, case.units)
        and len(set(zip(network.buses, units, strict=True))) == n
        and len(case.damping_pu) == n
        and all(case.damping_pu[k] == 0 for k in range(n) if network.fixed[k])
        and all(case.damping_pu[k] >= 0 for k in range(n))
    )
    out.append(Condition(name="nodes are the case's machines", passed=labelled,
                         detail="network buses and units = case buses and units, each (bus, unit) "
                                "once; infinite buses have no damping"))
    band = network.emf_band
    boxed = 0 <= band < 1 and all(network.E_ref[k] > 0 for k in range(n)) and all(
        (network.E_min[k] == network.E_max[k] == network.E_ref[k]) if network.fixed[k] else
        (network.E_min[k] == (1 - band) * network.E_ref[k]
         and network.E_max[k] == (1 + band) * network.E_ref[k])
        for k in range(n)
    )
    out.append(Condition(name="EMF box from the band", passed=boxed,
                         detail=f"E in [(1 - F) E^r, (1 + F) E^r] exactly, F = {_f(band)}"))
    P, Q, err = context.references
    powers = network.P_ref == P and network.Q_ref == Q and network.P_ref_error == err
    out.append(Condition(
        name="reference powers through the network equations", passed=powers,
        detail="P_ref and Q_ref = S of E^r e^(j delta^r) through G + jB with rational cos and "
               f"sin, within {_f(max(err))} pu"))
    theta_ok = network.theta_deg is None or 0 < network.theta_deg < 180
    out.append(Condition(name="angle region", passed=theta_ok,
                         detail="0 < Theta < 180 deg" if network.theta_deg is not None
                         else "global bound (no region)"))
    return out


def _bound_conditions(context: Context, m: MachineCertificate) -> list[Condition]:
    """The conditions on the bound C_i and its evidence."""
    network = context.certificate.network
    i = m.index
    evidence = m.bound.evidence
    error = network.P_ref_error[i]
    out: list[Condition] = []
    if isinstance(evidence, ExactEvidence):
        lower, upper = power_range(network.G, network.B, network.E_min, network.E_max, i)
        out.append(Condition(
            name="global bound: range of P_ei bounded outward",
            passed=evidence.P_min_lower == lower and evidence.P_max_upper == upper,
            detail=f"P_ei in [{_f(lower)}, {_f(upper)}] pu over all angles and the EMF box",
        ))
        C = max(upper - m.P_ref, m.P_ref - lower) + error
        out.append(Condition(
            name="global bound: C_i = sup |P_ei^r - P_ei|",
            passed=m.bound.C == C and network.theta_deg is None,
            detail=f"C_i = {_f(C)} pu (closed form, proofs: exact-bound)",
        ))
        return out
    if network.theta_deg is None or not 0 < network.theta_deg < 180:
        return [Condition(name="regional bound: region stated", passed=False,
                          detail="a regional bound needs 0 < theta_deg < 180 in the network "
                                 "section")]
    if isinstance(evidence, WindowEvidence):
        ok, uppers, lowers, why = window_bounds(context.window, i, network.theta_deg,
                                                evidence.breakpoints)
        out.append(Condition(
            name="regional bound: window partition of max P_ei",
            passed=ok and evidence.upper.interval_bounds == uppers
            and evidence.upper.bound == max(uppers),
            detail=f"max P_ei <= {_f(evidence.upper.bound)} pu over "
                   f"{len(evidence.breakpoints) + 1} window intervals {why}".strip(),
        ))
        out.append(Condition(
            name="regional bound: window partition of min P_ei",
            passed=ok and evidence.lower.interval_bounds == lowers
            and evidence.lower.bound == min(lowers),
            detail=f"min P_ei >= {_f(evidence.lower.bound)} pu {why}".strip(),
        ))
        return out + _regional_tail(network, m, evidence, error)
    assert isinstance(evidence, RegionalEvidence)
    # limits checked before the O(n^2) model and the O(N^3) exact test are built
    n = len(network.buses)
    expected = constraint_count(network.E_min, network.E_max, network.fixed, network.theta_deg)
    sides = (evidence.upper.multipliers, evidence.lower.multipliers)
    if n > MAX_SDP_NODES or any(len(lam) != expected or not multipliers_admissible(lam)
                                for lam in sides):
        return [Condition(
            name="regional bound: SDP evidence within its limits", passed=False,
            detail=f"at most {MAX_SDP_NODES} nodes (here {n}), {expected} multipliers per side, "
                   "each dyadic with at most 128-bit denominator and numerator")]
    model = context.region
    ok_up, bound_up, why_up = side_bound(model, i, evidence.upper.multipliers, upper=True)
    ok_lo, bound_lo, why_lo = side_bound(model, i, evidence.lower.multipliers, upper=False)
    out.append(Condition(
        name="regional bound: dual certificate of max P_ei",
        passed=ok_up and evidence.upper.bound == bound_up,
        detail=f"max P_ei <= {_f(bound_up)} pu: sum_k lambda_k A_k - Q_i positive definite "
               f"(exact minors) {why_up}".strip(),
    ))
    out.append(Condition(
        name="regional bound: dual certificate of min P_ei",
        passed=ok_lo and evidence.lower.bound == bound_lo,
        detail=f"min P_ei >= {_f(bound_lo)} pu {why_lo}".strip(),
    ))
    return out + _regional_tail(network, m, evidence, error)


def _regional_tail(network: NetworkData, m: MachineCertificate,
                   evidence: RegionalEvidence | WindowEvidence,
                   error: Fraction) -> list[Condition]:
    """C_i from the two sides of a regional bound, and the attained lower bound."""
    i = m.index
    out: list[Condition] = []
    C = max(evidence.upper.bound - m.P_ref, m.P_ref - evidence.lower.bound) + error
    out.append(Condition(
        name="regional bound: C_i from the two sides",
        passed=m.bound.C == C,
        detail=f"C_i = {_f(C)} pu on |delta_ij - delta_ij^r| <= {_f(network.theta_deg)} deg",
    ))
    feasible = True
    for side in (evidence.upper, evidence.lower):
        feasible &= _feasible(network, side.feasible_E, side.feasible_delta)
        feasible &= close(side.feasible_value,
                          _power_at(network, i, side.feasible_E, side.feasible_delta))
    lower_value = max(evidence.upper.feasible_value - m.P_ref,
                      m.P_ref - evidence.lower.feasible_value)
    out.append(Condition(
        name="regional bound: attained lower bound",
        # the feasible value is a floating-point evaluation (information): where the bound is
        # attained it may exceed the rigorous bound by rounding, never by more than FLOAT_RTOL
        passed=bool(feasible) and evidence.C_lower == lower_value
        and lower_value <= C + FLOAT_RTOL * max(Fraction(1), abs(C)),
        detail=f"a feasible state reaches |P_ei^r - P_ei| = {_f(lower_value)} pu (gap "
               f"{_f(C - lower_value)} pu)",
    ))
    return out


def _feasible(network: NetworkData, E: Sequence[Fraction], delta: Sequence[Fraction]) -> bool:
    """A state inside the EMF box and the angle region (floating point, information only)."""
    n = len(network.buses)
    if len(E) != n or len(delta) != n or network.theta_deg is None:
        return False
    theta = float(network.theta_deg) * math.pi / 180
    dev = [float(delta[k] - network.delta_ref[k]) for k in range(n)]
    for k in range(n):
        if not network.E_min[k] * (1 - FLOAT_RTOL) <= E[k] <= network.E_max[k] * (1 + FLOAT_RTOL):
            return False
        if network.fixed[k] and abs(dev[k]) > 1e-12:
            return False
    # every pair within Theta <=> the deviations lie in one window of width Theta
    return max(dev) - min(dev) <= theta * (1 + 1e-9)


def _power_at(network: NetworkData, i: int, E: Sequence[Fraction],
              delta: Sequence[Fraction]) -> float:
    """``P_ei`` at a state, in floating point (information only); NaN for a malformed state."""
    if not len(E) == len(delta) == len(network.buses):
        return math.nan
    Ei, di = float(E[i]), float(delta[i])
    total = float(network.G[i][i]) * Ei * Ei
    for j in range(len(E)):
        if j != i:
            d = di - float(delta[j])
            total += Ei * float(E[j]) * (float(network.G[i][j]) * math.cos(d)
                                         + float(network.B[i][j]) * math.sin(d))
    return total


def machine_conditions(context: Context, machine: MachineCertificate) -> list[Condition]:
    """Every condition of one machine, recomputed from the numbers in the certificate."""
    certificate = context.certificate
    case, network = certificate.case, certificate.network
    m = machine
    out: list[Condition] = []

    def add(name: str, passed: bool, detail: str) -> None:
        out.append(Condition(name=name, passed=bool(passed), detail=detail))

    n = len(network.buses)
    located = (_shapes_ok(network) and 0 <= m.index < n and network.buses[m.index] == m.bus
               and node_units(network.buses, network.units)[m.index] == m.unit
               and not network.fixed[m.index] and m.machine == m.index + 1)
    add("machine located in the network", located,
        f"machine {m.machine} is node {m.index}, bus {m.label}")
    if not located:
        return out
    square = all(len(A) == 2 and all(len(row) == 2 for row in A) for A in (m.P, m.Q_lo, m.Q_hi))
    add("matrices are 2 x 2", square, "P_i, Q'_i(d_lo), Q'_i(d_hi)")
    if not square:
        return out
    damping = case.damping_pu[m.index] if m.index < len(case.damping_pu) else None
    add("M = 2 H / omega_s", m.M > 0 and pi_interval_contains(m.M, m.H_s, case.f_hz),
        f"M = {_f(m.M)} pu s^2/rad from H = {_f(m.H_s)} s, f = {_f(case.f_hz)} Hz")
    add("D from the case damping", damping is not None and m.D > 0 and pi_interval_contains(
        m.D, damping * m.mva_base / case.base_mva, 2 * case.f_hz),
        f"D = {_f(m.D)} pu s/rad > 0 from {_f(damping or 0)} pu on {_f(m.mva_base)} MVA")
    add("M/D exact", m.D != 0 and m.M_over_D == m.M / m.D, f"M/D = {_f(m.M_over_D)} s")
    lo_pu, hi_pu = ([*m.d_range_pu, Fraction(0), Fraction(0)])[:2]
    scale = m.mva_base / case.base_mva
    converted = len(m.d_range_pu) == 2 and all(
        (value == 0 and pu == 0) or pi_interval_contains(value, pu * scale, 2 * case.f_hz)
        for value, pu in ((m.d_lo, lo_pu), (m.d_hi, hi_pu))
    )
    # no sign condition on the plant damping D + d: the proof uses the nominal D > 0 only, and
    # Q'_i positive definite implies k2 + d > 0 (proofs: damping-condition)
    add("damping uncertainty converted",
        converted and m.d_lo <= m.d_hi,
        f"d in [{_f(m.d_lo)}, {_f(m.d_hi)}] pu s/rad (plant damping D + d in "
        f"[{_f(m.D + m.d_lo)}, {_f(m.D + m.d_hi)}], any sign)")
    add("gain k1 > 0", m.k1 > 0, f"k1 = {_f(m.k1)} pu/rad, k2 = {_f(m.k2)} pu s/rad")
    P = lyapunov_matrix(m.k1, m.k2, m.M, m.D) if m.D > 0 else None
    add("P_i as in the proof of Theorem 1", P is not None and m.P == P,
        "P_i = [[D + k2 + (M/D) k1, M], [M, M^2/D]]")
    add("P_i positive definite", P is not None and positive_definite(m.P),
        "exact leading minors (proofs: lyapunov-matrix)")
    for label, d, stored in (("d_lo", m.d_lo, m.Q_lo), ("d_hi", m.d_hi, m.Q_hi)):
        Q = q_prime(m.k1, m.k2, d, m.M, m.D) if m.D > 0 else None
        add(f"Q'_i at {label} as derived", Q is not None and stored == Q,
            f"Q'_sym = [[k1, d/2], [d/2, (k2 + d) M/D]] at d = {_f(d)}")
        add(f"Q'_i positive definite at {label}", positive_definite(stored),
            "exact minors: 4 M k1 (k2 + d) > D d^2 (proofs: damping-condition)")
    add("P_ei^r of the network section", m.P_ref == network.P_ref[m.index],
        f"P_ei^r = {_f(m.P_ref)} pu at the reference state, within "
        f"{_f(network.P_ref_error[m.index])} pu")
    add("mechanical power mismatch", m.dP_m == m.P_ref - m.pm_d,
        f"dP_m = P_ei^r - P_m^d = {_f(m.dP_m)} pu")
    out.extend(_bound_conditions(context, m))
    add("C_max > C_i", m.C_max > m.bound.C, f"C_max = {_f(m.C_max)} pu > C_i = {_f(m.bound.C)}")
    t = m.transient
    add("0 <= C_hat(t0) < C_max", 0 <= t.C_hat0 < m.C_max and 0 <= t.C_hat_start < m.C_max,
        f"C_hat(t0) = {_f(t.C_hat0)} pu (smoothed-chain needs C_hat <= C_max)")
    add("epsilon > 0 and beta > 0", m.epsilon > 0 and m.beta > 0,
        f"epsilon = {_f(m.epsilon)} rad, beta = {_f(m.beta)} 1/s")
    alpha = m.v1_dissipation_rate
    rate_pd = alpha > 0 and all(
        positive_definite([[Q[r][c] - alpha / 2 * m.P[r][c] for c in range(2)] for r in range(2)])
        for Q in (m.Q_lo, m.Q_hi)
    )
    tight = False
    if rate_pd and positive_definite(m.P):
        best = min(2 * generalised_min_eigenvalue(Q, m.P) for Q in (m.Q_lo, m.Q_hi))
        tight = math.isfinite(best) and abs(float(alpha) - best) <= \
            float(ROUNDING_RTOL) * 10 * best
    add("V_1 dissipation rate certified", rate_pd and tight,
        f"Q'_sym(d) - (alpha/2) P_i positive definite at both ends, alpha = {_f(alpha)} 1/s: "
        f"V_dot <= -alpha V_1 + eps C_max e^(-beta (t - t0)) with V_1 = x^T P x / 2 the angle "
        f"and speed part of V; a dissipation rate of V_1 in V_dot, not a decay rate of the "
        f"state (the adaptive errors in V_2 decay at no certified rate)")
    paper = paper_rate(m.k1, m.k2, m.M, m.D, m.P) if positive_definite(m.P) else math.nan
    add("paper's rate lambda_min(Q)/lambda_max(P)", close(m.paper_rate, paper),
        f"eqn 20 with d = 0: {_f(m.paper_rate)} 1/s (ours, alpha, is sharper)")
    out.extend(_transient_conditions(context, m))
    return out


def _transient_conditions(context: Context, m: MachineCertificate) -> list[Condition]:
    """The transient bound: V_i(t) <= V_i(t0) + eps C_max / beta turned into state bounds."""
    t = m.transient
    error = context.certificate.network.P_ref_error[m.index]
    V0 = lyapunov_value(m.P, t.x1_0, t.x2_0, t.C_hat0, m.bound.C, t.dP_hat0, m.dP_m, error)
    out = [Condition(
        name="V_i(t0) from the initial state", passed=t.V0 == V0,
        detail=f"V_i(t0) = {_f(V0)} with C_i = {_f(m.bound.C)}, dP_m = {_f(m.dP_m)} pu",
    )]
    ok_beta = m.beta > 0
    V_bound = V0 + m.epsilon * m.C_max / m.beta if ok_beta else None
    # without a scenario the initial state is the equilibrium at t0 = 0; with one, the state at
    # clearing (t0 > 0) of a simulated fault-on period (compared with the case by --case only)
    if context.certificate.network.scenario is None:
        unchanged = (t.t0 == 0 and t.C_hat_start == t.C_hat0 and t.dP_hat_start == t.dP_hat0
                     and t.x1_0 == 0 and t.x2_0 == 0)
    else:
        unchanged = t.t0 > 0
    out.append(Condition(
        name="V_i(t) bound", passed=ok_beta and t.V_bound == V_bound and t.t0 >= 0 and unchanged,
        detail=f"V_i(t) <= V_i(t0) + eps C_max / beta = {_f(V_bound or 0)} for t >= "
               f"{_f(t.t0)} s (proofs: integration-bound)",
    ))
    if not ok_beta or not positive_definite(m.P):
        return out
    x1_max, x2_max, demand = transient_bounds(m.P, m.k1, m.k2, V_bound, m.C_max,
                                              abs(m.dP_m) + error)
    out.append(Condition(
        name="state bounds from the Lyapunov bound",
        passed=t.x1_max == x1_max and t.x2_max == x2_max,
        detail=f"|x1| <= {_f(t.x1_max)} rad, |x2| <= {_f(t.x2_max)} rad/s",
    ))
    out.append(Condition(
        name="mechanical power demand bound",
        passed=t.pm_deviation_max == demand,
        detail=f"|P_m - P_m^d| <= {_f(t.pm_deviation_max)} pu = |k1 x1 + k2 x2 + psi| "
               f"+ C_max + |dP_m|",
    ))
    return out


def obligations_condition(certificate: Certificate) -> Condition:
    """The certificate lists the obligations it relies on with the statuses grac proves."""
    stated = {o.id: o.status for o in certificate.obligations}
    ok = (stated == REQUIRED_OBLIGATIONS and len(certificate.obligations) == len(stated)
          and all(status in CITABLE_STATUSES for status in stated.values()))
    return Condition(name="proof obligations", passed=ok,
                     detail=", ".join(f"{k}: {v}" for k, v in REQUIRED_OBLIGATIONS.items()))
