"""The honest evaluation: every controller on the design scenarios and on the held-out ones.

Two loops are simulated:

- the **applied loop**, the loop a machine has: the P_m limits and the anti-windup rule on (the
  default of :func:`~toolkit.model.closed_loop.closed_loop`, fixed 1 ms RK4 steps since the rule
  switches). Every goal is judged on it;
- the **design model**: the same without the anti-windup rule (the paper's law with the limits;
  CVODES), the loop the optimiser differentiated, on the design scenarios, to show how far the
  two differ.

Per run (horizon ``t_end`` from t = 0): the effort ``pm_effort_sq`` (pu^2 s), the swing (the
largest deviation of a relative angle from the desired point, the adaptive loop's post-fault
equilibrium, rad), what the limits clipped (``pm_excess``, pu^2 s) and whether the machines kept
synchronism (no two more than 180 degrees apart). Per contingency with a fault, the critical
clearing time of the applied loop (:class:`~toolkit.simulation.clearing.ClearingTimeSearch`:
bisection to the study's tolerance, up to its longest fault; a CCT equal to the longest fault
searched means *at least* that).

Aggregates over a set of scenarios: the total effort, the largest swing, the smallest CCT.

Cost: a run of the applied loop is ``t_end / 1 ms`` RK4 steps (about 0.2 s for 10 s of ne39);
a CCT search one run when the longest fault is stable, else about 11 (about 2 s). ``workers > 1``
spreads the runs over forked processes (each builds its own loops; the operating point is
inherited, not sent): about ``workers`` times faster on as many free cores.
"""

from __future__ import annotations

import math
import multiprocessing
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.design.baselines import ControllerSpec
from toolkit.network.operating_point import OperatingPoint

__all__ = ["APPLIED", "DESIGN_MODEL", "RunMetrics", "aggregate", "available_workers",
           "clearing_times", "run_metrics"]

APPLIED = "applied"
"""The applied loop: P_m limits and anti-windup on."""
DESIGN_MODEL = "design model"
"""The design model: P_m limits on, anti-windup off (the paper's law)."""


@dataclass(frozen=True)
class RunMetrics:
    """One run's measurements (module docstring for the definitions).

    Attributes
    ----------
    scenario : str
        The scenario.
    effort : float
        pu^2 s.
    swing : float
        rad.
    excess : float
        pu^2 s.
    synchronous : bool
        No two machines more than 180 degrees apart during the run.
    failed : str or None
        Why the simulation failed, if it did (the numbers are then NaN).
    """

    scenario: str
    effort: float
    swing: float
    excess: float
    synchronous: bool
    failed: str | None = None

    def as_json(self) -> dict:
        """As a JSON-ready dict (NaN as None)."""
        def clean(v: float) -> float | None:
            return None if not math.isfinite(v) else float(v)

        return {"scenario": self.scenario, "effort": clean(self.effort),
                "swing": clean(self.swing), "excess": clean(self.excess),
                "synchronous": self.synchronous, "failed": self.failed}


def _run(op: OperatingPoint, spec: ControllerSpec, names: Sequence[str], loop: str,
         t_end: float, dt: float, limits: dict) -> list[RunMetrics]:
    from toolkit.design.objectives import DESIGN_QUADRATURES
    from toolkit.model.closed_loop import closed_loop
    from toolkit.simulation.integrate import SimulationFailed, Simulator

    anti_windup = loop == APPLIED
    built = closed_loop(op, control=spec.control, anti_windup=anti_windup,
                        quadratures=DESIGN_QUADRATURES, **limits, **spec.parameters)
    out = []
    for name in names:
        scenario = op.case.scenario(name)
        try:
            traj = Simulator(built, scenario, t_end=t_end, dt=dt,
                             method="auto" if anti_windup else "variable").run()
        except SimulationFailed as error:
            out.append(RunMetrics(name, math.nan, math.nan, math.nan, False, str(error)))
            continue
        ref = traj.column(traj.reference_bus)
        rel = traj.delta - traj.delta[:, [ref]]
        dev = np.abs(rel - rel[0])
        separation = traj.delta.max(axis=1) - traj.delta.min(axis=1)
        out.append(RunMetrics(name, float(traj.quadratures["pm_effort_sq"]),
                              float(np.max(dev)), float(traj.quadratures["pm_excess"]),
                              bool(np.all(separation <= math.pi))))
    return out


def _cct(op: OperatingPoint, spec: ControllerSpec, names: Sequence[str], settings: dict,
         limits: dict) -> list[float]:
    from toolkit.simulation.clearing import ClearingTimeSearch

    engine = ClearingTimeSearch(op, control=spec.control, t_end=settings["t_end"],
                                max_duration=settings["max_duration"], tol=settings["cct_tol"],
                                **limits, **spec.parameters)
    return [float(engine.search(op.case.scenario(name)).cct_s) for name in names]


# --- parallel runs: forked workers inherit the operating point ---------------------------

_SHARED: dict = {}


def _worker(job: tuple) -> list:
    kind, spec, names, args = job
    op = _SHARED["op"]
    if kind == "runs":
        return _run(op, spec, names, *args)
    return _cct(op, spec, names, *args)


def _chunks(names: Sequence[str], parts: int) -> list[list[str]]:
    parts = max(1, min(parts, len(names)))
    return [list(names[k::parts]) for k in range(parts)]


def _map(op: OperatingPoint, jobs: list[tuple], workers: int) -> list:
    """Each job's result, in order: serially, or over ``workers`` forked processes."""
    if workers <= 1 or len(jobs) <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        _SHARED["op"] = op
        try:
            return [_worker(job) for job in jobs]
        finally:
            _SHARED.clear()
    _SHARED["op"] = op
    try:
        context = multiprocessing.get_context("fork")
        with context.Pool(processes=workers) as pool:
            return pool.map(_worker, jobs, chunksize=1)
    finally:
        _SHARED.clear()


def _interleave(names: Sequence[str], parts: list[list[str]], results: list[list]) -> list:
    by_name = {}
    for part, result in zip(parts, results, strict=True):
        by_name.update(dict(zip(part, result, strict=True)))
    return [by_name[n] for n in names]


def _per_controller(op: OperatingPoint, specs: Sequence[ControllerSpec], names: Sequence[str],
                    kind: str, arguments: tuple, workers: int) -> dict[str, list]:
    """``kind`` jobs of every controller on every name, split over ``workers`` processes:
    ``{controller name: [result per name, in the order of names]}``."""
    parts = _chunks(names, max(1, workers))
    jobs = [(kind, spec, part, arguments) for spec in specs for part in parts]
    results = _map(op, jobs, workers)
    return {spec.name: _interleave(names, parts, results[k * len(parts):(k + 1) * len(parts)])
            for k, spec in enumerate(specs)}


def run_metrics(op: OperatingPoint, specs: Sequence[ControllerSpec], names: Sequence[str],
                loop: str = APPLIED, t_end: float = 10.0, dt: float = 0.01,
                pm_min: float = 0.0, pm_max_ratio: float = 1.05, workers: int = 1
                ) -> dict[str, list[RunMetrics]]:
    """Every controller on every scenario (module docstring): ``{controller name: [metrics]}``.

    ``loop`` is :data:`APPLIED` or :data:`DESIGN_MODEL`.
    """
    if loop not in (APPLIED, DESIGN_MODEL):
        raise ValueError(f"unknown loop {loop!r}")
    names = list(names)
    if not names:
        return {spec.name: [] for spec in specs}
    limits = {"limits": True, "pm_min": pm_min, "pm_max_ratio": pm_max_ratio}
    return _per_controller(op, specs, names, "runs", (loop, t_end, dt, limits), workers)


def clearing_times(op: OperatingPoint, specs: Sequence[ControllerSpec], names: Sequence[str],
                   t_end: float, max_duration: float, cct_tol: float, pm_min: float = 0.0,
                   pm_max_ratio: float = 1.05, workers: int = 1) -> dict[str, list[float]]:
    """The applied loop's critical fault duration (s) of every controller on every contingency
    (capped at ``max_duration``: a value equal to it means at least that)."""
    names = list(names)
    if not names:
        return {spec.name: [] for spec in specs}
    limits = {"limits": True, "pm_min": pm_min, "pm_max_ratio": pm_max_ratio}
    settings = {"t_end": t_end, "max_duration": max_duration, "cct_tol": cct_tol}
    return _per_controller(op, specs, names, "cct", (settings, limits), workers)


def aggregate(metrics: Sequence[RunMetrics], objective: str) -> float:
    """The objective over a set of runs: total effort, largest swing (NaN when a run failed)."""
    if not metrics:
        return math.nan
    if objective == "effort":
        return float(sum(m.effort for m in metrics))
    if objective == "swing":
        return float(max(m.swing for m in metrics))
    raise ValueError(f"the {objective!r} objective is aggregated from clearing times")


def available_workers() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)
