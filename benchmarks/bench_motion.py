"""How much real robots turn, against the simulator: heading change per metre driven.

Usage: python benchmarks/bench_motion.py [--log NAME ...] [--corridor-turns 0,0.05,0.1,0.2]
       [--scale 0.3] [--record FILE]

Label-free: it reads only the poses. Every trajectory, real or simulated, is first thinned to
the keyframes of the real corrected logs (a pose is kept once the robot has moved 1 m or
turned 25 degrees since the last kept one: the real logs keep a scan every 0.5-1 m), so that
the real logs' sparse poses and the simulator's dense ones are compared alike. Printed per
trajectory set: metres driven, the heading change per metre (degrees, all of it) and the part
of it turned within keyframe steps shorter than 0.3 m (turning on the spot, or nearly).

Real: the indoor corrected CARMEN logs of ``../shared/datasets-raw/radish-carmen-corrected``
(``--log`` chooses; the Freiburg 079 log is left out, as everywhere in the benchmarks, and so
is the outdoor campus log). Simulated: the default suite as ``placelab simulate`` draws it
(three plans per style, ``intel`` sensor, seed 0, ``--scale``) at each ``--corridor-turns``
rate (``Realism.corridor_turns_per_m``).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from real_sets import RAW  # noqa: E402

LOGS = ("acapulco", "aces", "belgioioso", "csail", "edmonton", "fhw", "freiburg-101",
        "infinite-corridor", "intel", "orebro", "seattle")  # fmt: skip
KEY_DIST = 1.0  # m
KEY_TURN = math.radians(25.0)
SHORT_STEP = 0.3  # m


def _wrap(a: np.ndarray | float) -> np.ndarray:
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def keyframes(poses: np.ndarray, dist: float = KEY_DIST, turn: float = KEY_TURN) -> np.ndarray:
    """The poses (K, 3) kept when a pose is kept once the robot moved ``dist`` (m) or turned
    ``turn`` (rad) since the last kept one; the first pose is always kept."""
    p = np.asarray(poses, dtype=np.float64)
    if len(p) == 0:
        return p
    keep = [0]
    for i in range(1, len(p)):
        q = p[keep[-1]]
        if math.hypot(p[i, 0] - q[0], p[i, 1] - q[1]) >= dist or abs(_wrap(p[i, 2] - q[2])) >= turn:
            keep.append(i)
    return p[keep]


def rotation(poses: np.ndarray) -> tuple[float, float, float]:
    """Metres driven, total heading change (rad) and the heading change within steps shorter
    than :data:`SHORT_STEP` of a trajectory (K, 3)."""
    p = np.asarray(poses, dtype=np.float64)
    if len(p) < 2:
        return 0.0, 0.0, 0.0
    step = np.hypot(*np.diff(p[:, :2], axis=0).T)
    dth = np.abs(_wrap(np.diff(p[:, 2])))
    return float(step.sum()), float(dth.sum()), float(dth[step < SHORT_STEP].sum())


def per_metre(parts: list[tuple[float, float, float]]) -> tuple[float, float, float]:
    """Metres, degrees per metre in all, degrees per metre on short steps, over trajectories."""
    metres = sum(m for m, _, _ in parts)
    if metres <= 0:
        return 0.0, float("nan"), float("nan")
    return (metres, math.degrees(sum(r for _, r, _ in parts) / metres),
            math.degrees(sum(s for _, _, s in parts) / metres))  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--log", action="append", default=[], help=f"a log of {', '.join(LOGS)}")
    ap.add_argument(
        "--corridor-turns",
        default="0,0.05,0.1,0.2",
        help="comma-separated Realism.corridor_turns_per_m rates to simulate",
    )
    ap.add_argument("--scale", type=float, default=0.3, help="simulate scale")
    ap.add_argument("--record", type=Path, default=None, help="write a results record here")
    ap.add_argument("--notes", default="", help="the reading of the table, after its notes")
    args = ap.parse_args()
    from placelab import __version__
    from placelab.evaluation import ResultRow, ResultTable, write_result_tables
    from placelab.io import read_scans
    from placelab.sim import DEFAULT_PLANS, Realism, laser_from, simulate_suite

    rows: list[tuple[str, tuple[float, float, float]]] = []
    for name in args.log or LOGS:
        path = RAW / "radish-carmen-corrected" / f"{name}-corrected.log.gz"
        if not path.is_file():
            print(f"{name}: {path} not on disk, skipped", flush=True)
            continue
        scans = read_scans(path)
        if not scans.has_poses:
            raise SystemExit(f"{path}: no poses")
        rows.append((name, per_metre([rotation(keyframes(scans.poses))])))
        print(f"{name:18s} " + _cells(rows[-1][1]), flush=True)
    for rate in [float(v) for v in args.corridor_turns.split(",") if v.strip()]:
        real = replace(Realism(), corridor_turns_per_m=rate)
        sets = simulate_suite(
            laser=laser_from("intel"), seed=0, scale=args.scale, realism=real, plans=DEFAULT_PLANS
        )
        parts = [rotation(keyframes(s.poses[np.asarray(s.runs) == r]))
                 for s in sets.values() for r in s.run_names]  # fmt: skip
        rows.append((f"simulated, corridor turns {rate:g} per m", per_metre(parts)))
        print(f"{rows[-1][0]:18s} " + _cells(rows[-1][1]), flush=True)
    if args.record is not None:
        table = ResultTable(
            id="motion",
            title="Heading change per metre driven: real logs and the simulator (label-free)",
            command="python benchmarks/bench_motion.py --record " + str(args.record),
            measured=f"{time.strftime('%Y-%m-%d')}, placelab {__version__}",
            columns=(
                "trajectories",
                "metres",
                "heading change (deg/m)",
                f"of it on steps < {SHORT_STEP:g} m (deg/m)",
            ),
            rows=tuple(ResultRow(k, (f"{m:.0f}", f"{a:.1f}", f"{s:.1f}")) for k, (m, a, s) in rows),
            notes=f"Every trajectory thinned to keyframes ({KEY_DIST:g} m or "
            f"{math.degrees(KEY_TURN):g} deg) first. Simulated: the default suite "
            f"({DEFAULT_PLANS} plans per style), intel sensor, seed 0, scale {args.scale:g}. "
            + args.notes,
        )
        write_result_tables(args.record, [table])


def _cells(v: tuple[float, float, float]) -> str:
    return f"{v[0]:7.0f} m  {v[1]:5.1f} deg/m  on short steps {v[2]:5.1f} deg/m"


if __name__ == "__main__":
    main()
