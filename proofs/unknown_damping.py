"""Result: unknown damping, eqns 27-29.

Claims:

1. The error system with plant damping ``D_i + d_i`` (control and ``P_i`` nominal) is eqn 9 plus
   ``-B_i d_i x_2i``; the printed eqn 28 has ``+B_i d_i x_2i``.
2. With the derived sign, ``dV_i/dt <= -x^T Q'_i x`` with exactly the printed ``Q'_i`` of
   eqn 29 (so eqn 29 is consistent with the derivation, not with the printed eqn 28).
3. ``x^T Q'_i x > 0`` for ``x != 0`` iff ``k_1i > 0`` and ``4 M_i k_1i (k_2i + d_i) > D_i d_i^2``
   (symmetric part, leading minors); the paper's ``k_1i > 0, k_2i > |d_i|`` is not sufficient:
   exact counterexample. The condition on an interval of ``d_i`` reduces to its end points.
"""

from __future__ import annotations

import sympy as sp

from toolkit.symbolic import certificates as cert
from toolkit.symbolic.damping import damping_condition_expr
from toolkit.symbolic.error_system import (
    SYM,
    derived_error_rhs,
    lyapunov_derivative,
    matrices,
    quadratic_form,
    switching_variable,
)
from toolkit.symbolic.obligation import Counterexample, Obligation, Proof, Result

S = SYM
ONE = sp.Integer(1)
QP = sp.Matrix([[S.k1, S.d], [0, (S.k2 + S.d) * S.M / S.D]])


def damping_error_system() -> Result:
    """Eqn 28 against the derivation, and eqn 29 against dV/dt."""
    p = Proof("damping-error-system", "eqns 27-29",
              r"$\dot x_i = A_ix_i + B_if_i - B_i\hat C_ig_i - B_i\psi_i + B_id_ix_{2i}$ (28) and "
              r"$\dot V_i \le -x_i^TQ'_ix_i$, $Q'_i = \begin{bmatrix}k_{1i} & d_i\\ 0 & "
              r"(k_{2i}+d_i)M_i/D_i\end{bmatrix}$ (29)")
    derived = derived_error_rhs(S, damping_deviation=S.d)
    nominal = derived_error_rhs(S)
    _, B = matrices(S)
    c = cert.identity(derived, nominal + B * S.d * S.x2)
    p.printed("Eqn 28: the damping deviation enters as $+B_id_ix_{2i}$", c, c.evidence)
    c = cert.identity(derived, nominal - B * S.d * S.x2)
    p.corrected("Derived: it enters as $-B_id_ix_{2i}$ (the plant loses $d_i\\omega_i$, "
                "$\\omega_i = -x_{2i}$)", c, c.evidence)
    s = switching_variable(S)
    Q = sp.diag(S.k1, S.k2 * S.M / S.D)
    extra = lyapunov_derivative(derived, 0, 0, S) - lyapunov_derivative(nominal, 0, 0, S)
    c = cert.identity(-quadratic_form(Q, S) + extra, -quadratic_form(QP, S))
    p.corrected("With the derived sign: $-x^TQ_ix + x^TP_i(-B_id_ix_{2i}) = -x^TQ'_ix$ with "
                "the printed $Q'_i$", c, c.evidence)
    printed_extra = sp.expand(-S.d * S.x2 * s) * -1
    c = cert.identity(-quadratic_form(Q, S) + printed_extra, -quadratic_form(QP, S))
    p.note("With the printed $+B_id_ix_{2i}$ one would get a different $Q'_i$ "
           "($-d_i$ off the diagonal, $k_{2i} - d_i$): eqns 28 and 29 are inconsistent",
           not c.holds, c.evidence)
    p.finding("The bound then reads $\\dot V_i \\le -x_i^TQ'_ix_i$ (sign control) or "
              "$\\le -x_i^TQ'_ix_i + \\varepsilon_iC_{i\\max}e^{-\\beta t}$ (smoothed control): "
              "the adaptive-law cancellations are unchanged, since the extra term is "
              "$-d_ix_{2i}s_i$.")
    p.correct(r"$\dot x_i = A_ix_i - B_if_i - B_i\hat C_ig_i - B_i\psi_i - B_id_ix_{2i}$ "
              r"(with $f_i = P_{gi}^r - P_{gi}$); eqn 29 is right for this system")
    return p.result()


def damping_condition() -> Result:
    """The condition under which x^T Q' x > 0."""
    p = Proof("damping-condition", "eqn 29 and the condition after it",
              r"$k_{1i} > 0$ and $k_{2i} > |d_i|$ make $Q'_i$ positive definite "
              r"($x^TQ'_ix > 0$ for $x \ne 0$)")
    k1, k2, d, M, D = S.k1, S.k2, S.d, S.M, S.D
    sym = (QP + QP.T) / 2
    minors = cert.leading_minors(sym)
    margin = 4 * M * k1 * (k2 + d) - D * d**2
    c = cert.identity(minors[1], margin / (4 * D))
    p.corrected("Symmetric part $\\frac12(Q'_i + Q_i'^T)$: leading minors $k_{1i}$ and "
                "$\\frac{4M_ik_{1i}(k_{2i}+d_i) - D_id_i^2}{4D_i}$", c, c.evidence)
    r = sp.Symbol("r", positive=True)
    kp = sp.Symbol("k_1i", positive=True)
    c = cert.positive_definite(sym.subs(k1, kp).subs(k2, (r + D * d**2) / (4 * M * kp) - d)
                               .applyfunc(sp.simplify), pos=[kp, r, M, D])
    p.corrected("Sufficiency (Sylvester): $k_{1i} > 0$ and margin $r > 0$ give a positive "
                "definite symmetric part", c, c.evidence)
    p.note("Necessity: positive definiteness requires both leading minors positive "
           "(Sylvester), i.e. the same two inequalities", cert.identity(minors[0], k1).holds)
    values = {k1: ONE / 100, k2: 2 * ONE, d: ONE, M: ONE, D: ONE,
              S.x1: ONE, S.x2: -ONE / 6}
    form = quadratic_form(QP, S)
    ok = p.refute(Counterexample(
        "$k_{1i} = 1/100 > 0$, $k_{2i} = 2 > |d_i| = 1$, $M_i = D_i = 1$, $x = (1, -1/6)$: "
        "$x^TQ'_ix = -11/150 < 0$", form, values, "<=0"))
    p.printed("$k_{1i} > 0, k_{2i} > |d_i| \\Rightarrow x^TQ'_ix > 0$", not ok,
              "see counterexample")
    c = cert.identity(sp.diff(margin, d, 2), -2 * D)
    p.corrected("The margin is concave in $d_i$ ($\\partial^2/\\partial d_i^2 = -2D_i < 0$)",
                c, c.evidence)
    lo, hi = sp.symbols("d_lo d_hi", real=True)
    t = sp.Symbol("t", nonnegative=True)
    mlo, mhi, md = (margin.subs(d, z) for z in (lo, hi, d))
    interp = ((hi - d) * mlo + (d - lo) * mhi) / (hi - lo)
    c = cert.identity(md - interp, D * (d - lo) * (hi - d))
    p.corrected("On $[d_{lo}, d_{hi}]$: margin$(d) - $ chord $= D_i(d - d_{lo})(d_{hi} - d) "
                "\\ge 0$, so the condition for all $d$ in the interval is the condition at both "
                "end points (with $k_{2i} + d_{lo} > 0$)", c, c.evidence)
    del t
    cond = damping_condition_expr(k1, k2, d, M, D)
    p.note("Exposed as toolkit.symbolic.damping.damping_condition; the counterexample fails "
           "it", not bool(cond.subs(values)))
    p.correct(r"$x^TQ'_ix > 0\ \forall x \ne 0 \iff k_{1i} > 0$ and "
              r"$4M_ik_{1i}(k_{2i} + d_i) > D_id_i^2$ (which implies $k_{2i} + d_i > 0$ when "
              r"$d_i \ne 0$; for $d_i = 0$ it is $k_{2i} > 0$); i.e. "
              r"$k_{2i} > \frac{D_id_i^2}{4M_ik_{1i}} - d_i$. For $d_i \in [d_{lo}, d_{hi}]$: "
              r"the condition at both end points.")
    return p.result()


OBLIGATIONS = [
    Obligation("damping-error-system", damping_error_system),
    Obligation("damping-condition", damping_condition),
]

if __name__ == "__main__":
    from proofs._common import main

    raise SystemExit(main(OBLIGATIONS))
