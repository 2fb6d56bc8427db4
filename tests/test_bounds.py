"""Interconnection bounds: the paper's C_i, the exact supremum, regional SDP bounds."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from toolkit.bounds import (
    bound_problem,
    exact_bounds,
    machine_bounds,
    paper_bounds,
    quadratic_model,
    regional_bounds,
)
from toolkit.bounds.regional import RegionalSolver, verify_certificate
from toolkit.errors import InputError


@pytest.fixture(scope="module")
def ne39(ne39_op):
    return bound_problem(ne39_op)


@pytest.fixture(scope="module")
def ne39_regional_30(ne39):
    return regional_bounds(ne39, 30.0)


def _random_feasible(problem, theta, rng, count):
    """Random states in the EMF box with every pairwise angle deviation within theta.

    ``phi = o + u`` with a common offset ``|o| <= theta/2`` and ``|u| <= theta/2`` (half the
    time at the extremes ``+-theta/2``), so pairs and the fixed node (``phi = 0``) stay within
    theta and the boundary of the region is sampled too.
    """
    for k in range(count):
        E = rng.uniform(problem.E_min, problem.E_max)
        u = rng.uniform(-theta / 2, theta / 2, problem.n)
        if k % 2:
            u = np.sign(u) * theta / 2
        phi = rng.uniform(-theta / 2, theta / 2) + u
        phi[problem.fixed] = 0.0
        E[problem.fixed] = problem.E_ref[problem.fixed]
        yield E, problem.delta_ref + phi


# --- (a) and (b) ----------------------------------------------------------------------------
def test_paper_bound_counts_all_coupled_machines(ne39, ne39_op):
    paper = paper_bounds(ne39)
    G, B = ne39_op.reduced.G, ne39_op.reduced.B
    i = 3
    s_i = sum(1 for j in range(10) if j != i and (G[i, j] != 0 or B[i, j] != 0))
    worst = max(2 * ne39.E_max[i] * ne39.E_max[j] * (abs(G[i, j]) + abs(B[i, j]))
                for j in range(10) if j != i)
    assert s_i == 9
    assert paper[i] == pytest.approx(s_i * worst, rel=1e-12)  # fixed EMFs: no G_ii term


@pytest.mark.parametrize("fixture", ["ne39_op", "wscc9_op", "smib_op"])
def test_exact_maximiser_attains_the_supremum(fixture, request):
    op = request.getfixturevalue(fixture)
    problem = bound_problem(op, emf_band=0.05)
    paper = paper_bounds(problem)
    for r in exact_bounds(problem):
        assert r.attained
        # through the operating point's own network equations, independent of the problem
        P = op.reduced.electrical_power(r.E, r.delta)[r.index]
        assert abs(r.P_ref - P) == pytest.approx(r.supremum, rel=1e-9)
        assert np.all(r.E >= problem.E_min) and np.all(r.E <= problem.E_max)
        assert np.allclose(r.delta[problem.fixed], op.delta0[problem.fixed])
        assert paper[r.index] >= r.supremum


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-math.pi, math.pi), min_size=10, max_size=10),
       st.lists(st.floats(0, 1), min_size=10, max_size=10))
def test_random_states_never_exceed_the_exact_supremum(ne39_op, angles, t):
    problem = bound_problem(ne39_op, emf_band=0.1)
    E = problem.E_min + np.array(t) * (problem.E_max - problem.E_min)
    P = problem.electrical_power(E, np.array(angles))
    for r in exact_bounds(problem):
        assert abs(r.P_ref - P[r.index]) <= r.supremum * (1 + 1e-12)


def test_reference_power_is_the_operating_point(ne39_op):
    problem = bound_problem(ne39_op)
    assert np.allclose(problem.P_ref, ne39_op.Pm0, atol=1e-6)


def test_scenario_uses_the_post_fault_network(ne39_op):
    post = bound_problem(ne39_op, scenario="d1")
    network = ne39_op.scenario_networks("d1")["post"]
    assert np.allclose(post.Y, network.Y)
    assert np.allclose(post.P_ref, network.electrical_power(ne39_op.E, ne39_op.delta0))
    assert not np.allclose(post.Y, ne39_op.reduced.Y)


# --- (c) regional ---------------------------------------------------------------------------
@pytest.mark.parametrize("fixture,band", [("ne39_op", 0.0), ("smib_op", 0.0), ("wscc9_op", 0.1)])
def test_quadratic_forms_are_exact(fixture, band, request):
    op = request.getfixturevalue(fixture)
    problem = bound_problem(op, emf_band=band)
    model = quadratic_model(problem, math.radians(40))
    rng = np.random.default_rng(1)
    for E, delta in _random_feasible(problem, model.theta, rng, 20):
        x = model.to_coordinates(E, delta)
        P = op.reduced.electrical_power(E, delta)
        for i in problem.controlled:
            assert x @ model.power_form(int(i)) @ x == pytest.approx(P[i], abs=1e-9)
        # every constraint is valid on the true feasible set
        values = np.einsum("i,kij,j->k", x, model.A, x)
        assert np.all(values <= model.c + 1e-9)
        E2, delta2 = model.to_state(x)
        assert np.allclose(op.reduced.electrical_power(E2, delta2), P)


def test_regional_bounds_are_verified_and_sandwich_feasible_states(ne39, ne39_regional_30):
    theta = math.radians(30)
    rng = np.random.default_rng(7)
    states = list(_random_feasible(ne39, theta, rng, 300))
    for r in ne39_regional_30:
        assert r.verified, r.reason
        assert r.upper.value >= r.upper.feasible_value
        assert r.lower.value <= r.lower.feasible_value
        assert 0 <= r.C_region_lower <= r.C_region
        # the feasible lower-bound state is feasible and gives the stated value
        E, delta = r.maximiser
        phi = delta - ne39.delta_ref
        assert phi.max() - phi.min() <= theta
        assert abs(ne39.electrical_power(E, delta)[r.index] - r.P_ref) == pytest.approx(
            r.C_region_lower, rel=1e-9)
        for E, delta in states:
            P = ne39.electrical_power(E, delta)[r.index]
            assert r.lower.value <= P <= r.upper.value
            assert abs(P - r.P_ref) <= r.C_region


def test_regional_bound_grows_with_theta_and_stays_below_the_global_one(ne39, ne39_regional_30):
    wider = regional_bounds(ne39, 60.0)
    exact = exact_bounds(ne39)
    for a, b, e in zip(ne39_regional_30, wider, exact, strict=True):
        assert a.C_region <= b.C_region + 1e-9
        assert b.C_region_lower <= e.supremum * (1 + 1e-12)
        assert b.C_region < e.supremum  # the region really restricts for 60 degrees


def test_relaxation_is_tight_on_ne39_with_fixed_emfs(ne39_regional_30):
    for r in ne39_regional_30:
        assert r.gap <= 1e-5 * r.C_region
        assert r.eigenvalue_ratio < 1e-3  # rank one primal matrix


@pytest.mark.parametrize("band,theta", [(0.1, 45.0), (0.1, 120.0)])
def test_regional_with_emf_band_and_wide_theta(wscc9_op, band, theta):
    problem = bound_problem(wscc9_op, emf_band=band)
    rng = np.random.default_rng(3)
    results = regional_bounds(problem, theta)
    for r in results:
        assert r.verified, r.reason
        for E, delta in _random_feasible(problem, math.radians(theta), rng, 200):
            assert abs(problem.electrical_power(E, delta)[r.index] - r.P_ref) <= r.C_region


def test_infinite_bus_keeps_its_angle(smib_op):
    problem = bound_problem(smib_op)
    (r,) = regional_bounds(problem, 45.0)
    assert r.verified
    E, delta = r.maximiser
    assert delta[1] == smib_op.delta0[1] and E[1] == smib_op.E[1]
    assert abs(delta[0] - smib_op.delta0[0]) <= math.radians(45)
    # single machine against a fixed node: the supremum is attained at |delta - delta^r| = Theta
    G, B = smib_op.reduced.G, smib_op.reduced.B
    d = np.array([smib_op.delta0[0] + s * math.radians(45) for s in (-1, 1)])
    P = [smib_op.reduced.electrical_power(smib_op.E, np.array([x, smib_op.delta0[1]]))[0]
         for x in d]
    assert r.C_region_lower == pytest.approx(max(abs(p - r.P_ref) for p in P), rel=1e-7)
    assert G.shape == B.shape


def test_certificate_fails_when_a_multiplier_is_perturbed(ne39):
    model = quadratic_model(ne39, math.radians(30))
    solver = RegionalSolver(model)
    side = solver.side(4, "max")
    assert side.verified
    cert = side.certificate
    Q = model.power_form(4)
    ok, bound, _ = verify_certificate(Q, model.A, model.c, cert.multipliers)
    assert ok and bound == cert.bound
    lam = list(cert.multipliers)
    k = max((k for k in range(len(lam)) if model.pad[k]), key=lambda k: lam[k])
    lam[k] -= lam[k] / 1000
    ok, bound2, reason = verify_certificate(Q, model.A, model.c, lam)
    assert not ok and "minor" in reason and bound2 < bound
    lam = list(cert.multipliers)
    lam[0] = -Fraction(1, 10**6)
    assert not verify_certificate(Q, model.A, model.c, lam)[0]


def test_machine_bounds_contract(ne39):
    records = machine_bounds(ne39)
    assert [r["bus"] for r in records] == list(range(30, 40))
    for r in records:
        assert {"bus", "C_paper", "C_exact", "C_region", "C_region_lower", "verified"} <= set(r)
        assert r["C_region"] is None and r["C_region_lower"] is None and r["verified"]
        assert r["C_paper"] > r["C_exact"] > 0


@pytest.mark.parametrize("theta", [0.0, -5.0, 180.0, 200.0, float("nan")])
def test_bad_theta(ne39, theta):
    with pytest.raises(InputError, match="theta"):
        regional_bounds(ne39, theta)


@pytest.mark.parametrize("band", [-0.1, 1.0, 1.5, float("inf")])
def test_bad_emf_band(ne39_op, band):
    with pytest.raises(InputError, match="emf-band"):
        bound_problem(ne39_op, emf_band=band)
