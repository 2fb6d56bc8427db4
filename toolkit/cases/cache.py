"""The built-in cases' network data and operating points, kept in the user cache.

Building ``ne39`` means importing pandapower (1-2 s) and parsing its ``case39`` JSON (about a
second); its power flow and Kron reduction need pandapower and scipy again. None of it depends on
anything but the shipped data and code, so each built-in case keeps one cache entry,
``cases/<name>.json`` in :func:`toolkit.cache.cache_dir`, holding:

- ``network``: what :class:`~toolkit.cases.case.Case` checks (system base, bus numbers,
  generator buses) and the canonical input tables of the fingerprint;
- one section per power-flow tolerance: the solved power flow and the intact reduced network
  (:func:`toolkit.network.operating_point.operating_point`), every array bit for bit.

A case whose entry is filled loads, solves and fingerprints without importing pandapower, and
gives the same numbers to the last bit as the run that filled it: the power flow is still
pandapower's, run once. The entry is keyed by the toolkit, pandapower, numpy and scipy versions
and a hash of every file under ``toolkit/cases`` (builders and data files) and
``toolkit/network`` and of ``toolkit/units.py``, so editing any of them invalidates it. A case
whose net has been read (:attr:`Case.net`) is computed afresh and not cached, since its net may
have been changed.

Examples
--------
>>> from toolkit.cases import load_case
>>> case = load_case("smib")
>>> isinstance(case.lazy_net, BuiltinNetwork)
True
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from toolkit.cache import read_entry, sources_hash, write_entry
from toolkit.cases.case import LazyNet, NetworkSummary, summarise

__all__ = ["BuiltinNetwork", "cache_key", "case_sources"]

#: layout of an entry; bump it when the sections change
FORMAT = 1


def case_sources() -> dict[str, Any]:
    """The files the cached values depend on: ``toolkit/cases``, ``toolkit/network``, units."""
    from pathlib import Path

    import toolkit.cases
    import toolkit.network

    root = Path(toolkit.cases.__file__).parent.parent
    return {"toolkit/cases": Path(toolkit.cases.__file__).parent,
            "toolkit/network": Path(toolkit.network.__file__).parent,
            "toolkit/units.py": root / "units.py"}


def _version(distribution: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(distribution)
    except PackageNotFoundError:  # pragma: no cover - all are dependencies
        return "unknown"


def cache_key() -> dict[str, Any]:
    """The key of every built-in case's entry (versions and the hash of :func:`case_sources`)."""
    from toolkit import __version__

    return {"format": FORMAT, "toolkit": __version__,
            **{name: _version(name) for name in ("pandapower", "numpy", "scipy")},
            "sources": sources_hash(case_sources())}


class BuiltinNetwork(LazyNet):
    """The net of a built-in case, built on first use, with its cache entry.

    Parameters
    ----------
    name : str
        The case name (the entry is ``cases/<name>.json``).
    build : callable
        Builds the pandapower net (the case's builder).
    """

    def __init__(self, name: str, build: Callable[[], object]) -> None:
        super().__init__()
        self.name = name
        self._builder = build
        self._key: dict[str, Any] | None = None
        self._entry: dict[str, Any] | None = None

    def build(self) -> object:
        """Build the pandapower net."""
        return self._builder()

    @property
    def entry_name(self) -> str:
        """The entry's file name inside the cache folder."""
        return f"cases/{self.name}.json"

    def _value(self) -> dict[str, Any]:
        if self._entry is None:
            self._key = cache_key()
            value = read_entry(self.entry_name, self._key)
            self._entry = value if isinstance(value, dict) else {}
        return self._entry

    def _save(self) -> None:
        key = self._key or cache_key()
        on_disk = read_entry(self.entry_name, key)  # sections another process or case added
        merged = {**on_disk, **(self._entry or {})} if isinstance(on_disk, dict) else self._entry
        write_entry(self.entry_name, key, merged or {})

    def _network(self) -> dict[str, Any]:
        value = self._value()
        record = value.get("network")
        try:
            self._summary_of(record)
            if not isinstance(record["tables"], dict):
                raise TypeError("tables")
        except (KeyError, TypeError, ValueError):
            from toolkit.cases.fingerprint import network_tables

            net = self.load()
            summary = summarise(net)
            record = {"base_mva": summary.base_mva, "bus_numbers": list(summary.bus_numbers),
                      "generator_buses": list(summary.generator_buses),
                      "tables": network_tables(net)}
            value["network"] = record
            self._save()
        return record

    @staticmethod
    def _summary_of(record: Any) -> NetworkSummary:
        return NetworkSummary(
            base_mva=float(record["base_mva"]),
            bus_numbers=tuple(int(b) for b in record["bus_numbers"]),
            generator_buses=tuple(int(b) for b in record["generator_buses"]),
        )

    def summary(self) -> NetworkSummary:
        """From the cache entry (filled from the built net when missing)."""
        if self.handed_out:
            return summarise(self.load())
        return self._summary_of(self._network())

    def network_tables(self) -> dict | None:
        """From the cache entry, unless the net was handed out (then None)."""
        if self.handed_out:
            return None
        return self._network()["tables"]

    def cached(self, section: str) -> Any | None:
        """The value kept under ``section`` in the cache entry, or None."""
        return self._value().get(section)

    def store(self, section: str, value: Any) -> None:
        """Keep ``value`` (plain JSON) under ``section`` and rewrite the entry."""
        self._value()[section] = value
        self._save()
