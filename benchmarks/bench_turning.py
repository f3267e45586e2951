"""Where the ready model loses real corridor scans: while the robot turns, or driving straight.

Usage: python benchmarks/bench_turning.py [--set NAME ...] [--deg-per-m 30] [--record FILE]
       [--notes TEXT]

For every labelled real log of ``real_sets.REAL_SETS`` (``--set`` chooses): the ready model
``placelab classify LOG`` picks (the log resampled to its layout where they differ) classifies
the log with the causal filter, and every labelled scan is called *turning* when the robot's
heading changed by more than ``--deg-per-m`` degrees per metre driven since the previous scan
(the metres floored at 0.05 m, so a turn on the spot counts), else *straight*. Printed per log
and class: the share of turning scans, the recall of turning and of straight scans, and for
corridor scans the share called room. The poses are the log's own (corrected logs: the SLAM
poses); the labels are used only to score.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from placelab import __version__  # noqa: E402
from placelab.evaluation import ResultRow, ResultTable, write_result_tables  # noqa: E402
from placelab.evaluation.results_page import fmt  # noqa: E402
from real_sets import available_sets, ready_scans  # noqa: E402

CLASSES = ("corridor", "room", "doorway")
MIN_STEP = 0.05  # m: a turn on the spot still has a rate


def turning(poses: np.ndarray, runs: np.ndarray, deg_per_m: float) -> np.ndarray:
    """(M,) True where the heading changed by more than ``deg_per_m`` per metre driven since
    the previous scan of the same run (the first scan of a run: False)."""
    p = np.asarray(poses, dtype=np.float64)
    out = np.zeros(len(p), dtype=bool)
    if len(p) < 2:
        return out
    dth = np.abs(np.angle(np.exp(1j * np.diff(p[:, 2]))))
    step = np.maximum(np.hypot(*np.diff(p[:, :2], axis=0).T), MIN_STEP)
    same = np.asarray(runs)[1:] == np.asarray(runs)[:-1]
    out[1:] = same & (dth / step > math.radians(deg_per_m))
    return out


def rates(truth: np.ndarray, pred: np.ndarray, turn: np.ndarray) -> dict[str, float | None]:
    """Per class: turning share, recall turning / straight (%); corridor -> room shares."""
    out: dict[str, float | None] = {}

    def pct(mask: np.ndarray, hit: np.ndarray) -> float | None:
        return 100.0 * float(hit[mask].mean()) if mask.any() else None

    for c in CLASSES:
        m = truth == c
        out[f"{c} n"] = float(m.sum())
        out[f"{c} turning share"] = pct(m, turn)
        out[f"{c} recall turning"] = pct(m & turn, pred == c)
        out[f"{c} recall straight"] = pct(m & ~turn, pred == c)
    corr = truth == "corridor"
    out["corridor as room turning"] = pct(corr & turn, pred == "room")
    out["corridor as room straight"] = pct(corr & ~turn, pred == "room")
    return out


COLUMNS = (
    "corridor turning share", "corridor recall turning", "corridor recall straight",
    "corridor as room turning", "corridor as room straight", "room turning share",
    "room recall turning", "room recall straight", "doorway recall turning",
    "doorway recall straight",
)  # fmt: skip


def record_rows(table: dict[str, dict[str, float | None]]) -> list[ResultRow]:
    """One row per log: the :data:`COLUMNS` of :func:`rates`, formatted (``-``: no scan)."""
    return [ResultRow(name, tuple(fmt(got.get(c)) for c in COLUMNS)) for name, got in table.items()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--set", action="append", default=None, help="a set of real_sets.py")
    ap.add_argument("--deg-per-m", type=float, default=30.0, help="turning threshold")
    ap.add_argument("--record", type=Path, default=None, help="write the table as a record")
    ap.add_argument("--notes", default="", help="the reading of the table, after its notes")
    args = ap.parse_args()
    table: dict[str, dict[str, float | None]] = {}
    for s in available_sets():
        if args.set is not None and s.name not in args.set:
            continue
        t0 = time.perf_counter()
        _name, clf, scans = ready_scans(s)
        truth = np.asarray(scans.label_names, dtype=np.str_)
        pred = np.asarray(clf.predict(scans), dtype=np.str_)
        turn = turning(scans.poses, np.asarray(scans.runs), args.deg_per_m)
        got = rates(truth, pred, turn)
        table[s.name] = got
        print(f"{s.name} ({len(scans)} scans, {time.perf_counter() - t0:.0f} s):")
        for c in COLUMNS:
            print(f"  {c:28s} {fmt(got.get(c))}")
    if args.record is not None:
        load = os.getloadavg()[0]
        write_result_tables(args.record, [ResultTable(
            id="turning",
            title="Real logs, the ready model: scans taken while the robot turns against "
            "scans driving straight (recall per class, %)",
            command="python benchmarks/bench_turning.py --record " + str(args.record),
            measured=f"{time.strftime('%Y-%m-%d')}, placelab {__version__}, load {load:.1f}",
            columns=("log", *COLUMNS),
            rows=tuple(record_rows(table)),
            notes=f"Turning: the heading changed by more than {args.deg_per_m:g} degrees per "
            "metre driven since the previous scan (metres floored at 0.05 m). Share: of the "
            "class's labelled scans. 'corridor as room': corridor scans the model calls room. "
            + args.notes,
        )])  # fmt: skip
        print(f"wrote {args.record}")


if __name__ == "__main__":
    main()
