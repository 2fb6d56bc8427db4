"""Output helpers shared by the CLI commands: JSON on stdout, tables with rich, errors on stderr."""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Sequence
from typing import Any

from rich.console import Console
from rich.table import Table

stdout = Console()
stderr = Console(stderr=True)


def _jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays and non-finite floats into plain JSON values."""
    if hasattr(value, "tolist"):
        return _jsonable(value.tolist())
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def emit_json(data: Any) -> None:
    """Write ``data`` as JSON to stdout (numpy values converted, non-finite floats as null)."""
    sys.stdout.write(json.dumps(_jsonable(data), indent=2) + "\n")


def print_warnings(warnings: Sequence[str]) -> None:
    """Print each warning (one sentence) on stderr as ``warning: ...``, stdout left to the data.

    Used for the plausibility warnings (:mod:`toolkit.network.plausibility`), which the JSON
    output carries too (its ``warnings`` list).
    """
    for warning in warnings:
        stderr.print(f"[yellow]warning:[/yellow] {warning}", highlight=False, soft_wrap=True)


def use_file_backend() -> None:
    """Draw figures with matplotlib's Agg backend: the CLI writes image files, never windows.

    Only the command line chooses a backend; the library's plotting functions use whichever
    backend is active (a notebook's inline one, say). Call it before importing a plotting module.
    """
    import matplotlib

    matplotlib.use("Agg")


def print_table(title: str, columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """Print a rich table with the given column names; floats with 6 significant digits.

    Every row and every cell is printed in full: rich would squeeze a table wider than the
    console into ellipses (``0.…``, a 20-machine admittance matrix on an 80-column terminal),
    so a table that does not fit is printed at its natural width instead (long lines, which a
    terminal wraps and a file keeps).
    """
    table = Table(title=title)
    for column in columns:
        table.add_column(column, justify="right", overflow="fold")
    for row in rows:
        table.add_row(*(f"{v:.6g}" if isinstance(v, float) else str(v) for v in row))
    needed = table_width(table)
    if needed <= stdout.width:
        stdout.print(table)
        return
    wide = Console(file=stdout.file, width=needed, force_terminal=stdout.is_terminal,
                   color_system=stdout.color_system, no_color=stdout.no_color)
    wide.print(table)


def table_width(table: Table) -> int:
    """The width (characters) at which ``table`` prints without squeezing a cell."""
    from rich.measure import Measurement

    options = stdout.options.update(width=1_000_000, max_width=1_000_000)
    return int(Measurement.get(stdout, options, table).maximum)
