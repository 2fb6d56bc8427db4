"""Speed of the closed-loop simulation against scipy and ANDES at equal accuracy, side by side.

Run: ``python benchmarks/simulate.py`` (about four minutes; ANDES needs the ``andes`` extra);
``--write-docs`` also writes the table to ``docs/generated/simulation_benchmark.md``.

- grac: 20 s of ne39 disturbance 1, classical model, adaptive control: ``simulate(...)`` as a user
  calls it (default tolerances rtol = atol = 1e-8; the first call, then warm calls), and a
  :class:`~toolkit.simulation.integrate.Simulator` built once and run many times, at the default
  tolerances and at its loosest tolerance meeting the accuracy target (the same search as
  scipy's), with and without the model compiled (``jit``), the one-time build reported
  separately from the time per run; also with a 0.1 s sample step and for the two-axis model
  (IDAS).
- scipy: the strongest implementation a scipy user would write, ``benchmarks/scipy_comparator.py``
  (vectorised numpy right-hand side, analytic Jacobian, the same model: classical machines on the
  reduced network, the adaptive control with its smoothed g, adaptive laws and P_m limits). Each
  of LSODA (``solve_ivp`` and ``odeint``), DOP853 and Radau at the loosest tolerance (rtol over
  half decades, atol/rtol from 1 to 1e-3) that meets the accuracy target; the fastest is the
  comparator. grac's runs and scipy's candidates are timed in this process, interleaved round by
  round (median of 11 rounds; DOP853, seconds per run, apart).
- ANDES: GENCLS time-domain simulation of the same network without control (ANDES cannot run the
  paper's controller), at the largest step that meets the accuracy target, against grac's run of
  the same uncontrolled case.

Accuracy: the largest error of any machine's angle at any of the 2001 samples of the 20 s
(degrees; relative to machine 10 for ANDES) against a reference run of grac at rtol = atol =
1e-12, which agrees with the scipy comparator's Radau at rtol 1e-11 to 1e-8 degree. Target: 0.01
degree. Goals (issue 11): grac <= 10 ms per run; the fastest scipy >= 3x grac's time. The fair
ratio is the one at equal accuracy, each side at its loosest tolerance meeting the target.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import scipy_comparator  # noqa: E402

from toolkit.benchmarking import interleaved_medians, median_time  # noqa: E402
from toolkit.cases import load_case  # noqa: E402
from toolkit.cli.output import print_table  # noqa: E402
from toolkit.model.closed_loop import closed_loop  # noqa: E402
from toolkit.network import operating_point  # noqa: E402
from toolkit.simulation.integrate import Simulator, simulate  # noqa: E402

T_END = 20.0
TARGET_DEG = scipy_comparator.TARGET_DEG
RTOL, ATOL = 1e-6, 1e-7
GOAL_MS, GOAL_RATIO = 10.0, 3.0


def error_deg(delta: np.ndarray, ref: np.ndarray) -> float:
    """Largest angle error, degrees."""
    return float(np.rad2deg(np.abs(delta - ref).max()))


def grac_rows(op, scenario, control: str, model: str, dt: float, reference, jit: bool,
              repeat: int = 20, rtol: float = RTOL,
              atol: float | None = None) -> tuple[float, float, float]:
    """(build s, run s, error deg) of grac at ``rtol`` (atol = rtol / 10 unless given)."""
    start = time.perf_counter()
    loop = closed_loop(op, model=model, control=control)
    atol = rtol * ATOL / RTOL if atol is None else atol
    sim = Simulator(loop, scenario, T_END, dt, rtol=rtol, atol=atol, jit=jit)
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


def grac_loosest(op, scenario, reference) -> tuple[float, float, float]:
    """(rtol, atol, error deg) of grac (no jit) at its loosest tolerance meeting the target: the
    comparator's search (the same rtols and atol/rtol ratios), the fastest of its candidates."""
    loop = closed_loop(op, control="adaptive")
    best = None
    for ratio in scipy_comparator.ATOL_RATIOS:
        for rtol in scipy_comparator.RTOLS:
            atol = float(f"{rtol * ratio:.3g}")
            sim = Simulator(loop, scenario, T_END, 0.01, rtol=rtol, atol=atol)
            try:
                err = error_deg(sim.run().delta, reference.delta)
            except RuntimeError:
                continue
            if err <= TARGET_DEG:
                seconds = median_time(sim.run, 3)[0]
                if best is None or seconds < best[0]:
                    best = (seconds, rtol, atol, err)
                break
    if best is None:
        raise RuntimeError("no tolerance meets the accuracy target")
    return best[1:]


def built(op, scenario, reference, rtol: float, atol: float, jit: bool):
    """(simulator, build s, error deg) of grac's classical adaptive run, built once."""
    start = time.perf_counter()
    sim = Simulator(closed_loop(op, control="adaptive"), scenario, T_END, 0.01, rtol=rtol,
                    atol=atol, jit=jit)
    traj = sim.run()
    return sim, time.perf_counter() - start, error_deg(traj.delta, reference.delta)


def goal(met: bool) -> str:
    return "met" if met else "missed"


def verdict(name: str, seconds: float, err: float, scipy_seconds: float) -> str:
    """One grac configuration against the goals of issue 11."""
    ratio = scipy_seconds / seconds
    return (f"{name}: {seconds * 1e3:.1f} ms per run (max error {err:.1e} deg), goal <= "
            f"{GOAL_MS:g} ms {goal(seconds * 1e3 <= GOAL_MS)}; fastest scipy / grac = "
            f"{ratio:.2f}x, goal >= {GOAL_RATIO:g}x {goal(ratio >= GOAL_RATIO)}.")


def main() -> None:
    op = operating_point(load_case("ne39"))
    d1 = op.case.scenario("d1")
    rows = []
    tight = Simulator(closed_loop(op, control="adaptive"), d1, T_END, 0.01,
                      rtol=1e-12, atol=1e-12).run()
    samples = tight.t

    # scipy: per method the loosest tolerance meeting the target, the fastest candidate
    comparator = scipy_comparator.AdaptiveLoop(op, d1, T_END)
    candidates = scipy_comparator.loosest_tolerances(comparator, samples, tight.delta)
    # DOP853 (seconds per run) timed apart; the other candidates with grac's runs below
    explicit = scipy_comparator.fastest_per_method(
        comparator, samples, [c for c in candidates if c.method == "DOP853"], repeats=2)
    implicit = [c for c in candidates if c.method != "DOP853"]

    # grac: as a user calls simulate(...), and simulators built once (default tolerances and
    # the loosest meeting the target, without and with jit)
    start = time.perf_counter()
    traj = simulate(op, d1, control="adaptive", t_end=T_END)
    first = time.perf_counter() - start
    err_simulate = error_deg(traj.delta, tight.delta)
    rtol_t, atol_t, _ = grac_loosest(op, d1, tight)
    configs = {
        "default": (1e-8, 1e-8, False), "default, jit": (1e-8, 1e-8, True),
        "target": (rtol_t, atol_t, False), "target, jit": (rtol_t, atol_t, True),
    }
    sims = {name: built(op, d1, tight, *config) for name, config in configs.items()}

    # final timings interleaved, round by round (DOP853, seconds per run, timed apart above)
    calls = {"simulate": lambda: simulate(op, d1, control="adaptive", t_end=T_END)}
    calls.update({name: sim.run for name, (sim, _, _) in sims.items()})
    for k, c in enumerate(implicit):
        calls[f"scipy {k}"] = (lambda c=c: comparator.run(samples, c.method, c.rtol, c.atol))
    medians = interleaved_medians(calls, repeats=11)
    best: dict = {c.method: c for c in explicit}
    for k, c in enumerate(implicit):  # per method its fastest candidate
        c = replace(c, seconds=medians[f"scipy {k}"])
        if c.method not in best or c.seconds < best[c.method].seconds:
            best[c.method] = c
    scipy = sorted(best.values(), key=lambda c: c.seconds)
    fastest = scipy[0]
    ours = medians["target, jit"]

    # does a warm simulate(...) call build the simulator again (as it did when this was written)?
    rebuilds = medians["simulate"] > 1.5 * medians["default"]
    how = "builds on every call" if rebuilds else "reuses its simulator"
    rows.append((f"grac simulate(...) as called ({how}), rtol 1e-08, atol 1e-08",
                 first, medians["simulate"] * 1e3, err_simulate,
                 f"{medians['simulate'] / ours:.2f}"))
    for name, (rtol, atol, jit) in configs.items():
        _, build, err = sims[name]
        label = (f"grac Simulator built once{', jit' if jit else ''}, rtol {rtol:.0e}, "
                 f"atol {atol:.0e}" + (" (loosest meeting the target)" if "target" in name
                                       else " (default)"))
        rows.append((label, build, medians[name] * 1e3, err, f"{medians[name] / ours:.2f}"))
    b, t_coarse, e = grac_rows(op, d1, "adaptive", "classical", 0.1, tight, jit=True)
    rows.append((f"grac Simulator built once, jit, rtol {RTOL:g}, atol {ATOL:g}, dt 0.1", b,
                 t_coarse * 1e3, e, f"{t_coarse / ours:.2f}"))
    for c in scipy:
        rows.append((f"scipy {c.method} rtol {c.rtol:.0e}, atol {c.atol:.0e} (adaptive)", 0.0,
                     c.seconds * 1e3, c.error_deg, f"{c.seconds / ours:.1f}"))

    two = Simulator(closed_loop(op, model="two-axis", control="adaptive"), d1, T_END, 0.01,
                    rtol=1e-10, atol=1e-10).run()
    for jit in (False, True):
        b, t, e = grac_rows(op, d1, "adaptive", "two-axis", 0.01, two, jit=jit, repeat=5)
        rows.append((f"grac two-axis adaptive, IDAS{', jit' if jit else ''}, dt 0.01", b,
                     t * 1e3, e, f"{t / ours:.1f}"))

    andes_ratio = andes_vs_none = float("nan")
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

    print_table(
        f"ne39 d1, adaptive, {T_END:g} s, 2001 samples (accuracy target {TARGET_DEG} deg)",
        ("run (20 s simulated)", "build or first call (s)", "per run (ms)", "max error (deg)",
         "ratio"),
        rows,
    )
    lines = [
        f"ratio: time per run over grac's jit run at its loosest tolerance meeting the target "
        f"({ours * 1e3:.1f} ms). grac's runs and every scipy candidate tolerance (but DOP853's) "
        f"timed interleaved, median of 11 rounds.",
        f"Fastest scipy at equal accuracy: {fastest.method} at rtol {fastest.rtol:.0e}, atol "
        f"{fastest.atol:.0e}, {fastest.seconds * 1e3:.1f} ms (max error "
        f"{fastest.error_deg:.1e} deg); "
        + "; ".join(f"{c.method} {c.seconds * 1e3:.0f} ms" for c in scipy[1:]) + ".",
        "Fair ratio, equal accuracy (each at its loosest tolerance meeting the target, each "
        "built once): " + verdict("grac jit", ours, sims["target, jit"][2], fastest.seconds)
        + " " + verdict("Without jit", medians["target"], sims["target"][2], fastest.seconds),
        "At grac's default tolerances (rtol = atol = 1e-8): "
        + verdict("grac jit", medians["default, jit"], sims["default, jit"][2], fastest.seconds)
        + " " + verdict("Without jit", medians["default"], sims["default"][2],
                        fastest.seconds),
        f"As a user calls it, simulate(...) {how.replace('its', 'the')} (warm calls): "
        + verdict("simulate(...)", medians["simulate"], err_simulate, fastest.seconds),
        f"One-time build: simulate(...) first call {first:.2f} s; Simulator "
        f"{sims['default'][1]:.2f} s, with jit {sims['default, jit'][1]:.2f} s.",
        f"ANDES (no control, at the target accuracy) {andes_ratio:.0f}x slower than grac's "
        f"controlled jit run and {andes_vs_none:.0f}x slower than grac's own uncontrolled run "
        f"(target >= 400x).",
    ]
    for line in lines:
        print(line)
    if "--write-docs" in sys.argv:
        table = ["| run (20 s simulated) | build or first call (s) | per run (ms) "
                 "| max error (deg) | ratio |", "|---|---|---|---|---|"]
        for name, build_s, run_ms, err, ratio in rows:
            table.append(f"| {name} | {build_s:.2f} | {run_ms:.1f} | {err:.1e} | {ratio} |")
        text = "\n".join(table) + "\n\n" + "\n\n".join(lines) + "\n"
        out = Path(__file__).resolve().parents[1] / "docs" / "generated" / "simulation_benchmark.md"
        out.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
