"""How open the view is where robots drive: the nearest return in front of the robot, on the
real logs (label-free, and per labelled class) and per class of the simulated default suite.

Usage: python benchmarks/bench_open_view.py [--log NAME ...] [--scale 0.3] [--plans 3]
       [--seeds 0] [--open-halls] [--no-sim] [--no-labels]

The open view of a scan is the distance (m) to its nearest valid return among the beams
within 90 degrees of the heading (a front laser's whole field of view; a 360-degree laser's
front half), so a robot in the middle of a hall 10 m across sees about 5 m, one in a
furnished room or a corridor about a metre. Beams without a return (NaN, inf, ``<=
range_min``, ``>= range_max``) are left out; a scan without any valid return reads inf.
Printed per log, or per labelled class, or per simulated class: the scans, the p50 / p75 /
p90 of the open view and the share of scans whose open view is at least 3.5 m (a robot at
least 3.5 m from everything ahead of it, which no corridor narrower than 7 m allows).

Real: the indoor corrected CARMEN logs of ``../shared/datasets-raw/radish-carmen-corrected``
(label-free; ``--log`` chooses; the Freiburg 079 log is left out, as everywhere in the
benchmarks, and so is the outdoor campus log), then every labelled real log of
``real_sets.py`` per labelled class (the labels only group the scans; nothing is fitted).
Simulated: the default suite as ``placelab simulate --sensor intel`` draws it (three plans per
style at ``--scale``, each seed of ``--seeds``; with ``--open-halls`` also with the realism
part ``open_halls``), per labelled class.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from placelab.features import OPEN_VIEW_M, open_view  # noqa: E402
from real_sets import RAW, available_sets  # noqa: E402

LOGS = ("acapulco", "aces", "belgioioso", "csail", "edmonton", "fhw", "freiburg-101",
        "infinite-corridor", "intel", "orebro", "seattle")  # fmt: skip
QUANTILES = (50, 75, 90)
#: Metres of open view that no corridor narrower than twice this allows.
OPEN_M = OPEN_VIEW_M


def summary(view: np.ndarray) -> tuple[int, list[float], float]:
    """``(scans, [p50, p75, p90] in m, share in % of scans with at least OPEN_M m)``."""
    v = np.asarray(view, dtype=np.float64)
    if v.size == 0:
        return 0, [math.nan] * len(QUANTILES), math.nan
    q = [float(x) for x in np.percentile(v, QUANTILES)]
    return int(v.size), q, float(100.0 * np.mean(v >= OPEN_M))


def by_class(scans) -> dict[str, tuple[int, list[float], float]]:  # type: ignore[no-untyped-def]
    """:func:`summary` of the open view per labelled class of a scan set, in the set's class
    order; unlabelled scans are left out."""
    from placelab.scan import UNLABELED

    view = open_view(
        np.asarray(scans.ranges), np.asarray(scans.layout.angles), float(np.min(scans.range_min)),
        float(np.max(scans.range_max)),
    )  # fmt: skip
    names = np.asarray(scans.label_names, dtype=str)
    labelled = np.asarray(scans.labels) != UNLABELED
    return {
        c: summary(view[labelled & (names == c)]) for c in dict.fromkeys(names[labelled].tolist())
    }


def _cell(n: int, q: list[float], share: float) -> str:
    return (
        f"{n:5d} scans: " + " / ".join(f"{v:.2f}" for v in q) + f", >= {OPEN_M:g} m {share:.1f} %"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--log", action="append", default=[], help=f"a log of {', '.join(LOGS)}")
    ap.add_argument("--scale", type=float, default=0.3, help="simulate --scale of the suite")
    ap.add_argument("--plans", type=int, default=3, help="simulate --plans of the suite")
    ap.add_argument("--seeds", default="0", help="comma-separated simulation seeds")
    ap.add_argument(
        "--open-halls", action="store_true", help="also simulate with the part open_halls"
    )
    ap.add_argument("--no-sim", action="store_true", help="real logs only")
    ap.add_argument("--no-labels", action="store_true", help="no per-class rows of real logs")
    args = ap.parse_args()

    from placelab.io import read_labels_for, read_scans
    from placelab.scan import ScanSet

    print(f"open view (nearest return within 90 deg of the heading, m): p50 / p75 / p90, "
          f"share of scans >= {OPEN_M:g} m")  # fmt: skip
    for name in args.log or LOGS:
        s = read_scans(RAW / "radish-carmen-corrected" / f"{name}-corrected.log.gz")
        v = open_view(np.asarray(s.ranges), np.asarray(s.layout.angles),
                      float(np.min(s.range_min)), float(np.max(s.range_max)))  # fmt: skip
        print(f"{name:24s} all {_cell(*summary(v))}")
    if not args.no_labels:
        for rs in available_sets():
            table = by_class(read_labels_for(read_scans(rs.log), rs.labels))
            for c, cell in table.items():
                print(f"{rs.name + ' (labelled)':24s} {c} {_cell(*cell)}")
    if not args.no_sim:
        from placelab.sim import LASER_PRESETS, Realism, simulate_suite

        kinds = [("", Realism())] + [(", open halls", Realism(open_halls=True))] * args.open_halls
        for seed in (int(x) for x in args.seeds.split(",")):
            for tag, realism in kinds:
                suite = simulate_suite(
                    "fr-synthetic", seed=seed, scale=args.scale, laser=LASER_PRESETS["intel"],
                    plans=args.plans, realism=realism,
                )  # fmt: skip
                table = by_class(ScanSet.concat([suite[k] for k in sorted(suite)]))
                for c, cell in table.items():
                    print(f"{f'simulated seed {seed}{tag}':24s} {c} {_cell(*cell)}")


if __name__ == "__main__":
    main()
