"""Scoring predictions CSVs against true labels: ``placelab score``.

The true labels come from a label file in any format :func:`placelab.io.read_labels_for`
reads (CSV by ``scan_index`` or ``timestamp``, a labelled map or labelled polygons looked up at
each pose), or from the predictions' own ``true_label`` column (``classify --labels`` writes
it). Scans without a true label are left out of the metrics and counted. Scans whose true class
the model does not know are kept (they count as errors: the model cannot get them right),
counted in :attr:`ScoreEntry.n_unseen` and their classes named in
:attr:`ScoreEntry.unseen_classes`. :func:`score_scan_predictions` is the one home of this rule:
``placelab score`` (from CSVs), ``classify --labels`` and ``rgbd classify`` (in memory) all
score through it, so their numbers and their accounting agree.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from placelab.classifier import ScanPredictions, Validation
from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.metrics import Metrics, classification_metrics, metrics_from_confusion
from placelab.scan import BeamLayout, ScanSet


@dataclass(frozen=True)
class ScoreEntry:
    """The score of one predictions file (or of one run of it).

    Attributes
    ----------
    source : str
        The predictions CSV.
    run : str or None
        The run scored, or None for all runs of the file.
    model_classes : tuple of str
        The classes the model predicts (its ``p_<class>`` columns).
    metrics : Metrics
        Percent; over :attr:`ScoreReport.class_names`.
    n_scans : int
        Scans in the file (or run).
    n_excluded : int
        Scans without a true label, left out of ``metrics``.
    unseen_classes : tuple of str
        True classes the model has no column for (always wrong).
    n_unseen : int
        Scans of ``unseen_classes``: scored (as errors), not left out.
    """

    source: str
    run: str | None
    model_classes: tuple[str, ...]
    metrics: Metrics
    n_scans: int
    n_excluded: int
    unseen_classes: tuple[str, ...]
    n_unseen: int = 0

    @property
    def name(self) -> str:
        """``file`` or ``file [run]``."""
        return self.source if self.run is None else f"{self.source} [{self.run}]"

    def accounting(self) -> str:
        """Which scans were scored and which left out, and why: ``"910 scans, 908 scored, 2
        without a true label left out; 9 of class hall unknown to the model (scored as
        errors)"`` (the note under ``score``'s table and ``classify --labels``' summary)."""
        note = (
            f"{self.n_scans} scans, {self.metrics.n} scored, {self.n_excluded} without a true "
            f"label left out"
        )
        if self.unseen_classes:
            plural = "es" if len(self.unseen_classes) > 1 else ""
            note += (
                f"; {self.n_unseen} of class{plural} {', '.join(self.unseen_classes)} unknown "
                f"to the model (scored as errors)"
            )
        return note

    def to_dict(self) -> dict[str, Any]:
        return {
            "source": self.source,
            "run": self.run,
            "model_classes": list(self.model_classes),
            "n_scans": self.n_scans,
            "n_excluded": self.n_excluded,
            "unseen_classes": list(self.unseen_classes),
            "n_unseen": self.n_unseen,
            **self.metrics.to_dict(),
        }


@dataclass(frozen=True)
class ScoreReport:
    """:func:`score_predictions`' result: one entry per file (per run with ``by_run``).

    Attributes
    ----------
    labels : str
        Where the true labels came from (a file, or ``"true_label column"``).
    class_names : tuple of str
        Every class of the entries (the model classes, then true classes no model knows),
        the row order of every entry's metrics.
    entries : tuple of ScoreEntry
        In the order of the files (and runs).
    """

    labels: str
    class_names: tuple[str, ...]
    entries: tuple[ScoreEntry, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON form (``placelab score --json``)."""
        return {
            "labels": self.labels,
            "class_names": list(self.class_names),
            "entries": [e.to_dict() for e in self.entries],
        }

    def to_json(self) -> str:
        """:meth:`to_dict` as JSON text (NaN -> null)."""
        from placelab.evaluation.report import json_default, json_safe

        return json.dumps(json_safe(self.to_dict()), indent=2, default=json_default)


def _label_carrier(preds: ScanPredictions) -> ScanSet:
    """A ScanSet with the predictions' times, poses and runs (and one dummy beam), so that the
    label readers of :mod:`placelab.io` label the predictions exactly as they label scans."""
    return ScanSet(
        np.ones((len(preds), 1)), BeamLayout(0.0, 1.0, 1), range_max=2.0,
        timestamps=preds.timestamps, poses=preds.poses, runs=preds.runs,
        record_index=preds.indices,
    )  # fmt: skip


def true_labels_for(preds: ScanPredictions, labels: str | PathLike[str] | None) -> NDArray[np.str_]:
    """(M,) true class names of the predictions' scans (``""`` = no label): from ``labels``
    (any label file :func:`placelab.io.read_labels_for` reads) or the ``true_label`` column."""
    if labels is None:
        return np.asarray(preds.true_labels, dtype=str)
    from placelab.io import read_labels_for

    labelled = read_labels_for(_label_carrier(preds), Path(labels))
    return np.asarray(labelled.label_names, dtype=np.str_)


def score_predictions(
    paths: Sequence[str | PathLike[str]],
    *,
    labels: str | PathLike[str] | None = None,
    by_run: bool = False,
) -> ScoreReport:
    """Score predictions CSVs (``placelab classify`` output) against true labels.

    Parameters
    ----------
    paths : sequence of path-like
        One or more predictions CSVs (several: models compared on the same scans).
    labels : path-like or None
        A label file; None = each file's ``true_label`` column.
    by_run : bool
        One entry per run of each file instead of one per file.

    Raises
    ------
    EvaluationError
        A file has no labelled scan at all.
    """
    if not paths:
        raise EvaluationError("no predictions file given")
    loaded = []
    for p in paths:
        preds = ScanPredictions.read_csv(p)
        truth = true_labels_for(preds, labels)
        if not (truth != "").any():
            where = labels if labels is not None else "its true_label column"
            raise EvaluationError(
                f"{p}: none of its {len(preds)} scans has a true label in {where}; give "
                f"--labels FILE (or classify with --labels)"
            )
        loaded.append((str(p), preds, truth))
    where = str(labels) if labels is not None else "true_label column"
    return score_scan_predictions(loaded, labels=where, by_run=by_run)


def score_scan_predictions(
    items: Sequence[tuple[str, ScanPredictions, NDArray[np.str_] | None]],
    *,
    labels: str = "true_label column",
    by_run: bool = False,
) -> ScoreReport:
    """The one scoring rule of ``placelab score`` and of ``classify --labels``' summary.

    Scans without a true label (``""``) are left out and counted (``n_excluded``); scans whose
    true class the model does not know are kept and scored as errors (the model cannot get
    them right), counted in ``n_unseen`` and their classes named.

    Parameters
    ----------
    items : sequence of (str, ScanPredictions, NDArray[np.str_] or None)
        ``(source, predictions, truth)`` per predictions set; ``truth`` ``(M,)`` true class
        names (``""`` = no label), None for the predictions' own ``true_labels``.
    labels : str, default="true_label column"
        Where the true labels came from (shown in the report).
    by_run : bool
        One entry per run of each set instead of one per set.
    """
    loaded = [
        (src, preds, np.asarray(preds.true_labels if t is None else t, dtype=np.str_))
        for src, preds, t in items
    ]
    for src, preds, truth in loaded:
        if truth.shape != (len(preds),):
            raise EvaluationError(
                f"{src}: {truth.shape[0]} true labels for {len(preds)} predictions"
            )
    classes: list[str] = []
    for _, preds, _ in loaded:
        classes.extend(c for c in preds.class_names if c not in classes)
    for _, _, truth in loaded:
        classes.extend(sorted({str(c) for c in truth if c and c not in classes}))
    lut = {c: k for k, c in enumerate(classes)}
    entries = []
    for src, preds, truth in loaded:
        y_true = np.array([lut.get(str(c), -1) if c else -1 for c in truth], dtype=np.int64)
        y_pred = np.array([lut[str(c)] for c in preds.labels], dtype=np.int64)
        known = set(preds.class_names)
        unseen_mask = np.array([bool(c) and str(c) not in known for c in truth], dtype=bool)
        groups: list[tuple[str | None, NDArray[np.bool_]]] = [(None, np.ones(len(preds), bool))]
        if by_run:
            groups = [(str(r), preds.runs == r) for r in dict.fromkeys(preds.runs.tolist())]
        for run, sel in groups:
            t = y_true[sel]
            unseen = sorted({str(c) for c in truth[sel & unseen_mask]})
            entries.append(
                ScoreEntry(
                    source=src,
                    run=run,
                    model_classes=tuple(preds.class_names),
                    metrics=classification_metrics(t, y_pred[sel], classes),
                    n_scans=int(sel.sum()),
                    n_excluded=int((t < 0).sum()),
                    unseen_classes=tuple(unseen),
                    n_unseen=int((sel & unseen_mask).sum()),
                )
            )
    return ScoreReport(labels=labels, class_names=tuple(classes), entries=tuple(entries))


def _num(v: float | None, width: int) -> str:
    return f"{'-':>{width}}" if v is None or not np.isfinite(v) else f"{v:>{width}.1f}"


def format_score(report: ScoreReport) -> str:
    """The report as text, laid out like scikit-learn's ``classification_report``: a row per
    class, one block of precision / recall / F-measure / support columns per entry (side by
    side to compare models), then F-bar and accuracy; percent. Below it each entry's scans
    left out and its confusion matrix.

    Parameters
    ----------
    report : ScoreReport
        The score (:func:`score_predictions`).
    """
    w = 9
    cw = max(10, *(len(c) for c in report.class_names), len("accuracy"))
    blocks = report.entries
    lines = []
    head1 = " " * cw
    head2 = f"{'class':<{cw}}"
    sub = ["precision", "recall", "F-measure", "support"]
    block_w = len(sub) * (w + 1)
    for k in range(len(blocks)):
        tag = f"[{k + 1}]"
        head1 += " |" + f"{tag:^{block_w}}"
        head2 += " |" + "".join(f" {s:>{w}}" for s in sub)
    if len(blocks) > 1:
        lines.append(head1.rstrip())
    lines.append(head2)
    lines.append("-" * len(head2))
    for c in report.class_names:
        row = f"{c:<{cw}}"
        for e in blocks:
            m = e.metrics.per_class[c]
            prec = m.precision if (m.support or c in e.model_classes) else None
            row += (
                " |"
                + "".join(f" {s}" for s in (_num(prec, w), _num(m.recall, w), _num(m.f_measure, w)))
                + f" {m.support:>{w}}"
            )
        lines.append(row)
    lines.append("-" * len(head2))
    for label, key in (("F-bar", "f_bar"), ("accuracy", "accuracy")):
        row = f"{label:<{cw}}"
        for e in blocks:
            row += " |" + " " * (2 * (w + 1)) + f" {_num(getattr(e.metrics, key), w)}"
            row += f" {e.metrics.n:>{w}}"
        lines.append(row)
    lines.append("")
    lines.append(
        "percent; F-measure = 2PR/(P+R); F-bar = mean F-measure over the classes with support "
        "(Premebida et al., IROS 2015); '-' = not defined (no support / never predicted)"
    )
    lines.append(f"true labels: {report.labels}")
    for k, e in enumerate(blocks):
        tag = f"[{k + 1}] " if len(blocks) > 1 else ""
        note = f"{tag}{e.name}: {e.accounting()}"
        lines.append(note)
    for k, e in enumerate(blocks):
        tag = f"[{k + 1}] " if len(blocks) > 1 else ""
        lines.append("")
        lines.append(f"{tag}confusion matrix (rows true, columns predicted):")
        lines.extend(_confusion_lines(e.metrics))
    return "\n".join(lines)


def _confusion_lines(m: Metrics) -> list[str]:
    names = list(m.class_names)
    cw = max(8, *(len(c) for c in names))
    out = [" " * cw + "".join(f" {c:>{cw}}" for c in names)]
    for i, c in enumerate(names):
        out.append(f"{c:<{cw}}" + "".join(f" {int(v):>{cw}}" for v in np.asarray(m.confusion)[i]))
    return out


def plot_score(report: ScoreReport, path: str | PathLike[str]) -> Path:
    """The entries' confusion matrices side by side (row-normalised percent and counts).

    Parameters
    ----------
    report : ScoreReport
        The score (:func:`score_predictions`).
    path : path-like
        The PNG to write.

    Returns
    -------
    Path
        The figure written.
    """
    from placelab.evaluation.plots import plot_confusions

    cells = [
        (f"[{k + 1}] {Path(e.source).name}" + (f" [{e.run}]" if e.run else "")
         + f"\nF-bar {e.metrics.f_bar:.1f} %, acc {e.metrics.accuracy:.1f} %",
         np.asarray(e.metrics.confusion).tolist(), list(report.class_names))
        for k, e in enumerate(report.entries)
    ]  # fmt: skip
    per = "run of each file" if any(e.run is not None for e in report.entries) else "file"
    return plot_confusions(
        Path(path), cells, title=f"confusion matrices (rows true, columns predicted), one per "
        f"{per}, over all its scans with a true label; labels: {Path(report.labels).name}",
    )  # fmt: skip


def validation_report(v: Validation) -> ScoreReport:
    """A model's stored out-of-fold score (``ModelInfo.validation``) as a one-entry
    :class:`ScoreReport`, so that ``train`` and ``info`` print it as ``score`` does.

    Parameters
    ----------
    v : Validation
        The model's stored out-of-fold validation.
    """
    metrics = metrics_from_confusion(np.asarray(v.confusion, dtype=np.int64), v.class_names)
    entry = ScoreEntry(
        source="out-of-fold", run=None, model_classes=v.class_names, metrics=metrics,
        n_scans=v.n, n_excluded=0, unseen_classes=(),
    )  # fmt: skip
    return ScoreReport(labels=f"training labels ({v.protocol})", class_names=v.class_names,
                       entries=(entry,))  # fmt: skip
