"""Label-free alignment batch against online (running statistics), per labelled real log.

Usage: python benchmarks/bench_align.py [--set NAME ...] [--prior-scans 100,...] [--record FILE]

For each labelled real log of ``benchmarks/real_sets.py`` (all on disk by default; ``intel``
is measured like the others and chooses nothing): the ready model ``placelab classify LOG``
picks for the log's layout (the log resampled to it, as classify does), restricted to the
classes these logs are labelled with (``--classes corridor,room,doorway``, no hall), applied
causally (the online filter, what a robot has) with

- ``none``: no alignment;
- ``batch standardise``: the whole log's feature mean and standard deviation mapped onto the
  model's training statistics (``classify --align standardise``);
- ``online standardise``: :meth:`PlaceClassifier.online` with ``align="standardise"`` (what
  the ROS node's ``align`` parameter does): the running mean and standard deviation of the
  scans seen so far, started from the training statistics as ``--prior-scans`` pseudo-scans,
  one scan at a time through the real online path;
- ``batch coral`` for reference (no online form).

Prints per log F-bar and per-class recall of each, the gap online - batch, and the median
cost per scan of the online update with and without the running alignment (``--record``: the
table as a results record). Reads the labels only to score.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "benchmarks"))

from placelab import __version__  # noqa: E402
from placelab.classifier import (  # noqa: E402
    DEFAULT_PRIOR_SCANS,
    PlaceClassifier,
    RunningStandardiser,
    choose_ready_model,
    known_steps,
    load_ready_model,
    restrict_classes,
)
from placelab.evaluation import classification_metrics  # noqa: E402
from placelab.io import read_labels_for, read_scans  # noqa: E402
from placelab.scan import UNLABELED  # noqa: E402
from real_sets import REAL_SETS, available_sets  # noqa: E402

CLASSES = ("corridor", "doorway", "room")


def scores(pred: np.ndarray, truth: np.ndarray, lab: np.ndarray) -> tuple[float, dict]:
    names = list(CLASSES)
    lut = {c: i for i, c in enumerate(names)}
    m = classification_metrics(
        np.array([lut[c] for c in truth[lab]]), np.array([lut[c] for c in pred[lab]]), names
    )
    return float(m.f_bar), {c: v.recall for c, v in m.per_class.items()}


def online_run(
    clf: PlaceClassifier,
    ranges: np.ndarray,
    steps: np.ndarray,
    align: str,
    prior: int,
    range_min: float,
    range_max: float,
) -> tuple[np.ndarray, float]:
    """Posteriors (M, K) of the online path, one scan at a time, and the median ms per
    scan."""
    online = clf.online(align=align, prior_scans=prior, range_min=range_min, range_max=range_max)
    post = np.empty((len(ranges), len(clf.classes_)))
    times = np.empty(len(ranges))
    for i, (r, d) in enumerate(zip(ranges, steps, strict=True)):
        t0 = time.perf_counter()
        post[i] = online.update(r, None if np.isnan(d) else float(d))
        times[i] = time.perf_counter() - t0
    return post, float(np.median(times) * 1e3)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", action="append", choices=sorted(REAL_SETS), default=None)
    ap.add_argument("--prior-scans", default=str(DEFAULT_PRIOR_SCANS),
                    help="pseudo-scans of training statistics the running statistics start "
                    "from (comma-separated to compare)")  # fmt: skip
    ap.add_argument("--record", type=Path, default=None, help="write the table as a record")
    args = ap.parse_args(argv)
    priors = [int(v) for v in args.prior_scans.split(",")]
    print(f"load average {os.getloadavg()[0]:.1f}; placelab {__version__}")
    rows = []
    for rs in available_sets(args.set):
        raw = read_scans(rs.log)
        truth_set = read_labels_for(raw, rs.labels)
        truth = np.asarray(truth_set.label_names).astype(str)
        lab = (np.asarray(truth_set.labels) != UNLABELED) & np.isin(truth, CLASSES)
        if len(set(truth[lab])) < 2:
            print(f"== {rs.name}: one class labelled, no F-bar to compare; skipped")
            continue
        chosen, _ = choose_ready_model(raw.layout)
        full = load_ready_model(chosen)
        scans = raw.resample(full.layout)
        clf = restrict_classes(full, [c for c in CLASSES if c in full.classes_])
        X = clf.feature_matrix(scans)
        runs = np.asarray(scans.runs)
        steps = known_steps(scans, full.metadata.speed)
        st = np.full(len(scans), np.nan) if steps is None else steps
        cols = [str(c) for c in clf.classes_]

        def decide(p: np.ndarray, clf: PlaceClassifier = clf) -> np.ndarray:
            return np.asarray(clf.decide(p)).astype(str)

        res: dict[str, tuple[float, dict]] = {}
        res["none"] = scores(decide(clf.proba_from_features(X, runs=runs, steps=steps)),
                             truth, lab)  # fmt: skip
        for m in ("standardise", "coral"):
            p = clf.proba_from_features(clf.aligned_features(X, m), runs=runs, steps=steps)
            res[f"batch {m}"] = scores(decide(p), truth, lab)
        ranges = np.asarray(scans.ranges)
        for a in ("none", "standardise"):  # warm-up (compiled kernels, caches)
            online_run(clf, ranges[:30], st[:30], a, priors[0], scans.range_min, scans.range_max)
        post0, ms0 = online_run(clf, ranges, st, "none", priors[0], scans.range_min,
                                scans.range_max)  # fmt: skip
        if scores(decide(post0), truth, lab)[0] != res["none"][0]:
            print("  note: online without alignment differs from batch (several runs?)")
        ms_align = {}
        stats = full.metadata.feature_stats
        if stats is None:
            raise SystemExit(f"{chosen.name}: the ready model stores no feature statistics")
        run = RunningStandardiser(stats, priors[0])
        t_al = np.empty(len(X))
        for i, row in enumerate(X):
            t0 = time.perf_counter()
            run(row)
            t_al[i] = time.perf_counter() - t0
        ms_step = float(np.median(t_al) * 1e3)
        for prior in priors:
            post, ms_align[prior] = online_run(
                clf, ranges, st, "standardise", prior, scans.range_min, scans.range_max
            )
            res[f"online standardise ({prior})"] = scores(decide(post), truth, lab)
        print(
            f"\n== {rs.name}: {rs.log.name}, {len(raw)} scans, {int(lab.sum())} labelled; "
            f"ready model {chosen.name} ({cols}); online update median {ms0:.3f} ms/scan, "
            + ", ".join(f"with running alignment ({p}) {v:.3f}" for p, v in ms_align.items())
            + f"; the running alignment step alone {ms_step:.4f} ms/scan"
        )
        for name, (f, rec) in res.items():
            gap = ""
            if name.startswith("online"):
                gap = f"  online - batch {f - res['batch standardise'][0]:+.1f}"
            print(
                f"  {name:<28} F-bar {f:5.1f}  recall "
                + " ".join(f"{c} {rec.get(c) or 0:5.1f}" for c in CLASSES)
                + gap
            )
            rows.append((rs.name, name, f, rec))
        rows.append((rs.name, "ms", ms0, {**ms_align, "step": ms_step}))
    if args.record is not None:
        from placelab.evaluation import ResultRow, ResultTable, write_result_tables

        out = []
        for log, name, f, rec in rows:
            if name == "ms":
                continue
            out.append(
                ResultRow(
                    key=f"{log}: {name}",
                    cells=(f"{f:.1f}", *(f"{rec.get(c) or 0:.1f}" for c in CLASSES)),
                )
            )
        ms_rows = [(log, ms0, a) for log, name, ms0, a in rows if name == "ms"]
        note = "; ".join(
            f"{log} {ms0:.3f} -> " + "/".join(f"{v:.3f}" for v in a.values())
            for log, ms0, a in ms_rows
        )
        write_result_tables(args.record, [ResultTable(
            id="align", title="Real logs: label-free alignment, batch against online (running "
            "statistics), the ready model, causal filter",
            command="python benchmarks/bench_align.py " + " ".join(sys.argv[1:] if argv is None
                                                                   else argv),
            measured=f"{time.strftime('%Y-%m-%d')}, placelab {__version__}, load "
            f"{os.getloadavg()[0]:.1f}",
            columns=("log: alignment", "F-bar", "recall corridor", "recall doorway",
                     "recall room"),
            rows=tuple(out),
            notes="Online standardise (N): running mean and standard deviation from N "
            "pseudo-scans of the training statistics (PlaceClassifier.online(align="
            "'standardise'), the ROS node's align parameter). Median online update per scan, "
            f"ms, without -> with the running alignment / the alignment step alone: {note}. "
            "intel is validation only; nothing was chosen on these figures.",
        )])  # fmt: skip
        print(f"wrote {args.record}")


if __name__ == "__main__":
    main()
