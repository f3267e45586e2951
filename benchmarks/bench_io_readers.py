"""Reader throughput: the real logs of ../shared/datasets-raw, and a written ROS 1 bag of
3000 scans x 720 beams with odometry (prints scans/s).

Run: python benchmarks/bench_io_readers.py [DATASETS_RAW]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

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


def bench_bag(n_scans: int = 3000, n_beams: int = 720) -> None:
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    T = ts.types
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.bag"
        with Writer(path) as w:
            c = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=ts)
            for k in range(n_scans):
                t = 1.0 + 0.1 * k
                stamp = T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int(t % 1 * 1e9))
                msg = T["sensor_msgs/msg/LaserScan"](
                    header=T["std_msgs/msg/Header"](seq=k, stamp=stamp, frame_id="laser"),
                    angle_min=-np.pi, angle_max=np.pi, angle_increment=2 * np.pi / n_beams,
                    time_increment=0.0, scan_time=0.1, range_min=0.05, range_max=30.0,
                    ranges=np.full(n_beams, 2.0, np.float32), intensities=np.zeros(0, np.float32),
                )  # fmt: skip
                w.write(c, int(t * 1e9), ts.serialize_ros1(msg, c.msgtype))
        t0 = time.perf_counter()
        scans = read_scans(path)
        dt = time.perf_counter() - t0
    print(f"ROS 1 bag: {len(scans)} scans x {scans.n_beams} beams in {dt:.2f} s "
          f"({len(scans) / dt:.0f} scans/s)")  # fmt: skip


if __name__ == "__main__":
    main()
    bench_bag()
