"""Import any case ANDES reads (xlsx, json, PSS/E raw + dyr), with the ``andes`` extra.

The network goes through ANDES's own pandapower interface; the machines come from the case's
GENCLS and GENROU models. ANDES stores the inertia as M = 2H and the reactances on each machine's
own base Sn: the importer reads the input values (on Sn) and keeps Sn as the machine base, so the
usual conversion to the system base applies (H_sys = (M/2) Sn / S_b, x'_d,sys = x'_d S_b / Sn).
"""

from __future__ import annotations

import contextlib
import io
import logging
import warnings
from pathlib import Path

from toolkit.cases.case import Case, bus_numbers
from toolkit.cases.records import MachineRecord, validate_record
from toolkit.errors import InputError

ANDES_DAMPING_NOTE = "D from the case's GENCLS/GENROU data (pu on each machine's own base Sn)"


def _load_system(path: Path, addfile: Path | None):  # noqa: ANN202 - andes.System
    try:
        import andes
    except ImportError as error:
        raise InputError(
            "reading ANDES cases needs the andes extra: pip install 'grac[andes]'"
        ) from error
    if not path.is_file():
        raise InputError(f"ANDES case file {path} does not exist")
    andes.config_logger(stream_level=logging.ERROR)
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            system = andes.load(
                str(path), addfile=str(addfile) if addfile else None, setup=True,
                no_output=True, default_config=True,
            )
    except Exception as error:  # ANDES raises many kinds for malformed input
        raise InputError(f"ANDES cannot read {path}: {error}") from error
    if system is None:
        raise InputError(f"ANDES cannot read {path}")
    return system


def _machines(system, andes_bus_to_number: dict) -> list[MachineRecord]:  # noqa: ANN001
    records: list[MachineRecord] = []
    for model_name in ("GENCLS", "GENROU"):
        model = getattr(system, model_name, None)
        if model is None or model.n == 0:
            continue
        frame = model.as_df(vin=True)
        for _, row in frame.iterrows():
            if not bool(row["u"]):
                continue
            values = {
                "machine": len(records) + 1,
                "bus": andes_bus_to_number[row["bus"]],
                "mva_base": float(row["Sn"]),
                "H_s": float(row["M"]) / 2.0,
                "ra_pu": float(row["ra"]),
                "xdp_pu": float(row["xd1"]),
                "D_pu": float(row["D"]),
            }
            if model_name == "GENROU":
                values |= {
                    "xl_pu": float(row["xl"]),
                    "xd_pu": float(row["xd"]),
                    "Tdop_s": float(row["Td10"]),
                    "xq_pu": float(row["xq"]),
                    "xqp_pu": float(row["xq1"]),
                    "Tqop_s": float(row["Tq10"]),
                }
            where = f"{model_name} {row['idx']}"
            records.append(validate_record(MachineRecord, values, where))
    if not records:
        raise InputError("the ANDES case has no GENCLS or GENROU machines")
    return records


def from_andes(
    case_file: str | Path, addfile: str | Path | None = None, name: str | None = None
) -> Case:
    """Build a case from a file ANDES reads, taking the machines from GENCLS/GENROU.

    Parameters
    ----------
    case_file : path
        ANDES xlsx or json, or a PSS/E raw file.
    addfile : path, optional
        The PSS/E dyr file that goes with a raw file.
    name : str, optional
        Case name; the file's stem when omitted.
    """
    path = Path(case_file)
    system = _load_system(path, Path(addfile) if addfile else None)
    from andes.interop.pandapower import to_pandapower

    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            net = to_pandapower(system, verify=False)
    except Exception as error:
        raise InputError(f"ANDES could not convert {path} to pandapower: {error}") from error
    net.bus["name"] = [str(i) for i in system.Bus.idx.v]
    numbers = bus_numbers(net)
    andes_bus_to_number = {
        idx: numbers[int(pp_index)]
        for idx, pp_index in zip(system.Bus.idx.v, net.bus.index, strict=True)
    }
    machines = _machines(system, andes_bus_to_number)
    f_hz = float(system.config.freq)
    return Case(
        name=name or path.stem,
        description=f"ANDES case {path.name}",
        net=net,
        machines=tuple(machines),
        damping_pu=tuple(m.D_pu or 0.0 for m in machines),
        damping_note=ANDES_DAMPING_NOTE,
        f_hz=f_hz,
    )
