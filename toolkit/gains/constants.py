"""Defaults of the gain design, in a module light enough for the command line to import."""

from __future__ import annotations

__all__ = ["DEFAULT_K_MAX"]

#: default bound on both gains, pu on each machine's own base per rad (k1) and per rad/s (k2)
DEFAULT_K_MAX = 1.0
