"""The trade-off between control effort and clearing time: a sweep of the trade-off weight.

For every weight ``w`` in [0, 1] the design problem ``(1 - w) E / E_ref + w T / T_ref``
(:mod:`toolkit.design.problem`: the effort on the design scenarios against their stressed
swing, the CCT's surrogate) is solved, each from the previous weight's design and the defaults
(warm starts), under the same certificate constraints; every point is then evaluated honestly in
the applied loop: its total effort on the design scenarios and its smallest critical clearing
time over a set of contingencies (the held-out ones by default). The default constants and the
tuned stabiliser are evaluated the same way, as reference points of the figure
(:func:`pareto_figure`).

Cost: per weight one design (its local runs) and one CCT search per contingency (one run when
the longest fault is stable, else about 11), O(weights x (design + contingencies)).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from toolkit.cases.case import Case
from toolkit.design.baselines import (
    ControllerSpec,
    default_controller,
    designed_controller,
    round_values,
)
from toolkit.design.evaluate import APPLIED, clearing_times, run_metrics
from toolkit.design.optimise import multistart
from toolkit.design.problem import DesignOptions, DesignProblem
from toolkit.network.operating_point import OperatingPoint

__all__ = ["ParetoPoint", "pareto_figure", "pareto_sweep"]


@dataclass(frozen=True)
class ParetoPoint:
    """One point of the sweep (or a reference controller).

    Attributes
    ----------
    label : str
        ``w = 0.25`` or the reference's name.
    weight : float or None
        The trade-off weight (None for a reference).
    effort : float
        Total effort on the design scenarios, applied loop, pu^2 s.
    cct : float
        Smallest critical fault duration over the contingencies, applied loop, s.
    values : dict of str to numpy.ndarray
        The controller's values per machine (adaptive controllers; empty otherwise).
    status : str
        The local solver's outcome (``converged``, ``not converged: ...``) or ``reference``.
    """

    label: str
    weight: float | None
    effort: float
    cct: float
    values: dict
    status: str

    def as_json(self) -> dict:
        """As a JSON-ready dict."""
        return {"label": self.label, "weight": self.weight,
                "effort": self.effort if math.isfinite(self.effort) else None,
                "cct": self.cct if math.isfinite(self.cct) else None,
                "values": {k: np.asarray(v).tolist() for k, v in self.values.items()},
                "status": self.status}


def _evaluate(op: OperatingPoint, spec: ControllerSpec, scenarios: Sequence[str],
              contingencies: Sequence[str], options: DesignOptions, settings: dict,
              workers: int) -> tuple[float, float]:
    limits = {"pm_min": options.pm_min, "pm_max_ratio": options.pm_max_ratio}
    runs = run_metrics(op, [spec], scenarios, APPLIED, options.t_end, options.dt, **limits,
                       workers=workers)[spec.name]
    times = clearing_times(op, [spec], contingencies, **settings, **limits,
                           workers=workers)[spec.name]
    return float(sum(r.effort for r in runs)), float(min(times)) if times else math.nan


def pareto_sweep(case: Case, scenarios: Sequence[str], contingencies: Sequence[str],
                 weights: Sequence[float] = (0.0, 0.25, 0.5, 0.75, 1.0),
                 options: DesignOptions | None = None, *, t_end: float = 10.0,
                 max_duration: float = 1.0, cct_tol: float = 2e-3,
                 references: Sequence[ControllerSpec] = (), workers: int = 1,
                 progress: Callable[[str], None] | None = None) -> list[ParetoPoint]:
    """The sweep (module docstring): references first, then one point per weight.

    Parameters
    ----------
    case : Case
        The case.
    scenarios : sequence of str
        The design scenarios.
    contingencies : sequence of str
        Where the smallest CCT is taken (e.g. the held-out contingencies).
    weights : sequence of float
        Trade-off weights in [0, 1].
    options : DesignOptions
        The design's options (``objective`` and ``cct_weight`` are set per weight).
    t_end, max_duration, cct_tol : float
        The clearing-time search's horizon, longest fault and tolerance, s.
    references : sequence of ControllerSpec
        Controllers evaluated as references (default: the default constants).
    workers : int
        Processes for the evaluation's runs.
    progress : callable, optional
        Called with a line of text per point.
    """
    from toolkit.design.constraints import certificate_needs
    from toolkit.network.operating_point import operating_point

    options = options or DesignOptions()
    say = progress or (lambda _text: None)
    op = operating_point(case)
    settings = {"t_end": t_end, "max_duration": max_duration, "cct_tol": cct_tol}
    needs = certificate_needs(case, scenarios, options.d_range_pu, options.theta_deg)
    points = []
    for spec in (references or [default_controller()]):
        effort, cct = _evaluate(op, spec, scenarios, contingencies, options, settings, workers)
        points.append(ParetoPoint(spec.name, None, effort, cct,
                                  spec.values(needs.buses.size) if spec.control == "adaptive"
                                  else {}, "reference"))
        say(f"{spec.name}: effort {effort:.4g} pu^2 s, smallest CCT {cct:.4g} s")
    previous = None
    for w in weights:
        problem = DesignProblem(case, op, scenarios, replace(options, cct_weight=float(w)),
                                needs)
        starts = [("defaults", problem.space.pack(problem.start))]
        if previous is not None:
            starts.insert(0, ("previous weight", problem.space.pack(previous)))
        result = multistart(problem, len(starts), options.screen_iterations,
                            options.iterations, options.seed, points=starts)
        values = round_values(problem.space.unpack(result.best.x), problem.space.lower,
                              problem.space.upper)
        previous = values
        best = result.best
        status = "converged" if best.converged else f"not converged: {best.message}"
        effort, cct = _evaluate(op, designed_controller(values), scenarios, contingencies,
                                options, settings, workers)
        points.append(ParetoPoint(f"w = {w:g}", float(w), effort, cct, values, status))
        say(f"w = {w:g}: effort {effort:.4g} pu^2 s, smallest CCT {cct:.4g} s ({status})")
    return points


def pareto_figure(points: Sequence[ParetoPoint], path: str | Path | None = None,  # noqa: ANN201
                  title: str = "", max_duration: float | None = None):
    """Effort (design scenarios) against the smallest CCT, the sweep as a line, references as
    markers; with ``max_duration`` a dotted line where the CCT search stops (a point on it has
    a CCT of at least that). Drawn with the active matplotlib backend; written atomically given
    a path."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.6, 4.0))
    sweep = [p for p in points if p.weight is not None]
    if sweep:
        ax.plot([p.effort for p in sweep], [p.cct for p in sweep], "-o", color="tab:blue",
                label="designed (trade-off weight w)")
        labels: dict[tuple[float, float], list[str]] = {}
        for p in sweep:  # one label per point drawn: weights giving one design share it
            labels.setdefault((round(p.effort, 6), round(p.cct, 6)), []).append(f"{p.weight:g}")
        for (effort, cct), weights in labels.items():
            ax.annotate(", ".join(weights), (effort, cct), textcoords="offset points",
                        xytext=(4, 4), fontsize=7)
    styles = iter((("s", "tab:red"), ("D", "tab:orange"), ("^", "tab:green"),
                   ("v", "tab:purple"), ("P", "tab:brown")))
    for p in points:
        if p.weight is None:
            marker, color = next(styles, ("x", "black"))
            ax.plot([p.effort], [p.cct], marker, color=color, linestyle="none", label=p.label)
    if max_duration is not None:
        ax.axhline(max_duration, color="0.6", linestyle=":", linewidth=1,
                   label="longest fault searched")
    ax.set_xlabel("effort on the design scenarios (pu$^2$ s)")
    ax.set_ylabel("smallest critical fault duration (s)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    if path is not None:
        from toolkit.atomic import save_figure_atomic

        save_figure_atomic(fig, path, dpi=150)
    return fig
