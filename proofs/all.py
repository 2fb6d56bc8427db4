"""The explicit, ordered list of proof scripts and their obligations (run by ``grac proofs``)."""

from __future__ import annotations

from proofs import (
    decay_estimate,
    error_dynamics,
    interconnection_bound,
    lyapunov_matrix,
    saturation,
    sign_controller,
    smooth_controller,
    unknown_damping,
)

MODULES = [
    error_dynamics,
    lyapunov_matrix,
    sign_controller,
    smooth_controller,
    interconnection_bound,
    unknown_damping,
    decay_estimate,
    saturation,
]

OBLIGATIONS = [ob for module in MODULES for ob in module.OBLIGATIONS]
