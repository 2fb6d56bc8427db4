"""The exact global supremum of ``|P_ei^r - P_ei|``, checked through the network equations.

The supremum over all rotor angles and EMFs in their intervals is
:func:`toolkit.symbolic.bounds.exact_interconnection_bound` (proved in ``proofs/``). Here it is
applied to a :class:`~toolkit.bounds.problem.BoundProblem`, its maximiser is moved to the frame
of the fixed node (an infinite bus keeps its angle) and evaluated through
:meth:`BoundProblem.electrical_power` (eqn 2): the bound is reported as verified only when the
maximiser is admissible and attains it.

With more than one fixed node the angles are not all free, so the global supremum is still an
upper bound but need not be attained; such a result is reported unverified (``attained`` false).

Units: pu, rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.bounds.problem import BoundProblem
from toolkit.symbolic.bounds import exact_interconnection_bound, quadratic_extremum

__all__ = ["ExactResult", "exact_bounds"]

#: relative tolerance of the check that the maximiser attains the supremum
ATTAIN_RTOL = 1e-9


@dataclass(frozen=True)
class ExactResult:
    """The exact supremum for one node, with its maximiser and the check.

    Attributes
    ----------
    index, bus : int
        Node index and case bus number.
    supremum : float
        ``sup |P_ei^r - P_ei|`` over all angles and the EMF box (pu).
    P_ref, P_min, P_max : float
        Reference power and the range of ``P_ei`` (pu).
    E, delta : numpy.ndarray
        The maximising EMFs (pu) and absolute rotor angles (rad).
    value_at_maximiser : float
        ``|P_ei^r - P_ei|`` at the maximiser through the network equations (pu).
    attained : bool
        The maximiser is admissible and attains the supremum (relative 1e-9).
    """

    index: int
    bus: int
    supremum: float
    P_ref: float
    P_min: float
    P_max: float
    E: np.ndarray
    delta: np.ndarray
    value_at_maximiser: float
    attained: bool


def exact_bounds(problem: BoundProblem) -> list[ExactResult]:
    """The exact supremum for every controlled node of the problem.

    Examples
    --------
    >>> from toolkit.cases import load_case
    >>> from toolkit.network import operating_point
    >>> from toolkit.bounds.problem import bound_problem
    >>> r = exact_bounds(bound_problem(operating_point(load_case("smib"))))
    >>> bool(r[0].attained)
    True
    """
    P_ref = problem.P_ref
    fixed = np.flatnonzero(problem.fixed)
    out = []
    for i in problem.controlled:
        i = int(i)
        p_ref = float(P_ref[i])
        if problem.coupled(i).size == 0:
            # nothing coupled (one machine, or a node cut off in the reduced network):
            # P_ei = E_i^2 G_ii depends on no angle. Evaluate P_ei^r the way the range is
            # evaluated, so that a fixed EMF gives exactly 0 and not the round-off between two
            # formulas for the same number (which made C_paper = 0 look "below" C_exact).
            p_ref, _ = quadratic_extremum(float(problem.G[i, i]), 0.0, float(problem.E_ref[i]),
                                          float(problem.E_ref[i]), True)
        b = exact_interconnection_bound(i, problem.G[i], problem.B[i], problem.E_min,
                                        problem.E_max, P_ref=p_ref)
        delta = np.asarray(b.delta, dtype=float).copy()
        if fixed.size:
            k = int(fixed[0])
            delta = delta - delta[k] + problem.delta_ref[k]
        E = np.asarray(b.E, dtype=float)
        value = abs(p_ref - float(problem.electrical_power(E, delta)[i]))
        admissible = bool(np.all(E >= problem.E_min) and np.all(E <= problem.E_max)
                          and np.allclose(delta[fixed], problem.delta_ref[fixed], rtol=0,
                                          atol=1e-12))
        attained = admissible and abs(value - b.supremum) <= ATTAIN_RTOL * max(1.0, b.supremum)
        out.append(ExactResult(i, problem.buses[i], float(b.supremum), p_ref,
                               float(b.P_min), float(b.P_max), E, delta, value, attained))
    return out
