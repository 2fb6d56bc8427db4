"""Exact numbers in certificate files: parsing without evaluation, writing without loss.

A number in a certificate is a JSON integer, a JSON decimal (taken at its exact decimal value,
never through a float), or a string ``"p/q"`` for a rational that has no short decimal. Parsing
uses :class:`fractions.Fraction` on the text only: no ``eval``, no sympify, no pickle.

Irrational quantities (square roots, pi) are never compared for equality: a certified value ``v``
of ``sqrt(a)`` is checked by ``v >= 0`` and ``v^2 >= a`` exactly (soundness) and
``v^2 <= a (1 + tol)`` (it is the computed number, not an inflated one).

Examples
--------
>>> parse_exact("3/4"), parse_exact(Decimal("0.1")), parse_exact(7)
(Fraction(3, 4), Fraction(1, 10), Fraction(7, 1))
>>> to_json_number(Fraction(1, 3)), to_json_number(Fraction(1, 4)), to_json_number(Fraction(5))
('1/3', 0.25, 5)
>>> sqrt_up(Fraction(2)) ** 2 >= 2
True
"""

from __future__ import annotations

import math
from decimal import Decimal
from fractions import Fraction
from typing import Annotated

from pydantic import BeforeValidator, PlainSerializer

#: pi enclosed between two rationals (35 correct digits): PI_LOW < pi < PI_HIGH
PI_LOW = Fraction("3.14159265358979323846264338327950288")
PI_HIGH = Fraction("3.14159265358979323846264338327950289")
SQRT_BITS = 96
#: largest decimal exponent accepted in a file (beyond it numbers are not physical, cost memory
#: and do not convert to floats for the consistency checks)
MAX_EXPONENT = 300


def parse_exact(value: object) -> Fraction:
    """An exact rational from an int, a Decimal, a decimal or ``p/q`` string, or a Fraction.

    Floats are accepted at their exact binary value (only numbers created in code are floats:
    files are read with decimals). Non-finite values and anything else raise ``ValueError``.
    """
    if isinstance(value, bool):
        raise ValueError("a boolean is not a number")
    if isinstance(value, Fraction):
        return value
    if isinstance(value, int):
        return Fraction(value)
    if isinstance(value, Decimal):
        if not value.is_finite():
            raise ValueError("numbers must be finite")
        if abs(value.adjusted()) > MAX_EXPONENT:
            raise ValueError(f"number out of range (exponent {value.adjusted()})")
        return Fraction(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError("numbers must be finite")
        return Fraction(value)
    if isinstance(value, str):
        text = value.strip()
        if len(text) > 4000 or not text or any(ch not in "0123456789+-./eE" for ch in text):
            raise ValueError(f"not an exact number: {value[:40]!r}")
        mantissa, _, exponent = text.lower().partition("e")
        if exponent and (not exponent.lstrip("+-").isdigit() or abs(int(exponent)) > MAX_EXPONENT):
            raise ValueError(f"number out of range: {value[:40]!r}")
        try:
            return Fraction(text)
        except (ValueError, ZeroDivisionError) as error:
            raise ValueError(f"not an exact number: {value[:40]!r}") from error
    raise ValueError(f"not a number: {type(value).__name__}")


def to_json_number(value: Fraction | int | float) -> int | float | str:
    """The JSON form of an exact value: an int, a float whose decimal is exact, or ``"p/q"``."""
    value = parse_exact(value)
    if value.denominator == 1:
        return int(value.numerator)
    as_float = float(value)
    if math.isfinite(as_float) and Fraction(repr(as_float)) == value:
        return as_float
    return f"{value.numerator}/{value.denominator}"


def decimal_of(value: float) -> Fraction:
    """The exact value a float has once written to JSON: its shortest round-trip decimal."""
    return Fraction(repr(float(value)))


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


Exact = Annotated[
    Fraction,
    BeforeValidator(parse_exact),
    PlainSerializer(to_json_number, return_type=int | float | str),
]
"""A pydantic field type holding an exact rational (see :func:`parse_exact`)."""
