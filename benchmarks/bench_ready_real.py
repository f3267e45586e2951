"""``placelab classify LOG`` without ``--model`` on every real log in ../shared: which ready
model it picks, how long it takes, what it predicts, and the score where a log has labels.

Usage: python benchmarks/bench_ready_real.py [--logs PATH ...] [--classes LIST]
       [--real-sets FILE] [--record FILE]

Runs, through placelab's own entry point, ``classify LOG -o TMP.csv`` (plus ``--classes LIST``
when given) for every log of ``radish-carmen-corrected/`` and ``flirtlib-robotlaser1-logs/``
(the Freiburg 079 logs included: classified unlabelled, never scored), prints per log the
model note classify wrote to stderr, the scans, the predicted class counts and the wall time,
and for the labelled real logs of ``benchmarks/real_sets.py`` the ``placelab score`` F-bar
against their labels (also with ``--classes corridor,room,doorway`` and with ``--classes
auto``). ``--real-sets`` reads the registry from another ``real_sets.py`` (e.g. one with
label files not merged here yet). ``--record FILE`` also writes the scores as a result table
(``placelab results``: the README and docs/results.md quote them from it). The no-model
figures of docs/sensors.md come from this script.
"""

from __future__ import annotations

import argparse
import importlib.util
import io
import json
import os
import sys
import tempfile
import time
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "benchmarks"))

from placelab import __version__  # noqa: E402
from placelab.cli.app import main as placelab  # noqa: E402
from placelab.evaluation import ResultRow, ResultTable, write_result_tables  # noqa: E402
from placelab.evaluation.results_page import fmt  # noqa: E402
from real_sets import RAW, available_sets  # noqa: E402

FOLDERS = ("radish-carmen-corrected", "flirtlib-robotlaser1-logs")
#: The class set of buildings without halls (the labelled logs' classes).
NO_HALL = "corridor,room,doorway"


def run(*args: str) -> tuple[str, str]:
    """One placelab command: (stdout, stderr); fails loudly on a non-zero exit."""
    o, e = io.StringIO(), io.StringIO()
    with redirect_stdout(o), redirect_stderr(e):
        code = placelab(list(args))
    if code != 0:
        raise SystemExit(f"placelab {' '.join(args)}: exit {code}\n{e.getvalue()}")
    return o.getvalue(), e.getvalue()


def logs() -> list[Path]:
    found: list[Path] = []
    for folder in FOLDERS:
        d = RAW / folder
        found += sorted(p for p in d.iterdir() if p.name.endswith((".log", ".log.gz")))
    return found


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--logs", nargs="+", type=Path, default=None, help="these logs only")
    ap.add_argument("--classes", default=None, help="classify --classes for every log")
    ap.add_argument("--real-sets", type=Path, default=None, help="another real_sets.py")
    ap.add_argument("--record", type=Path, default=None, help="write the scores as a result table")
    args = ap.parse_args()
    rows: list[ResultRow] = []
    sets = available_sets()
    if args.real_sets is not None:
        spec = importlib.util.spec_from_file_location("other_real_sets", args.real_sets)
        assert spec is not None and spec.loader is not None
        other = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = other  # its dataclasses look their module up
        spec.loader.exec_module(other)
        sets = other.available_sets()
    labelled = {s.log.resolve(): s for s in sets}
    extra = ["--classes", args.classes] if args.classes else []
    with tempfile.TemporaryDirectory() as tmp:
        for log in args.logs or logs():
            pred = Path(tmp) / "pred.csv"
            t0 = time.perf_counter()
            out, err = run("classify", str(log), "-o", str(pred), *extra)
            seconds = time.perf_counter() - t0
            note = next((ln for ln in err.splitlines() if "ready model" in ln), "")
            model = note.split("ready model ")[1].split(" ")[0] if note else "?"
            resampled = "resampled" in note
            summary = out.strip().splitlines()[0].split(": ", 1)[1]
            line = (
                f"{log.parent.name}/{log.name}: model {model}"
                f"{' (resampled)' if resampled else ''}; {summary}; {seconds:.1f} s"
            )
            s = labelled.get(log.resolve())
            if s is not None:
                scores = []
                ways = (([], ""), (["--classes", NO_HALL], ":no-hall"),
                        (["--classes", "auto"], ":auto"))  # fmt: skip
                for classes, tag in ways:
                    if classes and args.classes:
                        continue
                    run("classify", str(log), "-o", str(pred), *extra, *classes)
                    rep = json.loads(
                        run("score", str(pred), "--labels", str(s.labels), "--json")[0]
                    )
                    entry = rep["entries"][0]
                    f = entry["f_bar"]
                    scores.append(f"F-bar {f:.1f}" + (f" ({' '.join(classes)})" if classes else ""))
                    recall = {c: m["recall"] for c, m in entry["per_class"].items()}
                    rows.append(ResultRow(
                        f"{s.name}{tag}",
                        (model, fmt(f), *(fmt(recall.get(c)) for c in ("corridor", "room",
                                                                       "doorway"))),
                    ))  # fmt: skip
                line += "; labelled " + s.name + ": " + ", ".join(scores)
            print(line, flush=True)
    if args.record is not None:
        load = os.getloadavg()[0]
        write_result_tables(args.record, [ResultTable(
            id="ready", title="Real logs, no training: placelab classify LOG with the ready model",
            command="python benchmarks/bench_ready_real.py --record docs/results/01-ready.json",
            measured=f"{time.strftime('%Y-%m-%d')}, placelab {__version__}, load {load:.1f}",
            columns=("log", "model", "F-bar", "recall corridor", "recall room",
                     "recall doorway"),
            rows=tuple(rows),
            notes="Rows `LOG:no-hall` add `--classes corridor,room,doorway` (these buildings "
            "have no hall class in their labels); rows `LOG:auto` add `--classes auto` (the "
            "hall left out when fewer than 2 % of the log's scans see 3.5 m clear ahead; "
            "docs/sensors.md). The labels: benchmarks/real-labels/README.md.",
        )])  # fmt: skip
        print(f"wrote {args.record}")


if __name__ == "__main__":
    main()
