"""Simulator throughput: ray casting (scans/s per core) against a naive caster, and suite timing.

Run: ``python benchmarks/bench_sim.py [--scans 4000] [--skip-suite]``. Prints:

* scans/s of the fast segment-world caster (numba, uniform grid + DDA) for 360-beam scans
  along a real trajectory in a procedural building of about 40 x 60 m, on 1 thread and on all
  threads, against the naive caster (every beam against every wall, vectorised NumPy) in the
  same run;
* scans/s of the occupancy-grid caster on the same building rasterised at 0.05 m;
* the time to generate the whole ``fr-synthetic`` suite, clean (``Realism.none()``) and
  domain-randomised (the default), and the default suite's size per building.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numba
import numpy as np

from placelab.sim import LaserConfig, Realism, drive, generate_building, simulate_suite
from placelab.sim.raycast import build_index, cast_grid, cast_naive, cast_world
from placelab.sim.world import rasterise_free


def _rate(fn, n: int, repeat: int = 3) -> float:  # type: ignore[no-untyped-def]
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return n / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scans", type=int, default=4000)
    ap.add_argument("--naive-scans", type=int, default=100)
    ap.add_argument("--skip-suite", action="store_true")
    args = ap.parse_args()

    world = generate_building("hall", seed=7, size=1.5)
    x0, y0, x1, y1 = world.meta["bounds"]
    poses, _ = drive(world, seed=[7, 0], scale=3.0)
    poses = np.resize(poses, (args.scans, 3)) if len(poses) < args.scans else poses[: args.scans]
    angles = LaserConfig().layout.angles
    print(
        f"building: {x1 - x0:.1f} x {y1 - y0:.1f} m, {len(world.segments)} segments, "
        f"{len(world.circles)} circles; {len(poses)} poses, {len(angles)} beams"
    )
    idx = build_index(world.segments, world.circles, cell=0.5)
    cores = os.cpu_count() or 1
    for max_range in (30.0, 81.91):
        cast_world(idx, poses[:10], angles, max_range=max_range)  # compile
        numba.set_num_threads(1)
        one = _rate(lambda mr=max_range: cast_world(idx, poses, angles, max_range=mr), len(poses))
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        alln = _rate(lambda mr=max_range: cast_world(idx, poses, angles, max_range=mr), len(poses))
        sub = poses[: args.naive_scans]
        naive = _rate(
            lambda s=sub, mr=max_range: cast_naive(
                world.segments, world.circles, s, angles, max_range=mr
            ),
            len(sub),
            repeat=1,
        )
        fast = cast_world(idx, sub, angles, max_range=max_range)
        ref = cast_naive(world.segments, world.circles, sub, angles, max_range=max_range)
        agree = np.allclose(fast, ref, atol=1e-9)
        print(
            f"segment world, max range {max_range:5.2f} m: {one:8.0f} scans/s on 1 thread, "
            f"{alln:8.0f} scans/s on {numba.config.NUMBA_NUM_THREADS} threads ({cores} cores); "
            f"naive {naive:6.1f} scans/s -> x{one / naive:.0f} per core; "
            f"same ranges: {agree}"
        )

    free, origin = rasterise_free(world.free_space, world.circles, world.free_space.bounds, 0.05)
    occ = ~free
    cast_grid(occ, 0.05, origin, poses[:10], angles, max_range=30.0)
    numba.set_num_threads(1)
    g1 = _rate(lambda: cast_grid(occ, 0.05, origin, poses, angles, max_range=30.0), len(poses))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    gn = _rate(lambda: cast_grid(occ, 0.05, origin, poses, angles, max_range=30.0), len(poses))
    print(
        f"occupancy grid {occ.shape[1]} x {occ.shape[0]} cells at 0.05 m: {g1:8.0f} scans/s on "
        f"1 thread, {gn:8.0f} scans/s on {numba.config.NUMBA_NUM_THREADS} threads"
    )

    if not args.skip_suite:
        # the clean simulator and the default (domain-randomised) one, in the same run;
        # keyframed runs keep fewer scans, so the rate per simulated pose is printed too
        for label, realism in (("Realism.none()", Realism.none()), ("Realism()", Realism())):
            t = time.perf_counter()
            suite = simulate_suite("fr-synthetic", seed=0, realism=realism)
            dt = time.perf_counter() - t
            total = sum(len(s) for s in suite.values())
            print(
                f"fr-synthetic suite, {label}: {total} scans in {dt:.1f} s "
                f"({total / dt:.0f} scans/s, {numba.config.NUMBA_NUM_THREADS} threads)"
            )
        for name, s in suite.items():
            for run, counts in s.class_counts().items():
                n = sum(counts.values())
                share = ", ".join(f"{c} {v / n:.0%}" for c, v in counts.items())
                print(f"  {run:18s} {n:6d} scans: {share}")
            del name


if __name__ == "__main__":
    main()
