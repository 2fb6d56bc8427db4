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
from dataclasses import replace
from pathlib import Path

from toolkit.cases.case import Case, generator_elements
from toolkit.cases.records import MachineRecord, validate_record
from toolkit.errors import InputError
from toolkit.importers.units import apply_ibr

ANDES_DAMPING_NOTE = "D from the case's GENCLS/GENROU data (pu on each machine's own base Sn)"


def _first_line(error: BaseException) -> str:
    text = str(error).strip()
    return text.splitlines()[0].rstrip(".") if text else type(error).__name__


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
        raise InputError(f"ANDES cannot read {path.name}: {_first_line(error)}") from error
    if system is None:
        raise InputError(f"ANDES cannot read {path}")
    return system


#: ANDES models of non-synchronous (inverter-based) units, which sit on a static generator
IBR_MODELS = ("PVD1", "REGCA1", "REGCP1", "REGCV1", "REGCV2", "REGF1", "REGF2", "REGF3", "ESD1")


def _static_gen_kinds(system) -> dict:  # noqa: ANN001 - andes.System
    """StaticGen idx -> name of the ANDES model of the unit on it (IBR models only)."""
    kinds = {}
    for model_name in IBR_MODELS:
        model = getattr(system, model_name, None)
        if model is None or model.n == 0 or not hasattr(model, "gen"):
            continue
        for gen, u in zip(model.gen.v, model.u.v, strict=True):
            if u:
                kinds[gen] = model_name
    return kinds


def _machines(system) -> list[tuple[dict, str, object]]:  # noqa: ANN001
    """(values, where, StaticGen idx) of every in-service GENCLS/GENROU, in ANDES order."""
    out = []
    for model_name in ("GENCLS", "GENROU"):
        model = getattr(system, model_name, None)
        if model is None or model.n == 0:
            continue
        frame = model.as_df(vin=True)
        for _, row in frame.iterrows():
            if not bool(row["u"]):
                continue
            values = {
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
            out.append((values, f"{model_name} {row['idx']}", row["gen"]))
    return out


def _records(net, found: list, name: str) -> tuple[MachineRecord, ...]:  # noqa: ANN001
    """Machine records in ANDES order, each unit numbered like its generator among its bus's."""
    by_name = {str(net.gen.at[i, "name"]): ("gen", int(i)) for i in net.gen.index}
    position: dict[tuple[str, int], tuple[int, int]] = {}
    units: dict[int, int] = {}
    for element in generator_elements(net):
        units[element.bus] = units.get(element.bus, 0) + 1
        position[(element.table, element.index)] = (element.bus, units[element.bus])
    rows = []
    for values, where, gen in found:
        element = by_name.get(str(gen))
        if element is None or element not in position:
            raise InputError(f"case {name!r}: {where} is linked to static generator {gen}, "
                             "which is not in service in the power flow")
        bus, unit = position[element]
        rows.append((bus, unit, values, where))
    return tuple(
        validate_record(MachineRecord, {"machine": k + 1, "bus": bus, "unit": unit, **values},
                        where)
        for k, (bus, unit, values, where) in enumerate(rows)
    )


def _load_net(system, path: Path):  # noqa: ANN001, ANN202 - andes.System, pandapowerNet
    from andes.interop.pandapower import to_pandapower

    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            net = to_pandapower(system, verify=False)
    except Exception as error:
        raise InputError(f"ANDES could not convert {path.name} to pandapower: {error}") from error
    net.bus["name"] = [str(i) for i in system.Bus.idx.v]
    return net


def from_andes(
    case_file: str | Path,
    addfile: str | Path | None = None,
    name: str | None = None,
    ibr_as: str | None = None,
    machine_defaults: str | None = None,
) -> Case:
    """Build a case from a file ANDES reads, taking the machines from GENCLS/GENROU.

    Several machines on one bus become units 1, 2, ... of that bus (each behind its own x'_d).

    Parameters
    ----------
    case_file : path
        ANDES xlsx or json, or a PSS/E raw file.
    addfile : path, optional
        The PSS/E dyr file that goes with a raw file.
    name : str, optional
        Case name; the file's stem when omitted.
    ibr_as : {"load", "skip"}, optional
        What to make of static generators without a GENCLS/GENROU (inverter-based PVD1, REGCA1,
        ... units): constant-power injections or dropped (:func:`toolkit.importers.units.
        apply_ibr`); None refuses them.
    machine_defaults : {"typical"}, optional
        For a case without any GENCLS/GENROU (a power flow only): typical classical data by
        rating on every generator (:mod:`toolkit.importers.generic_machines`).

    Raises
    ------
    InputError
        One sentence for any file ANDES cannot read or the case cannot be built from.
    """
    from toolkit.importers.generic_machines import check_machine_defaults

    check_machine_defaults(machine_defaults)
    from toolkit.importers.andes_events import andes_scenarios

    path = Path(case_file)
    case_name = name or path.stem
    system = _load_system(path, Path(addfile) if addfile else None)
    net = _load_net(system, path)
    found = _machines(system)
    f_hz = float(system.config.freq)
    if not found:
        if machine_defaults != "typical":
            raise InputError(
                f"the ANDES case {path.name} has no GENCLS or GENROU machines (import it with "
                "machine_defaults='typical' for typical classical data)"
            )
        from toolkit.importers.generic_machines import generic_case

        return replace(generic_case(net, case_name, damping_pu=1.0, warn=True),
                       description=f"ANDES case {path.name} with typical classical machine data",
                       f_hz=f_hz, scenarios=andes_scenarios(system, net))
    by_name = {str(net.gen.at[i, "name"]): ("gen", int(i)) for i in net.gen.index}
    kinds = {by_name[str(g)]: k for g, k in _static_gen_kinds(system).items() if str(g) in by_name}
    elements = {by_name[str(gen)] for _, _, gen in found if str(gen) in by_name}
    net, notes = apply_ibr(net, elements, (), ibr_as, case_name, kinds)
    machines = _records(net, found, case_name)
    from toolkit.importers.andes_dynamics import attach_andes_dynamics  # GENROU/EXDC2/TGOV1

    return attach_andes_dynamics(Case(
        name=case_name,
        description=f"ANDES case {path.name}",
        net=net,
        machines=machines,
        damping_pu=tuple(m.D_pu or 0.0 for m in machines),
        damping_note=ANDES_DAMPING_NOTE,
        f_hz=f_hz,
        notes=notes,
        scenarios=andes_scenarios(system, net),
    ), system)
