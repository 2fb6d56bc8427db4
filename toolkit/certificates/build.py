"""``certify``: compute a gain certificate for a case (solvers allowed here, never in verify).

The numbers are computed in floating point (power flow, closed forms, the SDP of the regional
bound, the simulation of a fault-on period), written as exact decimals, and every derived
quantity and condition is then recomputed from those decimals by :mod:`toolkit.certificates.checks`,
exactly as a verifier will do. The certificate says ``holds: true`` only when every condition
passes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from toolkit import __version__
from toolkit.bounds.exact_arithmetic import dyadic_down
from toolkit.bounds.problem import bound_problem, check_emf_band, check_theta
from toolkit.bounds.regional import regional_bounds
from toolkit.cases.case import Case
from toolkit.cases.fingerprint import fingerprint
from toolkit.certificates.checks import (
    REQUIRED_OBLIGATIONS,
    exact_power_range,
    inverse_2x2,
    machine_conditions,
    network_conditions,
    required_obligations_hold,
)
from toolkit.certificates.numbers import decimal_of, sqrt_up
from toolkit.certificates.regional import regional_section
from toolkit.certificates.schema import (
    SCHEMA_NAME,
    SCHEMA_VERSION,
    Bound,
    CaseInfo,
    Certificate,
    ExactEvidence,
    MachineCertificate,
    NetworkData,
    ObligationStatus,
    Options,
    RegionalEvidence,
    SideEvidence,
    Transient,
)
from toolkit.errors import InputError
from toolkit.gains.decay import decay_rate, optimal_decay, paper_rate
from toolkit.gains.region import DEFAULT_K_MAX, gain_problem, lyapunov_matrix, q_prime_sym
from toolkit.model.parameters import PARAMETERS_BY_NAME
from toolkit.network.operating_point import OperatingPoint, operating_point

#: C_max = C_i times this factor, rounded up to three significant digits (the paper: any constant
#: greater than the bound)
C_MAX_FACTOR = 1.05

ASSUMPTIONS = (
    "Classical machine model of the paper (eqn 1): constant EMF magnitude behind x'_d, or an EMF "
    "anywhere in the stated band; no governor, exciter, saturation or mechanical power limits "
    "(limits break the theorem's control law).",
    "Loads are constant admittances; the network is the reduced network stated here (intact, or "
    "the post-fault network of the scenario) and does not change after t0.",
    "The controller of Theorem 1 as corrected by grac proofs: dC_hat/dt = |s_i| projected at "
    "C_max, d(dP_hat)/dt = s_i, g_i = +s_i / (|s_i| + epsilon e^(-beta (t - t0))), "
    "s_i = x1 + (M_i/D_i) x2.",
    "The plant damping is D_i + d_i with d_i anywhere in [d_lo, d_hi]; M_i and the ratio M_i/D_i "
    "used by the controller are exact.",
    "The desired point is the reference state (E^r, delta^r) of the network section; the "
    "mismatch dP_m = P_ei^r - P_m^d is the constant the adaptive law estimates.",
    "A regional bound C_i holds only while |delta_ij - delta_ij^r| <= Theta for every pair; the "
    "certificate is then valid only if it is self-consistent (section regional).",
    "Numbers are exact decimals or rationals; statements about the float data of the network are "
    "exact for that data.",
)


@dataclass(frozen=True)
class CertifyOptions:
    """What to certify: gains, uncertainty, region, band and the controller's constants."""

    scenario: str | None = None
    gains: tuple[float, float] | None = None
    auto: bool = False
    d_range_pu: tuple[float, float] = (0.0, 0.0)
    theta_deg: float | None = None
    emf_band: float | None = None
    k_max_pu: float = DEFAULT_K_MAX
    c_max: float | None = None
    epsilon: float | None = None
    beta: float | None = None
    c_hat0: float | str | None = None
    dp_hat0: float | None = None


def _dec(value: float) -> Fraction:
    if not math.isfinite(float(value)):
        raise InputError(f"cannot certify a non-finite number ({value})")
    return decimal_of(float(value))


def _decs(values: Sequence[float]) -> list[Fraction]:
    return [_dec(v) for v in values]


def _round_up_sig(value: float, digits: int = 3) -> float:
    if value <= 0:
        return 10.0 ** (-digits)
    exponent = math.floor(math.log10(value)) - digits + 1
    return math.ceil(value / 10.0**exponent) * 10.0**exponent


def _parameter(value: float | None, name: str) -> float:
    return float(PARAMETERS_BY_NAME[name].default if value is None else value)


def _initial_state(op: OperatingPoint, options: CertifyOptions, k1: np.ndarray,
                   k2: np.ndarray, c_max: np.ndarray, epsilon: float, beta: float,
                   c_hat0: np.ndarray, dp_hat0: float) -> tuple[float, np.ndarray, np.ndarray,
                                                                np.ndarray, np.ndarray, str]:
    """The post-fault initial state: equilibrium, or the end of a simulated fault-on period."""
    dynamic = np.flatnonzero(op.case.dynamic)
    n = dynamic.size
    if options.scenario is None:
        return (0.0, np.zeros(n), np.zeros(n), np.asarray(c_hat0, dtype=float),
                np.full(n, dp_hat0),
                "the equilibrium: x(t0) = 0 (no disturbance), adaptive states at their "
                "initial values")
    from toolkit.simulation.integrate import simulate

    scenario = op.case.scenario(options.scenario)
    t0 = scenario.breakpoints[-1]
    if t0 <= 0:
        raise InputError(f"scenario {scenario.name!r} has no fault-on period to simulate")
    traj = simulate(
        op, scenario, control="adaptive", t_end=t0, dt=t0 / max(1, round(t0 / 0.01)),
        limits=False, k1=k1, k2=k2, c_max=c_max, epsilon=epsilon, beta=beta, c_hat0=c_hat0,
        dp_hat0=dp_hat0,
    )
    buses = [op.case.buses[k] for k in dynamic]
    delta = np.array([traj.states[f"delta_{b}"][-1] for b in buses])
    omega = np.array([traj.states[f"omega_{b}"][-1] for b in buses])
    c_hat = np.array([traj.states[f"c_hat_{b}"][-1] for b in buses])
    dp_hat = np.array([traj.states[f"dp_hat_{b}"][-1] for b in buses])
    x1 = op.delta0[dynamic] - delta
    x2 = -omega
    source = (f"simulated: scenario {scenario.name} ({scenario.description}) with the adaptive "
              f"control and these constants, no P_m limits, state at clearing t0 = {t0:g} s")
    return float(t0), x1, x2, c_hat, dp_hat, source


def _network_section(problem, op: OperatingPoint, options: CertifyOptions,
                     band: float) -> NetworkData:  # noqa: ANN001 - BoundProblem
    scenario = op.case.scenario(options.scenario) if options.scenario else None
    P, Q = (problem.electrical_power(problem.E_ref, problem.delta_ref),
            _reactive(problem))
    return NetworkData(
        state=scenario.post_fault.description if scenario else "intact",
        scenario=options.scenario,
        buses=list(problem.buses),
        G=[_decs(row) for row in problem.G],
        B=[_decs(row) for row in problem.B],
        E_ref=_decs(problem.E_ref),
        delta_ref=_decs(problem.delta_ref),
        E_min=_decs(problem.E_min),
        E_max=_decs(problem.E_max),
        fixed=[bool(v) for v in problem.fixed],
        emf_band=_dec(band),
        theta_deg=None if options.theta_deg is None else _dec(options.theta_deg),
        P_ref=_decs(P),
        Q_ref=_decs(Q),
    )


def _reactive(problem) -> np.ndarray:  # noqa: ANN001 - BoundProblem
    phasor = problem.E_ref * np.exp(1j * problem.delta_ref)
    return np.imag(phasor * np.conj(problem.Y @ phasor))


def _obligations() -> list[ObligationStatus]:
    from toolkit.symbolic.runner import all_obligations

    wanted = set(REQUIRED_OBLIGATIONS)
    results = [ob.run() for ob in all_obligations() if ob.id in wanted]
    return [ObligationStatus(id=r.id, status=str(r.status.value)) for r in results]


def certify(case: Case, options: CertifyOptions | None = None,
            obligations: list[ObligationStatus] | None = None) -> Certificate:
    """Compute a certificate for a case.

    Parameters
    ----------
    case : Case
        The case (its damping is the nominal D of the controller).
    options : CertifyOptions
        Gains (``gains`` system base pu/rad and pu s/rad, or ``auto``), damping uncertainty
        (``d_range_pu``, pu on each machine's own base), region (``theta_deg``), EMF band,
        controller constants (``c_hat0 = "bound"`` starts each C_hat at its certified C_i).
        Defaults: the controller's declared defaults and a global bound.
    obligations : list of ObligationStatus, optional
        Statuses of the proof obligations; run now when omitted (about a second).

    Returns
    -------
    Certificate
        With ``holds`` and, per machine, every condition and its outcome.
    """
    options = options or CertifyOptions()
    band = check_emf_band(options.emf_band)
    if options.theta_deg is not None:
        check_theta(options.theta_deg)
    if options.gains is not None and options.auto:
        raise InputError("give either --gains or --auto, not both")
    op = operating_point(case)
    problem = bound_problem(op, scenario=options.scenario, emf_band=band)
    gp = gain_problem(case, options.d_range_pu, options.k_max_pu)
    dynamic = np.flatnonzero(case.dynamic)
    n = dynamic.size
    if options.auto:
        best = optimal_decay(gp.M, gp.D, gp.d_lo, gp.d_hi, gp.k1_max, gp.k2_max)
        k1, k2 = best.k1, best.k2
    elif options.gains is not None:
        k1, k2 = np.full(n, float(options.gains[0])), np.full(n, float(options.gains[1]))
    else:
        k1 = np.full(n, _parameter(None, "k1"))
        k2 = np.full(n, _parameter(None, "k2"))
    epsilon = _parameter(options.epsilon, "epsilon")
    beta = _parameter(options.beta, "beta")
    dp_hat0 = _parameter(options.dp_hat0, "dp_hat0")
    network = _network_section(problem, op, options, band)

    # bounds C_i on the network's decimal data: exact closed form, or the regional SDP
    regional = None
    if options.theta_deg is not None:
        regional = {r.index: r for r in regional_bounds(problem, options.theta_deg)}
    bounds: dict[int, Bound] = {}
    for index in dynamic:
        index = int(index)
        p_ref = network.P_ref[index]
        if regional is None:
            lower, upper = exact_power_range(network, index)
            C = max(upper - p_ref, p_ref - lower)
            bounds[index] = Bound(C=C, evidence=ExactEvidence(
                method="exact", P_min_lower=lower, P_max_upper=upper))
            continue
        result = regional[index]
        sides = []
        for side in (result.upper, result.lower):
            if side.certificate is None:
                raise InputError(
                    f"the regional bound of bus {result.bus} could not be verified "
                    f"({side.reason}): no certificate is written for an unverified bound"
                )
            value = side.certificate.bound if side.side == "max" else -side.certificate.bound
            sides.append(SideEvidence(
                multipliers=list(side.certificate.multipliers), bound=value,
                feasible_E=_decs(side.E), feasible_delta=_decs(side.delta),
                feasible_value=_dec(problem.electrical_power(side.E, side.delta)[index]),
            ))
        up, lo = sides
        C = max(up.bound - p_ref, p_ref - lo.bound)
        C_lower = max(up.feasible_value - p_ref, p_ref - lo.feasible_value)
        bounds[index] = Bound(C=C, evidence=RegionalEvidence(
            method="sdp", upper=up, lower=lo, C_lower=C_lower))
    C_float = np.array([float(bounds[int(i)].C) for i in dynamic])
    if options.c_max is not None:
        c_max = np.full(n, float(options.c_max))
    else:
        c_max = np.array([_round_up_sig(C_MAX_FACTOR * c) for c in C_float])
    if options.c_hat0 == "bound":
        c_hat0 = C_float.copy()
    elif isinstance(options.c_hat0, str):
        raise InputError(f"--c-hat0 must be a number or 'bound' (got {options.c_hat0!r})")
    else:
        c_hat0 = np.full(n, _parameter(options.c_hat0, "c_hat0"))
    t0, x1, x2, c_hat, dp_hat, source = _initial_state(
        op, options, k1, k2, c_max, epsilon, beta, c_hat0, dp_hat0)

    machines: list[MachineCertificate] = []
    for slot, index in enumerate(dynamic):
        index = int(index)
        record = case.machines[index]
        k1q, k2q = _dec(k1[slot]), _dec(k2[slot])
        M, D = _dec(case.M[index]), _dec(case.D[index])
        d_lo, d_hi = _dec(gp.d_lo[slot]), _dec(gp.d_hi[slot])
        P = lyapunov_matrix(k1q, k2q, M, D)
        Q_lo, Q_hi = q_prime_sym(k1q, k2q, d_lo, M, D), q_prime_sym(k1q, k2q, d_hi, M, D)
        alpha_float = float(decay_rate(float(k1q), float(k2q), float(M), float(D),
                                       float(d_lo), float(d_hi)))
        alpha = (dyadic_down(alpha_float * (1 - 1e-9), 60) if math.isfinite(alpha_float)
                 and alpha_float > 0 else Fraction(0))
        paper = float(paper_rate(float(k1q), float(k2q), float(M), float(D), 0.0, 0.0))
        pm_d = _dec(op.Pm0[index])
        p_ref = network.P_ref[index]
        dP_m = p_ref - pm_d
        bound = bounds[index]
        cmax = _dec(c_max[slot])
        eps, bet = _dec(epsilon), _dec(beta)
        xa, xb = _dec(x1[slot]), _dec(x2[slot])
        ch0, dp0 = _dec(c_hat[slot]), _dec(dp_hat[slot])
        quad = xa * (P[0][0] * xa + P[0][1] * xb) + xb * (P[1][0] * xa + P[1][1] * xb)
        V0 = quad / 2 + (ch0 - bound.C) ** 2 / 2 + (dp0 - dP_m) ** 2 / 2
        V_bound = V0 + eps * cmax / bet if bet != 0 else V0
        positive = P[0][0] > 0 and P[0][0] * P[1][1] - P[0][1] ** 2 > 0
        if positive:
            Pinv = inverse_2x2(P)
            kPk = (k1q * (Pinv[0][0] * k1q + Pinv[0][1] * k2q)
                   + k2q * (Pinv[1][0] * k1q + Pinv[1][1] * k2q))
            x1_max = sqrt_up(2 * V_bound * Pinv[0][0])
            x2_max = sqrt_up(2 * V_bound * Pinv[1][1])
            pm_dev = sqrt_up(2 * V_bound * (kPk + 1)) + cmax + abs(dP_m)
        else:
            x1_max = x2_max = pm_dev = Fraction(0)
        transient = Transient(
            source=source, t0=_dec(t0), x1_0=xa, x2_0=xb, C_hat0=ch0, dP_hat0=dp0, V0=V0,
            V_bound=V_bound, x1_max=x1_max, x2_max=x2_max, pm_deviation_max=pm_dev,
        )
        draft = MachineCertificate(
            machine=record.machine, bus=record.bus, index=index,
            mva_base=_dec(record.mva_base), H_s=_dec(case.H_system[index]), M=M, D=D,
            M_over_D=M / D, k1=k1q, k2=k2q,
            d_range_pu=[_dec(options.d_range_pu[0]), _dec(options.d_range_pu[1])],
            d_lo=d_lo, d_hi=d_hi, epsilon=eps, beta=bet, pm_d=pm_d, P_ref=p_ref, dP_m=dP_m,
            bound=bound, C_max=cmax, P=P, Q_lo=Q_lo, Q_hi=Q_hi, decay_rate=alpha,
            decay_rate_paper=_dec(paper), transient=transient, conditions=[], holds=False,
        )
        machines.append(draft)
    draft = Certificate(
        schema_name=SCHEMA_NAME, version=SCHEMA_VERSION, toolkit_version=__version__,
        case=CaseInfo(
            name=case.name, fingerprint=fingerprint(case), buses=list(case.buses),
            base_mva=_dec(case.base_mva),
            f_hz=_dec(case.f_hz), damping_pu=_decs(case.damping_pu),
        ),
        network=network,
        options=_options_text(options),
        assumptions=list(ASSUMPTIONS),
        obligations=obligations if obligations is not None else _obligations(),
        machines=machines, regional=None, holds=False, failures=[],
    )
    return finalise(draft)


def finalise(draft: Certificate) -> Certificate:
    """Recompute every condition, the regional section, ``holds`` and ``failures``."""
    cache: dict = {}
    machines = []
    for machine in draft.machines:
        conditions = machine_conditions(draft, machine, cache)
        machines.append(machine.model_copy(update={
            "conditions": conditions, "holds": all(c.passed for c in conditions)}))
    draft = draft.model_copy(update={"machines": machines})
    regional = regional_section(draft)
    failures = failure_lines(draft.model_copy(update={"regional": regional}))
    return draft.model_copy(update={
        "regional": regional, "holds": not failures, "failures": failures})


def failure_lines(certificate: Certificate) -> list[str]:
    """One line per failed condition (machine by bus, then the whole-certificate checks)."""
    lines = [f"network: {c.name}: {c.detail}" for c in network_conditions(certificate)
             if not c.passed]
    obligations = required_obligations_hold(certificate)
    if not obligations.passed:
        lines.append(f"obligations: {obligations.name} differ from {obligations.detail}")
    for machine in certificate.machines:
        lines.extend(f"bus {machine.bus}: {c.name}: {c.detail}"
                     for c in machine.conditions if not c.passed)
    if certificate.regional is not None and not certificate.regional.self_consistent:
        lines.append(
            "regional: the certified angle excursions leave the region the bounds assume "
            f"(max |x1_i| + |x1_j| = {float(certificate.regional.max_pair_excursion):.4g} rad, "
            f"Theta = {float(certificate.regional.theta_deg):g} deg)"
        )
    return lines


def _options_text(options: CertifyOptions) -> Options:
    gains = "auto (decay-optimal)" if options.auto else (
        "given" if options.gains is not None else "controller defaults")
    return Options(
        gains=gains,
        k_max_pu=f"{options.k_max_pu:g}",
        scenario=options.scenario or "",
        c_max="given" if options.c_max is not None else f"{C_MAX_FACTOR:g} x C_i, 3 digits up",
    )
