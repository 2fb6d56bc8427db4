"""Import a pandapower net with a list of machine records (or a machine-data CSV)."""

from __future__ import annotations

import copy
from collections.abc import Sequence
from pathlib import Path

from toolkit.cases.case import Case
from toolkit.cases.records import MachineRecord, read_records
from toolkit.cases.scenario import Scenario

IMPORT_DAMPING_NOTE = (
    "D from the machine data's D_pu column where given, else {default:g} pu on the machine's own "
    "base (the imported data gives none there; the controller needs D > 0, which "
    "Case.with_damping sets)"
)


def machines_from(
    machines: Sequence[MachineRecord] | str | Path | None,
) -> tuple[MachineRecord, ...]:
    """Machine records from a sequence or from a CSV file (format of ``ne39_machines.csv``)."""
    if machines is None:
        return ()
    if isinstance(machines, str | Path):
        return tuple(read_records(Path(machines), MachineRecord))
    return tuple(machines)


def from_pandapower(
    net,  # noqa: ANN001 - pandapowerNet
    machines: Sequence[MachineRecord] | str | Path | None,
    name: str = "pandapower",
    f_hz: float | None = None,
    damping_pu: float = 0.0,
    scenarios: dict[str, Scenario] | None = None,
    description: str | None = None,
    ibr_as: str | None = None,
    machine_defaults: str | None = None,
) -> Case:
    """Build a case from a pandapower net and machine data.

    Parameters
    ----------
    net : pandapowerNet
        The network with its dispatch (copied, never modified).
    machines : sequence of MachineRecord, or path of a CSV
        The machine data, one per generator bus, in case order.
    name : str
        Case name.
    f_hz : float, optional
        System frequency, Hz; the net's ``f_hz`` when omitted.
    damping_pu : float
        D (pu on the machine base) for machines whose record has no ``D_pu``.
    scenarios : dict, optional
        Named scenarios.
    description : str, optional
        One line about the case.
    ibr_as : {"load", "skip"}, optional
        What to make of generators at buses without machine data: constant-power injections at
        their power-flow output, or dropped (:func:`toolkit.importers.units.apply_ibr`); None
        refuses them. Ignored with ``machine_defaults``, which gives them machines.
    machine_defaults : {"typical"}, optional
        Typical classical data by rating for every generator bus without machine data
        (:func:`toolkit.importers.generic_machines.generic_machine_records`, D = 1 pu, with a
        warning that lists them); ``machines`` may then be empty.
    """
    from toolkit.importers.generic_machines import (
        TYPICAL_DAMPING_PU,
        check_machine_defaults,
        generic_machine_records,
    )
    from toolkit.importers.units import apply_ibr

    check_machine_defaults(machine_defaults)
    records = machines_from(machines)
    net = copy.deepcopy(net)
    notes: list[str] = []
    if machine_defaults == "typical":
        records = generic_machine_records(net, known=records, note=notes,
                                          damping_pu=TYPICAL_DAMPING_PU)
    else:
        net, ibr_notes = apply_ibr(net, None, {m.bus for m in records}, ibr_as, name)
        notes += ibr_notes
    damping = tuple(m.D_pu if m.D_pu is not None else float(damping_pu) for m in records)
    frequency = float(f_hz if f_hz is not None else getattr(net, "f_hz", 60.0) or 60.0)
    return Case(
        name=name,
        description=description or f"pandapower net {name}",
        net=net,
        machines=records,
        damping_pu=damping,
        damping_note=IMPORT_DAMPING_NOTE.format(default=damping_pu),
        f_hz=frequency,
        scenarios=scenarios or {},
        notes=tuple(notes),
    )
