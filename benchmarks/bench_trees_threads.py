"""How long dbmm-learned's trees member takes to fit on one OpenMP thread and on all of them,
on an idle machine and with one core kept busy, and whether the trees are the same.

Usage: python benchmarks/bench_trees_threads.py [--scale S] [--repeat R] [--whole] [--no-load]

The rows: the README default path's training scans (``placelab simulate --sensor intel`` at
``--scale``, seed 0, in a temporary folder), their feature rows as ``placelab train`` computes
them, and the columns the trees member reads (``"HC"``). For each condition (idle; one busy
Python process, the load generator of ``bench_demo.py``) and each thread setting
(``placelab.models.trees.FIT_THREADS`` = 1, the default, or None: OpenMP's own choice, every
core) prints the median wall time of ``--repeat`` fits of ``BoostedTreesClassifier`` with
its defaults, and whether every fit gave the same trees. With ``--whole`` it also times one
``PlaceClassifier("dbmm-learned").fit`` on the same scans per condition and setting (its
members are fitted six times each: five folds and all rows) and compares the trees of its
``gbt`` member with the first setting's. ``os.cpu_count()`` and the load
average are printed with the figures: they are what the figures depend on.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "benchmarks"))

from bench_demo import start_load  # noqa: E402

SETTINGS: tuple[int | None, ...] = (1, None)


@dataclass(frozen=True)
class Timing:
    """Median seconds of one condition and thread setting."""

    condition: str
    threads: int | None
    what: str
    seconds: float
    same_trees: bool


@contextmanager
def fit_threads(threads: int | None) -> Iterator[None]:
    """``placelab.models.trees.FIT_THREADS`` set to ``threads`` inside the block."""
    from placelab.models import trees

    old = trees.FIT_THREADS
    trees.FIT_THREADS = threads
    try:
        yield
    finally:
        trees.FIT_THREADS = old


@contextmanager
def condition(busy: bool) -> Iterator[None]:
    """Idle, or one busy process for the block's duration."""
    load = start_load() if busy else None
    try:
        if load is not None:
            time.sleep(1.0)
        yield
    finally:
        if load is not None:
            load.kill()
            load.wait()


def training_rows(scale: float) -> tuple[object, np.ndarray, np.ndarray]:
    """The default path's simulated scans, their feature rows and the trees member's columns
    (M, F), and the class names (M,)."""
    from placelab.classifier import default_feature_config
    from placelab.features import extract_features, subset_indices
    from placelab.io import read_scans
    from placelab.scan import ScanSet

    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(
            [sys.executable, "-m", "placelab", "simulate", "--sensor", "intel", "--scale",
             str(scale), "-o", tmp],
            check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        scans = ScanSet.concat([read_scans(p) for p in sorted(Path(tmp).glob("*.npz"))])
    X = extract_features(scans, default_feature_config("dbmm-learned"))
    cols = subset_indices("HC", X.shape[1])
    return scans, np.ascontiguousarray(X[:, cols]), np.asarray(scans.label_names, dtype=str)


def time_fits(fit: Callable[[], dict[str, np.ndarray]], repeat: int) -> tuple[float, list]:
    """Median wall seconds of ``repeat`` calls of ``fit`` and the trees each returned."""
    secs, trees = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        trees.append(fit())
        secs.append(time.perf_counter() - t0)
    return float(np.median(secs)), trees


def same(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> bool:
    """True when two fits' flat trees are equal array by array."""
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def measure(
    X: np.ndarray, y: np.ndarray, repeat: int, busy_conditions: tuple[bool, ...],
    scans: object = None,
) -> list[Timing]:  # fmt: skip
    """Timings of the trees member (and, with ``scans``, of a whole dbmm-learned fit) for
    every condition of ``busy_conditions`` and every thread setting of :data:`SETTINGS`."""
    from placelab import PlaceClassifier
    from placelab.models.trees import BoostedTreesClassifier

    out: list[Timing] = []
    reference: dict[str, np.ndarray] | None = None
    whole_ref: dict[str, np.ndarray] | None = None  # the whole fit's trees member, first setting
    for busy in busy_conditions:
        name = "one core busy" if busy else "idle"
        for threads in SETTINGS:
            with condition(busy), fit_threads(threads):
                sec, trees = time_fits(
                    lambda: BoostedTreesClassifier(random_state=0).fit(X, y).trees_, repeat
                )
                reference = trees[0] if reference is None else reference
                ok = all(same(reference, t) for t in trees)
                out.append(Timing(name, threads, "trees member", sec, ok))
                if scans is not None:
                    t0 = time.perf_counter()
                    clf = PlaceClassifier("dbmm-learned", random_state=0).fit(scans)  # type: ignore[arg-type]
                    sec = time.perf_counter() - t0
                    est = clf.estimator_
                    member = est.estimators_[list(est.names_).index("gbt")].trees_
                    whole_ref = member if whole_ref is None else whole_ref
                    out.append(Timing(name, threads, "dbmm-learned", sec, same(whole_ref, member)))
    return out


def report(rows: list[Timing]) -> str:
    """The table the script prints."""
    lines = ["condition      | fit           | threads       | seconds | same trees"]
    for r in rows:
        th = "1" if r.threads == 1 else "OpenMP's own"
        lines.append(
            f"{r.condition:14s} | {r.what:13s} | {th:13s} | {r.seconds:7.1f} | {r.same_trees}"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scale", type=float, default=1.0, help="simulate --scale")
    ap.add_argument("--repeat", type=int, default=3, help="fits per setting (median)")
    ap.add_argument("--whole", action="store_true", help="also time whole dbmm-learned fits")
    ap.add_argument("--no-load", action="store_true", help="idle condition only")
    args = ap.parse_args()
    scans, X, y = training_rows(args.scale)
    print(f"{X.shape[0]} rows x {X.shape[1]} columns; {os.cpu_count()} CPUs; "
          f"load average {os.getloadavg()[0]:.2f} before", flush=True)  # fmt: skip
    conditions = (False,) if args.no_load else (False, True)
    rows = measure(X, y, args.repeat, conditions, scans if args.whole else None)
    print(report(rows))
    print(f"load average {os.getloadavg()[0]:.2f} after")


if __name__ == "__main__":
    main()
