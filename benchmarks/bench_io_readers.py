"""Reader throughput on the real logs of ../shared/datasets-raw (prints scans/s per log).

Run: python benchmarks/bench_io_readers.py [DATASETS_RAW]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from placelab.io import read_scans

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    raw = Path(sys.argv[1]) if len(sys.argv) > 1 else REPO.parent / "shared" / "datasets-raw"
    logs = sorted((raw / "radish-carmen-corrected").glob("*.log.gz"))
    logs += sorted((raw / "flirtlib-robotlaser1-logs").glob("*.log"))
    if not logs:
        sys.exit(f"no logs under {raw}")
    total_scans, total_s = 0, 0.0
    print(f"{'log':<36} {'scans':>6} {'beams':>5} {'MB':>6} {'s':>6} {'scans/s':>8}")
    for log in logs:
        t0 = time.perf_counter()
        scans = read_scans(log)
        dt = time.perf_counter() - t0
        total_scans += len(scans)
        total_s += dt
        mb = log.stat().st_size / 1e6
        print(
            f"{log.name:<36} {len(scans):>6} {scans.n_beams:>5} {mb:>6.2f} {dt:>6.2f} "
            f"{len(scans) / dt:>8.0f}"
        )
    print(
        f"{'all':<36} {total_scans:>6} {'':>5} {'':>6} {total_s:>6.2f} "
        f"{total_scans / total_s:>8.0f}"
    )


if __name__ == "__main__":
    main()
