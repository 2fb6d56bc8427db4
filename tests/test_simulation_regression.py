"""Regression against known-good trajectories stored as plain CSV in tests/data.

The files of the paper's law (``anti_windup=False``, CVODES/IDAS) and of the default loop
(anti-windup with the limits, fixed 1 ms ROS2 steps; ``*_anti_windup.csv``). Both classical files
are also checked against the independent implementation (scipy's DOP853 for the paper's law, its
own ROS2 on the same steps, with its own Jacobian, for the default), so they are not merely what
the code produced once.
Regenerate (after an intended change) with
``GRAC_REGENERATE=1 python -m pytest tests/test_simulation_regression.py``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from reference_simulation import reference_run

from toolkit.simulation.integrate import simulate
from toolkit.simulation.trajectory import read_csv

DATA = Path(__file__).resolve().parent / "data"
RUNS = {
    "ne39_d1_adaptive_classical.csv": {"model": "classical", "anti_windup": False},
    "ne39_d1_adaptive_two_axis.csv": {"model": "two-axis", "anti_windup": False},
    "ne39_d1_adaptive_classical_anti_windup.csv": {"model": "classical"},
}


def _run(op, model, **options):
    return simulate(op, op.case.scenario("d1"), control="adaptive", model=model, t_end=3.0,
                    dt=0.05, rtol=1e-10, atol=1e-10, **options)


@pytest.mark.parametrize("name", sorted(RUNS))
def test_trajectory_matches_the_stored_one(ne39_op, name):
    traj = _run(ne39_op, **RUNS[name])
    path = DATA / name
    if os.environ.get("GRAC_REGENERATE"):
        traj.to_csv(path)
    stored = read_csv(path)
    current = traj.columns()
    assert list(stored) == list(current)
    for column, values in current.items():
        assert np.allclose(stored[column], values, rtol=0, atol=1e-7), column


def test_stored_classical_trajectory_agrees_with_scipy(ne39_op):
    stored = read_csv(DATA / "ne39_d1_adaptive_classical.csv")
    ref = reference_run(ne39_op, ne39_op.case.scenario("d1"), 3.0, stored["t"],
                        control="adaptive")
    for k, bus in enumerate(ne39_op.case.buses):
        assert np.rad2deg(np.abs(stored[f"delta_{bus}"] - ref["delta"][:, k]).max()) < 1e-4
        assert np.abs(stored[f"Pm_{bus}"] - ref["pm"][:, k]).max() < 1e-4


def test_stored_anti_windup_trajectory_agrees_with_the_independent_ros2(ne39_op):
    stored = read_csv(DATA / "ne39_d1_adaptive_classical_anti_windup.csv")
    ref = reference_run(ne39_op, ne39_op.case.scenario("d1"), 3.0, stored["t"],
                        control="adaptive", anti_windup=True, step=1e-3, scheme="ros2")
    for k, bus in enumerate(ne39_op.case.buses):
        assert np.rad2deg(np.abs(stored[f"delta_{bus}"] - ref["delta"][:, k]).max()) < 1e-6
        assert np.abs(stored[f"Pm_{bus}"] - ref["pm"][:, k]).max() < 1e-6
