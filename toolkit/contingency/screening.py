"""A floating-point screen of the certificate's conditions on many post-outage networks.

For cases too large for an exact certificate per contingency (the trusted base's rational
arithmetic is O(N^2) per network: about two minutes at 510 machines), a study screens each
post-outage network instead: the global bound C_i of every machine (the closed form of
:func:`toolkit.bounds.exact.exact_bounds`, vectorised: :func:`global_bounds`) on the network
reduced by a rank-2 update (:class:`toolkit.network.outages.OutageReduction`), then the
conditions that depend on it
(``C_max > C_i``, ``C_hat(t0) < C_max``) and, once per study, the gain conditions (P_i and
Q'_i positive definite at both ends of the damping range, k1 > 0, epsilon, beta > 0). A row
screened this way says ``certificate_method = "screen"``: it is a floating-point evaluation with
a relative margin of 1e-9 on every strict inequality, not a certificate; ``certify`` on the same
scenario gives the exact one.

Regional bounds (an angle region) are not screened: they need the exact certificates.

Complexity: build O(one sparse LU of the eliminated network); per outage O(solves + N^2).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from toolkit.errors import InputError

__all__ = ["MARGIN", "Screen", "global_bounds"]

MARGIN = 1e-9
"""Relative margin of every strict inequality of the screen."""


def global_bounds(problem) -> np.ndarray:  # noqa: ANN001 - BoundProblem
    """The exact global bound C_i of every controlled node, vectorised, in floating point (pu).

    The closed form of :func:`toolkit.bounds.exact.exact_bounds` (its supremum, without the
    maximisers): over all angles each mutual term of ``P_ei`` ranges over ``+-E_i E_j |Y_ij|``,
    so ``P_ei`` ranges over the extrema of ``G_ii e^2 +- S_i e`` for ``e`` in ``[E_min_i,
    E_max_i]`` with ``S_i = sum_{j != i} E_max_j |Y_ij|``, and ``C_i = max(P_ei^r - P_min,
    P_max - P_ei^r)``. O(N^2) time in a few array operations.
    """
    from toolkit.network.electrical_power import electrical_power

    Y = np.asarray(problem.Y, dtype=complex)
    G = Y.real
    magnitude = np.abs(Y)
    np.fill_diagonal(magnitude, 0.0)
    S = magnitude @ np.asarray(problem.E_max, dtype=float)
    a = np.diag(G)
    lo, hi = np.asarray(problem.E_min, dtype=float), np.asarray(problem.E_max, dtype=float)

    def extremum(b: np.ndarray, maximise: bool) -> np.ndarray:
        values = [a * lo * lo + b * lo, a * hi * hi + b * hi]
        with np.errstate(divide="ignore", invalid="ignore"):
            vertex = np.where(a != 0, -b / (2 * a), lo)
        inside = (vertex > lo) & (vertex < hi)
        values.append(np.where(inside, a * vertex * vertex + b * vertex, values[0]))
        stack = np.vstack(values)
        return stack.max(axis=0) if maximise else stack.min(axis=0)

    p_min, p_max = extremum(-S, False), extremum(S, True)
    p_ref = electrical_power(G, Y.imag, np.asarray(problem.E_ref, dtype=float),
                             np.asarray(problem.delta_ref, dtype=float))
    C = np.maximum(np.maximum(p_ref - p_min, p_max - p_ref), 0.0)
    return C[problem.controlled]


def _above(a: float | np.ndarray, b: float | np.ndarray) -> np.ndarray:
    """``a > b`` with the relative margin :data:`MARGIN`."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a - b > MARGIN * np.maximum(1.0, np.maximum(np.abs(a), np.abs(b)))


class Screen:
    """The screen of one study: gains checked once, then one call per post-fault network.

    Parameters
    ----------
    op : OperatingPoint
        The pre-fault operating point (the reference state of every bound).
    options : CertifyOptions
        The certificate options of the study.

    Raises
    ------
    InputError
        With an angle region: regional bounds are not screened.
    """

    def __init__(self, op, options) -> None:  # noqa: ANN001 - OperatingPoint, CertifyOptions
        from toolkit.bounds.problem import bound_problem
        from toolkit.certificates.build import controller

        if options.theta_deg is not None:
            raise InputError("the floating-point screen computes global bounds only: a study "
                             "with an angle region needs the exact certificates")
        self.op = op
        self.options = options
        self.base = bound_problem(op, emf_band=options.emf_band)
        self._reduction = None
        self._outages: dict[str, object] | None = None
        ctl = controller(op.case, options)
        gp, k1, k2 = ctl.gains, ctl.k1, ctl.k2
        self.buses = np.asarray(gp.bus, dtype=int)
        M, D = gp.M, gp.D
        failures = []
        for label, d in (("d_lo", gp.d_lo), ("d_hi", gp.d_hi)):
            # Q'_i = [[k1, d/2], [d/2, (k2 + d) M/D]] positive definite
            ok = _above(k1, 0) & _above(4 * M * k1 * (k2 + d), D * d * d)
            failures += [f"bus {b}: Q'_i positive definite at {label} fails"
                         for b in self.buses[~ok]]
        # P_i = [[D + k2 + (M/D) k1, M], [M, M^2/D]] positive definite
        p11 = D + k2 + (M / D) * k1
        ok = _above(p11, 0) & _above(p11 * M * M / D, M * M)
        failures += [f"bus {b}: P_i positive definite fails" for b in self.buses[~ok]]
        if not (np.all(ctl.epsilon > 0) and np.all(ctl.beta > 0)):
            failures.append("epsilon > 0 and beta > 0 fails")
        self.gain_failures = failures

    def _reduced(self, scenario) -> np.ndarray:  # noqa: ANN001 - Scenario
        trips = scenario.post_fault.trips
        if not trips:
            return self.base.Y
        if len(trips) == 1:
            from toolkit.network.outages import OutageReduction

            if self._outages is None:
                self._reduction = OutageReduction(self.op)
                self._outages = {o.label: o for o in self._reduction.outages}
            trip = trips[0]
            outage = self._outages.get(trip.label)
            if outage is not None:
                if outage.island_reason:
                    raise InputError(outage.island_reason)
                return self._reduction.reduced(outage)
        return np.asarray(self.op.reduce(scenario.post_fault).Y, dtype=complex)

    def status(self, scenario) -> dict:  # noqa: ANN001 - Scenario
        """The certificate columns of a row for the post-fault network of ``scenario``."""
        from toolkit.certificates.build import c_hat_start_of, c_max_of

        problem = replace(self.base, Y=self._reduced(scenario), label=scenario.name)
        C = global_bounds(problem)
        buses = np.asarray(problem.buses)[problem.controlled]
        if not np.all(np.isfinite(C)):
            raise InputError(f"the bound of the network after {scenario.name!r} is not finite")
        c_max = c_max_of(self.options, C)
        failures = list(self.gain_failures)
        bad = ~_above(c_max, C)
        failures += [f"bus {bus}: C_max > C_i fails" for bus in buses[bad]]
        c_hat0 = c_hat_start_of(self.options, C)
        bad = ~(_above(c_max, c_hat0) & (c_hat0 >= 0))
        failures += [f"bus {bus}: 0 <= C_hat(t0) < C_max fails" for bus in buses[bad]]
        k = int(np.argmax(C))
        return {
            "certificate_holds": not failures,
            "certificate_failure": failures[0] if failures else None,
            "largest_c_pu": float(C[k]),
            "largest_c_bus": int(buses[k]),
            "c_i_pu": [float(c) for c in C],
            "certificate_method": "screen",
        }
