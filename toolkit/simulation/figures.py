"""Figures: a trajectory's angles and mechanical powers, and the paper's Figs 2-4 layout.

The paper plots rotor angles relative to machine 10 (bus 39) in degrees and mechanical powers in
pu of the 100 MVA base against time in s; Fig. 2 is disturbance 1 without control, with the
primitive control and its P_m; Fig. 3 the same with the adaptive control; Fig. 4 disturbance 2
without control, with adaptive control and its P_m (machines 8 and 9).

Every function returns a :class:`matplotlib.figure.Figure` drawn with the active backend (a
notebook's inline one shows it); the library never chooses a backend, the command line does.
Fault-on intervals are shaded and trips marked (:func:`mark_events`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from toolkit.simulation.trajectory import Trajectory

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from toolkit.cases.scenario import Event

__all__ = ["event_intervals", "mark_events", "paper_figure", "plot_trajectory"]


def event_intervals(events: Sequence[Event], t_end: float) -> dict[str, list]:
    """The fault-on intervals and the switching times of a scenario's events.

    Returns ``{"faults": [(t_on, t_off, bus), ...], "switchings": [(t, label), ...]}``: a
    fault lasts from its :class:`~toolkit.cases.scenario.Fault` to the first
    :class:`~toolkit.cases.scenario.ClearFault` of the same bus after it (``t_end`` when none);
    a trip or a reclosing is a switching labelled ``trip F-T`` or ``close F-T``. Times in s.
    """
    from toolkit.cases.scenario import ClearFault, CloseBranch, Fault, TripBranch

    faults, switchings = [], []
    for event in events:
        if isinstance(event, Fault):
            clears = [e.at for e in events
                      if isinstance(e, ClearFault) and e.bus == event.bus and e.at >= event.at]
            faults.append((float(event.at), float(min(clears, default=t_end)), int(event.bus)))
        elif isinstance(event, TripBranch):
            switchings.append((float(event.at), f"trip {event.label}"))
        elif isinstance(event, CloseBranch):
            switchings.append((float(event.at), f"close {event.label}"))
    return {"faults": faults, "switchings": switchings}


def mark_events(ax: Axes, events: Sequence[Event], t_end: float, label: bool = True) -> None:
    """Shade every fault-on interval and draw a dotted line at every trip or reclosing.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The panel (time in s on its x axis).
    events : sequence of Event
        The scenario's events.
    t_end : float
        End of the run, s (the end of a fault never cleared).
    label : bool
        Give the markers legend labels (``fault at bus 2``, ``trip 1-2``).
    """
    marks = event_intervals(events, t_end)
    for t_on, t_off, bus in marks["faults"]:
        ax.axvspan(t_on, t_off, color="tab:red", alpha=0.15, lw=0,
                   label=f"fault at bus {bus}" if label else None)
    for t, text in marks["switchings"]:
        ax.axvline(t, color="k", ls=":", lw=0.9, label=text if label else None)


def _label(traj: Trajectory, bus: int) -> str:
    return f"machine at bus {bus}"


def plot_trajectory(
    traj: Trajectory, path: str | Path | None = None, buses: Sequence[int] | None = None,
    case_name: str | None = None,
) -> Figure:
    """Relative angles (degrees) and mechanical powers (pu) of a trajectory.

    The fault-on intervals are shaded and trips marked (:func:`mark_events`); the mechanical
    power panel also shows the reference machine's ``P_m`` (dashed black), whose angle is the
    angles' reference.

    Parameters
    ----------
    traj : Trajectory
        The run.
    path : path, optional
        Image file to write (atomically; the format from its suffix).
    buses : sequence of int, optional
        Machines to show (all dynamic machines but the reference by default).
    case_name : str, optional
        The case's name, for the title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (drawn with the active backend; the library never chooses one).
    """
    import matplotlib.pyplot as plt

    shown = list(buses) if buses else [b for b in traj.buses if b != traj.reference_bus]
    rel = np.rad2deg(traj.relative_angles())
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    t_end = float(traj.t[-1]) if traj.t.size else 0.0
    mark_events(ax1, traj.events, t_end)
    mark_events(ax2, traj.events, t_end, label=False)
    for bus in shown:
        k = traj.column(bus)
        ax1.plot(traj.t, rel[:, k], label=_label(traj, bus))
        ax2.plot(traj.t, traj.pm[:, k], label=_label(traj, bus))
    ref = traj.column(traj.reference_bus)
    ax2.plot(traj.t, traj.pm[:, ref], "k--", lw=1.2,
             label=f"reference machine, bus {traj.reference_bus}")
    ax1.set_ylabel(f"angle rel. to bus {traj.reference_bus} (deg)")
    ax2.set_ylabel("P_m (pu, system base)")
    ax2.set_xlabel("t (s)")
    prefix = f"{case_name}: " if case_name else ""
    ax1.set_title(f"{prefix}{traj.model} model, {traj.control} control")
    ax1.legend(fontsize="small", ncol=2)
    ax2.legend(handles=ax2.get_lines()[-1:], fontsize="small", loc="best")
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
    reference_pm: bool = True,
) -> Figure:
    """A figure in the paper's layout: stacked panels of angles or mechanical powers.

    Every panel shades the fault-on interval and marks the trips (:func:`mark_events`); a
    ``pm`` panel also shows the reference machine's ``P_m`` (dashed black) unless
    ``reference_pm`` is false.

    Parameters
    ----------
    panels : sequence of (caption, trajectory, kind)
        ``kind`` is ``angle`` (degrees relative to the reference machine) or ``pm`` (pu).
    buses : sequence of int
        The machines plotted (buses).
    title : str
        Figure title (name the case in it).
    reference_pm : bool
        Draw the reference machine's ``P_m`` in the ``pm`` panels.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (drawn with the active backend).
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.6 * len(panels)), sharex=True)
    axes = np.atleast_1d(axes)
    for number, (ax, (caption, traj, kind)) in enumerate(zip(axes, panels, strict=True)):
        t_end = float(traj.t[-1]) if traj.t.size else 0.0
        mark_events(ax, traj.events, t_end, label=number == 0)
        rel = np.rad2deg(traj.relative_angles())
        for bus in buses:
            k = traj.column(bus)
            values = rel[:, k] if kind == "angle" else traj.pm[:, k]
            ax.plot(traj.t, values, label=f"bus {bus}")
        if kind == "pm" and reference_pm and traj.reference_bus not in buses:
            ax.plot(traj.t, traj.pm[:, traj.column(traj.reference_bus)], "k--", lw=1.0,
                    label=f"bus {traj.reference_bus} (reference)")
        ax.set_ylabel("deg" if kind == "angle" else "P_m (pu)")
        ax.set_title(caption, fontsize="medium", loc="left")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", loc="upper right")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(title)
    fig.tight_layout()
    return fig
