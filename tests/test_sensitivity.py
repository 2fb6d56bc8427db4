"""Sensitivities: forward and adjoint derivatives against central finite differences."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from toolkit.cli.main import app
from toolkit.errors import InputError
from toolkit.model.closed_loop import QUADRATURES, closed_loop
from toolkit.model.network import branch_rows, internal_network
from toolkit.simulation.integrate import Simulator
from toolkit.simulation.sensitivity import (
    METRICS,
    derivative_function,
    directions,
    metric_values,
    sensitivities,
)

WRT = "k1,k2,epsilon,beta,c_max,M,D,M@35,x@26-28"
PAPER = {"anti_windup": False}
"""The paper's law: a smooth right-hand side, CVODES/IDAS sensitivities (anti-windup, the
default, switches and takes the fixed step: test_the_default_anti_windup_loop_is_differentiated
below)."""


@pytest.fixture(scope="module")
def d1_sim(ne39_op):
    # C_max = 0.5 pu: the projection of eqn 13 is active within the 4 s, so dJ/dC_max != 0
    loop = closed_loop(ne39_op, control="adaptive", **PAPER, c_max=0.5, quadratures=QUADRATURES)
    return Simulator(loop, ne39_op.case.scenario("d1"), t_end=4.0, dt=0.01,
                     rtol=1e-10, atol=1e-10)


@pytest.fixture(scope="module")
def d1_forward(d1_sim):
    return sensitivities(d1_sim, WRT, method="forward")


def _central(sim, direction, h):
    ps = sim.segment_parameters()
    up = metric_values(sim.run(segment_parameters=[p + h * d for p, d in zip(ps, direction.dp,
                                                                                  strict=True)]))
    dn = metric_values(sim.run(segment_parameters=[p - h * d for p, d in zip(ps, direction.dp,
                                                                                  strict=True)]))
    return {m: (up[m] - dn[m]) / (2 * h) for m in up}


def test_metric_gradients_match_finite_differences(d1_sim, d1_forward):
    for k, direction in enumerate(d1_forward.directions):
        h = 1e-3 * max(abs(direction.value), 1e-3)
        fd = _central(d1_sim, direction, h)
        for metric in METRICS:
            exact = d1_forward.gradient[metric][k]
            scale = max(abs(exact), 1e-3 * abs(d1_forward.metrics[metric]) / abs(direction.value))
            assert abs(exact - fd[metric]) < 1e-2 * scale, (direction.name, metric)


def test_line_reactance_direction_is_the_exact_network_derivative(d1_sim, d1_forward, ne39_op):
    """Finite difference through a real change of the branch reactance and re-reduction."""
    direction = next(d for d in d1_forward.directions if d.name == "x@26-28")
    k = d1_forward.directions.index(direction)
    rows = branch_rows(ne39_op, 26, 28)
    x0 = direction.value
    h = 1e-4 * x0
    runs = []
    for x in (x0 + h, x0 - h):
        params = d1_sim.segment_parameters()
        for seg, p in zip(d1_sim.segments[1:], params[1:], strict=True):
            Y = internal_network(ne39_op, seg.state, {r: x for r in rows})
            p[d1_sim.loop.model.p_blocks["G"]] = Y.real.ravel(order="F")
            p[d1_sim.loop.model.p_blocks["B"]] = Y.imag.ravel(order="F")
        runs.append(metric_values(d1_sim.run(segment_parameters=params)))
    for metric in METRICS:
        fd = (runs[0][metric] - runs[1][metric]) / (2 * h)
        assert fd == pytest.approx(d1_forward.gradient[metric][k], rel=1e-2)


def test_trajectory_sensitivities_match_finite_differences(d1_sim, d1_forward):
    k = [d.name for d in d1_forward.directions].index("k2")
    direction = d1_forward.directions[k]
    h = 1e-4
    ps = d1_sim.segment_parameters()
    up = d1_sim.run(segment_parameters=[p + h * d for p, d in zip(ps, direction.dp, strict=True)])
    dn = d1_sim.run(segment_parameters=[p - h * d for p, d in zip(ps, direction.dp, strict=True)])
    fd_delta = (up.delta - dn.delta) / (2 * h)
    fd_pm = (up.pm - dn.pm) / (2 * h)
    exact = d1_forward.d_delta[:, :, k]
    assert np.abs(exact).max() > 1e-3
    assert np.abs(exact - fd_delta).max() < 1e-3 * np.abs(exact).max()
    assert np.median(np.abs(d1_forward.d_pm[:, :, k] - fd_pm)) < 1e-4


def test_adjoint_equals_forward(d1_sim, d1_forward):
    adjoint = sensitivities(d1_sim, "k1,k2,epsilon,beta", method="adjoint")
    for metric in METRICS:
        # both from CVODES at rtol 1e-10: they agree to its error control, not to round-off
        assert np.allclose(adjoint.gradient[metric], d1_forward.gradient[metric][:4],
                           rtol=1e-5, atol=1e-9), metric
    # the trajectories' sensitivities, computed on demand after the adjoint, are the forward
    # ones (of fewer directions: other steps, equal to the error control)
    reference = d1_forward.d_delta[:, :, :4]
    assert np.abs(adjoint.d_delta - reference).max() < 1e-6 * np.abs(reference).max()


def _integrators(function, found=None):
    """Every CVODES/IDAS function called (at any depth) by a casadi function."""
    found = {} if found is None else found
    if function.class_name() != "MXFunction":
        return found
    for k in range(function.n_instructions()):
        node = function.instruction_MX(k)
        if node.is_call():
            called = node.which_function()
            if called.name() in found:
                continue
            if called.class_name() in ("CvodesInterface", "IdasInterface"):
                found[called.name()] = called
            _integrators(called, found)
    return found


def test_forward_and_adjoint_are_different_computations(smib_op):
    """Forward: integrators carrying n sensitivity columns; adjoint: integrators with n_metrics
    adjoint seeds (backward CVODES) and no forward sensitivities; both cached per simulator."""
    sim = Simulator(closed_loop(smib_op, control="adaptive", **PAPER),
                    smib_op.case.scenario("f1"), t_end=1.0)
    forward = derivative_function(sim, "forward", 3)
    assert derivative_function(sim, "forward", 3) is forward
    adjoint = derivative_function(sim, "adjoint", 3, ("angle_error", "pm_effort"))
    nx = sim.loop.model.x.numel()
    fwd_integrators = [f for f in _integrators(forward).values() if f.size_in("x0")[1] > 1]
    assert fwd_integrators
    for f in fwd_integrators:  # nominal + 3 sensitivity columns, no adjoint seeds
        assert f.size_in("x0") == (nx, 4) and f.numel_in("adj_qf") == 0
    adj_integrators = [f for f in _integrators(adjoint).values() if f.numel_in("adj_qf")]
    assert adj_integrators
    for f in adj_integrators:  # one state column; seeds on 2 quadratures at every output time
        assert f.size_in("x0") == (nx, 1)
        assert f.size_in("adj_qf")[1] == 2 * f.size_out("xf")[1] and f.numel_out("adj_p") > 0


def test_derivative_functions_are_built_once(smib_op, monkeypatch):
    import toolkit.simulation.sensitivity as sensitivity_module

    sim = Simulator(closed_loop(smib_op, control="adaptive", **PAPER),
                    smib_op.case.scenario("f1"), t_end=1.0)
    built = []
    for name in ("forward", "reverse"):
        original = getattr(sensitivity_module.ca, name)
        monkeypatch.setattr(sensitivity_module.ca, name,
                            lambda *a, _o=original, _n=name, **k: built.append(_n) or _o(*a, **k))
    first = sensitivities(sim, "k1,k2")
    second = sensitivities(sim, "beta,epsilon")  # same count of directions: same function
    assert built == ["forward"]
    sensitivities(sim, "k1,k2,beta", method="adjoint")
    sensitivities(sim, "M,D", method="adjoint")
    assert built == ["forward", "reverse"]
    assert first.gradient["angle_error"].shape == second.gradient["angle_error"].shape == (2,)


@pytest.fixture(scope="module")
def d1_tight(ne39_op):
    """d1 with the integrators' tolerances near their limit, for 1e-5 checks.

    At rtol 1e-10 the run-to-run noise of pm_effort (the kinks of |P_m - P_m0| and of the
    limits) is about 3e-8 relative, which caps a central difference near 5e-6; at 1e-11 it is
    about 1e-9 (at 1e-12 the backward CVODES problem exceeds its step limit).
    """
    loop = closed_loop(ne39_op, control="adaptive", **PAPER, c_max=0.5, quadratures=QUADRATURES)
    return Simulator(loop, ne39_op.case.scenario("d1"), t_end=4.0, dt=0.01,
                     rtol=1e-11, atol=1e-13)


def _real_line_change(sim, op, rows, x):
    params = sim.segment_parameters()
    for seg, p in zip(sim.segments[1:], params[1:], strict=True):
        Y = internal_network(op, seg.state, {r: x for r in rows})
        p[sim.loop.model.p_blocks["G"]] = Y.real.ravel(order="F")
        p[sim.loop.model.p_blocks["B"]] = Y.imag.ravel(order="F")
    return metric_values(sim.run(segment_parameters=params))


@pytest.mark.parametrize("method", ["forward", "adjoint"])
def test_integral_gradients_match_tight_central_differences(d1_tight, ne39_op, method):
    """Both methods to 1e-5 relative against fourth-order central differences.

    The stencil (-J(2h) + 8 J(h) - 8 J(-h) + J(-2h)) / 12h has truncation error
    h^4 |J^(5)| / 30 (about 1e-9 relative at h = 5e-3 theta) and noise about 1.5 eps |J| / h
    (eps ~ 1e-9 at rtol 1e-11: 3e-7): h = 5e-3 theta is near their balance (measured at rtol
    1e-12: at most 2e-7 against the exact gradients, where the second-order difference at its
    best step reached 5e-7 and at h / 2 up to 3e-5 on pm_effort). The line reactance changes
    for real, with a new reduction.
    """
    result = sensitivities(d1_tight, "k1,k2,x@26-28", method=method,
                           metrics=("angle_error", "pm_effort"))
    rows = branch_rows(ne39_op, 26, 28)
    ps = d1_tight.segment_parameters()
    for k, direction in enumerate(result.directions):
        h = 5e-3 * direction.value
        if direction.name.startswith("x@"):
            runs = {s: _real_line_change(d1_tight, ne39_op, rows, direction.value + s * h)
                    for s in (-2, -1, 1, 2)}
        else:
            runs = {s: metric_values(d1_tight.run(segment_parameters=[
                p + s * h * d for p, d in zip(ps, direction.dp, strict=True)]))
                for s in (-2, -1, 1, 2)}
        for metric in ("angle_error", "pm_effort"):
            fd = (-runs[2][metric] + 8 * runs[1][metric] - 8 * runs[-1][metric]
                  + runs[-2][metric]) / (12 * h)
            exact = result.gradient[metric][k]
            assert abs(exact - fd) < 1e-5 * abs(fd), (direction.name, metric, exact, fd)


def test_integral_metrics_need_their_quadrature(ne39_op):
    """A loop integrates the default quadratures unless asked: the others' gradients are refused
    in a sentence, and the default metrics are the peak and the loop's integrals."""
    loop = closed_loop(ne39_op, control="adaptive", **PAPER)
    assert loop.model.quad_names == ("angle_error", "pm_effort")
    sim = Simulator(loop, ne39_op.case.scenario("d1"), t_end=0.5, dt=0.01)
    with pytest.raises(InputError, match="does not integrate 'pm_effort_sq'"):
        sensitivities(sim, "k1", metrics=("pm_effort_sq",))
    result = sensitivities(sim, "k1")
    assert set(result.gradient) == {"angle_error", "peak_deviation", "pm_effort"}


def test_c_max_matters_when_the_projection_is_active(d1_forward):
    k = [d.name for d in d1_forward.directions].index("c_max")
    assert abs(d1_forward.gradient["angle_error"][k]) > 1e-3
    assert abs(d1_forward.gradient["pm_effort"][k]) > 1e-2


def test_two_axis_forward_sensitivities_match_finite_differences(ne39_op):
    loop = closed_loop(ne39_op, model="two-axis", control="adaptive", **PAPER)
    sim = Simulator(loop, ne39_op.case.scenario("d1"), t_end=1.5, dt=0.01,
                    rtol=1e-10, atol=1e-10)
    result = sensitivities(sim, "k2,D")
    for k, direction in enumerate(result.directions):
        fd = _central(sim, direction, 1e-3 * direction.value)
        for metric in ("angle_error", "peak_deviation"):
            assert fd[metric] == pytest.approx(result.gradient[metric][k], rel=1e-2)


def test_ranking_and_bad_names(d1_sim, d1_forward):
    ranked = d1_forward.ranked("angle_error")
    elasticity = [abs(r[3]) for r in ranked]
    assert elasticity == sorted(elasticity, reverse=True)
    for bad in ("k9", "x@1-30", "M@99", ""):
        with pytest.raises(InputError):
            directions(d1_sim, bad)


def test_sensitivity_cli_json_and_table():
    runner = CliRunner()
    result = runner.invoke(app, ["sensitivity", "smib", "--scenario", "f1", "--wrt",
                                 "k1,k2,epsilon", "--t-end", "2", "--json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["anti_windup"] is False  # the paper's smooth law unless --anti-windup
    assert [p["name"] for p in doc["parameters"]] == ["k1", "k2", "epsilon"]
    assert set(doc["ranking"]) == {"k1", "k2", "epsilon"}
    assert doc["metrics"]["angle_error"]["value"] > 0
    table = runner.invoke(app, ["sensitivity", "smib", "--scenario", "f1", "--wrt", "k1",
                                "--t-end", "1"])
    assert table.exit_code == 0 and "elasticity" in table.stdout


def test_sparse_formulation_gives_the_reduced_gradients(ne39_op, d1_sim):
    """The unreduced (IDAS) formulation of large cases: gains and a line reactance (its stamp
    on the bus matrix) by the adjoint, against the reduced network's forward gradients."""
    sparse = Simulator(closed_loop(ne39_op, control="adaptive", c_max=0.5, network="sparse",
                                   quadratures=QUADRATURES, **PAPER),
                       ne39_op.case.scenario("d1"), t_end=4.0, dt=0.01, rtol=1e-10, atol=1e-10)
    wrt = "k2,x@26-28,x@2-3"
    adjoint = sensitivities(sparse, wrt, method="adjoint")
    reference = sensitivities(d1_sim, wrt)
    for metric in METRICS:
        assert np.allclose(adjoint.gradient[metric], reference.gradient[metric], rtol=1e-6), \
            metric


def test_the_default_anti_windup_loop_is_differentiated(ne39_op):
    """The default loop (anti-windup with the limits: a switching right-hand side, fixed steps)
    is differentiated through the fixed-step scheme with the switches held where they fall: the
    forward and adjoint modes agree, and so do central differences of the same runs with a
    step small enough not to move a switch (1e-4 relative: measured 3e-4 at most; at 1e-3 they
    move some, and the differences of k2's pm_effort are 6 % off)."""
    loop = closed_loop(ne39_op, control="adaptive", c_max=0.5, quadratures=QUADRATURES)
    sim = Simulator(loop, ne39_op.case.scenario("d1"), t_end=4.0, dt=0.01)
    assert sim.fixed
    forward = sensitivities(sim, "k1,k2")
    adjoint = sensitivities(sim, "k1,k2", method="adjoint")
    for metric in METRICS:
        assert np.allclose(forward.gradient[metric], adjoint.gradient[metric], rtol=1e-6)
    for k, direction in enumerate(forward.directions):
        fd = _central(sim, direction, 1e-4 * direction.value)
        for metric in METRICS:
            assert forward.gradient[metric][k] == pytest.approx(fd[metric], rel=1e-2), metric
