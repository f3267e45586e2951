"""Online latency and batch throughput of the recommended model on a real log: the compact
runtime form of the calibrated SVMs (placelab.models.runtime) against scikit-learn's
predict_proba, in the same run.

Model: ``dbmm-learned`` trained on the simulated fr-synthetic suite in the Intel laser layout
(``simulate_suite("fr-synthetic", laser="intel", scale=S)``). Input: the real Intel Research
Lab log (../shared/datasets-raw/radish-carmen-corrected/intel-corrected.log.gz).

- online: ``PlaceClassifier.online().update(ranges)`` per scan (features, the three SVMs, the
  mixture, the filter step), median over the log's scans, one process; "old" is the same
  filter with the mixture computed through scikit-learn (input validation of the model and of
  each base classifier, then ``Pipeline.predict_proba``), as before the runtime form.
- batch: classification of the log repeated ``--repeat`` times (each copy a run), features
  included, in scans/s: one process and ``--jobs`` processes over chunks of runs (joblib,
  a warm pool); the runtime form uses one BLAS thread per process; the scikit-learn path
  on one process for comparison.

Run: python benchmarks/bench_online.py [--scale 0.3] [--repeat 20] [--jobs 2]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed

from placelab.classifier import PlaceClassifier
from placelab.io import read_scans
from placelab.models.base import align_proba, check_data
from placelab.models.fusion import mix, run_codes
from placelab.scan import ScanSet
from placelab.sim import simulate_suite

LOG = Path("../shared/datasets-raw/radish-carmen-corrected/intel-corrected.log.gz")


def sklearn_mixture(model, X: np.ndarray) -> np.ndarray:
    """The static mixture through scikit-learn, as mixture_proba computed it before the
    runtime form (model-level validation, each base classifier's validation and pipeline)."""
    X = check_data(model, X, reset=False)
    probas = []
    for name, est in zip(model.names_, model.estimators_, strict=True):
        Xs = check_data(est, X[:, model.feature_indices_[name]], reset=False)
        probas.append(align_proba(est.model_.predict_proba(Xs), est.classes_, model.classes_))
    return mix(probas, model.weights_)


def median_update_ms(clf: PlaceClassifier, ranges: np.ndarray, old: bool) -> float:
    online = clf.online()
    if old:
        filt = online._filter
        filt._mixture = lambda row: sklearn_mixture(filt.model, row)
    times = np.empty(len(ranges))
    for i, r in enumerate(ranges):
        t0 = time.perf_counter()
        online.update(r)
        times[i] = time.perf_counter() - t0
    return float(np.median(times) * 1e3)


def classify_rate(clf: PlaceClassifier, scans: ScanSet) -> float:
    t0 = time.perf_counter()
    clf.predict_proba(scans)
    return len(scans) / (time.perf_counter() - t0)


def _chunk(clf: PlaceClassifier, scans: ScanSet) -> int:
    clf.predict_proba(scans)
    return len(scans)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=0.3, help="simulated training suite scale")
    ap.add_argument("--repeat", type=int, default=20, help="copies of the log for batch")
    ap.add_argument("--jobs", type=int, default=2, help="processes for the batch figure")
    ap.add_argument("--log", type=Path, default=LOG)
    args = ap.parse_args()
    print(f"cores: {os.cpu_count()}, load average: {os.getloadavg()[0]:.1f}")
    train = ScanSet.concat(simulate_suite("fr-synthetic", laser="intel", scale=args.scale).values())
    t0 = time.perf_counter()
    clf = PlaceClassifier("dbmm-learned", random_state=0).fit(train)
    fit_s = time.perf_counter() - t0
    print(f"trained dbmm-learned on {len(train)} simulated scans in {fit_s:.1f} s")
    for name, est in clf.estimator_.named_estimators_.items():
        print(f"  {name}: {est.runtime().folds[0].support_vectors.shape[0]} support vectors")
    log = read_scans(args.log)
    ranges = np.asarray(log.ranges)
    print(f"log: {args.log.name}, {len(log)} scans, {ranges.shape[1]} beams")

    # equal numbers (online = batch; runtime = scikit-learn), then the timings
    online = clf.online()
    post = np.vstack([online.update(r) for r in ranges])
    batch = clf.predict_proba(log)
    X = clf._features(log, None)
    est = clf.estimator_
    ref = est._filter(sklearn_mixture(est, X), run_codes(None, len(X)))[:, clf._perm]
    print(f"max |online - batch| {np.abs(post - batch).max():.1e}, "
          f"max |runtime - scikit-learn| {np.abs(batch - ref).max():.1e}")  # fmt: skip

    for label, old in (("scikit-learn (old)", True), ("runtime (new)", False)):
        median_update_ms(clf, ranges[:50], old)  # warm-up (numba, caches)
        print(f"online update, {label}: median {median_update_ms(clf, ranges, old):.3f} ms/scan")

    big = ScanSet.concat([log.with_runs(np.full(len(log), f"copy{i}")) for i in range(args.repeat)])
    classify_rate(clf, log)
    print(f"batch classification (features included) of {len(big)} scans:")
    print(f"  1 process: {classify_rate(clf, big):,.0f} scans/s")
    per_job = args.repeat // args.jobs
    parts = [
        ScanSet.concat([log.with_runs(np.full(len(log), f"c{j}_{i}")) for i in range(per_job)])
        for j in range(args.jobs)
    ]
    with Parallel(n_jobs=args.jobs) as parallel:
        # warm-up: start the workers and import placelab there (not part of the throughput)
        parallel(delayed(_chunk)(clf, log) for _ in range(args.jobs))
        t0 = time.perf_counter()
        n = sum(parallel(delayed(_chunk)(clf, p) for p in parts))
        print(f"  {args.jobs} processes (warm pool; model transfer included): "
              f"{n / (time.perf_counter() - t0):,.0f} scans/s")  # fmt: skip
    t0 = time.perf_counter()
    Xb = clf._features(big, None)
    t_feat = time.perf_counter() - t0
    t0 = time.perf_counter()
    sklearn_mixture(est, Xb)
    t_old = time.perf_counter() - t0
    t0 = time.perf_counter()
    est.mixture_proba(Xb)
    t_new = time.perf_counter() - t0
    print(f"  features alone: {len(big) / t_feat:,.0f} scans/s; mixture of the 3 SVMs, 1 "
          f"process: scikit-learn {len(big) / t_old:,.0f}, runtime {len(big) / t_new:,.0f} scans/s")


if __name__ == "__main__":
    main()
