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

    ``y_true``/``y_pred`` are codes into ``class_names``; ``proba`` is ``(M, K)``.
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
    #: reliability of ``proba`` on the labelled test scans (set by the runner)
    calibration: Calibration | None = None
    #: what the fitted model says about itself: mixture weights and entropies (DBMM, HMM)
    model_info: dict[str, Any] = field(default_factory=dict)
    #: for a part of a method (a DBMM's base classifier or static mixture): the method it is
    #: part of and which part (``"base-svm_b"``, ``"static-mixture"``); ``method`` is then
    #: :func:`component_key` of the two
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
    experiment: Experiment
    predictions: dict[tuple[str, str, int], Prediction]
    tables: list[TableResult]
    labels: dict[str, str]  # method key -> display label
    data_summary: dict[str, Any]
    seconds: float
    # split id -> what a map figure needs about its test building
    test_meta: dict[str, SplitInfo] = field(default_factory=dict)
