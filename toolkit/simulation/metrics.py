"""Outcome metrics of a trajectory, stability, and critical clearing times.

All angle metrics use angles relative to the trajectory's reference machine (the infinite bus, else
the largest inertia: machine 10 of ne39, the paper's reference).

- ``peak_swing_deg``: the largest ``|rel(t) - rel(0)|`` of each machine, degrees.
- ``settling_time_s``: the time after which every relative angle stays within ``band_deg`` (1
  degree) of its final value; ``None`` when the angles are still outside the band in the last
  ``settle_window_s`` (1 s) of the run, i.e. not settled by the end.
- ``pm_sign_changes``: sign changes of ``P_m - P_m0`` per machine, samples within ``pm_tol_pu``
  (1e-3 pu) of ``P_m0`` ignored.
- ``first_dip_pu``: depth ``P_m0 - min P_m`` of the first excursion of ``P_m`` below
  ``P_m0 - pm_tol_pu`` per machine, pu (0 without a dip).
- ``max_separation_deg``: the largest angle difference between any two machines over the run.
- ``stable``: no two machines ever more than 180 degrees apart, and settled by the end.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from toolkit.cases.scenario import Scenario
from toolkit.model.closed_loop import closed_loop
from toolkit.network.operating_point import OperatingPoint
from toolkit.simulation.clearing import ClearingTimeSearch, bisect_clearing, disturbance_of
from toolkit.simulation.events import with_clearing_time
from toolkit.simulation.integrate import SimulationFailed, Simulator
from toolkit.simulation.trajectory import Trajectory

BAND_DEG = 1.0
"""Settling band, degrees."""
SETTLE_WINDOW_S = 1.0
"""A run whose angles leave the band in its last this many seconds is not settled, s."""
PM_TOL_PU = 1e-3
"""Deadband on P_m - P_m0 for sign changes and dips, pu."""


@dataclass(frozen=True)
class Outcome:
    """Measured outcome of one run (see the module docstring for the definitions).

    Attributes
    ----------
    peak_swing_deg : dict of int to float
        Per machine bus, degrees.
    settling_time_s : float or None
        s; None if not settled by the end.
    pm_sign_changes : dict of int to int
        Per machine bus.
    first_dip_pu : dict of int to float
        Per machine bus, pu.
    max_separation_deg : float
        Degrees.
    stable : bool
        No separation beyond 180 degrees and settled.
    """

    peak_swing_deg: dict[int, float]
    settling_time_s: float | None
    pm_sign_changes: dict[int, int]
    first_dip_pu: dict[int, float]
    max_separation_deg: float
    stable: bool

    def as_dict(self) -> dict:
        """JSON-ready dictionary (bus keys as strings)."""
        out = asdict(self)
        for key in ("peak_swing_deg", "pm_sign_changes", "first_dip_pu"):
            out[key] = {str(k): v for k, v in out[key].items()}
        return out


def max_separation(traj: Trajectory) -> float:
    """Largest angle difference between any two machines over the run, rad."""
    return float(np.max(traj.delta.max(axis=1) - traj.delta.min(axis=1)))


def settling_time(
    traj: Trajectory, band_deg: float = BAND_DEG, window_s: float = SETTLE_WINDOW_S
) -> float | None:
    """Time after which every relative angle stays within ``band_deg`` of its final value, s."""
    rel = np.rad2deg(traj.relative_angles())
    outside = np.any(np.abs(rel - rel[-1]) > band_deg, axis=1)
    if not outside.any():
        return float(traj.t[0])
    last = int(np.flatnonzero(outside)[-1])
    if last + 1 >= traj.t.size:
        return None
    settled_at = float(traj.t[last + 1])
    if traj.t[-1] - settled_at < window_s:
        return None
    return settled_at


def sign_changes(signal: np.ndarray, tol: float = PM_TOL_PU) -> int:
    """Sign changes of a signal, samples with ``|signal| <= tol`` ignored."""
    signs = np.sign(signal[np.abs(signal) > tol])
    return int(np.count_nonzero(np.diff(signs) != 0))


def first_dip(pm: np.ndarray, pm0: float, tol: float = PM_TOL_PU) -> float:
    """Depth of the first excursion of ``pm`` below ``pm0 - tol``, pu (0 without one)."""
    below = pm < pm0 - tol
    if not below.any():
        return 0.0
    start = int(np.argmax(below))
    rest = below[start:]
    end = start + (int(np.argmin(rest)) if not rest.all() else rest.size)
    return float(pm0 - pm[start:end].min())


def outcome(traj: Trajectory, band_deg: float = BAND_DEG) -> Outcome:
    """The measured outcome of a trajectory.

    Parameters
    ----------
    traj : Trajectory
        The run.
    band_deg : float
        Settling band, degrees.
    """
    rel = np.rad2deg(traj.relative_angles())
    swing = np.abs(rel - rel[0]).max(axis=0)
    settle = settling_time(traj, band_deg)
    separation = max_separation(traj)
    dyn = [k for k, bus in enumerate(traj.buses) if traj.dynamic.size == 0 or traj.dynamic[k]]
    pm_dev = traj.pm - traj.pm0
    return Outcome(
        peak_swing_deg={traj.buses[k]: float(swing[k]) for k in dyn},
        settling_time_s=settle,
        pm_sign_changes={traj.buses[k]: sign_changes(pm_dev[:, k]) for k in dyn},
        first_dip_pu={traj.buses[k]: first_dip(traj.pm[:, k], traj.pm0[k]) for k in dyn},
        max_separation_deg=float(np.rad2deg(separation)),
        stable=bool(separation <= math.pi and settle is not None),
    )


def critical_clearing_time(
    op: OperatingPoint,
    scenario: Scenario,
    control: str = "none",
    model: str = "classical",
    t_end: float = 10.0,
    max_duration: float = 1.0,
    tol: float = 1e-3,
    **parameters: float,
) -> float:
    """Critical clearing time of a scenario by bisection on the clearing time, s.

    A clearing time is stable when no two machines get more than 180 degrees apart within
    ``t_end`` (multi-swing criterion, on samples at most 0.02 s apart over the fault-on and
    post-fault segments; a failed integration counts as unstable). The clearing events (clearing
    and trips) move together. One :class:`~toolkit.simulation.clearing.ClearingTimeSearch` does
    the search (built for this call: to search many contingencies build it once; the adaptive
    control with anti-windup and limits, the default, by its fixed-step RK4); the primitive
    controller, which that engine refuses, runs every step through
    :class:`~toolkit.simulation.integrate.Simulator` (fixed-step RK4) with the same bisection
    (:func:`~toolkit.simulation.clearing.bisect_clearing`).

    Parameters
    ----------
    op : OperatingPoint
        Operating point.
    scenario : Scenario
        The disturbance (its fault time is kept): one fault, its clearing, and any trips at the
        clearing time.
    control, model : str
        Controller and machine model.
    t_end : float
        Horizon of each run, s.
    max_duration : float
        Longest fault duration searched, s; returned as ``fault_at + max_duration`` if even that
        is stable.
    tol : float
        Bisection tolerance, s.
    **parameters
        Controller parameters (and ``limits``, ``anti_windup`` of
        :func:`~toolkit.model.closed_loop.closed_loop`).

    Returns
    -------
    float
        The critical clearing time (absolute, s): the largest stable clearing time found
        (the fault time if even ``fault_at + tol / 4`` is unstable).

    Raises
    ------
    InputError
        Without a fault, with more than one fault, without a clearing, or with a trip at another
        time than the clearing.
    """
    if control != "primitive":
        engine = ClearingTimeSearch(op, control=control, model=model, t_end=t_end,
                                    max_duration=max_duration, tol=tol, **parameters)
        return engine.search(scenario).clear_at_s
    disturbance = disturbance_of(scenario)
    loop = closed_loop(op, model=model, control=control, **parameters)

    def stable(clear: float) -> tuple[bool, None]:
        sim = Simulator(loop, with_clearing_time(scenario, clear), t_end=t_end, dt=0.02)
        try:
            traj = sim.run()
        except SimulationFailed:
            return False, None
        return bool(np.all(np.isfinite(traj.delta)) and max_separation(traj) <= math.pi), None

    return bisect_clearing(stable, disturbance.fault_at, max_duration, tol).clear_at_s
