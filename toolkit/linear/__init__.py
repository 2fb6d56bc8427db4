"""Linearisation of the closed-loop model at an operating point, with exact Jacobians."""

from toolkit.linear.linearise import CONTROLS, LinearModel, linearise

__all__ = ["CONTROLS", "LinearModel", "linearise"]
