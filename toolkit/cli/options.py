"""Typer options shared by the commands that take a case."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

CaseArgument = Annotated[
    str,
    typer.Argument(
        help="A built-in case (see `grac cases`), a MATPOWER .m/.mat file (with --machines) or a "
        "case ANDES reads (.xlsx, .json, .raw with --dyr).",
        metavar="CASE",
    ),
]
DampingOption = Annotated[
    float | None,
    typer.Option("--damping", help="D in pu on each machine's own base, for every machine."),
]
MachinesOption = Annotated[
    Path | None,
    typer.Option("--machines", help="Machine-data CSV for a MATPOWER case file."),
]
DyrOption = Annotated[
    Path | None, typer.Option("--dyr", help="PSS/E dyr file that goes with a .raw case.")
]
JsonOption = Annotated[bool, typer.Option("--json", help="Print JSON on stdout.")]
