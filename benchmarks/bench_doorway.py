"""Doorways on the labelled real logs: real door passes against simulated ones, and the
per-class recall of the README default path (and the time halves) before and after.

Usage: python benchmarks/bench_doorway.py --measure [--set NAME ...] [--scale F]
       python benchmarks/bench_doorway.py --probe [--set NAME ...]
       python benchmarks/bench_doorway.py --json OUT [--src DIR] [--path default|halves ...]
                                          [--set NAME ...]
       python benchmarks/bench_doorway.py --record FILE --before B.json --after A.json
                                          [--after H.json ...]

``--measure`` prints two lengths of every door pass (a run of consecutive scans labelled
doorway) of the development logs that have doorways (intel-lab, mit-cscail, csail; never the
validation log ``intel``) and of a fresh ``simulate --sensor intel`` of the source measured:

* the narrowest passage width of the pass (the minimum over its scans of the clearance cue
  ``C1_width_here``, lateral free space on both sides within 0.5 m of the robot, m);
* the jamb depth: at doorway scans whose passage is narrow (``C1 < 1.3 m``), how far each side
  wall runs along the heading, contiguous (gaps < 0.15 m) in a 0.2 m band around the side's
  clearance, starting within 0.5 m of the robot (m).

``--probe`` trains scikit-learn's gradient boosting (the trees member's settings) on a fresh
``simulate --sensor intel`` with candidate inputs (the 50 features and the cues; + the jamb
depth of both sides; + the width at the robot 0.5 m and 1 m of travel back and its minimum over
the last metre, causal) and scores it per scan on the intel-preset development logs.

``--json OUT`` measures the README default path (``bench_real.py``'s: ``simulate --sensor``,
``train``, ``classify``, ``score``; one simulation and one model per sensor preset) and the
time halves (dbmm-learned, the library defaults, both ways) of the sets, with the placelab of
``--src``, and writes the ``score --json`` metrics. ``--record`` turns a before and an after
file into the result table ``doorway`` (``docs/results/12-doorway.json``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from real_sets import RealSet, available_sets  # noqa: E402

#: Development logs with labelled doorways (the validation log ``intel`` is never measured).
DOORWAY_DEV_SETS = ("intel-lab", "mit-cscail", "csail")
CLASSES = ("corridor", "doorway", "room")


def _passes(labels) -> list[tuple[int, int]]:  # type: ignore[no-untyped-def]
    """(start, stop) of every run of consecutive doorway scans."""
    out, i, n = [], 0, len(labels)
    while i < n:
        if labels[i] == "doorway":
            j = i
            while j < n and labels[j] == "doorway":
                j += 1
            out.append((i, j))
            i = j
        else:
            i += 1
    return out


def _jamb_depth(x, y):  # type: ignore[no-untyped-def]
    """How far one side wall (end points ``x`` ahead, ``y`` >= 0 to the side, m) runs along
    the heading from the robot, or None."""
    import numpy as np

    near = np.abs(x) <= 0.5
    if not near.any():
        return None
    xs = np.sort(x[np.abs(y - y[near].min()) < 0.1])
    xs = xs[xs > -0.6]
    if xs.size == 0 or xs[0] > 0.5:
        return None
    end = xs[0]
    for v in xs[1:]:
        if v - end > 0.15:
            break
        end = v
    return float(end - max(xs[0], -0.5))


def door_lengths(scans) -> tuple[list[float], list[float]]:  # type: ignore[no-untyped-def]
    """Narrowest width per door pass and jamb depths (m) of a labelled ScanSet."""
    import numpy as np

    from placelab.features import compute_cues

    labels = np.asarray(scans.label_names)
    angles = np.asarray(scans.layout.angles)
    cues = compute_cues(scans.ranges, angles, scans.range_min, scans.range_max)
    widths = [float(cues[a:b, 0].min()) for a, b in _passes(labels)]
    depths: list[float] = []
    for i in np.flatnonzero((labels == "doorway") & (cues[:, 0] < 1.3)):
        r = np.asarray(scans.ranges[i], dtype=float)
        ok = (r > scans.range_min) & (r < scans.range_max) & (r < 5.0)
        x, y = r[ok] * np.cos(angles[ok]), r[ok] * np.sin(angles[ok])
        for side in (y > 0, y < 0):
            d = _jamb_depth(x[side], np.abs(y[side]))
            if d is not None:
                depths.append(d)
    return widths, depths


def measure(sets: list[RealSet], scale: float | None) -> None:
    import numpy as np

    from bench_real import run
    from placelab.cli._inputs import expand_inputs, load_inputs
    from placelab.io import read_labels_for, read_scans

    def show(name: str, widths: list[float], depths: list[float]) -> None:
        w = np.percentile(widths, [10, 25, 50, 75, 90]) if widths else []
        d = np.percentile(depths, [25, 50, 75]) if depths else []
        ws, ds = " / ".join(f"{v:.2f}" for v in w), " / ".join(f"{v:.2f}" for v in d)
        print(f"{name:16s} {len(widths):4d} passes, narrowest width p10/25/50/75/90 {ws} m; "
              f"jamb depth p25/50/75 {ds} m ({len(depths)} sides)", flush=True)  # fmt: skip

    for s in sets:
        if s.name not in DOORWAY_DEV_SETS:
            print(f"{s.name:16s} skipped: not a development log with doorways")
            continue
        show(s.name, *door_lengths(read_labels_for(read_scans(s.log), s.labels)))
    with tempfile.TemporaryDirectory() as tmp:
        args = ["simulate", "--sensor", "intel", "-o", tmp]
        run(*args, *(["--scale", str(scale)] if scale else []))
        show("simulated intel", *door_lengths(load_inputs(expand_inputs([Path(tmp)]), quiet=True)))


def _travelled(width, steps):  # type: ignore[no-untyped-def]
    """Causal travelled-distance columns of the width at the robot (M,): its value 0.5 m and
    1 m of travel back in the run, and its minimum over the last metre (M, 3)."""
    import numpy as np

    out = np.empty((len(width), 3))
    cum = np.cumsum(np.nan_to_num(steps, nan=0.0))
    start = 0
    for t in range(len(width)):
        if np.isnan(steps[t]):  # a run's first scan
            start = t
        for k, dist in enumerate((0.5, 1.0)):
            j = t
            while j > start and cum[t] - cum[j] < dist:
                j -= 1
            out[t, k] = width[j]
        j = t
        while j > start and cum[t] - cum[j - 1] <= 1.0:
            j -= 1
        out[t, 2] = width[j : t + 1].min()
    return out


def probe(sets: list[RealSet]) -> None:
    """Per-scan probes of candidate doorway inputs: scikit-learn's gradient boosting with the
    trees member's settings, trained on ``simulate --sensor intel`` (no hall), scored per scan
    (no temporal model) on the development logs of the intel preset."""
    import numpy as np
    from sklearn.ensemble import HistGradientBoostingClassifier

    from bench_real import run
    from placelab.cli._inputs import expand_inputs, load_inputs
    from placelab.features import FeatureConfig, extract_features
    from placelab.io import read_labels_for, read_scans

    cfg = FeatureConfig(range_cap=5.0, cues=True)

    def inputs(scans):  # type: ignore[no-untyped-def]
        x = extract_features(scans, cfg)
        angles = np.asarray(scans.layout.angles)
        jamb = np.full((len(scans), 2), 5.0)
        for i in range(len(scans)):
            r = np.asarray(scans.ranges[i], dtype=float)
            ok = (r > scans.range_min) & (r < scans.range_max) & (r < 5.0)
            px, py = r[ok] * np.cos(angles[ok]), r[ok] * np.sin(angles[ok])
            d = [_jamb_depth(px[side], np.abs(py[side])) for side in (py > 0, py < 0)]
            d = [5.0 if v is None else v for v in d]
            jamb[i] = min(d), max(d)
        back = _travelled(x[:, 50], scans.steps())
        return {"50 + cues": x, "+ jamb depth": np.hstack([x, jamb]),
                "+ travelled width": np.hstack([x, back])}  # fmt: skip

    with tempfile.TemporaryDirectory() as tmp:
        run("simulate", "--sensor", "intel", "-o", tmp)
        sim = load_inputs(expand_inputs([Path(tmp)]), quiet=True)
    y_sim = np.asarray(sim.label_names)
    keep = y_sim != "hall"
    train = {k: v[keep] for k, v in inputs(sim).items()}
    tests = []
    for s in sets:
        if s.sensor != "intel" or s.name == "intel":  # the validation log is not probed
            continue
        sc = read_labels_for(read_scans(s.log), s.labels)
        y = np.asarray(sc.label_names)
        m = np.isin(y, CLASSES)
        tests.append((s.name, {k: v[m] for k, v in inputs(sc).items()}, y[m]))
    from sklearn.metrics import f1_score, recall_score

    for name, x in train.items():
        clf = HistGradientBoostingClassifier(
            max_iter=150, max_leaf_nodes=15, min_samples_leaf=40, l2_regularization=1.0,
            early_stopping=False, random_state=0,
        ).fit(x, y_sim[keep])  # fmt: skip
        for log, xt, yt in tests:
            p = clf.predict(xt[name])
            labs = [c for c in CLASSES if (yt == c).any()]
            f = 100 * f1_score(yt, p, labels=labs, average="macro")
            rec = recall_score(yt, p, labels=labs, average=None)
            rs = " / ".join(f"{c} {100 * v:.0f}" for c, v in zip(labs, rec, strict=True))
            print(f"probe {name:18s} {log:10s} macro-F1 {f:5.1f}  recall {rs}", flush=True)


def default_path(sets: list[RealSet], out: dict) -> None:
    """The README default path of every set (bench_real's), metrics into ``out``."""
    from bench_real import groups, run, simulate

    for group in groups(sets, False):
        with tempfile.TemporaryDirectory() as tmp:
            d = Path(tmp)
            simulate(group[0], False, d / "sim", None)
            run("train", str(d / "sim"), "-o", str(d / "m.skops"), "--no-validate")
            for s in group:
                try:
                    run("classify", str(s.log), "-m", str(d / "m.skops"), "-o", str(d / "p.csv"))
                except SystemExit as e:  # a layout the preset cannot take: said, not dropped
                    print(f"{s.name:10s} default  not classified: {str(e).splitlines()[0]}")
                    continue
                score = run("score", str(d / "p.csv"), "--labels", str(s.labels), "--json")
                rep = json.loads(score)
                out.setdefault(s.name, {})["default"] = rep["entries"][0]
                print(f"{s.name:10s} default  {_line(rep['entries'][0])}", flush=True)


def halves(sets: list[RealSet], out: dict) -> None:
    """dbmm-learned (library defaults) on one time half, scored on the other, both ways."""
    import numpy as np

    from placelab.classifier import PlaceClassifier
    from placelab.evaluation.score import score_scan_predictions
    from placelab.io import read_labels_for, read_scans
    from placelab.scan import UNLABELED

    for s in sets:
        scans = read_labels_for(read_scans(s.log), s.labels)
        lab = np.asarray(scans.labels) != UNLABELED
        t = np.asarray(scans.timestamps)
        cut = float(np.median(t[lab]))
        first, second = np.flatnonzero(t < cut), np.flatnonzero(t >= cut)
        if first.size == 0 or second.size == 0:  # one time stamp: the stored order
            mid = int(np.flatnonzero(lab)[lab.sum() // 2])
            first, second = np.arange(mid), np.arange(mid, len(scans))
        runs = []
        for tr, te, way in ((first, second, "1->2"), (second, first, "2->1")):
            part = scans.select(tr)
            if len(set(part.label_names.tolist()) - {""}) < 2:
                print(f"{s.name:10s} halves {way} skipped: one class in the training half")
                continue
            clf = PlaceClassifier("dbmm-learned", random_state=0).fit(part)
            preds = clf.classify(scans.select(te))
            m = score_scan_predictions([(way, preds, None)]).entries[0].metrics.to_dict()
            print(f"{s.name:10s} halves {way} {_line(m)}", flush=True)
            runs.append(m)
        if runs:
            out.setdefault(s.name, {})["halves"] = runs


def _line(m: dict) -> str:
    rec = " / ".join(
        f"{c} {v['recall']:.1f}" for c, v in m["per_class"].items() if v["recall"] is not None
    )
    return f"F-bar {m['f_bar']:5.1f}  recall {rec}"


def _cells(entry: dict | list | None) -> tuple[str, str]:
    """F-bar and 'corridor / doorway / room' recall (%) of one metrics dict, or the mean of
    the two ways of the halves."""
    if entry is None:
        return "-", "-"
    ms = entry if isinstance(entry, list) else [entry]
    f = sum(m["f_bar"] for m in ms) / len(ms)
    rec = []
    for c in CLASSES:
        v = [m["per_class"].get(c, {}).get("recall") for m in ms]
        v = [x for x in v if x is not None]
        rec.append(f"{sum(v) / len(v):.0f}" if v else "-")
    return f"{f:.1f}", " / ".join(rec)


def _merged(files: list[Path]) -> tuple[dict, str]:
    """The metrics of several ``--json`` files (one per path, say) and their 'measured'."""
    metrics: dict = {}
    when = []
    for f in files:
        js = json.loads(f.read_text())
        when.append(js["measured"])
        for name, paths in js["metrics"].items():
            metrics.setdefault(name, {}).update(paths)
    return metrics, "; ".join(when)


def record(path: Path, before: list[Path], after: list[Path]) -> None:
    """The result table of before / after ``--json`` files. A path the before files lack
    (the halves, which read no simulated scan) shows the after figures in both columns, and
    the notes say so."""
    from placelab.evaluation import ResultRow, ResultTable, write_result_tables

    b, b_when = _merged(before)
    a, a_when = _merged(after)
    rows, shared = [], set()
    for name in a:
        for p in ("default", "halves"):
            if p not in a[name]:
                continue
            old = b.get(name, {}).get(p)
            if old is None:
                old = a[name][p]
                shared.add(p)
            rows.append(ResultRow(f"{name}:{p}", (*_cells(old), *_cells(a[name][p]))))
    same = (
        f" Rows of {', '.join(sorted(shared))}: measured once, before = after by construction "
        "(that path trains on the log's own labelled scans and reads no simulated scan, and "
        "the change is the simulator's)."
        if shared
        else ""
    )
    write_result_tables(path, [ResultTable(
        id="doorway",
        title="Doorways: the simulator's doors with real jambs and widths, per log",
        command="python benchmarks/bench_doorway.py --json B.json --path default --src "
        "<start commit>/src; --json A.json --path default; --json H.json --path halves; "
        "--record docs/results/12-doorway.json --before B.json --after A.json --after H.json",
        measured=f"before: {b_when}; after: {a_when}",
        columns=("log:path", "before F-bar", "before recall corridor / doorway / room",
                 "F-bar", "recall corridor / doorway / room"),
        rows=tuple(rows),
        notes="Default path: the README's `simulate --sensor PRESET`, `train`, `classify`, "
        "`score`, one seed. Halves: dbmm-learned trained on one time half of the log's labelled "
        "scans, scored on the other, mean of both ways (it reads no simulated scan). `intel` is "
        "validation only: no choice looked at it. fr101 has no doorway labels, aces is corridor "
        "only." + same,
    )])  # fmt: skip
    print(f"wrote {path}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--set", action="append", default=[], help="a set of real_sets.py (repeatable)")
    ap.add_argument("--measure", action="store_true", help="door widths and jamb depths")
    ap.add_argument("--scale", type=float, default=None, help="simulate --scale of --measure")
    ap.add_argument("--probe", action="store_true", help="per-scan probes of doorway inputs")
    ap.add_argument("--json", type=Path, default=None, help="measure the paths, write metrics")
    ap.add_argument("--path", action="append", default=[], choices=["default", "halves"])
    ap.add_argument("--src", type=Path, default=REPO / "src", help="placelab source to measure")
    ap.add_argument("--record", type=Path, default=None, help="write the result table")
    ap.add_argument("--before", type=Path, action="append", default=[],
                    help="--json file of the before run (repeatable)")  # fmt: skip
    ap.add_argument("--after", type=Path, action="append", default=[],
                    help="--json file of the after run (repeatable)")  # fmt: skip
    args = ap.parse_args()
    sys.path.insert(0, str(args.src.resolve()))
    sets = available_sets(args.set or None)
    if args.measure:
        measure(sets, args.scale)
    if args.probe:
        probe(sets)
    if args.json is not None:
        out: dict = {}
        paths = args.path or ["default", "halves"]
        if "default" in paths:
            default_path(sets, out)
        if "halves" in paths:
            halves(sets, out)
        rev = subprocess.run(["git", "-C", str(args.src), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True).stdout.strip()  # fmt: skip
        when = f"{time.strftime('%Y-%m-%d %H:%M')}, src {args.src} ({rev or 'not a checkout'})"
        when += f", load {os.getloadavg()[0]:.1f}"
        args.json.write_text(json.dumps({"measured": when, "metrics": out}, indent=1))
        print(f"wrote {args.json}")
    if args.record is not None:
        if not args.before or not args.after:
            raise SystemExit("--record needs --before and --after")
        record(args.record, args.before, args.after)


if __name__ == "__main__":
    main()
