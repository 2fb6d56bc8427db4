"""Exact arithmetic of the trusted base: definiteness, square roots, pi, cosine and sine.

Standard library only. Every function returns exact rationals (:class:`fractions.Fraction`) or
Python integers, and every irrational quantity comes as a rational with a rigorous error bound:

- :func:`positive_definite`: Sylvester's criterion on the leading principal minors, computed by
  fraction-free (Bareiss) elimination over the integers after scaling by the common denominator;
- :func:`sqrt_up` / :func:`sqrt_down`: ``isqrt`` on a 2^-96 grid, rounded outward;
- :data:`PI_LOW` < pi < :data:`PI_HIGH` (35 correct digits);
- :func:`cos_sin`: ``(c, s, e)`` with ``|c - cos x| <= e`` and ``|s - sin x| <= e`` for a rational
  ``x``, from the Taylor series in fixed-point integer arithmetic with every truncation counted.

Examples
--------
>>> positive_definite([[2, -1], [-1, 2]]), positive_definite([[1, 2], [2, 1]])
(True, False)
>>> sqrt_up(Fraction(2)) ** 2 >= 2 >= sqrt_down(Fraction(2)) ** 2
True
>>> c, s, e = cos_sin(Fraction(1, 2))
>>> abs(float(c) - 0.8775825618903728) < 1e-15 and e < Fraction(1, 2**60)
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction

__all__ = [
    "PI_LOW",
    "PI_HIGH",
    "TRIG_BITS",
    "leading_minors",
    "positive_definite",
    "sqrt_up",
    "sqrt_down",
    "cos_sin",
    "round_dyadic",
]

#: pi enclosed between two rationals (35 correct digits): PI_LOW < pi < PI_HIGH
PI_LOW = Fraction("3.14159265358979323846264338327950288")
PI_HIGH = Fraction("3.14159265358979323846264338327950289")
SQRT_BITS = 96
#: the grid of the rational cosines and sines (2^-TRIG_BITS); their error bound is a few grid steps
TRIG_BITS = 64
#: largest |x| (rad) :func:`cos_sin` accepts (angles of a power system are a few rad)
TRIG_MAX_ARGUMENT = 1000


def leading_minors(matrix: Sequence[Sequence[int]]) -> list[int]:
    """Leading principal minors of a square integer matrix by Bareiss elimination.

    Stops at the first minor that is not positive (the rest are not needed to decide positive
    definiteness), so the list may be shorter than the dimension. Cost: O(n^3) integer
    operations on integers of O(n) times the entries' length.
    """
    a = [[int(v) for v in row] for row in matrix]
    n = len(a)
    minors: list[int] = []
    previous = 1
    for k in range(n):
        pivot = a[k][k]
        minors.append(pivot)
        if pivot <= 0:
            break
        row_k = a[k]
        for i in range(k + 1, n):
            row_i = a[i]
            aik = row_i[k]
            if aik == 0:
                for j in range(k + 1, n):
                    row_i[j] = row_i[j] * pivot // previous
                continue
            for j in range(k + 1, n):
                # exact division (Bareiss): the quotient is a minor of the input
                row_i[j] = (row_i[j] * pivot - aik * row_k[j]) // previous
        previous = pivot
    return minors


def positive_definite(matrix: Sequence[Sequence[Fraction | int]]) -> bool:
    """Exact test of a square rational matrix: symmetric and positive definite.

    A non-square or non-symmetric matrix is not positive definite (returns False).
    """
    rows = [[Fraction(v) for v in row] for row in matrix]
    n = len(rows)
    if n == 0 or any(len(row) != n for row in rows):
        return False
    if any(rows[i][j] != rows[j][i] for i in range(n) for j in range(i)):
        return False
    lcm = 1
    for row in rows:
        for v in row:
            lcm = math.lcm(lcm, v.denominator)
    scaled = [[v.numerator * (lcm // v.denominator) for v in row] for row in rows]
    minors = leading_minors(scaled)
    return len(minors) == n and all(m > 0 for m in minors)


def _sqrt_scaled(value: Fraction, up: bool) -> Fraction:
    if value < 0:
        raise ValueError("square root of a negative number")
    scale = 1 << SQRT_BITS
    scaled = value * scale * scale
    root = math.isqrt(scaled.numerator // scaled.denominator)
    if up and Fraction(root) ** 2 < scaled:
        root += 1
    return Fraction(root, scale)


def sqrt_up(value: Fraction) -> Fraction:
    """A rational r with r >= sqrt(value) and r - sqrt(value) < 2^-96 (value >= 0)."""
    return _sqrt_scaled(Fraction(value), up=True)


def sqrt_down(value: Fraction) -> Fraction:
    """A rational r with r <= sqrt(value) and sqrt(value) - r < 2^-96 (value >= 0)."""
    return _sqrt_scaled(Fraction(value), up=False)


def round_dyadic(value: Fraction, bits: int) -> Fraction:
    """``value`` rounded to the nearest multiple of 2^-bits (error at most 2^-(bits+1))."""
    scaled = Fraction(value) * (1 << bits)
    return Fraction(round(scaled), 1 << bits)


def cos_sin(x: Fraction) -> tuple[Fraction, Fraction, Fraction]:
    """Rational cosine and sine of a rational angle (rad), with a rigorous error bound.

    Returns ``(c, s, e)``: ``c`` and ``s`` are multiples of 2^-TRIG_BITS and
    ``|c - cos x| <= e``, ``|s - sin x| <= e``, ``e = 2^-(TRIG_BITS - 1)``.

    Method: the Taylor series of ``exp(i x)`` summed in fixed point on a 2^-W grid,
    ``W = TRIG_BITS + 2 log2(e^|x|) + 32`` bits, each term truncated toward zero. With
    ``t_k = x^k / k!`` and computed terms ``T_k``, a truncation adds less than one grid step to a
    term's error and multiplication by ``|x| / k`` scales the inherited error, so
    ``|T_k - t_k| <= (k + 2) e^|x|`` grid steps (one more for the floor of ``x`` on the grid);
    the sum over ``K`` terms is off by at most ``(K + 3)^2 e^|x|`` steps, and the omitted tail
    (stopped at the first computed term 0 beyond ``k > 2|x| + 2``, where the terms at least halve)
    by at most twice the last true term, ``2 (K + 2) e^|x|`` steps: ``(K + 4)^2 e^|x| + 4`` in all.
    ``W`` is checked to make that below 2^-(TRIG_BITS + 2); the final rounding to the
    2^-TRIG_BITS grid adds 2^-(TRIG_BITS + 1).
    """
    x = Fraction(x)
    if abs(x) > TRIG_MAX_ARGUMENT:
        raise ValueError(f"angle {float(x):.4g} rad is outside the range of the exact cosine")
    magnitude = math.ceil(abs(x)) + 1
    growth = math.ceil(magnitude * 1.4427) + 1  # log2(e^|x|) rounded up
    width = TRIG_BITS + 2 * growth + 32 + 2 * (magnitude + 8).bit_length()
    one = 1 << width
    X = (x.numerator << width) // x.denominator  # floor: |X - x 2^W| < 1 step
    cos_sum, sin_sum = 0, 0
    term = one  # t_0 = 1
    k = 0
    while True:
        if k % 4 == 0:
            cos_sum += term
        elif k % 4 == 1:
            sin_sum += term
        elif k % 4 == 2:
            cos_sum -= term
        else:
            sin_sum -= term
        k += 1
        nxt = term * X
        term = abs(nxt) // (one * k) * (1 if nxt >= 0 else -1)  # truncation toward zero
        if term == 0 and k > 2 * abs(x) + 2:
            break
    # error analysis above: at most (K + 4)^2 e^|x| + 4 grid steps of 2^-W in all
    steps = (k + 4) ** 2 * (1 << growth) + 4
    if steps.bit_length() > width - TRIG_BITS - 2:
        raise ArithmeticError("cos_sin: working precision too small (internal error)")
    c = round_dyadic(Fraction(cos_sum, one), TRIG_BITS)
    s = round_dyadic(Fraction(sin_sum, one), TRIG_BITS)
    return c, s, Fraction(1, 1 << (TRIG_BITS - 1))
