"""Figures of the admissible gain regions, with the paper's claimed region overlaid.

One panel per machine in the ``(k1, k2)`` plane: our region (exact, shaded), the paper's
``k1 > 0, k2 > max |d|`` (hatched outline), and the sample points where the two disagree:
red crosses where the paper admits gains the Lyapunov argument does not cover, blue dots where
ours admits gains the paper excludes. The window is scaled to where the two boundaries differ
(``k1`` up to ``D max|d| / M``, where ``D d^2 / (4 M k1)`` has fallen to ``|d| / 4``).
The chosen gains (by default those maximising the certified ``V_1`` dissipation rate, as
``grac gains`` reports them) are marked with a star; when they lie outside that window the
``k1`` axis becomes logarithmic and reaches them. Gains and ``d`` are on the system base
(pu/rad, pu s/rad), as :class:`~toolkit.gains.region.GainProblem` holds them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from toolkit.gains.region import (
    GainProblem,
    admissible,
    k2_infimum,
    paper_admissible,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["window", "difference_points", "plot_region", "plot_regions", "chosen_gains"]


def window(M: float, D: float, d_lo: float, d_hi: float) -> tuple[float, float, float]:
    """``(k1_max, k2_min, k2_max)`` of a panel: where the boundaries of the regions differ."""
    dmax = max(abs(d_lo), abs(d_hi), 1e-12)
    k1 = D * dmax / M
    return k1, -1.5 * dmax, 3.0 * dmax


def difference_points(M: float, D: float, d_lo: float, d_hi: float,
                      samples: int = 41) -> dict[str, np.ndarray]:
    """Sample points of the panel's window classified: ``paper_only``, ``ours_only``, ``both``.

    Returns arrays of shape (m, 2) with ``(k1, k2)`` rows (pu/rad, pu s/rad).
    """
    k1_max, k2_lo, k2_hi = window(M, D, d_lo, d_hi)
    k1 = np.linspace(k1_max / samples, k1_max, samples)
    k2 = np.linspace(k2_lo, k2_hi, samples)
    K1, K2 = np.meshgrid(k1, k2)
    ours = admissible(K1, K2, M, D, d_lo, d_hi)
    paper = paper_admissible(K1, K2, d_lo, d_hi)
    pts = np.stack([K1.ravel(), K2.ravel()], axis=1)
    return {"paper_only": pts[(paper & ~ours).ravel()], "ours_only": pts[(ours & ~paper).ravel()],
            "both": pts[(ours & paper).ravel()]}


def plot_region(ax: Axes, M: float, D: float, d_lo: float, d_hi: float,
                title: str = "", gains: tuple[float, float] | None = None) -> dict[str, np.ndarray]:
    """Draw one machine's region on ``ax``; returns the classified sample points.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    M, D : float
        Inertia (pu s^2/rad) and nominal damping (pu s/rad), system base.
    d_lo, d_hi : float
        Damping deviation interval, pu s/rad (system base).
    title : str
        Panel title.
    gains : (float, float), optional
        Chosen ``(k1, k2)`` (pu/rad, pu s/rad) to mark with a star; the axes reach it (``k1``
        on a logarithmic axis when it lies beyond the window).
    """
    k1_max, k2_lo, k2_hi = window(M, D, d_lo, d_hi)
    k1_lo = k1_max / 400
    logarithmic = gains is not None and not (0 < gains[0] <= k1_max)
    if logarithmic:
        k1_top = max(k1_max, 2.0 * float(gains[0]))
        k1 = np.geomspace(k1_lo, k1_top, 600)
    else:
        k1_top = k1_max
        k1 = np.linspace(k1_lo, k1_max, 400)
    if gains is not None:
        k2_hi = max(k2_hi, 1.25 * float(gains[1]))
        k2_lo = min(k2_lo, float(gains[1]) - 0.25 * abs(float(gains[1])))
    boundary = np.clip(k2_infimum(k1, M, D, d_lo, d_hi), k2_lo, k2_hi)
    ax.fill_between(k1, boundary, k2_hi, color="tab:green", alpha=0.25, label="admissible (exact)")
    ax.plot(k1, boundary, color="tab:green")
    paper = max(abs(d_lo), abs(d_hi))
    ax.fill_between([k1_lo if logarithmic else 0, k1_top], [paper, paper], [k2_hi, k2_hi],
                    facecolor="none", edgecolor="tab:gray", hatch="//",
                    label="paper: k2 > max|d|")
    ax.axhline(paper, color="tab:gray", lw=1)
    pts = difference_points(M, D, d_lo, d_hi, samples=21)
    if len(pts["paper_only"]):
        ax.plot(*pts["paper_only"].T, "x", color="tab:red", ms=3, label="paper only (unsound)")
    if len(pts["ours_only"]):
        ax.plot(*pts["ours_only"].T, ".", color="tab:blue", ms=3, label="ours only")
    if gains is not None:
        ax.plot([gains[0]], [gains[1]], "*", color="k", ms=10, zorder=4,
                label="chosen gains")
    if logarithmic:
        ax.set_xscale("log")
        ax.set_xlim(k1_lo, k1_top)
    else:
        ax.set_xlim(0, k1_max)
    ax.set_ylim(k2_lo, k2_hi)
    ax.set_xlabel("k1 (pu/rad, system base)")
    ax.set_ylabel("k2 (pu s/rad, system base)")
    if title:
        ax.set_title(title, fontsize=9)
    return pts


def chosen_gains(problem: GainProblem) -> np.ndarray:
    """The gains maximising the certified ``V_1`` dissipation rate, ``(n, 2)``: ``k1`` (pu/rad)
    and ``k2`` (pu s/rad), system base (:func:`toolkit.gains.decay.optimal_decay`)."""
    from toolkit.gains.decay import optimal_decay

    opt = optimal_decay(problem.M, problem.D, problem.d_lo, problem.d_hi, problem.k1_max,
                        problem.k2_max)
    return np.column_stack([np.asarray(opt.k1, dtype=float), np.asarray(opt.k2, dtype=float)])


def plot_regions(problem: GainProblem, path: str | Path | None = None,
                 columns: int = 5,
                 gains: str | Sequence[tuple[float, float]] | np.ndarray | None = "optimal",
                 title: str = "") -> Figure:
    """One panel per machine of a :class:`GainProblem`; saved to ``path`` when given.

    Parameters
    ----------
    problem : GainProblem
        The machines' parameters (system base).
    path : path, optional
        Image file to write (atomically; the format from its suffix).
    columns : int
        Panels per row.
    gains : "optimal", sequence of (k1, k2) or None
        The chosen gains to mark, one ``(k1, k2)`` per machine (pu/rad, pu s/rad, system
        base); ``"optimal"`` marks :func:`chosen_gains`, None marks nothing.
    title : str
        Prefix of the figure title (the case name, say).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (drawn with the active backend; the library never chooses one).
    """
    import matplotlib.pyplot as plt

    n = len(problem)
    if isinstance(gains, str):
        if gains != "optimal":
            raise ValueError(f"gains must be 'optimal', one (k1, k2) per machine or None "
                             f"(got {gains!r})")
        marks = chosen_gains(problem)
    else:
        marks = None if gains is None else np.asarray(gains, dtype=float).reshape(-1, 2)
    if marks is not None and len(marks) != n:
        raise ValueError(f"one (k1, k2) per machine is needed ({n}, got {len(marks)})")
    cols = min(columns, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.8 * rows), squeeze=False)
    for k in range(rows * cols):
        ax = axes[k // cols][k % cols]
        if k >= n:
            ax.axis("off")
            continue
        mark = None if marks is None else (float(marks[k, 0]), float(marks[k, 1]))
        label = f"bus {problem.bus[k]}"
        if mark is not None:
            label += f": k1 = {mark[0]:.3g}, k2 = {mark[1]:.3g}"
        plot_region(ax, float(problem.M[k]), float(problem.D[k]), float(problem.d_lo[k]),
                    float(problem.d_hi[k]), title=label, gains=mark)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=5, fontsize=8)
    prefix = f"{title}: " if title else ""
    fig.suptitle(f"{prefix}admissible gains (system base) for d in [{problem.d_lo_pu:g}, "
                 f"{problem.d_hi_pu:g}] pu (machine base)", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    if path is not None:
        from toolkit.atomic import save_figure_atomic

        save_figure_atomic(fig, path, dpi=120)
    return fig
