"""The exciters of a case's file as blocks: EXDC2 (IEEE DC2A type), EXST1 and ESST3A (static).

:class:`FileExciters` puts the three kinds side by side for the ``detailed`` model
(:mod:`toolkit.model.genrou`); each machine has at most one. The static exciters read the
machine's field current ``X_ad I_fd`` (:func:`~toolkit.model.genrou.genrou_field_current`) and,
for ESST3A, its terminal current; see :class:`Exst1Exciters` and :class:`Esst3aExciters`. Their
first-order stages with a zero time constant have no state. All three follow ANDES's
formulations; an equilibrium outside a limit widens the limit to it, as ANDES does.

EXDC2, per machine with an EXDC2 record (:class:`~toolkit.model.dynamics.Exdc2Record`), in ANDES's
formulation (all voltages pu):

- transducer ``T_R dV_m/dt = |V_t| - V_m`` (``V_m = |V_t|`` when ``T_R = 0``);
- input ``V_i = V_ref - V_m - V_F``, rate feedback ``V_F = (K_F1/T_F1)(V_p - x_F)``,
  ``T_F1 dx_F/dt = V_p - x_F`` (a washout of the exciter voltage);
- lead-lag ``T_B dx_L/dt = V_i - x_L``, ``V_L = (T_C/T_B)(V_i - x_L) + x_L`` (``V_L = V_i`` when
  ``T_B = 0``);
- regulator ``T_A dV_R/dt = K_A V_L - V_R`` with the non-windup limit
  ``V_Rmin <= V_R <= V_Rmax``;
- exciter ``T_E dV_p/dt = V_R - K_E V_p - S_E(V_p) V_p``, ``S_E(V_p) V_p = B (V_p - A)^2``
  above A (:func:`~toolkit.model.dynamics.quadratic_saturation` of E1, SE1, E2, SE2);
- output ``E_fd = omega_pu V_p``, ``omega_pu = 1 + omega/(2 pi f)``.

``V_ref`` is set so that the power-flow point is an equilibrium:
``V_ref = |V_t0| + (K_E + S_E0) E_fd0 / K_A``; a regulator output ``V_R0 = (K_E + S_E0) E_fd0``
outside its limits widens them to it (as ANDES does when it initialises).

Examples
--------
>>> [name for name, *_ in _RECORD][:3]
['TR', 'KA', 'TA']
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import numpy as np

from toolkit.errors import InputError
from toolkit.model.blocks import Block, Equilibrium, Init, Layout, Var
from toolkit.model.dynamics import (
    Esst3aRecord,
    Exdc2Record,
    Exst1Record,
    machines_with,
    quadratic_saturation,
)
from toolkit.network.operating_point import OperatingPoint

_RECORD = (
    ("TR", "s", "Transducer time constant (1 where T_R = 0, with tr_on = 0)."),
    ("KA", "pu", "Regulator gain."),
    ("TA", "s", "Regulator time constant."),
    ("TB", "s", "Lead-lag lag time constant (1 where T_B = 0, with ll_on = 0)."),
    ("TC", "s", "Lead-lag lead time constant."),
    ("VRmax", "pu", "Upper regulator limit."),
    ("VRmin", "pu", "Lower regulator limit."),
    ("KE", "pu", "Exciter constant."),
    ("TE", "s", "Exciter time constant."),
    ("KF1", "pu", "Rate feedback gain."),
    ("TF1", "s", "Rate feedback time constant."),
)


def _sat_product(vp: np.ndarray | ca.SX, a, b, vout):  # noqa: ANN001, ANN202
    """``S_E(V_p) V_p = B (V_p - A)^2`` where the output is >= A, else 0."""
    if isinstance(vp, np.ndarray):
        return np.where(vout >= a, b * (vp - a) ** 2, 0.0)
    return ca.if_else(vout >= a, b * (vp - a) ** 2, 0)


class Exdc2Exciters(Block):
    """The EXDC2 exciters of a case's machines that have one (O(n_exciter) states).

    Parameters
    ----------
    layout : Layout
        The case's machines; the records come from :func:`~toolkit.model.dynamics.case_dynamics`.
    """

    name = "exdc2"

    def __init__(self, layout: Layout) -> None:
        def check(record: Exdc2Record, label: str) -> None:
            if min(record.TA, record.TE, record.TF1) <= 0:
                raise InputError(f"EXDC2 of the machine at bus {label} needs T_A, T_E and "
                                 f"T_F1 > 0")

        self.index, self.records, self.labels = machines_with(
            layout.case, layout.dynamic_index, "exciter", Exdc2Record, check)

    def states(self, layout: Layout) -> tuple[Var, ...]:
        if not self.index:
            return ()
        over = self.labels
        return (Var("vm", "pu", "Sensed terminal voltage V_m.", over),
                Var("xll", "pu", "Lead-lag state x_L.", over),
                Var("vr", "pu", "Regulator output V_R.", over),
                Var("efd", "pu", "Exciter voltage V_p (E_fd = omega_pu V_p).", over),
                Var("xf", "pu", "Rate feedback washout state x_F.", over))

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        if not self.index:
            return ()
        over = self.labels
        return (*(Var(name, unit, meaning, over) for name, unit, meaning in _RECORD),
                Var("tr_on", "1", "1 with a transducer lag, 0 without (T_R = 0).", over),
                Var("ll_on", "1", "1 with a lead-lag, 0 without (T_B = 0).", over),
                Var("seA", "pu", "Exciter saturation start A.", over),
                Var("seB", "1/pu", "Exciter saturation gain B.", over),
                Var("vref", "pu", "Voltage reference (the power-flow equilibrium's).", over))

    def equations(
        self, v: Mapping[str, ca.SX], voltage: tuple[ca.SX, ca.SX], layout: Layout,
        omega: ca.SX | None = None, **machine: object,
    ) -> tuple[dict[int, ca.SX], list[ca.SX]]:
        """Field voltages by case position and the time derivatives of the states.

        Parameters
        ----------
        v : mapping of str to casadi.SX
            The block's own symbols.
        voltage : tuple of casadi.SX
            Terminal voltage (real, imaginary), pu, per dynamic machine.
        layout : Layout
            The case's machines.
        omega : casadi.SX, optional
            Rotor speed deviations of the dynamic machines, rad/s (0 when not given).
        **machine
            The machine model's signals (not read by EXDC2).
        """
        if not self.index:
            return {}, []
        vr_, vi_ = voltage
        rows = layout.dynamic_position(self.index)
        vt = ca.vertcat(*(ca.sqrt(vr_[k] ** 2 + vi_[k] ** 2) for k in rows))
        w_pu = 1 + (ca.vertcat(*(omega[k] for k in rows)) / (2 * np.pi * layout.case.f_hz)
                    if omega is not None else 0)
        vm, xll, vr, vp, xf = v["vm"], v["xll"], v["vr"], v["efd"], v["xf"]
        sensed = v["tr_on"] * vm + (1 - v["tr_on"]) * vt
        feedback = v["KF1"] / v["TF1"] * (vp - xf)
        vin = v["vref"] - sensed - feedback
        vll = v["ll_on"] * (v["TC"] / v["TB"] * (vin - xll) + xll) + (1 - v["ll_on"]) * vin
        f_vr = (v["KA"] * vll - vr) / v["TA"]
        held = ca.logic_or(ca.logic_and(vr >= v["VRmax"], f_vr > 0),
                           ca.logic_and(vr <= v["VRmin"], f_vr < 0))
        vout = w_pu * vp
        ode = [
            v["tr_on"] * (vt - vm) / v["TR"],
            v["ll_on"] * (vin - xll) / v["TB"],
            ca.if_else(held, 0, f_vr),
            (vr - v["KE"] * vp - _sat_product(vp, v["seA"], v["seB"], vout)) / v["TE"],
            (vp - xf) / v["TF1"],
        ]
        return {i: vout[e] for e, i in enumerate(self.index)}, ode

    def initialise(self, op: OperatingPoint, layout: Layout, eq: Equilibrium) -> Init:
        """The equilibrium at the machine model's E_fd0 and the power-flow |V_t|."""
        if not self.index:
            return Init()
        efd0 = eq.efd0[layout.dynamic_position(self.index)]
        vt0 = np.abs(op.terminal_voltage[list(self.index)])
        p = {name: np.array([getattr(r, name) for r in self.records], dtype=float)
             for name, _, _ in _RECORD}
        p["tr_on"] = (p["TR"] > 0).astype(float)
        p["ll_on"] = (p["TB"] > 0).astype(float)
        p["TR"] = np.where(p["TR"] > 0, p["TR"], 1.0)
        p["TB"] = np.where(p["TB"] > 0, p["TB"], 1.0)
        sat = np.array([quadratic_saturation(r.E1, r.SE1, r.E2, r.SE2) for r in self.records])
        p["seA"], p["seB"] = sat[:, 0], sat[:, 1]
        vr0 = p["KE"] * efd0 + _sat_product(efd0, p["seA"], p["seB"], efd0)
        vll0 = vr0 / p["KA"]
        p["vref"] = vt0 + vll0
        # an equilibrium outside the limits widens them to it, as ANDES does when it initialises
        p["VRmax"] = np.maximum(p["VRmax"], vr0)
        p["VRmin"] = np.minimum(p["VRmin"], vr0)
        return Init(x={"vm": vt0, "xll": vll0, "vr": vr0, "efd": efd0, "xf": efd0}, p=p)


def _clip(x: ca.SX, lower: ca.SX, upper: ca.SX) -> ca.SX:
    return ca.fmin(ca.fmax(x, lower), upper)


def _held(y: ca.SX, f: ca.SX, lower: ca.SX, upper: ca.SX) -> ca.SX:
    """``f`` under the non-windup limit on ``y``: 0 while ``y`` is at a limit, pushed out."""
    out = ca.logic_or(ca.logic_and(y >= upper, f > 0), ca.logic_and(y <= lower, f < 0))
    return ca.if_else(out, 0, f)


class _Family(Block):
    """Exciters of one kind whose records select optional states per machine.

    A first-order stage with a zero time constant has no state (its output is its input): the
    states are declared over the machines that have them (:attr:`optional`, name -> record
    field of the time constant), the equations written machine by machine.
    """

    name = "family"
    record_type: type = object
    optional: Mapping[str, str] = {}
    always: tuple[str, ...] = ()
    meaning: Mapping[str, str] = {}
    fields: tuple[tuple[str, str, str], ...] = ()

    def __init__(self, layout: Layout) -> None:
        self.index, self.records, self.labels = machines_with(
            layout.case, layout.dynamic_index, "exciter", self.record_type, self.check)
        self.rows: dict[str, list[int]] = {
            state: [k for k, r in enumerate(self.records) if getattr(r, field) > 0]
            for state, field in self.optional.items()}
        for state in self.always:
            self.rows[state] = list(range(len(self.records)))

    def check(self, record: object, label: str) -> None:
        """Raise :class:`InputError` for data the block cannot represent."""

    def state_names(self) -> list[str]:
        return [name for name in (*self.optional, *self.always) if self.rows[name]]

    def states(self, layout: Layout) -> tuple[Var, ...]:
        return tuple(Var(name, "pu", self.meaning[name],
                         tuple(self.labels[k] for k in self.rows[name]))
                     for name in self.state_names())

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        if not self.index:
            return ()
        return tuple(Var(name, unit, meaning, self.labels) for name, unit, meaning in self.fields)

    def state(self, v: Mapping[str, ca.SX], name: str, k: int) -> ca.SX | None:
        """Machine k's state ``name``, or None where the stage has no state."""
        rows = self.rows[name]
        return v[name][rows.index(k)] if k in rows else None

    def stack(self, derivatives: dict[str, dict[int, ca.SX]]) -> list[ca.SX]:
        return [ca.vertcat(*(derivatives[name][k] for k in self.rows[name]))
                for name in self.state_names()]

    def values(self) -> dict[str, np.ndarray]:
        return {name: np.array([getattr(r, name) for r in self.records], dtype=float)
                for name, _, _ in self.fields}

    def pick(self, values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {name: np.asarray(values[name])[self.rows[name]] for name in self.state_names()}


def _machine_frame(voltage: tuple[ca.SX, ca.SX], delta: ca.SX, row: int) -> tuple[ca.SX, ca.SX]:
    sin_d, cos_d = ca.sin(delta[row]), ca.cos(delta[row])
    vr, vi = voltage[0][row], voltage[1][row]
    return vr * sin_d - vi * cos_d, vr * cos_d + vi * sin_d


class Exst1Exciters(_Family):
    """EXST1 static exciters (ANDES's formulation).

    ``V_i = V_ref - V_m - V_F``, limited to ``[V_Imin, V_Imax]``; lead-lag ``T_C/T_B``; regulator
    ``T_A dV_R/dt = K_A V_L - V_R``; rate feedback ``V_F = (K_F/T_F)(V_R - x_F)``,
    ``T_F dx_F/dt = V_R - x_F``; ``E_fd = V_R`` limited to
    ``[V_Rmin - K_C X_ad I_fd, V_Rmax - K_C X_ad I_fd]`` (ANDES tests its output limit on the
    feedback signal instead; with ieee14's limits, +-9999 pu, neither binds).
    """

    name = "exst1"
    record_type = Exst1Record
    optional = {"st1_vm": "TR", "st1_xll": "TB"}
    always = ("st1_vr", "st1_xf")
    meaning = {"st1_vm": "EXST1 sensed voltage.", "st1_xll": "EXST1 lead-lag state.",
               "st1_vr": "EXST1 regulator output.", "st1_xf": "EXST1 rate feedback state."}
    fields = tuple((f"st1_{n}", u, m) for n, u, m in (
        ("TR", "s", "Transducer time constant."), ("VImax", "pu", "Input upper limit."),
        ("VImin", "pu", "Input lower limit."), ("TC", "s", "Lead time constant."),
        ("TB", "s", "Lag time constant."), ("KA", "pu", "Regulator gain."),
        ("TA", "s", "Regulator time constant."), ("VRmax", "pu", "Output upper limit."),
        ("VRmin", "pu", "Output lower limit."), ("KC", "pu", "Rectifier loading factor."),
        ("KF", "pu", "Rate feedback gain."), ("TF", "s", "Rate feedback time constant."),
        ("vref", "pu", "Voltage reference (the power-flow equilibrium's).")))

    def check(self, record: Exst1Record, label: str) -> None:
        if record.TA <= 0 or record.TF <= 0:
            raise InputError(f"EXST1 of the machine at bus {label} needs T_A and T_F > 0")

    def values(self) -> dict[str, np.ndarray]:
        return {f"st1_{n}": np.array([getattr(r, n) for r in self.records], dtype=float)
                for n in ("TR", "VImax", "VImin", "TC", "TB", "KA", "TA", "VRmax", "VRmin",
                          "KC", "KF", "TF")}

    def equations(self, v, voltage, layout, omega=None, machine=None, delta=None, **_):  # noqa: ANN001, ANN003, ANN201
        """Field voltages by case position and the states' derivatives (see the class)."""
        from toolkit.model.genrou import genrou_field_current

        if not self.index:
            return {}, []
        rows = layout.dynamic_position(self.index)
        xad = genrou_field_current(machine, machine["id"])
        d: dict[str, dict[int, ca.SX]] = {name: {} for name in self.state_names()}
        efd = {}
        for k, (i, row) in enumerate(zip(self.index, rows, strict=True)):
            p = {n: v[f"st1_{n}"][k] for n in ("VImax", "VImin", "TC", "TB", "KA", "TA", "VRmax",
                                             "VRmin", "KC", "KF", "TF", "TR", "vref")}
            vt = ca.sqrt(voltage[0][row] ** 2 + voltage[1][row] ** 2)
            vm = self.state(v, "st1_vm", k)
            if vm is not None:
                d["st1_vm"][k] = (vt - vm) / p["TR"]
            vr, xf = self.state(v, "st1_vr", k), self.state(v, "st1_xf", k)
            feedback = p["KF"] / p["TF"] * (vr - xf)
            vin = _clip(p["vref"] - (vt if vm is None else vm) - feedback, p["VImin"], p["VImax"])
            xll = self.state(v, "st1_xll", k)
            if xll is None:
                vll = vin
            else:
                vll = p["TC"] / p["TB"] * (vin - xll) + xll
                d["st1_xll"][k] = (vin - xll) / p["TB"]
            d["st1_vr"][k] = (p["KA"] * vll - vr) / p["TA"]
            d["st1_xf"][k] = (vr - xf) / p["TF"]
            bound = p["KC"] * xad[row]
            efd[i] = _clip(vr, p["VRmin"] - bound, p["VRmax"] - bound)
        return efd, self.stack(d)

    def initialise(self, op: OperatingPoint, layout: Layout, eq: Equilibrium) -> Init:
        """The equilibrium at E_fd0: ``V_ref = |V_t0| + E_fd0/K_A``."""
        if not self.index:
            return Init()
        p = self.values()
        efd0 = eq.efd0[layout.dynamic_position(self.index)]
        vt0 = np.abs(op.terminal_voltage[list(self.index)])
        vin0 = efd0 / p["st1_KA"]
        p["st1_VImax"] = np.maximum(p["st1_VImax"], vin0)  # as ANDES: widen to the equilibrium
        p["st1_VImin"] = np.minimum(p["st1_VImin"], vin0)
        p["st1_vref"] = vt0 + vin0
        x = {"st1_vm": vt0, "st1_xll": vin0, "st1_vr": efd0, "st1_xf": efd0}
        return Init(x=self.pick(x), p=p)


def _fex(current: ca.SX) -> ca.SX:
    """The rectifier regulation function F_EX of the normalised load current I_N."""
    return ca.if_else(current <= 0, 1, ca.if_else(
        current <= 0.433, 1 - 0.577 * current, ca.if_else(
            current <= 0.75, ca.sqrt(ca.fmax(0.75 - current ** 2, 0)), ca.if_else(
                current <= 1, 1.732 * (1 - current), 0))))


class Esst3aExciters(_Family):
    """ESST3A static exciters with a compound power source (ANDES's formulation).

    ``V_i = V_ref - V_m`` limited to ``[V_Imin, V_Imax]``; lead-lag ``T_C/T_B``; regulator
    ``T_A dV_R/dt = K_A V_L - V_R`` (``V_R = K_A V_L`` when ``T_A = 0``) within
    ``[V_Rmin, V_Rmax]``; power source ``V_E = |K_P e^{j theta_P} V + j (K_I + K_P
    e^{j theta_P} X_L) I|``, ``I_N = K_C X_ad I_fd / V_E``, ``V_B = min(V_E F_EX(I_N), V_Bmax)``;
    inner loop ``T_M dV_M/dt = K_M (V_R - min(K_G E_fd, V_Gmax)) - V_M`` within
    ``[V_Mmin, V_Mmax]``; ``E_fd = V_B V_M``. The terminal current is on the machine's base
    (ANDES applies K_I and X_L to the system-base current: the same when S_n = S_b).
    """

    name = "esst3a"
    record_type = Esst3aRecord
    optional = {"st3_vm": "TR", "st3_xll": "TB", "st3_vr": "TA"}
    always = ("st3_vmi",)
    meaning = {"st3_vm": "ESST3A sensed voltage.", "st3_xll": "ESST3A lead-lag state.",
               "st3_vr": "ESST3A regulator output V_R.", "st3_vmi": "ESST3A inner loop V_M."}
    _names = ("TR", "VImax", "VImin", "KM", "TC", "TB", "KA", "TA", "VRmax", "VRmin", "KG", "KP",
              "KI", "VBmax", "KC", "XL", "VGmax", "THETAP", "TM", "VMmax", "VMmin")
    fields = (*((f"st3_{n}", "s" if n.startswith("T") and n != "THETAP" else
                 "deg" if n == "THETAP" else "pu", f"ESST3A data {n}.") for n in _names),
              ("st3_ibase", "1", "System base over machine base (current scale)."),
              ("st3_vref", "pu", "Voltage reference (the power-flow equilibrium's)."))

    def check(self, record: Esst3aRecord, label: str) -> None:
        if record.TM <= 0 or record.KA <= 0 or record.KM <= 0:
            raise InputError(f"ESST3A of the machine at bus {label} needs T_M, K_A and K_M > 0")

    def values(self) -> dict[str, np.ndarray]:
        return {f"st3_{n}": np.array([getattr(r, n) for r in self.records], dtype=float)
                for n in self._names}

    def _source(self, p, vd, vq, id_, iq, xad):  # noqa: ANN001, ANN202
        """V_B, the power source voltage (casadi or numpy)."""
        lib = np if isinstance(vd, np.ndarray) else ca
        theta = p["THETAP"] * np.pi / 180
        kr, ki = p["KP"] * lib.cos(theta), p["KP"] * lib.sin(theta)
        id_, iq = id_ * p["ibase"], iq * p["ibase"]
        # K_P V + j (K_I + K_P X_L) I, K_P complex
        re = kr * vd - ki * vq - (p["KI"] + kr * p["XL"]) * iq - ki * p["XL"] * id_
        im = kr * vq + ki * vd + (p["KI"] + kr * p["XL"]) * id_ - ki * p["XL"] * iq
        ve = lib.sqrt(re ** 2 + im ** 2)
        current = p["KC"] * xad / ve
        if lib is np:
            fex = np.array([float(ca.evalf(_fex(c))) for c in np.atleast_1d(current)])
            return np.minimum(ve * fex, p["VBmax"])
        return ca.fmin(ve * _fex(current), p["VBmax"])

    def equations(self, v, voltage, layout, omega=None, machine=None, delta=None, **_):  # noqa: ANN001, ANN003, ANN201
        """Field voltages by case position and the states' derivatives (see the class)."""
        from toolkit.model.genrou import genrou_field_current

        if not self.index:
            return {}, []
        rows = layout.dynamic_position(self.index)
        xad = genrou_field_current(machine, machine["id"])
        d: dict[str, dict[int, ca.SX]] = {name: {} for name in self.state_names()}
        efd = {}
        for k, (i, row) in enumerate(zip(self.index, rows, strict=True)):
            p = {n: v[f"st3_{n}"][k] for n in (*self._names, "ibase", "vref")}
            vt = ca.sqrt(voltage[0][row] ** 2 + voltage[1][row] ** 2)
            vm = self.state(v, "st3_vm", k)
            if vm is not None:
                d["st3_vm"][k] = (vt - vm) / p["TR"]
            vin = _clip(p["vref"] - (vt if vm is None else vm), p["VImin"], p["VImax"])
            xll = self.state(v, "st3_xll", k)
            if xll is None:
                vll = vin
            else:
                vll = p["TC"] / p["TB"] * (vin - xll) + xll
                d["st3_xll"][k] = (vin - xll) / p["TB"]
            vr = self.state(v, "st3_vr", k)
            if vr is None:
                vr_out = _clip(p["KA"] * vll, p["VRmin"], p["VRmax"])
            else:
                vr_out = vr
                d["st3_vr"][k] = _held(vr, (p["KA"] * vll - vr) / p["TA"], p["VRmin"],
                                       p["VRmax"])
            vd, vq = _machine_frame(voltage, delta, row)
            vb = self._source(p, vd, vq, machine["id"][row], machine["iq"][row], xad[row])
            vmi = self.state(v, "st3_vmi", k)
            out = vb * vmi
            vg = ca.fmin(p["KG"] * out, p["VGmax"])
            d["st3_vmi"][k] = _held(vmi, (p["KM"] * (vr_out - vg) - vmi) / p["TM"], p["VMmin"],
                                    p["VMmax"])
            efd[i] = out
        return efd, self.stack(d)

    def initialise(self, op: OperatingPoint, layout: Layout, eq: Equilibrium) -> Init:
        """The equilibrium at E_fd0: ``V_M0 = E_fd0/V_B0``,
        ``V_R0 = V_M0/K_M + min(K_G E_fd0, V_Gmax)``, ``V_ref = |V_t0| + V_R0/K_A``."""
        if not self.index:
            return Init()
        case = op.case
        p = self.values()
        p["st3_ibase"] = np.array([case.base_mva / case.machines[i].mva_base
                                   for i in self.index])
        index = list(self.index)
        rows = layout.dynamic_position(self.index)
        efd0 = eq.efd0[rows]
        v0, i0 = op.terminal_voltage[index], op.current[index]
        rot = np.exp(-1j * (eq.delta0[rows] - np.pi / 2))
        vdq, idq = v0 * rot, i0 * rot
        plain = {n: p[f"st3_{n}"] for n in self._names} | {"ibase": p["st3_ibase"]}
        vb0 = self._source(plain, vdq.real, vdq.imag, idq.real, idq.imag, efd0)
        vmi0 = efd0 / vb0
        vr0 = vmi0 / p["st3_KM"] + np.minimum(p["st3_KG"] * efd0, p["st3_VGmax"])
        vin0 = vr0 / p["st3_KA"]
        vt0 = np.abs(v0)
        # as ANDES: limits widened to the equilibrium
        for name, value in (("VImax", vin0), ("VRmax", vr0), ("VMmax", vmi0)):
            p[f"st3_{name}"] = np.maximum(p[f"st3_{name}"], value)
        for name, value in (("VImin", vin0), ("VRmin", vr0), ("VMmin", vmi0)):
            p[f"st3_{name}"] = np.minimum(p[f"st3_{name}"], value)
        p["st3_vref"] = vt0 + vin0
        x = {"st3_vm": vt0, "st3_xll": vin0, "st3_vr": vr0, "st3_vmi": vmi0}
        return Init(x=self.pick(x), p=p)


class FileExciters(Block):
    """The exciters of a case's file: EXDC2, EXST1 and ESST3A blocks side by side."""

    name = "exciters"

    def __init__(self, layout: Layout) -> None:
        self.parts = (Exdc2Exciters(layout), Exst1Exciters(layout), Esst3aExciters(layout))
        self.index = tuple(i for part in self.parts for i in part.index)

    def states(self, layout: Layout) -> tuple[Var, ...]:
        return tuple(var for part in self.parts for var in part.states(layout))

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        return tuple(var for part in self.parts for var in part.parameters(layout))

    def equations(self, v, voltage, layout, omega=None, **machine):  # noqa: ANN001, ANN003, ANN201
        """Field voltages by case position and the states' derivatives, part after part."""
        efd: dict[int, ca.SX] = {}
        ode: list[ca.SX] = []
        for part in self.parts:
            e, o = part.equations(v, voltage, layout, omega=omega, **machine)
            efd.update(e)
            ode.extend(o)
        return efd, ode

    def initialise(self, op: OperatingPoint, layout: Layout, eq: Equilibrium) -> Init:
        """Every part's equilibrium."""
        init = Init()
        for part in self.parts:
            one = part.initialise(op, layout, eq)
            init.x.update(one.x)
            init.p.update(one.p)
        return init
