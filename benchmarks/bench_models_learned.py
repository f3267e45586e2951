"""Quality of the learned DBMM against the seed's models, and its ablation (decisions by
``predict``, i.e. with the learned DBMM's F-bar offsets).

Data sets (each: training scans, test scans; features computed once and cached):

- ``sim``: ``simulate_suite("fr-synthetic", seed=0)``, run 0 of each building trains, run 1
  tests; intra-building and all cross-building pairs (train run 0 of A, test run 1 of B).
- ``intel-sim``: the simulated FR52- and FR79-like buildings in the Intel log's laser layout
  train, the real labelled Intel log tests (``--range-cap`` metres, default 10).
- ``intel-half``: the real labelled Intel log, first half trains, second half tests (and the
  reverse), one run each.
- ``fr-maps``: scans ray-cast from the labelled Freiburg FR52 / FR101 maps (as the ``fr-maps``
  experiment, scale 0.5), intra and cross.

Every choice (base set, parts) is made on the training runs' out-of-fold figures that the
model reports (``oof_scores_``); test figures are printed, never used to choose.

To keep the cost at one fit per training set, one learned DBMM with every candidate base
classifier (SVM-B, SVM-P, SVM-B+P) is fitted, and every variant
(base subsets, each learned part off) is re-learned from its out-of-fold predictions with the
same code path as ``fit`` (``_learn``). The single SVMs are the fitted base classifiers (the
same ``CalibratedSVC(random_state=0)`` on the same columns as the ``svm-*`` presets); ``dbmm``
is the real preset, and ``hmm`` is the preset's HMM on that fitted DBMM's mixture (the HMM
fits the same base classifiers with the same weights, and adds the transition counts).

Run: python benchmarks/bench_models_learned.py sim intel-sim intel-half fr-maps [--data DIR]
"""

from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path

import numpy as np

from placelab.features import FeatureConfig, extract_features
from placelab.models import HMMClassifier, LearnedDBMMClassifier, make_model
from placelab.models.base import CalibratedSVC
from placelab.models.fusion import count_transitions, mix
from placelab.models.learned import macro_f
from placelab.scan import ScanSet

CACHE = Path("/tmp") / "placelab-bench-learned"

ALL_BASES = [
    ("svm_b", "B"),
    ("svm_p", "P"),
    ("svm_bp", "BP"),
]
BASE_SETS = {
    "B+P": ["svm_b", "svm_p"],
    "B+P+BP": ["svm_b", "svm_p", "svm_bp"],
    "P+BP": ["svm_p", "svm_bp"],
}
ABLATIONS = {
    "full": {},
    "weights=entropy": {"weighting": "entropy"},
    "weights=uniform": {"weighting": "uniform"},
    "transitions=none": {"transitions": "none"},
    "tempering=1": {"tempering": 1.0},
    "tempering=logloss": {"tempering": "logloss"},
    "decision=argmax": {"decision": "argmax"},
}


def _base_estimator(name: str) -> CalibratedSVC:
    return CalibratedSVC(random_state=0)


class _Capture(LearnedDBMMClassifier):
    """Keeps the out-of-fold predictions so that variants can be re-learned without refits."""

    def _learn(self, oof, y_idx, codes, splits, groups):  # type: ignore[no-untyped-def]
        self.captured_ = (oof, y_idx, codes, splits, groups)
        super()._learn(oof, y_idx, codes, splits, groups)


def variant(full: _Capture, bases: list[str], **params) -> LearnedDBMMClassifier:
    """A learned DBMM on ``bases`` (a subset of ``full``'s) with ``params``, learned from the
    out-of-fold predictions of ``full``."""
    oof, y_idx, codes, splits, groups = full.captured_
    pos = [full.names_.index(b) for b in bases]
    v = copy.copy(full)
    v.set_params(**params)
    v.estimators = [full.estimators[i] for i in pos]
    v.estimators_ = [full.estimators_[i] for i in pos]
    v.names_ = list(bases)
    v.named_estimators_ = {b: full.named_estimators_[b] for b in bases}
    v.feature_indices_ = {b: full.feature_indices_[b] for b in bases}
    LearnedDBMMClassifier._learn(v, [oof[i] for i in pos], y_idx, codes, splits, groups)
    return v


# ---- data --------------------------------------------------------------------------------------
def _feats(s: ScanSet, cfg: dict, tag: str) -> np.ndarray:
    CACHE.mkdir(parents=True, exist_ok=True)
    f = CACHE / f"{tag}.npy"
    if f.is_file():
        return np.load(f)
    x = extract_features(s, FeatureConfig.from_dict(cfg))
    np.save(f, x)
    return x


def _labels(s: ScanSet) -> np.ndarray:
    names = np.array([*s.class_names, ""])
    return names[np.asarray(s.labels)]


def sim_data(seed: int = 0):
    from placelab.sim import simulate_suite

    cfg = {"invalid_policy": "range_max"}
    suite = simulate_suite("fr-synthetic", seed=seed)
    parts = {}
    for b, s in suite.items():
        x = _feats(s, cfg, f"sim-{seed}-{b}")
        runs = s.run_names
        parts[b] = [
            (
                x[np.asarray(s.runs) == r],
                _labels(s)[np.asarray(s.runs) == r],
                np.asarray(s.runs)[np.asarray(s.runs) == r],
            )
            for r in runs[:2]
        ]
    return parts


def intel_real(root: Path, cfg: dict, tag: str):
    from placelab.evaluation.data import DataSpec, load_intel_real

    s = load_intel_real(DataSpec(source="intel-real", root=str(root)), 0)["intel"]
    return _feats(s, cfg, tag), _labels(s), np.asarray(s.runs)


# ---- evaluation --------------------------------------------------------------------------------
def score(y_true: np.ndarray, y_pred: np.ndarray) -> tuple[float, float]:
    """F-bar (%) over the classes present in the labelled test rows, doorway recall (%)."""
    keep = y_true != ""
    yt, yp = y_true[keep], y_pred[keep]
    names = np.unique(np.concatenate([yt, yp]))
    ti, pi = np.searchsorted(names, yt), np.searchsorted(names, yp)
    fbar = 100.0 * macro_f(ti, pi, len(names))
    door = yt == "doorway"
    rec = 100.0 * float(np.mean(yp[door] == "doorway")) if door.any() else float("nan")
    return fbar, rec


def fit_all(X, y, runs):
    """Fitted models for one training set: {name: model}, fit seconds, out-of-fold choices."""
    keep = y != ""
    X, y, runs = X[keep], y[keep], runs[keep]
    out = {}
    times = {}
    t = time.perf_counter()
    full = _Capture([(n, _base_estimator(n), sub) for n, sub in ALL_BASES]).fit(X, y, runs)
    times["dbmm-learned"] = time.perf_counter() - t
    t = time.perf_counter()
    dbmm = make_model("dbmm", random_state=0).fit(X, y, runs)
    times["dbmm"] = time.perf_counter() - t
    hmm = make_model("hmm", random_state=0)
    assert isinstance(hmm, HMMClassifier)
    for a in ("classes_", "estimators_", "names_", "named_estimators_", "feature_indices_",
              "weights_", "entropies_", "class_prior_", "n_features_in_"):  # fmt: skip
        setattr(hmm, a, getattr(dbmm, a))
    y_idx = np.searchsorted(dbmm.classes_, y)
    _, codes = np.unique(runs, return_inverse=True)
    hmm.transmat_ = count_transitions(y_idx, codes.ravel(), len(dbmm.classes_), 1.0)
    hmm.startprob_ = dbmm.class_prior_.copy()
    out["dbmm"], out["hmm"] = dbmm, hmm
    variants = {}
    for bname, bases in BASE_SETS.items():
        for aname, params in ABLATIONS.items():
            variants[(bname, aname)] = variant(full, bases, **params)
    # base set chosen on the training runs' out-of-fold F-bar of the full model
    chosen = max(BASE_SETS, key=lambda b: variants[(b, "full")].oof_scores_["fbar_offsets"])
    return full, out, variants, chosen, times


def evaluate(full, out, variants, X, y, runs) -> dict[str, tuple[float, float]]:
    res = {}
    base = full.base_proba(X)
    for n in full.names_:
        res[n.replace("_", "-")] = score(y, full.classes_[np.argmax(base[n], axis=1)])
    for n, m in out.items():
        res[n] = score(y, m.predict(X, runs))
    for (bname, aname), v in variants.items():
        mixture = mix([base[b] for b in v.names_], v.weights_)
        post = v._filter(mixture, np.unique(runs, return_inverse=True)[1].ravel())
        res[f"learned[{bname}] {aname}"] = score(y, v.classes_[v._decide(post)])
        if aname == "full":
            from placelab.models.learned import forward_backward

            sm = forward_backward(v._emission(mixture), v.transmat_, v.startprob_, runs)
            res[f"learned[{bname}] smoothed (non-causal)"] = score(y, v.classes_[v._decide(sm)])
    return res


def report(tag: str, train, tests: dict) -> None:
    X, y, runs = train
    t0 = time.perf_counter()
    full, out, variants, chosen, times = fit_all(X, y, runs)
    print(f"\n=== {tag}: {int((y != '').sum())} training scans; fit s {times}; "
          f"({time.perf_counter() - t0:.0f} s incl. variants)")  # fmt: skip
    for (b, a), v in variants.items():
        print(f"  oof {b:>7} {a:<17}: w={np.round(v.weights_, 3).tolist()} tau={v.tau_:.3f} "
              f"offsets={np.round(v.offsets_, 2).tolist()} "
              f"{ {k: round(s, 3) for k, s in v.oof_scores_.items()} }")  # fmt: skip
    print(f"  chosen base set (out-of-fold F-bar): {chosen}")
    for split, (Xt, yt, rt) in tests.items():
        res = evaluate(full, out, variants, Xt, yt, rt)
        print(f"  -- {split}  (F-bar, doorway recall)")
        for k, (f, r) in res.items():
            print(f"     {k:<40} {f:6.1f} {r:6.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sets", nargs="+", choices=["sim", "intel-sim", "intel-half", "fr-maps"])
    ap.add_argument("--data", default="../shared/datasets-raw")
    ap.add_argument("--range-cap", type=float, default=10.0)
    args = ap.parse_args()
    root = Path(args.data)
    if "sim" in args.sets:
        parts = sim_data()
        for a in parts:
            tests = {f"{a}->{b}" if a != b else a: parts[b][1] for b in parts}
            report(f"sim train {a} run 0", parts[a][0], tests)
    if "intel-sim" in args.sets or "intel-half" in args.sets:
        cfg = {"invalid_policy": "range_max", "range_cap": args.range_cap}
        Xi, yi, ri = intel_real(root, cfg, f"intel-real-cap{args.range_cap}")
    if "intel-sim" in args.sets:
        from placelab.sim import simulate_suite

        suite = simulate_suite("fr-synthetic", seed=0, scale=0.5, laser="intel")
        xs, ys, rs = [], [], []
        for b in ("synth-fr52", "synth-fr79"):
            s = suite[b]
            xs.append(_feats(s, cfg, f"intel-sim-{b}-cap{args.range_cap}"))
            ys.append(_labels(s))
            rs.append(np.asarray(s.runs))
        report("intel: sim (FR52+FR79-like, intel layout) -> real Intel log",
               (np.concatenate(xs), np.concatenate(ys), np.concatenate(rs)),
               {"intel-real": (Xi, yi, ri)})  # fmt: skip
    if "intel-half" in args.sets:
        half = len(yi) // 2
        a, b = slice(0, half), slice(half, None)
        report("intel: real first half -> second half", (Xi[a], yi[a], ri[a]),
               {"second half": (Xi[b], yi[b], ri[b])})  # fmt: skip
        report("intel: real second half -> first half", (Xi[b], yi[b], ri[b]),
               {"first half": (Xi[a], yi[a], ri[a])})  # fmt: skip
    if "fr-maps" in args.sets:
        from placelab.evaluation.data import DataSpec, load_fr_maps

        data = load_fr_maps(DataSpec(source="fr-maps", scale=0.5, root=str(root)), 0)
        cfg = {"invalid_policy": "range_max"}
        parts = {}
        for bname, s in data.items():
            x = _feats(s, cfg, f"fr-maps-{bname}")
            r = np.asarray(s.runs)
            parts[bname] = [(x[r == n], _labels(s)[r == n], r[r == n]) for n in s.run_names[:2]]
        for a in parts:
            tests = {f"{a}->{b}" if a != b else a: parts[b][1] for b in parts}
            report(f"fr-maps train {a} run 0", parts[a][0], tests)


if __name__ == "__main__":
    main()
