"""The proof suite's results, computed once per version of the proofs and kept in the user cache.

The obligations of :mod:`proofs` do not depend on any case, so ``grac certify`` need not run sympy
(about two seconds) each time: :func:`obligation_statuses` reads the statuses from the cache entry
``proofs.json`` (folder: :func:`toolkit.cache.cache_dir`), and runs the suite only when the entry
is missing, corrupt or stale. The entry is keyed by the toolkit version, the sympy version and a
hash of every file under ``proofs/`` and ``toolkit/symbolic/``, so editing a proof invalidates it.
It holds each result's JSON record (:meth:`~toolkit.symbolic.obligation.Result.to_json`) plus
its steps, witnesses and time: plain JSON, from which :func:`cached_results` rebuilds results that
render, tabulate and serialise exactly like the fresh ones (the counterexamples as their records,
without sympy). A suite in which an obligation raised is not cached.

Examples
--------
>>> statuses = obligation_statuses(["lyapunov-matrix", "error-dynamics"])
>>> statuses  # in the order of the suite
{'error-dynamics': 'corrected', 'lyapunov-matrix': 'proved'}
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from toolkit.cache import read_entry, sources_hash, write_entry
from toolkit.symbolic.obligation import Result, Status, Step

__all__ = [
    "CACHE_FILE",
    "StoredCounterexample",
    "proof_sources",
    "proof_sources_hash",
    "cache_key",
    "result_record",
    "result_from_record",
    "cached_results",
    "obligation_statuses",
]

#: the cache entry's file name inside the cache folder
CACHE_FILE = "proofs.json"
#: layout of the entry; bump it when :func:`result_record` changes
FORMAT = 2


@dataclass(frozen=True)
class StoredCounterexample:
    """A counterexample read back from the cache: its JSON record, with exact values as strings.

    It stands in for a :class:`~toolkit.symbolic.obligation.Counterexample` wherever a result is
    rendered or serialised (:meth:`to_json`); it was verified exactly when the proof ran.
    """

    record: Mapping[str, Any]

    @property
    def description(self) -> str:
        """What the counterexample shows, in words."""
        return str(self.record["description"])

    @property
    def relation(self) -> str:
        """The relation its value satisfies (``">0"``, ``"<0"``, ``"<=0"`` or ``"!=0"``)."""
        return str(self.record["relation"])

    def to_json(self) -> dict[str, Any]:
        """The record, as :meth:`Counterexample.to_json` gave it."""
        return {k: (dict(v) if isinstance(v, Mapping) else list(v) if isinstance(v, list) else v)
                for k, v in self.record.items()}


def proof_sources() -> dict[str, Path]:
    """The folders whose files the cached results depend on: ``proofs`` and ``toolkit/symbolic``."""
    import proofs
    import toolkit.symbolic

    return {"proofs": Path(proofs.__file__).parent,
            "toolkit/symbolic": Path(toolkit.symbolic.__file__).parent}


def proof_sources_hash() -> str:
    """``sha256:<hex>`` of every file under :func:`proof_sources` (see :func:`sources_hash`)."""
    return sources_hash(proof_sources())


def cache_key() -> dict[str, Any]:
    """The key of the cache entry: layout, toolkit and sympy versions, hash of the proof sources."""
    from importlib.metadata import PackageNotFoundError, version

    from toolkit import __version__

    try:
        sympy_version = version("sympy")
    except PackageNotFoundError:  # pragma: no cover - sympy is a dependency
        sympy_version = "unknown"
    return {"format": FORMAT, "toolkit": __version__, "sympy": sympy_version,
            "sources": proof_sources_hash()}


def result_record(result: Result) -> dict[str, Any]:
    """The plain-JSON record of a result: :meth:`Result.to_json` plus steps, witnesses and time."""
    return {
        **result.to_json(),
        "steps": [{"claim": s.claim, "holds": s.holds, "part": s.part, "evidence": s.evidence}
                  for s in result.steps],
        "witnesses": [w.to_json() for w in result.witnesses],
        "seconds": float(result.seconds),
    }


def result_from_record(record: Mapping[str, Any]) -> Result:
    """The :class:`Result` of a record of :func:`result_record` (counterexamples as records).

    Raises
    ------
    KeyError, TypeError, ValueError
        For a record that is not one (the caller treats the cache entry as corrupt).
    """
    counterexample = record["counterexample"]
    return Result(
        id=str(record["id"]),
        paper_ref=str(record["paper_ref"]),
        statement=str(record["statement"]),
        status=Status(record["status"]),
        detail=str(record["detail"]),
        steps=[Step(str(s["claim"]), bool(s["holds"]), str(s["part"]), str(s["evidence"]))
               for s in record["steps"]],
        counterexample=None if counterexample is None else StoredCounterexample(counterexample),
        correction=None if record["correction"] is None else str(record["correction"]),
        witnesses=[StoredCounterexample(w) for w in record["witnesses"]],
        seconds=float(record["seconds"]),
    )


def _read(key: Mapping[str, Any]) -> list[Result] | None:
    records = read_entry(CACHE_FILE, key)
    if not isinstance(records, list) or not records:
        return None
    try:
        return [result_from_record(r) for r in records]
    except (KeyError, TypeError, ValueError, AttributeError):
        return None


def _run_and_store(key: Mapping[str, Any]) -> list[Result]:
    from toolkit.symbolic.runner import run_all

    results = run_all()
    if not any(r.status is Status.ERROR for r in results):
        write_entry(CACHE_FILE, key, [result_record(r) for r in results])
    return results


def cached_results(use_cache: bool = True) -> list[Result]:
    """The results of every obligation, in the suite's order, from the cache when it is fresh.

    Parameters
    ----------
    use_cache : bool
        False runs the suite whatever the cache holds, and refreshes the cache entry.

    Returns
    -------
    list of Result
        Fresh results when the suite ran; else the cached ones, whose counterexamples are
        :class:`StoredCounterexample` records and whose ``seconds`` are those of the run that
        filled the cache.
    """
    key = cache_key()
    if use_cache:
        results = _read(key)
        if results is not None:
            return results
    return _run_and_store(key)


def obligation_statuses(ids: Iterable[str], use_cache: bool = True) -> dict[str, str]:
    """The status of each of the given obligations, from the cache when it is fresh.

    Parameters
    ----------
    ids : iterable of str
        Obligation ids, e.g. ``"lyapunov-matrix"``.
    use_cache : bool
        False runs the suite whatever the cache holds, and refreshes the cache entry.

    Returns
    -------
    dict of str to str
        ``{id: status}`` (status one of ``proved``, ``refuted``, ``corrected``, ``inconclusive``,
        ``error``) in the order of the suite (:mod:`proofs.all`); ids the suite does not have are
        left out.
    """
    wanted = set(ids)
    results = cached_results(use_cache)
    return {r.id: str(r.status.value) for r in results if r.id in wanted}
