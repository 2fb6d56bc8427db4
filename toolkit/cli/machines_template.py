"""``grac machines-template CASE.m``: the machine CSV a MATPOWER case needs, typical values filled.

One row per in-service generator bus (the format of ``ne39_machines.csv``, which ``--machines``
reads), with the typical classical data of :mod:`toolkit.importers.generic_machines` by unit
rating and a last column ``source`` saying ``typical`` on every row: edit the values you know
and keep or drop the column (the reader ignores a ``source`` column).
"""

from __future__ import annotations

from typing import Annotated

import typer

TEMPLATE_COLUMNS = ("machine", "bus", "mva_base", "H_s", "ra_pu", "xdp_pu", "D_pu", "source")
"""The columns of the template, in order."""


def template_rows(case: str) -> list[dict]:
    """The template's rows for a MATPOWER file or pandapower json (one per generator bus).

    Raises
    ------
    InputError
        One sentence for an unreadable file or a case of another kind.
    """
    import warnings
    from pathlib import Path

    from toolkit.errors import InputError
    from toolkit.importers.generic_machines import TYPICAL_DAMPING_PU, generic_machine_records
    from toolkit.importers.resolve import ANDES_PREFIX, andes_case_path

    path = andes_case_path(case[len(ANDES_PREFIX):]) if case.startswith(ANDES_PREFIX) else \
        Path(case)
    if path.suffix.lower() in (".m", ".mat"):
        from toolkit.importers.matpower import matpower_net

        net = matpower_net(path)
    elif path.suffix.lower() == ".json" and path.is_file():
        import pandapower as pp

        from toolkit.importers.resolve import is_pandapower_json

        if not is_pandapower_json(path):
            raise InputError(f"{path.name} is not a pandapower net (an ANDES json carries its "
                             "own machine data)")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            net = pp.from_json(str(path))
    else:
        raise InputError(f"a machine template is made for a MATPOWER .m/.mat file or a pandapower "
                         f".json net (got {case!r})")
    records = generic_machine_records(net, warn=False)
    return [{"machine": m.machine, "bus": m.bus, "mva_base": f"{m.mva_base:.12g}",
             "H_s": f"{m.H_s:g}", "ra_pu": f"{m.ra_pu:g}", "xdp_pu": f"{m.xdp_pu:g}",
             "D_pu": f"{TYPICAL_DAMPING_PU:g}", "source": "typical"} for m in records]


def machines_template(
    case: Annotated[str, typer.Argument(
        help="A MATPOWER .m/.mat file or a pandapower .json net (or andes:PATH to one that "
        "ANDES ships, such as andes:matpower/case118.m).", metavar="CASE")],
) -> None:
    """Print the machine CSV a MATPOWER case needs, typical values filled in and marked.

    One row per generator bus: H (s), ra and x'd (pu) on the machine base mva_base (MVA) from
    the unit's rating (Kundur's typical ranges, toolkit.importers.generic_machines), D = 1 pu;
    the source column says "typical" on every row. Redirect it to a file, edit what you know and
    give it to --machines.
    """
    import csv
    import sys

    rows = template_rows(case)
    writer = csv.DictWriter(sys.stdout, fieldnames=TEMPLATE_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
