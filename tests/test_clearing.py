"""The critical-clearing-time engine (toolkit.simulation.clearing) against the old method.

The old method, written out here independently: a new :class:`Simulator` per bisection step on
the scenario with its clearing moved (``with_clearing_time``), samples every 0.02 s, stable iff
no two machines ever more than pi apart (a failed run unstable). The adaptive control here is the
paper's loop (``anti_windup=False``, CVODES); the default, anti-windup with the limits (the
engine's fixed steps, ROS2), is tested against the same method in ``tests/test_saturation.py``,
and its integrator (:class:`FixedStepIntegrator`, both schemes) below.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from toolkit.cases import load_case
from toolkit.cases.contingency import Contingency
from toolkit.cases.scenario import ClearFault, Fault, Scenario, TripBranch
from toolkit.errors import InputError
from toolkit.model.closed_loop import closed_loop
from toolkit.network import operating_point
from toolkit.simulation.clearing import (
    ClearingTimeSearch,
    FixedStepIntegrator,
    RescaledIntegrator,
    bisect_clearing,
    limiting_machine,
)
from toolkit.simulation.events import fault_scenario, with_clearing_time
from toolkit.simulation.fixed_step import FixedSteps, held_switches
from toolkit.simulation.integrate import SimulationFailed, Simulator
from toolkit.simulation.metrics import critical_clearing_time

T_END = 10.0
TOL = 2e-3
LINE_16_17 = Contingency(fault_bus=16, trip=TripBranch(16, 17, at=1.1, circuit=1),
                         fault_at=1.0, clear_at=1.1)
LINE_28_29 = Contingency(fault_bus=29, trip=TripBranch(28, 29, at=1.1, circuit=1),
                         fault_at=1.0, clear_at=1.1)


def old_stable(loop, scenario: Scenario, clear_at: float, t_end: float = T_END) -> bool:
    """The old criterion: a fresh Simulator, 0.02 s samples, separation <= pi."""
    sim = Simulator(loop, with_clearing_time(scenario, clear_at), t_end=t_end, dt=0.02)
    try:
        traj = sim.run()
    except SimulationFailed:
        return False
    separation = traj.delta.max(axis=1) - traj.delta.min(axis=1)
    return bool(np.all(np.isfinite(traj.delta)) and separation.max() <= math.pi)


def old_cct(loop, scenario: Scenario, fault_at: float, max_duration: float = 1.0,
            tol: float = TOL, t_end: float = T_END) -> float:
    """The old bisection (absolute clearing time, s)."""
    lo, hi = fault_at + tol / 4, fault_at + max_duration
    if old_stable(loop, scenario, hi, t_end):
        return hi
    if not old_stable(loop, scenario, lo, t_end):
        return fault_at
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if old_stable(loop, scenario, mid, t_end):
            lo = mid
        else:
            hi = mid
    return lo


PAPER = {"anti_windup": False}  # the paper's adaptive law (it integrates while saturated)


@pytest.fixture(scope="module")
def engines(ne39_op):
    return {control: ClearingTimeSearch(ne39_op, control=control, tol=TOL, **PAPER)
            for control in ("none", "adaptive")}


def rescaled_run(loop, sim: Simulator, integ: RescaledIntegrator, chunk: float):
    """Sample times, states (nx x S, ``c_hat`` as the trajectory reports it: min(c, C_max))
    and quadratures of the simulator's segments integrated by ``integ`` in calls of at most
    ``chunk`` s."""
    x, z = loop.x0.copy(), loop.z0.copy()
    times, columns, q = [0.0], [x], np.zeros(len(loop.model.quad_names))
    for seg, p in zip(sim.segments, sim.segment_parameters(), strict=True):
        for piece in integ.segment(x, z, p, seg.t0, seg.t1, lambda _k: chunk):
            times += list(piece.t)
            columns += list(piece.x.T)
            q = q + piece.q
            x, z = piece.x[:, -1], piece.z[:, -1]
    X = np.column_stack(columns)
    if "c_hat" in loop.model.x_blocks:
        rows = loop.model.x_blocks["c_hat"]
        X[rows] = np.minimum(X[rows], loop.p_base[loop.model.p_blocks["c_max"]][:, None])
    return np.array(times), X, q


def common_samples(t_ref: np.ndarray, t_ours: np.ndarray) -> tuple[list[int], list[int]]:
    """Indices of the sample times the two grids share (to 1e-9 s)."""
    index = {round(float(t), 9): k for k, t in enumerate(t_ours)}
    pairs = [(k, index[round(float(t), 9)]) for k, t in enumerate(t_ref)
             if round(float(t), 9) in index]
    return [k for k, _ in pairs], [j for _, j in pairs]


@pytest.mark.parametrize(("model", "control", "t_end"), [
    ("classical", "none", 5.0), ("classical", "adaptive", 5.0), ("two-axis", "adaptive", 2.0)])
def test_rescaled_integrator_reproduces_the_simulator(ne39_op, model, control, t_end):
    """ne39 d1 at the common sample times. One call per segment: the angles and speeds of
    ``Simulator.run`` within 1e-6 (rad, rad/s) and its quadratures (scaled by T) within 1e-6
    relative. Every block of states, in one call per segment and in calls of 0.5 s (restarts,
    as the engine's chunks), as accurate as the simulator's against a run at rtol = atol =
    1e-12: within 3 times its error (both are 1e-8 solutions, whose global errors reach 4e-6 rad
    on the undamped drift of the uncontrolled angles and 2e-5 on the adaptive gains; measured
    0.2 to 2.4 times the simulator's, block by block)."""
    loop = closed_loop(ne39_op, model=model, control=control, **PAPER)
    d1 = ne39_op.case.scenario("d1")
    sim = Simulator(loop, d1, t_end=t_end, dt=0.01)
    traj = sim.run()
    tight = Simulator(loop, d1, t_end=t_end, dt=0.01, rtol=1e-12, atol=1e-12).run()
    names = loop.model.x_names
    reference = np.vstack([traj.states[name] for name in names])
    exact = np.vstack([tight.states[name] for name in names])
    blocks = loop.model.x_blocks.values()
    simulator_error = np.array([np.abs(reference[b] - exact[b]).max() for b in blocks])
    rows = np.r_[np.arange(loop.model.x.numel())[loop.model.x_blocks["delta"]],
                 np.arange(loop.model.x.numel())[loop.model.x_blocks["omega"]]]
    # segments of 0.5, 0.1 and t_end - 0.6 s: with K = 100 (t_end - 0.6) the samples of the
    # last two segments fall on the simulator's 0.01 s grid, and some of the first's
    whole = RescaledIntegrator(loop, samples=round(100 * (t_end - 0.6)))
    for integ, chunk in ((whole, t_end), (RescaledIntegrator(loop, samples=50), 0.5)):
        t, X, q = rescaled_run(loop, sim, integ, chunk)
        theirs, ours = common_samples(traj.t, t)
        assert len(theirs) > 0.75 * traj.t.size  # short calls: finer samples
        error = np.array([np.abs(X[b][:, ours] - exact[b][:, theirs]).max() for b in blocks])
        assert np.all(error <= 3 * simulator_error + 1e-7)
        if integ is whole:
            assert np.abs(X[rows][:, ours] - reference[rows][:, theirs]).max() < 1e-6
            for k, name in enumerate(loop.model.quad_names):
                assert q[k] == pytest.approx(traj.quadratures[name], rel=1e-6, abs=1e-9)


@pytest.mark.parametrize(("contingency", "control"), [
    (LINE_16_17, "none"), (LINE_16_17, "adaptive"), (LINE_28_29, "adaptive")])
def test_cct_agrees_with_the_old_bisection(ne39_op, engines, contingency, control):
    result = engines[control].search(contingency)
    loop = engines[control].loop
    expected = old_cct(loop, contingency.scenario, contingency.fault_at)
    assert abs(result.clear_at_s - expected) <= TOL
    assert result.cct_s == pytest.approx(result.clear_at_s - contingency.fault_at)
    assert result.runs <= 2 + math.ceil(math.log2(1.0 / TOL))
    if result.stable_at_longest:
        assert result.cct_s == 1.0 and result.limiting_bus is None
    else:
        # (3) stable just below, unstable just above, by the old Simulator
        assert old_stable(loop, contingency.scenario, result.clear_at_s)
        assert not old_stable(loop, contingency.scenario, result.clear_at_s + TOL)
        # (4) the limiting machine is a machine
        assert result.limiting_bus in ne39_op.case.buses


def test_limiting_bus_is_a_machine_and_the_search_reuses_the_engine(ne39_op, engines):
    engine = engines["none"]
    before = engine.runs
    first = engine.search(LINE_16_17)
    assert not (first.stable_at_longest or first.unstable_at_shortest)
    assert first.limiting_bus in ne39_op.case.buses
    assert engine.runs - before == first.runs
    assert engine.search(LINE_16_17) == first  # the cached pre-fault state changes nothing
    # a scenario with the same events gives the same answer, as critical_clearing_time does
    assert engine.search(LINE_16_17.scenario) == first
    assert critical_clearing_time(ne39_op, LINE_16_17.scenario, tol=TOL) == first.clear_at_s


def test_contingencies_without_a_clearing_time_are_refused(ne39_op, engines):
    engine = engines["none"]
    runs = engine.runs
    with pytest.raises(InputError, match="no fault"):
        engine.search(Contingency(None, TripBranch(16, 17, at=1.0, circuit=1), 1.0))
    with pytest.raises(InputError, match="no fault"):
        engine.search(Scenario("empty", "nothing"))
    two = Scenario("two", "two faults", (Fault(2, 0.5), ClearFault(2, 0.6), Fault(16, 0.7),
                                         ClearFault(16, 0.8)))
    with pytest.raises(InputError, match="2 faults"):
        engine.search(two)
    late_trip = Scenario("late", "trip later", (Fault(2, 0.5), ClearFault(2, 0.6),
                                                TripBranch(1, 2, at=0.7)))
    with pytest.raises(InputError, match="trip"):
        engine.search(late_trip)
    with pytest.raises(InputError, match="islands"):  # at once, before any run
        engine.search(Contingency(16, TripBranch(16, 19, at=1.1, circuit=1), 1.0, 1.1))
    assert engine.runs == runs
    with pytest.raises(InputError, match="primitive"):
        ClearingTimeSearch(ne39_op, control="primitive")


def test_smib_equal_area_and_limiting_machine():
    """The lossless SMIB (D = 0) faulted at the terminal: the equal-area CCT within 2 ms, the
    limiting machine the only one; the infinite bus is the centre of angle."""
    op = operating_point(load_case("smib", damping=0.0))
    E, P, M = op.E[0], op.Pm0[0], op.case.M[0]
    delta0 = op.delta0[0]
    pmax_post = E / (0.3 + 0.5)
    delta_max = math.pi - math.asin(P / pmax_post)
    delta_c = math.acos(P * (delta_max - delta0) / pmax_post + math.cos(delta_max))
    expected = math.sqrt(2 * M * (delta_c - delta0) / P)
    engine = ClearingTimeSearch(op, control="none", t_end=5.0, tol=5e-4)
    result = engine.search(Contingency(fault_bus=1, trip=None, fault_at=0.1, clear_at=0.2))
    assert result.cct_s == pytest.approx(expected, abs=2e-3)
    assert result.limiting_bus == 1
    assert engine.search(fault_scenario(1, 0.1, 0.2)) == result
    # f1 trips a circuit after which there is no equilibrium: unstable at once
    shortest = engine.search(op.case.scenario("f1"))
    assert shortest.unstable_at_shortest and shortest.cct_s == 0.0 and shortest.runs == 2
    assert shortest.clear_at_s == 0.1 and shortest.limiting_bus == 1
    for anti_windup in (True, False):
        adaptive = ClearingTimeSearch(operating_point(load_case("smib")), control="adaptive",
                                      t_end=5.0, anti_windup=anti_windup)
        assert adaptive.fixed is anti_windup
        result = adaptive.search(op.case.scenario("f1"))
        assert result.stable_at_longest and result.limiting_bus is None and result.runs == 1
    assert limiting_machine(np.array([2.0, 0.5]), np.array([0.1, math.inf])) == 0


def test_primitive_control_keeps_the_simulator_path(smib_op):
    """critical_clearing_time with the primitive controller: Simulator runs, same bisection."""
    sc = fault_scenario(1, 0.1, 0.2)
    cct = critical_clearing_time(smib_op, sc, control="primitive", t_end=2.0, tol=0.02)
    loop = closed_loop(smib_op, control="primitive")
    assert cct == pytest.approx(old_cct(loop, sc, 0.1, tol=0.02, t_end=2.0))


def test_bisection_follows_the_documented_steps():
    calls = []

    def stable(clear_at):
        calls.append(clear_at)
        return clear_at <= 1.3, None if clear_at <= 1.3 else 7

    result = bisect_clearing(stable, 1.0, 1.0, 0.01)
    assert calls[:2] == [2.0, 1.0 + 0.01 / 4]
    assert result.runs == len(calls)
    assert 1.3 - 0.01 <= result.clear_at_s <= 1.3 and result.limiting_bus == 7


def _run(integ, loop, x, p, t0, t1, chunk=None):
    """Times and states of ``integ.segment`` over ``[t0, t1]`` in calls of ``chunk`` s."""
    times, columns, q = [], [], np.zeros(0)
    for piece in integ.segment(x, loop.z0, p, t0, t1,
                               None if chunk is None else (lambda _k: chunk)):
        times += list(piece.t)
        columns += list(piece.x.T)
        q = piece.q if q.size == 0 else q + piece.q
    return np.array(times), np.column_stack(columns), q


@pytest.mark.parametrize("scheme", ["ros2", "rk4"])
@pytest.mark.parametrize("model", ["classical", "two-axis"])
def test_fixed_step_integrator_is_the_simulators_scheme(ne39_op, model, scheme):
    """On ne39 d1 (anti-windup, whose right-hand side switches) with segments of whole numbers of
    1 ms steps, the states after every step and the quadratures are those of Simulator's fixed
    step (the same scheme on the same grid) to rounding."""
    loop = closed_loop(ne39_op, model=model, control="adaptive")
    t_end = 2.0 if model == "classical" else 1.0
    sim = Simulator(loop, ne39_op.case.scenario("d1"), t_end=t_end, dt=0.01, fixed_scheme=scheme)
    assert sim.fixed and sim.fixed_scheme == scheme
    traj = sim.run()
    integ = FixedStepIntegrator(loop, step=1e-3, scheme=scheme)
    assert integ.scheme == scheme
    x = loop.x0.copy()
    times, columns, q = [0.0], [x], np.zeros(len(loop.model.quad_names))
    for seg, p in zip(sim.segments, sim.segment_parameters(), strict=True):
        t, X, qs = _run(integ, loop, x, p, seg.t0, seg.t1, chunk=0.25)
        times += list(t)
        columns += list(X.T)
        q = q + qs
        x = X[:, -1]
    X = np.column_stack(columns)
    theirs, ours = common_samples(traj.t, np.array(times))
    assert len(theirs) == traj.t.size
    for block in ("delta", "omega", "dp_hat"):
        rows = loop.model.x_blocks[block]
        expected = np.vstack([traj.states[name] for name in np.array(loop.model.x_names)[rows]])
        assert np.abs(X[rows][:, ours] - expected[:, theirs]).max() < 1e-11, block
    for k, name in enumerate(loop.model.quad_names):
        assert q[k] == pytest.approx(traj.quadratures[name], rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("scheme", ["ros2", "rk4"])
def test_fixed_steps_do_not_depend_on_the_calls_or_the_segment_length(ne39_op, scheme):
    """Steps of exactly ``step`` from the segment's start: the same states on the common grid
    whatever the calls (one, 0.1 s, 0.0123 s rounded to whole steps) and whatever the segment's
    end; the last step shortened to end on t1 (its time exactly t1)."""
    loop = closed_loop(ne39_op, control="adaptive")
    p = loop.parameters(ne39_op.case.scenario("d1").state_at(0.5), 0.0)
    integ = FixedStepIntegrator(loop, step=1e-3, quadratures=False, scheme=scheme)
    t_one, X_one, _ = _run(integ, loop, loop.x0, p, 0.5, 0.8)
    assert t_one.size == 300 and t_one[-1] == 0.8
    assert np.allclose(np.diff(t_one), 1e-3, rtol=0, atol=1e-12)
    for chunk in (0.1, 0.0123):
        t, X, _ = _run(integ, loop, loop.x0, p, 0.5, 0.8, chunk)
        assert np.array_equal(t, t_one) and np.array_equal(X, X_one)
    t_long, X_long, _ = _run(integ, loop, loop.x0, p, 0.5, 0.85371)
    assert t_long[-1] == 0.85371 and t_long.size == 354
    assert t_long[-1] - t_long[-2] == pytest.approx(0.00071, abs=1e-12)
    assert np.array_equal(X_long[:, :300], X_one)
    t_short, X_short, _ = _run(integ, loop, loop.x0, p, 0.5, 0.5004)
    assert t_short.tolist() == [0.5004] and X_short.shape == (loop.model.x.numel(), 1)


def test_the_fixed_step_engine_checks_after_every_step(ne39_op):
    with pytest.raises(InputError, match="sample_dt"):
        ClearingTimeSearch(ne39_op, control="adaptive", sample_dt=5e-4)
    with pytest.raises(InputError, match="step"):
        ClearingTimeSearch(ne39_op, control="adaptive", step=0.0)
    with pytest.raises(InputError, match="fixed-step scheme 'euler'"):
        ClearingTimeSearch(ne39_op, control="adaptive", fixed_scheme="euler")
    engine = ClearingTimeSearch(ne39_op, control="adaptive")
    assert engine.fixed_scheme == "rk4" and engine.integrator.scheme == "rk4"
    for scheme in ("auto", "ros2"):
        assert ClearingTimeSearch(ne39_op, control="adaptive",
                                  fixed_scheme=scheme).integrator.scheme == "ros2"
    loop = closed_loop(ne39_op, control="adaptive")
    with pytest.raises(InputError, match="anti-windup"):
        RescaledIntegrator(loop)


def test_held_switches_replays_the_function_with_its_switches_held():
    """``held(inputs, switches(inputs))`` is the function, also with a switch inside another's
    operand; with other values the switches stay where they are put."""
    x = ca.SX.sym("x", 2)
    inner = ca.if_else(x[0] > 0, x[1] ** 2, -x[1])
    f = ca.Function("f", [x], [ca.vertcat(ca.sign(inner) * ca.fmin(x[0], 1.0), ca.fabs(x[1]))])
    held, switches = held_switches(f)
    assert switches.nnz_out(0) == 2  # x0 > 0 and sign(inner)
    for point in ([0.5, -2.0], [-0.5, 3.0], [2.0, 0.1]):
        b = switches(point)
        assert np.array_equal(np.asarray(held(point, b)), np.asarray(f(point)))
    assert np.asarray(held([0.5, 2.0], [1, -1])).ravel().tolist() == [-0.5, 2.0]


def test_ros2_with_held_switches_is_the_default_where_nothing_switches(ne39_op):
    """Off the switching surfaces holding the switches changes nothing: the uncontrolled loop
    (no switch in its right-hand side) gives the same steps either way, and both stay on the
    equilibrium of the intact network."""
    loop = closed_loop(ne39_op, control="none")
    y = np.concatenate([loop.x0, np.zeros(loop.model.quad.numel()), [0.0]])
    p = loop.parameters(ne39_op.case.scenario("d1").state_at(0.5), 0.0)
    grid = np.tile([[0.5], [1e-3], [1e-3]], (1, 50))
    default = FixedSteps(loop).run(y, p, grid)
    held = FixedSteps(loop, hold_switches=True).run(y, p, grid)
    assert np.abs(held - default).max() < 1e-13
    rest = FixedSteps(loop).run(y, loop.p_base, grid)
    assert np.abs(rest[:loop.model.x.numel(), -1] - loop.x0).max() < 1e-10
