"""Benchmark: linearisation and eigen-analysis of ne39 against ANDES EIG on the same case.

Run ``python benchmarks/eig.py``. Both peers start from a solved power flow of the same data
(ANDES's system is built from grac's case by ``toolkit.simulation.andes_bridge``); grac's time
includes the exact casadi Jacobians, the state-space reduction and the modal analysis with
participation factors; ANDES's time is ``PFlow.run`` + ``EIG.run``. The largest eigenvalue
difference is printed too.
"""

from __future__ import annotations

import statistics
import sys
import time
import warnings
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).parent.resolve()]

import numpy as np
from rich.console import Console
from rich.table import Table

from toolkit.benchmarking import median_time
from toolkit.cases import Scenario, load_case
from toolkit.linear import linearise
from toolkit.network import operating_point


def main() -> None:
    """Time both and print the table."""
    warnings.simplefilter("ignore")
    op = operating_point(load_case("ne39"))
    rows = []
    t_grac, analysis = median_time(lambda: linearise(op, "none").modes())
    rows.append(("grac classical, no control: linearise + modes", t_grac))
    t_two, _ = median_time(lambda: linearise(op, "none", model="two-axis").modes())
    rows.append(("grac two-axis + DC1, no control: linearise + modes", t_two))
    t_ctl, _ = median_time(lambda: linearise(op, "adaptive").modes())
    rows.append(("grac classical, adaptive: linearise + modes", t_ctl))
    try:
        from toolkit.simulation.andes_bridge import andes_system
    except ImportError:  # pragma: no cover - the andes extra is missing
        andes_system = None
    difference = None
    if andes_system is not None:
        builds, runs, mu = [], [], None
        for _ in range(3):  # a fresh system each time: a solved ANDES system is not re-run
            start = time.perf_counter()
            system = andes_system(op, Scenario("none", "", ()))
            builds.append(time.perf_counter() - start)
            start = time.perf_counter()
            system.PFlow.run()
            system.EIG.run()
            runs.append(time.perf_counter() - start)
            mu = np.asarray(system.EIG.mu)
        t_build, t_andes = statistics.median(builds), statistics.median(runs)
        rows.append(("ANDES: build the system from the case", t_build))
        rows.append(("ANDES GENCLS: PFlow + EIG (peer)", t_andes))
        ours = analysis.eigenvalues
        difference = max(float(np.min(np.abs(ours - v))) for v in mu)
        assert mu.size == ours.size, (mu.size, ours.size)
    table = Table(title="ne39 eigen-analysis (median of 5 runs; ANDES of 3 fresh systems)")
    table.add_column("step")
    table.add_column("time (ms)", justify="right")
    table.add_column("ratio to grac classical", justify="right")
    for name, seconds in rows:
        table.add_row(name, f"{seconds * 1e3:.2f}", f"{seconds / t_grac:.2f}")
    console = Console()
    console.print(table)
    if difference is not None:
        console.print(f"largest |eigenvalue difference| grac vs ANDES: {difference:.2e} 1/s")


if __name__ == "__main__":
    main()
