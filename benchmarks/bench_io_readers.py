"""Reader throughput and peak memory: the real logs of ../shared/datasets-raw, long synthetic
CARMEN logs (100k and 1M scans) read by the previous line-by-line reader and the streaming one,
and a written ROS 1 bag of 3000 scans x 720 beams with odometry.

Run: ``python benchmarks/bench_io_readers.py [DATASETS_RAW] [--sizes 100000,1000000]
[--old-max 100000] [--template intel-corrected.log.gz]``.

Prints scans/s (wall and CPU seconds of the reading process: the machine may be shared, the
load average is printed) and the peak resident memory of the reading process
(``resource.getrusage`` in a fresh subprocess per measurement, so each figure stands alone;
the memory of a process that only imported placelab is printed as the floor). Readers:

- ``old``: ``read_carmen`` as it was at commit :data:`OLD_REVISION` (loaded from git),
- ``new``: ``read_carmen`` (streaming parser, the whole log in memory as one scan set),
- ``chunks``: ``iter_carmen_chunks`` (10 000 scans a chunk; peak memory bounded).

The long logs repeat the lines of one real log (default Intel: 180 beams, 16 ODOM lines per
scan) with every timestamp shifted, written to a temporary file (plain text, ~1.9 kB a scan).
The old reader runs only up to ``--old-max`` scans (it needs about 5.5 kB of memory a scan).
"""

from __future__ import annotations

import argparse
import gzip
import importlib.util
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from placelab.io import read_scans

REPO = Path(__file__).resolve().parents[1]
#: The last commit with the line-by-line CARMEN reader (the baseline).
OLD_REVISION = "d24e8cc"


def _old_reader() -> Any:
    """``read_carmen`` of :data:`OLD_REVISION`, loaded from git into its own module."""
    src = subprocess.run(
        ["git", "-C", str(REPO), "show", f"{OLD_REVISION}:src/placelab/io/carmen.py"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    spec = importlib.util.spec_from_loader("placelab_carmen_before", loader=None)
    assert spec is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    # the source is this repository's own earlier reader
    exec(compile(src, f"{OLD_REVISION}:carmen.py", "exec"), module.__dict__)
    return module.read_carmen


def _measure(kind: str, path: str) -> None:
    """Runs in a subprocess: read ``path`` with ``kind``, print JSON figures."""
    t0, c0 = time.perf_counter(), time.process_time()
    if kind == "floor":
        import placelab.io.carmen  # noqa: F401  (imports + compiled tokenizer only)

        n = 0
    elif kind == "old":
        n = len(_old_reader()(path))
    elif kind == "new":
        from placelab.io import read_carmen

        n = len(read_carmen(path))
    else:
        from placelab.io import iter_carmen_chunks

        n = sum(len(c) for c in iter_carmen_chunks(path, chunk=10_000))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux
    print(json.dumps({"scans": n, "wall": wall, "cpu": cpu, "rss_mb": rss_mb}))


def measure(kind: str, path: Path) -> dict[str, float]:
    out = subprocess.run(
        [sys.executable, __file__, "--measure", kind, str(path)],
        check=True,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO / "src")},
    ).stdout
    return json.loads(out.strip().splitlines()[-1])  # type: ignore[no-any-return]


def synthesize(template: Path, n_scans: int, out: Path) -> int:
    """Write a log of ``n_scans`` laser scans repeating ``template``'s lines, timestamps shifted
    by the template's duration (+1 s) at every repetition. Returns the bytes written."""
    opener: Any = gzip.open if template.suffix == ".gz" else open
    with opener(template, "rt") as fh:
        lines = [ln.split() for ln in fh if ln.strip() and not ln.startswith("#")]
    timed = {"FLASER", "RLASER", "ODOM", "ROBOTLASER1", "RAWLASER1"}
    t_all = [float(p[-3]) for p in lines if p[0] in timed]
    span = max(t_all) - min(t_all) + 1.0
    # each line as (text before the timestamp, timestamp, host, logger timestamp)
    parts = [
        (" ".join(p[:-3]) + " ", float(p[-3]), p[-2], float(p[-1])) if p[0] in timed else None
        for p in lines
    ]
    plain = [" ".join(p) + "\n" for p in lines]
    per_rep = sum(p[0] in ("FLASER", "ROBOTLASER1", "RAWLASER1") for p in lines)
    written = 0
    with out.open("w") as fh:
        rep = 0
        left = n_scans
        while left > 0:
            off = rep * span
            buf = []
            for k, part in enumerate(parts):
                if part is None:
                    if rep == 0:
                        buf.append(plain[k])
                    continue
                head, t, host, lt = part
                if left <= 0 and head.startswith(("FLASER", "ROBOTLASER1", "RAWLASER1")):
                    continue
                if head.startswith(("FLASER", "ROBOTLASER1", "RAWLASER1")):
                    left -= 1
                buf.append(f"{head}{t + off:.6f} {host} {lt + off:.6f}\n")
            text = "".join(buf)
            fh.write(text)
            written += len(text)
            rep += 1
            if per_rep == 0:
                break
    return written


def bench_real(raw: Path) -> None:
    logs = sorted((raw / "radish-carmen-corrected").glob("*.log.gz"))
    logs += sorted((raw / "flirtlib-robotlaser1-logs").glob("*.log"))
    if not logs:
        print(f"no logs under {raw}")
        return
    old = _old_reader()
    read_scans(logs[0])  # compile / load the tokenizer once
    print(f"{'log':<36} {'scans':>6} {'beams':>5} {'MB':>6} {'old/s':>8} {'new/s':>8} {'x':>5} "
          f"{'gzip%':>5}")  # fmt: skip
    tot_n, tot_old, tot_new = 0, 0.0, 0.0
    for log in logs:
        c0 = time.process_time()
        old(log)
        c1 = time.process_time()
        scans = read_scans(log)
        c2 = time.process_time()
        n = len(scans)
        tot_n, tot_old, tot_new = tot_n + n, tot_old + c1 - c0, tot_new + c2 - c1
        gz = ""
        if log.suffix == ".gz":  # the share of the new reader's time spent decompressing
            c3 = time.process_time()
            with gzip.open(log, "rb") as fh:
                while fh.read(4 << 20):
                    pass
            gz = f"{100 * (time.process_time() - c3) / (c2 - c1):.0f}"
        print(
            f"{log.name:<36} {n:>6} {scans.n_beams:>5} {log.stat().st_size / 1e6:>6.2f} "
            f"{n / (c1 - c0):>8.0f} {n / (c2 - c1):>8.0f} {(c1 - c0) / (c2 - c1):>5.1f} {gz:>5}"
        )
    print(
        f"{'all (CPU s)':<36} {tot_n:>6} {'':>5} {'':>6} {tot_n / tot_old:>8.0f} "
        f"{tot_n / tot_new:>8.0f} {tot_old / tot_new:>5.1f}"
    )


def bench_long(raw: Path, template: str, sizes: list[int], old_max: int) -> None:
    folder = "flirtlib-robotlaser1-logs" if template.endswith(".log") else "radish-carmen-corrected"
    src = raw / folder / template
    floor = measure("floor", src)
    print(f"\nlong logs from {template}; memory floor (imports only): {floor['rss_mb']:.0f} MB")
    print(f"{'scans':>8} {'MB text':>8} {'reader':>7} {'s wall':>7} {'s CPU':>6} "
          f"{'scans/s CPU':>11} {'peak MB':>8}")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            path = Path(tmp) / f"long-{n}.log"
            size = synthesize(src, n, path)
            for kind in ("old", "new", "chunks"):
                if kind == "old" and n > old_max:
                    continue
                r = measure(kind, path)
                assert r["scans"] == n, (kind, r)
                print(
                    f"{n:>8} {size / 1e6:>8.0f} {kind:>7} {r['wall']:>7.1f} {r['cpu']:>6.1f} "
                    f"{n / r['cpu']:>11.0f} {r['rss_mb']:>8.0f}"
                )
            path.unlink()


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
    print(f"\nROS 1 bag: {len(scans)} scans x {scans.n_beams} beams in {dt:.2f} s "
          f"({len(scans) / dt:.0f} scans/s)")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("raw", nargs="?", default=str(REPO.parent / "shared" / "datasets-raw"))
    ap.add_argument("--sizes", default="100000,1000000", help="scans of the long logs")
    ap.add_argument("--old-max", type=int, default=100_000, help="largest log for 'old'")
    ap.add_argument("--template", default="intel-corrected.log.gz", help="real log to repeat")
    ap.add_argument("--measure", nargs=2, metavar=("KIND", "PATH"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.measure:
        _measure(*args.measure)
        return
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    raw = Path(args.raw)
    bench_real(raw)
    sizes = [int(s) for s in args.sizes.split(",") if s]
    if sizes:
        bench_long(raw, args.template, sizes, args.old_max)
    bench_bag()


if __name__ == "__main__":
    main()
