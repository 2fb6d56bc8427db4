"""The scenarios of a design: those it is designed on, and the held-out ones it is judged on.

A design is made on a few scenarios (``d1``, ``d2``: the paper's) and judged on the others of a
contingency study: the *held-out* scenarios are the study's contingencies minus the design
scenarios. The study is a study file (:mod:`toolkit.contingency.study_file`), or by default every
single branch outage with a bolted fault at each end cleared by the trip (``n-1``, ``at-ends``),
at the design scenarios' own fault time and duration when they share one (the paper's: a fault
at 0.5 s cleared after 0.1 s), else the study defaults (1 s, 0.1 s). Outages that island the
network are not contingencies of the study (they are skipped, as ``grac sweep`` skips them).

A design scenario is found in the study by what it does, not by its name: the same faulted bus,
fault and clearing times, fault impedance and the same branch-table rows opened (``1-2`` and
``2-1#1`` are the same single circuit).

Complexity: O(n_branch) contingencies; building the study checks each outage for islanding
(:func:`toolkit.network.outages.branch_outages`, near-linear).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from toolkit.cases.case import Case
from toolkit.cases.contingency import Contingency
from toolkit.errors import InputError
from toolkit.network.operating_point import OperatingPoint

__all__ = ["ScenarioSet", "design_contingency", "scenario_set", "stressed"]


@dataclass(frozen=True)
class ScenarioSet:
    """The design scenarios and the held-out contingencies of a design.

    Attributes
    ----------
    design : tuple of str
        The design scenarios (names of the case's scenarios or canonical contingency names).
    held_out : tuple of str
        The study's contingencies that are not design scenarios (canonical names).
    study : str
        What the study is, in words.
    fault_at, clear_after : float
        The study's fault time and nominal fault duration, s.
    max_duration, t_end, cct_tol : float
        The study's clearing-time search settings, s.
    """

    design: tuple[str, ...]
    held_out: tuple[str, ...]
    study: str
    fault_at: float
    clear_after: float
    max_duration: float
    t_end: float
    cct_tol: float


def design_contingency(case: Case, name: str) -> Contingency:
    """The contingency of a design scenario (one fault cleared, trips at the clearing).

    Raises
    ------
    InputError
        For an unknown scenario or one that is not a single contingency.
    """
    from toolkit.contingency.study_file import contingency_of_scenario

    return contingency_of_scenario(case.scenario(name))


def _signature(op: OperatingPoint, c: Contingency) -> tuple:
    from toolkit.network.reduction import tripped_rows

    rows = () if c.trip is None else tuple(tripped_rows(op.power_flow, (c.trip,)))
    return (c.fault_bus, float(c.fault_at), None if c.clear_at is None else float(c.clear_at),
            complex(c.impedance), rows)


def stressed(contingency: Contingency, duration: float) -> Contingency:
    """The same fault held for ``duration`` s (the trip moves with the clearing)."""
    if contingency.fault_bus is None or contingency.clear_at is None:
        raise InputError(f"{contingency.name!r} has no fault to hold longer")
    clear = contingency.fault_at + duration
    trip = None if contingency.trip is None else replace(contingency.trip, at=clear)
    return replace(contingency, clear_at=clear, trip=trip)


def scenario_set(case: Case, op: OperatingPoint, design: Sequence[str],
                 study_file: str | Path | None = None) -> ScenarioSet:
    """The design scenarios and the held-out contingencies of the study.

    Parameters
    ----------
    case : Case
        The case.
    op : OperatingPoint
        Its operating point.
    design : sequence of str
        The design scenarios (distinct, at least one).
    study_file : path, optional
        A study file (TOML); by default N-1 with a fault at each end (module docstring).

    Raises
    ------
    InputError
        For no or repeated design scenarios, an unknown one, one that is not a single fault
        cleared by its trips, or a bad study file.
    """
    from toolkit.contingency.study import StudySettings, build_study

    names = tuple(str(n).strip() for n in design)
    if not names or any(not n for n in names):
        raise InputError("give at least one design scenario (e.g. d1,d2)")
    if len(set(names)) != len(names):
        raise InputError(f"a design scenario is listed twice ({', '.join(names)})")
    contingencies = [design_contingency(case, n) for n in names]
    for name, c in zip(names, contingencies, strict=True):
        if c.fault_bus is None:
            raise InputError(f"the design scenario {name!r} has no fault (a design needs a "
                             "fault cleared, with or without a trip)")
    times = {(c.fault_at, c.clear_at - c.fault_at) for c in contingencies}
    fault_at, clear_after = times.pop() if len(times) == 1 else (1.0, 0.1)
    explicit: list[Contingency] = []
    if study_file is not None:
        from toolkit.contingency.study_file import listed_contingencies, read_study_file

        spec = read_study_file(study_file)
        settings = StudySettings(
            fault_at=spec.fault_at if spec.fault_at is not None else fault_at,
            clear_after=spec.clear_after if spec.clear_after is not None else clear_after,
            t_end=spec.t_end if spec.t_end is not None else 10.0,
            max_duration=spec.max_duration if spec.max_duration is not None else 1.0,
            cct_tol=spec.cct_tol if spec.cct_tol is not None else 2e-3)
        explicit = listed_contingencies(spec, case, settings.fault_at, settings.clear_after)
        outages, faults = spec.outages, spec.faults
        source = f"study file {study_file}"
    else:
        settings = StudySettings(fault_at=fault_at, clear_after=clear_after)
        outages, faults = "n-1", "at-ends"
        source = "the N-1 study"
    study = build_study(op, ("adaptive",), outages, faults, explicit, settings)
    wanted = {_signature(op, c) for c in contingencies}
    held_out = tuple(c.name for c in study.contingencies
                     if c.fault_bus is not None and _signature(op, c) not in wanted)
    found = sum(1 for c in study.contingencies if _signature(op, c) in wanted)
    text = (f"{source} ({study.description.split('; controls')[0]}; faults at "
            f"{settings.fault_at:g} s cleared after {settings.clear_after:g} s): "
            f"{len(held_out)} held-out contingencies with a fault, {found} of the "
            f"{len(names)} design scenarios among its contingencies")
    return ScenarioSet(names, held_out, text, settings.fault_at, settings.clear_after,
                       settings.max_duration, settings.t_end, settings.cct_tol)
