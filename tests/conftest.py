"""Shared fixtures: built-in cases and their operating points, computed once per session."""

from __future__ import annotations

import os

import pytest

from toolkit.cache import CACHE_ENV
from toolkit.cases import load_case
from toolkit.network import operating_point


@pytest.fixture(scope="session", autouse=True)
def private_cache_dir(tmp_path_factory):
    """The caches (proof results, built-in cases) of this test session: never the user's folder.

    Set before any case is loaded, and inherited by the ``grac`` processes the tests start.
    """
    previous = os.environ.get(CACHE_ENV)
    folder = tmp_path_factory.mktemp("grac-cache")
    os.environ[CACHE_ENV] = str(folder)
    yield folder
    if previous is None:
        os.environ.pop(CACHE_ENV, None)
    else:
        os.environ[CACHE_ENV] = previous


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


@pytest.fixture(scope="session")
def obligations():
    """Proof statuses a certificate relies on, computed once per session (no user cache)."""
    from toolkit.certificates.build import proof_obligations

    return proof_obligations(use_cache=False)


@pytest.fixture(scope="session")
def ne39_certificate_file(tmp_path_factory, obligations):
    """A default ne39 certificate written to a file."""
    from toolkit.certificates.build import certify
    from toolkit.verifier.schema import dump_certificate

    path = tmp_path_factory.mktemp("certificates") / "ne39.json"
    path.write_text(dump_certificate(certify(load_case("ne39"), obligations=obligations)),
                    encoding="utf-8")
    return path
