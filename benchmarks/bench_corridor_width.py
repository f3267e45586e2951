"""How wide the places are where robots drive: the passage width at the robot, per class, on
every labelled real log and on the simulated default suite.

Usage: python benchmarks/bench_corridor_width.py [--set NAME ...] [--scale 0.3] [--no-sim]

The width is the clearance cue ``C1_width_here`` (``placelab.features.compute_cues``): the
free lateral distance on both sides of the robot in a strip 0.5 m ahead and behind, summed,
from the beam end points within the cues' 5 m horizon, so it does not depend on the sensor's
maximum range or a range cap. Printed per log (and per simulated building) and per labelled
class: the scans and the width's p10 / median / p90 in metres. The real logs' labels are read
to group the scans; nothing is fitted. The simulated suite is the README default path's
(``placelab simulate --sensor intel``, seed 0, ``--scale``), whose FR101-like main corridor is
drawn from ``WIDE_CORRIDOR_WIDTH`` (docs/simulator.md).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from real_sets import available_sets  # noqa: E402

QUANTILES = (10, 50, 90)


def width_by_class(scans) -> dict[str, tuple[int, list[float]]]:  # type: ignore[no-untyped-def]
    """``{class: (scans, [p10, median, p90] of C1_width_here in m)}`` of a labelled scan set,
    classes in the set's order; unlabelled scans are left out."""
    from placelab.features import compute_cues
    from placelab.scan import UNLABELED

    cues = compute_cues(
        np.asarray(scans.ranges), np.asarray(scans.layout.angles), scans.range_min,
        scans.range_max,
    )  # fmt: skip
    width = cues[:, 0]
    names = np.asarray(scans.label_names, dtype=str)
    labelled = np.asarray(scans.labels) != UNLABELED
    out: dict[str, tuple[int, list[float]]] = {}
    for c in dict.fromkeys(names[labelled].tolist()):
        w = width[labelled & (names == c)]
        out[c] = (int(w.size), [float(v) for v in np.percentile(w, QUANTILES)])
    return out


def _line(name: str, table: dict[str, tuple[int, list[float]]]) -> str:
    parts = [f"{c} {n}: " + " / ".join(f"{v:.2f}" for v in q) for c, (n, q) in table.items()]
    return f"{name:22s} " + "; ".join(parts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--set", action="append", help="a set of real_sets.py (repeatable)")
    ap.add_argument("--scale", type=float, default=0.3, help="simulate --scale of the suite")
    ap.add_argument("--no-sim", action="store_true", help="real logs only")
    args = ap.parse_args()

    from placelab.io import read_labels_for, read_scans

    print("passage width at the robot (C1_width_here, m): class scans: p10 / median / p90")
    for s in available_sets():
        if args.set and s.name not in args.set:
            continue
        print(_line(s.name, width_by_class(read_labels_for(read_scans(s.log), s.labels))))
    if not args.no_sim:
        from placelab.sim import LASER_PRESETS, simulate_suite

        suite = simulate_suite(
            "fr-synthetic", seed=0, scale=args.scale, laser=LASER_PRESETS["intel"], plans=3
        )
        for name in sorted(suite):
            print(_line(f"simulated {name}", width_by_class(suite[name])))


if __name__ == "__main__":
    main()
