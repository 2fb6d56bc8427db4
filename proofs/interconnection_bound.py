"""Result: the bound (12) on the interconnection term f_i and its exact supremum.

Claims (machine ``i`` with two neighbours ``j = 1, 2``, which shows the general pattern, every
step being per neighbour):

1. The printed expansion of ``f_i`` has ``E_i^r G_ii`` where ``E_i^2 G_ii`` belongs; the grouped
   last line is right.
2. The paper's ``C_i`` bounds ``|f_i|`` provided ``G_ii >= 0`` and the *reference* EMFs
   ``E^r`` lie in the same intervals (neither is stated); exact counterexamples otherwise.
3. The exact supremum of ``|P_ei^r - P_ei|`` (module :mod:`toolkit.symbolic.bounds`): upper
   and lower envelopes over the angles and the neighbours' EMFs, attained at the exhibited
   maximiser, and the one-dimensional quadratic in ``E_i`` whose minimum may be interior.
"""

from __future__ import annotations

import sympy as sp

from toolkit.symbolic import certificates as cert
from toolkit.symbolic.obligation import Counterexample, Obligation, Proof, Result, signs

pos = dict(positive=True)
Ei, Eri = sp.symbols("E_i E_i^r", nonnegative=True)
E = sp.symbols("E_1 E_2", nonnegative=True)
Er = sp.symbols("E_1^r E_2^r", nonnegative=True)
Gs = sp.symbols("G_i1 G_i2", real=True)
Bs = sp.symbols("B_i1 B_i2", real=True)
Gii = sp.Symbol("G_ii", real=True)
dl = sp.symbols("delta_i1 delta_i2", real=True)
dlr = sp.symbols("delta_i1^r delta_i2^r", real=True)
ONE = sp.Integer(1)


def p_e(e_i, e, delta, G_ii=Gii):
    """P_ei of eqn 2 for two neighbours."""
    return e_i**2 * G_ii + sum(e_i * e[j] * (Gs[j] * sp.cos(delta[j]) + Bs[j] * sp.sin(delta[j]))
                               for j in range(2))


def f_expansion() -> Result:
    """The printed expansion of f_i = P_ei^r - P_ei."""
    p = Proof("f-expansion", "eqns 2, 12 (expansion of f_i)",
              r"$f_i = (E_i^r)^2G_{ii} + E_i^r\sum_j E_j^r(\dots) - E_i^rG_{ii} - E_i\sum_j "
              r"E_j(\dots)$", hypotheses=signs(nonnegative=(Ei, Eri, *E, *Er)))
    f = p_e(Eri, Er, dlr) - p_e(Ei, E, dl)
    printed = (Eri**2 * Gii + sum(Eri * Er[j] * (Gs[j] * sp.cos(dlr[j]) + Bs[j] * sp.sin(dlr[j]))
                                  for j in range(2))
               - Eri * Gii - sum(Ei * E[j] * (Gs[j] * sp.cos(dl[j]) + Bs[j] * sp.sin(dl[j]))
                                 for j in range(2)))
    c = cert.identity(printed, f)
    p.printed("Second line of the expansion equals $P_{ei}^r - P_{ei}$", c, c.evidence)
    if not c:
        zero = {z: 0 * ONE for z in (*E, *Er, *Gs, *Bs, *dl, *dlr)}
        p.refute(Counterexample("no neighbour terms ($E_j = E_j^r = 0$), $G_{ii} = 1$, "
                                "$E_i^r = 2$, $E_i = 0$: the second line minus "
                                "$P_{ei}^r - P_{ei}$ is $E_i^2G_{ii} - E_i^rG_{ii} = -2 \\ne 0$",
                                printed - f, {**zero, Gii: ONE, Eri: 2 * ONE, Ei: 0 * ONE},
                                "!=0"))
    grouped = ((Eri**2 - Ei**2) * Gii
               + sum(Gs[j] * (Eri * Er[j] * sp.cos(dlr[j]) - Ei * E[j] * sp.cos(dl[j]))
                     for j in range(2))
               + sum(Bs[j] * (Eri * Er[j] * sp.sin(dlr[j]) - Ei * E[j] * sp.sin(dl[j]))
                     for j in range(2)))
    c = cert.identity(grouped, f)
    p.corrected("Grouped last line equals $P_{ei}^r - P_{ei}$", c, c.evidence)
    fixed = printed + Eri * Gii - Ei**2 * Gii
    c = cert.identity(fixed, f)
    p.corrected("With $-E_i^2G_{ii}$ in place of $-E_i^rG_{ii}$ the second line is right",
                c, c.evidence)
    p.correct(r"$f_i = (E_i^r)^2G_{ii} + E_i^r\sum_j E_j^r(G_{ij}\cos\delta_{ij}^r + "
              r"B_{ij}\sin\delta_{ij}^r) - E_i^2G_{ii} - E_i\sum_j E_j(G_{ij}\cos\delta_{ij} + "
              r"B_{ij}\sin\delta_{ij})$")
    return p.result()


def paper_bound() -> Result:
    """|f_i| <= C_i of eqn 12, with the hypotheses it needs."""
    Gn, a1, a2, l1, h1 = sp.symbols("G_ii E_i^r E_i E_imin E_imax", real=True)
    # the printed hypotheses: E_i in [E_imin, E_imax], EMF magnitudes >= 0; nothing on the sign
    # of G_ii or on where the reference EMF E_i^r lies
    p = Proof("paper-bound", "eqn 12",
              r"$|f_i| \le C_i = (E_{i\max}^2 - E_{i\min}^2)G_{ii} + s_i\max_j 2E_{i\max}E_{j\max}"
              r"(|G_{ij}| + |B_{ij}|)$ for $E_{i\min} \le E_i \le E_{i\max}$",
              hypotheses=(l1 >= 0, l1 <= a2, a2 <= h1, a1 >= 0))
    lo, hi = sp.symbols("E_imin E_imax", nonnegative=True)
    G = sp.Symbol("G_ii", nonnegative=True)
    x, xr = sp.symbols("E_i E_i^r", nonnegative=True)
    # diagonal term, two exhaustive cases on the sign of (E^r)^2 - E^2
    hyps = [G, hi - xr, hi + xr, x - lo, x + lo, hi - x, hi + x, xr - lo, xr + lo]
    c1 = cert.decomposition((hi**2 - lo**2) * G - ((xr**2 - x**2) * G),
                            [(1, [G, hi - xr, hi + xr]), (1, [G, x - lo, x + lo])], hyps)
    c2 = cert.decomposition((hi**2 - lo**2) * G + ((xr**2 - x**2) * G),
                            [(1, [G, hi - x, hi + x]), (1, [G, xr - lo, xr + lo])], hyps)
    p.corrected("$|((E_i^r)^2 - E_i^2)G_{ii}| \\le (E_{i\\max}^2 - E_{i\\min}^2)G_{ii}$ when "
                "$G_{ii} \\ge 0$ and $E_i, E_i^r \\in [E_{i\\min}, E_{i\\max}]$ (both signs)",
                c1.holds and c2.holds, c1.evidence + "; " + c2.evidence)
    g, b, cs, sn = sp.symbols("G B c s", real=True)
    c = cert.identity((g**2 + b**2) * (cs**2 + sn**2) - (g * cs + b * sn)**2, (g * sn - b * cs)**2)
    p.corrected("$|G_{ij}\\cos\\theta + B_{ij}\\sin\\theta| \\le |Y_{ij}|$: "
                "$|Y|^2(\\cos^2+\\sin^2) - (G\\cos + B\\sin)^2 = (G\\sin - B\\cos)^2$",
                c, c.evidence)
    ga, ba = sp.symbols("gA bA", nonnegative=True)
    c = cert.nonnegative((ga + ba)**2 - (ga**2 + ba**2), nonneg=[ga, ba])
    p.corrected("$|Y_{ij}| \\le |G_{ij}| + |B_{ij}|$", c, c.evidence)
    ei, ej, eri, erj, mi, mj = sp.symbols("E_i E_j E_i^r E_j^r E_imax E_jmax", nonnegative=True)
    hy = [mi - eri, mj, eri, mj - erj, mi - ei, ei, mj - ej]
    c = cert.decomposition(2 * mi * mj - eri * erj - ei * ej,
                           [(1, [mi - eri, mj]), (1, [eri, mj - erj]),
                            (1, [mi - ei, mj]), (1, [ei, mj - ej])], hy)
    p.corrected("Per neighbour: $E_i^rE_j^r + E_iE_j \\le 2E_{i\\max}E_{j\\max}$ (so each "
                "neighbour term is at most $2E_{i\\max}E_{j\\max}(|G_{ij}|+|B_{ij}|)$ by the "
                "triangle inequality; summing $s_i$ of them gives at most $s_i\\max_j$)",
                c, c.evidence)
    expr = sp.Abs((a1**2 - a2**2) * Gn) - (h1**2 - l1**2) * Gn
    # the diagonal term under the printed hypotheses only (no sign of G_ii, E_i^r anywhere)
    hyps_printed = [hi - x, hi + x, x - lo, x + lo, xr]
    Gr = sp.Symbol("G_ii", real=True)
    d1 = cert.decomposition((hi**2 - lo**2) * Gr - ((xr**2 - x**2) * Gr),
                            [(1, [Gr, hi - xr, hi + xr]), (1, [Gr, x - lo, x + lo])],
                            hyps_printed)
    p.printed("$|((E_i^r)^2 - E_i^2)G_{ii}| \\le (E_{i\\max}^2 - E_{i\\min}^2)G_{ii}$ under the "
              "printed hypotheses ($E_i \\in [E_{i\\min}, E_{i\\max}]$ only)", d1, d1.evidence)
    if not d1:
        p.refute(Counterexample("$G_{ii} = -1$, no neighbours, $E_i^r = 1$, $E_i = 2$, "
                                "$[E_{i\\min}, E_{i\\max}] = [1, 2]$: $|f_i| - C_i = 6 > 0$",
                                expr, {Gn: -ONE, a1: ONE, a2: 2 * ONE, l1: ONE, h1: 2 * ONE},
                                ">0"))
        p.witness(Counterexample("$G_{ii} = 1$, no neighbours, reference $E_i^r = 3$ outside "
                                 "$[1, 2]$, $E_i = 1$: $|f_i| - C_i = 5 > 0$",
                                 expr, {Gn: ONE, a1: 3 * ONE, a2: ONE, l1: ONE, h1: 2 * ONE},
                                 ">0"))
    p.correct(r"$|f_i| \le C_i$ holds when $G_{ii} \ge 0$ (true for a passive network) and the "
              r"reference EMFs $E^r$ lie in the same intervals as $E$; for any sign of $G_{ii}$ "
              r"use $|G_{ii}|$. A tighter bound uses $|Y_{ij}| = \sqrt{G_{ij}^2+B_{ij}^2}$ in place"
              r" of $|G_{ij}| + |B_{ij}|$, and the exact supremum is given by obligation "
              r"exact-bound.")
    return p.result()


def exact_bound() -> Result:
    """The closed-form supremum of |P_ei^r - P_ei| and its maximiser."""
    p = Proof("exact-bound", "eqn 12 (tightest C_i)",
              r"$\sup|P_{ei}^r - P_{ei}| = \max(|P_{ei}^r - P_{\min}|, |P_{ei}^r - P_{\max}|)$, "
              r"$P_{\max/\min} = \mathrm{ext}_{e\in[E_{i\min},E_{i\max}]}(G_{ii}e^2 \pm S e)$, "
              r"$S = \sum_{j\ne i}E_{j\max}|Y_{ij}|$")
    y, ph, th = sp.symbols("Y phi theta", real=True)
    c = cert.identity(sp.expand_trig(y * sp.cos(ph) * sp.cos(th) + y * sp.sin(ph) * sp.sin(th)),
                      sp.expand_trig(y * sp.cos(th - ph)))
    p.printed("$G\\cos\\theta + B\\sin\\theta = |Y|\\cos(\\theta - \\varphi)$ with "
              "$G = |Y|\\cos\\varphi$, $B = |Y|\\sin\\varphi$", c, c.evidence)
    e_i = sp.Symbol("E_i", nonnegative=True)
    Y = sp.symbols("Y_1 Y_2", nonnegative=True)
    Em = sp.symbols("E_1max E_2max", nonnegative=True)
    Ej = sp.symbols("E_1 E_2", nonnegative=True)
    cj = sp.symbols("c_1 c_2", real=True)  # cos(delta_ij - phi_ij)
    G = sp.Symbol("G_ii", real=True)
    pe = e_i**2 * G + sum(e_i * Ej[j] * Y[j] * cj[j] for j in range(2))
    Smax = sum(Em[j] * Y[j] for j in range(2))
    hyps = [e_i, *Y, *Ej] + [Em[j] - Ej[j] for j in range(2)] + [1 - cj[j] for j in range(2)] \
        + [1 + cj[j] for j in range(2)]
    c = cert.decomposition(G * e_i**2 + e_i * Smax - pe,
                           [(1, [e_i, Y[j], Em[j] - Ej[j]]) for j in range(2)]
                           + [(1, [e_i, Y[j], Ej[j], 1 - cj[j]]) for j in range(2)], hyps)
    p.printed("Upper envelope: $P_{ei} \\le G_{ii}E_i^2 + E_iS$ for all angles and "
              "$E_j \\le E_{j\\max}$", c, c.evidence)
    c = cert.decomposition(pe - (G * e_i**2 - e_i * Smax),
                           [(1, [e_i, Y[j], Em[j] - Ej[j]]) for j in range(2)]
                           + [(1, [e_i, Y[j], Ej[j], 1 + cj[j]]) for j in range(2)], hyps)
    p.printed("Lower envelope: $P_{ei} \\ge G_{ii}E_i^2 - E_iS$", c, c.evidence)
    att = [cert.identity(pe.subs({Ej[0]: Em[0], Ej[1]: Em[1], cj[0]: sg, cj[1]: sg}),
                         G * e_i**2 + sg * e_i * Smax) for sg in (1, -1)]
    p.printed("Attained: $E_j = E_{j\\max}$ and $\\delta_{ij} = \\varphi_{ij}$ (resp. "
              "$\\varphi_{ij} + \\pi$) give equality", all(att), att[0].evidence)
    lo, hi, e = sp.symbols("E_imin E_imax e", nonnegative=True)
    Gp, Sn = sp.Symbol("G_ii", nonnegative=True), sp.Symbol("S", nonnegative=True)
    hp = lambda z: Gp * z**2 + Sn * z  # noqa: E731
    c = cert.decomposition(hp(hi) - hp(e), [(1, [hi - e, Gp, hi + e]), (1, [hi - e, Sn])],
                           [hi - e, Gp, hi + e, Sn])
    p.printed("$\\max_e (G_{ii}e^2 + Se)$ is at $e = E_{i\\max}$ when $G_{ii} \\ge 0$",
              c, c.evidence)
    Gq = sp.Symbol("G_ii", positive=True)
    hm = lambda z: Gq * z**2 - Sn * z  # noqa: E731
    v = Sn / (2 * Gq)
    cases = [
        ("vertex <= E_imin", lambda: cert.decomposition(
            hm(e) - hm(lo), [(1, [e - lo, Gq, e - lo]), (1, [e - lo, 2 * Gq * lo - Sn])],
            [e - lo, Gq, 2 * Gq * lo - Sn])),
        ("vertex inside", lambda: cert.decomposition(hm(e) - hm(v), [(1, [Gq, (e - v)**2])],
                                                     [Gq])),
        ("vertex >= E_imax", lambda: cert.decomposition(
            hm(e) - hm(hi), [(1, [hi - e, Gq, hi - e]), (1, [hi - e, Sn - 2 * Gq * hi])],
            [hi - e, Gq, Sn - 2 * Gq * hi])),
    ]
    c = cert.case_split(cases)
    p.printed("$\\min_e (G_{ii}e^2 - Se)$ for $G_{ii} > 0$: at $E_{i\\min}$, at the interior "
              "vertex $S/(2G_{ii})$, or at $E_{i\\max}$ (exhaustive in the vertex position)",
              c, c.evidence)
    p.note("The range of $P_{ei}$ is the interval $[P_{\\min}, P_{\\max}]$ (continuous image of "
           "a connected set), and $|P^r - P|$ is convex in $P$, so its supremum over the interval "
           "is at an end point", True, "cited: elementary")
    p.finding("Implemented as toolkit.symbolic.bounds.exact_interconnection_bound (numeric, "
              "with maximiser) for real networks.")
    return p.result()


OBLIGATIONS = [
    Obligation("f-expansion", f_expansion),
    Obligation("paper-bound", paper_bound),
    Obligation("exact-bound", exact_bound),
]

if __name__ == "__main__":
    from proofs._common import main

    raise SystemExit(main(OBLIGATIONS))
