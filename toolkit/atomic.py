"""Atomic file writes: a file is either its old self or completely new, never half written.

Every output file the toolkit writes (certificates, reports, trajectory CSVs) goes through
:func:`atomic_writes`: the contents are written to temporary files in the target's own folder
(same file system, so the final ``os.replace`` is atomic), flushed and synced, and only when
*every* file of the group was written are they renamed into place. On any failure (a full disk,
a size limit, an exception in the code producing the contents) the temporary files are removed
and the old files are left intact.

Examples
--------
>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> with atomic_writes([folder / "a.txt"]) as (a,):
...     _ = a.write_text("new", encoding="utf-8")
>>> (folder / "a.txt").read_text(encoding="utf-8")
'new'
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

from toolkit.errors import InputError

__all__ = ["atomic_writes", "save_figure_atomic", "write_text_atomic"]


@contextlib.contextmanager
def atomic_writes(targets: Sequence[str | Path]) -> Iterator[tuple[Path, ...]]:
    """Yield temporary paths to write; on success rename each onto its target, all together.

    Parameters
    ----------
    targets : sequence of path
        The files to (re)write. Their folders must exist.

    Yields
    ------
    tuple of Path
        One temporary path per target, in the same folder as the target.

    Raises
    ------
    InputError
        A target's folder does not exist or cannot be written (one sentence).
    """
    finals = [Path(t) for t in targets]
    temporaries: list[Path] = []
    try:
        for final in finals:
            folder = final.parent if str(final.parent) else Path(".")
            if not folder.is_dir():
                raise InputError(f"cannot write {final}: the folder {folder} does not exist")
            try:
                handle, name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp",
                                                dir=folder)
            except OSError as error:
                raise InputError(f"cannot write {final}: {error.strerror}") from error
            os.close(handle)
            temporaries.append(Path(name))
        yield tuple(temporaries)
        for temporary in temporaries:
            with temporary.open("rb") as handle:
                os.fsync(handle.fileno())
        for temporary, final in zip(temporaries, finals, strict=True):
            if final.exists():
                with contextlib.suppress(OSError):
                    os.chmod(temporary, os.stat(final).st_mode & 0o7777)
            else:
                with contextlib.suppress(OSError):
                    umask = os.umask(0)
                    os.umask(umask)
                    os.chmod(temporary, 0o666 & ~umask)
            os.replace(temporary, final)
    except OSError as error:
        raise InputError(f"cannot write {error.filename or finals[0]}: {error.strerror}") \
            from error
    finally:
        for temporary in temporaries:
            with contextlib.suppress(FileNotFoundError):
                temporary.unlink()


def write_text_atomic(target: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``target`` atomically (see :func:`atomic_writes`)."""
    with atomic_writes([target]) as (temporary,):
        temporary.write_text(text, encoding="utf-8")


def save_figure_atomic(figure, target: str | Path, **kwargs) -> Path:  # noqa: ANN001 - Figure
    """Save a matplotlib figure to ``target`` atomically (see :func:`atomic_writes`).

    The format comes from the target's suffix (``png`` without one): the temporary file's own
    suffix is ``.tmp``, so it is passed to ``savefig`` explicitly. Keyword arguments go to
    ``savefig`` (``dpi``, ...).
    """
    target = Path(target)
    kind = target.suffix.lstrip(".").lower() or "png"
    with atomic_writes([target]) as (temporary,):
        figure.savefig(temporary, format=kind, **kwargs)
    return target
