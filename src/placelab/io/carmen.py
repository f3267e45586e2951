"""CARMEN text logs (plain or gzipped) -> :class:`~placelab.scan.ScanSet`.

Messages read (one per line; ``#`` lines are comments; other message types such as ``NEFF``,
``SYNC``, ``TRUEPOS`` or ``RAWLASER3/4`` are counted in ``meta["ignored"]`` and otherwise left
alone):

``FLASER`` / ``RLASER`` (old format, front / rear laser)
    ``n r_1..r_n x y theta odom_x odom_y odom_theta timestamp host logger_timestamp``
    (``n + 11`` fields with the tag). The beam angles are not in the line: they come from the
    ``layout`` option, else from ``PARAM laser_{front,rear}_laser_resolution`` (degrees) and
    ``..._fov`` (degrees, or radians when <= 2 pi; default 180 deg), beam 0 at ``-fov / 2``,
    else from the defaults of :data:`DEFAULT_LAYOUTS` (SICK LMS). Pose = ``x y theta``.
``ROBOTLASER1`` / ``ROBOTLASER2`` (front / rear)
    ``laser_type start_angle fov angular_res max_range accuracy remission_mode n r_1..r_n m
    rem_1..rem_m laser_x laser_y laser_theta robot_x robot_y robot_theta tv rv forward_safety
    side_safety turn_axis timestamp host logger_timestamp``; the counts ``n`` and ``m`` are
    read, not assumed (``24 + n + m`` fields). Layout from ``start_angle`` / ``angular_res``,
    range_max from ``max_range``, pose = the laser pose.
``RAWLASER1`` / ``RAWLASER2`` (front / rear)
    as ROBOTLASER up to the remissions, then ``timestamp host logger_timestamp``
    (``13 + n + m`` fields); no pose (ODOM is used). When a log has several kinds of lines for
    one laser, ROBOTLASER wins over FLASER/RLASER, which win over RAWLASER; the others are
    counted in ``meta["ignored"]``.
``ODOM``
    ``x y theta tv rv accel timestamp host logger_timestamp``: used (interpolated to scan
    times) only when the scans themselves carry no pose.
``VERTEX2`` / ``EDGE2`` (graph logs)
    ``VERTEX2 id x y theta``: when a log has vertices, the pose of its k-th laser line (0-based,
    counted per message type) is vertex ``k``.
``PARAM name value ...``
    laser parameters (resolution, fov, flipped) feed the layout; laser PARAMs go to
    ``meta["params"]``.

Rear scans are expressed in the robot frame (beam angles shifted by 180 deg). With
``laser="merge"`` every front scan is paired with the rear scan nearest in time (within
``merge_tolerance`` s, one-to-one) and the two become one 360-degree scan on the front's angular
grid (front beams win where both cover an angle, uncovered angles are NaN = invalid; the two
lasers' mounting offsets are ignored). Unpaired scans are left out and listed in
``meta["skipped"]``.

Readings at or above range_max (81.91 m, the SICK max-range code, by default for the old format)
are invalid readings for the feature extractor, not errors. Old-format logs use other "no
return" codes too (81.83, 32.77, 51.1x, 50.0 m): with the default range_max the log's code is
found (:func:`find_max_range_code`) and its readings become ``+inf`` (REP 117 "no return"),
recorded in ``meta["max_range_code"]``.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from placelab.io._records import BadRecord, SkipLog, interpolate_poses, open_text_lines
from placelab.io.errors import InputError
from placelab.scan import BeamLayout, ScanError, ScanSet

#: Beam count -> (angle of beam 0, step), degrees, for old-format lines without a layout.
DEFAULT_LAYOUTS: dict[int, tuple[float, float]] = {
    360: (-90.0, 0.5),
    361: (-90.0, 0.5),
    180: (-90.0, 1.0),
    181: (-90.0, 1.0),
}
#: range_max of old-format scans (m): the SICK LMS max-range code these logs use.
DEFAULT_RANGE_MAX = 81.91

Laser = Literal["front", "rear", "merge"]
_TWO_PI = 2.0 * math.pi
_SCAN_TAGS = {
    "FLASER": "front",
    "RLASER": "rear",
    "ROBOTLASER1": "front",
    "ROBOTLASER2": "rear",
    "RAWLASER1": "front",
    "RAWLASER2": "rear",
}
#: Which lines stand for a laser when a log has several kinds (the first one present wins).
_PREFERENCE = {
    "front": ("ROBOTLASER1", "FLASER", "RAWLASER1"),
    "rear": ("ROBOTLASER2", "RLASER", "RAWLASER2"),
}
_LASER_PARAM = re.compile(r"^laser_(front|rear)_?laser_(resolution|fov|flipped)$")


@dataclass
class _Scan:
    tag: str
    line: int
    ordinal: int  # k-th line of this tag in the file (0-based), for VERTEX2 k
    ranges: np.ndarray
    timestamp: float
    pose: np.ndarray
    start: float | None = None  # ROBOTLASER only (rad)
    step: float | None = None
    range_max: float | None = None

    def key(self) -> tuple[Any, ...]:
        """What must stay the same through a log: beam count (and the line's own layout)."""
        if self.start is None or self.step is None:
            return (self.ranges.shape[0],)
        return (self.ranges.shape[0], round(self.start, 5), round(self.step, 7))

    def describe_key(self) -> str:
        n = self.ranges.shape[0]
        if self.start is None or self.step is None:
            return f"{n} beams"
        return (
            f"{n} beams from {math.degrees(self.start):.3f} deg at "
            f"{math.degrees(self.step):.4f} deg"
        )


def parse_layout(spec: str | BeamLayout | tuple[float, float] | None, n_beams: int) -> BeamLayout:
    """A beam layout from a user option: ``"START:STEP"`` in degrees (e.g. ``"-90:0.5"``), a
    ``(start_deg, step_deg)`` pair or a :class:`BeamLayout` (its beam count must be ``n_beams``).
    """
    if isinstance(spec, BeamLayout):
        if spec.n_beams != n_beams:
            raise InputError(f"layout option has {spec.n_beams} beams but the scans have {n_beams}")
        return spec
    if isinstance(spec, str):
        parts = spec.replace(",", ":").split(":")
        try:
            start, step = (float(v) for v in parts)
        except ValueError:
            raise InputError(
                f"layout option {spec!r}: expected 'START:STEP' in degrees, e.g. '-90:0.5'"
            ) from None
    elif spec is not None:
        start, step = (float(v) for v in spec)
    else:
        raise InputError("no layout given")
    try:
        return BeamLayout.from_degrees(start, step, n_beams)
    except ScanError as exc:
        raise InputError(f"layout option {spec!r} for {n_beams} beams: {exc}") from None


# ----------------------------------------------------------------- line parsers
def _floats(parts: list[str], lo: int, hi: int, what: str) -> np.ndarray:
    """Fields ``lo..hi-1`` as float64, naming the first field that is not a number."""
    try:
        return np.array(parts[lo:hi], dtype=np.float64)
    except ValueError:
        for k in range(lo, hi):
            try:
                float(parts[k])
            except ValueError:
                raise BadRecord(
                    f"field {k + 1} ({what}) is {parts[k][:40]!r}; expected a number"
                ) from None
        raise BadRecord(f"{what}: expected numbers") from None  # pragma: no cover


def _count(parts: list[str], k: int, what: str) -> int:
    try:
        n = int(parts[k])
    except ValueError:
        raise BadRecord(
            f"field {k + 1} ({what}) is {parts[k][:40]!r}; expected a whole number"
        ) from None
    if n < 0:
        raise BadRecord(f"field {k + 1} ({what}) is {n}; expected a count >= 0")
    return n


def _need(parts: list[str], n_fields: int, what: str) -> None:
    if len(parts) != n_fields:
        state = "truncated line? " if len(parts) < n_fields else ""
        raise BadRecord(f"{state}{parts[0]} {what} needs {n_fields} fields, got {len(parts)}")


def _check_ranges(r: np.ndarray) -> None:
    if r.shape[0] == 0:
        raise BadRecord("scan with 0 readings; expected at least one range")
    neg = np.isfinite(r) & (r < 0)
    if neg.any():
        k = int(np.flatnonzero(neg)[0])
        raise BadRecord(f"negative range {r[k]!r} m at beam {k}; expected ranges >= 0")


def _check_finite(values: np.ndarray, what: str) -> None:
    if not np.isfinite(values).all():
        raise BadRecord(f"{what} {values.tolist()!r}: expected finite numbers")


def _parse_old_laser(parts: list[str], line: int, ordinal: int) -> _Scan:
    if len(parts) < 2:
        raise BadRecord(f"truncated line? {parts[0]} needs a reading count after the tag")
    n = _count(parts, 1, "number of readings")
    _need(parts, n + 11, f"with {n} readings")
    ranges = _floats(parts, 2, 2 + n, "range")
    _check_ranges(ranges)
    tail = _floats(parts, 2 + n, 9 + n, "pose/odometry/timestamp")
    _check_finite(tail, "pose, odometry and timestamp")
    return _Scan(parts[0], line, ordinal, ranges, float(tail[6]), tail[0:3].copy())


def _parse_robotlaser(parts: list[str], line: int, ordinal: int) -> _Scan:
    """ROBOTLASERn, or RAWLASERn (the same up to the remissions, then only the timestamps)."""
    raw = parts[0].startswith("RAWLASER")
    n_tail = 3 if raw else 14  # [poses, velocities, safety, turn axis] timestamp host logger
    if len(parts) < 10:
        raise BadRecord(
            f"truncated line? {parts[0]} needs at least 10 fields (7 laser settings, counts), "
            f"got {len(parts)}"
        )
    settings = _floats(parts, 2, 8, "laser settings")
    _check_finite(settings, "laser settings")
    start, _fov, step, max_range = (float(v) for v in settings[:4])
    n = _count(parts, 8, "number of readings")
    if len(parts) < 10 + n:
        raise BadRecord(
            f"truncated line? {parts[0]} with {n} readings needs at least {n + 10 + n_tail} "
            "fields, "
            f"got {len(parts)}"
        )
    m = _count(parts, 9 + n, "number of remissions")
    _need(parts, 10 + n_tail + n + m, f"with {n} readings and {m} remissions")
    if not (step > 0 and n * step <= _TWO_PI + 1e-6):
        raise BadRecord(
            f"angular resolution {step!r} rad for {n} readings; expected > 0 and at most "
            "360 deg in total"
        )
    if not max_range > 0:
        raise BadRecord(f"max range {max_range!r} m; expected > 0")
    ranges = _floats(parts, 9, 9 + n, "range")
    _check_ranges(ranges)
    tail = _floats(parts, 10 + n + m, 10 + n + m + n_tail - 2, "poses/velocities/timestamp")
    _check_finite(tail, "poses, velocities and timestamp")
    pose = np.zeros(3) if raw else tail[0:3].copy()  # the laser pose
    return _Scan(parts[0], line, ordinal, ranges, float(tail[-1]), pose, start, step, max_range)


def _parse_odom(parts: list[str]) -> tuple[float, np.ndarray]:
    _need(parts, 10, "(x y theta tv rv accel timestamp host logger_timestamp)")
    v = _floats(parts, 1, 8, "odometry")
    _check_finite(v, "odometry")
    return float(v[6]), v[0:3].copy()


def _parse_vertex(parts: list[str]) -> tuple[int, np.ndarray]:
    _need(parts, 5, "(id x y theta)")
    vid = _count(parts, 1, "vertex id")
    v = _floats(parts, 2, 5, "vertex pose")
    _check_finite(v, "vertex pose")
    return vid, v


def _parse_edge(parts: list[str]) -> None:
    if len(parts) < 6:
        raise BadRecord(f"truncated line? EDGE2 needs at least 6 fields, got {len(parts)}")
    _count(parts, 1, "from-vertex id")
    _count(parts, 2, "to-vertex id")
    _floats(parts, 3, len(parts), "edge value")


# ----------------------------------------------------------------- reader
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

    Args:
        path: the log (``.log``, ``.clf``, ``.gz``; gzip is told by its magic bytes).
        layout: beam angles of old-format lines, ``"START:STEP"`` degrees (overrides PARAM
            lines and the defaults; also overrides the layout of ROBOTLASER lines).
        laser: ``"front"`` (FLASER / ROBOTLASER1), ``"rear"`` (RLASER / ROBOTLASER2) or
            ``"merge"`` (front + rear at the same time -> one 360-degree scan).
        skip_bad: skip bad lines (listed in ``meta["skipped"]``) instead of raising.
        range_min: smallest valid range (m), default 0.
        range_max: largest valid range (m); default the ROBOTLASER ``max_range`` field, or
            :data:`DEFAULT_RANGE_MAX` for old-format lines.
        merge_tolerance: largest time difference (s) of a front/rear pair for ``"merge"``.
        max_range_code: readings at or above this value (m) are "no return" codes and become
            ``+inf``; ``"auto"`` (default) finds the code of old-format lines with the default
            range_max (see :func:`find_max_range_code`); ``None`` or ``"off"`` keeps them.
        run: run id of every scan (default: the file name without ``.gz``/``.log``/``.clf``).

    Returns:
        ``M`` scans in log order; ``timestamps`` from the lines' timestamp field (s), poses
        (m, m, rad) from the lines, VERTEX2 or ODOM, ``meta`` with ``source``, ``format``,
        ``laser``, ``counts`` (lines per message type), ``layout_source``, ``pose_source``,
        ``params``, ``skipped`` / ``n_skipped``.

    Raises:
        InputError: a bad line (file, line number, what was expected) unless ``skip_bad``; an
            empty file; a log without scans of the chosen laser; a corrupt gzip stream.
    """
    if laser not in ("front", "rear", "merge"):
        raise InputError(f"laser={laser!r}; expected 'front', 'rear' or 'merge'", path=path)
    path = Path(path)
    log = SkipLog(path, skip_bad=skip_bad, where="line")
    counts: Counter[str] = Counter()
    ignored: Counter[str] = Counter()
    scans: dict[str, list[_Scan]] = {t: [] for t in _SCAN_TAGS}
    params: dict[str, str] = {}
    odom_t: list[float] = []
    odom_p: list[np.ndarray] = []
    vertices: dict[int, np.ndarray] = {}
    n_lines = 0
    for lineno, text in open_text_lines(path):
        n_lines = lineno
        parts = text.split()
        if not parts or parts[0].startswith("#"):
            continue
        tag = parts[0]
        counts[tag] += 1
        try:
            if tag in ("FLASER", "RLASER"):
                scans[tag].append(_parse_old_laser(parts, lineno, counts[tag] - 1))
            elif tag in ("ROBOTLASER1", "ROBOTLASER2", "RAWLASER1", "RAWLASER2"):
                scans[tag].append(_parse_robotlaser(parts, lineno, counts[tag] - 1))
            elif tag == "ODOM":
                t, p = _parse_odom(parts)
                odom_t.append(t)
                odom_p.append(p)
            elif tag == "VERTEX2":
                vid, p = _parse_vertex(parts)
                vertices[vid] = p
            elif tag == "EDGE2":
                _parse_edge(parts)
            elif tag == "PARAM":
                if len(parts) < 3:
                    raise BadRecord("truncated line? PARAM needs a name and a value")
                params[parts[1]] = parts[2]
            else:
                ignored[tag] += 1
        except BadRecord as bad:
            log.bad(lineno, bad.reason)
    if n_lines == 0:
        raise InputError("empty file; expected a CARMEN log (FLASER/ROBOTLASER lines)", path=path)

    front = _pick(scans, _PREFERENCE["front"], ignored)
    rear = _pick(scans, _PREFERENCE["rear"], ignored)
    wanted = {"front": [front], "rear": [rear], "merge": [front, rear]}[laser]
    if any(not group for group in wanted):
        seen = {t: len(v) for t, v in scans.items() if v}
        hint = {"front": "rear", "rear": "front"}.get(laser)
        raise InputError(
            f"no {'front and rear' if laser == 'merge' else laser} laser scans found "
            f"(laser scans per type: {seen or 'none'}; line types: {dict(counts) or 'none'}); "
            "expected FLASER/ROBOTLASER1/RAWLASER1 (front) or RLASER/ROBOTLASER2/RAWLASER2 "
            "(rear) lines" + (f"; try laser='{hint}'" if hint and seen else ""),
            path=path,
        )
    wanted = [_one_kind(group, log) for group in wanted]

    parts_out = []
    codes: dict[str, dict[str, float | int]] = {}
    for group in wanted:
        side = _SCAN_TAGS[group[0].tag]
        lay, lay_src = _layout(group[0], side, layout, params, path)
        ranges = np.stack([s.ranges for s in group])
        if side == "front" and params.get("laser_front_laser_flipped", "0") in ("1", "on"):
            ranges = ranges[:, ::-1]
        if side == "rear" and params.get("laser_rear_laser_flipped", "0") in ("1", "on"):
            ranges = ranges[:, ::-1]
        if side == "rear":  # rear laser looks backwards: angles in the robot frame
            lay = BeamLayout(lay.angle_min + math.pi, lay.angle_increment, lay.n_beams)
        code = max_range_code
        if code == "auto":  # only where no max range is known from the line or the user
            code = None if group[0].range_max is not None or range_max is not None else "auto"
        ranges, found = _apply_max_code(ranges, code, path)
        if found is not None:
            codes[side] = found
        parts_out.append((group, lay, lay_src, ranges))

    if laser == "merge":
        group, lay, lay_src, ranges = _merge(parts_out, merge_tolerance, log, path)
    else:
        group, lay, lay_src, ranges = parts_out[0]

    times = np.array([s.timestamp for s in group])
    poses, pose_src = _poses(group, vertices, np.array(odom_t), odom_p, times)
    line_max = [s.range_max for s in group if s.range_max is not None]
    rmax = range_max if range_max is not None else (max(line_max) if line_max else None)
    rmax = DEFAULT_RANGE_MAX if rmax is None else rmax
    meta: dict[str, Any] = {
        "source": str(path),
        "format": "carmen",
        "laser": laser,
        "message": group[0].tag,
        "counts": dict(counts),
        "ignored": dict(ignored),
        "layout_source": lay_src,
        "pose_source": pose_src,
        "params": {k: v for k, v in params.items() if "laser" in k},
        "max_range_code": codes,
        **log.to_meta(),
    }
    try:
        return ScanSet(
            ranges,
            lay,
            range_min=0.0 if range_min is None else range_min,
            range_max=rmax,
            timestamps=times,
            poses=poses,
            runs=np.full(len(group), run or _run_name(path)),
            meta=meta,
            record_index=np.array([s.ordinal for s in group], dtype=np.int64),
            n_records=counts[group[0].tag],
        )
    except ScanError as exc:
        raise InputError(f"cannot build scans: {exc}", path=path) from None


def find_max_range_code(ranges: np.ndarray) -> float | None:
    """The "no return" code of a laser log, or None when its longest readings look real.

    Old CARMEN logs write a fixed value where the laser got no return: 81.91 m (SICK LMS,
    cm mode), also 81.83-81.89 (its other overflow codes), 32.77 (mm mode), 51.1x or 50.0 on
    other setups. Such a code shows as a pile of readings within 0.15 m of the log's
    maximum. It counts as a code when the pile holds at least 20 readings and 0.05 % of all
    (but not nearly all: under 90 %), and the 2 m below it hold fewer than a fifth as many
    (real long readings thin out smoothly). Returns the lowest value of the pile (m).
    """
    v = ranges[np.isfinite(ranges)]
    if v.size == 0:
        return None
    vmax = float(v.max())
    pile = v[v >= vmax - 0.15]
    below = int(((v >= vmax - 2.15) & (v < vmax - 0.15)).sum())
    if max(20, 5e-4 * v.size) <= pile.size < 0.9 * v.size and below * 5 < pile.size:
        return float(pile.min())
    return None


def _apply_max_code(
    ranges: np.ndarray, code: float | str | None, path: Path
) -> tuple[np.ndarray, dict[str, float | int] | None]:
    """Readings at or above the max-range code -> +inf (REP 117 "no return")."""
    if code is None or code == "off":
        return ranges, None
    if code == "auto":
        value = find_max_range_code(ranges)
        if value is None:
            return ranges, None
    else:
        try:
            value = float(code)
        except (TypeError, ValueError):
            raise InputError(
                f"max_range_code={code!r}; expected a range in metres, 'auto' or 'off'", path=path
            ) from None
    hit = ranges >= value - 1e-9
    out = ranges.copy()
    out[hit] = np.inf
    return out, {"value": value, "count": int(hit.sum())}


def _run_name(path: Path) -> str:
    name = path.name
    for suffix in (".gz", ".log", ".clf"):
        name = name.removesuffix(suffix)
    return name or "run-0"


def _pick(
    scans: dict[str, list[_Scan]], tags: tuple[str, ...], ignored: Counter[str]
) -> list[_Scan]:
    """The scans of one laser: the first kind of line in ``tags`` the log has; the other
    kinds (the same laser written twice) are counted as ignored."""
    present = [t for t in tags if scans[t]]
    if not present:
        return []
    for t in present[1:]:
        ignored[t] += len(scans[t])
    return scans[present[0]]


def _one_kind(group: list[_Scan], log: SkipLog) -> list[_Scan]:
    """Scans of one beam count (and line layout); a change mid-log is a bad record."""
    keys = Counter(s.key() for s in group)
    if len(keys) == 1:
        return group
    first = group[0]
    if not log.skip_bad:
        odd = next(s for s in group if s.key() != first.key())
        log.bad(
            odd.line,
            f"{odd.tag} with {odd.describe_key()}, but the scans before it have "
            f"{first.describe_key()} (line {first.line}); expected the same beams in every scan",
        )
    keep, _ = keys.most_common(1)[0]
    ref = next(s for s in group if s.key() == keep)
    for s in group:
        if s.key() != keep:
            log.bad(
                s.line, f"{s.tag} with {s.describe_key()}; most scans have {ref.describe_key()}"
            )
    log.items.sort(key=lambda d: d.get("line", 0))
    return [s for s in group if s.key() == keep]


def _layout(
    scan: _Scan,
    side: str,
    option: str | BeamLayout | tuple[float, float] | None,
    params: dict[str, str],
    path: Path,
) -> tuple[BeamLayout, str]:
    n = scan.ranges.shape[0]
    if option is not None:
        try:
            return parse_layout(option, n), "option"
        except InputError as exc:
            raise InputError(exc.reason, path=path) from None
    if scan.start is not None and scan.step is not None:
        return BeamLayout(scan.start, scan.step, n), "line"
    res = _param(params, side, "resolution")
    if res is not None:
        fov = _param(params, side, "fov")
        if fov is None:
            fov = 180.0
        elif fov <= _TWO_PI + 1e-6:  # some logs give the fov in radians
            fov = math.degrees(fov)
        if res > 0 and n * res <= 360.0 + 1e-6:
            return BeamLayout.from_degrees(-fov / 2.0, res, n), "PARAM"
    if n in DEFAULT_LAYOUTS:
        start, step = DEFAULT_LAYOUTS[n]
        return BeamLayout.from_degrees(start, step, n), "default"
    raise InputError(
        f"{scan.tag} scans of {n} beams: the angular layout is not in the log (no usable PARAM "
        f"laser_{side}_laser_resolution) and there is no default for {n} beams (defaults: "
        f"{sorted(DEFAULT_LAYOUTS)}); give the layout as 'START:STEP' in degrees (--layout)",
        path=path,
        line=scan.line,
    )


def _param(params: dict[str, str], side: str, what: str) -> float | None:
    for key, value in params.items():
        m = _LASER_PARAM.match(key)
        if m and m.group(1) == side and m.group(2) == what:
            try:
                v = float(value)
            except ValueError:
                return None
            return v if math.isfinite(v) else None
    return None


def _merge(
    parts: list[tuple[list[_Scan], BeamLayout, str, np.ndarray]],
    tolerance: float,
    log: SkipLog,
    path: Path,
) -> tuple[list[_Scan], BeamLayout, str, np.ndarray]:
    (front, flay, fsrc, fr), (rear, rlay, _rsrc, rr) = parts
    inc = flay.angle_increment
    if abs(rlay.angle_increment - inc) > 1e-9:
        raise InputError(
            f"cannot merge: front laser step {math.degrees(inc):.4g} deg, rear "
            f"{math.degrees(rlay.angle_increment):.4g} deg; expected the same angular step",
            path=path,
        )
    n_full = round(_TWO_PI / inc)
    if abs(n_full * inc - _TWO_PI) > 1e-6:
        raise InputError(
            f"cannot merge: a step of {math.degrees(inc):.6g} deg does not divide 360 deg",
            path=path,
        )
    tf = np.array([s.timestamp for s in front])
    tr = np.array([s.timestamp for s in rear])
    order = np.argsort(tr, kind="stable")
    trs = tr[order]
    j = np.clip(np.searchsorted(trs, tf), 1, max(len(trs) - 1, 1))
    lo = np.clip(j - 1, 0, len(trs) - 1)
    hi = np.clip(j, 0, len(trs) - 1)
    pick = np.where(np.abs(trs[lo] - tf) <= np.abs(trs[hi] - tf), lo, hi)
    dt = np.abs(trs[pick] - tf)
    partner = np.full(len(front), -1)
    used: dict[int, int] = {}  # rear index -> front index, the closest front wins
    for i in np.argsort(dt, kind="stable"):
        r = int(order[pick[i]])
        if dt[i] <= tolerance and r not in used:
            used[r] = int(i)
            partner[i] = r
    keep = np.flatnonzero(partner >= 0)
    for i in np.flatnonzero(partner < 0):
        log.note(front[i].line, f"front scan without a rear scan within {tolerance} s (merge)")
    for r in sorted(set(range(len(rear))) - set(used)):
        log.note(rear[r].line, f"rear scan without a front scan within {tolerance} s (merge)")
    log.items.sort(key=lambda d: d.get("line", 0))
    if keep.size == 0:
        raise InputError(
            f"cannot merge: no front scan has a rear scan within {tolerance} s", path=path
        )
    out = np.full((keep.size, n_full), np.nan)
    roff = round((rlay.angle_min - flay.angle_min) / inc)
    ridx = (roff + np.arange(rlay.n_beams)) % n_full
    fidx = np.arange(flay.n_beams) % n_full
    out[:, ridx] = rr[partner[keep]]
    out[:, fidx] = fr[keep]  # front wins where both cover an angle
    lay = BeamLayout(flay.angle_min, inc, n_full)
    return [front[i] for i in keep], lay, f"{fsrc} (front+rear merged)", out


def _poses(
    group: list[_Scan],
    vertices: dict[int, np.ndarray],
    odom_t: np.ndarray,
    odom_p: list[np.ndarray],
    times: np.ndarray,
) -> tuple[np.ndarray | None, str]:
    if vertices:
        nan = np.full(3, np.nan)
        return np.stack([vertices.get(s.ordinal, nan) for s in group]), "VERTEX2"
    poses = np.stack([s.pose for s in group])
    if np.any(poses != 0.0):
        return poses, group[0].tag
    if odom_p:  # the lines carry no pose (all zero): odometry at the scan times
        return interpolate_poses(odom_t, np.stack(odom_p), times), "ODOM (interpolated)"
    return None, "none (all poses in the log are zero)"
