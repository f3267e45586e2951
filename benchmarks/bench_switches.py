"""The classifier's apply-time switches on every labelled real log, with the ready model.

Usage: python benchmarks/bench_switches.py [--set NAME ...] [--lags 1,2,4,8] [--no-adapt]
       [--record FILE] [--notes TEXT]

The model is what ``placelab classify LOG`` picks with no ``--model`` (the ready model of the
log's beam layout, the log resampled to it where its layout differs; the ready models are
``dbmm-learned`` trained on the README's default simulated suite, so on the Intel layout they
are the README default path's model). One fit, every switch applied to the same model and the
same real scans, scored by placelab's own rule (``placelab score``: F-bar over the classes
present in the labels, a predicted ``hall`` counts as an error where the labels have none):

- ``causal``: the forward filter (what ``classify`` and the ROS node give, the default);
- ``lag L``: the fixed-lag posterior, each scan conditioned on the next ``L`` metres
  (``classify --lag L``, ``online(lag_m=L)``);
- ``whole run``: the forward-backward smoother (``classify --smooth``, offline only);
- ``align standardise`` / ``align coral``: the label-free alignment of the log's features
  onto the training statistics (``classify --align``);
- ``adapt``: self-training on the log's own confident smoothed predictions
  (``classify --adapt``; a second fit, on the log's scans and pseudo-labels).

Every row is a change against ``causal`` on the same log. None of the switches reads the
log's labels; only the scores do. ``intel`` (the shared labels) is validation only.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from placelab import __version__  # noqa: E402
from placelab.classifier import PlaceClassifier  # noqa: E402
from placelab.evaluation import ResultRow, ResultTable, write_result_tables  # noqa: E402
from placelab.evaluation.results_page import fmt  # noqa: E402
from placelab.evaluation.score import score_scan_predictions  # noqa: E402
from real_sets import available_sets, ready_scans  # noqa: E402

CLASSES = ("corridor", "room", "doorway")


def score(
    name: str, clf: PlaceClassifier, scans, truth: np.ndarray, **switch
) -> tuple[float, dict]:
    """F-bar (%) and recall per class (%) of ``clf.classify(scans, **switch)``."""
    preds = clf.classify(scans, **switch)
    entry = score_scan_predictions([(name, preds, truth)]).entries[0]
    recall = {c: m.recall for c, m in entry.metrics.per_class.items() if m.recall is not None}
    return float(entry.metrics.f_bar), recall


def record_rows(table: dict[str, dict[str, tuple[float, dict]]]) -> list[ResultRow]:
    """The record's rows from ``{log: {switch: (F-bar, recall)}}``: the causal F-bar, every
    other switch as its change against the causal F-bar of the same log, then the causal
    filter's corridor / room / doorway recall."""
    switches = list(next(iter(table.values())).keys())
    rows = []
    for label in switches:
        cells = []
        for got in table.values():
            f, base = got[label][0], got["causal"][0]
            cells.append(fmt(f) if label == "causal" else f"{f - base:+.1f}")
        rows.append(ResultRow(label.replace(" ", "-"), tuple(cells)))
    recall = [" / ".join(fmt(g["causal"][1].get(c)) for c in CLASSES) for g in table.values()]
    rows.append(ResultRow("causal-recall", tuple(recall)))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--set", action="append", default=None, help="a set of real_sets.py")
    ap.add_argument("--lags", default="1,2,4,8", help="comma-separated lags in metres")
    ap.add_argument("--no-adapt", action="store_true", help="leave out the adapt row (a fit)")
    ap.add_argument("--record", type=Path, default=None, help="write the table as a record")
    ap.add_argument("--notes", default="", help="the reading of the table, after its notes")
    args = ap.parse_args()
    sets = [s for s in available_sets() if args.set is None or s.name in args.set]
    lags = [float(v) for v in args.lags.split(",") if v]
    switches: list[tuple[str, dict]] = [("causal", {})]
    switches += [(f"lag {v:g} m", {"lag_m": v}) for v in lags]
    switches += [("whole run", {"smooth": True})]
    switches += [("align " + m, {"align": m}) for m in ("standardise", "coral")]
    table: dict[str, dict[str, tuple[float, dict]]] = {}
    models: dict[str, str] = {}
    for s in sets:
        t0 = time.perf_counter()
        models[s.name], clf, scans = ready_scans(s)
        truth = np.asarray(scans.label_names, dtype=np.str_)
        got: dict[str, tuple[float, dict]] = {}
        for label, sw in switches:
            got[label] = score(s.name, clf, scans, truth, **sw)
        if not args.no_adapt:
            adapted = clf.adapt(scans)
            got["adapt"] = score(s.name, adapted, scans, truth)
        table[s.name] = got
        base = got["causal"][0]
        print(f"{s.name} ({len(scans)} scans, ready model {models[s.name]}, "
              f"{time.perf_counter() - t0:.0f} s):")  # fmt: skip
        for label, (f, rec) in got.items():
            delta = "" if label == "causal" else f" ({f - base:+.1f})"
            rs = " / ".join(f"{c[:4]} {rec[c]:.0f}" for c in CLASSES if c in rec)
            print(f"  {label:18s} F-bar {f:5.1f}{delta:9s} recall {rs}", flush=True)
    if args.record is not None:
        rows = record_rows(table)
        load = os.getloadavg()[0]
        write_result_tables(args.record, [ResultTable(
            id="switches",
            title="Real logs, the ready model: fixed lag, whole-run smoothing, label-free "
            "alignment and adaptation (F-bar change against the causal filter)",
            command="python benchmarks/bench_switches.py --record " + str(args.record),
            measured=f"{time.strftime('%Y-%m-%d')}, placelab {__version__}, load {load:.1f}",
            columns=("row", *table.keys()),
            rows=tuple(rows),
            notes="The ready model of each log's layout (what `placelab classify LOG` picks; "
            + ", ".join(f"{n}: {m}" for n, m in models.items())
            + "), one model per log, every switch applied to it. causal: F-bar; other rows: "
            "the change against it; causal-recall: corridor / room / doorway recall of the "
            "causal filter. No switch reads the labels. intel is validation only."
            + (" " + args.notes if args.notes else ""),
        )])  # fmt: skip
        print(f"wrote {args.record}")


if __name__ == "__main__":
    main()
