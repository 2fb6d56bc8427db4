"""Benchmark: critical clearing times of ne39 line faults, the old method against the engine.

Run ``python benchmarks/clearing.py [--sample 12] [--jit]`` (about two minutes). The contingencies
are the sweep's: a bolted fault at each end of every line at 1 s, cleared by tripping that line
(those that island a machine are skipped), searched for the fault durations up to 1 s to 2 ms
with ``t_end = 10 s``, under no control and the adaptive control (default gains) three times: with
anti-windup and the limits (the default: the engine's fixed 1 ms RK4 steps), the same with the
fixed 1 ms ROS2 steps of ``Simulator`` (``fixed_scheme="ros2"``), and without anti-windup (the
paper's law: the engine's CVODES).

- old: the method :func:`~toolkit.simulation.metrics.critical_clearing_time` had before the
  engine, written out here: a new :class:`~toolkit.simulation.integrate.Simulator` (casadi
  integrators built for the scenario's segments and 0.02 s grid) for every bisection step, run
  over the whole 10 s.
- new: one :class:`~toolkit.simulation.clearing.ClearingTimeSearch` per control, built once
  (its build timed apart) and searched for every contingency.

Both run in this process on an evenly spaced sample of the contingencies, interleaved
contingency by contingency (so that a change of the machine's load hits both alike): the mean
time per search and per simulation run of each, and their ratio. The engines then run the whole
sweep, interleaved contingency by contingency (``sweep ms/search``, the mean over every
contingency; ``runs/search`` its mean number of runs), whose time is compared with the goal:
every contingency under both controls of ``grac sweep`` (none and the default adaptive) within
60 s on 2 cores (so at most 120 s on one). ``--jit`` adds the engines compiled to C (the build,
then the whole sweep). The largest difference of the critical clearing times found by the two
methods on the sample is printed (at most the tolerance).

The cost of anti-windup: a line compares the default adaptive engine (fixed-step RK4 with
anti-windup) with CVODES without anti-windup, another with the ROS2 engine: their time per search
on the interleaved sweep and per run on the sample, the ratios, and in how many contingencies
their critical clearing times are the same (the fixed-step schemes' within one tolerance).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).parent.resolve()]

import numpy as np

from toolkit.cases import load_case
from toolkit.cases.contingency import Contingency
from toolkit.cases.scenario import TripBranch
from toolkit.cli.output import print_table
from toolkit.errors import InputError
from toolkit.model.closed_loop import closed_loop
from toolkit.network import operating_point
from toolkit.simulation.clearing import ClearingTimeSearch
from toolkit.simulation.events import with_clearing_time
from toolkit.simulation.integrate import SimulationFailed, Simulator

T_END, MAX_DURATION, TOL = 10.0, 1.0, 2e-3
GOAL_S, CORES = 60.0, 2
PAPER_LAW = "adaptive, no anti-windup"
ROS2 = "adaptive, ROS2"
CONTROLS = {"none": ("none", {}, "rk4"), "adaptive": ("adaptive", {}, "rk4"),
            ROS2: ("adaptive", {}, "ros2"), PAPER_LAW: ("adaptive", {"anti_windup": False}, "rk4")}
"""Row label -> (control, options of closed_loop, fixed-step scheme): the default adaptive control
has anti-windup (fixed-step engine: RK4, the engine's default, or ROS2 for the row
``adaptive, ROS2``), the paper's law not (CVODES)."""
SWEEP = ("none", "adaptive")
"""The controls of ``grac sweep`` (with their defaults)."""


def line_faults(op) -> list[Contingency]:  # noqa: ANN001 - OperatingPoint
    """A fault at each end of every line at 1 s, cleared at 1.1 s by tripping the line."""
    net = op.case.net
    names = net.bus.name.astype(int).to_numpy()
    circuits: Counter = Counter()
    out = []
    for f, t in zip(net.line.from_bus, net.line.to_bus, strict=True):
        a, b = int(names[f]), int(names[t])
        circuits[(a, b)] += 1
        for bus in (a, b):
            out.append(Contingency(bus, TripBranch(a, b, at=1.1, circuit=circuits[(a, b)]),
                                   fault_at=1.0, clear_at=1.1))
    return out


def old_cct(loop, scenario, fault_at: float, scheme: str = "rk4") -> tuple[float, int]:  # noqa: ANN001
    """The old bisection: a Simulator built and run per step (fixed steps of ``scheme``).
    (Absolute CCT s, runs)."""
    runs = 0

    def stable(clear: float) -> bool:
        nonlocal runs
        runs += 1
        sim = Simulator(loop, with_clearing_time(scenario, clear), t_end=T_END, dt=0.02,
                        fixed_scheme=scheme)
        try:
            traj = sim.run()
        except SimulationFailed:
            return False
        separation = traj.delta.max(axis=1) - traj.delta.min(axis=1)
        return bool(np.all(np.isfinite(traj.delta)) and separation.max() <= math.pi)

    lo, hi = fault_at + TOL / 4, fault_at + MAX_DURATION
    if stable(hi):
        return hi, runs
    if not stable(lo):
        return fault_at, runs
    while hi - lo > TOL:
        mid = 0.5 * (lo + hi)
        if stable(mid):
            lo = mid
        else:
            hi = mid
    return lo, runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sample", type=int, default=12,
                        help="contingencies timed with both methods (evenly spaced)")
    parser.add_argument("--jit", action="store_true", help="also time the engine with jit")
    args = parser.parse_args()
    op = operating_point(load_case("ne39"))
    engines, builds = {}, {}
    for label, (control, options, scheme) in CONTROLS.items():
        start = time.perf_counter()
        engines[label] = ClearingTimeSearch(op, control=control, t_end=T_END,
                                            max_duration=MAX_DURATION, tol=TOL,
                                            fixed_scheme=scheme, **options)
        builds[label] = time.perf_counter() - start
    contingencies = []
    for c in line_faults(op):
        try:
            engines["none"].loop.network_values(c.scenario.post_fault)
        except InputError:  # the trip islands the network
            continue
        contingencies.append(c)
    step = max(1, len(contingencies) // max(1, args.sample))
    sample = contingencies[::step][:args.sample]

    rows, totals, differences, run_ms = [], {}, [], {}
    for label, engine in engines.items():
        control, options, scheme = CONTROLS[label]
        loop = closed_loop(op, control=control, **options)
        old_s, new_s, old_runs, new_runs = [], [], [], []
        for c in sample:
            start = time.perf_counter()
            old, runs = old_cct(loop, c.scenario, c.fault_at, scheme)
            old_s.append(time.perf_counter() - start)
            old_runs.append(runs)
            start = time.perf_counter()
            result = engine.search(c)
            new_s.append(time.perf_counter() - start)
            new_runs.append(result.runs)
            differences.append(abs(result.clear_at_s - old))
        old_ms, new_ms = statistics.mean(old_s) * 1e3, statistics.mean(new_s) * 1e3
        run_ms[label] = sum(new_s) / sum(new_runs) * 1e3
        rows.append([label, f"{builds[label] * 1e3:.0f}", f"{old_ms:.0f}", f"{new_ms:.1f}",
                     f"{old_ms / new_ms:.1f}", f"{sum(old_s) / sum(old_runs) * 1e3:.1f}",
                     f"{run_ms[label]:.2f}"])
    # the whole sweep, the engines' searches interleaved contingency by contingency
    searches: dict[str, list] = {label: [] for label in engines}
    seconds = dict.fromkeys(engines, 0.0)
    for c in contingencies:
        for label, engine in engines.items():
            start = time.perf_counter()
            searches[label].append(engine.search(c))
            seconds[label] += time.perf_counter() - start
    for row in rows:
        label = row[0]
        totals[label] = seconds[label]
        row += [f"{statistics.mean(r.runs for r in searches[label]):.1f}",
                f"{totals[label] / len(contingencies) * 1e3:.1f}"]
    if args.jit:
        for label, (control, options, scheme) in CONTROLS.items():
            start = time.perf_counter()
            engine = ClearingTimeSearch(op, control=control, t_end=T_END,
                                        max_duration=MAX_DURATION, tol=TOL, jit=True,
                                        fixed_scheme=scheme, **options)
            build = time.perf_counter() - start
            start = time.perf_counter()
            for c in contingencies:
                engine.search(c)
            sweep = time.perf_counter() - start
            rows.append((f"{label}, jit", f"{build * 1e3:.0f}", "", "", "", "", "", "",
                         f"{sweep / len(contingencies) * 1e3:.1f}"))

    print_table(
        f"ne39: critical clearing time per contingency, t_end {T_END:g} s, durations up to "
        f"{MAX_DURATION:g} s to {TOL * 1e3:g} ms (sample of {len(sample)} of "
        f"{len(contingencies)} line faults, old and new interleaved)",
        ("control", "build ms", "old ms/search", "new ms/search", "old/new", "old ms/run",
         "new ms/run", "runs/search", "sweep ms/search"),
        rows,
    )
    sweep = sum(totals[c] + builds[c] for c in SWEEP)
    print(f"Largest difference of the critical clearing time, old against new, on the sample: "
          f"{max(differences) * 1e3:.3f} ms (tolerance {TOL * 1e3:g} ms).")
    n = len(contingencies)
    for other, what in ((PAPER_LAW, "the engine without anti-windup (CVODES)"),
                        (ROS2, "the anti-windup engine with ROS2 steps")):
        same = sum(a.clear_at_s == b.clear_at_s
                   for a, b in zip(searches["adaptive"], searches[other], strict=True))
        close = sum(abs(a.clear_at_s - b.clear_at_s) <= TOL
                    for a, b in zip(searches["adaptive"], searches[other], strict=True))
        print(f"Anti-windup engine (fixed-step RK4) against {what}, adaptive control, the "
              f"whole sweep: {totals['adaptive'] / n * 1e3:.1f} against "
              f"{totals[other] / n * 1e3:.1f} ms per search, ratio "
              f"{totals['adaptive'] / totals[other]:.2f}x; {run_ms['adaptive']:.2f} against "
              f"{run_ms[other]:.2f} ms per run on the sample, ratio "
              f"{run_ms['adaptive'] / run_ms[other]:.2f}x; the same critical clearing time in "
              f"{same} of {n} contingencies, within {TOL * 1e3:g} ms in {close}.")
    print(f"Whole sweep ({len(contingencies)} contingencies x {len(SWEEP)} controls, "
          f"{' and '.join(SWEEP)}) with the engine: "
          f"{sweep:.1f} s on one core including the builds, {sweep / CORES:.1f} s on {CORES} "
          f"cores if split evenly; goal <= {GOAL_S:g} s on {CORES} cores: "
          f"{'met' if sweep / CORES <= GOAL_S else 'missed'}.")


if __name__ == "__main__":
    main()
