"""Doorways at sparse scan spacing: the development logs thinned in time to one scan per
``--spacing`` metres (the radish Intel log keeps about one per 0.67 m), classified by a
trained model, per scan and through its temporal filter.

Usage: python benchmarks/bench_sparse.py MODEL_INTEL MODEL_SICK [--set NAME ...]
                                          [--spacing M ...] [--lag M ...] [--json OUT]
       python benchmarks/bench_sparse.py --record FILE [--tag T] --before B.json --after A.json
                                          [--tag T2 --before B2.json --after A2.json ...]

MODEL_INTEL / MODEL_SICK: ``placelab train`` models on ``placelab simulate --sensor intel`` and
``--sensor sick-361`` (the README default path; the sets of each preset use that model). For
every development log with doorways (``intel-lab``, ``mit-cscail``, ``csail``; never the
validation log ``intel``) and every spacing (0 = the log as recorded), prints F-bar and the
recall of corridor / room / doorway (percent, over the labelled scans; a predicted ``hall``
is an error) of

* ``mixture``: the static mixture per scan, no temporal model, by the model's own decision
  rule (its F-bar offsets) and by arg-max;
* ``causal``: the causal filter (what ``classify`` gives), decided by the model's rule;
* ``lag L``: the fixed-lag posterior (``classify --lag L``);

and, at the true doorway scans, the mean doorway probability of the mixture and of the
causal filter (how much the filter takes away). Thinning keeps a run's first scan and then
each scan at least ``spacing`` metres (Euclidean, from the poses) after the last one kept;
the metres the filter sees are those between the kept poses (``ScanSet.steps``).

``--transitions SIM_DIR`` checks the per-metre transition model instead: the simulated scans
of SIM_DIR (the model's training folder) thinned to each spacing, their transitions counted
between the kept labelled scans, against ``expm(G * mean step)`` of MODEL_INTEL's generator.

``--json OUT`` writes every row; ``--record FILE`` turns a before and an after file (the
same sets and spacings, another model or source) into the results record ``sparse``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from real_sets import RealSet, available_sets

#: Development logs with labelled doorways (the validation log ``intel`` only with --validate).
DEV_SETS = ("intel-lab", "mit-cscail", "csail")
CLASSES = ("corridor", "room", "doorway")


def thin(scans, spacing: float):  # type: ignore[no-untyped-def]
    """The scans of each run at least ``spacing`` metres apart (the run's first scan, then
    each one ``spacing`` metres or more from the last one kept); ``spacing <= 0``: all."""
    if spacing <= 0:
        return scans
    poses = np.asarray(scans.poses, dtype=np.float64)
    runs = np.asarray(scans.runs)
    keep = np.zeros(len(scans), dtype=bool)
    last: dict[object, np.ndarray] = {}
    for i in range(len(scans)):
        p = last.get(runs[i])
        if p is None or np.hypot(*(poses[i, :2] - p)) >= spacing:
            keep[i] = True
            last[runs[i]] = poses[i, :2]
    return scans.select(keep)


def metrics(truth: np.ndarray, pred: np.ndarray) -> dict:
    """F-bar (mean F-measure over the classes with labelled scans) and recall per class, in
    percent, over the scans with a label."""
    ok = truth != ""
    t, p = truth[ok], pred[ok]
    out: dict = {"n": int(ok.sum()), "recall": {}}
    fs = []
    for c in sorted(set(t.tolist())):
        tp = float(np.sum((t == c) & (p == c)))
        n_t, n_p = float(np.sum(t == c)), float(np.sum(p == c))
        fs.append(2 * tp / (n_t + n_p) if n_t + n_p else 0.0)
        out["recall"][c] = 100.0 * tp / n_t
    out["f_bar"] = 100.0 * float(np.mean(fs))
    return out


def measure(s: RealSet, model: Path, spacing: float, lags: list[float]) -> list[dict]:
    from placelab.classifier import PlaceClassifier
    from placelab.classifier.core import known_steps
    from placelab.io import read_labels_for, read_scans

    clf = PlaceClassifier.load(model)
    scans = thin(read_labels_for(read_scans(s.log), s.labels), spacing)
    truth = np.asarray(scans.label_names, dtype=str)
    truth = np.where(np.isin(truth, CLASSES), truth, "")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        X = clf.feature_matrix(scans)
    runs = np.asarray(scans.runs)
    steps = known_steps(scans, clf._fitted().speed)
    names = list(clf.classes_)
    mixture = clf.proba_from_features(X, method="mixture_proba")
    causal = clf.proba_from_features(X, runs=runs, steps=steps)
    rows = []
    d = float(np.nanmean(scans.steps()))

    def row(what: str, pred: np.ndarray) -> None:
        m = metrics(truth, np.asarray(pred, dtype=str))
        rows.append({"set": s.name, "spacing": spacing, "mean_step": d, "what": what, **m})

    row("mixture", clf.decide(mixture))
    row("mixture argmax", np.asarray(names)[np.argmax(mixture, axis=1)])
    row("causal", clf.decide(causal))
    for lag in lags:
        lagged = clf.proba_from_features(X, runs=runs, steps=steps, lag_m=lag)
        row(f"lag {lag:g}", clf.decide(lagged))
    if "doorway" in names and np.any(truth == "doorway"):
        j, door = names.index("doorway"), truth == "doorway"
        rows[0]["p_door_mixture"] = float(mixture[door, j].mean())
        rows[0]["p_door_causal"] = float(causal[door, j].mean())
    return rows


def show(r: dict) -> str:
    rec = " / ".join(f"{r['recall'].get(c, float('nan')):5.1f}" for c in CLASSES)
    extra = ""
    if "p_door_mixture" in r:
        extra = (
            f"   P(door) at doors: mixture {r['p_door_mixture']:.3f} "
            f"causal {r['p_door_causal']:.3f}"
        )
    return (
        f"{r['set']:10s} spacing {r['spacing']:4.2f} (mean step {r['mean_step']:.2f} m, "
        f"{r['n']:4d} scans) {r['what']:15s} F-bar {r['f_bar']:5.1f}  recall c/r/d {rec}{extra}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("model_intel", nargs="?", type=Path)
    ap.add_argument("model_sick", nargs="?", type=Path)
    ap.add_argument("--set", action="append", default=[], help="a development log (repeatable)")
    ap.add_argument("--spacing", action="append", type=float, default=[],
                    help="metres between kept scans, 0 = as recorded (repeatable; "
                    "default 0, 0.5, 0.67, 0.8)")  # fmt: skip
    ap.add_argument("--lag", action="append", type=float, default=[], help="fixed lags (m)")
    ap.add_argument("--validate", action="store_true",
                    help="also the validation log intel (measured once, at the end)")  # fmt: skip
    ap.add_argument("--json", type=Path, help="write every row to this file")
    ap.add_argument("--transitions", type=Path, metavar="SIM_DIR",
                    help="counted vs per-metre transitions, thinned sim scans")  # fmt: skip
    ap.add_argument("--record", type=Path, help="write the results record (with --before/--after)")
    ap.add_argument("--before", action="append", default=[],
                    help="--json file(s) before, comma-joined (repeatable: one per --tag)")
    ap.add_argument("--after", action="append", default=[], help="the same, after")
    ap.add_argument("--tag", action="append", default=[],
                    help="the name of each before/after pair (e.g. the scale)")  # fmt: skip
    args = ap.parse_args()
    if args.record is not None:
        write_record(args.record, args.before, args.after, args.tag)
        return
    if args.model_intel is None or args.model_sick is None:
        ap.error("MODEL_INTEL and MODEL_SICK are needed (or --record)")
    if args.transitions is not None:
        transitions(args.model_intel, args.transitions, args.spacing or [0.5, 0.65, 0.8])
        return
    names = args.set or list(DEV_SETS)
    if args.validate and "intel" not in names:
        names.append("intel")
    bad = [n for n in names if n not in DEV_SETS and not (n == "intel" and args.validate)]
    if bad:
        ap.error(f"--set {bad}: development logs are {list(DEV_SETS)} (intel: --validate)")
    spacings = args.spacing or [0.0, 0.5, 0.67, 0.8]
    lags = args.lag or [1.0]
    rows: list[dict] = []
    stamp = {
        "measured": f"{time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC, load "
        f"{os.getloadavg()[0]:.1f}",
        "models": [str(args.model_intel), str(args.model_sick)],
    }
    for s in available_sets(names):
        model = args.model_intel if s.sensor == "intel" else args.model_sick
        for sp in spacings:
            for r in measure(s, model, sp, lags):
                print(show(r), flush=True)
                rows.append(r)
                if args.json is not None:
                    args.json.write_text(json.dumps({**stamp, "rows": rows}, indent=1) + "\n")


def transitions(model: Path, sim: Path, spacings: list[float]) -> None:
    from scipy.linalg import expm

    from placelab.classifier import PlaceClassifier
    from placelab.cli._inputs import expand_inputs, load_inputs
    from placelab.models.fusion import count_transitions, run_codes

    est = PlaceClassifier.load(model).estimator_
    names = [str(c) for c in est.classes_]
    scans = load_inputs(expand_inputs([sim]), quiet=True)
    print(f"classes {names}; model fitted at a mean step of {est.step_length_:.3f} m")
    for sp in spacings:
        t = thin(scans, sp)
        lab = np.asarray(t.label_names, dtype=str)
        ok = np.isin(lab, names)
        y = np.array([names.index(v) for v in lab[ok]])
        counted = count_transitions(y, run_codes(np.asarray(t.runs), len(t))[ok], len(names), 0.0)
        d = float(np.nanmean(t.steps()))
        per_metre = expm(est.generator_ * d)
        print(f"spacing {sp:g} (mean step {d:.2f} m, {len(t)} scans):")
        for i, c in enumerate(names):
            row = "  ".join(
                f"{names[j]} {counted[i, j]:.3f}/{per_metre[i, j]:.3f}" for j in range(len(names))
            )
            print(f"  from {c:9s} counted/per-metre: {row}")


#: The rows of the results record (the others are printed only).
RECORD_ROWS = ("mixture", "causal", "lag 1")


def _cells(r: dict) -> tuple[str, str]:
    rec = " / ".join(
        "-" if c not in r["recall"] else f"{r['recall'][c]:.0f}" for c in CLASSES
    )
    return f"{r['f_bar']:.1f}", rec


def _load_rows(spec: str) -> tuple[list[dict], str]:
    """Rows and measurement stamps of one ``--before`` / ``--after`` value: a ``--json`` file,
    or several joined by commas (one run per preset)."""
    rows, when = [], []
    for f in spec.split(","):
        js = json.loads(Path(f).read_text())
        rows += js["rows"]
        when.append(js["measured"])
    return rows, ", ".join(when)


def write_record(path: Path, before: list[str], after: list[str], tags: list[str]) -> None:
    """The results record ``sparse`` from pairs of before and after ``--json`` files (each
    value: one file or several joined by commas), one pair per ``tags`` entry (e.g. the scale
    of the models; no tags: one pair, no prefix): per pair, log, spacing and row of
    :data:`RECORD_ROWS`, F-bar and recall before and after."""
    from placelab.evaluation import ResultRow, ResultTable, write_result_tables

    if not before or len(before) != len(after) or (tags and len(tags) != len(before)):
        raise SystemExit(
            f"--record needs as many --before as --after (and --tag, if any): got "
            f"{len(before)} / {len(after)} / {len(tags)}"
        )
    rows, measured = [], []
    for i, (bf, af) in enumerate(zip(before, after, strict=True)):
        b_rows, b_when = _load_rows(bf)
        a_rows, a_when = _load_rows(af)
        tag = f"{tags[i]}:" if tags else ""
        measured.append(f"{tag}before {b_when}; after {a_when}")
        old = {(r["set"], r["spacing"], r["what"]): r for r in b_rows}
        for r in a_rows:
            key = (r["set"], r["spacing"], r["what"])
            if r["what"] not in RECORD_ROWS or key not in old:
                continue
            where = "as recorded" if r["spacing"] <= 0 else f">= {r['spacing']:g} m"
            label = (
                f"{tag}{r['set']}:{where} (mean step {r['mean_step']:.2f} m, {r['n']} scans):"
                f"{r['what']}"
            )
            rows.append(ResultRow(label, (*_cells(old[key]), *_cells(r))))
    write_result_tables(path, [ResultTable(
        id="sparse",
        title="Sparse scans: the development logs thinned in time, per scan and filtered, "
        "tempering per scan (before) and per metre (after)",
        command="python benchmarks/bench_sparse.py OLD_INTEL OLD_SICK --json B.json; "
        "python benchmarks/bench_sparse.py NEW_INTEL NEW_SICK --json A.json (per scale); "
        "python benchmarks/bench_sparse.py --record docs/results/15-sparse.json --tag TAG "
        "--before B.json --after A.json ... (models: placelab train on placelab simulate "
        "--sensor intel / sick-361, at --scale 0.3 and full size, with the source before and "
        "after the change)",
        measured="; ".join(measured),
        columns=("scale:log:spacing:row", "before F-bar",
                 "before recall corridor / room / doorway", "F-bar",
                 "recall corridor / room / doorway"),
        rows=tuple(rows),
        notes="Thinned: a run's first scan, then each scan at least the given metres from the "
        "last one kept (the radish Intel log keeps one per 0.55-0.67 m). mixture: the static "
        "mixture per scan by the model's decision rule; causal: the forward filter (what "
        "classify gives); lag 1: classify --lag 1. Development logs only; the validation log "
        "intel is not in this table. mit-cscail has 15 doorway scans, csail 3.",
    )])  # fmt: skip
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
