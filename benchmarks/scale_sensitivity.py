"""Benchmark: the cost of sensitivities in nominal runs, forward against adjoint, as N grows.

Run ``python benchmarks/scale_sensitivity.py`` (about a minute: ne39 and ne39x5, N = 10 and 50)
or with ``--large`` to add ne39x20 (N = 200); ``--write-docs`` also writes the table to
``docs/generated/sensitivity_benchmark.md``. Each row times,
on one built :class:`~toolkit.simulation.integrate.Simulator` (disturbance d1, classical model,
adaptive control, 10 s every 0.01 s, default tolerances):

- the nominal run (``Simulator.run``, median of repeats);
- the gradient of one metric (``angle_error`` unless told) with respect to the parameters, from
  the second call on (the derivative functions are built on the first call and cached: that
  one-time cost is reported apart);
- their ratio: the gradient's cost in nominal runs.

Goals (issue 11): every machine's ``k1`` and ``k2`` (2N parameters) by the adjoint in at most 10
nominal runs at N = 200; ne39's five gains by the forward mode in at most 3.

``benchmarks/scale.py`` imports :func:`measure_gradient` (and :func:`machine_gains`) from here.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from dataclasses import dataclass
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from toolkit.benchmarking import median_time  # noqa: E402
from toolkit.cases import Case, load_case  # noqa: E402
from toolkit.model.closed_loop import closed_loop  # noqa: E402
from toolkit.network import operating_point  # noqa: E402
from toolkit.simulation.integrate import Simulator  # noqa: E402
from toolkit.simulation.sensitivity import sensitivities  # noqa: E402

FIVE_GAINS = "k1,k2,epsilon,beta,c_max"
"""The five controller gains of the forward-mode goal (common values of all machines)."""


@dataclass(frozen=True)
class GradientTiming:
    """One measurement of a gradient's cost.

    Attributes
    ----------
    case : str
        Case name.
    machines : int
        Number of machines N.
    parameters : int
        Number of parameters differentiated with respect to.
    method : str
        ``forward`` or ``adjoint``.
    metric : str
        The differentiated metric.
    build_s : float
        Building the simulator, s.
    derivative_build_s : float
        The first gradient call minus a later one: building the derivative functions, s.
    gradient_s : float
        One gradient (with the nominal values), median of repeats after the first call, s.
    nominal_s : float
        One nominal run (``Simulator.run``), median of repeats, s.
    ratio : float
        ``gradient_s / nominal_s``: the gradient's cost in nominal runs.
    peak_rss_gb : float
        Peak resident memory of the process so far, GB.
    value : float
        The metric's value (its unit in :data:`toolkit.simulation.sensitivity.METRIC_UNITS`).
    """

    case: str
    machines: int
    parameters: int
    method: str
    metric: str
    build_s: float
    derivative_build_s: float
    gradient_s: float
    nominal_s: float
    ratio: float
    peak_rss_gb: float
    value: float


def machine_gains(sim: Simulator) -> list[str]:
    """``k1@BUS`` and ``k2@BUS`` of every controlled machine of a simulator (2N names)."""
    buses = sim.loop.model.dynamic_buses
    return [f"k1@{bus}" for bus in buses] + [f"k2@{bus}" for bus in buses]


def _peak_rss_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # kB on Linux


def build_simulator(case: str | Case, scenario: str = "d1",
                    t_end: float = 10.0) -> tuple[Simulator, float]:
    """The benchmark's simulator of a case (adaptive control, classical model, 0.01 s samples)
    and the seconds its build took (operating point included)."""
    start = time.perf_counter()
    resolved = load_case(case) if isinstance(case, str) else case
    op = operating_point(resolved)
    sim = Simulator(closed_loop(op, control="adaptive"), resolved.scenario(scenario),
                    t_end=t_end, dt=0.01)
    return sim, time.perf_counter() - start


def measure_gradient(
    case: str | Case,
    wrt: str | list[str] | None = None,
    method: str = "adjoint",
    metric: str = "angle_error",
    scenario: str = "d1",
    t_end: float = 10.0,
    repeats: int = 3,
    sim: Simulator | None = None,
) -> GradientTiming:
    """Time the gradient of one metric against the nominal run on one simulator.

    Parameters
    ----------
    case : str or Case
        A built-in case name (``ne39``, ``ne39x20``) or a case.
    wrt : str or list of str, optional
        The parameters; every machine's ``k1`` and ``k2`` (:func:`machine_gains`) by default.
    method : str
        ``forward`` or ``adjoint``.
    metric : str
        The metric whose gradient is timed (the only one computed).
    scenario : str
        A scenario of the case.
    t_end : float
        Simulated time, s (sampled every 0.01 s).
    repeats : int
        Timed repeats of the nominal run and of the gradient (medians).
    sim : Simulator, optional
        A simulator of the case already built (:func:`build_simulator`; then ``build_s`` is 0).

    Returns
    -------
    GradientTiming
        The times, their ratio and the peak memory.
    """
    build = 0.0
    if sim is None:
        sim, build = build_simulator(case, scenario, t_end)
    names = machine_gains(sim) if wrt is None else wrt
    nominal, _ = median_time(sim.run, repeats=repeats)

    def gradient():
        return sensitivities(sim, names, method=method, metrics=(metric,))

    start = time.perf_counter()
    result = gradient()
    first = time.perf_counter() - start
    seconds, result = median_time(gradient, repeats=repeats, warmup=False)
    return GradientTiming(
        case=case if isinstance(case, str) else case.name,
        machines=len(sim.loop.model.dynamic_buses),
        parameters=len(result.directions),
        method=method,
        metric=metric,
        build_s=build,
        derivative_build_s=max(first - seconds, 0.0),
        gradient_s=seconds,
        nominal_s=nominal,
        ratio=seconds / nominal,
        peak_rss_gb=_peak_rss_gb(),
        value=result.metrics[metric],
    )


def main(argv: list[str] | None = None) -> None:
    """Print the table (and the goals met or missed)."""
    from rich.console import Console
    from rich.table import Table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--large", action="store_true", help="also ne39x20 (N = 200)")
    parser.add_argument("--write-docs", action="store_true",
                        help="also write docs/generated/sensitivity_benchmark.md")
    args = parser.parse_args(argv)
    plan = [("ne39", FIVE_GAINS, "forward", 3.0), ("ne39", FIVE_GAINS, "adjoint", None),
            ("ne39", None, "forward", None), ("ne39", None, "adjoint", None),
            ("ne39x5", None, "adjoint", None)]
    if args.large:
        plan.append(("ne39x20", None, "adjoint", 10.0))
    rows = []
    sims: dict[str, tuple[Simulator, float]] = {}
    for name, wrt, method, goal in plan:
        if name not in sims:
            sims = {name: build_simulator(name)}  # one large simulator alive at a time
        sim, build = sims[name]
        timing = measure_gradient(name, wrt, method, sim=sim)
        verdict = "" if goal is None else ("met" if timing.ratio <= goal else "missed") + \
            f" (<= {goal:g})"
        rows.append((name, timing.machines, timing.parameters, method, f"{build:.2f}",
                     f"{timing.derivative_build_s:.2f}", f"{timing.nominal_s * 1e3:.1f}",
                     f"{timing.gradient_s * 1e3:.1f}", f"{timing.ratio:.1f}", verdict,
                     f"{timing.peak_rss_gb:.2f}"))
    table = Table(title="gradient of angle_error over 10 s of d1, in nominal runs")
    for column in ("case", "N", "parameters", "method", "build (s)", "derivative build (s)",
                   "nominal (ms)", "gradient (ms)", "nominal runs", "goal", "peak RSS (GB)"):
        table.add_column(column, justify="right")
    for row in rows:
        table.add_row(*map(str, row))
    Console(width=160).print(table)
    if args.write_docs:
        lines = ["| case | N | parameters | method | derivative build (s) | nominal run (ms) | "
                 "gradient (ms) | nominal runs | goal |", "|---|---|---|---|---|---|---|---|---|"]
        for row in rows:
            name, n, count, method, _, derivative, nominal, gradient, ratio, goal, _ = row
            lines.append(f"| {name} | {n} | {count} | {method} | {derivative} | {nominal} | "
                         f"{gradient} | {ratio} | {goal} |")
        out = Path(__file__).resolve().parents[1] / "docs" / "generated" / \
            "sensitivity_benchmark.md"
        out.write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
