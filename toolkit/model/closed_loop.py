"""The closed-loop model, defined once as casadi expressions, and its numeric data.

:func:`build_model` writes the equations (machines, network, controllers, adaptive laws) once as
casadi SX expressions and returns a :class:`ClosedLoopModel`: the states ``x``, algebraic
variables ``z``, parameters ``p`` and time ``t``, the ODE and algebraic right-hand sides, the
quadratures of the metrics and named outputs, each with names. Simulation and sensitivities
(:mod:`toolkit.simulation`) and linearisation are views of that one definition.

:func:`closed_loop` attaches the numbers of an operating point: the parameter vector for any
network state (:meth:`ClosedLoop.parameters`) and the equilibrium initial state.

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.network import operating_point
>>> loop = closed_loop(operating_point(load_case("smib")), control="adaptive")
>>> loop.model.x_names
('delta_1', 'omega_1', 'c_hat_1', 'dp_hat_1')
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from toolkit.cases.case import Case
from toolkit.cases.scenario import NetworkState
from toolkit.errors import InputError
from toolkit.model.controllers import ControlSymbols, check_control, mechanical_power
from toolkit.model.machines import (
    MODELS,
    classical_power,
    dc1_exciter,
    stator_network_residuals,
    two_axis_data,
    two_axis_flux,
)
from toolkit.model.network import internal_network, terminal_network
from toolkit.model.parameters import controller_values
from toolkit.network.operating_point import OperatingPoint

QUADRATURES = ("angle_error", "pm_effort")
"""Quadrature names: ``angle_error`` = integral of sum_i x1_i^2 (rad^2 s), ``pm_effort`` =
integral of sum_i |P_mi - P_mi0| (pu s), over the controlled machines."""


class _Blocks:
    """Named blocks of one symbolic vector (states, algebraic variables or parameters)."""

    def __init__(self, prefix: str) -> None:
        self.prefix = prefix
        self.symbols: list[ca.SX] = []
        self.names: list[str] = []
        self.slices: dict[str, slice] = {}

    def add(self, block: str, labels: list[str]) -> ca.SX:
        start = len(self.names)
        symbol = ca.SX.sym(block, len(labels))
        self.symbols.append(symbol)
        self.names.extend(f"{block}_{label}" for label in labels)
        self.slices[block] = slice(start, start + len(labels))
        return symbol

    def vector(self) -> ca.SX:
        return ca.vertcat(*self.symbols) if self.symbols else ca.SX(0, 1)


@dataclass(frozen=True)
class ClosedLoopModel:
    """The symbolic closed-loop model: one definition for every view.

    Attributes
    ----------
    kind : str
        ``classical`` or ``two-axis``.
    control : str
        ``none``, ``primitive`` or ``adaptive``.
    t, x, z, p : casadi.SX
        Time (s), differential states, algebraic variables and parameters.
    ode, alg, quad : casadi.SX
        dx/dt, the algebraic residuals (0 = alg) and the integrands of :data:`QUADRATURES`.
    outputs : dict of str to casadi.SX
        ``delta`` (rad), ``omega`` (rad/s), ``Pm`` (pu) for every machine in case order, and
        ``Pe`` (pu) and ``s`` (rad, the controller's sliding variable) for the dynamic machines.
    x_names, z_names, p_names : tuple of str
        ``<block>_<bus>`` names (network parameters ``G_<i>_<j>`` by matrix position).
    x_blocks, z_blocks, p_blocks : dict of str to slice
        Where each named block sits in ``x``, ``z`` and ``p``.
    buses : tuple of int
        Buses of all machines (case order).
    dynamic_buses : tuple of int
        Buses of the machines with dynamics (and a controller).
    exciter_buses : tuple of int
        Buses of the machines with an exciter (two-axis model).
    """

    kind: str
    control: str
    t: ca.SX
    x: ca.SX
    z: ca.SX
    p: ca.SX
    ode: ca.SX
    alg: ca.SX
    quad: ca.SX
    outputs: Mapping[str, ca.SX]
    x_names: tuple[str, ...]
    z_names: tuple[str, ...]
    p_names: tuple[str, ...]
    x_blocks: Mapping[str, slice]
    z_blocks: Mapping[str, slice]
    p_blocks: Mapping[str, slice]
    buses: tuple[int, ...]
    dynamic_buses: tuple[int, ...]
    exciter_buses: tuple[int, ...] = ()

    @property
    def quad_names(self) -> tuple[str, ...]:
        """Names of the quadratures."""
        return QUADRATURES

    def dae(self) -> dict[str, ca.SX]:
        """The DAE dictionary of casadi's integrators (``x``, ``z``, ``p``, ``t``, ``ode``,
        ``alg``, ``quad``)."""
        dae = {"x": self.x, "p": self.p, "t": self.t, "ode": self.ode, "quad": self.quad}
        if self.z.numel():
            dae["z"] = self.z
            dae["alg"] = self.alg
        return dae

    def algebraic_solution(self) -> ca.Function:
        """``z_of(x, p) -> z``: the algebraic variables solved exactly from the states.

        The two-axis stator and network equations are affine in ``z``: ``alg = A(x, p) z + b(x,
        p)``, so ``z = -A^{-1} b`` (a sparse LU at evaluation). The explicit ODE view of the DAE
        (used by the fixed-step integration) follows from it.
        """
        if not self.z.numel():
            return ca.Function("z_of", [self.x, self.p], [ca.SX(0, 1)], ["x", "p"], ["z"])
        A = ca.jacobian(self.alg, self.z)
        if ca.depends_on(A, self.z):
            raise InputError("the algebraic equations are not affine in z")
        b = ca.substitute(self.alg, self.z, ca.SX.zeros(self.z.numel()))
        parts = ca.Function("affine", [self.x, self.p], [A, b])
        x = ca.MX.sym("x", self.x.numel())
        p = ca.MX.sym("p", self.p.numel())
        a_mx, b_mx = parts(x, p)
        z = -ca.solve(a_mx, b_mx, "csparse")
        return ca.Function("z_of", [x, p], [z], ["x", "p"], ["z"])

    def explicit_dae(self) -> dict[str, ca.MX]:
        """The DAE with ``z`` eliminated by :meth:`algebraic_solution`, as an MX ODE."""
        t = ca.MX.sym("t")
        x = ca.MX.sym("x", self.x.numel())
        p = ca.MX.sym("p", self.p.numel())
        z = self.algebraic_solution()(x, p)
        rhs = ca.Function("rhs", [self.t, self.x, self.z, self.p], [self.ode, self.quad])
        ode, quad = rhs(t, x, z, p)
        return {"x": x, "p": p, "t": t, "ode": ode, "quad": quad}

    def function(self) -> ca.Function:
        """``closed_loop(t, x, z, p) -> (ode, alg, quad, delta, omega, Pm, Pe, s)``."""
        names = list(self.outputs)
        return ca.Function(
            "closed_loop",
            [self.t, self.x, self.z, self.p],
            [self.ode, self.alg, self.quad, *(self.outputs[k] for k in names)],
            ["t", "x", "z", "p"],
            ["ode", "alg", "quad", *names],
        )

    def output_function(self) -> ca.Function:
        """``outputs(t, x, z, p) -> (delta, omega, Pm)`` for every machine."""
        return ca.Function(
            "outputs",
            [self.t, self.x, self.z, self.p],
            [self.outputs["delta"], self.outputs["omega"], self.outputs["Pm"]],
            ["t", "x", "z", "p"],
            ["delta", "omega", "Pm"],
        )

    def sampled_outputs(self, samples: int, options: dict | None = None) -> ca.Function:
        """``Pm(t, x, z, p)`` of every machine mapped over ``samples`` columns (p shared).

        ``options`` go to the per-sample casadi Function (e.g. ``jit``)."""
        pm = ca.Function("pm", [self.t, self.x, self.z, self.p], [self.outputs["Pm"]],
                         ["t", "x", "z", "p"], ["Pm"], options or {})
        return pm.map("sampled_outputs", "serial", samples, [3], [])

    def linearisation_view(self) -> dict[str, object]:
        """Everything a linearisation needs: symbols, right-hand sides, outputs and names."""
        return {
            "t": self.t, "x": self.x, "z": self.z, "p": self.p,
            "ode": self.ode, "alg": self.alg, "outputs": dict(self.outputs),
            "x_names": self.x_names, "z_names": self.z_names, "p_names": self.p_names,
        }


def _control_symbols(pb: _Blocks, labels: list[str]) -> ControlSymbols:
    names = ("tau", "delta_d", "pm_d", "pm0", "k1", "k2", "epsilon", "beta", "c_max",
             "pm_min", "pm_max_ratio", "limits", "k_stab")
    values = {name: pb.add(name, labels) for name in names}
    values["t_reset"] = pb.add("t_reset", ["all"])
    return ControlSymbols(**values)


def build_model(case: Case, model: str = "classical", control: str = "adaptive") -> ClosedLoopModel:
    """Write the closed-loop equations of a case once, as casadi SX expressions.

    Parameters
    ----------
    case : Case
        The case (the structure: machines, infinite buses, exciters).
    model : str
        ``classical`` or ``two-axis``.
    control : str
        ``none``, ``primitive`` or ``adaptive``.

    Returns
    -------
    ClosedLoopModel
        The symbolic model.
    """
    check_control(control)
    if model not in MODELS:
        raise InputError(f"unknown model {model!r} (known: {', '.join(MODELS)})")
    dynamic = [m for m in case.machines if not m.infinite_bus]
    labels = [str(m.bus) for m in dynamic]
    all_labels = [str(b) for b in case.buses]
    n_all = len(all_labels)
    xb, zb, pb = _Blocks("x"), _Blocks("z"), _Blocks("p")
    t = ca.SX.sym("t")
    delta = xb.add("delta", labels)
    omega = xb.add("omega", labels)
    M = pb.add("M", labels)
    D = pb.add("D", labels)
    p_dist = pb.add("p_dist", labels)
    par = _control_symbols(pb, labels)
    ode_extra: list[ca.SX] = []
    alg = ca.SX(0, 1)
    exciter_buses: list[int] = []
    if model == "classical":
        E = pb.add("E", all_labels)
        fixed_delta = pb.add("delta_fixed", all_labels)
        G = ca.reshape(pb.add("G", [f"{i}_{j}" for j in all_labels for i in all_labels]),
                       n_all, n_all)
        B = ca.reshape(pb.add("B", [f"{i}_{j}" for j in all_labels for i in all_labels]),
                       n_all, n_all)
        rows = []
        k = 0
        for m_index, m in enumerate(case.machines):
            if m.infinite_bus:
                rows.append(fixed_delta[m_index])
            else:
                rows.append(delta[k])
                k += 1
        delta_all = ca.vertcat(*rows)
        pe_all = classical_power(E, delta_all, G, B)
        dyn_index = [i for i, m in enumerate(case.machines) if not m.infinite_bus]
        pe = ca.vertcat(*(pe_all[i] for i in dyn_index))
    else:
        if len(dynamic) != n_all:
            raise InputError("the two-axis model has no infinite bus: use the classical model")
        eqp = xb.add("eqp", labels)
        edp = xb.add("edp", labels)
        exc_index = [i for i, m in enumerate(case.machines) if case.exciter(m.machine)]
        exciter_buses = [case.machines[i].bus for i in exc_index]
        exc_labels = [str(b) for b in exciter_buses]
        if exc_index:
            efd_x = xb.add("efd", exc_labels)
            rf_x = xb.add("rf", exc_labels)
            vr_x = xb.add("vr", exc_labels)
        machine = {name: pb.add(name, labels) for name in ("ra", "xd", "xdp", "xq", "xqp", "Td0",
                                                             "Tq0", "efd_const")}
        exciter = {name: pb.add(name, exc_labels) for name in ("KA", "TA", "KE", "TE", "KF", "TF",
                                                                 "VRmax", "VRmin", "vref")}
        machine["Yr"] = ca.reshape(pb.add("Yr", [f"{i}_{j}" for j in labels for i in labels]),
                                   n_all, n_all)
        machine["Yi"] = ca.reshape(pb.add("Yi", [f"{i}_{j}" for j in labels for i in labels]),
                                   n_all, n_all)
        machine["grounded"] = pb.add("grounded", labels)
        z = {name: zb.add(name, labels) for name in ("vr", "vi", "id", "iq")}
        alg, pe = stator_network_residuals(delta, eqp, edp, z, machine)
        efd_rows = []
        e = 0
        for i in range(n_all):
            if i in exc_index:
                efd_rows.append(efd_x[e])
                e += 1
            else:
                efd_rows.append(machine["efd_const"][i])
        efd_all = ca.vertcat(*efd_rows)
        deqp, dedp = two_axis_flux(eqp, edp, efd_all, z["id"], z["iq"], machine)
        ode_extra += [deqp, dedp]
        if exc_index:
            vt = ca.vertcat(*(ca.sqrt(z["vr"][i] ** 2 + z["vi"][i] ** 2) for i in exc_index))
            ode_extra += list(dc1_exciter(efd_x, rf_x, vr_x, vt, exciter))
        delta_all = delta
    adaptive = control in ("primitive", "adaptive")
    if adaptive:
        c_hat = xb.add("c_hat", labels)
        dp_hat = xb.add("dp_hat", labels)
    else:
        c_hat = dp_hat = None
    pm, dc_hat, s = mechanical_power(control, delta, omega, c_hat, dp_hat, t, par)
    # p_dist: an electrical power drawn at the machine (pu), the disturbance input of the
    # linearisation (0 in simulations)
    domega = (pm - pe - p_dist - D * omega) / M
    ode = [omega, domega, *ode_extra]
    if adaptive:
        ode += [dc_hat, s]
    else:
        s = (par.delta_d - delta) - par.tau * omega
    x1 = par.delta_d - delta
    quad = ca.vertcat(ca.sum1(x1**2), ca.sum1(ca.fabs(pm - par.pm0)))
    if model == "classical":
        pm_rows, om_rows = [], []
        k = 0
        for m_index, m in enumerate(case.machines):
            if m.infinite_bus:
                pm_rows.append(pe_all[m_index])
                om_rows.append(ca.SX(0))
            else:
                pm_rows.append(pm[k])
                om_rows.append(omega[k])
                k += 1
        pm_all, omega_all = ca.vertcat(*pm_rows), ca.vertcat(*om_rows)
    else:
        pm_all, omega_all = pm, omega
    outputs = {"delta": delta_all, "omega": omega_all, "Pm": pm_all, "Pe": pe, "s": s}
    return ClosedLoopModel(
        kind=model, control=control, t=t, x=xb.vector(), z=zb.vector(), p=pb.vector(),
        ode=ca.vertcat(*ode), alg=alg, quad=quad, outputs=outputs,
        x_names=tuple(xb.names), z_names=tuple(zb.names), p_names=tuple(pb.names),
        x_blocks=dict(xb.slices), z_blocks=dict(zb.slices), p_blocks=dict(pb.slices),
        buses=tuple(case.buses), dynamic_buses=tuple(m.bus for m in dynamic),
        exciter_buses=tuple(exciter_buses),
    )


@dataclass(frozen=True)
class ClosedLoop:
    """A closed-loop model with the numbers of an operating point.

    Attributes
    ----------
    model : ClosedLoopModel
        The symbolic model.
    op : OperatingPoint
        The operating point it starts from.
    limits : bool
        Whether the mechanical power limits are on.
    controller : dict of str to numpy.ndarray
        Per dynamic machine controller parameters (:data:`~toolkit.model.parameters
        .CONTROLLER_PARAMETERS`).
    p_base : numpy.ndarray
        Parameter vector with the intact network and ``t_reset = 0``.
    x0 : numpy.ndarray
        Equilibrium initial state.
    z0 : numpy.ndarray
        Consistent algebraic variables at the equilibrium (empty for the classical model).
    """

    model: ClosedLoopModel
    op: OperatingPoint
    limits: bool
    controller: Mapping[str, np.ndarray]
    p_base: np.ndarray
    x0: np.ndarray
    z0: np.ndarray
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def network_values(self, state: NetworkState | None) -> dict[str, np.ndarray]:
        """The network parameter blocks for a network state (cached per state)."""
        key = state or NetworkState()
        if key not in self._cache:
            if self.model.kind == "classical":
                Y = internal_network(self.op, key)
                values = {"G": Y.real.ravel(order="F"), "B": Y.imag.ravel(order="F")}
            else:
                Y, grounded = terminal_network(self.op, key)
                values = {"Yr": Y.real.ravel(order="F"), "Yi": Y.imag.ravel(order="F"),
                          "grounded": grounded.astype(float)}
            self._cache[key] = values
        return self._cache[key]

    def parameters(self, state: NetworkState | None = None, t_reset: float = 0.0) -> np.ndarray:
        """The parameter vector for a network state and a smoothing reset time (s)."""
        p = self.p_base.copy()
        for block, values in self.network_values(state).items():
            p[self.model.p_blocks[block]] = values
        p[self.model.p_blocks["t_reset"]] = t_reset
        return p

    def set(self, p: np.ndarray, block: str, values: np.ndarray | float) -> np.ndarray:
        """A copy of ``p`` with a named block replaced."""
        p = np.array(p, dtype=float)
        p[self.model.p_blocks[block]] = values
        return p


def closed_loop(
    op: OperatingPoint,
    model: str = "classical",
    control: str = "adaptive",
    limits: bool = True,
    delta_d: np.ndarray | None = None,
    pm_d: np.ndarray | None = None,
    tau: np.ndarray | None = None,
    built: ClosedLoopModel | None = None,
    **parameters: float | np.ndarray,
) -> ClosedLoop:
    """The closed-loop model of an operating point, with its numbers.

    Parameters
    ----------
    op : OperatingPoint
        Operating point (pre-fault equilibrium).
    model : str
        ``classical`` or ``two-axis``.
    control : str
        ``none``, ``primitive`` or ``adaptive``.
    limits : bool
        Mechanical power limits ``pm_min <= P_m <= pm_max_ratio P_m0`` on (the paper's setting).
    delta_d : numpy.ndarray, optional
        Desired angles of the dynamic machines, rad (pre-fault angles by default).
    pm_d : numpy.ndarray, optional
        Desired mechanical powers, pu (pre-fault P_m0 by default).
    tau : numpy.ndarray, optional
        The controller's M_i/D_i, s (the case's by default; D = 0 is refused when a controller
        needs it).
    built : ClosedLoopModel, optional
        A model already built for this case, model and control (reused, not rebuilt).
    **parameters
        Controller parameters by name (see :func:`~toolkit.model.parameters.controller_values`).
    """
    case = op.case
    sym = built or build_model(case, model, control)
    if sym.kind != model or sym.control != control:
        raise InputError("the given built model does not match the model and control asked for")
    dyn = case.dynamic
    n = int(dyn.sum())
    values = controller_values(n, **parameters)
    p = np.zeros(sym.p.numel())

    def put(block: str, v: np.ndarray | float) -> None:
        p[sym.p_blocks[block]] = v

    put("M", case.M[dyn])
    put("D", case.D[dyn])
    if tau is None:
        if control in ("none", "stabiliser"):
            with np.errstate(divide="ignore", invalid="ignore"):
                tau = np.where(case.D[dyn] > 0, case.M[dyn] / np.where(case.D[dyn] > 0,
                                                                        case.D[dyn], 1), 0.0)
        else:
            tau = case.M_over_D()[dyn]
    put("tau", np.asarray(tau, dtype=float))
    x0 = np.zeros(sym.x.numel())
    z0 = np.zeros(sym.z.numel())
    if model == "classical":
        delta0 = op.delta0[dyn]
        pm0 = op.Pm0[dyn]
        put("E", op.E)
        put("delta_fixed", op.delta0)
    else:
        data = two_axis_data(op)
        delta0, pm0 = data.delta0, data.pm0
        for name in ("ra", "xd", "xdp", "xq", "xqp", "Td0", "Tq0"):
            put(name, getattr(data, name))
        put("efd_const", data.efd0)
        x0[sym.x_blocks["eqp"]] = data.eqp0
        x0[sym.x_blocks["edp"]] = data.edp0
        if sym.exciter_buses:
            index = [case.buses.index(b) for b in sym.exciter_buses]
            records = [case.exciter(case.machines[i].machine) for i in index]
            efd0 = data.efd0[index]
            vt0 = np.abs(op.terminal_voltage[index])
            for name in ("KA", "TA", "KE", "TE", "KF", "TF"):
                put(name, [getattr(r, f"{name}_{'pu' if name.startswith('K') else 's'}")
                           for r in records])
            put("VRmax", [r.VRmax_pu for r in records])
            put("VRmin", [r.VRmin_pu for r in records])
            ke = np.array([r.KE_pu for r in records])
            ka = np.array([r.KA_pu for r in records])
            kf = np.array([r.KF_pu for r in records])
            tf = np.array([r.TF_s for r in records])
            vr0 = ke * efd0
            put("vref", vt0 + vr0 / ka)
            x0[sym.x_blocks["efd"]] = efd0
            x0[sym.x_blocks["rf"]] = kf / tf * efd0
            x0[sym.x_blocks["vr"]] = vr0
        v = op.terminal_voltage
        z0[sym.z_blocks["vr"]] = v.real
        z0[sym.z_blocks["vi"]] = v.imag
        z0[sym.z_blocks["id"]] = data.id0
        z0[sym.z_blocks["iq"]] = data.iq0
    put("delta_d", delta0 if delta_d is None else np.asarray(delta_d, dtype=float))
    put("pm_d", pm0 if pm_d is None else np.asarray(pm_d, dtype=float))
    put("pm0", pm0)
    for name in ("k1", "k2", "epsilon", "beta", "c_max", "pm_min", "pm_max_ratio"):
        put(name, values[name])
    put("limits", 1.0 if limits else 0.0)
    x0[sym.x_blocks["delta"]] = delta0
    scale = np.array([m.mva_base / case.base_mva for m in case.machines])[dyn]
    put("k_stab", values["k_stab"] * scale / (2 * np.pi * case.f_hz))
    if control in ("primitive", "adaptive"):
        x0[sym.x_blocks["c_hat"]] = values["c_hat0"]
        x0[sym.x_blocks["dp_hat"]] = values["dp_hat0"]
    loop = ClosedLoop(sym, op, limits, values, p, x0, z0)
    object.__setattr__(loop, "p_base", loop.parameters(None, 0.0))
    return loop
