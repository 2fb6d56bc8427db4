"""The documentation builds strictly from any working directory (snippets and API pages resolve
against the configuration file, not the caller's directory)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


MKDOCS = Path(sys.executable).parent / "mkdocs"


@pytest.mark.skipif(not MKDOCS.exists(), reason="mkdocs is not installed beside this Python")
def test_mkdocs_builds_strictly_from_another_directory(tmp_path):
    mkdocs = str(MKDOCS)
    site = tmp_path / "site"
    run = subprocess.run([mkdocs, "build", "--strict", "-f", str(ROOT / "mkdocs.yml"),
                          "--site-dir", str(site)], cwd=tmp_path, capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    assert (site / "certificates" / "index.html").is_file()
    # a generated snippet made it in: the trusted-base table of the certificates page
    assert "verifier/claims.py" in (site / "certificates" / "index.html").read_text(
        encoding="utf-8")
