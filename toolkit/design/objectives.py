"""The design's functionals on simulated runs, their values and their gradients.

One :class:`ScenarioRun` is one scenario simulated with the paper's law and the P_m limits, no
anti-windup (the *design model*: its sensitivities exist, :mod:`toolkit.design.gradients`), for
any values of the designed parameters. On its run:

- ``effort``: the quadrature ``pm_effort_sq`` = integral of sum_i (P_mi - P_mi0)^2 dt (pu^2 s);
- ``swing``: the largest deviation of a relative angle from the loop's post-fault equilibrium,
  ``max_t max_i |rel_i(t) - rel_i(0)|`` (rad). The adaptive loop's equilibrium after any
  disturbance is its desired point, the pre-fault angles (``dP_hat`` integrates ``s`` until it is
  0), so this is the ``peak_deviation`` of :mod:`toolkit.simulation.sensitivity`;
- ``excess``: the quadrature ``pm_excess``, the integral of the demand's squared excess beyond the
  P_m limits (pu^2 s): what the limits clip, 0 when they never act.

The swing's maximum is taken smoothly for the optimiser, by the Kreisselmeier-Steinhauser
function ``KS(v) = max v + log(sum exp(rho (v - max v))) / rho``, which lies between ``max v`` and
``max v + log(count) / rho``: its gradient is a softmax-weighted sum of the samples' gradients. A
design's reported swing is always the exact maximum.

Every functional's gradient is one adjoint direction of the run (:func:`~toolkit.design
.gradients.parameter_gradient`), returned per machine for each designed parameter. A direction
seeded on the samples costs more than one seeded on the quadratures (the backward integration
restarts at every sample whose weight is not zero: about 3 nominal runs for an effort, 20 for
a swing on ne39's d1), which is why the clipping is measured by a quadrature.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.cases.scenario import Scenario
from toolkit.design.gradients import Layout, parameter_gradient
from toolkit.design.variables import VARIABLES
from toolkit.model.closed_loop import closed_loop
from toolkit.network.operating_point import OperatingPoint
from toolkit.simulation.integrate import Simulator
from toolkit.simulation.trajectory import Trajectory

__all__ = ["DESIGN_QUADRATURES", "RHO_SWING", "Functional", "ScenarioRun", "ks"]

DESIGN_QUADRATURES = ("pm_effort_sq", "pm_excess")
"""The quadratures the design's runs integrate (and CVODES controls the error of): the effort
and what the limits clip."""

RHO_SWING = 200.0
"""Sharpness of the smooth maximum of the angle deviations, 1/rad (overestimate at most
log(count)/rho: about 0.05 rad for ne39's 9 x 1001 samples, far less where one peak stands out)."""


def ks(values: np.ndarray, rho: float) -> tuple[float, np.ndarray]:
    """The smooth maximum ``KS(v)`` and its gradient ``dKS/dv`` (softmax weights, sum 1).

    Examples
    --------
    >>> value, weights = ks(np.array([0.0, 1.0]), 100.0)
    >>> round(value, 6), weights.round(6).tolist()
    (1.0, [0.0, 1.0])
    """
    v = np.asarray(values, dtype=float)
    top = float(np.max(v))
    e = np.exp(rho * (v - top))
    total = float(np.sum(e))
    return top + float(np.log(total)) / rho, e / total


@dataclass(frozen=True)
class Functional:
    """A functional's value on a run, its exact (non-smooth) counterpart and its weights.

    Attributes
    ----------
    value : float
        The smooth value (the KS maximum, or the quadrature itself).
    exact : float
        The exact maximum (or the quadrature).
    W : numpy.ndarray
        Weights on the samples (the samples' shape).
    Q : numpy.ndarray
        Weights on the quadratures.
    """

    value: float
    exact: float
    W: np.ndarray
    Q: np.ndarray


class ScenarioRun:
    """One scenario simulated with the paper's smooth law for any designed values.

    Parameters
    ----------
    op : OperatingPoint
        The pre-fault operating point.
    scenario : Scenario
        The disturbance.
    limits : bool
        P_m limits on (clipped; the adaptive laws integrate while saturated: the paper's law).
    t_end, dt : float
        Horizon and sample step, s.
    rtol, atol : float
        CVODES tolerances.
    **fixed
        Controller parameters that are not designed (``pm_min``, ``pm_max_ratio``, ...).
    """

    def __init__(self, op: OperatingPoint, scenario: Scenario, *, limits: bool, t_end: float,
                 dt: float, rtol: float, atol: float, **fixed: float | np.ndarray) -> None:
        self.op = op
        self.scenario = scenario
        self.limits = limits
        self.loop = closed_loop(op, control="adaptive", limits=limits, anti_windup=False,
                                quadratures=DESIGN_QUADRATURES, **fixed)
        self.sim = Simulator(self.loop, scenario, t_end=t_end, dt=dt, rtol=rtol, atol=atol,
                             method="variable")
        self.layout = Layout(self.sim)
        self.pm0 = np.asarray(op.Pm0, dtype=float)[self.layout.dynamic]
        self._quad = {name: k for k, name in enumerate(self.loop.model.quad_names)}

    def parameters(self, values: Mapping[str, np.ndarray]) -> list[np.ndarray]:
        """The segments' parameter vectors with the designed values (per dynamic machine)."""
        p = self.loop.p_base.copy()
        blocks = self.loop.model.p_blocks
        for name in VARIABLES:
            if name in values:
                p[blocks[name]] = values[name]
        return self.sim.segment_parameters(p)

    def run(self, values: Mapping[str, np.ndarray]) -> Trajectory:
        """The run with the designed values (raises SimulationFailed if it fails)."""
        return self.sim.run(segment_parameters=self.parameters(values))

    # --- functionals -----------------------------------------------------------------------

    def effort(self, traj: Trajectory) -> Functional:
        """``pm_effort_sq`` (pu^2 s)."""
        Q = np.zeros(len(self._quad))
        Q[self._quad["pm_effort_sq"]] = 1.0
        value = float(traj.quadratures["pm_effort_sq"])
        return Functional(value, value, self.layout.zeros(), Q)

    def swing(self, traj: Trajectory, rho: float = RHO_SWING) -> Functional:
        """The smooth largest relative angle deviation from the desired point (rad)."""
        layout = self.layout
        ref = traj.column(traj.reference_bus)
        dyn = layout.dynamic
        others = [k for k, col in enumerate(dyn) if col != ref]
        rel = traj.delta[:, dyn] - traj.delta[:, [ref]]
        dev = rel - rel[0]
        mag = np.abs(dev[:, others])
        value, w = ks(mag.ravel(), rho)
        w = w.reshape(mag.shape) * np.sign(dev[:, others])  # d value / d dev
        W = layout.zeros()
        ref_row = None
        if ref in dyn:
            ref_row = layout.delta[int(np.flatnonzero(dyn == ref)[0])]
        for j, k in enumerate(others):
            row = layout.delta[k]
            W[row] += w[:, j]
            W[row, 0] -= w[:, j].sum()
            if ref_row is not None:
                W[ref_row] -= w[:, j]
                W[ref_row, 0] += w[:, j].sum()
        return Functional(value, float(np.max(mag)), W, np.zeros(len(self._quad)))

    def excess(self, traj: Trajectory) -> Functional:
        """``pm_excess`` (pu^2 s): the demand's squared excess beyond the P_m limits."""
        Q = np.zeros(len(self._quad))
        Q[self._quad["pm_excess"]] = 1.0
        value = float(traj.quadratures["pm_excess"])
        return Functional(value, value, self.layout.zeros(), Q)

    def gradient(self, values: Mapping[str, np.ndarray],
                 functionals: Sequence[Functional]) -> list[dict[str, np.ndarray]]:
        """Per functional, the gradient with respect to every designed parameter of every
        dynamic machine (units of the functional per unit of the parameter)."""
        params = self.parameters(values)
        total = parameter_gradient(self.sim, params, [(f.W, f.Q) for f in functionals])
        blocks = self.loop.model.p_blocks
        return [{name: total[blocks[name], j].copy() for name in VARIABLES}
                for j in range(len(functionals))]
