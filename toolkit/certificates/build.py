"""``certify``: compute a gain certificate for a case (solvers allowed here, never in verify).

The numbers are computed in floating point (power flow, closed forms, the SDP of the regional
bound, the simulation of a fault-on period). The case's data enter the certificate at their
floats' exact binary values (:func:`toolkit.verifier.numbers.exact_of`), the options a user typed
at their shortest decimals; every derived quantity (reference powers, bounds from the dual
multipliers, Lyapunov values, transient bounds) is then computed by the trusted base
(:mod:`toolkit.verifier`) from those exact numbers, and :func:`toolkit.verifier.core.finalise`
decides every condition exactly as ``grac verify`` will. The certificate says ``holds: true``
only when every condition passes.

:func:`certify` is three steps, which :mod:`toolkit.certificates.robust` shares across the
networks of a study: :func:`controller` (the options checked, the gains: nothing that depends
on the network), :func:`network_bounds` (a network's data sections and bounds C_i) and
:func:`assemble` (the fault-on simulation, every machine's section, finalised).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from fractions import Fraction

import numpy as np

from toolkit import __version__
from toolkit.bounds.exact_arithmetic import dyadic_down
from toolkit.bounds.problem import BoundProblem, bound_problem, check_emf_band, check_theta
from toolkit.cases.case import Case
from toolkit.cases.fingerprint import fingerprint
from toolkit.errors import InputError
from toolkit.gains.decay import decay_rate, optimal_decay, paper_rate
from toolkit.gains.region import (
    DEFAULT_K_MAX,
    GainProblem,
    gain_problem,
    lyapunov_matrix,
    q_prime_sym,
)
from toolkit.model.parameters import PARAMETERS_BY_NAME
from toolkit.network.operating_point import OperatingPoint, operating_point
from toolkit.verifier.claims import ASSUMPTIONS, CITABLE_STATUSES, REQUIRED_OBLIGATIONS
from toolkit.verifier.conditions import Context, rounded_reference_powers
from toolkit.verifier.core import finalise
from toolkit.verifier.exact import sqrt_up
from toolkit.verifier.formulas import lyapunov_value, transient_bounds
from toolkit.verifier.numbers import decimal_of, exact_of
from toolkit.verifier.schema import (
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
    WindowEvidence,
    WindowSide,
)
from toolkit.verifier.sprocedure import side_bound

__all__ = ["ASSUMPTIONS", "C_MAX_FACTOR", "CaseData", "CertifyOptions", "Controller",
           "NetworkBounds", "assemble", "c_hat_start_of", "c_max_of", "case_data", "case_info",
           "certify", "closed_form_range", "controller", "initial_state", "network_bounds",
           "proof_obligations", "with_rated_c_max"]

#: C_max = C_i times this factor, rounded up to three significant digits (the paper: any constant
#: greater than the bound)
C_MAX_FACTOR = 1.05


@dataclass(frozen=True)
class CertifyOptions:
    """What to certify: gains, uncertainty, region, band and the controller's constants.

    ``gains`` is ``(k1, k2)`` (pu/rad, pu s/rad, system base), each one number for every
    controlled machine or a sequence of one per controlled machine in case order (two
    sequences, not a sequence of pairs: with two machines the two forms would read alike);
    ``epsilon`` (rad) and ``beta`` (1/s) likewise one number or one per controlled machine.
    """

    scenario: str | None = None
    gains: tuple[float | Sequence[float], float | Sequence[float]] | None = None
    auto: bool = False
    d_range_pu: tuple[float, float] = (0.0, 0.0)
    theta_deg: float | None = None
    emf_band: float | None = None
    k_max_pu: float = DEFAULT_K_MAX
    #: one number for every machine, one per controlled machine (case order), pu, or
    #: ``"rating"``: each machine's rating S_m / S_b (the authority a turbine has, pu)
    c_max: float | Sequence[float] | str | None = None
    epsilon: float | Sequence[float] | None = None
    beta: float | Sequence[float] | None = None
    c_hat0: float | str | None = None
    dp_hat0: float | None = None
    region_method: str = "window"
    #: ``(pm_min, pm_max_ratio)``: also certify a region for the loop with the P_m limits
    #: ``pm_min <= P_m <= pm_max_ratio P_m^d`` (pu, ratio; needs ``theta_deg``)
    pm_limits: tuple[float, float] | None = None
    #: the status grac proofs gives ``saturation-inside`` (the region cites it); looked up in
    #: the proof cache when None
    region_obligation: str | None = None


#: how a regional bound is computed: the window partition (exact in the limit, O(K N^2)) or the
#: SDP relaxation (O(N^6) for all machines; kept for comparison)
REGION_METHODS = ("window", "sdp")


def _dec(value: float) -> Fraction:
    """An option's value as the decimal the user typed (shortest round-trip decimal)."""
    if not math.isfinite(float(value)):
        raise InputError(f"cannot certify a non-finite number ({value})")
    return decimal_of(float(value))


def _exact(value: float) -> Fraction:
    """A computed float at its exact binary value."""
    if not math.isfinite(float(value)):
        raise InputError(f"cannot certify a non-finite number ({value})")
    return exact_of(float(value))


def _exacts(values: Sequence[float]) -> list[Fraction]:
    return [_exact(v) for v in values]


def _round_up_sig(value: float, digits: int = 3) -> float:
    """``value`` rounded up to ``digits`` significant digits, as the float of that decimal
    (``18.4``, not ``184 * 0.1 = 18.400000000000002``); ``10^-digits`` for ``value <= 0``."""
    if value <= 0:
        return 10.0 ** (-digits)
    exponent = math.floor(math.log10(value)) - digits + 1
    mantissa = math.ceil(value / 10.0**exponent)
    rounded = float(f"{mantissa}e{exponent}")
    return rounded if rounded >= value else float(f"{mantissa + 1}e{exponent}")


def _parameter(value: float | None, name: str) -> float:
    return float(PARAMETERS_BY_NAME[name].default if value is None else value)


def _per_machine(value: float | Sequence[float] | None, name: str, n: int,
                 what: str) -> np.ndarray:
    """One number (or the declared default when None) for every controlled machine, or one per
    controlled machine: ``n`` finite floats (one sentence otherwise)."""
    if value is None:
        values = np.full(n, _parameter(None, name))
    elif isinstance(value, int | float | np.floating | np.integer):
        values = np.full(n, float(value))
    else:
        try:
            values = np.array([float(v) for v in value], dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{what} must be one number or one per controlled machine "
                             f"({n}), got {value!r}") from None
        if values.shape != (n,):
            raise InputError(f"{what} must be one number or one per controlled machine "
                             f"({n}), got {values.size}")
    if not np.all(np.isfinite(values)):
        raise InputError(f"{what} must be finite (got {values.tolist()})")
    return values


def initial_state(op: OperatingPoint, scenario_name: str | None, k1: np.ndarray,
                  k2: np.ndarray, c_max: np.ndarray, epsilon: float | np.ndarray,
                  beta: float | np.ndarray, c_hat_start: np.ndarray, dp_hat_start: np.ndarray,
                  pm_limits: tuple[float, float] | None = None,
                  ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray, str]:
    """The post-fault initial state: equilibrium, or the end of a simulated fault-on period.

    The fault-on period is simulated without P_m limits, or with ``pm_limits = (pm_min,
    pm_max_ratio)`` with those limits (and the simulator's default adaptation rule under them).

    Returns ``(t0, x1, x2, C_hat, dP_hat, source)``: time (s), angle and speed errors (rad,
    rad/s) and adaptive states (pu) of every controlled machine at ``t0``, and a sentence.
    Deterministic: the same inputs give the same floats (``verify --case`` re-runs it).
    """
    dynamic = np.flatnonzero(op.case.dynamic)
    n = dynamic.size
    if scenario_name is None:
        return (0.0, np.zeros(n), np.zeros(n), np.asarray(c_hat_start, dtype=float).copy(),
                np.asarray(dp_hat_start, dtype=float).copy(),
                "the equilibrium: x(t0) = 0 (no disturbance), adaptive states at their "
                "initial values")
    from toolkit.simulation.integrate import simulate

    scenario = op.case.scenario(scenario_name)
    t0 = scenario.breakpoints[-1]
    if t0 <= 0:
        raise InputError(f"scenario {scenario.name!r} has no fault-on period to simulate")
    traj = simulate(
        op, scenario, control="adaptive", t_end=t0, dt=t0 / max(1, round(t0 / 0.01)),
        limits=pm_limits is not None, k1=k1, k2=k2, c_max=c_max, epsilon=epsilon, beta=beta,
        **({} if pm_limits is None else {"pm_min": pm_limits[0], "pm_max_ratio": pm_limits[1]}),
        c_hat0=np.asarray(c_hat_start, dtype=float), dp_hat0=np.asarray(dp_hat_start,
                                                                         dtype=float),
    )
    labels = [op.case.labels[k] for k in dynamic]  # "23", "23#2": the model's variable names
    delta = np.array([traj.states[f"delta_{b}"][-1] for b in labels])
    omega = np.array([traj.states[f"omega_{b}"][-1] for b in labels])
    c_hat = np.array([traj.states[f"c_hat_{b}"][-1] for b in labels])
    dp_hat = np.array([traj.states[f"dp_hat_{b}"][-1] for b in labels])
    x1 = op.delta0[dynamic] - delta
    x2 = -omega
    limits = ("no P_m limits" if pm_limits is None else
              f"P_m limits [{pm_limits[0]:g}, {pm_limits[1]:g} P_m^d]")
    source = (f"simulated: scenario {scenario.name} ({scenario.description}) with the adaptive "
              f"control and these constants, {limits}, state at clearing t0 = {t0:g} s")
    return float(t0), x1, x2, c_hat, dp_hat, source


@dataclass(frozen=True)
class CaseData:
    """What a certificate states about its case, computed from the case (no choices in it).

    Attributes
    ----------
    case : CaseInfo
        Name, fingerprint, buses, bases, damping (exact values of the case's floats).
    network : NetworkData
        The reduced network of the scenario, the reference state, the EMF box of the band and
        the reference powers (computed by the trusted base).
    machines : list of dict
        Per controlled machine: ``machine``, ``bus``, ``unit``, ``index``, ``mva_base``,
        ``H_s``, ``M``, ``D``, ``pm_d`` (exact).
    problem : BoundProblem
        The same network in floats, for the solvers.
    op : OperatingPoint
        The operating point.
    """

    case: CaseInfo
    network: NetworkData
    machines: list[dict]
    problem: BoundProblem
    op: OperatingPoint


def case_info(case: Case) -> CaseInfo:
    """The case section of a certificate: name, fingerprint, buses, bases, damping (exact)."""
    return CaseInfo(
        name=case.name, fingerprint=fingerprint(case), buses=list(case.buses),
        units=[m.unit for m in case.machines] if case.multi_unit else [],
        base_mva=_exact(case.base_mva), f_hz=_exact(case.f_hz),
        damping_pu=_exacts(case.damping_pu),
    )


def case_data(case: Case, scenario: str | None, band: Fraction,
              theta_deg: Fraction | None, *, op: OperatingPoint | None = None,
              info: CaseInfo | None = None) -> CaseData:
    """The data sections of a certificate for a case, a scenario, an EMF band and a region.

    Parameters
    ----------
    case : Case
        The case.
    scenario : str or None
        Post-fault network of this scenario, or the intact network.
    band : Fraction
        EMF band ``F``: free EMFs in ``[(1 - F) E^r, (1 + F) E^r]`` exactly.
    theta_deg : Fraction or None
        The angle region (degrees), or None for the global bound.
    op : OperatingPoint, optional
        The case's operating point, if already computed (``operating_point(case)``).
    info : CaseInfo, optional
        The case section, if already computed (:func:`case_info`).
    """
    op = op if op is not None else operating_point(case)
    problem = bound_problem(op, scenario=scenario, emf_band=float(band))
    sc = case.scenario(scenario) if scenario else None
    E_ref = _exacts(problem.E_ref)
    fixed = [bool(v) for v in problem.fixed]
    E_min = [e if f else (1 - band) * e for e, f in zip(E_ref, fixed, strict=True)]
    E_max = [e if f else (1 + band) * e for e, f in zip(E_ref, fixed, strict=True)]
    draft = NetworkData(
        state=sc.post_fault.description if sc else "intact",
        scenario=scenario,
        buses=list(problem.buses),
        units=[m.unit for m in case.machines] if case.multi_unit else [],
        G=[_exacts(row) for row in problem.G],
        B=[_exacts(row) for row in problem.B],
        E_ref=E_ref,
        delta_ref=_exacts(problem.delta_ref),
        E_min=E_min,
        E_max=E_max,
        fixed=fixed,
        emf_band=band,
        theta_deg=theta_deg,
        P_ref=[], Q_ref=[], P_ref_error=[],
    )
    P, Q, err = rounded_reference_powers(draft)
    network = draft.model_copy(update={"P_ref": P, "Q_ref": Q, "P_ref_error": err})
    info = info if info is not None else case_info(case)
    machines = []
    for index in np.flatnonzero(case.dynamic):
        index = int(index)
        record = case.machines[index]
        machines.append({
            "machine": record.machine, "bus": record.bus, "unit": record.unit, "index": index,
            "mva_base": _exact(record.mva_base), "H_s": _exact(case.H_system[index]),
            "M": _exact(case.M[index]), "D": _exact(case.D[index]),
            "pm_d": _exact(op.Pm0[index]),
        })
    return CaseData(info, network, machines, problem, op)


def proof_obligations(use_cache: bool = True) -> list[ObligationStatus]:
    """The statuses ``grac proofs`` gives the obligations a certificate relies on."""
    from toolkit.symbolic.cache import obligation_statuses

    statuses = obligation_statuses(list(REQUIRED_OBLIGATIONS), use_cache=use_cache)
    # an obligation that is not proved or corrected cannot be cited: it is left out, and the
    # certificate then fails its obligations condition
    return [ObligationStatus(id=key, status=statuses[key]) for key in REQUIRED_OBLIGATIONS
            if statuses.get(key) in CITABLE_STATUSES]


def _window_bounds(data: CaseData, context: Context, theta_deg: float) -> dict[int, Bound]:
    """Regional bounds by the window partition, verified by the trusted base on the file's data."""
    from toolkit.bounds.window import window_bounds

    network = data.network
    out: dict[int, Bound] = {}
    for result in window_bounds(data.problem, theta_deg, exact=context.window):
        i = result.index
        if result.upper is None or result.lower is None:
            raise InputError(f"the regional bound of bus {result.bus} could not be verified "
                             f"({result.reason}): no certificate is written for it")
        sides = []
        for bounds, bound, (E, delta), value in (
                (result.interval_upper, result.upper, result.upper_state, result.upper_value),
                (result.interval_lower, result.lower, result.lower_state, result.lower_value)):
            sides.append(WindowSide(
                interval_bounds=list(bounds), bound=bound, feasible_E=_exacts(E),
                feasible_delta=_exacts(delta), feasible_value=_exact(value)))
        up, lo = sides
        p_ref, error = network.P_ref[i], network.P_ref_error[i]
        C = max(up.bound - p_ref, p_ref - lo.bound) + error
        C_lower = max(up.feasible_value - p_ref, p_ref - lo.feasible_value)
        out[i] = Bound(C=C, evidence=WindowEvidence(
            method="window", breakpoints=list(result.breakpoints), upper=up, lower=lo,
            C_lower=C_lower))
    return out


def _regional_bounds(data: CaseData, context: Context,
                     theta_deg: float) -> dict[int, Bound]:
    """Regional bounds by the SDP, each side re-derived by the trusted base from its multipliers."""
    from toolkit.bounds.regional import regional_bounds

    network = data.network
    out: dict[int, Bound] = {}
    for result in regional_bounds(data.problem, theta_deg):
        i = int(result.index)
        sides = []
        for side in (result.upper, result.lower):
            if side.certificate is None:
                raise InputError(
                    f"the regional bound of bus {result.bus} could not be verified "
                    f"({side.reason}): no certificate is written for an unverified bound")
            multipliers = list(side.certificate.multipliers)
            ok, bound, reason = side_bound(context.region, i, multipliers,
                                           upper=side.side == "max")
            if not ok:
                raise InputError(
                    f"the regional bound of bus {result.bus} ({side.side} side) was not "
                    f"confirmed by the exact check ({reason}): no certificate is written")
            E, delta = _exacts(side.E), _exacts(side.delta)
            sides.append(SideEvidence(
                multipliers=multipliers, bound=bound, feasible_E=E, feasible_delta=delta,
                feasible_value=_exact(data.problem.electrical_power(side.E, side.delta)[i]),
            ))
        up, lo = sides
        p_ref, error = network.P_ref[i], network.P_ref_error[i]
        C = max(up.bound - p_ref, p_ref - lo.bound) + error
        C_lower = max(up.feasible_value - p_ref, p_ref - lo.feasible_value)
        out[i] = Bound(C=C, evidence=RegionalEvidence(method="sdp", upper=up, lower=lo,
                                                      C_lower=C_lower))
    return out


def closed_form_range(network: NetworkData, i: int) -> tuple[Fraction, Fraction]:
    """``(P_min_lower, P_max_upper)`` of ``P_ei`` over all angles and the EMF box (exact).

    The solver side's own computation (:func:`toolkit.symbolic.bounds.quadratic_extremum` on
    exact inputs, ``|Y_ij|`` rounded up with the trusted base's ``sqrt_up``); the trusted base
    recomputes it with its own formula and compares.
    """
    from toolkit.symbolic.bounds import quadratic_extremum

    G, B = network.G, network.B
    s_up = sum((network.E_max[j] * sqrt_up(G[i][j] ** 2 + B[i][j] ** 2)
                for j in range(len(G)) if j != i), Fraction(0))
    lo, hi = network.E_min[i], network.E_max[i]
    lower, _ = quadratic_extremum(G[i][i], -s_up, lo, hi, maximise=False)
    upper, _ = quadratic_extremum(G[i][i], s_up, lo, hi, maximise=True)
    return lower, upper


def _global_bounds(data: CaseData) -> dict[int, Bound]:
    network = data.network
    out: dict[int, Bound] = {}
    for m in data.machines:
        i = m["index"]
        lower, upper = closed_form_range(network, i)
        C = max(upper - network.P_ref[i], network.P_ref[i] - lower) + network.P_ref_error[i]
        out[i] = Bound(C=C, evidence=ExactEvidence(method="exact", P_min_lower=lower,
                                                   P_max_upper=upper))
    return out


@dataclass(frozen=True)
class Controller:
    """The network-independent part of a certificate: region, band, gains and constants.

    Attributes
    ----------
    band : Fraction
        The EMF band (as typed).
    theta : Fraction or None
        The angle region (degrees, as typed), or None.
    gains : GainProblem
        The machines' M, D and damping interval (:func:`toolkit.gains.region.gain_problem`).
    k1, k2 : numpy.ndarray
        Gains of the controlled machines, system base pu/rad and pu s/rad.
    epsilon, beta : numpy.ndarray
        The smoothing constants of the controlled machines, rad and 1/s.
    dp_hat0 : float
        The initial adaptive estimate of dP_m, pu.
    """

    band: Fraction
    theta: Fraction | None
    gains: GainProblem
    k1: np.ndarray
    k2: np.ndarray
    epsilon: np.ndarray
    beta: np.ndarray
    dp_hat0: float


def controller(case: Case, options: CertifyOptions) -> Controller:
    """Check the options and compute what does not depend on the network (auto gains too)."""
    band = check_emf_band(options.emf_band)
    if options.theta_deg is not None:
        check_theta(options.theta_deg)
    if options.gains is not None and options.auto:
        raise InputError("give either gains or auto, not both")
    if options.region_method not in REGION_METHODS:
        raise InputError(f"the regional bound method must be one of {', '.join(REGION_METHODS)} "
                         f"(got {options.region_method!r})")
    if options.pm_limits is not None and options.theta_deg is None:
        raise InputError("a certified region for the P_m limits needs regional bounds: give a "
                         "region Theta")
    theta = None if options.theta_deg is None else _dec(options.theta_deg)
    gp = gain_problem(case, options.d_range_pu, options.k_max_pu)
    n = int(np.count_nonzero(case.dynamic))
    if options.auto:
        best = optimal_decay(gp.M, gp.D, gp.d_lo, gp.d_hi, gp.k1_max, gp.k2_max)
        k1, k2 = best.k1, best.k2
    elif options.gains is not None:
        if isinstance(options.gains, str) or len(options.gains) != 2:
            raise InputError(f"the gains are (k1, k2), each one number or one per controlled "
                             f"machine (got {options.gains!r})")
        k1 = _per_machine(options.gains[0], "k1", n, "k1")
        k2 = _per_machine(options.gains[1], "k2", n, "k2")
    else:
        k1 = np.full(n, _parameter(None, "k1"))
        k2 = np.full(n, _parameter(None, "k2"))
    epsilon = _per_machine(options.epsilon, "epsilon", n, "epsilon")
    beta = _per_machine(options.beta, "beta", n, "beta")
    for name, values in (("epsilon", epsilon), ("beta", beta)):
        bad = [v for v in values if not 1e-12 <= v <= 1e12]
        if bad:
            raise InputError(f"{name} must be between 1e-12 and 1e12 (got {bad[0]:g})")
    return Controller(_dec(band), theta, gp, np.asarray(k1, dtype=float),
                      np.asarray(k2, dtype=float), epsilon, beta,
                      _parameter(options.dp_hat0, "dp_hat0"))


@dataclass(frozen=True)
class NetworkBounds:
    """One network's data sections and the certified bound of every controlled machine.

    Attributes
    ----------
    data : CaseData
        The data sections (:func:`case_data`).
    bounds : dict of int to Bound
        By node index.
    C : numpy.ndarray
        The bounds C_i in case order of the controlled machines, as floats (pu).
    """

    data: CaseData
    bounds: dict[int, Bound]
    C: np.ndarray


def network_bounds(case: Case, options: CertifyOptions, ctl: Controller,
                   scenario: str | None, *, op: OperatingPoint | None = None,
                   info: CaseInfo | None = None) -> NetworkBounds:
    """The data sections of a scenario's network and its bounds C_i (the certificate's own).

    ``op`` and ``info`` as for :func:`case_data` (shared by the networks of one study).
    """
    data = case_data(case, scenario, ctl.band, ctl.theta, op=op, info=info)
    if options.theta_deg is None:
        bounds = _global_bounds(data)
    else:
        context = Context(_draft(case, data, options, [], []))
        if options.region_method == "window":
            bounds = _window_bounds(data, context, options.theta_deg)
        else:
            bounds = _regional_bounds(data, context, options.theta_deg)
    C = np.array([float(bounds[m["index"]].C) for m in data.machines])
    return NetworkBounds(data, bounds, C)


def with_rated_c_max(case: Case, options: CertifyOptions) -> CertifyOptions:
    """``options`` with ``c_max = "rating"`` replaced by each controlled machine's rating
    ``S_m / S_b`` (pu of the system base); other options unchanged."""
    if not isinstance(options.c_max, str):
        return options
    if options.c_max != "rating":
        raise InputError(f"C_max must be a number, one per machine or 'rating' "
                         f"(got {options.c_max!r})")
    ratings = tuple(float(case.machines[k].mva_base) / float(case.base_mva)
                    for k in np.flatnonzero(case.dynamic))
    return replace(options, c_max=ratings)


def c_max_of(options: CertifyOptions, C: np.ndarray) -> np.ndarray:
    """C_max per controlled machine: the option (a number or one per machine) or 1.05 C rounded.

    ``C`` is the bound of each machine (for a robust certificate the largest over the
    networks); the default is ``C_MAX_FACTOR C`` rounded up to three significant digits.
    """
    n = len(C)
    if options.c_max is None:
        return np.array([_round_up_sig(C_MAX_FACTOR * c) for c in C])
    if isinstance(options.c_max, int | float):
        values = np.full(n, float(options.c_max))
    else:
        values = np.array([float(v) for v in options.c_max])
        if values.shape != (n,):
            raise InputError(f"C_max must be one number or one per controlled machine ({n}), "
                             f"got {values.size}")
    if not np.all(np.isfinite(values)):
        raise InputError("C_max must be finite")
    return values


def c_hat_start_of(options: CertifyOptions, C: np.ndarray) -> np.ndarray:
    """C_hat before the disturbance: the option, or with ``"bound"`` the bound ``C`` itself."""
    if options.c_hat0 == "bound":
        return np.asarray(C, dtype=float).copy()
    if isinstance(options.c_hat0, str):
        raise InputError(f"C_hat(t0) must be a number or 'bound' (got {options.c_hat0!r})")
    return np.full(len(C), _parameter(options.c_hat0, "c_hat0"))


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
        controller constants (``c_max`` one number or one per controlled machine in case order;
        ``c_hat0 = "bound"`` starts each C_hat at its certified C_i),
        ``region_method`` (``window``, the default, or ``sdp``).
        Defaults: the controller's declared defaults and a global bound.
    obligations : list of ObligationStatus, optional
        Statuses of the proof obligations; taken from the proof cache (or run) when omitted.

    Returns
    -------
    Certificate
        With ``holds`` and, per machine, every condition and its outcome.
    """
    options = with_rated_c_max(case, options or CertifyOptions())
    ctl = controller(case, options)
    nb = network_bounds(case, options, ctl, options.scenario)
    return assemble(case, options, ctl, nb, c_max_of(options, nb.C),
                    c_hat_start_of(options, nb.C),
                    obligations if obligations is not None else proof_obligations())


def assemble(case: Case, options: CertifyOptions, ctl: Controller, nb: NetworkBounds,
             c_max: np.ndarray, c_hat_start: np.ndarray,
             obligations: list[ObligationStatus]) -> Certificate:
    """The certificate of one network from its bounds and the controller (then finalised).

    The initial state is simulated through the fault-on period of ``options.scenario`` (the
    network of ``nb`` must be that scenario's).
    """
    data, bounds = nb.data, nb.bounds
    network = data.network
    gp, k1, k2, epsilon, beta = ctl.gains, ctl.k1, ctl.k2, ctl.epsilon, ctl.beta
    n = len(data.machines)
    dp_hat_start = np.full(n, ctl.dp_hat0)
    t0, x1, x2, c_hat, dp_hat, source = initial_state(
        data.op, options.scenario, k1, k2, c_max, epsilon, beta, c_hat_start, dp_hat_start,
        options.pm_limits)

    machines: list[MachineCertificate] = []
    for slot, m in enumerate(data.machines):
        index = m["index"]
        k1q, k2q = _dec(k1[slot]), _dec(k2[slot])
        M, D = m["M"], m["D"]
        d_lo, d_hi = _exact(gp.d_lo[slot]), _exact(gp.d_hi[slot])
        P = lyapunov_matrix(k1q, k2q, M, D)
        Q_lo, Q_hi = q_prime_sym(k1q, k2q, d_lo, M, D), q_prime_sym(k1q, k2q, d_hi, M, D)
        alpha_float = float(decay_rate(float(k1q), float(k2q), float(M), float(D),
                                       float(d_lo), float(d_hi)))
        alpha = (dyadic_down(alpha_float * (1 - 1e-9), 60) if math.isfinite(alpha_float)
                 and alpha_float > 0 else Fraction(0))
        paper = float(paper_rate(float(k1q), float(k2q), float(M), float(D), 0.0, 0.0))
        p_ref, error = network.P_ref[index], network.P_ref_error[index]
        dP_m = p_ref - m["pm_d"]
        bound = bounds[index]
        cmax, eps, bet = _dec(c_max[slot]), _dec(epsilon[slot]), _dec(beta[slot])
        xa, xb = _exact(x1[slot]), _exact(x2[slot])
        ch0, dp0 = _exact(c_hat[slot]), _exact(dp_hat[slot])
        start_c, start_dp = _exact(c_hat_start[slot]), _exact(dp_hat_start[slot])
        if options.scenario is None:
            ch0, dp0 = start_c, start_dp
        V0 = lyapunov_value(P, xa, xb, ch0, bound.C, dp0, dP_m, error)
        V_bound = V0 + eps * cmax / bet
        positive = P[0][0] > 0 and P[0][0] * P[1][1] - P[0][1] ** 2 > 0
        x1_max, x2_max, pm_dev = (transient_bounds(P, k1q, k2q, V_bound, cmax, abs(dP_m) + error)
                                  if positive else (Fraction(0),) * 3)
        transient = Transient(
            source=source, C_hat_start=start_c, dP_hat_start=start_dp, t0=_exact(t0),
            x1_0=xa, x2_0=xb, C_hat0=ch0, dP_hat0=dp0, V0=V0, V_bound=V_bound,
            x1_max=x1_max, x2_max=x2_max, pm_deviation_max=pm_dev,
        )
        machines.append(MachineCertificate(
            machine=m["machine"], bus=m["bus"], unit=m["unit"], index=index, mva_base=m["mva_base"],
            H_s=m["H_s"], M=M, D=D, M_over_D=M / D, k1=k1q, k2=k2q,
            d_range_pu=[_dec(options.d_range_pu[0]), _dec(options.d_range_pu[1])],
            d_lo=d_lo, d_hi=d_hi, epsilon=eps, beta=bet, pm_d=m["pm_d"], P_ref=p_ref,
            dP_m=dP_m, bound=bound, C_max=cmax, P=P, Q_lo=Q_lo, Q_hi=Q_hi,
            v1_dissipation_rate=alpha, paper_rate=_exact(paper), transient=transient,
            conditions=[], holds=False,
        ))
    certificate = finalise(_draft(case, data, options, machines, obligations))
    if options.pm_limits is None:
        return certificate
    from toolkit.certificates.region import PmLimits, region_obligation_status, with_region

    status = options.region_obligation or region_obligation_status()
    return with_region(certificate, PmLimits(*options.pm_limits), status)


def _draft(case: Case, data: CaseData, options: CertifyOptions,
           machines: list[MachineCertificate],
           obligations: list[ObligationStatus]) -> Certificate:
    from toolkit.network.plausibility import plausibility_warnings

    return Certificate(
        schema_name=SCHEMA_NAME, version=SCHEMA_VERSION, toolkit_version=__version__,
        case=data.case, network=data.network, options=_options_text(options),
        assumptions=list(ASSUMPTIONS), obligations=obligations, machines=machines,
        regional=None, region=None, holds=False, failures=[],
        warnings=plausibility_warnings(data.op),
    )


def _options_text(options: CertifyOptions) -> Options:
    per_machine = options.gains is not None and any(
        not isinstance(g, int | float | np.floating | np.integer) for g in options.gains)
    gains = "auto (maximising the V_1 dissipation rate)" if options.auto else (
        ("given per machine" if per_machine else "given") if options.gains is not None
        else "controller defaults")
    return Options(
        gains=gains,
        k_max_pu=f"{options.k_max_pu:g}",
        scenario=options.scenario or "",
        c_max="given" if options.c_max is not None else f"{C_MAX_FACTOR:g} x C_i, 3 digits up",
    )
