"""The turbine-governors of a case's file, as blocks between the controller and the shaft.

TGOV1 (:class:`Tgov1Governors`) and the single-shaft IEEEG1 (:class:`Ieeeg1Governors`), side by
side in :class:`FileGovernors` for the ``detailed`` model (:mod:`toolkit.model.genrou`).

TGOV1, per machine with a TGOV1 record (:class:`~toolkit.model.dynamics.Tgov1Record`), in ANDES's
formulation on the system base (``S_t`` the turbine's rating, the machine's when not given,
``S_b`` the system base, ``w = omega / (2 pi f)`` the speed deviation in pu):

- droop ``P_d = P_ref - w S_t / (S_b R)``;
- valve ``T_1 dP_v/dt = P_d - P_v`` with the non-windup limit
  ``V_MIN S_t/S_b <= P_v <= V_MAX S_t/S_b``;
- reheater lead-lag ``T_3 dx/dt = P_v - x``, ``P_t = (T_2/T_3)(P_v - x) + x``;
- shaft power ``P_shaft = P_t - D_t (S_t/S_b) w``.

An equilibrium power outside the valve limits widens them to it (as ANDES does when it
initialises). ``P_ref`` is the controller's ``P_m`` command (:mod:`toolkit.model.controllers`):
the shaft sees the turbine's output, which lags the command (the valve's ``T_1``, the reheater's
``T_2/T_3``) and adds the droop's speed feedback. Theorem 1's guarantee is for ``P_m`` applied to
the shaft directly; the governor is outside it. Machines without a governor get the command
directly (the same holds for IEEEG1).

Examples
--------
>>> [name for name, *_ in _DATA]
['gov_gain', 'T1', 'T2', 'T3', 'VMAX', 'VMIN', 'Dt']
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import numpy as np

from toolkit.errors import InputError
from toolkit.model.blocks import Block, Equilibrium, Init, Layout, Var
from toolkit.model.dynamics import Ieeeg1Record, Tgov1Record, machines_with
from toolkit.network.operating_point import OperatingPoint

_DATA = (
    ("gov_gain", "pu", "Droop gain S_t/(S_b R): power (system base) per pu speed."),
    ("T1", "s", "Valve time constant."),
    ("T2", "s", "Reheater lead time constant."),
    ("T3", "s", "Reheater lag time constant."),
    ("VMAX", "pu", "Upper valve limit (system base)."),
    ("VMIN", "pu", "Lower valve limit (system base)."),
    ("Dt", "pu", "Turbine damping, power (system base) per pu speed."),
)


class Tgov1Governors(Block):
    """The TGOV1 governors of a case's machines that have one (O(n_governor) states).

    Parameters
    ----------
    layout : Layout
        The case's machines; the records come from :func:`~toolkit.model.dynamics.case_dynamics`.
    """

    name = "tgov1"

    def __init__(self, layout: Layout) -> None:
        def check(record: Tgov1Record, label: str) -> None:
            if record.T1 <= 0 or record.T3 <= 0 or record.R <= 0:
                raise InputError(f"TGOV1 of the machine at bus {label} needs R, T1 and T3 > 0")

        self.index, self.records, self.labels = machines_with(
            layout.case, layout.dynamic_index, "governor", Tgov1Record, check)

    def states(self, layout: Layout) -> tuple[Var, ...]:
        if not self.index:
            return ()
        return (Var("valve", "pu", "Valve position P_v (system base power).", self.labels),
                Var("reheat", "pu", "Reheater lead-lag state (system base power).",
                    self.labels))

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        if not self.index:
            return ()
        return tuple(Var(name, unit, meaning, self.labels) for name, unit, meaning in _DATA)

    def equations(
        self, v: Mapping[str, ca.SX], pm: ca.SX, omega: ca.SX, layout: Layout
    ) -> tuple[ca.SX, list[ca.SX]]:
        """The shaft power of every dynamic machine (pu) and the time derivatives of the states.

        Parameters
        ----------
        v : mapping of str to casadi.SX
            The block's own symbols.
        pm : casadi.SX
            The controller's P_m command per dynamic machine, pu (the power reference).
        omega : casadi.SX
            Speed deviations per dynamic machine, rad/s.
        layout : Layout
            The case's machines.
        """
        if not self.index:
            return pm, []
        rows = layout.dynamic_position(self.index)
        w = ca.vertcat(*(omega[k] for k in rows)) / (2 * np.pi * layout.case.f_hz)
        pref = ca.vertcat(*(pm[k] for k in rows))
        pd = pref - v["gov_gain"] * w
        valve, reheat = v["valve"], v["reheat"]
        f_valve = (pd - valve) / v["T1"]
        held = ca.logic_or(ca.logic_and(valve >= v["VMAX"], f_valve > 0),
                           ca.logic_and(valve <= v["VMIN"], f_valve < 0))
        turbine = v["T2"] / v["T3"] * (valve - reheat) + reheat - v["Dt"] * w
        where = {k: e for e, k in enumerate(rows)}
        shaft = ca.vertcat(*(turbine[where[k]] if k in where else pm[k]
                             for k in range(pm.numel())))
        return shaft, [ca.if_else(held, 0, f_valve), (valve - reheat) / v["T3"]]

    def initialise(self, op: OperatingPoint, layout: Layout, eq: Equilibrium) -> Init:
        """Valve and reheater at the equilibrium P_m0 (system base)."""
        if not self.index:
            return Init()
        case = op.case
        pm0 = eq.pm0[layout.dynamic_position(self.index)]
        rating = np.array([r.Tn if r.Tn > 0 else case.machines[i].mva_base
                           for i, r in zip(self.index, self.records, strict=True)])
        scale = rating / case.base_mva
        get = {name: np.array([getattr(r, name) for r in self.records], dtype=float)
               for name in ("R", "T1", "T2", "T3", "VMAX", "VMIN", "Dt")}
        p = {"gov_gain": scale / get["R"], "T1": get["T1"], "T2": get["T2"], "T3": get["T3"],
             "VMAX": get["VMAX"] * scale, "VMIN": get["VMIN"] * scale, "Dt": get["Dt"] * scale}
        # an equilibrium outside the valve limits widens them to it, as ANDES does at its
        # initialisation (otherwise the power-flow point would not be an equilibrium)
        p["VMAX"] = np.maximum(p["VMAX"], pm0)
        p["VMIN"] = np.minimum(p["VMIN"], pm0)
        return Init(x={"valve": pm0, "reheat": pm0}, p=p)


_IEEEG1 = (
    ("g1_K", "pu", "Governor gain K S_t/S_b: power (system base) per pu speed."),
    ("g1_T1", "s", "Speed relay lag time constant."),
    ("g1_T2", "s", "Speed relay lead time constant."),
    ("g1_T3", "s", "Servo time constant."),
    ("g1_UO", "pu/s", "Valve opening rate limit."),
    ("g1_UC", "pu/s", "Valve closing rate limit."),
    ("g1_PMAX", "pu", "Upper valve limit (system base)."),
    ("g1_PMIN", "pu", "Lower valve limit (system base)."),
    ("g1_T4", "s", "Steam chest time constant."),
    ("g1_T5", "s", "Reheater time constant."),
    ("g1_T6", "s", "Crossover time constant."),
    ("g1_T7", "s", "Double reheat time constant."),
    ("g1_K1", "1", "Fraction after the steam chest (normalised)."),
    ("g1_K3", "1", "Fraction after the reheater (normalised)."),
    ("g1_K5", "1", "Fraction after the crossover (normalised)."),
    ("g1_K7", "1", "Fraction after the double reheat (normalised)."),
)
_STAGES = ("g1_L4", "g1_L5", "g1_L6", "g1_L7")


class Ieeeg1Governors(Block):
    """IEEEG1 single-shaft steam turbine-governors (ANDES's formulation, system base).

    ``w = -omega/(2 pi f)``; speed relay ``K (1 + s T_2)/(1 + s T_1)`` on ``w``; servo
    ``u = (relay + P_ref - P_v)/T_3`` limited to ``[U_C, U_O]``; valve ``dP_v/dt = u`` within
    ``[P_MIN, P_MAX]``; four lags ``T_4 .. T_7`` in cascade (a zero time constant passes its
    input on); shaft power ``K_1 L_4 + K_3 L_5 + K_5 L_6 + K_7 L_7`` with the fractions normalised
    to sum 1. ``P_ref`` is the controller's command. The low-pressure shaft (K_2, K_4, K_6, K_8,
    a second machine) is not represented: such records are left out by the importer.
    """

    name = "ieeeg1"

    def __init__(self, layout: Layout) -> None:
        def check(record: Ieeeg1Record, label: str) -> None:
            if record.T3 <= 0 or record.K1 + record.K3 + record.K5 + record.K7 <= 0:
                raise InputError(f"IEEEG1 of the machine at bus {label} needs T3 > 0 and a "
                                 f"positive K1 + K3 + K5 + K7")

        self.index, self.records, self.labels = machines_with(
            layout.case, layout.dynamic_index, "governor", Ieeeg1Record, check)
        fields = {"g1_relay": "T1", **{name: "T" + name[-1] for name in _STAGES}}
        self.rows = {name: [k for k, r in enumerate(self.records) if getattr(r, field) > 0]
                     for name, field in fields.items()}
        self.rows["g1_valve"] = list(range(len(self.records)))

    def _names(self) -> list[str]:
        return [n for n in ("g1_relay", "g1_valve", *_STAGES) if self.rows[n]]

    def states(self, layout: Layout) -> tuple[Var, ...]:
        meaning = {"g1_relay": "Speed relay lead-lag state (pu speed).",
                   "g1_valve": "Valve position P_v (system base power).",
                   "g1_L4": "Steam chest output (system base power).",
                   "g1_L5": "Reheater output (system base power).",
                   "g1_L6": "Crossover output (system base power).",
                   "g1_L7": "Double reheat output (system base power)."}
        return tuple(Var(n, "pu", meaning[n], tuple(self.labels[k] for k in self.rows[n]))
                     for n in self._names())

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        if not self.index:
            return ()
        return tuple(Var(name, unit, meaning, self.labels) for name, unit, meaning in _IEEEG1)

    def equations(
        self, v: Mapping[str, ca.SX], pm: ca.SX, omega: ca.SX, layout: Layout
    ) -> tuple[ca.SX, list[ca.SX]]:
        """The shaft power of every dynamic machine (pu) and the states' derivatives."""
        if not self.index:
            return pm, []
        rows = layout.dynamic_position(self.index)
        d: dict[str, dict[int, ca.SX]] = {n: {} for n in self._names()}
        shaft = {}

        def state(name: str, k: int) -> ca.SX | None:
            return v[name][self.rows[name].index(k)] if k in self.rows[name] else None

        for k, row in enumerate(rows):
            p = {name[3:]: v[name][k] for name, _, _ in _IEEEG1}
            w = -omega[row] / (2 * np.pi * layout.case.f_hz)
            relay_x = state("g1_relay", k)
            if relay_x is None:
                relay = p["K"] * w
            else:
                relay = p["K"] * (p["T2"] / p["T1"] * (w - relay_x) + relay_x)
                d["g1_relay"][k] = (w - relay_x) / p["T1"]
            valve = state("g1_valve", k)
            rate = ca.fmin(ca.fmax((relay + pm[row] - valve) / p["T3"], p["UC"]), p["UO"])
            held = ca.logic_or(ca.logic_and(valve >= p["PMAX"], rate > 0),
                               ca.logic_and(valve <= p["PMIN"], rate < 0))
            d["g1_valve"][k] = ca.if_else(held, 0, rate)
            signal, power = valve, 0
            for stage, fraction in zip(_STAGES, ("K1", "K3", "K5", "K7"), strict=True):
                x = state(stage, k)
                if x is not None:
                    d[stage][k] = (signal - x) / p["T" + stage[-1]]
                    signal = x
                power = power + p[fraction] * signal
            shaft[row] = power
        out = ca.vertcat(*(shaft.get(k, pm[k]) for k in range(pm.numel())))
        return out, [ca.vertcat(*(d[n][k] for k in self.rows[n])) for n in self._names()]

    def initialise(self, op: OperatingPoint, layout: Layout, eq: Equilibrium) -> Init:
        """Every stage at the equilibrium P_m0 (system base)."""
        if not self.index:
            return Init()
        case = op.case
        pm0 = eq.pm0[layout.dynamic_position(self.index)]
        scale = np.array([r.Tn if r.Tn > 0 else case.machines[i].mva_base
                          for i, r in zip(self.index, self.records, strict=True)]) / case.base_mva
        p = {name: np.array([getattr(r, name[3:]) for r in self.records], dtype=float)
             for name, _, _ in _IEEEG1}
        total = p["g1_K1"] + p["g1_K3"] + p["g1_K5"] + p["g1_K7"]
        for name in ("g1_K1", "g1_K3", "g1_K5", "g1_K7"):
            p[name] = p[name] / total
        p["g1_K"] = p["g1_K"] * scale
        p["g1_PMAX"] = np.maximum(p["g1_PMAX"] * scale, pm0)  # as ANDES: widened to the
        p["g1_PMIN"] = np.minimum(p["g1_PMIN"] * scale, pm0)  # equilibrium
        values = {"g1_relay": np.zeros(len(self.index)), "g1_valve": pm0,
                  **{stage: pm0 for stage in _STAGES}}
        x = {n: values[n][self.rows[n]] for n in self._names()}
        return Init(x=x, p=p)


class FileGovernors(Block):
    """The turbine-governors of a case's file: TGOV1 and IEEEG1 blocks side by side."""

    name = "governors"

    def __init__(self, layout: Layout) -> None:
        self.parts = (Tgov1Governors(layout), Ieeeg1Governors(layout))
        self.index = tuple(i for part in self.parts for i in part.index)

    def states(self, layout: Layout) -> tuple[Var, ...]:
        return tuple(var for part in self.parts for var in part.states(layout))

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        return tuple(var for part in self.parts for var in part.parameters(layout))

    def equations(
        self, v: Mapping[str, ca.SX], pm: ca.SX, omega: ca.SX, layout: Layout
    ) -> tuple[ca.SX, list[ca.SX]]:
        """The shaft powers (each part replaces its machines' command) and the derivatives."""
        shaft, ode = pm, []
        for part in self.parts:
            shaft, more = part.equations(v, shaft, omega, layout)
            ode.extend(more)
        return shaft, ode

    def initialise(self, op: OperatingPoint, layout: Layout, eq: Equilibrium) -> Init:
        """Every part's equilibrium."""
        init = Init()
        for part in self.parts:
            one = part.initialise(op, layout, eq)
            init.x.update(one.x)
            init.p.update(one.p)
        return init
