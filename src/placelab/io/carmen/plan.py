"""What the whole log decides before any scan set is built: which lines stand for the
laser, the beam count, the layout, the "no return" code, the range limit and the pose
source.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from placelab.io._records import (
    SkipLog,
)
from placelab.io.carmen.blocks import BlockParser
from placelab.io.carmen.codes import KeyStats
from placelab.io.carmen.layouts import resolve_layout
from placelab.io.carmen.lines import SCAN_TAGS, Laser
from placelab.io.errors import InputError
from placelab.scan import BeamLayout, SetInfo

#: range_max of old-format scans (m): the SICK LMS max-range code these logs use.
DEFAULT_RANGE_MAX = 81.91


#: Which lines stand for a laser when a log has several kinds (the first one present wins).
_PREFERENCE = {
    "front": ("ROBOTLASER1", "FLASER", "RAWLASER1"),
    "rear": ("ROBOTLASER2", "RLASER", "RAWLASER2"),
}


@dataclass
class Side:
    """How the scans of one laser are turned into a scan set (decided from the whole log)."""

    tag: str
    key: tuple[Any, ...]
    stats: KeyStats
    layout: BeamLayout
    layout_source: str
    flipped: bool
    code: float | None  # readings at or above -> +inf
    code_meta: dict[str, float | int] | None


@dataclass
class Plan:
    sides: list[Side]
    range_max: float
    pose_source: str  # "VERTEX2", "line", "odom", "none"
    meta: dict[str, Any]


def plan_log(
    parser: BlockParser,
    stats: dict[tuple[str, tuple[Any, ...]], KeyStats],
    log: SkipLog,
    path: Path,
    *,
    laser: Laser,
    layout: str | BeamLayout | tuple[float, float] | None,
    range_max: float | None,
    max_range_code: float | str | None,
) -> Plan:
    """What the whole log decides: laser lines, beam key, layout, max-range code, poses."""
    if parser.damage is not None and not stats:
        reason = parser.damage.describe(parser.n_lines, 0)
        raise InputError(f"no complete scan line before the damage: {reason}", path=path)
    if parser.n_lines == 0:
        raise InputError("empty file; expected a CARMEN log (FLASER/ROBOTLASER lines)", path=path)
    per_tag: dict[str, dict[tuple[Any, ...], KeyStats]] = {}
    for (tag, key), st in stats.items():
        per_tag.setdefault(tag, {})[key] = st
    for tag in per_tag:  # keys in order of their first line
        per_tag[tag] = dict(sorted(per_tag[tag].items(), key=lambda kv: kv[1].first.line))
    ignored = parser.ignored
    chosen: dict[str, str | None] = {}
    for side in ("front", "rear"):
        present = [t for t in _PREFERENCE[side] if t in per_tag]
        for t in present[1:]:
            ignored[t] += sum(s.count for s in per_tag[t].values())
        chosen[side] = present[0] if present else None
    wanted = {"front": ["front"], "rear": ["rear"], "merge": ["front", "rear"]}[laser]
    if any(chosen[w] is None for w in wanted):
        seen = {t: sum(s.count for s in per_tag[t].values()) for t in SCAN_TAGS if t in per_tag}
        hint = {"front": "rear", "rear": "front"}.get(laser)
        raise InputError(
            f"no {'front and rear' if laser == 'merge' else laser} laser scans found "
            f"(laser scans per type: {seen or 'none'}; line types: "
            f"{_few(parser.counts) or 'none'}); expected FLASER/ROBOTLASER1/RAWLASER1 (front) "
            "or RLASER/ROBOTLASER2/RAWLASER2 (rear) lines"
            + (f"; try laser='{hint}'" if hint and seen else "")
            + _skipped_note(parser),
            path=path,
        )
    sides: list[Side] = []
    for w in wanted:
        tag_w = chosen[w]
        assert tag_w is not None
        key, st = _one_kind(per_tag[tag_w], log)
        lay, lay_src = resolve_layout(st.first, w, layout, parser.params, path)
        flipped = parser.params.get(f"laser_{w}_laser_flipped", "0") in ("1", "on")
        if w == "rear":  # rear laser looks backwards: angles in the robot frame
            lay = BeamLayout(lay.angle_min + math.pi, lay.angle_increment, lay.n_beams)
        code: float | None
        code_meta: dict[str, float | int] | None = None
        if max_range_code is None or max_range_code == "off":
            code = None
        elif max_range_code == "auto":
            # only where no max range is known from the line or the user
            code = st.max_range_code() if st.max_range is None and range_max is None else None
            if code is not None:
                code_meta = {"value": code, "count": st.n_at(code)}
        else:
            code = float(max_range_code)
            code_meta = {"value": code, "count": st.n_at_code}
        sides.append(Side(tag_w, key, st, lay, lay_src, flipped, code, code_meta))
    st0 = sides[0].stats
    rmax = range_max if range_max is not None else st0.max_range
    rmax = DEFAULT_RANGE_MAX if rmax is None else rmax
    if parser.vertex_ids:
        pose_source, pose_text = "VERTEX2", "VERTEX2"
    elif st0.nonzero_pose:
        pose_source, pose_text = "line", sides[0].tag
    elif parser.odom_t or not parser.keep_odom:
        pose_source, pose_text = "odom", "ODOM (interpolated)"
    else:
        pose_source, pose_text = "none", "none (all poses in the log are zero)"
    info = SetInfo(
        source=str(path),
        format="carmen",
        message=sides[0].tag,
        layout_source=sides[0].layout_source,
        pose_source=pose_text,
    )
    meta: dict[str, Any] = {
        **info.to_meta(),
        "laser": laser,
        "counts": dict(parser.counts),
        "ignored": dict(ignored),
        "params": {k: v for k, v in parser.params.items() if "laser" in k},
        "max_range_code": {
            s_name: s.code_meta
            for s_name, s in zip(wanted, sides, strict=True)
            if s.code_meta is not None
        },
    }
    return Plan(sides, float(rmax), pose_source, meta)


def _few(counts: Counter[str], k: int = 5) -> str:
    """``{'FLASER': 3, 'junk': 2, ...}`` of the ``k`` commonest, and how many more types."""
    top = dict(counts.most_common(k))
    more = len(counts) - len(top)
    return (str(top) if top else "") + (f" and {more} more type(s)" if more > 0 else "")


def _one_kind(
    keys: dict[tuple[Any, ...], KeyStats], log: SkipLog
) -> tuple[tuple[Any, ...], KeyStats]:
    """The beam key (count, and line layout) of most scans; scans of other keys are bad
    records (without ``skip_bad``: an error at the first scan that differs from the first)."""
    items = list(keys.items())
    if len(items) == 1:
        return items[0]
    first = items[0][1].first
    if not log.skip_bad:
        odd = min((st.first for _k, st in items[1:]), key=lambda s: s.line)
        log.bad(
            odd.line,
            f"{odd.tag} with {odd.describe_key()}, but the scans before it have "
            f"{first.describe_key()} (line {first.line}); expected the same beams in every scan",
        )
    keep_key, keep = max(items, key=lambda kv: kv[1].count)  # ties: the first key
    for key, st in items:
        if key != keep_key:
            reason = (
                f"{st.first.tag} with {st.first.describe_key()}; most scans have "
                f"{keep.first.describe_key()}"
            )
            for line in np.concatenate(st.lines).tolist():
                log.bad(line, reason)
    log.sort()
    return keep_key, keep


def _skipped_note(parser: BlockParser) -> str:
    """What the skipped bad lines were, for an error about what is missing (a log whose only
    scan line was cut short says so, not only that it has no scans)."""
    items = parser.log.items
    if not items:
        return ""
    first = items[0]
    where = f"line {first.line}" if first.line is not None else f"index {first.index}"
    return f"; {len(items)} bad line(s) skipped, the first at {where}: {first.reason}"
