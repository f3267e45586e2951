"""A few real labels: the learning curve of the README default path plus k labelled real scans.

Usage: python benchmarks/bench_fewlabels.py [--set NAME ...] [--scale S] [--ks 0,25,50,100,200]
       [--picks N] [--gap G] [--weights W,...] [--no-real-only] [--seed N]

For each labelled real log of ``benchmarks/real_sets.py`` (``--set`` chooses; all available by
default): the README default path's simulated suite (``placelab simulate --sensor SENSOR``,
``--scale`` smaller while exploring) is simulated once through placelab's own entry point;
then for each k and each of ``--picks`` random picks, k labelled real scans are picked as a
user would label them (a few contiguous stretches of the log: one stretch per 50 scans,
rounded up), the model of ``placelab train sim/ --real LOG --real-labels PICKED.csv`` is fitted
through the same library call (:func:`placelab.classifier.fit_with_real`, train's defaults:
dbmm-learned, range cap, the real scans' total weight ``--weights``) and the rest of the log is
classified and scored, leaving out the picked scans and ``--gap`` scans on either side of every
stretch (neighbouring scans are near copies of the picked ones). k = 0 is the simulated model
alone, scored on the same test scans as each pick (the "+" column is the paired gain). For
contrast, the same picked scans alone (no simulation; ``placelab train LOG --labels
PICKED.csv``) where the pick has two classes or more.

Prints per log and k: F-bar (mean and standard deviation over the picks), the paired gain
over the simulated model, per-class recall (mean) and the real-only F-bar. Every figure of
docs/few-labels.md comes from this script.
"""

from __future__ import annotations

import argparse
import io
import math
import os
import sys
import tempfile
import time
from contextlib import redirect_stdout
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "benchmarks"))

from placelab.classifier import (  # noqa: E402
    DEFAULT_RANGE_CAP,
    DEFAULT_REAL_SHARE,
    ClassifierError,
    PlaceClassifier,
    fit_with_real,
)
from placelab.cli.app import main as placelab  # noqa: E402
from placelab.evaluation import classification_metrics  # noqa: E402
from placelab.features import FeatureConfig, extract_features  # noqa: E402
from placelab.io import read_labels_for, read_scans  # noqa: E402
from placelab.scan import UNLABELED, ScanSet  # noqa: E402
from real_sets import REAL_SETS, RealSet, available_sets  # noqa: E402

#: Labelled scans per stretch a user labels at a time (one stretch per this many, rounded up).
STRETCH = 50


def run(*args: str) -> str:
    """One placelab command; its stdout (fails loudly on a non-zero exit)."""
    buf = io.StringIO()
    with redirect_stdout(buf):
        code = placelab(list(args))
    if code != 0:
        raise SystemExit(f"placelab {' '.join(args)}: exit {code}\n{buf.getvalue()}")
    return buf.getvalue()


def pick_stretches(
    labelled: np.ndarray, k: int, rng: np.random.Generator, gap: int
) -> tuple[np.ndarray, np.ndarray]:
    """Masks (M,) of the picked scans (k labelled scans in ``ceil(k / STRETCH)`` contiguous
    stretches, at random places that do not overlap, ``2 * gap`` scans apart at least) and of
    the test scans (labelled, not picked, more than ``gap`` scans from every stretch)."""
    m = labelled.size
    picked = np.zeros(m, dtype=bool)
    near = np.zeros(m, dtype=bool)
    if k == 0:
        return picked, labelled.copy()
    n_str = math.ceil(k / STRETCH)
    sizes = [k // n_str + (1 if i < k % n_str else 0) for i in range(n_str)]
    lab_idx = np.flatnonzero(labelled)
    for size in sizes:
        for _ in range(1000):
            start = int(rng.integers(0, lab_idx.size - size + 1))
            rows = lab_idx[start : start + size]  # `size` labelled scans in a row of the log
            lo, hi = int(rows[0]), int(rows[-1])
            if not near[max(lo - gap, 0) : hi + gap + 1].any():
                break
        else:
            raise SystemExit(f"cannot place {n_str} stretches of {size} scans in {m} scans")
        picked[rows] = True
        near[max(lo - gap, 0) : hi + gap + 1] = True
    return picked, labelled & ~near


@dataclass
class Row:
    """Scores of one fit on one test mask (percent)."""

    f_bar: float
    recall: dict[str, float]


def score(pred: np.ndarray, truth: np.ndarray, test: np.ndarray, classes: list[str]) -> Row:
    """F-bar and per-class recall of ``pred`` against ``truth`` on the ``test`` scans."""
    names = list(dict.fromkeys([*classes, *sorted(set(truth[test].tolist()))]))
    lut = {c: i for i, c in enumerate(names)}
    y_true = np.array([lut[c] for c in truth[test]], dtype=np.int64)
    y_pred = np.array([lut[c] for c in pred[test]], dtype=np.int64)
    m = classification_metrics(y_true, y_pred, names)
    rec = {c: v.recall for c, v in m.per_class.items() if v.recall is not None}
    return Row(m.f_bar, rec)  # type: ignore[arg-type]


def mean_sd(values: list[float]) -> str:
    if not values:
        return "   n/a     "
    a = np.asarray(values)
    return f"{a.mean():5.1f} ± {a.std(ddof=1) if a.size > 1 else 0.0:4.1f}"


#: Ways of fitting the labelled real scans (``--variants``): ``BALANCE[+align]``, BALANCE one
#: of fit_with_real's ``balance`` (``scan``: every real scan weighs the same; ``class``: each
#: real class weighs real_share times the simulated scans of its class), ``+align``: the real
#: log standardised onto the simulated features (fit_with_real(align="standardise")) and
#: classified with ``align="standardise"``.
VARIANTS = ("scan", "class", "scan+align", "class+align")


def parse_variant(v: str) -> tuple[str, str]:
    if v not in VARIANTS:
        raise SystemExit(f"--variants: {v!r} is not one of {list(VARIANTS)}")
    bal, _, al = v.partition("+")
    return bal, "standardise" if al == "align" else "none"


def bench_set(rs: RealSet, args: argparse.Namespace, tmp: Path) -> list[dict[str, object]]:
    """Prints the curve of one log; returns one dict per printed row (for ``--record``)."""
    t0 = time.perf_counter()
    sim_dir = (args.sim_root or tmp) / f"sim-{rs.sensor}-{args.scale:g}"
    if not sim_dir.exists() or not any(sim_dir.glob("*.npz")):
        run("simulate", "--sensor", rs.sensor, "--scale", str(args.scale), "-o", str(sim_dir))
    sim = ScanSet.concat([read_scans(p) for p in sorted(sim_dir.glob("*.npz"))])
    real_raw = read_scans(rs.log)
    truth_set = read_labels_for(real_raw, rs.labels)
    truth = np.asarray(truth_set.label_names).astype(str)
    labelled = np.asarray(truth_set.labels) != UNLABELED
    cfg = FeatureConfig(invalid_policy="range_max", range_cap=DEFAULT_RANGE_CAP)
    xs, xr = extract_features(sim, cfg), extract_features(real_raw, cfg)

    def model() -> PlaceClassifier:  # train's defaults
        return PlaceClassifier(feature_config=cfg, random_state=args.seed)

    def predict(clf: PlaceClassifier, align: str) -> np.ndarray:
        proba = clf.predict_proba(real_raw, features=xr, align=align)
        return np.asarray(clf.decide(proba)).astype(str)

    base = model().fit(sim, features=xs)
    base_pred = predict(base, "none")
    aligned_pred = (
        predict(base, "standardise") if any("+align" in v for v in args.variants) else None
    )
    print(
        f"\n== {rs.name}: {rs.log.name}, {len(real_raw)} scans, {int(labelled.sum())} labelled "
        f"({', '.join(f'{c} {int((truth == c).sum())}' for c in sorted(set(truth[labelled])))}); "
        f"simulated: {len(sim)} scans (simulate --sensor {rs.sensor} --scale {args.scale:g}); "
        f"{args.picks} picks per k, gap {args.gap} scans; simulated alone on the whole log: "
        f"F-bar {score(base_pred, truth, labelled, list(base.classes_)).f_bar:.1f}",
        flush=True,
    )
    classes = sorted(set(truth[labelled].tolist()))
    header = (
        f"{'k':>4} {'variant':>11} {'weight':>6} | {'F-bar sim+real':>14} {'gain':>12} | "
        + " ".join(f"{c[:8]:>8}" for c in classes)
        + f" | {'real only':>12} (fits)"
    )
    print(header)
    print("-" * len(header))
    out: list[dict[str, object]] = []
    for k in args.ks:
        if k > labelled.sum() // 2:
            print(f"{k:>4}: skipped, more than half of the {int(labelled.sum())} labelled scans")
            continue
        combos = (
            [(v, w) for v in args.variants for w in args.weights]
            if k > 0
            else [("scan", 0.0)] + ([("scan+align", 0.0)] if aligned_pred is not None else [])
        )
        for variant, w in combos:
            balance, align = parse_variant(variant)
            rows, gains, alone = [], [], []
            rng = np.random.default_rng(args.seed * 1000 + k)  # same picks for every variant
            for _ in range(args.picks if k > 0 else 1):
                picked, test = pick_stretches(labelled, k, rng, args.gap)
                b = score(base_pred, truth, test, list(base.classes_))
                if k == 0:
                    if align == "none":
                        rows.append(b)
                    else:
                        assert aligned_pred is not None
                        r = score(aligned_pred, truth, test, list(base.classes_))
                        rows.append(r)
                        gains.append(r.f_bar - b.f_bar)
                    continue
                few = truth_set.with_labels(
                    np.where(picked, truth, ""), class_names=sorted(set(truth[picked]))
                )
                try:
                    clf, _ = fit_with_real(
                        model(), sim, few, real_share=w, balance=balance, align=align,
                        sim_features=xs, real_features=xr,
                    )  # fmt: skip
                except ClassifierError as exc:
                    print(f"  k={k} {variant} w={w:g}: fit failed: {exc}", flush=True)
                    continue
                r = score(predict(clf, align), truth, test, list(clf.classes_))
                rows.append(r)
                gains.append(r.f_bar - b.f_bar)
                if args.real_only and len(set(truth[picked])) >= 2:
                    try:
                        solo = model().fit(few, features=xr)
                        sp = np.asarray(solo.predict(real_raw, features=xr)).astype(str)
                        alone.append(score(sp, truth, test, list(solo.classes_)).f_bar)
                    except ClassifierError as exc:
                        print(f"  k={k}: real-only fit failed: {exc}", flush=True)
            rec = {c: float(np.mean([r.recall.get(c, np.nan) for r in rows])) for c in classes}
            recalls = " ".join(f"{rec[c]:8.1f}" for c in classes)
            gain = mean_sd(gains) if gains else "           "
            wtxt = f"{w:6g}" if k > 0 else "     -"
            print(
                f"{k:>4} {variant:>11} {wtxt} | {mean_sd([r.f_bar for r in rows]):>14} "
                f"{gain:>12} | {recalls} | {mean_sd(alone):>12} ({len(alone)}/{len(rows)})",
                flush=True,
            )
            out.append({
                "log": rs.name, "k": k, "variant": variant, "weight": w,
                "f_bar": [r.f_bar for r in rows], "gain": gains, "recall": rec,
                "real_only": alone,
            })  # fmt: skip
    print(f"({rs.name}: {time.perf_counter() - t0:.0f} s)", flush=True)
    return out


def write_record(path: Path, results: list[dict[str, object]], argv: list[str]) -> None:
    """The printed rows as a result table (``placelab results``): one row per log, k and
    variant, F-bar and paired gain as mean ± sd over the picks."""
    from placelab import __version__
    from placelab.evaluation import ResultRow, ResultTable, write_result_tables

    def ms(v: object) -> str:
        a = np.asarray(v, dtype=float)
        if a.size == 0:
            return "-"
        sd = f" ± {a.std(ddof=1):.1f}" if a.size > 1 else ""
        return f"{a.mean():.1f}{sd}"

    rows = []
    for r in results:
        gains = np.asarray(r["gain"], dtype=float)
        g = (
            "-"
            if gains.size == 0
            else (
                f"{gains.mean():+.1f}" + (f" ± {gains.std(ddof=1):.1f}" if gains.size > 1 else "")
            )
        )
        rec = r["recall"]
        assert isinstance(rec, dict)
        rows.append(ResultRow(
            key=f"{r['log']} k={r['k']} {r['variant']}",
            cells=(ms(r["f_bar"]), g, *(
                "-" if np.isnan(rec.get(c, np.nan)) else f"{rec[c]:.1f}"
                for c in ("corridor", "room", "doorway")
            ), ms(r["real_only"])),
        ))  # fmt: skip
    write_result_tables(path, [ResultTable(
        id="few-labels",
        title="Real logs: the default path plus k labelled real scans (train --real LOG "
        "--real-labels FEW.csv)",
        command="python benchmarks/bench_fewlabels.py " + " ".join(argv),
        measured=f"{time.strftime('%Y-%m-%d')}, placelab {__version__}, load "
        f"{os.getloadavg()[0]:.1f}",
        columns=("log, k, variant", "F-bar", "gain over the default path", "recall corridor",
                 "recall room", "recall doorway", "real only"),
        rows=tuple(rows),
        notes="k scans picked as contiguous stretches (one per 50 labels), tested on the rest "
        "of the log with 10 scans either side of each stretch left out; mean ± sd over the "
        "picks; gain paired against the simulated model alone (the default path) on the same "
        "test scans. Variants: scan = every real scan weighs the same (the earlier rule), "
        "class = each real class weighs the share of the simulated scans of its class, +align "
        "= the real log standardised onto the simulated features (train and classify). "
        "Which labels chose what: docs/few-labels.md.",
    )])  # fmt: skip
    print(f"wrote {path}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--set", action="append", choices=sorted(REAL_SETS), default=None)
    ap.add_argument("--scale", type=float, default=1.0, help="simulate --scale (1 = README)")
    ap.add_argument("--ks", default="0,25,50,100,200", help="labelled real scans per fit")
    ap.add_argument("--picks", type=int, default=5, help="random picks per k")
    ap.add_argument("--gap", type=int, default=10, help="scans left out of the test either side")
    ap.add_argument(
        "--weights", default=f"{DEFAULT_REAL_SHARE:g}", help="real shares (train --real-weight)"
    )
    ap.add_argument("--no-real-only", dest="real_only", action="store_false")
    ap.add_argument(
        "--variants", default="scan", help=f"ways of fitting the real scans, of {list(VARIANTS)}"
    )
    ap.add_argument(
        "--sim-root", type=Path, default=None, help="keep (and reuse) the simulated suites here"
    )
    ap.add_argument("--record", type=Path, default=None, help="write the rows as a result table")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    args.ks = [int(v) for v in args.ks.split(",")]
    args.weights = [float(v) for v in args.weights.split(",")]
    args.variants = [v.strip() for v in args.variants.split(",")]
    for v in args.variants:
        parse_variant(v)
    sets = available_sets(args.set)
    if not sets:
        raise SystemExit("none of the labelled real logs is on disk (../shared/datasets-raw)")
    results: list[dict[str, object]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for rs in sets:
            results += bench_set(rs, args, Path(tmp))
    if args.record is not None:
        write_record(args.record, results, sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    main()
