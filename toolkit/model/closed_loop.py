"""The closed-loop model, assembled once from component blocks as casadi expressions.

:func:`build_model` assembles the blocks of :mod:`toolkit.model.blocks` (rotor, machine model,
DC1 exciter, controller, network) into a :class:`ClosedLoopModel`: the states ``x``, algebraic
variables ``z``, parameters ``p`` and time ``t``, the ODE and algebraic right-hand sides, the
quadratures of the metrics and named outputs, each with names. Simulation and sensitivities
(:mod:`toolkit.simulation`) and linearisation are views of that one definition. The assembly
knows no machine model: a new one is a new block in :mod:`toolkit.model.machines` (declarations
with units, ``port``, ``takes_exciter``, ``check``, ``equations``, ``initialise``), and nothing
here changes. The vectors are stacked in a fixed block order (the order the names, CSV columns
and sensitivities have always had):

- ``x``: rotor (``delta``, ``omega``), machine, exciter, controller; ``ode`` likewise;
- ``z``: network (voltages), machine (e.g. stator currents); ``alg``: machine, network;
- ``p``: rotor, controller, machine, exciter, network.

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

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from toolkit.cases.case import Case
from toolkit.cases.scenario import NetworkState
from toolkit.errors import InputError
from toolkit.model.blocks import ROTOR, Block, Init, Layout, Rotor, Vectors, embed
from toolkit.model.controllers import Controller
from toolkit.model.exciters import DC1Exciter
from toolkit.model.machines import MachineModel, machine_model
from toolkit.model.network import BusStructure, bus_structure
from toolkit.model.network_blocks import NETWORKS, NetworkBlock, formulations, network_block
from toolkit.model.parameters import controller_values
from toolkit.network.operating_point import OperatingPoint

__all__ = ["DEFAULT_QUADRATURES", "NETWORKS", "QUADRATURES", "SPARSE_FROM", "ClosedLoop",
           "ClosedLoopModel", "Components", "build_model", "check_quadratures", "closed_loop",
           "resolve_network"]

SPARSE_FROM = 40
"""Machines from which ``network="auto"`` takes the sparse formulation (classical model)."""

QUADRATURES = ("angle_error", "pm_effort", "pm_effort_sq", "pm_excess")
"""Quadrature names: ``angle_error`` = integral of sum_i x1_i^2 (rad^2 s), ``pm_effort`` =
integral of sum_i |P_mi - P_mi0| (pu s), ``pm_effort_sq`` = integral of
sum_i (P_mi - P_mi0)^2 (pu^2 s, the control effort of ``grac design``) and ``pm_excess`` =
integral of sum_i (max(u_i - pm_max_ratio P_mi0, 0)^2 + max(pm_min - u_i, 0)^2) (pu^2 s, the
demand u beyond the P_m limits: what they clip when they are on), over the controlled
machines. A model integrates the ones it is built with (:data:`DEFAULT_QUADRATURES` unless
asked): CVODES/IDAS control their error (``quad_err_con``), so every quadrature costs steps."""

DEFAULT_QUADRATURES = ("angle_error", "pm_effort")
"""The quadratures a model integrates unless asked for others (``quadratures`` of
:func:`build_model` and :func:`closed_loop`)."""


def check_quadratures(quadratures: Sequence[str]) -> tuple[str, ...]:
    """``quadratures`` as a tuple in the order of :data:`QUADRATURES`, checked.

    Raises
    ------
    InputError
        For an unknown name, a repeated one or none.
    """
    names = tuple(quadratures)
    unknown = [q for q in names if q not in QUADRATURES]
    if unknown or not names or len(set(names)) != len(names):
        raise InputError(f"quadratures must be distinct names among {', '.join(QUADRATURES)} "
                         f"(got {', '.join(names) or 'none'})")
    return tuple(q for q in QUADRATURES if q in names)


@dataclass(frozen=True)
class Components:
    """The blocks a :class:`ClosedLoopModel` was assembled from, and the case's layout.

    Attributes
    ----------
    layout : Layout
        Which machines are dynamic and which have an exciter.
    rotor : Rotor
        The swing equation.
    machine : MachineModel
        The machine model.
    exciter : DC1Exciter or None
        The exciter (machine models that take one).
    controller : Controller
        The controller.
    network : NetworkBlock
        The network formulation.
    """

    layout: Layout
    rotor: Rotor
    machine: MachineModel
    exciter: DC1Exciter | None
    controller: Controller
    network: NetworkBlock
    governor: Block | None = None  # genrou: turbine-governor between P_m command and shaft

    def blocks(self) -> tuple[Block, ...]:
        """Every block, in the order of ``p``."""
        return tuple(b for b in (self.rotor, self.controller, self.machine, self.exciter,
                                 self.network, self.governor) if b is not None)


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
        dx/dt, the algebraic residuals (0 = alg) and the integrands of the quadratures
        :attr:`quad_names` (among :data:`QUADRATURES`).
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
    network : str
        How the network enters: ``reduced`` (Kron-reduced to the machines, dense n^2
        parameters) or ``sparse`` (the unreduced bus network as algebraic equations, classical
        model: O(n_bus + n_branch) parameters and expression nodes).
    components : Components
        The blocks it was assembled from (their declarations carry the units).
    quad_names : tuple of str
        The names of the quadratures ``quad`` integrates, in the order of :data:`QUADRATURES`.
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
    network: str = "reduced"
    components: Components | None = field(default=None, repr=False, compare=False)
    quad_names: tuple[str, ...] = DEFAULT_QUADRATURES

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


def build_model(
    case: Case,
    model: str | MachineModel = "classical",
    control: str = "adaptive",
    network: str = "reduced",
    structure: BusStructure | None = None,
    quadratures: Sequence[str] = DEFAULT_QUADRATURES,
) -> ClosedLoopModel:
    """Assemble the closed-loop equations of a case once from the blocks, as casadi SX.

    The blocks are the rotor, the machine model, the DC1 exciter (if the model takes one), the
    controller and the network formulation for the machine model's port; each declares its
    variables and writes its equations, and this function only stacks them (module docstring).

    Parameters
    ----------
    case : Case
        The case (the structure: machines, infinite buses, exciters).
    model : str or MachineModel
        ``classical`` or ``two-axis`` (:data:`~toolkit.model.machines.MACHINE_MODELS`), or a
        machine model block.
    control : str
        ``none``, ``primitive``, ``adaptive`` or ``stabiliser``.
    network : str
        ``reduced``: the network Kron-reduced to the machines, dense (n^2 parameters and
        expression nodes: the small-system formulation, an ODE for the classical model);
        ``sparse`` (classical model): the unreduced bus network as algebraic equations, O(n_bus +
        n_branch) parameters and nodes, a DAE with a sparse Jacobian.
    structure : BusStructure, optional
        The bus structure of the sparse formulation (:func:`~toolkit.model.network.bus_structure`;
        required for ``sparse``).
    quadratures : sequence of str
        The quadratures to integrate, among :data:`QUADRATURES` (:data:`DEFAULT_QUADRATURES` by
        default).

    Returns
    -------
    ClosedLoopModel
        The symbolic model; building it takes O(n^2) time and memory with ``reduced``, O(n_bus +
        n_branch) with ``sparse``.
    """
    quad_names = check_quadratures(quadratures)
    controller = Controller(control)
    machine = machine_model(model)
    net = network_block(network, machine.port, structure)
    layout = Layout.of(case)
    machine.check(layout)
    exciter = machine.exciter_block(layout) if machine.takes_exciter else None  # genrou hook
    governor = machine.governor_block(layout)  # genrou hook
    parts = Components(layout, ROTOR, machine, exciter, controller, net, governor)
    xb, zb, pb = Vectors("x"), Vectors("z"), Vectors("p")
    # each block's own symbols by name, keyed by the block (names are unique within a block)
    sym: dict[Block, dict[str, ca.SX]] = {b: {} for b in parts.blocks()}
    for block in (ROTOR, machine, exciter, controller, governor):
        if block is not None:
            xb.declare(block.states(layout), layout, sym[block])
    for block in (net, machine):
        zb.declare(block.algebraic(layout), layout, sym[block])
    for block in parts.blocks():
        pb.declare(block.parameters(layout), layout, sym[block])
    t = ca.SX.sym("t")
    rotor = sym[ROTOR]
    delta, omega = rotor["delta"], rotor["omega"]
    voltage = net.terminal_voltage(sym[net])
    efd, exciter_ode = (exciter.equations(sym[exciter], voltage, layout, omega=omega,
                                          machine=sym[machine], delta=delta)
                        if exciter else ({}, []))  # genrou hook: speed and machine signals
    m = machine.equations(sym[machine], delta, efd, voltage, layout)
    nw = net.equations(sym[net], m.port, layout)
    c = controller.equations(sym[controller], t, delta, omega)
    pe = ca.vertcat(*(nw.pe[i] for i in layout.dynamic_index))
    shaft, governor_ode = (governor.equations(sym[governor], c.pm, omega, layout)
                           if governor else (c.pm, []))  # genrou hook: P_m command -> shaft
    ode = [*ROTOR.equations(rotor, shaft, pe), *m.ode, *exciter_ode, *c.ode, *governor_ode]
    n_all = len(case.machines)
    outputs = {"delta": m.delta, "omega": embed(case, omega, ca.SX.zeros(n_all)),
               "Pm": embed(case, c.pm, nw.pe), "Pe": pe, "s": c.s}
    return ClosedLoopModel(
        kind=machine.name, control=control, t=t, x=xb.vector(), z=zb.vector(), p=pb.vector(),
        ode=ca.vertcat(*ode), alg=ca.vertcat(m.alg, nw.alg),
        quad=ca.vertcat(*(c.quad[QUADRATURES.index(q)] for q in quad_names)), outputs=outputs,
        x_names=tuple(xb.names), z_names=tuple(zb.names), p_names=tuple(pb.names),
        x_blocks=dict(xb.slices), z_blocks=dict(zb.slices), p_blocks=dict(pb.slices),
        buses=tuple(case.buses), dynamic_buses=tuple(case.machines[i].bus
                                                     for i in layout.dynamic_index),
        exciter_buses=tuple(case.machines[i].bus
                            for i in getattr(exciter, "index", layout.exciter_index))
        if exciter else (),
        network=network, components=parts, quad_names=quad_names,
    )


def resolve_network(network: str, model: str | MachineModel, machines: int) -> str:
    """The network formulation for ``auto`` (sparse from :data:`SPARSE_FROM` machines on where
    the machine model's port has it: the classical model), else ``network`` checked."""
    if network == "auto":
        sparse = "sparse" in formulations(machine_model(model).port)
        return "sparse" if sparse and machines >= SPARSE_FROM else "reduced"
    if network not in NETWORKS:
        raise InputError(f"unknown network formulation {network!r} (known: auto, "
                         f"{', '.join(NETWORKS)})")
    return network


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
    anti_windup : bool
        Whether the adaptive laws integrate conditionally while saturated (with the limits on;
        on by default).
    """

    model: ClosedLoopModel
    op: OperatingPoint
    limits: bool
    controller: Mapping[str, np.ndarray]
    p_base: np.ndarray
    x0: np.ndarray
    z0: np.ndarray
    anti_windup: bool = True
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def network_values(self, state: NetworkState | None) -> dict[str, np.ndarray]:
        """The network parameter blocks for a network state (cached per state)."""
        key = state or NetworkState()
        if key not in self._cache:
            self._cache[key] = self.model.components.network.values(self.op, key, self._cache)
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
    model: str | MachineModel = "classical",
    control: str = "adaptive",
    limits: bool = True,
    delta_d: np.ndarray | None = None,
    pm_d: np.ndarray | None = None,
    tau: np.ndarray | None = None,
    built: ClosedLoopModel | None = None,
    network: str = "auto",
    anti_windup: bool = True,
    quadratures: Sequence[str] | None = None,
    **parameters: float | np.ndarray,
) -> ClosedLoop:
    """The closed-loop model of an operating point, with its numbers.

    Every block initialises itself: the machine model from the power flow (giving the
    equilibrium angles, P_m0 and E_fd0), then the rotor, exciter and controller from that
    equilibrium, and the network its algebraic variables; the network parameters of each
    network state come from the network block (:meth:`ClosedLoop.network_values`).

    Parameters
    ----------
    op : OperatingPoint
        Operating point (pre-fault equilibrium).
    model : str or MachineModel
        ``classical`` or ``two-axis``, or a machine model block.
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
    network : str
        ``reduced``, ``sparse`` or ``auto`` (``sparse`` for the classical model from
        :data:`SPARSE_FROM` machines on, else ``reduced``); see :func:`build_model`.
    anti_windup : bool
        Conditional integration with the limits on: the adaptive laws stop while the demanded
        P_m is saturated and adapting would deepen the saturation (``u >= pm_max_ratio P_m0``
        with ``s > 0``, or ``u <= pm_min`` with ``s < 0``; :mod:`toolkit.model.controllers`).
        No effect without limits. On by default, with the limits; ``anti_windup=False`` is the
        paper's loop (the laws integrate while saturated). Theorem 1 covers neither the limits
        nor the rule (proof obligations ``saturation-*``).
    quadratures : sequence of str, optional
        The quadratures to integrate, among :data:`QUADRATURES` (:data:`DEFAULT_QUADRATURES`, or
        those of ``built``, by default).
    **parameters
        Controller parameters by name (see :func:`~toolkit.model.parameters.controller_values`).
    """
    case = op.case
    if built is not None and network == "auto":
        network = built.network
    network = resolve_network(network, model, len(case.machines))
    structure = bus_structure(op) if network == "sparse" else None
    if built is None:
        sym = build_model(case, model, control, network, structure,
                          DEFAULT_QUADRATURES if quadratures is None else quadratures)
    else:
        sym = built
        if quadratures is not None and check_quadratures(quadratures) != built.quad_names:
            raise InputError("the given built model does not integrate the quadratures asked for")
    if sym.kind != machine_model(model).name or sym.control != control or sym.network != network:
        raise InputError("the given built model does not match the model and control asked for")
    parts = sym.components
    values = controller_values(int(case.dynamic.sum()), **parameters)
    machine_init, eq = parts.machine.initialise(op, parts.layout)
    inits = [parts.rotor.initialise(op, eq), machine_init,
             parts.controller.initialise(op, eq, values, limits, delta_d, pm_d, tau,
                                         anti_windup),
             parts.network.initialise(op)]
    if parts.exciter is not None:
        inits.append(parts.exciter.initialise(op, parts.layout, eq))
    if parts.governor is not None:  # genrou hook
        inits.append(parts.governor.initialise(op, parts.layout, eq))
    p, x0, z0 = _initial_vectors(sym, inits)
    loop = ClosedLoop(sym, op, limits, values, p, x0, z0, anti_windup)
    object.__setattr__(loop, "p_base", loop.parameters(None, 0.0))
    return loop


def _initial_vectors(
    sym: ClosedLoopModel, inits: list[Init]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The parameter, state and algebraic vectors from the blocks' :class:`Init` values (zero
    where a block gives none: speeds, ``p_dist``, the network's per-state blocks)."""
    p = np.zeros(sym.p.numel())
    x0 = np.zeros(sym.x.numel())
    z0 = np.zeros(sym.z.numel())
    for init in inits:
        for vector, blocks, values in ((p, sym.p_blocks, init.p), (x0, sym.x_blocks, init.x),
                                       (z0, sym.z_blocks, init.z)):
            for name, value in values.items():
                vector[blocks[name]] = value
    return p, x0, z0
