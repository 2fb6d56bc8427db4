"""Simulation of the closed loop: events, integration, trajectories, metrics, sensitivities.

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.network import operating_point
>>> from toolkit.simulation import outcome, simulate
>>> op = operating_point(load_case("ne39"))
>>> traj = simulate(op, op.case.scenario("d1"), control="adaptive", t_end=5.0)
>>> outcome(traj).max_separation_deg < 180
True
"""

from toolkit.simulation.events import Segment, fault_scenario, segments, with_clearing_time
from toolkit.simulation.integrate import SimulationFailed, Simulator, simulate
from toolkit.simulation.metrics import Outcome, critical_clearing_time, outcome
from toolkit.simulation.sensitivity import METRICS, Sensitivities, sensitivities
from toolkit.simulation.trajectory import Trajectory, read_csv

__all__ = [
    "METRICS",
    "Outcome",
    "Segment",
    "Sensitivities",
    "SimulationFailed",
    "Simulator",
    "Trajectory",
    "critical_clearing_time",
    "fault_scenario",
    "outcome",
    "read_csv",
    "segments",
    "sensitivities",
    "simulate",
    "with_clearing_time",
]
