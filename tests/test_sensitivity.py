"""Sensitivities: forward and adjoint derivatives against central finite differences."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from toolkit.cli.main import app
from toolkit.errors import InputError
from toolkit.model.closed_loop import closed_loop
from toolkit.model.network import branch_rows, internal_network
from toolkit.simulation.integrate import Simulator
from toolkit.simulation.sensitivity import METRICS, directions, metric_values, sensitivities

WRT = "k1,k2,epsilon,beta,c_max,M,D,M@35,x@26-28"


@pytest.fixture(scope="module")
def d1_sim(ne39_op):
    # C_max = 0.5 pu: the projection of eqn 13 is active within the 4 s, so dJ/dC_max != 0
    loop = closed_loop(ne39_op, control="adaptive", c_max=0.5)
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
    return {m: (up[m] - dn[m]) / (2 * h) for m in METRICS}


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
    for metric in ("angle_error", "pm_effort"):
        # both from CVODES at rtol 1e-10: they agree to its error control, not to round-off
        assert np.allclose(adjoint.gradient[metric], d1_forward.gradient[metric][:4],
                           rtol=1e-5, atol=1e-9)


def test_c_max_matters_when_the_projection_is_active(d1_forward):
    k = [d.name for d in d1_forward.directions].index("c_max")
    assert abs(d1_forward.gradient["angle_error"][k]) > 1e-3
    assert abs(d1_forward.gradient["pm_effort"][k]) > 1e-2


def test_two_axis_forward_sensitivities_match_finite_differences(ne39_op):
    loop = closed_loop(ne39_op, model="two-axis", control="adaptive")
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
    assert [p["name"] for p in doc["parameters"]] == ["k1", "k2", "epsilon"]
    assert set(doc["ranking"]) == {"k1", "k2", "epsilon"}
    assert doc["metrics"]["angle_error"]["value"] > 0
    table = runner.invoke(app, ["sensitivity", "smib", "--scenario", "f1", "--wrt", "k1",
                                "--t-end", "1"])
    assert table.exit_code == 0 and "elasticity" in table.stdout
