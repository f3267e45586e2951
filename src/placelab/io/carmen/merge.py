"""Front and rear CARMEN scans paired in time -> one full-circle scan per pair.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from placelab.io._records import (
    SkipLog,
)
from placelab.io.carmen.blocks import Rows
from placelab.io.carmen.lines import TWO_PI
from placelab.io.carmen.plan import Plan
from placelab.io.errors import InputError
from placelab.scan import BeamLayout


def merge_front_rear(
    parts: list[tuple[Rows, np.ndarray]],
    plan: Plan,
    tolerance: float,
    log: SkipLog,
    path: Path,
) -> tuple[Rows, BeamLayout, np.ndarray]:
    """Front and rear scans paired in time -> one full-circle scan per pair (front grid)."""
    (front, fr), (rear, rr) = parts
    flay, rlay = plan.sides[0].layout, plan.sides[1].layout
    inc = flay.angle_increment
    if abs(rlay.angle_increment - inc) > 1e-9:
        raise InputError(
            f"cannot merge: front laser step {math.degrees(inc):.4g} deg, rear "
            f"{math.degrees(rlay.angle_increment):.4g} deg; expected the same angular step",
            path=path,
        )
    n_full = round(TWO_PI / inc)
    if abs(n_full * inc - TWO_PI) > 1e-6:
        raise InputError(
            f"cannot merge: a step of {math.degrees(inc):.6g} deg does not divide 360 deg",
            path=path,
        )
    tf, tr = front.times, rear.times
    order = np.argsort(tr, kind="stable")
    trs = tr[order]
    j = np.clip(np.searchsorted(trs, tf), 1, max(len(trs) - 1, 1))
    lo = np.clip(j - 1, 0, len(trs) - 1)
    hi = np.clip(j, 0, len(trs) - 1)
    pick = np.where(np.abs(trs[lo] - tf) <= np.abs(trs[hi] - tf), lo, hi)
    dt = np.abs(trs[pick] - tf)
    partner = np.full(len(tf), -1)
    used: dict[int, int] = {}  # rear index -> front index, the closest front wins
    for i in np.argsort(dt, kind="stable"):
        r = int(order[pick[i]])
        if dt[i] <= tolerance and r not in used:
            used[r] = int(i)
            partner[i] = r
    keep = np.flatnonzero(partner >= 0)
    for i in np.flatnonzero(partner < 0).tolist():
        why = f"front scan without a rear scan within {tolerance} s (merge)"
        log.note(int(front.lines[i]), why)
    for r in sorted(set(range(len(tr))) - set(used)):
        why = f"rear scan without a front scan within {tolerance} s (merge)"
        log.note(int(rear.lines[r]), why)
    log.sort()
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
    plan.meta["layout_source"] = f"{plan.sides[0].layout_source} (front+rear merged)"
    return front.take(keep), BeamLayout(flay.angle_min, inc, n_full), out
