"""Admissible gain regions and certified V_1 dissipation rates (Theorem 1, unknown damping).

- :mod:`toolkit.gains.region`: the exact region, the paper's claimed one, LMIs.
- :mod:`toolkit.gains.decay`: closed-form and SDP V_1 dissipation rates (``dV/dt <=
  -alpha V_1``; not decay rates of the state), exact certificates.
- :mod:`toolkit.gains.plot`: figures of the regions.
- :mod:`toolkit.gains.report`: everything per machine (``grac gains``).
"""

from toolkit.lazy import lazy_exports

__all__ = [
    "DEFAULT_K_MAX",
    "GainProblem",
    "gain_problem",
    "admissible",
    "exact_admissible",
    "paper_admissible",
    "k2_infimum",
    "region_lmis",
    "decay_rate",
    "paper_rate",
    "OptimalDecay",
    "optimal_decay",
    "optimal_decay_sdp",
    "decay_rate_sdp",
    "certify_decay",
    "gain_report",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "OptimalDecay": "toolkit.gains.decay",
    "certify_decay": "toolkit.gains.decay",
    "decay_rate": "toolkit.gains.decay",
    "decay_rate_sdp": "toolkit.gains.decay",
    "optimal_decay": "toolkit.gains.decay",
    "optimal_decay_sdp": "toolkit.gains.decay",
    "paper_rate": "toolkit.gains.decay",
    "DEFAULT_K_MAX": "toolkit.gains.constants",
    "GainProblem": "toolkit.gains.region",
    "admissible": "toolkit.gains.region",
    "exact_admissible": "toolkit.gains.region",
    "gain_problem": "toolkit.gains.region",
    "k2_infimum": "toolkit.gains.region",
    "paper_admissible": "toolkit.gains.region",
    "region_lmis": "toolkit.gains.region",
    "gain_report": "toolkit.gains.report",
})
