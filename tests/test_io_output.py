"""Outputs: checked before any work, written atomically (complete or absent)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from placelab.io import InputError, atomic_write, check_output_path


def test_check_output_path_refuses_a_folder(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"output path is a folder") as exc:
        check_output_path(tmp_path)
    assert str(tmp_path) in str(exc.value)


def test_check_output_path_refuses_a_path_under_a_file(tmp_path: Path) -> None:
    f = tmp_path / "some.log"
    f.write_text("x")
    with pytest.raises(InputError, match=r"lies under .*some\.log, which is a file"):
        check_output_path(f / "sub" / "x.csv")


def test_check_output_path_creates_the_parent(tmp_path: Path) -> None:
    p = check_output_path(tmp_path / "a" / "b" / "x.csv")
    assert p.parent.is_dir() and not p.exists()


def test_atomic_write_replaces_only_when_complete(tmp_path: Path) -> None:
    p = tmp_path / "out.csv"
    p.write_text("old\n")
    with pytest.raises(RuntimeError), atomic_write(p, newline="") as fh:
        fh.write("half a row")
        raise RuntimeError("killed")
    assert p.read_text() == "old\n"
    assert os.listdir(tmp_path) == ["out.csv"]  # the temporary file is gone
    with atomic_write(p) as fh:
        fh.write("new\n")
    assert p.read_text() == "new\n"
    with atomic_write(tmp_path / "b.bin", "wb") as fh:
        fh.write(b"\x00")
    mode = (tmp_path / "b.bin").stat().st_mode & 0o777
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask


def test_atomic_write_checks_the_path_first(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="folder"), atomic_write(tmp_path) as fh:
        fh.write("never")
