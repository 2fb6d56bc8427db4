"""Piecewise integration of the closed-loop model between events with casadi's SUNDIALS solvers.

:class:`Simulator` builds, once for a scenario and a sample grid, one casadi integrator per
segment between events: CVODES (BDF, Newton iteration on the exact Jacobian) for the classical
model and IDAS for the two-axis model (differential-algebraic: stator and network as algebraic
equations). :meth:`Simulator.run` then integrates, restarting exactly at each event with that
segment's network matrices as parameters; at a restart the algebraic variables are re-solved by
Newton's method from the previous values. Default tolerances: relative and absolute 1e-8.

The primitive controller's ``sign(s)`` makes the right-hand side discontinuous on ``s = 0``: a
variable-step solver then takes ever smaller steps there. It is integrated with a fixed step
(explicit RK4, 1 ms by default, which follows the sliding on ``s = 0`` more closely than ROS2;
for the two-axis model on the ODE obtained by solving the algebraic equations, which are affine
in z, exactly at every stage). Near ``s = 0`` the
fixed-step solution chatters: ``sign(s)`` flips from step to step and ``P_m`` jumps by
``2 C_hat`` pu at the step rate. That is the behaviour of the control law itself
(the paper's "frequent and abrupt" P_m), sampled at the step, not a numerical artefact that a
smaller step removes: a smaller step makes the chattering faster, not smaller in amplitude.
The conditional integration of the adaptive laws (``anti_windup`` with the limits on, the
default) switches on the saturation boundary too (CVODES stalls there), so ``auto`` integrates it
with a fixed step as well, 1 ms of the linearly implicit, L-stable ROS2 scheme
(:mod:`toolkit.simulation.fixed_step`; ``fixed_scheme="auto"``): late in long runs the adaptive
law's smoothing layer narrows until an explicit step goes unstable on it (RK4 at 1 ms:
``fixed_scheme="rk4"``, the scheme of earlier versions, whose ``P_m`` then oscillates from step to
step). The paper's loop (``anti_windup=False``, or ``limits=False``) keeps CVODES/IDAS. With
``method="fixed"`` or a switching loop, the segments are integrated by
:meth:`~toolkit.simulation.fixed_step.FixedSteps.integrator`: one step per interval of an output
grid with steps of at most ``step``, the interface of a casadi integrator.

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.network import operating_point
>>> op = operating_point(load_case("smib"))
>>> traj = simulate(op, op.case.scenario("f1"), control="adaptive", t_end=2.0)
>>> float(traj.t[-1])
2.0
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.cases.scenario import Scenario
from toolkit.errors import InputError
from toolkit.model.closed_loop import ClosedLoop, closed_loop
from toolkit.network.operating_point import OperatingPoint
from toolkit.simulation.events import Segment, segments
from toolkit.simulation.trajectory import Trajectory

DEFAULT_RTOL = 1e-8
"""Default relative tolerance of CVODES/IDAS."""
DEFAULT_ATOL = 1e-8
"""Default absolute tolerance of CVODES/IDAS (rad, rad/s, pu)."""
DEFAULT_FIXED_STEP = 1e-3
"""Default fixed step of the switching loops' integration (and of ``method="fixed"``), s."""
FIXED_SCHEMES = ("auto", "ros2", "rk4")
"""The fixed-step schemes (:mod:`toolkit.simulation.fixed_step`): ``ros2``, linearly implicit,
L-stable, order 2 (the Jacobian at each step's start); ``rk4``, explicit, order 4; ``auto``,
``rk4`` for the primitive controller and ``ros2`` for every other (:func:`resolve_fixed_scheme`)."""
DEFAULT_FIXED_SCHEME = "auto"
"""Default fixed-step scheme."""


def check_fixed_scheme(scheme: str) -> str:
    """Return ``scheme`` if it is one of :data:`FIXED_SCHEMES`, else raise :class:`InputError`."""
    if scheme not in FIXED_SCHEMES:
        raise InputError(f"unknown fixed-step scheme {scheme!r} ({', '.join(FIXED_SCHEMES)})")
    return scheme


def resolve_fixed_scheme(scheme: str, loop: ClosedLoop) -> str:
    """The fixed-step scheme a loop is integrated with: ``scheme`` checked, ``auto`` resolved.

    ``auto`` is ``ros2`` (stiffly stable: the adaptive law's smoothing layer narrows until an
    explicit 1 ms step goes unstable on it) but for the primitive controller, ``rk4``: its
    ``sign(s)`` has no layer, and where the solution slides on ``s = 0`` RK4's four evaluations
    per step follow the sliding more closely than ROS2's two (``benchmarks/fixed_step.py``).

    Raises
    ------
    InputError
        For an unknown scheme.
    """
    if check_fixed_scheme(scheme) != "auto":
        return scheme
    return "rk4" if loop.model.control == "primitive" else "ros2"


@dataclass(frozen=True)
class _Piece:
    segment: Segment
    integrator: ca.Function
    outputs: ca.Function | None  # mapped over the segment's samples (built lazily)
    tout: np.ndarray  # integrator output times (last = segment end)
    sample_t: np.ndarray  # the grid samples of this segment
    from_start: bool  # first sample is the segment start
    columns: np.ndarray  # integrator output columns for the remaining samples
    network: dict


_JIT_DIRECTORY: list[str | None] = [None]  # this process's folder for jit sources (made on use)

MAX_SAMPLES = 1_000_000
"""Most output samples (and fixed integration steps) of one simulation: 1e6 samples of a
39-bus trajectory take about 0.5 GB, and the limit is checked before anything is allocated."""


def sample_count(t_start: float, t_end: float, step: float) -> float:
    """Number of samples of a grid from ``t_start`` to ``t_end`` (s) every ``step`` (s).

    A float (``inf`` when the quotient overflows), so that it can be compared with a limit.
    """
    quotient = (t_end - t_start) / step
    return math.floor(quotient + 1e-9) + 1.0 if math.isfinite(quotient) else math.inf


def check_sample_count(t_end: float, dt: float, what: str = "the sample step dt") -> int:
    """Raise :class:`InputError` if ``t_end / dt`` exceeds :data:`MAX_SAMPLES`; the count."""
    count = sample_count(0.0, t_end, dt)
    if count > MAX_SAMPLES:
        shown = f"{count:,.0f}" if math.isfinite(count) else "too many"
        raise InputError(
            f"a simulation to t_end = {t_end:g} s with {what} = {dt:g} s needs {shown} "
            f"samples, more than the limit of {MAX_SAMPLES:,}: take a larger step or a shorter "
            "end time"
        )
    return int(count)


def _grid(t_start: float, t_end: float, dt: float) -> np.ndarray:
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"the sample step dt must be > 0 s (got {dt})")
    if not math.isfinite(t_end):
        raise InputError(f"the end time t_end must be a finite number of seconds (got {t_end})")
    check_sample_count(t_end - t_start, dt)
    count = int(math.floor((t_end - t_start) / dt + 1e-9))
    grid = t_start + dt * np.arange(count + 1)
    if t_end - grid[-1] > 1e-9 * max(1.0, t_end):
        grid = np.append(grid, t_end)
    return grid


def reference_bus(op: OperatingPoint) -> int:
    """The reference machine: the infinite bus if any, else the largest inertia."""
    case = op.case
    for m in case.machines:
        if m.infinite_bus:
            return m.bus
    return case.buses[int(np.argmax(case.M))]


class Simulator:
    """Integrators built once for a closed loop, a scenario and a sample grid; run many times.

    Parameters
    ----------
    loop : ClosedLoop
        The closed-loop model with its numbers.
    scenario : Scenario
        The disturbance (events as data).
    t_end : float
        End time, s.
    dt : float
        Sample step of the trajectory, s.
    rtol, atol : float
        CVODES/IDAS tolerances.
    method : str
        ``auto`` (variable step; fixed step for the primitive controller and for the adaptive
        one with anti-windup and limits on, whose right-hand sides switch), ``variable`` or
        ``fixed``.
    step : float
        Fixed step, s (``fixed``, the primitive controller and anti-windup).
    jit : bool
        Compile the model's functions to C (gcc) for CVODES/IDAS: about 1 s of build per segment,
        about half the run time.
    fixed_scheme : str
        The scheme of the fixed steps: ``auto`` (the default: ``ros2``, linearly implicit,
        L-stable, order 2, but ``rk4`` for the primitive controller), ``ros2`` or ``rk4``
        (explicit, order 4); see :func:`resolve_fixed_scheme` and
        :mod:`toolkit.simulation.fixed_step`.
    """

    def __init__(
        self,
        loop: ClosedLoop,
        scenario: Scenario,
        t_end: float = 20.0,
        dt: float = 0.01,
        rtol: float = DEFAULT_RTOL,
        atol: float = DEFAULT_ATOL,
        method: str = "auto",
        step: float = DEFAULT_FIXED_STEP,
        jit: bool = False,
        fixed_scheme: str = DEFAULT_FIXED_SCHEME,
    ) -> None:
        if method not in ("auto", "variable", "fixed"):
            raise InputError(f"unknown integration method {method!r} (auto, variable, fixed)")
        if not (math.isfinite(step) and step > 0):
            raise InputError(f"the fixed step must be > 0 s (got {step})")
        if loop.op.case.multi_unit:  # trajectories name machines by bus alone
            raise InputError(f"case {loop.op.case.name!r} has several units on one bus, which "
                             "the time-domain simulation does not support yet")
        self.loop = loop
        self.scenario = scenario
        self.t_end = float(t_end)
        self.grid = _grid(0.0, self.t_end, dt)
        fixed = method == "fixed" or (method == "auto" and _discontinuous(loop))
        if fixed:
            check_sample_count(self.t_end, step, "the fixed integration step")
        self.rtol, self.atol = rtol, atol
        self.jit = jit
        model = loop.model
        self.fixed = fixed
        self.step = step
        self.fixed_scheme = resolve_fixed_scheme(fixed_scheme, loop)
        """The scheme of the fixed steps (``auto`` resolved)."""
        self.algebraic = model.z.numel() > 0
        self.dae = model.dae()
        self._z_of = model.algebraic_solution()
        if fixed:
            # the fixed steps (on the two-axis model the ODE with z solved exactly: alg is affine
            # in z), one step function and its accumulated runs shared by the segments
            from toolkit.simulation.fixed_step import FixedSteps

            self._steps = FixedSteps(loop, self.fixed_scheme, quadratures=True)
        self._pieces: list[_Piece] = []
        cut = segments(scenario, self.t_end)
        for number, seg in enumerate(cut):
            last = number == len(cut) - 1
            inside = self.grid[(self.grid > seg.t0 + 1e-12) & (self.grid < seg.t1 - 1e-12)]
            if fixed:
                # one fixed step per output interval: output on a grid of at most ``step`` (s)
                # and keep the sample columns
                count = max(1, int(math.ceil((seg.t1 - seg.t0) / step - 1e-9)))
                fine = seg.t0 + (seg.t1 - seg.t0) * np.arange(1, count) / count
                inside = np.unique(np.concatenate([inside, fine]))
                if inside.size:  # empty when the segment is shorter than a step and a sample
                    inside = inside[np.append(True,
                                              np.diff(inside) > 1e-9 * max(1.0, seg.t1))]
            tout = np.append(inside, seg.t1)
            mask = (self.grid >= seg.t0 - 1e-12) & (
                (self.grid <= seg.t1 + 1e-12) if last else (self.grid < seg.t1 - 1e-12)
            )
            sample_t = self.grid[mask]
            from_start = bool(sample_t.size and abs(sample_t[0] - seg.t0) < 1e-12)
            rest = sample_t[1:] if from_start else sample_t
            # the nearest output time of each sample (tout is sorted)
            right = np.clip(np.searchsorted(tout, rest), 0, tout.size - 1)
            left = np.maximum(right - 1, 0)
            nearer_left = np.abs(tout[left] - rest) <= np.abs(tout[right] - rest)
            columns = np.where(nearer_left, left, right).astype(int)
            integrator = self._integrator(f"segment{number}", seg, tout)
            self._pieces.append(
                _Piece(seg, integrator, None, tout, sample_t, from_start, columns,
                       loop.network_values(seg.state))
            )
        if self.algebraic:
            g = ca.Function("alg", [model.z, model.x, model.p], [model.alg])
            self._newton = ca.rootfinder("consistent", "newton", g,
                                         {"abstol": 1e-12, "error_on_fail": True})
        with _jit_directory(self.jit):
            pm = self._output_function()
        self._pm_maps = [
            _Buffered(pm.map(f"pm_{k}", "serial", max(piece.sample_t.size, 1), [3], []),
                      [0, 1, 2, 3], [0])
            for k, piece in enumerate(self._pieces)]
        implicit = self.algebraic and not self.fixed
        names_in = ["x0", "z0", "p"] if implicit else ["x0", "p"]
        names_out = ["xf", "zf", "qf"] if implicit else ["xf", "qf"]
        self._buffered = [(_Buffered(piece.integrator, names_in, names_out), implicit)
                          for piece in self._pieces]
        self._run_function: ca.Function | None = None
        self.n_samples = int(sum(piece.sample_t.size for piece in self._pieces))
        self.t = np.concatenate([piece.sample_t for piece in self._pieces])

    def _output_function(self) -> ca.Function:
        """``Pm(t, x, z, p_used)`` of every machine for a row of sample times.

        Only the parameters that ``Pm`` reads (the controllers', O(n)) are inputs, so evaluating
        it on S samples takes O(n S) time and memory whatever the size of the network data.
        """
        model = self.loop.model
        pm = model.outputs["Pm"]
        used = np.flatnonzero(ca.which_depends(pm, model.p, 1, False))
        self._pm_used = used
        p_used = ca.vertcat(*(model.p[int(k)] for k in used)) if used.size else ca.SX(0, 1)
        return ca.Function("pm", [model.t, model.x, model.z, p_used], [pm],
                           ["t", "x", "z", "p"], ["Pm"], self._jit_options())

    def _integrator(self, name: str, seg: Segment, tout: np.ndarray) -> ca.Function:
        if self.fixed:  # one step from each output time to the next
            return self._steps.integrator(name, float(seg.t0), tout)
        solver = "idas" if self.algebraic else "cvodes"
        # casadi's sparse QR (AMD column ordering) for the Newton systems: faster than its
        # sparse LU both on the small, dense-ish Jacobians of the reduced network and on the
        # unreduced network's (O(n_bus + n_branch) nonzeros, buses in a band-narrowing
        # order), measured at 10 and 200 machines
        opts = {"abstol": self.atol, "reltol": self.rtol, "max_num_steps": 200000,
                "quad_err_con": True, "linear_solver": "qr"}
        opts.update(self._jit_options())
        with _jit_directory(self.jit):
            return ca.integrator(name, solver, self.dae, float(seg.t0), list(map(float, tout)),
                                 opts)

    def _jit_options(self) -> dict:
        if not self.jit:
            return {}
        if _JIT_DIRECTORY[0] is None:
            _JIT_DIRECTORY[0] = tempfile.mkdtemp(prefix="grac-jit-")
        # casadi writes the generated C sources to the current directory: the build runs in a
        # temporary one (:func:`_jit_directory`), never the working directory
        return {"jit": True, "compiler": "shell", "jit_temp_suffix": True,
                "jit_name": "grac_jit",
                "jit_options": {"flags": ["-O2"], "verbose": False}}

    @property
    def segments(self) -> list[Segment]:
        """The segments between events."""
        return [piece.segment for piece in self._pieces]

    def segment_parameters(self, p_base: np.ndarray | None = None) -> list[np.ndarray]:
        """The parameter vector of every segment (network and reset time put into ``p_base``)."""
        model = self.loop.model
        base = self.loop.p_base if p_base is None else np.asarray(p_base, dtype=float)
        out = []
        for piece in self._pieces:
            p = base.copy()
            for block, values in piece.network.items():
                p[model.p_blocks[block]] = values
            p[model.p_blocks["t_reset"]] = piece.segment.t_reset
            out.append(p)
        return out

    @property
    def run_function(self) -> ca.Function:
        """The whole piecewise run as one casadi function (built on first use; see
        :meth:`_chain`), the function the sensitivities differentiate."""
        if self._run_function is None:
            self._run_function = self._chain()
        return self._run_function

    def _chain(self) -> ca.Function:
        """The whole piecewise run as one casadi function (also the base of the sensitivities).

        ``run(x0, z0, p_0, ..., p_K) -> (samples, q)`` where ``samples`` stacks, per sample, the
        states, the algebraic variables and the mechanical power ``Pm`` of every machine; ``q``
        are the quadratures over the run. Its graph holds O((nx + nz) S) sample entries: build
        it for the sensitivities, not to simulate (:meth:`run` integrates on numbers).
        """
        model = self.loop.model
        x0 = ca.MX.sym("x0", model.x.numel())
        z0 = ca.MX.sym("z0", model.z.numel())
        params = [ca.MX.sym(f"p_{k}", model.p.numel()) for k in range(len(self._pieces))]
        x, z = x0, z0
        q = ca.MX.zeros(len(model.quad_names))
        blocks = []
        implicit = self.algebraic and not self.fixed
        for piece, p in zip(self._pieces, params, strict=True):
            if implicit:
                z = self._newton(z, x, p)
                res = piece.integrator(x0=x, z0=z, p=p)
            else:
                res = piece.integrator(x0=x, p=p)
                if self.algebraic:
                    z = self._z_of(x, p)
            xf, zf, qf = res["xf"], res["zf"], res["qf"]
            cols = [int(c) for c in piece.columns]
            sx = xf[:, cols] if cols else ca.MX(model.x.numel(), 0)
            if implicit and cols:
                sz = zf[:, cols]
            elif self.algebraic and cols:
                sz = self._z_of.map("z_samples", "serial", len(cols), [1], [])(sx, p)
            else:
                sz = ca.MX(model.z.numel(), len(cols))
            if piece.from_start:
                sx = ca.horzcat(x, sx)
                sz = ca.horzcat(z, sz)
            if piece.sample_t.size:
                mapped = model.sampled_outputs(piece.sample_t.size, self._jit_options())
                pm = mapped(ca.DM(piece.sample_t[None, :]), sx, sz, p)
                blocks.append(ca.vertcat(sx, sz, pm))
            x = xf[:, -1]
            if implicit:
                z = zf[:, -1]
            q = q + qf[:, -1]
        return ca.Function(
            "run", [x0, z0, *params], [ca.horzcat(*blocks), q],
            ["x0", "z0", *(f"p_{k}" for k in range(len(params)))], ["samples", "q"],
        )

    def run(
        self,
        p_base: np.ndarray | None = None,
        x0: np.ndarray | None = None,
        segment_parameters: list[np.ndarray] | None = None,
    ) -> Trajectory:
        """Integrate the scenario and sample the trajectory.

        The same run as :attr:`run_function`, evaluated segment by segment on numbers: time
        O(steps x cost of a step), memory O((nx + nz) S) for S samples.

        Parameters
        ----------
        p_base : numpy.ndarray, optional
            Parameter vector (the loop's by default); its network blocks are replaced per segment.
        x0 : numpy.ndarray, optional
            Initial state (the equilibrium by default).
        segment_parameters : list of numpy.ndarray, optional
            Full parameter vectors per segment (overrides ``p_base``).

        Raises
        ------
        SimulationFailed
            If the integrator fails (e.g. a too sharp smoothing layer for a variable step).
        """
        model = self.loop.model
        params = segment_parameters or self.segment_parameters(p_base)
        x = np.array(self.loop.x0 if x0 is None else x0, dtype=float)
        try:
            X, Z, pm, q = self._run_numeric(x, params)
        except RuntimeError as error:
            raise SimulationFailed(
                f"the {model.kind} {model.control} simulation failed ({_first_line(error)}); "
                "try a fixed step (method='fixed') or a slower decay beta"
            ) from None
        return self._trajectory(X, Z, pm, q, params[0])

    def _run_numeric(
        self, x: np.ndarray, params: list[np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The sampled states (nx x S), algebraic variables (nz x S), mechanical powers (n x S)
        and the quadratures of a run from ``x``.

        Raises
        ------
        RuntimeError
            If an integrator or the consistent-initialisation Newton method fails.
        """
        model = self.loop.model
        nx, nz = model.x.numel(), model.z.numel()
        z = np.array(self.loop.z0, dtype=float)
        q = np.zeros(len(model.quad_names))
        implicit = self.algebraic and not self.fixed
        xs, zs, pms = [], [], []
        for piece, p, pm_map, (run, _) in zip(self._pieces, params, self._pm_maps,
                                              self._buffered, strict=True):
            if implicit:
                z = self._newton(z, x, p).full().ravel()
                _check(self._newton, "the consistent initialisation")
                xf, zf, qf = run(x, z, p)
            else:
                xf, qf = run(x, p)
            cols = piece.columns
            sx = xf[:, cols]
            if implicit:
                sz = zf[:, cols]
            elif self.algebraic:
                sz = np.column_stack([self._z_of(xf[:, c], p).full().ravel() for c in cols]) \
                    if cols.size else np.zeros((nz, 0))
            else:
                sz = np.zeros((0, cols.size))
            if piece.from_start:
                sx = np.column_stack([x, sx])
                sz = np.column_stack([z, sz]) if nz else np.zeros((0, sx.shape[1]))
            if piece.sample_t.size:
                pms.append(pm_map(piece.sample_t, sx, sz, p[self._pm_used])[0].copy())
                xs.append(sx)
                zs.append(sz)
            x = xf[:, -1].copy()
            if implicit:
                z = zf[:, -1].copy()
            elif self.algebraic:
                z = self._z_of(x, p).full().ravel()
            q = q + qf[:, -1]
        X = np.hstack(xs) if xs else np.zeros((nx, 0))
        Z = np.hstack(zs) if zs else np.zeros((nz, 0))
        pm = np.hstack(pms) if pms else np.zeros((len(model.buses), 0))
        return X, Z, pm, q

    def angles_and_speeds(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Angles (rad) and speeds (rad/s) of every machine (N x n) from sampled states (nx x N);
        an infinite bus keeps its angle and zero speed."""
        model = self.loop.model
        dyn = np.asarray(self.loop.op.case.dynamic)
        N = X.shape[1]
        delta = np.tile(self.loop.op.delta0, (N, 1))
        omega = np.zeros((N, dyn.size))
        delta[:, dyn] = X[model.x_blocks["delta"]].T
        omega[:, dyn] = X[model.x_blocks["omega"]].T
        return delta, omega

    def trajectory(
        self, samples: np.ndarray, q: np.ndarray, p: np.ndarray | None = None
    ) -> Trajectory:
        """A :class:`Trajectory` from the samples and quadratures of :attr:`run_function`.

        The states ``c_hat_<bus>`` of the trajectory are the paper's adaptive gain
        ``C_hat = min(c, C_max)`` (the model integrates ``c``; see
        :mod:`toolkit.model.controllers`), with ``C_max`` from ``p`` (the loop's by default).
        """
        model = self.loop.model
        nx, nz = model.x.numel(), model.z.numel()
        return self._trajectory(samples[:nx].copy(), samples[nx:nx + nz], samples[nx + nz:], q, p)

    def _trajectory(
        self, X: np.ndarray, Z: np.ndarray, pm: np.ndarray, q: np.ndarray,
        p: np.ndarray | None = None,
    ) -> Trajectory:
        """The :class:`Trajectory` of sampled states, algebraic variables and powers (owns X)."""
        model = self.loop.model
        if "c_hat" in model.x_blocks:
            p = self.loop.p_base if p is None else p
            c_max = np.asarray(p[model.p_blocks["c_max"]])[:, None]
            X[model.x_blocks["c_hat"]] = np.minimum(X[model.x_blocks["c_hat"]], c_max)
        pm = pm.T
        delta, omega = self.angles_and_speeds(X)
        op = self.loop.op
        return Trajectory(
            t=self.t,
            buses=model.buses,
            delta=delta,
            omega=omega,
            pm=pm,
            states={name: X[k] for k, name in enumerate(model.x_names)},
            algebraic={name: Z[k] for k, name in enumerate(model.z_names)},
            quadratures={name: float(q[k]) for k, name in enumerate(model.quad_names)},
            events=self.scenario.events,
            model=model.kind,
            control=model.control,
            reference_bus=reference_bus(op),
            pm0=np.asarray(op.Pm0, dtype=float).copy(),
            dynamic=np.asarray(op.case.dynamic),
        )


class _Buffered:
    """A casadi Function evaluated straight into preallocated numpy arrays.

    casadi's function buffers avoid the DM objects (and their element-by-element conversion to
    numpy) of an ordinary call: the inputs are copied in and the outputs read out as views of
    the buffers, O(size of the inputs and outputs) per call.
    """

    def __init__(self, function: ca.Function, inputs: list[str | int],
                 outputs: list[str | int]) -> None:
        self.function = function
        self.buffer, self.trigger = function.buffer()
        self.args = []
        for name in inputs:
            k = function.index_in(name) if isinstance(name, str) else name
            array = np.zeros(function.nnz_in(k))
            self.buffer.set_arg(k, memoryview(array))
            self.args.append(array)
        self.results = []
        for name in outputs:
            k = function.index_out(name) if isinstance(name, str) else name
            pattern = function.sparsity_out(k)
            if not pattern.is_dense():
                raise InputError(f"output {name} of {function.name()} is not dense")
            array = np.zeros((pattern.size2(), pattern.size1()))  # column-major storage
            self.buffer.set_res(k, memoryview(array))
            self.results.append(array)

    def __call__(self, *values: np.ndarray) -> list[np.ndarray]:
        """Evaluate; the results are views into the buffers (copy before the next call).

        Raises
        ------
        RuntimeError
            If the function reports a failure (a nonzero return flag: a solver inside that
            did not succeed).
        """
        for array, value in zip(self.args, values, strict=True):
            array[:] = np.ravel(value, order="F")
        self.trigger()
        if self.buffer.ret() != 0:
            raise RuntimeError(f"{self.function.name()} failed (return flag {self.buffer.ret()})")
        return [array.T for array in self.results]


@contextlib.contextmanager
def _jit_directory(active: bool) -> Iterator[None]:
    """Run the block in this process's temporary jit folder (casadi's C sources go there)."""
    if not active:
        yield
        return
    if _JIT_DIRECTORY[0] is None:
        _JIT_DIRECTORY[0] = tempfile.mkdtemp(prefix="grac-jit-")
    previous = os.getcwd()
    os.chdir(_JIT_DIRECTORY[0])
    try:
        yield
    finally:
        os.chdir(previous)


def _discontinuous(loop: ClosedLoop) -> bool:
    """Whether the right-hand side switches (integrated with a fixed step by ``auto``): the
    primitive controller's ``sign(s)``, and the conditional integration of the adaptive laws
    (anti-windup with the limits on), which switches on the saturation boundary."""
    control = loop.model.control
    return control == "primitive" or (control == "adaptive" and loop.limits
                                      and loop.anti_windup)


class SimulationFailed(RuntimeError):
    """The integrator could not complete a run."""


def _check(function: ca.Function, what: str) -> None:
    """Raise RuntimeError if the last numeric call of a casadi solver did not succeed."""
    stats = function.stats()
    if not stats.get("success", True):
        raise RuntimeError(f"{what} failed: {stats.get('return_status', 'no status')}")


def _first_line(error: Exception) -> str:
    lines = [line for line in str(error).splitlines() if "returned" in line or "failed" in line]
    text = lines[-1] if lines else str(error).splitlines()[-1]
    return text.strip().split("cvodes_interface.cpp")[-1].strip(" :")[:160]


def simulate(
    op: OperatingPoint,
    scenario: Scenario,
    control: str = "adaptive",
    model: str = "classical",
    t_end: float = 20.0,
    dt: float = 0.01,
    limits: bool = True,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    method: str = "auto",
    step: float = DEFAULT_FIXED_STEP,
    anti_windup: bool = True,
    fixed_scheme: str = DEFAULT_FIXED_SCHEME,
    **parameters: float | np.ndarray,
) -> Trajectory:
    """Simulate a case through a disturbance (builds a :class:`Simulator` and runs it once).

    Parameters
    ----------
    op : OperatingPoint
        The pre-fault operating point.
    scenario : Scenario
        The disturbance.
    control : str
        ``none``, ``primitive`` or ``adaptive``.
    model : str
        ``classical`` or ``two-axis``.
    t_end, dt : float
        End time and sample step, s.
    limits : bool
        Mechanical power limits on.
    rtol, atol : float
        Integrator tolerances.
    method : str
        ``auto``, ``variable`` or ``fixed``.
    step : float
        Fixed step, s.
    anti_windup : bool
        Conditional integration of the adaptive laws while the demand is saturated (limits on;
        see :func:`~toolkit.model.closed_loop.closed_loop`). On by default, with the limits
        (integrated with the fixed ``step``: ``method="auto"``); ``anti_windup=False`` is the
        paper's loop.
    fixed_scheme : str
        The scheme of the fixed steps: ``auto`` (default: ``ros2``, but ``rk4`` for the
        primitive controller), ``ros2`` or ``rk4`` (:mod:`toolkit.simulation.fixed_step`).
    **parameters
        Controller parameters (see :mod:`toolkit.model.parameters`).
    """
    loop = closed_loop(op, model=model, control=control, limits=limits,
                       anti_windup=anti_windup, **parameters)
    return Simulator(loop, scenario, t_end, dt, rtol, atol, method, step,
                     fixed_scheme=fixed_scheme).run()
