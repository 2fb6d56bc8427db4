"""The paper's interconnection bound ``C_i`` (eqn 12), on a :class:`BoundProblem`.

``C_i = (E_imax^2 - E_imin^2) G_ii + s_i max_j 2 E_imax E_jmax (|G_ij| + |B_ij|)`` with ``s_i``
the number of nodes coupled to node ``i`` in the reduced network (a Kron-reduced network is
usually dense, so ``s_i = n - 1``). The formula is :func:`toolkit.symbolic.bounds.paper_bound`;
it is a valid bound when ``G_ii >= 0`` and ``E^r`` lies in the EMF box (docs/proofs.md,
obligation paper-bound). Units: pu.
"""

from __future__ import annotations

import numpy as np

from toolkit.bounds.problem import BoundProblem
from toolkit.symbolic.bounds import paper_bound

__all__ = ["paper_bounds", "coupling_counts"]


def paper_bounds(problem: BoundProblem) -> np.ndarray:
    """The paper's ``C_i`` (pu) for every node (``nan`` for fixed nodes, which have none)."""
    out = np.full(problem.n, np.nan)
    for i in problem.controlled:
        out[i] = paper_bound(int(i), problem.G[i], problem.B[i], problem.E_min, problem.E_max)
    return out


def coupling_counts(problem: BoundProblem) -> np.ndarray:
    """``s_i``: the number of nodes coupled to each node in the reduced network."""
    return np.array([len(problem.coupled(i)) for i in range(problem.n)], dtype=int)
