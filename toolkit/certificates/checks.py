"""The checks of a certificate, each from its formula, in exact rational arithmetic.

The same functions decide the conditions when a certificate is written (:mod:`.build`) and when
it is verified (:mod:`.verify`), so a verifier recomputes every ``passed`` flag from the numbers in
the file; nothing is taken on trust. Two kinds of check:

- exact: a rational identity or inequality (positive definiteness by exact LDL^T / Sylvester
  minors, a bound equal to the sum of its dual multipliers times the constraint levels, ...);
- consistency: a number derived from transcendental functions (pi, cos, sqrt) recomputed in
  floating point and compared within a stated relative tolerance, so that a changed number is
  caught, while soundness rests on the exact one-sided checks.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction

import numpy as np

from toolkit.bounds.exact_arithmetic import is_positive_definite
from toolkit.bounds.formulation import quadratic_model
from toolkit.bounds.problem import BoundProblem
from toolkit.bounds.regional import verify_certificate
from toolkit.certificates.numbers import PI_HIGH, PI_LOW, sqrt_up
from toolkit.certificates.schema import (
    Certificate,
    Condition,
    ExactEvidence,
    MachineCertificate,
    NetworkData,
    RegionalEvidence,
)
from toolkit.gains.decay import generalised_min_eigenvalue
from toolkit.gains.region import lyapunov_matrix, q_prime_sym
from toolkit.symbolic.bounds import quadratic_extremum

#: relative tolerance of the consistency checks of numbers computed in floating point
FLOAT_RTOL = Fraction(1, 10**9)
#: relative tolerance on square roots and on the decay rate, which are rounded outward
ROUNDING_RTOL = Fraction(1, 10**8)

#: the proof obligations a certificate relies on, with the status grac proofs gives them
REQUIRED_OBLIGATIONS: dict[str, str] = {
    "error-dynamics": "corrected",
    "lyapunov-matrix": "proved",
    "adaptive-laws-literal": "refuted",
    "smoothed-g-sign": "refuted",
    "smoothed-chain": "corrected",
    "paper-bound": "corrected",
    "exact-bound": "proved",
    "damping-error-system": "corrected",
    "damping-condition": "refuted",
    "decay-rate": "corrected",
    "integration-bound": "refuted",
    "limit-argument": "corrected",
}


def _f(value: Fraction) -> str:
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
    low = numerator / (factor * PI_HIGH)
    high = numerator / (factor * PI_LOW)
    if low > high:
        low, high = high, low
    slack = rtol * max(abs(low), abs(high), Fraction(1, 10**30))
    return low - slack <= value <= high + slack


def sqrt_matches(value: Fraction, square: Fraction) -> bool:
    """value is sqrt(square) rounded up: value >= 0, value^2 >= square, and not inflated."""
    if value < 0 or square < 0:
        return False
    return value * value >= square and value * value <= square * (1 + ROUNDING_RTOL) + Fraction(
        1, 10**40
    )


def inverse_2x2(P: Sequence[Sequence[Fraction]]) -> list[list[Fraction]]:
    """The inverse of a nonsingular 2 x 2 rational matrix."""
    det = P[0][0] * P[1][1] - P[0][1] * P[1][0]
    return [[P[1][1] / det, -P[0][1] / det], [-P[1][0] / det, P[0][0] / det]]


def _matrix_equal(a: Sequence[Sequence[Fraction]], b: Sequence[Sequence[Fraction]]) -> bool:
    return len(a) == len(b) and all(
        len(ra) == len(rb) and all(x == y for x, y in zip(ra, rb, strict=True))
        for ra, rb in zip(a, b, strict=True)
    )


def _symmetric(a: Sequence[Sequence[Fraction]]) -> bool:
    return all(a[i][j] == a[j][i] for i in range(len(a)) for j in range(len(a)))


def positive_definite(a: Sequence[Sequence[Fraction]]) -> bool:
    """Exact positive definiteness (symmetric input; False for a non-symmetric one)."""
    return _symmetric(a) and is_positive_definite(a)


def bound_problem_of(network: NetworkData) -> BoundProblem:
    """The bound problem the network section describes (floats taken from the exact values)."""
    G = np.array([[float(v) for v in row] for row in network.G])
    B = np.array([[float(v) for v in row] for row in network.B])
    return BoundProblem(
        Y=G + 1j * B,
        buses=tuple(network.buses),
        E_min=np.array([float(v) for v in network.E_min]),
        E_max=np.array([float(v) for v in network.E_max]),
        E_ref=np.array([float(v) for v in network.E_ref]),
        delta_ref=np.array([float(v) for v in network.delta_ref]),
        fixed=np.array(network.fixed, dtype=bool),
        label=network.state,
    )


def reference_powers(network: NetworkData) -> tuple[np.ndarray, np.ndarray]:
    """P and Q of every node at the reference state, in floating point (pu)."""
    G = np.array([[float(v) for v in row] for row in network.G])
    B = np.array([[float(v) for v in row] for row in network.B])
    phasor = np.array([float(v) for v in network.E_ref]) * np.exp(
        1j * np.array([float(v) for v in network.delta_ref])
    )
    S = phasor * np.conj((G + 1j * B) @ phasor)
    return S.real, S.imag


def exact_power_range(network: NetworkData, i: int) -> tuple[Fraction, Fraction]:
    """Outward-rounded (P_min_lower, P_max_upper) of P_ei over all angles and the EMF box.

    ``P_ei = G_ii E_i^2 + E_i sum_j E_j |Y_ij| cos(...)``: the sum over j ranges over
    ``[-S, S]`` with ``S = sum_j E_jmax |Y_ij|``; ``|Y_ij|`` is rounded up, so ``S_up >= S`` and the
    returned interval contains the true range (proofs/interconnection_bound.py).
    """
    G, B = network.G, network.B
    s_up = sum(
        (network.E_max[j] * sqrt_up(G[i][j] ** 2 + B[i][j] ** 2)
         for j in range(len(G)) if j != i),
        Fraction(0),
    )
    lo, hi, g = network.E_min[i], network.E_max[i], G[i][i]
    lower, _ = quadratic_extremum(g, -s_up, lo, hi, maximise=False)
    upper, _ = quadratic_extremum(g, s_up, lo, hi, maximise=True)
    return lower, upper


def _feasible(network: NetworkData, E: Sequence[Fraction], delta: Sequence[Fraction]) -> bool:
    """A state inside the EMF box and the angle region (fixed nodes at their reference)."""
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
    return all(abs(dev[a] - dev[b]) <= theta * (1 + 1e-9) for a in range(n) for b in range(a))


def _power_at(network: NetworkData, i: int, E: Sequence[Fraction],
              delta: Sequence[Fraction]) -> float:
    G = np.array([[float(v) for v in row] for row in network.G])
    B = np.array([[float(v) for v in row] for row in network.B])
    phasor = np.array([float(v) for v in E]) * np.exp(1j * np.array([float(v) for v in delta]))
    return float(np.real(phasor[i] * np.conj((G[i] + 1j * B[i]) @ phasor)))


def bound_conditions(certificate: Certificate, machine: MachineCertificate,
                     model_cache: dict) -> list[Condition]:
    """The conditions on the bound C_i and its evidence."""
    network = certificate.network
    i = machine.index
    evidence = machine.bound.evidence
    out: list[Condition] = []
    if isinstance(evidence, ExactEvidence):
        lower, upper = exact_power_range(network, i)
        ok = evidence.P_min_lower == lower and evidence.P_max_upper == upper
        out.append(Condition(
            name="global bound: range of P_ei bounded outward",
            passed=ok,
            detail=f"P_ei in [{_f(lower)}, {_f(upper)}] pu over all angles and the EMF box",
        ))
        C = max(upper - machine.P_ref, machine.P_ref - lower)
        out.append(Condition(
            name="global bound: C_i = sup |P_ei^r - P_ei|",
            passed=machine.bound.C == C and network.theta_deg is None,
            detail=f"C_i = {_f(C)} pu (closed form, proofs: exact-bound)",
        ))
        return out
    assert isinstance(evidence, RegionalEvidence)
    if network.theta_deg is None:
        return [Condition(name="regional bound: region stated", passed=False,
                          detail="an SDP bound needs theta_deg in the network section")]
    if "model" not in model_cache:
        problem = bound_problem_of(network)
        theta = float(network.theta_deg) * math.pi / 180
        model_cache["model"] = quadratic_model(problem, theta)
    model = model_cache["model"]
    Q = model.power_form(i)
    ok_up, bound_up, why_up = verify_certificate(Q, model.A, model.c, evidence.upper.multipliers)
    ok_lo, bound_lo, why_lo = verify_certificate(-Q, model.A, model.c, evidence.lower.multipliers)
    out.append(Condition(
        name="regional bound: dual certificate of max P_ei",
        passed=ok_up and evidence.upper.bound == bound_up,
        detail=f"max P_ei <= {_f(bound_up)} pu: sum_k lambda_k A_k - Q_i positive definite "
               f"(exact minors) {why_up}".strip(),
    ))
    out.append(Condition(
        name="regional bound: dual certificate of min P_ei",
        passed=ok_lo and evidence.lower.bound == -bound_lo,
        detail=f"min P_ei >= {_f(-bound_lo)} pu {why_lo}".strip(),
    ))
    C = max(evidence.upper.bound - machine.P_ref, machine.P_ref - evidence.lower.bound)
    out.append(Condition(
        name="regional bound: C_i from the two sides",
        passed=machine.bound.C == C,
        detail=f"C_i = {_f(C)} pu on |delta_ij - delta_ij^r| <= {_f(network.theta_deg)} deg",
    ))
    feasible = True
    for side in (evidence.upper, evidence.lower):
        feasible &= _feasible(network, side.feasible_E, side.feasible_delta)
        feasible &= close(side.feasible_value,
                          _power_at(network, i, side.feasible_E, side.feasible_delta))
    lower_value = max(evidence.upper.feasible_value - machine.P_ref,
                      machine.P_ref - evidence.lower.feasible_value)
    out.append(Condition(
        name="regional bound: attained lower bound",
        passed=bool(feasible) and evidence.C_lower == lower_value and lower_value <= C,
        detail=f"a feasible state reaches |P_ei^r - P_ei| = {_f(lower_value)} pu (gap "
               f"{_f(C - lower_value)} pu)",
    ))
    return out


def machine_conditions(certificate: Certificate, machine: MachineCertificate,
                       model_cache: dict) -> list[Condition]:
    """Every condition of one machine, recomputed from the numbers in the certificate."""
    case, network = certificate.case, certificate.network
    m = machine
    out: list[Condition] = []

    def add(name: str, passed: bool, detail: str) -> None:
        out.append(Condition(name=name, passed=bool(passed), detail=detail))

    n = len(network.buses)
    located = (0 <= m.index < n and network.buses[m.index] == m.bus
               and not network.fixed[m.index] and m.machine == m.index + 1)
    add("machine located in the network", located,
        f"machine {m.machine} is node {m.index}, bus {m.bus}")
    if not located:
        return out
    damping = case.damping_pu[m.index] if m.index < len(case.damping_pu) else None
    add("M = 2 H / omega_s", m.M > 0 and pi_interval_contains(m.M, m.H_s, case.f_hz),
        f"M = {_f(m.M)} pu s^2/rad from H = {_f(m.H_s)} s, f = {_f(case.f_hz)} Hz")
    add("D from the case damping", damping is not None and m.D > 0 and pi_interval_contains(
        m.D, damping * m.mva_base / case.base_mva, 2 * case.f_hz),
        f"D = {_f(m.D)} pu s/rad > 0 from {_f(damping or 0)} pu on {_f(m.mva_base)} MVA")
    add("M/D exact", m.D != 0 and m.M_over_D == m.M / m.D, f"M/D = {_f(m.M_over_D)} s")
    lo_pu, hi_pu = (m.d_range_pu + [Fraction(0), Fraction(0)])[:2]
    scale = m.mva_base / case.base_mva
    converted = len(m.d_range_pu) == 2 and all(
        (value == 0 and pu == 0) or pi_interval_contains(value, pu * scale, 2 * case.f_hz)
        for value, pu in ((m.d_lo, lo_pu), (m.d_hi, hi_pu))
    )
    add("damping uncertainty converted and physical",
        converted and m.d_lo <= m.d_hi and m.D + m.d_lo > 0,
        f"d in [{_f(m.d_lo)}, {_f(m.d_hi)}] pu s/rad, D + d_lo = {_f(m.D + m.d_lo)} > 0")
    add("gain k1 > 0", m.k1 > 0, f"k1 = {_f(m.k1)} pu/rad, k2 = {_f(m.k2)} pu s/rad")
    P = lyapunov_matrix(m.k1, m.k2, m.M, m.D) if m.D != 0 else None
    add("P_i as in the proof of Theorem 1", P is not None and _matrix_equal(m.P, P),
        "P_i = [[D + k2 + (M/D) k1, M], [M, M^2/D]]")
    add("P_i positive definite", P is not None and positive_definite(m.P),
        "exact leading minors (proofs: lyapunov-matrix)")
    for label, d, stored in (("d_lo", m.d_lo, m.Q_lo), ("d_hi", m.d_hi, m.Q_hi)):
        Q = q_prime_sym(m.k1, m.k2, d, m.M, m.D) if m.D != 0 else None
        add(f"Q'_i at {label} as derived", Q is not None and _matrix_equal(stored, Q),
            f"Q'_sym = [[k1, d/2], [d/2, (k2 + d) M/D]] at d = {_f(d)}")
        add(f"Q'_i positive definite at {label}", positive_definite(stored),
            "exact minors: 4 M k1 (k2 + d) > D d^2 (proofs: damping-condition)")
    add("P_ei^r of the network section", m.P_ref == network.P_ref[m.index],
        f"P_ei^r = {_f(m.P_ref)} pu at the reference state")
    add("mechanical power mismatch", m.dP_m == m.P_ref - m.pm_d,
        f"dP_m = P_ei^r - P_m^d = {_f(m.dP_m)} pu")
    out.extend(bound_conditions(certificate, m, model_cache))
    add("C_max > C_i", m.C_max > m.bound.C, f"C_max = {_f(m.C_max)} pu > C_i = {_f(m.bound.C)}")
    t = m.transient
    add("0 <= C_hat(t0) < C_max", 0 <= t.C_hat0 < m.C_max,
        f"C_hat(t0) = {_f(t.C_hat0)} pu (smoothed-chain needs C_hat <= C_max)")
    add("epsilon > 0 and beta > 0", m.epsilon > 0 and m.beta > 0,
        f"epsilon = {_f(m.epsilon)} rad, beta = {_f(m.beta)} 1/s")
    alpha = m.decay_rate
    exact_rate = alpha > 0 and all(
        positive_definite([[Q[r][c] - alpha / 2 * m.P[r][c] for c in range(2)] for r in range(2)])
        for Q in (m.Q_lo, m.Q_hi)
    )
    fl = lambda v: float(v)  # noqa: E731
    best = min(
        2 * float(generalised_min_eigenvalue(
            (fl(Q[0][0]), fl(Q[0][1]), fl(Q[1][1])), (fl(m.P[0][0]), fl(m.P[0][1]), fl(m.P[1][1]))
        ))
        for Q in (m.Q_lo, m.Q_hi)
    )
    tight = math.isfinite(best) and abs(float(alpha) - best) <= float(ROUNDING_RTOL) * 10 * best
    add("decay rate certified", exact_rate and tight,
        f"Q'_sym(d) - (alpha/2) P_i positive definite at both ends, alpha = {_f(alpha)} 1/s "
        f"(V_dot <= -alpha V_1, V_1 = x^T P x / 2)")
    q_nom = [float(m.k1), float(m.k2 * m.M / m.D)]
    p_eig = np.linalg.eigvalsh(np.array([[fl(v) for v in row] for row in m.P]))
    paper = min(q_nom) / float(p_eig[-1])
    add("paper's rate lambda_min(Q)/lambda_max(P)", close(m.decay_rate_paper, paper),
        f"eqn 20 with d = 0: {_f(m.decay_rate_paper)} 1/s (ours is a sharper certified rate)")
    out.extend(transient_conditions(m))
    return out


def transient_conditions(m: MachineCertificate) -> list[Condition]:
    """The transient bound: V_i(t) <= V_i(t0) + eps C_max / beta turned into state bounds."""
    t = m.transient
    x = (t.x1_0, t.x2_0)
    quad = sum(x[r] * m.P[r][c] * x[c] for r in range(2) for c in range(2))
    V0 = quad / 2 + (t.C_hat0 - m.bound.C) ** 2 / 2 + (t.dP_hat0 - m.dP_m) ** 2 / 2
    out = [Condition(
        name="V_i(t0) from the initial state", passed=t.V0 == V0,
        detail=f"V_i(t0) = {_f(V0)} with C_i = {_f(m.bound.C)}, dP_m = {_f(m.dP_m)} pu",
    )]
    ok_eps = m.beta != 0
    V_bound = V0 + m.epsilon * m.C_max / m.beta if ok_eps else None
    out.append(Condition(
        name="V_i(t) bound", passed=ok_eps and t.V_bound == V_bound and t.t0 >= 0,
        detail=f"V_i(t) <= V_i(t0) + eps C_max / beta = {_f(V_bound or 0)} for t >= "
               f"{_f(t.t0)} s (proofs: integration-bound)",
    ))
    if not ok_eps or not positive_definite(m.P):
        return out
    Pinv = inverse_2x2(m.P)
    k = (m.k1, m.k2)
    kPk = sum(k[r] * Pinv[r][c] * k[c] for r in range(2) for c in range(2))
    demand = t.pm_deviation_max - m.C_max - abs(m.dP_m)
    out.append(Condition(
        name="state bounds from the Lyapunov bound",
        passed=sqrt_matches(t.x1_max, 2 * V_bound * Pinv[0][0])
        and sqrt_matches(t.x2_max, 2 * V_bound * Pinv[1][1]),
        detail=f"|x1| <= {_f(t.x1_max)} rad, |x2| <= {_f(t.x2_max)} rad/s",
    ))
    out.append(Condition(
        name="mechanical power demand bound",
        passed=sqrt_matches(demand, 2 * V_bound * (kPk + 1)),
        detail=f"|P_m - P_m^d| <= {_f(t.pm_deviation_max)} pu = |k1 x1 + k2 x2 + psi| "
               f"+ C_max + |dP_m|",
    ))
    return out


def network_conditions(certificate: Certificate) -> list[Condition]:
    """Conditions on the network section and on the certificate as a whole."""
    network = certificate.network
    n = len(network.buses)
    shapes = (
        len(network.G) == n and len(network.B) == n
        and all(len(r) == n for r in network.G) and all(len(r) == n for r in network.B)
        and all(len(v) == n for v in (network.E_ref, network.delta_ref, network.E_min,
                                      network.E_max, network.fixed))
    )
    out = [Condition(name="network data shapes", passed=shapes, detail=f"{n} nodes")]
    if not shapes:
        return out
    case = certificate.case
    labelled = (
        network.buses == case.buses and len(set(network.buses)) == n
        and len(case.damping_pu) == n
        and all(case.damping_pu[k] == 0 for k in range(n) if network.fixed[k])
        and all(case.damping_pu[k] >= 0 for k in range(n))
    )
    out.append(Condition(name="nodes are the case's machines", passed=labelled,
                         detail="network buses = case buses; infinite buses have no damping"))
    band = network.emf_band
    boxed = 0 <= band < 1 and all(
        close(network.E_min[k], float((1 - band) * network.E_ref[k]))
        and close(network.E_max[k], float((1 + band) * network.E_ref[k]))
        and (not network.fixed[k] or network.E_min[k] == network.E_max[k] == network.E_ref[k])
        for k in range(n)
    )
    out.append(Condition(name="EMF box from the band", passed=boxed,
                         detail=f"E in [(1 - F) E^r, (1 + F) E^r], F = {_f(band)}"))
    theta_ok = network.theta_deg is None or 0 < network.theta_deg < 180
    p_ref, q_ref = reference_powers(network)
    powers = len(network.P_ref) == n and len(network.Q_ref) == n and all(
        close(network.P_ref[k], float(p_ref[k])) and close(network.Q_ref[k], float(q_ref[k]))
        for k in range(n)
    )
    out.append(Condition(name="reference powers through the network equations", passed=powers,
                         detail="P_ref and Q_ref = S of E^r e^(j delta^r) through G + jB"))
    out.append(Condition(name="angle region", passed=theta_ok,
                         detail="0 < Theta < 180 deg" if network.theta_deg is not None
                         else "global bound (no region)"))
    return out


def required_obligations_hold(certificate: Certificate) -> Condition:
    """The certificate lists the obligations it relies on with the statuses grac proves."""
    stated = {o.id: o.status for o in certificate.obligations}
    ok = stated == REQUIRED_OBLIGATIONS
    return Condition(name="proof obligations", passed=ok,
                     detail=", ".join(f"{k}: {v}" for k, v in REQUIRED_OBLIGATIONS.items()))
