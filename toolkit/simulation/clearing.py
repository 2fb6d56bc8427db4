"""Critical clearing times by bisection with one integrator built once and reused.

:class:`ClearingTimeSearch` is built once per operating point, control, machine model and
controller parameters, then answers :meth:`~ClearingTimeSearch.search` for any number of
contingencies: the critical fault duration by bisection on the clearing time, every bisection
step a run of the same integrator with other numbers.

The integrator (:class:`RescaledIntegrator`; for switching right-hand sides
:class:`~toolkit.simulation.fixed_step.FixedStepIntegrator`, below) is the model's DAE on a
rescaled time
``tau in [0, 1]`` with two extra parameters, the start ``t0`` (s) and the length ``T`` (s) of the
interval: ``t = t0 + T tau``, ``dx/dtau = T ode(t0 + T tau, x, z, p)``, the algebraic equations
unchanged and the quadratures scaled by ``T``. Its output grid, ``K`` points ``tau_k = k / K``,
is fixed when it is built, so one casadi integrator (CVODES for the classical model, IDAS for
the two-axis model, the tolerances and linear solver of
:class:`~toolkit.simulation.integrate.Simulator`) integrates any interval ``[t0, t0 + T]`` of any
network state (its parameters, :meth:`~toolkit.model.closed_loop.ClosedLoop.parameters`) in one
call. The outputs do not constrain the solver's steps (it interpolates), so ``K`` costs little.

Stability criterion (multi-swing, as :func:`~toolkit.simulation.metrics.critical_clearing_time`
has always used): a clearing time is stable iff no two machines are ever more than 180 degrees
(pi rad) apart within ``t_end``, checked on the samples of the fault-on and post-fault segments
(spacing at most ``sample_dt``, both ends of every segment included); a failed integration
counts as unstable. The bisection: ``lo = fault_at + tol / 4``, ``hi = fault_at + max_duration``;
if ``hi`` is stable the answer is ``hi``; if ``lo`` is not, ``fault_at``; else halve ``[lo, hi]``
while ``hi - lo > tol`` and answer ``lo``.

The samples are not the old method's (a :class:`Simulator` per step on a fixed 0.02 s grid
from t = 0): each segment has its own, from its start, at most ``sample_dt`` apart, and the
clearing instant is one. A clearing time whose largest separation touches pi between samples
can therefore be judged differently, which moves the answer by at most one bisection step
(``tol``); on the ne39 line faults of ``benchmarks/clearing.py`` the two agree exactly.

Cost: building takes O(size of the model's expressions) once (about 20 ms for ne39; casadi
builds the integrator's Jacobians on the first run). Every run costs O(steps x cost of a
step) and nothing else: the pre-fault segment is integrated once per fault time (cached), the
network parameters once per network state (cached by the closed loop), and the post-fault
segment in chunks (1 s, then 2 s, then 4 s) that stop at the first sample beyond pi: an
unstable run, about half of a bisection, usually ends within a second of the clearing. A search
takes ``2 + ceil(log2((max_duration - tol / 4) / tol))`` runs (11 at the defaults), or 1 when
even the longest fault is stable. Measured on ne39 (10 machines, 10 s runs,
``benchmarks/clearing.py``): about 4 ms per run uncontrolled, 24 ms with the adaptive control
without anti-windup (CVODES); ``jit`` halves the cost of a step for about 1 s of build, which
breaks even at about 70 contingencies per engine.

Switching right-hand sides. The adaptive laws with anti-windup and the limits on (the default of
:func:`~toolkit.model.closed_loop.closed_loop`) switch on the saturation boundary, where CVODES
stalls: for them the engine integrates with :class:`~toolkit.simulation.fixed_step
.FixedStepIntegrator` instead, with steps of exactly ``step`` (1 ms by default, the step of
:class:`~toolkit.simulation.integrate.Simulator`) from the start of every segment, the last one
shortened to end on the segment's end, of explicit RK4 (:data:`ENGINE_FIXED_SCHEME`;
``fixed_scheme="ros2"`` or ``"auto"`` for the linearly implicit, L-stable ROS2 that
``Simulator`` takes). The steps therefore do not depend on a segment's length nor on how the
engine cuts it into calls: moving the clearing time moves only the last step of the fault-on
segment and the start of the post-fault grid. The separation is checked after every step (so
``step <= sample_dt``). ``Simulator`` spreads equal steps of at most ``step`` over each segment
instead: the two agree to the order of the scheme where the right-hand side is smooth, and the
critical clearing times agree within one bisection step on the ne39 line faults of the tests.
Why RK4 here: late in long runs the smoothing layer of the adaptive law narrows until explicit
1 ms steps go unstable on it (``docs/simulation.md``), which moves the mechanical powers, not
the separations the engine decides on: the critical clearing times with RK4 at 1 ms are those
with ROS2 at 1 ms and with RK4 at 0.125 ms on the ne39 line faults below 1 s and on d1 of the
two-axis model, one bisection step from RK4 at 0.125 ms on its d2 (``benchmarks/fixed_step.py``),
and RK4 costs about 0.6 times ROS2. Cost: O(steps) per run, ``(t_end - fault_at) / step`` steps
for a stable one: measured on the ne39 line faults (``benchmarks/clearing.py``), 139 ms per run
and 164 ms per search with RK4 against 35 and 29 ms for the same control without anti-windup
(CVODES), and 263 and 254 ms with ROS2 steps (two evaluations of the right-hand side, one of its
Jacobian and two sparse solves each); with ``jit`` the build (about 1.5 s) pays after about 13
contingencies.

The primitive controller's ``sign(s)`` is refused (:class:`~toolkit.errors.InputError`):
:func:`~toolkit.simulation.metrics.critical_clearing_time` runs it through ``Simulator`` with the
same bisection (:func:`bisect_clearing`).

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.cases.contingency import Contingency
>>> from toolkit.network import operating_point
>>> op = operating_point(load_case("smib"))
>>> engine = ClearingTimeSearch(op, control="none", t_end=3.0, tol=5e-3)
>>> result = engine.search(Contingency(fault_bus=1, trip=None, fault_at=0.1, clear_at=0.2))
>>> 0.1 < result.cct_s < 0.5, result.limiting_bus
(True, 1)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.cases.contingency import Contingency
from toolkit.cases.scenario import (
    ClearFault,
    CloseBranch,
    Fault,
    NetworkState,
    Scenario,
    TripBranch,
)
from toolkit.errors import InputError
from toolkit.model.closed_loop import ClosedLoop, closed_loop
from toolkit.network.operating_point import OperatingPoint
from toolkit.simulation.fixed_step import FixedStepIntegrator, Piece
from toolkit.simulation.integrate import (
    DEFAULT_ATOL,
    DEFAULT_FIXED_STEP,
    DEFAULT_RTOL,
    _Buffered,
    _discontinuous,
    _jit_directory,
    check_fixed_scheme,
    resolve_fixed_scheme,
)

__all__ = ["ClearingResult", "ClearingTimeSearch", "Disturbance", "FixedStepIntegrator",
           "Piece", "RescaledIntegrator", "bisect_clearing", "disturbance_of",
           "limiting_machine"]

ENGINE_FIXED_SCHEME = "rk4"
"""The engine's fixed-step scheme for switching loops (module docstring: the separations it
decides on are those of ROS2, at about 0.6 times the cost)."""
FIRST_CHUNK_S = 1.0
"""Length of the first post-fault chunk, s; each further chunk is twice as long (up to the
integrator's longest call)."""
LONGEST_CHUNK_S = 4.0
"""Longest call of the engine's integrator, s (its output grid has ``ceil(LONGEST_CHUNK_S /
sample_dt)`` points, so that samples are at most ``sample_dt`` apart)."""
PRIMITIVE_REFUSED = (
    "critical clearing times with the primitive controller are not supported by the clearing-time "
    "engine (its sign(s) chatters on s = 0 at the step rate); "
    "toolkit.simulation.metrics.critical_clearing_time runs it through Simulator")
"""The message of the :class:`InputError` for the primitive controller."""


class RescaledIntegrator:
    """One casadi integrator on ``tau in [0, 1]`` for any interval ``[t0, t0 + T]`` (s).

    Parameters
    ----------
    loop : ClosedLoop
        The closed loop (classical model: CVODES; with algebraic variables: IDAS).
    samples : int
        ``K``, the outputs per call at ``tau_k = k / K``, k = 1..K.
    rtol, atol : float
        CVODES/IDAS tolerances (those of :class:`~toolkit.simulation.integrate.Simulator`).
    quadratures : bool
        Integrate the model's quadratures (scaled by ``T``) as well. Off, the solver's error
        control does not see them (:class:`Simulator` has ``quad_err_con``), which saves steps
        where their integrands have kinks (the adaptive control's ``|P_m - P_m0|``).
    jit : bool
        Compile the DAE's functions to C (gcc; sources in a temporary folder).

    Raises
    ------
    InputError
        For the primitive controller, or the adaptive one with anti-windup and limits on (a
        switching right-hand side: :class:`FixedStepIntegrator` integrates it; module
        docstring).
    """

    def __init__(self, loop: ClosedLoop, samples: int = 50, rtol: float = DEFAULT_RTOL,
                 atol: float = DEFAULT_ATOL, quadratures: bool = True,
                 jit: bool = False) -> None:
        model = loop.model
        if model.control == "primitive":
            raise InputError(PRIMITIVE_REFUSED)
        if _discontinuous(loop):
            raise InputError("the rescaled variable-step engine does not integrate the adaptive "
                             "laws with anti-windup (their right-hand side switches on the "
                             "saturation boundary); FixedStepIntegrator integrates them")
        if not (isinstance(samples, int | np.integer) and samples >= 1):
            raise InputError(f"the number of output samples must be an integer >= 1 "
                             f"(got {samples})")
        self.loop = loop
        self.samples = int(samples)
        self.grid = np.arange(1, self.samples + 1) / self.samples
        self.algebraic = model.z.numel() > 0
        self.quadratures = quadratures
        tau, t0, length = ca.SX.sym("tau"), ca.SX.sym("t0"), ca.SX.sym("T")
        time = t0 + length * tau

        def rescale(expr: ca.SX) -> ca.SX:
            return ca.substitute(expr, model.t, time)

        dae = {"x": model.x, "p": ca.vertcat(model.p, t0, length), "t": tau,
               "ode": length * rescale(model.ode)}
        if quadratures:
            dae["quad"] = length * rescale(model.quad)
        if self.algebraic:
            dae["z"], dae["alg"] = model.z, rescale(model.alg)
        opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 200000,
                "linear_solver": "qr"}
        if quadratures:
            opts["quad_err_con"] = True
        opts.update(_jit_options(jit))
        with _jit_directory(jit):
            self.integrator = ca.integrator("rescaled", "idas" if self.algebraic else "cvodes",
                                            dae, 0.0, list(map(float, self.grid)), opts)
        names_in = ["x0", "z0", "p"] if self.algebraic else ["x0", "p"]
        names_out = ["xf"] + (["zf"] if self.algebraic else []) + (["qf"] if quadratures else [])
        self._call = _Buffered(self.integrator, names_in, names_out)
        self._p = np.zeros(model.p.numel() + 2)
        if self.algebraic:
            g = ca.Function("alg", [model.z, model.x, model.p], [model.alg])
            self._newton = ca.rootfinder("consistent", "newton", g,
                                         {"abstol": 1e-12, "error_on_fail": True})

    def consistent(self, x: np.ndarray, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Algebraic variables consistent with ``x`` under parameters ``p`` (Newton from ``z``;
        ``z`` itself for an ODE).

        Raises
        ------
        RuntimeError
            If Newton's method fails.
        """
        if not self.algebraic:
            return z
        return self._newton(z, x, p).full().ravel()

    def step(self, x: np.ndarray, z: np.ndarray, p: np.ndarray, t0: float,
             length: float) -> Piece:
        """Integrate ``[t0, t0 + length]`` (s) from ``(x, z)`` with the model's parameters ``p``.

        ``z`` must be consistent (:meth:`consistent`). One solver call: O(steps x cost of a
        step).

        Raises
        ------
        RuntimeError
            If the solver fails.
        """
        self._p[:-2] = p
        self._p[-2], self._p[-1] = t0, length
        outputs = self._call(x, z, self._p) if self.algebraic else self._call(x, self._p)
        xf = outputs[0].copy()
        zf = outputs[1].copy() if self.algebraic else np.zeros((0, self.samples))
        q = outputs[-1][:, -1].copy() if self.quadratures else np.zeros(0)
        return Piece(t0 + length * self.grid, xf, zf, q)

    def segment(self, x: np.ndarray, z: np.ndarray, p: np.ndarray, t0: float, t1: float,
                lengths: Callable[[int], float] | None = None) -> Iterator[Piece]:
        """Integrate ``[t0, t1]`` (s) in calls, yielding each call's samples as it ends.

        ``z`` is made consistent first. ``lengths(k)`` is the length of call k (s; the last call
        ends at ``t1``); by default every call is ``t1 - t0`` long (one call). Stop iterating to
        stop integrating.

        Raises
        ------
        RuntimeError
            If the solver or the consistent initialisation fails.
        """
        z = self.consistent(x, z, p)
        t, k = t0, 0
        while t1 - t > 1e-12 * max(1.0, abs(t1)):
            length = t1 - t if lengths is None else min(lengths(k), t1 - t)
            if t1 - (t + length) < 1e-9:  # no sliver of a call at the end
                length = t1 - t
            piece = self.step(x, z, p, t, length)
            yield piece
            x, z = piece.x[:, -1], piece.z[:, -1]
            t, k = t + length, k + 1
            if abs(t - t1) < 1e-12 * max(1.0, abs(t1)):
                t = t1


def _jit_options(jit: bool) -> dict:
    """casadi's jit options (as :class:`Simulator`'s): C sources in a temporary folder."""
    if not jit:
        return {}
    return {"jit": True, "compiler": "shell", "jit_temp_suffix": True, "jit_name": "grac_jit",
            "jit_options": {"flags": ["-O2"], "verbose": False}}


@dataclass(frozen=True)
class Disturbance:
    """A fault cleared at a time to be searched: what a clearing-time search needs.

    Attributes
    ----------
    fault_at : float
        Fault time, s.
    fault_on : NetworkState
        The network while the fault lasts.
    post_fault : NetworkState
        The network after the clearing (trips included).
    name : str
        For messages.
    """

    fault_at: float
    fault_on: NetworkState
    post_fault: NetworkState
    name: str = ""


def disturbance_of(disturbance: Contingency | Scenario) -> Disturbance:
    """The fault, fault-on network and post-fault network of a contingency or a scenario.

    A scenario must have one fault, its clearing, and any trips at the clearing time (they move
    with it, as :func:`~toolkit.simulation.events.with_clearing_time` moves them).

    Raises
    ------
    InputError
        Without a fault; for a scenario with more than one fault, no clearing, or a trip at
        another time than the clearing.
    """
    if isinstance(disturbance, Contingency):
        if disturbance.fault_bus is None:
            raise InputError(f"contingency {disturbance.name!r} has no fault: it has no "
                             "clearing time")
        scenario = disturbance.scenario
    else:
        scenario = disturbance
    faults = [e for e in scenario.events if isinstance(e, Fault)]
    if not faults:
        raise InputError(f"scenario {scenario.name!r} has no fault")
    if any(isinstance(e, CloseBranch) for e in scenario.events):
        raise InputError(f"scenario {scenario.name!r} recloses a branch: a clearing-time search "
                         "takes one fault, its clearing and trips at the clearing")
    if len(faults) > 1:
        raise InputError(f"scenario {scenario.name!r} has {len(faults)} faults: a clearing-time "
                         "search takes one fault")
    fault = faults[0]
    clears = [e for e in scenario.events if isinstance(e, ClearFault)]
    if not clears:
        raise InputError(f"scenario {scenario.name!r}: the fault is never cleared")
    clear_at = clears[0].at
    trips = [e for e in scenario.events if isinstance(e, TripBranch)]
    if any(trip.at != clear_at for trip in trips):
        raise InputError(f"scenario {scenario.name!r}: a clearing-time search moves the trips "
                         "with the clearing, and a trip is at another time than the clearing")
    return Disturbance(fault.at, scenario.state_at(fault.at), scenario.post_fault,
                       scenario.name)


@dataclass(frozen=True)
class ClearingResult:
    """The critical clearing of one contingency.

    Attributes
    ----------
    cct_s : float
        Critical fault duration, s: the largest stable clearing time found minus the fault time
        (``max_duration`` if even that is stable, 0 if even the shortest is unstable).
    clear_at_s : float
        The critical clearing time, absolute, s.
    limiting_bus : int or None
        Bus of the machine that loses synchronism first in the unstable run just above the
        critical clearing time: at its first sample with a separation beyond pi, the machine
        farthest from the inertia-weighted centre of angle. None if no run was unstable.
    stable_at_longest : bool
        Stable even when cleared after ``max_duration``.
    unstable_at_shortest : bool
        Unstable even when cleared after ``tol / 4``.
    runs : int
        Simulations of the search.
    """

    cct_s: float
    clear_at_s: float
    limiting_bus: int | None
    stable_at_longest: bool
    unstable_at_shortest: bool
    runs: int


def bisect_clearing(
    stable: Callable[[float], tuple[bool, int | None]],
    fault_at: float,
    max_duration: float,
    tol: float,
) -> ClearingResult:
    """The bisection on the clearing time, on any stability test.

    ``stable(clear_at)`` gives (stable, limiting bus or None) of a run cleared at ``clear_at``
    (s). ``lo = fault_at + tol / 4``, ``hi = fault_at + max_duration``; if ``hi`` is stable the
    answer is ``hi``, if ``lo`` is not ``fault_at``; else halve while ``hi - lo > tol`` (or until
    ``lo`` and ``hi`` are adjacent floats, for a ``tol`` below their spacing).
    """
    runs = 0
    lo, hi = fault_at + tol / 4, fault_at + max_duration

    def run(clear_at: float) -> tuple[bool, int | None]:
        nonlocal runs
        runs += 1
        return stable(clear_at)

    ok, bus = run(hi)
    if ok:
        return ClearingResult(max_duration, hi, None, True, False, runs)
    ok, low_bus = run(lo)
    if not ok:
        return ClearingResult(0.0, fault_at, low_bus, False, True, runs)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:  # adjacent floats: a tolerance below their spacing ends here
            break
        ok, mid_bus = run(mid)
        if ok:
            lo = mid
        else:
            hi, bus = mid, mid_bus
    return ClearingResult(lo - fault_at, lo, bus, False, False, runs)


def limiting_machine(delta: np.ndarray, inertia: np.ndarray) -> int:
    """Index of the machine farthest from the inertia-weighted centre of angle.

    Parameters
    ----------
    delta : numpy.ndarray
        Angles of every machine, rad (n,).
    inertia : numpy.ndarray
        Inertias M (n,), ``inf`` for an infinite bus (then the centre is its angle).
    """
    infinite = ~np.isfinite(inertia)
    if infinite.any():
        centre = float(delta[np.flatnonzero(infinite)[0]])
    else:
        centre = float(np.dot(inertia, delta) / inertia.sum())
    distance = np.abs(delta - centre)
    return int(np.argmax(np.where(np.isfinite(distance), distance, np.inf)))


class ClearingTimeSearch:
    """Critical clearing times of any contingency of one operating point, engine built once.

    Parameters
    ----------
    op : OperatingPoint
        The pre-fault operating point.
    control : str
        ``none``, ``adaptive`` or ``stabiliser`` (not ``primitive``: module docstring).
    model : str
        ``classical`` (CVODES) or ``two-axis`` (IDAS).
    t_end : float
        Horizon of each run, s.
    max_duration : float
        Longest fault duration searched, s.
    tol : float
        Bisection tolerance, s.
    sample_dt : float
        Largest spacing of the samples on which the separation is checked, s.
    rtol, atol : float
        Integrator tolerances.
    jit : bool
        Compile the model to C (about 1 s more to build; see the benchmark
        ``benchmarks/clearing.py`` for whether it pays).
    step : float
        The fixed step of :class:`FixedStepIntegrator`, s, for the loops whose right-hand side
        switches (the adaptive control with anti-windup and limits on, the default); at most
        ``sample_dt`` (the separation is checked after every step).
    fixed_scheme : str
        The scheme of :class:`FixedStepIntegrator`: ``rk4`` (explicit, order 4: the default,
        :data:`ENGINE_FIXED_SCHEME`), ``ros2`` (linearly implicit, L-stable, order 2) or ``auto``
        (``ros2``, as :class:`~toolkit.simulation.integrate.Simulator`).
    loop : ClosedLoop, optional
        A closed loop already built (then ``control``, ``model`` and ``parameters`` are
        ignored).
    **parameters
        Controller parameters for :func:`~toolkit.model.closed_loop.closed_loop` (``k1``,
        ``k2``, ``epsilon``, ``beta``, ``c_max``, ``limits``, ``anti_windup``, ...).

    Raises
    ------
    InputError
        For the primitive controller, times that are not positive, a fixed step longer
        than ``sample_dt``, or an unknown fixed-step scheme.
    """

    def __init__(
        self,
        op: OperatingPoint,
        control: str = "none",
        model: str = "classical",
        t_end: float = 10.0,
        max_duration: float = 1.0,
        tol: float = 2e-3,
        sample_dt: float = 0.02,
        *,
        rtol: float = DEFAULT_RTOL,
        atol: float = DEFAULT_ATOL,
        jit: bool = False,
        step: float = DEFAULT_FIXED_STEP,
        fixed_scheme: str = ENGINE_FIXED_SCHEME,
        loop: ClosedLoop | None = None,
        **parameters: float | np.ndarray,
    ) -> None:
        for name, value in (("t_end", t_end), ("max_duration", max_duration), ("tol", tol),
                            ("sample_dt", sample_dt), ("step", step)):
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{name} must be a positive number of seconds (got {value})")
        if control == "primitive" or (loop is not None and loop.model.control == "primitive"):
            raise InputError(PRIMITIVE_REFUSED)
        check_fixed_scheme(fixed_scheme)
        self.loop = loop if loop is not None else closed_loop(op, model=model, control=control,
                                                              **parameters)
        self.op = self.loop.op
        self.fixed_scheme = resolve_fixed_scheme(fixed_scheme, self.loop)
        """The scheme of the fixed steps (``auto`` resolved; used when :attr:`fixed`)."""
        self.t_end, self.max_duration = float(t_end), float(max_duration)
        self.tol, self.sample_dt = float(tol), float(sample_dt)
        self.longest = max(LONGEST_CHUNK_S, self.max_duration)
        self.fixed = _discontinuous(self.loop)
        """Whether the engine integrates with :class:`FixedStepIntegrator` (a switching
        right-hand side), else :class:`RescaledIntegrator`."""
        if self.fixed:
            if step > self.sample_dt:
                raise InputError(f"the fixed step ({step:g} s) must not exceed sample_dt "
                                 f"({self.sample_dt:g} s): the separation is checked after "
                                 "every step")
            self.integrator: RescaledIntegrator | FixedStepIntegrator = FixedStepIntegrator(
                self.loop, step, quadratures=False, jit=jit, scheme=self.fixed_scheme)
        else:
            samples = int(math.ceil(self.longest / self.sample_dt - 1e-9))
            self.integrator = RescaledIntegrator(self.loop, samples, rtol, atol,
                                                 quadratures=False, jit=jit)
        model_ = self.loop.model
        self._delta = model_.x_blocks["delta"]
        self._dynamic = np.asarray(self.op.case.dynamic, dtype=bool)
        self._all_dynamic = bool(self._dynamic.all())
        self._inertia = np.asarray(self.op.case.M, dtype=float)
        self._buses = tuple(self.op.case.buses)
        self._prefault: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self.runs = 0

    def search(self, contingency: Contingency | Scenario) -> ClearingResult:
        """The critical clearing of a contingency (its fault time kept, its clearing searched).

        Parameters
        ----------
        contingency : Contingency or Scenario
            The fault and its clearing (with any trips, which move with the clearing); a
            scenario as :func:`disturbance_of` takes it.

        Raises
        ------
        InputError
            Without a fault (e.g. a trip-only contingency), a fault at or after ``t_end``, or a
            network the model cannot take (e.g. a trip that splits it into islands).
        """
        dist = disturbance_of(contingency)
        if dist.fault_at >= self.t_end:
            raise InputError(f"the fault at {dist.fault_at:g} s is not before the end of the "
                             f"runs at {self.t_end:g} s")
        for state in (dist.fault_on, dist.post_fault):  # an islanding trip fails here, at once
            self.loop.network_values(state)
        return bisect_clearing(lambda clear_at: self.stable(dist, clear_at), dist.fault_at,
                               self.max_duration, self.tol)

    def stable(self, disturbance: Disturbance, clear_at: float) -> tuple[bool, int | None]:
        """Whether the disturbance cleared at ``clear_at`` (s) is stable, and if not the bus of
        the machine that loses synchronism first (None if the integration failed before any
        separation beyond pi and no machine stood out)."""
        self.runs += 1
        fault_at = disturbance.fault_at
        x = self.loop.x0
        try:
            x, z = self._before(fault_at)
            bus = self._unstable_at(np.column_stack([x]))
            if bus is not None:
                return False, bus
            loop = self.loop
            p_on = loop.parameters(disturbance.fault_on, 0.0)
            end = min(clear_at, self.t_end)
            for piece in self.integrator.segment(x, z, p_on, fault_at, end,
                                                 lambda _k: self.longest):
                bus = self._unstable_at(piece.x)
                if bus is not None:
                    return False, bus
                x, z = piece.x[:, -1], piece.z[:, -1]
            if clear_at < self.t_end:
                p_post = loop.parameters(disturbance.post_fault, clear_at)
                for piece in self.integrator.segment(x, z, p_post, clear_at, self.t_end,
                                                     self._chunk):
                    bus = self._unstable_at(piece.x)
                    if bus is not None:
                        return False, bus
                    x = piece.x[:, -1]
        except RuntimeError:
            return False, self._farthest(x)
        return True, None

    def _chunk(self, k: int) -> float:
        """Length of post-fault call k, s: 1, 2, 4, ... up to the integrator's longest."""
        return min(FIRST_CHUNK_S * 2.0 ** k, self.longest)

    def _before(self, fault_at: float) -> tuple[np.ndarray, np.ndarray]:
        """The state and algebraic variables at the fault time (intact network; cached)."""
        if fault_at not in self._prefault:
            loop = self.loop
            x, z = np.array(loop.x0, dtype=float), np.array(loop.z0, dtype=float)
            if fault_at > 0:
                for piece in self.integrator.segment(x, z, loop.p_base, 0.0, fault_at,
                                                     lambda _k: self.longest):
                    x, z = piece.x[:, -1], piece.z[:, -1]
            self._prefault[fault_at] = (x.copy(), z.copy())
        x, z = self._prefault[fault_at]
        return x.copy(), z.copy()

    def _angles(self, X: np.ndarray) -> np.ndarray:
        """Angles of every machine (n x S) from states (nx x S), rad."""
        delta = X[self._delta]
        if self._all_dynamic:
            return delta
        full = np.repeat(np.asarray(self.op.delta0, dtype=float)[:, None], X.shape[1], axis=1)
        full[self._dynamic] = delta
        return full

    def _unstable_at(self, X: np.ndarray) -> int | None:
        """The limiting bus at the first sample with a separation beyond pi (or not finite),
        None if there is none."""
        delta = self._angles(X)
        separation = delta.max(axis=0) - delta.min(axis=0)
        beyond = ~(separation <= math.pi)  # NaN counts as beyond
        if not beyond.any():
            return None
        k = int(np.argmax(beyond))
        return self._buses[limiting_machine(delta[:, k], self._inertia)]

    def _farthest(self, x: np.ndarray) -> int | None:
        """The machine farthest from the centre of angle at the last good state, if finite."""
        delta = self._angles(np.asarray(x, dtype=float)[:, None])[:, 0]
        if not np.all(np.isfinite(delta)):
            return None
        return self._buses[limiting_machine(delta, self._inertia)]
