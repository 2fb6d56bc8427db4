"""Benchmark: regional bounds of every machine at scale, window partition against the SDP.

Run ``python benchmarks/scale_bounds.py [--sizes 10,50,200,1000] [--sdp-sizes 10,20]``. For each
size of the replicated NE39 family (``ne39xK``, N = 10 K machines) it times the regional bounds
C_i(Theta = 30 deg) of all machines by the window partition, *including* the exact verification
of every bound by the trusted base, and, at the small sizes, the SDP relaxation with its exact
verification, in the same process; it prints times, the SDP/window ratio, the largest gap
between each bound and its feasible state, the fitted exponent of time against N, and the goals
of issue 11 (N = 200 within 30 s, N = 1000 within 10 minutes, NE39 within 0.5 s).

Functions for ``benchmarks/scale.py``: :func:`measure_window`, :func:`measure_sdp`.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).parent.resolve()]

import numpy as np

THETA_DEG = 30.0


def _problem(size: int):  # noqa: ANN202 - BoundProblem
    from toolkit.bounds.problem import bound_problem
    from toolkit.cases import load_case
    from toolkit.network import operating_point

    name = "ne39" if size == 10 else f"ne39x{size // 10}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return bound_problem(operating_point(load_case(name)))


def measure_window(size: int, theta_deg: float = THETA_DEG) -> dict:
    """Seconds (wall, CPU) for all machines' window bounds with exact verification, and the gap.

    Median of 3 runs after a warm-up for N <= 50, one run above (imports excluded).
    """
    from toolkit.bounds.window import window_bounds

    problem = _problem(size)
    runs = 3 if size <= 50 else 1
    if runs > 1:
        window_bounds(problem, theta_deg)  # warm-up: imports, first calls
    timings = []
    for _ in range(runs):
        wall, cpu = time.perf_counter(), time.process_time()
        results = window_bounds(problem, theta_deg)
        timings.append((time.perf_counter() - wall, time.process_time() - cpu))
    wall, cpu = sorted(timings)[len(timings) // 2]
    verified = all(r.upper is not None for r in results)
    gap = max(max(float(r.upper) - r.upper_value, r.lower_value - float(r.lower))
              for r in results)
    return {"N": size, "seconds": wall, "cpu": cpu, "verified": verified, "gap": gap,
            "intervals": max(r.intervals for r in results)}


def measure_sdp(size: int, theta_deg: float = THETA_DEG) -> dict:
    """Seconds for all machines' SDP bounds with exact verification, and the gap."""
    from toolkit.bounds.regional import regional_bounds

    problem = _problem(size)
    wall = time.perf_counter()
    results = regional_bounds(problem, theta_deg)
    wall = time.perf_counter() - wall
    return {"N": size, "seconds": wall, "verified": all(r.verified for r in results),
            "gap": max(r.gap for r in results if r.gap is not None)}


def _exponent(rows: list[dict]) -> float:
    if len(rows) < 2:
        return math.nan
    n = np.log([r["N"] for r in rows])
    t = np.log([r["seconds"] for r in rows])
    return float(np.polyfit(n, t, 1)[0])


def main() -> None:
    """Print the table and the goals."""
    from rich.console import Console
    from rich.table import Table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="10,50,200,1000")
    parser.add_argument("--sdp-sizes", default="10,20")
    args = parser.parse_args()
    sizes = [int(v) for v in args.sizes.split(",") if v]
    window = [measure_window(n) for n in sizes]
    sdp = [measure_sdp(n) for n in (int(v) for v in args.sdp_sizes.split(",") if v)]
    table = Table(title=f"regional C_i of every machine, Theta = {THETA_DEG:g} deg, exactly "
                        "verified")
    for column in ("N", "method", "seconds", "CPU s", "max gap (pu)", "intervals",
                   "SDP / window"):
        table.add_column(column, justify="right")
    by_n = {r["N"]: r for r in window}
    for r in window:
        table.add_row(str(r["N"]), "window", f"{r['seconds']:.2f}", f"{r['cpu']:.2f}",
                      f"{r['gap']:.1e}", str(r["intervals"]), "")
    for r in sdp:
        ratio = r["seconds"] / by_n[r["N"]]["seconds"] if r["N"] in by_n else math.nan
        table.add_row(str(r["N"]), "SDP", f"{r['seconds']:.2f}", "", f"{r['gap']:.1e}", "",
                      f"{ratio:.1f}x" if math.isfinite(ratio) else "")
    Console().print(table)
    print(f"window: time grows as N^{_exponent(window):.2f}; SDP: N^{_exponent(sdp):.2f}")
    goals = [(10, 0.5), (200, 30.0), (1000, 600.0)]
    for n, limit in goals:
        if n in by_n:
            r = by_n[n]
            ok = r["seconds"] <= limit and r["verified"]
            print(f"goal N = {n}: {r['seconds']:.2f} s (<= {limit:g} s, verified): "
                  f"{'met' if ok else 'MISSED'}")


if __name__ == "__main__":
    main()
