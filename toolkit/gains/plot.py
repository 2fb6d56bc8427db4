"""Figures of the admissible gain regions, with the paper's claimed region overlaid.

One panel per machine in the ``(k1, k2)`` plane: our region (exact, shaded), the paper's
``k1 > 0, k2 > max |d|`` (hatched outline), and the sample points where the two disagree:
red crosses where the paper admits gains the Lyapunov argument does not cover, blue dots where
ours admits gains the paper excludes. The window is scaled to where the two boundaries differ
(``k1`` up to ``D max|d| / M``, where ``D d^2 / (4 M k1)`` has fallen to ``|d| / 4``).
"""

from __future__ import annotations

import math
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

__all__ = ["window", "difference_points", "plot_region", "plot_regions"]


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
                title: str = "") -> dict[str, np.ndarray]:
    """Draw one machine's region on ``ax``; returns the classified sample points."""
    k1_max, k2_lo, k2_hi = window(M, D, d_lo, d_hi)
    k1 = np.linspace(k1_max / 400, k1_max, 400)
    boundary = np.clip(k2_infimum(k1, M, D, d_lo, d_hi), k2_lo, k2_hi)
    ax.fill_between(k1, boundary, k2_hi, color="tab:green", alpha=0.25, label="admissible (exact)")
    ax.plot(k1, boundary, color="tab:green")
    paper = max(abs(d_lo), abs(d_hi))
    ax.fill_between([0, k1_max], [paper, paper], [k2_hi, k2_hi], facecolor="none",
                    edgecolor="tab:gray", hatch="//", label="paper: k2 > max|d|")
    ax.axhline(paper, color="tab:gray", lw=1)
    pts = difference_points(M, D, d_lo, d_hi, samples=21)
    if len(pts["paper_only"]):
        ax.plot(*pts["paper_only"].T, "x", color="tab:red", ms=3, label="paper only (unsound)")
    if len(pts["ours_only"]):
        ax.plot(*pts["ours_only"].T, ".", color="tab:blue", ms=3, label="ours only")
    ax.set_xlim(0, k1_max)
    ax.set_ylim(k2_lo, k2_hi)
    ax.set_xlabel("k1 (pu/rad)")
    ax.set_ylabel("k2 (pu s/rad)")
    if title:
        ax.set_title(title, fontsize=9)
    return pts


def plot_regions(problem: GainProblem, path: str | Path | None = None,
                 columns: int = 5) -> Figure:
    """One panel per machine of a :class:`GainProblem`; saved to ``path`` when given."""
    import matplotlib.pyplot as plt

    n = len(problem)
    cols = min(columns, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.8 * rows), squeeze=False)
    for k in range(rows * cols):
        ax = axes[k // cols][k % cols]
        if k >= n:
            ax.axis("off")
            continue
        plot_region(ax, float(problem.M[k]), float(problem.D[k]), float(problem.d_lo[k]),
                    float(problem.d_hi[k]), title=f"bus {problem.bus[k]}")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8)
    fig.suptitle(f"Admissible gains for d in [{problem.d_lo_pu:g}, {problem.d_hi_pu:g}] pu "
                 "(machine base)", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    if path is not None:
        from toolkit.atomic import save_figure_atomic

        save_figure_atomic(fig, path, dpi=120)
    return fig
