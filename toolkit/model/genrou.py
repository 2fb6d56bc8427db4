"""The GENROU round-rotor subtransient machine as a block, and the ``detailed`` model.

GENROU (PSS/E's model, in ANDES's formulation: stator transients and the speed's effect on the
stator voltages neglected, quadratic saturation of the air-gap flux), per machine on the system
base, with ``psi''_d = g_d1 e'_q + (1 - g_d1) e''_d``, ``psi''_q = g_q1 e'_d + (1 - g_q1) e''_q``,
``g_d1 = (x''_d - x_l)/(x'_d - x_l)``, ``g_q1 = (x''_q - x_l)/(x'_q - x_l)``,
``g_d2 = (x'_d - x''_d)/(x'_d - x_l)^2``, ``g_q2 = (x'_q - x''_q)/(x'_q - x_l)^2``,
``g_qd = (x_q - x_l)/(x_d - x_l)``:

``T'_d0 de'_q/dt = E_fd - X_ad I_fd``,
``X_ad I_fd = e'_q + (x_d - x'_d)(g_d1 I_d - g_d2 e''_d + g_d2 e'_q) + S_e psi''_d``;
``T'_q0 de'_d/dt = -X_aq I_1q``,
``X_aq I_1q = e'_d + (x_q - x'_q)(g_q2 e'_d - g_q2 e''_q - g_q1 I_q) + S_e g_qd psi''_q``;
``T''_d0 de''_d/dt = -e''_d + e'_q - (x'_d - x_l) I_d``;
``T''_q0 de''_q/dt = -e''_q + e'_d + (x'_q - x_l) I_q``;

stator ``0 = psi''_q - V_d - r_a I_d + x''_q I_q``, ``0 = psi''_d - V_q - r_a I_q - x''_d I_d``
(the two-axis stator with the subtransient fluxes and reactances), air-gap power
``P_e = (V_q + r_a I_q) I_q + (V_d + r_a I_d) I_d`` and the saturation
``S_e |psi''| = B (|psi''| - A)^2`` for ``|psi''| >= A`` (0 below), A and B from S(1.0) and
S(1.2) (:func:`~toolkit.model.dynamics.quadratic_saturation`). ``S_e`` is a function of the
states only, so the algebraic equations stay affine in the stator currents.

Two limits reduce GENROU to the two-axis model (:mod:`toolkit.model.machines`): with
``x''_d = x'_d`` and ``x''_q = x'_q`` (then ``g_d1 = g_q1 = 1``, ``g_d2 = g_q2 = 0``:
``psi''_d = e'_q``, ``psi''_q = e'_d`` and the equations of ``e'_q``, ``e'_d`` are the two-axis
ones exactly, the subtransient states decoupled), and as ``T''_d0, T''_q0 -> 0`` (the subtransient
states become algebraic, ``e''_d = e'_q - (x'_d - x_l) I_d``, and substituting gives the two-axis
equations again); both without saturation.

Models (:data:`~toolkit.model.machines.MACHINE_MODELS`):

- ``genrou``: GENROU on every machine, the case's IEEE DC1 exciters
  (:mod:`toolkit.model.exciters`), ``P_m`` the controller's output applied to the shaft;
- ``detailed``: the file's own models: GENROU, its exciters (EXDC2, EXST1, ESST3A:
  :mod:`toolkit.model.exciters_ieee`) and its turbine-governors (TGOV1, IEEEG1:
  :mod:`toolkit.model.governors`). The controller's ``P_m`` is the governor's power reference;
  the shaft sees the turbine's output. Theorem 1's guarantee is for ``P_m`` applied directly to
  the shaft: the governor's lag (and droop) is outside it.

Both need the case's GENROU records (:func:`~toolkit.model.dynamics.case_dynamics`, attached by
the ANDES importer). Initialisation is exact for any data: the angle solves the q-axis equilibrium
(with saturation) by Newton's method from the unsaturated angle ``arg(V + (r_a + j x_q) I)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.errors import InputError
from toolkit.model.blocks import (
    Block,
    CurrentPort,
    Equilibrium,
    Init,
    Layout,
    MachineEquations,
    Var,
)
from toolkit.model.dynamics import GenrouRecord, case_dynamics, quadratic_saturation
from toolkit.model.machines import MachineModel, two_axis_stator
from toolkit.network.operating_point import OperatingPoint
from toolkit.units import impedance_on_system_base

_REACTANCES = ("ra", "xl", "xd", "xq", "xd1", "xq1", "xd2", "xq2")
_TIMES = ("Td10", "Tq10", "Td20", "Tq20")

_DATA = (
    ("ra", "pu", "Stator resistance (system base)."),
    ("xl", "pu", "Leakage reactance (system base)."),
    ("xd", "pu", "Synchronous reactance, d axis (system base)."),
    ("xq", "pu", "Synchronous reactance, q axis (system base)."),
    ("xd1", "pu", "Transient reactance x'_d (system base)."),
    ("xq1", "pu", "Transient reactance x'_q (system base)."),
    ("xd2", "pu", "Subtransient reactance x''_d (system base)."),
    ("xq2", "pu", "Subtransient reactance x''_q (system base)."),
    ("Td10", "s", "Open-circuit transient time constant T'_d0."),
    ("Tq10", "s", "Open-circuit transient time constant T'_q0."),
    ("Td20", "s", "Open-circuit subtransient time constant T''_d0."),
    ("Tq20", "s", "Open-circuit subtransient time constant T''_q0."),
    ("satA", "pu", "Air-gap flux where saturation starts."),
    ("satB", "1/pu", "Quadratic saturation gain."),
)


@dataclass(frozen=True)
class GenrouData:
    """GENROU data on the system base and the equilibrium from the power flow (per machine).

    Attributes
    ----------
    par : dict of str to numpy.ndarray
        ``ra`` .. ``Tq20`` (pu on the system base, s), ``satA`` (pu), ``satB`` (1/pu).
    delta0 : numpy.ndarray
        Rotor angles, rad.
    e1q0, e1d0, e2d0, e2q0 : numpy.ndarray
        Transient and subtransient EMFs, pu.
    efd0 : numpy.ndarray
        Field voltage, pu.
    id0, iq0 : numpy.ndarray
        Stator currents, pu.
    pm0 : numpy.ndarray
        Mechanical (air-gap) power, pu.
    """

    par: dict[str, np.ndarray]
    delta0: np.ndarray
    e1q0: np.ndarray
    e1d0: np.ndarray
    e2d0: np.ndarray
    e2q0: np.ndarray
    efd0: np.ndarray
    id0: np.ndarray
    iq0: np.ndarray
    pm0: np.ndarray


def genrou_records(layout: Layout) -> list[GenrouRecord]:
    """The GENROU record of every machine of the case, in case order.

    Raises
    ------
    InputError
        If the case has an infinite bus or a machine without GENROU data.
    """
    case = layout.case
    if not layout.all_dynamic:
        raise InputError("the GENROU model has no infinite bus: use the classical model")
    dynamics = case_dynamics(case)
    records = []
    for m in case.machines:
        record = dynamics.genrou_of(m.machine) if dynamics is not None else None
        if record is None:
            raise InputError(f"the GENROU model needs GENROU data for every machine; the machine "
                             f"at bus {m.label} has none")
        records.append(record)
    return records


def _saturation(psi: np.ndarray | ca.SX, a: np.ndarray | ca.SX, b: np.ndarray | ca.SX):  # noqa: ANN202
    """``S_e`` at air-gap flux ``psi`` (numpy or casadi)."""
    if isinstance(psi, np.ndarray):
        return np.where(psi >= a, b * (psi - a) ** 2 / psi, 0.0)
    return ca.if_else(psi >= a, b * (psi - a) ** 2 / psi, 0)


def genrou_data(op: OperatingPoint, layout: Layout) -> GenrouData:
    """GENROU data on the system base and the exact equilibrium at the power-flow point.

    The angle solves ``psi''_q (1 + S_e g_qd) = (x_q - x''_q) I_q`` (the q-axis equilibrium) by
    Newton's method; without saturation it is ``arg(V + (r_a + j x_q) I)``.

    Raises
    ------
    InputError
        As :func:`genrou_records`, or for inconsistent reactances (``x_l < x''_d <= x'_d``
        needed) or an initialisation that does not converge.
    """
    case = op.case
    records = genrou_records(layout)
    base = case.base_mva
    par: dict[str, list[float]] = {k: [] for k, _, _ in _DATA}
    for m, r in zip(case.machines, records, strict=True):
        for name in _REACTANCES:
            par[name].append(float(impedance_on_system_base(getattr(r, name), m.mva_base,
                                                            base).real))
        for name in _TIMES:
            par[name].append(float(getattr(r, name)))
        if not (r.xl < r.xd2 <= r.xd1 and r.xl < r.xq2 <= r.xq1 and r.xd1 < r.xd
                and r.xq1 <= r.xq):
            raise InputError(f"GENROU data of the machine at bus {m.label} need x_l < x''_d <= "
                             f"x'_d < x_d and x_l < x''_q <= x'_q <= x_q")
        if min(r.Td10, r.Tq10, r.Td20, r.Tq20) <= 0:
            raise InputError(f"GENROU time constants of the machine at bus {m.label} must be > 0")
        sat_a, sat_b = quadratic_saturation(1.0, r.S10, 1.2, r.S12 if r.S12 != 0 else 1.0)
        par["satA"].append(sat_a)
        par["satB"].append(sat_b)
    p = {k: np.array(v) for k, v in par.items()}
    gqd = (p["xq"] - p["xl"]) / (p["xd"] - p["xl"])
    v = op.terminal_voltage
    i = op.current

    def frame(delta: np.ndarray) -> tuple[np.ndarray, ...]:
        rot = np.exp(-1j * (delta - np.pi / 2))
        idq, vdq = i * rot, v * rot
        id_, iq = idq.real, idq.imag
        vd, vq = vdq.real, vdq.imag
        psi2d = vq + p["ra"] * iq + p["xd2"] * id_
        psi2q = vd + p["ra"] * id_ - p["xq2"] * iq
        return id_, iq, vd, vq, psi2d, psi2q

    def residual(delta: np.ndarray) -> np.ndarray:
        id_, iq, _, _, psi2d, psi2q = frame(delta)
        se = _saturation(np.hypot(psi2d, psi2q), p["satA"], p["satB"])
        return psi2q * (1 + se * gqd) - (p["xq"] - p["xq2"]) * iq

    delta = np.angle(v + (p["ra"] + 1j * p["xq"]) * i)
    for _ in range(50):
        f = residual(delta)
        if np.all(np.abs(f) < 1e-13):
            break
        h = 1e-7
        delta = delta - f * h / (residual(delta + h) - f)
    else:
        raise InputError("the GENROU initialisation did not converge")
    id_, iq, vd, vq, psi2d, psi2q = frame(delta)
    se = _saturation(np.hypot(psi2d, psi2q), p["satA"], p["satB"])
    e1q = psi2d + (p["xd1"] - p["xd2"]) * id_
    e2d = e1q - (p["xd1"] - p["xl"]) * id_
    e1d = psi2q - (p["xq1"] - p["xq2"]) * iq
    e2q = e1d + (p["xq1"] - p["xl"]) * iq
    efd = e1q + (p["xd"] - p["xd1"]) * id_ + se * psi2d
    pm = (vq + p["ra"] * iq) * iq + (vd + p["ra"] * id_) * id_
    return GenrouData(p, delta, e1q, e1d, e2d, e2q, efd, id_, iq, pm)


def genrou_field_current(v: Mapping[str, ca.SX], id_: ca.SX) -> ca.SX:
    """The field current ``X_ad I_fd`` (pu, in field-voltage units) of GENROU.

    ``X_ad I_fd = e'_q + (x_d - x'_d)(g_d1 I_d - g_d2 e''_d + g_d2 e'_q) + S_e psi''_d``; it
    equals E_fd at an equilibrium. ``v`` holds the machine's states and data, ``id_`` is I_d.
    """
    xl, xd, xd1, xd2 = v["xl"], v["xd"], v["xd1"], v["xd2"]
    e1q, e2d = v["e1q"], v["e2d"]
    gd1 = (xd2 - xl) / (xd1 - xl)
    gd2 = (xd1 - xd2) / (xd1 - xl) ** 2
    gq1 = (v["xq2"] - xl) / (v["xq1"] - xl)
    psi2d = gd1 * e1q + (1 - gd1) * e2d
    psi2q = gq1 * v["e1d"] + (1 - gq1) * v["e2q"]
    se = _saturation(ca.sqrt(psi2d ** 2 + psi2q ** 2), v["satA"], v["satB"])
    return e1q + (xd - xd1) * (gd1 * id_ - gd2 * e2d + gd2 * e1q) + se * psi2d


def genrou_flux(
    v: Mapping[str, ca.SX], efd: ca.SX, id_: ca.SX, iq: ca.SX
) -> tuple[list[ca.SX], ca.SX, ca.SX]:
    """Time derivatives of ``e'_q, e'_d, e''_d, e''_q`` (pu/s) and the subtransient fluxes.

    Parameters
    ----------
    v : mapping of str to casadi.SX
        The states ``e1q``, ``e1d``, ``e2d``, ``e2q`` and the data (:data:`_DATA`).
    efd : casadi.SX
        Field voltage, pu.
    id_, iq : casadi.SX
        Stator currents, pu.

    Returns
    -------
    derivatives : list of casadi.SX
        ``[de'_q/dt, de'_d/dt, de''_d/dt, de''_q/dt]``.
    psi2d, psi2q : casadi.SX
        Subtransient fluxes psi''_d and psi''_q, pu.
    """
    xl, xd, xq, xd1, xq1, xd2, xq2 = (v[k] for k in ("xl", "xd", "xq", "xd1", "xq1", "xd2",
                                                     "xq2"))
    e1q, e1d, e2d, e2q = v["e1q"], v["e1d"], v["e2d"], v["e2q"]
    gd1 = (xd2 - xl) / (xd1 - xl)
    gq1 = (xq2 - xl) / (xq1 - xl)
    gq2 = (xq1 - xq2) / (xq1 - xl) ** 2
    gqd = (xq - xl) / (xd - xl)
    psi2d = gd1 * e1q + (1 - gd1) * e2d
    psi2q = gq1 * e1d + (1 - gq1) * e2q
    se = _saturation(ca.sqrt(psi2d ** 2 + psi2q ** 2), v["satA"], v["satB"])
    xad_ifd = genrou_field_current(v, id_)
    xaq_i1q = e1d + (xq - xq1) * (gq2 * e1d - gq2 * e2q - gq1 * iq) + se * gqd * psi2q
    return [
        (efd - xad_ifd) / v["Td10"],
        -xaq_i1q / v["Tq10"],
        (-e2d + e1q - (xd1 - xl) * id_) / v["Td20"],
        (-e2q + e1d + (xq1 - xl) * iq) / v["Tq20"],
    ], psi2d, psi2q


class Genrou(MachineModel):
    """GENROU on every machine with the case's DC1 exciters; no governor, no infinite bus."""

    name = "genrou"
    port = "current"
    takes_exciter = True

    def check(self, layout: Layout) -> None:
        genrou_records(layout)

    def states(self, layout: Layout) -> tuple[Var, ...]:
        return (Var("e1q", "pu", "Transient EMF e'_q."), Var("e1d", "pu", "Transient EMF e'_d."),
                Var("e2d", "pu", "Subtransient state e''_d (d-axis damper flux)."),
                Var("e2q", "pu", "Subtransient state e''_q (q-axis damper flux)."))

    def algebraic(self, layout: Layout) -> tuple[Var, ...]:
        return (Var("id", "pu", "Stator current, d axis."),
                Var("iq", "pu", "Stator current, q axis."))

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        return (*(Var(*row) for row in _DATA),
                Var("efd_const", "pu", "Field voltage of a machine without exciter."))

    def equations(self, v, delta, efd, voltage, layout) -> MachineEquations:
        vr, vi = voltage
        efd_all = ca.vertcat(*(efd[i] if i in efd else v["efd_const"][k]
                               for k, i in enumerate(layout.dynamic_index)))
        ode, psi2d, psi2q = genrou_flux(v, efd_all, v["id"], v["iq"])
        stator, inj_r, inj_i, pe = two_axis_stator(
            delta, psi2d, psi2q, vr, vi, v["id"], v["iq"],
            {"ra": v["ra"], "xdp": v["xd2"], "xqp": v["xq2"]})
        return MachineEquations(ode, stator, delta, CurrentPort(inj_r, inj_i, pe))

    def initialise(self, op: OperatingPoint, layout: Layout) -> tuple[Init, Equilibrium]:
        data = genrou_data(op, layout)
        p = dict(data.par)
        p["efd_const"] = data.efd0
        init = Init(x={"e1q": data.e1q0, "e1d": data.e1d0, "e2d": data.e2d0, "e2q": data.e2q0},
                    z={"id": data.id0, "iq": data.iq0}, p=p)
        return init, Equilibrium(data.delta0, data.pm0, data.efd0)


class Detailed(Genrou):
    """The file's own models: GENROU, its exciters (EXDC2, EXST1, ESST3A) and turbine-governors
    (TGOV1, IEEEG1)."""

    name = "detailed"

    def exciter_block(self, layout: Layout) -> Block | None:
        from toolkit.model.exciters_ieee import FileExciters

        return FileExciters(layout)

    def governor_block(self, layout: Layout) -> Block | None:
        from toolkit.model.governors import FileGovernors

        return FileGovernors(layout)


GENROU = Genrou()
"""The GENROU machine model block (with the case's DC1 exciters)."""
DETAILED = Detailed()
"""The file's own dynamic models (GENROU, EXDC2, TGOV1)."""
