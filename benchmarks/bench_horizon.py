"""What the horizon block (``FeatureConfig(horizon=True)``, the 50 features again at the fixed
5 m cap, read by dbmm-learned's trees) costs per scan, against the same row without it.

Usage: python benchmarks/bench_horizon.py [--scans N] [--repeat R] [--log LOG]

For the feature row of dbmm-learned (the 50 features and the clearance cues) at train's range
caps 5 m (the default: the block is a copy of the 50), none and 10 m, prints the median time
per scan of a ``FeatureExtractor`` called one scan at a time (the online path, Python call
included) and of one batch, without and with the block, in the same run (CPU time of this
process, median of ``--repeat`` rounds). Scans: the real Intel log when ../shared has it
(``--log``, repeated to ``--scans``), else random ranges (uniform 0.3..25 m, 180 beams).
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # one core, before numba is imported

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from placelab.features import FeatureConfig, FeatureExtractor  # noqa: E402
from placelab.scan import BeamLayout  # noqa: E402

RAW = REPO.parent / "shared" / "datasets-raw"
INTEL = RAW / "radish-carmen-corrected" / "intel-corrected.log.gz"
CAPS: tuple[float | None, ...] = (5.0, None, 10.0)


@dataclass(frozen=True)
class Cost:
    """Median microseconds per scan of one configuration."""

    cap: float | None
    horizon: bool
    one_us: float
    batch_us: float


def measure(
    ranges: np.ndarray, layout: BeamLayout, range_min: float, range_max: float, repeat: int = 5
) -> list[Cost]:
    """Median us per scan, one scan at a time and in one batch, for every cap of
    :data:`CAPS` without and with the horizon block (``ranges`` (M, N), m)."""
    out: list[Cost] = []
    for cap in CAPS:
        for horizon in (False, True):
            cfg = FeatureConfig(range_cap=cap, cues=True, horizon=horizon)
            fx = FeatureExtractor(layout, range_min, range_max, cfg)
            fx(ranges[0])  # compiled / loaded before the clock starts
            one, batch = [], []
            for _ in range(repeat):
                t0 = time.process_time()
                for r in ranges:
                    fx(r)
                one.append((time.process_time() - t0) / len(ranges) * 1e6)
                t0 = time.process_time()
                fx.batch(ranges)
                batch.append((time.process_time() - t0) / len(ranges) * 1e6)
            out.append(Cost(cap, horizon, float(np.median(one)), float(np.median(batch))))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scans", type=int, default=5000, help="scans timed (the log repeated)")
    ap.add_argument("--repeat", type=int, default=9, help="rounds; the median is printed")
    ap.add_argument("--log", type=Path, default=INTEL, help="a real log (default: the Intel log)")
    args = ap.parse_args()
    if args.log.exists():
        from placelab.io import read_scans

        scans = read_scans(args.log)
        ranges = np.asarray(scans.ranges, dtype=np.float64)
        ranges = np.tile(ranges, (-(-args.scans // len(ranges)), 1))[: args.scans]
        layout, rmin, rmax, what = scans.layout, scans.range_min, scans.range_max, args.log.name
    else:
        layout = BeamLayout.from_fov(180, 180)
        ranges = np.random.default_rng(0).uniform(0.3, 25.0, size=(args.scans, 180))
        rmin, rmax, what = 0.02, 81.9, "random ranges"
    print(f"{len(ranges)} scans of {what} ({layout.describe()}); load {os.getloadavg()[0]:.1f}")
    print(f"{'cap':>6s} {'block':>6s} {'one scan us':>12s} {'batch us':>9s}")
    for c in measure(ranges, layout, float(rmin), float(rmax), args.repeat):
        cap = "none" if c.cap is None else f"{c.cap:g} m"
        print(f"{cap:>6s} {'on' if c.horizon else 'off':>6s} {c.one_us:12.2f} {c.batch_us:9.2f}")


if __name__ == "__main__":
    main()
