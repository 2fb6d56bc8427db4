"""Cross-check against ANDES: the same network and classical machines as an ANDES system.

ANDES's own ``ieee39`` case differs from pandapower's ``case39`` (the network grac uses), so the
ANDES system is built programmatically from grac's solved power flow: every bus (Vn = 100 kV, the
per-unit data being on the 100 MVA base), every branch of pandapower's internal branch table
(r, x, b, tap ratio and shift, in pu), the loads as PQ (ANDES converts them to constant impedance,
as grac does), the generators as PV and one Slack with the power-flow dispatch and voltages, and a
GENCLS per machine (M = 2H, D, x'_d and r_a on the machine base). A fault is ANDES's ``Fault``
(bus shunt ``rf + j xf``), a trip a ``Toggle`` of the line. Needs the ``andes`` extra.

ANDES integrates the torque form ``2H d omega/dt = tau_m - tau_e - D (omega - 1)`` with speed in
pu; grac integrates the paper's power form, the two differing by the factor omega (within 1e-3
of 1 in these runs).

:func:`andes_file_run` runs ANDES on a case file itself, with the file's own dynamic models
(GENROU, exciters, governors) and events: the reference of the ``detailed`` model
(:mod:`toolkit.model.genrou`). There the swing equations are the same: with the stator's speed
effect neglected (ANDES's ``Flux0``) ANDES's electrical torque is the air-gap power grac uses.
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pandapower.pypower.idx_brch import BR_B, BR_R, BR_STATUS, BR_X, F_BUS, SHIFT, T_BUS, TAP
from pandapower.pypower.idx_bus import BS, BUS_TYPE, GS, REF

from toolkit.cases.scenario import ClearFault, CloseBranch, Fault, Scenario, TripBranch
from toolkit.errors import InputError
from toolkit.network.operating_point import OperatingPoint

ANDES_FAULT_REACTANCE = 1e-4
"""ANDES's default fault reactance xf, pu: a bolted fault is modelled by this small shunt."""


@dataclass(frozen=True)
class AndesRun:
    """An ANDES time-domain run.

    Attributes
    ----------
    t : numpy.ndarray
        Times, s.
    delta : numpy.ndarray
        GENCLS rotor angles, rad (N x n, machines in grac's case order).
    system : object
        The ANDES system.
    seconds : float
        Wall time of ``TDS.run``, s.
    """

    t: np.ndarray
    delta: np.ndarray
    system: object
    seconds: float


def _fixed_step_run(ss, t_end: float, step: float) -> float:  # noqa: ANN001 - andes.System
    """ANDES's power flow, then its time-domain run to ``t_end`` with fixed steps of ``step``
    (s, no step shrinking, no stability criterion); the run's wall time, s."""
    import time

    ss.PFlow.run()
    ss.TDS.config.tf = t_end
    ss.TDS.config.tstep = step
    ss.TDS.config.fixt = 1
    ss.TDS.config.shrinkt = 0
    ss.TDS.config.no_tqdm = 1
    ss.TDS.config.criteria = 0
    start = time.perf_counter()
    ss.TDS.run()
    return time.perf_counter() - start


def with_andes_fault(scenario: Scenario) -> Scenario:
    """The scenario with every bolted fault given ANDES's fault reactance (the same shunt in both
    simulators)."""
    events = tuple(
        Fault(e.bus, e.at, impedance=1j * ANDES_FAULT_REACTANCE)
        if isinstance(e, Fault) and e.impedance == 0 else e
        for e in scenario.events
    )
    return Scenario(f"{scenario.name}-andes", scenario.description, events)


def relative_difference_deg(
    t: np.ndarray, delta: np.ndarray, traj_t: np.ndarray, traj_delta: np.ndarray, ref: int
) -> float:
    """Largest difference of angles relative to machine ``ref`` between an ANDES run (t, delta)
    and a grac trajectory, degrees (ANDES's samples interpolated to grac's)."""
    last = np.append(np.diff(t) > 0, True)  # after an event ANDES stores the time twice
    t, delta = t[last], delta[last]
    theirs = np.array([np.interp(traj_t, t, delta[:, k] - delta[:, ref])
                       for k in range(delta.shape[1])]).T
    ours = traj_delta - traj_delta[:, [ref]]
    return float(np.rad2deg(np.abs(theirs - ours).max()))


def andes_system(op: OperatingPoint, scenario: Scenario):  # noqa: ANN201 - andes.System
    """Build (and set up) an ANDES system with the case's network, machines and scenario.

    Raises
    ------
    InputError
        Without the ``andes`` extra, or for a case with an infinite bus.
    """
    try:
        import andes
    except ImportError as error:
        raise InputError("the ANDES cross-check needs the andes extra") from error
    andes.config_logger(stream_level=logging.ERROR)
    case = op.case
    if any(m.infinite_bus for m in case.machines):
        raise InputError("the ANDES cross-check covers cases without an infinite bus")
    pf = op.power_flow
    base = pf.base_mva
    ss = andes.System(default_config=True, no_output=True)
    ss.config.freq = case.f_hz
    ss.config.mva = base
    numbers = pf.bus_number
    alive = [i for i in range(numbers.size) if pf.in_service[i] and numbers[i] >= 0]
    for i in alive:
        v = pf.voltage[i]
        ss.add("Bus", {"idx": int(numbers[i]), "name": f"bus{numbers[i]}", "Vn": 100.0,
                       "v0": abs(v), "a0": float(np.angle(v))})
        gs, bs = pf.bus_table[i, GS], pf.bus_table[i, BS]
        if gs or bs:
            ss.add("Shunt", {"bus": int(numbers[i]), "Vn": 100.0, "g": gs / base, "b": bs / base})
    line_idx: dict[int, str] = {}
    table = pf.branch_table
    for row in range(table.shape[0]):
        if table[row, BR_STATUS].real <= 0:
            continue
        f = int(numbers[int(table[row, F_BUS].real)])
        t = int(numbers[int(table[row, T_BUS].real)])
        ratio = table[row, TAP].real or 1.0
        idx = f"L{row}"
        line_idx[row] = idx
        ss.add("Line", {
            "idx": idx, "bus1": f, "bus2": t, "Vn1": 100.0, "Vn2": 100.0,
            "r": table[row, BR_R].real, "x": table[row, BR_X].real, "b": table[row, BR_B].real,
            "tap": ratio, "phi": math.radians(table[row, SHIFT].real),
            "trans": int(ratio != 1.0 or table[row, SHIFT].real != 0.0),
        })
    for i in alive:
        load = pf.load[i]
        if load != 0:
            ss.add("PQ", {"bus": int(numbers[i]), "Vn": 100.0, "p0": load.real, "q0": load.imag})
    slack_bus = {int(numbers[i]) for i in alive if pf.bus_table[i, BUS_TYPE] == REF}
    for k, m in enumerate(case.machines):
        i = pf.index_of(m.bus)
        gen = pf.generation[i]
        v = pf.voltage[i]
        common = {"idx": f"G{m.bus}", "bus": m.bus, "Vn": 100.0, "Sn": m.mva_base,
                  "p0": gen.real, "q0": gen.imag, "v0": abs(v), "pmax": 999.0, "pmin": -999.0,
                  "qmax": 999.0, "qmin": -999.0}
        if m.bus in slack_bus:
            ss.add("Slack", {**common, "a0": float(np.angle(v))})
        else:
            ss.add("PV", common)
        ss.add("GENCLS", {
            "idx": f"GC{m.bus}", "bus": m.bus, "gen": f"G{m.bus}", "Sn": m.mva_base, "Vn": 100.0,
            "fn": case.f_hz, "M": 2.0 * m.H_s, "D": float(case.damping_pu[k]),
            "ra": m.ra_pu, "xd1": m.xdp_pu,
        })
    fault_times: dict[int, list[float]] = {}
    for event in scenario.events:
        if isinstance(event, Fault):
            if event.impedance not in (0, 0j):
                z = complex(event.impedance)
            else:
                z = complex(0.0, ANDES_FAULT_REACTANCE)
            fault_times.setdefault(event.bus, []).append(event.at)
            fault_times[event.bus].append(z)  # type: ignore[arg-type]
    for event in scenario.events:
        if isinstance(event, ClearFault):
            at, z = fault_times[event.bus][0], fault_times[event.bus][1]
            ss.add("Fault", {"bus": event.bus, "tf": at, "tc": event.at,
                             "xf": complex(z).imag, "rf": complex(z).real})
        elif isinstance(event, TripBranch | CloseBranch):  # a reclosing toggles it back
            from toolkit.network.reduction import tripped_rows

            trip = TripBranch(event.from_bus, event.to_bus, event.at, event.circuit)
            for row in tripped_rows(pf, (trip,)):
                ss.add("Toggle", {"model": "Line", "dev": line_idx[row], "t": event.at})
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        ss.setup()
    return ss


def andes_run(
    op: OperatingPoint, scenario: Scenario, t_end: float, step: float
) -> AndesRun:
    """Run ANDES's power flow and time-domain simulation at a fixed step (s)."""
    ss = andes_system(op, scenario)
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()), \
            contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        seconds = _fixed_step_run(ss, t_end, step)
    ts = ss.dae.ts
    order = [ss.GENCLS.idx.v.index(f"GC{m.bus}") for m in op.case.machines]
    delta = np.asarray(ts.x[:, ss.GENCLS.delta.a])[:, order]
    return AndesRun(np.asarray(ts.t), delta, ss, seconds)


def andes_file_run(
    case_file: str | Path, t_end: float, step: float, addfile: str | Path | None = None,
    edit: Callable[[object], None] | None = None,
) -> AndesRun:
    """Run ANDES on a case file with the file's own dynamic models and events, at a fixed step.

    This is the reference for the ``detailed`` model (GENROU, EXDC2, TGOV1,
    :mod:`toolkit.model.genrou`) of the case :func:`~toolkit.importers.andes_case.from_andes`
    builds from the same file: the same data and the same disturbance (the file's Toggle and
    Fault events).

    Parameters
    ----------
    case_file : path
        A file ANDES reads (xlsx, json, PSS/E raw).
    t_end, step : float
        End time and fixed step of ANDES's trapezoidal integration, s.
    addfile : path, optional
        The dyr file of a raw file.
    edit : callable, optional
        Called with the ANDES system before its setup (to add devices such as a ``Fault``).

    Returns
    -------
    AndesRun
        Rotor angles (rad) of the in-service GENCLS and GENROU machines in the case's machine
        order (GENCLS rows, then GENROU rows).

    Raises
    ------
    InputError
        Without the ``andes`` extra, or if ANDES cannot read the file.
    """

    try:
        import andes
    except ImportError as error:
        raise InputError("the ANDES cross-check needs the andes extra") from error
    andes.config_logger(stream_level=logging.ERROR)
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()), \
            contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        ss = andes.load(str(case_file), addfile=str(addfile) if addfile else None, setup=False,
                        no_output=True, default_config=True)
        if ss is None:
            raise InputError(f"ANDES cannot read {case_file}")
        if edit is not None:
            edit(ss)
        ss.setup()
        seconds = _fixed_step_run(ss, t_end, step)
    ts = ss.dae.ts
    x = np.asarray(ts.x)
    columns = []
    for name in ("GENCLS", "GENROU"):
        model = getattr(ss, name, None)
        if model is None or model.n == 0:
            continue
        columns += [a for a, u in zip(model.delta.a, model.u.v, strict=True) if u]
    return AndesRun(np.asarray(ts.t), x[:, columns], ss, seconds)
