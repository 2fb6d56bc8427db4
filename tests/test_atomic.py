"""toolkit.atomic: a file is its old self or completely new, never half written, no leftovers."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest

from toolkit.atomic import atomic_writes, save_figure_atomic, write_text_atomic
from toolkit.errors import InputError


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_success_replaces_every_file_of_the_group(tmp_path):
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("old a")
    with atomic_writes([a, b]) as (ta, tb):
        assert ta.parent == tmp_path and tb.parent == tmp_path
        assert a.read_text() == "old a" and not b.exists()  # nothing moves before the end
        ta.write_text("new a")
        tb.write_text("new b")
    assert a.read_text() == "new a" and b.read_text() == "new b"
    assert leftovers(tmp_path) == []


def test_write_text_atomic_keeps_the_permissions_of_the_old_file(tmp_path):
    target = tmp_path / "report.md"
    target.write_text("old")
    os.chmod(target, 0o640)
    write_text_atomic(target, "new é")
    assert target.read_text(encoding="utf-8") == "new é"
    assert target.stat().st_mode & 0o777 == 0o640
    fresh = tmp_path / "fresh.md"
    write_text_atomic(fresh, "x")
    umask = os.umask(0)
    os.umask(umask)
    assert fresh.stat().st_mode & 0o777 == 0o666 & ~umask


def test_an_exception_inside_the_block_leaves_the_old_files(tmp_path):
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("old a")
    b.write_text("old b")
    with pytest.raises(RuntimeError, match="boom"), atomic_writes([a, b]) as (ta, tb):
        ta.write_text("new a")
        tb.write_text("half")
        raise RuntimeError("boom")
    assert a.read_text() == "old a" and b.read_text() == "old b"
    assert leftovers(tmp_path) == []


def test_an_os_error_inside_the_block_is_one_sentence(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old")
    with pytest.raises(InputError, match="No space left on device") as error, \
            atomic_writes([target]) as (temporary,):
        temporary.write_text("t,delta\n0.0,")
        raise OSError(errno.ENOSPC, "No space left on device")
    assert "\n" not in str(error.value)
    assert target.read_text() == "old" and leftovers(tmp_path) == []


def test_a_failing_rename_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    import toolkit.atomic as atomic_module

    target = tmp_path / "out.txt"
    target.write_text("old")

    def refuse(src, dst):  # noqa: ANN001, ANN202
        raise OSError(errno.EACCES, "Permission denied", str(dst))

    monkeypatch.setattr(atomic_module.os, "replace", refuse)
    with pytest.raises(InputError, match="Permission denied"):
        write_text_atomic(target, "new")
    assert target.read_text() == "old" and leftovers(tmp_path) == []


def test_a_missing_folder_is_an_input_error(tmp_path):
    missing = tmp_path / "nowhere" / "out.txt"
    with pytest.raises(InputError, match="the folder .*nowhere does not exist"):
        write_text_atomic(missing, "x")
    with pytest.raises(InputError, match="does not exist"), atomic_writes([missing]):
        pytest.fail("the block must not run")
    assert not (tmp_path / "nowhere").exists()


def test_a_figure_is_saved_in_the_format_of_its_suffix(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    figure = Figure()
    figure.add_subplot().plot([0, 1], [1, 0])
    png, svg = tmp_path / "f.png", tmp_path / "f.svg"
    save_figure_atomic(figure, png, dpi=50)
    save_figure_atomic(figure, svg)
    assert png.read_bytes().startswith(b"\x89PNG")
    assert b"<svg" in svg.read_bytes()
    assert leftovers(tmp_path) == []
