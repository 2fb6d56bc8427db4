"""A contingency study as data: which outages and faults, under which controls, with which times.

A study is a list of :class:`Task` values, one per contingency and control, in a fixed order:

- ``outages="n-1"``: every single in-service branch outage; one that islands the network is a
  task with a ``skip_reason`` (it stays in the table as ``skipped``);
- ``faults="at-ends"``: with the outages, a bolted fault at each end of the branch, cleared by
  tripping it ``clear_after`` s after the fault;
- ``faults="buses"``: a bolted fault at every energised bus, cleared ``clear_after`` s later
  with nothing tripped;
- without faults, an outage is a trip at ``fault_at`` s and nothing else;
- explicit contingencies (from a study file, :mod:`toolkit.contingency.study_file`).

Every task names its contingency canonically (:mod:`toolkit.cases.contingency`), so that any
``grac`` command can take the same scenario by that name.

Complexity: O(n_branch) tasks for N-1, O(n_bus) for bus faults; the islanding check of the
outages is :func:`toolkit.network.outages.branch_outages` (near-linear).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from toolkit.cases.contingency import Contingency
from toolkit.cases.scenario import TripBranch
from toolkit.errors import InputError

__all__ = [
    "CONTROLS",
    "FAULT_SETS",
    "OUTAGE_SETS",
    "Study",
    "StudySettings",
    "Task",
    "build_study",
    "outage_contingencies",
]

CONTROLS = ("none", "primitive", "adaptive")
"""Controls a study can compare."""
OUTAGE_SETS = ("n-1",)
"""Generated outage sets."""
FAULT_SETS = ("at-ends", "buses")
"""Generated fault sets."""


@dataclass(frozen=True)
class StudySettings:
    """The times and tolerances of a study.

    Attributes
    ----------
    fault_at : float
        Time of every generated fault (or outage without a fault), s.
    clear_after : float
        Nominal fault duration, s: the clearing of the certificates' scenarios; the margin of a
        critical clearing time is measured from it.
    t_end : float
        Horizon of each simulation of the clearing-time search, s.
    max_duration : float
        Longest fault duration searched, s.
    cct_tol : float
        Bisection tolerance of the critical clearing time, s.
    model : str
        Machine model of the simulations (``classical`` or ``two-axis``).
    """

    fault_at: float = 1.0
    clear_after: float = 0.1
    t_end: float = 10.0
    max_duration: float = 1.0
    cct_tol: float = 2e-3
    model: str = "classical"

    def __post_init__(self) -> None:
        for name in ("fault_at", "clear_after", "t_end", "max_duration", "cct_tol"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InputError(f"the study's {name} must be a finite number > 0 s "
                                 f"(got {value!r})")
        if self.cct_tol > self.max_duration / 4:
            raise InputError(f"the clearing-time tolerance ({self.cct_tol:g} s) must be at most a "
                             f"quarter of the longest fault searched ({self.max_duration:g} s)")
        if self.fault_at + self.max_duration >= self.t_end:
            raise InputError(
                f"the horizon ({self.t_end:g} s) must end after the longest fault searched "
                f"({self.fault_at:g} + {self.max_duration:g} s)")
        if self.model not in ("classical", "two-axis"):
            raise InputError(f"unknown machine model {self.model!r} (classical, two-axis)")


@dataclass(frozen=True)
class Task:
    """One row of a study: a contingency under a control.

    Attributes
    ----------
    key : str
        Unique key of the row in the study (contingency and control).
    trip : str or None
        The tripped branch ``F-T#C``, or None.
    fault_bus : int or None
        The faulted bus, or None.
    control : str
        ``none``, ``primitive`` or ``adaptive``.
    contingency : Contingency or None
        What to compute (None for a skipped row).
    skip_reason : str or None
        Why the row is skipped (an outage that islands the network), or None.
    """

    key: str
    trip: str | None
    fault_bus: int | None
    control: str
    contingency: Contingency | None
    skip_reason: str | None = None


@dataclass(frozen=True)
class Study:
    """A study: its tasks in order, its settings and a description.

    Attributes
    ----------
    case : str
        Case name.
    description : str
        What was generated, in words.
    settings : StudySettings
        Times and tolerances.
    tasks : tuple of Task
        The rows, in table order.
    """

    case: str
    description: str
    settings: StudySettings
    tasks: tuple[Task, ...] = field(default_factory=tuple)

    @property
    def contingencies(self) -> list[Contingency]:
        """The distinct contingencies that are computed (skipped ones left out), in order."""
        seen: dict[str, Contingency] = {}
        for task in self.tasks:
            if task.contingency is not None:
                seen.setdefault(task.contingency.name, task.contingency)
        return list(seen.values())

    def fingerprint(self, extra: dict | None = None) -> str:
        """A SHA-256 of the tasks, the settings and ``extra`` (what else fixes the results)."""
        payload = {
            "case": self.case,
            "settings": asdict(self.settings),
            "tasks": [[t.key, t.skip_reason] for t in self.tasks],
            "extra": extra or {},
        }
        text = json.dumps(payload, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()


def _key(contingency_text: str, control: str) -> str:
    return f"{contingency_text} | {control}"


def check_controls(controls: Sequence[str]) -> tuple[str, ...]:
    """The controls, checked: known, distinct, at least one."""
    out = tuple(c.strip() for c in controls)
    if not out:
        raise InputError("a study needs at least one control (none, primitive, adaptive)")
    for c in out:
        if c not in CONTROLS:
            raise InputError(f"unknown control {c!r} (none, primitive, adaptive)")
    if len(set(out)) != len(out):
        raise InputError(f"a control is listed twice ({', '.join(out)})")
    return out


_INFINITE = "bus {bus} is an infinite bus and cannot be faulted"
PRIMITIVE_REFUSED = (
    "a study has no critical clearing times for the primitive controller (its sign(s) needs "
    "fixed-step integration, which the clearing-time engine does not do): compare none and "
    "adaptive")
"""Why :func:`build_study` refuses the primitive control with faults."""


def _infinite_buses(op) -> set[int]:  # noqa: ANN001 - OperatingPoint
    return {int(m.bus) for m in op.case.machines if m.infinite_bus}


def _listed(op, c: Contingency, infinite: set[int],  # noqa: ANN001 - OperatingPoint
            by_row: dict) -> tuple[Contingency, str | None]:
    """A listed contingency in canonical form, and why it is skipped (its trip islands the
    network, or its fault is at an infinite bus) or None.

    A trip that opens one branch is written as the N-1 outages write it (the branch table's
    orientation and circuit number), so that ``12-11`` and ``11-12#1`` of a single circuit are
    the same contingency (and found listed twice); a trip of several parallel circuits keeps its
    form.

    Raises
    ------
    InputError
        If its branch is not an in-service branch of the case.
    """
    from dataclasses import replace

    from pandapower.pypower.idx_brch import BR_STATUS

    from toolkit.network.outages import _cut_off
    from toolkit.network.reduction import check_connected, tripped_rows

    if c.trip is None:
        return c, (_INFINITE.format(bus=c.fault_bus) if c.fault_bus in infinite else None)
    pf = op.power_flow
    try:
        rows = tripped_rows(pf, (c.trip,))
    except InputError as error:
        raise InputError(f"contingency {c.name!r}: {error}") from None
    if len(rows) == 1 and rows[0] in by_row:
        outage = by_row[rows[0]]
        c = replace(c, trip=TripBranch(outage.trip.from_bus, outage.trip.to_bus, c.trip.at,
                                       outage.trip.circuit))
    if c.fault_bus is not None and c.fault_bus in infinite:
        return c, _INFINITE.format(bus=c.fault_bus)
    status = pf.branch_table[:, BR_STATUS].real.copy()
    status[rows] = 0
    try:
        check_connected(pf, status, f"tripping {c.trip.label}")
    except InputError as error:
        machines = [pf.index_of(b) for b in op.case.buses]
        return c, str(error) + _cut_off(pf, status, np.asarray(machines, dtype=int))
    return c, None


def outage_contingencies(op, settings: StudySettings,  # noqa: ANN001 - OperatingPoint
                         faults: str | None) -> list[tuple[str, int | None, Contingency | None,
                                                            str | None]]:
    """``(trip label, fault bus, contingency, skip reason)`` of every N-1 outage.

    With ``faults="at-ends"`` two entries per branch (a fault at its from end, then its to end),
    else one (the trip alone at ``fault_at``).
    """
    from toolkit.network.outages import branch_outages

    out: list[tuple[str, int | None, Contingency | None, str | None]] = []
    fault_at = settings.fault_at
    clear_at = fault_at + settings.clear_after
    infinite = _infinite_buses(op)
    for outage in branch_outages(op.power_flow, op.case.buses):
        t = outage.trip
        if faults == "at-ends":
            for bus in (t.from_bus, t.to_bus):
                trip = TripBranch(t.from_bus, t.to_bus, clear_at, t.circuit)
                reason = outage.island_reason or (
                    _INFINITE.format(bus=bus) if bus in infinite else None)
                c = None if reason else Contingency(bus, trip, fault_at, clear_at)
                out.append((outage.label, bus, c, reason))
        else:
            trip = TripBranch(t.from_bus, t.to_bus, fault_at, t.circuit)
            c = None if outage.island_reason else Contingency(None, trip, fault_at)
            out.append((outage.label, None, c, outage.island_reason))
    return out


def bus_fault_contingencies(op, settings: StudySettings  # noqa: ANN001 - OperatingPoint
                            ) -> list[tuple[str | None, int, Contingency | None, str | None]]:
    """A bolted fault at every energised bus (case numbers, ascending), no trip.

    A bus that is an infinite bus is listed with a skip reason: it cannot be faulted.
    """
    pf = op.power_flow
    infinite = _infinite_buses(op)
    buses = sorted({int(b) for b, alive in zip(pf.bus_number, pf.in_service, strict=True)
                    if alive and b >= 0})
    fault_at = settings.fault_at
    out: list[tuple[str | None, int, Contingency | None, str | None]] = []
    for bus in buses:
        if bus in infinite:
            out.append((None, bus, None, _INFINITE.format(bus=bus)))
        else:
            out.append((None, bus, Contingency(bus, None, fault_at, fault_at
                                               + settings.clear_after), None))
    return out


def build_study(
    op,  # noqa: ANN001 - OperatingPoint
    controls: Sequence[str] = ("none", "adaptive"),
    outages: str | None = None,
    faults: str | None = None,
    explicit: Sequence[Contingency] = (),
    settings: StudySettings | None = None,
) -> Study:
    """The tasks of a study on an operating point.

    Parameters
    ----------
    op : OperatingPoint
        The pre-fault operating point of the case.
    controls : sequence of str
        Controls to compare, in column order.
    outages : str or None
        ``n-1`` or None.
    faults : str or None
        ``at-ends`` (needs outages), ``buses`` (without outages) or None.
    explicit : sequence of Contingency
        Contingencies listed one by one, after the generated ones.
    settings : StudySettings
        Times and tolerances (defaults: :class:`StudySettings`).

    Raises
    ------
    InputError
        On an unknown set, a combination that means nothing, an empty study or a contingency
        listed twice.
    """
    settings = settings or StudySettings()
    controls = check_controls(controls)
    if "primitive" in controls and (faults is not None or any(
            c.fault_bus is not None for c in explicit)):
        raise InputError(PRIMITIVE_REFUSED)
    if outages is not None and outages not in OUTAGE_SETS:
        raise InputError(f"unknown outage set {outages!r} (known: {', '.join(OUTAGE_SETS)})")
    if faults is not None and faults not in FAULT_SETS:
        raise InputError(f"unknown fault set {faults!r} (known: {', '.join(FAULT_SETS)})")
    if faults == "at-ends" and outages is None:
        raise InputError("faults at the ends of the tripped branch need branch outages (n-1)")
    if faults == "buses" and outages is not None:
        raise InputError("faults at every bus trip nothing: they are a study of their own, not "
                         "combined with branch outages")
    entries: list[tuple[str | None, int | None, Contingency | None, str | None]] = []
    parts = []
    if outages == "n-1":
        entries += outage_contingencies(op, settings, faults)
        parts.append("every single branch outage" + (", a fault at each end cleared by the "
                                                     "trip" if faults == "at-ends" else ""))
    elif faults == "buses":
        entries += bus_fault_contingencies(op, settings)
        parts.append("a fault at every bus, no trip")
    infinite = _infinite_buses(op)
    by_row = {}
    if explicit:
        from toolkit.network.outages import branch_outages

        by_row = {o.row: o for o in branch_outages(op.power_flow, op.case.buses)}
    for c in explicit:
        if c.fault_bus is not None and c.fault_at + settings.max_duration >= settings.t_end:
            raise InputError(
                f"the contingency {c.name!r} needs a horizon after its fault plus the longest "
                f"fault searched ({c.fault_at:g} + {settings.max_duration:g} s), not "
                f"{settings.t_end:g} s")
        c, reason = _listed(op, c, infinite, by_row)
        entries.append((c.trip_label, c.fault_bus, c, reason))
    if explicit:
        parts.append(f"{len(explicit)} listed contingenc{'y' if len(explicit) == 1 else 'ies'}")
    if not entries:
        raise InputError("the study is empty: give an outage set, a fault set or contingencies")
    tasks: list[Task] = []
    seen: set[str] = set()
    for trip, bus, c, reason in entries:
        text = c.name if c is not None else (
            f"outage {trip}" + ("" if bus is None else f", fault {bus}") if trip is not None
            else f"fault {bus}")
        if text in seen:
            raise InputError(f"the contingency {text!r} is listed twice")
        seen.add(text)
        for control in controls:
            tasks.append(Task(_key(text, control), trip, bus, control,
                              None if reason else c, reason))
    description = "; ".join(parts) + f"; controls {', '.join(controls)}"
    return Study(op.case.name, description, settings, tuple(tasks))
