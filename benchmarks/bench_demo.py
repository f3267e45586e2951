"""Time ``placelab demo`` end to end (fresh process, as a user runs it) and print the figures.

Usage: python benchmarks/bench_demo.py [--quick] [--scale S] [--repeat N]

Prints the wall time of each run, the CPU count, and the demo's own summary (F-bar of the
best single SVM vs DBMM per split). The first run of a fresh install also compiles the numba
kernels (cached afterwards), so it is reported separately.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--scale", type=float, default=None)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO / "src") + os.pathsep + env.get("PYTHONPATH", "")
    times = []
    for k in range(args.repeat):
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, "-m", "placelab", "demo", "-o", str(Path(tmp) / "report")]
            if args.quick:
                cmd.append("--quick")
            if args.scale is not None:
                cmd += ["--scale", str(args.scale)]
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
            dt = time.perf_counter() - t0
            if proc.returncode != 0:
                sys.stderr.write(proc.stderr)
                raise SystemExit(f"demo failed with exit code {proc.returncode}")
            times.append(dt)
            print(f"run {k + 1}: {dt:.1f} s wall")
            if k == args.repeat - 1:
                print(proc.stdout)
    print(f"cpus: {os.cpu_count()}, load average before the last run: {os.getloadavg()[0]:.1f}")
    print(
        f"demo wall time: min {min(times):.1f} s, max {max(times):.1f} s over {len(times)} run(s)"
    )


if __name__ == "__main__":
    main()
