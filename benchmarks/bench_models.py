"""Speed of the laser DBMM preset: fit time against training size, prediction throughput and
online update latency (base classifiers + fusion; feature extraction is benchmarked by the
features package).

Data: synthetic 50-d features (39 "B" + 11 "P" columns) of a sticky Markov chain of 4 place
classes in runs of 2000 scans, class means + Gaussian noise tuned so that a single SVM is
~80-90 % right (the overlap sets the number of support vectors, which drives SVM cost).

Run: python benchmarks/bench_models.py [--sizes 5000 20000 60000] [--max-n N] [--cv K]
     [--suite-scale 5 --exact-sizes 10000 --jobs 2 --test-seeds 1 2 3]  (fast training)
     [--learned]  (dbmm-learned's fit CPU against DBMM's; run it with OMP_NUM_THREADS=1
     OPENBLAS_NUM_THREADS=1, or idle BLAS threads spinning on a loaded machine inflate the
     CPU figures)
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from placelab.models import CalibratedSVC, make_model


def synthetic_features(n: int, seed: int = 0, run_length: int = 2000) -> tuple[np.ndarray, ...]:
    """X (n, 50), y (n,), runs (n,): a sticky 4-class Markov chain with noisy class means."""
    rng = np.random.default_rng(seed)
    k = 4
    stay = 0.99
    switch = rng.random(n) > stay
    y = np.empty(n, dtype=np.int64)
    c = 0
    for t in range(n):
        if switch[t] or t % run_length == 0:
            c = int(rng.integers(k))
        y[t] = c
    means = np.random.default_rng(12345).normal(0.0, 0.35, size=(k, 50))  # same for every set
    X = means[y] + rng.normal(0.0, 1.0, size=(n, 50))
    runs = np.arange(n) // run_length
    return X, y, runs


def timed(fn, *args, **kw) -> tuple[float, object]:
    t0 = time.perf_counter()
    out = fn(*args, **kw)
    return time.perf_counter() - t0, out


def fast_training(
    scale: float,
    exact_sizes: list[int],
    n_jobs: int,
    test_scale: float,
    test_seeds: list[int],
    svm_params: dict[str, int | str] | None = None,
    run_exact: bool = True,
) -> None:
    """dbmm-learned on the simulated fr-synthetic suite (Intel layout), held out: the suite
    simulated with other seeds (``test_seeds``, each its own held-out set); the default
    (solver="auto", thinned rows above DEFAULT_MAX_SAMPLES) on the whole training set against
    the exact path on evenly thinned training sets of ``exact_sizes`` rows (the same data),
    F-bar (%) on each held-out set and their mean. ``svm_params`` (e.g. ``{"max_samples":
    5000}``) are set on the three SVMs of the subset runs."""
    from placelab.classifier import PlaceClassifier
    from placelab.models.base import DEFAULT_MAX_SAMPLES, thin_rows
    from placelab.models.learned import macro_f
    from placelab.scan import ScanSet
    from placelab.sim import simulate_suite

    t0 = time.perf_counter()
    train = ScanSet.concat(simulate_suite("fr-synthetic", laser="intel", scale=scale).values())
    # held out: the same suite's buildings generated with other seeds (other layouts, runs)
    tests = [
        ScanSet.concat(
            simulate_suite("fr-synthetic", laser="intel", scale=test_scale, seed=s).values()
        )
        for s in test_seeds
    ]
    print(f"suite scale {scale}: {len(train)} training scans; held out (seeds {test_seeds}, "
          f"scale {test_scale}): {[len(t) for t in tests]} scans (simulated in "
          f"{time.perf_counter() - t0:.0f} s); n_jobs={n_jobs}, load {os.getloadavg()[0]:.1f}",
          flush=True)  # fmt: skip
    feats = PlaceClassifier("dbmm-learned")
    X_train = feats._features(train, None)
    X_tests = [feats._features(t, None) for t in tests]

    def run(label: str, keep: np.ndarray, solver: str) -> None:
        sub = train.select(keep)
        bases = ("svm_b", "svm_p", "svm_bp")
        params = {"n_jobs": n_jobs, **{f"{b}__solver": solver for b in bases}}
        if solver != "exact":
            params |= {f"{b}__{k}": v for b in bases for k, v in (svm_params or {}).items()}
        clf = PlaceClassifier("dbmm-learned", params=params, random_state=0)
        t0, c0 = time.perf_counter(), time.process_time()
        clf.fit(sub, features=X_train[keep])
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        fs = []
        for test, X_test in zip(tests, X_tests, strict=True):
            y_test = np.asarray(test.label_names)
            pred = clf.predict(test, features=X_test)
            names = np.unique(y_test)
            idx = np.searchsorted(names, y_test), np.searchsorted(names, pred)
            fs.append(100 * macro_f(*idx, len(names)))
        each = " ".join(f"{f:5.1f}" for f in fs)
        print(f"  {label:<34} {len(keep):>7} rows  fit {wall:7.1f} s wall ({cpu:6.1f} s CPU "
              f"in this process)  held-out F-bar {each}  mean {np.mean(fs):5.1f}  load "
              f"{os.getloadavg()[0]:.1f}", flush=True)  # fmt: skip

    y_train = np.asarray(train.labels)
    m = int((svm_params or {}).get("max_samples", DEFAULT_MAX_SAMPLES))
    extra = "".join(f", {k}={v}" for k, v in (svm_params or {}).items() if k != "max_samples")
    for n in exact_sizes:
        keep = thin_rows(y_train, n)
        if run_exact:
            run(f"exact, thinned to {n}", keep, "exact")
        if n > m:
            run(f"auto (subset {m}{extra}), same rows", keep, "auto")
    run(f"auto (subset {m}{extra}), all rows", np.arange(len(train)), "auto")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--suite-scale", type=float, default=None,
        help="fast-training benchmark on simulate_suite('fr-synthetic', scale=S) instead",
    )  # fmt: skip
    ap.add_argument("--exact-sizes", type=int, nargs="*", default=[10000])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--test-scale", type=float, default=1.0, help="held-out suite scale")
    ap.add_argument("--test-seeds", type=int, nargs="+", default=[1], help="held-out seeds")
    ap.add_argument(
        "--no-exact", action="store_true", help="skip the exact fits (subset runs only)"
    )
    ap.add_argument(
        "--svm", nargs="*", default=[], metavar="NAME=INT",
        help="CalibratedSVC parameters of the subset runs, e.g. max_samples=5000 subset_c=scaled",
    )  # fmt: skip
    ap.add_argument("--sizes", type=int, nargs="+", default=[5000, 20000, 60000])
    ap.add_argument("--max-n", type=int, default=None, help="skip sizes above this")
    ap.add_argument("--cv", type=int, default=5, help="DBMM out-of-fold folds (preset: 5)")
    ap.add_argument("--test-n", type=int, default=5000, help="rows for prediction throughput")
    ap.add_argument(
        "--run-length", type=int, default=2000, help="scans per training run (runs = n / this)"
    )
    ap.add_argument("--online-n", type=int, default=500, help="scans for online latency")
    ap.add_argument(
        "--svm-only",
        action="store_true",
        help="time only the calibrated SVM on B (the unit of DBMM's fit cost)",
    )
    ap.add_argument(
        "--learned",
        action="store_true",
        help="also fit dbmm-learned on the same data and print its fit CPU time against DBMM's",
    )
    args = ap.parse_args()
    if args.suite_scale is not None:
        svm = {k: int(v) if v.isdigit() else v for k, v in (a.split("=", 1) for a in args.svm)}
        fast_training(
            args.suite_scale, args.exact_sizes, args.jobs, args.test_scale, args.test_seeds, svm,
            not args.no_exact,
        )  # fmt: skip
        return
    sizes = [n for n in args.sizes if args.max_n is None or n <= args.max_n]
    print(f"cores: {os.cpu_count()}, load average: {os.getloadavg()[0]:.1f}")
    Xt, yt, rt = synthetic_features(args.test_n, seed=99)
    header = (
        f"{'n_train':>8} {'svm_B fit s':>11} {'DBMM fit s':>10} {'n_SV(B)':>8} "
        f"{'predict scans/s':>15} {'acc SVM-B':>9} {'acc DBMM':>8} {'online ms/scan':>14}"
    )
    print(header)
    for n in sizes:
        X, y, runs = synthetic_features(n, seed=n, run_length=args.run_length)
        # One calibrated SVM on B alone: the unit of cost (DBMM = 2 SVMs x (1 + folds) fits).
        t_svm, svm = timed(CalibratedSVC(random_state=0).fit, X[:, :39], y)
        n_sv = int(svm.model_[-1].calibrated_classifiers_[0].estimator.n_support_.sum())
        if args.svm_only:
            t_pred, _ = timed(svm.predict_proba, Xt[:, :39])
            print(
                f"{n:>8} {t_svm:>11.1f} {'-':>10} {n_sv:>8} {args.test_n / t_pred:>15.0f} "
                f"(SVM-B alone)  load {os.getloadavg()[0]:.1f}",
                flush=True,
            )
            continue
        model = make_model("dbmm", random_state=0, cv=args.cv)
        t_fit, _ = timed(model.fit, X, y, runs)
        if args.learned:
            # CPU seconds of this process (the fits run in-process, single-threaded SVMs) are
            # what the two models cost, whatever else the shared machine runs; both models are
            # fitted twice, alternating, and the smaller figure of each is kept.
            cpu = {"dbmm": [], "dbmm-learned": []}
            for _ in range(2):
                for name in cpu:
                    c0 = time.process_time()
                    make_model(name, random_state=0, cv=args.cv).fit(X, y, runs)
                    cpu[name].append(time.process_time() - c0)
            c_d, c_l = min(cpu["dbmm"]), min(cpu["dbmm-learned"])
            learned = make_model("dbmm-learned", random_state=0, cv=args.cv).fit(X, y, runs)
            acc_l = float(np.mean(learned.predict(Xt, rt) == yt))
            print(
                f"{n:>8} CPU s: DBMM {c_d:.1f}, dbmm-learned {c_l:.1f} = {c_l / c_d:.2f} x "
                f"(runs: {len(np.unique(runs))}); acc dbmm-learned {acc_l:.3f}  "
                f"load {os.getloadavg()[0]:.1f}",
                flush=True,
            )
        t_pred, post = timed(model.predict_proba, Xt, rt)
        acc_dbmm = float(np.mean(model.classes_[post.argmax(axis=1)] == yt))
        acc_svm = float(np.mean(svm.predict(Xt[:, :39]) == yt))
        filt = model.online()
        lat = []
        for i in range(args.online_n):
            t0 = time.perf_counter()
            filt.update(Xt[i])
            lat.append(time.perf_counter() - t0)
        lat_ms = 1e3 * np.median(lat)
        print(
            f"{n:>8} {t_svm:>11.1f} {t_fit:>10.1f} {n_sv:>8} {args.test_n / t_pred:>15.0f} "
            f"{acc_svm:>9.3f} {acc_dbmm:>8.3f} {lat_ms:>14.2f}  load {os.getloadavg()[0]:.1f}",
            flush=True,
        )
    # Fusion alone (eq. 3 over a long run, numba): the cost DBMM adds on top of the SVMs.
    from placelab.models import dynamic_posterior

    mix = np.random.default_rng(0).dirichlet([0.5] * 4, size=1_000_000)
    dynamic_posterior(mix[:10])
    t_dyn, _ = timed(dynamic_posterior, mix, time_slice=1, alpha=0.1)
    print(f"eq. 3 filter alone: {1e6 / t_dyn:,.0f} scans/s (1e6 scans, K=4, T=1)")


if __name__ == "__main__":
    main()
