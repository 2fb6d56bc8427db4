"""Sensitivities of trajectories and of scalar metrics to controller and plant parameters.

The sensitivities differentiate the very function that simulates (:attr:`Simulator.run_function`,
casadi integrators chained across events), in one of two modes:

- ``forward``: CVODES/IDAS forward sensitivities, one sensitivity system (the size of the state)
  per parameter, integrated with the state. They give the sampled trajectories' derivatives and
  every metric's gradient. Cost: about ``1 + c n_theta`` nominal runs (``c`` between 2 and 5 here:
  a directional derivative of the right-hand side per parameter and step, and the sensitivities
  in the error control), so O(n_theta * T_run(N)) in time and O(samples * (outputs) * n_theta)
  in memory for the trajectory sensitivities; the right choice for a few parameters.
- ``adjoint``: reverse mode, CVODES/IDAS adjoint sensitivities: a forward run with checkpoints,
  then one backward integration of the adjoint system (the size of the state) per metric, whose
  quadratures ``lambda^T df/dp`` give the derivative with respect to the *whole* parameter vector
  at once. Cost: about ``1 + c' n_metrics`` nominal runs (``c'`` about 2 to 4), independent of the
  number of parameters, so O(n_metrics * T_run(N)); the right choice for one metric against many
  parameters (every machine's gains: 2N parameters). The trajectories' sensitivities are then
  computed (by the forward mode) only when they are asked for.

Switching right-hand sides (the primitive controller; the adaptive laws with anti-windup and the
limits, the default of :func:`~toolkit.model.closed_loop.closed_loop`) are integrated with fixed
RK4 steps (:class:`~toolkit.simulation.integrate.Simulator`), and both modes then differentiate
that scheme (casadi's ``rk`` integrator) with the switches held where they fall: the derivative
leaves out how the switching instants move. Where the switches are isolated that is what central
differences give while their step moves no switch (a test: ne39 d1, C_max = 0.5 pu, within 3e-4
relative at a step of 1e-4). Where the solution slides along a limit (the switch flips from step
to step) the held-switch linearisation is not the trajectory's and the derivatives are
meaningless: ne39 d1 with the constants of ``grac certify ne39 --scenario d1 --auto`` gives an
elasticity of ``angle_error`` to ``k1`` of -2.3e4 against 1.6 by central differences. Build the
loop with ``anti_windup=False`` (the paper's smooth law, the CVODES/IDAS sensitivities above;
``grac sensitivity`` does so unless given ``--anti-windup``).

The derivative functions are built once per simulator and cached (forward: per number of
parameters; adjoint: per set of metrics), so a second call costs only their evaluation; the
parameters themselves are data (seeds), not part of the cached function. Finite differences are
used only by the tests, to check both modes.

Parameters (``wrt`` names):

- a controller parameter (``k1``, ``k2``, ``epsilon``, ``beta``, ``c_max``, ``pm_max_ratio``,
  ``pm_min``) or a plant parameter (``M``, ``D``): the common value of all machines when they share
  one value, else a scale factor on all of them (nominal 1);
- ``NAME@BUS``: that parameter of the machine at BUS only;
- ``x@F-T``: the series reactance of branch F-T (all its circuits together, pu), changed in the
  networks after the first event only: the pre-fault operating point (dispatch, angles, EMFs) is
  held, so the derivative is that of the disturbed system's response to an error in the
  post-disturbance network model. ``lines`` expands to every branch. Classical model (reduced
  or sparse network formulation).

Metrics: ``angle_error`` (integral of sum x1^2, rad^2 s), ``peak_deviation`` (largest
``|rel(t) - rel(0)|`` of any machine, rad, relative to the reference machine; its derivative is
that of the sample where the peak is), ``pm_effort`` (integral of sum |P_m - P_m0|, pu s),
``pm_effort_sq`` (integral of sum (P_m - P_m0)^2, pu^2 s: the effort ``grac design``
minimises), ``pm_excess`` (integral of the demand's squared excess beyond the P_m limits, pu^2
s: :data:`~toolkit.model.closed_loop.QUADRATURES`). The integral metrics are quadratures of the
loop: it must be built with the ones asked for (``closed_loop(..., quadratures=...)``; by default
it integrates ``angle_error`` and ``pm_effort``).

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.model.closed_loop import closed_loop
>>> from toolkit.network import operating_point
>>> op = operating_point(load_case("smib"))
>>> loop = closed_loop(op, control="adaptive", anti_windup=False)  # the paper's smooth law
>>> sim = Simulator(loop, op.case.scenario("f1"), t_end=1.0)
>>> fwd = sensitivities(sim, "k1,k2")
>>> adj = sensitivities(sim, "k1,k2", method="adjoint")
>>> bool(np.allclose(fwd.gradient["angle_error"], adj.gradient["angle_error"], rtol=1e-4))
True
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np
from pandapower.pypower.idx_brch import BR_X, F_BUS, T_BUS

from toolkit.errors import InputError
from toolkit.model.network import bus_structure, internal_network_derivative, live_buses
from toolkit.model.parameters import PARAMETERS_BY_NAME
from toolkit.network.reduction import branch_derivative
from toolkit.simulation.events import Segment
from toolkit.simulation.integrate import SimulationFailed, Simulator
from toolkit.simulation.trajectory import Trajectory

METRICS = ("angle_error", "peak_deviation", "pm_effort", "pm_effort_sq", "pm_excess")
"""The scalar metrics."""
METRIC_UNITS = {"angle_error": "rad^2 s", "peak_deviation": "rad", "pm_effort": "pu s",
                "pm_effort_sq": "pu^2 s", "pm_excess": "pu^2 s"}
"""Units of the metrics."""
METHODS = ("forward", "adjoint")
"""The differentiation modes."""
#: most entries of the output Jacobian (samples x outputs x parameters, 8 bytes each) that one
#: sensitivity run may build: 50 million entries are 0.4 GB
MAX_JACOBIAN_ENTRIES = 50_000_000

_CONTROL = tuple(p for p in PARAMETERS_BY_NAME if p not in ("c_hat0", "dp_hat0"))
_PLANT = ("M", "D", "tau")
#: the integral metrics: quadratures of the model (``q``), at the position the loop gives them
_QUADRATURE_METRICS = ("angle_error", "pm_effort", "pm_effort_sq", "pm_excess")


def _quadrature_index(sim: Simulator, metric: str) -> int:
    """The position of an integral metric in the loop's quadratures (InputError if the loop was
    built without it)."""
    names = sim.loop.model.quad_names
    if metric not in names:
        raise InputError(f"the closed loop does not integrate {metric!r} (it integrates "
                         f"{', '.join(names)}): build it with quadratures that include it")
    return names.index(metric)


@dataclass(frozen=True)
class Direction:
    """One parameter to differentiate with respect to.

    The derivative of the segment parameter vectors is stored sparsely (a gain touches one entry
    per machine, not the whole vector), so 2N directions on a large network stay small.

    Attributes
    ----------
    name : str
        The ``wrt`` name.
    value : float
        Its nominal value (1 for a scale factor), in ``unit``.
    unit : str
        Its unit.
    entries : tuple of (numpy.ndarray, numpy.ndarray)
        For every segment, the indices into the parameter vector and the values of
        d p_k / d theta there (units of the parameters per unit of theta).
    size : int
        Length of the parameter vector.
    """

    name: str
    value: float
    unit: str
    entries: tuple[tuple[np.ndarray, np.ndarray], ...]
    size: int

    @property
    def dp(self) -> list[np.ndarray]:
        """d p_k / d theta for every segment k, as dense vectors of length :attr:`size`."""
        out = []
        for index, values in self.entries:
            dp = np.zeros(self.size)
            dp[index] = values
            out.append(dp)
        return out


def _sparse(dp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    index = np.flatnonzero(dp)
    return index, dp[index].copy()


def _branches(sim: Simulator) -> dict[str, list[int]]:
    pf = sim.loop.op.power_flow
    table = pf.branch_table
    out: dict[str, list[int]] = {}
    for row in range(table.shape[0]):
        if table[row, 10].real <= 0:  # BR_STATUS
            continue
        f = int(pf.bus_number[int(table[row, F_BUS].real)])
        t = int(pf.bus_number[int(table[row, T_BUS].real)])
        out.setdefault(f"{min(f, t)}-{max(f, t)}", []).append(row)
    return out


def _network_derivative(sim: Simulator, seg: Segment, rows: list[int], dp: np.ndarray) -> None:
    """Put d(network parameters)/dx of branch-table ``rows`` in segment ``seg`` into ``dp``."""
    model, op = sim.loop.model, sim.loop.op
    if "G" in model.p_blocks:  # reduced network: the exact derivative of the Kron reduction
        dY = internal_network_derivative(op, seg.state, rows)
        dp[model.p_blocks["G"]] = dY.real.ravel(order="F")
        dp[model.p_blocks["B"]] = dY.imag.ravel(order="F")
        return
    # sparse formulation: the branches' stamps on the bus matrix, on the model's pattern
    structure = bus_structure(op)
    live = live_buses(op)
    dY = branch_derivative(op.power_flow, rows, seg.state).tocsc()[live][:, live].tocoo()
    n = live.size
    keys = structure.cols.astype(np.int64) * n + structure.rows
    at = np.searchsorted(keys, dY.col.astype(np.int64) * n + dY.row)
    values = np.zeros(keys.size, dtype=complex)
    np.add.at(values, at, dY.data)
    dp[model.p_blocks["Ybus_r"]] = values.real
    dp[model.p_blocks["Ybus_i"]] = values.imag


def directions(sim: Simulator, wrt: str | list[str]) -> list[Direction]:
    """Parse parameter names (see the module docstring) into :class:`Direction` objects.

    Parameters
    ----------
    sim : Simulator
        The simulator whose parameter vectors the directions perturb.
    wrt : str or list of str
        Parameter names, comma-separated in a string.

    Returns
    -------
    list of Direction
        One per name (``lines`` expands to every in-service branch).

    Raises
    ------
    InputError
        For an unknown name or bus, or a line reactance with the two-axis model.
    """
    names = [w.strip() for w in (wrt.split(",") if isinstance(wrt, str) else wrt) if w.strip()]
    if not names:
        raise InputError("give at least one parameter to differentiate with respect to")
    model = sim.loop.model
    nseg = len(sim.segments)
    base = sim.loop.p_base
    branches = _branches(sim)
    out: list[Direction] = []
    expanded: list[str] = []
    for name in names:
        expanded += [f"x@{b}" for b in branches] if name == "lines" else [name]
    for name in expanded:
        head, _, where = name.partition("@")
        if head == "x":
            if model.kind != "classical":
                raise InputError("line reactance sensitivities need the classical model")
            key = "-".join(str(v) for v in sorted(int(b) for b in where.split("-"))) \
                if where.count("-") == 1 and where.replace("-", "").isdigit() else None
            if key is None or key not in branches:
                raise InputError(f"there is no in-service branch {where!r} (give x@F-T)")
            rows = branches[key]
            dps = []
            first_event = sim.segments[0].t1 if nseg > 1 else np.inf
            for seg in sim.segments:
                dp = np.zeros(base.size)
                if seg.t0 >= first_event - 1e-12:
                    _network_derivative(sim, seg, rows, dp)
                dps.append(_sparse(dp))
            x0 = float(sim.loop.op.power_flow.branch_table[rows[0], BR_X].real)
            out.append(Direction(f"x@{key}", x0, "pu", tuple(dps), base.size))
            continue
        if head not in _CONTROL and head not in _PLANT:
            known = ", ".join((*_CONTROL, *_PLANT, "x@F-T", "lines"))
            raise InputError(f"cannot differentiate with respect to {name!r} (known: {known})")
        block = model.p_blocks[head]
        values = base[block]
        unit = PARAMETERS_BY_NAME[head].unit if head in PARAMETERS_BY_NAME else \
            {"M": "pu s^2/rad", "D": "pu s/rad", "tau": "s"}[head]
        dp = np.zeros(base.size)
        if where:
            try:
                k = model.dynamic_buses.index(int(where))
            except ValueError:
                raise InputError(f"no controlled machine at bus {where!r}") from None
            dp[block.start + k] = 1.0
            value = float(values[k])
        elif np.allclose(values, values[0]):
            dp[block] = 1.0
            value = float(values[0])
        else:
            dp[block] = values
            value, unit = 1.0, "scale"
        out.append(Direction(name, value, unit, (_sparse(dp),) * nseg, base.size))
    return out


@dataclass(frozen=True)
class Sensitivities:
    """Trajectory and metric sensitivities of one run.

    Attributes
    ----------
    directions : list of Direction
        The parameters.
    trajectory : Trajectory
        The nominal run.
    metrics : dict of str to float
        Nominal values: ``peak_deviation`` and the loop's integral metrics (:data:`METRIC_UNITS`).
    gradient : dict of str to numpy.ndarray
        d metric / d theta for every direction (metric unit per parameter unit), for the metrics
        asked for (all by default).
    method : str
        ``forward`` or ``adjoint``: how the gradients were computed.
    """

    directions: list[Direction]
    trajectory: Trajectory
    metrics: dict[str, float]
    gradient: dict[str, np.ndarray]
    method: str
    _trajectory_sensitivities: Callable[[], tuple[np.ndarray, np.ndarray, np.ndarray]] = field(
        repr=False, compare=False
    )

    @cached_property
    def _forward(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._trajectory_sensitivities()

    @property
    def d_delta(self) -> np.ndarray:
        """Forward sensitivities of the sampled angles, rad per unit of each parameter.

        Shape (N samples, n machines, n directions); an infinite bus has zero. After the adjoint
        method they are computed (forward mode) on first access.
        """
        return self._forward[0]

    @property
    def d_omega(self) -> np.ndarray:
        """Forward sensitivities of the sampled speeds, rad/s per unit of each parameter
        (shape as :attr:`d_delta`)."""
        return self._forward[1]

    @property
    def d_pm(self) -> np.ndarray:
        """Forward sensitivities of the sampled mechanical powers, pu per unit of each parameter
        (shape as :attr:`d_delta`)."""
        return self._forward[2]

    def elasticity(self, metric: str) -> np.ndarray:
        """Normalised sensitivities ``(theta / J) dJ/dtheta`` (dimensionless)."""
        value = self.metrics[metric]
        nominal = np.array([d.value for d in self.directions])
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(value != 0, nominal * self.gradient[metric] / value, np.nan)

    def ranked(self, metric: str = "angle_error") -> list[tuple[str, float, float, float]]:
        """``(name, value, dJ/dtheta, elasticity)`` sorted by decreasing ``|elasticity|``."""
        e = self.elasticity(metric)
        rows = [
            (d.name, d.value, float(g), float(el))
            for d, g, el in zip(self.directions, self.gradient[metric], e, strict=True)
        ]
        return sorted(rows, key=lambda r: -abs(r[3]) if np.isfinite(r[3]) else 0.0)


def _peak(traj: Trajectory) -> tuple[float, int, int, float]:
    rel = traj.relative_angles()
    dev = rel - rel[0]
    mag = np.abs(dev)
    mag[:, traj.column(traj.reference_bus)] = -1.0
    k, j = np.unravel_index(int(np.argmax(mag)), mag.shape)
    return float(mag[k, j]), int(k), int(j), float(np.sign(dev[k, j]))


# --- derivative functions, built once per simulator -----------------------------------------

_CACHE: weakref.WeakKeyDictionary[Simulator, dict[tuple, ca.Function]] = (
    weakref.WeakKeyDictionary()
)


def nominal_graph(sim: Simulator) -> tuple[list[ca.MX], ca.MX, ca.MX]:
    """Symbolic inputs of the run function and its outputs, with the run's graph inlined.

    Inlining lets the derivative share the nominal integrations with the nominal outputs (one
    function returns both), instead of calling a derivative function that integrates again.
    """
    run = sim.run_function
    inputs = [ca.MX.sym(run.name_in(i), run.sparsity_in(i)) for i in range(run.n_in())]
    try:
        samples, q = run.call(inputs, True, False)
    except RuntimeError:  # not an MX function: keep it as one call
        samples, q = run.call(inputs)
    return inputs, samples, q


def derivative_function(
    sim: Simulator, method: str, count: int, metrics: Sequence[str] = ()
) -> ca.Function:
    """The casadi function of a simulator's run and its derivatives (built once, cached).

    Parameters
    ----------
    sim : Simulator
        The simulator.
    method : str
        ``forward`` or ``adjoint``.
    count : int
        Forward: the number of parameters (forward directions). Adjoint: ignored (the number of
        adjoint directions is the number of metrics).
    metrics : sequence of str
        Adjoint only: the metrics, one adjoint direction each; ``peak_deviation`` takes its seed
        (the sampled outputs' weights) as an input, since the peak's sample is known only after
        the run.

    Raises
    ------
    InputError
        For an unknown method or metric.

    Returns
    -------
    casadi.Function
        Forward: ``(x0, z0, p_0.., seed_0..) -> (samples, q, d_samples, d_q)`` with ``seed_k``
        the parameter vector's derivative in segment k (n_p x count), ``d_samples`` (samples
        entries, column-major, x count) and ``d_q`` (quadratures x count). Adjoint:
        ``(x0, z0, p_0.. [, w_samples]) -> (samples, q, g_0..)`` with ``g_k`` the gradient of
        every metric with respect to segment k's parameter vector (n_p x metrics).
    """
    if method not in METHODS:
        raise InputError(f"unknown sensitivity method {method!r} (known: {', '.join(METHODS)})")
    if method == "adjoint" and (not metrics or any(m not in METRICS for m in metrics)):
        raise InputError(f"the adjoint needs metrics among {', '.join(METRICS)} (got {metrics!r})")
    key = (method, int(count)) if method == "forward" else (method, tuple(metrics))
    cache = _CACHE.setdefault(sim, {})
    if key in cache:
        return cache[key]
    inputs, samples, q = nominal_graph(sim)
    params = inputs[2:]
    if method == "forward":
        seeds = [ca.MX.sym(f"seed_{k}", p.numel(), count) for k, p in enumerate(params)]
        zero = [ca.MX(inputs[0].sparsity().size1(), 1), ca.MX(inputs[1].sparsity().size1(), 1)]
        sens = ca.forward([samples, q], inputs,
                          [zero + [s[:, j] for s in seeds] for j in range(count)])
        d_samples = ca.horzcat(*[ca.vec(d[0]) for d in sens])
        d_q = ca.horzcat(*[d[1] for d in sens])
        function = ca.Function(f"forward{count}_run", [*inputs, *seeds],
                               [samples, q, d_samples, d_q])
    else:
        extra = []
        weights = []
        for metric in metrics:
            if metric == "peak_deviation":
                w = ca.MX.sym("w_samples", samples.sparsity().size1(), samples.sparsity().size2())
                extra.append(w)
                weights.append([w, ca.MX(q.sparsity().size1(), 1)])
            else:
                seed = np.zeros(q.sparsity().size1())
                seed[_quadrature_index(sim, metric)] = 1.0
                weights.append([ca.MX(samples.sparsity().size1(), samples.sparsity().size2()),
                                ca.MX(ca.DM(seed))])
        adj = ca.reverse([samples, q], inputs, weights)
        grads = [ca.horzcat(*[a[2 + k] for a in adj]) for k in range(len(params))]
        function = ca.Function(f"adjoint{len(metrics)}_run", [*inputs, *extra],
                               [samples, q, *grads])
    cache[key] = function
    return function


def _evaluate(function: ca.Function, method: str, *args) -> list:
    """Evaluate a derivative function; an integrator failure becomes :class:`SimulationFailed`."""
    try:
        return function(*args)
    except RuntimeError as error:
        lines = [line for line in str(error).splitlines() if "returned" in line]
        reason = (lines[-1] if lines else str(error).splitlines()[-1]).split(": ")[-1][:160]
        hint = ("; the forward method solves no backward problem" if method == "adjoint"
                else "; try fewer parameters or the adjoint method")
        raise SimulationFailed(
            f"the {method} sensitivity integration failed ({reason.strip()}){hint}"
        ) from None


def _seed_matrices(dirs: list[Direction], nseg: int) -> list[np.ndarray]:
    seeds = []
    for k in range(nseg):
        D = np.zeros((dirs[0].size, len(dirs)))
        for j, d in enumerate(dirs):
            index, values = d.entries[k]
            D[index, j] = values
        seeds.append(D)
    return seeds


def _output_rows(sim: Simulator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows of the angles, speeds and mechanical powers in the run function's samples."""
    model = sim.loop.model
    nx, nz = model.x.numel(), model.z.numel()
    xb = model.x_blocks
    rows = np.arange(nx + nz + len(model.buses))
    return rows[xb["delta"]], rows[xb["omega"]], rows[nx + nz:]


def _check_jacobian_size(sim: Simulator, count: int) -> None:
    model = sim.loop.model
    entries = sim.n_samples * (2 * int(np.sum(sim.loop.op.case.dynamic)) + len(model.buses)) \
        * count
    if entries > MAX_JACOBIAN_ENTRIES:
        raise InputError(
            f"the sensitivities of {sim.n_samples:,} samples to {count} parameters need "
            f"{entries:,} Jacobian entries, more than the limit of {MAX_JACOBIAN_ENTRIES:,}: "
            "take fewer parameters or a shorter end time (or the adjoint method, which gives "
            "the metrics' gradients without them)"
        )


def _forward(sim: Simulator, dirs: list[Direction]) -> tuple[np.ndarray, np.ndarray, tuple]:
    """Forward mode: samples, quadratures and (d_delta, d_omega, d_pm, d_q)."""
    _check_jacobian_size(sim, len(dirs))
    function = derivative_function(sim, "forward", len(dirs))
    p0 = sim.segment_parameters()
    seeds = _seed_matrices(dirs, len(p0))
    s_val, q_val, d_s, d_q = _evaluate(function, "forward", sim.loop.x0, sim.loop.z0, *p0,
                                       *seeds)
    s_val = np.asarray(s_val)
    rows_total, N = s_val.shape
    jac = np.asarray(d_s).reshape(N, rows_total, len(dirs))  # vec: column-major, sample-major
    r_delta, r_omega, r_pm = _output_rows(sim)
    dyn = np.asarray(sim.loop.op.case.dynamic)
    n = dyn.size
    d_delta = np.zeros((N, n, len(dirs)))
    d_omega = np.zeros((N, n, len(dirs)))
    d_delta[:, dyn] = jac[:, r_delta]
    d_omega[:, dyn] = jac[:, r_omega]
    d_pm = jac[:, r_pm]
    return s_val, np.asarray(q_val).ravel(), (d_delta, d_omega, d_pm, np.asarray(d_q))


def _peak_weights(sim: Simulator, traj: Trajectory, shape: tuple[int, int]) -> np.ndarray:
    """Weights on the sampled outputs whose inner product is the peak deviation (near it)."""
    _, k, j, sign = _peak(traj)
    ref = traj.column(traj.reference_bus)
    dyn = np.asarray(sim.loop.op.case.dynamic)
    r_delta = _output_rows(sim)[0]
    row_of = {int(col): int(r_delta[i]) for i, col in enumerate(np.flatnonzero(dyn))}
    w = np.zeros(shape)
    for col, s in ((j, sign), (ref, -sign)):
        if col in row_of:  # an infinite bus's angle does not move
            w[row_of[col], k] += s
            w[row_of[col], 0] -= s
    return w


def sensitivities(
    sim: Simulator,
    wrt: str | list[str],
    method: str = "forward",
    metrics: Sequence[str] | None = None,
) -> Sensitivities:
    """Gradients of the metrics and sensitivities of the trajectory.

    Parameters
    ----------
    sim : Simulator
        A built simulator (closed loop, scenario, grid). Its derivative functions are built on
        the first call and reused by the next ones.
    wrt : str or list of str
        Parameter names (see the module docstring), comma-separated in a string.
    method : str
        ``forward`` (forward sensitivities: cost grows with the number of parameters, about
        ``1 + c n_theta`` nominal runs; the trajectories' sensitivities come with them) or
        ``adjoint`` (reverse mode: about ``1 + c' n_metrics`` nominal runs whatever the number
        of parameters; the trajectories' sensitivities are computed by forward mode only if
        :attr:`Sensitivities.d_delta` and the like are read).
    metrics : sequence of str, optional
        The metrics whose gradients to compute (by default ``peak_deviation`` and the integral
        metrics the loop integrates, its ``model.quad_names``); with the
        adjoint method each costs one backward integration, and ``peak_deviation`` also a
        nominal run first (to find the peak's sample).

    Returns
    -------
    Sensitivities
        The nominal run, metric values and gradients.

    Raises
    ------
    InputError
        For an unknown method, metric or parameter, or (forward mode) a trajectory Jacobian of
        more than :data:`MAX_JACOBIAN_ENTRIES` entries.
    SimulationFailed
        If an integration fails (for one, the backward IDAS problem of the reduced two-axis
        model on d1 exceeds the step limit: the forward method then works).
    """
    if method not in METHODS:
        raise InputError(f"unknown sensitivity method {method!r} (known: {', '.join(METHODS)})")
    if metrics is None:
        metrics = [m for m in METRICS if m not in _QUADRATURE_METRICS
                   or m in sim.loop.model.quad_names]
    wanted = tuple(metrics)
    for metric in wanted:
        if metric not in METRICS:
            raise InputError(f"unknown metric {metric!r} (known: {', '.join(METRICS)})")
    if not wanted:
        raise InputError("give at least one metric to differentiate")
    for metric in wanted:
        if metric in _QUADRATURE_METRICS:
            _quadrature_index(sim, metric)
    dirs = directions(sim, wrt)
    p0 = sim.segment_parameters()
    gradient: dict[str, np.ndarray] = {}
    if method == "forward":
        s_val, q_val, (d_delta, d_omega, d_pm, d_q) = _forward(sim, dirs)
        traj = sim.trajectory(s_val, q_val, p0[0])
        for metric in wanted:
            if metric in _QUADRATURE_METRICS:
                gradient[metric] = d_q[_quadrature_index(sim, metric)]
        if "peak_deviation" in wanted:
            _, k, j, sign = _peak(traj)
            ref = traj.column(traj.reference_bus)
            d_rel = (d_delta[:, j] - d_delta[:, ref]) - (d_delta[0, j] - d_delta[0, ref])
            gradient["peak_deviation"] = sign * d_rel[k]

        def trajectory_sensitivities() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return d_delta, d_omega, d_pm
    else:
        order = [m for m in METRICS if m in wanted]
        function = derivative_function(sim, "adjoint", len(dirs), order)
        extra = []
        if "peak_deviation" in order:
            traj = sim.run(segment_parameters=p0)
            extra.append(_peak_weights(sim, traj, function.size_in(len(p0) + 2)))
        s_val, q_val, *grads = _evaluate(function, "adjoint", sim.loop.x0, sim.loop.z0, *p0,
                                         *extra)
        s_val, q_val = np.asarray(s_val), np.asarray(q_val).ravel()
        traj = sim.trajectory(s_val, q_val, p0[0])
        grads = [np.asarray(g).reshape(-1, len(order)) for g in grads]
        for m, metric in enumerate(order):
            gradient[metric] = np.array([
                sum(float(values @ g[index, m]) for (index, values), g in
                    zip(d.entries, grads, strict=True))
                for d in dirs
            ])

        def trajectory_sensitivities() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return _forward(sim, dirs)[2][:3]
    values = {"peak_deviation": _peak(traj)[0]}
    values.update({name: float(q_val[k]) for k, name in enumerate(sim.loop.model.quad_names)})
    return Sensitivities(dirs, traj, values, {m: gradient[m] for m in wanted}, method,
                         trajectory_sensitivities)


def metric_values(traj: Trajectory) -> dict[str, float]:
    """The metrics of a trajectory (for finite-difference checks).

    Parameters
    ----------
    traj : Trajectory
        A simulated run.

    Returns
    -------
    dict of str to float
        ``peak_deviation`` and the integral metrics the run integrated (units in
        :data:`METRIC_UNITS`).
    """
    return {"peak_deviation": _peak(traj)[0], **traj.quadratures}
