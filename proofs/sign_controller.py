"""Result: Theorem 1 with the sign controller (8): adaptive laws (13)-(14) and eqns 18-19.

Claims:

1. The adaptation laws are *derived*: the cross terms in ``phi_i`` and ``psi_i`` of the bound
   on ``dV_i/dt`` vanish for every (unknown) ``phi_i, psi_i`` exactly when
   ``dChat_i/dt = |s_i|`` and ``dDeltaPhat_mi/dt = s_i``.
2. The printed (13)-(14) read literally (``Chat_i(t) = s_i``, ``DeltaPhat_mi(t) = s_i``) do not
   give ``dV_i/dt <= -x^T Q_i x``: exact counterexample.
3. With the time derivative restored but no absolute value (``dChat_i/dt = s_i``) the claim
   still fails: exact counterexample.
4. With the derived laws, in both branches of the projection, ``dV_i/dt <= -x^T Q_i x``
   (eqns 18-19), by an exact sign-case split with a sum-of-nonnegative-terms certificate in
   each case; conditions: ``|f_i| <= C_i <= C_imax``.
"""

from __future__ import annotations

import sympy as sp

from toolkit.symbolic import certificates as cert
from toolkit.symbolic.error_system import (
    SYM,
    derived_error_rhs,
    lyapunov_derivative,
    quadratic_form,
    switching_variable,
)
from toolkit.symbolic.obligation import Counterexample, Obligation, Proof, Result, signs
from toolkit.symbolic.signs import A_ABS, B_ABS, C_SLACK, sign_cases

S = SYM
Q = sp.diag(S.k1, S.k2 * S.M / S.D)
LAWS = (r"$\dot{\hat C}_i = |s_i|$ if $\hat C_i < C_{i\max}$, $0$ otherwise; "
        r"$\dot{\Delta\hat P}_{mi} = s_i$, where $s_i = x_{1i} + \frac{M_i}{D_i}x_{2i}$")
#: where the corrected laws are proved (the refuted obligations state them without steps)
LAWS_PROVED = LAWS + " (proved by obligation sign-controller-vdot)"
ONE = sp.Integer(1)
#: Theorem 1's hypotheses: M_i, D_i > 0, (i), the bound (12) with C_imax above C_i, and the
#: projection's branch (the sign controller (8) is substituted or stated with each obligation)
BOUND = signs(positive=(S.M, S.D)) + (S.k1 > 0, S.k2 > 0, sp.Abs(S.f) <= S.C, S.C < S.C_max)
HYPOTHESES = BOUND + (S.C_hat < S.C_max,)


def vdot(C_hat_dot: sp.Expr, dP_hat_dot: sp.Expr) -> sp.Expr:
    """dV_i/dt along the derived error system for the given adaptation rates."""
    return lyapunov_derivative(derived_error_rhs(S), C_hat_dot, dP_hat_dot, S)


def derive_laws() -> tuple[sp.Expr, sp.Expr]:
    """Solve for the rates that cancel the cross terms; returns (dChat/dt, dDeltaPhat/dt)."""
    alpha, beta, phi, absS = sp.symbols("alpha beta phi_i abs_s", real=True)
    s = switching_variable(S)
    # bound of dV/dt after -f s <= C |s| and g s = |s| (sign controller):
    core = -quadratic_form(Q, S)
    bound = core + S.C * absS - S.C_hat * absS - S.psi * s + (S.C_hat - S.C) * alpha \
        + S.psi * beta
    bound = sp.expand(bound.subs(S.C_hat, phi + S.C))
    poly = sp.Poly(bound - core, phi, S.psi)
    sol = sp.solve([poly.coeff_monomial(phi), poly.coeff_monomial(S.psi)], [alpha, beta],
                   dict=True)
    return sp.sympify(sol[0][alpha]).subs(absS, sp.Abs(s)), sp.expand(sol[0][beta])


def adaptive_laws_literal() -> Result:
    """The printed (13)-(14) without time derivatives."""
    p = Proof("adaptive-laws-literal", "eqns 13-14",
              r"(ii) $\hat C_i(t) = x_{1i} + \frac{M_i}{D_i}x_{2i}$ while $\hat C_i < C_{i\max}$"
              r", (iii) $\Delta\hat P_{mi}(t) = x_{1i} + \frac{M_i}{D_i}x_{2i}$ give "
              r"$\dot V_i \le -x_i^TQ_ix_i$",
              hypotheses=HYPOTHESES + (sp.Eq(S.g, sp.sign(switching_variable(S))),
                                       sp.Eq(S.C_hat, switching_variable(S))))
    a_law, b_law = derive_laws()
    s = switching_variable(S)
    p.note("Derived laws: $\\dot{\\hat C}_i = " + sp.latex(a_law) + "$, $\\dot{\\Delta\\hat P}_"
           "{mi} = " + sp.latex(b_law) + "$", cert.identity(b_law, s).holds
           and cert.identity(a_law, sp.Abs(s)).holds)
    xdot = derived_error_rhs(S)
    sdot = sp.expand(xdot[0] + S.M / S.D * xdot[1])
    # literal laws: Chat = s, DeltaPhat = s, hence psi = s - DeltaP and both rates are ds/dt
    v = lyapunov_derivative(xdot, sdot, sdot, S)
    v = sp.expand(v.subs({S.C_hat: s, S.psi: s - S.dP}))
    excess = sp.expand(v + quadratic_form(Q, S))
    c = cert.nonnegative(-excess, pos=[S.M, S.D])
    p.printed("$\\dot V_i + x_i^TQ_ix_i \\le 0$ with the literal laws", c, c.evidence)
    values = {S.M: ONE, S.D: ONE, S.k1: ONE, S.k2: ONE, S.x1: 0 * ONE, S.x2: 0 * ONE,
              S.f: 0 * ONE, S.C: 2 * ONE, S.dP: -ONE, S.g: 0 * ONE, S.C_max: 3 * ONE,
              S.C_hat: 0 * ONE}  # Chat = s = 0 by the literal law (ii)
    p.refute(Counterexample(
        "$x_i = 0$ ($s_i = 0$, $\\hat C_i = 0 < C_{i\\max} = 3$, $g_i = 0$), $f_i = 0$, "
        "$C_i = 2$, $\\Delta P_{mi} = -1$, $M_i = D_i = k_{1i} = k_{2i} = 1$: "
        "$\\dot V_i = 1 > 0 = -x_i^TQ_ix_i$",
        excess, values, ">0"))
    p.correct(LAWS_PROVED)
    return p.result()


def adaptive_laws_no_abs() -> Result:
    """(13) with the dot restored but without the absolute value."""
    p = Proof("adaptive-laws-no-abs", "eqn 13",
              r"$\dot{\hat C}_i = x_{1i} + \frac{M_i}{D_i}x_{2i}$ (dot restored, no "
              r"$|\cdot|$) with (14) $\dot{\Delta\hat P}_{mi} = s_i$ gives "
              r"$\dot V_i \le -x_i^TQ_ix_i$",
              hypotheses=HYPOTHESES)  # g_i = sign(s_i) is substituted in the expression
    s = switching_variable(S)
    v = vdot(s, s).subs(S.g, sp.sign(s))
    excess = sp.expand(v + quadratic_form(Q, S))
    worst = []
    for case in sign_cases(S):
        e = case.apply(excess.subs(sp.sign(s), case.sigma))
        worst.append(cert.nonnegative(-e, nonneg=[A_ABS, B_ABS, C_SLACK], pos=[S.M, S.D]))
    p.printed("$\\dot V_i + x_i^TQ_ix_i \\le 0$ in every sign case", all(worst),
              "; ".join(w.evidence for w in worst))
    values = {S.M: ONE, S.D: ONE, S.k1: ONE, S.k2: ONE, S.x1: -ONE, S.x2: 0 * ONE,
              S.f: 2 * ONE, S.C: 2 * ONE, S.C_hat: 0 * ONE, S.psi: 0 * ONE, S.C_max: 3 * ONE}
    p.refute(Counterexample(
        "$x_i = (-1, 0)$ ($s_i = -1$, $g_i = -1$), $f_i = 2 = C_i$, $\\hat C_i = 0$, "
        "$\\psi_i = 0$, $M_i = D_i = k_{1i} = k_{2i} = 1$: $\\dot V_i + x_i^TQ_ix_i = 4 > 0$",
        excess, values, ">0"))
    p.correct(LAWS_PROVED)
    return p.result()


def sign_controller_vdot() -> Result:
    """Eqns 18-19 with the derived laws, both projection branches."""
    p = Proof("sign-controller-vdot", "eqns 17-19",
              r"$\dot V_i \le -x_i^TQ_ix_i$, $Q_i = \mathrm{diag}(k_{1i}, k_{2i}M_i/D_i)$, "
              r"for $\hat C_i < C_{i\max}$ and for $\hat C_i = C_{i\max}$",
              hypotheses=BOUND)
    s = switching_variable(S)
    a_law, b_law = derive_laws()
    p.printed("The cross terms vanish: the laws are $\\dot{\\hat C}_i = |s_i|$, "
              "$\\dot{\\Delta\\hat P}_{mi} = s_i$ (derived, not assumed)",
              cert.identity(a_law, sp.Abs(s)).holds and cert.identity(b_law, s).holds,
              f"solved: {a_law}, {b_law}")
    phi = S.C_hat - S.C
    alpha, beta = sp.symbols("alpha beta", real=True)
    lhs = S.C * A_ABS - S.C_hat * A_ABS - S.psi * s + phi * alpha + S.psi * beta
    c = cert.identity(lhs, phi * (alpha - A_ABS) + S.psi * (beta - s))
    p.printed("Regrouping: $C_i|s| - \\hat C_i|s| - \\psi_i s + \\phi_i\\dot\\phi_i + "
              "\\psi_i\\dot\\psi_i = \\phi_i[\\dot\\phi_i - |s|] + \\psi_i[\\dot\\psi_i - s]$",
              c, c.evidence)
    q = quadratic_form(Q, S)
    h, m = sp.symbols("h m", nonnegative=True)  # Chat = Cmax + h, Cmax = C + m
    gamma = sp.Symbol("gamma", real=True)
    for branch, rate, bound, extra in (
        ("$\\hat C_i < C_{i\\max}$", None, -q, {}),
        ("$\\hat C_i \\ge C_{i\\max} \\ge C_i$", 0, -q - m * sp.Abs(s),
         {S.C_hat: S.C + m + h}),
    ):
        certs = []
        for case in sign_cases(S):
            r = A_ABS if rate is None else rate
            v = vdot(r, s).subs(S.g, case.sigma).subs(extra)
            bnd = bound.subs(sp.Abs(s), A_ABS)
            certs.append(cert.nonnegative(case.apply(bnd - v), nonneg=[A_ABS, B_ABS, C_SLACK,
                                                                       h, m],
                                          pos=[S.M, S.D]))
        p.printed(f"Branch {branch}: $\\dot V_i \\le "
                  + ("-x_i^TQ_ix_i$" if rate is None else
                     "-x_i^TQ_ix_i - (C_{i\\max} - C_i)|s_i|$ (at $\\hat C_i = C_{i\\max}$, "
                     "$h = 0$)")
                  + " in all four sign cases", all(certs),
                  "; ".join(f"{cs.name}: {'ok' if ct else ct.evidence}"
                            for cs, ct in zip(sign_cases(S), certs, strict=True)))
    c = cert.identity((S.C_hat * gamma * s).subs({S.x1: -S.M / S.D * S.x2}), 0)
    p.note("Filippov: at $s_i = 0$, $\\hat C_i\\gamma s_i = 0 = \\hat C_i|s_i|$ for every "
           "$\\gamma \\in [-1, 1]$, so the bound holds for every selection of the set-valued "
           "sign", c, c.evidence)
    p.finding("Used hypotheses: $|f_i| \\le C_i \\le C_{i\\max}$ (eqn 12 and the choice of "
              "$C_{i\\max}$). $\\hat C_i$ is nondecreasing and stays $\\le C_{i\\max}$ when "
              "$\\hat C_i(t_0) \\le C_{i\\max}$; eqn 18 itself needs no condition on "
              "$\\hat C_i(t_0)$ (in the frozen branch $\\phi_i = \\hat C_i - C_i \\ge 0$).")
    p.finding("Eqn 8 is discontinuous: solutions are meant in the sense of Filippov, and "
              "the projection in (13) is discontinuous in $\\hat C_i$ too; the paper is silent "
              "on both. The smoothed control (23) avoids the first issue.")
    return p.result()


OBLIGATIONS = [
    Obligation("adaptive-laws-literal", adaptive_laws_literal),
    Obligation("adaptive-laws-no-abs", adaptive_laws_no_abs),
    Obligation("sign-controller-vdot", sign_controller_vdot),
]

if __name__ == "__main__":
    from proofs._common import main

    raise SystemExit(main(OBLIGATIONS))
