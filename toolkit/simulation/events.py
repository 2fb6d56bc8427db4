"""Events as data: the segments between events, and scenarios built from fault parameters.

A simulation integrates piecewise between the event times of a scenario, restarting exactly at
each event with the network of the new state as parameters. The smoothing layer of the adaptive
controller restarts at the time the fault clears (``t_reset``): before any clearing it runs from
the start of the simulation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from toolkit.cases.scenario import (
    ClearFault,
    CloseBranch,
    Event,
    Fault,
    NetworkState,
    Scenario,
    TripBranch,
)
from toolkit.errors import InputError


@dataclass(frozen=True)
class Segment:
    """One interval between events.

    Attributes
    ----------
    t0, t1 : float
        Start and end, s.
    state : NetworkState
        Network in force on the interval.
    t_reset : float
        Reset time of the adaptive smoothing layer, s.
    """

    t0: float
    t1: float
    state: NetworkState
    t_reset: float


def segments(scenario: Scenario, t_end: float, t_start: float = 0.0) -> list[Segment]:
    """Cut ``[t_start, t_end]`` at the scenario's event times.

    Parameters
    ----------
    scenario : Scenario
        The disturbance.
    t_end : float
        End time, s (> ``t_start``).
    t_start : float
        Start time, s.
    """
    if not (math.isfinite(t_end) and t_end > t_start):
        raise InputError(f"the end time must be after {t_start:g} s (got {t_end})")
    cuts = [t for t in scenario.breakpoints if t_start < t < t_end]
    times = [t_start, *cuts, t_end]
    clears = sorted(e.at for e in scenario.events if isinstance(e, ClearFault))
    out = []
    for a, b in zip(times[:-1], times[1:], strict=True):
        reset = max((c for c in clears if c <= a), default=t_start)
        out.append(Segment(a, b, scenario.state_at(a), reset))
    return out


def fault_scenario(
    fault_bus: int,
    fault_at: float,
    clear_at: float,
    trips: tuple[tuple[int, int] | TripBranch | str, ...] = (),
    impedance: complex = 0j,
) -> Scenario:
    """A scenario from fault parameters: a fault at a bus, cleared (with trips) later.

    Parameters
    ----------
    fault_bus : int
        Faulted bus.
    fault_at, clear_at : float
        Fault and clearing times, s (``0 <= fault_at < clear_at``).
    trips : tuple of (int, int), TripBranch or str
        Branches tripped at the clearing time: (from bus, to bus) for every circuit between
        them, a label ``F-T`` or ``F-T#C`` (circuit ``C``, 1-based in case order among the
        parallel branches), or a :class:`~toolkit.cases.TripBranch` (its time is replaced).
    impedance : complex
        Fault impedance, pu of the system base (0: bolted).

    Returns
    -------
    Scenario
        Named ``custom``; :func:`~toolkit.cases.contingency.canonical_name` gives the name any
        case knows it by when it has at most one trip.
    """
    from toolkit.cases.contingency import parse_trip

    if not (math.isfinite(fault_at) and fault_at >= 0):
        raise InputError(f"the fault time must be >= 0 s (got {fault_at})")
    if not (math.isfinite(clear_at) and clear_at > fault_at):
        raise InputError(
            f"the clearing time ({clear_at} s) must be a finite time after the fault time "
            f"({fault_at} s)"
        )
    opened: list[TripBranch] = []
    for trip in trips:
        if isinstance(trip, TripBranch):
            opened.append(TripBranch(trip.from_bus, trip.to_bus, clear_at, trip.circuit))
        elif isinstance(trip, str):
            opened.append(parse_trip(trip, at=clear_at))
        else:
            opened.append(TripBranch(int(trip[0]), int(trip[1]), at=clear_at))
    events: list[Event] = [
        Fault(bus=fault_bus, at=fault_at, impedance=complex(impedance)),
        ClearFault(bus=fault_bus, at=clear_at),
        *opened,
    ]
    label = ", ".join(t.label for t in opened)
    text = f"fault at bus {fault_bus} at {fault_at:g} s, cleared at {clear_at:g} s"
    return Scenario("custom", text + (f" by tripping {label}" if label else ""), tuple(events))


def with_clearing_time(scenario: Scenario, clear_at: float) -> Scenario:
    """The same scenario with every clearing event (clear and trips) moved to ``clear_at`` (s)."""
    fault_at = min((e.at for e in scenario.events if isinstance(e, Fault)), default=None)
    if fault_at is None:
        raise InputError(f"scenario {scenario.name!r} has no fault")
    if clear_at <= fault_at:
        raise InputError(f"the clearing time must be after the fault at {fault_at:g} s")
    moved: list[Event] = []
    for e in scenario.events:
        if isinstance(e, ClearFault):
            moved.append(ClearFault(e.bus, clear_at))
        elif isinstance(e, TripBranch):
            moved.append(TripBranch(e.from_bus, e.to_bus, clear_at, e.circuit))
        elif isinstance(e, CloseBranch):
            raise InputError(f"scenario {scenario.name!r} recloses {e.label}: moving its "
                             "clearing time would move the reclosing too")
        else:
            moved.append(e)
    return Scenario(scenario.name, f"{scenario.description} (cleared at {clear_at:g} s)",
                    tuple(moved))
