"""Benchmark: certified against simulated critical clearing times (issue 13), and their cost.

Run ``python benchmarks/certified_clearing.py [--write] [--sizes 10 200 1000] [--no-sweep]``
(about three minutes). In one process:

1. ``grac cct ne39 --scenario d1|d2 --control none|adaptive`` through the library with the
   command's defaults: simulated CCT, certified CCT, their ratio and the wall time, against the
   goals (ratio >= 0.5 adaptive on d1 and d2; for none at least the closest-UEP baseline's,
   which is the method itself here; <= 30 s per command, also timed as a subprocess for d1).
2. The N-1 study of ``grac sweep ne39`` (every in-service branch, a fault at both ends cleared
   by the trip, none and adaptive; serial), with its ``cct_certified_s`` column: the
   distribution of certified over simulated CCT per control (quartiles, share >= 0.5).
3. Cost against N (replicated NE39, N = 10, 200, 1000 machines): one validated fault-on tube
   over 0.1 s (1 ms steps, O(N^2) per step), and the closest-UEP search (O(N) Newton solves of
   O(N^3); skipped above 200 machines, where it takes minutes).

``--write`` also writes ``docs/generated/certified_clearing.md`` with the tables.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).parent.resolve()]

import numpy as np

OUT = Path(__file__).parents[1] / "docs" / "generated" / "certified_clearing.md"
CLI_GOAL_S = 30.0


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def paper_scenarios() -> tuple[str, list[str]]:
    from toolkit.cases import load_case
    from toolkit.certificates.build import CertifyOptions
    from toolkit.certified_clearing.cct import certified_clearing
    from toolkit.cli.cct import DEFAULT_BETA, DEFAULT_EPSILON

    case = load_case("ne39")
    options = CertifyOptions(c_hat0="bound", epsilon=DEFAULT_EPSILON, beta=DEFAULT_BETA)
    rows, verdicts = [], []
    for scenario in ("d1", "d2"):
        for control in ("none", "adaptive"):
            started = time.perf_counter()
            r = certified_clearing(case, scenario, control, options=options)
            seconds = time.perf_counter() - started
            ratio = r.ratio or 0.0
            capped = " (capped)" if r.simulated_capped else ""
            rows.append([scenario, control, f"{r.cct_simulated_s:.4f}{capped}",
                         f"{r.cct_certified_s:.3g}", f"{ratio:.3g}", r.method,
                         ", ".join(map(str, r.machines_limiting)), f"{seconds:.1f}"])
            if control == "adaptive":
                verdicts.append(f"adaptive {scenario}: ratio {ratio:.3g} >= 0.5: "
                                + ("met" if ratio >= 0.5 else "MISSED"))
            print(f"{scenario} {control}: simulated {r.cct_simulated_s:.4f} s{capped}, "
                  f"certified {r.cct_certified_s:.3g} s, ratio {ratio:.3g}, {seconds:.1f} s; "
                  f"{r.note}")
    started = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "toolkit.cli.main", "cct", "ne39",
                           "--scenario", "d1", "--control", "adaptive", "--json"],
                          capture_output=True, text=True, check=False)
    wall = time.perf_counter() - started
    verdicts.append(f"`grac cct ne39 --scenario d1 --control adaptive` (subprocess): "
                    f"{wall:.1f} s <= {CLI_GOAL_S:g} s: "
                    + ("met" if wall <= CLI_GOAL_S and done.returncode == 0 else "MISSED"))
    table = _table(["scenario", "control", "simulated CCT (s)", "certified CCT (s)", "ratio",
                    "method", "limiting machines", "wall (s)"], rows)
    return table, verdicts


def sweep_distribution() -> tuple[str, list[str]]:
    import tempfile

    from toolkit.certificates.build import CertifyOptions
    from toolkit.contingency.run import execute, prepare_setup
    from toolkit.contingency.study import StudySettings, build_study
    from toolkit.importers import resolve_case
    from toolkit.network import operating_point

    case = resolve_case("ne39")
    op = operating_point(case)
    settings = StudySettings()
    study = build_study(op, ("none", "adaptive"), "n-1", "at-ends", settings=settings)
    setup = prepare_setup(case, op, "ne39", settings, CertifyOptions(), "exact",
                          contingencies=[c.name for c in study.contingencies])
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        outcome = execute(study, setup, Path(tmp) / "store", serial=True)
    seconds = time.perf_counter() - started
    rows, verdicts = [], []
    for control in ("none", "adaptive"):
        ratios = [r["cct_certified_s"] / r["cct_s"] for r in outcome.rows
                  if r["control"] == control and r["status"] == "ok"
                  and r.get("cct_certified_s") is not None and r["cct_s"]]
        if not ratios:
            continue
        q = np.quantile(ratios, [0.0, 0.25, 0.5, 0.75, 1.0])
        share = sum(v >= 0.5 for v in ratios) / len(ratios)
        rows.append([control, str(len(ratios))] + [f"{v:.3g}" for v in q] + [f"{share:.0%}"])
    verdicts.append(f"N-1 study with cct_certified_s: {len(outcome.rows)} rows in {seconds:.0f} s "
                    "(serial)")
    above = [r for r in outcome.rows if r["status"] == "ok" and r["cct_s"]
             and r.get("cct_certified_s") is not None and r["cct_certified_s"] > r["cct_s"]]
    for r in above:
        verdicts.append(
            f"certified above simulated ({r['control']}, {r['contingency']}): "
            f"{r['cct_certified_s']:.4f} s vs {r['cct_s']:.4f} s, by "
            f"{(r['cct_certified_s'] - r['cct_s']) * 1e3:.2f} ms (the simulated search's "
            f"tolerance is {settings.cct_tol * 1e3:g} ms: the simulated CCT lies in "
            f"[cct_s, cct_s + tol])")
    if not above:
        verdicts.append("certified <= simulated on every row")
    table = _table(["control", "rows", "min", "25 %", "median", "75 %", "max",
                    "share >= 0.5"], rows)
    return table, verdicts


def scaling(sizes: list[int]) -> str:
    from toolkit.cases.replicated import replicated_ne39
    from toolkit.cases.scenario import Fault, NetworkState
    from toolkit.certified_clearing.enclosure import TubeSystem, advance
    from toolkit.certified_clearing.energy import closest_uep_baseline
    from toolkit.network import operating_point

    rows = []
    for n in sizes:
        case = replicated_ne39(n // 10)
        op = operating_point(case)
        dynamic = np.asarray(case.dynamic)
        fault_on = op.reduce(NetworkState(faults=(Fault(bus=case.buses[0], at=1.0),)))
        pm = np.asarray(op.Pm0)[dynamic]
        system = TubeSystem(fault_on.G, fault_on.B, np.asarray(op.E), np.asarray(op.delta0),
                            dynamic, np.asarray(case.M)[dynamic], np.asarray(case.D)[dynamic],
                            pm, pm, np.asarray(case.M_over_D())[dynamic])
        started = time.perf_counter()
        box = system.start()
        for _ in range(100):
            box = advance(system, box, 1e-3)
        tube = time.perf_counter() - started
        uep = "skipped (O(N^4))"
        if n <= 200:
            started = time.perf_counter()
            closest_uep_baseline(case.M, case.D, op.E, op.Pm0, op.reduced, op.delta0,
                                 case.buses, fixed=~dynamic)
            uep = f"{time.perf_counter() - started:.2f}"
        rows.append([str(n), f"{tube:.3f}", f"{tube / 100 * 1e3:.2f}", uep])
        print(f"N = {n}: tube 0.1 s in {tube:.3f} s, UEP search {uep}")
    return _table(["N", "tube over 0.1 s (s)", "per 1 ms step (ms)", "closest-UEP search (s)"],
                  rows)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--sizes", type=int, nargs="*", default=[10, 200, 1000])
    parser.add_argument("--no-sweep", action="store_true")
    args = parser.parse_args(argv)
    parts = ["<!-- generated by benchmarks/certified_clearing.py --write; do not edit -->", ""]
    table, verdicts = paper_scenarios()
    parts += ["**The paper's disturbances** (`grac cct` defaults: P_m limits [0, 1.05 P_m0], "
              "C_hat(t0) = C_i, epsilon = 1e-5 rad, beta = 1 1/s, region Theta the best of "
              "0.1 to 2 deg):", "", table, ""]
    if not args.no_sweep:
        sweep_table, sweep_verdicts = sweep_distribution()
        verdicts += sweep_verdicts
        parts += ["**The N-1 study** (`grac sweep ne39`, its controller: C_max = 1.05 x the "
                  "largest global C_i; region Theta = 0.25 deg), certified / simulated CCT:",
                  "", sweep_table, ""]
    parts += ["**Cost against N** (replicated NE39, a bolted fault at the first machine's bus):",
              "", scaling(args.sizes), ""]
    parts += ["**Goals:**", ""] + [f"- {v}" for v in verdicts] + [""]
    text = "\n".join(parts)
    print(text)
    if args.write:
        OUT.write_text(text, encoding="utf-8")
        print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
