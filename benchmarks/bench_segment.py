"""Zero-label map segmentation scored against the labelled ipa maps.

Usage: python benchmarks/bench_segment.py [--param NAME=VALUE ...] [--plots DIR] [--map NAME ...]

For each labelled map of ``../shared/datasets-raw/ipa-freiburg-labeled-maps``
(``voronoi_random_field_training``: the unlabelled ``original_maps/*_original.png`` and the
per-pixel labels ``training_maps/training_*.png``, 77 room, 115 corridor, 179 doorway), runs
:func:`placelab.mapping.segment_map` on the unlabelled map and prints

* pixel precision / recall / F-measure per class over the labelled pixels, and
* room-segmentation recall / precision (Bormann et al. 2016: mean over true segments of the
  largest share one found segment covers, and the reverse) against the human room
  segmentations ``test_maps/*_gt_segmentation.png`` (drawn on the same grid; true segments of
  at least 0.5 m^2; doorway bands go to a neighbouring region),

with the number of doorways and segments and the seconds taken. FR52 and FR101 are the maps the
parameters were chosen on; Intel is held out (its label map is also where the Intel log's scan
labels came from, so nothing is chosen on it). The FR52 and FR101 furniture variants
(``test_maps/*_furnitures.png``, same grids) are scored on the cells they leave free. No
Freiburg 79 file is read.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from PIL import Image  # noqa: E402

from placelab.io import read_label_map, read_occupancy_map  # noqa: E402
from placelab.mapping import (  # noqa: E402
    IPA_VALUES,
    SegmentParams,
    score_segmentation,
    segment_map,
    segments_from_drawn_borders,
    write_segmentation,
)

RAW = Path(os.environ.get("PLACELAB_SHARED", REPO.parent / "shared")) / "datasets-raw"
IPA = RAW / "ipa-freiburg-labeled-maps"
VRF = IPA / "training_maps/voronoi_random_field_training"

#: name -> (map image, label stem, m per pixel, ground-truth segmentation stem, role); the
#: furniture variants are the same buildings with chairs, tables, cabinets and bins drawn in
#: (test_maps/*_furnitures.png, on the same grid), scored on the cells they leave free
MAPS = {
    "FR52": ("original_maps/Fr52_original.png", "Fr52", 0.05, "Freiburg52_scan", "tuning"),
    "FR101": ("original_maps/Fr101_original.png", "Fr101", 0.05, "Freiburg101_scan", "tuning"),
    "FR52+f": ("furniture", "Fr52", 0.05, "Freiburg52_scan", "tuning"),
    "FR101+f": ("furniture", "Fr101", 0.05, "Freiburg101_scan", "tuning"),
    "Intel": ("original_maps/lab_intel_original.png", "intel", 0.0438, "lab_intel", "held out"),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--param", action="append", default=[], help="SegmentParams NAME=VALUE")
    ap.add_argument("--plots", type=Path, default=None, help="write label images + figures")
    ap.add_argument(
        "--map",
        action="append",
        choices=sorted(MAPS),
        default=None,
        help="only these maps (e.g. the tuning maps, leaving Intel unlooked-at)",
    )
    ap.add_argument("--record", type=Path, default=None, help="write a result table (JSON)")
    ap.add_argument(
        "--before",
        type=Path,
        default=None,
        help="an earlier --record: its figures in brackets beside this run's",
    )
    args = ap.parse_args()
    params = SegmentParams(**{k: float(v) for k, v in (s.split("=", 1) for s in args.param)})
    print(f"parameters: {params.to_dict()}")
    values = {v: c for c, v in IPA_VALUES.items()}
    rows = []
    for name, (orig, lab, res, gt, role) in MAPS.items():
        if args.map is not None and name not in args.map:
            continue
        image = IPA / f"test_maps/{gt}_furnitures.png" if orig == "furniture" else VRF / orig
        occ = read_occupancy_map(image, resolution=res)
        truth = read_label_map(
            VRF / f"training_maps/training_{lab}.png", values, like=occ, unknown="unlabeled"
        )
        truth = dataclasses.replace(truth, codes=np.where(occ.free, truth.codes, -1))
        gt_img = np.asarray(Image.open(IPA / f"test_maps/{gt}_gt_segmentation.png"))
        t0 = time.perf_counter()
        seg = segment_map(occ, params)
        seconds = time.perf_counter() - t0
        true_segments = segments_from_drawn_borders(gt_img, res)
        score = score_segmentation(seg, truth, true_segments=np.where(occ.free, true_segments, 0))
        if args.plots is not None:
            args.plots.mkdir(parents=True, exist_ok=True)
            write_segmentation(
                seg, args.plots / f"{name}_labels.png",
                plot=args.plots / f"{name}_segmentation.png", background=occ,
            )  # fmt: skip
        print(f"\n{name} ({role}; {res} m/px, {occ.shape[1]} x {occ.shape[0]} px, "
              f"{seconds:.1f} s): {len(seg.doorways)} doorways, "
              f"{len(seg.region_info)} regions")  # fmt: skip
        print(f"{'class':10} | {'precision':>9} {'recall':>9} {'F':>9} {'pixels':>9}")
        for c in ("room", "corridor", "doorway"):
            s = score.per_class[c]
            print(f"{c:10} | {100 * s.precision:9.1f} {100 * s.recall:9.1f} "
                  f"{100 * s.f_measure:9.1f} {s.support:9d}")  # fmt: skip
        print(f"room segmentation: recall {100 * score.room_recall:.1f}, precision "
              f"{100 * score.room_precision:.1f} ({score.n_true_segments} true, "
              f"{score.n_found_segments} found segments)")  # fmt: skip
        rows.append((name, role, score))
    print("\nsummary (pixel F-measure per class; room-segmentation recall / precision)")
    print(f"{'map':8} {'role':9} | {'room':>6} {'corr.':>6} {'door':>6} | {'rec':>6} {'prec':>6}")
    for name, role, sc in rows:
        f = {c: 100 * sc.per_class[c].f_measure for c in ("room", "corridor", "doorway")}
        print(f"{name:8} {role:9} | {f['room']:6.1f} {f['corridor']:6.1f} {f['doorway']:6.1f} | "
              f"{100 * sc.room_recall:6.1f} {100 * sc.room_precision:6.1f}")  # fmt: skip
    if args.record is not None:
        write_record(args.record, rows, args.before)
        print(f"wrote {args.record}")


#: Row keys of the record (no "+" in a figure key).
_KEYS = {"FR52+f": "FR52-furniture", "FR101+f": "FR101-furniture"}


def write_record(path: Path, rows: list[tuple[str, str, Any]], before: Path | None) -> None:
    """The summary as a ``placelab results`` table; with ``before`` (an earlier record), each
    figure is followed by the earlier one in brackets where it differs."""
    import json
    import subprocess

    from placelab.evaluation import ResultRow, ResultTable, write_result_tables

    old: dict[str, list[str]] = {}
    if before is not None:
        for t in json.loads(before.read_text())["tables"]:
            old.update({r["key"]: r["cells"] for r in t["rows"]})
    out = []
    for name, role, sc in rows:
        key = _KEYS.get(name, name)
        cells = [f"{100 * sc.per_class[c].f_measure:.1f}" for c in ("room", "corridor", "doorway")]
        cells += [f"{100 * sc.room_recall:.1f}", f"{100 * sc.room_precision:.1f}"]
        prev = old.get(key, [])[1:]
        cells = [c if len(prev) <= i or prev[i] == c else f"{c} ({prev[i]})"
                 for i, c in enumerate(cells)]  # fmt: skip
        out.append(ResultRow(key, (role, *cells)))
    commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()  # fmt: skip
    write_result_tables(path, [ResultTable(
        id="segmentation",
        title="Map segmentation against the labelled ipa maps (pixel F-measure, "
        "room-segmentation overlap)",
        command="python benchmarks/bench_segment.py"
        + (f" --before {before}" if before else "") + f" --record {path}",
        measured=f"{time.strftime('%Y-%m-%d')}, branch commit {commit}, "
        f"load {os.getloadavg()[0]:.0f}",
        columns=("map", "role", "room F", "corridor F", "doorway F", "room-seg. recall",
                 "room-seg. precision"),
        rows=tuple(out),
        notes="Parameters chosen on FR52 and FR101 and on maps built from the development "
        "logs (fr101, csail, mit-cscail, aces); Intel is held out (its label map is where the "
        "Intel and intel-lab scan labels came from) and measured after the choices. In "
        "brackets: the earlier record where a figure changed. Targets (85 per class, doorway "
        "70) met on the tuning maps, missed on Intel: many of its rooms open onto the corridor "
        "ring through gaps wider than a door and about as wide as the corridor.",
    )])  # fmt: skip


if __name__ == "__main__":
    main()
