"""Study files: a contingency study written in TOML, validated by a strict schema.

Every key is optional; unknown keys are errors. Times in s, impedances in pu of the system base::

    name = "NE39 corridor study"
    controls = ["none", "adaptive"]
    fault_at = 1.0          # s
    clear_after = 0.1       # s, nominal fault duration
    outages = "n-1"         # generated outages (optional)
    faults = "at-ends"      # generated faults: at-ends (with outages) or buses (optional)

    [[scenario]]            # listed contingencies, after the generated ones
    fault_bus = 16
    trip = "16-17#1"        # cleared by tripping this branch (optional)
    clear_after = 0.08      # overrides the study's (optional)

    [[scenario]]
    trip = "4-14"           # an outage without a fault (every circuit between 4 and 14)

    [[scenario]]
    case_scenario = "d1"    # a named scenario of the case (one fault, trips at its clearing)

Examples
--------
>>> spec = parse_study_text('controls = ["adaptive"]\\n[[scenario]]\\nfault_bus = 4\\n')
>>> spec.controls, spec.scenario[0].fault_bus
(['adaptive'], 4)
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, ValidationError

from toolkit.cases.contingency import Contingency, parse_trip
from toolkit.cases.scenario import ClearFault, CloseBranch, Fault, Scenario, TripBranch
from toolkit.errors import InputError

__all__ = ["ScenarioEntry", "StudyFile", "contingency_of_scenario", "parse_study_text",
           "read_study_file", "listed_contingencies"]

MAX_STUDY_BYTES = 16 * 1024 * 1024
"""Largest study file read, bytes."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class ScenarioEntry(_Strict):
    """One listed contingency: a fault, a trip, both, or a named scenario of the case."""

    fault_bus: int | None = None
    trip: str | None = None
    fault_at: float | None = None
    clear_after: float | None = None
    impedance: list[float] | None = None
    case_scenario: str | None = None


class StudyFile(_Strict):
    """A study file (see the module docstring)."""

    name: str | None = None
    controls: list[str] | None = None
    fault_at: float | None = None
    clear_after: float | None = None
    t_end: float | None = None
    max_duration: float | None = None
    cct_tol: float | None = None
    outages: Literal["n-1"] | None = None
    faults: Literal["at-ends", "buses"] | None = None
    scenario: list[ScenarioEntry] = []


def parse_study_text(text: str, source: str = "the study file") -> StudyFile:
    """Parse and validate a study file's text.

    Raises
    ------
    InputError
        On invalid TOML or a value the schema refuses (one sentence naming the key).
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{source} is not valid TOML ({error})") from None
    try:
        return StudyFile.model_validate(data)
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "the top level"
        raise InputError(f"{source}: {where}: {first['msg']}") from None


def read_study_file(path: str | Path) -> StudyFile:
    """Read a study file (at most :data:`MAX_STUDY_BYTES`, UTF-8)."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_STUDY_BYTES:
            raise InputError(f"the study file {path} is larger than {MAX_STUDY_BYTES} bytes")
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"the study file {path} does not exist") from None
    except UnicodeDecodeError:
        raise InputError(f"the study file {path} is not UTF-8 text") from None
    except OSError as error:
        raise InputError(f"cannot read the study file {path} ({error.strerror})") from None
    return parse_study_text(text, str(path))


def contingency_of_scenario(scenario: Scenario) -> Contingency:
    """The contingency of a scenario with one fault, its clearing and trips at the clearing.

    Raises
    ------
    InputError
        If the scenario is not of that form (several faults, a fault never cleared, trips at
        other times or more than one branch tripped).
    """
    faults = [e for e in scenario.events if isinstance(e, Fault)]
    clears = [e for e in scenario.events if isinstance(e, ClearFault)]
    trips = [e for e in scenario.events if isinstance(e, TripBranch)]
    why = None
    if any(isinstance(e, CloseBranch) for e in scenario.events):
        why = "it recloses a branch"
    elif len(faults) > 1 or len(clears) > 1 or len(trips) > 1:
        why = "it has more than one fault, clearing or trip"
    elif not faults and len(trips) == 1 and not clears:
        return Contingency(None, trips[0], trips[0].at)
    elif len(faults) != 1 or len(clears) != 1 or clears[0].bus != faults[0].bus:
        why = "it has no fault cleared at its bus"
    elif trips and trips[0].at != clears[0].at:
        why = "its trip is not at the fault clearing"
    if why is not None:
        raise InputError(f"scenario {scenario.name!r} is not one contingency: {why}")
    f, c = faults[0], clears[0]
    return Contingency(f.bus, trips[0] if trips else None, f.at, c.at, f.impedance)


def listed_contingencies(spec: StudyFile, case, fault_at: float,  # noqa: ANN001 - Case
                         clear_after: float) -> list[Contingency]:
    """The contingencies a study file lists, with the study's times where an entry has none.

    Raises
    ------
    InputError
        On an entry with neither a fault nor a trip, a case scenario with other keys, a bad
        branch label or impedance (naming the entry by its position, from 1).
    """
    out: list[Contingency] = []
    for number, entry in enumerate(spec.scenario, start=1):
        where = f"scenario {number} of the study file"
        try:
            if entry.case_scenario is not None:
                others = [k for k, v in entry.model_dump().items()
                          if v is not None and k != "case_scenario"]
                if others:
                    raise InputError("a case scenario takes no other keys (got "
                                     f"{', '.join(others)})")
                out.append(contingency_of_scenario(case.scenario(entry.case_scenario)))
                continue
            if entry.fault_bus is None and entry.trip is None:
                raise InputError("give a fault_bus, a trip or both")
            at = fault_at if entry.fault_at is None else entry.fault_at
            z = 0j
            if entry.impedance is not None:
                if len(entry.impedance) != 2:
                    raise InputError("impedance is [R, X] in pu")
                z = complex(entry.impedance[0], entry.impedance[1])
            if entry.fault_bus is None:
                if entry.clear_after is not None or entry.impedance is not None:
                    raise InputError("an outage without a fault has no clearing or impedance")
                out.append(Contingency(None, parse_trip(entry.trip, at), at))
                continue
            clear = at + (clear_after if entry.clear_after is None else entry.clear_after)
            trip = None if entry.trip is None else parse_trip(entry.trip, clear)
            out.append(Contingency(entry.fault_bus, trip, at, clear, z))
        except InputError as error:
            raise InputError(f"{where}: {error}") from None
    return out
