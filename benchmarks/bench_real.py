"""Every labelled real log of benchmarks/real_sets.py, on three paths, per log.

Usage: python benchmarks/bench_real.py [--set NAME ...] [--path default|own-map|halves ...]
       [--caps default,none,5,10,none+r2] [--model PRESET] [--param K=V ...] [--halves-cap C]
       [--halves-trail]
       [--ablate] [--scale F] [--sim-seeds 0,1,2] [--sim-arg=--OPT=VALUE ...]
       [--train-arg=--OPT=VALUE ...] [--src DIR]
       [--sim-cache DIR] [--no-hall] [--auto-classes] [--record FILE] [--raw FILE]

Paths (all of them unless ``--path`` is given):

* ``default``: the README default path through placelab's entry point, in a temporary
  folder: ``simulate --sensor <the set's preset>``, ``train`` (its defaults, or
  ``--range-cap C`` for each C of ``--caps`` other than ``default``, ``C+rK`` adding
  ``--relative-cap K``), ``classify`` the real
  log, ``score`` against its labels (one simulation and one model per sensor preset, shared
  by the sets of that preset);
* ``own-map``: the same with ``simulate --map`` of the building's labelled map (sets with one;
  label pixels outside its values, a few stray ones in the Fr101 map, are unlabelled);
* ``own-map+suite`` (only when asked): ``train`` on the own map's simulation and the default
  suite's together (``train SUITE/ SIMMAP/``), classify and score as above;
* ``halves``: the time-half protocol through the library: the log's labelled scans cut at
  the median time of the labelled scans, a model trained on one half (``PlaceClassifier``
  with its defaults) scores the other, both ways; ``dbmm-learned`` online (causal filter, no
  smoothing) against the best of the single SVMs ``svm-b`` / ``svm-p`` / ``svm-bp``.

Prints F-bar and per-class recall (percent) per log and path. ``--src DIR`` measures another
checkout's ``src`` (e.g. main's, for before/after figures) with this script.
``benchmarks/bench_intel_default.py`` is the Intel-only special case of the first two paths.
"""

from __future__ import annotations

import argparse
import io
import json
import shutil
import sys
import tempfile
import time
from contextlib import redirect_stdout
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from real_sets import RealSet, available_sets  # noqa: E402

SINGLE_SVMS = ("svm-b", "svm-p", "svm-bp")


def _import_placelab(src: Path) -> None:
    sys.path.insert(0, str(src))


def run(*args: str) -> str:
    """One placelab command; its stdout (fails loudly on a non-zero exit)."""
    from placelab.cli.app import main as placelab

    buf = io.StringIO()
    with redirect_stdout(buf):
        code = placelab(list(args))
    if code != 0:
        raise SystemExit(f"placelab {' '.join(args)}: exit {code}\n{buf.getvalue()}")
    return buf.getvalue()


def summary(m: dict) -> str:
    """F-bar and per-class recall of one ``score --json`` entry's metrics."""
    recalls = " / ".join(  # a class without true scans (the simulator's hall) has no recall
        f"{c} {v['recall']:.1f}" for c, v in m["per_class"].items() if v["recall"] is not None
    )
    return f"F-bar {m['f_bar']:5.1f}  recall {recalls}"


def simulate(
    s: RealSet, own_map: bool, out: Path, scale: float | None, seed: int = 0, plans: int = 1,
    extra: tuple[str, ...] = (),
) -> None:
    if own_map:
        assert s.own_map is not None
        om = s.own_map
        args = ["simulate", "--map", str(om.map), "--labels", str(om.labels),
                "--values", om.values, "--sensor", s.sensor, "-o", str(out),
                "--unknown-labels", "unlabeled"]  # fmt: skip
        if om.resolution is not None:
            args += ["--resolution", str(om.resolution)]
    else:
        args = ["simulate", "--sensor", s.sensor, "-o", str(out)]
    if scale is not None:
        args += ["--scale", str(scale)]
    if seed:
        args += ["--seed", str(seed)]
    if plans != 1 and not own_map:
        args += ["--plans", str(plans)]
    run(*args, *extra)


def cap_args(choice: str) -> list[str]:
    """``train`` options of one range choice of ``--caps``: ``default`` (train's defaults),
    ``none`` or metres (``--range-cap``), then optionally ``+rK`` (``--relative-cap K``, ``+r0``
    = off) and ``+tA/B/..`` (``--train-caps A,B,..``, ``+toff`` = off), e.g. ``none+r2``,
    ``5+t3/5/10/none``."""
    cap, *mods = choice.split("+")
    out = []
    if cap != "default":
        out += ["--range-cap", "0" if cap == "none" else cap]
    for m in mods:
        if m.startswith("r"):
            out += ["--relative-cap", m[1:]]
        elif m.startswith("t"):
            out += ["--train-caps", m[1:].replace("/", ",")]
        else:
            raise SystemExit(f"--caps {choice!r}: expected C[+rK][+tA/B/..]")
    return out


def sim_path(
    group: list[RealSet], own_map: bool, caps: list[str], args: argparse.Namespace,
    results: list[dict], mix: bool = False,
) -> None:  # fmt: skip
    """Simulate once for sets that share it (one sensor preset; one labelled map), then for
    each cap train once and classify / score every set of the group."""
    for seed in args.sim_seeds:
        _sim_path_seed(group, own_map, caps, args, results, seed, mix)


def _sim_dir(
    args: argparse.Namespace, s0: RealSet, own_map: bool, seed: int, scratch: Path
) -> Path:
    """Where a group's simulation goes: ``scratch``, or with ``--sim-cache`` its folder there,
    one per sensor preset (or labelled map), scale, plans and seed (exploring)."""
    if args.sim_cache is None:
        return scratch
    key = f"{'map-' + s0.building if own_map else s0.sensor}-{args.scale or 1}"
    plans = f"-plans{args.sim_plans}" if args.sim_plans != 1 and not own_map else ""
    extra = "".join(a.strip("-").replace("=", "") for a in args.sim_arg)  # its own cache
    return args.sim_cache / (key + plans + extra + (f"-seed{seed}" if seed else ""))


def _sim_path_seed(
    group: list[RealSet], own_map: bool, caps: list[str], args: argparse.Namespace,
    results: list[dict], seed: int, mix: bool = False,
) -> None:  # fmt: skip
    """One simulation seed of :func:`sim_path`; ``mix``: train on the own map's simulation
    and the default suite's together (path ``own-map+suite``)."""
    s0 = group[0]
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        t0 = time.perf_counter()
        sim = _sim_dir(args, s0, own_map, seed, d / "sim")
        if not sim.exists():
            try:
                simulate(s0, own_map, sim, args.scale, seed, args.sim_plans, tuple(args.sim_arg))
            except SystemExit as exc:  # said and counted, not dropped: e.g. a route too short
                names = ", ".join(s.name for s in group)  # at a small --scale
                print(f"{names}: {'own map' if own_map else 'default'} skipped: {exc}", flush=True)
                shutil.rmtree(sim, ignore_errors=True)  # no half simulation left in a cache
                return
        inputs = [str(sim)]
        if mix:  # the default suite of the same sensor, simulated (or cached) as its path does
            suite = _sim_dir(args, s0, False, seed, d / "suite")
            if not suite.exists():
                simulate(s0, False, suite, args.scale, seed, args.sim_plans, tuple(args.sim_arg))
            inputs.insert(0, str(suite))
        t_sim = time.perf_counter() - t0
        for cap in caps:
            train = ["train", *inputs, "-o", str(d / "m.skops"), "--no-validate", *cap_args(cap)]
            if args.model:
                train += ["--model", args.model]
            for kv in args.param:
                train += ["--param", kv]
            train += args.train_arg
            t0 = time.perf_counter()
            try:
                if args.default_ablation:
                    train_ablation(args.default_ablation, sim, d / "m.skops", cap)
                else:
                    run(*train)
            except SystemExit as exc:  # said and counted, not dropped: e.g. the aces map is
                names = ", ".join(s.name for s in group)  # corridor only, nothing to train
                print(f"{names}: {'own map' if own_map else 'default'} cap {cap} skipped: "
                      f"{exc}", flush=True)  # fmt: skip
                continue
            t_train = time.perf_counter() - t0
            path = "own-map+suite" if mix else ("own-map" if own_map else "default")
            # with --no-hall the same model classifies once more without the hall class (a
            # model of the default suite knows halls; the real labels have none)
            # and with --auto-classes once more with --classes auto (the scans choose)
            ways = [(path, [])] + [(f"{path}:no-hall", ["--classes", "corridor,room,doorway"])
                                   ] * (args.no_hall and not own_map)  # fmt: skip
            ways += [(f"{path}:auto", ["--classes", "auto"])] * args.auto_classes
            for s in group:
                for way, extra in ways:
                    run("classify", str(s.log), "-m", str(d / "m.skops"), "-o",
                        str(d / "pred.csv"), *extra)  # fmt: skip
                    rep = json.loads(
                        run("score", str(d / "pred.csv"), "--labels", str(s.labels), "--json")
                    )
                    name = "own map" if own_map else "default"
                    name = ("map+suite" if mix else name) + way[len(path):]
                    timing = f"(simulate {t_sim:.0f} s, train {t_train:.0f} s)"
                    m = rep["entries"][0]
                    row = f"{s.name:10s} {name:8s} cap {cap:9s} seed {seed} {summary(m)}"
                    print(f"{row}   {timing}", flush=True)
                    results.append({"set": s.name, "path": way,
                                    "cap": cap, "seed": seed, "metrics": m})  # fmt: skip
                    if args.raw is not None:  # as it goes: a long run stopped keeps its rows
                        args.raw.write_text(json.dumps({"results": results}, indent=1) + "\n")


def _family(choice: str) -> str:
    """The options of a range choice other than the cap (``none+t3/5`` -> ``+t3/5``): the
    choices a user makes with one setting of them share it."""
    _, _, mods = choice.partition("+")
    return f"+{mods}" if mods else ""


def range_table(
    results: list[dict], caps: list[str]
) -> tuple[list[str], list[tuple[str, list[str]]]]:
    """Columns and rows ``set:path`` -> F-bar per choice of ``caps`` ("-" where not run), the
    spread (max - min) over the cap choices of each family (:func:`_family`, two or more
    choices), and for the own-map rows the worst own-map minus default difference over the
    choices."""
    per_seed: dict[tuple[str, str, str], list[float]] = {}
    for r in results:
        per_seed.setdefault((r["set"], r["path"], r["cap"]), []).append(r["metrics"]["f_bar"])
    fbar = {k: sum(v) / len(v) for k, v in per_seed.items()}  # mean over simulation seeds
    seeded = any(len(v) > 1 for v in per_seed.values())
    families = [f for f in dict.fromkeys(map(_family, caps))
                if sum(_family(c) == f for c in caps) > 1]  # fmt: skip
    columns = [*caps, *(f"spread{f or ' (cap only)'}" for f in families),
               "own map - default (worst)"]  # fmt: skip
    if seeded:  # the same choice trained on simulations with other seeds
        columns.append(f"seed spread ({caps[0]})")
    rows = []
    keys = dict.fromkeys((r["set"], r["path"]) for r in results)
    for name, path in sorted(keys, key=lambda k: (k[1] != "default", k[0])):
        vals = [fbar.get((name, path, c)) for c in caps]
        cells = [f"{v:.1f}" if v is not None else "-" for v in vals]
        for f in families:
            got = [v for c, v in zip(caps, vals, strict=True) if v is not None and _family(c) == f]
            cells.append(f"{max(got) - min(got):.1f}" if len(got) > 1 else "-")
        diffs = [
            fbar[(name, path, c)] - fbar[(name, "default", c)]
            for c in caps
            if path != "default" and (name, path, c) in fbar and (name, "default", c) in fbar
        ]
        cells.append(f"{min(diffs):+.1f}" if diffs else "-")
        if seeded:
            got = per_seed.get((name, path, caps[0]), [])
            cells.append(f"{max(got) - min(got):.1f} (n={len(got)})" if len(got) > 1 else "-")
        rows.append((f"{name}:{path}", cells))
    return columns, rows


def print_range_table(results: list[dict], caps: list[str]) -> None:
    columns, rows = range_table(results, caps)
    print("\nF-bar per range choice:\n" + " | ".join(["log:path", *columns]))
    for key, cells in rows:
        print(f"{key:20s} " + " ".join(f"{c:>7s}" for c in cells), flush=True)


def write_record(path: Path, results: list[dict], caps: list[str], args: argparse.Namespace):
    """The range table as a ``placelab-results/1`` record (docs/results/10-range.json)."""
    import os
    import subprocess

    commit = subprocess.run(
        ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    load = os.getloadavg()[0]
    columns, rows = range_table(results, caps)
    scale = "full size" if args.scale is None else f"simulate --scale {args.scale:g}"
    seeds = ("simulation seeds " + ",".join(map(str, args.sim_seeds)) + " (mean)"
             if len(args.sim_seeds) > 1 else "one seed")  # fmt: skip
    cmd = "python benchmarks/bench_real.py --path default --path own-map --caps " + ",".join(caps)
    if args.scale is not None:
        cmd += f" --scale {args.scale:g}"
    if len(args.sim_seeds) > 1:
        cmd += " --sim-seeds " + ",".join(map(str, args.sim_seeds))
    if args.sim_plans != 1:
        cmd += f" --sim-plans {args.sim_plans}"
    table = {
        "id": "real-range",
        "title": "Real logs, trained on simulation: F-bar against the range choice of train "
        "(default path and own-map path)",
        "command": cmd + f" --record {path.name}",
        "measured": f"{time.strftime('%Y-%m-%d')}, branch commit {commit}, {seeds}, {scale}, "
        f"load {load:.0f}",
        "columns": ["log:path", *columns],
        "rows": [{"key": k, "cells": c} for k, c in rows],
        "notes": args.record_notes,
    }
    path.write_text(json.dumps({"format": "placelab-results/1", "tables": [table]}, indent=1)
                    + "\n")  # fmt: skip
    print(f"wrote {path}", flush=True)


def train_ablation(name: str, sim: Path, out: Path, cap: str) -> None:
    """``train``'s step through the library for an ablation of dbmm-learned (not a preset):
    the same scans, seed and range cap as ``placelab train``."""
    from placelab.classifier import DEFAULT_RANGE_CAP, DEFAULT_RELATIVE_CAP, PlaceClassifier
    from placelab.cli._inputs import expand_inputs, load_inputs
    from placelab.features import FeatureConfig

    scans = load_inputs(expand_inputs([sim]), quiet=True)  # what train reads
    base, _, rel = cap.partition("+r")
    c = DEFAULT_RANGE_CAP if base == "default" else (None if base == "none" else float(base))
    k = DEFAULT_RELATIVE_CAP if not rel else (float(rel) or None)
    cfg = FeatureConfig(range_cap=c, relative_cap=k)
    clf = PlaceClassifier(_ablation(name), feature_config=cfg, random_state=0)
    clf.fit(scans).save(out)


def groups(sets: list[RealSet], own_map: bool) -> list[list[RealSet]]:
    """Sets that share one simulation: the sensor preset (and the labelled map)."""
    out: dict[object, list[RealSet]] = {}
    for s in sets:
        if own_map and s.own_map is None:
            continue
        out.setdefault((s.sensor, s.own_map if own_map else None), []).append(s)
    return list(out.values())


def halves(s: RealSet, args: argparse.Namespace) -> dict | None:
    """Train on one time half of the labelled log, score the other, both ways; returns the
    log's row of the halves table (:func:`halves_row`), or None when nothing was scored."""
    import numpy as np

    from placelab.classifier import PlaceClassifier
    from placelab.evaluation.score import score_scan_predictions
    from placelab.io import read_labels_for, read_scans
    from placelab.scan import UNLABELED

    scans = read_labels_for(read_scans(s.log), s.labels)
    lab = np.asarray(scans.labels) != UNLABELED
    t = np.asarray(scans.timestamps)
    cut = float(np.median(t[lab]))
    first = np.flatnonzero(t < cut)
    second = np.flatnonzero(t >= cut)
    if first.size == 0 or second.size == 0:  # no usable times (one stamp): the stored order
        mid = int(np.flatnonzero(lab)[lab.sum() // 2])
        first, second = np.arange(mid), np.arange(mid, len(scans))
        print(f"{s.name:10s} halves   the log's times do not split it; cut at scan {mid}")
    base = args.model or "dbmm-learned"
    models = [base, *[base + TRAIL_SUFFIX] * args.halves_trail, *SINGLE_SVMS,
              *ABLATIONS * args.ablate]  # fmt: skip
    scores: dict[str, list[float]] = {}
    for name in models:
        for tr, te, label in ((first, second, "1->2"), (second, first, "2->1")):
            params = {} if name.removesuffix(TRAIL_SUFFIX) != base else _params(args.param)
            kw = {}
            if args.halves_cap is not None:  # the library default otherwise
                from placelab.features import FeatureConfig

                cap = None if args.halves_cap == "none" else float(args.halves_cap)
                kw["feature_config"] = FeatureConfig(range_cap=cap)
            if name.endswith(TRAIL_SUFFIX):  # the model with the trail block
                from dataclasses import replace

                from placelab.classifier import default_feature_config

                cfg = kw.get("feature_config") or default_feature_config(base)
                kw["feature_config"] = replace(cfg, cues=True, horizon=True, trail=True)
            clf = PlaceClassifier(
                _ablation(name.removesuffix(TRAIL_SUFFIX)), params=params, random_state=0, **kw
            )
            part = scans.select(tr)
            n_cls = len(set(part.label_names.tolist()) - {""})
            if n_cls < 2:  # said, not dropped: this direction has nothing to learn
                print(f"{s.name:10s} halves   {name:12s} {label} skipped: the training half "
                      f"has {n_cls} class", flush=True)  # fmt: skip
                continue
            clf.fit(part)
            preds = clf.classify(scans.select(te))
            m = score_scan_predictions([(label, preds, None)]).entries[0].metrics.to_dict()
            scores.setdefault(name, []).append(m["f_bar"])
            print(f"{s.name:10s} halves   {name:12s} {label} {summary(m)}"
                  f"   (cap {clf.feature_config.range_cap})", flush=True)  # fmt: skip
    if not scores:
        return None
    row = halves_row(s.name, models[0], scores)
    print(f"{s.name:10s} halves   mean F-bar: {models[0]} {row['cells'][0]}, best single SVM "
          f"({row['cells'][3]}) {row['cells'][2]}", flush=True)  # fmt: skip
    return row


#: The halves path's name of the model with the trail block (``--halves-trail``).
TRAIL_SUFFIX = "+trail"


def halves_row(name: str, model: str, scores: dict[str, list[float]]) -> dict:
    """One log's row of the halves record: the model's mean F-bar over both ways, both ways,
    the best single SVM's mean and name, and the margin (percent); with the model's trail
    variant (``--halves-trail``) its mean, both ways and margin after them."""
    mean = {k: sum(v) / len(v) for k, v in scores.items() if v}
    best = max((n for n in SINGLE_SVMS if n in mean), key=mean.__getitem__)
    ways = " / ".join(f"{v:.1f}" for v in scores[model])
    cells = [f"{mean[model]:.1f}", ways, f"{mean[best]:.1f}", best,
             f"{mean[model] - mean[best]:+.1f}"]  # fmt: skip
    trail = model + TRAIL_SUFFIX
    if trail in mean:
        cells += [f"{mean[trail]:.1f}", " / ".join(f"{v:.1f}" for v in scores[trail]),
                  f"{mean[trail] - mean[best]:+.1f}"]  # fmt: skip
    return {"key": name, "cells": cells}


def write_halves_record(path: Path, rows: list[dict], model: str, trail: bool = False) -> None:
    """The halves table as a ``placelab-results/1`` record (with ``trail``, the columns of
    the model's trail variant after the others)."""
    import os
    import subprocess

    commit = subprocess.run(
        ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    table = {
        "id": "real-halves",
        "title": "Real logs, trained on one time half of the log, tested on the other (mean of "
        "both ways)",
        "command": "python benchmarks/bench_real.py --path halves "
        + ("--halves-trail " if trail else "") + f"--halves-record {path.name}",
        "measured": f"{time.strftime('%Y-%m-%d')}, branch commit {commit}, one seed, load "
        f"{os.getloadavg()[0]:.0f}",
        "columns": ["log", model, "1->2 / 2->1", "best single SVM", "which", "margin"]
        + [f"{model} + trail", "trail: 1->2 / 2->1", "trail margin"] * trail,
        "rows": rows,
        "notes": f"{model} online (causal filter, no smoothing) with the library's defaults, "
        "against the best of svm-b / svm-p / svm-bp on the same halves. The logs' labelled "
        "scans are cut at their median time. Targets of the real-buildings issue: >= 75 and "
        ">= the best single SVM + 5.",
    }
    path.write_text(json.dumps({"format": "placelab-results/1", "tables": [table]}, indent=1)
                    + "\n")  # fmt: skip
    print(f"wrote {path}", flush=True)


#: dbmm-learned without a part (``--ablate``, halves path): its three SVMs only (the members
#: before the trees), and the trees on the 50 features without the clearance cues.
ABLATIONS = ("no-trees", "trees-no-cues")


def _ablation(name: str):
    """A preset name, or the unfitted estimator of an ablation of dbmm-learned."""
    if name not in ABLATIONS:
        return name
    from placelab.models import make_model

    model = make_model("dbmm-learned", random_state=0)
    specs = [s for s in model.estimators if s[0] != "gbt"]
    if name == "trees-no-cues":
        gbt = next(s for s in model.estimators if s[0] == "gbt")
        specs.append((gbt[0], gbt[1], "BP"))
    return model.set_params(estimators=specs)


def _params(items: list[str]) -> dict:
    out = {}
    for kv in items:
        k, _, v = kv.partition("=")
        try:
            out[k] = json.loads(v)
        except json.JSONDecodeError:
            out[k] = v
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--set", action="append", default=[], help="a set of real_sets.py (repeatable)")
    ap.add_argument(
        "--path",
        action="append",
        default=[],
        choices=["default", "own-map", "own-map+suite", "halves"],
        help="paths to run (repeatable)",
    )
    ap.add_argument(
        "--caps",
        default="default",
        help="comma-separated train --range-cap choices: default, none or metres",
    )
    ap.add_argument("--model", default=None, help="train --model (default: train's default)")
    ap.add_argument("--param", action="append", default=[], help="train --param K=V")
    ap.add_argument(
        "--halves-cap",
        default=None,
        help="range cap of the halves path (none or metres; default: the library's)",
    )
    ap.add_argument(
        "--halves-trail",
        action="store_true",
        help="halves path: the model (not the single SVMs) with the trail block "
        "(FeatureConfig(trail=True))",
    )
    ap.add_argument(
        "--ablate",
        action="store_true",
        help="halves path: also dbmm-learned without the trees / without the cues",
    )
    ap.add_argument(
        "--default-ablation",
        default=None,
        choices=ABLATIONS,
        help="default / own-map paths: train this ablation (library) instead",
    )
    ap.add_argument("--scale", type=float, default=None, help="simulate --scale (exploring)")
    ap.add_argument(
        "--sim-plans",
        type=int,
        default=1,
        help="default path: simulate --plans N (floor plans per style of the suite)",
    )
    ap.add_argument(
        "--sim-seeds",
        type=lambda v: [int(x) for x in v.split(",")],
        default=[0],
        help="default / own-map paths: comma-separated simulate --seed values; each choice is "
        "trained on every seed's simulation, the tables give the mean over seeds and the "
        "seed spread (max - min) of the first choice",
    )
    ap.add_argument(
        "--no-hall",
        action="store_true",
        help="default path: also classify with --classes corridor,room,doorway (rows of path "
        "default:no-hall; the real labels have no hall class)",
    )
    ap.add_argument(
        "--auto-classes",
        action="store_true",
        help="default / own-map paths: also classify with --classes auto (rows of path "
        "PATH:auto; the scans choose the class set, docs/sensors.md)",
    )
    ap.add_argument(
        "--sim-arg",
        action="append",
        default=[],
        help="default / own-map paths: one more simulate option, as --sim-arg=--OPT=VALUE "
        "(repeatable; e.g. --sim-arg=--corridor-turns=0.1)",
    )
    ap.add_argument(
        "--train-arg",
        action="append",
        default=[],
        help="default / own-map paths: one more train option, as --train-arg=--OPT=VALUE "
        "(repeatable; e.g. --train-arg=--map-class=hall=corridor)",
    )
    ap.add_argument(
        "--sim-cache",
        type=Path,
        default=None,
        help="default / own-map paths: keep the simulations in this folder and reuse them "
        "(exploring; one per sensor preset or building and scale)",
    )
    ap.add_argument(
        "--record",
        type=Path,
        default=None,
        help="default / own-map paths: write the range table (every set x --caps choice, "
        "F-bar and spread) as a results record to this JSON file",
    )
    ap.add_argument(
        "--raw",
        type=Path,
        default=None,
        help="default / own-map paths: also write every measured row (set, path, choice, "
        "metrics) to this JSON file",
    )
    ap.add_argument(
        "--from-raw",
        type=Path,
        action="append",
        default=[],
        help="start from the rows of a --raw file (repeatable; e.g. one run per path), "
        "then run only the --path options given",
    )
    ap.add_argument("--record-notes", default="", help="the notes of the --record table")
    ap.add_argument(
        "--halves-record",
        type=Path,
        default=None,
        help="halves path: write its table (every set: the model, both ways, the best single "
        "SVM, the margin) as a results record to this JSON file",
    )
    ap.add_argument("--src", type=Path, default=REPO / "src", help="placelab source to measure")
    args = ap.parse_args()
    _import_placelab(args.src.resolve())
    import placelab

    paths = args.path or ["default", "own-map", "halves"]
    caps = [c.strip() for c in args.caps.split(",") if c.strip()]
    sets = available_sets(args.set or None)
    print(f"placelab from {Path(placelab.__file__).parent}; sets: "
          f"{', '.join(s.name for s in sets) or '(none on disk)'}", flush=True)  # fmt: skip
    results: list[dict] = []
    for f in args.from_raw:  # rows measured by earlier runs (e.g. one process per path)
        results += json.loads(f.read_text())["results"]
    if args.from_raw:
        paths = [p for p in args.path if p != "halves"]  # only the paths asked for again
        caps = list(dict.fromkeys([*caps, *(r["cap"] for r in results)]))
    if "default" in paths:
        for group in groups(sets, False):
            sim_path(group, False, caps, args, results)
    if "own-map" in paths:
        for group in groups(sets, True):
            sim_path(group, True, caps, args, results)
    if "own-map+suite" in paths:
        for group in groups(sets, True):
            sim_path(group, True, caps, args, results, mix=True)
    if args.raw is not None:
        args.raw.write_text(json.dumps({"results": results}, indent=1) + "\n")
    if results:
        print_range_table(results, caps)
    if args.record is not None:
        write_record(args.record, results, caps, args)
    if "halves" in paths:
        rows = [r for r in (halves(s, args) for s in sets) if r is not None]
        if args.halves_record is not None:
            write_halves_record(
                args.halves_record, rows, args.model or "dbmm-learned", args.halves_trail
            )


if __name__ == "__main__":
    main()
