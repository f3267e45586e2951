"""The fast block path: a CARMEN log read in blocks of whole lines, tokenized by the
compiled tokenizer (:mod:`placelab.io._tokenize`) and parsed to arrays, block by block.

Lines that fail a check go through the exact parsers of :mod:`placelab.io.carmen.lines`.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from placelab.io._records import (
    BadRecord,
    SkipLog,
    StreamDamage,
    read_bytes,
)
from placelab.io._tokenize import BLANK, OTHER, TAGS, tokenize
from placelab.io.carmen.lines import (
    SCAN_TAGS,
    TWO_PI,
    Scan,
    parse_edge,
    parse_odom,
    parse_old_laser,
    parse_robotlaser,
    parse_vertex,
)

#: Longest line read (bytes): a longer line is a bad record (named by its number) and is
#: skipped without being held in memory.
MAX_LINE_BYTES = 1 << 20
#: Bytes read (and tokenized) at a time.
_BLOCK_BYTES = 4 << 20
#: Distinct names of unknown message types kept in ``meta["counts"]``; more are "(other)".
_MAX_TAG_NAMES = 20
_MAX_PARAMS = 1000
_LASER_TAGS = {TAGS.index(t): t for t in SCAN_TAGS}


@dataclass(frozen=True)
class _Cut:
    """The end of what can be read of a damaged gzip log (the last item of
    :func:`_read_blocks`): the damage and the bytes of the partial line before it."""

    damage: StreamDamage
    partial: int


def _read_blocks(
    path: Path, done: list[int], block_bytes: int = _BLOCK_BYTES
) -> Iterator[bytes | int | _Cut]:
    """Blocks of whole lines of a plain or gzipped file (the last line may lack its newline).

    ``done[0]`` is kept by the consumer: the number of lines it has seen (the reader uses it
    for line numbers without counting newlines itself). A line longer than
    :data:`MAX_LINE_BYTES` is not held: it comes as an empty line, announced just before
    by its length (an ``int`` instead of a block). A damaged or cut-short gzip stream ends
    the blocks with a :class:`_Cut`: every complete line before the damage has come out, the
    partial line after them is dropped (its length is in the cut).
    """
    carry = b""
    skipping = -1  # length so far of an over-long line being skipped, or -1
    for piece in read_bytes(path, block_bytes):
        if isinstance(piece, StreamDamage):
            yield _Cut(piece, len(carry) if skipping < 0 else skipping)
            return
        if skipping >= 0:
            nl = piece.find(b"\n")
            if nl < 0:
                skipping += len(piece)
                continue
            yield skipping + nl
            skipping = -1
            piece = piece[nl:]  # its newline ends the empty stand-in line
        data = carry + piece if carry else piece
        cut = data.rfind(b"\n")
        if cut < 0:
            carry = data
        else:
            carry = data[cut + 1 :]
            yield data[: cut + 1] if carry else data
        if len(carry) > MAX_LINE_BYTES:
            skipping, carry = len(carry), b""
    if skipping >= 0:
        yield skipping
        yield b"\n"
    elif carry:
        yield carry


@dataclass
class Rows:
    """Scans of one laser tag and one beam key from one block, in file order."""

    first: Scan  # the first of them (its ranges: the first row)
    lines: np.ndarray  # (k,) 1-based line numbers
    ordinals: np.ndarray  # (k,) index among the file's lines of this tag
    times: np.ndarray  # (k,) s
    poses: np.ndarray  # (k, 3) the lines' poses (m, m, rad)
    ranges: np.ndarray  # (k, n) m
    max_range: np.ndarray | None  # (k,) ROBOTLASER/RAWLASER max_range field (m)

    @property
    def tag(self) -> str:
        return self.first.tag

    @classmethod
    def of(cls, scans: list[Scan]) -> Rows:
        raw = scans[0].range_max is not None
        return cls(
            scans[0],
            np.array([s.line for s in scans], dtype=np.int64),
            np.array([s.ordinal for s in scans], dtype=np.int64),
            np.array([s.timestamp for s in scans]),
            np.stack([s.pose for s in scans]),
            np.stack([s.ranges for s in scans]),
            np.array([s.range_max for s in scans]) if raw else None,
        )

    def take(self, idx: np.ndarray) -> Rows:
        mr = None if self.max_range is None else self.max_range[idx]
        first = self.first
        if idx.size and idx[0] != 0:
            k = int(idx[0])
            first = Scan(first.tag, int(self.lines[k]), int(self.ordinals[k]), self.ranges[k],
                          float(self.times[k]), self.poses[k], first.start, first.step,
                          None if mr is None else float(mr[0]))  # fmt: skip
        return Rows(first, self.lines[idx], self.ordinals[idx], self.times[idx],
                     self.poses[idx], self.ranges[idx], mr)  # fmt: skip

    @staticmethod
    def concat(parts: list[Rows]) -> Rows:
        if len(parts) == 1:
            return parts[0]
        mr = None if parts[0].max_range is None else np.concatenate([p.max_range for p in parts])
        return Rows(
            parts[0].first,
            np.concatenate([p.lines for p in parts]),
            np.concatenate([p.ordinals for p in parts]),
            np.concatenate([p.times for p in parts]),
            np.concatenate([p.poses for p in parts]),
            np.concatenate([p.ranges for p in parts]),
            mr,
        )


class GrowingRows:
    """Rows of one (tag, key) copied into preallocated arrays (grown by half when full), so
    reading a log does not hold its blocks and a joined copy at the same time."""

    def __init__(self, rows: Rows, capacity: int) -> None:
        cap = max(capacity, rows.lines.shape[0])
        self.first = rows.first
        self.n = 0
        self.cols: dict[str, np.ndarray] = {
            "lines": np.empty(cap, np.int64),
            "ordinals": np.empty(cap, np.int64),
            "times": np.empty(cap),
            "poses": np.empty((cap, 3)),
            "ranges": np.empty((cap, rows.ranges.shape[1])),
        }
        if rows.max_range is not None:
            self.cols["max_range"] = np.empty(cap)
        self.add(rows)

    def add(self, rows: Rows) -> None:
        k = rows.lines.shape[0]
        cap = self.cols["lines"].shape[0]
        if self.n + k > cap:
            new = max(self.n + k, cap + cap // 2)
            for name, a in self.cols.items():
                grown = np.empty((new, *a.shape[1:]), a.dtype)
                grown[: self.n] = a[: self.n]
                self.cols[name] = grown
        for name, a in self.cols.items():
            a[self.n : self.n + k] = getattr(rows, name)
        self.n += k

    def rows(self) -> Rows:
        c = {name: a[: self.n] for name, a in self.cols.items()}
        return Rows(self.first, c["lines"], c["ordinals"], c["times"], c["poses"],
                     c["ranges"], c.get("max_range"))  # fmt: skip


def text_size(path: Path) -> int:
    """Bytes of text in the file: its size, or for gzip the size its trailer gives (modulo
    4 GiB, and of the last member only: an estimate, used to preallocate)."""
    size = path.stat().st_size
    with path.open("rb") as fh:
        if fh.read(2) != b"\x1f\x8b" or size < 18:
            return size
        fh.seek(-4, 2)
        isize = int.from_bytes(fh.read(4), "little")
    return max(isize, size)


class BlockParser:
    """Parses blocks of a CARMEN log: scan rows out, everything else gathered here."""

    def __init__(
        self, path: Path, log: SkipLog, *, keep_odom: bool = True, only: str | None = None
    ) -> None:
        self.path = path
        # only: parse the lines of this laser tag alone (the second pass of the chunked reader)
        self.want: np.ndarray | None = None
        if only is not None:
            self.want = np.zeros(OTHER + 1, dtype=np.uint8)
            self.want[TAGS.index(only)] = 1
        self.log = log
        self.keep_odom = keep_odom
        self.counts: Counter[str] = Counter()
        self.ignored: Counter[str] = Counter()
        self.params: dict[str, str] = {}
        self.odom_t: list[np.ndarray] = []
        self.odom_p: list[np.ndarray] = []
        self.vertex_ids: list[np.ndarray] = []
        self.vertex_poses: list[np.ndarray] = []
        self.n_lines = 0
        self.bytes_done = 0  # bytes of text parsed so far
        self.seen: np.ndarray = np.zeros(len(TAGS), dtype=np.int64)  # lines per known tag
        self.damage: StreamDamage | None = None  # where a damaged gzip stream broke off

    def blocks(self) -> Iterator[list[Rows]]:
        """The scan rows of every block of the file, in order."""
        long_line: tuple[int, int] | None = None
        done = [0]  # lines seen so far
        for data in _read_blocks(self.path, done):
            if isinstance(data, int):
                long_line = (done[0] + 1, data)
                continue
            if isinstance(data, _Cut):
                # the lines before the damage are kept; the damage is one bad record
                self.damage = data.damage
                self.log.bad(done[0] + 1, data.damage.describe(done[0], data.partial))
                return
            rows = self.feed(done[0] + 1, data, long_line)
            self.bytes_done += len(data)
            done[0] = self.n_lines
            long_line = None
            yield rows

    def feed(self, first_line: int, data: bytes, long_line: tuple[int, int] | None) -> list[Rows]:
        ls, ll, t0, nt, tags, vals, st, slow = tokenize(data, self.want)
        n_l = ls.shape[0]
        self.n_lines = first_line + n_l - 1
        bad: list[tuple[int, str]] = []
        if long_line is not None:
            bad.append((long_line[0], _too_long(long_line[1])))
        too_long = np.flatnonzero(ll > MAX_LINE_BYTES)
        for i in too_long.tolist():
            bad.append((first_line + i, _too_long(int(ll[i]))))
        tags = tags.copy()
        tags[too_long] = BLANK
        if self.want is not None:  # lines of other tags were not tokenized: leave them
            tags[self.want[tags] == 0] = BLANK
        n_tok = vals.shape[0]

        def fast(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            a = np.clip(a, 0, n_tok)
            b = np.clip(b, a, n_tok)
            return (slow[b] - slow[a]) == 0

        def at(k: np.ndarray) -> np.ndarray:
            return vals[np.clip(k, 0, max(n_tok - 1, 0))] if n_tok else np.zeros(k.shape)

        def whole_at(k: np.ndarray) -> np.ndarray:
            return st[np.clip(k, 0, max(n_tok - 1, 0))] == 2 if n_tok else np.zeros(k.shape, bool)

        def text(i: int) -> list[str]:
            return data[ls[i] : ls[i] + ll[i]].decode("utf-8", "replace").split()

        by_tag = np.bincount(tags, minlength=OTHER + 1)
        for code in np.flatnonzero(by_tag[: len(TAGS)]).tolist():
            self.counts[TAGS[code]] += int(by_tag[code])
        for i in np.flatnonzero(tags == OTHER).tolist():
            head = data[ls[i] : ls[i] + min(int(ll[i]), 200)].split(None, 1)[0]
            name = head.decode("utf-8", "replace")
            name = name if len(name) <= 40 else name[:37] + "..."
            if name not in self.counts and len(self.ignored) >= _MAX_TAG_NAMES:
                name = "(other)"
            self.counts[name] += 1
            self.ignored[name] += 1
        for i in np.flatnonzero(tags == TAGS.index("PARAM")).tolist():
            parts = text(i)
            if len(parts) < 3:
                bad.append((first_line + i, "truncated line? PARAM needs a name and a value"))
            elif parts[1] in self.params or len(self.params) < _MAX_PARAMS:
                self.params[parts[1][:80]] = parts[2][:80]

        # ODOM x y theta tv rv accel timestamp host logger_timestamp
        rows = np.flatnonzero(tags == TAGS.index("ODOM"))
        if rows.size and self.keep_odom:
            f = t0[rows]
            good = (nt[rows] == 10) & fast(f + 1, f + 8)
            v = at(f[good, None] + 1 + np.arange(7))
            t_list, p_list, l_list = [v[:, 6]], [v[:, 0:3]], [rows[good]]
            for i in rows[~good].tolist():
                try:
                    t, pose = parse_odom(text(i))
                except BadRecord as exc:
                    bad.append((first_line + i, exc.reason))
                    continue
                t_list.append(np.array([t]))
                p_list.append(pose[None, :])
                l_list.append(np.array([i]))
            order = np.argsort(np.concatenate(l_list), kind="stable")
            if order.size:
                self.odom_t.append(np.concatenate(t_list)[order])
                self.odom_p.append(np.concatenate(p_list)[order])
        elif rows.size:  # not kept, but still checked
            f = t0[rows]
            good = (nt[rows] == 10) & fast(f + 1, f + 8)
            for i in rows[~good].tolist():
                try:
                    parse_odom(text(i))
                except BadRecord as exc:
                    bad.append((first_line + i, exc.reason))

        # VERTEX2 id x y theta
        rows = np.flatnonzero(tags == TAGS.index("VERTEX2"))
        if rows.size:
            f = t0[rows]
            good = (nt[rows] == 5) & whole_at(f + 1) & (at(f + 1) >= 0) & fast(f + 2, f + 5)
            ids = [at(f[good] + 1).astype(np.int64)]
            poses = [at(f[good, None] + 2 + np.arange(3))]
            lines = [rows[good]]
            for i in rows[~good].tolist():
                try:
                    vid, pose = parse_vertex(text(i))
                except BadRecord as exc:
                    bad.append((first_line + i, exc.reason))
                    continue
                # ids past 2**62 match no scan (and would not fit an int64)
                ids.append(np.array([min(vid, 2**62)], dtype=np.int64))
                poses.append(pose[None, :])
                lines.append(np.array([i]))
            order = np.argsort(np.concatenate(lines), kind="stable")
            if order.size:
                self.vertex_ids.append(np.concatenate(ids)[order])
                self.vertex_poses.append(np.concatenate(poses)[order])

        # EDGE2 from to values...: checked and counted
        rows = np.flatnonzero(tags == TAGS.index("EDGE2"))
        if rows.size:
            f = t0[rows]
            good = (nt[rows] >= 6) & whole_at(f + 1) & whole_at(f + 2)
            good &= (at(f + 1) >= 0) & (at(f + 2) >= 0) & fast(f + 3, f + nt[rows])
            for i in rows[~good].tolist():
                try:
                    parse_edge(text(i))
                except BadRecord as exc:
                    bad.append((first_line + i, exc.reason))

        out: list[Rows] = []
        for code, tag in _LASER_TAGS.items():
            rows = np.flatnonzero(tags == code)
            if not rows.size:
                continue
            ordinals = self.seen[code] + np.arange(rows.size)
            self.seen[code] += rows.size
            f = t0[rows]
            k = nt[rows]
            if tag in ("FLASER", "RLASER"):
                n = at(f + 1)
                good = (k >= 2) & whole_at(f + 1) & (n >= 1) & (k == n + 11)
                n = np.where(good, n, 0).astype(np.int64)
                good &= fast(f + 1, f + n + 9)
                fast_parts = self._old_rows(tag, rows, ordinals, f, n, good, vals, first_line)
                slow_parse = parse_old_laser
            else:
                raw = tag.startswith("RAWLASER")
                n_tail = 3 if raw else 14
                n = at(f + 8)
                good = (k >= 10) & fast(f + 2, f + 8) & whole_at(f + 8) & (n >= 1)
                n = np.where(good, n, 0).astype(np.int64)
                good &= (k >= 10 + n) & whole_at(f + 9 + n) & fast(f + 9, f + 9 + n)
                m = np.where(good, at(f + 9 + n), 0).astype(np.int64)
                good &= (m >= 0) & (k == 10 + n_tail + n + m)
                good &= fast(f + 10 + n + m, f + 8 + n + m + n_tail)
                step, max_range = at(f + 4), at(f + 5)
                good &= (step > 0) & (n * step <= TWO_PI + 1e-6) & (max_range > 0)
                fast_parts = self._robot_rows(
                    tag, rows, ordinals, f, n, m, n_tail, good, vals, first_line
                )
                slow_parse = parse_robotlaser
            slow_scans: list[Scan] = []
            neg, kept = _negative_rows(fast_parts, rows)
            for j in np.flatnonzero(~good | neg).tolist():
                i = int(rows[j])
                try:
                    slow_scans.append(slow_parse(text(i), first_line + i, int(ordinals[j])))
                except BadRecord as exc:
                    bad.append((first_line + i, exc.reason))
            out.extend(_by_key(kept, slow_scans))
        bad.sort()
        end = first_line + n_l - 1
        for line, reason in bad:
            if line == end and n_l and not data.endswith(b"\n"):  # the file is cut mid-line
                reason = (
                    f"{reason}; the file ends in this line (no newline after it): cut short? "
                    f"The last complete line is line {line - 1}"
                )
            self.log.bad(line, reason)
        return out

    @staticmethod
    def _old_rows(
        tag: str,
        rows: np.ndarray,
        ordinals: np.ndarray,
        f: np.ndarray,
        n: np.ndarray,
        good: np.ndarray,
        vals: np.ndarray,
        first_line: int,
    ) -> list[tuple[np.ndarray, Rows]]:
        """FLASER/RLASER rows that passed the checks, per beam count (indices are valid)."""
        parts = []
        for nb in np.unique(n[good]).tolist():
            sel = np.flatnonzero(good & (n == nb))
            fs = f[sel]
            ranges = vals[fs[:, None] + 2 + np.arange(nb)]
            tail = vals[fs[:, None] + 2 + nb + np.arange(7)]
            parts.append((sel, Rows(
                Scan(tag, first_line + int(rows[sel[0]]), int(ordinals[sel[0]]), ranges[0],
                      float(tail[0, 6]), tail[0, 0:3].copy()),
                first_line + rows[sel], ordinals[sel], tail[:, 6], tail[:, 0:3], ranges, None,
            )))  # fmt: skip
        return parts

    @staticmethod
    def _robot_rows(
        tag: str,
        rows: np.ndarray,
        ordinals: np.ndarray,
        f: np.ndarray,
        n: np.ndarray,
        m: np.ndarray,
        n_tail: int,
        good: np.ndarray,
        vals: np.ndarray,
        first_line: int,
    ) -> list[tuple[np.ndarray, Rows]]:
        """ROBOTLASER/RAWLASER rows that passed the checks, per key (indices are valid)."""
        parts = []
        raw = n_tail == 3
        for nb in np.unique(n[good]).tolist():
            sel = np.flatnonzero(good & (n == nb))
            fs = f[sel]
            ranges = vals[fs[:, None] + 9 + np.arange(nb)]
            tail = vals[(fs + 10 + nb + m[sel])[:, None] + np.arange(n_tail - 2)]
            start, step, max_range = vals[fs + 2], vals[fs + 4], vals[fs + 5]
            poses = np.zeros((sel.size, 3)) if raw else tail[:, 0:3]
            # one Rows per distinct line layout (the key), in file order
            keys = [
                (nb, round(a, 5), round(b, 7))
                for a, b in zip(start.tolist(), step.tolist(), strict=True)
            ]
            for key in dict.fromkeys(keys):
                sub = np.array([q for q, kk in enumerate(keys) if kk == key])
                s0 = int(sub[0])
                parts.append((sel[sub], Rows(
                    Scan(tag, first_line + int(rows[sel[s0]]), int(ordinals[sel[s0]]),
                          ranges[s0], float(tail[s0, -1]), poses[s0].copy(), float(start[s0]),
                          float(step[s0]), float(max_range[s0])),
                    first_line + rows[sel[sub]], ordinals[sel[sub]], tail[sub, -1], poses[sub],
                    ranges[sub], max_range[sub],
                )))  # fmt: skip
        return parts

    def odometry(self) -> tuple[np.ndarray, np.ndarray]:
        if not self.odom_t:
            return np.empty(0), np.empty((0, 3))
        return np.concatenate(self.odom_t), np.concatenate(self.odom_p)

    def vertices(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(sorted ids, poses)`` with the last line of an id winning; None without vertices."""
        if not self.vertex_ids:
            return None
        ids = np.concatenate(self.vertex_ids)[::-1]
        poses = np.concatenate(self.vertex_poses)[::-1]
        u, first = np.unique(ids, return_index=True)
        return u, poses[first]


def _too_long(n_bytes: int) -> str:
    return (
        f"line of {n_bytes} bytes; lines longer than {MAX_LINE_BYTES} bytes are not read "
        "(not a CARMEN message)"
    )


def _negative_rows(
    parts: list[tuple[np.ndarray, Rows]], rows: np.ndarray
) -> tuple[np.ndarray, list[Rows]]:
    """Rows with a negative range (they go to the exact parser, which names the beam), and the
    fast rows without them."""
    neg = np.zeros(rows.shape[0], dtype=bool)
    kept = []
    for sel, r in parts:
        hit = r.ranges.min(axis=1) < 0  # fast values are finite
        if hit.any():
            neg[sel[hit]] = True
            ok = np.flatnonzero(~hit)
            if ok.size:
                kept.append(r.take(ok))
        else:
            kept.append(r)
    return neg, kept


def _by_key(fast: list[Rows], slow: list[Scan]) -> list[Rows]:
    """Fast rows and exactly parsed scans, merged per key in file order; keys in order of
    their first line."""
    groups: dict[tuple[Any, ...], list[Rows]] = {}
    for r in fast:
        groups.setdefault(r.first.key(), []).append(r)
    by_key: dict[tuple[Any, ...], list[Scan]] = {}
    for sc in slow:
        by_key.setdefault(sc.key(), []).append(sc)
    for key, scans in by_key.items():
        groups.setdefault(key, []).append(Rows.of(scans))
    out = []
    for parts_k in groups.values():
        r = Rows.concat(parts_k)
        order = np.argsort(r.lines, kind="stable")
        if (order != np.arange(order.size)).any():
            r = r.take(order)
        out.append(r)
    out.sort(key=lambda r: int(r.lines[0]))
    return out
