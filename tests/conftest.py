"""Shared fixtures: built-in cases and their operating points, computed once per session."""

from __future__ import annotations

import pytest

from toolkit.cases import load_case
from toolkit.network import operating_point


@pytest.fixture(scope="session")
def ne39_op():
    """Operating point of ne39 with its default damping."""
    return operating_point(load_case("ne39"))


@pytest.fixture(scope="session")
def wscc9_op():
    """Operating point of wscc9."""
    return operating_point(load_case("wscc9"))


@pytest.fixture(scope="session")
def smib_op():
    """Operating point of smib."""
    return operating_point(load_case("smib"))
