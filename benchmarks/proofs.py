"""Time each symbolic obligation of ``grac proofs`` and the total (target: under 10 s).

Run: ``python benchmarks/proofs.py``. Not a test: tests never assert on wall time.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

# this file is named like the ``proofs`` package: keep its directory off the import path
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from rich.console import Console  # noqa: E402
from rich.table import Table  # noqa: E402

from toolkit.symbolic.runner import run_all  # noqa: E402


def main() -> None:
    start = time.perf_counter()
    results = run_all()
    total = time.perf_counter() - start
    table = Table(title="grac proofs: time per obligation")
    for col in ("obligation", "paper", "status", "time (s)"):
        table.add_column(col)
    for r in results:
        table.add_row(r.id, r.paper_ref, str(r.status), f"{r.seconds:.3f}")
    table.add_row("total", "", "", f"{total:.3f}")
    Console().print(table)


if __name__ == "__main__":
    main()
