"""Simulator build and run at scale: the replicated New England family, N = 10 to 1000 machines.

Run: ``python benchmarks/scale_simulation.py [copies ...]`` (default 1 5 20 100, i.e. N = 10,
50, 200, 1000; the 1000-machine case takes about a minute). Each size is measured in a fresh
subprocess, so the peak memory (``ru_maxrss``) is that size's alone.

``measure_build(case)`` and ``measure_run(case, t_end)`` return seconds and peak MB and can be
imported (``benchmarks/scale.py`` does). What is measured, for the classical model with the
adaptive controller and scenario d1:

- build: the closed loop (``closed_loop``, formulation ``auto``: sparse from
  :data:`~toolkit.model.closed_loop.SPARSE_FROM` machines) and the ``Simulator`` (one integrator
  per segment), from a solved operating point;
- run: one ``Simulator.run`` of ``t_end`` s at the default tolerances (rtol = atol = 1e-8) and
  0.01 s samples, after the build.

Goals (issue 11): build <= 5 s and <= 1 GB at N = 200; a 20 s d1 run at N = 1000 in <= 30 s
and <= 4 GB. The peak memory is that of the whole process (Python, pandapower, the case).
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

GOALS = {"build_s": (200, 5.0), "build_mb": (200, 1024.0), "run_s": (1000, 30.0),
         "run_mb": (1000, 4096.0)}
"""Goal per quantity: (machines it applies to, limit)."""


@dataclass(frozen=True)
class Measurement:
    """One size's measurement.

    Attributes
    ----------
    case : str
        Case name.
    machines : int
        Number of machines N.
    network : str
        Network formulation used (``reduced`` or ``sparse``).
    setup_s : float
        Case loading and power flow, s.
    build_s : float
        Closed loop and simulator build, s.
    run_s : float
        One run, s (nan when not run).
    peak_mb : float
        Peak resident memory of the process, MB.
    """

    case: str
    machines: int
    network: str
    setup_s: float
    build_s: float
    run_s: float
    peak_mb: float


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _build(case: str, t_end: float):  # noqa: ANN202 - (op, simulator, seconds)
    from toolkit.cases import load_case
    from toolkit.model.closed_loop import closed_loop
    from toolkit.network import operating_point
    from toolkit.simulation.integrate import Simulator

    start = time.perf_counter()
    op = operating_point(load_case(case))
    setup = time.perf_counter() - start
    start = time.perf_counter()
    loop = closed_loop(op, control="adaptive")
    sim = Simulator(loop, op.case.scenario("d1"), t_end, 0.01)
    return sim, setup, time.perf_counter() - start


def measure_build(case: str, t_end: float = 20.0) -> tuple[float, float]:
    """Build time (s) and peak memory (MB) of the simulator of ``case``, in this process.

    Run it in a fresh process for a meaningful peak (:func:`measure` does).
    """
    _, _, seconds = _build(case, t_end)
    return seconds, _peak_mb()


def measure_run(case: str, t_end: float = 20.0) -> tuple[float, float]:
    """Time (s) of one ``t_end`` s run of scenario d1 after the build, and peak memory (MB)."""
    sim, _, _ = _build(case, t_end)
    start = time.perf_counter()
    sim.run()
    return time.perf_counter() - start, _peak_mb()


def _measure_here(case: str, t_end: float, run: bool) -> Measurement:
    sim, setup, build = _build(case, t_end)
    build_mb = _peak_mb()
    seconds = float("nan")
    if run:
        start = time.perf_counter()
        sim.run()
        seconds = time.perf_counter() - start
    model = sim.loop.model
    return Measurement(case, len(model.buses), model.network, setup, build,
                       seconds, max(build_mb, _peak_mb()))


def measure(case: str, t_end: float = 20.0, run: bool = True) -> Measurement:
    """:func:`measure_build` and :func:`measure_run` of one case in a fresh subprocess."""
    out = subprocess.run(
        [sys.executable, __file__, "--one", case, str(t_end), "1" if run else "0"],
        capture_output=True, text=True, check=True,
    )
    return Measurement(**json.loads(out.stdout.strip().splitlines()[-1]))


def measure_build_only(case: str) -> Measurement:
    """The build alone in a fresh subprocess (its peak memory is the build's)."""
    return measure(case, run=False)


def main(argv: list[str]) -> None:
    if argv[:1] == ["--one"]:
        case, t_end, run = argv[1], float(argv[2]), argv[3] == "1"
        print(json.dumps(asdict(_measure_here(case, t_end, run))))
        return
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from toolkit.cli.output import print_table

    copies = [int(a) for a in argv] or [1, 5, 20, 100]
    rows = []
    for k in copies:
        build = measure_build_only(f"ne39x{k}")
        full = measure(f"ne39x{k}")
        rows.append((build.machines, build.network, f"{build.setup_s:.1f}", f"{build.build_s:.2f}",
                     f"{build.peak_mb:.0f}", f"{full.run_s:.2f}", f"{full.peak_mb:.0f}"))
        print(f"N = {build.machines}: build {build.build_s:.2f} s / {build.peak_mb:.0f} MB, "
              f"20 s d1 run {full.run_s:.2f} s / {full.peak_mb:.0f} MB", flush=True)
    print_table(
        "replicated ne39, classical adaptive, d1 20 s, rtol = atol = 1e-8 (goals: N = 200 build "
        "<= 5 s, <= 1 GB; N = 1000 run <= 30 s, <= 4 GB)",
        ("N", "network", "case + power flow (s)", "build (s)", "build peak (MB)",
         "run (s)", "run peak (MB)"),
        rows,
    )


if __name__ == "__main__":
    main(sys.argv[1:])
