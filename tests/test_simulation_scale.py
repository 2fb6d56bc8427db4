"""The sparse network formulation of the simulator against the reduced (small-system) one.

The replicated family's first members run both ways: ``ne39x1`` is ne39 bit for bit (10
machines), ``ne39x2`` has 20. The sparse formulation (the unreduced bus network as algebraic
equations, IDAS) and the reduced one (the Kron-reduced network, CVODES) are two formulations of
one model; at tight tolerances their trajectories agree to 1e-9 rad, and the linearisation of the
sparse one, with its algebraic network eliminated exactly, has the reduced one's modes.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from toolkit.cases import load_case
from toolkit.linear.linearise import linearise
from toolkit.model.closed_loop import SPARSE_FROM, closed_loop
from toolkit.network import operating_point
from toolkit.simulation.integrate import Simulator

TIGHT = 1e-12


def _pair(op, scenario, control, t_end, tol=TIGHT, dt=0.05, **options):
    out = {}
    for network in ("reduced", "sparse"):
        loop = closed_loop(op, control=control, network=network, **options)
        assert loop.model.network == network
        out[network] = Simulator(loop, op.case.scenario(scenario), t_end, dt, rtol=tol,
                                 atol=tol).run()
    return out["reduced"], out["sparse"]


@pytest.fixture(scope="module")
def ne39x2_op():
    return operating_point(load_case("ne39x2"))


@pytest.mark.parametrize("scenario", ["d1", "d2"])
@pytest.mark.parametrize(("control", "options"), [("none", {}), ("adaptive", {}),
                                                  ("adaptive", {"anti_windup": False})])
def test_sparse_equals_reduced_on_ne39x1(scenario, control, options):
    """CVODES and IDAS at 1e-12 (no control; the paper's adaptive law) to 1e-9 rad. The default
    adaptive loop (anti-windup) takes fixed ROS2 steps, whose Jacobian takes the kink of
    dc/dt = |s| with the sign of s: before the fault s is rounding noise of either sign, not the
    same in the two formulations, and the runs part by up to 1e-7 rad and 1e-5 pu (measured
    9e-8 rad, 1e-6 pu)."""
    op = operating_point(load_case("ne39x1"))
    reduced, sparse = _pair(op, scenario, control, 3.0, **options)
    fixed = control == "adaptive" and not options
    angle, speed, power, relative = (1e-7, 1e-6, 1e-5, 1e-6) if fixed else (1e-9, 1e-8, 1e-8,
                                                                            1e-8)
    assert np.abs(sparse.delta - reduced.delta).max() < angle
    assert np.abs(sparse.omega - reduced.omega).max() < speed
    assert np.abs(sparse.pm - reduced.pm).max() < power
    for name, value in reduced.quadratures.items():
        assert sparse.quadratures[name] == pytest.approx(value, rel=relative, abs=1e-12)


def test_sparse_equals_reduced_on_ne39x2(ne39x2_op):
    reduced, sparse = _pair(ne39x2_op, "d1", "adaptive", 3.0)
    assert np.abs(sparse.delta - reduced.delta).max() < 1e-9
    assert np.abs(sparse.pm - reduced.pm).max() < 1e-8
    # the algebraic variables are the bus voltages: the power flow's before the fault
    v = ne39x2_op.power_flow.voltage
    bus = ne39x2_op.power_flow.index_of(139)
    assert sparse.algebraic["vr_139"][0] == pytest.approx(v[bus].real, abs=1e-10)
    assert sparse.algebraic["vi_139"][0] == pytest.approx(v[bus].imag, abs=1e-10)


def test_auto_takes_the_sparse_formulation_for_large_systems(ne39_op):
    assert closed_loop(ne39_op).model.network == "reduced"
    assert SPARSE_FROM > len(ne39_op.case.machines)
    assert closed_loop(ne39_op, model="two-axis").model.network == "reduced"


def test_sparse_formulation_reproduces_ne39_and_its_equilibrium(ne39_op):
    loop = closed_loop(ne39_op, control="adaptive", network="sparse")
    ode, alg, *_ = loop.model.function()(0.0, loop.x0, loop.z0, loop.p_base)
    assert np.abs(np.asarray(ode)).max() < 1e-9
    assert np.abs(np.asarray(alg)).max() < 1e-9
    # the parameter vector holds O(n_bus + n_branch) network entries, not n^2
    assert loop.model.p_blocks["Ybus_r"].stop - loop.model.p_blocks["Ybus_r"].start < 200


def test_sparse_linearisation_has_the_reduced_modes(ne39_op):
    """A = f_x - f_z g_z^{-1} g_x of the sparse formulation equals the reduced model's A."""
    loop = closed_loop(ne39_op, control="none", limits=False, network="sparse")
    m = loop.model
    jac = ca.Function("j", [m.t, m.x, m.z, m.p],
                      [ca.jacobian(m.ode, m.x), ca.jacobian(m.ode, m.z),
                       ca.jacobian(m.alg, m.x), ca.jacobian(m.alg, m.z)])
    fx, fz, gx, gz = (np.array(v) for v in jac(0.0, loop.x0, loop.z0, loop.p_base))
    A = fx - fz @ np.linalg.solve(gz, gx)
    reference = linearise(ne39_op, control="none").A
    np.testing.assert_allclose(A, reference, atol=1e-8 * np.abs(reference).max())
    ours = np.sort_complex(np.linalg.eigvals(A))
    np.testing.assert_allclose(ours, np.sort_complex(np.linalg.eigvals(reference)), atol=1e-6)


def test_sparse_and_dense_reductions_agree(ne39x2_op, monkeypatch):
    """The one reduction core: dense LU for small eliminated blocks, sparse LU above."""
    import toolkit.network.reduction as reduction
    from toolkit.model.network import branch_rows, internal_network, internal_network_derivative

    state = ne39x2_op.case.scenario("d2").post_fault
    rows = branch_rows(ne39x2_op, 16, 17)
    dense = internal_network(ne39x2_op, state)
    derivative = internal_network_derivative(ne39x2_op, state, rows)
    monkeypatch.setattr(reduction, "DENSE_UP_TO", 0)
    sparse = internal_network(ne39x2_op, state)
    assert np.abs(sparse - dense).max() < 1e-10 * np.abs(dense).max()
    again = internal_network_derivative(ne39x2_op, state, rows)
    assert np.abs(again - derivative).max() < 1e-10 * np.abs(derivative).max()
