"""Resolve a case given by name or path: a built-in case, a library case or a case file."""

from __future__ import annotations

from pathlib import Path

from toolkit.cases.builtin import BUILTIN_CASES, load_case
from toolkit.cases.case import Case
from toolkit.errors import InputError

MATPOWER_SUFFIXES = {".m", ".mat"}
ANDES_SUFFIXES = {".xlsx", ".json", ".raw"}
PANDAPOWER_PREFIX = "pandapower:"
"""``pandapower:NAME``: a network of ``pandapower.networks`` with generic machine data."""
ANDES_PREFIX = "andes:"
"""``andes:PATH``: a case shipped with ANDES, PATH relative to its cases folder
(``andes:kundur/kundur_full.xlsx``, as ``andes.get_case`` takes it)."""


def is_pandapower_json(path: Path) -> bool:
    """Whether a ``.json`` file is a saved pandapower net (by content, not by name).

    pandapower's ``to_json`` writes the class ``pandapowerNet`` near the top of the file; an
    ANDES json is a mapping of model names (``Bus``, ``PQ``, ...) to tables.
    """
    try:
        with path.open("r", encoding="utf-8", errors="replace") as handle:
            head = handle.read(4096)
    except OSError as error:
        raise InputError(f"cannot read {path}: {error.strerror}") from error
    return "pandapowerNet" in head


def andes_case_path(relative: str) -> Path:
    """The file of a case shipped with ANDES, ``relative`` to its cases folder.

    Raises
    ------
    InputError
        Without the andes extra, or for a file ANDES does not ship.
    """
    try:
        import andes
    except ImportError as error:
        raise InputError(
            "cases from ANDES need the andes extra: pip install 'grac[andes]'"
        ) from error
    path = Path(andes.get_case(relative, check=False))
    if not path.is_file():
        folder = Path(andes.get_case(".", check=False)).resolve()
        raise InputError(f"ANDES ships no case {relative!r} (the cases are under {folder})")
    return path


def _pandapower_json(
    path: Path, machines: str | Path | None, ibr_as: str | None, machine_defaults: str | None
) -> Case:
    import warnings

    import pandapower as pp

    from toolkit.importers.pandapower_net import from_pandapower

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            net = pp.from_json(str(path))
    except Exception as error:  # pandapower raises many kinds for a malformed file
        first = str(error).strip().splitlines()[0] if str(error).strip() else \
            type(error).__name__
        raise InputError(f"pandapower cannot read {path.name}: {first}") from error
    if machines is None and machine_defaults is None:
        raise InputError(f"the pandapower net {path.name} needs machine data: a machine-data "
                         "CSV, or typical machine defaults")
    return from_pandapower(net, machines, name=path.stem, ibr_as=ibr_as,
                           machine_defaults=machine_defaults,
                           description=f"pandapower net {path.name}")


def resolve_case(
    spec: str,
    machines: str | Path | None = None,
    damping: float | None = None,
    addfile: str | Path | None = None,
    ibr_as: str | None = None,
    machine_defaults: str | None = None,
) -> Case:
    """A case by name or path.

    Parameters
    ----------
    spec : str
        ``ne39``, ``wscc9``, ``smib``, ``ne39xK`` (K copies of ne39); ``pandapower:NAME`` (a
        network of ``pandapower.networks`` such as ``case118``, with generic machine data:
        :func:`toolkit.importers.generic_machines.load_pandapower_case`); ``andes:PATH`` (a case
        ANDES ships, ``andes:kundur/kundur_full.xlsx``; a raw file there takes the dyr file of
        the same stem when ``addfile`` is omitted and one exists); or a path: a ``.m``/``.mat``
        MATPOWER file, a ``.json`` pandapower net (told from an ANDES json by its content), or an
        ``.xlsx``/``.json``/``.raw`` ANDES case.
    machines : path, optional
        Machine-data CSV, for a MATPOWER file or a pandapower net.
    damping : float, optional
        D in pu on each machine's own base, for every machine.
    addfile : path, optional
        The dyr file of a PSS/E raw case.
    ibr_as : {"load", "skip"}, optional
        Generators without synchronous-machine data (inverter-based units) as constant-power
        injections, or dropped (:func:`toolkit.importers.units.apply_ibr`); None refuses them.
    machine_defaults : {"typical"}, optional
        Typical classical data by rating for generators without machine data
        (:mod:`toolkit.importers.generic_machines`, with a warning listing them).

    Raises
    ------
    InputError
        One sentence for an unknown name, a missing or unreadable file, or unusable data.
    """
    from toolkit.importers.generic_machines import check_machine_defaults

    check_machine_defaults(machine_defaults)
    if spec in BUILTIN_CASES or (spec.startswith("ne39x") and spec[5:].isdigit()):
        return load_case(spec, damping=damping)
    if spec.startswith(PANDAPOWER_PREFIX):
        from toolkit.importers.generic_machines import load_pandapower_case

        name = spec[len(PANDAPOWER_PREFIX):]
        case = load_pandapower_case(name) if damping is None else \
            load_pandapower_case(name, damping_pu=damping)
        return case
    if spec.startswith(ANDES_PREFIX):
        path = andes_case_path(spec[len(ANDES_PREFIX):])
        if addfile is None and path.suffix.lower() == ".raw":
            same_stem = path.with_suffix(".dyr")
            addfile = same_stem if same_stem.is_file() else None
    else:
        path = Path(spec)
    suffix = path.suffix.lower()
    if suffix in MATPOWER_SUFFIXES:
        from toolkit.importers.matpower import from_matpower

        if machines is None and machine_defaults is None:
            raise InputError(f"the MATPOWER case {path} needs machine data: a machine-data CSV, "
                             "or typical machine defaults")
        return from_matpower(path, machines, ibr_as=ibr_as,
                             machine_defaults=machine_defaults).with_damping(damping)
    if suffix == ".json" and path.is_file() and is_pandapower_json(path):
        return _pandapower_json(path, machines, ibr_as, machine_defaults).with_damping(damping)
    if suffix in ANDES_SUFFIXES:
        from toolkit.importers.andes_case import from_andes

        return from_andes(path, addfile=addfile, ibr_as=ibr_as,
                          machine_defaults=machine_defaults).with_damping(damping)
    known = ", ".join(sorted(BUILTIN_CASES))
    raise InputError(
        f"unknown case {spec!r}: give a built-in name ({known}), pandapower:NAME, andes:PATH or "
        "a MATPOWER, pandapower or ANDES case file"
    )
