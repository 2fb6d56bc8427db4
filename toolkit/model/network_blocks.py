"""The network as the algebraic block of the closed loop, in its formulations.

A network block couples the machine models through the network data of
:mod:`toolkit.model.network`. It is chosen by the formulation (``reduced`` or ``sparse``) and the
machine model's port (:mod:`toolkit.model.blocks`), never by the machine model:

- :class:`InternalNetwork` (``reduced``, ``emf``): the network Kron-reduced to the internal
  nodes; ``P_e = Re(u conj(Y u))`` with ``u = E e^{j delta}``. No algebraic variables; n^2
  parameters ``G``, ``B`` and expression nodes.
- :class:`BusNetwork` (``sparse``, ``emf``): the unreduced bus network as algebraic equations in
  the bus voltages; O(n_bus + n_branch) parameters and nodes.
- :class:`TerminalNetwork` (``reduced``, ``current``): the network reduced to the terminal
  buses, ``I_inj = Y_t V_t`` in the terminal voltages, a bolted terminal fault replacing its
  equation by ``V = 0``.

Each declares its parameters and algebraic variables, writes its residuals and the electrical
power of every machine, sets its algebraic variables at the power flow (:meth:`initialise`) and
gives the parameter values of a network state (:meth:`values`).

Examples
--------
>>> type(network_block("reduced", "current")).__name__
'TerminalNetwork'
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.cases.scenario import NetworkState
from toolkit.errors import InputError
from toolkit.model.blocks import Block, CurrentPort, EmfPort, Init, Layout, Port, Var
from toolkit.model.network import (
    BusStructure,
    bus_network,
    bus_structure,
    internal_network,
    live_buses,
    terminal_network,
)
from toolkit.network.operating_point import OperatingPoint

NETWORKS = ("reduced", "sparse")
"""The network formulations."""


@dataclass(frozen=True)
class NetworkEquations:
    """What a network block's ``equations`` returns.

    Attributes
    ----------
    alg : casadi.SX
        Network residuals (0 x 1 when none), pu.
    pe : casadi.SX
        Electrical power of every machine in case order, pu.
    """

    alg: ca.SX
    pe: ca.SX


def classical_power(E: ca.SX, delta: ca.SX, G: ca.SX, B: ca.SX) -> ca.SX:
    """Electrical power of each internal node, ``Re(V conj(Y V))`` with ``V = E e^{j delta}``, pu.

    Parameters
    ----------
    E : casadi.SX
        EMF magnitudes, pu.
    delta : casadi.SX
        Angles, rad.
    G, B : casadi.SX
        Reduced conductance and susceptance matrices, pu.
    """
    vr = E * ca.cos(delta)
    vi = E * ca.sin(delta)
    ir = ca.mtimes(G, vr) - ca.mtimes(B, vi)
    ii = ca.mtimes(B, vr) + ca.mtimes(G, vi)
    return vr * ir + vi * ii


class NetworkBlock(Block):
    """A network formulation (see the module docstring).

    Attributes
    ----------
    formulation : str
        ``reduced`` or ``sparse``.
    port : str
        The machine port it connects (``emf`` or ``current``).
    """

    formulation = "reduced"
    port = "emf"

    def terminal_voltage(self, v: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX] | None:
        """Terminal voltage per machine (real, imaginary; pu) when it is a variable, else None."""
        return None

    def equations(self, v: Mapping[str, ca.SX], port: Port, layout: Layout) -> NetworkEquations:
        """Residuals and electrical powers from the block's symbols and the machines' port."""
        raise NotImplementedError

    def initialise(self, op: OperatingPoint) -> Init:
        """Algebraic variables at the power flow and state-independent parameters."""
        return Init()

    def values(self, op: OperatingPoint, state: NetworkState, cache: dict) -> dict[str,
                                                                                  np.ndarray]:
        """Parameter values of a network state (``cache`` may keep state-independent data)."""
        raise NotImplementedError


class InternalNetwork(NetworkBlock):
    """The network reduced to the internal nodes (dense: n^2 parameters and nodes)."""

    name = "internal"

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        return (Var("G", "pu", "Reduced conductance matrix (column-major).", "all_pairs"),
                Var("B", "pu", "Reduced susceptance matrix (column-major).", "all_pairs"))

    def equations(self, v, port: EmfPort, layout: Layout) -> NetworkEquations:
        n = len(layout.case.machines)
        G, B = ca.reshape(v["G"], n, n), ca.reshape(v["B"], n, n)
        return NetworkEquations(ca.SX(0, 1), classical_power(port.E, port.delta, G, B))

    def values(self, op, state, cache):
        Y = internal_network(op, state)
        return {"G": Y.real.ravel(order="F"), "B": Y.imag.ravel(order="F")}


class TerminalNetwork(NetworkBlock):
    """The network reduced to the terminal buses, machines excluded (n^2 parameters)."""

    name = "terminal"
    port = "current"

    def algebraic(self, layout: Layout) -> tuple[Var, ...]:
        return (Var("vr", "pu", "Terminal voltage, real part (network frame)."),
                Var("vi", "pu", "Terminal voltage, imaginary part (network frame)."))

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        return (
            Var("Yr", "pu", "Terminal network conductance matrix (column-major).",
                "dynamic_pairs"),
            Var("Yi", "pu", "Terminal network susceptance matrix (column-major).",
                "dynamic_pairs"),
            Var("grounded", "1", "1 where a bolted fault holds the terminal at V = 0."),
        )

    def terminal_voltage(self, v):
        return v["vr"], v["vi"]

    def equations(self, v, port: CurrentPort, layout: Layout) -> NetworkEquations:
        n = len(layout.dynamic_index)
        vr, vi = v["vr"], v["vi"]
        yr, yi = ca.reshape(v["Yr"], n, n), ca.reshape(v["Yi"], n, n)
        net_r = port.inj_r - (ca.mtimes(yr, vr) - ca.mtimes(yi, vi))
        net_i = port.inj_i - (ca.mtimes(yi, vr) + ca.mtimes(yr, vi))
        g = v["grounded"]
        net_r = (1 - g) * net_r + g * vr
        net_i = (1 - g) * net_i + g * vi
        return NetworkEquations(ca.vertcat(net_r, net_i), port.pe)

    def initialise(self, op):
        v = op.terminal_voltage
        return Init(z={"vr": v.real, "vi": v.imag})

    def values(self, op, state, cache):
        Y, grounded = terminal_network(op, state)
        return {"Yr": Y.real.ravel(order="F"), "Yi": Y.imag.ravel(order="F"),
                "grounded": grounded.astype(float)}


class BusNetwork(NetworkBlock):
    """The unreduced bus network as algebraic equations in the bus voltages.

    Algebraic variables: the bus voltages ``V = vr + j vi`` (pu) of every live bus. Each machine
    behind an impedance drives its terminal with the current ``y_m (u_m - V_t)``, ``u_m = E_m
    e^{j delta_m}``, so with the machines' admittances in ``Y`` (:func:`~toolkit.model.network
    .bus_network`) the network equations are ``Y V = sum_m y_m u_m`` at the terminals; a bus held
    by a bolted fault (``fixed``) has ``V = 0`` instead, an infinite bus ``V = u``. The electrical
    power is ``P_e = Re(u conj(y_m (u - V_t)))`` (for an infinite bus, ``Re(V conj(I))`` of the
    current it injects). Expression size O(n_bus + n_branch + n).

    Parameters
    ----------
    structure : BusStructure
        The bus structure of the operating point (:func:`~toolkit.model.network.bus_structure`).
    """

    name = "bus"
    formulation = "sparse"

    def __init__(self, structure: BusStructure) -> None:
        self.structure = structure

    def _entries(self) -> tuple[str, ...]:
        s = self.structure
        return tuple(f"{s.labels[i]}_{s.labels[j]}" for i, j in zip(s.rows, s.cols, strict=True))

    def algebraic(self, layout: Layout) -> tuple[tuple[Var, ...], ...]:
        labels = self.structure.labels
        return ((Var("vr", "pu", "Bus voltage, real part.", labels),
                 Var("vi", "pu", "Bus voltage, imaginary part.", labels)),)

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        machines = tuple(str(k) for k in range(len(layout.case.machines)))
        entries = self._entries()
        return (
            Var("ym_r", "pu", "Machine admittance 1 / (r_a + j x'_d), real part (by machine "
                "position; 0 at an infinite bus).", machines),
            Var("ym_i", "pu", "Machine admittance, imaginary part.", machines),
            Var("Ybus_r", "pu", "Bus admittance matrix with the machines, real part (nonzeros, "
                "column-major).", entries),
            Var("Ybus_i", "pu", "Bus admittance matrix, imaginary part.", entries),
            Var("fixed", "1", "1 where a bolted fault holds the bus at V = 0.",
                self.structure.labels),
        )

    def equations(self, v, port: EmfPort, layout: Layout) -> NetworkEquations:
        structure = self.structure
        E, delta = port.E, port.delta
        n_bus, n = len(structure.labels), E.numel()
        ym_r, ym_i, fixed, vr, vi = v["ym_r"], v["ym_i"], v["fixed"], v["vr"], v["vi"]
        pattern = ca.Sparsity.triplet(n_bus, n_bus, list(map(int, structure.rows)),
                                      list(map(int, structure.cols)))
        yr = ca.SX(pattern, v["Ybus_r"])
        yi = ca.SX(pattern, v["Ybus_i"])
        ur, ui = E * ca.cos(delta), E * ca.sin(delta)
        terminal = [int(b) for b in structure.terminal]
        behind = np.asarray(structure.behind, dtype=bool)
        at_bus = ca.DM(ca.Sparsity.triplet(n_bus, n, terminal, list(range(n))),
                       behind.astype(float))
        infinite = ca.DM(ca.Sparsity.triplet(n_bus, n, terminal, list(range(n))),
                         (~behind).astype(float))
        held = ca.mtimes(infinite, ca.DM.ones(n))  # 1 at an infinite bus
        inj_r = ym_r * ur - ym_i * ui
        inj_i = ym_r * ui + ym_i * ur
        net_r = ca.mtimes(yr, vr) - ca.mtimes(yi, vi)
        net_i = ca.mtimes(yi, vr) + ca.mtimes(yr, vi)
        res_r = net_r - ca.mtimes(at_bus, inj_r)
        res_i = net_i - ca.mtimes(at_bus, inj_i)
        res_r = (1 - fixed) * res_r + fixed * vr
        res_i = (1 - fixed) * res_i + fixed * vi
        if not behind.all():
            res_r = (1 - held) * res_r + held * (vr - ca.mtimes(infinite, ur))
            res_i = (1 - held) * res_i + held * (vi - ca.mtimes(infinite, ui))
        vt_r, vt_i = vr[terminal], vi[terminal]
        cur_r = ym_r * (ur - vt_r) - ym_i * (ui - vt_i)
        cur_i = ym_r * (ui - vt_i) + ym_i * (ur - vt_r)
        pe = ur * cur_r + ui * cur_i
        if not behind.all():
            # an infinite bus: the power of the current it injects, Y V minus the other machines'
            out_r = (net_r - ca.mtimes(at_bus, inj_r))[terminal]
            out_i = (net_i - ca.mtimes(at_bus, inj_i))[terminal]
            mask = ca.DM((~behind).astype(float))
            pe = (1 - mask) * pe + mask * (vt_r * out_r + vt_i * out_i)
        # the residuals in the order of the unknowns (bus by bus, real then imaginary part)
        return NetworkEquations(ca.vec(ca.horzcat(res_r, res_i).T), pe)

    def initialise(self, op):
        admittance = np.zeros(len(op.case.machines), dtype=complex)
        behind = op.machine_impedance != 0
        admittance[behind] = 1.0 / op.machine_impedance[behind]
        voltage = op.power_flow.voltage[live_buses(op)]
        return Init(z={"vr": voltage.real, "vi": voltage.imag},
                    p={"ym_r": admittance.real, "ym_i": admittance.imag})

    def values(self, op, state, cache):
        if "pattern" not in cache:
            structure = bus_structure(op)
            cache["pattern"] = (structure.rows, structure.cols)
        net = bus_network(op, state, cache["pattern"])
        return {"Ybus_r": net.Y.real, "Ybus_i": net.Y.imag, "fixed": net.fixed}


def formulations(port: str) -> tuple[str, ...]:
    """The network formulations available for a machine port."""
    return NETWORKS if port == "emf" else ("reduced",)


def network_block(
    formulation: str, port: str, structure: BusStructure | None = None
) -> NetworkBlock:
    """The network block of a formulation for a machine port.

    Raises
    ------
    InputError
        For an unknown formulation, or ``sparse`` without a structure or for a current port.
    """
    if formulation not in NETWORKS:
        raise InputError(f"unknown network formulation {formulation!r} "
                         f"(known: {', '.join(NETWORKS)})")
    if formulation == "sparse":
        if port != "emf" or structure is None:
            raise InputError("the sparse network formulation needs the classical model and the "
                             "bus structure of the operating point")
        return BusNetwork(structure)
    return InternalNetwork() if port == "emf" else TerminalNetwork()
