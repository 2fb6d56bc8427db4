"""Speed of the closed-loop simulation against the scipy reference and ANDES, side by side.

Run: ``python benchmarks/simulate.py`` (about two minutes; ANDES needs the ``andes`` extra);
``--write-docs`` also writes the table to ``docs/generated/simulation_benchmark.md``.

- grac: 20 s of ne39 disturbance 1, classical model, adaptive control, CVODES with the model's
  functions compiled (``jit``), one-time build reported separately from the time per run
  (median of repeated runs); also without compilation and for the two-axis model (IDAS).
- scipy: the independent implementation of ``tests/reference_simulation.py`` (the same equations
  in numpy, solve_ivp), at the loosest tolerance that meets the accuracy target.
- ANDES: GENCLS time-domain simulation of the same network without control (ANDES cannot run the
  paper's controller), at the largest step that meets the accuracy target, against grac's run of
  the same uncontrolled case.

Accuracy: the largest error of any machine's angle over the 20 s (degrees; relative to machine 10
for ANDES) against a reference run of grac at rtol = atol = 1e-12, which itself agrees with scipy
at 1e-10 to 1e-5 degree. Target: 0.01 degree.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from reference_simulation import reference_run  # noqa: E402

from toolkit.benchmarking import median_time  # noqa: E402
from toolkit.cases import load_case  # noqa: E402
from toolkit.cli.output import print_table  # noqa: E402
from toolkit.model.closed_loop import closed_loop  # noqa: E402
from toolkit.network import operating_point  # noqa: E402
from toolkit.simulation.integrate import Simulator  # noqa: E402

T_END = 20.0
TARGET_DEG = 0.01
RTOL, ATOL = 1e-6, 1e-7


def error_deg(delta: np.ndarray, ref: np.ndarray) -> float:
    """Largest angle error, degrees."""
    return float(np.rad2deg(np.abs(delta - ref).max()))


def grac_rows(op, scenario, control: str, model: str, dt: float, reference, jit: bool,
              repeat: int = 20, rtol: float = RTOL) -> tuple[float, float, float]:
    """(build s, run s, error deg) of grac at ``rtol`` (atol = rtol / 10)."""
    start = time.perf_counter()
    loop = closed_loop(op, model=model, control=control)
    sim = Simulator(loop, scenario, T_END, dt, rtol=rtol, atol=rtol * ATOL / RTOL, jit=jit)
    traj = sim.run()
    build = time.perf_counter() - start
    run = median_time(sim.run, repeat)[0]
    return build, run, error_deg(traj.delta, reference.delta[:: round(dt / 0.01)])


def grac_at_target(op, scenario, control: str, reference) -> tuple[float, float, float, float]:
    """(rtol, build s, run s, error deg): the loosest grac tolerance meeting the target."""
    for rtol in (RTOL, 1e-7, 1e-8, 1e-9):
        loop = closed_loop(op, control=control)
        traj = Simulator(loop, scenario, T_END, 0.01, rtol=rtol, atol=rtol * ATOL / RTOL).run()
        if error_deg(traj.delta, reference.delta) <= TARGET_DEG:
            return (rtol, *grac_rows(op, scenario, control, "classical", 0.01, reference,
                                     jit=True, rtol=rtol))
    raise RuntimeError("no tolerance meets the accuracy target")


def main() -> None:
    op = operating_point(load_case("ne39"))
    d1 = op.case.scenario("d1")
    rows = []
    tight = Simulator(closed_loop(op, control="adaptive"), d1, T_END, 0.01,
                      rtol=1e-12, atol=1e-12).run()

    build, ours, err = grac_rows(op, d1, "adaptive", "classical", 0.01, tight, jit=True)
    rows.append((f"grac adaptive, jit, rtol {RTOL:g}, dt 0.01", build, ours * 1e3, err, "1"))
    build_c, ours_coarse, err_c = grac_rows(op, d1, "adaptive", "classical", 0.1, tight, jit=True)
    rows.append((f"grac adaptive, jit, rtol {RTOL:g}, dt 0.1", build_c, ours_coarse * 1e3, err_c,
                 f"{ours_coarse / ours:.2f}"))
    b, t, e = grac_rows(op, d1, "adaptive", "classical", 0.01, tight, jit=False)
    rows.append((f"grac adaptive, no jit, rtol {RTOL:g}, dt 0.01", b, t * 1e3, e,
                 f"{t / ours:.2f}"))

    chosen = None
    for method in ("DOP853", "RK45", "LSODA"):
        for rtol in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9):
            ref = reference_run(op, d1, T_END, tight.t, control="adaptive", rtol=rtol,
                                atol=rtol * 1e-2, method=method)
            err = error_deg(ref["delta"], tight.delta)
            if err <= TARGET_DEG:
                seconds = median_time(lambda m=method, r=rtol: reference_run(
                    op, d1, T_END, tight.t, control="adaptive", rtol=r, atol=r * 1e-2,
                    method=m), 2)[0]
                if chosen is None or seconds < chosen[1]:
                    chosen = (f"scipy {method} rtol {rtol:g}", seconds, err)
                break
    if chosen is not None:
        rows.append((f"{chosen[0]} (adaptive), dt 0.01", 0.0, chosen[1] * 1e3, chosen[2],
                     f"{chosen[1] / ours:.1f}"))
    scipy_ratio = chosen[1] / ours if chosen else float("nan")

    two = Simulator(closed_loop(op, model="two-axis", control="adaptive"), d1, T_END, 0.01,
                    rtol=1e-10, atol=1e-10).run()
    for jit in (False, True):
        b, t, e = grac_rows(op, d1, "adaptive", "two-axis", 0.01, two, jit=jit, repeat=5)
        rows.append((f"grac two-axis adaptive, IDAS{', jit' if jit else ''}, dt 0.01", b,
                     t * 1e3, e, f"{t / ours:.1f}"))

    andes_ratio = float("nan")
    try:
        from toolkit.simulation.andes_bridge import (
            andes_run,
            relative_difference_deg,
            with_andes_fault,
        )

        sc = with_andes_fault(d1)
        loop = closed_loop(op, control="none")
        exact = Simulator(loop, sc, T_END, 0.01, rtol=1e-12, atol=1e-12).run()
        rtol, b, none_run, none_err = grac_at_target(op, sc, "none", exact)
        rows.append((f"grac no control, jit, rtol {rtol:g}, dt 0.01", b, none_run * 1e3,
                     none_err, f"{none_run / ours:.2f}"))
        ref = exact.column(39)
        for step in (1 / 30, 0.01, 0.005, 0.002, 0.001):
            run = andes_run(op, sc, T_END, step)
            err = relative_difference_deg(run.t, run.delta, exact.t, exact.delta, ref)
            rows.append((f"ANDES GENCLS no control, step {step:.4g}", 0.0, run.seconds * 1e3,
                         err, f"{run.seconds / ours:.0f}"))
            if err <= TARGET_DEG:
                andes_ratio = run.seconds / ours
                andes_vs_none = run.seconds / none_run
                break
    except ImportError:
        print("ANDES not installed: skipped")
        andes_vs_none = float("nan")

    print_table(
        f"ne39 d1, {T_END:g} s (grac rtol {RTOL:g}, atol {ATOL:g}; accuracy target "
        f"{TARGET_DEG} deg)",
        ("run (20 s simulated)", "build (s)", "per run (ms)", "max error (deg)", "ratio"),
        rows,
    )
    summary = (
        f"grac classical adaptive: {ours * 1e3:.1f} ms per run (target <= 10 ms), "
        f"{scipy_ratio:.1f}x faster than scipy (target >= 3x); ANDES (no control, at the "
        f"target accuracy) {andes_ratio:.0f}x slower than it and {andes_vs_none:.0f}x slower "
        f"than grac's own uncontrolled run (target >= 400x)"
    )
    print("ratio = time per run / first row (grac adaptive, jit, dt 0.01)")
    print(summary)
    if "--write-docs" in sys.argv:
        lines = ["| run (20 s simulated) | build (s) | per run (ms) | max error (deg) | ratio |",
                 "|---|---|---|---|---|"]
        for name, build_s, run_ms, err, ratio in rows:
            lines.append(f"| {name} | {build_s:.2f} | {run_ms:.1f} | {err:.1e} | {ratio} |")
        text = "\n".join(lines) + "\n\nratio: time per run over the first row's. " + summary + "\n"
        out = Path(__file__).resolve().parents[1] / "docs" / "generated" / "simulation_benchmark.md"
        out.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
