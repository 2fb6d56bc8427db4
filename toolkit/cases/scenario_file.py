"""Scenario files: one disturbance of several events written in TOML, validated by a strict schema.

A scenario file is accepted wherever a scenario name is (a name ending in ``.toml`` is read as
a file). Times in s, bus numbers and branches as the case numbers them, impedances in pu of the
system base; unknown keys are errors::

    name = "kundur-reclose"     # optional (see parse_scenario_text for the default)
    description = "fault at 8 cleared by opening 8-9#2, reclosed 0.5 s later"  # optional

    [[event]]
    kind = "fault"              # a three-phase fault to ground at a bus
    bus = 8
    at = 1.0
    impedance = [0.0, 1e-4]     # optional: [r, x] in pu; bolted when omitted

    [[event]]
    kind = "clear"              # the fault at this bus removed
    bus = 8
    at = 1.1

    [[event]]
    kind = "trip"               # a branch opened: F-T (every circuit) or F-T#C (circuit C)
    branch = "8-9#2"
    at = 1.1

    [[event]]
    kind = "reclose"            # a branch opened earlier put back in service
    branch = "8-9#2"
    at = 1.6

The event model has faults (with an impedance), their clearing, branch trips and reclosings;
load and generation steps are not events of it (they change the operating point, which the
certificates take as fixed). The consistency of the sequence (a clearing of a fault that is not
applied, a reclosing of a branch that is not open) is checked by
:class:`~toolkit.cases.Scenario`; whether the buses and branches exist is checked when a network
is built from the case.

Examples
--------
>>> s = parse_scenario_text('''
... [[event]]
... kind = "fault"
... bus = 2
... at = 0.5
... [[event]]
... kind = "clear"
... bus = 2
... at = 0.6
... [[event]]
... kind = "trip"
... branch = "1-2"
... at = 0.6
... ''', default_name="d1-copy")
>>> s.name, s.post_fault.description
('fault 2 at 0.5 s cleared at 0.6 s by tripping 1-2', '1-2 out')
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from toolkit.cases.contingency import canonical_name, parse_trip
from toolkit.cases.scenario import (
    ClearFault,
    CloseBranch,
    Event,
    Fault,
    Scenario,
    describe_events,
)
from toolkit.errors import InputError

__all__ = ["MAX_SCENARIO_BYTES", "ScenarioFile", "is_scenario_file", "parse_scenario_text",
           "read_scenario_file"]

MAX_SCENARIO_BYTES = 1024 * 1024
"""Largest scenario file read, bytes."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class _Timed(_Strict):
    at: float = Field(ge=0.0, allow_inf_nan=False)


class FaultEntry(_Timed):
    """``kind = "fault"``: a fault at ``bus`` at ``at`` s, through ``impedance = [r, x]`` pu."""

    kind: Literal["fault"]
    bus: int
    impedance: list[float] | None = Field(default=None, min_length=2, max_length=2)


class ClearEntry(_Timed):
    """``kind = "clear"``: the fault at ``bus`` removed at ``at`` s."""

    kind: Literal["clear"]
    bus: int


class TripEntry(_Timed):
    """``kind = "trip"``: ``branch`` (``F-T`` or ``F-T#C``) opened at ``at`` s."""

    kind: Literal["trip"]
    branch: str


class RecloseEntry(_Timed):
    """``kind = "reclose"``: ``branch``, opened earlier, back in service at ``at`` s."""

    kind: Literal["reclose"]
    branch: str


EventEntry = Annotated[FaultEntry | ClearEntry | TripEntry | RecloseEntry,
                       Field(discriminator="kind")]


class ScenarioFile(_Strict):
    """A scenario file (see the module docstring)."""

    name: str | None = Field(default=None, min_length=1)
    description: str | None = None
    event: list[EventEntry] = Field(min_length=1)


def _where(loc: tuple) -> str:
    """A pydantic error location as ``event 2 (fault), bus`` (events numbered from 1)."""
    parts = []
    items = list(loc)
    while items:
        item = items.pop(0)
        if item == "event" and items and isinstance(items[0], int):
            index = items.pop(0)
            kind = f" ({items.pop(0)})" if items and items[0] in (
                "fault", "clear", "trip", "reclose") else ""
            parts.append(f"event {index + 1}{kind}")
        else:
            parts.append(str(item))
    return ", ".join(parts) or "the top level"


def _event(entry: FaultEntry | ClearEntry | TripEntry | RecloseEntry) -> Event:
    if isinstance(entry, FaultEntry):
        r, x = entry.impedance if entry.impedance is not None else (0.0, 0.0)
        if not (math.isfinite(r) and math.isfinite(x)):
            raise InputError(f"the fault impedance at bus {entry.bus} must be finite")
        return Fault(entry.bus, float(entry.at), complex(r, x))
    if isinstance(entry, ClearEntry):
        return ClearFault(entry.bus, float(entry.at))
    trip = parse_trip(entry.branch, at=float(entry.at))
    if isinstance(entry, RecloseEntry):
        return CloseBranch(trip.from_bus, trip.to_bus, trip.at, trip.circuit)
    return trip


def _description(events: list[Event]) -> str:
    return describe_events(sorted(events, key=lambda e: e.at))


def parse_scenario_text(text: str, default_name: str = "scenario",
                        source: str = "the scenario file") -> Scenario:
    """Parse and validate a scenario file's text into a :class:`~toolkit.cases.Scenario`.

    Parameters
    ----------
    text : str
        The TOML text.
    default_name : str
        The scenario's name when the file has no ``name`` and its events are not one
        contingency; one contingency (a fault cleared at its bus with at most one trip at the
        clearing, or one trip) is named by its contingency name
        (:func:`~toolkit.cases.contingency.canonical_name`), which every case knows, so that a
        certificate of it is verified against the case without the file.
    source : str
        How errors name the file.

    Raises
    ------
    InputError
        On invalid TOML, a value the schema refuses (one sentence naming the event and key) or
        an inconsistent sequence of events.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{source} is not valid TOML ({error})") from None
    try:
        spec = ScenarioFile.model_validate(data)
    except ValidationError as error:
        first = error.errors()[0]
        message = first["msg"][0].lower() + first["msg"][1:]
        raise InputError(f"{source}: {_where(first['loc'])}: {message}") from None
    try:
        events = [_event(entry) for entry in spec.event]
        scenario = Scenario(spec.name or default_name, spec.description or _description(events),
                            tuple(events))
    except InputError as error:
        raise InputError(f"{source}: {error}") from None
    if spec.name is None:
        canonical = canonical_name(scenario)
        if canonical is not None:
            return Scenario(canonical, scenario.description, scenario.events)
    return scenario


def is_scenario_file(name: str) -> bool:
    """Whether a scenario argument names a scenario file (it ends in ``.toml``)."""
    return name.strip().lower().endswith(".toml")


def read_scenario_file(path: str | Path) -> Scenario:
    """Read a scenario file (at most :data:`MAX_SCENARIO_BYTES`, UTF-8).

    Without a ``name`` in the file, the scenario is named by its contingency name when it is one
    contingency, else by the file's stem.
    """
    path = Path(path)
    try:
        if path.stat().st_size > MAX_SCENARIO_BYTES:
            raise InputError(f"the scenario file {path} is larger than {MAX_SCENARIO_BYTES} bytes")
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"the scenario file {path} does not exist") from None
    except UnicodeDecodeError:
        raise InputError(f"the scenario file {path} is not UTF-8 text") from None
    except OSError as error:
        raise InputError(f"cannot read the scenario file {path} ({error.strerror})") from None
    return parse_scenario_text(text, default_name=path.stem, source=str(path))
