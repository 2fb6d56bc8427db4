"""The controls :func:`toolkit.linear.linearise` compares (see :mod:`toolkit.linear.linearise`).

Kept apart from the linearisation (casadi, python-control) so that the command line can list them
without importing either.
"""

from __future__ import annotations

__all__ = ["CONTROLS"]

CONTROLS = ("none", "linear", "adaptive", "stabiliser")
