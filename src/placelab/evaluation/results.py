"""The records an experiment run produces: predictions, table cells, what a report needs about
each split, and the file-name rule of everything written from them.

They live apart from the runner that fills them so that the protocols, figures and report
writers that read them need not import the runner (and the runner none of them).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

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
    model_info : dict of str to Any
        What the fitted model says about itself: mixture weights and entropies (DBMM, HMM).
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
    model_info: dict[str, Any] = field(default_factory=dict)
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
    data_summary : dict of str to Any
        The JSON description of the data (results.json's ``data``).
    seconds : float
        Wall time of the run (s).
    test_meta : dict of str to SplitInfo
        Split id -> what a map figure needs about its test building.
    """

    experiment: Experiment
    predictions: dict[tuple[str, str, int], Prediction]
    tables: list[TableResult]
    labels: dict[str, str]
    data_summary: dict[str, Any]
    seconds: float
    test_meta: dict[str, SplitInfo] = field(default_factory=dict)
