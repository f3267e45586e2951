"""Where simulated runs through a log's own built map drive, against where the robot drove.

Usage: python benchmarks/bench_near_path.py [--set NAME ...] [--seed S] [--metres M]
       [--record FILE]

For each labelled real log of ``benchmarks/real_sets.py`` (all that are on disk, or the
``--set`` ones), in a temporary folder and through placelab's entry point: ``mapbuild LOG``,
``segment`` its map, then ``simulate --map`` of the map and its segmentation, one run of one
tour (``--runs 1 --scale 1``, the log's sensor options), once as ``simulate --map`` does by
default (waypoints anywhere drivable) and once with ``--near LOG``. Prints, per log and way,
the share of simulated scans (%) farther than ``--metres`` (default 2) from every pose of the
real log, in all and per class of the segmentation. No label of the log is read: this is the
label-free measurement behind ``simulate --near`` (docs/simulator.md, "Map runs").
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "benchmarks"))

from bench_zero_label import VALUES, run, sensor_flags  # noqa: E402
from placelab.io import read_scans, read_scanset  # noqa: E402
from real_sets import available_sets  # noqa: E402

CLASSES = ("corridor", "room", "doorway")


def far_shares(
    sim_xy: NDArray[np.float64], sim_labels: NDArray[np.str_], real_xy: NDArray[np.float64],
    metres: float = 2.0,
) -> dict[str, float]:  # fmt: skip
    """Share (%) of the simulated positions ``(M, 2)`` farther than ``metres`` from every real
    position ``(N, 2)``: ``"all"``, and per class of ``sim_labels`` ``(M,)`` that occurs."""
    dist, _ = cKDTree(np.asarray(real_xy, dtype=np.float64)).query(sim_xy)
    far = dist > metres
    out = {"all": 100.0 * float(far.mean())}
    for c in CLASSES:
        m = sim_labels == c
        if m.any():
            out[c] = 100.0 * float(far[m].mean())
    return out


def one_log(log: Path, d: Path, seed: int, metres: float) -> dict[str, dict[str, float]]:
    """The far shares of both ways on one log (``d``: its scratch folder)."""
    run("mapbuild", str(log), "-o", str(d / "map"))
    run("segment", str(d / "map/map.yaml"), "-o", str(d / "seg/labels.png"))
    real = np.asarray(read_scans(log).poses, dtype=np.float64)[:, :2]
    base = ["simulate", "--map", str(d / "map/map.yaml"), "--labels", str(d / "seg/labels.png"),
            "--values", VALUES, *sensor_flags(str(log)), "--runs", "1", "--scale", "1",
            "--seed", str(seed)]  # fmt: skip
    out = {}
    for way, extra in (("anywhere", []), ("near", ["--near", str(log)])):
        run(*base, *extra, "-o", str(d / way))
        (f,) = sorted((d / way).glob("*.npz"))
        s = read_scanset(f)
        ok = np.isfinite(real).all(axis=1)
        out[way] = far_shares(s.poses[:, :2], np.asarray(s.label_names), real[ok], metres)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--set", action="append", default=None, help="a set of real_sets.py")
    ap.add_argument("--seed", type=int, default=0, help="simulate --seed")
    ap.add_argument("--metres", type=float, default=2.0, help="how far counts as far (m)")
    ap.add_argument("--record", type=Path, default=None, help="write a result table (JSON)")
    args = ap.parse_args()
    rows = []
    print(f"share of simulated scans more than {args.metres:g} m from the real path (%)")
    print(f"{'log':12} {'way':9} {'all':>6} " + " ".join(f"{c:>9}" for c in CLASSES))
    for rs in available_sets(args.set):
        with tempfile.TemporaryDirectory() as tmp:
            res = one_log(rs.log, Path(tmp), args.seed, args.metres)
        cells = []
        for way in ("anywhere", "near"):
            r = res[way]
            per = [f"{r[c]:.1f}" if c in r else "-" for c in CLASSES]
            print(f"{rs.name:12} {way:9} {r['all']:6.1f} " + " ".join(f"{v:>9}" for v in per))
            cells += [f"{r['all']:.1f}", " / ".join(per)]
        rows.append((rs.name, cells))
    if args.record is not None:
        import time

        from placelab.evaluation import ResultRow, ResultTable, write_result_tables

        cols = ("log", "anywhere drivable (default): all", "anywhere drivable (default): "
                "corridor / room / doorway", "near the log, 1 m: all",
                "near the log, 1 m: corridor / room / doorway")  # fmt: skip
        write_result_tables(args.record, [ResultTable(
            id=args.record.stem.split("-", 1)[-1],
            title=f"Simulated runs through each log's own built and segmented map: share of "
            f"scans more than {args.metres:g} m from every pose of the real log (%)",
            command=f"python benchmarks/bench_near_path.py --seed {args.seed} --record "
            f"{args.record}",
            measured=time.strftime("%Y-%m-%d"),
            columns=cols, rows=tuple(ResultRow(k, tuple(c)) for k, c in rows),
            notes="mapbuild -> segment -> simulate --map (one run of one tour, the log's sensor "
            "options) with waypoints anywhere drivable (the default) and with --near LOG "
            "(within 1 m of the log's poses); per class of the segmentation. No label of the "
            "logs is read. The path between two waypoints is planned through the whole map, "
            "so a run near the log may still pass through what the robot never drove.",
        )])  # fmt: skip
        print(f"wrote {args.record}")


if __name__ == "__main__":
    main()
