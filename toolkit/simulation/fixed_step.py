"""Fixed steps anchored at each segment's start, for any interval, built once: ROS2 or RK4.

The fixed-step integration of the closed loops whose right-hand side switches: the adaptive laws
with anti-windup and the limits on (conditional integration, :mod:`toolkit.model.controllers`),
where a variable-step solver stalls on the saturation boundary, and the primitive controller's
``sign(s)``. :class:`FixedSteps` is one step of a scheme and runs of it, shared by
:class:`FixedStepIntegrator` (the clearing-time engine's integrator) and the fixed-step path of
:class:`~toolkit.simulation.integrate.Simulator`. Two schemes (:data:`FIXED_SCHEMES`):

- ``ros2`` (the default, but for the primitive controller): the two-stage Rosenbrock method
  ROS2 of Verwer, Spee, Blom and Hundsdorfer (SIAM J. Sci. Comput. 20, 1999), linearly
  implicit, order 2 and L-stable, with ``gamma = 1 + 1/sqrt(2)``, ``W = I - gamma h J`` and
  ``J`` the exact Jacobian (casadi) at the step's start::

      W k1 = f(t, x) + gamma h f_t
      W k2 = f(t + h, x + h k1) - 2 k1 - gamma h f_t
      x_next = x + h (3 k1 + k2) / 2

  (``f_t`` the partial derivative in time; two evaluations of ``f``, one of ``J`` and two sparse
  QR solves per step). Stiffly stable: late in long adaptive runs the smoothing layer of
  ``g = s / (|s| + eps exp(-beta (t - t_reset)))`` narrows and its gain on ``s`` grows beyond the
  stability limit of an explicit scheme at a 1 ms step (``docs/simulation.md``); ROS2 damps
  those modes (``R(z) -> 0`` as ``z -> -inf``) instead of oscillating on them. **The switch
  rule**: the switches (the comparisons and ``sign`` of the right-hand side: the anti-windup
  weight, the exciter's non-windup limit, the primitive controller's ``sign(s)``) are evaluated
  wherever ``f`` is, at the step's start for the first stage and at ``x + h k1`` for the
  second, as RK4 evaluates them at its stages; ``J`` is taken at the step's start, where a
  switch has derivative zero, so ``W`` carries the branch of the step's start. (Holding every
  switch at the step's start for both stages, ``hold_switches``, lets a limited state run past
  its limit for the rest of a step: the exciter's ``V_R`` by 0.32 pu on two-axis d2 against 0.04
  pu, the angles 0.38 degree off against 0.036, ``benchmarks/fixed_step.py``.)
- ``rk4``: the classical Runge-Kutta scheme of order 4, explicit, every stage evaluating the
  switches where it falls: the scheme of earlier versions, unstable on the narrowing layer at
  1 ms (``P_m`` then oscillates from step to step).

``auto``, the default everywhere, is ROS2 but for the primitive controller, whose ``sign(s)`` has
no layer and whose sliding on ``s = 0`` RK4 follows more closely
(:func:`~toolkit.simulation.integrate.resolve_fixed_scheme`). ``benchmarks/fixed_step.py``
measures the schemes against fine references.

For the two-axis model (algebraic variables) both integrate the explicit ODE of
:meth:`~toolkit.model.closed_loop.ClosedLoopModel.explicit_dae`, the algebraic variables solved
exactly wherever the right-hand side is evaluated (for ROS2 the Jacobian through that solution
too, as a sparse bordered system: :meth:`FixedSteps._ros2`).

The steps (:class:`FixedStepIntegrator`): an interval ``[t0, t1]`` (s) is integrated in steps of
exactly ``step`` (s) from ``t0``, the last one shortened to end on ``t1`` (none when ``t1 - t0`` is
a whole number of steps to 1e-9 of a step). How the interval is cut into calls does not move them
(every call but the last is rounded to a whole number of steps), so the states on the grid ``t0 +
k step`` depend on the segment's start and parameters only, not on its length: moving a clearing
time changes only the last step of the fault-on segment and where the post-fault grid starts.
(``Simulator`` instead spreads ``ceil(L / step)`` equal steps over a segment of length ``L`` and
adds its sample times: both take steps of at most ``step`` and agree to the order of the scheme
where the right-hand side is smooth.)

One step is one casadi function (the state after ``k`` steps to the state after ``k + 1``, the
time ``t_start + k spacing`` computed inside from the step count, parameters ``p``); a run of
``2^j <= 256`` steps is that function accumulated (casadi ``mapaccum``), built on first use and
kept, so a call of ``n`` steps is about ``n / 256 + 8`` evaluations, O(n x cost of a step) in
all, returning the state after every step.

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.model.closed_loop import closed_loop
>>> from toolkit.network import operating_point
>>> loop = closed_loop(operating_point(load_case("smib")), control="adaptive")
>>> ros2 = FixedStepIntegrator(loop, step=1e-3)
>>> piece = next(ros2.segment(loop.x0, loop.z0, loop.p_base, 0.0, 0.0105))
>>> piece.t.size, float(piece.t[-1])
(11, 0.0105)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.errors import InputError
from toolkit.model.closed_loop import ClosedLoop
from toolkit.simulation.integrate import (
    DEFAULT_FIXED_SCHEME,
    DEFAULT_FIXED_STEP,
    FIXED_SCHEMES,
    _Buffered,
    _jit_directory,
    resolve_fixed_scheme,
)

__all__ = ["FIXED_SCHEMES", "GAMMA", "SWITCHES", "FixedStepIntegrator", "FixedSteps", "Piece",
           "held_switches"]

LARGEST_BLOCK = 256
"""Most steps of one evaluation: casadi builds an accumulated function in time O(steps) (0.02 s
for 256 steps of ne39, 0.4 s for 1024), and 256 steps make the cost of a call from Python
(about 10 us) negligible beside theirs (about 13 us each on ne39 with RK4)."""
WHOLE = 1e-9
"""An interval within this fraction of a step of a whole number of steps has no shortened last
step."""
GAMMA = 1.0 + 1.0 / math.sqrt(2.0)
"""ROS2's ``gamma`` (the L-stable choice)."""
SWITCHES = frozenset({ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_SIGN})
"""The casadi operations that switch (what :func:`held_switches` holds): the comparisons and
``sign``; logical operations and ``if_else`` on them switch with them."""


@dataclass(frozen=True)
class Piece:
    """The samples of one call of an engine integrator
    (:class:`~toolkit.simulation.clearing.RescaledIntegrator` or :class:`FixedStepIntegrator`).

    Attributes
    ----------
    t : numpy.ndarray
        Sample times, s (K,), the call's end last.
    x : numpy.ndarray
        States at the samples (nx x K).
    z : numpy.ndarray
        Algebraic variables at the samples (nz x K; 0 rows for an ODE and for
        :class:`FixedStepIntegrator`, which integrates the explicit ODE).
    q : numpy.ndarray
        Quadratures over the call (empty without quadratures).
    """

    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    q: np.ndarray


def held_switches(function: ca.Function) -> tuple[ca.Function, ca.Function]:
    """An SX function with its switches held: ``(held, switches)``.

    ``switches(*inputs)`` gives the values of the function's switching operations
    (:data:`SWITCHES`, in the order of its algorithm) and ``held(*inputs, b)`` is the function
    with each of them replaced by the given value ``b_k``: ``held(*inputs, switches(*inputs))
    == function(*inputs)``, and ``held`` is smooth in its inputs where ``function`` is but for
    its switches. Built by replaying the function's algorithm, O(size of the function).

    Raises
    ------
    ValueError
        For an operation that cannot be replayed (a call of another function).
    """
    inputs = [ca.SX.sym(function.name_in(i), function.sparsity_in(i))
              for i in range(function.n_in())]
    nonzeros = [[x.nz[k] for k in range(x.nnz())] for x in inputs]
    outputs = [[ca.SX(0)] * function.nnz_out(i) for i in range(function.n_out())]
    # each work entry as (the function's value, the value with the switches held)
    work: dict[int, tuple[ca.SX, ca.SX]] = {}
    symbols, values = [], []
    for k in range(function.n_instructions()):
        op = function.instruction_id(k)
        args, res = function.instruction_input(k), function.instruction_output(k)
        if op == ca.OP_CONST:
            constant = ca.SX(function.instruction_constant(k))
            work[res[0]] = (constant, constant)
        elif op == ca.OP_INPUT:
            work[res[0]] = (nonzeros[args[0]][args[1]],) * 2
        elif op == ca.OP_OUTPUT:
            outputs[res[0]][res[1]] = work[args[0]][1]
        elif len(args) in (1, 2) and len(res) == 1:
            pair = []
            for side in (0, 1):
                operands = [work[a][side] for a in args]
                pair.append(ca.SX.unary(op, operands[0]) if len(operands) == 1
                            else ca.SX.binary(op, operands[0], operands[1]))
            if op in SWITCHES:  # a switch: held, whatever its operands
                values.append(pair[0])
                pair[1] = ca.SX.sym(f"b_{len(symbols)}")
                symbols.append(pair[1])
            work[res[0]] = (pair[0], pair[1])
        else:
            raise ValueError(f"{function.name()}: operation {op} cannot be replayed to hold "
                             "its switches")
    expressions = []
    for i, entries in enumerate(outputs):
        out = ca.SX(function.sparsity_out(i))
        for j, value in enumerate(entries):
            out.nz[j] = value
        expressions.append(out)
    b = ca.vertcat(*symbols) if symbols else ca.SX(0, 1)
    held = ca.Function(f"{function.name()}_held", [*inputs, b], expressions)
    switches = ca.Function(f"{function.name()}_switches", inputs,
                           [ca.vertcat(*values) if values else ca.SX(0, 1)])
    return held, switches


class FixedSteps:
    """One step of a fixed-step scheme and accumulated runs of it, built once (casadi).

    The state of a run is ``y = (x, q, k)``: the states, the quadratures since the run's start
    (with ``quadratures``) and the number of steps taken. A step takes the parameters ``p`` and
    ``grid = (t_start, spacing, h)`` (s): it starts at ``t = t_start + k spacing`` and is ``h``
    long.

    Parameters
    ----------
    loop : ClosedLoop
        The closed loop (for the two-axis model its explicit ODE).
    scheme : str
        ``auto`` (``rk4`` for the primitive controller, else ``ros2``), ``ros2`` or ``rk4``
        (module docstring; :func:`~toolkit.simulation.integrate.resolve_fixed_scheme`).
    quadratures : bool
        Integrate the model's quadratures as well (by the same steps).
    jit : bool
        Compile the step to C (gcc; sources in a temporary folder).
    hold_switches : bool
        ROS2 only: hold every switch at its value at the step's start for both stages
        (:func:`held_switches`) instead of evaluating it wherever the right-hand side is (the
        default; module docstring). Measured worse (``benchmarks/fixed_step.py``).

    Raises
    ------
    InputError
        For an unknown scheme.
    """

    def __init__(self, loop: ClosedLoop, scheme: str = DEFAULT_FIXED_SCHEME,
                 quadratures: bool = True, jit: bool = False, *,
                 hold_switches: bool = False) -> None:
        self.scheme = resolve_fixed_scheme(scheme, loop)
        model = loop.model
        self.loop = loop
        self.quadratures = quadratures
        self.hold_switches = bool(hold_switches)
        self.algebraic = model.z.numel() > 0
        self.nx = model.x.numel()
        self.nq = model.quad.numel() if quadratures else 0
        self.np = model.p.numel()
        self.ny = self.nx + self.nq + 1
        symbol = ca.MX if self.algebraic or self.scheme == "ros2" else ca.SX
        y = symbol.sym("y", self.ny)
        p, grid = symbol.sym("p", self.np), symbol.sym("grid", 3)
        x, t, h = y[:self.nx], grid[0] + y[-1] * grid[1], grid[2]
        if self.scheme == "rk4":
            increment = self._rk4(t, x, p, h)
        else:
            increment = self._ros2(t, x, p, h)
        y_next = ca.vertcat(y[:-1] + increment, y[-1] + 1)
        with _jit_directory(jit):
            self.step = ca.Function(f"{self.scheme}_step", [y, p, grid], [y_next],
                                    ["y0", "p", "grid"], ["y1"], _jit_options(jit))
        self._blocks: dict[int, tuple[ca.Function, _Buffered]] = {}

    def _rk4(self, t: ca.SX, x: ca.SX, p: ca.SX, h: ca.SX) -> ca.SX:
        """The RK4 increment of ``(x, q)`` over a step of ``h`` s from ``t``."""
        model = self.loop.model
        if self.algebraic:
            dae = model.explicit_dae()
        else:
            dae = {"x": model.x, "p": model.p, "t": model.t, "ode": model.ode,
                   "quad": model.quad}
        rhs = ca.Function("rhs", [dae["t"], dae["x"], dae["p"]], [dae["ode"], dae["quad"]])

        def f(tk: ca.SX, xk: ca.SX) -> ca.SX:
            ode, quad = rhs(tk, xk, p)
            return ca.vertcat(ode, quad) if self.quadratures else ode

        nx = self.nx
        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1[:nx])
        k3 = f(t + h / 2, x + h / 2 * k2[:nx])
        k4 = f(t + h, x + h * k3[:nx])
        return h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    def _ros2(self, t: ca.MX, x: ca.MX, p: ca.MX, h: ca.MX) -> ca.MX:
        """The ROS2 increment of ``(x, q)`` over a step of ``h`` s from ``t`` (module docstring:
        the switch rule; with ``hold_switches`` the switches at ``(t, x)`` for both stages).

        The quadratures do not feed back: ``W`` is solved on the states only and the
        quadratures' stages follow, the scheme applied to the whole ``(x, q)``. For the two-axis
        model, with ``z`` the algebraic variables solved from ``x`` (``alg(x, z) = 0``, ``A =
        alg_z``), ``W`` of the explicit ODE is ``I - gamma h (F_x - F_z A^{-1} alg_x)`` and a
        stage ``W k = r + s gamma h f_t`` is solved as the sparse bordered system ``[[I - gamma
        h F_x, -gamma h F_z], [alg_x, A]] (k, m) = (r + s gamma h F_t, -s alg_t)`` (``m`` the
        stage of ``z``): the same ``k``, without forming the dense ``A^{-1} alg_x``.
        """
        model = self.loop.model
        nx, nz = self.nx, model.z.numel()
        rhs, partials, switches = self._dae()
        z = model.algebraic_solution()(x, p) if nz else ca.MX(0, 1)
        b = switches(t, x, z, p)
        f0, f_x, f_z, f_t, a_x, a_z, a_t = partials(t, x, z, p, b)
        gh = GAMMA * h
        w = ca.blockcat([[ca.MX.eye(nx) - gh * f_x[:nx, :], -gh * f_z[:nx, :]],
                         [a_x, a_z]]) if nz else ca.MX.eye(nx) - gh * f_x[:nx, :]

        def stage(right: ca.MX, sign: float) -> ca.MX:
            """The stage ``k`` of ``(x, q)`` for ``W k = right + sign gamma h f_t``."""
            top = right[:nx] + sign * gh * f_t[:nx]
            km = ca.solve(w, ca.vertcat(top, -sign * a_t) if nz else top, "qr")
            kx, m = km[:nx], km[nx:]
            if not self.nq:
                return kx
            kq = right[nx:] + sign * gh * f_t[nx:] + gh * ca.mtimes(f_x[nx:, :], kx)
            if nz:
                kq = kq + gh * ca.mtimes(f_z[nx:, :], m)
            return ca.vertcat(kx, kq)

        k1 = stage(f0, 1.0)
        x1 = x + h * k1[:nx]
        z1 = model.algebraic_solution()(x1, p) if nz else ca.MX(0, 1)
        f1 = rhs(t + h, x1, z1, p, b)
        k2 = stage(f1 - 2 * k1, -1.0)
        return h / 2 * (3 * k1 + k2)

    def _dae(self) -> tuple[ca.Function, ca.Function, ca.Function]:
        """The right-hand side ``rhs(t, x, z, p, b) -> f``, ``f = (ode, quad)`` (the quadratures
        with ``quadratures``); with its partial derivatives ``partials(t, x, z, p, b) -> (f,
        f_x, f_z, f_t, alg_x, alg_z, alg_t)``; and ``switches(t, x, z, p) -> b``. With
        ``hold_switches`` the switches of ``rhs`` take the values ``b`` (:func:`held_switches`),
        else ``b`` is empty and every evaluation switches where it is."""
        model = self.loop.model
        t, x, z, p = model.t, model.x, model.z, model.p
        outputs = [model.ode, model.quad] if self.quadratures else [model.ode]
        if self.hold_switches:
            held, switches = held_switches(ca.Function("closed_loop", [t, x, z, p], outputs))
        else:
            none = ca.SX(0, 1)
            held = ca.Function("closed_loop", [t, x, z, p, none], outputs)
            switches = ca.Function("no_switches", [t, x, z, p], [none])
        b = ca.SX.sym("b", switches.nnz_out(0))
        f = ca.vertcat(*held.call([t, x, z, p, b]))
        alg = model.alg
        rhs = ca.Function("rhs", [t, x, z, p, b], [f])
        # f with its partials in one function: they share its subexpressions (the network's
        # sines and cosines)
        partials = ca.Function("partials", [t, x, z, p, b],
                               [f, ca.jacobian(f, x), ca.jacobian(f, z), ca.jacobian(f, t),
                                ca.jacobian(alg, x), ca.jacobian(alg, z), ca.jacobian(alg, t)])
        return rhs, partials, switches

    def block(self, count: int) -> tuple[ca.Function, _Buffered]:
        """``count`` steps, ``(y, p, G) -> Y``: ``G`` (3 x count) the grid of each step and
        ``Y`` every step's ``y`` as columns; the casadi function and its buffered evaluation,
        built on first use."""
        if count not in self._blocks:
            accumulated = self.step.mapaccum(f"{self.scheme}_{count}", count)
            y, p = ca.MX.sym("y", self.ny), ca.MX.sym("p", self.np)
            grid = ca.MX.sym("grid", 3, count)
            block = ca.Function(f"{self.scheme}_block_{count}", [y, p, grid],
                                [accumulated(y, ca.repmat(p, 1, count), grid)])
            self._blocks[count] = (block, _Buffered(block, [0, 1, 2], [0]))
        return self._blocks[count]

    def run(self, y: np.ndarray, p: np.ndarray, grid: np.ndarray) -> np.ndarray:
        """The steps of the columns of ``grid`` (3 x n) from ``y``, every step's ``y`` as
        columns (ny x n), in evaluations of at most :data:`LARGEST_BLOCK` steps (a power of two
        each).

        Raises
        ------
        RuntimeError
            If an evaluation fails.
        """
        out, y = [], np.asarray(y, dtype=float)
        done, count = 0, grid.shape[1]
        while done < count:
            size = _largest_block(count - done)
            columns = self.block(size)[1](y, p, grid[:, done:done + size])[0].copy()
            out.append(columns)
            y = columns[:, -1]
            done += size
        return np.hstack(out) if out else np.zeros((y.size, 0))

    def integrator(self, name: str, t0: float, tout: np.ndarray) -> ca.Function:
        """The steps from ``t0`` to each of ``tout`` (s, increasing) in turn as one casadi
        function ``(x0, p) -> (xf, zf, qf)``, the interface of a casadi integrator with output
        times ``tout`` (``zf`` empty; ``qf`` the quadratures since ``t0``): what
        :class:`~toolkit.simulation.integrate.Simulator` chains across events. O(len(tout))
        block calls of its graph / :data:`LARGEST_BLOCK`."""
        tout = np.asarray(tout, dtype=float)
        starts = np.concatenate([[t0], tout[:-1]])
        grid = np.vstack([starts, np.zeros(tout.size), tout - starts])
        x0, p = ca.MX.sym("x0", self.nx), ca.MX.sym("p", self.np)
        y = ca.vertcat(x0, ca.MX.zeros(self.nq), 0)
        columns, done = [], 0
        while done < tout.size:
            size = _largest_block(tout.size - done)
            block = self.block(size)[0]
            out = block(y, p, ca.DM(grid[:, done:done + size]))
            columns.append(out)
            y = out[:, -1]
            done += size
        Y = ca.horzcat(*columns)
        qf = Y[self.nx:self.nx + self.nq, :] if self.nq else ca.MX(0, tout.size)
        return ca.Function(name, [x0, p], [Y[:self.nx, :], ca.MX(0, tout.size), qf],
                           ["x0", "p"], ["xf", "zf", "qf"])


def _largest_block(remaining: int) -> int:
    """The largest power of two at most ``remaining`` and :data:`LARGEST_BLOCK`."""
    return min(LARGEST_BLOCK, 1 << (remaining.bit_length() - 1))


class FixedStepIntegrator:
    """Fixed steps of ``step`` (s) from the start of every interval (module docstring); the
    interface of :class:`~toolkit.simulation.clearing.RescaledIntegrator`.

    Parameters
    ----------
    loop : ClosedLoop
        The closed loop (for the two-axis model its explicit ODE).
    step : float
        The step, s.
    quadratures : bool
        Integrate the model's quadratures as well (by the same steps).
    jit : bool
        Compile the step to C (gcc; sources in a temporary folder).
    scheme : str
        ``auto`` (the default: ``ros2``, linearly implicit and L-stable, but ``rk4`` for the
        primitive controller), ``ros2`` or ``rk4`` (module docstring).
    hold_switches : bool
        ROS2 only: the switches held at the step's start for both stages (:class:`FixedSteps`).

    Raises
    ------
    InputError
        For a step that is not a positive number of seconds, or an unknown scheme.
    """

    def __init__(self, loop: ClosedLoop, step: float = DEFAULT_FIXED_STEP,
                 quadratures: bool = True, jit: bool = False,
                 scheme: str = DEFAULT_FIXED_SCHEME, *, hold_switches: bool = False) -> None:
        if not (math.isfinite(step) and step > 0):
            raise InputError(f"the fixed step must be > 0 s (got {step})")
        self.loop = loop
        self.step_s = float(step)
        self.quadratures = quadratures
        self.steps = FixedSteps(loop, scheme, quadratures, jit, hold_switches=hold_switches)
        self.scheme = self.steps.scheme
        self.algebraic = self.steps.algebraic
        self._nx, self._nq = self.steps.nx, self.steps.nq

    def consistent(self, x: np.ndarray, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``z`` unchanged: the explicit ODE needs no algebraic variables."""
        return z

    def segment(self, x: np.ndarray, z: np.ndarray, p: np.ndarray, t0: float, t1: float,
                lengths: Callable[[int], float] | None = None) -> Iterator[Piece]:
        """Integrate ``[t0, t1]`` (s) in calls, yielding each call's samples (every step) as it
        ends; the interface of :meth:`RescaledIntegrator.segment
        <toolkit.simulation.clearing.RescaledIntegrator.segment>`.

        ``lengths(k)`` is the length of call k (s, rounded to a whole number of steps, at least
        one; the last call ends at ``t1``); by default one call. The steps are those of the
        module docstring whatever the calls. Stop iterating to stop integrating.

        Raises
        ------
        RuntimeError
            If an evaluation fails.
        """
        h = self.step_s
        ratio = (t1 - t0) / h
        whole = round(ratio)
        if abs(ratio - whole) <= WHOLE:
            full, last = int(whole), 0.0
        else:
            full = int(math.floor(ratio))
            last = (t1 - t0) - full * h
        total = full + (last > 0)  # the steps, the last one shortened to ``last`` s if any
        done, k = 0, 0
        x = np.asarray(x, dtype=float)
        while done < total:
            count = total - done if lengths is None else max(1, round(lengths(k) / h))
            count = min(count, total - done)
            whole_steps = min(count, full - done)
            grid = np.tile([[t0], [h], [h]], (1, count))
            if count > whole_steps:  # the shortened last step
                grid[2, -1] = last
            y0 = np.concatenate([x, np.zeros(self._nq), [float(done)]])
            Y = self.steps.run(y0, p, grid)
            times = t0 + (done + 1 + np.arange(count)) * h
            done += count
            if done == total:
                times[-1] = t1
            q = Y[self._nx:self._nx + self._nq, -1].copy() if self._nq else np.zeros(0)
            yield Piece(times, Y[:self._nx], np.zeros((0, times.size)), q)
            x = Y[:self._nx, -1]
            k += 1


def _jit_options(jit: bool) -> dict:
    """casadi's jit options (as :class:`Simulator`'s): C sources in a temporary folder."""
    if not jit:
        return {}
    return {"jit": True, "compiler": "shell", "jit_temp_suffix": True, "jit_name": "grac_jit",
            "jit_options": {"flags": ["-O2"], "verbose": False}}
