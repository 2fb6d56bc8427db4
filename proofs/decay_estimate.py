"""Result: the decay estimate (20) and the integration/limit argument (21)-(22), (25)-(26).

Claims:

1. ``V_1i = x_1i^T P_i x_1i / 2`` as printed is dimensionally impossible (``x_1i`` is a scalar,
   ``P_i`` is 2x2); it must be ``V_1i = x_i^T P_i x_i / 2``.
2. The chain (20): ``-x^T Q x <= -lambda_min(Q) |x|^2`` (case split on which diagonal entry is
   smaller) and ``V_1i <= lambda_max(P) |x|^2`` (true, but it drops the 1/2:
   ``V_1i <= lambda_max(P)|x|^2/2``, which would give the rate ``2 lambda_min(Q)/lambda_max(P)``).
3. Integrating ``dV_i/dt <= -lambda_1 V_1i (+ eps C_max e^{-beta t})`` bounds
   ``V_1i(t) + lambda_1 int V_1i`` by ``V_i(t0)`` (+ ``eps C_max e^{-beta t0}/beta``), not by
   ``V_1i(t0)``: exact counterexample.
4. Continuity and integrability of ``V_1i`` do not give ``V_1i -> 0``; Barbalat's lemma with the
   boundedness of ``dV_1i/dt`` does.
"""

from __future__ import annotations

import sympy as sp
from sympy.calculus.util import continuous_domain

from toolkit.symbolic import certificates as cert
from toolkit.symbolic.error_system import SYM, derived_error_rhs, lyapunov_matrix
from toolkit.symbolic.obligation import Counterexample, Obligation, Proof, Result, signs

S = SYM
ONE = sp.Integer(1)
#: Theorem 1's hypotheses: M_i, D_i > 0, (i), the bound (12) with C_imax above C_i and the
#: initial estimate below C_imax
GAINS = signs(positive=(S.M, S.D)) + (S.k1 > 0, S.k2 > 0)
HYPOTHESES = GAINS + (sp.Abs(S.f) <= S.C, S.C < S.C_max, S.C_hat < S.C_max)


def lambda_max(P: sp.Matrix) -> sp.Expr:
    """Largest eigenvalue of a symmetric 2x2 matrix, closed form."""
    tr, det = P.trace(), P.det()
    return (tr + sp.sqrt(tr**2 - 4 * det)) / 2


def decay_rate() -> Result:
    """The chain (20) and the definition of V_1i."""
    p = Proof("decay-rate", "eqn 20",
              r"$V_{1i} = \frac12 x_{1i}^TP_ix_{1i} \le \lambda_{\max}(P_i)\|x_{1i}\|^2$ and "
              r"$\dot V_i \le -x_i^TQ_ix_i \le -\lambda_{\min}(Q_i)\|x_i\|^2 \le "
              r"-\frac{\lambda_{\min}(Q_i)}{\lambda_{\max}(P_i)}V_{1i}$",
              hypotheses=GAINS)
    P = lyapunov_matrix(S)
    try:
        sp.Matrix([[S.x1]]) * P
        conforms = True
    except sp.ShapeError:
        conforms = False
    p.printed("$x_{1i}^TP_ix_{1i}$ is defined ($x_{1i}$ scalar, $P_i$ 2x2)", conforms,
              "sympy ShapeError" if not conforms else "")
    x = sp.Matrix([S.x1, S.x2])
    v1 = sp.expand((x.T * P * x)[0, 0] / 2)  # V_1i: the x-part of V_i (eqn 16)
    lm_s = sp.Symbol("lambda_max", positive=True)
    c = cert.nonnegative(sp.expand(lm_s * S.x1**2 - v1), nonneg=[], pos=[lm_s, S.M, S.D])
    p.printed("$V_{1i} \\le \\lambda_{\\max}(P_i)\\|x_{1i}\\|^2$ with $x_{1i}$ the angle error "
              "and $V_{1i} = \\frac12x_i^TP_ix_i$ (the $x$-part of $V_i$, eqn 16)", c, c.evidence)
    if not (conforms and c):
        values = {S.x1: 0 * ONE, S.x2: ONE, S.M: ONE, S.D: ONE, S.k1: ONE, S.k2: ONE}
        p.refute(Counterexample(
            "$x_i = (0, 1)$, $M_i = D_i = k_{1i} = k_{2i} = 1$: $V_{1i} = \\frac12x_i^TP_ix_i = "
            "\\frac12 > 0 = \\lambda_{\\max}(P_i)x_{1i}^2$",
            v1 - lambda_max(P) * S.x1**2, values, ">0"))
    k1, k2 = sp.symbols("k_1i k_2i", positive=True)
    Pp = P.subs({S.k1: k1, S.k2: k2})
    lmax = lambda_max(Pp)
    R = lmax * sp.eye(2) - Pp
    c = cert.identity(R.det(), 0)
    tr = sp.simplify(R.trace())
    c2 = cert.identity(tr, sp.sqrt(Pp.trace()**2 - 4 * Pp.det()))
    disc = sp.factor(sp.expand(Pp.trace()**2 - 4 * Pp.det()))
    c3 = cert.identity(disc, (Pp[0, 0] - Pp[1, 1])**2 + 4 * Pp[0, 1]**2)
    p.corrected("$\\lambda_{\\max}I - P_i \\succeq 0$: its determinant is 0 and its trace is "
                "$\\sqrt{(P_{11}-P_{22})^2 + 4P_{12}^2} \\ge 0$, so "
                "$\\frac12x^TP_ix \\le \\frac12\\lambda_{\\max}\\|x\\|^2$",
                c.holds and c2.holds and c3.holds, c.evidence + "; " + c3.evidence)
    lm = sp.Symbol("lambda_max", positive=True)
    n2 = sp.Symbol("norm2", nonnegative=True)
    c = cert.nonnegative(lm * n2 - lm * n2 / 2, nonneg=[n2], pos=[lm])
    p.printed("$\\frac12\\lambda_{\\max}\\|x\\|^2 \\le \\lambda_{\\max}\\|x\\|^2$ "
              "(the printed step without the $\\frac12$ is valid but loose)", c, c.evidence)
    x1, x2 = S.x1, S.x2
    a, b = sp.symbols("a b", positive=True)  # the diagonal of Q
    u = sp.Symbol("u", nonnegative=True)
    cases = [("k_1i <= k_2i M/D", lambda: cert.nonnegative(
                (a * x1**2 + (a + u) * x2**2) - a * (x1**2 + x2**2), nonneg=[u], pos=[a])),
             ("k_2i M/D <= k_1i", lambda: cert.nonnegative(
                 ((b + u) * x1**2 + b * x2**2) - b * (x1**2 + x2**2), nonneg=[u], pos=[b]))]
    c = cert.case_split(cases)
    p.printed("$x^TQ_ix \\ge \\lambda_{\\min}(Q_i)\\|x\\|^2$, "
              "$\\lambda_{\\min} = \\min(k_{1i}, k_{2i}M_i/D_i) > 0$", c, c.evidence)
    lq, v1 = sp.symbols("lambda_minQ V_1", positive=True)
    c = cert.nonnegative((-lq * v1 / lm) - (-lq * (v1 / lm + n2)), nonneg=[n2], pos=[lq, lm, v1])
    p.printed("$\\|x\\|^2 \\ge V_{1i}/\\lambda_{\\max}$ gives $-\\lambda_{\\min}\\|x\\|^2 \\le "
              "-\\lambda_1V_{1i}$ (write $\\|x\\|^2 = V_{1i}/\\lambda_{\\max} + n$, $n \\ge 0$)",
              c, c.evidence)
    p.correct(r"$V_{1i} = \frac12x_i^TP_ix_i \le \frac12\lambda_{\max}(P_i)\|x_i\|^2$; the chain "
              r"(20) holds with $\lambda_1 = \lambda_{\min}(Q_i)/\lambda_{\max}(P_i)$ "
              r"and even with "
              r"$2\lambda_{\min}(Q_i)/\lambda_{\max}(P_i)$")
    return p.result()


def integration_bound() -> Result:
    """What integrating (20) / (24) yields."""
    p = Proof("integration-bound", "eqns 21, 22, 25, 26",
              r"$V_{1i}(t) + \lambda_1\int_{t_0}^tV_{1i} \le V_{1i}(t_0)$ "
              r"$(+\frac{\varepsilon_iC_{i\max}}{\beta}e^{-\beta t_0})$",
              hypotheses=HYPOTHESES)
    t, t0, tau = sp.symbols("t t_0 tau", real=True)
    beta, eps, cm = sp.symbols("beta epsilon_i C_imax", positive=True)
    integral = sp.integrate(eps * cm * sp.exp(-beta * tau), (tau, t0, t))
    c = cert.identity(integral, eps * cm / beta * (sp.exp(-beta * t0) - sp.exp(-beta * t)))
    p.corrected("$\\int_{t_0}^t\\varepsilon_iC_{i\\max}e^{-\\beta\\tau}d\\tau = "
                "\\frac{\\varepsilon_iC_{i\\max}}{\\beta}(e^{-\\beta t_0} - e^{-\\beta t}) \\le "
                "\\frac{\\varepsilon_iC_{i\\max}}{\\beta}e^{-\\beta t_0}$", c, c.evidence)
    # integrating dV_i/dt <= -lambda_1 V_1i + e(t) from t0 to t: V_i(t) - V_i(t0) =
    # -lambda_1 I - u + E with I = int V_1i, E = int e, u >= 0 the slack of the inequality
    V10, V20, V2t, lam, I, u, E = sp.symbols(
        "V_1i(t_0) V_2i(t_0) V_2i(t) lambda_1 I u E", nonnegative=True)
    V1t_int = V10 + V20 - V2t - lam * I - u + E  # V_1i(t) from the integrated inequality
    c = cert.nonnegative(V10 + V20 + E - (V1t_int + lam * I), nonneg=[V20, V2t, u, E])
    p.corrected("Integrating $\\dot V_i \\le -\\lambda_1V_{1i} (+ e(t))$ gives $V_{1i}(t) + "
                "V_{2i}(t) + \\lambda_1\\int V_{1i} \\le V_i(t_0) (+\\int e)$; with $V_{2i}(t) "
                "\\ge 0$: $V_{1i}(t) + \\lambda_1\\int V_{1i} \\le V_i(t_0) (+\\int e)$",
                c, c.evidence)
    c = cert.nonnegative(V10 + E - (V1t_int + lam * I), nonneg=[V20, V2t, u, E])
    p.printed("The same with $V_{1i}(t_0)$ in place of $V_i(t_0)$, as (21) and (25) print it",
              c, c.evidence)
    # counterexample: x(t0) = 0, psi(t0) = 1, f = 0, Chat(t0) = 0, smoothed g(0) = 0
    xdot = derived_error_rhs(S).subs({S.x1: 0, S.x2: 0, S.g: 0})
    P = lyapunov_matrix(S)
    second = sp.expand((xdot.T * P * xdot)[0, 0])  # d^2 V_1i/dt^2 at t0 (x(t0) = 0)
    values = {S.M: ONE, S.D: ONE, S.k1: ONE, S.k2: ONE, S.f: 0 * ONE, S.C_hat: 0 * ONE,
              S.psi: ONE, S.C: 0 * ONE, S.C_max: ONE, S.x1: 0 * ONE, S.x2: 0 * ONE}
    p.refute(Counterexample(
        "$x_i(t_0) = 0$ (so $V_{1i}(t_0) = 0$), $\\psi_i(t_0) = 1$, $\\hat C_i(t_0) = 0 < "
        "C_{i\\max} = 1$, $f_i \\equiv 0$ ($C_i = 0$), smoothed or sign control ($g_i = 0$ at "
        "$s_i = 0$), $M_i = D_i = k_{1i} = k_{2i} = 1$: "
        "$\\dot V_{1i}(t_0) = 0$ and $\\ddot V_{1i}(t_0) = \\dot x^TP_i\\dot x = 1 > 0$, so "
        "$V_{1i}(t) > 0 = V_{1i}(t_0)$ for small $t > t_0$, contradicting (21)",
        second, values, ">0"))
    p.correct(r"$V_{1i}(t) + \lambda_1\int_{t_0}^tV_{1i}(\tau)d\tau \le V_i(t_0)$ (21) and "
              r"$\le V_i(t_0) + \frac{\varepsilon_iC_{i\max}}{\beta}e^{-\beta t_0}$ (25), with "
              r"$V_i(t_0) = \frac12x_i^TP_ix_i + \frac12\phi_i^2 + \frac12\psi_i^2$ at $t_0$")
    return p.result()


def limit_argument() -> Result:
    """From a finite integral to V_1i -> 0."""
    p = Proof("limit-argument", "eqns 22, 26",
              r"Continuity of the solution and of $V_{1i}$, with $\int_{t_0}^\infty V_{1i} < "
              r"\infty$, give $\lim_{t\to\infty}V_{1i} = 0$")  # hypotheses: on the counterexample
    # the inference is about any function h = V_1i(t); its hypotheses (h >= 0, h continuous,
    # int h < oo) are stated on the counterexample, a train of tents of half-width 2^-k at t = k
    k = sp.Symbol("k", integer=True, positive=True)
    j = sp.Symbol("j", integer=True, positive=True)
    t, v = sp.Symbol("t", real=True), sp.Symbol("v", real=True)
    tent = sp.Max(0, 1 - 2**k * sp.Abs(t - k))
    unit = sp.Max(0, 1 - sp.Abs(v))
    hypotheses = (
        sp.GreaterThan(tent, 0, evaluate=False),  # h >= 0
        sp.GreaterThan(2**k, 2, evaluate=False),  # half-widths <= 1/2: disjoint supports, so
        # h is continuous where each tent is (note below); int tent_k = 2^-k int unit
        # (t = k + 2^-k v), so int h = sum_k 2^-k = 1 < oo:
        sp.Eq(sp.Subs(tent, t, k + v / 2**k), unit, evaluate=False),
        sp.StrictLessThan(sp.Sum(2**-j * sp.Integral(unit, (v, -1, 1)), (j, 1, sp.oo)), sp.oo,
                          evaluate=False),
    )
    p.printed("Continuity + integrability imply convergence to 0", False,
              "no proof: a general inference, false (see counterexample)")
    domain = continuous_domain(tent, t, sp.S.Reals)
    p.note("Each tent is continuous on the real line (so is $h$: the supports are disjoint)",
           domain == sp.S.Reals, f"sympy continuous_domain: {domain}")
    p.refute(Counterexample(
        "tents $h(t) = \\sum_k \\max(0, 1 - 2^k|t - k|)$: $\\ge 0$, continuous (disjoint "
        "supports of half-width $2^{-k} \\le 1/2$), $\\int h = \\sum_k 2^{-k} = 1 < \\infty$, "
        "yet $h(k) = 1$ for every $k$ (here $k = 5$)",
        sp.Subs(tent, t, k), {k: 5 * ONE}, ">0", hypotheses=hypotheses))
    c = cert.identity(tent.subs(t, k), 1)
    p.note("$h(k) = 1$ for every $k \\ge 1$, so $h(t) \\not\\to 0$", c, c.evidence)
    xdot = derived_error_rhs(S)
    x = sp.Matrix([S.x1, S.x2])
    v1dot = sp.expand((x.T * lyapunov_matrix(S) * xdot)[0, 0])
    poly = sp.Poly(v1dot, S.x1, S.x2, S.f, S.g, S.C_hat, S.psi)
    p.corrected("$\\dot V_{1i} = x^TP_i\\dot x$ is a polynomial (total degree "
                f"{poly.total_degree()}) in $x, f_i, g_i, \\hat C_i, \\psi_i$: bounded on "
                "bounded sets", poly.total_degree() <= 3, sp.sstr(poly.as_expr())[:80])
    a, eta = sp.Symbol("a", nonnegative=True), sp.Symbol("eta", positive=True)
    c = cert.nonnegative(1 - a / (a + eta), nonneg=[a], pos=[eta])
    p.corrected("$|g_i| \\le 1$ for the smoothed $g_i$ (and for sign)", c, c.evidence)
    p.finding("Boundedness: $V_i(t) \\le V_i(t_0) + \\varepsilon_iC_{i\\max}e^{-\\beta t_0}/\\beta$"
              " bounds $x_i, \\phi_i, \\psi_i$ (so $\\hat C_i$); $|f_i| \\le C_i$; hence "
              "$\\dot V_{1i}$ is bounded, $V_{1i}$ uniformly continuous, and Barbalat's lemma "
              "(cited, not mechanised) gives $V_{1i} \\to 0$.")
    p.correct(r"$V_{1i}$ is uniformly continuous ($\dot V_{1i}$ bounded along solutions), so "
              r"Barbalat's lemma with $\int_{t_0}^\infty V_{1i} < \infty$ gives $V_{1i}\to0$; "
              r"the conclusion is $\|x_i\| \to 0$ (the print has $\|x_{1i}\|$ in the first proof)")
    return p.result()


OBLIGATIONS = [
    Obligation("decay-rate", decay_rate),
    Obligation("integration-bound", integration_bound),
    Obligation("limit-argument", limit_argument),
]

if __name__ == "__main__":
    from proofs._common import main

    raise SystemExit(main(OBLIGATIONS))
