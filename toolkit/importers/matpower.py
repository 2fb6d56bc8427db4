"""Import a MATPOWER case file (``.m`` or ``.mat``, by pandapower's converter) and machine data."""

from __future__ import annotations

import contextlib
import io
import warnings
from collections.abc import Sequence
from pathlib import Path

from pandapower.converter.matpower import from_mpc

from toolkit.cases.case import Case
from toolkit.cases.records import MachineRecord
from toolkit.errors import InputError
from toolkit.importers.pandapower_net import from_pandapower


def from_matpower(
    case_file: str | Path,
    machines: Sequence[MachineRecord] | str | Path,
    name: str | None = None,
    f_hz: float = 60.0,
    damping_pu: float = 0.0,
) -> Case:
    """Build a case from a MATPOWER file and a machine-data CSV (format of ``ne39_machines.csv``).

    Parameters
    ----------
    case_file : path
        MATPOWER case (``.m`` or ``.mat``).
    machines : sequence of MachineRecord, or path of a CSV
        The machine data.
    name : str, optional
        Case name; the file's stem when omitted.
    f_hz : float
        System frequency, Hz.
    damping_pu : float
        D (pu on the machine base) for machines without a ``D_pu`` value.
    """
    path = Path(case_file)
    if not path.is_file():
        raise InputError(f"MATPOWER file {path} does not exist")
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            net = from_mpc(str(path), f_hz=f_hz)
    except Exception as error:  # the converter raises many kinds for a malformed file
        raise InputError(f"cannot read MATPOWER file {path}: {error}") from error
    return from_pandapower(
        net, machines, name=name or path.stem, f_hz=f_hz, damping_pu=damping_pu,
        description=f"MATPOWER case {path.name}",
    )
