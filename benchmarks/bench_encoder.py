"""dbmm-learned with and without the scan encoder on every labelled real log, per log.

Usage: python benchmarks/bench_encoder.py [--set NAME ...] [--path default|halves ...]
       [--models dbmm-learned,dbmm-learned-enc] [--scale F] [--record FILE]

Paths (both unless ``--path`` is given), as ``benchmarks/bench_real.py`` runs them:

* ``default``: ``simulate --sensor <the set's preset>`` once per sensor preset, then for each
  model ``train --model M`` (its defaults) on those scans, ``classify`` the real log and
  ``score`` it against its labels; the train seconds are printed (the fit time the encoder
  adds);
* ``halves``: the log's labelled scans cut at the median time of the labelled scans
  (``bench_real.py``'s cut), each model (``PlaceClassifier`` defaults) trained on one half
  scores the other, both ways, online (causal filter, no smoothing); the mean of the two.
  Also the per-scan members alone (no mixture, no filter): the encoder on the range profile
  (``enc``) and the calibrated SVM on the 50 features (``svm-bp``).

Prints F-bar and recall per log, path and model. ``--record FILE`` writes the table as a
result record (``placelab results``), one row per ``LOG:PATH:MODEL``. Parts measured by
separate runs (``--set`` / ``--path``, e.g. one sensor preset per process) are joined into
one record by ``--merge PART.json ... --record FILE`` (nothing is measured then).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_real import groups, run, simulate  # noqa: E402
from real_sets import RealSet, available_sets  # noqa: E402

CLASSES = ("corridor", "room", "doorway")
#: Per-scan members measured alone on the halves path (diagnostics, not presets).
ALONE = ("enc", "svm-bp")


#: Columns of the record; the row key is ``LOG:PATH:MODEL``.
COLUMNS = ("log:path:model", "F-bar", "recall corridor", "recall room", "recall doorway", "note")


def _row(log: str, path: str, model: str, m: dict, extra: str = "") -> tuple[str, ...]:
    from placelab.evaluation.results_page import fmt

    rec = {c: v["recall"] for c, v in m["per_class"].items()}
    return (f"{log}:{path}:{model}", fmt(m["f_bar"]), *(fmt(rec.get(c)) for c in CLASSES),
            extra)  # fmt: skip


def _line(cells: tuple[str, ...]) -> str:
    key, f, *rest = cells
    log, path, model = key.split(":")
    rec = " / ".join(rest[:3])
    return f"{log:10s} {path:8s} {model:18s} F-bar {f:>5s}  recall c/r/d {rec}  {rest[3]}"


def default_path(
    group: list[RealSet], models: list[str], scale: float | None, rows: list[tuple[str, ...]]
) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        simulate(group[0], False, d / "sim", scale)
        for model in models:
            t0 = time.perf_counter()
            run("train", str(d / "sim"), "-o", str(d / "m.skops"), "--no-validate",
                "--model", model)  # fmt: skip
            t_train = time.perf_counter() - t0
            for s in group:
                run("classify", str(s.log), "-m", str(d / "m.skops"), "-o", str(d / "p.csv"))
                rep = json.loads(run("score", str(d / "p.csv"), "--labels", str(s.labels),
                                     "--json"))  # fmt: skip
                cells = _row(s.name, "default", model, rep["entries"][0],
                             f"train {t_train:.0f} s")  # fmt: skip
                rows.append(cells)
                print(_line(cells), flush=True)


def _alone(name: str):
    """The estimator and feature configuration of a member measured alone."""
    from placelab.classifier import default_feature_config
    from placelab.features import PROFILE_BINS
    from placelab.models import ScanEncoderClassifier, SubsetClassifier

    config = default_feature_config("dbmm-learned-enc")
    if name == "enc":
        return SubsetClassifier(ScanEncoderClassifier(sectors=PROFILE_BINS, random_state=0),
                                "R"), config  # fmt: skip
    return name, None


def halves(s: RealSet, models: list[str], rows: list[tuple[str, ...]]) -> None:
    import numpy as np

    from placelab.classifier import PlaceClassifier
    from placelab.evaluation.score import score_scan_predictions
    from placelab.io import read_labels_for, read_scans
    from placelab.scan import UNLABELED

    scans = read_labels_for(read_scans(s.log), s.labels)
    lab = np.asarray(scans.labels) != UNLABELED
    t = np.asarray(scans.timestamps)
    cut = float(np.median(t[lab]))
    first, second = np.flatnonzero(t < cut), np.flatnonzero(t >= cut)
    if first.size == 0 or second.size == 0:  # one time stamp: the stored order
        mid = int(np.flatnonzero(lab)[lab.sum() // 2])
        first, second = np.arange(mid), np.arange(mid, len(scans))
    for name in [*models, *ALONE]:
        model, config = _alone(name) if name in ALONE else (name, None)
        f_bars, per_class, secs = [], {c: [] for c in CLASSES}, []
        for tr, te in ((first, second), (second, first)):
            part = scans.select(tr)
            if len(set(part.label_names.tolist()) - {""}) < 2:
                print(f"{s.name:10s} halves: a training half has one class; skipped")
                return
            t0 = time.perf_counter()
            clf = PlaceClassifier(model, feature_config=config, random_state=0).fit(part)
            secs.append(time.perf_counter() - t0)
            preds = clf.classify(scans.select(te))
            m = score_scan_predictions([("h", preds, None)]).entries[0].metrics.to_dict()
            f_bars.append(m["f_bar"])
            for c in CLASSES:
                r = m["per_class"].get(c, {}).get("recall")
                if r is not None:
                    per_class[c].append(r)
        mean = {
            "f_bar": float(np.mean(f_bars)),
            "per_class": {c: {"recall": float(np.mean(v)) if v else None}
                          for c, v in per_class.items()},
        }
        extra = f"both ways {f_bars[0]:.1f} / {f_bars[1]:.1f}; fit {np.mean(secs):.0f} s"
        cells = _row(s.name, "halves", name, mean, extra)
        rows.append(cells)
        print(_line(cells), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--set", action="append", default=[], help="a set of real_sets.py (repeatable)")
    ap.add_argument("--path", action="append", default=[], choices=["default", "halves"])
    ap.add_argument("--models", default="dbmm-learned,dbmm-learned-enc",
                    help="comma-separated presets to compare")  # fmt: skip
    ap.add_argument("--scale", type=float, default=None, help="simulate --scale (exploring)")
    ap.add_argument("--record", type=Path, default=None, help="write the table as a record")
    ap.add_argument("--merge", type=Path, nargs="+", default=[],
                    help="records of this script to join into --record (no measuring)")  # fmt: skip
    args = ap.parse_args()
    if args.merge:
        merge(args.merge, args.record)
        return
    import placelab

    models = [m.strip() for m in args.models.split(",") if m.strip()]
    paths = args.path or ["default", "halves"]
    sets = available_sets(args.set or None)
    print(f"placelab from {Path(placelab.__file__).parent}; sets: "
          f"{', '.join(s.name for s in sets) or '(none on disk)'}", flush=True)  # fmt: skip
    rows: list[tuple[str, ...]] = []
    if args.record is not None:  # rewritten after every row: a stopped run keeps its rows
        rows = RecordedRows(args, sets)
    if "default" in paths:
        for group in groups(sets, False):
            default_path(group, models, args.scale, rows)
    if "halves" in paths:
        for s in sets:
            halves(s, models, rows)
    if args.record is not None:
        print(f"wrote {args.record}")


class RecordedRows(list):
    """The rows measured so far, written to ``--record`` whenever one is added."""

    def __init__(self, args: argparse.Namespace, sets: list[RealSet]) -> None:
        super().__init__()
        scale = "" if args.scale is None else f" --scale {args.scale:g}"
        parts = "".join(f" --set {s.name}" for s in sets) if args.set else ""
        parts += "".join(f" --path {p}" for p in args.path)
        self.command = f"python benchmarks/bench_encoder.py{parts}{scale} --record {args.record}"
        self.path = args.record

    def append(self, row: tuple[str, ...]) -> None:
        from placelab import __version__
        from placelab.evaluation import ResultRow, ResultTable, write_result_tables

        super().append(row)
        write_result_tables(self.path, [ResultTable(
            id="encoder",
            title="The scan encoder as a member of dbmm-learned, per labelled real log",
            command=self.command,
            measured=f"{time.strftime('%Y-%m-%d')}, placelab {__version__}, "
            f"load {os.getloadavg()[0]:.1f}",
            columns=COLUMNS,
            rows=tuple(ResultRow(r[0], r[1:]) for r in self),
            notes=NOTES,
        )])  # fmt: skip


NOTES = (
    "`dbmm-learned-enc` = `dbmm-learned` plus the scan encoder (an MLP over the polar range "
    'profile, docs/models.md "Scan encoder"). Default: simulated training, the real log '
    "classified; the note gives the train seconds. Halves: mean of both directions (each in "
    "the note); `enc` and `svm-bp` are single members, per scan, no filter. intel is "
    "validation only (nothing was chosen by it)."
)


def merge(parts: list[Path], out: Path | None) -> None:
    """Join the rows of records of this script (separate runs) into one record ``out``."""
    from placelab.evaluation import ResultTable, read_result_tables, write_result_tables

    if out is None:
        raise SystemExit("--merge needs --record FILE (where the joined table goes)")
    tables = [t for p in parts for t in read_result_tables(p) if t.id == "encoder"]
    if len(tables) != len(parts):
        raise SystemExit(f"--merge: expected one 'encoder' table per file, got {len(tables)}")
    write_result_tables(out, [ResultTable(
        id="encoder", title=tables[0].title,
        command="; ".join(t.command.rsplit(" --record ", 1)[0] + " --record PART.json"
                          for t in tables)
        + f"; python benchmarks/bench_encoder.py --merge PART.json ... --record {out}",
        measured="; ".join(dict.fromkeys(t.measured for t in tables)),
        columns=COLUMNS, rows=tuple(r for t in tables for r in t.rows), notes=NOTES,
    )])  # fmt: skip
    print(f"wrote {out} ({sum(len(t.rows) for t in tables)} rows from {len(parts)} records)")


if __name__ == "__main__":
    main()
