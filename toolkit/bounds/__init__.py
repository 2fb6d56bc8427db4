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

from toolkit.bounds.exact import ExactResult, exact_bounds
from toolkit.bounds.formulation import QuadraticModel, quadratic_model
from toolkit.bounds.paper import coupling_counts, paper_bounds
from toolkit.bounds.problem import BoundProblem, bound_problem
from toolkit.bounds.regional import (
    RegionalResult,
    RegionalSolver,
    SideResult,
    regional_bounds,
    verify_certificate,
)
from toolkit.bounds.report import comparison_table, machine_bounds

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
