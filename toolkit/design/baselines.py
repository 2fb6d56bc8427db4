"""The controllers a design is compared with: the defaults, the paper's rule, the stabiliser.

- **default**: the controller's declared constants (``toolkit.model.parameters``): ``k1 = k2 = 1``,
  ``epsilon = 0.1 rad``, ``beta = 0.2 1/s``, ``C_max = 10 pu``. Below every ne39 bound ``C_i``:
  not a certified loop.
- **the paper's rule**: what Jiang et al. prescribe, and no more. The paper gives no values for
  its simulations (section 4 names neither gains nor constants); Theorem 1 asks for ``k1, k2 > 0``
  ("the only constraint ... is that they must be positive. Thus no tuning is required", remark
  iii), with an unknown damping ``k2 > |d|`` (its eqn 29 condition), and ``C_max`` "any constant
  greater than the upper bound of C_i" with ``C_i`` its eqn 12. So: ``k1 = k2 = 1`` (the
  defaults; any positive value satisfies the rule), ``k2`` raised to ``1.05 max |d|`` where the
  damping range asks for more, the smoothing constants at their defaults, and ``C_max`` = 1.05
  times the largest eqn-12 bound over the design scenarios' networks, rounded up to three digits
  (the certificate's own rule for "greater than the bound"). It is certifiable (eqn 12 bounds the
  exact supremum) but asks for an authority of four to eleven ratings on ne39.
- **stabiliser**: a conventional speed-feedback stabiliser ``P_m = P_m^d - K omega``
  (:mod:`toolkit.design.stabiliser` tunes ``K``).
- **open loop**: no control (``P_m = P_m^d``).

Each is a :class:`ControllerSpec`: a control and its parameters for
:func:`~toolkit.model.closed_loop.closed_loop`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from toolkit.design.variables import VARIABLES
from toolkit.network.operating_point import OperatingPoint

__all__ = ["ControllerSpec", "default_controller", "designed_controller", "open_loop",
           "paper_rule", "round_values"]


@dataclass(frozen=True)
class ControllerSpec:
    """A controller to simulate: its name, control and closed-loop parameters.

    Attributes
    ----------
    name : str
        ``default``, ``paper's rule``, ``designed``, ``stabiliser`` or ``open loop``.
    control : str
        ``adaptive``, ``stabiliser`` or ``none``.
    parameters : dict
        Keyword arguments of :func:`~toolkit.model.closed_loop.closed_loop` (per-machine arrays
        or numbers: ``k1``, ``k2``, ``epsilon``, ``beta``, ``c_max``, ``k_stab``).
    note : str
        How it was chosen, in words.
    """

    name: str
    control: str
    parameters: Mapping[str, np.ndarray | float] = field(default_factory=dict)
    note: str = ""

    def values(self, n: int) -> dict[str, np.ndarray]:
        """The five designed parameters per machine (adaptive controllers)."""
        from toolkit.model.parameters import controller_values

        given = {k: v for k, v in self.parameters.items() if k in VARIABLES}
        full = controller_values(n, **given)
        return {k: full[k] for k in VARIABLES}


def default_controller() -> ControllerSpec:
    """The controller's declared constants."""
    return ControllerSpec("default", "adaptive", {}, "the declared defaults: k1 = k2 = 1, "
                          "epsilon = 0.1 rad, beta = 0.2 1/s, C_max = 10 pu")


def _round_up_3(value: float) -> float:
    from toolkit.certificates.build import _round_up_sig

    return _round_up_sig(value, 3)


def paper_rule(op: OperatingPoint, scenarios: Sequence[str], d_lo: np.ndarray,
               d_hi: np.ndarray) -> ControllerSpec:
    """The paper's rule (module docstring) on the design scenarios' networks.

    ``d_lo``, ``d_hi``: the damping deviation range per controlled machine, pu s/rad.
    """
    from toolkit.bounds.paper import paper_bounds
    from toolkit.bounds.problem import bound_problem

    dynamic = np.asarray(op.case.dynamic)
    bounds = np.array([paper_bounds(bound_problem(op, scenario=s))[dynamic] for s in scenarios])
    c_max = np.array([_round_up_3(1.05 * c) for c in bounds.max(axis=0)])
    k2 = np.maximum(1.0, 1.05 * np.maximum(np.abs(d_lo), np.abs(d_hi)))
    return ControllerSpec(
        "paper's rule", "adaptive", {"k1": np.ones(k2.size), "k2": k2, "c_max": c_max},
        "k1 = k2 = 1 (Theorem 1: any positive gains; k2 > |d| with an unknown damping), "
        "epsilon and beta the defaults, C_max = 1.05 x the paper's eqn-12 bound (largest over "
        "the design scenarios), 3 digits up")


def designed_controller(values: Mapping[str, np.ndarray]) -> ControllerSpec:
    """The designed values as a controller."""
    return ControllerSpec("designed", "adaptive", {k: np.asarray(values[k], dtype=float)
                                                   for k in VARIABLES}, "the design")


def open_loop() -> ControllerSpec:
    """No control."""
    return ControllerSpec("open loop", "none", {}, "P_m = P_m^d")


def round_values(values: Mapping[str, np.ndarray], lower: Mapping[str, np.ndarray],
                 upper: Mapping[str, np.ndarray], digits: int = 4) -> dict[str, np.ndarray]:
    """Values rounded to ``digits`` significant digits, as the floats of those decimals, within
    their bounds: ``c_max`` rounded up (it must stay above the bound it was designed to exceed)
    unless that leaves its upper bound, then down; the others to the nearest, moved back into
    their bounds. A value whose rounding cannot stay inside keeps its unrounded value."""
    from toolkit.certificates.build import _round_up_sig

    out = {}
    for name, v in values.items():
        v = np.asarray(v, dtype=float)
        lo, hi = np.asarray(lower[name], dtype=float), np.asarray(upper[name], dtype=float)
        rounded = []
        for x, a, b in zip(v, lo, hi, strict=True):
            nearest = float(f"{float(x):.{digits}g}")
            if name == "c_max":
                up = _round_up_sig(float(x), digits)
                exponent = math.floor(math.log10(float(x))) - digits + 1
                down = float(f"{math.floor(float(x) / 10.0**exponent)}e{exponent}")
                down = down if down <= x else float(x)
                choice = up if up <= b else (down if a <= down <= b else float(x))
            else:
                choice = nearest if a <= nearest <= b else float(x)
            rounded.append(choice)
        out[name] = np.array(rounded)
    return out
