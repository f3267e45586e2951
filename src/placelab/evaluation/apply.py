"""Applying a trained classifier to scans and writing what ``placelab classify`` promises: the
predictions CSV, scores against the input's own labels, and optionally the run map."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

from placelab.classifier import ClassifierWarning, PlaceClassifier, ScanPredictions
from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.metrics import Metrics, classification_metrics
from placelab.scan import ScanSet


@dataclass(frozen=True)
class ClassifyResult:
    """What :func:`classify_scans` did.

    Attributes:
        predictions: per-scan posteriors and labels (written to ``csv``).
        csv: the predictions CSV.
        metrics: :func:`classification_metrics` against the input's labels (scans whose class
            the model knows), or None when the input has none.
        plot: the map PNG, if one was asked for.
        notes: warnings about the input (e.g. another maximum range than in training).
    """

    predictions: ScanPredictions
    csv: Path
    metrics: Metrics | None
    plot: Path | None
    notes: tuple[str, ...]


def classify_scans(
    classifier: PlaceClassifier, scans: ScanSet, out: Path, *, plot: Path | None = None
) -> ClassifyResult:
    """Classify every scan of ``scans`` with ``classifier``; predictions CSV to ``out``
    (:data:`placelab.classifier.PREDICTION_COLUMNS` schema), the run map coloured by the
    predicted class to ``plot`` (needs poses)."""
    if plot is not None and not scans.has_poses:
        raise EvaluationError(f"--plot {plot}: the input has no poses, so there is no map to draw")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ClassifierWarning)
        preds = classifier.classify(scans)
    notes = tuple(str(w.message) for w in caught if issubclass(w.category, ClassifierWarning))
    preds.write_csv(out)
    y_true = preds.true_codes()
    metrics = None
    if (y_true >= 0).any():
        metrics = classification_metrics(y_true, preds.codes, preds.class_names)
    if plot is not None:
        from placelab.evaluation.plots import plot_run_map
        from placelab.viz import map_background

        bg = map_background(scans)
        assert scans.poses is not None  # checked above
        has_labels = bool((scans.label_names != "").any())
        plot_run_map(
            plot, scans.poses, y_true if has_labels else None, preds.codes,
            list(preds.class_names), walls=bg.walls, endpoints=bg.endpoints,
            title=f"{len(scans)} scans", pred_title="predicted",
        )  # fmt: skip
    return ClassifyResult(preds, Path(out), metrics, plot, notes)
