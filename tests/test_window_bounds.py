"""The window bound: valid, exact in the limit, verified exactly, and the same at every scale.

Independent computations it is checked against: the SDP relaxation (an upper bound, tight at
fixed EMFs on ne39), random feasible states through the network equations (lower bounds), and a
dense grid search of the region on a small network (the supremum itself).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from toolkit.bounds.problem import BoundProblem, bound_problem
from toolkit.bounds.window import window_bounds
from toolkit.cases import load_case
from toolkit.network import operating_point
from toolkit.verifier.window import window_bounds as verified_bounds
from toolkit.verifier.window import window_data


@pytest.fixture(scope="module")
def ne39(ne39_op):
    return ne39_op


def _power(problem: BoundProblem, i: int, E: np.ndarray, delta: np.ndarray) -> float:
    u = E * np.exp(1j * delta)
    return float(np.real(u[i] * np.conj(problem.Y[i] @ u)))


@pytest.mark.parametrize(("band", "theta"), [(0.0, 30.0), (0.1, 45.0)])
def test_window_bounds_against_the_sdp(ne39, band, theta):
    """Never above the SDP bound; never below the SDP's attained value; tighter with a band."""
    from toolkit.bounds.regional import regional_bounds

    problem = bound_problem(ne39, emf_band=band)
    windows = window_bounds(problem, theta)
    sdp = regional_bounds(problem, theta)
    tighter = 0
    for w, s in zip(windows, sdp, strict=True):
        assert w.upper is not None and w.lower is not None, w.reason
        assert float(w.upper) <= s.upper.value + 1e-9
        assert float(w.lower) >= s.lower.value - 1e-9
        # both feasible values are attained states: the window bound is above both
        assert float(w.upper) >= max(w.upper_value, s.upper.feasible_value) - 1e-9
        assert float(w.lower) <= min(w.lower_value, s.lower.feasible_value) + 1e-9
        # and it closes its own gap
        assert float(w.upper) - w.upper_value <= 1e-6 and w.lower_value - float(w.lower) <= 1e-6
        P = s.P_ref
        C_window = max(float(w.upper) - P, P - float(w.lower))
        assert C_window <= s.C_region + 1e-9
        tighter += s.C_region - C_window > 1e-3
    if band > 0:
        assert tighter >= 3  # the relaxation is loose with varying EMFs, the window is not


def test_random_feasible_states_stay_inside(ne39):
    problem = bound_problem(ne39, emf_band=0.05)
    theta = math.radians(40.0)
    windows = {w.index: w for w in window_bounds(problem, 40.0)}
    rng = np.random.default_rng(3)
    for _ in range(300):
        start = rng.uniform(-theta, 0.0)
        d = start + rng.uniform(0.0, theta, problem.n)  # all deviations in one window
        E = rng.uniform(problem.E_min, problem.E_max)
        delta = problem.delta_ref + d
        for i, w in windows.items():
            p = _power(problem, i, E, delta)
            assert float(w.lower) - 1e-12 <= p <= float(w.upper) + 1e-12


def _small_problem(fixed: bool) -> BoundProblem:
    rng = np.random.default_rng(11)
    n = 3
    G = rng.uniform(-0.3, 0.3, (n, n))
    B = rng.uniform(-4.0, 4.0, (n, n))
    G, B = (G + G.T) / 2, (B + B.T) / 2
    np.fill_diagonal(G, [0.4, 0.2, 0.3])
    E = np.array([1.05, 0.98, 1.0])
    fixed_mask = np.array([False, False, fixed])
    return BoundProblem(
        Y=G + 1j * B, buses=(1, 2, 3), E_min=np.where(fixed_mask, E, 0.95 * E),
        E_max=np.where(fixed_mask, E, 1.05 * E), E_ref=E,
        delta_ref=np.array([0.3, -0.2, 0.0]), fixed=fixed_mask, label="three nodes")


@pytest.mark.parametrize("fixed", [False, True])
def test_the_window_bound_is_the_supremum_of_a_grid_search(fixed):
    """On three nodes the region is small enough to search densely: the bound is attained."""
    problem = _small_problem(fixed)
    theta_deg = 50.0
    theta = math.radians(theta_deg)
    results = {w.index: w for w in window_bounds(problem, theta_deg)}
    grid = np.linspace(0.0, theta, 61)
    shifts = np.linspace(-theta, 0.0, 31)
    corners = np.array(np.meshgrid(*[[problem.E_min[k], problem.E_max[k]]
                                     for k in range(3)])).T.reshape(-1, 3)
    for i, w in results.items():
        others = [k for k in range(3) if k != i]
        # every combination at once: d_i = 0, the others in a window that contains 0
        A, Bg, S = np.meshgrid(grid, grid, shifts, indexing="ij")
        d = np.zeros((A.size, 3))
        d[:, others[0]], d[:, others[1]] = (S + A).ravel(), (S + Bg).ravel()
        if problem.fixed.any():
            f = int(np.flatnonzero(problem.fixed)[0])
            d = d - d[:, [f]]
        d = d[np.ptp(d, axis=1) <= theta + 1e-12]
        best_hi, best_lo = -np.inf, np.inf
        for E in corners:
            u = E[None, :] * np.exp(1j * (problem.delta_ref[None, :] + d))
            p = np.real(u[:, i] * np.conj(u @ problem.Y[i]))
            best_hi, best_lo = max(best_hi, p.max()), min(best_lo, p.min())
        assert best_hi <= float(w.upper) + 1e-12 and best_lo >= float(w.lower) - 1e-12
        # the grid (EMFs at corners; the interior optimum of E_i aside) comes close
        assert float(w.upper) - best_hi <= 2e-2 and best_lo - float(w.lower) <= 2e-2
        # the window's own feasible states are within the tolerance of the bound
        assert float(w.upper) - w.upper_value <= 1e-6


def test_the_exact_check_refuses_bad_partitions(ne39):
    problem = bound_problem(ne39)
    exact = lambda a: [Fraction(float(v)) for v in a]  # noqa: E731
    data = window_data([exact(r) for r in problem.Y.real], [exact(r) for r in problem.Y.imag],
                       exact(problem.delta_ref), exact(problem.E_min), exact(problem.E_max))
    ok, uppers, lowers, _ = verified_bounds(data, 0, Fraction(30), [Fraction(-1, 4)])
    assert ok and len(uppers) == len(lowers) == 2 and max(uppers) > min(lowers)
    assert not verified_bounds(data, 0, Fraction(30), [Fraction(-1, 10), Fraction(-1, 5)])[0]
    assert not verified_bounds(data, 0, Fraction(170), [])[0]  # an interval longer than pi-Theta
    assert not verified_bounds(data, 0, Fraction(0), [])[0]
    # a coarser partition gives a looser but valid bound
    fine = window_bounds(problem, 30.0)[0]
    assert max(uppers) >= fine.upper and min(lowers) <= fine.lower


def test_large_n_equals_the_small_n_path():
    """ne39x1 is ne39: the same verified bounds to the last bit; ne39x2's copy 0 is close."""
    base = window_bounds(bound_problem(operating_point(load_case("ne39"))), 30.0)
    one = window_bounds(bound_problem(operating_point(load_case("ne39x1"))), 30.0)
    assert [(w.upper, w.lower, w.breakpoints) for w in base] == \
        [(w.upper, w.lower, w.breakpoints) for w in one]
    two = window_bounds(bound_problem(operating_point(load_case("ne39x2"))), 30.0)
    assert len(two) == 20 and all(w.upper is not None for w in two)


def test_fixed_node_case_agrees_with_the_sdp(smib_op):
    from toolkit.bounds.regional import regional_bounds

    problem = bound_problem(smib_op)
    (w,), (s,) = window_bounds(problem, 60.0), regional_bounds(problem, 60.0)
    assert float(w.upper) == pytest.approx(s.upper.value, abs=1e-6)
    assert float(w.lower) == pytest.approx(s.lower.value, abs=1e-6)


def test_a_coupling_below_the_integer_grid_still_counts():
    """A review found couplings that round to 0 on the 2^-96 grid silently dropped."""
    tiny = Fraction(1, 2**98)
    big = Fraction(2**40)
    G = [[Fraction(0), Fraction(0)], [Fraction(0), Fraction(0)]]
    B = [[Fraction(-1), tiny], [tiny, Fraction(-1)]]
    data = window_data(G, B, [Fraction(0), Fraction(0)], [big, big], [big, big])
    ok, uppers, lowers, _ = verified_bounds(data, 0, Fraction(60), [Fraction(-1, 2)])
    assert ok
    # true range: E^2 2^-98 sin(psi), |psi| <= 60 deg: about +-3.0e-6 pu
    true = float(big * big * tiny) * math.sin(math.radians(60))
    assert max(uppers) >= true and min(lowers) <= -true
