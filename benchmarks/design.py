"""Benchmark: ``grac design`` on NE39 (issue 14): the goals, the peers, the trade-off, the scale.

Run ``python benchmarks/design.py [--write] [--no-pareto] [--sizes 10 200 1000] [--workers N]``
(about 20 minutes on the shared 2-core machine). In one process:

1. **effort** on d1 + d2 (per-machine values, the default box, no authority limit): the total
   effort of the designed loop against the default constants' and the paper's rule's, in the
   applied loop (P_m limits and anti-windup on), on the design scenarios and on the 68 held-out
   N-1 contingencies; the certificate re-checked by ``grac verify CERT --case ne39`` in a
   subprocess. Goals: >= 30 % lower on both sets, a certificate ``grac verify`` accepts, and
   <= 60 s for the design (optimisation, a posteriori checks, certificate and its
   verification; the evaluation on the held-out contingencies is timed apart).
2. **cct** on d1 + d2: the smallest critical fault duration over the held-out contingencies of
   the designed loop, the default constants and the tuned speed-feedback stabiliser (applied
   loop, the study's search: up to 1 s, 2 ms). Goal: the designed loop's above both.
3. **modes**: the least damped mode's damping ratio of the open loop, the stabiliser, the
   default and the designed loops.
4. **Pareto** (unless ``--no-pareto``): effort (design scenarios) against the smallest CCT over
   the most severe held-out contingencies (the eight with the shortest open-loop CCT, the usual
   severity screen), searched up to 3 s so that the designs can be told apart (up to 1 s every
   design of the sweep reaches the cap), a sweep of the trade-off weight; figure
   ``docs/images/design_pareto.png``.
5. **scale**: one objective and gradient evaluation of the effort on d1 with every machine's
   five values as variables (5N), at N = 10, 200, 1000 (ne39xK): the design itself at 1000
   machines would take hours (tens of gradients), so what scales is measured.

The peers (default constants, paper's rule, stabiliser, open loop) run in the same process on
the same scenarios. ``--write`` writes ``docs/generated/design_benchmark.md`` (this output),
``docs/generated/design_pareto.json`` and the figure.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).parent.resolve()]

ROOT = Path(__file__).parents[1]
OUT = ROOT / "docs" / "generated" / "design_benchmark.md"
PARETO_JSON = ROOT / "docs" / "generated" / "design_pareto.json"
FIGURE = ROOT / "docs" / "images" / "design_pareto.png"
EFFORT_GOAL = 0.30
TIME_GOAL_S = 60.0
LINES: list[str] = []


def say(text: str = "") -> None:
    print(text, flush=True)
    LINES.append(text)


def verdict(ok: bool) -> str:
    return "met" if ok else "MISSED"


def effort_section(workers: int) -> dict:
    from toolkit.cases import load_case
    from toolkit.design.design import design
    from toolkit.design.problem import DesignOptions
    from toolkit.verifier.schema import dump_certificate

    case = load_case("ne39")
    started = time.perf_counter()
    result = design(case, ["d1", "d2"], DesignOptions(objective="effort"), workers=workers)
    wall = time.perf_counter() - started
    file, s = result.file, result.seconds
    designing = s["setup"] + s["optimisation"] + s["checks"] + s["certificate"]
    folder = Path(tempfile.mkdtemp(prefix="grac-design-"))
    cert = folder / "cert.json"
    cert.write_text(dump_certificate(result.certificate.certificate), encoding="utf-8")
    check = subprocess.run([sys.executable, "-m", "toolkit.cli.main", "verify", str(cert),
                            "--case", "ne39"], capture_output=True, text=True, check=False)
    by = {e.name: e for e in file.evaluation}
    say("1. effort, NE39, d1 + d2 (applied loop: P_m limits and anti-windup on; 10 s runs)")
    for label, key in (("design scenarios", "objective_design"),
                       (f"held-out ({len(file.held_out)} N-1)", "objective_held_out")):
        default, paper = getattr(by["default"], key), getattr(by["paper's rule"], key)
        say(f"  {label}: default {default:.4g}, paper's rule {paper:.4g}, designed "
            f"{getattr(by['designed'], key):.4g} pu^2 s")
    red_design = 1 - file.objective_designed / file.objective_default
    red_held = 1 - file.held_out_designed / file.held_out_default
    final = file.optimisation.final
    say(f"  chosen candidate: {file.optimisation.chosen} (SLSQP {final.message}, "
        f"{final.iterations} iterations from {final.start!r}); design model objective "
        f"{file.checks.objective:.4g} (1 = defaults), a posteriori checks "
        + ("passed" if file.checks.passed else "FAILED"))
    met = min(red_design, red_held) >= EFFORT_GOAL
    say(f"  reduction on the design scenarios {red_design:.1%}, on the held-out "
        f"{red_held:.1%}   goal >= {EFFORT_GOAL:.0%} on both: {verdict(met)}")
    say("  certificate (2 members): trusted base "
        + ("holds" if file.certificate_holds else "FAILS")
        + f"; `grac verify CERT --case ne39` exit {check.returncode}   goal accepted: "
        + verdict(check.returncode == 0))
    say(f"  design (setup {s['setup']:.1f} s, optimisation {s['optimisation']:.1f} s, checks "
        f"{s['checks']:.1f} s, certificate {s['certificate']:.1f} s): {designing:.1f} s   goal "
        f"<= {TIME_GOAL_S:g} s: {verdict(designing <= TIME_GOAL_S)}")
    say(f"  evaluation (3 controllers x {len(file.held_out) + 2} scenarios, applied loop): "
        f"{s['evaluation']:.1f} s; modes {s.get('modes', 0):.1f} s; whole run {wall:.1f} s "
        f"(workers {workers})")
    machines = ", ".join(f"{m.bus}: k1 {m.k1:.3g}, k2 {m.k2:.3g}, eps {m.epsilon:.3g}, beta "
                         f"{m.beta:.3g}, C_max {m.C_max:.4g}" for m in file.machines[:2])
    say(f"  designed values (first two machines): {machines}")
    return {"file": file}


def cct_section(workers: int) -> dict:
    from toolkit.cases import load_case
    from toolkit.design.design import design
    from toolkit.design.problem import DesignOptions

    case = load_case("ne39")
    started = time.perf_counter()
    result = design(case, ["d1", "d2"], DesignOptions(objective="cct"), workers=workers)
    wall = time.perf_counter() - started
    file = result.file
    by = {e.name: e for e in file.evaluation}
    cap = file.cct_max_duration
    say("")
    say("2. cct, NE39, d1 + d2: smallest critical fault duration over the held-out "
        f"contingencies (applied loop; searched up to {cap:g} s)")
    values = {}
    for name in ("designed", "default", "paper's rule", "stabiliser"):
        v = min(by[name].cct_held_out)
        values[name] = v
        note = " (at least: the longest fault searched)" if v >= cap - 1e-12 else ""
        say(f"  {name}: {v:.4g} s{note}")
    ok = values["designed"] > values["default"] and values["designed"] > values["stabiliser"]
    say(f"  goal designed > default and > stabiliser: {verdict(ok)}; certificate "
        + ("holds" if file.certificate_holds else "FAILS")
        + f"; optimisation {result.seconds['optimisation']:.1f} s, whole run {wall:.1f} s")
    say(f"  stabiliser: k_stab {file.stabiliser.k_stab:g} (droop {file.stabiliser.droop:.1%}),"
        f" tuned to a damping ratio of {file.stabiliser.target:g}")
    worst = min(zip(by["default"].cct_held_out, file.held_out, strict=True))
    say(f"  the defaults' shortest: {worst[1]} ({worst[0]:.4g} s)")
    top = max(file.machines, key=lambda m: m.k1 + m.k2)
    say(f"  designed ({file.optimisation.chosen}): largest gains at bus {top.bus} (k1 "
        f"{top.k1:.4g}, k2 {top.k2:.4g}); "
        + ", ".join(f"{m.bus}: {m.k1:.3g}/{m.k2:.3g}" for m in file.machines) + " (k1/k2)")
    return {"file": file}


def modes_section(effort_file, cct_file) -> None:  # noqa: ANN001
    say("")
    say("3. modes (intact network, linearised at the equilibrium): least damped oscillatory "
        "mode, slowest decay")
    seen = set()
    for label, file in (("effort design", effort_file), ("cct design", cct_file)):
        for m in file.modes:
            name = m.loop if not m.loop.startswith("designed") else f"{m.loop} [{label}]"
            if name in seen:
                continue
            seen.add(name)
            say(f"  {name}: zeta {m.zeta_min:.4f} at {m.freq_hz:.3g} Hz, slowest real part "
                f"{m.slowest_real:.4g} 1/s")


def pareto_section(cct_file, workers: int, write: bool) -> None:  # noqa: ANN001
    from toolkit.cases import load_case
    from toolkit.design.baselines import ControllerSpec, default_controller, open_loop
    from toolkit.design.evaluate import clearing_times
    from toolkit.design.pareto import pareto_figure, pareto_sweep
    from toolkit.design.problem import DesignOptions
    from toolkit.network import operating_point

    case = load_case("ne39")
    op = operating_point(case)
    held = list(cct_file.held_out)
    uncontrolled = clearing_times(op, [open_loop()], held, 10.0, 1.0, 2e-3,
                                  workers=workers)["open loop"]
    severe = [name for _, name in sorted(zip(uncontrolled, held, strict=True))[:8]]
    stab = cct_file.stabiliser
    references = [default_controller(),
                  ControllerSpec("stabiliser", "stabiliser", {"k_stab": stab.k_stab})]
    started = time.perf_counter()
    points = pareto_sweep(case, ["d1", "d2"], severe, (0.0, 0.25, 0.5, 0.75, 1.0),
                          DesignOptions(groups="all", iterations=30), max_duration=3.0,
                          references=references, workers=workers)
    wall = time.perf_counter() - started
    say("")
    say("4. Pareto: effort on d1 + d2 against the smallest CCT (searched up to 3 s) over the 8 "
        "most severe held-out contingencies (shortest open-loop CCT); shared values, applied "
        "loop")
    say("  " + "; ".join(severe))
    for p in points:
        say(f"  {p.label}: effort {p.effort:.4g} pu^2 s, smallest CCT {p.cct:.4g} s"
            + ("" if p.weight is None else f" ({p.status})"))
    say(f"  sweep {wall:.0f} s")
    if write:
        import matplotlib

        matplotlib.use("Agg")
        FIGURE.parent.mkdir(exist_ok=True)
        pareto_figure(points, FIGURE, "ne39: effort (d1 + d2) against the smallest CCT\n(the 8 "
                      "most severe held-out contingencies)", max_duration=3.0)
        PARETO_JSON.write_text(json.dumps([p.as_json() for p in points], indent=1) + "\n",
                               encoding="utf-8")


def scale_section(sizes: list[int]) -> None:
    import numpy as np

    from toolkit.cases import load_case
    from toolkit.design.objectives import ScenarioRun
    from toolkit.design.problem import default_values
    from toolkit.network import operating_point

    say("")
    say("5. scale: one effort evaluation and its adjoint gradient on d1 (5N variables, "
        "design model, rtol 1e-6, 10 s)")
    for n in sizes:
        copies = n // 10
        name = "ne39" if copies == 1 else f"ne39x{copies}"
        case = load_case(name)
        op = operating_point(case)
        started = time.perf_counter()
        run = ScenarioRun(op, case.scenario("d1"), limits=True, t_end=10.0, dt=0.01,
                          rtol=1e-6, atol=1e-6)
        build = time.perf_counter() - started
        m = int(case.dynamic.sum())
        values = default_values(m, np.full(m, 30.0))
        started = time.perf_counter()
        traj = run.run(values)
        evaluation = time.perf_counter() - started
        started = time.perf_counter()
        run.gradient(values, [run.effort(traj)])
        first = time.perf_counter() - started
        started = time.perf_counter()
        run.gradient(values, [run.effort(run.run(values))])
        gradient = time.perf_counter() - started
        ratio = gradient / max(evaluation, 1e-9)
        say(f"  N = {m:5d} ({run.loop.model.network} network): build {build:.2f} s, run "
            f"{evaluation:.2f} s, gradient {gradient:.2f} s ({ratio:.0f} runs; first call "
            f"{first:.1f} s with the adjoint's build), {5 * m} variables")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="write the docs' files")
    parser.add_argument("--no-pareto", action="store_true", help="skip the Pareto sweep")
    parser.add_argument("--sizes", type=int, nargs="*", default=[10, 200, 1000])
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args(argv)
    say("$ python benchmarks/design.py" + (" --write" if args.write else ""))
    effort = effort_section(args.workers)
    cct = cct_section(args.workers)
    modes_section(effort["file"], cct["file"])
    if not args.no_pareto:
        pareto_section(cct["file"], args.workers, args.write)
    if args.sizes:
        scale_section(args.sizes)
    if args.write:
        OUT.write_text("```text\n" + "\n".join(LINES) + "\n```\n", encoding="utf-8")


if __name__ == "__main__":
    main()
