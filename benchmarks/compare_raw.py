"""Side-by-side table of variants of the real-log paths, from the rows ``bench_real.py --raw``
wrote: per labelled real log, each variant's F-bar as the mean over its simulation seeds, the
seed spread (max - min) and the mean per-class recall; the difference of every variant's mean
to the first variant's.

Usage: python benchmarks/compare_raw.py --variant NAME RAW.json [RAW.json ...] [--variant ...]
       [--path default [--path own-map]] [--diff NAME:BASE ...]
       [--record FILE --id ID --title TEXT --command TEXT --notes TEXT]

Each ``--variant`` takes a name and the ``--raw`` files of its runs (one per seed or set
group); rows of one log with the same seed in two files of a variant are an error (counted
twice). ``NAME@PATH`` takes that variant's rows of ``PATH`` instead of ``--path`` (e.g.
``--variant hall@default RAW.json --variant no-hall@default:no-hall RAW.json``: two ways
of classifying with the same fits).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

RECALL_CLASSES = ("corridor", "doorway", "room")


def _rows(files: list[Path], path: str) -> list[dict]:
    out: list[dict] = []
    seen: set[tuple[str, int]] = set()
    for f in files:
        for r in json.loads(f.read_text())["results"]:
            if r["path"] != path:
                continue
            key = (r["set"], int(r.get("seed", 0)))
            if key in seen:
                raise SystemExit(f"{f}: {r['set']} seed {key[1]} is in two files of a variant")
            seen.add(key)
            out.append(r)
    return out


def compare_table(
    variants: list[tuple[str, list[dict]]],
    diffs: list[tuple[str, str]] | None = None,
) -> tuple[list[str], list[tuple[str, list[str]]]]:
    """Columns and rows (log -> cells) of the comparison: per variant the mean F-bar over
    seeds, its seed spread and mean recall corridor / doorway / room; then the differences
    of the means, ``(name, base)`` pairs of ``diffs`` (default: each later variant minus the
    first)."""
    names = [name for name, _ in variants]
    if diffs is None:
        diffs = [(name, names[0]) for name in names[1:]]
    for pair in diffs:
        for n in pair:
            if n not in names:
                raise SystemExit(f"--diff {pair[0]}:{pair[1]}: no variant {n!r} ({names})")
    columns: list[str] = []
    for name, _ in variants:
        columns += [f"{name}: F-bar", f"{name}: seed spread",
                    f"{name}: recall corridor / doorway / room"]  # fmt: skip
    columns += [f"{a} - {b}" for a, b in diffs]
    logs = sorted({r["set"] for _, rows in variants for r in rows})
    table = []
    for log in logs:
        cells: list[str] = []
        means: list[float | None] = []
        for _, rows in variants:
            mine = [r for r in rows if r["set"] == log]
            if not mine:
                cells += ["-", "-", "-"]
                means.append(None)
                continue
            f = [r["metrics"]["f_bar"] for r in mine]
            means.append(sum(f) / len(f))
            cells.append(f"{means[-1]:.1f}")
            cells.append(f"{max(f) - min(f):.1f} (n={len(f)})" if len(f) > 1 else "-")
            rec = []
            for c in RECALL_CLASSES:
                got = [r["metrics"]["per_class"].get(c, {}).get("recall") for r in mine]
                got = [g for g in got if g is not None]
                rec.append(f"{sum(got) / len(got):.0f}" if got else "-")
            cells.append(" / ".join(rec))
        for a, b in diffs:
            ma, mb = means[names.index(a)], means[names.index(b)]
            cells.append(f"{ma - mb:+.1f}" if ma is not None and mb is not None else "-")
        table.append((log, cells))
    return columns, table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--variant", nargs="+", action="append", required=True, metavar="ARG",
                    help="NAME RAW.json [RAW.json ...]: a variant and its --raw files")  # fmt: skip
    ap.add_argument("--path", action="append", default=[],
                    help="the path of the rows (default, own-map; repeatable: one table each, "
                    "the later ones with id ID-PATH; default: default)")  # fmt: skip
    ap.add_argument("--diff", action="append", default=None, metavar="NAME:BASE",
                    help="a difference column, variant NAME's mean minus BASE's (repeatable; "
                    "default: each later variant minus the first)")  # fmt: skip
    ap.add_argument("--record", type=Path, default=None, help="write a results record here")
    ap.add_argument("--id", default="compare")
    ap.add_argument("--title", default="")
    ap.add_argument("--command", default="")
    ap.add_argument("--measured", default="", help="what the runs were measured on")
    ap.add_argument("--notes", default="")
    args = ap.parse_args()
    diffs = None
    if args.diff is not None:
        diffs = []
        for d in args.diff:
            a, sep, b = d.partition(":")
            if not (sep and a and b):
                raise SystemExit(f"--diff {d!r}: expected NAME:BASE")
            diffs.append((a, b))
    tables = []
    for k, path in enumerate(args.path or ["default"]):
        variants = []
        for spec, *files in args.variant:
            if not files:
                raise SystemExit(f"--variant {spec}: give at least one --raw file")
            name, _, own = spec.partition("@")  # NAME@PATH: this variant's rows of PATH
            variants.append((name, _rows([Path(f) for f in files], own or path)))
        columns, rows = compare_table(variants, diffs)
        print(f"path {path}:\n" + " | ".join(["log", *columns]))
        for log, cells in rows:
            print(f"{log:12s} " + " | ".join(cells), flush=True)
        tables.append({
            "id": args.id if k == 0 else f"{args.id}-{path}",
            "title": args.title if k == 0 else f"{args.title} ({path} path)",
            "command": args.command,
            "measured": args.measured or time.strftime("%Y-%m-%d"),
            "columns": ["log", *columns],
            "rows": [{"key": k, "cells": c} for k, c in rows],
            "notes": args.notes,
        })  # fmt: skip
    if args.record is not None:
        args.record.write_text(
            json.dumps({"format": "placelab-results/1", "tables": tables}, indent=1) + "\n"
        )
        print(f"wrote {args.record}")


if __name__ == "__main__":
    main()
