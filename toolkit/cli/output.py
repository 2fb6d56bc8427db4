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


def use_file_backend() -> None:
    """Draw figures with matplotlib's Agg backend: the CLI writes image files, never windows.

    Only the command line chooses a backend; the library's plotting functions use whichever
    backend is active (a notebook's inline one, say). Call it before importing a plotting module.
    """
    import matplotlib

    matplotlib.use("Agg")


def print_table(title: str, columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """Print a rich table with the given column names; floats with 6 significant digits."""
    table = Table(title=title)
    for column in columns:
        table.add_column(column, justify="right")
    for row in rows:
        table.add_row(*(f"{v:.6g}" if isinstance(v, float) else str(v) for v in row))
    stdout.print(table)
