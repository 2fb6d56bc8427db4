"""Machine models as blocks: the classical swing model and the Sauer-Pai two-axis model.

Each machine model is one :class:`~toolkit.model.blocks.Block` (:data:`CLASSICAL`,
:data:`TWO_AXIS`) that declares its states, algebraic variables and parameters with units, writes
its equations and initialises itself from the power flow; the rotor's swing equation
(:data:`~toolkit.model.blocks.ROTOR`) is shared. Adding a machine model means adding one block
here and listing it in :data:`MACHINE_MODELS`: a :class:`MachineModel` with its declarations,
``port`` (``emf`` or ``current``, see :mod:`toolkit.model.network_blocks`), ``takes_exciter``,
``check``, ``equations`` and ``initialise`` (returning the :class:`~toolkit.model.blocks
.Equilibrium` the rotor, exciter and controller start from).

Classical (constant EMF |E_i| behind x'_d on the network reduced to the internal nodes):

``d delta/dt = omega``, ``M d omega/dt = P_m - P_e - D omega``,
``P_e = Re(E conj(Y E))`` with ``E = |E| e^{j delta}``.

Two-axis (Sauer and Pai, "Power System Dynamics and Stability", sec. 6.5, stator resistance kept,
stator transients and saturation neglected), per machine on the system base:

``T'_d0 dE'_q/dt = -E'_q - (x_d - x'_d) I_d + E_fd``,
``T'_q0 dE'_d/dt = -E'_d + (x_q - x'_q) I_q``,
``0 = E'_d - V_d - r_a I_d + x'_q I_q``, ``0 = E'_q - V_q - r_a I_q - x'_d I_d``,
``P_e = (V_q + r_a I_q) I_q + (V_d + r_a I_d) I_d`` (air-gap power),

with the machine frame ``V_d + j V_q = V e^{-j(delta - pi/2)}``. E_fd comes from the IEEE DC1
exciter (:mod:`toolkit.model.exciters`) where the machine has one; a machine without exciter keeps
E_fd constant.

Left out, in both models: magnetic saturation (the exciter's S_E and the machine's), governors and
turbines (P_m is the controller's output, or constant), subtransient and stator dynamics, and
frequency dependence of the network. The classical model also leaves out flux decay, saliency and
the exciters. Loads are constant admittances at their power-flow voltage in both models.

The subtransient GENROU model, with saturation, and the file's own exciters and governors are the
``genrou`` and ``detailed`` models of :mod:`toolkit.model.genrou`, listed here too; a machine
model's ``exciter_block`` and ``governor_block`` say which exciter (DC1 by default) and which
turbine-governor (none by default) it is assembled with.

Examples
--------
>>> machine_model("two-axis").port, CLASSICAL.port
('current', 'emf')
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.cases.case import Case
from toolkit.errors import InputError
from toolkit.model.blocks import (
    Block,
    CurrentPort,
    EmfPort,
    Equilibrium,
    Init,
    Layout,
    MachineEquations,
    Var,
    embed,
)
from toolkit.network.operating_point import OperatingPoint
from toolkit.units import impedance_on_system_base


@dataclass(frozen=True)
class TwoAxisData:
    """Two-axis machine data on the system base, and its equilibrium.

    Attributes
    ----------
    ra, xd, xdp, xq, xqp : numpy.ndarray
        Resistance and reactances, pu (system base).
    Td0, Tq0 : numpy.ndarray
        Open-circuit transient time constants, s.
    delta0 : numpy.ndarray
        Rotor angles (q axis), rad.
    eqp0, edp0, efd0 : numpy.ndarray
        Transient EMFs and field voltage at equilibrium, pu.
    id0, iq0 : numpy.ndarray
        Stator currents, pu.
    pm0 : numpy.ndarray
        Mechanical (air-gap) power at equilibrium, pu.
    """

    ra: np.ndarray
    xd: np.ndarray
    xdp: np.ndarray
    xq: np.ndarray
    xqp: np.ndarray
    Td0: np.ndarray
    Tq0: np.ndarray
    delta0: np.ndarray
    eqp0: np.ndarray
    edp0: np.ndarray
    efd0: np.ndarray
    id0: np.ndarray
    iq0: np.ndarray
    pm0: np.ndarray


def two_axis_data(op: OperatingPoint) -> TwoAxisData:
    """Two-axis data on the system base and the equilibrium from the power flow.

    Raises
    ------
    InputError
        If a machine is an infinite bus or lacks two-axis data.
    """
    case: Case = op.case
    base = case.base_mva
    cols: dict[str, list[float]] = {k: [] for k in ("ra", "xd", "xdp", "xq", "xqp", "Td0", "Tq0")}
    for m in case.machines:
        if m.infinite_bus or not m.has_two_axis_data:
            raise InputError(
                f"the two-axis model needs x_d, x'_d, T'_d0, x_q, x'_q, T'_q0 for every machine; "
                f"the machine at bus {m.bus} has none"
            )

        def sys(z: float, m=m) -> float:
            return float(impedance_on_system_base(z, m.mva_base, base).real)

        cols["ra"].append(sys(m.ra_pu))
        cols["xd"].append(sys(m.xd_pu))
        cols["xdp"].append(sys(m.xdp_pu))
        cols["xq"].append(sys(m.xq_pu))
        cols["xqp"].append(sys(m.xqp_pu))
        cols["Td0"].append(float(m.Tdop_s))
        cols["Tq0"].append(float(m.Tqop_s))
    a = {k: np.array(v) for k, v in cols.items()}
    v = op.terminal_voltage
    i = op.current
    e_q = v + (a["ra"] + 1j * a["xq"]) * i
    delta = np.angle(e_q)
    rot = np.exp(-1j * (delta - np.pi / 2))
    idq = i * rot
    vdq = v * rot
    id0, iq0 = idq.real, idq.imag
    vd, vq = vdq.real, vdq.imag
    edp = vd + a["ra"] * id0 - a["xqp"] * iq0
    eqp = vq + a["ra"] * iq0 + a["xdp"] * id0
    efd = eqp + (a["xd"] - a["xdp"]) * id0
    pm = (vq + a["ra"] * iq0) * iq0 + (vd + a["ra"] * id0) * id0
    return TwoAxisData(delta0=delta, eqp0=eqp, edp0=edp, efd0=efd, id0=id0, iq0=iq0, pm0=pm, **a)


def two_axis_flux(
    eqp: ca.SX, edp: ca.SX, efd: ca.SX, id_: ca.SX, iq: ca.SX, par: dict[str, ca.SX]
) -> tuple[ca.SX, ca.SX]:
    """Time derivatives of E'_q and E'_d, pu/s."""
    deqp = (-eqp - (par["xd"] - par["xdp"]) * id_ + efd) / par["Td0"]
    dedp = (-edp + (par["xq"] - par["xqp"]) * iq) / par["Tq0"]
    return deqp, dedp


def two_axis_stator(
    delta: ca.SX, eqp: ca.SX, edp: ca.SX, vr: ca.SX, vi: ca.SX, id_: ca.SX, iq: ca.SX,
    par: Mapping[str, ca.SX],
) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    """Stator residuals of the two-axis model, its injected current and its air-gap power.

    Parameters
    ----------
    delta, eqp, edp : casadi.SX
        Rotor angles (rad) and transient EMFs (pu).
    vr, vi : casadi.SX
        Terminal voltage (network frame), pu.
    id_, iq : casadi.SX
        Stator currents (machine frame), pu.
    par : mapping
        ``ra``, ``xdp``, ``xqp`` (pu).

    Returns
    -------
    residual : casadi.SX
        Stator residuals, d axis then q axis (2 n), pu.
    inj_r, inj_i : casadi.SX
        Current injected at the terminal (network frame), pu.
    pe : casadi.SX
        Air-gap powers, pu.
    """
    sin_d, cos_d = ca.sin(delta), ca.cos(delta)
    vd = vr * sin_d - vi * cos_d
    vq = vr * cos_d + vi * sin_d
    stator_d = edp - vd - par["ra"] * id_ + par["xqp"] * iq
    stator_q = eqp - vq - par["ra"] * iq - par["xdp"] * id_
    inj_r = id_ * sin_d + iq * cos_d
    inj_i = -id_ * cos_d + iq * sin_d
    pe = (vq + par["ra"] * iq) * iq + (vd + par["ra"] * id_) * id_
    return ca.vertcat(stator_d, stator_q), inj_r, inj_i, pe


class MachineModel(Block):
    """A machine model block (see the module docstring for what it provides).

    Attributes
    ----------
    name : str
        The model's name (``model=`` of :func:`~toolkit.model.closed_loop.build_model`).
    port : str
        ``emf`` (:class:`~toolkit.model.blocks.EmfPort`) or ``current``
        (:class:`~toolkit.model.blocks.CurrentPort`).
    takes_exciter : bool
        Whether the machines' exciter records are used (E_fd is an input).
    """

    name = "machine"
    port = "emf"
    takes_exciter = False

    def check(self, layout: Layout) -> None:
        """Raise :class:`InputError` if the model cannot represent the case."""

    def exciter_block(self, layout: Layout) -> Block | None:
        """The exciter block when :attr:`takes_exciter` (the case's DC1 exciters by default)."""
        from toolkit.model.exciters import DC1

        return DC1

    def governor_block(self, layout: Layout) -> Block | None:
        """The turbine-governor block between the controller and the shaft (none by default)."""
        return None

    def equations(
        self,
        v: Mapping[str, ca.SX],
        delta: ca.SX,
        efd: Mapping[int, ca.SX],
        voltage: tuple[ca.SX, ca.SX] | None,
        layout: Layout,
    ) -> MachineEquations:
        """The model's equations.

        Parameters
        ----------
        v : mapping of str to casadi.SX
            The block's own symbols by name.
        delta : casadi.SX
            Rotor angles of the dynamic machines, rad (the rotor's state).
        efd : mapping of int to casadi.SX
            Field voltage (pu) by case position of the machines with an exciter.
        voltage : tuple of casadi.SX or None
            Terminal voltage (real, imaginary; pu, per machine) when the network solves for it.
        layout : Layout
            The case's machines.
        """
        raise NotImplementedError

    def initialise(self, op: OperatingPoint, layout: Layout) -> tuple[Init, Equilibrium]:
        """Values at the operating point and the equilibrium the other blocks start from."""
        raise NotImplementedError


class Classical(MachineModel):
    """Constant EMF behind x'_d; infinite buses allowed (their angle fixed, P_m = P_e)."""

    name = "classical"
    port = "emf"

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        return (Var("E", "pu", "EMF magnitude behind r_a + j x'_d (every machine).", "all"),
                Var("delta_fixed", "rad", "Angle of an infinite bus (the entries of the other "
                    "machines are not read).", "all"))

    def equations(self, v, delta, efd, voltage, layout) -> MachineEquations:
        delta_all = embed(layout.case, delta, v["delta_fixed"])
        return MachineEquations([], ca.SX(0, 1), delta_all, EmfPort(v["E"], delta_all))

    def initialise(self, op: OperatingPoint, layout: Layout) -> tuple[Init, Equilibrium]:
        dyn = op.case.dynamic
        init = Init(p={"E": op.E, "delta_fixed": op.delta0})
        return init, Equilibrium(op.delta0[dyn], op.Pm0[dyn])


_TWO_AXIS_DATA = (
    ("ra", "pu", "Stator resistance (system base)."),
    ("xd", "pu", "Synchronous reactance, d axis (system base)."),
    ("xdp", "pu", "Transient reactance x'_d (system base)."),
    ("xq", "pu", "Synchronous reactance, q axis (system base)."),
    ("xqp", "pu", "Transient reactance x'_q (system base)."),
    ("Td0", "s", "Open-circuit transient time constant T'_d0."),
    ("Tq0", "s", "Open-circuit transient time constant T'_q0."),
)


class TwoAxis(MachineModel):
    """Sauer-Pai two-axis model; takes the DC1 exciter; no infinite bus."""

    name = "two-axis"
    port = "current"
    takes_exciter = True

    def check(self, layout: Layout) -> None:
        if not layout.all_dynamic:
            raise InputError("the two-axis model has no infinite bus: use the classical model")

    def states(self, layout: Layout) -> tuple[Var, ...]:
        return (Var("eqp", "pu", "Transient EMF E'_q."), Var("edp", "pu", "Transient EMF E'_d."))

    def algebraic(self, layout: Layout) -> tuple[Var, ...]:
        return (Var("id", "pu", "Stator current, d axis."),
                Var("iq", "pu", "Stator current, q axis."))

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        return (*(Var(*row) for row in _TWO_AXIS_DATA),
                Var("efd_const", "pu", "Field voltage of a machine without exciter."))

    def equations(self, v, delta, efd, voltage, layout) -> MachineEquations:
        vr, vi = voltage
        stator, inj_r, inj_i, pe = two_axis_stator(delta, v["eqp"], v["edp"], vr, vi, v["id"],
                                                   v["iq"], v)
        efd_all = ca.vertcat(*(efd[i] if i in efd else v["efd_const"][k]
                               for k, i in enumerate(layout.dynamic_index)))
        deqp, dedp = two_axis_flux(v["eqp"], v["edp"], efd_all, v["id"], v["iq"], v)
        return MachineEquations([deqp, dedp], stator, delta, CurrentPort(inj_r, inj_i, pe))

    def initialise(self, op: OperatingPoint, layout: Layout) -> tuple[Init, Equilibrium]:
        data = two_axis_data(op)
        p = {name: getattr(data, name) for name, _, _ in _TWO_AXIS_DATA}
        p["efd_const"] = data.efd0
        init = Init(x={"eqp": data.eqp0, "edp": data.edp0}, z={"id": data.id0, "iq": data.iq0},
                    p=p)
        return init, Equilibrium(data.delta0, data.pm0, data.efd0)


CLASSICAL = Classical()
"""The classical machine model block."""
TWO_AXIS = TwoAxis()
"""The two-axis machine model block."""



class _MachineModels(Mapping):
    """The machine model blocks by name; the GENROU models (:mod:`toolkit.model.genrou`, which
    imports this module) are looked up on first use."""

    def _blocks(self) -> dict[str, MachineModel]:
        from toolkit.model.genrou import DETAILED, GENROU

        return {b.name: b for b in (CLASSICAL, TWO_AXIS, GENROU, DETAILED)}

    def __getitem__(self, name: str) -> MachineModel:
        return self._blocks()[name]

    def __iter__(self):  # noqa: ANN204
        return iter(MODELS)

    def __len__(self) -> int:
        return len(MODELS)


MACHINE_MODELS: Mapping[str, MachineModel] = _MachineModels()
"""The machine model blocks by name."""
MODELS = ("classical", "two-axis", "genrou", "detailed")
"""The machine models' names."""


def machine_model(model: str | MachineModel) -> MachineModel:
    """The block of a machine model (by name, or the block itself).

    Raises
    ------
    InputError
        For an unknown name.
    """
    if isinstance(model, MachineModel):
        return model
    if model not in MACHINE_MODELS:
        raise InputError(f"unknown model {model!r} (known: {', '.join(MODELS)})")
    return MACHINE_MODELS[model]
