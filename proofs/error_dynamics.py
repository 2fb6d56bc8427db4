"""Result: the closed-loop error dynamics of one machine (eqns 3-10, eqn 9).

Claims, in order:

1. The control (6) and its second form (7) agree: ``P_m = P_m^d - u``.
2. Each line of the printed derivation of ``dx_2i/dt`` equals the previous one (after the
   substitutions of eqns 4-5, the equilibrium and eqn 10); the first failing line is reported.
3. ``dx_1i/dt = x_2i``.
4. ``dx_2i/dt`` as printed in eqn 9 (``+B_i f_i`` with ``f_i = P_gi^r - P_gi``) equals the
   derived one; if not, an exact counterexample (gains of Theorem 1 (i)) shows the difference
   and the corrected eqn 9 is stated and proved.

Hypotheses of the printed statement: ``M_i, D_i > 0`` and Theorem 1 (i) ``k_1i, k_2i > 0``.
"""

from __future__ import annotations

import sympy as sp

from toolkit.symbolic import certificates as cert
from toolkit.symbolic.error_system import (
    SYM,
    control_mechanical_power,
    derived_error_rhs,
    matrices,
    printed_error_rhs,
)
from toolkit.symbolic.obligation import Counterexample, Obligation, Proof, Result, signs

S = SYM
ONE = sp.Integer(1)
#: the printed statement's hypotheses: M_i, D_i > 0 and Theorem 1 (i)
HYPOTHESES = signs(positive=(S.M, S.D)) + (S.k1 > 0, S.k2 > 0)


def _to_error_coordinates(expr: sp.Expr) -> sp.Expr:
    """Plant quantities -> error coordinates, equilibrium and definitions (independent of eqn 9)."""
    Pm = control_mechanical_power(S.x1, S.x2, S.C_hat, S.g, S.dP_hat, S.Pm_d, S.k1, S.k2)
    omega_r = 0
    expr = expr.subs(sp.Symbol("omega_i^r", real=True), omega_r)
    expr = expr.subs({S.Pm: Pm, S.omega: -S.x2, S.delta: S.delta_d - S.x1})
    expr = expr.subs({S.Pg: S.Pg_r - S.f, S.Pm_d: S.Pm_r - S.dP, S.dP_hat: S.psi + S.dP})
    return sp.expand(expr.subs(S.Pm_r, S.Pg_r))


def error_dynamics() -> Result:
    """Derive eqn 9 from (3), (5), (7), (10) and compare it term by term with the print."""
    p = Proof(
        "error-dynamics", "eqns 3-10",
        r"$\dot x_i = A_i x_i + B_i f_i(x) - B_i \hat C_i g_i - B_i \psi_i$ with "
        r"$f_i = P_{gi}^r - P_{gi}$ (eqn 9)",
        hypotheses=HYPOTHESES,
    )
    M, D, k1, k2, x1, x2 = S.M, S.D, S.k1, S.k2, S.x1, S.x2
    u = -k1 * x1 - k2 * x2 - S.C_hat * S.g - S.dP_hat  # eqn 6, per-machine gains
    c = cert.identity(control_mechanical_power(x1, x2, S.C_hat, S.g, S.dP_hat, S.Pm_d, k1, k2),
                      S.Pm_d - u)
    p.printed("Eqn 7 is eqn 6 solved for $P_{mi}$: $P_{mi} = P_{mi}^d - u_i$", c, c.evidence)
    p.finding("Eqn 6 prints $k_1, k_2$ without machine index; eqn 9 and Theorem 1 use "
              "$k_{1i}, k_{2i}$. The derivation is done with per-machine gains.")

    w_r = sp.Symbol("omega_i^r", real=True)
    Pm, Pg, Pm_r, Pg_r, Pm_d, om = S.Pm, S.Pg, S.Pm_r, S.Pg_r, S.Pm_d, S.omega
    dP = Pm_r - Pm_d
    f = Pg_r - Pg
    lines = [
        -(Pm - Pg - D * om) / M,
        -(Pm - Pg - D * om) / M + (Pm_r - Pg_r - D * w_r) / M,
        ((Pm_r - Pm) - (Pg_r - Pg) - D * (w_r - om)) / M,
        ((Pm_d - Pm) + (Pm_r - Pm_d) - (Pg_r - Pg) - D * (w_r - om)) / M,
        (-k1 * x1 - k2 * x2 - S.C_hat * S.g - S.dP_hat + dP - (Pg_r - Pg) - D * x2) / M,
        (-k1 * x1 - (k2 + D) * x2 + f - S.C_hat * S.g + dP - S.dP_hat) / M,
    ]
    lines = [_to_error_coordinates(e) for e in lines]
    derived = derived_error_rhs(S)
    first_bad = None
    c = cert.identity(lines[0], derived[1])
    p.note("First line: $-\\dot\\omega_i$ from eqn 3 with eqn 7", c, c.evidence)
    for k in range(1, len(lines)):
        c = cert.identity(lines[k], lines[k - 1])
        p.printed(f"Line {k + 1} of the printed derivation of $\\dot x_{{2i}}$ equals line {k}",
                  c, c.evidence)
        if not c and first_bad is None:
            first_bad = k + 1
    printed = printed_error_rhs(S)
    c1 = cert.identity(printed[0], derived[0])
    p.printed("$\\dot x_{1i} = x_{2i}$ (since $\\dot\\delta_i^d = 0$)", c1, c1.evidence)
    c2 = cert.identity(printed[1], derived[1])
    p.printed("$\\dot x_{2i}$ of eqn 9 equals the derived one", c2, c2.evidence)
    if not c2:
        values = {S.x1: 0 * ONE, S.x2: 0 * ONE, S.f: ONE, S.g: 0 * ONE, S.C_hat: 0 * ONE,
                  S.psi: 0 * ONE, S.k1: ONE, S.k2: ONE, S.M: ONE, S.D: ONE}
        p.refute(Counterexample(
            "$x_i = 0$, $f_i = 1$, $g_i = \\hat C_i = \\psi_i = 0$, "
            "$M_i = D_i = k_{1i} = k_{2i} = 1$: $\\dot x_{2i}$ of eqn 9 minus the derived one "
            "is $2f_i/M_i = 2 \\ne 0$", printed[1] - derived[1], values, "!=0"))
        A, B = matrices(S)
        x = sp.Matrix([x1, x2])
        candidate = A * x - B * S.f - B * S.C_hat * S.g - B * S.psi
        c3 = cert.identity(candidate, derived)
        p.corrected("$\\dot x_i = A_i x_i - B_i f_i - B_i \\hat C_i g_i - B_i \\psi_i$ "
                    "with $f_i = P_{gi}^r - P_{gi}$", c3, c3.evidence)
        p.finding(f"The sign of $f_i$ is lost between lines {first_bad - 1} and {first_bad}: "
                  "$-(P_{gi}^r - P_{gi})$ becomes $+f_i$. The proofs only use $|f_i| \\le C_i$, "
                  "so the stability argument is unaffected; below, the derived sign is used.")
        p.correct(r"$\dot x_i = A_i x_i - B_i f_i(x) - B_i \hat C_i g_i - B_i \psi_i$ with "
                  r"$f_i = P_{gi}^r - P_{gi}$ (equivalently $+B_i f_i$ with "
                  r"$f_i = P_{gi} - P_{gi}^r$), gains $k_{1i}, k_{2i}$ per machine")
    return p.result()


OBLIGATIONS = [Obligation("error-dynamics", error_dynamics)]

if __name__ == "__main__":
    from proofs._common import main

    raise SystemExit(main(OBLIGATIONS))
