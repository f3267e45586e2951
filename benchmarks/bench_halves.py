"""Where dbmm-learned loses on the time halves of a real labelled log, member by member.

Usage: python benchmarks/bench_halves.py [--set NAME ...] [--variant NAME ...] [--probe]
       [--record FILE]

The halves protocol of ``bench_real.py --path halves`` (the log's labelled scans cut at the
median time of the labelled scans; a model trained on one half scores the other, both ways;
F-bar in %), but the features are computed once per log and every fitted model is taken
apart: each member on the other half alone (per scan, arg-max), each member out of fold on
the training half (the probabilities the mixture weights are fitted on), the weights, the
static mixture on the other half, the causal filter (arg-max and with the decision offsets,
which is what ``PlaceClassifier.classify`` reports), and its tempering ``tau``. ``--probe``
adds scikit-learn's ``HistGradientBoostingClassifier`` with its default settings on the same
columns (the 50 features and the clearance cues), per scan: the probe of issue 25.

``--variant`` (repeatable) picks the members of the model (``VARIANTS``); the default is the
library's ``dbmm-learned``. The sets default to the development logs with halves
(intel-lab, csail, mit-cscail); ``intel`` is validation only (measure it once, never tune
to it).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from real_sets import REAL_SETS, RealSet, available_sets  # noqa: E402

DEV_SETS = ("intel-lab", "csail", "mit-cscail")


def fbar(truth: np.ndarray, pred: np.ndarray) -> float:
    """Average F-measure (%) over the classes present in ``truth`` (labelled rows only;
    predicted classes the truth lacks count as errors), the rule of ``placelab score``."""
    classes = sorted(set(truth.tolist()))
    f = []
    for c in classes:
        tp = float(np.sum((pred == c) & (truth == c)))
        denom = float(np.sum(truth == c) + np.sum(pred == c))
        f.append(2 * tp / denom if denom else 0.0)
    return 100.0 * float(np.mean(f))


def recalls(truth: np.ndarray, pred: np.ndarray) -> str:
    return " / ".join(
        f"{c[:4]} {100 * np.mean(pred[truth == c] == c):.0f}" for c in sorted(set(truth.tolist()))
    )


def split_halves(scans) -> tuple[np.ndarray, np.ndarray]:
    """Row indices of the first and second time half (as bench_real.py's halves path)."""
    from placelab.scan import UNLABELED

    lab = np.asarray(scans.labels) != UNLABELED
    t = np.asarray(scans.timestamps)
    cut = float(np.median(t[lab]))
    first, second = np.flatnonzero(t < cut), np.flatnonzero(t >= cut)
    if first.size == 0 or second.size == 0:  # one time stamp: the stored order
        mid = int(np.flatnonzero(lab)[lab.sum() // 2])
        first, second = np.arange(mid), np.arange(mid, len(scans))
    return first, second


def _keep_oof(model):
    """``model`` (a LearnedDBMMClassifier) made to keep its members' out-of-fold probabilities
    (a subclass in this benchmark: the mixture is not this benchmark's to change)."""
    from placelab.models import LearnedDBMMClassifier

    class Keeping(LearnedDBMMClassifier):
        def _learn(self, oof, y_idx, *args, **kwargs):  # type: ignore[no-untyped-def]
            self.member_oof_ = [p.copy() for p in oof]
            self.member_oof_y_ = y_idx.copy()
            super()._learn(oof, y_idx, *args, **kwargs)

    params = model.get_params(deep=False)
    return Keeping(**params)


def variant_model(name: str):
    """The unfitted model of a ``--variant``."""

    if name not in VARIANTS:
        raise SystemExit(f"--variant {name!r}: expected one of {', '.join(VARIANTS)}")
    return _keep_oof(VARIANTS[name]())


def _dbmm_learned(seed: int = 0, **params):
    from placelab.models import make_model

    return make_model("dbmm-learned", random_state=seed, **params)


def _with_member(name, est, subset, **params):
    """dbmm-learned with one more member (or a member replaced, same name)."""
    model = _dbmm_learned(**params)
    specs = [s for s in model.estimators if s[0] != name] + [(name, est, subset)]
    return model.set_params(estimators=specs)


def _gbt(**kw):
    from placelab.models import BoostedTreesClassifier

    return BoostedTreesClassifier(random_state=0, **kw)


SVMS = ("svm_b", "svm_p", "svm_bp")
VARIANTS = {
    "dbmm-learned": _dbmm_learned,
    "gbt-balanced": lambda: _dbmm_learned(gbt__class_weight="balanced"),
    "svm-balanced": lambda: _dbmm_learned(**{f"{m}__class_weight": "balanced" for m in SVMS}),
    "all-balanced": lambda: _dbmm_learned(
        gbt__class_weight="balanced", **{f"{m}__class_weight": "balanced" for m in SVMS}
    ),
    "gbt-small": lambda: _dbmm_learned(
        gbt__max_leaf_nodes=7, gbt__min_samples_leaf=80, gbt__learning_rate=0.05, gbt__max_iter=300
    ),
    "gbt-sklearn": lambda: _dbmm_learned(
        gbt__max_iter=100,
        gbt__max_leaf_nodes=31,
        gbt__min_samples_leaf=20,
        gbt__l2_regularization=0.0,
    ),
    "gbt-small-balanced": lambda: _dbmm_learned(
        gbt__max_leaf_nodes=7,
        gbt__min_samples_leaf=80,
        gbt__learning_rate=0.05,
        gbt__max_iter=300,
        gbt__class_weight="balanced",
    ),
    "gbt-colsample": lambda: _dbmm_learned(gbt__max_features=0.5),
    # the seed of every member (the SVMs' calibration folds, the trees' feature draws): how
    # far a figure moves when nothing but the seed changes
    "dbmm-learned-seed1": lambda: _dbmm_learned(seed=1),
    "gbt-colsample-seed1": lambda: _dbmm_learned(seed=1, gbt__max_features=0.5),
    "oof-blocks-seed1": lambda: _dbmm_learned(seed=1, oof_segments=1),
    "oof-blocks": lambda: _dbmm_learned(oof_segments=1),
    "gbt-cues": lambda: _with_member("gbt_c", _gbt(), "C"),
}


def one_direction(s: RealSet, scans, X, tr, te, label, variant, probe, row) -> None:
    from placelab.classifier import PlaceClassifier, default_feature_config
    from placelab.scan import UNLABELED

    cfg = default_feature_config("dbmm-learned")
    clf = PlaceClassifier(variant_model(variant), feature_config=cfg, random_state=0)
    part, test = scans.select(tr), scans.select(te)
    t0 = time.perf_counter()
    clf.fit(part, features=X[tr])
    fit_s = time.perf_counter() - t0
    est = clf.estimator_
    names = np.asarray(est.classes_).astype(str)
    truth = np.asarray(test.label_names, dtype=str)
    lab = np.asarray(test.labels) != UNLABELED
    Xte = X[te]
    out = {"set": s.name, "direction": label, "variant": variant, "fit_s": round(fit_s, 1)}
    out["train_counts"] = part.class_counts()
    out["test_counts"] = test.class_counts()
    # members on the other half, per scan
    members = {}
    for n in est.names_:
        p = est.named_estimators_[n].predict_proba(Xte[:, est.feature_indices_[n]])
        members[n] = fbar(truth[lab], names[p.argmax(1)][lab])
    # members out of fold on the training half
    ytr = names[est.member_oof_y_]
    oof = {
        n: fbar(ytr, names[p.argmax(1)]) for n, p in zip(est.names_, est.member_oof_, strict=True)
    }
    mix = est.mixture_proba(Xte)
    preds = clf.classify(test, features=Xte)
    post_arg = np.asarray(preds.class_names)[preds.proba.argmax(1)]
    dec = np.asarray(preds.class_names)[preds.decisions]
    out.update(
        members_test={k: round(v, 1) for k, v in members.items()},
        members_oof={k: round(v, 1) for k, v in oof.items()},
        weights={n: round(float(w), 3) for n, w in zip(est.names_, est.weights_, strict=True)},
        tau=float(est.tau_),
        offsets=[round(float(o), 2) for o in est.offsets_],
        oof_fbar_offsets=round(float(est.oof_scores_["fbar_offsets"]), 1),
        mixture_test=round(fbar(truth[lab], names[mix.argmax(1)][lab]), 1),
        filter_argmax_test=round(fbar(truth[lab], post_arg[lab]), 1),
        filter_test=round(fbar(truth[lab], dec[lab]), 1),
        filter_recall=recalls(truth[lab], dec[lab]),
    )
    if probe:
        from sklearn.ensemble import HistGradientBoostingClassifier

        ytrain = np.asarray(part.label_names, dtype=str)
        ltr = np.asarray(part.labels) != UNLABELED
        hgb = HistGradientBoostingClassifier(random_state=0).fit(X[tr][ltr], ytrain[ltr])
        pp = hgb.predict(Xte[lab])
        out["probe_hgb_test"] = round(fbar(truth[lab], pp), 1)
    print(json.dumps(out), flush=True)
    row.append(out)


def sim_path(sim: Path, sets: list[RealSet], variants: list[str], rows: list[dict]) -> None:
    """The default path through the library for each variant: fit on a ``simulate`` output
    (as ``placelab train`` reads it), print the out-of-fold F-bar on the simulated runs, then
    classify every real log of ``sets`` and score it (as ``classify`` and ``score``)."""
    from placelab.classifier import PlaceClassifier, default_feature_config
    from placelab.cli._inputs import expand_inputs, load_inputs
    from placelab.io import read_labels_for, read_scans
    from placelab.scan import UNLABELED

    train = load_inputs(expand_inputs([sim]), quiet=True)
    cfg = default_feature_config("dbmm-learned")
    for variant in variants:
        t0 = time.perf_counter()
        clf = PlaceClassifier(variant_model(variant), feature_config=cfg, random_state=0)
        clf.fit(train)
        est = clf.estimator_
        out = {"sim": sim.name, "variant": variant, "fit_s": round(time.perf_counter() - t0),
               "oof_fbar_offsets": round(float(est.oof_scores_["fbar_offsets"]), 1),
               "weights": {n: round(float(w), 3)
                           for n, w in zip(est.names_, est.weights_, strict=True)}}  # fmt: skip
        for s in sets:
            scans = read_labels_for(read_scans(s.log), s.labels)
            preds = clf.classify(scans)
            truth = np.asarray(scans.label_names, dtype=str)
            lab = np.asarray(scans.labels) != UNLABELED
            dec = np.asarray(preds.class_names)[preds.decisions]
            out[s.name] = round(fbar(truth[lab], dec[lab]), 1)
            out[s.name + "_recall"] = recalls(truth[lab], dec[lab])
        print(json.dumps(out), flush=True)
        rows.append(out)


def sim_table(sims: list[dict]) -> dict:
    """The default path (trained on simulation) of every variant measured with ``--sim``:
    F-bar per real log and the out-of-fold F-bar on each simulation."""
    logs = list(dict.fromkeys(k for r in sims for k in r if k in REAL_SETS))
    cells = {}
    for r in sims:
        c = cells.setdefault(r["variant"], {})
        c.update({k: f"{r[k]:.1f}" for k in logs if k in r})
        c[f"oof {r['sim']}"] = f"{r['oof_fbar_offsets']:.1f}"
    oof_cols = list(dict.fromkeys(f"oof {r['sim']}" for r in sims))
    return {
        "id": "halves-members-default-path",
        "title": "The same members on the default path: trained on simulation (simulate "
        "--scale 0.3), tested on the real development logs",
        "command": "python benchmarks/bench_halves.py --sim DIR --set LOG ... --variant V "
        "(DIR: a simulation that bench_real.py --sim-cache kept)",
        "measured": f"{time.strftime('%Y-%m-%d %H:%M')} UTC, one seed, simulate --scale 0.3",
        "columns": ["model", *logs, *oof_cols],
        "rows": [
            {"key": v, "cells": [c.get(k, "-") for k in (*logs, *oof_cols)]}
            for v, c in cells.items()
        ],
        "notes": "F-bar in % on each real log (classify then score, as the README's default "
        "path); oof: the model's own out-of-fold F-bar on the simulated runs (oof_scores_).",
    }


def write_record(path: Path, rows: list[dict]) -> None:
    """The halves table (per log and variant: the filter's mean F-bar over both ways, each
    way, the best single SVM, each member on the other half, the probe) as a
    ``placelab-results/1`` record."""
    import os
    import subprocess

    commit = subprocess.run(
        ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    halves = [r for r in rows if "direction" in r]
    out = []
    variants = list(dict.fromkeys(r["variant"] for r in halves))
    logs = list(dict.fromkeys(r["set"] for r in halves))
    order = {n: i for i, n in enumerate([*DEV_SETS, *logs])}
    keys = sorted(
        dict.fromkeys((r["set"], r["variant"]) for r in halves),
        key=lambda k: (variants.index(k[1]), order[k[0]]),
    )
    for key in keys:
        rs = [r for r in halves if (r["set"], r["variant"]) == key]

        def mean(f, rs=rs):  # type: ignore[no-untyped-def]
            return float(np.mean([f(r) for r in rs]))

        svm = {m: mean(lambda r, m=m: r["members_test"][m]) for m in SVMS}
        best = max(svm, key=svm.__getitem__)
        members = " / ".join(
            f"{m} {mean(lambda r, m=m: r['members_test'][m]):.1f}" for m in rs[0]["members_test"]
        )
        probe = [r["probe_hgb_test"] for r in rs if "probe_hgb_test" in r]
        out.append({"key": f"{key[0]}:{key[1]}", "cells": [
            f"{mean(lambda r: r['filter_test']):.1f}",
            " / ".join(f"{r['filter_test']:.1f}" for r in rs),
            f"{svm[best]:.1f} ({best})",
            members,
            f"{np.mean(probe):.1f}" if len(probe) == len(rs) else "-",
        ]})  # fmt: skip
    table = {
        "id": "halves-members",
        "title": "Real logs, trained on one time half and tested on the other: dbmm-learned "
        "online (causal filter, no smoothing) and its members",
        "command": "python benchmarks/bench_halves.py --probe (the development logs), "
        "--set intel --probe (once, validation), --variant V ... for the variants; joined "
        f"with --from-raw ... --record {path.name}",
        "measured": f"{time.strftime('%Y-%m-%d %H:%M')} UTC, branch commit {commit}, one seed, "
        f"load {os.getloadavg()[0]:.0f}",
        "columns": [
            "log:model",
            "F-bar (mean of both ways)",
            "1->2 / 2->1",
            "best single SVM",
            "members alone on the other half (per scan)",
            "probe: default boosting, per scan",
        ],
        "rows": out,
        "notes": "Rows: log:variant (bench_halves.py VARIANTS; dbmm-learned = the library's "
        "defaults). Best single SVM: the best of the variant's own SVM members on the other "
        "half, which are the svm-b / svm-p / svm-bp presets except in the balanced variants. "
        "Per scan = arg-max of one member, no temporal model. The probe is "
        "scikit-learn's HistGradientBoostingClassifier with its defaults on the same 60 "
        "columns (the 50 features and the clearance cues). csail and mit-cscail have doorways "
        "in their first time half only: trained on the second half, doorway recall is 0 and "
        "F-bar at most 66.7.",
    }
    tables = [table]
    sims = [r for r in rows if "sim" in r]
    if sims:
        tables.append(sim_table(sims))
    path.write_text(json.dumps({"format": "placelab-results/1", "tables": tables}, indent=1) + "\n")
    print(f"wrote {path}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--set", action="append", help="a set of real_sets.py (repeatable)")
    ap.add_argument("--variant", action="append", help=f"members: {', '.join(VARIANTS)}")
    ap.add_argument("--probe", action="store_true", help="also scikit-learn's boosting, per scan")
    ap.add_argument("--raw", type=Path, help="write every row as JSON to this file")
    ap.add_argument(
        "--sim",
        type=Path,
        help="instead of the halves: the default path, trained "
        "on this simulate output (bench_real.py --sim-cache keeps them) and tested "
        "on every --set",
    )
    ap.add_argument("--from-raw", type=Path, action="append", default=[],
                    help="start from the rows of a --raw file (repeatable)")  # fmt: skip
    ap.add_argument("--record", type=Path, help="write the halves table to this JSON record")
    args = ap.parse_args()
    from placelab.classifier import PlaceClassifier, default_feature_config
    from placelab.io import read_labels_for, read_scans

    sets = {s.name: s for s in available_sets()}
    names = args.set or [n for n in DEV_SETS if n in sets]
    rows: list[dict] = [r for f in args.from_raw for r in json.loads(f.read_text())]
    if args.from_raw:
        names = args.set or []  # only the sets asked for again
    if args.sim is not None:
        sim_path(args.sim, [sets[n] for n in names], args.variant or ["dbmm-learned"], rows)
        names = []
    for name in names:
        if name not in sets:
            raise SystemExit(f"--set {name!r}: not available; have {', '.join(sets)}")
        s = sets[name]
        scans = read_labels_for(read_scans(s.log), s.labels)
        X = PlaceClassifier(
            "dbmm-learned", feature_config=default_feature_config("dbmm-learned")
        ).feature_matrix(scans)
        first, second = split_halves(scans)
        for variant in args.variant or ["dbmm-learned"]:
            for tr, te, label in ((first, second, "1->2"), (second, first, "2->1")):
                one_direction(s, scans, X, tr, te, label, variant, args.probe, rows)
        for variant in args.variant or ["dbmm-learned"]:
            r = [x for x in rows if x["set"] == name and x["variant"] == variant]
            mean = np.mean([x["filter_test"] for x in r])
            print(f"{name:10s} {variant:24s} mean filter F-bar {mean:.1f}", flush=True)
    if args.raw:
        args.raw.write_text(json.dumps(rows, indent=1) + "\n")
    if args.record:
        write_record(args.record, rows)


if __name__ == "__main__":
    main()
