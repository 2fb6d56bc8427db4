"""Our statement: the P_m limits and conditional integration (anti-windup) in the Lyapunov proof.

The paper simulates with ``0 <= P_mi <= 1.05 P_mi0`` (Section 5: "the flat area following the
first dip is a result of limiting the maximum mechanical power") while Theorem 1 covers the
unsaturated law (7). It prints no claim about the saturated loop, so the statements here are our
own (recorded as the obligations' statements; they are proved when every claim holds). With
``u_i`` the demanded power (7), the applied power is ``P_mi = sat(u_i) = u_i + Delta_i``
(``Delta_i = sat(u_i) - u_i``), and the rule of :mod:`toolkit.model.controllers` (``anti_windup``)
multiplies both adaptive laws by ``w_i``: ``w_i = 0`` while ``u_i >= P_max`` with ``s_i > 0`` or
``u_i <= P_min`` with ``s_i < 0`` (adapting would deepen the saturation), ``w_i = 1`` otherwise.

Claims:

1. ``saturation-inside``: where ``Delta_i = 0`` and ``w_i = 1`` the error dynamics and
   ``dV_i/dt`` are exactly the unsaturated ones (identities), so the bound of Theorem 1 with the
   smoothed control, ``dV_i/dt <= -x^T Q_i x + eps_i C_imax e^{-beta t}``, holds at those
   instants (re-certified here in both projection branches and all four sign cases).
2. ``saturation-excess``: ``kappa``, derived from the error system (not assumed), is ``-1``, and
   ``dV_sat/dt = dV/dt + kappa s_i Delta_i - (1 - w_i)[(Chat_i - C_i)|s_i| + psi_i s_i]``
   (identity, any ``g_i``, ``w_i`` symbolic). In the deepening cases the saturation term
   ``kappa s_i Delta_i`` is ``>= 0`` (saturation can only increase ``V_i``), in the other
   saturated cases ``<= 0``; the adaptation term at ``w_i = 0`` has no sign (witnesses of both
   signs); so Theorem 1's bound is not implied while saturated, with or without anti-windup
   (exact witnesses within Theorem 1's hypotheses).
"""

from __future__ import annotations

import sympy as sp

from proofs.smooth_controller import _branch_certificates
from toolkit.symbolic import certificates as cert
from toolkit.symbolic.error_system import (
    SYM,
    control_mechanical_power,
    derived_error_rhs,
    lyapunov_derivative,
    quadratic_form,
    switching_variable,
)
from toolkit.symbolic.obligation import Counterexample, Obligation, Proof, Result, signs
from toolkit.symbolic.signs import A_ABS, sign_cases

S = SYM
Q = sp.diag(S.k1, S.k2 * S.M / S.D)
ONE = sp.Integer(1)
ETA = S.eta
#: the saturation excess sat(u) - u (pu) and the adaptation weight (0 or 1)
DELTA = sp.Symbol("Delta_i", real=True)
W = sp.Symbol("w_i", real=True)
#: the claimed identity uses KAPPA_SIGN * kappa (1: the derived kappa; a test plants -1)
KAPPA_SIGN = 1
#: Theorem 1's hypotheses with the smoothed control (as in proofs.smooth_controller)
THEOREM = signs(positive=(S.M, S.D, ETA)) + (S.k1 > 0, S.k2 > 0, sp.Abs(S.f) <= S.C,
                                               S.C < S.C_max, S.C_hat < S.C_max)
#: the upper deepening case: u >= P_max (so Delta = P_max - u <= 0) with s > 0, hence w = 0
DEEPENING_UPPER = (switching_variable(S) > 0, DELTA <= 0)
REF = "Section 5 (P_m limits; no printed claim)"


def vdot_sat(weight: sp.Expr, excess: sp.Expr, frozen: bool = False) -> sp.Expr:
    """``dV_i/dt`` with ``P_mi = u_i + excess`` and the laws weighted by ``weight``
    (``frozen``: the projection's branch ``Chat_i = C_imax``, ``dChat_i/dt = 0``)."""
    s = switching_variable(S)
    rate = 0 if frozen else weight * sp.Abs(s)
    return lyapunov_derivative(derived_error_rhs(S, pm_excess=excess), rate, weight * s, S)


def kappa() -> sp.Expr:
    """The coefficient of ``s_i Delta_i`` in ``dV_i/dt``, derived: ``(dV_sat - dV)/(s Delta)``
    at ``w = 1``."""
    s = switching_variable(S)
    return sp.simplify(sp.expand(vdot_sat(1, DELTA) - vdot_sat(1, 0)) / (s * DELTA))


def saturation_inside() -> Result:
    """Inside the limits with adaptation running: Theorem 1's dynamics and bound."""
    p = Proof("saturation-inside", REF,
              r"Where the demand $u_i$ is inside the limits ($P_{mi} = u_i$, $\Delta_i = 0$) and "
              r"the adaptation runs ($w_i = 1$), the error dynamics and $\dot V_i$ are those of "
              r"Theorem 1, so $\dot V_i \le -x_i^TQ_ix_i + \varepsilon_iC_{i\max}e^{-\beta t}$ "
              r"at those instants (our statement)",
              hypotheses=THEOREM)
    c = cert.identity(control_mechanical_power(S.x1, S.x2, S.C_hat, S.g, S.dP_hat, S.Pm_d,
                                               S.k1, S.k2) + DELTA,
                      control_mechanical_power(S.x1, S.x2, S.C_hat, S.g, S.dP_hat + DELTA,
                                               S.Pm_d, S.k1, S.k2))
    p.note("$P_{mi} = u_i + \\Delta_i$ is the law (7) with $\\Delta\\hat P_{mi} + \\Delta_i$ in "
           "place of $\\Delta\\hat P_{mi}$", c, c.evidence)
    c = cert.identity(derived_error_rhs(S, pm_excess=DELTA).subs(DELTA, 0), derived_error_rhs(S))
    p.printed("$\\Delta_i = 0$: $\\dot x_i$ is the unsaturated error system", c, c.evidence)
    s = switching_variable(S)
    for frozen in (False, True):
        c = cert.identity(vdot_sat(W, DELTA, frozen).subs({W: 1, DELTA: 0}),
                          lyapunov_derivative(derived_error_rhs(S), 0 if frozen else sp.Abs(s),
                                              s, S))
        branch = "$\\hat C_i = C_{i\\max}$" if frozen else "$\\hat C_i < C_{i\\max}$"
        p.printed(f"$\\Delta_i = 0$, $w_i = 1$, branch {branch}: $\\dot V_i$ is the unsaturated "
                  "one", c, c.evidence)
    h = sp.Symbol("h", nonnegative=True)
    for branch, rate, C_hat in (("$\\hat C_i < C_{i\\max}$", A_ABS, S.C_max - h),
                                ("$\\hat C_i = C_{i\\max}$", 0, S.C_max)):
        certs = _branch_certificates(C_hat, rate)
        p.printed(f"Hence, branch {branch}: $\\dot V_i \\le -x_i^TQ_ix_i + \\varepsilon_i"
                  "C_{i\\max}e^{-\\beta t}$ with $g_i = s_i/(|s_i|+\\eta)$ (all four sign "
                  "cases; the certificates of smoothed-chain)", all(certs),
                  "; ".join(f"{cs.name}: {'ok' if ct else ct.evidence}"
                            for cs, ct in zip(sign_cases(S), certs, strict=True)))
    p.finding("The bound holds only at the instants inside the limits: integrating it (eqn 24 "
              "onward) needs it at every t, which the saturated instants break "
              "(saturation-excess).")
    return p.result()


def saturation_excess() -> Result:
    """The exact excess of dV/dt under saturation and conditional integration, and its sign."""
    s = switching_variable(S)
    k = kappa()
    p = Proof("saturation-excess", REF,
              r"With $P_{mi} = u_i + \Delta_i$ and the laws weighted by $w_i \in \{0, 1\}$: "
              r"$\dot V_i^{\mathrm{sat}} = \dot V_i + \kappa s_i\Delta_i - (1 - w_i)[(\hat C_i - "
              r"C_i)|s_i| + \psi_i s_i]$ with $\kappa = " + sp.latex(k) + r"$ (derived); in the "
              r"deepening cases ($u_i \ge P_{\max}$, $s_i > 0$ or $u_i \le P_{\min}$, $s_i < 0$; "
              r"$w_i = 0$) $\kappa s_i\Delta_i \ge 0$, elsewhere while saturated $\le 0$; the "
              r"term in $1 - w_i$ has no sign; Theorem 1's bound is not implied while saturated "
              r"(our statement)",
              hypotheses=THEOREM + DEEPENING_UPPER)
    p.printed("$\\kappa = (\\dot V_i^{\\mathrm{sat}} - \\dot V_i)/(s_i\\Delta_i)$ at $w_i = 1$ is "
              "a constant: $\\kappa = " + sp.latex(k) + "$",
              k.is_number and not k.free_symbols, f"kappa = {k}")
    xdot = derived_error_rhs(S, pm_excess=DELTA) - derived_error_rhs(S)
    c = cert.identity(xdot, sp.Matrix([0, -DELTA / S.M]))
    p.note("$\\dot x_i^{\\mathrm{sat}} - \\dot x_i = (0, -\\Delta_i/M_i)$, and "
           "$x_i^TP_i(0, -1/M_i)^T = -s_i$", c, c.evidence)
    claimed = KAPPA_SIGN * k
    term = sp.latex(claimed * sp.Symbol("s_i") * sp.Symbol("Delta_i"))
    term = term if term.startswith("-") else "+ " + term
    adapt = (S.C_hat - S.C) * sp.Abs(s) + S.psi * s
    c = cert.identity(vdot_sat(W, DELTA),
                      vdot_sat(1, 0) + claimed * s * DELTA - (1 - W) * adapt)
    p.printed("Branch $\\hat C_i < C_{i\\max}$: $\\dot V_i^{\\mathrm{sat}} = \\dot V_i "
              + term + " - (1 - w_i)[(\\hat C_i - C_i)|s_i| + "
              "\\psi_i s_i]$ (any $g_i$, $w_i$)", c, c.evidence)
    c = cert.identity(vdot_sat(W, DELTA, frozen=True),
                      vdot_sat(1, 0, frozen=True) + claimed * s * DELTA - (1 - W) * S.psi * s)
    p.printed("Branch $\\hat C_i = C_{i\\max}$ ($\\dot{\\hat C}_i = 0$): $\\dot V_i^{\\mathrm{sat}}"
              " = \\dot V_i " + term + " - (1 - w_i)\\psi_i s_i$",
              c, c.evidence)
    a, h = sp.Symbol("a", positive=True), sp.Symbol("h", nonnegative=True)  # |s|, |Delta|
    cases = (("upper, $s_i > 0$ (deepening)", a, -h, 1),
             ("lower, $s_i < 0$ (deepening)", -a, h, 1),
             ("upper, $s_i < 0$", -a, -h, -1),
             ("lower, $s_i > 0$", a, h, -1))
    for name, sv, dv, sign in cases:
        c = cert.nonnegative(sign * (k * sv * dv), nonneg=[h], pos=[a])
        p.printed(f"Saturated {name}: $\\kappa s_i\\Delta_i "
                  + ("\\ge" if sign > 0 else "\\le") + " 0$ ($\\Delta_i = P_{\\max} - u_i \\le 0$ "
                  "at the upper limit, $P_{\\min} - u_i \\ge 0$ at the lower)", c, c.evidence)
    values = {S.M: ONE, S.D: ONE, S.k1: ONE, S.k2: ONE, S.x1: ONE, S.x2: 0 * ONE, S.f: 0 * ONE,
              S.C: ONE, S.C_max: 2 * ONE, S.psi: 0 * ONE, ETA: ONE, DELTA: -ONE}
    for chat, rel, word in ((0 * ONE, ">0", "positive"), (3 * ONE / 2, "<0", "negative")):
        p.witness(Counterexample(
            f"the adaptation term at $w_i = 0$ is {word}: $s_i = 1$, $\\psi_i = 0$, $C_i = 1$, "
            f"$\\hat C_i = {sp.latex(chat)}$ gives $-[(\\hat C_i - C_i)|s_i| + \\psi_i s_i] = "
            f"{sp.latex(-(chat - 1))}$", -adapt, {**values, S.C_hat: chat}, rel))
    p.printed("The term $-(1 - w_i)[(\\hat C_i - C_i)|s_i| + \\psi_i s_i]$ at $w_i = 0$ has no "
              "sign (witnesses of both signs, within Theorem 1's hypotheses and the deepening "
              "case)", len(p.witnesses) == 2, f"{len(p.witnesses)} of 2 witnesses accepted")
    g = s / (sp.Abs(s) + ETA)
    bound = -quadratic_form(Q, S) + S.C_max * ETA
    accepted = 0
    for weight, what in ((0, "with anti-windup ($w_i = 0$)"),
                         (1, "without anti-windup ($w_i = 1$)")):
        excess = sp.expand(vdot_sat(weight, DELTA).subs(S.g, g) - bound)
        wv = {**values, S.C_hat: ONE, DELTA: -10 * ONE}
        accepted += p.witness(Counterexample(
            f"Theorem 1's bound fails while saturated {what}: $M_i = D_i = k_{{1i}} = k_{{2i}} = "
            "1$, $x_i = (1, 0)$ ($s_i = 1 > 0$), $f_i = 0$, $\\hat C_i = C_i = 1 < C_{i\\max} = "
            "2$, $\\psi_i = 0$, $\\eta = 1$, $\\Delta_i = -10$ (demand 10 pu above the upper "
            "limit): $\\dot V_i^{\\mathrm{sat}} - (-x_i^TQ_ix_i + C_{i\\max}\\eta) = "
            f"{sp.latex(sp.nsimplify(excess.subs(wv)))} > 0$", excess, wv, ">0"))
    p.printed("Hence Theorem 1's bound is not implied while saturated, with or without the "
              "anti-windup rule (exact witnesses)", accepted == 2, f"{accepted} of 2 accepted")
    p.finding("The rule stops only the adaptation's contribution to the deepening; what remains "
              "is $\\kappa s_i\\Delta_i \\ge 0$: a certificate for the saturated loop needs a "
              "bound on the time or size of the saturation (not given here).")
    return p.result()


OBLIGATIONS = [
    Obligation("saturation-inside", saturation_inside),
    Obligation("saturation-excess", saturation_excess),
]

if __name__ == "__main__":
    from proofs._common import main

    raise SystemExit(main(OBLIGATIONS))
