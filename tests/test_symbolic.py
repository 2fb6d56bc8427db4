"""Tests of the symbolic machinery: certificates, the error system, exact bounds and damping."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from toolkit.errors import InputError
from toolkit.symbolic import certificates as cert
from toolkit.symbolic.bounds import (
    electrical_power,
    exact_interconnection_bound,
    paper_bound,
    power_range,
)
from toolkit.symbolic.damping import (
    damping_condition,
    damping_condition_interval,
    damping_margin,
    min_k2,
)
from toolkit.symbolic.error_system import (
    SYM,
    derived_error_rhs,
    lambdified_error_rhs,
    lyapunov_matrix,
    matrices,
    printed_error_rhs,
)

pos = st.floats(0.05, 20.0)
real = st.floats(-5.0, 5.0)


def test_certificates_accept_and_reject():
    x, a, e = sp.Symbol("x", real=True), sp.Symbol("a", nonnegative=True), sp.Symbol("e",
                                                                                    positive=True)
    assert cert.identity(sp.sin(x) ** 2 + sp.cos(x) ** 2, 1)
    assert not cert.identity(x, x + 1)
    assert cert.nonnegative(a * x**2 / (a + e), nonneg=[a], pos=[e])
    assert not cert.nonnegative(x, nonneg=[a])
    assert not cert.nonnegative(1 / (a + x), nonneg=[a])  # denominator of unknown sign
    assert cert.positive(e + a, nonneg=[a], pos=[e])
    assert not cert.positive(a, nonneg=[a])
    assert cert.positive_definite(sp.Matrix([[2, 1], [1, 2]]))
    assert not cert.positive_definite(sp.Matrix([[1, 2], [2, 1]]))
    assert cert.decomposition(a * e, [(1, [a, e])], [a, e])
    assert not cert.decomposition(a * e, [(1, [a, x])], [a, e])


@settings(max_examples=60, deadline=None)
@given(M=pos, D=pos, k1=pos, k2=pos, x1=real, x2=real, f=real, g=st.floats(-1, 1),
       ch=real, psi=real, delta_d=real, Pgr=real, Pmd=real)
def test_symbolic_error_system_matches_plant(M, D, k1, k2, x1, x2, f, g, ch, psi, delta_d,
                                             Pgr, Pmd):
    """The lambdified error system equals the plant (3) with control (7) in delta, omega."""
    delta, omega = delta_d - x1, -x2          # plant coordinates
    Pg = Pgr - f                              # f = P_g^r - P_g
    Pmr = Pgr                                 # equilibrium with omega^r = 0
    dP = Pmr - Pmd
    dPhat = psi + dP
    Pm = Pmd + k1 * (delta_d - delta) + k2 * (0.0 - omega) + ch * g + dPhat  # eqn 7
    omega_dot = (Pm - Pg - D * omega) / M     # eqn 3
    xdot_plant = (0.0 - omega, -omega_dot)
    xdot_sym = lambdified_error_rhs()(x1, x2, f, g, ch, psi, k1, k2, M, D)
    assert np.allclose(xdot_sym, xdot_plant, rtol=1e-9, atol=1e-9)
    printed = sp.lambdify([SYM.x1, SYM.x2, SYM.f, SYM.g, SYM.C_hat, SYM.psi, SYM.k1, SYM.k2,
                           SYM.M, SYM.D], list(printed_error_rhs()))
    if abs(f) > 1e-3:
        assert not np.allclose(printed(x1, x2, f, g, ch, psi, k1, k2, M, D), xdot_plant)


@settings(max_examples=60, deadline=None)
@given(M=pos, D=pos, k1=pos, k2=pos, x1=real, x2=real)
def test_proved_identities_numerically(M, D, k1, k2, x1, x2):
    S = SYM
    vals = {S.M: M, S.D: D, S.k1: k1, S.k2: k2}
    P = np.array(lyapunov_matrix().subs(vals), dtype=float)
    A, B = (np.array(m.subs(vals), dtype=float) for m in matrices())
    assert np.linalg.eigvalsh(P).min() > 0
    assert np.allclose(A.T @ P + P @ A, np.diag([-2 * k1, -2 * k2 * M / D]), atol=1e-8 * P.max())
    x = np.array([x1, x2])
    assert math.isclose((x @ P @ B).item(), x1 + M / D * x2, rel_tol=1e-9, abs_tol=1e-9)
    # V_1 <= lambda_max |x|^2 / 2 and x^T Q x >= lambda_min(Q) |x|^2
    assert 0.5 * x @ P @ x <= 0.5 * np.linalg.eigvalsh(P).max() * (x @ x) * (1 + 1e-12) + 1e-12
    assert k1 * x1**2 + k2 * M / D * x2**2 >= min(k1, k2 * M / D) * (x @ x) * (1 - 1e-12)


@settings(max_examples=80, deadline=None)
@given(M=pos, D=pos, k1=pos, k2=pos, x1=real, x2=real, f=real, ch=st.floats(-2, 5),
       psi=real, slack=st.floats(0, 3), mslack=st.floats(0, 3), eta=st.floats(1e-3, 3),
       frozen=st.booleans())
def test_proved_vdot_bounds_numerically(M, D, k1, k2, x1, x2, f, ch, psi, slack, mslack, eta,
                                        frozen):
    """dV/dt <= -x^T Q x (sign) and <= -x^T Q x + C_max eta (smoothed), corrected laws."""
    C = abs(f) + slack
    Cmax = C + mslack
    if frozen:
        ch = Cmax
    ch = min(ch, Cmax)
    s = x1 + M / D * x2
    q = k1 * x1**2 + k2 * M / D * x2**2
    fn = lambdified_error_rhs()
    P = np.array([[D + k2 + M / D * k1, M], [M, M**2 / D]])
    for g, extra in ((float(np.sign(s)), 0.0), (s / (abs(s) + eta), Cmax * eta)):
        xdot = np.array(fn(x1, x2, f, g, ch, psi, k1, k2, M, D))
        chat_dot = 0.0 if frozen else abs(s)
        vdot = np.array([x1, x2]) @ P @ xdot + (ch - C) * chat_dot + psi * s
        assert vdot <= -q + extra + 1e-7 * (1 + abs(q) + abs(s) * (C + abs(ch) + abs(psi)))


def test_bounds_examples_and_errors():
    G, B = [0.5, -0.2, 0.1], [0.0, 1.0, 2.0]
    lo, hi = [0.9, 0.9, 0.8], [1.1, 1.2, 1.0]
    (pmin, e_lo, d_lo), (pmax, e_hi, d_hi) = power_range(0, G, B, lo, hi)
    assert math.isclose(electrical_power(0, e_lo, d_lo, G, B), pmin, rel_tol=1e-12)
    assert math.isclose(electrical_power(0, e_hi, d_hi, G, B), pmax, rel_tol=1e-12)
    with pytest.raises(InputError):
        power_range(0, G, B, [1.2, 1, 1], hi)
    with pytest.raises(InputError):
        exact_interconnection_bound(0, G, B, lo, hi)
    with pytest.raises(InputError):
        power_range(5, G, B, lo, hi)


def test_bounds_interior_minimum():
    # S / (2 G_ii) = 1.0 inside [0.5, 1.5]: the minimum of G e^2 - S e is interior
    G, B = [1.0, 0.0], [0.0, 2.0]
    (pmin, e_lo, _), _ = power_range(0, G, B, [0.5, 1.0], [1.5, 1.0])
    assert math.isclose(e_lo[0], 1.0) and math.isclose(pmin, -1.0)


@settings(max_examples=40, deadline=None)
@given(data=st.data(), n=st.integers(2, 4))
def test_exact_bound_is_supremum(data, n):
    rng_f = st.floats(-3, 3)
    G = [data.draw(st.floats(0, 3))] + [data.draw(rng_f) for _ in range(n - 1)]
    B = [0.0] + [data.draw(rng_f) for _ in range(n - 1)]
    lo = [data.draw(st.floats(0.5, 1.0)) for _ in range(n)]
    hi = [a + data.draw(st.floats(0, 0.5)) for a in lo]
    Eref = [data.draw(st.floats(a, b)) for a, b in zip(lo, hi, strict=True)]
    dref = [data.draw(st.floats(-3, 3)) for _ in range(n)]
    b = exact_interconnection_bound(0, G, B, lo, hi, E_ref=Eref, delta_ref=dref)
    # the maximiser attains it
    assert math.isclose(abs(b.P_ref - electrical_power(0, b.E, b.delta, G, B)), b.supremum,
                        rel_tol=1e-9, abs_tol=1e-9)
    assert np.all(b.E >= np.array(lo) - 1e-12) and np.all(b.E <= np.array(hi) + 1e-12)
    # no admissible point exceeds it
    rng = np.random.default_rng(0)
    for _ in range(200):
        E = rng.uniform(lo, hi)
        dl = rng.uniform(-np.pi, np.pi, n)
        assert abs(b.P_ref - electrical_power(0, E, dl, G, B)) <= b.supremum + 1e-9
    # and it is below the paper's C_i (G_ii >= 0, E^r in the box)
    assert b.supremum <= paper_bound(0, G, B, lo, hi) + 1e-9


def test_damping_condition_against_eigenvalues():
    rng = np.random.default_rng(1)
    for _ in range(300):
        k1, k2, M, D = rng.uniform(0.01, 3, 4)
        d = rng.uniform(-3, 3)
        Q = np.array([[k1, d], [0, (k2 + d) * M / D]])
        pd = np.linalg.eigvalsh((Q + Q.T) / 2).min() > 1e-9
        margin = damping_margin(k1, k2, d, M, D)
        if abs(margin) > 1e-6:
            assert damping_condition(k1, k2, d, M, D) == pd
    assert not damping_condition(Fraction(1, 100), 2, 1, 1, 1)
    assert damping_condition(1, 2, 1, 1, 1)
    k = min_k2(Fraction(1, 2), 1, 1, 1)
    assert not damping_condition(Fraction(1, 2), k, 1, 1, 1)
    assert damping_condition(Fraction(1, 2), k + Fraction(1, 10**6), 1, 1, 1)
    with pytest.raises(InputError):
        damping_condition(1, 1, 0, -1, 1)
    with pytest.raises(InputError):
        damping_condition_interval(1, 1, 1, 0, 1, 1)


@settings(max_examples=60, deadline=None)
@given(k1=pos, k2=pos, lo=st.floats(-2, 2), w=st.floats(0, 2), t=st.floats(0, 1),
       M=pos, D=pos)
def test_damping_interval_endpoints(k1, k2, lo, w, t, M, D):
    hi = lo + w
    if damping_condition_interval(k1, k2, lo, hi, M, D):
        assert damping_condition(k1, k2, lo + t * w, M, D)


def test_derived_error_rhs_with_damping_deviation():
    S = SYM
    diff = sp.simplify(derived_error_rhs(S, S.d)[1] - derived_error_rhs(S)[1])
    assert sp.simplify(diff + S.d * S.x2 / S.M) == 0
