"""Gradients of weighted sums of a run's samples and quadratures, by the adjoint of the run.

A design objective or constraint on one scenario is a functional of the simulated run: a
quadrature (the effort ``pm_effort_sq``), or a smooth aggregate of the sampled outputs (a
Kreisselmeier-Steinhauser maximum of the angle deviations).
To first order each is ``J ~ sum W * samples + sum Q * q`` with the weights ``W`` and ``Q`` its
derivative with respect to the samples and the quadratures at the current run, so its gradient
with respect to the parameters is that of the weighted sum: one reverse-mode (adjoint)
derivative of :attr:`~toolkit.simulation.integrate.Simulator.run_function`, the casadi function
that simulates (CVODES adjoint sensitivities across the events). Several functionals of one run
are several adjoint directions of one call: one forward integration with checkpoints and one
backward integration per direction, whatever the number of parameters (``k1``, ``k2``,
``epsilon``, ``beta``, ``c_max`` of every machine: 5N of them).

Cost: one call is about 1 + c' n_directions nominal runs (c' about 3 to 6 at the tolerances of a
design), O(n_directions T_run(N)); the function is built once per simulator and number of
directions (:func:`adjoint_function`).

The run must be of a smooth right-hand side (the paper's law, ``anti_windup=False``; with or
without the P_m limits, whose clipping is Lipschitz and whose kinks are crossed transversally):
the switching anti-windup rule has no meaningful derivative where the solution slides along a
limit (:mod:`toolkit.simulation.sensitivity`).
"""

from __future__ import annotations

import weakref

import casadi as ca
import numpy as np

from toolkit.simulation.integrate import SimulationFailed, Simulator
from toolkit.simulation.sensitivity import nominal_graph

__all__ = ["Layout", "adjoint_function", "parameter_gradient"]

_CACHE: weakref.WeakKeyDictionary[Simulator, dict[int, ca.Function]] = (
    weakref.WeakKeyDictionary())


class Layout:
    """Where the angles and mechanical powers of the dynamic machines sit in the samples.

    The run function's samples stack, per sample (column), the states, the algebraic variables
    and the mechanical power of every machine (rows).

    Attributes
    ----------
    rows, columns : int
        Shape of the samples matrix.
    delta : numpy.ndarray of int
        Row of each dynamic machine's angle.
    pm : numpy.ndarray of int
        Row of each dynamic machine's mechanical power (after the limits when they are on).
    dynamic : numpy.ndarray of int
        Case indices of the dynamic machines.
    """

    def __init__(self, sim: Simulator) -> None:
        model = sim.loop.model
        nx, nz = model.x.numel(), model.z.numel()
        self.dynamic = np.flatnonzero(np.asarray(sim.loop.op.case.dynamic))
        self.rows = nx + nz + len(model.buses)
        self.columns = sim.n_samples
        block = model.x_blocks["delta"]
        self.delta = np.arange(block.start, block.stop)
        self.pm = nx + nz + self.dynamic

    def zeros(self) -> np.ndarray:
        """A weight matrix of the samples' shape."""
        return np.zeros((self.rows, self.columns))


def adjoint_function(sim: Simulator, directions: int) -> ca.Function:
    """``(x0, z0, p_0.., W_0.., Q_0..) -> (g_0..)``: the gradients of ``sum W_j * samples +
    Q_j . q`` with respect to every segment's parameter vector (``g_k``: n_p x directions).

    Built once per simulator and number of directions and cached.
    """
    cache = _CACHE.setdefault(sim, {})
    if directions in cache:
        return cache[directions]
    inputs, samples, q = nominal_graph(sim)
    shape = samples.sparsity()
    W = [ca.MX.sym(f"W_{j}", shape.size1(), shape.size2()) for j in range(directions)]
    Q = [ca.MX.sym(f"Q_{j}", q.sparsity().size1()) for j in range(directions)]
    adj = ca.reverse([samples, q], inputs, [[W[j], Q[j]] for j in range(directions)])
    params = inputs[2:]
    grads = [ca.horzcat(*[a[2 + k] for a in adj]) for k in range(len(params))]
    function = ca.Function(f"design_adjoint{directions}", [*inputs, *W, *Q], grads)
    cache[directions] = function
    return function


def parameter_gradient(sim: Simulator, segment_parameters: list[np.ndarray],
                       weights: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """The gradient of each weighted functional with respect to the base parameter vector.

    Parameters
    ----------
    sim : Simulator
        The simulator (a smooth loop).
    segment_parameters : list of numpy.ndarray
        The parameter vector of every segment (:meth:`Simulator.segment_parameters`).
    weights : list of (numpy.ndarray, numpy.ndarray)
        Per functional, the sample weights ``W`` (the samples' shape) and quadrature weights
        ``Q``.

    Returns
    -------
    numpy.ndarray
        ``(n_p, len(weights))``: the derivative with respect to each entry of the parameter
        vector, summed over the segments (the controller's parameters are the same in every
        segment; the network blocks differ per segment and are not design variables).

    Raises
    ------
    SimulationFailed
        If the forward or the backward integration fails.
    """
    function = adjoint_function(sim, len(weights))
    args = [sim.loop.x0, sim.loop.z0, *segment_parameters, *(w for w, _ in weights),
            *(q for _, q in weights)]
    try:
        grads = function(*args)
    except RuntimeError as error:
        lines = [line for line in str(error).splitlines() if "returned" in line]
        reason = (lines[-1] if lines else str(error).splitlines()[-1]).split(": ")[-1][:160]
        raise SimulationFailed(f"the adjoint integration of a design objective failed "
                               f"({reason.strip()})") from None
    if not isinstance(grads, list | tuple):
        grads = [grads]
    total = np.zeros((segment_parameters[0].size, len(weights)))
    for g in grads:
        total += np.asarray(g).reshape(total.shape)
    return total
