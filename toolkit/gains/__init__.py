"""Admissible gain regions and certified decay rates (Theorem 1 with unknown damping).

- :mod:`toolkit.gains.region`: the exact region, the paper's claimed one, LMIs.
- :mod:`toolkit.gains.decay`: closed-form and SDP decay rates, exact certificates.
- :mod:`toolkit.gains.plot`: figures of the regions.
- :mod:`toolkit.gains.report`: everything per machine (``grac gains``).
"""

from toolkit.gains.decay import (
    OptimalDecay,
    certify_decay,
    decay_rate,
    decay_rate_sdp,
    optimal_decay,
    optimal_decay_sdp,
    paper_rate,
)
from toolkit.gains.region import (
    DEFAULT_K_MAX,
    GainProblem,
    admissible,
    exact_admissible,
    gain_problem,
    k2_infimum,
    paper_admissible,
    region_lmis,
)
from toolkit.gains.report import gain_report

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
