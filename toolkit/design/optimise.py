"""Gradient-based multi-start optimisation of a design (scipy's SLSQP), every result checked.

SLSQP (sequential least squares quadratic programming) takes the objective, the inequality
constraints ``c(x) >= 0`` and the bounds of ``x`` with their exact gradients (adjoint
sensitivities, :class:`~toolkit.design.problem.DesignProblem`). Multi-start: a few iterations
from every starting point (the controller's defaults, a low-gain and a high-gain point, then
log-uniform random points of the box), then the best of them (feasible first, then by
objective) continued to convergence.

A result is used only after it is checked:

- SLSQP's status: 0 is convergence (the KKT conditions to its tolerance); the iteration limit
  (9) is accepted as *not converged* and said so; any other status (incompatible constraints,
  a failed line search) is recorded with its message;
- the residuals: the largest constraint violation and bound violation at the returned point,
  recomputed (not taken from the solver);
- a feasible point is required: among all points evaluated from every start, the best feasible
  one is returned when the last iterate is not feasible; none feasible is a failed design
  (:class:`DesignFailed`).

The a posteriori check of the final, rounded values (a tighter integration, the applied loop,
the certificate) is :mod:`toolkit.design.design`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolkit.design.problem import DesignProblem, Evaluation

__all__ = ["DesignFailed", "LocalResult", "OptimisationResult", "multistart", "solve_local",
           "starting_points"]

STATUS_CONVERGED = 0
STATUS_ITERATIONS = 9
TOLERANCE = 1e-6
"""SLSQP's tolerance on the objective (the objective is normalised to about 1)."""


class DesignFailed(RuntimeError):
    """No feasible design was found (the message says what was tried)."""


@dataclass(frozen=True)
class LocalResult:
    """One local SLSQP run, checked.

    Attributes
    ----------
    start : str
        Which starting point.
    x : numpy.ndarray
        The returned point (the best feasible point the run evaluated if its last iterate is
        not feasible).
    objective : float
        The objective there.
    status : int
        SLSQP's exit status (0 converged, 9 iteration limit).
    message : str
        SLSQP's message.
    iterations : int
        SLSQP iterations.
    violation : float
        Largest constraint violation at ``x`` (recomputed), >= 0.
    bound_violation : float
        Largest violation of the bounds at ``x``.
    feasible : bool
        No violation (1e-9) and the runs completed.
    """

    start: str
    x: np.ndarray
    objective: float
    status: int
    message: str
    iterations: int
    violation: float
    bound_violation: float
    feasible: bool

    @property
    def converged(self) -> bool:
        """SLSQP converged (status 0) at a feasible point."""
        return self.status == STATUS_CONVERGED and self.feasible


@dataclass(frozen=True)
class OptimisationResult:
    """The multi-start's outcome.

    Attributes
    ----------
    best : LocalResult
        The final local run (from the best start), checked.
    screens : list of LocalResult
        The short runs from every start.
    evaluations, gradients, failures : int
        Objective evaluations, gradient evaluations and failed simulations, over all runs.
    """

    best: LocalResult
    screens: list[LocalResult]
    evaluations: int
    gradients: int
    failures: int


def starting_points(problem: DesignProblem, count: int, seed: int = 0
                    ) -> list[tuple[str, np.ndarray]]:
    """``count`` named starting points (module docstring), inside the bounds."""
    space = problem.space
    lo = np.array([b[0] for b in space.bounds()])
    hi = np.array([b[1] for b in space.bounds()])
    default = space.pack(problem.start)
    points = [("defaults", default)]
    gain = np.array([name in ("k1", "k2") for name, _ in space.free])
    for label, scale in (("low gains", 0.1), ("high gains", 3.0)):
        x = default.copy()
        x[gain] += math.log(scale)
        points.append((label, np.clip(x, lo, hi)))
    rng = np.random.default_rng(seed)
    while len(points) < count:
        points.append((f"random {len(points) - 2}", lo + (hi - lo) * rng.random(lo.size)))
    return points[:count]


def _violation(problem: DesignProblem, x: np.ndarray) -> tuple[Evaluation, float, float]:
    ev = problem.evaluate(x)
    violation = float(max(0.0, -float(np.min(ev.constraints)))) if ev.constraints.size else 0.0
    bounds = problem.space.bounds()
    bound_violation = max((max(b[0] - xi, xi - b[1], 0.0) for xi, b in zip(x, bounds,
                                                                         strict=True)),
                          default=0.0)
    return ev, violation, float(bound_violation)


def solve_local(problem: DesignProblem, x0: np.ndarray, iterations: int, start: str = ""
                ) -> LocalResult:
    """SLSQP from ``x0`` for at most ``iterations`` iterations, the result checked."""
    from scipy.optimize import minimize

    trail: list[np.ndarray] = []

    def fun(x: np.ndarray) -> float:
        trail.append(np.array(x, dtype=float))
        return problem.evaluate(x).objective

    def jac(x: np.ndarray) -> np.ndarray:
        return problem.gradient(x)[0]

    constraints = [{"type": "ineq", "fun": lambda x: problem.evaluate(x).constraints,
                    "jac": lambda x: problem.gradient(x)[1]}]
    bounds = problem.space.bounds()
    if problem.space.size == 0:
        ev, violation, _ = _violation(problem, np.zeros(0))
        return LocalResult(start, np.zeros(0), ev.objective, STATUS_CONVERGED,
                           "nothing to optimise (every variable is fixed)", 0, violation, 0.0,
                           ev.feasible)
    result = minimize(fun, np.clip(x0, [b[0] for b in bounds], [b[1] for b in bounds]),
                      jac=jac, method="SLSQP", bounds=bounds, constraints=constraints,
                      options={"maxiter": int(iterations), "ftol": TOLERANCE})
    x = np.clip(np.asarray(result.x, dtype=float), [b[0] for b in bounds],
                [b[1] for b in bounds])
    ev, violation, bound_violation = _violation(problem, x)
    if not ev.feasible:  # fall back on the best feasible point this run evaluated
        feasible = [problem.evaluate(p) for p in trail if problem.evaluate(p).feasible]
        if feasible:
            best = min(feasible, key=lambda e: e.objective)
            x = best.x
            ev, violation, bound_violation = _violation(problem, x)
    return LocalResult(start, x, ev.objective, int(result.status), str(result.message),
                       int(getattr(result, "nit", 0)), violation, bound_violation, ev.feasible)


def _rank(result: LocalResult) -> tuple[int, float]:
    return (0 if result.feasible else 1,
            result.objective if result.feasible else result.violation)


def multistart(problem: DesignProblem, starts: int, screen_iterations: int, iterations: int,
               seed: int = 0, points: list[tuple[str, np.ndarray]] | None = None
               ) -> OptimisationResult:
    """Short runs from every start, the best continued (module docstring).

    Raises
    ------
    DesignFailed
        When no start reaches a feasible point.
    """
    points = points if points is not None else starting_points(problem, starts, seed)
    screens: list[LocalResult] = []
    if screen_iterations > 0 and len(points) > 1:
        for label, x0 in points:
            screens.append(solve_local(problem, x0, screen_iterations, label))
        chosen = min(screens, key=_rank)
        x0, label = chosen.x, chosen.start
    else:
        label, x0 = points[0]
    best = solve_local(problem, x0, iterations, label)
    if not best.feasible:
        candidates = [s for s in screens if s.feasible]
        if candidates:
            best = min(candidates, key=_rank)
    if not best.feasible:
        raise DesignFailed(
            f"no feasible design from {len(points)} starting points: the smallest constraint "
            f"violation reached is {min(r.violation for r in [best, *screens]):.3g} (an "
            "admissible-region margin in pu s/rad, or the clipped excess's log-ratio); widen "
            "the gain box, the damping range or the largest clipped excess")
    return OptimisationResult(best, screens, problem.evaluations, problem.gradients,
                              problem.failures)
