"""Exact rational arithmetic: Bareiss minors, Sylvester test, dyadic rounding, float conversion."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from toolkit.bounds.exact_arithmetic import (
    DyadicArray,
    dyadic,
    dyadic_down,
    integer_matrix,
    is_positive_definite,
    leading_minors,
    round_down,
    round_up,
)

small_ints = st.integers(min_value=-50, max_value=50)


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=1, max_value=6).flatmap(
    lambda n: st.lists(st.lists(small_ints, min_size=n, max_size=n), min_size=n, max_size=n)))
def test_bareiss_minors_are_the_leading_determinants(rows):
    import sympy as sp

    minors = leading_minors(rows)
    matrix = sp.Matrix(rows)
    for k, minor in enumerate(minors):
        assert minor == matrix[: k + 1, : k + 1].det()
    # it stops exactly at the first nonpositive minor
    assert all(m > 0 for m in minors[:-1])
    assert len(minors) == len(rows) or minors[-1] <= 0


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=1, max_value=5).flatmap(
    lambda n: st.lists(st.lists(small_ints, min_size=n, max_size=n), min_size=n, max_size=n)),
    st.integers(min_value=-30, max_value=30))
def test_sylvester_agrees_with_eigenvalues(rows, shift):
    a = np.array(rows, dtype=float)
    sym = [[Fraction(int(rows[i][j]) + int(rows[j][i]), 2) + (shift if i == j else 0)
            for j in range(len(rows))] for i in range(len(rows))]
    eig = np.linalg.eigvalsh(np.array(sym, dtype=float))
    if abs(eig[0]) < 1e-9 * max(1.0, np.abs(a).max()):
        return  # too close to singular for the float reference
    assert is_positive_definite(sym) == bool(eig[0] > 0)


def test_singular_psd_is_not_positive_definite():
    assert not is_positive_definite([[1, 1], [1, 1]])
    assert is_positive_definite([[Fraction(1, 3), 0], [0, Fraction(1, 10**30)]])
    with pytest.raises(ValueError):
        is_positive_definite([[1, 2], [0, 1]])


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_dyadic_rounding(value):
    q = dyadic(value, 20)
    assert q.denominator & (q.denominator - 1) == 0  # a power of two
    assert abs(q - Fraction(value)) <= Fraction(1, 2**21)
    down = dyadic_down(value, 20)
    assert down <= Fraction(value) < down + Fraction(1, 2**20)


@settings(max_examples=200, deadline=None)
@given(st.fractions(min_value=-10**6, max_value=10**6, max_denominator=10**12))
def test_round_up_and_down_are_tight(x):
    up, down = round_up(x), round_down(x)
    assert Fraction(down) <= x <= Fraction(up)
    assert Fraction(math.nextafter(up, -math.inf)) < x or Fraction(up) == x
    assert Fraction(math.nextafter(down, math.inf)) > x or Fraction(down) == x


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False, width=64,
                          min_value=-1e30, max_value=1e30), min_size=1, max_size=12))
def test_dyadic_array_is_exact(values):
    arr = np.array(values)
    exact = DyadicArray(arr)
    rebuilt = {ix: Fraction(v, 2**exact.exponent) for ix, v in exact.entries}
    for k, v in enumerate(values):
        assert rebuilt.get((k,), Fraction(0)) == Fraction(v)


def test_integer_matrix_scales_by_the_lcm():
    m = integer_matrix([[Fraction(1, 2), Fraction(1, 3)], [Fraction(1, 3), 1]])
    assert m == [[3, 2], [2, 6]]
