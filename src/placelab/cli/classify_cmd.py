"""``placelab classify``: apply a saved model to scans; per-scan predictions as CSV."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import typer

from placelab.cli._common import err, out
from placelab.cli._inputs import (
    FormatOpt,
    LabelsOpt,
    LaserOpt,
    LayoutOpt,
    OdomTopicOpt,
    RangeMaxOpt,
    SkipBadOpt,
    TopicOpt,
    load_inputs,
)
from placelab.cli.train_cmd import expand_inputs
from placelab.evaluation import EvaluationError, classification_metrics
from placelab.features import FeatureConfig, extract_features
from placelab.models import load_model
from placelab.scan import BeamLayout, ScanSet


def classify(
    inputs: list[Path] = typer.Argument(..., help="Scan-set files, folders of them, or logs."),
    model: Path = typer.Option(..., "--model", "-m", help="Model file written by train."),
    output: Path = typer.Option(
        Path("predictions.csv"), "-o", "--out", help="Predictions CSV to write."
    ),
    plot: Path | None = typer.Option(
        None, "--plot", help="Also draw the run map coloured by predicted class (PNG)."
    ),
    format: FormatOpt = None,
    labels: LabelsOpt = None,
    skip_bad: SkipBadOpt = False,
    topic: TopicOpt = None,
    odom_topic: OdomTopicOpt = None,
    layout: LayoutOpt = None,
    laser: LaserOpt = "front",
    range_max: RangeMaxOpt = None,
) -> None:
    """Classify every input scan: CSV with scan_index, timestamp, label and one probability
    column per class (p_<class>), in input order. Labelled inputs also get their scores."""
    est, meta = load_model(model)
    scans = load_inputs(
        expand_inputs(list(inputs)), format=format, labels=labels, skip_bad=skip_bad,
        topic=topic, odom_topic=odom_topic, layout=layout, laser=laser, range_max=range_max,
    )  # fmt: skip
    for key in ("layout", "class_names", "feature_config"):
        if key not in meta:
            raise EvaluationError(
                f"{model}: model metadata lacks {key!r}; was it written by train?"
            )
    trained = BeamLayout.from_dict(meta["layout"])
    if not trained.matches(scans.layout):
        raise EvaluationError(
            f"{model} was trained on scans with {trained.describe()}, but the input has "
            f"{scans.layout.describe()}; the features depend on the beam layout, so train a "
            f"model on scans of this layout (e.g. simulate with a matching --laser preset)"
        )
    config = FeatureConfig.from_dict(meta["feature_config"])
    if (
        config.range_cap is None
        and meta.get("range_max") is not None
        and not math.isclose(float(meta["range_max"]), scans.range_max)
    ):
        err.print(
            f"warning: the model was trained with range_max {meta['range_max']:g} m, the input "
            f"has {scans.range_max:g} m and no range cap is set; features of long readings "
            f"will differ (train with --range-cap)",
            markup=False,
        )
    if plot is not None and not scans.has_poses:
        raise EvaluationError(f"--plot {plot}: the input has no poses, so there is no map to draw")
    names = [str(c) for c in meta["class_names"]]
    X = extract_features(scans, config)
    runs = np.asarray(scans.runs)
    raw = np.asarray(est.predict_proba(X, runs=runs))
    proba = np.zeros((len(scans), len(names)))
    proba[:, np.asarray(est.classes_, dtype=np.int64)] = raw
    pred = proba.argmax(axis=1)
    write_predictions(output, scans.timestamps, pred, proba, names)
    counts = {n: int((pred == k).sum()) for k, n in enumerate(names) if (pred == k).any()}
    out.print(f"{output}: {len(scans)} scans, predicted {counts}", markup=False)
    y_true = _true_codes(scans.label_names, names)
    if y_true is not None and (y_true >= 0).any():
        m = classification_metrics(y_true, pred, names)
        out.print(
            f"against the input's labels ({m['n']} scans): accuracy {m['accuracy']:.1f} %, "
            f"F-bar {m['f_bar']:.1f} %",
            markup=False,
        )
    if plot is not None:
        _plot(plot, scans, pred, y_true, names)
        out.print(f"map: {plot}", markup=False)


def _true_codes(label_names: np.ndarray, names: list[str]) -> np.ndarray | None:
    """The input's labels as codes into the model's classes (-1 for unknown/unlabeled)."""
    if not (label_names != "").any():
        return None
    lut = {n: k for k, n in enumerate(names)}
    return np.array([lut.get(str(s), -1) for s in label_names], dtype=np.int64)


def write_predictions(
    path: Path, timestamps: np.ndarray, pred: np.ndarray, proba: np.ndarray, names: list[str]
) -> None:
    """``scan_index, timestamp, label, p_<class>...``; one row per scan in input order."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["scan_index", "timestamp", "label", *[f"p_{n}" for n in names]])
        for i in range(len(pred)):
            t = float(timestamps[i])
            w.writerow([
                i, "" if not math.isfinite(t) else f"{t:.6f}", names[pred[i]],
                *(f"{v:.6g}" for v in proba[i]),
            ])  # fmt: skip


def _plot(
    path: Path, scans: ScanSet, pred: np.ndarray, y_true: np.ndarray | None, names: list[str]
) -> None:
    from placelab.evaluation.plots import plot_run_map
    from placelab.viz import scan_endpoints

    walls = scans.meta.get("walls")
    endpoints = None
    if not walls:
        endpoints = scan_endpoints(
            scans.ranges, scans.layout.angles, scans.poses, range_max=scans.range_max,
            max_points=80_000,
        )  # fmt: skip
    plot_run_map(
        path, scans.poses, y_true, pred, names, walls=walls or None, endpoints=endpoints,
        title=f"{len(scans)} scans", pred_title="predicted",
    )  # fmt: skip
