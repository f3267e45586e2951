"""Output files that are either complete or absent: checked before the work, written atomically.

``check_output_path`` fails at once (before any reading or fitting) when a path cannot be
written as a file: it is a folder, or a part of its parent path is a file. ``atomic_write``
writes to a temporary file in the target's folder and renames it over the target only when the
writing finished, so a killed run leaves the earlier file intact and never a half-written one
that looks complete.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from placelab.io.errors import InputError


def check_output_path(
    path: str | Path, *, create_parent: bool = True, folder: bool = False
) -> Path:
    """Check that ``path`` can be written as a file (or, with ``folder``, filled as a folder);
    returns it as a :class:`Path`.

    Parameters
    ----------
    path : str or Path
        The output file (or folder).
    create_parent : bool
        Create missing parent folders (as the writers do); with ``folder``, the
        folder itself.
    folder : bool
        The output is a folder (a report, a semantic map), not a file.

    Raises
    ------
    InputError
        Naming the path, when it is a folder but a file is expected (or a file but
        a folder is expected), or a file lies where a parent folder should be
        (``some.log/x.csv``), or the folder cannot be created.
    """
    path = Path(path)
    if not folder and path.is_dir():
        raise InputError("output path is a folder; expected a file name", path=path)
    if folder and path.exists() and not path.is_dir():
        raise InputError("output path is a file; expected a folder", path=path)
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InputError(
                    f"output path lies under {parent}, which is a file, not a folder", path=path
                )
            break
    if create_parent:
        target = path if folder else path.parent
        try:
            target.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(
                f"cannot create the output folder {target} ({exc.strerror or exc})",
                path=path,
            ) from None
    return path


@contextmanager
def atomic_write(path: str | Path, mode: str = "w", **open_kw: Any) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; on success it replaces ``path`` (``os.replace``).

    ``mode`` is ``"w"`` (text, ``open_kw`` such as ``encoding``/``newline`` go to ``open``) or
    ``"wb"``. If the block raises (or the process dies), ``path`` is untouched and the
    temporary file is removed (a killed process may leave a ``.<name>.*.tmp`` file behind, never
    a partial ``path``). The new file gets the permissions a plain ``open`` would give it.

    Parameters
    ----------
    path : str or Path
        The file to write.
    mode : str, default='w'
        ``"w"`` (text) or ``"wb"`` (binary).
    **open_kw
        Passed to ``open`` in text mode (``encoding``, ``newline``).

    Yields
    ------
    IO
        The open temporary file.

    Raises
    ------
    InputError
        The path cannot be written (see :func:`check_output_path`).
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write: mode {mode!r}; expected 'w' or 'wb'")
    path = check_output_path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    tmp_path = Path(tmp)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)
        with os.fdopen(fd, mode, **open_kw) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
