"""The design problem: objective and constraints over the design scenarios, with gradients.

The optimiser's variables are ``x = log(value)`` of the free (parameter, group) pairs of a
:class:`~toolkit.design.variables.DesignSpace`. For every ``x``:

- each design scenario is simulated with the *design model*: the paper's law with the P_m limits
  (clipped to ``[pm_min, pm_max_ratio P_m0]``) and without the anti-windup rule
  (:class:`~toolkit.design.objectives.ScenarioRun`), which gives the effort, the swing and what
  the limits clip;
- for the ``cct`` objective each design scenario is also simulated with its fault held for
  ``stress_duration`` s, which gives the *stressed swing*;
- the objective is ``w_E E / E_ref + w_S S / S_ref + w_C T / T_ref`` with ``E`` the total effort,
  ``S`` the smooth largest swing and ``T`` the smooth largest stressed swing over the scenarios,
  each divided by its value for the controller's default constants (so that the terms and the
  trade-off weight are comparable); ``effort``, ``swing`` and ``cct`` take one term each, a
  trade-off weight ``w`` takes ``(1 - w) E / E_ref + w T / T_ref`` (the Pareto sweep);
- the constraints, ``c(x) >= 0``: every machine's admissible-region margin at both ends of the
  damping range (:mod:`toolkit.design.constraints`) and, with ``max_excess``, on every design
  scenario what the limits clip (the quadrature ``pm_excess`` ``q``, pu^2 s) at most
  ``max_excess``, as ``log(2 m / (m + q)) >= 0`` (well scaled whatever ``q``). The bounds of
  ``x`` carry ``C_max > C_i`` and ``C_max <= F x rating``.

**The P_m limits.** The applied P_m stays within its limits because they clip it, in the loop a
machine has and in the design model alike: the constraint "P_m within its limits" holds by
construction, and what is optimised is the effort and the swings *of the saturated loop*. The
limits' clipping is Lipschitz and its kinks are crossed transversally, so the CVODES
sensitivities of the design model are the derivatives of its trajectories. The anti-windup rule
of the applied loop is left out of the design model: it switches, and its held-switch derivative
is meaningless where the solution slides along a limit (:mod:`toolkit.simulation.sensitivity`).
The two loops differ only while the demand is saturated in the direction adaptation would
deepen; on ne39's d1 and d2 the effort of the default constants is 8.86 and 7.73 pu^2 s in the
applied loop against 8.88 and 7.87 in the design model (10 s). The honest evaluation
(:mod:`toolkit.design.evaluate`) reports both loops. Without the limits (the theorem's loop) the
same constants ask for 17.1 and 9.45 pu^2 s, and no gains keep machine 10's demand on d1 below its
limit: its post-fault desired point needs 1.143 P_m0 (docs/certified-clearing.md).

**Why a stressed swing for cct.** A critical clearing time is the end of a bisection, not a
differentiable function of the gains. The stressed swing is: the closer a fault held for
``stress_duration`` s brings two machines to separating, the shorter the clearing time that
separates them. The CCT itself is what the evaluation reports, computed by
:class:`~toolkit.simulation.clearing.ClearingTimeSearch` for the applied loop.

Cost of one evaluation: a nominal run per scenario (and per stressed scenario); of one gradient:
one adjoint call per run with one direction per functional (objective part, clipping), about
1 + c' n_directions runs, independent of the number of variables (5N per-machine values).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from toolkit.cases.case import Case
from toolkit.design.constraints import CertificateNeeds, admissible_margins, certificate_needs
from toolkit.design.objectives import RHO_SWING, Functional, ScenarioRun, ks
from toolkit.design.scenarios import design_contingency, stressed
from toolkit.design.variables import DEFAULT_BOX, UNITS, VARIABLES, DesignSpace, group_labels
from toolkit.errors import InputError
from toolkit.model.parameters import PARAMETERS_BY_NAME
from toolkit.network.operating_point import OperatingPoint
from toolkit.simulation.integrate import SimulationFailed

__all__ = ["OBJECTIVES", "DesignOptions", "DesignProblem", "Evaluation",
           "check_options", "default_values"]

OBJECTIVES = ("effort", "swing", "cct")
"""The objectives of ``grac design``."""
FAILED_OBJECTIVE = 1e6
"""Objective reported for a point whose simulation fails (the optimiser backs off from it)."""


@dataclass(frozen=True)
class DesignOptions:
    """What to design and how (see the module docstring).

    Attributes
    ----------
    objective : str
        ``effort``, ``swing`` or ``cct``.
    cct_weight : float or None
        A trade-off weight ``w`` in [0, 1]: the objective ``(1 - w) E / E_ref + w T / T_ref``
        (effort against the stressed swing, the Pareto sweep); None for ``objective`` alone.
    box : mapping of str to (float, float)
        Bounds of ``k1``, ``k2``, ``epsilon``, ``beta`` (and ``c_max``) overriding
        :data:`~toolkit.design.variables.DEFAULT_BOX` (equal bounds fix a value).
    groups : str
        ``each``, ``all`` or groups of buses (:func:`~toolkit.design.variables.group_labels`).
    c_max_fraction : float or None
        The authority ``F``: ``C_max <= F x rating``.
    d_range_pu : (float, float)
        The unknown damping deviation, pu on each machine's own base.
    theta_deg : float or None
        An angle region for the regional bound ``C_i(Theta)`` (the certificate then also checks
        its regional self-consistency).
    t_end, dt : float
        Horizon and sample step of the design runs, s.
    stress_duration : float
        How long the stressed faults of ``cct`` last, s.
    rtol : float
        CVODES relative tolerance of the optimisation's runs.
    atol : float or None
        Their absolute tolerance (rad, rad/s, pu; ``rtol`` when None).
    starts : int
        Starting points of the multi-start.
    screen_iterations, iterations : int
        SLSQP iterations from every start, then from the best one.
    seed : int
        Seed of the random starting points.
    pm_min, pm_max_ratio : float
        The P_m limits (pu; ratio to P_m0) of the design model and of the applied loop.
    max_excess : float or None
        With a number, what the limits clip on every design scenario (``pm_excess``, pu^2 s)
        at most this much (0 would ask the limits never to act: unreachable on ne39's d1).
    """

    objective: str = "effort"
    cct_weight: float | None = None
    box: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    groups: str = "each"
    c_max_fraction: float | None = None
    d_range_pu: tuple[float, float] = (0.0, 0.0)
    theta_deg: float | None = None
    t_end: float = 10.0
    dt: float = 0.01
    stress_duration: float = 0.5
    rtol: float = 1e-6
    atol: float | None = None
    starts: int = 4
    screen_iterations: int = 4
    iterations: int = 40
    seed: int = 0
    pm_min: float = 0.0
    pm_max_ratio: float = 1.05
    max_excess: float | None = None


def check_options(options: DesignOptions) -> None:
    """Raise :class:`InputError` (one sentence) for options that mean nothing."""
    if options.objective not in OBJECTIVES:
        raise InputError(f"unknown objective {options.objective!r} (known: "
                         f"{', '.join(OBJECTIVES)})")
    if options.cct_weight is not None and not (0.0 <= options.cct_weight <= 1.0):
        raise InputError(f"the trade-off weight must lie in [0, 1] (got {options.cct_weight})")
    for name, value in (("t_end", options.t_end), ("dt", options.dt),
                        ("stress_duration", options.stress_duration), ("rtol", options.rtol),
                        ("atol", options.rtol if options.atol is None else options.atol)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise InputError(f"the design's {name} must be a finite number > 0 (got {value!r})")
    if options.c_max_fraction is not None and not (math.isfinite(options.c_max_fraction)
                                                   and options.c_max_fraction > 0):
        raise InputError(f"the C_max fraction of the rating must be a finite number > 0 "
                         f"(got {options.c_max_fraction})")
    for name in ("starts", "iterations"):
        if int(getattr(options, name)) < 1:
            raise InputError(f"the design needs at least one of {name} "
                             f"(got {getattr(options, name)})")
    if int(options.screen_iterations) < 0:
        raise InputError(f"screen_iterations must be >= 0 (got {options.screen_iterations})")
    unknown = set(options.box) - set(VARIABLES)
    if unknown:
        raise InputError(f"the gain box has an unknown variable {sorted(unknown)[0]!r} (known: "
                         f"{', '.join(VARIABLES)})")
    if not (math.isfinite(options.pm_max_ratio) and options.pm_max_ratio > 1):
        raise InputError(f"pm_max_ratio must be a finite number > 1 (got {options.pm_max_ratio})")
    if not (math.isfinite(options.pm_min) and options.pm_min >= 0):
        raise InputError(f"pm_min must be a finite number >= 0 pu (got {options.pm_min})")
    if options.max_excess is not None and not (math.isfinite(options.max_excess)
                                               and options.max_excess > 0):
        raise InputError(f"the largest clipped excess must be a finite number > 0 pu^2 s "
                         f"(got {options.max_excess})")


def default_values(n: int, c_max: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The controller's declared defaults per machine (``c_max`` replaced when given)."""
    out = {name: np.full(n, float(PARAMETERS_BY_NAME[name].default)) for name in VARIABLES}
    if c_max is not None:
        out["c_max"] = np.asarray(c_max, dtype=float).copy()
    return out


@dataclass(frozen=True)
class Evaluation:
    """The objective and the constraints at one point, with what they were computed from.

    Attributes
    ----------
    x : numpy.ndarray
        The point.
    values : dict of str to numpy.ndarray
        The designed values per machine.
    objective : float
        The objective (dimensionless).
    constraints : numpy.ndarray
        ``c(x)``; every entry ``>= 0`` at a feasible point (module docstring).
    effort, swing, excess : list of float
        Per design scenario, the effort (pu^2 s), the exact largest swing (rad) and what the
        limits clip (``pm_excess``, pu^2 s).
    stressed_swing : list of float
        Per stressed scenario, the exact largest swing (rad).
    failed : str or None
        Why a simulation failed at this point (then the numbers are placeholders).
    """

    x: np.ndarray
    values: dict[str, np.ndarray]
    objective: float
    constraints: np.ndarray
    effort: list[float]
    swing: list[float]
    excess: list[float]
    stressed_swing: list[float]
    failed: str | None = None
    _functionals: tuple = field(default=(), repr=False, compare=False)

    @property
    def feasible(self) -> bool:
        """Every constraint satisfied (and the runs completed)."""
        return self.failed is None and bool(np.all(self.constraints >= -1e-9))


class DesignProblem:
    """The objective and constraints of a design, their gradients, and the runs behind them.

    Parameters
    ----------
    case : Case
        The case.
    op : OperatingPoint
        Its operating point.
    scenarios : sequence of str
        The design scenarios.
    options : DesignOptions
        What to design.
    needs : CertificateNeeds, optional
        The certificate's needs, if already computed (:func:`~toolkit.design.constraints
        .certificate_needs` with the same scenarios, damping range and region).
    """

    def __init__(self, case: Case, op: OperatingPoint, scenarios: Sequence[str],
                 options: DesignOptions, needs: CertificateNeeds | None = None,
                 reference: DesignProblem | None = None) -> None:
        check_options(options)
        self.case, self.op, self.options = case, op, options
        self.scenarios = tuple(scenarios)
        self.needs = needs or certificate_needs(case, self.scenarios, options.d_range_pu,
                                                options.theta_deg)
        n = self.needs.buses.size
        self.n = n
        bounds: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for name in ("k1", "k2", "epsilon", "beta"):
            lo, hi = options.box.get(name, DEFAULT_BOX[name])
            bounds[name] = (np.full(n, float(lo)), np.full(n, float(hi)))
        box_cmax = options.box.get("c_max")
        c_lo, c_hi, self.certifiable = self.needs.c_max_bounds(
            options.c_max_fraction, None if box_cmax is None else box_cmax[1])
        if box_cmax is not None:
            c_lo = np.maximum(c_lo, box_cmax[0]) if self.certifiable else c_lo
            c_hi = np.maximum(np.minimum(c_hi, box_cmax[1]), c_lo)
        bounds["c_max"] = (c_lo, c_hi)
        self.space = DesignSpace.build(self.needs.buses, group_labels(self.needs.buses,
                                                                      options.groups), bounds)
        if options.cct_weight is not None:
            w = float(options.cct_weight)
            self.weights = (1.0 - w, 0.0, w)
        else:
            self.weights = {"effort": (1.0, 0.0, 0.0), "swing": (0.0, 1.0, 0.0),
                            "cct": (0.0, 0.0, 1.0)}[options.objective]
        self.contingencies = [design_contingency(case, s) for s in self.scenarios]
        fixed = {"pm_min": options.pm_min, "pm_max_ratio": options.pm_max_ratio}
        atol = options.rtol if options.atol is None else options.atol
        self.nominal = [ScenarioRun(op, case.scenario(name), limits=True, t_end=options.t_end,
                                    dt=options.dt, rtol=options.rtol, atol=atol,
                                    **fixed) for name in self.scenarios]
        self.stressed = []
        if self.weights[2] > 0:
            for c in self.contingencies:
                if c.fault_at + options.stress_duration >= options.t_end:
                    raise InputError(f"the stressed fault ({options.stress_duration:g} s from "
                                     f"{c.fault_at:g} s) must end before the horizon "
                                     f"({options.t_end:g} s)")
                self.stressed.append(ScenarioRun(
                    op, stressed(c, options.stress_duration).scenario, limits=True,
                    t_end=options.t_end, dt=options.dt, rtol=options.rtol, atol=atol,
                    **fixed))
        self._cache: dict[bytes, Evaluation] = {}
        self._grad_cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self.evaluations = 0
        self.gradients = 0
        self.failures = 0
        self.start = self.space.clip(default_values(n, c_lo))
        """The controller's defaults moved into the bounds (``C_max`` at its lower bound)."""
        if reference is not None:
            self.references = reference.references
        else:
            self.references = (1.0, 1.0, 1.0)
            first = self.evaluate(self.space.pack(self.start))
            if first.failed is not None:
                raise InputError(f"the design runs fail for the controller's default constants "
                                 f"({first.failed})")
            E, S, T = self._terms(first)
            self.references = (max(E, 1e-12), max(S, 1e-12), max(T, 1e-12))
            self._cache.clear()

    # --- evaluation ------------------------------------------------------------------------

    def _terms(self, ev: Evaluation) -> tuple[float, float, float]:
        f = ev._functionals
        E = sum(e.value for e in f[0])
        S = ks(np.array([s.value for s in f[1]]), RHO_SWING)[0] if f[1] else 0.0
        T = ks(np.array([t.value for t in f[3]]), RHO_SWING)[0] if f[3] else 0.0
        return E, S, T

    def evaluate(self, x: np.ndarray) -> Evaluation:
        """The objective and the constraints at ``x`` (cached per point)."""
        x = np.asarray(x, dtype=float)
        key = x.tobytes()
        if key in self._cache:
            return self._cache[key]
        ev = self.evaluate_values(self.space.unpack(x), x)
        self._cache[key] = ev
        return ev

    def evaluate_values(self, values: Mapping[str, np.ndarray],
                        x: np.ndarray | None = None) -> Evaluation:
        """The objective and the constraints for per-machine values (not cached; ``x`` only
        labels the result)."""
        self.evaluations += 1
        values = {name: np.asarray(values[name], dtype=float).copy() for name in VARIABLES}
        x = self.space.pack(values) if x is None else np.asarray(x, dtype=float)
        m_adm, _ = admissible_margins(values, self.needs)
        limited = self.options.max_excess is not None
        try:
            efforts, swings, stress, excess = [], [], [], []
            for run in self.nominal:
                traj = run.run(values)
                efforts.append(run.effort(traj))
                swings.append(run.swing(traj))
                excess.append(run.excess(traj))
            for run in self.stressed:
                stress.append(run.swing(run.run(values)))
        except SimulationFailed as error:
            self.failures += 1
            ns = len(self.nominal)
            ev = Evaluation(x.copy(), values, FAILED_OBJECTIVE,
                            np.concatenate([np.full(ns if limited else 0, -1.0), m_adm]),
                            [math.nan] * ns, [math.nan] * ns, [math.nan] * ns,
                            [math.nan] * len(self.stressed), str(error))
            return ev
        functionals = (efforts, swings, excess, stress)
        draft = Evaluation(x.copy(), values, 0.0, np.zeros(0), [], [], [], [], None,
                           functionals)
        E, S, T = self._terms(draft)
        wE, wS, wT = self.weights
        rE, rS, rT = self.references
        objective = wE * E / rE + wS * S / rS + wT * T / rT
        tol = self.options.max_excess
        clipped = [math.log(2 * tol / (tol + e.value)) for e in excess] if limited else []
        constraints = np.concatenate([clipped, m_adm])
        ev = Evaluation(x.copy(), values, float(objective), constraints,
                        [e.exact for e in efforts], [s.exact for s in swings],
                        [e.value for e in excess], [t.exact for t in stress], None,
                        functionals)
        return ev

    def gradient(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(d objective / dx, d constraints / dx)`` at ``x`` (cached per point).

        One adjoint call per run: the objective's part (and with ``max_excess`` the clipping) as
        the directions of each nominal run, the objective's part of each stressed run.
        """
        x = np.asarray(x, dtype=float)
        key = x.tobytes()
        if key in self._grad_cache:
            return self._grad_cache[key]
        ev = self.evaluate(x)
        space = self.space
        if ev.failed is not None:
            out = (np.zeros(space.size), np.zeros((ev.constraints.size, space.size)))
            self._grad_cache[key] = out
            return out
        self.gradients += 1
        efforts, swings, excess, stress = ev._functionals
        wE, wS, wT = self.weights
        rE, rS, rT = self.references
        sigma_s = ks(np.array([s.value for s in swings]), RHO_SWING)[1] if swings else []
        sigma_t = ks(np.array([t.value for t in stress]), RHO_SWING)[1] if stress else []
        values = ev.values
        d_obj = {name: np.zeros(self.n) for name in VARIABLES}
        d_demand = []
        limited = self.options.max_excess is not None
        try:
            for k, run in enumerate(self.nominal):
                a, b = wE / rE, wS / rS * float(sigma_s[k])
                part = Functional(0.0, 0.0, a * efforts[k].W + b * swings[k].W,
                                  a * efforts[k].Q + b * swings[k].Q)
                if not limited:
                    (g_obj,) = run.gradient(values, [part])
                else:
                    g_obj, g_exc = run.gradient(values, [part, excess[k]])
                    # d/dq log(2 m / (m + q)) = -1 / (m + q)
                    d_demand.append({name: -g / (self.options.max_excess + excess[k].value)
                                     for name, g in g_exc.items()})
                for name in VARIABLES:
                    d_obj[name] += g_obj[name]
            for k, run in enumerate(self.stressed):
                c = wT / rT * float(sigma_t[k])
                (g,) = run.gradient(values, [Functional(0.0, 0.0, c * stress[k].W,
                                                         c * stress[k].Q)])
                for name in VARIABLES:
                    d_obj[name] += g[name]
        except SimulationFailed:
            self.failures += 1
            out = (np.zeros(space.size), np.zeros((ev.constraints.size, space.size)))
            self._grad_cache[key] = out
            return out
        grad = space.chain(d_obj, values)
        rows = [space.chain(g, values) for g in d_demand]
        _, jac_adm = admissible_margins(values, self.needs)
        for r in range(2 * self.n):
            rows.append(space.chain({name: jac_adm[name][r] for name in VARIABLES}, values))
        jac = np.array(rows) if rows else np.zeros((0, space.size))
        out = (grad, jac)
        self._grad_cache[key] = out
        return out

    def describe(self) -> str:
        """The problem in one line."""
        wE, wS, wT = self.weights
        parts = [f"{w:g} x {name}" for w, name in ((wE, "effort"), (wS, "swing"),
                                                     (wT, "stressed swing")) if w]
        return (f"minimise {' + '.join(parts)} (each over its default-constants value) on "
                f"{', '.join(self.scenarios)}; {self.space.size} variables "
                f"({', '.join(f'{k} [{UNITS[k]}]' for k in VARIABLES)}, groups "
                f"{self.options.groups}); "
                + (f"{len(self.nominal)} clipping and " if self.options.max_excess else "")
                + f"{2 * self.n} admissible-region constraints")
