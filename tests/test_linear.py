"""Linearisation and modal analysis: exact Jacobians against independent computations."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import control as ct
import numpy as np
import pytest
import scipy.linalg
from reference_linear import finite_difference_state_matrix

from toolkit.cases import Scenario, load_case
from toolkit.linear import linearise
from toolkit.modal import export_state_space, load_state_space
from toolkit.model.closed_loop import closed_loop
from toolkit.network import operating_point
from toolkit.simulation.integrate import Simulator


def _paired(eigenvalues: np.ndarray) -> np.ndarray:
    return np.sort_complex(np.round(eigenvalues, 12))


@pytest.mark.parametrize("name", ["ne39", "wscc9", "smib"])
def test_open_loop_modes_match_a_finite_difference_model(name):
    op = operating_point(load_case(name))
    ours = np.linalg.eigvals(linearise(op, "none").A)
    reference = np.linalg.eigvals(finite_difference_state_matrix(op))
    assert ours.size == reference.size
    for value in reference:  # every reference eigenvalue has a partner within 1e-6
        assert np.min(np.abs(ours - value)) < 1e-6


@pytest.mark.parametrize("control", ["none", "linear", "adaptive", "stabiliser"])
def test_participation_factors_sum_to_one(ne39_op, control):
    analysis = linearise(ne39_op, control).modes()
    for mode in analysis.modes:
        assert abs(mode.participation.sum() - 1) < 1e-8
        assert abs(sum(mode.machine_participation.values()) - 1) < 1e-9
        assert mode.dominant and set(mode.dominant) <= set(ne39_op.case.buses)
    pairs = sum(1 for m in analysis.modes if m.freq_hz > 0)
    reals = sum(1 for m in analysis.modes if m.freq_hz == 0)
    assert 2 * pairs + reals == analysis.eigenvalues.size


def test_ne39_open_loop_has_the_inter_area_mode_of_machine_39(ne39_op):
    analysis = linearise(ne39_op, "none").modes()
    inter = analysis.inter_area
    assert len(inter) == 1
    assert 0.5 < inter[0].freq_hz < 0.8 and 39 in inter[0].dominant
    # the linear part of the paper's control damps every swing mode more than the open loop
    controlled = linearise(ne39_op, "linear").modes()
    assert controlled.least_damped.damping_ratio > 2 * analysis.least_damped.damping_ratio


def test_adaptive_linearisation_gain_grows_as_the_layer_closes(ne39_op):
    """g'(0) = 1/eta: a wider layer is a weaker feedback, a narrow one overdamps every swing."""
    wide = linearise(ne39_op, "adaptive", eta=1e6, c_hat=1.0).modes()
    narrow = linearise(ne39_op, "adaptive", eta=1e-2, c_hat=1.0).modes()
    linear = linearise(ne39_op, "linear").modes()
    np.testing.assert_allclose(_paired(wide.eigenvalues), _paired(linear.eigenvalues), atol=1e-3)
    assert narrow.least_damped is None or narrow.least_damped.damping_ratio > 0.5


def test_two_axis_reduction_is_exact(ne39_op):
    """Eliminating z = -g_z^{-1} g_x x exactly: the finite eigenvalues of the DAE pencil."""
    import casadi as ca

    lm = linearise(ne39_op, "none", model="two-axis")
    loop = closed_loop(ne39_op, model="two-axis", control="none", limits=False)
    sym = loop.model
    J = ca.Function("J", [sym.x, sym.z, sym.p], [ca.jacobian(ca.vertcat(sym.ode, sym.alg),
                                                             ca.vertcat(sym.x, sym.z))])
    full = np.array(J(loop.x0, loop.z0, loop.parameters()))
    nx = sym.x.numel()
    E = np.zeros_like(full)
    E[:nx, :nx] = np.eye(nx)
    pencil = scipy.linalg.eigvals(full, E)
    finite = pencil[np.isfinite(pencil) & (np.abs(pencil) < 1e8)]
    ours = np.linalg.eigvals(lm.A)
    assert finite.size == ours.size
    for value in ours:
        assert np.min(np.abs(finite - value)) < 1e-6 * max(1.0, abs(value))


def test_step_response_matches_a_small_disturbance_simulation(ne39_op):
    """A 0.01 pu load step at bus 35: linear model vs the nonlinear closed loop (linear control)."""
    step = 1e-2
    lm = linearise(ne39_op, "linear")
    inputs = list(lm.system.input_labels)
    u_index = inputs.index("P_dist_35")
    T = np.linspace(0.0, 5.0, 501)
    U = np.zeros((len(inputs), T.size))
    U[u_index] = step
    linear = ct.forced_response(lm.system, T, U)
    outputs = list(lm.system.output_labels)
    # the linear part alone: the robust term's projection bound C_max made negligible
    loop = closed_loop(ne39_op, control="adaptive", limits=False, c_max=1e-12)
    sim = Simulator(loop, Scenario("step", "load step", ()), t_end=5.0, dt=0.01)
    p = loop.set(loop.p_base, "p_dist", np.where(np.array(loop.model.dynamic_buses) == 35, step,
                                                 0.0))
    traj = sim.run(p_base=p)
    for bus in (35, 36, 30):
        k = list(ne39_op.case.buses).index(bus)
        nonlinear = traj.delta[:, k] - ne39_op.delta0[k]
        lin = linear.outputs[outputs.index(f"delta_{bus}")]
        lin = lin - lin[0]
        scale = np.max(np.abs(lin))
        assert scale > 1e-5
        assert np.max(np.abs(nonlinear - lin)) < 2e-3 * scale  # measured ~2e-4


@pytest.mark.andes
def test_open_loop_modes_match_andes_eig(ne39_op):
    pytest.importorskip("andes")
    from toolkit.simulation.andes_bridge import andes_system

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        system = andes_system(ne39_op, Scenario("none", "", ()))
        system.PFlow.run()
        system.EIG.run()
    theirs = np.asarray(system.EIG.mu)
    ours = np.linalg.eigvals(linearise(ne39_op, "none").A)
    swing = theirs[theirs.imag > 0.5]
    assert swing.size == 9
    for value in swing:
        assert np.min(np.abs(ours - value)) < 1e-4


def test_export_round_trip(tmp_path, smib_op):
    lm = linearise(smib_op, "linear")
    for suffix in ("npz", "mat"):
        path = export_state_space(lm.system, tmp_path / f"smib.{suffix}")
        back = load_state_space(path)
        np.testing.assert_array_equal(np.asarray(back.A), np.asarray(lm.system.A))
        np.testing.assert_array_equal(np.asarray(back.D), np.asarray(lm.system.D))
        assert back.state_labels == lm.system.state_labels
        assert back.input_labels == lm.system.input_labels
        assert back.output_labels == lm.system.output_labels


def grac(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", "from toolkit.cli.main import run; run()", *args],
                          capture_output=True, text=True, timeout=300)


def test_cli_eig_json_contract(tmp_path):
    result = grac("eig", "ne39", "--control", "stabiliser", "--json", "--plot",
                  str(tmp_path / "s.png"), "--export", str(tmp_path / "a.mat"))
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    modes = data["modes"]
    assert {"real", "imag", "freq_hz", "damping_ratio", "dominant"} <= set(modes[0])
    assert all(m["imag"] >= 0 for m in modes)
    assert 2 * sum(m["imag"] > 0 for m in modes) + sum(m["imag"] == 0 for m in modes) == 20
    assert all(isinstance(b, int) for m in modes for b in m["dominant"])
    assert (tmp_path / "s.png").stat().st_size > 1000 and (tmp_path / "a.mat").exists()
    bad = grac("eig", "ne39", "--control", "pss")
    assert bad.returncode == 2 and "unknown control" in bad.stderr
    bad = grac("eig", "ne39", "--export", str(tmp_path / "a.txt"))
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def test_docs_mode_tables_are_current():
    from pathlib import Path

    from toolkit.linear.report import GENERATED, generated_page

    committed = (Path(__file__).parents[1] / GENERATED).read_text()
    assert committed == generated_page(), "run python -m toolkit.linear.report"
