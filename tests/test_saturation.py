"""Issue 13 (part 1): P_m limits with conditional integration (anti-windup): model, proofs."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from proofs import saturation
from toolkit.cases.contingency import Contingency
from toolkit.cases.scenario import TripBranch
from toolkit.model.closed_loop import closed_loop
from toolkit.simulation.events import segments
from toolkit.simulation.integrate import Simulator, simulate
from toolkit.symbolic.obligation import Status
from toolkit.symbolic.runner import run_all

T_END = 5.0
BUS = 39  # machine 10, held at the upper limit after the first dip of d1


@pytest.fixture(scope="module")
def d1(ne39_op):
    return ne39_op.case.scenario("d1")


@pytest.fixture(scope="module")
def windup_run(ne39_op, d1):
    loop = closed_loop(ne39_op, control="adaptive", anti_windup=True)
    return loop, Simulator(loop, d1, t_end=T_END, dt=0.01).run()


def test_on_by_default(ne39_op, d1, windup_run):
    """The default is the anti-windup trajectory (fixed ROS2 steps; RK4 for the primitive
    controller); off is the paper's loop (CVODES)."""
    _, on = windup_run
    default = simulate(ne39_op, d1, control="adaptive", t_end=T_END)
    assert closed_loop(ne39_op, control="adaptive").anti_windup is True
    assert np.array_equal(default.delta, on.delta) and np.array_equal(default.pm, on.pm)
    assert all(np.array_equal(default.states[k], on.states[k]) for k in on.states)
    off = closed_loop(ne39_op, control="adaptive", anti_windup=False)
    assert not Simulator(off, d1, t_end=T_END).fixed
    on = Simulator(windup_run[0], d1, t_end=T_END)
    assert on.fixed and on.fixed_scheme == "ros2"  # L-stable fixed steps (the default "auto")
    primitive = Simulator(closed_loop(ne39_op, control="primitive"), d1, t_end=T_END)
    assert primitive.fixed and primitive.fixed_scheme == "rk4"


def test_no_effect_without_limits(ne39_op, d1):
    a = simulate(ne39_op, d1, control="adaptive", t_end=T_END, limits=False, anti_windup=False)
    b = simulate(ne39_op, d1, control="adaptive", t_end=T_END, limits=False)
    assert np.array_equal(a.delta, b.delta)
    assert all(np.array_equal(a.states[k], b.states[k]) for k in a.states)


def _demand(loop, traj, t_reset):
    """The demanded (unclipped) P_m of every machine at the samples, from the states."""
    m = loop.model
    x = np.array([traj.states[n] for n in m.x_names])
    p = loop.set(loop.parameters(None, t_reset), "limits", 0.0)
    out = m.output_function()
    return np.array([np.asarray(out(t, x[:, i], [], p)[2]).ravel()
                     for i, t in enumerate(traj.t)])


def test_adaptation_stops_while_the_saturation_would_deepen(windup_run, d1):
    loop, traj = windup_run
    post = segments(d1, T_END)[-1]
    u = _demand(loop, traj, post.t_reset)
    k = traj.buses.index(BUS)
    j = loop.model.dynamic_buses.index(BUS)
    p = loop.p_base
    s = (p[loop.model.p_blocks["delta_d"]][j] - traj.delta[:, k]
         - p[loop.model.p_blocks["tau"]][j] * traj.omega[:, k])
    upper = 1.05 * traj.pm0[k]
    # 1e-3 pu above the limit: off the boundary, where the switch slides (Filippov) and the
    # fixed-step solution chatters between w = 0 and w = 1
    deep = (u[:, k] > upper + 1e-3) & (s > 0) & (traj.t > post.t0)
    pairs = deep[:-1] & deep[1:]
    assert pairs.sum() > 100  # about 2.3 s of the 5 s
    assert np.all(traj.pm[deep, k] == upper)
    for name in (f"c_hat_{BUS}", f"dp_hat_{BUS}"):
        steps = np.abs(np.diff(traj.states[name]))
        assert steps[pairs].max() == 0.0, name
        assert steps[~pairs].max() > 1e-3, name  # they do move elsewhere


def test_windup_is_smaller(ne39_op, d1, windup_run):
    _, on = windup_run
    off = simulate(ne39_op, d1, control="adaptive", t_end=T_END, anti_windup=False)
    assert on.states[f"dp_hat_{BUS}"][-1] < 0.2 * off.states[f"dp_hat_{BUS}"][-1]
    assert on.states[f"c_hat_{BUS}"][-1] < 0.2 * off.states[f"c_hat_{BUS}"][-1]


def test_the_weight_is_elementwise(ne39_op):
    loop = closed_loop(ne39_op, control="adaptive", anti_windup=True)
    m = loop.model
    n = len(m.dynamic_buses)
    ode = m.ode[m.x_blocks["c_hat"]]
    for block in ("delta", "omega", "c_hat", "dp_hat"):
        jac = ca.jacobian(ode, m.x[m.x_blocks[block]]).sparsity()
        assert set(zip(*jac.get_triplet(), strict=True)) <= {(i, i) for i in range(n)}, block


def test_obligation_statuses():
    results = {r.id: r for r in run_all(saturation.OBLIGATIONS)}
    assert {k: r.status for k, r in results.items()} == {
        "saturation-inside": Status.PROVED, "saturation-excess": Status.PROVED}
    excess = results["saturation-excess"]
    assert saturation.kappa() == -1
    assert len(excess.witnesses) == 4 and excess.counterexample is not None
    assert {w.relation for w in excess.witnesses} == {">0", "<0"}


def test_a_planted_sign_error_fails(monkeypatch):
    monkeypatch.setattr(saturation, "KAPPA_SIGN", -1)
    r = saturation.saturation_excess()
    assert r.status is Status.INCONCLUSIVE
    failed = [s.claim for s in r.steps if not s.holds]
    assert len(failed) == 2 and all("Branch" in c for c in failed)


def test_cli_flag():
    import json

    from typer.testing import CliRunner

    from toolkit.cli.main import app

    args = ["simulate", "smib", "--scenario", "f1", "--control", "adaptive", "--t-end", "1",
            "--json"]
    runner = CliRunner()
    default = runner.invoke(app, args)
    on = runner.invoke(app, [*args, "--anti-windup"])
    off = runner.invoke(app, [*args, "--no-anti-windup"])
    assert default.exit_code == on.exit_code == off.exit_code == 0, (
        default.output + on.output + off.output)
    assert json.loads(default.output)["anti_windup"] is True
    assert json.loads(on.output) == json.loads(default.output)
    assert json.loads(off.output)["anti_windup"] is False


LINE_28_29 = Contingency(fault_bus=29, trip=TripBranch(28, 29, at=1.1, circuit=1),
                         fault_at=1.0, clear_at=1.1)
LINE_26_29 = Contingency(fault_bus=29, trip=TripBranch(26, 29, at=1.1, circuit=1),
                         fault_at=1.0, clear_at=1.1)
CCT_TOL = 2e-3


def _simulator_stable(loop, scenario, clear_at: float) -> bool:
    """Stable by a fresh Simulator (``auto``: the fixed step for anti-windup), 0.02 s samples,
    no two machines more than pi apart (a failed run unstable)."""
    from toolkit.simulation.events import with_clearing_time
    from toolkit.simulation.integrate import SimulationFailed

    sim = Simulator(loop, with_clearing_time(scenario, clear_at), t_end=10.0, dt=0.02)
    assert sim.fixed
    try:
        traj = sim.run()
    except SimulationFailed:
        return False
    separation = traj.delta.max(axis=1) - traj.delta.min(axis=1)
    return bool(np.all(np.isfinite(traj.delta)) and separation.max() <= np.pi)


# the two ne39 line faults whose adaptive CCT is below the longest fault searched (1 s)
@pytest.mark.parametrize("contingency", [LINE_28_29, LINE_26_29], ids=("28-29", "26-29"))
def test_the_clearing_time_engine_searches_the_anti_windup_law(ne39_op, contingency):
    """The engine's fixed-step search (anti-windup with limits, the default) agrees with the
    bisection run through Simulator's fixed step within one tolerance: the simulator finds the
    engine's critical clearing stable and the one a tolerance later unstable; and
    critical_clearing_time gives the engine's answer. The paper's loop keeps CVODES."""
    from toolkit.simulation.clearing import ClearingTimeSearch, bisect_clearing
    from toolkit.simulation.metrics import critical_clearing_time

    engine = ClearingTimeSearch(ne39_op, control="adaptive", tol=CCT_TOL)
    assert engine.fixed and engine.loop.anti_windup and engine.loop.limits
    assert not ClearingTimeSearch(ne39_op, control="adaptive", anti_windup=False).fixed
    result = engine.search(contingency)
    assert not (result.stable_at_longest or result.unstable_at_shortest)
    loop, scenario = engine.loop, contingency.scenario
    assert _simulator_stable(loop, scenario, result.clear_at_s)
    assert not _simulator_stable(loop, scenario, result.clear_at_s + CCT_TOL)
    by_simulator = bisect_clearing(lambda c: (_simulator_stable(loop, scenario, c), None),
                                   contingency.fault_at, 1.0, CCT_TOL)
    assert abs(by_simulator.clear_at_s - result.clear_at_s) <= CCT_TOL
    assert critical_clearing_time(ne39_op, scenario, control="adaptive",
                                  tol=CCT_TOL) == result.clear_at_s
