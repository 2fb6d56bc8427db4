"""Reading a certificate file: bounded, strict, and never a traceback.

Part of the trusted base. Before the schema validates anything:

- the file is at most :data:`MAX_BYTES` and valid UTF-8 (no BOM, no binary);
- JSON numbers have at most :data:`MAX_NUMBER_CHARS` characters (a million-digit number would
  otherwise cost minutes) and are read as exact decimals, never floats; ``NaN`` and
  ``Infinity`` are rejected;
- an object with a duplicate key is rejected (JSON parsers differ on which copy wins);
- nesting deeper than :data:`MAX_DEPTH` is rejected (the format needs 7 levels);
- at most :data:`MAX_NODES` network nodes and as many machines.

Every violation raises :class:`toolkit.errors.InputError` with one sentence. Time and memory are
linear in the file's size, which is capped.
"""

from __future__ import annotations

import json
from decimal import Decimal
from pathlib import Path

from pydantic import ValidationError

from toolkit.errors import InputError
from toolkit.verifier.numbers import MAX_NUMBER_CHARS
from toolkit.verifier.schema import SCHEMA_VERSION, Certificate

__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_NODES", "parse_certificate", "read_certificate"]

#: largest certificate file read (bytes): a dense 2000-node network fits
MAX_BYTES = 512 * 1024 * 1024
#: deepest nesting of arrays and objects accepted
MAX_DEPTH = 16
#: most network nodes (and machines) accepted
MAX_NODES = 2000


class _Rejected(ValueError):
    """A structural limit of the reader was exceeded."""


def _number(text: str) -> Decimal | int:
    if len(text) > MAX_NUMBER_CHARS:
        raise _Rejected(f"a number has {len(text)} characters (at most {MAX_NUMBER_CHARS})")
    return Decimal(text)


def _integer(text: str) -> int:
    if len(text) > MAX_NUMBER_CHARS:
        raise _Rejected(f"a number has {len(text)} characters (at most {MAX_NUMBER_CHARS})")
    return int(text)


def _constant(name: str) -> None:
    raise _Rejected(f"{name} is not a number a certificate may contain")


def _unique(pairs: list[tuple[str, object]]) -> dict:
    out: dict = {}
    for key, value in pairs:
        if key in out:
            raise _Rejected(f"the key {key[:40]!r} appears twice in one object")
        out[key] = value
    return out


def _depth(node: object, limit: int) -> int:
    """Nesting depth of parsed JSON, iteratively (raises once past ``limit``)."""
    deepest = 0
    stack = [(node, 1)]
    while stack:
        item, level = stack.pop()
        if isinstance(item, dict | list):
            if level > limit:
                raise _Rejected(f"the JSON is nested more than {limit} levels deep")
            deepest = max(deepest, level)
            children = item.values() if isinstance(item, dict) else item
            stack.extend((child, level + 1) for child in children
                         if isinstance(child, dict | list))
    return deepest


def _sizes(data: object) -> None:
    if not isinstance(data, dict):
        return
    network = data.get("network")
    buses = network.get("buses") if isinstance(network, dict) else None
    machines = data.get("machines")
    for what, items in (("network nodes", buses), ("machines", machines)):
        if isinstance(items, list) and len(items) > MAX_NODES:
            raise _Rejected(f"{len(items)} {what} (at most {MAX_NODES})")


def parse_certificate(text: str | bytes, source: str = "certificate") -> Certificate:
    """Parse a certificate's JSON text under the limits of this module.

    Raises
    ------
    InputError
        For text that breaks a limit, is not JSON, or does not match the schema (one sentence).
    """
    if isinstance(text, bytes):
        if len(text) > MAX_BYTES:
            raise InputError(f"{source} has {len(text)} bytes, more than a certificate may "
                             f"({MAX_BYTES})")
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError:
            raise InputError(f"{source} is not UTF-8 text (a certificate is UTF-8 JSON)") \
                from None
    if len(text) > MAX_BYTES:
        raise InputError(f"{source} is larger than a certificate may be ({MAX_BYTES} bytes)")
    if text.startswith("\ufeff"):
        raise InputError(f"{source} starts with a byte-order mark (a certificate is plain "
                         "UTF-8 JSON)")
    try:
        data = json.loads(text, parse_float=_number, parse_int=_integer,
                          parse_constant=_constant, object_pairs_hook=_unique)
        _depth(data, MAX_DEPTH)
        _sizes(data)
    except _Rejected as error:
        raise InputError(f"{source} is rejected: {error}") from None
    except RecursionError:
        raise InputError(f"{source} is rejected: the JSON is nested too deeply") from None
    except json.JSONDecodeError as error:
        raise InputError(f"{source} is not valid JSON: {error}") from None
    except ValueError as error:  # e.g. an integer beyond Python's digit limit
        raise InputError(f"{source} is not valid JSON: {error}") from None
    if isinstance(data, dict) and data.get("schema_name") == "grac-certificate" \
            and data.get("version") != SCHEMA_VERSION and isinstance(data.get("version"), int) \
            and not isinstance(data.get("version"), bool):
        raise InputError(f"{source} is a version {data['version']} certificate; this verifier "
                         f"reads version {SCHEMA_VERSION} (make it again with this toolkit)")
    try:
        return Certificate.model_validate(data)
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(part) for part in first.get("loc", ()))
        message = first.get("msg", "invalid").removeprefix("Value error, ")
        raise InputError(f"{source} is malformed at {where or 'top level'}: {message}") from None
    except RecursionError:
        raise InputError(f"{source} is rejected: the JSON is nested too deeply") from None


def read_certificate(path: str | Path) -> Certificate:
    """Read and parse a certificate file (InputError for a missing, oversized or bad file)."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise InputError(f"{path} has {size} bytes, more than a certificate may "
                             f"({MAX_BYTES})")
        data = path.read_bytes()
    except OSError as error:
        raise InputError(f"cannot read {path}: {error.strerror}") from error
    return parse_certificate(data, source=str(path))
