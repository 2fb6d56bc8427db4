"""Linearisation of the closed-loop model at an operating point, with exact Jacobians."""

from toolkit.lazy import lazy_exports

__all__ = ["CONTROLS", "LinearModel", "linearise"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "CONTROLS": "toolkit.linear.controls",
    "LinearModel": "toolkit.linear.linearise",
    "linearise": "toolkit.linear.linearise",
})
