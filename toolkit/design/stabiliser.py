"""The anchor: a conventional speed-feedback stabiliser tuned as a power engineer would, and modes.

The stabiliser is ``P_m = P_m^d - K omega`` on every machine (``toolkit.model.controllers``),
``K`` from ``k_stab`` in pu power per pu speed on each machine's own base: one common value is a
uniform droop ``1 / k_stab``. A power engineer tunes such a loop on its electromechanical modes:
the least damped oscillatory mode of the linearised system at its operating point must reach a
damping ratio target, with the smallest gain that does (the gain costs control effort and
amplifies measurement noise). The target here is **10 %**, twice the 5 % minimum most grid
codes and planning criteria ask for, so the anchor is a well-damped loop, not a marginal one.
:func:`tune_stabiliser` finds the gain by bisection on the linearisation (exact Jacobian,
:func:`toolkit.linear.linearise.linearise`); ne39 reaches 10 % at ``k_stab`` about 11 (a 9 %
droop; the toolkit's default 20, a 5 % droop, gives about 18 %).

:func:`loop_modes` summarises any loop's modes: the damping ratio of the least damped
oscillatory mode (the angle-reference mode, zero for a system without an infinite bus, is left
out) and the slowest decay rate (the largest real part of the others), which a damping ratio
misses when the slow modes are real (the adaptive loop's ``dP_hat`` integrator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolkit.errors import InputError
from toolkit.network.operating_point import OperatingPoint

__all__ = ["DAMPING_TARGET", "LoopModes", "StabiliserTuning", "loop_modes", "tune_stabiliser"]

DAMPING_TARGET = 0.10
"""The damping ratio the stabiliser is tuned to (its least damped oscillatory mode)."""


@dataclass(frozen=True)
class LoopModes:
    """The modes of a linearised loop, summarised.

    Attributes
    ----------
    zeta_min : float
        Damping ratio of the least damped oscillatory mode (1 when every mode is real).
    freq_hz : float
        Its frequency, Hz (0 when every mode is real).
    dominant : tuple of int
        Its dominant machines' buses.
    slowest_real : float
        The largest real part of the modes (the reference mode left out), 1/s (< 0: stable).
    oscillatory : int
        How many oscillatory modes there are.
    """

    zeta_min: float
    freq_hz: float
    dominant: tuple[int, ...]
    slowest_real: float
    oscillatory: int

    def as_json(self) -> dict:
        """The summary as a JSON-ready dict."""
        return {"zeta_min": self.zeta_min, "freq_hz": self.freq_hz,
                "dominant": list(self.dominant), "slowest_real": self.slowest_real,
                "oscillatory": self.oscillatory}


def loop_modes(op: OperatingPoint, control: str, **parameters: float | np.ndarray) -> LoopModes:
    """The modes of a loop linearised on the intact network at its equilibrium.

    Parameters
    ----------
    op : OperatingPoint
        The operating point.
    control : str
        ``none``, ``linear`` (the paper's linear part with the ``dP_hat`` integrator, C_hat = 0:
        the loop as a disturbance begins), ``adaptive`` (C_hat frozen at C_max, g linearised at
        eta = the largest epsilon) or ``stabiliser``.
    **parameters
        Controller parameters.
    """
    from toolkit.linear.linearise import linearise

    analysis = linearise(op, control=control, **parameters).modes()
    modes = [m for m in analysis.modes if not math.isnan(m.damping_ratio)]
    oscillatory = [m for m in modes if m.eigenvalue.imag != 0]
    real = max((m.eigenvalue.real for m in modes), default=math.nan)
    if not oscillatory:
        return LoopModes(1.0, 0.0, (), float(real), 0)
    least = min(oscillatory, key=lambda m: m.damping_ratio)
    return LoopModes(float(least.damping_ratio), float(least.freq_hz), tuple(least.dominant[:3]),
                     float(real), len(oscillatory))


@dataclass(frozen=True)
class StabiliserTuning:
    """The tuned stabiliser.

    Attributes
    ----------
    k_stab : float
        The common gain, pu power per pu speed on each machine's own base (droop 1/k_stab).
    modes : LoopModes
        Its modes.
    target : float
        The damping ratio asked for.
    reached : bool
        Whether the target was reached within the gain range.
    """

    k_stab: float
    modes: LoopModes
    target: float
    reached: bool

    @property
    def droop(self) -> float:
        """The equivalent droop, a fraction (``1 / k_stab``)."""
        return 1.0 / self.k_stab if self.k_stab > 0 else math.inf


def tune_stabiliser(op: OperatingPoint, target: float = DAMPING_TARGET,
                    k_max: float = 100.0, tol: float = 0.05) -> StabiliserTuning:
    """The smallest common ``k_stab`` whose least damped oscillatory mode reaches ``target``.

    Bisection on ``[0, k_max]`` to ``tol`` (pu) on the linearised stabiliser loop (the damping
    ratio grows with the gain on the classical model: speed feedback is damping); when even
    ``k_max`` falls short, ``k_max`` and ``reached = False``.

    Raises
    ------
    InputError
        For a target outside (0, 1) or a gain range that is not positive.
    """
    if not (0 < target < 1):
        raise InputError(f"the damping ratio target must lie in (0, 1) (got {target})")
    if not (math.isfinite(k_max) and k_max > 0):
        raise InputError(f"the stabiliser's largest gain must be > 0 (got {k_max})")

    def zeta(k: float) -> LoopModes:
        return loop_modes(op, "stabiliser", k_stab=k)

    top = zeta(k_max)
    if top.zeta_min < target:
        return StabiliserTuning(k_max, top, target, False)
    lo, hi = 0.0, k_max
    best = top
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        modes = zeta(mid)
        if modes.zeta_min >= target:
            hi, best = mid, modes
        else:
            lo = mid
    k = float(f"{hi:.3g}")
    if k != hi:
        best = zeta(k)
        if best.zeta_min < target:  # rounding went below the target: keep the bracket end
            k, best = hi, zeta(hi)
    return StabiliserTuning(k, best, target, True)
