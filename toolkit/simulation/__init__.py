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

from toolkit.lazy import lazy_exports

__all__ = [
    "METRICS",
    "ClearingResult",
    "ClearingTimeSearch",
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

__getattr__, __dir__ = lazy_exports(__name__, {
    "ClearingResult": "toolkit.simulation.clearing",
    "ClearingTimeSearch": "toolkit.simulation.clearing",
    "Segment": "toolkit.simulation.events",
    "fault_scenario": "toolkit.simulation.events",
    "segments": "toolkit.simulation.events",
    "with_clearing_time": "toolkit.simulation.events",
    "SimulationFailed": "toolkit.simulation.integrate",
    "Simulator": "toolkit.simulation.integrate",
    "simulate": "toolkit.simulation.integrate",
    "Outcome": "toolkit.simulation.metrics",
    "critical_clearing_time": "toolkit.simulation.metrics",
    "outcome": "toolkit.simulation.metrics",
    "METRICS": "toolkit.simulation.sensitivity",
    "Sensitivities": "toolkit.simulation.sensitivity",
    "sensitivities": "toolkit.simulation.sensitivity",
    "Trajectory": "toolkit.simulation.trajectory",
    "read_csv": "toolkit.simulation.trajectory",
})
