"""The transient energy function baseline (closest UEP) against closed forms and simulations.

The references here are computed independently of :mod:`toolkit.certified_clearing.energy`: the
SMIB equal-area closed form, the equilibrium equations and their finite-difference Jacobian, and
a scipy simulation of the classical model written out in this file.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from toolkit.certified_clearing.energy import (
    EnergyBaseline,
    closest_uep_baseline,
    energy_baseline_of,
    sin_range,
)
from toolkit.errors import InputError


def _power(G, B, E, delta):
    """Pe_i = E_i^2 G_ii + sum_j E_i E_j (G_ij cos d_ij + B_ij sin d_ij), written out here."""
    d = delta[:, None] - delta[None, :]
    EE = np.outer(E, E)
    off = EE * (G * np.cos(d) + B * np.sin(d))
    np.fill_diagonal(off, 0.0)
    return E**2 * np.diag(G) + off.sum(axis=1)


def _coi_mismatch(G, B, E, Pm, M, delta):
    """The COI-frame equilibrium equations f = Pm - Pe - (M / M_T) sum(Pm - Pe), pu."""
    f = Pm - _power(G, B, E, delta)
    return f - M / M.sum() * f.sum()


def _fd_stiffness(G, B, E, Pm, M, delta, step=1e-6):
    """M^-1 df/ddelta by central differences (n x n, one zero eigenvalue: the common shift)."""
    n = delta.size
    J = np.empty((n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = step
        J[:, k] = (_coi_mismatch(G, B, E, Pm, M, delta + e)
                   - _coi_mismatch(G, B, E, Pm, M, delta - e)) / (2 * step)
    return J / M[:, None]


@pytest.fixture(scope="module")
def ne39_parts(ne39_op):
    """M, E, Pm and the post-fault (G, B) of ne39's scenarios d1 and d2."""
    case = ne39_op.case
    posts = {name: ne39_op.reduce(case.scenario(name).post_fault) for name in ("d1", "d2")}
    return case.M, ne39_op.E, ne39_op.Pm0, posts


@pytest.fixture(scope="module")
def ne39_d1(ne39_op):
    return energy_baseline_of(ne39_op, "d1")


# --- 1. SMIB against the closed form ---------------------------------------------------------


def _smib_closed_form(E, Pm, G, B):
    """SEP, UEP and critical energy of one machine on an infinite bus at angle 0 (with losses).

    Pe = E1^2 G11 + R sin(delta + alpha), R = E1 E2 |Y12|, alpha = atan2(G12, B12); the critical
    energy is the integral of Pe - Pm from the SEP to the UEP.
    """
    R = E[0] * E[1] * np.hypot(G[0, 1], B[0, 1])
    alpha = np.arctan2(G[0, 1], B[0, 1])
    p = Pm[0] - E[0] ** 2 * G[0, 0]
    ds = np.arcsin(p / R) - alpha
    du = np.pi - np.arcsin(p / R) - alpha
    energy = -p * (du - ds) - R * (np.cos(du + alpha) - np.cos(ds + alpha))
    return ds, du, energy, (p, R, alpha)


def test_smib_case_exists_and_has_an_infinite_bus(smib_op):
    assert list(smib_op.case.dynamic) == [True, False]


@pytest.mark.parametrize("g12", [0.0, -0.2])
def test_smib_matches_the_closed_form(smib_op, g12):
    """The intact smib network (lossless), and the same with a transfer conductance added."""
    case = smib_op.case
    B = smib_op.reduced.B
    G = smib_op.reduced.G + np.array([[-g12, g12], [g12, -g12]])
    base = closest_uep_baseline(case.M, case.D, smib_op.E, smib_op.Pm0, (G, B), smib_op.delta0,
                                case.buses, fixed=~case.dynamic)
    ds, du, energy, (p, R, alpha) = _smib_closed_form(smib_op.E, smib_op.Pm0, G, B)
    assert base.buses == (case.buses[0],)
    assert base.sep[0] == pytest.approx(ds, abs=1e-10)
    assert base.uep[0] == pytest.approx(du, abs=1e-10)
    assert base.critical_energy == pytest.approx(energy, rel=1e-9)
    assert base.advanced == (case.buses[0],)
    assert base.candidates == 1
    # with one machine on an infinite bus the conductance integral is exact: W everywhere
    M = case.M[0]
    for delta, omega in ((0.3, 1.5), (2.0, -0.7), (-1.0, 0.0)):
        closed = (0.5 * M * omega**2 - p * (delta - ds)
                  - R * (np.cos(delta + alpha) - np.cos(ds + alpha)))
        assert base.energy([delta], [omega]) == pytest.approx(closed, rel=1e-10, abs=1e-12)


def test_smib_lossless_uep_is_pi_minus_sep(smib_op):
    case = smib_op.case
    base = closest_uep_baseline(case.M, case.D, smib_op.E, smib_op.Pm0, smib_op.reduced,
                                smib_op.delta0, case.buses, fixed=~case.dynamic)
    pmax = smib_op.E[0] * smib_op.E[1] * smib_op.reduced.B[0, 1]
    assert base.sep[0] == pytest.approx(np.arcsin(smib_op.Pm0[0] / pmax), abs=1e-10)
    assert base.uep[0] == pytest.approx(np.pi - base.sep[0], abs=1e-10)


# --- 2. ne39: equilibria, their types, conservation on a lossless variant ---------------------


@pytest.mark.parametrize(("scenario", "critical", "advanced"), [
    ("d1", 3.16855694, (30, 31, 32, 33, 34, 35, 36, 37, 38)),
    ("d2", 1.99580666, (38,)),
])
def test_ne39_sep_and_closest_uep(ne39_op, ne39_parts, scenario, critical, advanced):
    M, E, Pm, posts = ne39_parts
    G, B = posts[scenario].G, posts[scenario].B
    base = energy_baseline_of(ne39_op, scenario)
    assert base.buses == ne39_op.case.buses
    assert abs(M @ base.sep) < 1e-9  # COI frame
    assert np.abs(_coi_mismatch(G, B, E, Pm, M, base.sep)).max() < 1e-9
    assert np.abs(_coi_mismatch(G, B, E, Pm, M, base.uep)).max() < 1e-8
    for angles, positive in ((base.sep, 0), (base.uep, 1)):
        lam = np.linalg.eigvals(_fd_stiffness(G, B, E, Pm, M, angles))
        lam = lam[np.argsort(np.abs(lam))][1:]  # drop the common-shift mode
        assert np.count_nonzero(lam.real > 1e-3) == positive
        assert np.all(np.abs(lam.real) > 1e-3)
    assert base.energy(base.sep, np.zeros(10)) == pytest.approx(0.0, abs=1e-12)
    assert base.energy(base.uep, np.zeros(10)) == pytest.approx(base.critical_energy, rel=1e-12)
    assert base.critical_energy > 0
    assert base.candidates >= 1
    # regression: the values of this implementation (pu rad), the mode of disturbance
    assert base.critical_energy == pytest.approx(critical, rel=1e-6)
    assert base.advanced == advanced


def test_ne39_potential_is_the_straight_path_integral(ne39_d1, ne39_parts):
    """W(theta, 0) = int_0^1 sum_i (Pe_i - Pm_i)(theta^s + t dtheta) dtheta_i dt in the COI frame
    (the COI term integrates to zero there): the linear-path conductance term, by quadrature."""
    M, E, Pm, posts = ne39_parts
    G, B = posts["d1"].G, posts["d1"].B
    t, weight = np.polynomial.legendre.leggauss(40)
    t, weight = 0.5 * (t + 1.0), 0.5 * weight
    rng = np.random.default_rng(4)
    for delta in [ne39_d1.uep, *(ne39_d1.sep + rng.uniform(-2.0, 2.0, (4, 10)))]:
        dtheta = delta - M @ delta / M.sum() - ne39_d1.sep
        integral = sum(w * (_power(G, B, E, ne39_d1.sep + s * dtheta) - Pm) @ dtheta
                       for s, w in zip(t, weight, strict=True))
        assert ne39_d1.energy(delta, np.zeros(10)) == pytest.approx(integral, rel=1e-10,
                                                                    abs=1e-10)


def test_ne39_energy_is_shift_invariant(ne39_d1):
    """Absolute angles enter through the COI frame: a common shift changes nothing."""
    rng = np.random.default_rng(3)
    delta, omega = ne39_d1.sep + rng.uniform(-0.5, 0.5, 10), rng.uniform(-1, 1, 10)
    w = ne39_d1.energy(delta, omega)
    assert ne39_d1.energy(delta + 1.7, omega + 0.3) == pytest.approx(w, rel=1e-12)


@pytest.fixture(scope="module")
def lossless(ne39_op, ne39_parts):
    """ne39 d1 with every conductance set to zero; Pm = the lossless pre-fault powers at delta0."""
    M, E, _, posts = ne39_parts
    B = posts["d1"].B
    Pm = _power(np.zeros((10, 10)), ne39_op.reduced.B, E, ne39_op.delta0)
    G = np.zeros((10, 10))
    base = closest_uep_baseline(M, np.zeros(10), E, Pm, (G, B), ne39_op.delta0,
                                ne39_op.case.buses)
    return base, M, E, Pm, B


def _simulate(M, D, E, Pm, B, delta0, omega0, t_end=2.0):
    from scipy.integrate import solve_ivp

    n = M.size
    G = np.zeros((n, n))

    def rhs(_, x):
        delta, omega = x[:n], x[n:]
        return np.concatenate([omega, (Pm - _power(G, B, E, delta) - D * omega) / M])

    sol = solve_ivp(rhs, (0.0, t_end), np.concatenate([delta0, omega0]), method="DOP853",
                    rtol=1e-11, atol=1e-11, t_eval=np.linspace(0.0, t_end, 201))
    assert sol.success
    return sol.y[:n].T, sol.y[n:].T


def test_lossless_energy_is_conserved_without_damping(lossless, ne39_op):
    base, M, E, Pm, B = lossless
    rng = np.random.default_rng(5)
    delta0, omega0 = ne39_op.delta0, rng.uniform(-2.0, 2.0, 10)
    deltas, omegas = _simulate(M, np.zeros(10), E, Pm, B, delta0, omega0)
    w = np.array([base.energy(d, o) for d, o in zip(deltas, omegas, strict=True)])
    assert w[0] > 0.1
    assert np.abs(w - w[0]).max() < 1e-6 * abs(w[0])
    # the potential's gradient is the COI-frame mismatch (finite differences of W)
    delta = deltas[100]
    grad = np.array([(base.energy(delta + 1e-6 * e, np.zeros(10))
                      - base.energy(delta - 1e-6 * e, np.zeros(10))) / 2e-6 for e in np.eye(10)])
    assert np.abs(grad + _coi_mismatch(np.zeros((10, 10)), B, E, Pm, M, delta)).max() < 1e-6


def test_lossless_energy_decreases_with_damping(lossless, ne39_op):
    """With equal damping ratios D_i / M_i W is non-increasing (module docstring)."""
    base, M, E, Pm, B = lossless
    rng = np.random.default_rng(6)
    omega0 = rng.uniform(-2.0, 2.0, 10)
    deltas, omegas = _simulate(M, 0.5 * M, E, Pm, B, ne39_op.delta0, omega0)
    w = np.array([base.energy(d, o) for d, o in zip(deltas, omegas, strict=True)])
    assert np.all(np.diff(w) <= 1e-9 * abs(w[0]))
    assert w[-1] < 0.9 * w[0]


# --- 3. the upper bound over boxes -----------------------------------------------------------


def _check_bound(base: EnergyBaseline, centre_of, rng, boxes=20, points=100):
    n = len(base.buses)
    for _ in range(boxes):
        c = centre_of()
        h = rng.uniform(0.0, 0.4, n) * rng.uniform(0.0, 1.0)
        w = rng.uniform(0.0, 3.0, n)
        bound = base.energy_upper_bound(c - h, c + h, w)
        delta = c + h * rng.uniform(-1.0, 1.0, (points, n))
        omega = w * rng.uniform(-1.0, 1.0, (points, n))
        omega[: points // 4] = w * rng.choice([-1.0, 1.0], (points // 4, n))  # speed corners
        values = [base.energy(d, o) for d, o in zip(delta, omega, strict=True)]
        assert bound >= max(values)


def test_upper_bound_holds_on_random_boxes(ne39_d1, smib_op):
    rng = np.random.default_rng(7)
    n = len(ne39_d1.buses)
    _check_bound(ne39_d1, lambda: ne39_d1.sep + rng.uniform(-1.5, 1.5, n) + rng.uniform(-3, 3),
                 rng)
    case = smib_op.case
    G = smib_op.reduced.G + np.array([[0.2, -0.2], [-0.2, 0.2]])
    smib = closest_uep_baseline(case.M, case.D, smib_op.E, smib_op.Pm0, (G, smib_op.reduced.B),
                                smib_op.delta0, case.buses, fixed=~case.dynamic)
    _check_bound(smib, lambda: smib.sep + rng.uniform(-3.0, 3.0, 1), rng)


def test_upper_bound_in_the_coi_frame(ne39_d1):
    """A COI-frame box holding the COI-frame angles of every point of an absolute box."""
    rng = np.random.default_rng(8)
    m = ne39_d1._network.m
    for _ in range(5):
        c, h = ne39_d1.sep + rng.uniform(-1.0, 1.0, 10), rng.uniform(0.0, 0.2, 10)
        lo, hi = c - h - m @ (c + h), c + h - m @ (c - h)
        bound = ne39_d1.energy_upper_bound(lo, hi, 0.0, frame="coi")
        delta = c + h * rng.uniform(-1.0, 1.0, (100, 10))
        assert bound >= max(ne39_d1.energy(d, np.zeros(10)) for d in delta)


def test_upper_bound_is_tight_on_small_boxes(ne39_d1):
    """Half-width 1e-3 rad: the bound exceeds the largest corner value by < 1% of the range."""
    rng = np.random.default_rng(9)
    corners = np.array(list(itertools.product([-1.0, 1.0], repeat=10)))
    h = np.full(10, 1e-3)
    for _ in range(3):
        c = ne39_d1.sep + rng.uniform(-1.0, 1.0, 10)
        bound = ne39_d1.energy_upper_bound(c - h, c + h, 0.0)
        values = np.array([ne39_d1.energy(c + h * s, np.zeros(10)) for s in corners])
        assert values.max() <= bound < values.max() + 0.01 * (values.max() - values.min())


def test_sin_range_against_sampling():
    rng = np.random.default_rng(10)
    lo = rng.uniform(-10, 10, 500)
    hi = lo + rng.uniform(0, 7, 500)
    s_lo, s_hi = sin_range(lo, hi)
    x = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, 4001)[None, :]
    sampled = np.sin(x)
    assert np.all(s_lo <= sampled.min(axis=1)) and np.all(s_hi >= sampled.max(axis=1))
    assert np.allclose(s_lo, sampled.min(axis=1), atol=1e-6)
    assert np.allclose(s_hi, sampled.max(axis=1), atol=1e-6)


# --- 4. bad input ----------------------------------------------------------------------------


def test_no_post_fault_equilibrium_is_an_input_error(smib_op):
    """smib f1: after the trip Pmax = E1 E2 B12 is below Pm, so no equilibrium exists."""
    post = smib_op.scenario_networks("f1")["post"]
    assert smib_op.E[0] * smib_op.E[1] * post.B[0, 1] < smib_op.Pm0[0]
    with pytest.raises(InputError, match="no post-fault equilibrium"):
        energy_baseline_of(smib_op, "f1")


def test_unstable_start_is_an_input_error(ne39_d1, ne39_op, ne39_parts):
    M, E, Pm, posts = ne39_parts
    with pytest.raises(InputError, match="not stable"):
        closest_uep_baseline(M, ne39_op.case.D, E, Pm, posts["d1"], ne39_d1.uep,
                             ne39_op.case.buses)


def test_bad_shapes_are_input_errors(ne39_d1, ne39_op, ne39_parts):
    M, E, Pm, posts = ne39_parts
    D, buses = ne39_op.case.D, ne39_op.case.buses
    with pytest.raises(InputError, match="one number per machine"):
        closest_uep_baseline(M[:9], D, E, Pm, posts["d1"], ne39_op.delta0, buses)
    with pytest.raises(InputError, match="x 10"):
        closest_uep_baseline(M, D, E, Pm, (posts["d1"].G[:9, :9], posts["d1"].B), ne39_op.delta0,
                             buses)
    with pytest.raises(InputError, match="buses"):
        closest_uep_baseline(M, D, E, Pm, posts["d1"], ne39_op.delta0, buses[::-1])
    with pytest.raises(InputError, match="fixed"):
        closest_uep_baseline(M, D, E, Pm, posts["d1"], ne39_op.delta0, buses, fixed=[True])
    with pytest.raises(InputError, match="inertia"):
        closest_uep_baseline(-M, D, E, Pm, posts["d1"], ne39_op.delta0, buses)
    with pytest.raises(InputError, match="dynamic machine"):
        ne39_d1.energy(np.zeros(9), np.zeros(10))
    with pytest.raises(InputError, match="empty"):
        ne39_d1.energy_upper_bound(np.ones(10), np.zeros(10), 0.0)
    with pytest.raises(InputError, match="frame"):
        ne39_d1.energy_upper_bound(np.zeros(10), np.ones(10), 0.0, frame="polar")
