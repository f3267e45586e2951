"""Shared helpers of the readers: skipped-record bookkeeping and opening (maybe gzipped) text."""

from __future__ import annotations

import gzip
import io
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from placelab.io.errors import InputError
from placelab.scan import SkippedRecord

_GZIP_MAGIC = b"\x1f\x8b"


#: Longest piece of input an error message quotes (characters).
QUOTE_LIMIT = 80


def quote(value: object, limit: int = QUOTE_LIMIT) -> str:
    """``repr``-like text of a piece of input, cut to ``limit`` characters (``...`` marks a cut)
    so that junk input cannot make a megabyte-long error line."""
    text = value if isinstance(value, str) else str(value)
    text = repr(text) if isinstance(value, str) else text
    return text if len(text) <= limit else text[: limit - 3] + "..."


class BadRecord(Exception):
    """One record (line or message) that cannot be used; ``reason`` says what was expected."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class SkipLog:
    """Collects bad records: raises at the first one, or (``skip_bad``) records and goes on.

    ``where`` is ``"line"`` (text logs, 1-based) or ``"index"`` (messages of a bag, 0-based).
    """

    def __init__(self, path: str | Path, *, skip_bad: bool, where: str = "line") -> None:
        self.path = Path(path)
        self.skip_bad = skip_bad
        self.where = where
        self.items: list[SkippedRecord] = []

    def bad(self, position: int, reason: str) -> None:
        """A bad record at ``position``: an :class:`InputError` unless skipping."""
        if not self.skip_bad:
            line, index = (position, None) if self.where == "line" else (None, position)
            raise InputError(reason, path=self.path, line=line, index=index)
        self.note(position, reason)

    def note(self, position: int, reason: str) -> None:
        """A record left out on purpose (not an error, e.g. an unpaired rear scan): recorded."""
        if self.where == "line":
            self.items.append(SkippedRecord(reason, line=position))
        else:
            self.items.append(SkippedRecord(reason, index=position))

    def sort(self) -> None:
        """Put the records in input order (readers that merge streams collect them out of
        order)."""
        self.items.sort(key=lambda r: (r.line if self.where == "line" else r.index) or 0)

    def to_meta(self) -> dict[str, Any]:
        """The ``meta`` entries of the records, as :class:`~placelab.scan.SetInfo` reads them:
        ``skipped`` (each a :meth:`~placelab.scan.SkippedRecord.to_dict`) and ``n_skipped``,
        written also when none was skipped (the reader counted: ``info`` shows 0)."""
        return {"skipped": [r.to_dict() for r in self.items], "n_skipped": len(self.items)}


def binary_opener(path: Path) -> Any:
    """``gzip.open`` or ``open`` for ``path`` (gzip told by its magic bytes), after checking
    that the path is a file."""
    if path.is_dir():
        raise InputError("is a folder; expected a CARMEN log file (.log, .clf, .gz)", path=path)
    if not path.is_file():
        raise InputError("no such file", path=path)
    with path.open("rb") as fh:
        magic = fh.read(2)
    return gzip.open if magic == _GZIP_MAGIC else open


@dataclass(frozen=True)
class StreamDamage:
    """Where a gzip stream breaks off: everything before it was read, nothing after it.

    ``offset`` is the number of bytes of the file read without error (the file's size when it
    is cut short), ``file_size`` the file's size (bytes), ``cut_short`` True when the file ends
    before the stream's end marker (a truncated copy), False for damaged data; ``reason`` the
    decompressor's message.
    """

    reason: str
    offset: int
    file_size: int
    cut_short: bool

    def describe(self, last_line: int, partial: int) -> str:
        """What was lost, for an error message: the last complete line (1-based, 0 = none) and
        the bytes of the partial line after it that were dropped."""
        tail = (
            f" ({partial} bytes of line {last_line + 1} after it are left out)"
            if partial
            else ""
        )
        if self.cut_short:
            what = (
                f"truncated gzip stream: the file ends at byte {self.file_size} before the "
                "stream's end marker, so the rest of the log is missing"
            )
        elif "check" in self.reason:  # the trailer's CRC or length: the data decoded, wrongly
            what = (
                f"corrupt gzip stream: the checksum at byte {self.offset} of {self.file_size} "
                f"does not match the data ({self.reason}), so some lines before it are damaged"
            )
        else:
            what = (
                f"corrupt gzip stream at byte {self.offset} of {self.file_size} ({self.reason}): "
                f"the last {self.file_size - self.offset} bytes of the file cannot be read"
            )
        return (
            f"{what}; the last complete line is line {last_line}{tail}; expected a complete "
            "gzip file (skip_bad / --skip-bad keeps the lines before the damage)"
        )


#: Compressed bytes fed to the decompressor at a time (the unit redone byte by byte when it
#: hits damage, so that every byte before the damage is kept).
_RAW_CHUNK = 1 << 18


def read_bytes(path: Path, block_bytes: int) -> Iterator[bytes | StreamDamage]:
    """The bytes of a plain or gzipped file (gzip told by its magic bytes), in pieces of about
    ``block_bytes``; several gzip members are read one after the other.

    A damaged or cut-short gzip stream does not raise: every byte decoded before the damage
    comes out, then one :class:`StreamDamage` ends the stream (the caller decides whether that
    is an error). Zero bytes after the last member (padding) are ignored.
    """
    opener = binary_opener(path)
    if opener is open:
        with path.open("rb") as fh:
            while piece := fh.read(block_bytes):
                yield piece
        return
    size = path.stat().st_size
    pending: list[bytes] = []
    n_pending = 0
    d: Any = zlib.decompressobj(31)
    pos = 0  # bytes of the file fed so far
    between = False  # after a member's end: the next bytes start a member, or are padding
    damage: StreamDamage | None = None
    with path.open("rb") as fh:
        while damage is None and (raw := fh.read(_RAW_CHUNK)):
            while raw:
                if between:
                    if raw.strip(b"\0") == b"":  # padding (so far)
                        pos += len(raw)
                        break
                    if raw[:2] != _GZIP_MAGIC and len(raw) >= 2:
                        damage = StreamDamage("data after the last gzip member is not gzip",
                                              pos, size, cut_short=False)  # fmt: skip
                        break
                    d, between = zlib.decompressobj(31), False
                before = d.copy()
                try:
                    piece = d.decompress(raw)
                except zlib.error as exc:
                    # redo this chunk a byte at a time: keep what precedes the bad byte
                    d, k, good = before, 0, []
                    try:
                        for k in range(len(raw)):
                            good.append(d.decompress(raw[k : k + 1]))
                    except zlib.error:
                        pass
                    pending.extend(good)
                    damage = StreamDamage(str(exc), pos + k, size, cut_short=False)
                    break
                pending.append(piece)
                n_pending += len(piece)
                if d.eof:
                    rest = d.unused_data
                    pos += len(raw) - len(rest)
                    raw, between = rest, True
                else:
                    pos += len(raw)
                    raw = b""
            if n_pending >= block_bytes:
                yield b"".join(pending)
                pending, n_pending = [], 0
    if damage is None and not between:
        cut = "the file is empty" if size == 0 else "no end-of-stream marker"
        damage = StreamDamage(cut, size, size, cut_short=True)
    if pending:
        yield b"".join(pending)
    if damage is not None:
        yield damage


def open_text_lines(path: str | Path) -> Iterator[tuple[int, str]]:
    """``(line number, text)`` of a plain or gzipped text file (gzip told by its magic bytes).

    Undecodable bytes become U+FFFD rather than failing (the parser then reports the field). A
    corrupt or truncated gzip stream raises :class:`InputError` naming the last good line.
    """
    path = Path(path)
    opener = binary_opener(path)
    lineno = 0
    try:
        with (
            opener(path, "rb") as raw,
            io.TextIOWrapper(raw, encoding="utf-8", errors="replace") as text,
        ):
            for lineno, line in enumerate(text, start=1):
                yield lineno, line
    except (gzip.BadGzipFile, EOFError, zlib.error, OSError) as exc:
        raise InputError(
            f"corrupt or truncated gzip stream after line {lineno} ({exc}); expected a complete "
            "gzip file",
            path=path,
            line=lineno + 1,
        ) from None


def interpolate_poses(
    t_src: np.ndarray, poses_src: np.ndarray, t_query: np.ndarray, *, max_gap: float = 1.0
) -> np.ndarray:
    """Poses ``(x, y, theta)`` at ``t_query`` (s) by linear interpolation of timed poses.

    ``t_src`` ``(K,)`` seconds, ``poses_src`` ``(K, 3)``; theta is unwrapped before
    interpolating and wrapped to ``(-pi, pi]`` after. A query more than ``max_gap`` seconds from
    the nearest source pose, or outside the source time span, gets a NaN row (unknown). Returns
    ``(len(t_query), 3)``.
    """
    t_query = np.asarray(t_query, dtype=np.float64)
    out = np.full((t_query.shape[0], 3), np.nan)
    if t_src.shape[0] == 0:
        return out
    order = np.argsort(t_src, kind="stable")
    t = np.asarray(t_src, dtype=np.float64)[order]
    p = np.asarray(poses_src, dtype=np.float64)[order]
    theta = np.unwrap(p[:, 2])
    inside = (t_query >= t[0]) & (t_query <= t[-1]) & np.isfinite(t_query)
    if t.shape[0] > 1:
        j = np.clip(np.searchsorted(t, t_query, side="left"), 1, t.shape[0] - 1)
        gap = np.minimum(np.abs(t_query - t[j - 1]), np.abs(t[j] - t_query))
    else:
        gap = np.abs(t_query - t[0])
    ok = inside & (gap <= max_gap)
    if t.shape[0] == 1:
        out[ok] = p[0]
        return out
    q = t_query[ok]
    out[ok, 0] = np.interp(q, t, p[:, 0])
    out[ok, 1] = np.interp(q, t, p[:, 1])
    th = np.interp(q, t, theta)
    out[ok, 2] = np.arctan2(np.sin(th), np.cos(th))
    return out
