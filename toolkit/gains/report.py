"""Gain regions, gains and certified V_1 dissipation rates of every machine: ``grac gains``.

Units: gains in pu/rad and pu s/rad (system base, with the machine-base values beside them),
damping in pu s/rad (system base) and pu power per pu speed (machine base), rates in 1/s. The
rate ``alpha`` is the certified dissipation rate of V_1 in dV/dt (``dV/dt <= -alpha V_1``), not
an exponential decay rate of the closed loop (V_2 decays at no certified rate).
"""

from __future__ import annotations

from toolkit.bounds.exact_arithmetic import round_down
from toolkit.gains.decay import certify_decay, decay_rate, optimal_decay, paper_rate
from toolkit.gains.region import GainProblem, region_description

__all__ = ["gain_report"]


def gain_report(problem: GainProblem) -> list[dict]:
    """One JSON-ready record per machine.

    Fields: ``bus``, ``M``, ``D`` (system base), ``d_lo``/``d_hi`` (pu s/rad) and
    ``d_lo_pu``/``d_hi_pu`` (machine base), ``region`` (see
    :func:`~toolkit.gains.region.region_description`), ``k1``, ``k2`` (the gains maximising
    ``alpha``, system base) and ``k1_pu``, ``k2_pu`` (machine base), ``k1_max``, ``k2_max``,
    ``alpha`` (certified V_1 dissipation rate, 1/s, a rational just below the optimum, as a float
    rounded down), ``alpha_float`` (the optimum found), ``alpha_cap`` (``2 D / M``, the supremum
    over all gains), ``paper_lambda1`` (eqn 20's rate at the same gains), ``verified``.
    """
    opt = optimal_decay(problem.M, problem.D, problem.d_lo, problem.d_hi, problem.k1_max,
                        problem.k2_max)
    lam1 = paper_rate(opt.k1, opt.k2, problem.M, problem.D, problem.d_lo, problem.d_hi)
    out = []
    for k in range(len(problem)):
        M, D = float(problem.M[k]), float(problem.D[k])
        d_lo, d_hi = float(problem.d_lo[k]), float(problem.d_hi[k])
        ok, aq, k1q, k2q = certify_decay(float(opt.alpha[k]), float(opt.k1[k]),
                                         float(opt.k2[k]), M, D, d_lo, d_hi)
        rating = float(problem.k1_max[k] / problem.k_max_pu)
        k1, k2 = float(k1q), float(k2q)
        out.append({
            "bus": int(problem.bus[k]),
            "M": M,
            "D": D,
            "M_over_D": M / D,
            "d_lo": d_lo,
            "d_hi": d_hi,
            "d_lo_pu": problem.d_lo_pu,
            "d_hi_pu": problem.d_hi_pu,
            "region": region_description(problem, k),
            "k1": k1,
            "k2": k2,
            "k1_pu": k1 / rating,
            "k2_pu": k2 / rating,
            "k1_max": float(problem.k1_max[k]),
            "k2_max": float(problem.k2_max[k]),
            "alpha": round_down(aq) if ok else None,
            "alpha_float": float(decay_rate(k1, k2, M, D, d_lo, d_hi)),
            "alpha_cap": 2 * D / M,
            "paper_lambda1": float(lam1[k]),
            "verified": bool(ok),
            "reason": "" if ok else (
                "no gains within the gain bound k_max are admissible for this damping range"
                if not float(opt.alpha[k]) > 0 else
                "the exact check of the decay certificate failed"),
        })
    return out
