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
    "base (the imported data gives none there; set --damping for the controller, which needs D > 0)"
)


def machines_from(machines: Sequence[MachineRecord] | str | Path) -> tuple[MachineRecord, ...]:
    """Machine records from a sequence or from a CSV file (format of ``ne39_machines.csv``)."""
    if isinstance(machines, str | Path):
        return tuple(read_records(Path(machines), MachineRecord))
    return tuple(machines)


def from_pandapower(
    net,  # noqa: ANN001 - pandapowerNet
    machines: Sequence[MachineRecord] | str | Path,
    name: str = "pandapower",
    f_hz: float | None = None,
    damping_pu: float = 0.0,
    scenarios: dict[str, Scenario] | None = None,
    description: str | None = None,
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
    """
    records = machines_from(machines)
    damping = tuple(m.D_pu if m.D_pu is not None else float(damping_pu) for m in records)
    frequency = float(f_hz if f_hz is not None else getattr(net, "f_hz", 60.0) or 60.0)
    return Case(
        name=name,
        description=description or f"pandapower net {name}",
        net=copy.deepcopy(net),
        machines=records,
        damping_pu=damping,
        damping_note=IMPORT_DAMPING_NOTE.format(default=damping_pu),
        f_hz=frequency,
        scenarios=scenarios or {},
    )
