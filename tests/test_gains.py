"""Gain regions and decay rates: exact region vs the paper's, closed form vs SDP, certificates."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg as sl
from hypothesis import given, settings
from hypothesis import strategies as st

from toolkit.cases import load_case
from toolkit.errors import InputError
from toolkit.gains import (
    admissible,
    certify_decay,
    decay_rate,
    decay_rate_sdp,
    exact_admissible,
    gain_problem,
    gain_report,
    k2_infimum,
    optimal_decay,
    optimal_decay_sdp,
    paper_admissible,
    paper_rate,
)
from toolkit.gains.plot import difference_points, plot_regions
from toolkit.gains.region import check_parameters, lyapunov_matrix, q_prime_sym
from toolkit.symbolic.damping import damping_condition_interval

pos = st.floats(min_value=1e-3, max_value=10.0)


@settings(max_examples=200, deadline=None)
@given(pos, pos, st.floats(-3.0, 3.0), st.floats(0.0, 3.0), st.floats(1e-4, 5.0),
       st.floats(-5.0, 5.0))
def test_region_is_the_symbolic_condition(M, D, lo, width, k1, k2):
    # lo < -1 gives a plant damping D + d_lo < 0: no hypothesis of the theorem excludes it
    d_lo, d_hi = lo * D, lo * D + width
    exact = exact_admissible(k1, k2, M, D, d_lo, d_hi)
    fr = [Fraction(v) for v in (k1, k2, d_lo, d_hi, M, D)]
    assert exact == damping_condition_interval(*fr)  # the P condition adds nothing
    margin = min(4 * M * k1 * (k2 + d) - D * d * d for d in (d_lo, d_hi))
    if abs(margin) > 1e-9 * (1 + abs(4 * M * k1 * k2)):
        assert bool(admissible(k1, k2, M, D, d_lo, d_hi)) == exact
        assert exact == bool(k2 > k2_infimum(k1, M, D, d_lo, d_hi))
    if exact:  # P > 0 is implied by Q'(d) > 0 (docs: (2 M k1 - D d)^2 / (4 M k1) >= 0)
        assert M * k1 + D * k2 > 0


def test_paper_region_contains_the_refuting_counterexample():
    # docs/proofs.md damping-condition: k1 = 1/100, k2 = 2 > |d| = 1, M = D = 1
    assert paper_admissible(0.01, 2.0, 1.0, 1.0)
    assert not exact_admissible(Fraction(1, 100), 2, 1, 1, 1, 1)


@settings(max_examples=100, deadline=None)
@given(pos, pos, st.floats(0.01, 0.9), st.floats(1e-4, 10.0))
def test_regions_differ_where_the_proofs_say(M, D, frac, k1):
    d = frac * D
    c = D * d * d / (4 * M)
    # d < 0 in the interval: the paper admits k2 just above |d| for every k1, we do not
    k2 = d + c / (2 * k1)
    assert paper_admissible(k1, k2, -d, d) and not exact_admissible(k1, k2, M, D, -d, d)
    # d > 0 only: below the paper's |d| we admit gains once k1 > D d / (8 M)
    k1_cross = D * d / (8 * M)
    k2 = k2_infimum(k1, M, D, d, d) + 1e-6 * d
    if k1 > 1.01 * k1_cross and k2 < d * (1 - 1e-9):
        assert exact_admissible(k1, float(k2), M, D, d, d)
        assert not paper_admissible(k1, k2, d, d)
    if k1 < 0.99 * k1_cross:
        assert k2_infimum(k1, M, D, d, d) > d  # ours lies above the paper's line here


def test_difference_points_match_the_analysis():
    M, D = 0.2, 0.03
    sym = difference_points(M, D, -0.01, 0.01)
    assert len(sym["paper_only"]) > 0 and len(sym["ours_only"]) == 0
    positive = difference_points(M, D, 0.005, 0.01)
    assert len(positive["ours_only"]) > 0
    for k1, k2 in positive["ours_only"]:
        assert k2 <= 0.01 and k1 > D * 0.005 / (8 * M)


@settings(max_examples=150, deadline=None)
@given(pos, pos, st.floats(-0.9, 0.0), st.floats(0.0, 0.9), st.floats(1e-3, 10.0),
       st.floats(1e-3, 10.0))
def test_closed_form_is_the_generalised_eigenvalue(M, D, lo, hi, k1, k2):
    d_lo, d_hi = lo * D, hi * D
    alpha = float(decay_rate(k1, k2, M, D, d_lo, d_hi))
    P = np.array(lyapunov_matrix(k1, k2, M, D))
    reference = min(2 * sl.eigh(np.array(q_prime_sym(k1, k2, d, M, D)), P,
                                eigvals_only=True)[0] for d in (d_lo, d_hi))
    assert alpha == pytest.approx(reference, rel=1e-6, abs=1e-9 * abs(reference) + 1e-12)
    assert alpha < 2 * D / M
    if alpha > 0:
        assert alpha >= 2 * float(paper_rate(k1, k2, M, D, d_lo, d_hi)) * (1 - 1e-9)


def test_closed_form_matches_the_lmi_bisection():
    rng = np.random.default_rng(5)
    for _ in range(20):
        M, D = rng.uniform(0.05, 1), rng.uniform(0.01, 0.5)
        d_lo, d_hi = -0.5 * D, 0.4 * D
        k1, k2 = rng.uniform(0.01, 5), rng.uniform(0.01, 5)
        a = float(decay_rate(k1, k2, M, D, d_lo, d_hi))
        assert decay_rate_sdp(k1, k2, M, D, d_lo, d_hi) == pytest.approx(a, rel=1e-7)


@pytest.fixture(scope="module")
def ne39_gains():
    return gain_problem(load_case("ne39"), (-0.5, 0.5))


def test_optimal_decay_matches_the_sdp(ne39_gains):
    g = ne39_gains
    opt = optimal_decay(g.M, g.D, g.d_lo, g.d_hi, g.k1_max, g.k2_max)
    for k in (0, 4, 9):
        alpha, k1, k2 = optimal_decay_sdp(float(g.M[k]), float(g.D[k]), float(g.d_lo[k]),
                                          float(g.d_hi[k]), float(g.k1_max[k]),
                                          float(g.k2_max[k]), tol=1e-7)
        assert opt.alpha[k] == pytest.approx(alpha, rel=1e-5)
        assert opt.alpha[k] >= alpha * (1 - 1e-6)  # the grid search is not worse than the SDP
        assert float(decay_rate(k1, k2, g.M[k], g.D[k], g.d_lo[k], g.d_hi[k])) >= alpha * (
            1 - 1e-5)


def test_certified_rate(ne39_gains):
    g = ne39_gains
    records = gain_report(g)
    for k, r in enumerate(records):
        assert r["verified"]
        assert 0 < r["alpha"] <= r["alpha_float"] < r["alpha_cap"]
        assert r["alpha"] >= 2 * r["paper_lambda1"]
        assert r["d_lo"] == pytest.approx(-0.5 * (1000 / 100) / (2 * np.pi * 60))
        args = (float(g.M[k]), float(g.D[k]), float(g.d_lo[k]), float(g.d_hi[k]))
        # above the optimum at the same gains the exact check must fail
        ok, *_ = certify_decay(r["alpha_float"] * 1.001, r["k1"], r["k2"], *args)
        assert not ok
        # the reported (rounded-down) rate itself passes the exact check at the reported gains
        ok, aq, k1q, k2q = certify_decay(r["alpha"], r["k1"], r["k2"], *args, slack=0.0)
        assert ok and aq == Fraction(r["alpha"])
        assert (k1q, k2q) == (Fraction(r["k1"]), Fraction(r["k2"]))


def test_vectorised_over_many_machines():
    rng = np.random.default_rng(11)
    n = 200
    M = rng.uniform(0.01, 1, n)
    D = M / rng.uniform(2, 50, n)
    opt = optimal_decay(M, D, -0.3 * D, 0.6 * D, 1.0, 1.0)
    single = [optimal_decay(M[k], D[k], -0.3 * D[k], 0.6 * D[k], 1.0, 1.0).alpha[0]
              for k in range(5)]
    assert np.allclose(opt.alpha[:5], single)
    assert np.all(opt.alpha > 0) and np.all(opt.alpha < 2 * D / M)


def test_region_figure(tmp_path, ne39_gains):
    import matplotlib.pyplot as plt

    path = tmp_path / "regions.png"
    fig = plot_regions(ne39_gains, path)
    assert path.stat().st_size > 10_000
    assert len([a for a in fig.axes if a.has_data()]) == 10
    plt.close(fig)


def test_a_negatively_damped_plant_has_a_region():
    """D + d <= 0 is not a hypothesis of the theorem (proofs: damping-condition): the region,
    exact membership and the decay rate are computed as for any other deviation."""
    case = load_case("ne39")
    problem = gain_problem(case, (-1.5, 0.5))  # D = 1 pu on the machine base: D + d_lo < 0
    assert np.all(problem.D + problem.d_lo < 0)
    k1 = np.full(len(problem), 1.0)
    k2 = k2_infimum(k1, problem.M, problem.D, problem.d_lo, problem.d_hi) + 0.01
    assert np.all(k2 > -problem.d_lo)  # the condition forces k2 + d > 0
    assert np.all(admissible(k1, k2, problem.M, problem.D, problem.d_lo, problem.d_hi))
    for k in range(len(problem)):
        assert exact_admissible(1.0, float(k2[k]), float(problem.M[k]), float(problem.D[k]),
                                float(problem.d_lo[k]), float(problem.d_hi[k]))
    rates = decay_rate(k1, k2, problem.M, problem.D, problem.d_lo, problem.d_hi)
    assert np.all(rates > 0)


def test_bad_parameters():
    with pytest.raises(InputError, match="inverted"):
        check_parameters(1.0, 1.0, 0.5, -0.5)
    with pytest.raises(InputError, match="D > 0"):
        check_parameters(1.0, 0.0, 0.0, 0.0)
    check_parameters(1.0, 1.0, -2.0, 0.0)  # plant damping D + d < 0: the theorem allows it
    case = load_case("ne39")
    with pytest.raises(InputError, match="inverted"):
        gain_problem(case, (0.5, -0.5))
    with pytest.raises(InputError, match="D > 0"):
        gain_problem(case.with_damping(0.0), (-0.1, 0.1))
    with pytest.raises(InputError, match="gain bound k_max"):
        gain_problem(case, (-0.1, 0.1), k_max_pu=0.0)
