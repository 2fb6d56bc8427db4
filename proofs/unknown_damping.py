"""Result: unknown damping, eqns 27-29.

Claims:

1. The error system with plant damping ``D_i + d_i`` (control and ``P_i`` nominal) is eqn 9 plus
   ``-B_i d_i x_2i``; the printed eqn 28 has ``+B_i d_i x_2i``.
2. With the derived sign, ``dV_i/dt <= -x^T Q'_i x`` with exactly the printed ``Q'_i`` of
   eqn 29 (so eqn 29 is consistent with the derivation, not with the printed eqn 28).
3. ``x^T Q'_i x > 0`` for ``x != 0`` iff ``k_1i > 0`` and ``4 M_i k_1i (k_2i + d_i) > D_i d_i^2``
   (symmetric part, leading minors); the paper's ``k_1i > 0, k_2i > |d_i|`` is not sufficient:
   exact counterexample (its values satisfy ``k_1i > 0, k_2i > |d_i|``, ``x != 0``). The
   condition on an interval of ``d_i`` reduces to its end points.
4. No step needs the plant damping ``D_i + d_i`` to be positive: ``P_i``, ``s_i`` and the
   control use the nominal ``D_i > 0``, and the condition implies ``k_2i + d_i > 0``.

The printed eqn 28 sign and the counterexample offered against the paper's condition are module
data (:data:`PRINTED_EQN28_SIGN`, :data:`CONDITION_COUNTEREXAMPLE`), so tests can change them.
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
)
from toolkit.symbolic.obligation import Counterexample, Obligation, Proof, Result, signs

S = SYM
ONE = sp.Integer(1)
QP = sp.Matrix([[S.k1, S.d], [0, (S.k2 + S.d) * S.M / S.D]])
#: the hypotheses of eqns 28-29: M_i, D_i > 0 and condition (i) as the paper changes it for
#: unknown damping; nothing on the plant damping D_i + d_i
CONDITION = signs(positive=(S.M, S.D)) + (S.k1 > 0, S.k2 > sp.Abs(S.d))

#: eqn 28 as printed: the damping deviation enters as ``PRINTED_EQN28_SIGN * B_i d_i x_2i``
#: (the print has ``+``); data, so that a test can put the derived sign in its place
PRINTED_EQN28_SIGN = 1
#: the counterexample offered against the paper's condition (printed with eqn 29): exact values
#: of the gains, the damping deviation and a state ``x``; data, so that a test can replace it
CONDITION_COUNTEREXAMPLE = {S.k1: ONE / 100, S.k2: 2 * ONE, S.d: ONE, S.M: ONE, S.D: ONE,
                            S.x1: ONE, S.x2: -ONE / 6}


def printed_damping_rhs() -> sp.Matrix:
    """Eqn 28 as printed, relative to eqn 9 as derived (its ``f_i`` sign is error-dynamics')."""
    _, B = matrices(S)
    return derived_error_rhs(S) + PRINTED_EQN28_SIGN * B * S.d * S.x2


def damping_error_system() -> Result:
    """Eqn 28 against the derivation, and eqn 29 against dV/dt."""
    p = Proof("damping-error-system", "eqns 27-29",
              r"$\dot x_i = A_ix_i + B_if_i - B_i\hat C_ig_i - B_i\psi_i + B_id_ix_{2i}$ (28) and "
              r"$\dot V_i \le -x_i^TQ'_ix_i$, $Q'_i = \begin{bmatrix}k_{1i} & d_i\\ 0 & "
              r"(k_{2i}+d_i)M_i/D_i\end{bmatrix}$ (29)",
              hypotheses=CONDITION)
    derived = derived_error_rhs(S, damping_deviation=S.d)
    nominal = derived_error_rhs(S)
    printed = printed_damping_rhs()
    _, B = matrices(S)
    sign = "+" if PRINTED_EQN28_SIGN > 0 else "-"
    c28 = cert.identity(derived, printed)
    p.printed(f"Eqn 28: the damping deviation enters as ${sign}B_id_ix_{{2i}}$ (relative to "
              "eqn 9 as derived)", c28, c28.evidence)
    Q = sp.diag(S.k1, S.k2 * S.M / S.D)

    def extra(rhs: sp.Matrix) -> sp.Expr:  # what the deviation adds to dV_i/dt
        return lyapunov_derivative(rhs, 0, 0, S) - lyapunov_derivative(nominal, 0, 0, S)

    c29 = cert.identity(-quadratic_form(Q, S) + extra(derived), -quadratic_form(QP, S))
    p.printed("Eqn 29 along the plant with damping $D_i + d_i$: $-x^TQ_ix + x^TP_i(\\dot x - "
              "\\dot x|_{d_i=0}) = -x^TQ'_ix$ with the printed $Q'_i$, so the bounds of the "
              "nominal proof become $\\dot V_i \\le -x^TQ'_ix$ $(+\\varepsilon_iC_{i\\max}"
              "e^{-\\beta t})$", c29, c29.evidence)
    p.finding("No hypothesis on the plant damping $D_i + d_i$ is used: $P_i$, $s_i$ and the "
              "control use the nominal $D_i > 0$ only.")
    if not c28:
        values = {S.x1: 0 * ONE, S.x2: ONE, S.f: 0 * ONE, S.g: 0 * ONE, S.C_hat: 0 * ONE,
                  S.psi: 0 * ONE, S.k1: ONE, S.k2: ONE, S.d: ONE / 2, S.M: ONE, S.D: ONE}
        p.refute(Counterexample(
            "$x_i = (0, 1)$, $f_i = g_i = \\hat C_i = \\psi_i = 0$, $M_i = D_i = k_{1i} = "
            "k_{2i} = 1 > |d_i| = 1/2$: $\\dot x_{2i}$ of eqn 28 minus the derived one is "
            "$2d_ix_{2i}/M_i = 1 \\ne 0$", (printed - derived)[1], values, "!=0"))
        c = cert.identity(derived, nominal - B * S.d * S.x2)
        p.corrected("Derived: it enters as $-B_id_ix_{2i}$ (the plant loses $d_i\\omega_i$, "
                    "$\\omega_i = -x_{2i}$)", c, c.evidence)
        c = cert.identity(-quadratic_form(Q, S) + extra(printed), -quadratic_form(QP, S))
        p.note("With the printed sign one would get a different $Q'_i$ "
               "($-d_i$ off the diagonal, $k_{2i} - d_i$): eqns 28 and 29 are inconsistent",
               not c.holds, c.evidence)
        p.finding("The bound then reads $\\dot V_i \\le -x_i^TQ'_ix_i$ (sign control) or "
                  "$\\le -x_i^TQ'_ix_i + \\varepsilon_iC_{i\\max}e^{-\\beta t}$ (smoothed "
                  "control): the adaptive-law cancellations are unchanged, since the extra term "
                  "is $-d_ix_{2i}s_i$.")
        p.correct(r"$\dot x_i = A_ix_i - B_if_i - B_i\hat C_ig_i - B_i\psi_i - B_id_ix_{2i}$ "
                  r"(with $f_i = P_{gi}^r - P_{gi}$); eqn 29 is right for this system")
    return p.result()


def _condition_description(values: dict) -> str:
    v = {str(k): sp.sstr(x) for k, x in values.items()}
    form = sp.nsimplify(quadratic_form(QP, S).subs(values))
    return (f"$k_{{1i}} = {v['k_1i']}$, $k_{{2i}} = {v['k_2i']}$, $d_i = {v['d_i']}$, "
            f"$M_i = {v['M_i']}$, $D_i = {v['D_i']}$, $x = ({v['x_1i']}, {v['x_2i']})$: "
            f"$x^TQ'_ix = {sp.latex(form)}$")


def damping_condition() -> Result:
    """The condition under which x^T Q' x > 0."""
    k1, k2, d, M, D = S.k1, S.k2, S.d, S.M, S.D
    p = Proof("damping-condition", "eqn 29 and the condition after it",
              r"$k_{1i} > 0$ and $k_{2i} > |d_i|$ make $Q'_i$ positive definite "
              r"($x^TQ'_ix > 0$ for $x \ne 0$)",
              hypotheses=CONDITION + (sp.Or(sp.Ne(S.x1, 0), sp.Ne(S.x2, 0)),))
    sym = (QP + QP.T) / 2
    r = sp.Symbol("r", positive=True)
    kp = sp.Symbol("k_1i", positive=True)
    e = sp.Symbol("e", nonnegative=True)  # |d_i|
    tries = [(name, cert.positive_definite(sym.subs({k1: kp, d: dd, k2: e + r})
                                           .applyfunc(sp.simplify), nonneg=[e], pos=[kp, r, M, D]))
             for name, dd in (("d_i = |d_i| >= 0", e), ("d_i = -|d_i| <= 0", -e))]
    p.printed("$k_{1i} > 0, k_{2i} > |d_i| \\Rightarrow$ the symmetric part of $Q'_i$ is positive "
              "definite (Sylvester, both signs of $d_i$, $k_{2i} = |d_i| + r$, $r > 0$)",
              all(c for _, c in tries),
              "; ".join(f"{name}: {'ok' if c else c.evidence}" for name, c in tries))
    values = dict(CONDITION_COUNTEREXAMPLE)
    p.refute(Counterexample(_condition_description(values), quadratic_form(QP, S), values,
                            "<=0"))
    minors = cert.leading_minors(sym)
    margin = 4 * M * k1 * (k2 + d) - D * d**2
    c = cert.identity(minors[1], margin / (4 * D))
    p.corrected("Symmetric part $\\frac12(Q'_i + Q_i'^T)$: leading minors $k_{1i}$ and "
                "$\\frac{4M_ik_{1i}(k_{2i}+d_i) - D_id_i^2}{4D_i}$", c, c.evidence)
    c = cert.positive_definite(sym.subs(k1, kp).subs(k2, (r + D * d**2) / (4 * M * kp) - d)
                               .applyfunc(sp.simplify), pos=[kp, r, M, D])
    p.corrected("Sufficiency (Sylvester): $k_{1i} > 0$ and margin $r > 0$ give a positive "
                "definite symmetric part", c, c.evidence)
    c = cert.identity(minors[0], k1)
    p.corrected("Necessity: positive definiteness requires both leading minors positive "
                "(Sylvester), i.e. the same two inequalities", c, c.evidence)
    c = cert.positive(((r + D * d**2) / (4 * M * kp) - d) + d, pos=[kp, r, M, D])
    p.corrected("The condition implies $k_{2i} + d_i = \\frac{r + D_id_i^2}{4M_ik_{1i}} > 0$ "
                "(closed-loop damping $k_{2i} + D_i + d_i > D_i$); nothing is assumed about the "
                "plant damping $D_i + d_i$", c, c.evidence)
    c = cert.identity(sp.diff(margin, d, 2), -2 * D)
    p.corrected("The margin is concave in $d_i$ ($\\partial^2/\\partial d_i^2 = -2D_i < 0$)",
                c, c.evidence)
    lo, hi = sp.symbols("d_lo d_hi", real=True)
    mlo, mhi, md = (margin.subs(d, z) for z in (lo, hi, d))
    interp = ((hi - d) * mlo + (d - lo) * mhi) / (hi - lo)
    c = cert.identity(md - interp, D * (d - lo) * (hi - d))
    p.corrected("On $[d_{lo}, d_{hi}]$: margin$(d) - $ chord $= D_i(d - d_{lo})(d_{hi} - d) "
                "\\ge 0$, so the condition for all $d$ in the interval is the condition at both "
                "end points", c, c.evidence)
    cond = damping_condition_expr(k1, k2, d, M, D)
    p.note("Exposed as toolkit.symbolic.damping.damping_condition; the counterexample fails "
           "it", not bool(cond.subs(values)))
    p.correct(r"$x^TQ'_ix > 0\ \forall x \ne 0 \iff k_{1i} > 0$ and "
              r"$4M_ik_{1i}(k_{2i} + d_i) > D_id_i^2$ (which implies $k_{2i} + d_i > 0$), i.e. "
              r"$k_{2i} > \frac{D_id_i^2}{4M_ik_{1i}} - d_i$, whatever the sign of the plant "
              r"damping $D_i + d_i$. For $d_i \in [d_{lo}, d_{hi}]$: the condition at both end "
              r"points.")
    return p.result()


OBLIGATIONS = [
    Obligation("damping-error-system", damping_error_system),
    Obligation("damping-condition", damping_condition),
]

if __name__ == "__main__":
    from proofs._common import main

    raise SystemExit(main(OBLIGATIONS))
