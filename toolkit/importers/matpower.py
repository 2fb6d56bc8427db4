"""Import a MATPOWER case file (``.m`` or ``.mat``, by pandapower's converter) and machine data."""

from __future__ import annotations

import contextlib
import io
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from pandapower.converter.matpower import from_mpc

from toolkit.cases.case import Case
from toolkit.cases.records import MachineRecord
from toolkit.errors import InputError
from toolkit.importers.pandapower_net import from_pandapower

#: table -> {column index: MATPOWER column name} of the values that must be finite; the limits
#: (QMAX, PMAX, RATE_A, ...) may legitimately be infinite and are not checked
FINITE_COLUMNS = {
    "bus": {0: "BUS_I", 1: "BUS_TYPE", 2: "PD", 3: "QD", 4: "GS", 5: "BS", 7: "VM", 8: "VA",
            9: "BASE_KV"},
    "gen": {0: "GEN_BUS", 1: "PG", 2: "QG", 5: "VG", 6: "MBASE", 7: "GEN_STATUS"},
    "branch": {0: "F_BUS", 1: "T_BUS", 2: "BR_R", 3: "BR_X", 4: "BR_B", 8: "TAP", 9: "SHIFT",
               10: "BR_STATUS"},
}


def read_matpower_tables(path: Path) -> dict:
    """The ``bus``, ``gen`` and ``branch`` tables of a MATPOWER file (1-based bus numbers).

    ``.m`` files through matpowercaseframes (the reader pandapower itself uses), ``.mat`` files
    through scipy's loadmat (struct ``mpc``); public APIs only.
    """
    if path.suffix.lower() == ".mat":
        from scipy.io import loadmat

        mpc = loadmat(str(path), squeeze_me=True, struct_as_record=False)["mpc"]
        return {table: np.atleast_2d(np.asarray(getattr(mpc, table), dtype=float))
                for table in ("bus", "gen", "branch") if hasattr(mpc, table)}
    from matpowercaseframes import CaseFrames

    frames = CaseFrames(str(path))
    return {table: np.atleast_2d(getattr(frames, table).to_numpy(dtype=float))
            for table in ("bus", "gen", "branch") if getattr(frames, table, None) is not None}


def check_matpower_data(ppc: dict, path: Path) -> None:
    """Raise :class:`InputError` naming the first non-finite bus, generator or branch value.

    pandapower's converter drops a load whose PD is NaN without a word; every value the power
    flow uses must be a finite number. ``ppc`` holds the tables with 1-based bus numbers.
    """
    for table, columns in FINITE_COLUMNS.items():
        data = np.atleast_2d(np.asarray(ppc.get(table, np.zeros((0, 0))), dtype=float))
        if data.size == 0:
            continue
        for column, label in columns.items():
            if column >= data.shape[1]:
                continue
            bad = np.flatnonzero(~np.isfinite(data[:, column]))
            if not bad.size:
                continue
            row = data[int(bad[0])]
            if table == "bus":
                where = f"bus {row[0]:g}"
            elif table == "gen":
                where = f"the generator at bus {row[0]:g}"
            else:
                where = f"the branch from bus {row[0]:g} to bus {row[1]:g}"
            raise InputError(
                f"MATPOWER file {path.name}: {where} has a non-finite {label} "
                f"({row[column]:g}), row {int(bad[0]) + 1} of mpc.{table}"
            )
    bus = np.atleast_2d(np.asarray(ppc.get("bus", np.zeros((0, 0))), dtype=float))
    if bus.size and bus.shape[1] > 9:
        bad = np.flatnonzero(bus[:, 9] <= 0)
        if bad.size:
            row = bus[int(bad[0])]
            raise InputError(
                f"MATPOWER file {path.name}: bus {row[0]:g} has BASE_KV = {row[9]:g} (row "
                f"{int(bad[0]) + 1} of mpc.bus), but every bus needs a base voltage > 0 kV"
            )


def from_matpower(
    case_file: str | Path,
    machines: Sequence[MachineRecord] | str | Path | None,
    name: str | None = None,
    f_hz: float = 60.0,
    damping_pu: float = 0.0,
    ibr_as: str | None = None,
    machine_defaults: str | None = None,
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
    ibr_as : {"load", "skip"}, optional
        Generators at buses without machine data as constant-power injections, or dropped
        (:func:`toolkit.importers.units.apply_ibr`); None refuses them.
    machine_defaults : {"typical"}, optional
        Typical classical data by rating where the machine data give none (``machines`` may be
        None): :mod:`toolkit.importers.generic_machines`, with a warning listing those buses.
    """
    path = Path(case_file)
    if machines is None and machine_defaults is None:
        raise InputError(f"the MATPOWER case {path.name} needs machine data (a machine CSV, or "
                         "machine_defaults='typical')")
    net = matpower_net(path, f_hz=f_hz)
    return from_pandapower(
        net, machines, name=name or path.stem, f_hz=f_hz, damping_pu=damping_pu,
        description=f"MATPOWER case {path.name}", ibr_as=ibr_as,
        machine_defaults=machine_defaults,
    )


def matpower_net(case_file: str | Path, f_hz: float = 60.0):  # noqa: ANN201 - pandapowerNet
    """The pandapower net of a MATPOWER file, its data checked (:func:`check_matpower_data`).

    Raises
    ------
    InputError
        One sentence for a missing, unreadable or unusable file.
    """
    path = Path(case_file)
    if not path.is_file():
        raise InputError(f"MATPOWER file {path} does not exist")
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            ppc = read_matpower_tables(path)
    except Exception as error:  # the reader raises many kinds for a malformed file
        raise InputError(f"cannot read MATPOWER file {path.name}: {_first_line(error)}") from error
    check_matpower_data(ppc, path)
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            return from_mpc(str(path), f_hz=f_hz)
    except Exception as error:  # the converter raises many kinds for a malformed file
        raise InputError(f"cannot read MATPOWER file {path.name}: {_first_line(error)}") from error


def _first_line(error: BaseException) -> str:
    text = str(error).strip()
    return text.splitlines()[0].rstrip(".") if text else type(error).__name__
