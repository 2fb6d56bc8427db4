"""The IEEE DC1 exciter as a block: its states, parameters, equations and initialisation.

The IEEE DC1 exciter (no saturation), per machine with an exciter record:

``T_E dE_fd/dt = -K_E E_fd + V_R``, ``T_F dR_f/dt = -R_f + (K_F/T_F) E_fd``,
``T_A dV_R/dt = -V_R + K_A R_f - (K_A K_F / T_F) E_fd + K_A (V_ref - |V_t|)``,

with a non-windup limit ``V_Rmin <= V_R <= V_Rmax``. ``V_ref`` is set so that the power-flow
point is an equilibrium. The block is used with the machine models that take an exciter
(:attr:`~toolkit.model.machines.MachineModel.takes_exciter`); its E_fd drives the machine model,
its |V_t| comes from the network block.

Notes on the ne39 exciter data: negative K_E (machines 1, 3, 4, 5 and 8) is a self-excited DC
exciter with its shunt field rheostat set beyond the no-load point; with saturation left out its
open-loop pole ``-K_E/T_E`` is in the right half-plane and only the regulator loop stabilises it.
The steady-state regulator output ``V_R0 = K_E E_fd0`` is then negative and small, well inside the
limits; positive K_E (0.63 and 1) is separately excited. The gains and time constants are in the
usual ranges (K_A 5 to 40, T_A 0.02 to 0.06 s, T_E 0.25 to 1.4 s, K_F 0.03 to 0.09, T_F 0.5 to
1.26 s).

Examples
--------
>>> [var.name for var in DC1.parameters(None)][:3]
['KA', 'TA', 'KE']
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import numpy as np

from toolkit.model.blocks import Block, Equilibrium, Init, Layout, Var
from toolkit.network.operating_point import OperatingPoint


def dc1_exciter(
    efd: ca.SX, rf: ca.SX, vr: ca.SX, vt: ca.SX, par: Mapping[str, ca.SX]
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Time derivatives of E_fd, R_f and V_R of the IEEE DC1 exciter (no saturation), pu/s."""
    defd = (-par["KE"] * efd + vr) / par["TE"]
    drf = (-rf + par["KF"] / par["TF"] * efd) / par["TF"]
    f = (-vr + par["KA"] * rf - par["KA"] * par["KF"] / par["TF"] * efd
         + par["KA"] * (par["vref"] - vt)) / par["TA"]
    held = ca.logic_or(
        ca.logic_and(vr >= par["VRmax"], f > 0), ca.logic_and(vr <= par["VRmin"], f < 0)
    )
    return defd, drf, ca.if_else(held, 0, f)


_RECORD = (
    ("KA", "KA_pu", "pu", "Regulator gain."),
    ("TA", "TA_s", "s", "Regulator time constant."),
    ("KE", "KE_pu", "pu", "Exciter constant (negative: self-excited)."),
    ("TE", "TE_s", "s", "Exciter time constant."),
    ("KF", "KF_pu", "pu", "Rate feedback gain."),
    ("TF", "TF_s", "s", "Rate feedback time constant."),
    ("VRmax", "VRmax_pu", "pu", "Upper regulator limit."),
    ("VRmin", "VRmin_pu", "pu", "Lower regulator limit."),
)


class DC1Exciter(Block):
    """The IEEE DC1 exciter (no saturation) of every machine with an exciter record.

    O(n_exciter) states, parameters and expression nodes.
    """

    name = "dc1"

    def states(self, layout: Layout) -> tuple[Var, ...]:
        if not layout.exciter_index:
            return ()
        return (Var("efd", "pu", "Field voltage E_fd.", "exciter"),
                Var("rf", "pu", "Rate feedback R_f.", "exciter"),
                Var("vr", "pu", "Regulator output V_R.", "exciter"))

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        return (*(Var(name, unit, meaning, "exciter") for name, _, unit, meaning in _RECORD),
                Var("vref", "pu", "Voltage reference (the power-flow equilibrium's).", "exciter"))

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
            Rotor speeds (not read by DC1; other exciters take them).
        **machine
            The machine model's symbols and angles (not read by DC1).
        """
        if not layout.exciter_index:
            return {}, []
        vr, vi = voltage
        rows = layout.dynamic_position(layout.exciter_index)
        vt = ca.vertcat(*(ca.sqrt(vr[k] ** 2 + vi[k] ** 2) for k in rows))
        efd = {i: v["efd"][e] for e, i in enumerate(layout.exciter_index)}
        return efd, list(dc1_exciter(v["efd"], v["rf"], v["vr"], vt, v))

    def initialise(self, op: OperatingPoint, layout: Layout, eq: Equilibrium) -> Init:
        """The equilibrium at the machine model's E_fd0 and the power-flow |V_t|."""
        if not layout.exciter_index:
            return Init()
        case = op.case
        index = list(layout.exciter_index)
        first: dict[int, object] = {}
        for record in case.exciters:
            first.setdefault(record.machine, record)  # as Case.exciter: the first record
        records = [first[case.machines[i].machine] for i in index]
        efd0 = eq.efd0[layout.dynamic_position(index)]
        vt0 = np.abs(op.terminal_voltage[index])
        p = {name: [getattr(r, field) for r in records] for name, field, _, _ in _RECORD}
        ke, ka, kf, tf = (np.array(p[name]) for name in ("KE", "KA", "KF", "TF"))
        vr0 = ke * efd0
        p["vref"] = vt0 + vr0 / ka
        return Init(x={"efd": efd0, "rf": kf / tf * efd0, "vr": vr0}, p=p)


DC1 = DC1Exciter()
"""The DC1 exciter block."""
