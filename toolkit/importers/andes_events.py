"""The disturbances an ANDES case carries (``Fault`` and ``Toggle``) as a scenario of the case.

ANDES describes a time-domain run's disturbances in the case file itself: a ``Fault`` applies a
three-phase fault to ground at ``bus`` at ``tf`` s through ``rf + j xf`` (pu of the system base)
and clears it at ``tc`` s; a ``Toggle`` flips the status of a device at ``t`` s (a line in
service is opened, a line opened by an earlier toggle is reclosed). :func:`andes_scenarios`
turns the enabled ones (``u = 1``) of a loaded system into one scenario named ``andes``, with
every event at ANDES's times, so that ``--scenario andes`` runs the disturbance ANDES would.

A toggled line is named as the case's networks number branches: ``F-T#C`` with ``C`` the line's
rank (from 1) among the in-service branches between the same two buses, lines before
transformers and each in ANDES order (the order of ANDES's pandapower conversion, whose branch
table :func:`~toolkit.network.reduction.tripped_rows` counts). Toggles of other devices
(generators, loads, motors) and of a line out of service in the case have no event in the
scenario model; they are left out and the scenario's description lists them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from toolkit.cases.scenario import (
    ClearFault,
    CloseBranch,
    Event,
    Fault,
    Scenario,
    TripBranch,
    describe_events,
)
from toolkit.errors import InputError

__all__ = ["ANDES_SCENARIO", "andes_scenarios", "line_circuits"]

ANDES_SCENARIO = "andes"
"""Name of the scenario of an ANDES case's own disturbances."""


def _enabled(value: object) -> bool:
    try:
        return float(value) > 0  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False


def line_circuits(system, bus_number: Mapping) -> dict[object, TripBranch]:  # noqa: ANN001
    """The branch of each in-service ANDES ``Line``, as a trip at time 0 (``F-T#C``).

    Parameters
    ----------
    system : andes.System
        The loaded system.
    bus_number : mapping
        ANDES bus idx to the case's bus number.

    Returns
    -------
    dict
        Line idx to a :class:`~toolkit.cases.TripBranch` with ``circuit`` its rank among the
        in-service branches between the same two buses (lines before transformers, ANDES order).
    """
    line = getattr(system, "Line", None)
    if line is None or line.n == 0:
        return {}
    frame = line.as_df()
    count: dict[tuple[int, int], int] = {}
    out: dict[object, TripBranch] = {}
    for transformer in (False, True):
        for _, row in frame.iterrows():
            if bool(float(row.get("trans", 0) or 0) > 0) != transformer or not _enabled(row["u"]):
                continue
            a, b = int(bus_number[row["bus1"]]), int(bus_number[row["bus2"]])
            key = (min(a, b), max(a, b))
            count[key] = count.get(key, 0) + 1
            out[row["idx"]] = TripBranch(a, b, at=0.0, circuit=count[key])
    return out


def andes_scenarios(system, net) -> dict[str, Scenario]:  # noqa: ANN001
    """The ANDES case's enabled ``Fault`` and ``Toggle`` events as the scenario ``andes``.

    Parameters
    ----------
    system : andes.System
        The loaded system.
    net : pandapowerNet
        Its pandapower conversion (one bus per ANDES bus, in ANDES order), whose bus numbers
        (:func:`~toolkit.cases.case.bus_numbers`) the events use.

    Returns
    -------
    dict
        ``{"andes": Scenario}``, or empty when the case has no enabled event that the scenario
        model represents, or events it cannot order into one (a bus faulted twice at once).
    """
    from toolkit.cases.case import bus_numbers

    numbers = bus_numbers(net)
    bus_number = {idx: numbers[int(pp)]
                  for idx, pp in zip(system.Bus.idx.v, net.bus.index, strict=True)}
    timed: list[tuple[float, int, Event]] = []
    ignored: list[str] = []
    order = 0
    fault = getattr(system, "Fault", None)
    if fault is not None and fault.n:
        for _, row in fault.as_df().iterrows():
            if not _enabled(row["u"]):
                continue
            bus = int(bus_number[row["bus"]])
            tf, tc = float(row["tf"]), float(row["tc"])
            z = complex(float(row.get("rf", 0.0) or 0.0), float(row.get("xf", 0.0) or 0.0))
            if not (math.isfinite(tf) and math.isfinite(tc) and 0 <= tf < tc):
                ignored.append(f"{row['idx']} (fault at bus {bus} with tf = {tf:g} s, "
                               f"tc = {tc:g} s)")
                continue
            timed += [(tf, order, Fault(bus, tf, z)), (tc, order + 1, ClearFault(bus, tc))]
            order += 2
    toggle = getattr(system, "Toggle", None)
    if toggle is not None and toggle.n:
        circuits = line_circuits(system, bus_number)
        is_open: dict[object, bool] = {}
        rows = [row for _, row in toggle.as_df().iterrows() if _enabled(row["u"])]
        for row in sorted(rows, key=lambda r: float(r["t"])):
            t = float(row["t"])
            device = row["dev"]
            branch = circuits.get(device) if str(row["model"]) == "Line" else None
            if branch is None or not (math.isfinite(t) and t >= 0):
                why = ("a line out of service in the case" if str(row["model"]) == "Line"
                       else f"a {row['model']} device, which has no event here")
                ignored.append(f"{row['idx']} (toggles {device} at {t:g} s: {why})")
                continue
            if is_open.get(device, False):
                event: Event = CloseBranch(branch.from_bus, branch.to_bus, t, branch.circuit)
            else:
                event = TripBranch(branch.from_bus, branch.to_bus, t, branch.circuit)
            is_open[device] = not is_open.get(device, False)
            timed.append((t, order, event))
            order += 1
    if not timed:
        return {}
    events = tuple(e for _, _, e in sorted(timed, key=lambda item: (item[0], item[1])))
    text = "the case's ANDES events: " + describe_events(events, opened="opened",
                                                         clear_bus=False)
    if ignored:
        text += "; left out: " + "; ".join(ignored)
    try:
        return {ANDES_SCENARIO: Scenario(ANDES_SCENARIO, text, events)}
    except InputError:  # an inconsistent sequence (a bus faulted twice): the case still imports
        return {}
