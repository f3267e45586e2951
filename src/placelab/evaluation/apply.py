"""Applying a trained classifier to scans and writing what ``placelab classify`` promises: the
predictions CSV, scores against the input's own labels, and optionally the run map."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from placelab.classifier import AdaptReport, ClassifierWarning, PlaceClassifier, ScanPredictions
from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.metrics import Metrics
from placelab.evaluation.results import safe_name
from placelab.evaluation.score import ScoreEntry, score_scan_predictions
from placelab.scan import ScanSet


@dataclass(frozen=True)
class ClassifyResult:
    """What :func:`classify_scans` did.

    Attributes
    ----------
    predictions : ScanPredictions
        Per-scan posteriors and labels (written to ``csv``).
    csv : Path
        The predictions CSV.
    score : ScoreEntry or None
        The predictions scored against the input's labels by the rule of ``placelab score``
        (:func:`placelab.evaluation.score.score_scan_predictions`: scans without a label
        left out and counted, classes the model does not know scored as errors), or None
        when the input has no label.
    plots : tuple of Path
        The map PNGs (one per run), if asked for.
    notes : tuple of str
        Warnings about the input (e.g. another maximum range than in training).
    adapt : AdaptReport or None
        How the model was adapted to the input (``adapt=True``), else None.
    """

    predictions: ScanPredictions
    csv: Path
    score: ScoreEntry | None
    plots: tuple[Path, ...]
    notes: tuple[str, ...]
    adapt: AdaptReport | None = None

    @property
    def metrics(self) -> Metrics | None:
        """The score's metrics (percent), or None without labels."""
        return None if self.score is None else self.score.metrics


def run_map_paths(plot: Path, runs: Sequence[str]) -> list[Path]:
    """One PNG per run: ``plot`` itself for a single run, else ``<stem>-<run><suffix>``."""
    if len(runs) == 1:
        return [plot]
    return [plot.with_name(f"{plot.stem}-{safe_name(r)}{plot.suffix or '.png'}") for r in runs]


def classify_scans(
    classifier: PlaceClassifier,
    scans: ScanSet,
    out: Path,
    *,
    plot: Path | None = None,
    sources: Sequence[str] | None = None,
    model_name: str = "",
    smooth: bool = False,
    adapt: bool = False,
    adapt_confidence: float = 0.5,
    lag_m: float | None = None,
    align: str | None = None,
    features: ArrayLike | None = None,
) -> ClassifyResult:
    """Classify every scan of ``scans`` with ``classifier`` and write the predictions CSV.

    Parameters
    ----------
    classifier : PlaceClassifier
        The trained classifier.
    scans : ScanSet
        The scans to classify.
    out : Path
        The predictions CSV (:data:`placelab.classifier.PREDICTION_COLUMNS` schema).
    plot : Path or None
        The map of each run coloured by the predicted class (one file per run, see
        :func:`run_map_paths`; needs poses); None: no map.
    sources : sequence of str or None
        The input file of each scan; a ``source`` column is written when it names more
        than one file.
    model_name : str
        The maps' title (default ``""``: the model's preset), with the input.
    smooth : bool
        Posteriors conditioned on the whole run (:meth:`PlaceClassifier.predict_proba`).
    adapt : bool
        Classify with :meth:`PlaceClassifier.adapt` to the input first (self-training on
        its unlabelled scans with ``adapt_confidence``; the input's labels are never read).
    adapt_confidence : float, default=0.5
        The confidence of ``adapt``'s self-training.
    lag_m : float or None
        Fixed-lag posteriors: each scan conditioned on the next ``lag_m`` metres of its run.
    align : str or None
        Label-free alignment of the input's features onto the model's training statistics
        (:meth:`PlaceClassifier.predict_proba`).
    features : array_like or None
        ``(M, F)`` the scans' feature matrix when the caller built it (a fused model's
        features with its map-lookup columns, :mod:`placelab.mapping.fused`); not with
        ``adapt``, which extracts its own.

    Returns
    -------
    ClassifyResult
        The predictions, the CSV, their score against the input's labels, the maps drawn
        and the warnings about the input.
    """
    if adapt and features is not None:
        raise EvaluationError("adapt extracts the input's features itself; give no features")
    if plot is not None and not scans.has_poses:
        raise EvaluationError(f"--plot {plot}: the input has no poses, so there is no map to draw")
    report = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ClassifierWarning)
        if adapt:
            classifier = classifier.adapt(scans, confidence=adapt_confidence)
            report = classifier.adapt_report_
        preds = classifier.classify(
            scans, features=features, smooth=smooth, lag_m=lag_m, align=align
        )
    notes = tuple(str(w.message) for w in caught if issubclass(w.category, ClassifierWarning))
    src = None if sources is None else np.asarray(list(sources), dtype=np.str_)
    if src is not None and src.shape != (len(scans),):
        raise EvaluationError(f"sources: {src.shape[0]} names for {len(scans)} scans")
    if src is not None and len(set(src.tolist())) > 1:
        preds = replace(preds, sources=src)
    rec = np.asarray(scans.record_index, dtype=np.int64)
    if not np.array_equal(rec, np.arange(len(scans))):  # label CSVs index records, not rows
        preds = replace(preds, scan_indices=rec)
    preds.write_csv(out)
    score = None
    if (preds.true_labels != "").any():
        (score,) = score_scan_predictions([(str(out), preds, None)], labels="the input's").entries
    plots: list[Path] = []
    if plot is not None:
        from placelab.evaluation.plots import plot_run_map
        from placelab.viz import map_background

        # true classes the model does not know keep their own colour (not "unlabeled") and
        # count as errors in the map's accuracy, as in the score
        truth = np.asarray(preds.true_labels, dtype=str)
        drawn = list(preds.class_names)
        drawn += sorted({c for c in truth.tolist() if c and c not in drawn})
        lut = {c: k for k, c in enumerate(drawn)}
        y_true = np.array([lut.get(c, -1) if c else -1 for c in truth.tolist()], dtype=np.int64)
        runs = list(scans.run_names)
        name = model_name or classifier.model_name
        for run, png in zip(runs, run_map_paths(plot, runs), strict=True):
            part = scans.by_run(run)
            sel = np.asarray(scans.runs) == run
            bg = map_background(part)
            assert part.poses is not None  # checked above
            has_labels = bool((part.label_names != "").any())
            names = [] if src is None else [Path(s).name for s in src[sel].tolist()]
            where = ", ".join(dict.fromkeys(names))
            title = f"{name} on {where or 'the input'}, run {run} ({len(part)} scans)"
            plot_run_map(
                png, part.poses, y_true[sel] if has_labels else None, preds.codes[sel],
                drawn, walls=bg.walls, endpoints=bg.endpoints,
                title=title, pred_title="predicted",
            )  # fmt: skip
            plots.append(png)
    return ClassifyResult(preds, Path(out), score, tuple(plots), notes, report)
