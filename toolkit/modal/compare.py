"""Side-by-side comparison of the modes of several controls: an s-plane plot and a mode table."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from toolkit.modal.modes import ModalAnalysis, Mode

if TYPE_CHECKING:
    from matplotlib.figure import Figure

MARKERS = ("o", "x", "s", "^", "D", "v")


def splane_figure(analyses: Mapping[str, ModalAnalysis], max_freq_hz: float = 3.0,
                  title: str = "") -> Figure:
    """An s-plane plot (real part in 1/s, frequency in Hz) of every control's modes.

    Lines of constant damping ratio 5 %, 10 % and 20 % are drawn for reference.

    Parameters
    ----------
    analyses : mapping of str to ModalAnalysis
        The modes of each control (label -> analysis).
    max_freq_hz : float
        Highest frequency shown, Hz.
    title : str
        Title (name the case in it).

    Returns
    -------
    matplotlib.figure.Figure
        The figure, drawn with the active backend (the library never chooses one).
    """
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(7, 5))
    for (label, analysis), marker in zip(analyses.items(), MARKERS * 4, strict=False):
        shown = [m for m in analysis.modes if m.freq_hz <= max_freq_hz]
        axis.scatter([m.eigenvalue.real for m in shown], [m.freq_hz for m in shown],
                     marker=marker, label=label, alpha=0.8)
    low = axis.get_xlim()[0]
    for zeta in (0.05, 0.10, 0.20):
        w = np.linspace(0, max_freq_hz, 50)
        sigma = -zeta * 2 * np.pi * w / np.sqrt(1 - zeta**2)
        axis.plot(sigma, w, "k:", linewidth=0.7)
        axis.annotate(f"ζ = {zeta:.0%}", (sigma[-1], w[-1]), fontsize=7)
    axis.set_xlim(left=min(low, -0.5))
    axis.axvline(0.0, color="k", linewidth=0.8)
    axis.set_xlabel("real part (1/s)")
    axis.set_ylabel("frequency (Hz)")
    axis.set_ylim(0, max_freq_hz)
    axis.set_title(title or "modes")
    axis.legend(fontsize=8)
    figure.tight_layout()
    return figure


def save_splane(analyses: Mapping[str, ModalAnalysis], path: str | Path,
                **kwargs: object) -> Path:
    """Save :func:`splane_figure` to a PNG file."""
    import matplotlib.pyplot as plt

    from toolkit.atomic import save_figure_atomic

    figure = splane_figure(analyses, **kwargs)
    try:
        save_figure_atomic(figure, path, dpi=120)
    finally:
        plt.close(figure)
    return Path(path)


def _describe(mode: Mode | None) -> str:
    if mode is None:
        return "-"
    buses = ",".join(str(b) for b in mode.dominant[:3])
    if mode.freq_hz == 0:
        return f"real, σ = {mode.eigenvalue.real:.3g} 1/s ({buses})"
    return f"{mode.freq_hz:.3f} Hz, ζ = {mode.damping_ratio:.3f} ({buses})"


def mode_table(analyses: Mapping[str, ModalAnalysis]) -> tuple[list[str], list[list[str]]]:
    """Electromechanical modes of each control side by side, matched by dominant machines.

    Rows follow the first control's electromechanical modes (ascending frequency); each other
    control's mode in that row is, among its electromechanical modes (or, when a control leaves
    none oscillating, among its modes that lie mostly in angles and speeds), the one whose machine
    participation vector is closest (largest inner product), so a row tracks one swing mode as the
    control changes it.

    Returns
    -------
    (header, rows)
        Strings ready for a Markdown or rich table.
    """
    labels = list(analyses)
    reference = analyses[labels[0]].electromechanical
    header = ["mode", *labels]
    rows = []
    for k, mode in enumerate(reference):
        row = [f"{k + 1} ({mode.kind})", _describe(mode)]
        for label in labels[1:]:
            other = analyses[label]
            candidates = list(other.electromechanical) or [
                m for m in other.modes if m.mechanical_share > 0.5] or list(other.modes)
            best = max(
                candidates,
                key=lambda m: sum(
                    mode.machine_participation.get(b, 0.0) * v
                    for b, v in m.machine_participation.items()
                ),
                default=None,
            )
            row.append(_describe(best))
        rows.append(row)
    return header, rows


def comparison_markdown(analyses: Mapping[str, ModalAnalysis]) -> str:
    """:func:`mode_table` as a Markdown table."""
    header, rows = mode_table(analyses)
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"
