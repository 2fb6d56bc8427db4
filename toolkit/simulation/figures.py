"""Figures: a trajectory's angles and mechanical powers, and the paper's Figs 2-4 layout.

The paper plots rotor angles relative to machine 10 (bus 39) in degrees and mechanical powers in
pu of the 100 MVA base against time in s; Fig. 2 is disturbance 1 without control, with the
primitive control and its P_m; Fig. 3 the same with the adaptive control; Fig. 4 disturbance 2
without control, with adaptive control and its P_m (machines 8 and 9).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from toolkit.simulation.trajectory import Trajectory

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def _label(traj: Trajectory, bus: int) -> str:
    return f"machine at bus {bus}"


def plot_trajectory(
    traj: Trajectory, path: str | Path | None = None, buses: Sequence[int] | None = None
) -> Figure:
    """Relative angles (degrees) and mechanical powers (pu) of a trajectory.

    Parameters
    ----------
    traj : Trajectory
        The run.
    path : path, optional
        PNG file to write.
    buses : sequence of int, optional
        Machines to show (all dynamic machines but the reference by default).
    """
    import matplotlib.pyplot as plt

    shown = list(buses) if buses else [b for b in traj.buses if b != traj.reference_bus]
    rel = np.rad2deg(traj.relative_angles())
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for bus in shown:
        k = traj.column(bus)
        ax1.plot(traj.t, rel[:, k], label=_label(traj, bus))
        ax2.plot(traj.t, traj.pm[:, k], label=_label(traj, bus))
    ax1.set_ylabel(f"angle rel. to bus {traj.reference_bus} (deg)")
    ax2.set_ylabel("P_m (pu)")
    ax2.set_xlabel("t (s)")
    ax1.set_title(f"{traj.model} model, {traj.control} control")
    ax1.legend(fontsize="small", ncol=2)
    ax1.grid(True, alpha=0.3)
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    if path is not None:
        from toolkit.atomic import save_figure_atomic

        try:
            save_figure_atomic(fig, path, dpi=100)
        finally:
            plt.close(fig)
    return fig


def paper_figure(
    panels: Sequence[tuple[str, Trajectory, str]],
    buses: Sequence[int],
    title: str,
) -> Figure:
    """A figure in the paper's layout: stacked panels of angles or mechanical powers.

    Parameters
    ----------
    panels : sequence of (caption, trajectory, kind)
        ``kind`` is ``angle`` (degrees relative to the reference machine) or ``pm`` (pu).
    buses : sequence of int
        The machines plotted (buses).
    title : str
        Figure title.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.6 * len(panels)), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, (caption, traj, kind) in zip(axes, panels, strict=True):
        rel = np.rad2deg(traj.relative_angles())
        for bus in buses:
            k = traj.column(bus)
            values = rel[:, k] if kind == "angle" else traj.pm[:, k]
            ax.plot(traj.t, values, label=f"bus {bus}")
        ax.set_ylabel("deg" if kind == "angle" else "P_m (pu)")
        ax.set_title(caption, fontsize="medium", loc="left")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", loc="upper right")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(title)
    fig.tight_layout()
    return fig
