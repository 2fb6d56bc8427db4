"""Reading a certificate file: bounded, strict, and never a traceback.

Part of the trusted base. Before the schema validates anything:

- the file is at most :data:`MAX_BYTES` and valid UTF-8 (no BOM, no binary);
- JSON numbers have at most :data:`MAX_NUMBER_CHARS` characters (a million-digit number would
  otherwise cost minutes) and are read as exact decimals, never floats; ``NaN`` and
  ``Infinity`` are rejected;
- an object with a duplicate key is rejected (JSON parsers differ on which copy wins);
- nesting deeper than :data:`MAX_DEPTH` is rejected (a certificate needs 7 levels, a robust
  certificate, whose members are certificates three levels down, 10);
- at most :data:`MAX_NODES` network nodes and as many machines, in a certificate and in every
  member of a robust certificate, and at most :data:`MAX_MEMBERS` members.

:func:`parse_certificate` reads a (version 3) certificate only; :func:`parse_any_certificate`
also a robust certificate, by its ``schema_name``.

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
from toolkit.verifier.schema import (
    ROBUST_SCHEMA_NAME,
    ROBUST_SCHEMA_VERSION,
    SCHEMA_NAME,
    SCHEMA_VERSION,
    Certificate,
    RobustCertificate,
)

__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_MEMBERS", "MAX_NODES", "parse_any_certificate",
           "parse_certificate", "read_any_certificate", "read_certificate"]

#: largest certificate file read (bytes): a dense 2000-node network fits
MAX_BYTES = 512 * 1024 * 1024
#: deepest nesting of arrays and objects accepted (a certificate needs 7, a robust one 10)
MAX_DEPTH = 16
#: most network nodes (and machines) accepted, per certificate
MAX_NODES = 2000
#: most members of a robust certificate (every N-1 and N-2 outage of a mid-size case, twice)
MAX_MEMBERS = 10000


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
    members = data.get("members")
    if isinstance(members, list):
        if len(members) > MAX_MEMBERS:
            raise _Rejected(f"{len(members)} members (at most {MAX_MEMBERS})")
        for member in members:
            if isinstance(member, dict):
                _sizes(member.get("certificate"))


def _version_check(data: object, source: str) -> None:
    """A sentence for a certificate of another version (before the schema's generic error)."""
    if not isinstance(data, dict):
        return
    version = data.get("version")
    if not isinstance(version, int) or isinstance(version, bool):
        return
    for name, supported, what in ((SCHEMA_NAME, SCHEMA_VERSION, "certificate"),
                                  (ROBUST_SCHEMA_NAME, ROBUST_SCHEMA_VERSION,
                                   "robust certificate")):
        if data.get("schema_name") == name and version != supported:
            raise InputError(f"{source} is a version {version} {what}; this verifier reads "
                             f"version {supported} (make it again with this toolkit)")


def _load(text: str | bytes, source: str) -> object:
    """The JSON value of a file's text, under every limit of this module."""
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
    _version_check(data, source)
    if isinstance(data, dict) and isinstance(data.get("members"), list):
        for k, member in enumerate(data["members"]):
            if isinstance(member, dict):
                _version_check(member.get("certificate"), f"{source} (member {k})")
    return data


def _validate(model: type[Certificate] | type[RobustCertificate], data: object,
              source: str) -> Certificate | RobustCertificate:
    try:
        return model.model_validate(data)
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(part) for part in first.get("loc", ()))
        message = first.get("msg", "invalid").removeprefix("Value error, ")
        raise InputError(f"{source} is malformed at {where or 'top level'}: {message}") from None
    except RecursionError:
        raise InputError(f"{source} is rejected: the JSON is nested too deeply") from None


def parse_certificate(text: str | bytes, source: str = "certificate") -> Certificate:
    """Parse a (version 3) certificate's JSON text under the limits of this module.

    Raises
    ------
    InputError
        For text that breaks a limit, is not JSON, or does not match the schema (one sentence);
        a robust certificate is refused with a sentence naming :func:`parse_any_certificate`.
    """
    data = _load(text, source)
    if isinstance(data, dict) and data.get("schema_name") == ROBUST_SCHEMA_NAME:
        raise InputError(f"{source} is a robust certificate (one certificate per contingency); "
                         "read it with read_any_certificate")
    return _validate(Certificate, data, source)  # type: ignore[return-value]


def parse_any_certificate(text: str | bytes, source: str = "certificate"
                          ) -> Certificate | RobustCertificate:
    """Parse a certificate or a robust certificate (by its ``schema_name``), same limits.

    Raises
    ------
    InputError
        As :func:`parse_certificate`.
    """
    data = _load(text, source)
    robust = isinstance(data, dict) and data.get("schema_name") == ROBUST_SCHEMA_NAME
    return _validate(RobustCertificate if robust else Certificate, data, source)


def _read_bytes(path: Path) -> bytes:
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise InputError(f"{path} has {size} bytes, more than a certificate may "
                             f"({MAX_BYTES})")
        return path.read_bytes()
    except OSError as error:
        raise InputError(f"cannot read {path}: {error.strerror}") from error


def read_certificate(path: str | Path) -> Certificate:
    """Read and parse a certificate file (InputError for a missing, oversized or bad file)."""
    path = Path(path)
    return parse_certificate(_read_bytes(path), source=str(path))


def read_any_certificate(path: str | Path) -> Certificate | RobustCertificate:
    """Read a certificate or a robust certificate file (InputError as :func:`read_certificate`)."""
    path = Path(path)
    return parse_any_certificate(_read_bytes(path), source=str(path))
