"""The user cache: results that are slow to compute and depend only on the toolkit's own files.

Two things are cached: the results of the proof suite (:mod:`toolkit.symbolic.cache`) and the
network data, power flow and intact reduced network of the built-in cases
(:mod:`toolkit.cases.cache`). Each entry is one plain JSON file (no pickle) holding a *key* and a
*value*; the key names the toolkit version, the versions of the libraries that computed the
value and a hash of the source files it was computed from, so that editing a proof, a data file
or the power-flow code invalidates it. An entry that is missing, unreadable, corrupt or keyed
differently is recomputed and rewritten (atomically, :func:`toolkit.atomic.write_text_atomic`); a
folder that cannot be written costs only the recomputation.

The folder is ``$GRAC_CACHE_DIR`` when that variable is set, else the user cache folder of the
platform (``platformdirs.user_cache_dir("grac")``, e.g. ``~/.cache/grac`` on Linux). Deleting it
is always safe.

Examples
--------
>>> import os, tempfile
>>> from unittest import mock
>>> with mock.patch.dict(os.environ, {CACHE_ENV: tempfile.mkdtemp()}):
...     write_entry("demo.json", {"version": 1}, {"answer": 42})
...     read_entry("demo.json", {"version": 1})
...     read_entry("demo.json", {"version": 2}) is None
True
{'answer': 42}
True
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

__all__ = [
    "CACHE_ENV",
    "cache_dir",
    "sources_hash",
    "read_entry",
    "write_entry",
    "encode_array",
    "decode_array",
]

#: environment variable naming the cache folder (overrides the platform's user cache folder)
CACHE_ENV = "GRAC_CACHE_DIR"


def cache_dir() -> Path:
    """The cache folder: ``$GRAC_CACHE_DIR`` if set and not empty, else the user cache folder."""
    override = os.environ.get(CACHE_ENV)
    if override:
        return Path(override).expanduser()
    import platformdirs

    return Path(platformdirs.user_cache_dir("grac", appauthor=False))


def _files(root: Path) -> Iterable[Path]:
    if root.is_file():
        yield root
        return
    for path in root.rglob("*"):
        if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
            yield path


def sources_hash(roots: Mapping[str, str | Path]) -> str:
    """SHA-256 of the files under some folders (or of single files), read as bytes.

    Parameters
    ----------
    roots : mapping of str to path
        A label for each folder or file (e.g. ``"proofs"``) and its location. Every file under a
        folder counts, bytecode caches excepted.

    Returns
    -------
    str
        ``sha256:<hex>`` over the files sorted by ``label/relative/path``, each contributing its
        path and its bytes, so that editing, adding, removing or renaming a file changes it.
    """
    entries = []
    for label, location in roots.items():
        root = Path(location)
        for path in _files(root):
            relative = path.relative_to(root).as_posix() if root.is_dir() else ""
            entries.append((f"{label}/{relative}".rstrip("/"), path))
    digest = hashlib.sha256()
    for name, path in sorted(entries):
        data = path.read_bytes()
        digest.update(f"{name}\0{len(data)}\0".encode())
        digest.update(data)
    return "sha256:" + digest.hexdigest()


def read_entry(name: str, key: Mapping[str, Any]) -> Any | None:
    """The value of a cache entry if its stored key equals ``key``, else None.

    A missing, unreadable or corrupt file gives None, like a stale one: the caller recomputes
    and :func:`write_entry` replaces it.
    """
    try:
        text = (cache_dir() / name).read_text(encoding="utf-8")
        data = json.loads(text)
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("key") != dict(key) or "value" not in data:
        return None
    return data["value"]


def write_entry(name: str, key: Mapping[str, Any], value: Any) -> bool:
    """Write a cache entry atomically; True when written, False when the folder is not writable.

    ``value`` must be plain JSON (dicts, lists, str, numbers, bools, None; no NaN).
    """
    from toolkit.atomic import write_text_atomic
    from toolkit.errors import InputError

    target = cache_dir() / name
    text = json.dumps({"key": dict(key), "value": value}, allow_nan=False,
                      separators=(",", ":"))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(target, text)
    except (OSError, InputError):
        return False
    return True


def encode_array(array: Any) -> dict[str, Any]:
    """A numpy array as plain JSON, bit for bit: dtype, shape and base64 of its bytes.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.array([0.1, -np.inf, np.nan, 1 + 2j])
    >>> b = decode_array(encode_array(a))
    >>> a.tobytes() == b.tobytes() and a.dtype == b.dtype
    True
    """
    import numpy as np

    array = np.ascontiguousarray(array)
    if array.dtype.hasobject:
        raise TypeError("object arrays cannot be cached")
    return {"dtype": array.dtype.str, "shape": list(array.shape),
            "data": base64.b64encode(array.tobytes()).decode("ascii")}


def decode_array(record: Mapping[str, Any]) -> Any:
    """The numpy array of :func:`encode_array` (a writable copy)."""
    import numpy as np

    raw = base64.b64decode(record["data"], validate=True)
    return np.frombuffer(raw, dtype=np.dtype(record["dtype"])).reshape(record["shape"]).copy()
