"""The zero-label own-building path on every labelled real log, through placelab's entry point.

Usage: python benchmarks/bench_zero_label.py [--set NAME ...] [--keep DIR] [--scale S] [--near]
       [--sim-arg=--OPT=VALUE ...] [--skip-sim] [--fused] [--fused-library] [--skip-trained]
       [--src DIR] [--json-out FILE] [--before FILE] [--record FILE]

For each labelled real log of ``benchmarks/real_sets.py`` (all that are on disk, or the
``--set`` ones), in a temporary folder (``--keep DIR`` keeps the files):

1. ``placelab mapbuild LOG -o map/``: an occupancy map from the log's own scans and poses;
2. ``placelab segment map/map.yaml -o seg/labels.png --plot seg/segmentation.png``: rooms,
   corridors and doorways of that map, with no labels;
3. (a) **map lookup**: ``placelab label LOG --map map/map.yaml --labels seg/labels.png
   --values 77=room,115=corridor,179=doorway -o lookup.csv`` labels each scan by its pose in
   its own segmented map; scored against the log's hand labels;
   (b) **zero-label simulation**: ``placelab simulate --map map/map.yaml --labels
   seg/labels.png --values 77=room,115=corridor,179=doorway --sensor SENSOR -o sim/`` (the
   sensor options that ``placelab info LOG`` suggests for the log's beam layout; with
   ``--near``, also ``--near LOG``: the runs' waypoints near the log's own path),
   ``placelab train sim/ -o model.skops``, ``placelab classify LOG -m model.skops -o
   pred.csv`` and ``placelab score pred.csv --labels LABELS --json``;
   (c) with ``--fused``, **the fused model** (:class:`placelab.mapping.LookupFusedClassifier`):
   dbmm-learned's members plus the map lookup as a member, fitted on the simulated scans of
   (b) with a training lookup from the segmented map whose regions are relabelled at a rate of
   ``DEFAULT_REGION_ERROR`` (the lookup would be perfect on them otherwise), and applied to
   the log with its plain lookup of (a), through the CLI: ``placelab train sim/ --map
   map/map.yaml --map-labels seg/labels.png --values ... -o fused.skops``, ``placelab
   classify LOG -m fused.skops -o fused-pred.csv``, ``placelab score``.
   ``--fused-library`` also runs (c) through the library as before the CLI had it
   (:class:`~placelab.mapping.LookupFusedClassifier` on the same files) and prints the share
   of scans the two label alike; ``--skip-trained`` skips (b)'s train and classify (its
   simulated scans are still made, for (c)).

``--src DIR`` runs another checkout's placelab (``/work/main/src``-like: a before figure),
``--json-out`` keeps the results, ``--record FILE`` writes them as a result table with the
lookup F-bar of ``--before FILE`` (a ``--json-out``) beside this run's.

``--variant NAME FILE [FILE ...]`` (repeatable; runs nothing) compares ``--json-out`` files of
several runs, one file per ``simulate --seed``: per log and variant the simulated path's F-bar
mean over the files, its spread (max - min) and the mean recall per class, and the last
variant minus the first; ``--seed-record FILE`` writes that table.

Prints per log and path F-bar, accuracy and per-class recall (percent), the scans scored and
the seconds each step took. The lookup is scored like ``placelab score`` scores predictions:
scans whose true label is unknown are left out (counted), a scan the lookup leaves unlabelled
(its pose off the segmented free space) counts as an error, classes absent from the truth do
not enter F-bar.

No label of any log is used before scoring, and no parameter of segment, simulate or train is
chosen here: every command runs with its defaults.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
import tempfile
import time
from contextlib import redirect_stdout
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
# --src DIR: run another checkout's placelab (a before figure), read before the imports
_SRC = sys.argv[sys.argv.index("--src") + 1] if "--src" in sys.argv[:-1] else str(REPO / "src")
sys.path.insert(0, _SRC)
sys.path.insert(0, str(REPO / "benchmarks"))

from placelab.cli.app import main as placelab  # noqa: E402
from placelab.evaluation import classification_metrics  # noqa: E402
from placelab.io import UNLABELED_NAMES, read_label_rows  # noqa: E402
from real_sets import REAL_SETS, RealSet, available_sets  # noqa: E402

VALUES = "77=room,115=corridor,179=doorway"


class StepFailed(Exception):
    """A placelab command exited non-zero (its message went to stderr)."""


def run(*args: str) -> tuple[str, float]:
    """One placelab command: its stdout and seconds (fails loudly on a non-zero exit)."""
    buf = io.StringIO()
    t0 = time.perf_counter()
    with redirect_stdout(buf):
        code = placelab(list(args))
    if code != 0:
        raise StepFailed(f"placelab {args[0]}: exit {code}")
    return buf.getvalue(), time.perf_counter() - t0


def sensor_flags(log: str) -> list[str]:
    """The simulate options of the log's beam layout, as ``placelab info`` suggests them
    (``--sensor PRESET``, or the layout flags where no preset matches)."""
    text, _ = run("info", log)
    line = next((ln for ln in text.splitlines() if ln.strip().startswith("simulate:")), None)
    if line is None:
        raise StepFailed(f"placelab info {log}: no simulate suggestion")
    words = line.split("placelab simulate", 1)[1].split("(")[0].split()
    flags: list[str] = []
    it = iter(words)
    for w in it:
        if w in ("--building", "-o", "--out"):
            next(it, None)  # the suggestion's building and folder are not this path's
        else:
            flags.append(w)
    return flags


def score_lookup(lookup: Path, truth: Path) -> dict[str, object]:
    """F-bar, accuracy and per-class recall (percent) of per-scan lookup labels against the
    true labels, matched by scan index."""
    found, true = read_label_rows(lookup), read_label_rows(truth)
    if found.index is None or true.index is None:
        raise SystemExit(f"{lookup} / {truth}: both need a scan_index column")
    by_index = dict(zip(found.index.tolist(), found.labels, strict=True))
    unknown = {n.lower() for n in UNLABELED_NAMES} | {""}
    t_names = [t for t in true.labels]
    classes = sorted({t for t in t_names if t.lower() not in unknown})
    names = (*classes, "(unlabelled)")
    y_true, y_pred, left_out = [], [], 0
    for idx, t in zip(true.index.tolist(), t_names, strict=True):
        if t.lower() in unknown:
            left_out += 1
            continue
        f = by_index.get(idx, "")
        y_true.append(classes.index(t))
        y_pred.append(names.index(f) if f in classes else len(classes))
    m = classification_metrics(np.array(y_true), np.array(y_pred), names)
    return {
        "f_bar": m.f_bar,
        "accuracy": m.accuracy,
        "recall": {c: m.per_class[c].recall for c in classes if c in m.per_class},
        "n": m.n,
        "left_out": left_out,
        "unlabelled": int(sum(p == len(classes) for p in y_pred)),
    }


def one_set(
    rs: RealSet,
    d: Path,
    out: dict[str, Any],
    *,
    scale: float | None,
    sim: bool,
    sim_args: tuple[str, ...] = (),
    fused: bool = False,
    fused_library: bool = False,
    trained: bool = True,
    near: bool = False,
) -> None:
    """Both paths on one log; results go into ``out`` as they come (a failing step keeps
    what was measured before it)."""
    log = str(rs.log)
    _, out["mapbuild_s"] = run("mapbuild", log, "-o", str(d / "map"))
    map_yaml = d / "map" / "map.yaml"
    text, out["segment_s"] = run(
        "segment", str(map_yaml), "-o", str(d / "seg/labels.png"),
        "--plot", str(d / "seg/segmentation.png"),
    )  # fmt: skip
    out["segment"] = text.splitlines()[0].split(": ", 1)[1]
    _, out["label_s"] = run(
        "label", log, "--map", str(map_yaml), "--labels", str(d / "seg/labels.png"),
        "--values", VALUES, "-o", str(d / "lookup.csv"),
    )  # fmt: skip
    out["lookup"] = score_lookup(d / "lookup.csv", rs.labels)
    if not sim:
        return
    extra = [*(["--scale", str(scale)] if scale is not None else []), *sim_args]
    if near:  # the map is built from this log, so its poses are in the map's frame
        extra += ["--near", log]
    _, out["simulate_s"] = run(
        "simulate", "--map", str(map_yaml), "--labels", str(d / "seg/labels.png"),
        "--values", VALUES, *sensor_flags(log), "-o", str(d / "sim"), *extra,
    )  # fmt: skip
    if not trained:
        run_fused(rs, d, out, map_yaml, fused=fused, fused_library=fused_library)
        return
    _, out["train_s"] = run("train", str(d / "sim"), "-o", str(d / "model.skops"), "--no-validate")
    _, out["classify_s"] = run("classify", log, "-m", str(d / "model.skops"), "-o",
                               str(d / "pred.csv"))  # fmt: skip
    text, _ = run("score", str(d / "pred.csv"), "--labels", str(rs.labels), "--json")
    out["sim"] = _score_entry(json.loads(text)["entries"][0])
    run_fused(rs, d, out, map_yaml, fused=fused, fused_library=fused_library)


def run_fused(
    rs: RealSet, d: Path, out: dict[str, Any], map_yaml: Path, *, fused: bool,
    fused_library: bool,
) -> None:  # fmt: skip
    """(c) the fused model through the CLI (``fused``) and/or the library (``fused_library``)
    on the simulated scans of ``d/sim``."""
    log = str(rs.log)
    if fused:
        _, out["fused_train_s"] = run(
            "train", str(d / "sim"), "--map", str(map_yaml), "--map-labels",
            str(d / "seg/labels.png"), "--values", VALUES, "-o", str(d / "fused.skops"),
            "--no-validate",
        )  # fmt: skip
        text, out["fused_classify_s"] = run(
            "classify", log, "-m", str(d / "fused.skops"), "-o", str(d / "fused-pred.csv")
        )
        out["fused_lookup"] = next(ln for ln in text.splitlines() if ln.startswith("map lookup"))
        text, _ = run("score", str(d / "fused-pred.csv"), "--labels", str(rs.labels), "--json")
        out["fused"] = _score_entry(json.loads(text)["entries"][0])
        from placelab.mapping import FusedModel

        out["fused"]["weights"] = FusedModel.load(d / "fused.skops").classifier.weights_.weights
    if fused_library:
        from placelab.exceptions import PlacelabError

        t0 = time.perf_counter()
        try:
            fused_path(log, d, map_yaml)
        except PlacelabError as exc:  # reported in the table like a failed command
            raise StepFailed(f"fused (library): {exc}") from exc
        out["fused_lib_s"] = time.perf_counter() - t0
        scored = score_lookup(d / "fused.csv", rs.labels)
        scored["weights"] = json.loads((d / "fused.json").read_text())["weights"]
        out["fused_lib"] = scored
        if fused:  # the same decisions? scan by scan, the CLI's against the library's
            a, b = _labels_by_index(d / "fused-pred.csv"), _labels_by_index(d / "fused.csv")
            out["fused_agree"] = float(np.mean([a.get(i) == lab for i, lab in b.items()]))


def _labels_by_index(path: Path) -> dict[str, str]:
    """``label`` by ``scan_index`` of a predictions or labels CSV."""
    import csv

    with path.open(newline="") as fh:
        return {row["scan_index"]: row["label"] for row in csv.DictReader(fh)}


def _score_entry(e: dict[str, Any]) -> dict[str, Any]:
    """The figures of one ``placelab score --json`` entry this benchmark prints."""
    return {
        "f_bar": e["f_bar"],
        "accuracy": e["accuracy"],
        "recall": {c: v["recall"] for c, v in e["per_class"].items() if v["recall"] is not None},
        "n": e["n"],
        "left_out": e["n_excluded"],
    }


def fused_path(log: str, d: Path, map_yaml: Path) -> None:
    """(c) the fused model: the simulated scans of (b) with a training lookup from the
    segmented map with whole regions relabelled (``flip_regions``), the learned DBMM's
    members plus the map-lookup member fitted on them, then applied to the log with its
    plain lookup; writes ``fused.csv`` and the learned weights to ``fused.json``."""
    from placelab.io import read_label_map, read_occupancy_map, read_scans, write_label_csv
    from placelab.mapping import (
        DEFAULT_REGION_ERROR,
        LookupFusedClassifier,
        flip_regions,
        label_poses,
    )
    from placelab.scan import ScanSet

    occ = read_occupancy_map(map_yaml)
    values = {int(v): c for v, c in (kv.split("=") for kv in VALUES.split(","))}
    seg = read_label_map(d / "seg/labels.png", values, like=occ, unknown="unlabeled")
    sets = [read_scans(p) for p in sorted((d / "sim").glob("*.npz"))]
    sim = sets[0] if len(sets) == 1 else ScanSet.concat(sets)
    assert sim.poses is not None
    train_lookup = label_poses(flip_regions(seg, DEFAULT_REGION_ERROR, seed=0), sim.poses[:, :2])
    model = LookupFusedClassifier(random_state=0).fit(sim, train_lookup)
    real = read_scans(log)
    assert real.poses is not None
    pred = model.predict(real, label_poses(seg, real.poses[:, :2]))
    write_label_csv(real.with_labels(pred, class_names=sorted(set(pred.tolist()))), d / "fused.csv")
    (d / "fused.json").write_text(json.dumps({"weights": model.weights_.weights}))


def _row(name: str, path: str, s: dict[str, object], classes: list[str]) -> str:
    rec = s["recall"]
    assert isinstance(rec, dict)
    cells = " ".join(f"{rec[c]:9.1f}" if c in rec else f"{'-':>9}" for c in classes)
    return f"{name:14} {path:10} | {s['f_bar']:6.1f} {s['accuracy']:6.1f} | {cells} | {s['n']:6d}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--set", action="append", choices=sorted(REAL_SETS), default=None)
    ap.add_argument("--keep", type=Path, default=None, help="keep the files in this folder")
    ap.add_argument("--scale", type=float, default=None, help="simulate --scale (default: its own)")
    ap.add_argument("--sim-arg", action="append", default=[], metavar="--OPT=VALUE",
                    help="one more simulate option (repeatable), e.g. --sim-arg=--without=clutter")
    ap.add_argument("--skip-sim", action="store_true", help="the map lookup (a) only")
    ap.add_argument("--near", action="store_true",
                    help="simulate --near LOG: the runs' waypoints within --near-m (give it "
                    "with --sim-arg) of the log's own poses, in whose frame its map is "
                    "built")  # fmt: skip
    ap.add_argument(
        "--fused",
        action="store_true",
        help="also the fused model (c), through the CLI (train --map, classify)",
    )
    ap.add_argument(
        "--fused-library",
        action="store_true",
        help="also the fused model (c) through the library, as before the CLI had "
        "it: both figures and the share of scans they label alike",
    )
    ap.add_argument(
        "--skip-trained",
        action="store_true",
        help="skip (b)'s train / classify (its simulate still runs for (c))",
    )
    ap.add_argument("--src", type=Path, default=None, help="placelab source tree to run")
    ap.add_argument("--json-out", type=Path, default=None, help="write the results as JSON")
    ap.add_argument(
        "--before",
        type=Path,
        default=None,
        help="a --json-out of an earlier run: its lookup F-bar beside this one's",
    )
    ap.add_argument("--record", type=Path, default=None, help="write a result table (JSON)")
    ap.add_argument(
        "--results",
        type=Path,
        default=None,
        help="a --json-out of an earlier run: print and record it, run nothing",
    )
    ap.add_argument("--variant", nargs="+", action="append", default=[],
                    metavar=("NAME", "FILE"),
                    help="compare --json-out files (one per seed) by variant; runs nothing")
    ap.add_argument("--seed-record", type=Path, default=None,
                    help="with --variant: write the comparison as a result table (JSON)")
    ap.add_argument("--seed-notes", default="", help="with --seed-record: the table's notes")
    args = ap.parse_args()
    if args.variant:
        compare_variants(args)
        return
    sets = [] if args.results else available_sets(args.set)
    if not sets and not args.results:
        raise SystemExit("no labelled real log on disk (see benchmarks/real_sets.py)")
    results: dict[str, dict[str, object]] = (
        json.loads(args.results.read_text()) if args.results else {}
    )
    for rs in sets:
        with tempfile.TemporaryDirectory() as tmp:
            d = args.keep / rs.name if args.keep else Path(tmp)
            d.mkdir(parents=True, exist_ok=True)
            print(f"{rs.name}: {rs.log.name} ...", file=sys.stderr, flush=True)
            results[rs.name] = {}
            try:
                one_set(
                    rs, d, results[rs.name], scale=args.scale, sim=not args.skip_sim,
                    sim_args=tuple(args.sim_arg), fused=args.fused,
                    fused_library=args.fused_library, trained=not args.skip_trained,
                    near=args.near,
                )  # fmt: skip
            except StepFailed as exc:  # reported in the table, the other logs still run
                results[rs.name]["failed"] = str(exc)
    classes = ["corridor", "room", "doorway"]
    for r in results.values():
        for key in ("lookup", "sim", "fused", "fused_lib"):
            s = r.get(key)
            if isinstance(s, dict):
                classes += [c for c in s["recall"] if c not in classes]
    print("zero-label path per log: F-bar, accuracy and recall per class (percent)")
    head = " ".join(f"{c:>9}" for c in classes)
    print(f"{'log':14} {'path':10} | {'F-bar':>6} {'acc':>6} | {head} | {'scored':>6}")
    for name, r in results.items():
        for key, path in (("lookup", "map lookup"), ("sim", "simulated"), ("fused", "fused"),
                          ("fused_lib", "fused lib")):  # fmt: skip
            s = r.get(key)
            if isinstance(s, dict):
                print(_row(name, path, s, classes))
        if "failed" in r:
            print(f"{name:14} {'-':10} | failed: {r['failed']} (message above, on stderr)")
    print()
    for name, r in results.items():
        if "lookup" not in r:
            continue
        lk = r["lookup"]
        assert isinstance(lk, dict)
        steps = ", ".join(f"{k[:-2]} {v:.0f} s" for k, v in r.items() if k.endswith("_s"))
        fz = r.get("fused")
        if isinstance(fz, dict):
            w = ", ".join(f"{k} {v:.2f}" for k, v in fz["weights"].items())
            steps += f"; fused member weights: {w}"
        if "fused_lookup" in r:
            steps += f"; fused classify: {r['fused_lookup']}"
        if "fused_agree" in r:
            steps += f"; fused CLI and library label {100 * r['fused_agree']:.1f} % of scans alike"
        print(f"{name}: segmentation {r['segment']}; lookup left {lk['unlabelled']} scans "
              f"unlabelled, {lk['left_out']} without a true label left out; {steps}")  # fmt: skip
    if args.json_out is not None:
        args.json_out.write_text(json.dumps(results, indent=1))
    if args.record is not None:
        before = json.loads(args.before.read_text()) if args.before else {}
        write_record(args.record, results, before, " ".join(sys.argv[1:]))
        print(f"wrote {args.record}")


RECALL_CLASSES = ("corridor", "room", "doorway")


def seed_rows(
    variants: dict[str, list[dict[str, Any]]], key: str = "sim"
) -> list[tuple[str, list[str]]]:
    """Per log, for each variant (name -> ``--json-out`` results, one per seed) the ``key``
    path's F-bar mean, its spread ``max - min (n=...)`` and the mean recall corridor / room /
    doorway ("-" where no run of the variant scored it), then the last variant's mean minus
    the first's. Logs in the order they first occur."""
    logs: list[str] = []
    for runs in variants.values():
        for res in runs:
            logs += [n for n in res if n not in logs]

    def scores(runs: list[dict[str, Any]], log: str) -> list[dict[str, Any]]:
        return [r[log][key] for r in runs if isinstance(r.get(log, {}).get(key), dict)]

    rows = []
    for log in logs:
        cells: list[str] = []
        means: list[float | None] = []
        for runs in variants.values():
            got = scores(runs, log)
            if not got:
                cells += ["-", "-", "-"]
                means.append(None)
                continue
            f = [float(g["f_bar"]) for g in got]
            means.append(float(np.mean(f)))
            rec = [
                f"{np.mean([g['recall'][c] for g in got]):.0f}"
                if all(c in g["recall"] for g in got) else "-"
                for c in RECALL_CLASSES
            ]  # fmt: skip
            cells += [f"{means[-1]:.1f}", f"{max(f) - min(f):.1f} (n={len(f)})", " / ".join(rec)]
        first, last = means[0], means[-1]
        diff = "-" if first is None or last is None else f"{last - first:+.1f}"
        rows.append((log, [*cells, diff]))
    return rows


def compare_variants(args: argparse.Namespace) -> None:
    """``--variant``: print (and with ``--seed-record`` write) :func:`seed_rows`."""
    if any(len(v) < 2 for v in args.variant):
        raise SystemExit("--variant NAME FILE [FILE ...]: each variant needs a file")
    variants = {v[0]: [json.loads(Path(f).read_text()) for f in v[1:]] for v in args.variant}
    names = list(variants)
    cols = [f"{n}: {c}" for n in names for c in ("F-bar", "seed spread",
                                                  "recall corridor / room / doorway")]
    cols.append(f"{names[-1]} - {names[0]}")
    rows = seed_rows(variants)
    print("zero-label path, simulated: F-bar mean over the runs given (seed spread)")
    print(" | ".join(["log", *cols]))
    for log, cells in rows:
        print(" | ".join([log, *cells]))
    if args.seed_record is not None:
        import subprocess

        from placelab.evaluation import ResultRow, ResultTable, write_result_tables

        commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True).stdout.strip()  # fmt: skip
        files = " ".join(f"--variant {v[0]!r} " + " ".join(v[1:]) for v in args.variant)
        write_result_tables(args.seed_record, [ResultTable(
            id=args.seed_record.stem.split("-", 1)[-1],
            title="Real logs, zero-label path: the simulated model over simulation seeds",
            command="python benchmarks/bench_zero_label.py --sim-arg=--seed=N --json-out RUN.json "
            f"(one run per seed and variant); python benchmarks/bench_zero_label.py {files} "
            f"--seed-record {args.seed_record}",
            measured=f"{time.strftime('%Y-%m-%d')}, branch commit {commit}",
            columns=("log", *cols), rows=tuple(ResultRow(k, tuple(c)) for k, c in rows),
            notes=args.seed_notes,
        )])  # fmt: skip
        print(f"wrote {args.seed_record}")


def write_record(
    path: Path, results: dict[str, dict[str, object]], before: dict[str, Any], argv: str
) -> None:
    """The results as a ``placelab results`` table: per log the three paths' F-bar (the
    lookup's and the simulated path's from ``--before`` beside them), their recall per class,
    and the lookup member's learned weight."""
    import os
    import subprocess

    from placelab.evaluation import ResultRow, ResultTable, write_result_tables

    def fbar(r: dict[str, object], key: str) -> str:
        s = r.get(key)
        return f"{s['f_bar']:.1f}" if isinstance(s, dict) else "-"

    def recall(r: dict[str, object], key: str) -> str:
        s = r.get(key)
        if not isinstance(s, dict):
            return "-"
        rec = s["recall"]
        return " / ".join(f"{rec[c]:.1f}" if c in rec else "-"
                          for c in ("corridor", "room", "doorway"))  # fmt: skip

    rows = []
    for name, r in results.items():
        old = before.get(name, {})
        fz = r.get("fused")
        weight = f"{fz['weights']['map']:.2f}" if isinstance(fz, dict) else "-"
        rows.append(ResultRow(name, (
            fbar(r, "lookup"), fbar(old, "lookup") if old else "-", recall(r, "lookup"),
            fbar(r, "sim"), fbar(old, "sim") if old else "-", recall(r, "sim"),
            fbar(r, "fused"), recall(r, "fused"), weight,
        )))  # fmt: skip
    commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()  # fmt: skip
    write_result_tables(path, [ResultTable(
        id="zero-label",
        title="Real logs, no label drawn: the log's own built and segmented map",
        command=f"python benchmarks/bench_zero_label.py {argv}",
        measured=f"{time.strftime('%Y-%m-%d')}, branch commit {commit}, "
        f"load {os.getloadavg()[0]:.0f}",
        columns=("log", "lookup F-bar", "lookup F-bar before",
                 "lookup recall corridor / room / doorway", "simulated F-bar",
                 "simulated F-bar before", "simulated recall corridor / room / doorway",
                 "fused F-bar", "fused recall corridor / room / doorway",
                 "fused: lookup weight"),
        rows=tuple(rows),
        notes="Lookup: `mapbuild` -> `segment` -> `label` (each scan takes the segmented "
        "map's class at its pose). Before: the `--before` run, the same chain on main at "
        "2e3124d (`--src`), whose `simulate --map` put the simulator's clutter into every map "
        "and, on the FR101 log's built map, started its runs in a pocket of 0.34 m^2 (78 scans a "
        "run, all corridor, so `train` refused them: no simulated or fused figure); now a map "
        "built from a log is furnished (no clutter on top) and runs drive the main drivable "
        "area, docs/simulator.md 'Map runs' (the lookup does not simulate: the same figures). "
        "Simulated: the same map -> `simulate --map` (8 tours a run) -> `train` -> `classify`. "
        "Fused: dbmm-learned's members plus the lookup as a member "
        "(`train --map` -> `classify -m FUSED.skops`), trained on the same simulated scans "
        "with a lookup whose regions are relabelled at a rate of 0.3, applied with the plain "
        "lookup. One simulation seed (0); seeds 0-2 in table `furnished-zero-label`. The "
        "segmentation's parameters were chosen on fr101, csail, mit-cscail and aces; intel and "
        "intel-lab are Intel-building labels: validation only. The record is re-made from "
        "the run's --json-out with --results.",
    )])  # fmt: skip


if __name__ == "__main__":
    main()
