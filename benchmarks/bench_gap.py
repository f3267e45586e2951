"""Sim-to-real domain gap of the default simulated suite against every real log in ../shared.

Run: ``python benchmarks/bench_gap.py [--data ../shared/datasets-raw] [--scale 1]
[--realism default|none|no-<part>] [--set NAME=VALUE ...] [--caps none,10] [--json out.json]``
(``--set clutter_per_m2=0.4``: a realism parameter other than its default).

For each real log of ``radish-carmen-corrected`` and ``flirtlib-robotlaser1-logs`` the
``fr-synthetic`` suite (seed 0) is simulated in that log's beam layout and maximum range, and
:func:`placelab.evaluation.gap.scan_domain_gaps` scores simulated against real scans. Prints
one row per log and range cap: scans, beam layout, domain AUC (0.5 = indistinguishable) and the
three features with the largest standardised mean difference ``d = (real - sim) / s``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path
from typing import Any

from placelab.evaluation.gap import scan_domain_gaps
from placelab.features import FeatureConfig
from placelab.io.auto import read_scans
from placelab.scan import ScanSet
from placelab.sim import LaserConfig, simulate_suite

try:  # the realism switch exists from the domain-randomised simulator on
    from placelab.sim import Realism
except ImportError:  # pragma: no cover - the baseline commit
    Realism = None  # type: ignore[assignment,misc]

REPO = Path(__file__).resolve().parents[1]


def real_logs(data: Path) -> list[Path]:
    """Every real laser log of the shared material (CARMEN and ROBOTLASER1 text logs)."""
    logs = sorted((data / "radish-carmen-corrected").glob("*.log.gz"))
    logs += sorted((data / "flirtlib-robotlaser1-logs").glob("*.log"))
    return logs


def realism_of(spec: str) -> Any:
    """``default``, ``none``, or ``no-<part>`` (default with one part switched off)."""
    if Realism is None:
        if spec != "default":
            raise SystemExit("this commit's simulator has no realism switch")
        return None
    if spec == "default":
        return Realism()
    if spec == "none":
        return Realism.none()
    if spec.startswith("no-"):
        return Realism().without(spec[3:])
    raise SystemExit(f"--realism: expected default, none or no-<part>, got {spec!r}")


def _parameter(kv: str) -> tuple[str, float]:
    """``NAME=VALUE`` of ``--set``: a Realism field and a number."""
    name, sep, value = kv.partition("=")
    if not sep:
        raise SystemExit(f"--set: expected NAME=VALUE, got {kv!r}")
    try:
        return name.strip(), float(value)
    except ValueError:
        raise SystemExit(f"--set {kv}: expected a number after '='") from None


def simulated_like(real: ScanSet, scale: float, realism: Any) -> ScanSet:
    """The fr-synthetic suite in ``real``'s beam layout and maximum range, one scan set."""
    lay = real.layout
    laser = LaserConfig(
        angle_min=lay.angle_min,
        angle_increment=lay.angle_increment,
        n_beams=lay.n_beams,
        max_range=real.range_max,
    )
    kw = {} if realism is None else {"realism": realism}
    suite = simulate_suite("fr-synthetic", seed=0, scale=scale, laser=laser, **kw)
    return ScanSet.concat(list(suite.values()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=REPO.parent / "shared" / "datasets-raw")
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--realism", default="default")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="a numeric Realism parameter, e.g. clutter_per_m2=0.4 (repeatable)")
    ap.add_argument("--caps", default="none,10", help="comma-separated range caps (m)")
    ap.add_argument("--invalid", default="range_max", help="comma-separated invalid policies")
    ap.add_argument("--only", default="", help="substring filter on the log names")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    caps = [None if c == "none" else float(c) for c in args.caps.split(",")]
    policies = args.invalid.split(",")
    realism = realism_of(args.realism)
    if args.set:
        realism = dataclasses.replace(realism, **dict(_parameter(kv) for kv in args.set))
    cache: dict[tuple[Any, ...], ScanSet] = {}
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    print(f"realism: {args.realism} {' '.join(args.set)}; suite fr-synthetic seed 0 scale "
          f"{args.scale}")  # fmt: skip
    print("| real log | scans | beams | cap | invalid | AUC | top features (d = real - sim) |")
    print("|---|---:|---:|---:|---|---:|---|")
    for log in real_logs(args.data):
        if args.only and args.only not in log.name:
            continue
        real = read_scans(log)
        lay = real.layout
        key = (lay.n_beams, round(lay.angle_min, 5), round(lay.angle_increment, 6), real.range_max)
        if key not in cache:
            cache[key] = simulated_like(real, args.scale, realism)
        sim = cache[key]
        for cap in caps:
            for pol in policies:
                cfg = FeatureConfig(invalid_policy=pol, range_cap=cap)
                g = scan_domain_gaps(sim, {log.name: real}, config=cfg)[log.name]
                top = ", ".join(f"{f.name} {f.d:+.2f}" for f in g.top(3))
                cap_s = "-" if cap is None else f"{cap:g}"
                print(f"| {log.name} | {len(real)} | {lay.n_beams} | {cap_s} | {pol} | "
                      f"{g.auc:.3f} | {top} |", flush=True)  # fmt: skip
                rows.append({"log": log.name, "cap": cap, "invalid": pol, "scans": len(real),
                             **g.to_dict()})  # fmt: skip
    if len(rows) > 1:
        print("\nmean AUC over the logs per range handling:")
        for cap in caps:
            for pol in policies:
                v = [r["auc"] for r in rows if r["cap"] == cap and r["invalid"] == pol]
                print(f"  cap {cap if cap is not None else '-'} invalid {pol}: "
                      f"{sum(v) / len(v):.3f} (worst {max(v):.3f})")
    print(f"({time.perf_counter() - t0:.0f} s)")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
