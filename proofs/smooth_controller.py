"""Result: the smoothed controller (23) and the chain to eqn 24.

Claims:

1. With the printed ``g_i = -s_i / (|s_i| + eta)`` (``eta = eps_i e^{-beta t}``) the term
   ``-Chat_i g_i s_i`` is ``+Chat_i s_i^2/(|s_i| + eta)``, not the ``-`` printed in the chain:
   exact counterexample to the bound before eqn 24. The chain holds for ``g_i = +s_i/(|s_i|+eta)``.
2. With that ``g_i``, each step of the chain: the identity
   ``(s^2 - eta^2)/(|s| + eta) = |s| - eta``; ``Chat_i eta <= C_imax eta`` (needs
   ``Chat_i <= C_imax``); dropping ``-Chat_i eta^2/(|s| + eta)`` (needs ``Chat_i >= 0``: not
   stated; exact counterexample without it); and the final bound
   ``dV_i/dt <= -x^T Q_i x + eps_i C_imax e^{-beta t}`` in both branches, which in fact holds
   for every ``Chat_i <= C_imax`` once ``C_imax >= 0``.
"""

from __future__ import annotations

import sympy as sp

from toolkit.symbolic import certificates as cert
from toolkit.symbolic.error_system import SYM, lyapunov_derivative, quadratic_form
from toolkit.symbolic.error_system import derived_error_rhs as rhs
from toolkit.symbolic.error_system import switching_variable as svar
from toolkit.symbolic.obligation import Counterexample, Obligation, Proof, Result, signs
from toolkit.symbolic.signs import A_ABS, B_ABS, C_SLACK, sign_cases

S = SYM
Q = sp.diag(S.k1, S.k2 * S.M / S.D)
ONE = sp.Integer(1)
ETA = S.eta
#: Theorem 1's hypotheses: M_i, D_i > 0, eta_i = eps_i e^(-beta t) > 0, (i), the bound (12)
#: with C_imax above C_i, and the projection's branch / initial estimate
HYPOTHESES = signs(positive=(S.M, S.D, ETA)) + (S.k1 > 0, S.k2 > 0, sp.Abs(S.f) <= S.C,
                                                  S.C < S.C_max, S.C_hat < S.C_max)


def _vdot(g: sp.Expr, C_hat_dot: sp.Expr) -> sp.Expr:
    return lyapunov_derivative(rhs(S).subs(S.g, g), C_hat_dot, svar(S), S)


def smoothed_g_sign() -> Result:
    """The leading minus sign of the printed eqn 23."""
    p = Proof("smoothed-g-sign", "eqns 23-24",
              r"$g_i = -\frac{s_i}{|s_i| + \varepsilon_i e^{-\beta t}}$ gives "
              r"$\dot V_i \le -x_i^TQ_ix_i + \varepsilon_iC_{i\max}e^{-\beta t}$",
              hypotheses=HYPOTHESES)
    s = svar(S)
    q = quadratic_form(Q, S)
    certs = []
    excess_generic = None
    for case in sign_cases(S):
        g = -case.sigma * A_ABS / (A_ABS + ETA)
        v = _vdot(g, A_ABS)
        e = case.apply(v + q - S.C_max * ETA)
        hh = sp.Symbol("h", nonnegative=True)
        certs.append(cert.nonnegative(-e.subs(S.C_max, S.C_hat + hh),
                                      nonneg=[A_ABS, B_ABS, C_SLACK, hh], pos=[S.M, S.D, ETA]))
    p.printed("With the printed $g_i$: $\\dot V_i + x_i^TQ_ix_i - C_{i\\max}\\eta \\le 0$ in every "
              "sign case (branch $\\hat C_i < C_{i\\max}$)", all(certs),
              "; ".join(c.evidence for c in certs if not c))
    absval = sp.Symbol("abs_s", positive=True)
    excess_generic = sp.expand(_vdot(-s / (sp.Abs(s) + ETA), sp.Abs(s)) + q - S.C_max * ETA)
    c = cert.identity((-S.C_hat * (-s / (absval + ETA)) * s), S.C_hat * s**2 / (absval + ETA))
    p.note("With the printed $g_i$, $-\\hat C_i g_i s_i = +\\hat C_i s_i^2/(|s_i|+\\eta)$",
           c, c.evidence)
    k = ONE / 100
    values = {S.M: ONE, S.D: ONE, S.k1: k, S.k2: k, S.x1: 10 * ONE, S.x2: 0 * ONE,
              S.f: 0 * ONE, S.C: ONE, S.C_hat: ONE, S.C_max: 2 * ONE, S.psi: 0 * ONE, ETA: ONE}
    p.refute(Counterexample(
        "$M_i = D_i = 1$, $k_{1i} = k_{2i} = 1/100$, $x_i = (10, 0)$, $f_i = 0$, "
        "$\\hat C_i = C_i = 1 < C_{i\\max} = 2$, $\\psi_i = 0$, $\\varepsilon_ie^{-\\beta t} = 1$: "
        "$\\dot V_i - (-x_i^TQ_ix_i + \\varepsilon_iC_{i\\max}e^{-\\beta t}) = 78/11 > 0$",
        excess_generic, values, ">0"))
    if p.counterexample is not None:
        certs = _branch_certificates(S.C_max - sp.Symbol("h", nonnegative=True), A_ABS)
        p.corrected("With $g_i = +s_i/(|s_i|+\\eta)$: $\\dot V_i \\le -x_i^TQ_ix_i + "
                    "C_{i\\max}\\eta$ in every sign case (branch $\\hat C_i < C_{i\\max}$; "
                    "$C_{i\\max} \\ge C_i \\ge |f_i|$)", all(certs),
                    "; ".join(f"{cs.name}: {'ok' if ct else ct.evidence}"
                              for cs, ct in zip(sign_cases(S), certs, strict=True)))
        p.correct(r"$g_i = +\frac{s_i}{|s_i| + \varepsilon_i e^{-\beta t}}$ (the continuous "
                  r"approximation of $\mathrm{sign}(s_i)$, same sign); the branch "
                  r"$\hat C_i = C_{i\max}$ and the chain are obligation smoothed-chain")
    return p.result()


def _branch_certificates(C_hat: sp.Expr, rate: sp.Expr) -> list:
    """``-x^TQx + C_max eta - dV/dt >= 0`` with ``g = +s/(|s|+eta)``, per sign case, for
    ``Chat -> C_hat`` and ``dChat/dt = rate`` (``C_max = C + mm``, ``mm >= 0``)."""
    q = quadratic_form(Q, S)
    a, h, mm = A_ABS, sp.Symbol("h", nonnegative=True), sp.Symbol("mm", nonnegative=True)
    certs = []
    for case in sign_cases(S):
        v = _vdot(case.sigma * a / (a + ETA), rate).subs(S.C_hat, C_hat)
        e = case.apply((-q + S.C_max * ETA - v).subs(S.C_max, S.C + mm))
        certs.append(cert.nonnegative(e, nonneg=[a, B_ABS, C_SLACK, h, mm],
                                      pos=[S.M, S.D, ETA]))
    return certs


def smoothed_chain() -> Result:
    """Each step from eqn 23 (with the corrected g_i) to the bound before eqn 24."""
    p = Proof("smoothed-chain", "eqns 23-24",
              r"Chain: $\dot V_i \le \dots \le -x_i^TQ_ix_i + \varepsilon_iC_{i\max}e^{-\beta t}$ "
              r"under (i)-(iii) with $\hat C_i(t_0) < C_{i\max}$",
              hypotheses=HYPOTHESES)
    a = A_ABS
    c = cert.identity((a**2 - ETA**2) / (a + ETA), a - ETA)
    p.printed("$\\frac{s^2-\\eta^2}{|s|+\\eta} = |s| - \\eta$", c, c.evidence)
    h = sp.Symbol("h", nonnegative=True)  # C_max - C_hat
    c = cert.nonnegative((S.C_max * ETA - S.C_hat * ETA).subs(S.C_hat, S.C_max - h),
                         nonneg=[h], pos=[ETA])
    p.printed("$\\hat C_i\\eta \\le C_{i\\max}\\eta$ (uses $\\hat C_i \\le C_{i\\max}$, kept by "
              "the projection from $\\hat C_i(t_0) < C_{i\\max}$)", c, c.evidence)
    drop = S.C_hat * ETA**2 / (a + ETA)
    c = cert.nonnegative(drop.subs(S.C_hat, S.C_max - h), nonneg=[a, h], pos=[ETA])
    p.printed("Dropping $-\\hat C_i\\eta^2/(|s|+\\eta) \\le 0$ under the stated hypotheses "
              "($\\hat C_i \\le C_{i\\max}$ only)", c, c.evidence)
    vals = {S.C_hat: -ONE, a: ONE, ETA: ONE, S.f: 0 * ONE, S.C: ONE / 2, S.C_max: ONE,
            S.M: ONE, S.D: ONE, S.k1: ONE, S.k2: ONE}
    p.refute(Counterexample("$\\hat C_i = -1 < C_{i\\max} = 1$ (allowed by "
                            "$\\hat C_i(t_0) < C_{i\\max}$), $|f_i| = 0 \\le C_i = 1/2$, "
                            "$|s_i| = 1$, $\\eta = 1$: the dropped term "
                            "$-\\hat C_i\\eta^2/(|s_i|+\\eta) = 1/2 > 0$, so the step "
                            "dropping it fails", -drop, vals, ">0"))
    cpos = sp.Symbol("Chat_i", nonnegative=True)
    c = cert.nonnegative(drop.subs(S.C_hat, cpos), nonneg=[a, cpos], pos=[ETA])
    p.corrected("With $\\hat C_i(t_0) \\ge 0$ (so $\\hat C_i(t) \\ge 0$, since "
                "$\\dot{\\hat C}_i \\ge 0$) the dropped term is $\\le 0$", c, c.evidence)
    c = cert.identity(-S.C_hat * a**2 / (a + ETA),
                      -S.C_hat * a + S.C_hat * ETA * a / (a + ETA))
    p.corrected("Exact: $-\\hat C_i\\frac{s^2}{|s|+\\eta} = -\\hat C_i|s| + \\hat C_i\\eta"
                "\\frac{|s|}{|s|+\\eta}$", c, c.evidence)
    m = sp.Symbol("m", nonnegative=True)  # C_max itself, assumed >= 0
    c = cert.nonnegative((S.C_max * ETA - S.C_hat * ETA * a / (a + ETA))
                         .subs(S.C_hat, S.C_max - h).subs(S.C_max, m),
                         nonneg=[a, h, m], pos=[ETA])
    p.corrected("$\\hat C_i\\eta|s|/(|s|+\\eta) \\le C_{i\\max}\\eta$ for every "
                "$\\hat C_i \\le C_{i\\max}$ when $C_{i\\max} \\ge 0$ (no sign condition on "
                "$\\hat C_i$)", c, c.evidence)
    for branch, rate, C_hat in (("$\\hat C_i < C_{i\\max}$", A_ABS, S.C_max - h),
                                ("$\\hat C_i = C_{i\\max}$", 0, S.C_max)):
        certs = _branch_certificates(C_hat, rate)
        p.corrected(f"Branch {branch}: $\\dot V_i \\le -x_i^TQ_ix_i + \\varepsilon_iC_{{i\\max}}"
                    "e^{-\\beta t}$ (all four sign cases; $C_{i\\max} \\ge C_i \\ge |f_i|$, "
                    "$\\hat C_i \\le C_{i\\max}$)", all(certs),
                    "; ".join(f"{cs.name}: {'ok' if ct else ct.evidence}"
                              for cs, ct in zip(sign_cases(S), certs, strict=True)))
    p.correct(r"With $g_i = +s_i/(|s_i|+\eta)$: the step dropping "
              r"$-\hat C_i\eta^2/(|s_i|+\eta)$ needs $\hat C_i(t_0) \ge 0$ (not stated); the "
              r"conclusion $\dot V_i \le -x_i^TQ_ix_i + \varepsilon_iC_{i\max}e^{-\beta t}$ holds "
              r"for every $\hat C_i(t_0) \le C_{i\max}$ with $C_{i\max} \ge C_i \ge 0$")
    return p.result()


OBLIGATIONS = [
    Obligation("smoothed-g-sign", smoothed_g_sign),
    Obligation("smoothed-chain", smoothed_chain),
]

if __name__ == "__main__":
    from proofs._common import main

    raise SystemExit(main(OBLIGATIONS))
