"""Issue 13 (part 3): the fault-on enclosure and certified clearing times are sound."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from toolkit.cases.contingency import Contingency
from toolkit.certificates.build import CertifyOptions, certify
from toolkit.certified_clearing.adaptive import certified_duration, entry_check
from toolkit.certified_clearing.enclosure import (
    TubeSystem,
    advance,
    fault_on_enclosure,
)
from toolkit.certified_clearing.energy import sin_range
from toolkit.simulation.clearing import disturbance_of
from toolkit.simulation.integrate import simulate

CONSTANTS = dict(c_hat0="bound", epsilon=1e-5, beta=1.0)
LIMITS = (0.0, 1.05)


def _fault(bus: int, duration: float, trip=None) -> Contingency:  # noqa: ANN001
    return Contingency(fault_bus=bus, trip=trip, fault_at=1.0, clear_at=1.0 + duration)


def test_sine_range_is_exact_on_random_intervals():
    rng = np.random.default_rng(3)
    lo = rng.uniform(-10, 10, 500)
    hi = lo + rng.exponential(1.0, 500)
    low, high = sin_range(lo, hi)
    for a, b, mn, mx in zip(lo, hi, low, high, strict=True):
        x = np.sin(np.linspace(a, b, 20001))
        assert mn <= x.min() + 1e-12 and mx >= x.max() - 1e-12
        assert x.min() - mn < 1e-6 and mx - x.max() < 1e-6


def _tube_system(op, scenario, control):  # noqa: ANN001, ANN202
    case = op.case
    fault_on = op.reduce(disturbance_of(scenario).fault_on)
    dynamic = np.asarray(case.dynamic)
    pm0 = np.asarray(op.Pm0)[dynamic]
    lo, hi = (pm0, pm0) if control == "none" else (0 * pm0, LIMITS[1] * pm0)
    system = TubeSystem(fault_on.G, fault_on.B, np.asarray(op.E), np.asarray(op.delta0),
                        dynamic, np.asarray(case.M)[dynamic], np.asarray(case.D)[dynamic],
                        lo, hi, np.asarray(case.M_over_D())[dynamic])
    return system, fault_on, dynamic, lo, hi


def _fault_on_states(op, scenario, control, duration):  # noqa: ANN001, ANN202
    traj = simulate(op, scenario, control=control, t_end=1.0 + duration, dt=1e-4)
    buses = [op.case.buses[k] for k in np.flatnonzero(op.case.dynamic)]
    during = (traj.t >= 1.0) & (traj.t <= 1.0 + duration + 1e-12)
    delta = np.column_stack([traj.states[f"delta_{b}"] for b in buses])[during]
    omega = np.column_stack([traj.states[f"omega_{b}"] for b in buses])[during]
    return traj.t[during] - 1.0, delta, omega


@pytest.mark.parametrize("control, duration", [("none", 0.05), ("adaptive", 0.05)])
def test_the_a_priori_enclosure_contains_the_simulated_fault_on_trajectory(
        ne39_op, control, duration):
    scenario = _fault(29, duration).scenario
    system, fault_on, dynamic, lo, hi = _tube_system(ne39_op, scenario, control)
    box = fault_on_enclosure(fault_on.G, fault_on.B, ne39_op.E, np.asarray(ne39_op.case.M),
                             np.asarray(ne39_op.delta0), lo, hi, duration, dynamic)
    _, delta, omega = _fault_on_states(ne39_op, scenario, control, duration)
    excursion = np.abs(delta - np.asarray(ne39_op.delta0)[dynamic]).max(axis=0)
    assert np.all(excursion <= box.angle)
    assert np.all(np.abs(omega).max(axis=0) <= box.speed)


@pytest.mark.parametrize("control, duration", [("none", 0.3), ("adaptive", 0.3)])
def test_the_validated_tube_contains_the_simulated_fault_on_trajectory(
        ne39_op, control, duration):
    """At every step end of the tube the simulated state (fine fixed-step run) is inside."""
    scenario = _fault(29, duration).scenario
    system, *_ = _tube_system(ne39_op, scenario, control)
    t, delta, omega = _fault_on_states(ne39_op, scenario, control, duration)
    box = system.start()
    widths = []
    while box.t < duration - 1e-12:
        box = advance(system, box, min(0.002, duration - box.t))
        k = int(np.argmin(np.abs(t - box.t)))
        assert abs(t[k] - box.t) < 1e-9
        assert np.all(box.delta_lo <= delta[k]) and np.all(delta[k] <= box.delta_hi), box.t
        assert np.all(box.omega_lo <= omega[k]) and np.all(omega[k] <= box.omega_hi), box.t
        widths.append(float(np.max(box.delta_hi - box.delta_lo)))
    if control == "none":  # P_m is known: the tube stays tight
        assert widths[-1] < 0.05


@pytest.fixture(scope="module")
def no_trip(ne39_op, obligations):
    """The region certificate of the intact network after a fault at bus 29 cleared alone."""
    name = _fault(29, 0.1).name
    cert = certify(ne39_op.case, CertifyOptions(scenario=name, theta_deg=0.25,
                                                pm_limits=LIMITS, **CONSTANTS),
                   obligations=obligations)
    assert cert.region.holds
    return cert


def test_below_the_certified_duration_the_trajectory_stays_in_the_region(ne39_op, no_trip):
    """Every sampled fault duration below cct_certified: along the simulated saturated loop
    every V_i stays below its level and the demanded P_m inside the limits."""
    case = ne39_op.case
    dynamic = np.asarray(case.dynamic)
    system, *_ = _tube_system(ne39_op, _fault(29, 0.1).scenario, "adaptive")
    tau_star, beyond = certified_duration(no_trip, system, 2.0, tol=1e-7)
    assert tau_star > 0 and not beyond.inside
    pm_d = np.array([float(m.pm_d) for m in no_trip.machines])
    machines = no_trip.machines
    P = [np.array([[float(v) for v in row] for row in m.P]) for m in machines]
    C = np.array([float(m.bound.C) for m in machines])
    dP_m = np.array([float(m.dP_m) for m in machines])
    level = np.array([float(e.level) for e in no_trip.region.machines])
    parameters = dict(k1=np.array([float(m.k1) for m in machines]),
                      k2=np.array([float(m.k2) for m in machines]),
                      epsilon=1e-5, beta=1.0,
                      c_max=np.array([float(m.C_max) for m in machines]),
                      c_hat0=np.array([float(m.transient.C_hat_start) for m in machines]))
    buses = [m.bus for m in machines]
    delta0 = np.asarray(ne39_op.delta0)[dynamic]
    for fraction in (0.2, 0.5, 0.9, 0.99):
        tau = fraction * tau_star
        scenario = _fault(29, tau).scenario
        traj = simulate(ne39_op, scenario, control="adaptive", t_end=4.0, dt=2e-3,
                        **parameters)
        after = traj.t >= 1.0 + tau
        x1 = delta0 - np.column_stack([traj.states[f"delta_{b}"] for b in buses])[after]
        x2 = -np.column_stack([traj.states[f"omega_{b}"] for b in buses])[after]
        c_hat = np.minimum(np.column_stack([traj.states[f"c_hat_{b}"] for b in buses])[after],
                           parameters["c_max"])
        dp_hat = np.column_stack([traj.states[f"dp_hat_{b}"] for b in buses])[after]
        for k in range(len(machines)):
            x = np.column_stack([x1[:, k], x2[:, k]])
            V = 0.5 * np.einsum("ti,ij,tj->t", x, P[k], x) + 0.5 * (c_hat[:, k] - C[k]) ** 2 \
                + 0.5 * (dp_hat[:, k] - dP_m[k]) ** 2
            assert V.max() <= level[k] * (1 + 1e-9), (buses[k], fraction)
        pm = traj.pm[after]
        assert np.all(pm <= LIMITS[1] * pm_d + 1e-12) and np.all(pm >= -1e-12)


def test_the_entry_check_grows_with_the_box(no_trip):
    n = len(no_trip.machines)
    small = entry_check(no_trip, np.zeros(n), np.zeros(n), np.zeros(n))
    big = entry_check(no_trip, np.full(n, 0.01), np.full(n, 0.1), np.full(n, 0.01))
    assert small.inside and not big.inside
    assert np.all(big.ratio > small.ratio)


def test_grac_cct_prints_the_contract_fields(tmp_path):
    from toolkit.cli.main import app

    result = CliRunner().invoke(app, ["cct", "ne39", "--scenario", "d1", "--control",
                                      "adaptive", "--json"])
    assert result.exit_code == 0, result.output
    record = json.loads(result.output)
    assert list(record)[:7] == ["case", "scenario", "control", "cct_simulated_s",
                                "cct_certified_s", "method", "machines_limiting"]
    assert record["case"] == "ne39" and record["scenario"] == "d1"
    assert record["method"] == "region"
    assert 0 <= record["cct_certified_s"] <= record["cct_simulated_s"] <= 2.0
    assert record["machines_limiting"] == [39]  # d1's desired point is beyond its limit
    bad = CliRunner().invoke(app, ["cct", "ne39", "--scenario", "d1", "--control",
                                   "primitive"])
    from toolkit.errors import InputError

    assert isinstance(bad.exception, InputError) and "none, adaptive" in str(bad.exception)
