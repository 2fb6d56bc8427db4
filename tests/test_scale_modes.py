"""Large-N paths: the one electrical-power function, the structured state matrix, the sparse modes,
generic machine data. Each is checked against the small-N path or an independent computation."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg

from toolkit.cases import load_case
from toolkit.linear import linearise
from toolkit.linear.structured import structured_state_matrix
from toolkit.modal.modes import ELECTROMECHANICAL_HZ
from toolkit.modal.sparse import least_damped_modes
from toolkit.network import operating_point
from toolkit.network.electrical_power import (
    electrical_power,
    electrical_power_of,
    power_angle_jacobian,
)


@pytest.fixture(scope="module")
def ne39x2_op():
    return operating_point(load_case("ne39x2"))


def test_power_angle_jacobian_matches_central_differences(ne39_op):
    Y = ne39_op.reduced.Y
    E, delta = ne39_op.E, ne39_op.delta0 + np.linspace(0.0, 0.3, ne39_op.E.size)
    K = power_angle_jacobian(Y.real, Y.imag, E, delta)
    h = 1e-6
    for j in (0, 4, 9):
        step = np.zeros_like(delta)
        step[j] = h
        column = (electrical_power(Y.real, Y.imag, E, delta + step)
                  - electrical_power(Y.real, Y.imag, E, delta - step)) / (2 * h)
        np.testing.assert_allclose(K[:, j], column, rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(K.sum(axis=1), 0.0, atol=1e-12)


def test_one_node_power_equals_the_vector_form(ne39_op):
    Y = ne39_op.reduced.Y
    all_nodes = electrical_power(Y.real, Y.imag, ne39_op.E, ne39_op.delta0)
    for i in range(all_nodes.size):
        one = electrical_power_of(i, Y.real[i], Y.imag[i], ne39_op.E, ne39_op.delta0)
        assert one == pytest.approx(all_nodes[i], rel=1e-13, abs=1e-13)
    # against eqn 2 written out term by term
    G, B, E, d = Y.real, Y.imag, ne39_op.E, ne39_op.delta0
    i = 3
    eqn2 = E[i] ** 2 * G[i, i] + sum(E[i] * E[j] * (G[i, j] * np.cos(d[i] - d[j])
                                                     + B[i, j] * np.sin(d[i] - d[j]))
                                     for j in range(E.size) if j != i)
    assert all_nodes[i] == pytest.approx(eqn2, rel=1e-13)


@pytest.mark.parametrize("control", ["none", "linear", "adaptive", "stabiliser"])
def test_structured_state_matrix_equals_the_casadi_linearisation(ne39_op, control):
    dense = linearise(ne39_op, control)
    structured = structured_state_matrix(ne39_op, control)
    assert structured.state_names == tuple(dense.system.state_labels)
    A = structured.dense()
    assert np.max(np.abs(A - dense.A)) <= 1e-12 * np.max(np.abs(dense.A))
    x = np.random.default_rng(1).standard_normal(A.shape[0])
    np.testing.assert_allclose(structured.matvec(x), A @ x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(structured.transpose().matvec(x), A.T @ x, rtol=1e-12,
                               atol=1e-12)
    sigma = 0.05 + 4.0j
    y = structured.shift_invert(sigma).solve(x)
    np.testing.assert_allclose((A - sigma * np.eye(A.shape[0])) @ y,
                               x, atol=1e-10)
    factor = structured.factor(sigma)  # one LU for A - sigma I and its transpose
    shifted = A - sigma * np.eye(A.shape[0])
    np.testing.assert_allclose(shifted @ factor.solve(x), x, atol=1e-10)
    np.testing.assert_allclose(shifted.T @ factor.solve(x, transpose=True), x, atol=1e-10)


@pytest.mark.parametrize("control", ["none", "linear", "adaptive", "stabiliser"])
@pytest.mark.parametrize("name", ["ne39", "ne39x2"])
def test_structured_linearisation_equals_the_casadi_one(name, control, ne39_op, ne39x2_op):
    """The large-N linearise path (A, B, C, D and names) against the casadi path, N = 10, 20."""
    op = ne39_op if name == "ne39" else ne39x2_op
    small = linearise(op, control, method="casadi")
    large = linearise(op, control, method="structured")
    assert small.structured is None and large.large
    for attribute in ("state_labels", "input_labels", "output_labels"):
        assert getattr(large.system, attribute) == getattr(small.system, attribute)
    for matrix in ("A", "B", "C", "D"):
        ours, theirs = (np.asarray(getattr(m.system, matrix)) for m in (large, small))
        assert np.max(np.abs(ours - theirs)) <= 1e-12 * max(1.0, np.max(np.abs(theirs))), matrix
    assert large.state_machine == small.state_machine
    assert large.eta == small.eta
    np.testing.assert_array_equal(large.c_hat, small.c_hat)
    # auto keeps the casadi path at small N
    assert linearise(op, control).structured is None


def test_large_linear_model_modes_equal_the_all_mode_analysis(ne39x2_op):
    small = linearise(ne39x2_op, "stabiliser").modes()
    large = linearise(ne39x2_op, "stabiliser", method="structured").modes(count=12)
    np.testing.assert_allclose(np.sort_complex(large.eigenvalues),
                               np.sort_complex(small.eigenvalues), atol=1e-9)
    least = sorted(small.electromechanical, key=lambda m: m.damping_ratio)[:12]
    assert [m.freq_hz for m in large.modes] == sorted(m.freq_hz for m in large.modes)
    for twin in least:
        mode = min(large.modes, key=lambda m: abs(m.eigenvalue - twin.eigenvalue))
        assert abs(mode.eigenvalue - twin.eigenvalue) <= 1e-9 * abs(twin.eigenvalue)
        assert mode.kind == twin.kind and mode.dominant == twin.dominant
        np.testing.assert_allclose(mode.participation, twin.participation, atol=1e-8)
    # a control that overdamps every swing: no electromechanical mode, every eigenvalue kept
    overdamped = linearise(ne39x2_op, "adaptive", method="structured").modes()
    assert overdamped.modes == () and overdamped.eigenvalues.size == 60


def test_structured_path_equals_the_small_path_on_ne39x2(ne39x2_op):
    dense = linearise(ne39x2_op, "none")
    A = structured_state_matrix(ne39x2_op).dense()
    assert np.max(np.abs(A - dense.A)) <= 1e-12 * np.max(np.abs(dense.A))


def _dense_least_damped(A: np.ndarray, count: int) -> np.ndarray:
    values = scipy.linalg.eigvals(A)
    lo, hi = (2 * np.pi * f for f in ELECTROMECHANICAL_HZ)
    band = values[(values.imag >= lo) & (values.imag <= hi)]
    return band[np.argsort(-band.real / np.abs(band))][:count]


@pytest.mark.parametrize("method", ["spectrum", "sweep"])
@pytest.mark.parametrize("name, count", [("ne39", 8), ("ne39x2", 18)])
def test_sparse_modes_equal_dense_eig(name, count, method, ne39_op, ne39x2_op):
    op = ne39_op if name == "ne39" else ne39x2_op
    system = structured_state_matrix(op)
    result = least_damped_modes(system, count=count, per_shift=12, method=method)
    assert result.method == method
    assert result.complete and result.residual < 1e-10
    reference = _dense_least_damped(system.dense(), count)
    ours = np.array([m.eigenvalue for m in result.modes])
    for value in reference:
        assert np.min(np.abs(ours - value)) <= 1e-8 * abs(value)
    # the same modes, participation factors included, as the small-N modal analysis
    small = {round(m.eigenvalue.imag, 6): m for m in linearise(op, "none").modes().modes}
    for mode in result.modes:
        twin = small[round(mode.eigenvalue.imag, 6)]
        assert mode.kind == twin.kind and mode.dominant == twin.dominant
        np.testing.assert_allclose(mode.participation, twin.participation, atol=1e-8)
        assert abs(mode.participation.sum() - 1) < 1e-10
    zeta = [m.damping_ratio for m in result.modes]
    assert zeta == sorted(zeta)


@pytest.mark.parametrize("method", ["spectrum", "sweep"])
def test_sparse_modes_with_the_paper_control(ne39_op, method):
    system = structured_state_matrix(ne39_op, "linear")
    result = least_damped_modes(system, count=5, per_shift=12, method=method)
    reference = _dense_least_damped(system.dense(), 5)
    ours = np.array([m.eigenvalue for m in result.modes])
    for value in reference:
        assert np.min(np.abs(ours - value)) <= 1e-8 * abs(value)


def test_spectrum_method_finds_every_eigenvalue_and_checks_residuals(ne39x2_op):
    system = structured_state_matrix(ne39x2_op, "linear")
    result = least_damped_modes(system, count=10)
    full = result.analysis().eigenvalues
    np.testing.assert_allclose(np.sort_complex(full),
                               np.sort_complex(scipy.linalg.eigvals(system.dense())), atol=1e-9)
    A, norm = system.dense(), system.norm_1()
    for mode in result.modes:  # the residuals of what is returned, recomputed densely
        lam = mode.eigenvalue
        for vector, matrix in ((mode.right, A), (mode.left, A.T)):
            residual = np.linalg.norm(matrix @ vector - lam * vector) / (
                (norm + abs(lam)) * np.linalg.norm(vector))
            assert residual < 1e-12
    with pytest.raises(RuntimeError, match="fewer than"):
        least_damped_modes(structured_state_matrix(ne39x2_op, "adaptive"), count=3)
    with pytest.raises(ValueError, match="unknown method"):
        least_damped_modes(system, method="arnoldi")


def test_cli_eig_switches_to_the_least_damped_modes_above_100_machines():
    import json
    import subprocess
    import sys

    from toolkit.linear.linearise import LARGE_N

    machines = 10 * (LARGE_N // 10 + 1)
    result = subprocess.run(
        [sys.executable, "-c", "from toolkit.cli.main import run; run()", "eig",
         f"ne39x{machines // 10}", "--json", "--count", "7"],
        capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["method"] == "least-damped" and len(data["states"]) == 2 * machines
    modes = data["modes"]
    assert len(modes) == 7 and all(m["kind"] in ("inter-area", "local") for m in modes)
    assert {"real", "imag", "freq_hz", "damping_ratio", "dominant", "kind"} <= set(modes[0])
    assert [m["freq_hz"] for m in modes] == sorted(m["freq_hz"] for m in modes)


def test_generic_machine_data_by_rating():
    import pandapower.networks as networks

    from toolkit.importers.generic_machines import generic_case, generic_class

    assert generic_class(10.0).H_s == 3.0
    assert generic_class(250.0).xdp_pu == 0.28
    assert generic_class(2000.0).ra_pu == 0.002
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        net = networks.case118()
    with pytest.warns(UserWarning, match="generic classical data"):
        case = generic_case(net, "case118")
    assert len(case.machines) == len(set(case.buses)) == 54
    op = operating_point(case)
    Y = op.reduced.Y
    residual = electrical_power(Y.real, Y.imag, op.E, op.delta0) - op.Pm0
    assert np.max(np.abs(residual)) < 1e-8
    # the classical open loop is sane: no eigenvalue right of the zero (angle-reference) mode
    values = scipy.linalg.eigvals(structured_state_matrix(op).dense())
    assert np.sort(values.real)[-2] < 0 and abs(np.max(values.real)) < 1e-8
