"""Speed of the 50 B & P features on one core: batch and one scan at a time, vs plain NumPy.

Run: ``python benchmarks/bench_features.py`` (``--help`` for options). Prints, for 361-beam
(-90..+90 deg, 0.5 deg) and 360-beam (full circle, 1 deg) scans:

- batch throughput of the compiled kernel (scans/s, us/scan) on one thread,
- one scan at a time through a ``FeatureExtractor`` (us/scan, Python call included),
- the plain vectorised NumPy implementation (scans/s) and the kernel's speed-up over it,
- optionally (``--parallel``) the threaded batch on every core,
- the first-call cost in a fresh process: compiling the kernels (empty numba cache) and
  loading them from the cache.

Scans: random ranges (uniform 0.5..20 m; every pair a "gap", worst case for nothing) and, when
../shared/datasets-raw is there, real CARMEN scans (Radish logs). Times are CPU seconds of
this process (``time.process_time``), best of ``--repeat`` runs, so that other processes on a
busy machine count less; the load average is printed alongside.
"""

from __future__ import annotations

import os

# one core: must be set before numba is imported (OPENBLAS_* do not matter for numba kernels)
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse
import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from placelab.features import FeatureExtractor  # noqa: E402
from placelab.features.numpy_impl import compute_features_numpy  # noqa: E402
from placelab.scan import BeamLayout  # noqa: E402

RANGE_MAX = 81.91
LAYOUTS = {
    361: BeamLayout.from_degrees(-90.0, 0.5, 361),
    360: BeamLayout.from_fov(360.0, 360),
}
# real logs of each beam count (the 360-beam logs are 180 deg at 0.5 deg, not cyclic)
REAL_LOGS = {
    361: ["csail-corrected.log.gz", "belgioioso-corrected.log.gz", "seattle-corrected.log.gz"],
    360: ["freiburg-079-corrected.log.gz"],
}


def best_cpu_seconds(fn: Callable[[], object], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def real_scans(root: Path, n_beams: int, m: int) -> tuple[np.ndarray, BeamLayout] | None:
    """``m`` real scans of ``n_beams`` beams (the logs tiled), with their layout."""
    from placelab.io import read_scans

    paths = [root / name for name in REAL_LOGS[n_beams] if (root / name).exists()]
    if not paths:
        return None
    sets = [read_scans(p) for p in paths]
    ranges = np.concatenate([s.ranges for s in sets])
    reps = -(-m // len(ranges))
    return np.ascontiguousarray(np.tile(ranges, (reps, 1))[:m]), sets[0].layout


def first_call_seconds(cache_dir: str) -> dict[str, float]:
    """Import and first-call times of the kernel in a fresh process with ``cache_dir``."""
    code = (
        "import time, json; t0 = time.perf_counter()\n"
        "import numpy as np\n"
        "from placelab.features import compute_features\n"
        "from placelab.scan import BeamLayout\n"
        "t1 = time.perf_counter()\n"
        "compute_features(np.ones((2, 361)), BeamLayout.from_degrees(-90, 0.5, 361), 0, 81.91)\n"
        "t2 = time.perf_counter()\n"
        "print(json.dumps({'import': t1 - t0, 'first_call': t2 - t1}))\n"
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir, PYTHONPATH=str(REPO / "src"))
    res = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(res.stdout.strip().splitlines()[-1])


def bench_layout(name: str, ranges: np.ndarray, layout: BeamLayout, args: argparse.Namespace):
    fx = FeatureExtractor(layout, 0.0, RANGE_MAX)
    fx.batch(ranges[:4])  # compile / load outside the timing
    m = len(ranges)
    t_batch = best_cpu_seconds(lambda: fx.batch(ranges), args.repeat)
    n_one = min(m, args.single)
    t_one = best_cpu_seconds(lambda: [fx(ranges[i]) for i in range(n_one)], args.repeat)
    n_np = min(m, args.numpy_scans)
    compute_features_numpy(ranges[:8], layout, 0.0, RANGE_MAX)
    t_np = best_cpu_seconds(
        lambda: compute_features_numpy(ranges[:n_np], layout, 0.0, RANGE_MAX),
        max(1, args.repeat // 2),
    )
    batch_rate = m / t_batch
    np_rate = n_np / t_np
    print(
        f"{name:<28} batch {batch_rate:>9,.0f} scans/s ({1e6 * t_batch / m:5.2f} us/scan)  "
        f"one-at-a-time {1e6 * t_one / n_one:5.2f} us/scan  "
        f"numpy {np_rate:>7,.0f} scans/s  speed-up x{batch_rate / np_rate:.1f}"
    )
    if args.parallel:
        import numba

        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        fx.batch(ranges[:4096], parallel=True)
        t0 = time.perf_counter()
        fx.batch(ranges, parallel=True)
        wall = time.perf_counter() - t0
        print(
            f"{'':<28} parallel batch on {numba.get_num_threads()} threads: {m / wall:,.0f} scans/s"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scans", type=int, default=100_000, help="scans per batch")
    ap.add_argument("--single", type=int, default=20_000, help="scans of the one-at-a-time run")
    ap.add_argument("--numpy-scans", type=int, default=10_000, help="scans of the NumPy run")
    ap.add_argument("--repeat", type=int, default=5, help="runs per figure (best is kept)")
    ap.add_argument(
        "--real",
        type=Path,
        default=REPO.parent / "shared" / "datasets-raw" / "radish-carmen-corrected",
        help="folder of the Radish CARMEN logs (skipped when absent)",
    )
    ap.add_argument("--parallel", action="store_true", help="also the threaded batch")
    ap.add_argument("--no-first-call", action="store_true", help="skip the compile-time runs")
    args = ap.parse_args()
    if args.parallel and os.environ["NUMBA_NUM_THREADS"] == "1":
        print("--parallel: set NUMBA_NUM_THREADS to the core count to see a parallel figure")

    print(
        f"placelab features benchmark; load average {os.getloadavg()[0]:.2f}, "
        f"{os.cpu_count()} CPUs, NUMBA_NUM_THREADS={os.environ['NUMBA_NUM_THREADS']}"
    )
    rng = np.random.default_rng(0)
    for n_beams, layout in LAYOUTS.items():
        ranges = rng.uniform(0.5, 20.0, size=(args.scans, n_beams))
        bench_layout(f"{n_beams} beams, random", ranges, layout, args)
        real = real_scans(args.real, n_beams, args.scans) if args.real.is_dir() else None
        if real is not None:
            bench_layout(f"{n_beams} beams, real CARMEN", real[0], real[1], args)

    if not args.no_first_call:
        with tempfile.TemporaryDirectory() as cache:
            cold = first_call_seconds(cache)
            warm = first_call_seconds(cache)
        print(
            f"first call in a fresh process: compile {cold['first_call']:.2f} s "
            f"(empty numba cache), cache load {warm['first_call']:.2f} s; "
            f"import placelab.features {warm['import']:.2f} s"
        )


if __name__ == "__main__":
    main()
