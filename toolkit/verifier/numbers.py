"""Exact numbers in certificate files: parsing without evaluation, writing without loss.

Part of the trusted base (:mod:`toolkit.verifier`): standard library and pydantic only.

A number in a certificate is a JSON integer, a JSON decimal (taken at its exact decimal value,
never through a float), or a string ``"p/q"`` (or a decimal string) for a rational that has no
short decimal. Parsing uses :class:`fractions.Fraction` on the text only: no ``eval``, no
sympify, no pickle. Data that come from a case's floats are written at the floats' exact binary
values (:func:`exact_of`), so that a certificate's numbers *are* the case's numbers.

Examples
--------
>>> parse_exact("3/4"), parse_exact(Decimal("0.1")), parse_exact(7)
(Fraction(3, 4), Fraction(1, 10), Fraction(7, 1))
>>> to_json_number(Fraction(1, 3)), to_json_number(Fraction(1, 4)), to_json_number(Fraction(5))
('1/3', 0.25, 5)
>>> exact_of(0.1) == Fraction(3602879701896397, 36028797018963968)
True
"""

from __future__ import annotations

import math
from decimal import Decimal
from fractions import Fraction
from typing import Annotated

from pydantic_core import core_schema

#: largest decimal exponent accepted in a file (beyond it numbers are not physical, cost memory
#: and do not convert to floats for the consistency checks)
MAX_EXPONENT = 300
#: longest number accepted in a file, as a JSON number or a string (characters)
MAX_NUMBER_CHARS = 2000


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
        if len(text) > MAX_NUMBER_CHARS or not text \
                or any(ch not in "0123456789+-./eE" for ch in text):
            raise ValueError(f"not an exact number: {value[:40]!r}")
        _, _, exponent = text.lower().partition("e")
        if exponent and (not exponent.lstrip("+-").isdigit() or len(exponent) > 6
                         or abs(int(exponent)) > MAX_EXPONENT):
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
    """The shortest decimal that rounds to a float (for options a user typed, e.g. 0.001)."""
    if not math.isfinite(float(value)):
        raise ValueError("numbers must be finite")
    return Fraction(repr(float(value)))


def exact_of(value: float) -> Fraction:
    """A float's exact binary value (for data computed from a case)."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError("numbers must be finite")
    return Fraction(value)


class _ExactSchema:
    """The pydantic core schema of :data:`Exact`, built once and shared by every field.

    (``PlainValidator``/``PlainSerializer`` annotations would inspect their functions again for
    every field, which made building the certificate schema cost 0.1 s of each ``grac verify``.)
    """

    _core = core_schema.no_info_plain_validator_function(
        parse_exact,
        serialization=core_schema.plain_serializer_function_ser_schema(
            to_json_number, when_used="always"),
    )
    _json = {"anyOf": [{"type": "integer"}, {"type": "number"},
                       {"type": "string", "pattern": r"^[-+]?[0-9.eE+-]+(/[0-9]+)?$"}],
             "description": "an exact rational: a JSON integer, an exact decimal, or 'p/q'"}

    @classmethod
    def __get_pydantic_core_schema__(cls, source: object, handler: object
                                     ) -> core_schema.CoreSchema:
        return cls._core

    @classmethod
    def __get_pydantic_json_schema__(cls, schema: object, handler: object) -> dict:
        return dict(cls._json)


Exact = Annotated[Fraction, _ExactSchema]
"""A pydantic field type holding an exact rational (see :func:`parse_exact`)."""
