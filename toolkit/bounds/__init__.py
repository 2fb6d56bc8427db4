"""Interconnection bounds ``|f_i(x)| <= C_i`` (eqn 12): the paper's formula, the exact global
supremum and verified regional bounds by SDP.

- :mod:`toolkit.bounds.problem`: the data (reduced network, EMF box, reference state).
- :mod:`toolkit.bounds.paper`: the paper's ``C_i``.
- :mod:`toolkit.bounds.exact`: the exact global supremum with its maximiser.
- :mod:`toolkit.bounds.formulation`: the regional problem as a real QCQP.
- :mod:`toolkit.bounds.regional`: its SDP bound (cvxpy + Clarabel), exact certificates and a
  feasible lower bound.
- :mod:`toolkit.bounds.exact_arithmetic`: dyadic rationals, Bareiss elimination.
- :mod:`toolkit.bounds.report`: all bounds of every machine in one record.
"""

from toolkit.lazy import lazy_exports

__all__ = [
    "BoundProblem",
    "bound_problem",
    "paper_bounds",
    "coupling_counts",
    "ExactResult",
    "exact_bounds",
    "QuadraticModel",
    "quadratic_model",
    "RegionalSolver",
    "RegionalResult",
    "SideResult",
    "regional_bounds",
    "verify_certificate",
    "machine_bounds",
    "comparison_table",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "ExactResult": "toolkit.bounds.exact",
    "exact_bounds": "toolkit.bounds.exact",
    "QuadraticModel": "toolkit.bounds.formulation",
    "quadratic_model": "toolkit.bounds.formulation",
    "coupling_counts": "toolkit.bounds.paper",
    "paper_bounds": "toolkit.bounds.paper",
    "BoundProblem": "toolkit.bounds.problem",
    "bound_problem": "toolkit.bounds.problem",
    "RegionalResult": "toolkit.bounds.regional",
    "RegionalSolver": "toolkit.bounds.regional",
    "SideResult": "toolkit.bounds.regional",
    "regional_bounds": "toolkit.bounds.regional",
    "verify_certificate": "toolkit.bounds.regional",
    "comparison_table": "toolkit.bounds.report",
    "machine_bounds": "toolkit.bounds.report",
})
