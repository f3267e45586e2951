"""Writing a report folder from experiment results.

Layout of ``DIR`` (one or more experiments)::

    report.md                       tables laid out like Tables III-V of Premebida et al.
                                    (IROS 2015), figure links
    results.json                    everything machine-readable: config, seed, versions, metrics
    metrics.csv                     one row per (experiment, table, split, method, metric, class)
    config/<experiment>.toml        the experiment file as given (when it came from a file)
    predictions/<experiment>/<split>__<method>__rep<r>.csv   per-scan predictions
    figures/<experiment>/...png     maps, confusion matrices, per-class bars, reliability

The numbers in report.md, results.json and metrics.csv are computed from the same predictions
that the CSV files hold (a test recomputes them from the CSVs).
"""

from __future__ import annotations

import csv
import datetime as _dt
import json
import math
import platform
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from placelab._version import __version__
from placelab.classifier import ScanPredictions
from placelab.evaluation.ablation import (
    ablation_figure,
    ablation_markdown,
    ablation_rows,
    domain_rows,
)
from placelab.evaluation.experiment import DATA_SOURCES
from placelab.evaluation.metrics import CLASS_METRICS, AggregateMetrics, Stat
from placelab.evaluation.plots import (
    plot_class_bars,
    plot_confusions,
    plot_reliability,
    plot_run_map,
)
from placelab.evaluation.protocols import protocol_for
from placelab.evaluation.results import ExperimentResult, Prediction, TableResult, safe_name


def versions() -> dict[str, str]:
    """Versions of placelab, Python and the numeric libraries (for reproducibility)."""
    out = {
        "placelab": __version__,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
    }
    for pkg in ("numpy", "scipy", "scikit-learn", "numba", "matplotlib", "skops"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "absent"
    return out


def json_default(o: Any) -> Any:
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON-serialisable: {type(o).__name__}")


def json_safe(o: Any) -> Any:
    """NaN -> None recursively (JSON has no NaN)."""
    if isinstance(o, dict):
        return {k: json_safe(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [json_safe(v) for v in o]
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def prediction_file(exp_name: str, p: Prediction) -> str:
    """Relative path of a prediction CSV inside the report folder."""
    return (
        f"predictions/{safe_name(exp_name)}/{safe_name(p.split)}__{safe_name(p.method)}"
        f"__rep{p.repetition}.csv"
    )


def write_predictions_csv(path: Path, p: Prediction) -> None:
    """Per-scan predictions in the one predictions schema of ``placelab classify``
    (:data:`placelab.classifier.PREDICTION_COLUMNS`, then ``p_<class>...``)."""
    names = np.asarray(p.class_names, dtype=str)
    true = np.where(p.y_true >= 0, names[np.maximum(p.y_true, 0)], "")
    ScanPredictions(
        class_names=tuple(p.class_names), proba=np.asarray(p.proba, dtype=np.float64),
        true_labels=true, runs=np.asarray(p.runs, dtype=str),
        timestamps=np.asarray(p.timestamps, dtype=np.float64), poses=p.poses,
        decisions=np.asarray(p.y_pred, dtype=np.int64),
    ).write_csv(path)  # fmt: skip


def _fmt_float(v: float) -> str:
    return "" if not math.isfinite(float(v)) else f"{float(v):.6f}"


def format_cell(stat: Stat | None, reps: int) -> str:
    if stat is None or not math.isfinite(stat.mean):
        return "-"
    if reps > 1:
        return f"{stat.mean:.1f} ± {stat.std:.1f}"
    return f"{stat.mean:.1f}"


def _table_columns(t: TableResult, labels: dict[str, str]) -> list[tuple[str, str, str]]:
    """``(split, method key, header)`` for every column, with the best-of column per split."""
    cols = []
    one = len(t.splits) == 1  # then the split is named above the table, not in every header
    for s in t.splits:
        pre = "" if one else f"{s}<br>"
        for m in t.methods:
            if not t.spec.show_best_of and m in t.spec.best_of and s in t.best:
                continue
            if (s, m) in t.cells:
                cols.append((s, m, f"{pre}{labels.get(m, m)}"))
        if s in t.best:
            cols.append((s, t.best[s], f"{pre}{t.spec.best_label}*"))
    return cols


#: Widest table written as one: wider ones are split, one table per split (train -> test pair)
#: or, for one split with many methods, per group of methods.
MAX_TABLE_COLUMNS = 12

#: What the rows of a table mean, printed once before the first table of a report.
DEFINITIONS = (
    "Rows: **F-bar** = the average F-measure over the classes present in the test data "
    "(F = 2PR/(P+R) of each class's precision P and recall R), the summary score of Premebida "
    "et al., IROS 2015; **Re** *class* = recall of that class (the share of its test scans "
    "classified as it); **accuracy** = share of test scans classified correctly; **ECE** = "
    "expected calibration error of the top-class posterior (10 equal-width confidence bins; "
    "0 = the posteriors are as confident as they are right). All in percent."
)


def paper_names(text: str) -> str:
    """Experiment texts say "the seed" for the paper placelab implements; a reader of a report
    needs its name."""
    paper = "Premebida et al. (IROS 2015)"
    for old, new in (
        ("The seed paper's", f"{paper}'s"),
        ("the seed paper's", f"{paper}'s"),
        ("The seed paper", paper),
        ("the seed paper", paper),
        ("the seed's", f"{paper}'s"),
        ("The seed's", f"{paper}'s"),
        ("The seed", paper),
        ("Beyond the seed", f"Beyond {paper}"),
        ("the seed", paper),
        ("Seed Tables", f"{paper}, Tables"),
        ("seed Tables", f"{paper}, Tables"),
        ("seed Table ", f"{paper}, Table "),
    ):
        text = text.replace(old, new)
    return text


def unseen_test_classes(predictions: Sequence[Prediction]) -> dict[str, list[str]]:
    """``{split: [classes]}``: test classes (with test scans) that the split's model was not
    trained on. The runner spreads a model's columns over the split's class list with 0 for
    classes it does not know (``proba_for``), so a class whose posterior is exactly 0 on every
    test scan is one the training data never had."""
    out: dict[str, set[str]] = {}
    for p in predictions:
        proba = np.asarray(p.proba)
        y = np.asarray(p.y_true)
        for k, c in enumerate(p.class_names):
            if (y == k).any() and not proba[:, k].any():
                out.setdefault(p.split, set()).add(c)
    return {s: sorted(cs) for s, cs in out.items()}


def _column_groups(
    cols: list[tuple[str, str, str]], splits: Sequence[str]
) -> list[tuple[str, list[tuple[str, str, str]]]]:
    """Columns in tables of at most :data:`MAX_TABLE_COLUMNS`: one per split when there are
    several, else chunks of methods; ``(heading, columns)`` (no heading: one table)."""
    if len(cols) <= MAX_TABLE_COLUMNS:
        return [("", cols)]
    if len(splits) > 1:
        groups = []
        for split in splits:
            mine = [(s, m, h.split("<br>")[-1]) for s, m, h in cols if s == split]
            if mine:
                groups.append((f"train -> test = `{split}`", mine))
        return groups
    n = MAX_TABLE_COLUMNS
    chunks = [cols[i : i + n] for i in range(0, len(cols), n)]
    return [(f"methods {k + 1} of {len(chunks)}", c) for k, c in enumerate(chunks)]


def table_markdown(
    t: TableResult,
    labels: dict[str, str],
    reps: int,
    unseen: Mapping[str, Sequence[str]] | None = None,
) -> str:
    """One table in the paper's layout: rows F-bar, per-class recall, accuracy, ECE; columns
    split/method. Wider than :data:`MAX_TABLE_COLUMNS` columns it becomes several tables (one
    per split, or per group of methods). ``unseen`` (``{split: classes}``, see
    :func:`unseen_test_classes`) marks with a dagger the columns whose test data has classes
    the training data never had."""
    unseen = unseen or {}
    class_names = _class_union(t)
    parts = []
    for heading, cols in _column_groups(_table_columns(t, labels), t.splits):
        heads = [h + (" †" if unseen.get(s) else "") for s, _, h in cols]
        lines = ["| | " + " | ".join(heads) + " |", "|---|" + "---:|" * len(cols)]

        def row(name: str, get: Any, cols: list[tuple[str, str, str]] = cols) -> str:
            cells = " | ".join(format_cell(get(t.cells[(s, m)]), reps) for s, m, _ in cols)
            return f"| {name} | {cells} |"

        def recall(c: AggregateMetrics, cname: str) -> Stat | None:
            pc = c.per_class.get(cname)
            return None if pc is None else pc.recall

        lines.append(row("**F-bar**", lambda c: c.f_bar))
        for cname in class_names:
            lines.append(row(f"Re {cname}", lambda c, cname=cname: recall(c, cname)))
        lines.append(row("accuracy", lambda c: c.accuracy))
        lines.append(row("ECE", lambda c: c.ece))
        parts.append((f"{heading}:\n\n" if heading else "") + "\n".join(lines))
    out = "\n\n".join(parts)
    flagged = {s: cs for s, cs in unseen.items() if cs and s in t.splits}
    if flagged:
        which = "; ".join(f"{s}: {', '.join(cs)}" for s, cs in flagged.items())
        out += (
            f"\n\n† the test data has classes the training data never had ({which}): the model "
            f"cannot name them, so their scans count as errors (recall 0, in F-bar and accuracy)."
        )
    if t.best:
        chosen = ", ".join(f"{s}: {labels.get(m, m)}" for s, m in t.best.items())
        among = [labels.get(m, m) for m in t.spec.best_of]
        out += (
            f"\n\n\\* {t.spec.best_label}: the method of {among} "
            f"with the highest test F-bar on that split ({chosen}). The choice is made on the "
            f"test data, so it favours the baseline."
        )
    return out


def _figures(
    res: ExperimentResult, t: TableResult, fig_dir: Path, rel: Path
) -> list[tuple[str, str]]:
    """Draw the table's figures; returns ``(caption, relative path)``."""
    exp = res.experiment
    out: list[tuple[str, str]] = []
    labels = res.labels
    tid = safe_name(t.spec.id)
    preds0 = {(s, m): res.predictions.get((s, m, 0)) for s in t.splits for m in t.methods}
    if "maps" in t.spec.figures:
        mm = t.spec.map_method or t.spec.methods[-1]
        for s in t.splits:
            p = preds0.get((s, mm))
            if p is None or p.poses is None or not np.isfinite(p.poses[:, :2]).any():
                continue
            info = res.test_meta.get(s)
            bg = info.background if info is not None else None
            path = fig_dir / f"table-{tid}_map_{safe_name(s)}.png"
            plot_run_map(
                path,
                p.poses,
                p.y_true,
                p.y_pred,
                p.class_names,
                walls=None if bg is None else bg.walls,
                endpoints=None if bg is None else bg.endpoints,
                title=f"{exp.name}, table {t.spec.id}, {s}: the test scans, repetition 0 "
                f"(seed {exp.seed})",
                pred_title=labels.get(mm, mm),
            )
            out.append(
                (
                    f"Test scans of {s} (repetition 0): ground truth (left), "
                    f"{labels.get(mm, mm)} (right)",
                    str(rel / path.name),
                )
            )
    shown = _figure_cells(t, labels)
    names = _class_union(t)
    if "confusion" in t.spec.figures and shown:
        cells = [
            (f"{s}: {lab}", t.cells[(s, m)].confusion.tolist(), list(t.cells[(s, m)].class_names))
            for s, m, lab in shown
        ]
        path = fig_dir / f"table-{tid}_confusion.png"
        plot_confusions(
            path, cells,
            title=f"Table {t.spec.id}: confusion matrices, one per split and method (rows true, "
            f"columns predicted; {_summed_over(exp.repetitions)})",
            ncols=max(1, len(shown) // len(t.splits)),
        )  # fmt: skip
        out.append(("Confusion matrices", str(rel / path.name)))
    if "bars" in t.spec.figures and shown:
        groups = []
        for s in t.splits:
            by_m = {}
            panel = s
            for s2, m, lab in shown:
                if s2 != s:
                    continue
                if m == t.best.get(s) and lab.startswith(t.spec.best_label):
                    # one name (and colour) for the best-of column in every panel; which
                    # method it was on this split goes into the panel title
                    lab = t.spec.best_label
                    panel = f"{s} ({lab}: {labels.get(m, m)})"
                c = t.cells[(s, m)]
                vals = {
                    cn: c.per_class[cn].f_measure.mean if cn in c.per_class else None
                    for cn in names
                }
                vals = {k: (None if not _finite(v) else v) for k, v in vals.items()}
                vals["__mean__"] = c.f_bar.mean
                by_m[lab] = vals
            groups.append((panel, by_m))
        path = fig_dir / f"table-{tid}_per-class.png"
        plot_class_bars(
            path, groups, names, metric="F-measure",
            title=f"Table {t.spec.id}: per-class F-measure, one panel per split "
            f"({_mean_over(exp.repetitions)}; 'mean' = F-bar; classes absent from a split's "
            f"test data have no bars)",
        )  # fmt: skip
        out.append(("Per-class F-measure", str(rel / path.name)))
    if "reliability" in t.spec.figures:
        from placelab.evaluation.metrics import pooled_calibration

        curves = []
        pooled = sorted({s for (s, mk, _r) in res.predictions if s in t.splits})
        for m in t.methods:
            ps = [p for (s, mk, _r), p in res.predictions.items() if mk == m and s in t.splits]
            if not ps:
                continue
            parts = [(p.y_true, p.proba) for p in ps]
            curves.append((labels.get(m, m), pooled_calibration(parts)))
        path = fig_dir / f"table-{tid}_reliability.png"
        plot_reliability(
            path,
            curves,
            title=f"Table {t.spec.id}: reliability of the posteriors, test scans pooled over "
            f"{_split_list(pooled)}"
            + (f" and {exp.repetitions} repetitions" if exp.repetitions > 1 else ""),
        )
        out.append(("Reliability diagram", str(rel / path.name)))
    out += protocol_for(t.spec.protocol).draw(res, t, fig_dir, rel)
    out += ablation_figure(res, t, fig_dir, rel)
    return out


def _mean_over(n: int) -> str:
    return "one repetition" if n == 1 else f"mean over {n} repetitions"


def _summed_over(n: int) -> str:
    return "counts of one repetition" if n == 1 else f"counts summed over {n} repetitions"


def _split_list(splits: Sequence[str], most: int = 4) -> str:
    """``split a``, ``splits a, b, c`` or ``7 splits (a, b, ...)``: what a figure pools."""
    if len(splits) == 1:
        return f"split {splits[0]}"
    if len(splits) <= most:
        return "splits " + ", ".join(splits)
    return f"{len(splits)} splits ({', '.join(splits[:2])}, ...)"


def _weights_markdown(res: ExperimentResult, t: TableResult) -> str:
    """The mixture weights (and entropies) of the table's fitted mixtures, repetition 0."""
    parts = []
    for s in t.splits:
        for m in t.spec.methods:
            p = res.predictions.get((s, m, 0))
            info = p.model_info if p is not None else None
            if info is None or info.weights is None:
                continue
            w = " / ".join(f"{n} {v:.2f}" for n, v in info.weights.items())
            h = info.entropies
            hs = f" (H {' / '.join(f'{v:.2f}' for v in h.values())} nats)" if h else ""
            parts.append(f"{s} {res.labels.get(m, m)}: {w}{hs}")
    if not parts:
        return ""
    return "Mixture weights (repetition 0): " + "; ".join(parts) + "."


def _class_union(t: TableResult) -> list[str]:
    """Every class of the table's cells, in order of first appearance (splits of different
    buildings can have different classes, e.g. only FR101 has a hall)."""
    names: list[str] = []
    for c in t.cells.values():
        names += [n for n in c.class_names if n not in names]
    return names


def _finite(v: Any) -> bool:
    return v is not None and math.isfinite(v)


def _figure_cells(t: TableResult, labels: dict[str, str]) -> list[tuple[str, str, str]]:
    """``(split, method, label)`` of the cells the confusion and bar figures show."""
    chosen = t.spec.figure_methods or tuple(m for m in t.spec.methods)
    out = []
    for s in t.splits:
        for m in chosen:
            if m == "best":
                if s in t.best:
                    b = t.best[s]
                    out.append((s, b, f"{t.spec.best_label} ({labels.get(b, b)})"))
            elif (s, m) in t.cells:
                out.append((s, m, labels.get(m, m)))
    return out


def _data_markdown(res: ExperimentResult) -> str:
    lines = []
    exp, summary = res.experiment, res.data_summary
    for d, spec, label in (
        (summary.train_data, exp.train_data, "training data"),
        (summary.data, exp.data, "evaluation data"),
    ):
        if not d or spec is None:
            continue
        lines.append(
            f"- {label}: source `{spec.source}`"
            + (f", scale {spec.scale:g}" if DATA_SOURCES[spec.source].simulated else "")
        )
        describe = protocol_for(res.experiment.tables[0].protocol).describe
        lines += [f"  - {describe(b, info)}" for b, info in d.items()]
    return "\n".join(lines)


@dataclass(frozen=True)
class ReportContext:
    """What every part of a report states about the run: time, versions, command."""

    created: str
    versions: dict[str, str]
    command: tuple[str, ...] | None


def write_report(
    results: ExperimentResult | Sequence[ExperimentResult],
    out_dir: str | Path,
    *,
    figures: bool = True,
    command: Sequence[str] | None = None,
) -> Path:
    """Write report.md, results.json, metrics.csv, predictions and figures to ``out_dir``.

    Each file has its own writer (:func:`write_predictions`, :func:`write_results_json`,
    :func:`write_metrics_csv`, :func:`write_markdown`); they read the same results, so their
    numbers agree.

    Parameters
    ----------
    results : ExperimentResult or sequence of ExperimentResult
        The results of one or more experiments (one report).
    out_dir : str or Path
        The report's folder (created if needed).
    figures : bool, default=True
        Draw the figures the tables name.
    command : sequence of str or None
        The command line the report states (None: not stated).

    Returns
    -------
    Path
        The path of report.md.
    """
    res_list = [results] if isinstance(results, ExperimentResult) else list(results)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ctx = ReportContext(
        created=_dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        versions=versions(),
        command=None if command is None else tuple(command),
    )
    copied = [_copy_config(res, out) for res in res_list]
    files = {id(res): write_predictions(res, out) for res in res_list}
    write_results_json(res_list, out, ctx, files)
    write_metrics_csv(res_list, out)
    written = {"results.json", "metrics.csv"}
    written |= {"config/"} if any(copied) else set()
    written |= {"predictions/"} if any(files.values()) else set()
    return write_markdown(res_list, out, ctx, figures=figures, written=frozenset(written))


def _copy_config(res: ExperimentResult, out: Path) -> bool:
    """Copy the experiment file to ``config/`` (when it came from a file); whether it did."""
    exp = res.experiment
    if exp.source_path and Path(exp.source_path).is_file():
        cfg = out / "config" / f"{safe_name(exp.name)}.toml"
        cfg.parent.mkdir(parents=True, exist_ok=True)
        cfg.write_text(Path(exp.source_path).read_text(encoding="utf-8"), encoding="utf-8")
        return True
    return False


def write_predictions(res: ExperimentResult, out: Path) -> dict[tuple[str, str, int], str]:
    """One predictions CSV per (split, method, repetition) under ``out``; returns the relative
    file of each."""
    files = {}
    for key, p in res.predictions.items():
        rel = prediction_file(res.experiment.name, p)
        write_predictions_csv(out / rel, p)
        files[key] = rel
    return files


def _prediction_entry(p: Prediction, rel: str) -> dict[str, Any]:
    return {
        "split": p.split,
        "method": p.method,
        "repetition": p.repetition,
        "file": rel,
        "class_names": p.class_names,
        "metrics": None if p.metrics is None else p.metrics.to_dict(),
        "calibration": {} if p.calibration is None else p.calibration.to_dict(),
        "model_info": p.model_info.to_dict(),
        "fit_seconds": p.fit_seconds,
        "predict_seconds": p.predict_seconds,
    }


def _table_entry(res: ExperimentResult, t: TableResult) -> dict[str, Any]:
    cells = [
        {"split": s, "method": m, "label": res.labels.get(m, m), "metrics": c.to_dict()}
        for (s, m), c in t.cells.items()
    ]
    return {
        "id": t.spec.id,
        "title": t.spec.title,
        "protocol": t.spec.protocol,
        "splits": t.splits,
        "methods": t.methods,
        "best": t.best,
        "cells": cells,
        **protocol_for(t.spec.protocol).tables_json(res, t),
        **({"domain": {s: v.to_dict() for s, v in domain_rows(t)}} if t.domain else {}),
        **({"ablation": [r.to_dict() for r in ablation_rows(res, t)]} if t.spec.variants else {}),
    }


def write_results_json(
    res_list: Sequence[ExperimentResult],
    out: Path,
    ctx: ReportContext,
    files: Mapping[int, Mapping[tuple[str, str, int], str]],
) -> Path:
    """results.json: configuration, data summary, table cells and every prediction's metrics
    (``files``: the prediction CSVs of :func:`write_predictions`, by ``id`` of the result)."""
    experiments = []
    for res in res_list:
        exp = res.experiment
        rels = files.get(id(res), {})
        experiments.append(
            {
                "name": exp.name,
                "title": exp.title,
                "seed": exp.seed,
                "repetitions": exp.repetitions,
                "seconds": res.seconds,
                "config": exp.to_dict(),
                "config_raw": exp.raw,
                "data": res.data_summary.to_dict(),
                "labels": res.labels,
                "tables": [_table_entry(res, t) for t in res.tables],
                "predictions": [
                    _prediction_entry(p, rels.get(k, prediction_file(exp.name, p)))
                    for k, p in res.predictions.items()
                ],
            }
        )
    js = {
        "placelab_version": __version__,
        "created": ctx.created,
        "versions": ctx.versions,
        "command": None if ctx.command is None else list(ctx.command),
        "experiments": experiments,
    }
    path = out / "results.json"
    path.write_text(json.dumps(json_safe(js), indent=1, default=json_default), encoding="utf-8")
    return path


#: Columns of metrics.csv.
METRICS_CSV_COLUMNS = (
    "experiment", "table", "split", "method", "label", "metric", "class", "mean", "std", "n",
)  # fmt: skip


def write_metrics_csv(res_list: Sequence[ExperimentResult], out: Path) -> Path:
    """metrics.csv: one row per (experiment, table, split, method, metric, class)."""
    path = out / "metrics.csv"
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(METRICS_CSV_COLUMNS)
        for res in res_list:
            for t in res.tables:
                for (s, m), c in t.cells.items():
                    label = res.labels.get(m, m)
                    w.writerows(_csv_rows(res.experiment.name, t.spec.id, s, m, label, c))
                # the domain score belongs to a split, not to a method
                for s, st in domain_rows(t):
                    w.writerow([res.experiment.name, t.spec.id, s, "", "", "domain_auc", "",
                                st.mean, st.std, st.n])  # fmt: skip
    return path


def _header_markdown(ctx: ReportContext, written: frozenset[str]) -> list[str]:
    """The report's opening; it names only the files and folders of ``written`` (what this
    run wrote), never one it did not."""
    vers = ctx.versions
    where = []
    if "results.json" in written:
        cfg = " (and the experiment file in `config/`)" if "config/" in written else ""
        where.append(f"The exact configuration, seeds and versions are in `results.json`{cfg}")
    if "metrics.csv" in written:
        where.append("every number of the tables in `metrics.csv`")
    if "predictions/" in written:
        where.append("per-scan predictions in `predictions/`")
    files = ("; ".join(where) + ". ") if where else ""
    return [
        "# placelab evaluation report",
        "",
        f"Created {ctx.created} with placelab {vers['placelab']} (Python {vers['python']}, "
        f"scikit-learn {vers['scikit-learn']}, numpy {vers['numpy']}). {files}Cells are "
        f"percent; with several repetitions, mean ± sample std.",
        "",
        DEFINITIONS,
        "",
    ]


def _experiment_markdown(res: ExperimentResult, out: Path, *, figures: bool) -> list[str]:
    exp = res.experiment
    md = [f"## {paper_names(exp.title)}", ""]
    if exp.description:
        md += [paper_names(exp.description.strip()), ""]
    md += [
        f"Experiment `{exp.name}`, seed {exp.seed}, {exp.repetitions} repetition(s) "
        f"(seeds {exp.seed}..{exp.seed + exp.repetitions - 1}), ran in {res.seconds:.1f} s.",
        "",
        _data_markdown(res),
        "",
    ]
    unseen = unseen_test_classes(list(res.predictions.values()))
    for t in res.tables:
        md += [
            f"### Table {t.spec.id}: {paper_names(t.spec.title)}",
            "",
            f"Protocol: {protocol_for(t.spec.protocol).text}.",
            "",
        ]
        if t.spec.note:
            md += [paper_names(t.spec.note.strip()), ""]
        if len(t.splits) == 1:
            md += [f"Split: train -> test = `{t.splits[0]}`.", ""]
        if t.spec.variants:  # an ablation: a row per variant
            md += [ablation_markdown(res, t), ""]
        else:
            # a protocol whose splits are drawn once has one repetition of each cell
            reps = exp.repetitions if protocol_for(t.spec.protocol).repeated else 1
            md += [table_markdown(t, res.labels, reps, unseen), ""]
            if t.domain:
                scores = ", ".join(f"`{s}` {v.mean:.3f}" for s, v in domain_rows(t))
                md += [f"Domain score (AUC, 0.5 = no gap): {scores}.", ""]
        weights = "" if t.spec.variants else _weights_markdown(res, t)  # results.json has them
        if weights:
            md += [weights, ""]
        section = protocol_for(t.spec.protocol).markdown(res, t)
        if section:
            md += [section, ""]
        if figures:
            rel = Path("figures") / safe_name(exp.name)
            for caption, fig in _figures(res, t, out / rel, rel):
                md += [f"![{caption}]({fig})", ""]
    return md


def write_markdown(
    res_list: Sequence[ExperimentResult],
    out: Path,
    ctx: ReportContext,
    *,
    figures: bool = True,
    written: frozenset[str] = frozenset(),
) -> Path:
    """report.md (the paper's Tables III-V layout) and, with ``figures``, the figures it
    shows. ``written``: the other files and folders this run wrote (``results.json``,
    ``metrics.csv``, ``config/``, ``predictions/``), the only ones report.md names."""
    md = _header_markdown(ctx, written)
    for res in res_list:
        md += _experiment_markdown(res, out, figures=figures)
    path = out / "report.md"
    path.write_text("\n".join(md).rstrip() + "\n", encoding="utf-8")
    return path


def _csv_rows(
    exp: str, table: str, split: str, method: str, label: str, c: AggregateMetrics
) -> list[list[Any]]:
    rows = []
    for key in ("f_bar", "accuracy", "ece"):
        st = c.stat(key)
        if st is None:
            continue
        n = st.n if key != "ece" else ""  # as before: the ECE's count is not a metric count
        rows.append([exp, table, split, method, label, key, "", st.mean, st.std, n])
    for cname, d in c.per_class.items():
        for key in CLASS_METRICS:
            st = getattr(d, key)
            rows.append([exp, table, split, method, label, key, cname, st.mean, st.std, st.n])
    return rows
