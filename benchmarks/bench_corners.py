"""How often a robot faces a wall close ahead, per labelled class: a corridor's corner or end
against a room's wall, on the labelled real logs and on the simulated default suite.

Usage: python benchmarks/bench_corners.py [--set NAME ...] [--scale 1] [--seed 0]
       [--corridor-corners] [--no-sim]

Per scan: *blocked* when the clearance straight ahead (the cue ``C8_front_clearance``, end
points in the robot's 0.6 m wide strip, within the cues' 5 m horizon) is below
:data:`BLOCKED_M`; of those, *a corner or junction* when some beam at least
:data:`SIDE_DEG` off the heading (within 90 degrees of it) reaches :data:`OPEN_M` or more (a
beam without a return counts as reaching: it saw nothing within the sensor's range), else
*enclosed*. Printed per log (and per simulated building) and per labelled class: the scans and
the three shares in percent. The real logs' labels only group the scans; nothing is fitted.
The default sets are the development logs (``intel`` is validation only). The simulated suite
is the README default path's (``placelab simulate --sensor intel``, three plans per style, at
``--scale``), with ``--corridor-corners`` also with the realism part ``corridor_corners``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from real_sets import available_sets  # noqa: E402

DEV_SETS = ("intel-lab", "csail", "mit-cscail", "aces", "fr101")
#: A wall closer than this (m) straight ahead blocks the view.
BLOCKED_M = 2.5
#: A side opening: a beam this far off the heading (deg) ...
SIDE_DEG = 30.0
#: ... that reaches at least this far (m).
OPEN_M = 4.0
CLASSES = ("corridor", "room")


def corner_shares(scans) -> dict[str, tuple[int, float, float, float]]:  # type: ignore[no-untyped-def]
    """``{class: (scans, blocked %, corner or junction %, enclosed %)}`` for the classes of
    :data:`CLASSES` that a scan set's labels hold."""
    from placelab.features import compute_cues

    r = np.asarray(scans.ranges, dtype=np.float64)
    a = np.asarray(scans.layout.angles, dtype=np.float64)
    front = compute_cues(r, a, scans.range_min, scans.range_max)[:, 7]
    ahead = np.abs(a) <= math.pi / 2 + 1e-9
    side = ahead & (np.abs(a) >= math.radians(SIDE_DEG))
    valid = (r > scans.range_min) & (r < scans.range_max)
    reach = np.where(valid, r, np.inf)  # no return: nothing within the sensor's range
    blocked = front < BLOCKED_M
    corner = blocked & (reach[:, side] >= OPEN_M).any(axis=1)
    names = np.asarray(scans.label_names, dtype=str)
    out: dict[str, tuple[int, float, float, float]] = {}
    for c in CLASSES:
        m = names == c
        if m.any():
            out[c] = (
                int(m.sum()),
                100.0 * float(blocked[m].mean()),
                100.0 * float(corner[m].mean()),
                100.0 * float((blocked & ~corner)[m].mean()),
            )
    return out


def _line(name: str, table: dict[str, tuple[int, float, float, float]]) -> str:
    parts = [
        f"{c} {n}: blocked {b:.0f} %, corner or junction {k:.0f} %, enclosed {e:.0f} %"
        for c, (n, b, k, e) in table.items()
    ]
    return f"{name:24s} " + " | ".join(parts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--set", action="append", help="a set of real_sets.py (repeatable)")
    ap.add_argument("--scale", type=float, default=1.0, help="simulate --scale of the suite")
    ap.add_argument("--seed", type=int, default=0, help="simulate --seed of the suite")
    ap.add_argument(
        "--corridor-corners", action="store_true", help="also with the part corridor_corners"
    )
    ap.add_argument("--no-sim", action="store_true", help="real logs only")
    args = ap.parse_args()

    from placelab.io import read_labels_for, read_scans

    print(f"blocked: a wall within {BLOCKED_M:g} m straight ahead; corner or junction: blocked "
          f"with a beam >= {SIDE_DEG:g} deg off the heading reaching {OPEN_M:g} m")  # fmt: skip
    for s in available_sets(args.set or list(DEV_SETS)):
        print(_line(s.name, corner_shares(read_labels_for(read_scans(s.log), s.labels))))
    if not args.no_sim:
        from placelab.sim import LASER_PRESETS, Realism, simulate_suite

        kinds = [("", Realism())]
        kinds += [(" corners", Realism(corridor_corners=True))] * args.corridor_corners
        for tag, realism in kinds:
            suite = simulate_suite(
                "fr-synthetic", seed=args.seed, scale=args.scale, laser=LASER_PRESETS["intel"],
                plans=3, realism=realism,
            )  # fmt: skip
            for name in sorted(suite):
                print(_line(f"simulated{tag} {name}", corner_shares(suite[name])))


if __name__ == "__main__":
    main()
