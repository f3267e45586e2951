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
  included, in scans/s (``PlaceClassifier.predict_proba``): on one thread and on ``--jobs``
  threads (``n_jobs``), against the batch evaluation of the previous commit (blocks of 256
  rows, the exponent in three passes, one product per class; ``previous_mixture`` below) in
  the same run, and ``--jobs`` processes over chunks of runs (joblib, a warm pool). Each
  figure is the best of ``--trials`` interleaved trials (the machine is shared). The
  mixture of the three SVMs alone is also given for scikit-learn, the previous evaluation
  and the current one.

With ``--trail`` the model's trees also read the trail block (``train --trail``): every
online path is fed the log's poses, which the trail places the last metres' scans by (the
other models ignore them).

Run: python benchmarks/bench_online.py [--scale 0.3] [--repeat 20] [--jobs 2] [--trials 5]
     [--trail]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed
from scipy.special import expit
from threadpoolctl import threadpool_limits

from placelab.classifier import PlaceClassifier, default_feature_config, known_steps
from placelab.evaluation import classification_metrics
from placelab.features import trail_poses
from placelab.io import read_scans
from placelab.models import batch_jobs, reduced_set
from placelab.models.base import align_proba, check_data
from placelab.models.fusion import mix, run_codes
from placelab.models.runtime import ovr_decision
from placelab.scan import ScanSet
from placelab.sim import simulate_building, simulate_suite

RAW = Path(os.environ.get("PLACELAB_SHARED", Path(__file__).resolve().parents[2] / "shared"))
LOG = RAW / "datasets-raw" / "radish-carmen-corrected" / "intel-corrected.log.gz"

#: Largest difference allowed between two paths that compute the same posteriors (the online
#: filter and the batch one; the runtime form and scikit-learn; the previous and the current
#: batch evaluation): a larger one is a bug, and the benchmark exits non-zero.
TOLERANCE = 1e-9


def sklearn_mixture(model, X: np.ndarray) -> np.ndarray:
    """The static mixture through scikit-learn, as mixture_proba computed it before the
    runtime form (model-level validation, each base classifier's validation and pipeline)."""
    X = check_data(model, X, reset=False)
    probas = []
    for name, est in zip(model.names_, model.estimators_, strict=True):
        Xs = check_data(est, X[:, model.feature_indices_[name]], reset=False)
        inner = getattr(est, "model_", est)  # the SVMs' pipeline; the trees are their own
        probas.append(align_proba(inner.predict_proba(Xs), est.classes_, model.classes_))
    return mix(probas, model.weights_)


def previous_fold_proba(f, X: np.ndarray) -> np.ndarray:
    """One calibrated SVM fold (a ``placelab.models.runtime.SVMFold``) evaluated as the batch
    path of the previous commit did: standardise, one product, two subtraction passes and
    ``exp`` over the (rows, n_SV) block, one product per class, the pairs in Python, then
    the calibrators and the normalisation in NumPy."""
    Z = (X - f._mean) / f._scale
    k = Z @ ((2.0 * f.gamma) * f.support_vectors).T
    k -= (f.gamma * f.sv_sq)[None, :]
    k -= (f.gamma * np.einsum("ij,ij->i", Z, Z))[:, None]
    np.exp(k, out=k)
    n_cls = len(f.class_slices)
    part = [k[:, a:b] @ f.dual_coef[:, a:b].T for a, b in f.class_slices]
    dec = np.empty((X.shape[0], n_cls * (n_cls - 1) // 2))
    p = 0
    for i in range(n_cls):
        for j in range(i + 1, n_cls):
            dec[:, p] = part[i][:, j - 1] + part[j][:, i] + f.intercept[p]
            p += 1
    pred = -dec[:, :1] if n_cls == 2 else ovr_decision(dec, n_cls)
    out = np.zeros((X.shape[0], f.n_classes))
    for c in range(min(pred.shape[1], f.calib_a.size, f.pos.size)):
        col = int(f.pos[c]) + (1 if f.n_classes == 2 else 0)
        out[:, col] = expit(-(f.calib_a[c] * pred[:, c] + f.calib_b[c]))
    if f.n_classes == 2:
        out[:, 0] = 1.0 - out[:, 1]
    else:
        den = out.sum(axis=1)[:, None]
        out = np.divide(out, den, out=np.full_like(out, 1.0 / f.n_classes), where=den != 0)
    out[(out > 1.0) & (out <= 1.0 + 1e-5)] = 1.0
    return out


def previous_mixture(model, X: np.ndarray) -> np.ndarray:
    """The static mixture by the previous commit's batch evaluation (blocks of 256 rows, one
    BLAS thread), for the baseline figure."""
    probas = []
    with threadpool_limits(1, user_api="blas"):
        for name, est in zip(model.names_, model.estimators_, strict=True):
            Xs = X[:, model.feature_indices_[name]]
            if not hasattr(est, "runtime"):  # the trees: one evaluation, then and now
                probas.append(align_proba(est.proba_rows(Xs), est.classes_, model.classes_))
                continue
            (fold,) = est.runtime().folds
            p = np.concatenate(
                [previous_fold_proba(fold, Xs[s : s + 256]) for s in range(0, len(Xs), 256)]
            )
            probas.append(align_proba(p, est.classes_, model.classes_))
    return mix(probas, model.weights_)


def median_update_ms(
    clf: PlaceClassifier, ranges: np.ndarray, old: bool, poses: np.ndarray | None = None
) -> float:
    online = clf.online()
    if old:
        filt = online._filter
        filt._mixture = lambda row: sklearn_mixture(filt.model, row)
    times = np.empty(len(ranges))
    for i, r in enumerate(ranges):
        pose = None if poses is None else poses[i]
        t0 = time.perf_counter()
        online.update(r, pose=pose)
        times[i] = time.perf_counter() - t0
    return float(np.median(times) * 1e3)


def median_push_ms(
    clf: PlaceClassifier,
    ranges: np.ndarray,
    steps: np.ndarray,
    lag_m: float,
    poses: np.ndarray | None = None,
) -> float:
    """Median ms per scan of the online path with everything on: running per-domain
    standardisation (``align="standardise"``) and the fixed-lag posteriors (``push`` with
    ``lag_m``), fed the log's own steps (and poses, for a model with the trail)."""
    online = clf.online(lag_m=lag_m, align="standardise")
    times = np.empty(len(ranges))
    for i, (r, d) in enumerate(zip(ranges, steps, strict=True)):
        pose = None if poses is None else poses[i]
        t0 = time.perf_counter()
        online.push(r, None if np.isnan(d) else float(d), pose=pose)
        times[i] = time.perf_counter() - t0
    return float(np.median(times) * 1e3)


def best_rates(fns: dict, n: int, trials: int) -> dict[str, tuple[float, float]]:
    """Scans/s (wall clock) and CPU microseconds per scan (all threads of this process) of
    each callable (n scans per call): the best of ``trials`` interleaved trials, so that load
    from other jobs hits every variant alike. On a shared machine the CPU time is the steadier
    figure: ``cores * 1e6 / cpu_us`` is what the cores would give if they were free."""
    best = {k: (0.0, float("inf")) for k in fns}
    for _ in range(trials):
        for name, fn in fns.items():
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            rate = n / (time.perf_counter() - t0)
            cpu = 1e6 * (time.process_time() - c0) / n
            best[name] = (max(best[name][0], rate), min(best[name][1], cpu))
    return best


def train_model(
    scale: float, path: Path | None = None, laser: str = "intel", trail: bool = False
) -> PlaceClassifier:
    """dbmm-learned on the simulated fr-synthetic suite in the layout of ``laser`` (a
    ``placelab simulate --sensor`` preset; with ``trail``, its trees on the trail block too),
    or the model file ``path`` when it exists (a trained model is saved there)."""
    if path is not None and path.exists():
        print(f"model: {path} (loaded)")
        return PlaceClassifier.load(path)
    train = ScanSet.concat(simulate_suite("fr-synthetic", laser=laser, scale=scale).values())
    t0 = time.perf_counter()
    cfg = default_feature_config("dbmm-learned", trail=trail)
    clf = PlaceClassifier("dbmm-learned", feature_config=cfg, random_state=0).fit(train)
    what = "dbmm-learned with the trail" if trail else "dbmm-learned"
    print(f"trained {what} on {len(train)} simulated scans (scale {scale}) in "
          f"{time.perf_counter() - t0:.1f} s")  # fmt: skip
    if path is not None:
        clf.save(path)
    return clf


def _chunk(clf: PlaceClassifier, scans: ScanSet) -> int:
    clf.predict_proba(scans)
    return len(scans)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=0.3, help="simulated training suite scale")
    ap.add_argument("--repeat", type=int, default=20, help="copies of the log for batch")
    ap.add_argument("--jobs", type=int, default=2, help="threads / processes for the batch")
    ap.add_argument("--trials", type=int, default=5, help="interleaved trials per batch figure")
    ap.add_argument("--log", type=Path, default=LOG)
    ap.add_argument(
        "--budgets",
        default="",
        help="comma-separated reduced-set budgets (centres per SVM fold) to measure: speed, "
        "posterior change on the log, F-bar on a held-out simulated building",
    )
    ap.add_argument(
        "--model", type=Path, default=None,
        help="model file: loaded when it exists, else trained as above and saved there",
    )  # fmt: skip
    ap.add_argument("--lag", type=float, default=2.0, help="lag (m) of the everything-on figure")
    ap.add_argument("--trail", action="store_true", help="the model's trees read the trail too")
    args = ap.parse_args()
    print(f"cores: {os.cpu_count()}, load average: {os.getloadavg()[0]:.1f}")
    clf = train_model(args.scale, args.model, trail=args.trail)
    print(f"features: {clf.feature_config.describe()}")
    for name, est in clf.estimator_.named_estimators_.items():
        if hasattr(est, "runtime"):
            print(f"  {name}: {est.runtime().folds[0].support_vectors.shape[0]} support vectors")
        elif hasattr(est, "trees_"):  # the boosted trees
            print(f"  {name}: {est.trees_['roots'].size} trees, {est.trees_['leaf'].size} nodes")
        else:  # the scan encoder
            sizes = [w.shape[0] for w in est.coefs_] + [est.coefs_[-1].shape[1]]
            print(f"  {name}: MLP {' -> '.join(map(str, sizes))}")
    log = read_scans(args.log)
    ranges = np.asarray(log.ranges)
    print(f"log: {args.log.name}, {len(log)} scans, {ranges.shape[1]} beams")

    # equal numbers (online = batch; runtime = scikit-learn), then the timings. Every path
    # gets the metres between scans the batch path uses (from the log's poses, else time x
    # the training speed), so that like is compared with like.
    steps = _steps(clf, log)
    poses = trail_poses(log)
    online = clf.online()
    post = np.vstack([
        online.update(r, None if np.isnan(d) else float(d), pose=None if poses is None else p)
        for r, d, p in zip(ranges, steps, poses if poses is not None else steps, strict=True)
    ])  # fmt: skip
    batch = clf.predict_proba(log)
    X = clf._features(log, None)
    est = clf.estimator_
    ref = est._filter(sklearn_mixture(est, X), run_codes(None, len(X)), steps)[:, clf._perm]
    checks = {
        "online - batch": float(np.abs(post - batch).max()),
        "runtime - scikit-learn": float(np.abs(batch - ref).max()),
    }
    print(f"max |online - batch| {checks['online - batch']:.1e}, "
          f"max |runtime - scikit-learn| {checks['runtime - scikit-learn']:.1e} "
          f"(metres between scans from {_step_source(log)})")  # fmt: skip

    for label, old in (("scikit-learn (old)", True), ("runtime (new)", False)):
        median_update_ms(clf, ranges[:50], old, poses)  # warm-up (numba, caches)
        ms = median_update_ms(clf, ranges, old, poses)
        print(f"online update, {label}: median {ms:.3f} ms/scan")
    median_push_ms(clf, ranges[:50], steps[:50], args.lag, poses)  # warm-up
    print(f"online push, everything on (align standardise, lag {args.lag:g} m): median "
          f"{median_push_ms(clf, ranges, steps, args.lag, poses):.3f} ms/scan")  # fmt: skip

    big = ScanSet.concat([log.with_runs(np.full(len(log), f"copy{i}")) for i in range(args.repeat)])
    Xb = clf._features(big, None)
    codes = run_codes(np.asarray(big.runs), len(big))
    big_steps = _steps(clf, big)
    prev = est._filter(previous_mixture(est, Xb), codes, big_steps)[:, clf._perm]
    now = clf.predict_proba(big)
    threads = clf.predict_proba(big, n_jobs=args.jobs)
    checks["current - previous"] = float(np.abs(now - prev).max())
    checks[f"{args.jobs} threads - 1"] = float(np.abs(threads - now).max())
    print(f"batch of {len(big)} scans: max |current - previous| "
          f"{checks['current - previous']:.1e}, max |{args.jobs} threads - 1| "
          f"{checks[f'{args.jobs} threads - 1']:.1e}")  # fmt: skip

    def previous() -> None:  # the whole batch path with the previous SVM evaluation
        X = clf._features(big, None)
        est._filter(previous_mixture(est, X), codes, _steps(clf, big))

    rates = best_rates(
        {
            "previous evaluation, 1 thread": previous,
            "current, 1 thread": lambda: clf.predict_proba(big),
            f"current, n_jobs={args.jobs} threads": lambda: clf.predict_proba(
                big, n_jobs=args.jobs
            ),
        },
        len(big),
        args.trials,
    )
    print(f"batch classification (PlaceClassifier.predict_proba, features included), best of "
          f"{args.trials}, load {os.getloadavg()[0]:.1f}:")  # fmt: skip
    base = rates["previous evaluation, 1 thread"][0]
    for name, (r, cpu) in rates.items():
        print(f"  {name:<34} {r:>9,.0f} scans/s  ({r / base:.2f} x previous)  CPU {cpu:5.1f} "
              f"us/scan")  # fmt: skip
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
        print(f"  {args.jobs} processes (joblib, warm pool; model transfer included): "
              f"{n / (time.perf_counter() - t0):,.0f} scans/s")  # fmt: skip
    parts_rates = best_rates(
        {
            "features alone": lambda: clf._features(big, None),
            "mixture, scikit-learn": lambda: sklearn_mixture(est, Xb),
            "mixture, previous evaluation": lambda: previous_mixture(est, Xb),
            "mixture, current, 1 thread": lambda: est.mixture_proba(Xb),
            f"mixture, current, {args.jobs} threads": lambda: _jobs_mixture(est, Xb, args.jobs),
        },
        len(big),
        max(1, args.trials // 2),
    )
    for name, (r, cpu) in parts_rates.items():
        print(f"  {name:<34} {r:>9,.0f} scans/s  CPU {cpu:5.1f} us/scan")
    if args.budgets:
        budgets(clf, log, big, [int(b) for b in args.budgets.split(",")], args)
    failed = {k: v for k, v in checks.items() if not v <= TOLERANCE}
    if failed:
        print(
            f"FAILED: paths that must agree to {TOLERANCE:g} differ: "
            + ", ".join(f"max |{k}| {v:.1e}" for k, v in failed.items()),
            file=sys.stderr,
        )
        sys.exit(1)
    print(f"equality checks hold to {TOLERANCE:g}: " + ", ".join(checks))


def budgets(
    clf: PlaceClassifier, log: ScanSet, big: ScanSet, sizes: list[int], args: argparse.Namespace
) -> None:
    """The reduced-set approximation (placelab.models.reduced_set) at each budget against the
    exact runtime in the same run: batch scans/s, the largest posterior change and the label
    agreement on the real log (no labels used), and F-bar on a held-out simulated building
    (another seed and style than the training suite; the only labels looked at)."""
    held = simulate_building("compact", seed=101, n_runs=2, laser="intel", scale=args.scale)
    names = list(clf.classes_)
    y = np.array([names.index(c) if c in names else -1 for c in held.label_names])

    def fbar() -> float:
        pred = clf.predict(held)
        return classification_metrics(y, [names.index(c) for c in pred], names).f_bar

    exact_log, exact_f = clf.predict_proba(log), fbar()
    exact_lab = clf.decide(exact_log)
    fns = {"exact, 1 thread": lambda: clf.predict_proba(big)}
    for b in sizes:
        fns[f"budget {b}, 1 thread"] = _in_budget(b, lambda: clf.predict_proba(big))
        fns[f"budget {b}, {args.jobs} threads"] = _in_budget(
            b, lambda: clf.predict_proba(big, n_jobs=args.jobs)
        )
    for b in sizes:  # build the reduced folds before timing (k-means once per budget)
        fns[f"budget {b}, 1 thread"]()
    rates = best_rates(fns, len(big), args.trials)
    print(f"reduced-set SVMs (PlaceClassifier.predict_proba, features included), best of "
          f"{args.trials}, load {os.getloadavg()[0]:.1f}; held-out simulated building: "
          f"{len(held)} scans, exact F-bar {exact_f:.1f}:")  # fmt: skip
    base = rates["exact, 1 thread"][0]
    print(f"  {'exact, 1 thread':<26} {base:>9,.0f} scans/s  (1.00 x exact)  CPU "
          f"{rates['exact, 1 thread'][1]:5.1f} us/scan")  # fmt: skip
    for b in sizes:
        with reduced_set(b):
            p = clf.predict_proba(log)
            f = fbar()
        agree = 100.0 * float(np.mean(clf.decide(p) == exact_lab))
        for name in (f"budget {b}, 1 thread", f"budget {b}, {args.jobs} threads"):
            r, cpu = rates[name]
            print(f"  {name:<26} {r:>9,.0f} scans/s  ({r / base:.2f} x exact)  CPU {cpu:5.1f} "
                  f"us/scan")  # fmt: skip
        print(f"    F-bar {f:.1f} ({f - exact_f:+.1f} points), on the log: max |p - exact| "
              f"{np.abs(p - exact_log).max():.3f}, labels as exact {agree:.1f} %")  # fmt: skip
        ranges = np.asarray(log.ranges)
        with reduced_set(b):
            median_update_ms(clf, ranges[:50], False)
            print(f"    online update: median {median_update_ms(clf, ranges, False):.3f} ms/scan")


def _in_budget(budget: int, fn):
    def run() -> None:
        with reduced_set(budget):
            fn()

    return run


def _steps(clf: PlaceClassifier, scans: ScanSet) -> np.ndarray:
    """Metres driven into each scan as the batch path takes them (NaN: unknown)."""
    d = known_steps(scans, clf.metadata.speed)
    return np.full(len(scans), np.nan) if d is None else d


def _step_source(scans: ScanSet) -> str:
    return "the poses" if np.isfinite(scans.steps()).any() else "time x the training speed"


def _jobs_mixture(est, X: np.ndarray, n_jobs: int) -> np.ndarray:
    with batch_jobs(n_jobs):
        return est.mixture_proba(X)


if __name__ == "__main__":
    main()
