"""Benchmark: the fixed-step schemes of the switching loops against fine references, side by side.

Run ``python benchmarks/fixed_step.py [--quick] [--rounds 3]`` (about ten minutes on the shared
2-core machine; ``--quick`` leaves out the two-axis model, about three). Everything runs in this
one process, on ne39 with the case's data and the controller defaults, 20 s runs sampled every
0.01 s, and prints Markdown tables:

1. The default adaptive loop (anti-windup with the P_m limits: a switching right-hand side),
   classical model (and two-axis without ``--quick``), disturbances d1 and d2, through
   :class:`~toolkit.simulation.integrate.Simulator`'s fixed steps: RK4 at 1 ms (the scheme of
   earlier versions) and at a quarter (classical) or half (two-axis) of it, ROS2 (linearly
   implicit, L-stable; :mod:`toolkit.simulation.fixed_step`) at 1 ms, ROS2 at 1 ms with every
   switch held at its value at the step's start for both stages (``FixedSteps(hold_switches=
   True)``, the rule the default's is measured against), and ROS2 at 2 ms (classical) or 0.5 ms
   (two-axis); against the fine reference RK4 at 1/16 ms (explicit, but within its stability
   limit over the 20 s: the smoothing layer's rate ``C_hat / (D eta)`` reaches about 2e4 1/s,
   RK4's limit at that step is 4.5e4), itself checked against ROS2 at 1/16 ms (classical). Per
   run: the largest angle difference (deg, any machine, any sample) and the largest and
   99th-percentile ``P_m`` difference (pu) against the reference (two-axis: and how far the
   exciters' regulator output ``V_R`` goes beyond its limit ``V_Rmax``, pu); the outcome metrics of
   ``docs/reproduce-paper.md`` per machine (sign changes of ``P_m - P_m0``, time at the cap
   ``1.05 P_m0``, s) and the settling time (s); the wall time per run (median of ``--rounds``
   interleaved runs, the build apart) and its ratio to RK4 at 1 ms. The stated tolerances: the
   angles within :data:`ANGLE_TOL_DEG` of the reference; the metrics within tolerance when every
   machine's sign changes are the reference's, the settling time within :data:`SETTLE_TOL_S`
   and every machine's time at the cap within :data:`CAP_TOL_S` (machine 10 slides along its
   limit in d1, its P_m at the cap or a few 1e-4 pu below it from sample to sample, so its time
   at the cap moves by tenths of a second with any change of step or scheme: see the rows).
2. The paper's smooth law (``anti_windup=False``, limits on) through the same schemes
   (``method="fixed"``) against CVODES at rtol = atol = 1e-10, with CVODES at its default
   tolerances beside: largest angle and ``P_m`` differences, wall time per run.
3. The primitive controller's ``sign(s)`` (d1, at the case's damping and at D = 5 pu, where the
   solution slides on ``s = 0``) through RK4 and ROS2 against RK4 at 1/16 ms: why ``auto``
   keeps RK4 for it.
4. Critical clearing times with the clearing-time engine
   (:class:`~toolkit.simulation.clearing.ClearingTimeSearch`, default adaptive loop, 10 s
   horizon, bisection to 2 ms): the two ne39 line faults whose CCT is below the longest fault
   searched (bus 29, tripping 28-29 or 26-29) and two that survive it (bus 16 tripping 16-17,
   bus 2 tripping 1-2), classical, and d1 and d2 of the two-axis model (without ``--quick``),
   with RK4 at 1 ms and ROS2 at 1 ms against RK4 at 0.125 ms: each CCT, whether ROS2's is within
   one bisection tolerance of RK4's at 1 ms, and the time per search and its ratio.
5. The elasticity of ``angle_error`` to ``k1`` differentiated through each scheme's steps (the
   forward sensitivities, the switches held where they fall) against central differences of the
   same runs (relative steps 1e-2 to 1e-4), ne39 d1, 10 s, with the constants of ``grac certify
   ne39 --scenario d1 --auto``.

The machine has 2 cores shared with other work: expect +-20 % on single wall times; the runs of
the schemes are interleaved round by round so that their ratios are steadier.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import statistics
import sys
import time
from collections.abc import Iterator
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).parent.resolve()]

import numpy as np

from toolkit.cases import load_case
from toolkit.cases.contingency import Contingency
from toolkit.cases.scenario import TripBranch
from toolkit.model.closed_loop import closed_loop
from toolkit.network import operating_point
from toolkit.simulation import fixed_step
from toolkit.simulation.clearing import ClearingTimeSearch
from toolkit.simulation.integrate import Simulator
from toolkit.simulation.metrics import outcome
from toolkit.simulation.paper import time_at_cap
from toolkit.simulation.trajectory import Trajectory

T_END, DT = 20.0, 0.01
REFERENCE = ("rk4", 1e-3 / 16, False)
"""The fine reference of the switching loop: (scheme, step s, switches held)."""
CHECK = ("ros2", 1e-3 / 16, False)
"""The reference's cross-check (classical model)."""
PEERS = {"classical": (("rk4", 1e-3, False), ("rk4", 2.5e-4, False), ("ros2", 1e-3, False),
                       ("ros2", 1e-3, True), ("ros2", 2e-3, False)),
         "two-axis": (("rk4", 1e-3, False), ("rk4", 5e-4, False), ("ros2", 1e-3, False),
                      ("ros2", 1e-3, True), ("ros2", 5e-4, False))}
"""The compared runs per machine model: (scheme, step s, switches held); the first is the
baseline of the ratios."""
SMOOTH_PEERS = (("rk4", 1e-3, False), ("ros2", 1e-3, False), ("ros2", 2e-3, False))
"""The schemes through which the paper's smooth law is compared with CVODES."""
PRIMITIVE_PEERS = (("rk4", 1e-3, False), ("ros2", 1e-3, False), ("ros2", 5e-4, False))
"""The schemes through which the primitive controller is compared with the reference."""
ANGLE_TOL_DEG = 0.01
"""Largest angle difference from the reference within tolerance, deg."""
SETTLE_TOL_S = 0.05
"""Largest settling-time difference from the reference within tolerance, s."""
CAP_TOL_S = 0.35
"""Largest difference of any machine's time at the cap from the reference's within tolerance,
s."""
CCT_TOL = 2e-3
"""Bisection tolerance of the critical clearing times, s."""
CCT_REFERENCE = ("rk4", 1.25e-4)
"""The fine reference of the critical clearing times: (scheme, step s)."""
LINE_FAULTS = {
    "29 trip 28-29": Contingency(29, TripBranch(28, 29, at=1.1, circuit=1), 1.0, 1.1),
    "29 trip 26-29": Contingency(29, TripBranch(26, 29, at=1.1, circuit=1), 1.0, 1.1),
    "16 trip 16-17": Contingency(16, TripBranch(16, 17, at=1.1, circuit=1), 1.0, 1.1),
    "2 trip 1-2": Contingency(2, TripBranch(1, 2, at=1.1, circuit=1), 1.0, 1.1),
}
"""The line faults of the CCT comparison (fault at 1 s, cleared by tripping the line)."""


def print_table(title: str, columns: tuple[str, ...], rows: list[list[str]]) -> None:
    """A Markdown table under its title (pasted as such into the docs)."""
    print(f"\n{title}\n")
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for row in rows:
        print("| " + " | ".join(map(str, row)) + " |")
    print()


def label(scheme: str, step: float, held: bool = False) -> str:
    """``ros2 1 ms`` (``, switches held`` with ``held``)."""
    return f"{scheme} {step * 1e3:g} ms" + (", switches held" if held else "")


@contextlib.contextmanager
def holding(held: bool) -> Iterator[None]:
    """With ``held``, the simulators built inside take ROS2 with every switch held at its value
    at the step's start for both stages (``FixedSteps(hold_switches=True)``, the rule the
    default is measured against; ``Simulator`` itself does not offer it)."""
    original = fixed_step.FixedSteps
    if held:
        fixed_step.FixedSteps = functools.partial(original, hold_switches=True)
    try:
        yield
    finally:
        fixed_step.FixedSteps = original


def simulator(loop, scenario, scheme: str, step: float, held: bool = False,  # noqa: ANN001
              **options: object) -> Simulator:
    """A 20 s simulator of the scheme at the step (switches held with ``held``)."""
    with holding(held):
        return Simulator(loop, scenario, T_END, DT, step=step, fixed_scheme=scheme, **options)


def timed_runs(sims: dict[str, Simulator], rounds: int) -> tuple[dict[str, Trajectory],
                                                                 dict[str, float]]:
    """Each simulator's trajectory and median wall time per run (s), interleaved by rounds."""
    times: dict[str, list[float]] = {name: [] for name in sims}
    trajectories = {}
    for _ in range(rounds):
        for name, sim in sims.items():
            start = time.perf_counter()
            trajectories[name] = sim.run()
            times[name].append(time.perf_counter() - start)
    return trajectories, {name: statistics.median(v) for name, v in times.items()}


def differences(traj: Trajectory, ref: Trajectory) -> tuple[float, float, float]:
    """Largest angle difference (deg), largest and 99th-percentile P_m difference (pu)."""
    dpm = np.abs(traj.pm - ref.pm)
    return (float(np.rad2deg(np.abs(traj.delta - ref.delta)).max()), float(dpm.max()),
            float(np.quantile(dpm, 0.99)))


def metrics(traj: Trajectory) -> tuple[list[int], list[float], float | None]:
    """Sign changes of P_m - P_m0 and time at the cap (s) per dynamic machine, settling (s)."""
    o = outcome(traj)
    cap = time_at_cap(traj)
    buses = list(o.pm_sign_changes)
    return [o.pm_sign_changes[b] for b in buses], [cap[b] for b in buses], o.settling_time_s


def within(traj: Trajectory, ref: Trajectory) -> tuple[bool, bool]:
    """Whether a run's angles, and its outcome metrics, are within the stated tolerances of the
    reference (module docstring)."""
    signs, cap, settle = metrics(traj)
    ref_signs, ref_cap, ref_settle = metrics(ref)
    settled = (settle is None) == (ref_settle is None) and (
        settle is None or abs(settle - ref_settle) <= SETTLE_TOL_S)
    return (differences(traj, ref)[0] <= ANGLE_TOL_DEG,
            bool(signs == ref_signs and settled
                 and max(abs(a - b) for a, b in zip(cap, ref_cap, strict=True)) <= CAP_TOL_S))


def overshoot(traj: Trajectory, loop) -> float | None:  # noqa: ANN001 - ClosedLoop
    """How far the exciters' regulator output goes beyond its upper limit, ``max(V_R -
    V_Rmax)`` (pu; negative when it stays below; None without exciters)."""
    model = loop.model
    if "vr" not in model.x_blocks:
        return None
    names = [model.x_names[k] for k in range(model.x.numel())][model.x_blocks["vr"]]
    vr = np.vstack([traj.states[name] for name in names])
    return float((vr - loop.p_base[model.p_blocks["VRmax"]][:, None]).max())


def _fmt_settle(value: float | None) -> str:
    return "not settled" if value is None else f"{value:.2f}"


def switching_loop(op, model: str, rounds: int) -> dict[str, float]:  # noqa: ANN001
    """Section 1 for one machine model; the wall time per run of each peer by label."""
    loop = closed_loop(op, model=model, control="adaptive")
    per_run: dict[str, list[float]] = {}
    for d in ("d1", "d2"):
        sc = op.case.scenario(d)
        refs = {label(*REFERENCE): REFERENCE} | ({label(*CHECK): CHECK}
                                                 if model == "classical" else {})
        ref_sims = {name: simulator(loop, sc, *peer) for name, peer in refs.items()}
        ref_runs, ref_times = timed_runs(ref_sims, 1)
        ref = ref_runs[label(*REFERENCE)]
        builds, sims = {}, {}
        for peer in PEERS[model]:
            start = time.perf_counter()
            sims[label(*peer)] = simulator(loop, sc, *peer)
            builds[label(*peer)] = time.perf_counter() - start
        runs, times = timed_runs(sims, rounds)
        base = times[label(*PEERS[model][0])]
        rows = []
        for name, traj in {**ref_runs, **runs}.items():
            signs, cap, settle = metrics(traj)
            angle, pm_max, pm_99 = differences(traj, ref)
            seconds = times.get(name, ref_times.get(name))
            verdicts = ["reference"] * 2 if traj is ref else [
                "yes" if ok else "no" for ok in within(traj, ref)]
            above = overshoot(traj, loop)
            rows.append([name, f"{angle:.4f}", f"{pm_max:.4f}", f"{pm_99:.1e}",
                         " ".join(map(str, signs)), " ".join(f"{v:.2f}" for v in cap),
                         _fmt_settle(settle), *verdicts,
                         *([] if above is None else [f"{above:.3f}"]),
                         f"{seconds * 1e3:.0f}", f"{seconds / base:.2f}"])
            per_run.setdefault(name, []).append(seconds)
        print_table(
            f"ne39 {d}, {model}, adaptive (anti-windup, limits), {T_END:g} s: fixed steps "
            f"against {label(*REFERENCE)} (machines 1-10: sign changes of P_m - P_m0, time at "
            f"1.05 P_m0 in s)",
            ("run", "max abs d delta (deg)", "max abs d Pm (pu)", "p99 abs d Pm (pu)",
             "sign changes", "time at cap (s)", "settled (s)",
             f"angles within {ANGLE_TOL_DEG:g} deg", "metrics within tol.",
             *(["max V_R - V_Rmax (pu)"] if "vr" in loop.model.x_blocks else []),
             "ms/run", "ratio"),
            rows)
        print("  builds: " + ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in builds.items()))
    return {name: statistics.mean(v) for name, v in per_run.items()}


def smooth_law(op, rounds: int) -> None:  # noqa: ANN001
    """Section 2: the paper's smooth law through the fixed-step schemes against CVODES."""
    loop = closed_loop(op, control="adaptive", anti_windup=False)
    for d in ("d1", "d2"):
        sc = op.case.scenario(d)
        sims = {"CVODES rtol 1e-8 (default)": Simulator(loop, sc, T_END, DT)}
        sims |= {label(*peer): simulator(loop, sc, *peer, method="fixed")
                 for peer in SMOOTH_PEERS}
        exact = Simulator(loop, sc, T_END, DT, rtol=1e-10, atol=1e-10).run()
        runs, times = timed_runs(sims, rounds)
        base = times[label(*SMOOTH_PEERS[0])]
        rows = []
        for name, traj in runs.items():
            angle, pm_max, pm_99 = differences(traj, exact)
            late = traj.t >= 10.0
            late_angle = float(np.rad2deg(np.abs(traj.delta[late] - exact.delta[late])).max())
            rows.append([name, f"{angle:.4f}", f"{late_angle:.4f}", f"{pm_max:.4f}",
                         f"{pm_99:.1e}", f"{times[name] * 1e3:.0f}",
                         f"{times[name] / base:.2f}"])
        print_table(
            f"ne39 {d}, classical, the paper's law (no anti-windup, limits on), {T_END:g} s: "
            "against CVODES at rtol = atol = 1e-10",
            ("run", "max abs d delta (deg)", "after 10 s", "max abs d Pm (pu)",
             "p99 abs d Pm (pu)", "ms/run", "ratio"), rows)


def primitive(rounds: int) -> None:
    """Section 3: the primitive controller's sign(s) through the schemes (d1, 20 s), at the
    case's damping and at D = 5 pu (M/D 1-20 s), where the solution slides on s = 0."""
    for damping in (None, 5.0):
        op = operating_point(load_case("ne39") if damping is None
                             else load_case("ne39", damping=damping))
        loop = closed_loop(op, control="primitive")
        sc = op.case.scenario("d1")
        ref = simulator(loop, sc, *REFERENCE).run()
        sims = {label(*peer): simulator(loop, sc, *peer) for peer in PRIMITIVE_PEERS}
        runs, times = timed_runs(sims, rounds)
        base = times[label(*PRIMITIVE_PEERS[0])]
        rows = []
        for name, traj in runs.items():
            angle, pm_max, pm_99 = differences(traj, ref)
            rows.append([name, f"{angle:.4f}", f"{pm_99:.1e}", f"{times[name] * 1e3:.0f}",
                         f"{times[name] / base:.2f}"])
        print_table(f"ne39 d1, classical, primitive control, "
                    f"{'D = 1 pu' if damping is None else f'D = {damping:g} pu'}, {T_END:g} s: "
                    f"against {label(*REFERENCE)}",
                    ("run", "max abs d delta (deg)", "p99 abs d Pm (pu)", "ms/run", "ratio"),
                    rows)


def clearing_times(op, quick: bool) -> None:  # noqa: ANN001
    """Section 3: critical clearing times by the engine with each scheme."""
    schemes = (("rk4", 1e-3), ("ros2", 1e-3), CCT_REFERENCE)
    cases = [("classical", name, c) for name, c in LINE_FAULTS.items()]
    if not quick:
        cases += [("two-axis", d, op.case.scenario(d)) for d in ("d1", "d2")]
    engines: dict[tuple[str, str], ClearingTimeSearch] = {}
    rows, seconds = [], {label(*s): 0.0 for s in schemes}
    for model, name, contingency in cases:
        row = [model, name]
        found = {}
        for scheme, step in schemes:
            key = (model, label(scheme, step))
            if key not in engines:
                engines[key] = ClearingTimeSearch(op, control="adaptive", model=model,
                                                  tol=CCT_TOL, step=step, fixed_scheme=scheme)
            start = time.perf_counter()
            result = engines[key].search(contingency)
            elapsed = time.perf_counter() - start
            seconds[label(scheme, step)] += elapsed
            found[scheme, step] = result.cct_s
            cct = f"> {result.cct_s:.3f}" if result.stable_at_longest else f"{result.cct_s:.3f}"
            row += [cct, f"{elapsed * 1e3:.0f}"]
        today, new = found[schemes[0]], found[schemes[1]]
        row.append("yes" if abs(today - new) <= CCT_TOL else "no")
        rows.append(row)
    columns = ["model", "fault"]
    for s in schemes:
        columns += [f"{label(*s)} CCT (s)", "ms/search"]
    print_table(f"ne39 adaptive (anti-windup, limits) critical fault durations, bisection to "
                f"{CCT_TOL * 1e3:g} ms, t_end 10 s", (*columns, "ros2 within tol of rk4"), rows)
    base = seconds[label(*schemes[0])]
    print("  total search time: " + ", ".join(
        f"{k} {v:.2f} s ({v / base:.2f}x)" for k, v in seconds.items()))


def sensitivity_through_the_steps() -> None:
    """Section 5: the elasticity of ``angle_error`` to ``k1`` through each scheme's fixed steps
    (forward sensitivities of the held-switch scheme) against central differences of the same
    runs, on ne39 d1 (10 s) with the constants of ``grac certify ne39 --scenario d1 --auto``."""
    import tempfile

    from toolkit.certificates.build import CertifyOptions, proof_obligations
    from toolkit.certificates.build import certify as certify_case
    from toolkit.certificates.controller import load_certified_controller
    from toolkit.simulation.sensitivity import sensitivities
    from toolkit.verifier.schema import dump_certificate

    case = load_case("ne39")
    certificate = certify_case(case, CertifyOptions(scenario="d1", auto=True),
                               obligations=proof_obligations())
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "ne39-d1.json"
        path.write_text(dump_certificate(certificate), encoding="utf-8")
        parameters = load_certified_controller(path).parameters
    op = operating_point(case)
    loop = closed_loop(op, control="adaptive", **parameters)
    rows = []
    for scheme in ("rk4", "ros2"):
        sim = Simulator(loop, case.scenario("d1"), t_end=10.0, dt=DT, fixed_scheme=scheme)
        result = sensitivities(sim, "k1")
        J = result.metrics["angle_error"]
        k1 = loop.p_base[loop.model.p_blocks["k1"]]
        row = [label(scheme, 1e-3), f"{J:.6f}",
               f"{float(result.gradient['angle_error'][0]) * k1[0] / J:.4g}"]
        for h in (1e-2, 1e-3, 1e-4):
            values = []
            for sign in (1, -1):
                p = loop.set(loop.p_base, "k1", k1 * (1 + sign * h))
                values.append(sim.run(p_base=p).quadratures["angle_error"])
            row.append(f"{(values[0] - values[1]) / (2 * h) / J:.4g}")
        rows.append(row)
    print_table("ne39 d1, 10 s, the default adaptive loop with the constants of grac certify ne39 "
                "--scenario d1 --auto: elasticity of angle_error to k1 (all machines)",
                ("steps", "angle_error (rad^2 s)", "forward sensitivity",
                 "central difference 1e-2", "1e-3", "1e-4"), rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="classical model only")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved timed runs")
    args = parser.parse_args()
    op = operating_point(load_case("ne39"))
    models = ("classical",) if args.quick else ("classical", "two-axis")
    for model in models:
        per_run = switching_loop(op, model, args.rounds)
        base = per_run[label(*PEERS[model][0])]
        print(f"{model}: mean wall time per 20 s run over d1 and d2: " + ", ".join(
            f"{name} {v * 1e3:.0f} ms ({v / base:.2f}x)" for name, v in per_run.items()))
    smooth_law(op, args.rounds)
    primitive(args.rounds)
    clearing_times(op, args.quick)
    sensitivity_through_the_steps()


if __name__ == "__main__":
    main()
