""":func:`read_carmen` and :func:`iter_carmen_chunks`: the readers that put the parts
together.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from placelab.io._records import (
    SkipLog,
    interpolate_poses,
    quote,
)
from placelab.io.carmen.blocks import BlockParser, GrowingRows, Rows, text_size
from placelab.io.carmen.codes import KeyStats
from placelab.io.carmen.lines import Laser
from placelab.io.carmen.merge import merge_front_rear
from placelab.io.carmen.plan import Plan, Side, plan_log
from placelab.io.errors import InputError
from placelab.scan import BeamLayout, ScanError, ScanSet


def read_carmen(
    path: str | Path,
    *,
    layout: str | BeamLayout | tuple[float, float] | None = None,
    laser: Laser = "front",
    skip_bad: bool = False,
    range_min: float | None = None,
    range_max: float | None = None,
    merge_tolerance: float = 0.05,
    max_range_code: float | str | None = "auto",
    run: str | None = None,
) -> ScanSet:
    """Read a CARMEN log (plain or gzip) into a scan set.

    Parameters
    ----------
    path : str or Path
        The log (``.log``, ``.clf``, ``.gz``; gzip is told by its magic bytes).
    layout : str or BeamLayout or tuple[float, float] or None
        Beam angles of old-format lines, ``"START:STEP"`` degrees (overrides PARAM
        lines and the defaults; also overrides the layout of ROBOTLASER lines).
    laser : Laser
        ``"front"`` (FLASER / ROBOTLASER1), ``"rear"`` (RLASER / ROBOTLASER2) or
        ``"merge"`` (front + rear at the same time -> one 360-degree scan).
    skip_bad : bool
        Skip bad lines (listed in ``meta["skipped"]``) instead of raising.
    range_min : float or None
        Smallest valid range (m), default 0.
    range_max : float or None
        Largest valid range (m); default the ROBOTLASER ``max_range`` field, or
        :data:`DEFAULT_RANGE_MAX` for old-format lines.
    merge_tolerance : float
        Largest time difference (s) of a front/rear pair for ``"merge"``.
    max_range_code : float or str or None
        Readings at or above this value (m) are "no return" codes and become
        ``+inf``; ``"auto"`` (default) finds the code of old-format lines with the default
        range_max (see :func:`find_max_range_code`); ``None`` or ``"off"`` keeps them.
    run : str or None
        Run id of every scan (default: the file name without ``.gz``/``.log``/``.clf``).

    Returns
    -------
    ScanSet
        ``M`` scans in log order; ``timestamps`` from the lines' timestamp field (s), poses
        (m, m, rad) from the lines, VERTEX2 or ODOM, ``record_index`` = the k-th line of the
        scan's message type (counting bad lines), ``meta`` with ``source``, ``format``,
        ``laser``, ``counts`` (lines per message type), ``layout_source``, ``pose_source``,
        ``params``, ``skipped`` / ``n_skipped``.

    Raises
    ------
    InputError
        A bad line (file, line number, what was expected) unless ``skip_bad``; an
        empty file; a log without scans of the chosen laser; a corrupt gzip stream.

    Notes
    -----
    The file is read in blocks of 4 MB, tokenized and parsed to float64 straight into arrays
    (lines over :data:`MAX_LINE_BYTES` are bad records). :func:`iter_carmen_chunks` reads a
    log of any length in bounded memory.
    """
    path = Path(path)
    opts = _check_options(path, laser, max_range_code)
    log = SkipLog(path, skip_bad=skip_bad, where="line")
    parser = BlockParser(path, log)
    rows: dict[tuple[str, tuple[Any, ...]], GrowingRows] = {}
    stats: dict[tuple[str, tuple[Any, ...]], KeyStats] = {}
    text_bytes = -1
    for block in parser.blocks():
        if text_bytes < 0:  # the file exists: it gave a block
            text_bytes = text_size(path)
        for r in block:
            k = (r.tag, r.first.key())
            if k in rows:
                rows[k].add(r)
            else:  # room for as many more as the rest of the file holds at this rate
                expect = r.lines.shape[0] * max(text_bytes / max(parser.bytes_done, 1), 1.0)
                rows[k] = GrowingRows(r, int(expect * 1.02) + 16)
            stats.setdefault(k, KeyStats(r.first)).update(r, opts)
    plan = plan_log(parser, stats, log, path, laser=laser, layout=layout, range_max=range_max,
                 max_range_code=max_range_code)  # fmt: skip
    parts = [_side_ranges(side, rows.pop((side.tag, side.key)).rows()) for side in plan.sides]
    rows.clear()
    if laser == "merge":
        group, lay, ranges = merge_front_rear(parts, plan, merge_tolerance, log, path)
    else:
        group, ranges = parts[0]
        lay = plan.sides[0].layout
    plan.meta.update(log.to_meta())
    _note_damage(plan, parser)
    return _scanset(path, group, lay, ranges, plan, parser, range_min, run)


def _note_damage(plan: Plan, parser: BlockParser) -> None:
    """``meta["stream_damage"]`` of a log read up to the damage of its gzip stream."""
    d = parser.damage
    if d is not None:
        plan.meta["stream_damage"] = {
            "last_line": parser.n_lines, "offset": d.offset, "file_size": d.file_size,
            "cut_short": d.cut_short,
        }  # fmt: skip


def iter_carmen_chunks(
    path: str | Path,
    *,
    chunk: int = 10_000,
    layout: str | BeamLayout | tuple[float, float] | None = None,
    laser: Laser = "front",
    skip_bad: bool = False,
    range_min: float | None = None,
    range_max: float | None = None,
    merge_tolerance: float = 0.05,
    max_range_code: float | str | None = "auto",
    run: str | None = None,
) -> Iterator[ScanSet]:
    """The scans of a CARMEN log as scan sets of ``chunk`` scans (the last may be shorter).

    Concatenated, the chunks equal :func:`read_carmen` of the same file and options (same
    ranges, layout, range limits, poses, record indices and meta; each chunk's meta also has
    ``chunk`` = its position). Peak memory does not grow with the log: the log is read twice,
    first to gather what the whole log decides (the beam count most scans have, the layout,
    the "no return" code, bad lines), then chunk by chunk. Kept whole: the poses of VERTEX2
    lines (32 bytes each), and ODOM lines (32 bytes each) only while no scan line carries a
    pose. ``laser="merge"`` is not streamed: it reads the whole log and slices it.

    Parameters
    ----------
    path : str or Path
        The log (``.log``, ``.clf``, ``.gz``).
    chunk : int, default=10000
        Scans per chunk (>= 1).
    layout, laser, skip_bad, range_min, range_max, merge_tolerance, max_range_code, run
        As :func:`read_carmen`.

    Yields
    ------
    ScanSet
        The chunks, in log order.

    Raises
    ------
    InputError
        As :func:`read_carmen`, before the first chunk is handed out.
    """
    if not (isinstance(chunk, int) and chunk >= 1):
        raise InputError(f"chunk={chunk!r}; expected a whole number of scans >= 1", path=path)
    kw: dict[str, Any] = dict(layout=layout, laser=laser, skip_bad=skip_bad,
                              range_min=range_min, range_max=range_max,
                              merge_tolerance=merge_tolerance, max_range_code=max_range_code,
                              run=run)  # fmt: skip
    path = Path(path)
    if laser == "merge":
        whole = read_carmen(path, **kw)
        for k, lo in enumerate(range(0, len(whole), chunk)):
            part = whole.select(np.arange(lo, min(lo + chunk, len(whole))))
            part.meta["chunk"] = k
            yield part
        return
    opts = _check_options(path, laser, max_range_code)
    log = SkipLog(path, skip_bad=skip_bad, where="line")
    parser = BlockParser(path, log, keep_odom=True)
    stats: dict[tuple[str, tuple[Any, ...]], KeyStats] = {}
    dropped_odom = False
    for block in parser.blocks():
        for r in block:
            stats.setdefault((r.tag, r.first.key()), KeyStats(r.first)).update(r, opts)
        if parser.keep_odom and stats and all(s.nonzero_pose for s in stats.values()):
            # the scan lines carry poses: odometry is not needed, do not hold it
            parser.keep_odom, parser.odom_t, parser.odom_p = False, [], []
            dropped_odom = True
    plan = plan_log(parser, stats, log, path, laser=laser, layout=layout, range_max=range_max,
                 max_range_code=max_range_code)  # fmt: skip
    plan.meta.update(log.to_meta())
    _note_damage(plan, parser)
    if plan.pose_source == "odom" and dropped_odom:  # rare: read the odometry once more
        again = BlockParser(path, SkipLog(path, skip_bad=True, where="line"))
        for _ in again.blocks():
            pass
        parser.odom_t, parser.odom_p = again.odom_t, again.odom_p
    side = plan.sides[0]
    second = BlockParser(
        path, SkipLog(path, skip_bad=True, where="line"), keep_odom=False, only=side.tag
    )
    buffer: list[Rows] = []
    n_buf = 0
    k = 0
    for block in second.blocks():
        for r in block:
            if (r.tag, r.first.key()) == (side.tag, side.key):
                buffer.append(r)
                n_buf += r.lines.shape[0]
        while n_buf >= chunk:
            allrows = Rows.concat(buffer)
            head, rest = allrows.take(np.arange(chunk)), allrows.take(np.arange(chunk, n_buf))
            buffer, n_buf = ([rest] if n_buf > chunk else []), n_buf - chunk
            yield _chunk(path, head, side, plan, parser, range_min, run, k)
            k += 1
    if n_buf:
        yield _chunk(path, Rows.concat(buffer), side, plan, parser, range_min, run, k)


def _chunk(
    path: Path,
    rows: Rows,
    side: Side,
    plan: Plan,
    parser: BlockParser,
    range_min: float | None,
    run: str | None,
    k: int,
) -> ScanSet:
    group, ranges = _side_ranges(side, rows)
    s = _scanset(path, group, side.layout, ranges, plan, parser, range_min, run)
    s.meta["chunk"] = k
    return s


def _check_options(path: Path, laser: str, max_range_code: float | str | None) -> float | None:
    """Checks the options before reading; returns an explicit max-range code (m) or None."""
    if laser not in ("front", "rear", "merge"):
        raise InputError(f"laser={laser!r}; expected 'front', 'rear' or 'merge'", path=path)
    if max_range_code is None or max_range_code in ("auto", "off"):
        return None
    try:
        return float(max_range_code)
    except (TypeError, ValueError):
        raise InputError(
            f"max_range_code={quote(max_range_code)}; expected a range in metres, 'auto' or "
            "'off'",
            path=path,
        ) from None


def _side_ranges(side: Side, rows: Rows) -> tuple[Rows, np.ndarray]:
    """The rows of one laser with their ranges flipped / max-range code applied."""
    ranges = np.ascontiguousarray(rows.ranges[:, ::-1]) if side.flipped else rows.ranges
    if side.code is not None:  # in place: the rows' arrays are built for this scan set only
        np.copyto(ranges, np.inf, where=ranges >= side.code - 1e-9)
    return rows, ranges


def _scanset(
    path: Path,
    rows: Rows,
    lay: BeamLayout,
    ranges: np.ndarray,
    plan: Plan,
    parser: BlockParser,
    range_min: float | None,
    run: str | None,
) -> ScanSet:
    if plan.pose_source == "VERTEX2":
        verts = parser.vertices()
        assert verts is not None
        ids, vposes = verts
        j = np.clip(np.searchsorted(ids, rows.ordinals), 0, max(ids.size - 1, 0))
        hit = ids[j] == rows.ordinals
        poses = np.where(hit[:, None], vposes[j], np.nan)
    elif plan.pose_source == "line":
        poses = rows.poses
    elif plan.pose_source == "odom":
        ot, op = parser.odometry()
        poses = interpolate_poses(ot, op, rows.times)
    else:
        poses = None
    try:
        return ScanSet(
            ranges,
            lay,
            range_min=0.0 if range_min is None else range_min,
            range_max=plan.range_max,
            timestamps=rows.times,
            poses=poses,
            runs=np.full(rows.lines.shape[0], run or _run_name(path)),
            meta=plan.meta,
            record_index=rows.ordinals,
            n_records=int(parser.counts[plan.sides[0].tag]),
        )
    except ScanError as exc:
        raise InputError(f"cannot build scans: {exc}", path=path) from None


def _run_name(path: Path) -> str:
    name = path.name
    for suffix in (".gz", ".log", ".clf"):
        name = name.removesuffix(suffix)
    return name or "run-0"
