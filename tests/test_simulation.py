"""Simulation: agreement with an independent scipy implementation, energy, events, outputs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference_simulation import reference_run

from toolkit.cases import load_case
from toolkit.cases.scenario import Scenario
from toolkit.model.closed_loop import closed_loop
from toolkit.network import operating_point
from toolkit.simulation.events import fault_scenario, segments, with_clearing_time
from toolkit.simulation.integrate import Simulator, simulate
from toolkit.simulation.metrics import critical_clearing_time, first_dip, outcome, sign_changes
from toolkit.simulation.trajectory import read_csv


@pytest.fixture(scope="module")
def ne39_undamped():
    return operating_point(load_case("ne39", damping=0.0))


@pytest.mark.parametrize("scenario", ["d1", "d2"])
@pytest.mark.parametrize("damped", [False, True])
def test_classical_no_control_agrees_with_scipy(ne39_op, ne39_undamped, scenario, damped):
    """Within 0.01 degree over 5 s (both at tight tolerances)."""
    op = ne39_op if damped else ne39_undamped
    sc = op.case.scenario(scenario)
    traj = simulate(op, sc, control="none", t_end=5.0, dt=0.01, rtol=1e-10, atol=1e-10)
    ref = reference_run(op, sc, 5.0, traj.t, control="none")
    assert np.array_equal(ref["t"], traj.t)
    assert np.rad2deg(np.abs(traj.delta - ref["delta"]).max()) < 0.01
    assert np.abs(traj.omega - ref["omega"]).max() < 1e-5


@pytest.mark.parametrize("scenario", ["d1", "d2"])
def test_classical_adaptive_control_agrees_with_scipy(ne39_op, scenario):
    """The paper's law (no anti-windup; CVODES) against scipy's DOP853."""
    sc = ne39_op.case.scenario(scenario)
    traj = simulate(ne39_op, sc, control="adaptive", t_end=5.0, rtol=1e-10, atol=1e-10,
                    anti_windup=False)
    ref = reference_run(ne39_op, sc, 5.0, traj.t, control="adaptive")
    assert np.rad2deg(np.abs(traj.delta - ref["delta"]).max()) < 0.01
    assert np.abs(traj.pm - ref["pm"]).max() < 1e-2
    assert np.median(np.abs(traj.pm - ref["pm"])) < 1e-6


@pytest.mark.parametrize("scenario", ["d1", "d2"])
@pytest.mark.parametrize("scheme", ["ros2", "rk4"])
def test_default_anti_windup_agrees_with_the_independent_implementation(ne39_op, scenario,
                                                                        scheme):
    """The default (anti-windup with the limits; fixed 1 ms steps, ROS2 by default) against the
    independent implementation's own fixed steps of the same scheme with the same rule (for ROS2
    its own Jacobian, the switches held at each step's start): the same trajectory to rounding
    (measured 1e-13 degree), though the switch is hit on the way (the adaptive states of
    machine 10 stand still for a while); the paper's law differs by a tenth of a degree."""
    sc = ne39_op.case.scenario(scenario)
    traj = simulate(ne39_op, sc, control="adaptive", t_end=5.0, fixed_scheme=scheme)
    ref = reference_run(ne39_op, sc, 5.0, traj.t, control="adaptive", anti_windup=True,
                        step=1e-3, scheme=scheme)
    assert np.rad2deg(np.abs(traj.delta - ref["delta"]).max()) < 1e-9
    assert np.abs(traj.pm - ref["pm"]).max() < 1e-9
    paper = reference_run(ne39_op, sc, 5.0, traj.t, control="adaptive", step=1e-3,
                          scheme=scheme)
    assert np.rad2deg(np.abs(traj.delta - paper["delta"]).max()) > 1e-3


def test_the_default_fixed_step_is_stable_on_the_narrowing_layer(ne39_op):
    """ne39 d1, the default loop, 20 s. Late in the run the smoothing layer of g narrows until
    the explicit RK4 step of 1 ms goes unstable on it: P_m oscillates from step to step (0.5 pu
    in a hundredth of the samples), the sign changes of P_m - P_m0 and the time at the cap move.
    ROS2 at 1 ms (the default) stays within 0.01 degree and 0.03 pu of RK4 at 1/8 ms (stable
    there through the 20 s), with the same sign changes on every machine; the angles of RK4 at
    1 ms are 0.36 degree off."""
    sc = ne39_op.case.scenario("d1")
    fine = simulate(ne39_op, sc, control="adaptive", t_end=20.0, step=1.25e-4,
                    fixed_scheme="rk4")
    ros2 = simulate(ne39_op, sc, control="adaptive", t_end=20.0)
    rk4 = simulate(ne39_op, sc, control="adaptive", t_end=20.0, fixed_scheme="rk4")
    ref = outcome(fine)
    assert np.rad2deg(np.abs(ros2.delta - fine.delta).max()) < 0.01
    assert np.abs(ros2.pm - fine.pm).max() < 0.03
    assert np.quantile(np.abs(ros2.pm - fine.pm), 0.99) < 1e-3
    assert outcome(ros2).pm_sign_changes == ref.pm_sign_changes
    assert outcome(ros2).settling_time_s == pytest.approx(ref.settling_time_s, abs=0.011)
    assert np.rad2deg(np.abs(rk4.delta - fine.delta).max()) > 0.1
    assert np.quantile(np.abs(rk4.pm - fine.pm), 0.99) > 0.1
    assert outcome(rk4).pm_sign_changes != ref.pm_sign_changes


def _energy_terms(op, traj, Y, pm=None):
    """Path-independent energy and the rate of the path-dependent (transfer conductance) term."""
    pm = op.Pm0 if pm is None else pm
    M, E = op.case.M, op.E
    G, B = Y.real, Y.imag
    d, w = traj.delta, traj.omega
    diff = d[:, :, None] - d[:, None, :]
    upper = np.triu(np.ones_like(B), 1)
    EE = np.outer(E, E)
    kinetic = 0.5 * (M * w**2).sum(axis=1)
    potential = -((pm - E**2 * np.diag(G)) * d).sum(axis=1) \
        - (upper * EE * B * np.cos(diff)).sum(axis=(1, 2))
    rate = (upper * EE * G * np.cos(diff) * (w[:, :, None] + w[:, None, :])).sum(axis=(1, 2))
    return kinetic + potential, rate, kinetic


@pytest.mark.parametrize("scenario", ["d1", "d2"])
def test_energy_is_conserved_on_the_lossless_post_fault_network(ne39_undamped, scenario):
    """D = 0, no control, lossless variant (transfer conductances removed, P_m re-balanced so
    that the pre-fault point is still an equilibrium): W is constant after clearing."""
    from toolkit.simulation.report import lossless_parameters

    op = ne39_undamped
    sc = op.case.scenario(scenario)
    sim = Simulator(closed_loop(op, control="none"), sc, t_end=5.0, dt=0.01,
                    rtol=1e-10, atol=1e-10)
    params = lossless_parameters(sim)
    rest = sim.loop.model.function()(0.0, sim.loop.x0, [], params[0])[0]
    assert np.abs(np.asarray(rest)).max() < 1e-9  # still an equilibrium before the fault
    traj = sim.run(segment_parameters=params)
    post_Y = op.reduce(sc.post_fault).Y
    Y = np.diag(np.diag(post_Y.real)) + 1j * post_Y.imag
    pm = params[-1][sim.loop.model.p_blocks["pm_d"]]
    W, _, kinetic = _energy_terms(op, traj, Y, pm)
    post = traj.t >= sc.breakpoints[-1]
    drift = np.abs(W[post] - W[post][0]).max()
    assert 0.1 < kinetic[post].max() < 100.0  # a real swing, not a runaway or a system at rest
    # W sums terms of up to ~100 pu; CVODES at rtol = atol = 1e-10 keeps it to ~1e-9 of that
    E, B = op.E, Y.imag
    size = np.abs((pm - E**2 * np.diag(Y.real)) * traj.delta).sum(axis=1).max() \
        + np.abs(np.triu(np.outer(E, E) * B, 1)).sum()
    assert drift < 1e-8 * size
    assert drift < 1e-6 * kinetic[post].max()


def test_energy_with_transfer_conductances_needs_the_path_dependent_term(ne39_undamped):
    """With G_ij, W plus the integral of the path-dependent term is constant; W alone is not."""
    op = ne39_undamped
    sc = op.case.scenario("d1")
    traj = simulate(op, sc, control="none", t_end=5.0, dt=0.001, rtol=1e-10, atol=1e-10)
    W, rate, kinetic = _energy_terms(op, traj, op.reduce(sc.post_fault).Y)
    post = traj.t >= sc.breakpoints[-1]
    t, W, rate = traj.t[post], W[post], rate[post]
    path = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
    conserved = W + path
    scale = kinetic[post].max()
    assert np.abs(conserved - conserved[0]).max() < 1e-5 * scale
    assert np.abs(W - W[0]).max() > 1e-2 * scale


def test_equal_area_critical_clearing_time_of_smib():
    """The bisection CCT matches the equal-area criterion of the lossless SMIB (D = 0)."""
    op = operating_point(load_case("smib", damping=0.0))
    # fault at the machine terminal (P_e = 0 while it lasts) cleared without a trip: the
    # scenario f1 trips a circuit, after which P_max = E/1.3 < P has no equilibrium at all
    sc = fault_scenario(1, 0.1, 0.2)
    E, P, M = op.E[0], op.Pm0[0], op.case.M[0]
    delta0 = op.delta0[0]
    pmax_post = E / (0.3 + 0.5)
    delta_max = math.pi - math.asin(P / pmax_post)
    delta_c = math.acos(P * (delta_max - delta0) / pmax_post + math.cos(delta_max))
    expected = 0.1 + math.sqrt(2 * M * (delta_c - delta0) / P)
    cct = critical_clearing_time(op, sc, control="none", t_end=5.0, tol=5e-4)
    assert cct == pytest.approx(expected, abs=2e-3)


def test_events_restart_exactly_whatever_the_sampling(ne39_op):
    sc = ne39_op.case.scenario("d1")
    fine = simulate(ne39_op, sc, control="adaptive", t_end=3.0, dt=0.005)
    coarse = simulate(ne39_op, sc, control="adaptive", t_end=3.0, dt=0.03)
    common = np.searchsorted(fine.t, coarse.t)
    assert np.allclose(fine.t[common], coarse.t)
    assert np.rad2deg(np.abs(fine.delta[common] - coarse.delta).max()) < 1e-4
    k = fine.at(0.5)
    assert fine.t[k] == pytest.approx(0.5)
    assert np.abs(fine.delta[: k + 1] - fine.delta[0]).max() < 1e-9  # at rest before the fault


def test_segments_and_reset_times():
    sc = load_case("ne39").scenario("d1")
    cut = segments(sc, 5.0)
    assert [(s.t0, s.t1) for s in cut] == [(0.0, 0.5), (0.5, 0.6), (0.6, 5.0)]
    assert [s.t_reset for s in cut] == [0.0, 0.0, 0.6]
    assert cut[1].state.faults and not cut[2].state.faults
    moved = with_clearing_time(sc, 0.7)
    assert moved.breakpoints == (0.5, 0.7)


def test_trajectory_csv_contract(ne39_op, tmp_path):
    traj = simulate(ne39_op, ne39_op.case.scenario("d1"), control="adaptive", t_end=1.0)
    path = traj.to_csv(tmp_path / "run.csv")
    cols = read_csv(path)
    expected = ["t"] + [f"{q}_{b}" for b in ne39_op.case.buses for q in ("delta", "omega", "Pm")]
    assert list(cols) == expected
    assert np.allclose(np.diff(cols["t"]), 0.01)
    assert np.array_equal(cols["delta_35"], traj.delta[:, traj.column(35)])
    assert np.array_equal(cols["Pm_36"], traj.pm[:, traj.column(36)])
    assert traj.states["c_hat_35"].shape == traj.t.shape


def test_primitive_control_converges_in_the_step_and_chatters_on_the_sliding_surface():
    """Fixed-step sign control: angles converge as the step shrinks; where a machine reaches
    s = 0 its P_m chatters (sign flips at the step rate), which the smoothed control removes."""
    op = operating_point(load_case("ne39", damping=5.0))
    sc = op.case.scenario("d1")
    a = simulate(op, sc, control="primitive", t_end=12.0, step=1e-3)
    b = simulate(op, sc, control="primitive", t_end=12.0, step=5e-4)
    smooth = simulate(op, sc, control="adaptive", t_end=12.0)
    assert np.rad2deg(np.abs(a.delta - b.delta).max()) < 0.2
    tau = op.case.M_over_D()

    def flips(tr):
        s = (op.delta0 - tr.delta) - tau * tr.omega
        return np.count_nonzero(np.diff(np.sign(s), axis=0) != 0, axis=0)

    assert flips(a).max() > 50
    assert flips(smooth).max() < 10
    k = int(np.argmax(flips(a)))
    variation = lambda tr: np.abs(np.diff(tr.pm[:, k])).sum()  # noqa: E731
    assert variation(a) > 5 * variation(smooth)


def test_two_axis_rests_without_disturbance_and_idas_agrees_with_fixed_step(ne39_op):
    quiet = Scenario("quiet", "no event", ())
    rest = simulate(ne39_op, quiet, control="adaptive", model="two-axis", t_end=2.0)
    assert np.abs(rest.delta - rest.delta[0]).max() < 1e-8
    sc = ne39_op.case.scenario("d1")
    paper = {"anti_windup": False}  # IDAS (anti-windup takes the fixed step)
    idas = simulate(ne39_op, sc, control="adaptive", model="two-axis", t_end=2.0, **paper)
    # fixed 0.5 ms steps over the first 2 s, where nothing is stiff yet: RK4 (order 4) is
    # within 0.007 degree, ROS2 (order 2, the default) within 0.017 (measured)
    for scheme, tol in (("rk4", 0.01), ("auto", 0.02)):
        fixed = simulate(ne39_op, sc, control="adaptive", model="two-axis", t_end=2.0,
                         method="fixed", step=5e-4, fixed_scheme=scheme, **paper)
        assert np.rad2deg(np.abs(idas.delta - fixed.delta).max()) < tol, scheme
    assert idas.algebraic["vr_30"].shape == idas.t.shape
    # a bolted fault holds the faulted terminal at zero volts
    term = fault_scenario(35, 0.1, 0.15)
    run = simulate(ne39_op, term, control="none", model="two-axis", t_end=0.3)
    k = run.at(0.12)
    assert abs(run.algebraic["vr_35"][k]) < 1e-9 and abs(run.algebraic["vi_35"][k]) < 1e-9


def test_outcome_metrics_on_known_signals():
    assert sign_changes(np.array([0.0, 1.0, -1.0, 0.0, 2.0, 3.0, -0.5])) == 3
    assert sign_changes(np.array([1e-4, -1e-4, 1e-4])) == 0
    pm = np.array([5.0, 5.0, 4.0, 3.0, 4.5, 5.0, 2.0])
    assert first_dip(pm, 5.0) == pytest.approx(2.0)
    assert first_dip(np.full(4, 5.0), 5.0) == 0.0


def test_outcome_of_the_paper_disturbance(ne39_op):
    none = outcome(simulate(ne39_op, ne39_op.case.scenario("d1"), control="none", t_end=10.0))
    adaptive = outcome(simulate(ne39_op, ne39_op.case.scenario("d1"), control="adaptive",
                                t_end=10.0))
    assert adaptive.stable
    assert adaptive.peak_swing_deg[35] < 0.5 * none.peak_swing_deg[35]
    assert none.settling_time_s is None
    assert adaptive.first_dip_pu[35] > 0.5


def test_trajectory_reports_the_projected_adaptive_gain(ne39_op):
    """With a small C_max the model's integral c passes it; the trajectory's C_hat stops at it."""
    traj = simulate(ne39_op, ne39_op.case.scenario("d1"), control="adaptive", t_end=3.0,
                    c_max=0.3)
    c_hat = traj.states["c_hat_35"]
    assert c_hat.max() == pytest.approx(0.3)
    assert np.all(np.diff(c_hat) >= -1e-12)


def test_two_axis_with_frozen_fluxes_is_the_classical_model(ne39_op):
    """T'_d0, T'_q0 -> infinity freeze E'_d, E'_q; with x'_q = x'_d (ne39) the two-axis DAE is
    then the classical model: an independent check of its stator and network equations."""
    sc = ne39_op.case.scenario("d1")
    loop = closed_loop(ne39_op, model="two-axis", control="none")
    sim = Simulator(loop, sc, t_end=3.0, dt=0.01, rtol=1e-10, atol=1e-10)
    p = loop.set(loop.p_base, "Td0", 1e12)
    p = loop.set(p, "Tq0", 1e12)
    frozen = sim.run(p_base=p)
    classical = simulate(ne39_op, sc, control="none", t_end=3.0, rtol=1e-10, atol=1e-10)
    swing = lambda tr: tr.delta - tr.delta[0]  # noqa: E731 - q axis and EMF differ by a constant
    assert np.rad2deg(np.abs(swing(frozen) - swing(classical)).max()) < 1e-4
    assert np.rad2deg(np.abs(swing(classical)).max()) > 10.0
