"""The records an experiment run produces: predictions, table cells, the summary of its data,
what a report needs about each split, and the file-name rule of everything written from them.

They live apart from the runner that fills them so that the protocols, figures and report
writers that read them need not import the runner (and the runner none of them).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, TypeAlias

import numpy as np

from placelab.evaluation.experiment import Experiment, TableSpec
from placelab.evaluation.metrics import AggregateMetrics, Calibration, Metrics, Stat
from placelab.scan import FrameSet
from placelab.viz import MapBackground


def safe_name(s: str) -> str:
    """A file-name-safe version of a split or method id (``a->b`` -> ``a_to_b``)."""
    s = s.replace("->", "_to_")
    return re.sub(r"[^A-Za-z0-9_.=-]+", "-", s).strip("-")


def component_key(method: str, component: str) -> str:
    """The method key of a part of ``method`` (``dbmm:base-svm_b``): built here only; the
    parts stay in :attr:`Prediction.base_method` / :attr:`Prediction.component`."""
    return f"{method}:{component}"


def _counts_text(class_counts: dict[str, dict[str, int]]) -> str:
    """``run: class n, class n; run: ...`` of ``{run: {class: count}}``."""
    return "; ".join(
        f"{run}: " + ", ".join(f"{c} {n}" for c, n in cc.items())
        for run, cc in class_counts.items()
    )


@dataclass(frozen=True)
class LayoutSummary:
    """A short description of one building's scans (the report's data list).

    Attributes
    ----------
    scans : int
        Scans of the building.
    beams : int
        Beams per scan.
    fov_deg : float
        Field of view (degrees, rounded to 3 decimals).
    range_max : float
        Largest valid range of the sensor (m).
    class_counts : dict of str to dict of str to int
        ``{run: {class: count}}`` (with ``"unlabeled"``).
    """

    scans: int
    beams: int
    fov_deg: float
    range_max: float
    class_counts: dict[str, dict[str, int]]

    def line(self, building: str) -> str:
        """The report's line of the building."""
        return (
            f"`{building}`: {self.scans} scans, {self.beams} beams over {self.fov_deg:g} deg, "
            f"range_max {self.range_max:g} m ({_counts_text(self.class_counts)})"
        )

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (results.json's ``data``)."""
        return {
            "scans": self.scans,
            "beams": self.beams,
            "fov_deg": self.fov_deg,
            "range_max": self.range_max,
            "class_counts": self.class_counts,
        }


@dataclass(frozen=True)
class FrameSummary:
    """A short description of one building's RGB-D frames (the report's data list).

    Attributes
    ----------
    frames : int
        Frames of the building.
    image_size : tuple of int
        ``(width, height)`` of the images (pixels).
    class_counts : dict of str to dict of str to int
        ``{run: {class: count}}`` (with ``"unlabeled"``).
    """

    frames: int
    image_size: tuple[int, int]
    class_counts: dict[str, dict[str, int]]

    def line(self, building: str) -> str:
        """The report's line of the building."""
        w, h = self.image_size
        counts = _counts_text(self.class_counts)
        return f"`{building}`: {self.frames} frames of {w} x {h} px ({counts})"

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (results.json's ``data``)."""
        return {
            "frames": self.frames,
            "image_size": list(self.image_size),
            "class_counts": self.class_counts,
        }


#: The summary of one building's records: scans or frames.
RecordSummary: TypeAlias = LayoutSummary | FrameSummary


@dataclass(frozen=True)
class DataSummary:
    """What an experiment's data was: one summary per building of each data section.

    Attributes
    ----------
    data : dict of str to RecordSummary
        ``{building: summary}`` of the evaluation data (``[data]``).
    train_data : dict of str to RecordSummary or None
        ``{building: summary}`` of ``[train_data]``; None without that section.
    variants : dict of str to dict of str to LayoutSummary
        ``{variant id: {building: summary}}`` of each ablation variant's training data
        (repetition 0; empty without variants).
    """

    data: dict[str, RecordSummary]
    train_data: dict[str, RecordSummary] | None = None
    variants: dict[str, dict[str, LayoutSummary]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (results.json's ``data``; ``variants`` only when there are some)."""
        out: dict[str, Any] = {
            "data": {b: s.to_dict() for b, s in self.data.items()},
            "train_data": None
            if self.train_data is None
            else {b: s.to_dict() for b, s in self.train_data.items()},
        }
        if self.variants:
            out["variants"] = {
                v: {b: s.to_dict() for b, s in by.items()} for v, by in self.variants.items()
            }
        return out


@dataclass(frozen=True)
class MixtureInfo:
    """What a fitted mixture says about itself (DBMM, HMM): its weights and entropies.

    Attributes
    ----------
    weights : dict of str to float or None
        ``{base name: w}``, the mixture weights; None for a model without them.
    entropies : dict of str to float or None
        ``{base name: H}``, the mean out-of-fold entropies (nats); None without them.
    """

    weights: dict[str, float] | None = None
    entropies: dict[str, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (results.json's ``model_info``): only the keys that are set."""
        out: dict[str, Any] = {}
        if self.weights is not None:
            out["weights"] = dict(self.weights)
        if self.entropies is not None:
            out["entropies"] = dict(self.entropies)
        return out


@dataclass
class Prediction:
    """A method's output on a split's test scans (one repetition).

    Attributes
    ----------
    split : str
        The split id.
    method : str
        The method key (:func:`component_key` of ``base_method`` and ``component`` for a
        part of a method).
    repetition : int
        The repetition (0-based).
    class_names : list of str
        The ``K`` classes the codes index.
    y_true : np.ndarray
        ``(M,)`` true class codes into ``class_names`` (``-1`` = unlabeled).
    y_pred : np.ndarray
        ``(M,)`` predicted class codes into ``class_names``.
    proba : np.ndarray
        ``(M, K)`` class posteriors.
    runs : np.ndarray
        ``(M,)`` run id of each test scan.
    timestamps : np.ndarray
        ``(M,)`` seconds.
    poses : np.ndarray or None
        ``(M, 3)`` poses ``(x, y, theta)`` (m, m, rad); None when the test scans have none.
    fit_seconds : float
        Wall time of the fit (s).
    predict_seconds : float
        Wall time of the prediction (s).
    metrics : Metrics or None
        The seed's metrics of ``y_pred`` against ``y_true``.
    calibration : Calibration or None
        Reliability of ``proba`` on the labelled test scans (set by the runner).
    model_info : MixtureInfo
        What the fitted model says about itself: mixture weights and entropies (DBMM, HMM;
        empty for other models).
    base_method, component : str
        For a part of a method (a DBMM's base classifier or static mixture): the method it
        is part of and which part (``"base-svm_b"``, ``"static-mixture"``); ``""`` otherwise.
    """

    split: str
    method: str
    repetition: int
    class_names: list[str]
    y_true: np.ndarray
    y_pred: np.ndarray
    proba: np.ndarray
    runs: np.ndarray
    timestamps: np.ndarray
    poses: np.ndarray | None
    fit_seconds: float
    predict_seconds: float
    metrics: Metrics | None = None
    calibration: Calibration | None = None
    model_info: MixtureInfo = field(default_factory=MixtureInfo)
    base_method: str = ""
    component: str = ""


@dataclass
class TableResult:
    """The aggregated cells of one table: ``cells[(split, method)] = aggregate_metrics``."""

    spec: TableSpec
    splits: list[str]
    methods: list[str]
    cells: dict[tuple[str, str], AggregateMetrics]
    best: dict[str, str] = field(default_factory=dict)  # split -> chosen method (best_of)
    #: split -> domain score (AUC, 0.5 = no gap) over repetitions (``domain_score`` tables)
    domain: dict[str, Stat] = field(default_factory=dict)
    #: split -> the variant it belongs to (tables with ``variants``)
    variant_of: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class SplitInfo:
    """What a report needs about a split's test records beyond the predictions: the
    buildings, the map drawn behind the test run, example frames."""

    building: str
    train_building: str
    background: MapBackground
    #: a few test frames for the example figure (RGB-D protocols; None: scans)
    examples: FrameSet | None = None


@dataclass
class ExperimentResult:
    """Everything a run of an experiment produced (:func:`~placelab.evaluation.run_experiment`).

    Attributes
    ----------
    experiment : Experiment
        The experiment that ran.
    predictions : dict of (str, str, int) to Prediction
        ``(split id, method key, repetition) -> Prediction``.
    tables : list of TableResult
        The aggregated cells of each table, in the experiment's order.
    labels : dict of str to str
        Method key -> display label.
    data_summary : DataSummary
        What the data was, per building of each data section (results.json's ``data``).
    seconds : float
        Wall time of the run (s).
    test_meta : dict of str to SplitInfo
        Split id -> what a map figure needs about its test building.
    """

    experiment: Experiment
    predictions: dict[tuple[str, str, int], Prediction]
    tables: list[TableResult]
    labels: dict[str, str]
    data_summary: DataSummary
    seconds: float
    test_meta: dict[str, SplitInfo] = field(default_factory=dict)
