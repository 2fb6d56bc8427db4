"""Component blocks of the closed loop: what a block declares and how blocks are assembled.

The closed loop (:func:`~toolkit.model.closed_loop.build_model`) is assembled from five blocks,
each declaring its variables (with unit and meaning), its equations and its initialisation from
the operating point in one place:

- the rotor (:data:`ROTOR`, the swing equation every machine model shares);
- a machine model (:mod:`toolkit.model.machines`: classical, two-axis);
- the DC1 exciter (:mod:`toolkit.model.exciters`), for machine models that take one;
- the controller (:mod:`toolkit.model.controllers`: none, primitive, adaptive, stabiliser, with
  the P_m limits and the metrics);
- the network, the algebraic part (:mod:`toolkit.model.network_blocks`: reduced or sparse).

A block provides

- ``states(layout)``, ``algebraic(layout)``, ``parameters(layout)``: its :class:`Var`
  declarations (name, unit, meaning, which machines or network entries they run over);
- ``equations(v, ...)``: its right-hand sides from its own symbols ``v`` (name -> casadi.SX)
  and the signals of the blocks it is coupled to;
- ``initialise(op, ...)``: an :class:`Init`, the values of its states, algebraic variables and
  parameters at the operating point.

A machine model also says how it meets the network (its ``port``: ``emf``, a voltage behind an
impedance, or ``current``, a current injected at the terminal whose voltage the network solves
for), whether it takes an exciter, and the :class:`Equilibrium` (angles, P_m, E_fd) the other
blocks start from. The network formulations are chosen by ``(formulation, port)``, never by the
machine model, so a new machine model with an existing port is one new block and nothing else.

Examples
--------
>>> from toolkit.cases import load_case
>>> layout = Layout.of(load_case("smib"))
>>> [var.name for var in ROTOR.states(layout)], layout.labels("dynamic")
(['delta', 'omega'], ['1'])
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from toolkit.cases.case import Case
from toolkit.model.parameters import PLANT_PARAMETERS, Param
from toolkit.network.operating_point import OperatingPoint


@dataclass(frozen=True)
class Var:
    """One declared variable of a block: a state, an algebraic variable or a parameter.

    Attributes
    ----------
    name : str
        Block name in ``x_blocks``/``z_blocks``/``p_blocks``; entries are ``<name>_<label>``.
    unit : str
        Unit of the value.
    meaning : str
        One sentence.
    over : str or tuple of str
        The labels: ``dynamic`` (one per dynamic machine, by bus), ``all`` (every machine),
        ``exciter`` (machines with an exciter), ``one`` (a single entry labelled ``all``),
        ``dynamic_pairs``/``all_pairs`` (an n x n matrix, column-major, ``<i>_<j>``), or
        explicit labels.
    """

    name: str
    unit: str
    meaning: str
    over: str | tuple[str, ...] = "dynamic"

    @classmethod
    def of(cls, param: Param, over: str | tuple[str, ...] = "dynamic") -> Var:
        """The variable of a declared :class:`~toolkit.model.parameters.Param` (same unit)."""
        return cls(param.name, param.unit, param.meaning, over)


Declaration = Var | tuple[Var, ...]
"""A variable, or variables stored label by label (``a_1, b_1, a_2, b_2, ...``)."""


@dataclass(frozen=True)
class Layout:
    """Which machines a case has: the labels the blocks' variables run over.

    Attributes
    ----------
    case : Case
        The case.
    dynamic_index : tuple of int
        Case positions of the machines with dynamics (not infinite buses).
    exciter_index : tuple of int
        Case positions of the machines with an exciter record.
    """

    case: Case
    dynamic_index: tuple[int, ...]
    exciter_index: tuple[int, ...]

    @classmethod
    def of(cls, case: Case) -> Layout:
        """The layout of a case (O(n + n_exciter))."""
        excited = {e.machine for e in case.exciters}
        return cls(
            case,
            tuple(i for i, m in enumerate(case.machines) if not m.infinite_bus),
            tuple(i for i, m in enumerate(case.machines) if m.machine in excited),
        )

    def dynamic_position(self, index: Sequence[int]) -> list[int]:
        """Positions among the dynamic machines of the given case positions."""
        where = {i: k for k, i in enumerate(self.dynamic_index)}
        return [where[i] for i in index]

    @property
    def all_dynamic(self) -> bool:
        """True when no machine is an infinite bus."""
        return len(self.dynamic_index) == len(self.case.machines)

    def labels(self, over: str | tuple[str, ...]) -> list[str]:
        """The labels of a :class:`Var` (see :attr:`Var.over`)."""
        if not isinstance(over, str):
            return list(over)
        machines = self.case.machines
        if over == "one":
            return ["all"]
        index = {"dynamic": self.dynamic_index, "dynamic_pairs": self.dynamic_index,
                 "all": range(len(machines)), "all_pairs": range(len(machines)),
                 "exciter": self.exciter_index}[over]
        labels = [machines[i].label for i in index]
        if over.endswith("_pairs"):
            return [f"{i}_{j}" for j in labels for i in labels]
        return labels


@dataclass
class Init:
    """Values of a block's variables at the operating point, by block name.

    Attributes
    ----------
    x, z, p : dict of str to numpy.ndarray
        States, algebraic variables and parameters (units as declared).
    """

    x: dict[str, np.ndarray | float] = field(default_factory=dict)
    z: dict[str, np.ndarray | float] = field(default_factory=dict)
    p: dict[str, np.ndarray | float] = field(default_factory=dict)


@dataclass(frozen=True)
class Equilibrium:
    """The machine model's equilibrium, which the rotor, exciter and controller start from.

    Attributes
    ----------
    delta0 : numpy.ndarray
        Rotor angles of the dynamic machines, rad.
    pm0 : numpy.ndarray
        Mechanical powers, pu.
    efd0 : numpy.ndarray or None
        Field voltages, pu (per dynamic machine; None for a model without field).
    """

    delta0: np.ndarray
    pm0: np.ndarray
    efd0: np.ndarray | None = None


@dataclass(frozen=True)
class EmfPort:
    """A machine model that meets the network as a voltage behind its impedance.

    Attributes
    ----------
    E : casadi.SX
        EMF magnitudes, pu, every machine in case order.
    delta : casadi.SX
        EMF angles, rad, every machine in case order (fixed at an infinite bus).
    """

    E: ca.SX
    delta: ca.SX


@dataclass(frozen=True)
class CurrentPort:
    """A machine model that injects a current at its terminal and computes its own power.

    Attributes
    ----------
    inj_r, inj_i : casadi.SX
        Injected current (network frame), pu, per machine.
    pe : casadi.SX
        Electrical (air-gap) power, pu, per machine.
    """

    inj_r: ca.SX
    inj_i: ca.SX
    pe: ca.SX


Port = EmfPort | CurrentPort
"""How a machine model meets the network."""


@dataclass(frozen=True)
class MachineEquations:
    """What a machine model's ``equations`` returns.

    Attributes
    ----------
    ode : list of casadi.SX
        Time derivatives of its states, in declaration order.
    alg : casadi.SX
        Its algebraic residuals (0 x 1 when none).
    delta : casadi.SX
        Rotor angles of every machine in case order, rad (the ``delta`` output).
    port : EmfPort or CurrentPort
        What the network block reads.
    """

    ode: list[ca.SX]
    alg: ca.SX
    delta: ca.SX
    port: Port


class Vectors:
    """Named blocks of one symbolic vector (states, algebraic variables or parameters)."""

    def __init__(self, prefix: str) -> None:
        self.prefix = prefix
        self.symbols: list[ca.SX] = []
        self.names: list[str] = []
        self.slices: dict[str, slice] = {}

    def add(self, block: str, labels: list[str]) -> ca.SX:
        """Append a block of ``len(labels)`` symbols named ``<block>_<label>``."""
        start = len(self.names)
        symbol = ca.SX.sym(block, len(labels))
        self.symbols.append(symbol)
        self.names.extend(f"{block}_{label}" for label in labels)
        self.slices[block] = slice(start, start + len(labels))
        return symbol

    def add_interleaved(self, blocks: list[str], labels: list[str]) -> list[ca.SX]:
        """Blocks stored label by label (``a_1, b_1, a_2, b_2, ...``): strided slices.

        The order of the unknowns is the elimination order of a sparse LU without pivoting
        for fill: keeping a bus's two voltage components together keeps the fill local.
        """
        start, k = len(self.names), len(blocks)
        symbol = ca.SX.sym("_".join(blocks), k * len(labels))
        self.symbols.append(symbol)
        self.names.extend(f"{block}_{label}" for label in labels for block in blocks)
        stop = start + k * len(labels)
        for j, block in enumerate(blocks):
            self.slices[block] = slice(start + j, stop, k)
        return [symbol[j::k] for j in range(k)]

    def declare(self, declarations: Sequence[Declaration], layout: Layout,
                into: dict[str, ca.SX]) -> None:
        """Create the symbols of a block's declarations and put them into ``into`` by name."""
        for item in declarations:
            if isinstance(item, Var):
                into[item.name] = self.add(item.name, layout.labels(item.over))
            else:
                parts = self.add_interleaved([v.name for v in item], layout.labels(item[0].over))
                into.update({v.name: s for v, s in zip(item, parts, strict=True)})

    def vector(self) -> ca.SX:
        """All blocks stacked (0 x 1 when empty)."""
        return ca.vertcat(*self.symbols) if self.symbols else ca.SX(0, 1)


class Block:
    """A component of the closed loop (see the module docstring for what a block provides).

    The default declarations are empty; a block overrides those it has.
    """

    name = "block"

    def states(self, layout: Layout) -> tuple[Declaration, ...]:
        """Differential states."""
        return ()

    def algebraic(self, layout: Layout) -> tuple[Declaration, ...]:
        """Algebraic variables."""
        return ()

    def parameters(self, layout: Layout) -> tuple[Declaration, ...]:
        """Parameters."""
        return ()

    def declarations(self, layout: Layout) -> dict[str, tuple[Declaration, ...]]:
        """Every declaration by vector (``x``, ``z``, ``p``): the source of the docs' tables."""
        return {"x": self.states(layout), "z": self.algebraic(layout),
                "p": self.parameters(layout)}


_PLANT = {p.name: p for p in PLANT_PARAMETERS}


class Rotor(Block):
    """The swing equation every machine model shares (the paper's eqn 1).

    ``d delta/dt = omega``, ``M d omega/dt = P_m - P_e - p_dist - D omega``, per dynamic machine;
    ``P_m`` comes from the controller and ``P_e`` from the machine model and network.
    """

    name = "rotor"

    def states(self, layout: Layout) -> tuple[Var, ...]:
        return (Var("delta", "rad", "Rotor angle (synchronous frame)."),
                Var("omega", "rad/s", "Rotor speed deviation."))

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        return (Var.of(_PLANT["M"]), Var.of(_PLANT["D"]),
                Var("p_dist", "pu", "Electrical power drawn at the machine: the disturbance "
                    "input of the linearisation (0 in simulations)."))

    def equations(self, v: Mapping[str, ca.SX], pm: ca.SX, pe: ca.SX) -> list[ca.SX]:
        """``[d delta/dt, d omega/dt]`` (rad/s, rad/s^2) for mechanical and electrical powers."""
        return [v["omega"], (pm - pe - v["p_dist"] - v["D"] * v["omega"]) / v["M"]]

    def initialise(self, op: OperatingPoint, eq: Equilibrium) -> Init:
        """Angles from the machine model's equilibrium, zero speed, the case's M and D."""
        dyn = op.case.dynamic
        return Init(x={"delta": eq.delta0}, p={"M": op.case.M[dyn], "D": op.case.D[dyn]})


ROTOR = Rotor()
"""The rotor block."""


def embed(case: Case, dynamic: ca.SX, fixed: ca.SX) -> ca.SX:
    """Every machine's value in case order: ``dynamic`` rows, ``fixed[i]`` at an infinite bus.

    Parameters
    ----------
    case : Case
        The case.
    dynamic : casadi.SX
        One entry per dynamic machine.
    fixed : casadi.SX
        One entry per machine (case order); only the infinite buses' entries are read.
    """
    if all(not m.infinite_bus for m in case.machines):
        return dynamic
    rows, k = [], 0
    for i, m in enumerate(case.machines):
        if m.infinite_bus:
            rows.append(fixed[i])
        else:
            rows.append(dynamic[k])
            k += 1
    return ca.vertcat(*rows)
