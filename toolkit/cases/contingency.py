"""Contingencies as data: one fault and/or one branch outage, with a name that is the scenario.

A contingency is a bolted (or impedance) fault at a bus, a branch trip, or a fault cleared by a
trip. Its canonical name says everything needed to rebuild the scenario, so that any command
that takes a scenario name (``certify``, ``verify --case``, ``simulate``) accepts it, and a
certificate that names it can be recomputed from the case alone:

- ``fault 16 at 1 s cleared at 1.1 s by tripping 16-17#1``
- ``fault 16 at 1 s cleared at 1.1 s`` (the fault removed, nothing tripped)
- ``fault 16 through 0.01+0.05j pu at 1 s cleared at 1.1 s``
- ``trip 16-17#1 at 1 s`` (an outage without a fault)

Times are written with Python's shortest round-trip ``repr`` of the float, so that
``parse_contingency(contingency_name(...))`` gives back the same floats bit for bit.

Examples
--------
>>> c = Contingency(fault_bus=16, trip=TripBranch(16, 17, at=1.1, circuit=1), fault_at=1.0,
...                 clear_at=1.1)
>>> c.name
'fault 16 at 1.0 s cleared at 1.1 s by tripping 16-17#1'
>>> parse_contingency(c.name) == c
True
>>> parse_contingency("trip 3-4#1 at 0.5 s").scenario.post_fault.description
'3-4#1 out'
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from toolkit.cases.scenario import ClearFault, Event, Fault, Scenario, TripBranch
from toolkit.errors import InputError

__all__ = ["Contingency", "canonical_name", "contingency_name", "parse_contingency", "parse_trip"]

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_TRIP = r"(\d+)-(\d+)(?:#(\d+))?"
_FAULT = re.compile(
    rf"^fault (\d+)(?: through (\S+) pu)? at ({_NUMBER}) s cleared at ({_NUMBER}) s"
    rf"(?: by tripping {_TRIP})?$"
)
_TRIP_ONLY = re.compile(rf"^trip {_TRIP} at ({_NUMBER}) s$")
_TRIP_LABEL = re.compile(rf"^{_TRIP}$")


def _time(value: float) -> str:
    return repr(float(value))


def parse_trip(label: str, at: float = 0.0) -> TripBranch:
    """A branch trip from its label ``F-T`` or ``F-T#C`` (every circuit without ``#C``).

    Raises
    ------
    InputError
        If the label is not of that form.
    """
    match = _TRIP_LABEL.match(label.strip())
    if match is None:
        raise InputError(f"a branch is written F-T or F-T#C with bus numbers (got {label!r})")
    circuit = int(match.group(3)) if match.group(3) else None
    if circuit is not None and circuit < 1:
        raise InputError(f"circuit numbers start at 1 (got {label!r})")
    return TripBranch(int(match.group(1)), int(match.group(2)), at=at, circuit=circuit)


@dataclass(frozen=True)
class Contingency:
    """One fault and/or one branch outage at given times.

    Attributes
    ----------
    fault_bus : int or None
        The faulted bus; None for an outage without a fault.
    trip : TripBranch or None
        The branch opened (at ``clear_at`` with a fault, at ``fault_at`` without); None for a
        fault cleared without a trip.
    fault_at : float
        Time of the fault, or of the trip without a fault, s.
    clear_at : float or None
        Clearing time of the fault, s (None without a fault).
    impedance : complex
        Fault impedance, pu of the system base (0: bolted).
    """

    fault_bus: int | None
    trip: TripBranch | None
    fault_at: float
    clear_at: float | None = None
    impedance: complex = 0j

    def __post_init__(self) -> None:
        if self.fault_bus is None and self.trip is None:
            raise InputError("a contingency needs a fault, a trip or both")
        if not (math.isfinite(self.fault_at) and self.fault_at > 0):
            raise InputError(f"the disturbance time must be > 0 s (got {self.fault_at})")
        if self.fault_bus is None:
            if self.clear_at is not None:
                raise InputError("an outage without a fault has no clearing time")
            return
        if self.clear_at is None or not (math.isfinite(self.clear_at)
                                         and self.clear_at > self.fault_at):
            raise InputError(
                f"the clearing time ({self.clear_at} s) must be a finite time after the fault "
                f"({self.fault_at} s)")
        z = complex(self.impedance)
        if not (math.isfinite(z.real) and math.isfinite(z.imag)) or z.real < 0:
            raise InputError(f"the fault impedance must be finite with a resistance >= 0 "
                             f"(got {z} pu)")

    @property
    def trip_label(self) -> str | None:
        """The tripped branch as ``F-T#C`` (``F-T`` for every circuit), or None."""
        return None if self.trip is None else self.trip.label

    @property
    def name(self) -> str:
        """The canonical name (see the module docstring)."""
        return contingency_name(self)

    @property
    def scenario(self) -> Scenario:
        """The disturbance as a :class:`~toolkit.cases.Scenario` named :attr:`name`."""
        events: list[Event] = []
        if self.fault_bus is None:
            assert self.trip is not None
            events.append(TripBranch(self.trip.from_bus, self.trip.to_bus, self.fault_at,
                                     self.trip.circuit))
            text = f"branch {self.trip.label} tripped at {self.fault_at:g} s, no fault"
        else:
            assert self.clear_at is not None
            events += [Fault(self.fault_bus, self.fault_at, complex(self.impedance)),
                       ClearFault(self.fault_bus, self.clear_at)]
            text = (f"fault at bus {self.fault_bus} at {self.fault_at:g} s, cleared at "
                    f"{self.clear_at:g} s")
            if self.trip is not None:
                events.append(TripBranch(self.trip.from_bus, self.trip.to_bus, self.clear_at,
                                         self.trip.circuit))
                text += f" by tripping {self.trip.label}"
        return Scenario(self.name, text, tuple(events))

    def with_clearing(self, clear_at: float) -> Contingency:
        """The same contingency cleared at another time, s."""
        return Contingency(self.fault_bus, self.trip, self.fault_at, clear_at, self.impedance)


def contingency_name(c: Contingency) -> str:
    """The canonical name of a contingency; :func:`parse_contingency` inverts it exactly."""
    if c.fault_bus is None:
        assert c.trip is not None
        return f"trip {c.trip.label} at {_time(c.fault_at)} s"
    through = "" if complex(c.impedance) == 0 else f" through {complex(c.impedance)!r} pu"
    text = (f"fault {c.fault_bus}{through} at {_time(c.fault_at)} s cleared at "
            f"{_time(c.clear_at)} s")
    if c.trip is not None:
        text += f" by tripping {c.trip.label}"
    return text


def parse_contingency(name: str) -> Contingency | None:
    """The contingency a canonical name describes, or None if ``name`` is not one.

    Raises
    ------
    InputError
        If the name has the form of a contingency but impossible values (a clearing before the
        fault, an impedance that is not a number).
    """
    match = _TRIP_ONLY.match(name)
    if match is not None:
        trip = _trip(match.group(1), match.group(2), match.group(3), float(match.group(4)))
        return Contingency(None, trip, float(match.group(4)))
    match = _FAULT.match(name)
    if match is None:
        return None
    bus, impedance, fault_at, clear_at = match.group(1, 2, 3, 4)
    z = 0j
    if impedance is not None:
        try:
            z = complex(impedance)
        except ValueError:
            raise InputError(f"the fault impedance {impedance!r} is not a complex number "
                             "(write it like 0.01+0.05j)") from None
    trip = None
    if match.group(5) is not None:
        trip = _trip(match.group(5), match.group(6), match.group(7), float(clear_at))
    return Contingency(int(bus), trip, float(fault_at), float(clear_at), z)


def _trip(frm: str, to: str, circuit: str | None, at: float) -> TripBranch:
    number = int(circuit) if circuit else None
    if number is not None and number < 1:
        raise InputError(f"circuit numbers start at 1 (got {frm}-{to}#{circuit})")
    return TripBranch(int(frm), int(to), at=at, circuit=number)


def canonical_name(scenario: Scenario) -> str | None:
    """The contingency name of a scenario that is one contingency, else None.

    One contingency is a fault at a time > 0 cleared later at its bus with at most one branch
    tripped at the clearing, or one trip at a time > 0 and nothing else. Every case knows such
    a scenario by that name (:meth:`~toolkit.cases.Case.scenario`), so a certificate that
    records it can be recomputed from the case alone. Timing is kept bit for bit:
    ``parse_contingency(canonical_name(s)).scenario.events`` are ``s.events`` up to order.
    """
    faults = [e for e in scenario.events if isinstance(e, Fault)]
    clears = [e for e in scenario.events if isinstance(e, ClearFault)]
    trips = [e for e in scenario.events if isinstance(e, TripBranch)]
    if len(faults) + len(clears) + len(trips) != len(scenario.events) or len(trips) > 1:
        return None
    try:
        if not faults and not clears and len(trips) == 1:
            return Contingency(None, trips[0], trips[0].at).name
        if len(faults) != 1 or len(clears) != 1 or clears[0].bus != faults[0].bus:
            return None
        if trips and trips[0].at != clears[0].at:
            return None
        f, c = faults[0], clears[0]
        return Contingency(f.bus, trips[0] if trips else None, f.at, c.at, f.impedance).name
    except InputError:  # a time 0 disturbance has no contingency name
        return None
