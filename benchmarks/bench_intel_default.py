"""The README's default path on the real Intel lab log, scored against its hand labels.

Usage: python benchmarks/bench_intel_default.py [--model PRESET] [--range-cap M] [--own-map]
       [--param K=V] [--smooth] [--adapt]

Runs, through placelab's own entry point and in a temporary folder:
``simulate --sensor intel`` (or, with ``--own-map``, ``simulate --map`` of the labelled Intel
map), ``train`` (defaults unless ``--model``/``--range-cap`` are given), ``classify`` the real
log, ``score`` against ``../shared/datasets-raw/intel-place-labels``; prints F-bar, accuracy and
per-class recall (percent) and the train / classify wall times. The figures quoted in the
README and docs/results.md come from this script.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import tempfile
import time
from contextlib import redirect_stdout
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from placelab.cli.app import main as placelab  # noqa: E402

RAW = Path(os.environ.get("PLACELAB_SHARED", REPO.parent / "shared")) / "datasets-raw"
LOG = RAW / "radish-carmen-corrected" / "intel-corrected.log.gz"
LABELS = RAW / "intel-place-labels" / "intel-labels.csv"
MAPS = RAW / "ipa-freiburg-labeled-maps/training_maps/voronoi_random_field_training"


def run(*args: str) -> str:
    """One placelab command; its stdout (fails loudly on a non-zero exit)."""
    buf = io.StringIO()
    with redirect_stdout(buf):
        code = placelab(list(args))
    if code != 0:
        raise SystemExit(f"placelab {' '.join(args)}: exit {code}\n{buf.getvalue()}")
    return buf.getvalue()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--model", default=None, help="train --model (default: train's default)")
    ap.add_argument("--range-cap", default=None, help="train --range-cap (default: train's)")
    ap.add_argument("--own-map", action="store_true", help="simulate the labelled Intel map")
    ap.add_argument("--param", action="append", default=[], help="train --param K=V (repeatable)")
    ap.add_argument("--smooth", action="store_true", help="classify --smooth")
    ap.add_argument("--adapt", action="store_true", help="classify --adapt")
    args = ap.parse_args()
    extra = ["--smooth"] * args.smooth + ["--adapt"] * args.adapt
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        if args.own_map:
            run("simulate", "--map", str(MAPS / "original_maps/lab_intel_original.png"),
                "--labels", str(MAPS / "training_maps/training_intel.png"),
                "--values", "77=room,115=corridor,179=doorway", "--resolution", "0.0438",
                "--sensor", "intel", "-o", str(d / "sim"))  # fmt: skip
        else:
            run("simulate", "--sensor", "intel", "-o", str(d / "sim"))
        train = ["train", str(d / "sim"), "-o", str(d / "m.skops"), "--no-validate"]
        if args.model:
            train += ["--model", args.model]
        if args.range_cap is not None:
            train += ["--range-cap", args.range_cap]
        for kv in args.param:
            train += ["--param", kv]
        t0 = time.perf_counter()
        run(*train)
        t_train = time.perf_counter() - t0
        t0 = time.perf_counter()
        run("classify", str(LOG), "-m", str(d / "m.skops"), "-o", str(d / "pred.csv"), *extra)
        t_classify = time.perf_counter() - t0
        report = json.loads(run("score", str(d / "pred.csv"), "--labels", str(LABELS), "--json"))
    print(f"path: {'own map' if args.own_map else 'README default'}; train options: "
          f"{' '.join(train[5:]) or '(defaults)'}; classify options: "
          f"{' '.join(extra) or '(none)'}")  # fmt: skip
    print(f"train {t_train:.1f} s, classify {t_classify:.1f} s")
    print(summary(report))


def summary(report: dict) -> str:
    """F-bar, accuracy and per-class recall of ``score --json`` (one file)."""
    m = report["entries"][0]
    recalls = ", ".join(  # a class without true scans (the simulator's hall) has no recall
        f"{c} {v['recall']:.1f}" for c, v in m["per_class"].items() if v["recall"] is not None
    )
    return f"F-bar {m['f_bar']:.1f}, accuracy {m['accuracy']:.1f}; recall: {recalls}"


if __name__ == "__main__":
    main()
