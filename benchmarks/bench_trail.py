"""What the trail block adds to the boosted trees, per scan, on the labelled real logs.

Usage: python benchmarks/bench_trail.py [--set NAME ...] [--d-max 1.5,3] [--gap 0]
       [--scale 1] [--seed 0] [--sim-cache DIR] [--no-sim] [--no-halves]

The member of ``dbmm-learned`` that gets the trail is the boosted trees (``gbt``). This probe
fits that member alone (``BoostedTreesClassifier`` with balanced class weights, no mixture,
no temporal filter) on two inputs and scores every scan of each log (F-bar and recall,
percent):

* ``HC``: the 50 features at the fixed 5 m cap and the clearance cues (what ``gbt`` reads
  without the trail);
* ``HCT``: the same and the trail block, the 50 features of the trail (the last ``--d-max``
  metres of scans as one full circle, :mod:`placelab.features.trail`) at 5 m;
* ``HCTg``: the same, but the training rows' trails drawn per scan from scans 0, 0.5 or 1 m
  apart (:func:`~placelab.features.training_trail`, what ``train --trail`` fits on at
  ``--d-max`` 1.5), the tested rows as for ``HCT`` (with ``--gap`` 0 the product's).

Two protocols: *sim*: trained on the README default path's simulation of the log's sensor
preset (``placelab simulate --sensor PRESET [--seed S] [--scale F]``, hall scans left out:
the logs' labels have none), tested on the real log; *halves*: trained on one time half of
the log's labelled scans, tested on the other, both ways (as ``bench_real.py --path halves``
cuts them). The default sets are the development logs (``intel`` is validation only: pass
``--set intel`` to see it). ``--sim-cache DIR`` reuses the simulations of
``bench_real.py --sim-cache DIR`` (the same folder names).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from real_sets import RealSet, available_sets  # noqa: E402

DEV_SETS = ("intel-lab", "csail", "mit-cscail", "aces", "fr101")
INPUTS = ("HC", "HCT", "HCTg")


def fit_predict(X_train, y_train, X_test, seed: int = 0):  # type: ignore[no-untyped-def]
    """The trees member alone: fitted on one set of rows, labels of the other."""
    from placelab.models.trees import BoostedTreesClassifier

    model = BoostedTreesClassifier(random_state=seed, class_weight="balanced")
    return model.fit(X_train, y_train).predict(X_test)


def score(truth: np.ndarray, pred: np.ndarray) -> tuple[float, dict[str, float]]:
    """F-bar (%) over the classes of ``truth`` and their recall (%); an answer outside them
    (a hall) counts as wrong."""
    from placelab.evaluation import classification_metrics

    names = sorted(set(truth.tolist()))
    lut = {c: i for i, c in enumerate(names)}
    yt = np.array([lut[c] for c in truth])
    # an answer of another class is wrong: any other index of the labelled classes
    yp = np.array([lut.get(c, -1) for c in pred])
    yp = np.where(yp < 0, (yt + 1) % max(len(names), 2), yp)
    if len(names) == 1:
        yp = np.where(pred == names[0], 0, 1)
        names = [*names, "other"]
    m = classification_metrics(yt, yp, names)
    return float(m.f_bar), {c: float(v.recall) for c, v in m.per_class.items() if c in lut}


def matrices(scans, d_max: float, gap: float, train: bool = False):  # type: ignore[no-untyped-def]
    """``{"HC": (M, 60), "HCT": (M, 110), "HCTg": (M, 110)}`` of a scan set (``HCTg``: the
    training rows' trails with ``train``, else the same rows as ``HCT``)."""
    from placelab.features import (
        HORIZON_CAP,
        FeatureConfig,
        extract_features,
        trail_features,
        training_trail,
    )

    hc = extract_features(scans, FeatureConfig(range_cap=HORIZON_CAP, cues=True))
    block = trail_features(scans, d_max=d_max, gap=gap)
    out = {"HC": hc, "HCT": np.concatenate([hc, block], axis=1)}
    drawn = training_trail(scans, seed=0, d_max=d_max) if train else block
    out["HCTg"] = np.concatenate([hc, drawn], axis=1)
    return out


def _line(name: str, proto: str, d_max: float, gap: float, res: dict) -> str:
    parts = []
    for key in INPUTS:
        f, rec = res[key]
        recall = " / ".join(f"{c} {v:.0f}" for c, v in sorted(rec.items()))
        parts.append(f"{key} {f:5.1f} ({recall})")
    gains = "   ".join(f"{k} - HC {res[k][0] - res['HC'][0]:+.1f}" for k in INPUTS[1:])
    return f"{name:10s} {proto:8s} d_max {d_max:g} gap {gap:g}: " + "   ".join(parts) + (
        f"   {gains}"
    )


def sim_scans(s: RealSet, args: argparse.Namespace, tmp: Path):  # type: ignore[no-untyped-def]
    """The README default path's simulated scans of the set's sensor preset (cached)."""
    from bench_real import simulate
    from placelab.io import expand_inputs, read_inputs

    key = f"{s.sensor}-{args.scale or 1}" + (f"-seed{args.seed}" if args.seed else "")
    out = (args.sim_cache / key) if args.sim_cache is not None else tmp / key
    if not out.exists():
        simulate(s, False, out, args.scale, args.seed)
    return read_inputs(expand_inputs([out]))[0]  # each file's runs kept apart, as train does


def run_set(s: RealSet, args: argparse.Namespace, tmp: Path, sims: dict) -> list[str]:
    from placelab.io import read_labels_for, read_scans
    from placelab.scan import UNLABELED

    real = read_labels_for(read_scans(s.log), s.labels)
    truth = np.asarray(real.label_names).astype(str)
    lab = np.asarray(real.labels) != UNLABELED
    lines = []
    for d_max in args.d_max:
        Xr = matrices(real, d_max, args.gap)
        Xt = matrices(real, d_max, args.gap, train=True) if args.halves else Xr
        if args.sim:
            if s.sensor not in sims:
                sims[s.sensor] = sim_scans(s, args, tmp)
            sim = sims[s.sensor]
            ys = np.asarray(sim.label_names).astype(str)
            keep = (np.asarray(sim.labels) != UNLABELED) & (ys != "hall")
            Xs = matrices(sim, d_max, args.gap, train=True)
            res = {
                k: score(truth[lab], fit_predict(Xs[k][keep], ys[keep], Xr[k], args.seed)[lab])
                for k in INPUTS
            }
            lines.append(_line(s.name, "sim", d_max, args.gap, res))
        if args.halves:
            t = np.asarray(real.timestamps)
            cut = float(np.median(t[lab]))
            first, second = (t < cut) & lab, (t >= cut) & lab
            if not first.any() or not second.any():  # no usable times: the stored order
                mid = int(np.flatnonzero(lab)[lab.sum() // 2])
                idx = np.arange(len(real))
                first, second = (idx < mid) & lab, (idx >= mid) & lab
            for tr, te, way in ((first, second, "1->2"), (second, first, "2->1")):
                if len(set(truth[tr].tolist())) < 2:
                    lines.append(f"{s.name:10s} {way:8s} skipped: the training half has one class")
                    continue
                res = {
                    k: score(truth[te], fit_predict(Xt[k][tr], truth[tr], Xr[k][te], args.seed))
                    for k in INPUTS
                }
                lines.append(_line(s.name, way, d_max, args.gap, res))
    return lines


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", action="append", default=None, help="labelled real log (repeat)")
    ap.add_argument("--d-max", default="1.5", help="trail metres, comma-separated")
    ap.add_argument("--gap", type=float, default=0.0, help="metres between the trail's scans")
    ap.add_argument("--scale", type=float, default=None, help="simulate --scale (1 = README)")
    ap.add_argument("--seed", type=int, default=0, help="simulation and tree seed")
    ap.add_argument("--sim-cache", type=Path, default=None, help="reuse simulations here")
    ap.add_argument("--no-sim", dest="sim", action="store_false", help="halves only")
    ap.add_argument("--no-halves", dest="halves", action="store_false", help="sim only")
    args = ap.parse_args(argv)
    args.d_max = [float(v) for v in args.d_max.split(",")]
    sims: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for s in available_sets(args.set or list(DEV_SETS)):
            for line in run_set(s, args, Path(tmp), sims):
                print(line, flush=True)


if __name__ == "__main__":
    main()
