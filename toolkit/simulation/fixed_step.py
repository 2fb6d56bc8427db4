"""Fixed-step RK4 on a grid anchored at each segment's start, for any interval, built once.

:class:`FixedStepIntegrator` is the clearing-time engine's integrator for the closed loops whose
right-hand side switches: the adaptive laws with anti-windup and the limits on (conditional
integration, :mod:`toolkit.model.controllers`), where a variable-step solver stalls on the
saturation boundary. It integrates the model's ODE (for the two-axis model the explicit ODE of
:meth:`~toolkit.model.closed_loop.ClosedLoopModel.explicit_dae`, the algebraic variables solved
exactly at every stage) with the classical Runge-Kutta scheme of order 4, casadi's ``rk``, the
scheme of :class:`~toolkit.simulation.integrate.Simulator`'s fixed step.

The steps: an interval ``[t0, t1]`` (s) is integrated in steps of exactly ``step`` (s) from
``t0``, the last one shortened to end on ``t1`` (none when ``t1 - t0`` is a whole number of steps
to 1e-9 of a step). How the interval is cut into calls does not move them (every call but the
last is rounded to a whole number of steps), so the states on the grid ``t0 + k step`` depend on
the segment's start and parameters only, not on its length: moving a clearing time changes only
the last step of the fault-on segment and where the post-fault grid starts. (``Simulator``
instead spreads ``ceil(L / step)`` equal steps over a segment of length ``L`` and adds its sample
times: both schemes take steps of at most ``step``, agree to O(step^4) where the right-hand side
is smooth, and both chatter at the step rate where the solution slides along the switching
surface.)

One step is one casadi function (the state after ``k`` steps to the state after ``k + 1``, the
times ``t_start + k step`` computed inside from the step count, parameters ``p``); a run of
``2^j <= 256`` steps is that function accumulated (casadi ``mapaccum``), built on first use and
kept, so a call of ``n`` steps is about ``n / 256 + 8`` evaluations, O(n x cost of a step) in
all, returning the state after every step.

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.model.closed_loop import closed_loop
>>> from toolkit.network import operating_point
>>> loop = closed_loop(operating_point(load_case("smib")), control="adaptive")
>>> rk = FixedStepIntegrator(loop, step=1e-3)
>>> piece = next(rk.segment(loop.x0, loop.z0, loop.p_base, 0.0, 0.0105))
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
from toolkit.simulation.integrate import DEFAULT_FIXED_STEP, _Buffered, _jit_directory

__all__ = ["FixedStepIntegrator", "Piece"]

LARGEST_BLOCK = 256
"""Most steps of one evaluation: casadi builds an accumulated function in time O(steps) (0.02 s
for 256 steps of ne39, 0.4 s for 1024), and 256 steps make the cost of a call from Python
(about 10 us) negligible beside theirs (about 13 us each on ne39)."""
WHOLE = 1e-9
"""An interval within this fraction of a step of a whole number of steps has no shortened last
step."""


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


class FixedStepIntegrator:
    """Classical RK4 with steps of ``step`` (s) from the start of every interval (module
    docstring); the interface of :class:`~toolkit.simulation.clearing.RescaledIntegrator`.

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

    Raises
    ------
    InputError
        For a step that is not a positive number of seconds.
    """

    def __init__(self, loop: ClosedLoop, step: float = DEFAULT_FIXED_STEP,
                 quadratures: bool = True, jit: bool = False) -> None:
        if not (math.isfinite(step) and step > 0):
            raise InputError(f"the fixed step must be > 0 s (got {step})")
        model = loop.model
        self.loop = loop
        self.step_s = float(step)
        self.quadratures = quadratures
        self.algebraic = model.z.numel() > 0
        self._nx = model.x.numel()
        self._nq = model.quad.numel() if quadratures else 0
        self._np = model.p.numel()
        if self.algebraic:
            dae = model.explicit_dae()
            symbol = ca.MX
        else:
            dae = {"x": model.x, "p": model.p, "t": model.t, "ode": model.ode,
                   "quad": model.quad}
            symbol = ca.SX
        rhs = ca.Function("rhs", [dae["t"], dae["x"], dae["p"]], [dae["ode"], dae["quad"]])
        # y = (x, q, k) after k steps; grid = (t_start, step, h): the step from
        # t = t_start + k step is h long (h = step but for a shortened last step), so that the
        # times, hence the states, do not depend on where a call starts
        y = symbol.sym("y", self._nx + self._nq + 1)
        p, grid = symbol.sym("p", self._np), symbol.sym("grid", 3)
        x, t, h = y[:self._nx], grid[0] + y[-1] * grid[1], grid[2]

        def f(tk: ca.SX, xk: ca.SX) -> ca.SX:
            ode, quad = rhs(tk, xk, p)
            return ca.vertcat(ode, quad) if quadratures else ode

        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1[:self._nx])
        k3 = f(t + h / 2, x + h / 2 * k2[:self._nx])
        k4 = f(t + h, x + h * k3[:self._nx])
        increment = h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        y_next = ca.vertcat(y[:-1] + increment, y[-1] + 1)
        with _jit_directory(jit):
            self._step = ca.Function("rk4_step", [y, p, grid], [y_next], ["y0", "p", "grid"],
                                     ["y1"], _jit_options(jit))
        self._blocks: dict[int, _Buffered] = {}

    def _block(self, count: int) -> _Buffered:
        """``count`` steps from ``y`` (all the states after each), built on first use."""
        if count not in self._blocks:
            y = ca.MX.sym("y", self._nx + self._nq + 1)
            p, grid = ca.MX.sym("p", self._np), ca.MX.sym("grid", 3)
            accumulated = self._step.mapaccum(f"rk4_{count}", count)
            out = accumulated(y, ca.repmat(p, 1, count), ca.repmat(grid, 1, count))
            block = ca.Function(f"rk4_block_{count}", [y, p, grid], [out])
            self._blocks[count] = _Buffered(block, [0, 1, 2], [0])
        return self._blocks[count]

    def consistent(self, x: np.ndarray, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``z`` unchanged: the explicit ODE needs no algebraic variables."""
        return z

    def steps(self, y: np.ndarray, p: np.ndarray, count: int,
              grid: tuple[float, float, float]) -> np.ndarray:
        """``count`` steps from ``y = (x, q, k)`` (after ``k`` steps): step ``k`` starts at
        ``t_start + k step`` and is ``h`` long, ``grid = (t_start, step, h)`` (s). Every step's
        ``y`` as columns ((nx + nq + 1) x count), in evaluations of at most
        :data:`LARGEST_BLOCK` steps (a power of two each).

        Raises
        ------
        RuntimeError
            If an evaluation fails.
        """
        out, y = [], np.asarray(y, dtype=float)
        remaining = count
        while remaining:
            size = min(LARGEST_BLOCK, 1 << (remaining.bit_length() - 1))
            columns = self._block(size)(y, p, grid)[0].copy()
            out.append(columns)
            y = columns[:, -1]
            remaining -= size
        return np.hstack(out) if out else np.zeros((y.size, 0))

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
            y0 = np.concatenate([x, np.zeros(self._nq), [float(done)]])
            Y = self.steps(y0, p, whole_steps, (t0, h, h))
            times = t0 + (done + 1 + np.arange(whole_steps)) * h
            if count > whole_steps:  # the shortened last step
                start = Y[:, -1] if whole_steps else y0
                Y = np.hstack([Y, self._block(1)(start, p, (t0, h, last))[0].copy()])
                times = np.append(times, t1)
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
