"""The proof cache: written once, reused, invalidated by any change of the proof sources."""

from __future__ import annotations

import json
import shutil

import pytest
import typer
from typer.testing import CliRunner

from toolkit import cache as cache_module
from toolkit.cli import proofs as proofs_cli
from toolkit.symbolic import cache as proof_cache
from toolkit.symbolic import runner
from toolkit.symbolic.obligation import Result, Status, Step
from toolkit.symbolic.report import render_markdown, table_rows


def _fake_results(status: Status = Status.PROVED) -> list[Result]:
    return [
        Result("alpha", "eqn 1", "$a = a$", status, "✓ (printed) a = a",
               steps=[Step("a = a", True, "printed", "a - a = 0")], seconds=0.5),
        Result("beta", "eqn 2", "$b > 0$", Status.CORRECTED, "✓ (correction) b > 0",
               correction="$b > 0$ for $b \\neq 0$", seconds=0.25),
    ]


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    """An empty cache folder for one test."""
    folder = tmp_path / "cache"
    monkeypatch.setenv(cache_module.CACHE_ENV, str(folder))
    return folder


@pytest.fixture
def counted_runs(monkeypatch):
    """Replace the proof runner by a fast fake; the list counts its calls."""
    calls: list[int] = []

    def fake_run_all(obligations=None):
        calls.append(1)
        return _fake_results()

    monkeypatch.setattr(runner, "run_all", fake_run_all)
    return calls


def _raise(*args, **kwargs):
    raise AssertionError("the proofs ran although the cache is fresh")


def test_written_as_plain_json_then_reused(cache_dir, counted_runs, monkeypatch):
    first = proof_cache.cached_results()
    assert len(counted_runs) == 1
    entry = json.loads((cache_dir / proof_cache.CACHE_FILE).read_text(encoding="utf-8"))
    assert entry["key"] == proof_cache.cache_key()
    assert [r["id"] for r in entry["value"]] == ["alpha", "beta"]
    monkeypatch.setattr(runner, "run_all", _raise)
    second = proof_cache.cached_results()
    assert [r.to_json() for r in second] == [r.to_json() for r in first]
    assert table_rows(second) == table_rows(first)
    assert second[0].steps == first[0].steps
    assert proof_cache.obligation_statuses(["beta", "alpha", "missing"]) == {
        "alpha": "proved", "beta": "corrected"}


def test_cached_results_render_like_fresh_ones(cache_dir):
    """The real suite, once: its cached form gives the same JSON, report and table."""
    fresh = proof_cache.cached_results(use_cache=False)
    cached = proof_cache.cached_results()
    assert any(r.counterexample is not None for r in fresh)
    assert [r.to_json() for r in cached] == [r.to_json() for r in fresh]
    assert render_markdown(cached) == render_markdown(fresh)
    assert table_rows(cached) == table_rows(fresh)
    assert all(isinstance(r.status, Status) for r in cached)


def test_a_change_of_the_sources_invalidates(cache_dir, counted_runs, monkeypatch):
    proof_cache.cached_results()
    proof_cache.cached_results()
    assert len(counted_runs) == 1
    monkeypatch.setattr(proof_cache, "proof_sources_hash", lambda: "sha256:edited")
    proof_cache.cached_results()
    assert len(counted_runs) == 2
    entry = json.loads((cache_dir / proof_cache.CACHE_FILE).read_text(encoding="utf-8"))
    assert entry["key"]["sources"] == "sha256:edited"


def test_the_hash_covers_every_proof_file(tmp_path, monkeypatch):
    copies = {}
    for label, folder in proof_cache.proof_sources().items():
        copies[label] = tmp_path / label
        shutil.copytree(folder, copies[label], ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(proof_cache, "proof_sources", lambda: copies)
    base = proof_cache.proof_sources_hash()
    assert base == cache_module.sources_hash(proof_cache.proof_sources())
    (copies["proofs"] / "__pycache__").mkdir(exist_ok=True)
    (copies["proofs"] / "__pycache__" / "x.pyc").write_bytes(b"bytecode")
    assert proof_cache.proof_sources_hash() == base  # bytecode does not count
    script = copies["proofs"] / "lyapunov_matrix.py"
    script.write_bytes(script.read_bytes() + b"\n# an edit\n")
    edited = proof_cache.proof_sources_hash()
    assert edited != base
    (copies["toolkit/symbolic"] / "new.py").write_text("", encoding="utf-8")
    assert proof_cache.proof_sources_hash() not in (base, edited)


@pytest.mark.parametrize("content", [
    b"{not json", b"\xff\xfe\x00", b"[]", b'{"key": 1}',
    None,  # the right key, records of the wrong shape
])
def test_a_corrupt_entry_is_ignored_and_rewritten(cache_dir, counted_runs, content):
    cache_dir.mkdir()
    path = cache_dir / proof_cache.CACHE_FILE
    if content is None:
        content = json.dumps({"key": proof_cache.cache_key(),
                              "value": [{"id": "alpha"}]}).encode()
    path.write_bytes(content)
    results = proof_cache.cached_results()
    assert [r.id for r in results] == ["alpha", "beta"]
    assert len(counted_runs) == 1
    assert json.loads(path.read_text(encoding="utf-8"))["key"] == proof_cache.cache_key()
    proof_cache.cached_results()
    assert len(counted_runs) == 1


def test_no_cache_recomputes_and_refreshes(cache_dir, counted_runs, monkeypatch):
    proof_cache.cached_results()
    monkeypatch.setattr(runner, "run_all",
                        lambda obligations=None: _fake_results(Status.INCONCLUSIVE))
    assert proof_cache.obligation_statuses(["alpha"]) == {"alpha": "proved"}  # cached
    assert proof_cache.obligation_statuses(["alpha"], use_cache=False) == {
        "alpha": "inconclusive"}
    monkeypatch.setattr(runner, "run_all", _raise)
    assert proof_cache.obligation_statuses(["alpha"]) == {"alpha": "inconclusive"}


def test_cli_no_cache_recomputes(cache_dir, counted_runs):
    app = typer.Typer()
    app.command()(proofs_cli.proofs)
    assert CliRunner().invoke(app, ["--json"]).exit_code == 0
    assert CliRunner().invoke(app, ["--json"]).exit_code == 0
    assert len(counted_runs) == 1
    result = CliRunner().invoke(app, ["--json", "--no-cache"])
    assert result.exit_code == 0, result.output
    assert len(counted_runs) == 2
    assert [r["id"] for r in json.loads(result.stdout)] == ["alpha", "beta"]


def test_errors_are_not_cached(cache_dir, monkeypatch):
    monkeypatch.setattr(runner, "run_all",
                        lambda obligations=None: _fake_results(Status.ERROR))
    assert proof_cache.obligation_statuses(["alpha"]) == {"alpha": "error"}
    assert not (cache_dir / proof_cache.CACHE_FILE).exists()


def test_an_unwritable_cache_costs_only_the_recomputation(tmp_path, counted_runs, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("", encoding="utf-8")
    monkeypatch.setenv(cache_module.CACHE_ENV, str(blocker / "cache"))
    assert proof_cache.obligation_statuses(["alpha"]) == {"alpha": "proved"}
    assert proof_cache.obligation_statuses(["alpha"]) == {"alpha": "proved"}
    assert len(counted_runs) == 2


def test_the_default_folder_is_the_user_cache(monkeypatch):
    import platformdirs

    monkeypatch.delenv(cache_module.CACHE_ENV, raising=False)
    assert str(cache_module.cache_dir()) == platformdirs.user_cache_dir("grac", appauthor=False)
