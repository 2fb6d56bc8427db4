"""The paper's simulations (Figs 2-4): runs, measured outcomes beside the paper's statements, CCTs.

:func:`reproduction_runs` simulates the paper's five cases (disturbance 1 without control, with the
primitive and with the adaptive control; disturbance 2 without control and with the adaptive
control) on ne39 with the case's data and the documented controller defaults, mechanical power
limits on. Every controlled case is run twice: with grac's default, the anti-windup rule on
(conditional integration of the adaptive laws while saturated, :mod:`toolkit.model.controllers`),
and with the paper's law (``anti_windup=False``: the laws integrate while saturated), the control
labelled ``<control>, no anti-windup`` (:data:`PAPER_LAW`). :func:`reproduction_table` and
:func:`cct_table` give the Markdown tables of ``docs/reproduce-paper.md``;
``python -m toolkit.simulation.paper`` regenerates ``docs/generated/simulation_reproduction.md``
(a test checks that it is current).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from toolkit.cases import load_case
from toolkit.cases.case import Case
from toolkit.network.operating_point import OperatingPoint, operating_point
from toolkit.simulation.integrate import simulate
from toolkit.simulation.metrics import Outcome, critical_clearing_time, outcome
from toolkit.simulation.trajectory import Trajectory

PAPER_LAW = ", no anti-windup"
"""Suffix of a control label for the paper's law: the anti-windup rule off."""
CASES = (("d1", "none"), ("d1", "primitive"), ("d1", "primitive" + PAPER_LAW),
         ("d1", "adaptive"), ("d1", "adaptive" + PAPER_LAW), ("d2", "none"),
         ("d2", "adaptive"), ("d2", "adaptive" + PAPER_LAW))
"""The simulated cases (disturbance, control label): the paper's five, the controlled ones with
grac's default (anti-windup on) and with the paper's law (:data:`PAPER_LAW`)."""
SHOWN = {"d1": (35, 36), "d2": (37, 38)}
"""Buses of the machines the paper plots: 6 and 7 for disturbance 1, 8 and 9 for 2."""
PAPER = {
    ("d1", "none"): "sustained oscillation (Fig. 2a, 3a)",
    ("d1", "primitive"): "damped, about 20 s to die out; P_m changes frequent and abrupt (Fig. 2)",
    ("d1", "adaptive"): "no oscillation, near steady state after about 3 s; P_m dips once and "
                        "returns (Fig. 3)",
    ("d2", "none"): "unstable (Fig. 4a)",
    ("d2", "adaptive"): "stable, steady state after about 10 s with a few swings; flat P_m at "
                        "1.05 P_m0 after the first dip (Fig. 4)",
}
"""The paper's statements about each case (by disturbance and control, :func:`control_of`)."""


def control_of(label: str) -> tuple[str, dict[str, bool]]:
    """The controller and the options of :func:`~toolkit.simulation.integrate.simulate` of a
    control label: ``"adaptive"`` is ``("adaptive", {})`` (anti-windup on, the default),
    ``"adaptive, no anti-windup"`` is ``("adaptive", {"anti_windup": False})``."""
    if label.endswith(PAPER_LAW):
        return label[: -len(PAPER_LAW)], {"anti_windup": False}
    return label, {}


@dataclass(frozen=True)
class Row:
    """One measured case."""

    disturbance: str
    control: str  # a control label (:func:`control_of`)
    model: str
    label: str
    outcome: Outcome
    time_at_cap_s: dict[int, float]
    lost_at_s: float | None = None
    horizon_s: float = 20.0

    @property
    def verdict(self) -> str:
        """``"settled"``, ``"not settled in T s"`` (synchronism kept, still outside the 1 degree
        band at the end of the run) or ``"lost synchronism"`` (two machines more than 180 degrees
        apart): the two ways a run is not stable (:attr:`Outcome.stable`) kept apart."""
        if self.lost_at_s is not None:
            return "lost synchronism"
        if self.outcome.settling_time_s is None:
            return f"not settled in {self.horizon_s:g} s"
        return "settled"


def lost_synchronism_at(traj: Trajectory) -> float | None:
    """First time two machines are more than 180 degrees apart, s (None if never)."""
    separation = traj.delta.max(axis=1) - traj.delta.min(axis=1)
    beyond = np.flatnonzero(separation > np.pi)
    return float(traj.t[beyond[0]]) if beyond.size else None


def uniform_ratio_case(case: Case, ratio_s: float = 7.0) -> Case:
    """The case with damping ``D_i = M_i / ratio_s``: the same M/D for every machine.

    The paper notes that M/D is about the same for all machines; the ne39 default (1 pu on every
    machine base) gives machine 10 M/D = 100 s against 5 to 8 s for the others.
    """
    damping = tuple(2.0 * m.H_s / ratio_s for m in case.machines)
    note = f"D_i = 2 H_i / {ratio_s:g} s on each machine base (M/D = {ratio_s:g} s everywhere)"
    return replace(case, damping_pu=damping, damping_note=note)


def time_at_cap(traj: Trajectory, ratio: float = 1.05, tol: float = 1e-6) -> dict[int, float]:
    """Time each machine's P_m spends at its upper limit ``ratio P_m0``, s."""
    dt = np.diff(traj.t, append=traj.t[-1])
    out = {}
    for k, bus in enumerate(traj.buses):
        at = traj.pm[:, k] >= ratio * traj.pm0[k] - tol
        out[bus] = float(dt[at].sum())
    return out


def reproduction_runs(
    op: OperatingPoint, model: str = "classical", t_end: float = 20.0,
    cases: tuple[tuple[str, str], ...] = CASES,
) -> dict[tuple[str, str], Trajectory]:
    """The paper's runs on an operating point (defaults of the controller, limits on).

    Parameters
    ----------
    op : OperatingPoint
        Operating point of ne39 (or a variant of it).
    model : str
        ``classical`` or ``two-axis``.
    t_end : float
        Horizon, s.
    cases : tuple of (str, str)
        (disturbance, control label) pairs (:func:`control_of`); :data:`CASES` by default.

    Returns
    -------
    dict
        Trajectory by (disturbance, control label).
    """
    runs = {}
    for d, label in cases:
        control, options = control_of(label)
        runs[d, label] = simulate(op, op.case.scenario(d), control=control, model=model,
                                  t_end=t_end, **options)
    return runs


def measure(runs: dict[tuple[str, str], Trajectory], model: str, label: str) -> list[Row]:
    """Outcome rows of a set of runs.

    Parameters
    ----------
    runs : dict
        Trajectories by (disturbance, control), from :func:`reproduction_runs`.
    model : str
        The machine model of the runs.
    label : str
        Text of the "model, damping" column.
    """
    return [Row(d, c, model, label, outcome(traj), time_at_cap(traj), lost_synchronism_at(traj),
                float(traj.t[-1] - traj.t[0]))
            for (d, c), traj in runs.items()]


def _fmt(value: float | None, digits: int = 1) -> str:
    return "not settled" if value is None else f"{value:.{digits}f}"


def reproduction_table(rows: list[Row]) -> str:
    """Markdown table of measured outcomes beside the paper's statements.

    The outcome column keeps apart the two ways a run is not stable: ``not settled in 20 s``
    (synchronism kept, still swinging at the end) and ``lost synchronism`` (see
    :attr:`Row.verdict`).
    """
    lines = [
        "| dist. | control | model, damping | peak swing (deg) | settled within 1 deg after (s) "
        "| sign changes of P_m - P_m0 | first P_m dip (pu) | time at 1.05 P_m0 (s) "
        "| max separation (deg) | outcome | paper |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        a, b = SHOWN[r.disturbance]
        o = r.outcome

        def pair(d: dict, f, a: int = a, b: int = b) -> str:  # noqa: ANN001
            return f"{f(d[a])} / {f(d[b])}"

        # after a loss of synchronism the angles run away: report when, not how far
        swing = f"lost synchronism at {r.lost_at_s:.2f} s" if r.lost_at_s is not None else \
            pair(o.peak_swing_deg, lambda v: f"{v:.1f}")
        separation = "> 180" if r.lost_at_s is not None else f"{o.max_separation_deg:.0f}"
        settled = "-" if r.lost_at_s is not None else _fmt(o.settling_time_s, 2)
        lines.append(
            f"| {r.disturbance} | {r.control} | {r.label} "
            f"| {swing} "
            f"| {settled} "
            f"| {pair(o.pm_sign_changes, str)} "
            f"| {pair(o.first_dip_pu, lambda v: f'{v:.2f}')} "
            f"| {pair(r.time_at_cap_s, lambda v: f'{v:.2f}')} "
            f"| {separation} | {r.verdict} "
            f"| {PAPER[(r.disturbance, control_of(r.control)[0])]} |"
        )
    return "\n".join(lines) + "\n"


CCT_CONTROLS = ("none", "adaptive", "adaptive" + PAPER_LAW)
"""The control labels of the critical fault durations."""


def cct_rows(op: OperatingPoint, models: tuple[str, ...] = ("classical", "two-axis"),
             controls: tuple[str, ...] = CCT_CONTROLS) -> list[tuple]:
    """Critical fault durations (CCT minus the fault time) of d1 and d2, s.

    Parameters
    ----------
    op : OperatingPoint
        Operating point of ne39.
    models, controls : tuple of str
        Machine models and control labels (:func:`control_of`) to search.

    Returns
    -------
    list of tuple
        ``(disturbance, model, duration per control...)``, s; 1.0 means "at least 1 s" (the
        longest fault searched).
    """
    rows = []
    for model in models:
        for d in ("d1", "d2"):
            sc = op.case.scenario(d)
            values = [critical_clearing_time(op, sc, control=control_of(c)[0], model=model,
                                             t_end=10.0, tol=2e-3, **control_of(c)[1])
                      - sc.breakpoints[0] for c in controls]
            rows.append((d, model, *values))
    return rows


def cct_table(rows: list[tuple], controls: tuple[str, ...] = CCT_CONTROLS) -> str:
    """Markdown table of critical fault durations (the paper clears after 0.1 s)."""
    head = " | ".join(f"{c} control (s)" for c in controls)
    lines = [f"| dist. | model | {head} |", "|---|---|" + "---|" * len(controls)]
    for d, model, *values in rows:
        cells = " | ".join(f"> {v:.3f}" if v >= 1.0 - 1e-9 else f"{v:.3f}" for v in values)
        lines.append(f"| {d} | {model} | {cells} |")
    return "\n".join(lines) + "\n"


def generate() -> str:
    """The generated Markdown of ``docs/generated/simulation_reproduction.md``."""
    op = operating_point(load_case("ne39"))
    rows = measure(reproduction_runs(op, "classical"), "classical", "classical, D = 1 pu")
    rows += measure(reproduction_runs(op, "two-axis"), "two-axis", "two-axis + DC1, D = 1 pu")
    undamped = operating_point(load_case("ne39", damping=0.0))
    rows += measure(reproduction_runs(undamped, "classical", cases=(("d1", "none"),
                                                                    ("d2", "none"))),
                    "classical", "classical, D = 0")
    uniform = operating_point(uniform_ratio_case(load_case("ne39")))
    rows += measure(reproduction_runs(uniform, "classical"), "classical",
                    "classical, M/D = 7 s")
    text = "#### Measured outcomes (machines 6 / 7 for d1, 8 / 9 for d2)\n\n"
    text += reproduction_table(rows)
    text += "\n#### Critical fault durations (the paper's faults last 0.100 s)\n\n"
    text += cct_table(cct_rows(op))
    return text


def main() -> None:
    """Write ``docs/generated/simulation_reproduction.md``."""
    path = Path(__file__).resolve().parents[2] / "docs" / "generated"
    (path / "simulation_reproduction.md").write_text(generate(), encoding="utf-8")


if __name__ == "__main__":
    main()
