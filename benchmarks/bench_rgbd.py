"""RGB-D: speed of the LBP features and of the Kinect-like renderer, and the Table VI analogue.

Run: ``python benchmarks/bench_rgbd.py`` (speed) or ``python benchmarks/bench_rgbd.py
--accuracy`` (the seed's Table VI on rendered data; a few minutes). ``--help`` for options.

Speed (one core, CPU seconds of this process via ``time.process_time``, best of ``--repeat``,
so that other processes on a busy machine count less; the load average is printed):

- LBP features (grey + depth histograms, P=8, R=1, theta=2, whole image) in frames/s at
  320 x 240 and 640 x 480, against scikit-image's ``local_binary_pattern`` on the same two
  images plus a NumPy histogram (the straightforward implementation) in the same run;
- the renderer in frames/s at both sizes, the noise-free cast alone and with the Kinect
  sensor model.

Accuracy (``--accuracy``): ``--buildings`` rendered buildings (default 3), two runs each of
``--frames`` frames (default 120) at 320 x 240; LBP features for theta 2, 4 and 8; the
``dbmm-rgbd`` preset (calibrated SVM + MLP, entropy weights, temporal term; out-of-fold weights with
``--cv`` folds, default 2 against the preset's 5, for time) and its two members alone (the
fitted base classifiers' probabilities, i.e. SVM and ANN without fusion) and the fused mixture
without the temporal term, under ``--protocols`` (default ``random,lobo``): ``random``, the
seed's ``--splits`` random frame-level 50/50 splits (test frames keep their run and time
order, so the temporal term runs over the test frames of each run); ``runs``, train on run 0
and test on run 1 of every building; ``lobo``, leave one building out. Prints mean and
standard deviation of the accuracy (%). ``--models 1nn`` adds (or, alone, runs only) a
1-nearest-neighbour classifier on standardised features, a measure of how much a split leaks
(test frames with near-copies in the training set).
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from bench_features import best_cpu_seconds  # noqa: E402  (same folder)
from placelab.features import LBPConfig, depth_to_8bit, lbp_features  # noqa: E402
from placelab.features.lbp import bin_lut  # noqa: E402
from placelab.models import make_model  # noqa: E402
from placelab.scan import FrameSet  # noqa: E402
from placelab.sim import (  # noqa: E402
    KinectConfig,
    drive,
    generate_scene,
    render_frames,
    simulate_rgbd,
)

CFG = LBPConfig(theta=2)


def skimage_features(grey: np.ndarray, depth: np.ndarray, theta: int = 2) -> np.ndarray:
    """The baseline: scikit-image codes on both images, then NumPy histograms."""
    from skimage.feature import local_binary_pattern

    lut, n = bin_lut(8, theta)
    out = np.empty((len(grey), 2 * n))
    for i in range(len(grey)):
        hists = []
        for img, valid in ((grey[i], None), (depth_to_8bit(depth[i]), depth[i] > 0)):
            codes = local_binary_pattern(img, 8, 1, method="default").astype(np.int64)
            c = codes if valid is None else codes[valid]
            h = np.bincount(lut[c.ravel()], minlength=n).astype(float)
            hists.append(h / max(h.sum(), 1.0))
        out[i] = np.concatenate(hists)
    return out


def speed(repeat: int, n_frames: int) -> None:
    print(f"load average: {os.getloadavg()[0]:.2f} (2 cores)")
    scene = generate_scene(0)
    poses, _ = drive(scene.world, seed=[0, 0, 1])
    poses = poses[:: max(len(poses) // n_frames, 1)][:n_frames]
    for w, h in ((320, 240), (640, 480)):
        cam = KinectConfig(width=w, height=h)
        render_frames(scene, poses[:2], cam)  # compile / load the kernels
        render_frames(scene, poses[:2], cam, noise=False)
        t_cast = best_cpu_seconds(
            lambda cam=cam: render_frames(scene, poses, cam, noise=False), repeat
        )
        t_all = best_cpu_seconds(lambda cam=cam: render_frames(scene, poses, cam), repeat)
        grey, depth = render_frames(scene, poses, cam)
        lbp_features((grey[:1], depth[:1]), CFG)
        t_lbp = best_cpu_seconds(lambda g=grey, d=depth: lbp_features((g, d), CFG), repeat)
        n_sk = max(len(grey) // 4, 2)
        g_sk, d_sk = grey[:n_sk], depth[:n_sk]
        t_sk = best_cpu_seconds(lambda g=g_sk, d=d_sk: skimage_features(g, d), 1)
        ours = lbp_features((g_sk, d_sk), CFG)
        same = np.allclose(ours, skimage_features(grey[:n_sk], depth[:n_sk]), atol=1e-12)
        n = len(poses)
        print(
            f"{w}x{h}: render {n / t_all:7.1f} frames/s (cast only {n / t_cast:7.1f}); "
            f"LBP grey+depth {n / t_lbp:7.1f} frames/s vs scikit-image {n_sk / t_sk:6.1f} "
            f"frames/s (x{(n / t_lbp) / (n_sk / t_sk):.1f}; histograms equal: {same})"
        )


def _fit_eval(
    X: np.ndarray,
    y: np.ndarray,
    runs: np.ndarray,
    train: np.ndarray,
    test: np.ndarray,
    seed: int,
    cv: int,
    models: list[str],
) -> dict[str, float]:
    yt = y[test]
    out: dict[str, float] = {}
    if "dbmm" in models:
        model = make_model("dbmm-rgbd", random_state=seed, cv=cv)
        model.fit(X[train], y[train], runs=runs[train])
        out["dbmm"] = float((model.predict(X[test], runs=runs[test]) == yt).mean())
        classes = np.asarray(model.classes_)
        for name, p in model.base_proba(X[test]).items():
            out[name] = float((classes[np.argmax(p, axis=1)] == yt).mean())
        mix = model.mixture_proba(X[test])
        out["mixture (T=0)"] = float((classes[np.argmax(mix, 1)] == yt).mean())
    if "1nn" in models:
        # the nearest training frame's label: high when test frames have near-copies (their
        # neighbours in time) in the training set, i.e. a measure of the split's leak
        from sklearn.neighbors import KNeighborsClassifier
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        knn = make_pipeline(StandardScaler(), KNeighborsClassifier(1)).fit(X[train], y[train])
        out["1-nn"] = float((knn.predict(X[test]) == yt).mean())
    return out


PROTOCOLS = {
    "random": "random 50/50 frame splits",
    "runs": "train on run 0, test on run 1 of every building",
    "lobo": "leave one building out",
}


def _splits(
    protocol: str, n: int, runs: np.ndarray, building: np.ndarray, splits: int, seed: int
) -> list[tuple[np.ndarray, np.ndarray]]:
    """(train, test) index pairs of a protocol; indices sorted, so runs stay in time order."""
    if protocol == "random":
        rng = np.random.default_rng(seed)
        out = []
        for _ in range(splits):
            perm = rng.permutation(n)
            out.append((np.sort(perm[: n // 2]), np.sort(perm[n // 2 :])))
        return out
    if protocol == "runs":
        first = np.char.endswith(runs.astype(str), "/run-0")
        return [(np.flatnonzero(first), np.flatnonzero(~first))]
    return [
        (np.flatnonzero(building != b), np.flatnonzero(building == b)) for b in np.unique(building)
    ]


def accuracy(
    n_buildings: int,
    frames: int,
    splits: int,
    seed: int,
    cv: int,
    protocols: list[str],
    models: list[str],
    thetas: tuple[int, ...] = (2, 4, 8),
) -> None:
    t0 = time.perf_counter()
    data = simulate_rgbd(n_buildings, seed=seed, frames_per_run=frames, size=(320, 240))
    fs = FrameSet.concat(data.values())
    y = fs.labels
    keep = y >= 0
    building = np.array([r.split("/")[0] for r in fs.runs])
    print(
        f"{len(fs)} frames from {n_buildings} buildings ({time.perf_counter() - t0:.0f} s); "
        f"classes: " + ", ".join(f"{c} {int((y == k).sum())}" for k, c in enumerate(fs.class_names))
    )
    # frames are stored run by run in time order, which the temporal term relies on
    fs = fs.select(np.flatnonzero(keep))
    y, runs, building = fs.labels, fs.runs, building[keep]
    rows = []
    for theta in thetas:
        t1 = time.perf_counter()
        X = lbp_features(fs, LBPConfig(theta=theta))
        res: dict[str, dict[str, list[float]]] = {}
        for prot in protocols:
            for s, (train, test) in enumerate(_splits(prot, len(y), runs, building, splits, seed)):
                for k, v in _fit_eval(X, y, runs, train, test, s, cv, models).items():
                    res.setdefault(prot, {}).setdefault(k, []).append(v)
        rows.append((theta, X.shape[1], res))
        print(f"theta={theta}: {X.shape[1]} features, {time.perf_counter() - t1:.0f} s", flush=True)
    for prot in protocols:
        names = list(rows[0][2][prot])
        n = len(rows[0][2][prot][names[0]])
        print(f"\n{PROTOCOLS[prot]} (x{n}): accuracy % mean +- std")
        print("| theta | features | " + " | ".join(names) + " |")
        print("|---|---|" + "---|" * len(names))
        for theta, n_feat, res in rows:
            cells = [
                f"{100 * np.mean(res[prot][k]):.1f} +- {100 * np.std(res[prot][k]):.1f}"
                for k in names
            ]
            print(f"| {theta} | {n_feat} | " + " | ".join(cells) + " |")
    print(f"\ntotal {time.perf_counter() - t0:.0f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--accuracy", action="store_true", help="run the Table VI analogue")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--frames-speed", type=int, default=60, help="frames per speed test")
    ap.add_argument("--buildings", type=int, default=3)
    ap.add_argument("--frames", type=int, default=120, help="frames per run (accuracy)")
    ap.add_argument("--splits", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cv", type=int, default=2, help="DBMM out-of-fold folds (preset: 5)")
    ap.add_argument(
        "--protocols",
        default="random,lobo",
        help=f"comma-separated, of {', '.join(PROTOCOLS)} (default: random,lobo)",
    )
    ap.add_argument(
        "--models",
        default="dbmm",
        help="comma-separated: dbmm (dbmm-rgbd and its members), 1nn (nearest training frame)",
    )
    ap.add_argument("--thetas", default="2,4,8", help="comma-separated uniformity thresholds")
    a = ap.parse_args()
    if a.accuracy:
        prots = [p.strip() for p in a.protocols.split(",") if p.strip()]
        bad = [p for p in prots if p not in PROTOCOLS]
        if bad:
            ap.error(f"unknown protocols {bad}; expected some of {list(PROTOCOLS)}")
        models = [m.strip() for m in a.models.split(",") if m.strip()]
        if not models or any(m not in ("dbmm", "1nn") for m in models):
            ap.error(f"--models: expected some of dbmm, 1nn, got {a.models!r}")
        thetas = tuple(int(t) for t in a.thetas.split(","))
        accuracy(a.buildings, a.frames, a.splits, a.seed, a.cv, prots, models, thetas)
    else:
        speed(a.repeat, a.frames_speed)


if __name__ == "__main__":
    main()
