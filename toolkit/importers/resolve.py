"""Resolve a case given on the command line: a built-in name or a file path."""

from __future__ import annotations

from pathlib import Path

from toolkit.cases.builtin import BUILTIN_CASES, load_case
from toolkit.cases.case import Case
from toolkit.errors import InputError

MATPOWER_SUFFIXES = {".m", ".mat"}
ANDES_SUFFIXES = {".xlsx", ".json", ".raw"}
PANDAPOWER_PREFIX = "pandapower:"
"""``pandapower:NAME``: a network of ``pandapower.networks`` with generic machine data."""


def resolve_case(
    spec: str,
    machines: str | Path | None = None,
    damping: float | None = None,
    addfile: str | Path | None = None,
) -> Case:
    """A built-in case by name, a MATPOWER file (with ``machines``) or an ANDES-readable file.

    Parameters
    ----------
    spec : str
        ``ne39``, ``wscc9``, ``smib``, ``ne39xK`` (K copies of ne39), ``pandapower:NAME`` (a
        network of ``pandapower.networks`` such as ``case2869pegase``, with generic machine data:
        :func:`toolkit.importers.generic_machines.load_pandapower_case`), or a path to a
        ``.m``/``.mat`` MATPOWER file or an
        ``.xlsx``/``.json``/``.raw`` ANDES case.
    machines : path, optional
        Machine-data CSV, required for a MATPOWER file.
    damping : float, optional
        D in pu on each machine's own base, for every machine.
    addfile : path, optional
        The dyr file of a PSS/E raw case.
    """
    if spec in BUILTIN_CASES or (spec.startswith("ne39x") and spec[5:].isdigit()):
        return load_case(spec, damping=damping)
    if spec.startswith(PANDAPOWER_PREFIX):
        from toolkit.importers.generic_machines import load_pandapower_case

        name = spec[len(PANDAPOWER_PREFIX):]
        case = load_pandapower_case(name) if damping is None else \
            load_pandapower_case(name, damping_pu=damping)
        return case
    path = Path(spec)
    suffix = path.suffix.lower()
    if suffix in MATPOWER_SUFFIXES:
        if machines is None:
            raise InputError(
                f"the MATPOWER case {path} needs machine data: give --machines FILE.csv"
            )
        from toolkit.importers.matpower import from_matpower

        return from_matpower(path, machines).with_damping(damping)
    if suffix in ANDES_SUFFIXES:
        from toolkit.importers.andes_case import from_andes

        return from_andes(path, addfile=addfile).with_damping(damping)
    known = ", ".join(sorted(BUILTIN_CASES))
    raise InputError(
        f"unknown case {spec!r}: give a built-in name ({known}), pandapower:NAME or a "
        "MATPOWER/ANDES case file"
    )
