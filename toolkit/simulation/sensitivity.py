"""Sensitivities of trajectories and of scalar metrics to controller and plant parameters.

The sensitivities differentiate the very function that simulates (:attr:`Simulator.run_function`,
casadi integrators chained across events): the trajectory sensitivities are CVODES/IDAS forward
sensitivities; the gradients of the integral metrics can also be computed by the adjoint
(backward) method. Finite differences are used only by the tests, to check them.

Parameters (``--wrt`` names):

- a controller parameter (``k1``, ``k2``, ``epsilon``, ``beta``, ``c_max``, ``pm_max_ratio``,
  ``pm_min``) or a plant parameter (``M``, ``D``): the common value of all machines when they share
  one value, else a scale factor on all of them (nominal 1);
- ``NAME@BUS``: that parameter of the machine at BUS only;
- ``x@F-T``: the series reactance of branch F-T (all its circuits together, pu), changed in the
  networks after the first event only: the pre-fault operating point (dispatch, angles, EMFs) is
  held, so the derivative is that of the disturbed system's response to an error in the
  post-disturbance network model. ``lines`` expands to every branch. Classical model only.

Metrics: ``angle_error`` (integral of sum x1^2, rad^2 s), ``peak_deviation`` (largest
``|rel(t) - rel(0)|`` of any machine, rad, relative to the reference machine; its derivative is
that of the sample where the peak is), ``pm_effort`` (integral of sum |P_m - P_m0|, pu s).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from pandapower.pypower.idx_brch import BR_X, F_BUS, T_BUS

from toolkit.errors import InputError
from toolkit.model.network import internal_network_derivative
from toolkit.model.parameters import PARAMETERS_BY_NAME
from toolkit.simulation.integrate import Simulator
from toolkit.simulation.trajectory import Trajectory

METRICS = ("angle_error", "peak_deviation", "pm_effort")
"""The scalar metrics."""
METRIC_UNITS = {"angle_error": "rad^2 s", "peak_deviation": "rad", "pm_effort": "pu s"}
"""Units of the metrics."""
#: most entries of the output Jacobian (samples x outputs x parameters, 8 bytes each) that one
#: sensitivity run may build: 50 million entries are 0.4 GB
MAX_JACOBIAN_ENTRIES = 50_000_000

_CONTROL = tuple(p for p in PARAMETERS_BY_NAME if p not in ("c_hat0", "dp_hat0"))
_PLANT = ("M", "D", "tau")


@dataclass(frozen=True)
class Direction:
    """One parameter to differentiate with respect to.

    Attributes
    ----------
    name : str
        The ``--wrt`` name.
    value : float
        Its nominal value (1 for a scale factor).
    unit : str
        Its unit.
    dp : list of numpy.ndarray
        d p_k / d theta for every segment k.
    """

    name: str
    value: float
    unit: str
    dp: list[np.ndarray]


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


def directions(sim: Simulator, wrt: str | list[str]) -> list[Direction]:
    """Parse ``--wrt`` names into :class:`Direction` objects for a simulator.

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
                    dY = internal_network_derivative(sim.loop.op, seg.state, rows)
                    dp[model.p_blocks["G"]] = dY.real.ravel(order="F")
                    dp[model.p_blocks["B"]] = dY.imag.ravel(order="F")
                dps.append(dp)
            x0 = float(sim.loop.op.power_flow.branch_table[rows[0], BR_X].real)
            out.append(Direction(f"x@{key}", x0, "pu", dps))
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
        out.append(Direction(name, value, unit, [dp.copy() for _ in range(nseg)]))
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
        Nominal metric values (units in :data:`METRIC_UNITS`).
    gradient : dict of str to numpy.ndarray
        d metric / d theta for every direction.
    d_delta, d_omega, d_pm : numpy.ndarray
        Forward sensitivities of the sampled angles (rad), speeds (rad/s) and mechanical powers
        (pu) per unit of each parameter, shape (N samples, n machines, n directions).
    method : str
        ``forward`` or ``adjoint`` (how the integral metrics were differentiated).
    """

    directions: list[Direction]
    trajectory: Trajectory
    metrics: dict[str, float]
    gradient: dict[str, np.ndarray]
    d_delta: np.ndarray
    d_omega: np.ndarray
    d_pm: np.ndarray
    method: str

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


def sensitivities(
    sim: Simulator, wrt: str | list[str], method: str = "forward"
) -> Sensitivities:
    """Forward sensitivities of the trajectory and gradients of the metrics.

    Parameters
    ----------
    sim : Simulator
        A built simulator (closed loop, scenario, grid).
    wrt : str or list of str
        Parameter names (see the module docstring), comma-separated in a string.
    method : str
        ``forward`` (all from the forward sensitivities) or ``adjoint`` (integral metrics from
        adjoint sensitivities; the peak and the trajectories still from forward ones).
    """
    if method not in ("forward", "adjoint"):
        raise InputError(f"unknown sensitivity method {method!r} (forward, adjoint)")
    dirs = directions(sim, wrt)
    model = sim.loop.model
    entries = sim.n_samples * (2 * int(np.sum(sim.loop.op.case.dynamic)) + len(model.buses)) \
        * len(dirs)
    if entries > MAX_JACOBIAN_ENTRIES:
        raise InputError(
            f"the sensitivities of {sim.n_samples:,} samples to {len(dirs)} parameters need "
            f"{entries:,} Jacobian entries, more than the limit of {MAX_JACOBIAN_ENTRIES:,}: "
            "take fewer parameters or a shorter end time"
        )
    theta = ca.MX.sym("theta", len(dirs))
    p0 = sim.segment_parameters()
    params = [
        ca.DM(p) + ca.mtimes(ca.DM(np.column_stack([d.dp[k] for d in dirs])), theta)
        for k, p in enumerate(p0)
    ]
    samples, q = sim.run_function(ca.DM(sim.loop.x0), ca.DM(sim.loop.z0), *params)
    nx, nz, n = model.x.numel(), model.z.numel(), len(model.buses)
    dyn = np.asarray(sim.loop.op.case.dynamic)
    nd = int(dyn.sum())
    xb = model.x_blocks
    outputs = ca.vertcat(samples[xb["delta"], :], samples[xb["omega"], :], samples[nx + nz:, :])
    fwd = ca.Function("forward_sens", [theta],
                      [samples, q, ca.jacobian(ca.vec(outputs), theta), ca.jacobian(q, theta)])
    s_val, q_val, j_out, j_q = fwd(np.zeros(len(dirs)))
    s_val, q_val = np.asarray(s_val), np.asarray(q_val).ravel()
    traj = sim.trajectory(s_val, q_val, p0[0])
    N = traj.t.size
    jac = np.asarray(j_out).reshape(N, 2 * nd + n, len(dirs))  # vec: column-major, sample-major
    d_delta = np.zeros((N, n, len(dirs)))
    d_omega = np.zeros((N, n, len(dirs)))
    d_delta[:, dyn] = jac[:, :nd]
    d_omega[:, dyn] = jac[:, nd:2 * nd]
    d_pm = jac[:, 2 * nd:]
    grad_q = np.asarray(j_q)
    if method == "adjoint":
        adj = ca.Function("adjoint_sens", [theta], [ca.jacobian(q, theta)],
                          {"ad_weight": 1.0})  # reverse mode: adjoint sensitivities
        grad_q = np.asarray(adj(np.zeros(len(dirs))))
    peak, k, j, sign = _peak(traj)
    ref = traj.column(traj.reference_bus)
    d_rel = (d_delta[:, j] - d_delta[:, ref]) - (d_delta[0, j] - d_delta[0, ref])
    gradient = {
        "angle_error": grad_q[0],
        "peak_deviation": sign * d_rel[k],
        "pm_effort": grad_q[1],
    }
    metrics = {
        "angle_error": float(q_val[0]), "peak_deviation": peak, "pm_effort": float(q_val[1])
    }
    return Sensitivities(dirs, traj, metrics, gradient, d_delta, d_omega, d_pm, method)


def metric_values(traj: Trajectory) -> dict[str, float]:
    """The metrics of a trajectory (for finite-difference checks)."""
    return {
        "angle_error": traj.quadratures["angle_error"],
        "peak_deviation": _peak(traj)[0],
        "pm_effort": traj.quadratures["pm_effort"],
    }
