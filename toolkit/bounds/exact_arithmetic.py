"""Exact rational arithmetic for certificates: no solver, no floating point in the decision.

Every float is a dyadic rational ``p / 2^e``, so a matrix assembled from float data and dyadic
multipliers is, after multiplication by one power of two, a matrix of Python integers. Positive
definiteness of a symmetric integer matrix is decided exactly by fraction-free (Bareiss)
elimination: its pivots are the leading principal minors, and by Sylvester's criterion the
matrix is positive definite exactly when every one of them is positive.

The certified statements are about the float data as given (each float taken at its exact
binary value), not about the real numbers the floats approximate.

Examples
--------
>>> is_positive_definite([[2, -1], [-1, 2]])
True
>>> is_positive_definite([[1, 2], [2, 1]])
False
>>> dyadic(0.1, bits=4)
Fraction(1, 8)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from fractions import Fraction

import numpy as np

# one Bareiss elimination for both sides: the solver's pre-check uses the trusted base's
from toolkit.verifier.exact import leading_minors

__all__ = [
    "dyadic",
    "dyadic_down",
    "round_up",
    "round_down",
    "leading_minors",
    "is_positive_definite",
    "integer_matrix",
    "exact_quadratic_form_matrix",
    "DyadicArray",
    "dyadic_array",
]

Rational = int | Fraction


def dyadic(value: float, bits: int = 40) -> Fraction:
    """``value`` rounded to the nearest multiple of ``2^-bits`` (an exact dyadic rational)."""
    if not math.isfinite(value):
        raise ValueError("cannot round a non-finite value to a rational")
    return Fraction(round(Fraction(value) * (1 << bits)), 1 << bits)


def dyadic_down(value: float, bits: int = 40) -> Fraction:
    """The largest multiple of ``2^-bits`` that is ``<= value``."""
    if not math.isfinite(value):
        raise ValueError("cannot round a non-finite value to a rational")
    return Fraction(math.floor(Fraction(value) * (1 << bits)), 1 << bits)


def round_up(value: Rational) -> float:
    """The smallest float ``>= value`` (exact comparison)."""
    f = float(value)
    if Fraction(f) < value:
        f = math.nextafter(f, math.inf)
    return f


def round_down(value: Rational) -> float:
    """The largest float ``<= value`` (exact comparison)."""
    f = float(value)
    if Fraction(f) > value:
        f = math.nextafter(f, -math.inf)
    return f


def is_positive_definite(matrix: Sequence[Sequence[Rational]]) -> bool:
    """Exact Sylvester test of a symmetric rational matrix (int or Fraction entries).

    The matrix is scaled by the least common denominator of its entries and the leading minors
    of the integer matrix are computed by :func:`leading_minors`.
    """
    rows = [list(row) for row in matrix]
    n = len(rows)
    if any(len(row) != n for row in rows):
        raise ValueError("the matrix must be square")
    for i in range(n):
        for j in range(i):
            if Fraction(rows[i][j]) != Fraction(rows[j][i]):
                raise ValueError("the matrix must be symmetric")
    return _positive_definite_scaled(integer_matrix(rows))


def _positive_definite_scaled(a: list[list[int]]) -> bool:
    minors = leading_minors(a)
    return len(minors) == len(a) and all(m > 0 for m in minors)


def integer_matrix(rows: Iterable[Iterable[Rational]]) -> list[list[int]]:
    """The matrix times the least common denominator of its entries, as Python integers."""
    fr = [[Fraction(v) for v in row] for row in rows]
    lcm = 1
    for row in fr:
        for v in row:
            lcm = math.lcm(lcm, v.denominator)
    return [[int(v * lcm) for v in row] for row in fr]


def exact_quadratic_form_matrix(terms: Iterable[tuple[Rational, np.ndarray]],
                                size: int) -> list[list[Fraction]]:
    """``sum_k w_k A_k`` exactly, for rational weights ``w_k`` and float matrices ``A_k``.

    Each float entry is converted with :class:`fractions.Fraction` (its exact binary value).
    Zero entries are skipped, so sparse ``A_k`` cost little.
    """
    out = [[Fraction(0)] * size for _ in range(size)]
    for weight, matrix in terms:
        w = Fraction(weight)
        if w == 0:
            continue
        rows, cols = np.nonzero(matrix)
        for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
            out[r][c] += w * Fraction(float(matrix[r, c]))
    return out


class DyadicArray:
    """A float array as exact integers over one power of two: ``values = ints / 2^exponent``.

    Every finite float is ``p / 2^e``; with the largest ``e`` as the common exponent the
    conversion is exact. Only the nonzero entries are kept (``index`` tuples and ``ints``).

    Attributes
    ----------
    shape : tuple of int
        Shape of the array.
    exponent : int
        The common exponent.
    entries : list of (tuple of int, int)
        ``(index, integer)`` of every nonzero entry.
    """

    def __init__(self, values: np.ndarray) -> None:
        values = np.asarray(values, dtype=float)
        if not np.all(np.isfinite(values)):
            raise ValueError("cannot convert non-finite floats exactly")
        self.shape = values.shape
        index = np.argwhere(values != 0)
        ratios = [float(values[tuple(ix)]).as_integer_ratio() for ix in index]
        self.exponent = max((d.bit_length() - 1 for _, d in ratios), default=0)
        self.entries = [
            (tuple(int(v) for v in ix), n << (self.exponent - (d.bit_length() - 1)))
            for ix, (n, d) in zip(index, ratios, strict=True)
        ]

    def rescaled(self, exponent: int) -> list[tuple[tuple[int, ...], int]]:
        """The entries as integers over ``2^exponent`` (``exponent >= self.exponent``)."""
        shift = exponent - self.exponent
        if shift < 0:
            raise ValueError("can only rescale to a larger exponent")
        return [(ix, v << shift) for ix, v in self.entries]


def dyadic_array(values: np.ndarray) -> DyadicArray:
    """:class:`DyadicArray` of a float array (exact)."""
    return DyadicArray(values)
