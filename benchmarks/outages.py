"""Benchmark: every single-branch outage's reduced network, rank-2 update against full reduction.

Run ``python benchmarks/outages.py [--cases ne39,ne39x20,ne39x100,case2869pegase]
[--sample 20]``. For each case it times, in the same process: the enumeration of the outages
with their islanding test (:func:`~toolkit.network.outages.branch_outages`), the build of an
:class:`~toolkit.network.outages.OutageReduction` (one LU, the bridges), the rank-2 update of
*every* non-islanding outage (:meth:`~toolkit.network.outages.OutageReduction.reduced_many`),
and the full reduction (:func:`~toolkit.network.reduction.kron_reduce`, the path the bounds use)
of a sample of evenly spaced outages, with the largest relative difference between the two
(``max |dY| / max |Y|``) on that sample. It prints the time per outage of each path, their
ratio, and the time of the whole N-1 sweep of reduced networks by each (the full one projected
from its sample), and the goal: the reduced networks of every outage of case2869pegase well
within the 10 minutes of an N-1 certificate sweep on 2 cores.

On a shared 2-core machine, run it with ``OPENBLAS_NUM_THREADS=1``: the per-outage products are
small, and a multi-threaded BLAS competing for the cores slows both paths several-fold.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).parent.resolve()]

import numpy as np

DEFAULT_CASES = "ne39,ne39x20,ne39x100,case2869pegase"


def _operating_point(name: str):  # noqa: ANN202 - OperatingPoint
    from toolkit.network import operating_point

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if name.startswith("case"):
            from toolkit.importers.generic_machines import load_pandapower_case

            case = load_pandapower_case(name, warn=False)
        else:
            from toolkit.cases import load_case

            case = load_case(name)
        return operating_point(case)


def measure(name: str, sample: int = 20) -> dict:
    """Seconds of each step for one case, and the largest relative difference on the sample."""
    from toolkit.network.outages import OutageReduction, branch_outages

    op = _operating_point(name)
    pf = op.power_flow
    wall = time.perf_counter()
    outages = branch_outages(pf, op.case.buses)
    enumerate_s = time.perf_counter() - wall
    wall = time.perf_counter()
    fast = OutageReduction(op)
    build_s = time.perf_counter() - wall
    connected = [o for o in fast.outages if not o.islands]
    wall = time.perf_counter()
    count = sum(1 for _ in fast.reduced_many(connected))
    update_s = time.perf_counter() - wall
    picks = [connected[i] for i in
             np.unique(np.linspace(0, len(connected) - 1, min(sample, len(connected))).astype(int))]
    full_s, worst = 0.0, 0.0
    for outage in picks:
        wall = time.perf_counter()
        full = fast.full(outage)
        full_s += time.perf_counter() - wall
        worst = max(worst, float(np.max(np.abs(fast.reduced(outage) - full))
                                 / np.max(np.abs(full))))
    per_full = full_s / len(picks)
    per_fast = update_s / count
    return {
        "case": name, "buses": pf.bus_table.shape[0], "branches": pf.branch_table.shape[0],
        "machines": len(op.case.buses), "outages": len(outages),
        "islanding": sum(o.islands for o in outages), "enumerate": enumerate_s,
        "build": build_s, "per_full": per_full, "per_fast": per_fast, "sample": len(picks),
        "worst": worst, "fallbacks": fast.fallbacks,
        "sweep_fast": build_s + update_s, "sweep_full": enumerate_s + per_full * count,
        "symmetric": fast.symmetric,
    }


def main() -> None:
    """Print the table and the goal."""
    from rich.console import Console
    from rich.table import Table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default=DEFAULT_CASES)
    parser.add_argument("--sample", type=int, default=20)
    args = parser.parse_args()
    rows = [measure(name, args.sample) for name in args.cases.split(",") if name]
    table = Table(title="N-1 reduced networks: rank-2 update of the base reduction against a "
                        "full reduction per outage")
    for column in ("case", "buses", "branches", "machines", "outages", "islanding",
                   "enumerate s", "build s", "full ms/outage", "update ms/outage", "speed-up",
                   "max rel diff", "N-1 update s", "N-1 full s (proj.)"):
        table.add_column(column, justify="right")
    for r in rows:
        table.add_row(
            r["case"], str(r["buses"]), str(r["branches"]), str(r["machines"]),
            str(r["outages"]), str(r["islanding"]), f"{r['enumerate']:.2f}",
            f"{r['build']:.2f}", f"{1e3 * r['per_full']:.1f} ({r['sample']})",
            f"{1e3 * r['per_fast']:.2f}", f"{r['per_full'] / r['per_fast']:.0f}x",
            f"{r['worst']:.1e}", f"{r['sweep_fast']:.1f}", f"{r['sweep_full']:.0f}",
        )
    Console(width=250).print(table)
    print("build includes the enumeration; N-1 update = build + every non-islanding outage's "
          "update; N-1 full = enumeration + full reductions projected from the sample")
    for r in rows:
        if r["fallbacks"]:
            print(f"{r['case']}: {r['fallbacks']} outage(s) fell back to the full reduction")
    for r in rows:
        if r["case"] == "case2869pegase":
            ok = r["sweep_fast"] <= 60.0 and r["worst"] < 1e-10
            print(f"goal case2869pegase: reduced networks of all {r['outages']} outages in "
                  f"{r['sweep_fast']:.1f} s (<= 60 s of the 10-minute N-1 budget, "
                  f"max rel diff < 1e-10): {'met' if ok else 'MISSED'}")


if __name__ == "__main__":
    main()
