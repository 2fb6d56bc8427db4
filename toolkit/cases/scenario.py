"""Disturbances as data: faults, fault clearings, branch trips and reclosings, and named scenarios.

A scenario is a tuple of events, each with a time in s. The network in force at any time follows
from the events up to that time (:meth:`Scenario.state_at`), so a simulator integrates piecewise
between :attr:`Scenario.breakpoints`, and a bound or a certificate can ask for the post-fault
network.

Examples
--------
>>> s = Scenario("demo", "fault at bus 2, cleared by tripping 1-2", (
...     Fault(bus=2, at=0.5), ClearFault(bus=2, at=0.6), TripBranch(1, 2, at=0.6)))
>>> s.state_at(0.55).faults
(Fault(bus=2, at=0.5, impedance=0j),)
>>> s.post_fault.trips
(TripBranch(from_bus=1, to_bus=2, at=0.6, circuit=None),)
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

from toolkit.errors import InputError


@dataclass(frozen=True)
class Fault:
    """A three-phase fault to ground at a bus, applied at time ``at`` (s).

    ``impedance`` is the fault impedance in pu of the system base; 0 means a bolted fault (the bus
    is grounded exactly).
    """

    bus: int
    at: float
    impedance: complex = 0j

    def __post_init__(self) -> None:
        z = complex(self.impedance)
        if not (math.isfinite(z.real) and math.isfinite(z.imag)) or z.real < 0:
            raise InputError(
                f"the fault impedance at bus {self.bus} must be finite with a resistance >= 0 "
                f"(got {z} pu)"
            )


@dataclass(frozen=True)
class ClearFault:
    """Removal of the fault at ``bus`` at time ``at`` (s)."""

    bus: int
    at: float


def branch_label(from_bus: int, to_bus: int, circuit: int | None = None) -> str:
    """A branch as ``F-T``, or ``F-T#c`` for its circuit ``c``."""
    return f"{from_bus}-{to_bus}" + ("" if circuit is None else f"#{circuit}")


@dataclass(frozen=True)
class TripBranch:
    """Opening of the branch(es) between two buses at time ``at`` (s).

    ``circuit`` (1-based, in case order among parallel branches between the same two buses) picks
    one circuit; ``None`` opens every in-service branch between the two buses.
    """

    from_bus: int
    to_bus: int
    at: float
    circuit: int | None = None

    @property
    def label(self) -> str:
        """The branch as ``F-T`` (or ``F-T#c`` for one circuit)."""
        return branch_label(self.from_bus, self.to_bus, self.circuit)


@dataclass(frozen=True)
class CloseBranch:
    """Reclosing at time ``at`` (s) of branch(es) a :class:`TripBranch` opened earlier.

    ``from_bus``, ``to_bus`` (either order) and ``circuit`` name the branch as the trip did;
    the branch returns to service with its pre-disturbance data.
    """

    from_bus: int
    to_bus: int
    at: float
    circuit: int | None = None

    @property
    def label(self) -> str:
        """The branch as ``F-T`` (or ``F-T#c`` for one circuit)."""
        return branch_label(self.from_bus, self.to_bus, self.circuit)


Event = Fault | ClearFault | TripBranch | CloseBranch


def describe_events(events: Iterable[Event], opened: str = "tripped",
                    clear_bus: bool = True) -> str:
    """The events in words, in the order given: ``fault at bus 8 at 0.1 s, cleared at bus 8 at
    0.2 s, 8-9 tripped at 0.2 s``.

    Parameters
    ----------
    events : iterable of Event
        The events.
    opened : str
        The verb of a trip (``tripped``, or ``opened`` for a switch event).
    clear_bus : bool
        Name the bus of a clearing.
    """
    parts = []
    for e in events:
        if isinstance(e, Fault):
            z = "" if e.impedance == 0 else f" through {e.impedance} pu"
            parts.append(f"fault at bus {e.bus}{z} at {e.at:g} s")
        elif isinstance(e, ClearFault):
            where = f" at bus {e.bus}" if clear_bus else ""
            parts.append(f"cleared{where} at {e.at:g} s")
        elif isinstance(e, CloseBranch):
            parts.append(f"{e.label} reclosed at {e.at:g} s")
        else:
            parts.append(f"{e.label} {opened} at {e.at:g} s")
    return ", ".join(parts)


def _same_branch(a: TripBranch | CloseBranch, b: TripBranch | CloseBranch) -> bool:
    """Whether two events name the same branch (either bus order, same circuit)."""
    return ({a.from_bus, a.to_bus} == {b.from_bus, b.to_bus}) and a.circuit == b.circuit


@dataclass(frozen=True)
class NetworkState:
    """The faults in force and the branches out of service at some time."""

    faults: tuple[Fault, ...] = ()
    trips: tuple[TripBranch, ...] = ()

    @property
    def description(self) -> str:
        """A short human-readable description, e.g. ``fault at bus 2; 1-2 out``."""
        parts = [
            f"fault at bus {f.bus}" + ("" if f.impedance == 0 else f" (z = {f.impedance} pu)")
            for f in self.faults
        ]
        if self.trips:
            parts.append(", ".join(t.label for t in self.trips) + " out")
        return "; ".join(parts) if parts else "intact"


@dataclass(frozen=True)
class Scenario:
    """A named disturbance of a case: a sequence of events, each at a time in s."""

    name: str
    description: str
    events: tuple[Event, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        for event in self.events:
            if not math.isfinite(event.at) or event.at < 0:
                raise InputError(f"scenario {self.name!r}: event time {event.at} must be >= 0 s")
        active: set[int] = set()
        open_: list[TripBranch] = []
        for event in sorted(self.events, key=lambda e: (e.at, isinstance(e, Fault | CloseBranch))):
            if isinstance(event, Fault):
                if event.bus in active:
                    raise InputError(f"scenario {self.name!r}: bus {event.bus} is already faulted")
                active.add(event.bus)
            elif isinstance(event, ClearFault):
                if event.bus not in active:
                    raise InputError(
                        f"scenario {self.name!r}: clearing at {event.at} s a fault at bus "
                        f"{event.bus} that is not applied"
                    )
                active.discard(event.bus)
            elif isinstance(event, TripBranch):
                open_.append(event)
            else:
                match = next((t for t in open_ if _same_branch(t, event)), None)
                if match is None:
                    raise InputError(
                        f"scenario {self.name!r}: reclosing at {event.at} s branch "
                        f"{event.label}, which is not open"
                    )
                open_.remove(match)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The distinct event times in s, sorted."""
        return tuple(sorted({event.at for event in self.events}))

    def state_at(self, t: float) -> NetworkState:
        """The network state in force just after time ``t`` (s): events at ``t`` have happened.

        A reclosing at the same time as a trip of the same branch applies after it.
        """
        faults: dict[int, Fault] = {}
        trips: list[TripBranch] = []
        for event in sorted(self.events, key=lambda e: (e.at, isinstance(e, CloseBranch))):
            if event.at > t:
                break
            if isinstance(event, Fault):
                faults[event.bus] = event
            elif isinstance(event, ClearFault):
                faults.pop(event.bus, None)
            elif isinstance(event, TripBranch):
                trips.append(event)
            else:
                match = next((t for t in trips if _same_branch(t, event)), None)
                if match is not None:
                    trips.remove(match)
        return NetworkState(tuple(faults.values()), tuple(trips))

    @property
    def fault_on(self) -> NetworkState:
        """The state during the first fault (just after the first fault event)."""
        first = min((e.at for e in self.events if isinstance(e, Fault)), default=None)
        if first is None:
            raise InputError(f"scenario {self.name!r} has no fault")
        return self.state_at(first)

    @property
    def post_fault(self) -> NetworkState:
        """The state after the last event."""
        return self.state_at(self.breakpoints[-1] if self.events else 0.0)
