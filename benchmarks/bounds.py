"""Benchmark: regional bounds of all ne39 machines, and gain regions of 1000 machines.

Run ``python benchmarks/bounds.py``. Each part is timed in the same process (median of
``REPEATS`` runs after a warm-up) and set beside a naive formulation:

1. ne39 regional bounds (Theta = 30 degrees, max and min of ``P_ei`` for all ten machines,
   exact verification and feasible lower bounds included): one parametrised (DPP) cvxpy problem
   built once and re-solved, against a cvxpy problem rebuilt from scratch for every SDP
   (no verification, no lower bound: the naive time is a lower bound on a naive pipeline).
2. Gain regions and certified V_1 dissipation rates for 1000 random machine parameter sets:
   vectorised closed forms and exact certificates, against the SDP (bisection on LMI feasibility)
   for a sample of machines, extrapolated to 1000.

Targets: part 1 under 1 s in total, part 2 under 1 s. Tests never assert on wall time.
"""

from __future__ import annotations

import math
import statistics
import time
import warnings

import numpy as np
from rich.console import Console
from rich.table import Table

from toolkit.benchmarking import median_time
from toolkit.bounds.formulation import quadratic_model
from toolkit.bounds.problem import bound_problem
from toolkit.bounds.regional import RegionalSolver, naive_side
from toolkit.cases import load_case
from toolkit.gains.decay import certify_decay, optimal_decay, optimal_decay_sdp
from toolkit.gains.region import k2_infimum
from toolkit.network import operating_point

REPEATS = 5
THETA_DEG = 30.0
MACHINES = 1000
SDP_SAMPLE = 10


def regional_parts(problem) -> dict[str, float]:  # noqa: ANN001
    """Time formulation, solve, verification and lower bounds of one full regional run."""
    start = time.perf_counter()
    model = quadratic_model(problem, math.radians(THETA_DEG))
    solver = RegionalSolver(model)
    formulation = time.perf_counter() - start
    solve = verify = lower = 0.0
    verified = True
    for i in problem.controlled:
        r = solver.node(int(i))
        verified &= r.verified
        for side in (r.upper, r.lower):
            solve += side.timings["solve"]
            verify += side.timings["verify"]
            lower += side.timings["lower"]
    total = time.perf_counter() - start
    return {"formulation": formulation, "solve": solve, "verify": verify, "lower": lower,
            "total": total, "verified": float(verified)}


def main() -> None:
    """Time both parts and print the table."""
    warnings.simplefilter("ignore")
    console = Console()
    problem = bound_problem(operating_point(load_case("ne39")))
    model = quadratic_model(problem, math.radians(THETA_DEG))

    runs = [regional_parts(problem) for _ in range(REPEATS + 1)][1:]
    part1 = {k: statistics.median(r[k] for r in runs) for k in runs[0]}

    def naive() -> list[float]:
        return [naive_side(model, int(i), side) for i in problem.controlled
                for side in ("max", "min")]

    naive_time, naive_values = median_time(naive, repeats=2)
    ours = RegionalSolver(model)
    ours_values = [ours.solve_float(s * model.power_form(int(i)))[3] * s
                   for i in problem.controlled for s in (1.0, -1.0)]
    agree = max(abs(a - b) for a, b in zip(naive_values, ours_values, strict=True))

    rng = np.random.default_rng(0)
    M = rng.uniform(0.01, 1.0, MACHINES)
    D = M / rng.uniform(2.0, 50.0, MACHINES)
    d_lo, d_hi = -0.5 * D, 0.5 * D
    k_max = rng.uniform(0.5, 20.0, MACHINES)

    def gains() -> tuple:
        boundary = k2_infimum(k_max, M, D, d_lo, d_hi)
        opt = optimal_decay(M, D, d_lo, d_hi, k_max, k_max)
        return boundary, opt

    gains_time, (_, opt) = median_time(gains, REPEATS)

    def certify() -> bool:
        return all(certify_decay(float(opt.alpha[k]), float(opt.k1[k]), float(opt.k2[k]),
                                 float(M[k]), float(D[k]), float(d_lo[k]), float(d_hi[k]))[0]
                   for k in range(MACHINES))

    certify_time, certified = median_time(certify, repeats=2)
    start = time.perf_counter()
    sdp = [optimal_decay_sdp(float(M[k]), float(D[k]), float(d_lo[k]), float(d_hi[k]),
                             float(k_max[k]), float(k_max[k])) for k in range(SDP_SAMPLE)]
    sdp_time = (time.perf_counter() - start) * MACHINES / SDP_SAMPLE
    rel = max(abs(opt.alpha[k] - sdp[k][0]) / sdp[k][0] for k in range(SDP_SAMPLE))

    table = Table(title="grac bounds and gains benchmark (median wall time)")
    for column in ("part", "step", "grac (s)", "naive (s)", "ratio"):
        table.add_column(column, justify="right")
    for step in ("formulation", "solve", "verify", "lower"):
        table.add_row("ne39 regional", step, f"{part1[step]:.3f}", "", "")
    table.add_row("ne39 regional", "total (20 SDPs)", f"{part1['total']:.3f}",
                  f"{naive_time:.3f}", f"{naive_time / part1['total']:.1f}x")
    table.add_row(f"{MACHINES} machines", "regions + rate-optimal gains", f"{gains_time:.3f}",
                  "", "")
    table.add_row(f"{MACHINES} machines", "exact certificates", f"{certify_time:.3f}", "", "")
    total2 = gains_time + certify_time
    table.add_row(f"{MACHINES} machines", "total", f"{total2:.3f}", f"{sdp_time:.1f}",
                  f"{sdp_time / total2:.0f}x")
    console.print(table)
    console.print(f"ne39 regional: every bound verified: {bool(part1['verified'])}; naive and "
                  f"DPP bounds agree to {agree:.1e} pu; target < 1 s: "
                  f"{'met' if part1['total'] < 1 else 'MISSED'} ({part1['total']:.3f} s)")
    console.print(f"{MACHINES} machines: all certified: {certified}; grid vs SDP optimum "
                  f"(sample of {SDP_SAMPLE}) max relative difference {rel:.1e}; SDP time "
                  f"extrapolated from {SDP_SAMPLE} machines; target < 1 s: "
                  f"{'met' if total2 < 1 else 'MISSED'} ({total2:.3f} s)")


if __name__ == "__main__":
    main()
