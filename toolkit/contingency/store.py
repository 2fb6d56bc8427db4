"""A study's results on disk: Parquet part files written as chunks complete, resumable.

A store is a directory:

- ``_study.json``: the study's fingerprint and description (what the rows are results of; its
  leading underscore makes Parquet readers such as ``pandas.read_parquet(DIR)`` skip it);
- ``part-RRRR-CCCCCC.parquet``: the rows of one completed chunk of run ``RRRR``, each written to a
  temporary name and renamed, so that a part is either complete or absent whatever kills the
  process (a leftover temporary, ``_part-RRRR-CCCCCC.parquet.tmp``, is ignored and removed; no
  other file of the directory is touched).

A directory that holds other files but no ``_study.json`` is not a store and is refused.

Reading the store concatenates the parts and keeps, per row key, the row of the latest part: a
resumed run recomputes the failed rows and its rows supersede the failed ones; rows that are ok
or skipped are never recomputed, so nothing computed is lost or duplicated.

Complexity: a write O(rows of the chunk); reading O(rows of the study).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Sequence
from pathlib import Path

from toolkit.contingency.rows import FIELDS, arrow_schema
from toolkit.errors import InputError

__all__ = ["ResultStore", "read_rows"]

_PART = re.compile(r"^part-(\d{4})-(\d{6})\.parquet$")
_TEMPORARY = re.compile(r"^_?(?:part-\d{4}-\d{6}\.parquet|study\.json)\.tmp$")
MANIFEST = "_study.json"


class ResultStore:
    """The Parquet store of one study.

    Parameters
    ----------
    path : path
        The store directory (created if absent).
    fingerprint : str
        The study's fingerprint (:meth:`toolkit.contingency.study.Study.fingerprint`).
    description : dict
        What the study is, stored in ``_study.json`` for readers.
    resume : bool
        Continue a store that holds this study; without it a store that holds rows is refused.

    Raises
    ------
    InputError
        If the directory holds another study, rows of this one and ``resume`` is False, or
        other files without being a store.
    """

    def __init__(self, path: str | Path, fingerprint: str, description: dict,
                 resume: bool = False) -> None:
        self.path = Path(path)
        self.fingerprint = fingerprint
        if self.path.exists() and not self.path.is_dir():
            raise InputError(f"the results store {self.path} is a file, not a directory")
        manifest = self.path / MANIFEST
        if manifest.exists():
            try:
                stored = json.loads(manifest.read_text(encoding="utf-8"))
            except (OSError, ValueError) as error:
                raise InputError(f"the results store {self.path} has an unreadable "
                                 f"{MANIFEST} ({error})") from None
            if stored.get("fingerprint") != fingerprint:
                raise InputError(
                    f"the results store {self.path} holds another study "
                    f"({stored.get('description', {}).get('study', 'unknown')}); choose another "
                    "store or remove it")
            if not resume and self.parts():
                raise InputError(
                    f"the results store {self.path} already holds rows of this study: resume "
                    "it or choose another store")
        else:
            if self.path.exists() and any(not _TEMPORARY.match(p.name)
                                          for p in self.path.iterdir()):
                raise InputError(f"{self.path} is a directory with other files and no "
                                 f"{MANIFEST}: not a results store (choose a new or empty "
                                 "directory)")
            self.path.mkdir(parents=True, exist_ok=True)
            text = json.dumps({"fingerprint": fingerprint, "description": description},
                              indent=1)
            temporary = manifest.with_name(MANIFEST + ".tmp")
            temporary.write_text(text + "\n", encoding="utf-8")
            os.replace(temporary, manifest)
        for leftover in self.path.iterdir():
            if _TEMPORARY.match(leftover.name):
                leftover.unlink(missing_ok=True)
        runs = [int(m.group(1)) for p in self.parts() if (m := _PART.match(p.name))]
        self.run = max(runs, default=0) + 1
        self._written = 0

    def parts(self) -> list[Path]:
        """The complete part files, in write order."""
        return sorted(p for p in self.path.iterdir() if _PART.match(p.name))

    def write(self, rows: Sequence[dict]) -> Path | None:
        """Write one chunk's rows as a new part (atomically); the part's path."""
        if not rows:
            return None
        import pyarrow as pa
        import pyarrow.parquet as pq

        self._written += 1
        name = f"part-{self.run:04d}-{self._written:06d}.parquet"
        target = self.path / name
        temporary = self.path / f"_{name}.tmp"
        table = pa.Table.from_pylist([{k: row.get(k) for k in FIELDS} for row in rows],
                                     schema=arrow_schema())
        pq.write_table(table, temporary)
        os.replace(temporary, target)
        return target

    def rows(self, order: Sequence[str] | None = None) -> list[dict]:
        """Every row, the latest per key; in ``order`` (keys) when given."""
        return read_rows(self.path, order)

    def done_keys(self) -> set[str]:
        """Keys of the rows that are computed for good (ok or skipped)."""
        return {r["key"] for r in self.rows() if r["status"] in ("ok", "skipped")}


def read_rows(path: str | Path, order: Sequence[str] | None = None) -> list[dict]:
    """The rows of a store directory, the latest per key, in ``order`` (keys) when given.

    Rows whose key is not in ``order`` are dropped when an order is given.
    """
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.is_dir():
        raise InputError(f"{path} is not a results store (no such directory)")
    latest: dict[str, dict] = {}
    for part in sorted(p for p in path.iterdir() if _PART.match(p.name)):
        for row in pq.read_table(part, schema=arrow_schema()).to_pylist():
            latest[row["key"]] = row
    if order is None:
        return list(latest.values())
    return [latest[k] for k in order if k in latest]
