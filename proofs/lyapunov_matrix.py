"""Result: the Lyapunov matrix P_i of the proof of Theorem 1.

Claims:

1. ``P_i`` is positive definite under condition (i) ``k_1i > 0, k_2i > 0`` (leading minors).
2. The exact condition: for ``M_i, D_i > 0``, ``P_i > 0`` iff ``M_i k_1i + D_i k_2i > 0``.
3. ``A_i^T P_i + P_i A_i = diag(-2 k_1i, -2 k_2i M_i / D_i)``.
4. ``x_i^T P_i B_i = x_1i + (M_i / D_i) x_2i``.
"""

from __future__ import annotations

import sympy as sp

from toolkit.symbolic import certificates as cert
from toolkit.symbolic.error_system import SYM, lyapunov_matrix, matrices, switching_variable
from toolkit.symbolic.obligation import Counterexample, Obligation, Proof, Result, signs

S = SYM


def lyapunov_matrix_claims() -> Result:
    """Positive definiteness of P_i (exact), A^T P + P A and x^T P B in closed form."""
    p = Proof("lyapunov-matrix", "proof of Theorem 1 (P_i), eqn 17",
              r"$P_i > 0$ under (i); $\frac12 x_i^T(A_i^TP_i+P_iA_i)x_i = -k_{1i}x_{1i}^2 - "
              r"k_{2i}\frac{M_i}{D_i}x_{2i}^2$; $x_i^TP_iB_i = x_{1i} + \frac{M_i}{D_i}x_{2i}$",
              hypotheses=signs(positive=(S.M, S.D)) + (S.k1 > 0, S.k2 > 0))
    M, D, k1, k2 = S.M, S.D, S.k1, S.k2
    P = lyapunov_matrix(S)
    A, B = matrices(S)
    kp1, kp2 = sp.symbols("k_1i k_2i", positive=True)
    Pp = P.subs({k1: kp1, k2: kp2})
    c = cert.positive_definite(Pp, pos=[M, D, kp1, kp2])
    p.printed("$P_i$ is positive definite when $k_{1i}, k_{2i} > 0$ (Sylvester)", c, c.evidence)
    minors = cert.leading_minors(P)
    p.finding("Leading minors: $" + ",\\ ".join(sp.latex(m) for m in minors) + "$.")
    r = sp.Symbol("r", positive=True)  # r = M k1 + D k2
    sub = {k2: (r - M * k1) / D}
    c = cert.positive_definite(P.subs(sub).applyfunc(sp.simplify), pos=[M, D, r])
    p.note("Sufficiency: $M_ik_{1i} + D_ik_{2i} = r > 0$ gives positive leading minors "
           "(for any sign of $k_{1i}$)", c, c.evidence)
    c = cert.identity(minors[1], M**2 * (M * k1 + D * k2) / D**2)
    p.note("Necessity: $\\det P_i = M_i^2 (M_i k_{1i} + D_i k_{2i}) / D_i^2$, so "
           "$P_i > 0 \\Rightarrow M_ik_{1i} + D_ik_{2i} > 0$", c, c.evidence)
    p.finding("Exact condition (for $M_i, D_i > 0$): $P_i > 0 \\iff M_i k_{1i} + D_i k_{2i} > 0$;"
              " condition (i) is sufficient, not necessary.")
    c = cert.identity(A.T * P + P * A, sp.diag(-2 * k1, -2 * k2 * M / D))
    p.printed("$A_i^T P_i + P_i A_i = \\mathrm{diag}(-2k_{1i}, -2k_{2i}M_i/D_i)$", c, c.evidence)
    x = sp.Matrix([S.x1, S.x2])
    c = cert.identity((x.T * P * B)[0, 0], switching_variable(S))
    p.printed("$x_i^T P_i B_i = x_{1i} + (M_i/D_i) x_{2i}$", c, c.evidence)
    p.finding("The proof says 'substituting the right-hand side of eqn. 3 for $\\dot x_i$'; "
              "it is eqn 9 that is substituted.")
    # a check that the condition is sharp: a gain pair violating it gives det P <= 0
    values = {M: sp.Integer(1), D: sp.Integer(1), k1: sp.Integer(-2), k2: sp.Integer(1)}
    cx = Counterexample("$k_{1i} = -2 < 0$, $k_{2i} = 1$, $M_i = D_i = 1$: "
                        "$M_ik_{1i}+D_ik_{2i} < 0$ and $\\det P_i < 0$",
                        minors[1], values, "<0")
    p.note("Sharpness: the determinant is negative when the exact condition fails",
           cx.verify(), f"det = {cx.exact_value()}")
    return p.result()


OBLIGATIONS = [Obligation("lyapunov-matrix", lyapunov_matrix_claims)]

if __name__ == "__main__":
    from proofs._common import main

    raise SystemExit(main(OBLIGATIONS))
