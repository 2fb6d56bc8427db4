"""Exact certificate checkers: identities, sums of nonnegative terms, case splits, PD matrices.

Every checker returns a :class:`Certificate` (a boolean plus readable evidence); none samples.

- :func:`identity`: ``lhs - rhs`` simplifies to exactly zero.
- :func:`nonnegative`: after clearing a denominator that is itself certified positive, the
  numerator expands to a polynomial every monomial of which is nonnegative under the stated sign
  assumptions (a nonnegative coefficient times nonnegative variables, with variables of unknown
  sign only to even powers). This is a sum-of-nonnegative-terms certificate.
- :func:`case_split`: a claim checked exactly in each case of an exhaustive split.
- :func:`positive_definite`: the leading principal minors of a symmetric matrix, factored, each
  certified positive.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import sympy as sp

__all__ = [
    "Certificate",
    "identity",
    "nonnegative",
    "positive",
    "case_split",
    "leading_minors",
    "positive_definite",
    "decomposition",
]


@dataclass(frozen=True)
class Certificate:
    """Outcome of an exact check.

    Parameters
    ----------
    holds : bool
        Whether the check succeeded.
    evidence : str
        Human-readable evidence (the simplified difference, the nonnegative terms, ...).
    """

    holds: bool
    evidence: str

    def __bool__(self) -> bool:
        return self.holds


def identity(lhs: sp.Expr | sp.MatrixBase, rhs: sp.Expr | sp.MatrixBase) -> Certificate:
    """Check ``lhs == rhs`` identically: ``simplify(lhs - rhs)`` must be exactly zero.

    Parameters
    ----------
    lhs, rhs : sympy expression or matrix
        The two sides.

    Returns
    -------
    Certificate
        Evidence is the simplified difference.

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> bool(identity((x + 1) ** 2, x**2 + 2 * x + 1))
    True
    """
    diff = sp.simplify(sp.expand(sp.sympify(lhs) - sp.sympify(rhs)))
    if isinstance(diff, sp.MatrixBase):
        diff = diff.applyfunc(sp.simplify)
        zero = all(e == 0 for e in diff)
        if zero:
            return Certificate(True, "difference = 0")
    else:
        zero = diff == 0
    shown = list(diff) if isinstance(diff, sp.MatrixBase) else diff
    return Certificate(bool(zero), f"difference = {sp.sstr(shown)}")


def _sign_of_factor(factor: sp.Expr, nonneg: set[sp.Symbol], pos: set[sp.Symbol]) -> bool:
    """True when ``factor`` (a power of a symbol or a number) is certified nonnegative."""
    base, exp = factor.as_base_exp()
    if base.is_number:
        return bool(sp.sympify(factor) >= 0)
    if base in nonneg or base in pos:
        return True
    return bool(exp.is_integer and exp.is_even)


def _monomials_nonneg(poly_expr: sp.Expr, nonneg: set[sp.Symbol],
                      pos: set[sp.Symbol]) -> tuple[bool, list[sp.Expr]]:
    terms = sp.Add.make_args(sp.expand(poly_expr))
    bad = []
    for term in terms:
        if term == 0:
            continue
        coeff, factors = term.as_coeff_mul()
        if coeff < 0 or not all(_sign_of_factor(f, nonneg, pos) for f in factors):
            bad.append(term)
    return (not bad, bad)


def nonnegative(expr: sp.Expr, nonneg: Iterable[sp.Symbol] = (),
                pos: Iterable[sp.Symbol] = ()) -> Certificate:
    """Certify ``expr >= 0`` as a sum of terms each nonnegative under the sign assumptions.

    Parameters
    ----------
    expr : sympy expression
        A rational function of the symbols.
    nonneg : iterable of Symbol
        Symbols assumed ``>= 0``.
    pos : iterable of Symbol
        Symbols assumed ``> 0`` (may appear in denominators).

    Returns
    -------
    Certificate
        ``holds`` when the numerator (over a denominator certified positive) expands to a sum of
        nonnegative monomials; the evidence lists the terms, or the offending ones.

    Examples
    --------
    >>> a, x = sp.symbols("a x")
    >>> bool(nonnegative(a * x**2 + 3, nonneg=[a]))
    True
    >>> bool(nonnegative(a * x, nonneg=[a]))
    False
    """
    nonneg, pos = set(nonneg), set(pos)
    num, den = sp.fraction(sp.together(sp.sympify(expr)))
    num, den = sp.expand(num), sp.expand(den)
    den_ok, _ = _monomials_nonneg(den, nonneg, pos)
    # the denominator must be positive: nonnegative monomials, at least one of which is a
    # positive number times strictly positive symbols
    den_pos = den_ok and any(
        t.as_coeff_mul()[0] > 0
        and all((f.as_base_exp()[0] in pos) or f.is_number for f in t.as_coeff_mul()[1])
        for t in sp.Add.make_args(den)
    )
    if not den_pos:
        return Certificate(False, f"denominator not certified positive: {sp.sstr(den)}")
    ok, bad = _monomials_nonneg(num, nonneg, pos)
    if ok:
        n_terms = len([t for t in sp.Add.make_args(num) if t != 0])
        return Certificate(True, f"{n_terms} nonnegative terms: {sp.sstr(num)}"
                           + ("" if den == 1 else f" over {sp.sstr(den)} > 0"))
    return Certificate(False, "terms not certified nonnegative: "
                       + ", ".join(sp.sstr(b) for b in bad[:6]))


def positive(expr: sp.Expr, nonneg: Iterable[sp.Symbol] = (),
             pos: Iterable[sp.Symbol] = ()) -> Certificate:
    """Certify ``expr > 0``: a sum of nonnegative terms at least one of which is a positive
    number or a product of symbols assumed strictly positive.

    Parameters
    ----------
    expr : sympy expression
        A rational function of the symbols.
    nonneg, pos : iterable of Symbol
        Symbols assumed ``>= 0`` and ``> 0``.
    """
    pos = set(pos)
    cert = nonnegative(expr, nonneg, pos)
    if not cert:
        return cert
    num, _ = sp.fraction(sp.together(sp.sympify(expr)))
    strict = any(
        t.as_coeff_mul()[0] > 0 and all(f.as_base_exp()[0] in pos or f.is_number
                                        for f in t.as_coeff_mul()[1])
        for t in sp.Add.make_args(sp.expand(num))
    )
    return Certificate(strict, cert.evidence + ("" if strict else " (no strictly positive term)"))


def case_split(cases: Sequence[tuple[str, Callable[[], Certificate]]]) -> Certificate:
    """Check a claim in each case of an exhaustive split.

    Parameters
    ----------
    cases : sequence of (name, check)
        The caller states why the cases are exhaustive; each check must hold.
    """
    parts = []
    ok = True
    for name, check in cases:
        cert = check()
        ok = ok and cert.holds
        parts.append(f"{name}: {'ok' if cert.holds else 'FAILS'} ({cert.evidence})")
    return Certificate(ok, "; ".join(parts))


def leading_minors(matrix: sp.MatrixBase) -> list[sp.Expr]:
    """The leading principal minors of a square matrix, each factored."""
    n = matrix.shape[0]
    return [sp.factor(sp.simplify(matrix[:k, :k].det())) for k in range(1, n + 1)]


def positive_definite(matrix: sp.MatrixBase, nonneg: Iterable[sp.Symbol] = (),
                      pos: Iterable[sp.Symbol] = ()) -> Certificate:
    """Certify a symmetric matrix positive definite by Sylvester's criterion.

    Every leading principal minor, factored, must be certified positive by :func:`positive`.

    Parameters
    ----------
    matrix : sympy Matrix
        Symmetric matrix.
    nonneg, pos : iterable of Symbol
        Sign assumptions on the symbols.
    """
    if not identity(matrix, matrix.T):
        return Certificate(False, "matrix is not symmetric")
    minors = leading_minors(matrix)
    certs = [positive(m, nonneg, pos) for m in minors]
    ok = all(certs)
    return Certificate(ok, "leading minors " + ", ".join(
        f"{sp.sstr(m)} ({'> 0' if c else 'not certified'})"
        for m, c in zip(minors, certs, strict=True)))


def decomposition(expr: sp.Expr, terms: Sequence[tuple[sp.Expr, Sequence[sp.Expr]]],
                  hypotheses: Sequence[sp.Expr]) -> Certificate:
    """Certify ``expr >= 0`` as ``sum_k c_k prod_m h_km`` with every ``c_k >= 0`` a number and
    every factor ``h_km`` one of the stated ``hypotheses`` (each assumed ``>= 0``) or a square.

    Parameters
    ----------
    expr : sympy expression
        The expression claimed nonnegative.
    terms : sequence of (coefficient, factors)
        The proposed decomposition.
    hypotheses : sequence of expr
        Expressions assumed nonnegative (e.g. ``E_max - E``).

    Returns
    -------
    Certificate
        Holds when the decomposition is identical to ``expr`` and every factor is admissible.
    """
    hyp = [sp.expand(h) for h in hypotheses]
    total = sp.Integer(0)
    for coeff, factors in terms:
        if not (sp.sympify(coeff).is_number and sp.sympify(coeff) >= 0):
            return Certificate(False, f"coefficient {coeff} is not a nonnegative number")
        for fac in factors:
            base, exp = sp.sympify(fac).as_base_exp()
            square = exp.is_integer and exp.is_even
            if not square and sp.expand(fac) not in hyp:
                return Certificate(False, f"factor {sp.sstr(fac)} is not a hypothesis")
        total += coeff * sp.Mul(*factors)
    same = identity(expr, total)
    return Certificate(same.holds, f"{sp.sstr(expr)} = " + " + ".join(
        f"{sp.sstr(c)}*" + "*".join(f"({sp.sstr(f)})" for f in fs) for c, fs in terms)
        + ("" if same.holds else f" FAILS: {same.evidence}"))
