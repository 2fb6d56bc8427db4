"""The reduced network: the power-flow identity, an independent reduction, faults and trips."""

from __future__ import annotations

import numpy as np
import pytest
from reference_network import independent_reduction

from toolkit.cases import BUILTIN_CASES, Fault, NetworkState, TripBranch, load_case
from toolkit.network import operating_point


@pytest.mark.parametrize("name", sorted(BUILTIN_CASES))
def test_intact_reduced_network_reproduces_the_power_flow(name):
    op = operating_point(load_case(name))
    pe = op.reduced.electrical_power(op.E, op.delta0)
    # per-bus mismatch tolerance of the power flow, pu, with margin for the n buses it sums over
    tolerance = 10 * op.power_flow.mismatch_tolerance_mva / op.case.base_mva * len(op.E)
    assert np.max(np.abs(pe - op.Pm0)) < max(tolerance, 1e-9)
    # and the mechanical power is the generator output plus the armature losses
    losses = np.abs(op.current) ** 2 * op.machine_impedance.real
    generated = np.real(op.terminal_voltage * np.conj(op.current))
    np.testing.assert_allclose(op.Pm0, generated + losses, atol=1e-12)


@pytest.mark.parametrize("name", ["ne39", "wscc9"])
def test_intact_reduction_agrees_with_an_independent_reduction(name):
    case = load_case(name)
    op = operating_point(case)
    Y_ref, E_ref, Pm_ref = independent_reduction(case)
    np.testing.assert_allclose(op.reduced.Y, Y_ref, atol=1e-7, rtol=1e-7)
    np.testing.assert_allclose(op.E, np.abs(E_ref), atol=1e-8)
    np.testing.assert_allclose(op.delta0, np.angle(E_ref), atol=1e-8)
    np.testing.assert_allclose(op.Pm0, Pm_ref, atol=1e-8)


def test_ne39_scenario_networks_agree_with_an_independent_reduction(ne39_op):
    case = ne39_op.case
    nets = ne39_op.scenario_networks("d1")
    Y_on, _, _ = independent_reduction(case, bolted=(2,))
    Y_post, _, _ = independent_reduction(case, trips=((1, 2),))
    np.testing.assert_allclose(nets["fault_on"].Y, Y_on, atol=1e-7)
    np.testing.assert_allclose(nets["post"].Y, Y_post, atol=1e-7)
    d2 = ne39_op.scenario_networks("d2")
    Y_on2, _, _ = independent_reduction(case, bolted=(26,))
    Y_post2, _, _ = independent_reduction(case, trips=((25, 26),))
    np.testing.assert_allclose(d2["fault_on"].Y, Y_on2, atol=1e-7)
    np.testing.assert_allclose(d2["post"].Y, Y_post2, atol=1e-7)


def test_fault_through_an_impedance_interpolates_between_intact_and_bolted(ne39_op):
    bolted = ne39_op.reduce(NetworkState(faults=(Fault(bus=16, at=0.0),))).Y
    tiny = ne39_op.reduce(NetworkState(faults=(Fault(bus=16, at=0.0, impedance=1e-9j),))).Y
    huge = ne39_op.reduce(NetworkState(faults=(Fault(bus=16, at=0.0, impedance=1e9),))).Y
    np.testing.assert_allclose(tiny, bolted, atol=1e-6)
    np.testing.assert_allclose(huge, ne39_op.reduced.Y, atol=1e-6)
    z = 0.01 + 0.05j
    Y_ref, _, _ = independent_reduction(ne39_op.case, impedance_faults=((16, z),))
    mid = ne39_op.reduce(NetworkState(faults=(Fault(bus=16, at=0.0, impedance=z),))).Y
    np.testing.assert_allclose(mid, Y_ref, atol=1e-7)


def test_combined_faults_and_trips(ne39_op):
    state = NetworkState(
        faults=(Fault(bus=16, at=0.0),), trips=(TripBranch(1, 2, at=0.0), TripBranch(25, 26, 0.0))
    )
    Y_ref, _, _ = independent_reduction(ne39_op.case, trips=((1, 2), (25, 26)), bolted=(16,))
    np.testing.assert_allclose(ne39_op.reduce(state).Y, Y_ref, atol=1e-7)


def test_reduced_network_is_symmetric_without_phase_shifters(ne39_op):
    Y = ne39_op.reduced.Y
    np.testing.assert_allclose(Y, Y.T, atol=1e-12)
    assert np.all(np.diag(Y.real) > 0)


def test_wscc9_matches_anderson_and_fouad(wscc9_op):
    """Anderson and Fouad, Power System Control and Stability, Example 2.6 / Table 2.7."""
    op = wscc9_op
    np.testing.assert_allclose(op.E, [1.0566, 1.0502, 1.0170], atol=6e-5)
    np.testing.assert_allclose(np.rad2deg(op.delta0), [2.2717, 19.7315, 13.1752], atol=0.01)
    published = np.array(
        [
            [0.845 - 2.988j, 0.287 + 1.513j, 0.210 + 1.226j],
            [0.287 + 1.513j, 0.420 - 2.724j, 0.213 + 1.088j],
            [0.210 + 1.226j, 0.213 + 1.088j, 0.277 - 2.368j],
        ]
    )
    np.testing.assert_allclose(op.reduced.Y, published, atol=6e-4)


def test_smib_analytic_equilibrium_and_small_signal_frequency(smib_op):
    from toolkit.cases.builtin import SMIB_LINE_X_PU, SMIB_P_PU, SMIB_XDP_PU

    op = smib_op
    x_total = SMIB_XDP_PU + SMIB_LINE_X_PU / 2
    E, V = op.E[0], op.E[1]
    assert V == pytest.approx(1.0, abs=1e-12) and op.delta0[1] == pytest.approx(0.0, abs=1e-12)
    # terminal at 1 pu with P = 0.9: the analytic terminal angle and EMF
    theta = np.arcsin(SMIB_P_PU * SMIB_LINE_X_PU / 2)
    vt = np.exp(1j * theta)
    current = (vt - 1.0) / (1j * SMIB_LINE_X_PU / 2)
    emf = vt + 1j * SMIB_XDP_PU * current
    assert E == pytest.approx(abs(emf), abs=1e-9)
    delta0 = np.arcsin(SMIB_P_PU * x_total / (E * V))
    assert op.delta0[0] == pytest.approx(delta0, abs=1e-8)  # power-flow tolerance
    np.testing.assert_allclose(op.reduced.Y, [[-1j / x_total, 1j / x_total]] * 1
                               + [[1j / x_total, -1j / x_total]], atol=1e-9)
    # small-signal: synchronising coefficient from the reduced network vs E V cos(delta0) / X
    K_analytic = E * V * np.cos(delta0) / x_total
    h = 1e-6
    d_plus, d_minus = op.delta0.copy(), op.delta0.copy()
    d_plus[0] += h
    d_minus[0] -= h
    K = (op.reduced.electrical_power(op.E, d_plus)[0]
         - op.reduced.electrical_power(op.E, d_minus)[0]) / (2 * h)
    assert K == pytest.approx(K_analytic, rel=1e-8)
    M, D = op.case.M[0], op.case.D[0]
    omega_d = np.sqrt(K_analytic / M - (D / (2 * M)) ** 2)
    assert np.sqrt(K / M - (D / (2 * M)) ** 2) == pytest.approx(omega_d, rel=1e-8)
    # post-fault network of f1: one line of x = 1 pu left
    post = op.scenario_networks("f1")["post"]
    x_post = SMIB_XDP_PU + SMIB_LINE_X_PU
    assert post.B[0, 1] == pytest.approx(1 / x_post, rel=1e-9)
    # the fault-on network of a bolted terminal fault decouples the machine
    assert abs(op.scenario_networks("f1")["fault_on"].Y[0, 1]) < 1e-12


def test_docs_operating_point_table_is_current(ne39_op, tmp_path):
    from pathlib import Path

    from toolkit.network.report import GENERATED, operating_point_markdown

    committed = (Path(__file__).parents[1] / GENERATED).read_text()
    assert committed == operating_point_markdown(ne39_op), (
        "docs table is stale: run python -m toolkit.network.report"
    )
