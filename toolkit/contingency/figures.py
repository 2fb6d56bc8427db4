"""Figures of a study: critical clearing times per contingency, and a one-line diagram by margin.

Both take the rows of a study (:mod:`toolkit.contingency.rows`) and draw with matplotlib's
active backend (the command line picks a file backend; a notebook shows them inline). Both
return the figure and, given a path, also write it atomically.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from toolkit.errors import InputError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["cct_figure", "certified_figure", "has_bus_coordinates", "margin_diagram",
           "short_label"]

CONTROL_STYLE = {"none": ("tab:red", "o"), "primitive": ("tab:orange", "s"),
                 "adaptive": ("tab:blue", "^")}


def short_label(row: dict) -> str:
    """``16-17#1 @16`` (trip and faulted bus), ``@16`` or ``16-17#1``."""
    parts = [row["trip"]] if row["trip"] else []
    if row["fault_bus"] is not None:
        parts.append(f"@{row['fault_bus']}")
    return " ".join(parts) or str(row["contingency"])


def _finished(fig, ax, path: str | Path | None, title: str):  # noqa: ANN001, ANN202
    """Title, layout and (given a path) an atomic write; the figure."""
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    if path is not None:
        from toolkit.atomic import save_figure_atomic

        save_figure_atomic(fig, path, dpi=150)
    return fig


def certified_figure(rows: Sequence[dict], path: str | Path | None = None,
                     title: str = "") -> Figure:
    """The distribution of the certified over the simulated critical fault duration, per control.

    One empirical distribution function per control of ``cct_certified_s / cct_s`` over the
    rows that have both (a ratio of 0 is a contingency with nothing certified), with the
    median marked.

    Raises
    ------
    InputError
        If no row has both durations.
    """
    import matplotlib.pyplot as plt
    import numpy as np

    ratios: dict[str, list[float]] = {}
    for r in rows:
        if r["status"] == "ok" and r.get("cct_certified_s") is not None and r["cct_s"]:
            ratios.setdefault(r["control"], []).append(r["cct_certified_s"] / r["cct_s"])
    if not ratios:
        raise InputError("no contingency of the study has a certified and a simulated "
                         "clearing time to compare")
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for control, values in sorted(ratios.items()):
        colour, _ = CONTROL_STYLE.get(control, ("k", "x"))
        v = np.sort(np.asarray(values))
        ax.step(v, np.arange(1, v.size + 1) / v.size, where="post", color=colour,
                label=f"{control} (median {np.median(v):.3g}, {v.size} rows)")
    ax.axvline(0.5, color="grey", lw=0.8, ls="--")
    ax.set_xlim(left=0)
    ax.set_xlabel("certified / simulated critical fault duration")
    ax.set_ylabel("fraction of contingencies at or below")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _finished(fig, ax, path, title)


def cct_figure(rows: Sequence[dict], path: str | Path | None = None, title: str = "") -> Figure:
    """Critical fault duration of every contingency, sorted, one series per control.

    The contingencies are sorted by their smallest CCT over the controls; a CCT that reached the
    longest fault searched is drawn hollow (a lower bound).

    Raises
    ------
    InputError
        If no row has a critical clearing time.
    """
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r["status"] == "ok" and r["cct_s"] is not None]
    if not ok:
        raise InputError("no contingency of the study has a critical clearing time to draw")
    labels: dict[str, str] = {}
    by: dict[str, dict[str, dict]] = {}
    for r in ok:
        labels[r["contingency"]] = short_label(r)
        by.setdefault(r["control"], {})[r["contingency"]] = r
    order = sorted(labels, key=lambda c: (min(by[k][c]["cct_s"] for k in by if c in by[k]), c))
    x = {c: k for k, c in enumerate(order)}
    fig, ax = plt.subplots(figsize=(max(6.0, 0.16 * len(order) + 2), 4.2))
    for control, series in by.items():
        colour, marker = CONTROL_STYLE.get(control, ("k", "x"))
        names = sorted(series, key=x.get)
        xs = [x[c] for c in names]
        ys = [series[c]["cct_s"] for c in names]
        ax.plot(xs, ys, color=colour, lw=0.8, alpha=0.6)
        full = [k for k, c in enumerate(names) if not series[c]["stable_at_longest"]]
        hollow = [k for k, c in enumerate(names) if series[c]["stable_at_longest"]]
        ax.scatter([xs[k] for k in full], [ys[k] for k in full], color=colour, marker=marker,
                   s=18, label=control, zorder=3)
        if hollow:
            ax.scatter([xs[k] for k in hollow], [ys[k] for k in hollow], facecolors="none",
                       edgecolors=colour, marker=marker, s=18, zorder=3)
    ax.set_xticks(range(len(order)))
    ax.set_xticklabels([labels[c] for c in order], rotation=90, fontsize=6)
    ax.set_ylabel("critical fault duration (s)")
    ax.set_xlabel("contingency (tripped branch @ faulted bus), sorted")
    ax.grid(alpha=0.3)
    ax.legend(title="control")
    return _finished(fig, ax, path, title)


def _coordinates(case) -> dict[int, tuple[float, float]]:  # noqa: ANN001 - Case
    """Case bus number -> (x, y) from the network's GeoJSON points (empty without any)."""
    from toolkit.cases.case import bus_numbers

    net = case.net
    if "geo" not in net.bus:
        return {}
    numbers = bus_numbers(net)
    out = {}
    for index, geo in net.bus["geo"].items():
        if not isinstance(geo, str):
            continue
        try:
            point = json.loads(geo)
        except ValueError:
            continue
        if point.get("type") == "Point" and len(point.get("coordinates", ())) >= 2:
            x, y = point["coordinates"][:2]
            if math.isfinite(x) and math.isfinite(y):
                out[int(numbers[index])] = (float(x), float(y))
    return out


def has_bus_coordinates(case) -> bool:  # noqa: ANN001 - Case
    """Whether the case's network has bus coordinates (what :func:`margin_diagram` needs)."""
    return bool(_coordinates(case))


def _margins(rows: Sequence[dict], control: str) -> tuple[dict, dict, set]:
    """Smallest margin per tripped branch ``F-T`` and per faulted bus (no trip), and the
    islanding branches, of one control's rows."""
    branch: dict[str, float] = {}
    bus: dict[int, float] = {}
    islanding: set[str] = set()
    for r in rows:
        if r["control"] != control:
            continue
        base = r["trip"].split("#")[0] if r["trip"] else None
        if r["status"] == "skipped" and base:
            islanding.add(base)
        if r["margin_s"] is None:
            continue
        if base:
            branch[base] = min(branch.get(base, math.inf), r["margin_s"])
        elif r["fault_bus"] is not None:
            bus[r["fault_bus"]] = min(bus.get(r["fault_bus"], math.inf), r["margin_s"])
    return branch, bus, islanding


def margin_diagram(case, op, rows: Sequence[dict], path: str | Path | None = None,  # noqa: ANN001
                   controls: Sequence[str] | None = None) -> Figure:
    """One-line diagram per control: each branch coloured by the smallest CCT margin of its outage.

    A branch's colour is the smallest ``margin_s`` (CCT minus the study's nominal fault
    duration, s) over the rows that trip it (faults at either end); a faulted bus without a trip
    colours the bus. One panel per control (all of the study's by default), one colour scale.
    Islanding outages are drawn grey and dashed, branches without a row thin and grey. Needs bus
    coordinates in the case's network.

    Raises
    ------
    InputError
        If the case has no bus coordinates, or no row has a margin.
    """
    import matplotlib.pyplot as plt
    from matplotlib import colors as mcolors
    from pandapower.pypower.idx_brch import BR_STATUS, F_BUS, T_BUS

    xy = _coordinates(case)
    if not xy:
        raise InputError(f"case {case.name!r} has no bus coordinates: no one-line diagram")
    controls = list(controls or dict.fromkeys(r["control"] for r in rows))
    panels = {c: _margins(rows, c) for c in controls}
    values = [v for branch, bus, _ in panels.values() for v in (*branch.values(), *bus.values())]
    if not values:
        raise InputError("no row of the study has a CCT margin to colour the diagram by")
    # one symmetric scale: zero margin (cleared exactly at the CCT) is the middle colour
    span = max(abs(min(values)), abs(max(values)), 1e-3)
    norm = mcolors.Normalize(vmin=-span, vmax=span)
    cmap = plt.get_cmap("RdYlGn")
    fig, axes = plt.subplots(1, len(controls), figsize=(5.6 * len(controls) + 1.2, 5.6),
                             squeeze=False)
    pf = op.power_flow
    table = pf.branch_table
    machines = set(case.buses)
    for ax, control in zip(axes[0], controls, strict=True):
        branch_margin, bus_margin, islanding = panels[control]
        for row in range(table.shape[0]):
            if table[row, BR_STATUS].real <= 0:
                continue
            f = int(pf.bus_number[int(table[row, F_BUS].real)])
            t = int(pf.bus_number[int(table[row, T_BUS].real)])
            if f not in xy or t not in xy:
                continue
            label = f"{f}-{t}"
            (x0, y0), (x1, y1) = xy[f], xy[t]
            if label in branch_margin:
                ax.plot([x0, x1], [y0, y1], color=cmap(norm(branch_margin[label])), lw=2.6,
                        zorder=2)
            elif label in islanding:
                ax.plot([x0, x1], [y0, y1], color="0.6", lw=1.2, ls="--", zorder=1)
            else:
                ax.plot([x0, x1], [y0, y1], color="0.75", lw=0.8, zorder=1)
        for bus, (x, y) in xy.items():
            face = cmap(norm(bus_margin[bus])) if bus in bus_margin else "white"
            ax.scatter([x], [y], s=60 if bus in machines else 24,
                       marker="s" if bus in machines else "o", color=[face], edgecolors="k",
                       linewidths=0.6, zorder=3)
            ax.annotate(str(bus), (x, y), fontsize=6, xytext=(3, 3), textcoords="offset points")
        ax.set_title(f"control {control}", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xticks([])
        ax.set_yticks([])
    mappable = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(mappable, ax=list(axes[0]), label="smallest CCT margin (s)", shrink=0.85)
    fig.suptitle(f"{case.name}: CCT margin per outage (squares: machines; dashed: islanding "
                 "outages)", fontsize=9)
    if path is not None:
        from toolkit.atomic import save_figure_atomic

        save_figure_atomic(fig, path, dpi=150)
    return fig
