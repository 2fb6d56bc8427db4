"""Exact case splits on the signs of ``s_i = x_1i + (M_i/D_i) x_2i`` and ``f_i``.

Absolute values are removed by writing ``s = sigma a`` and ``f = tau b`` with ``a, b >= 0`` and
``sigma, tau`` in ``{-1, +1}``; the four cases are exhaustive. The bound ``|f_i| <= C_i`` becomes
``C_i = b + c`` with ``c >= 0``. After the substitution ``x_1i = s - (M_i/D_i) x_2i`` the
expressions are rational functions to which :func:`toolkit.symbolic.certificates.nonnegative`
applies.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import sympy as sp

from toolkit.symbolic.error_system import SYM, Symbols

__all__ = ["SignCase", "sign_cases", "A_ABS", "B_ABS", "C_SLACK"]

#: ``|s_i|`` (rad), ``|f_i|`` (pu) and ``C_i - |f_i|`` (pu): nonnegative symbols.
A_ABS = sp.Symbol("a", nonnegative=True)
B_ABS = sp.Symbol("b", nonnegative=True)
C_SLACK = sp.Symbol("c", nonnegative=True)


@dataclass(frozen=True)
class SignCase:
    """One case of the split: ``s = sigma a``, ``f = tau b``, ``C = b + c``."""

    sigma: int
    tau: int
    subs: dict

    @property
    def name(self) -> str:
        """``"s>=0, f>=0"`` etc."""
        return f"s{'>=' if self.sigma > 0 else '<='}0, f{'>=' if self.tau > 0 else '<='}0"

    def apply(self, expr: sp.Expr) -> sp.Expr:
        """Substitute the case into ``expr`` (``g = sign(s)`` must be substituted by caller)."""
        return sp.expand(sp.sympify(expr).subs(self.subs))


def sign_cases(S: Symbols = SYM, with_f: bool = True) -> Iterator[SignCase]:
    """The exhaustive cases ``sigma, tau in {+1, -1}`` (``tau`` fixed to +1 if not ``with_f``)."""
    for sigma in (1, -1):
        for tau in ((1, -1) if with_f else (1,)):
            s = sigma * A_ABS
            subs = {S.x1: s - S.M / S.D * S.x2, S.f: tau * B_ABS, S.C: B_ABS + C_SLACK}
            yield SignCase(sigma, tau, subs)
