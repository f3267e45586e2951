"""Evaluation: the seed paper's metrics, protocols (TOML experiments), reports and the demo.

- :func:`classification_metrics`, :func:`aggregate_metrics`, :func:`calibration`: metrics in
  percent, as in the seed's tables; mean and std over repetitions; reliability of posteriors.
- :func:`load_experiment` / :func:`parse_experiment`: an experiment file of ``experiments/``.
- :func:`run_experiment`: fit every method on every split of every table (components injectable).
- :func:`write_report`: report.md (seed Tables III-V layout), results.json, CSVs, figures.
- :func:`run_demo`: the whole pipeline on the simulated fr-synthetic suite.
"""

from placelab.evaluation.demo import run_demo
from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.experiment import (
    DataSpec,
    Experiment,
    MethodSpec,
    TableSpec,
    list_experiments,
    load_experiment,
    parse_experiment,
)
from placelab.evaluation.gap import DomainGap, domain_gap, plot_gap, scan_domain_gaps  # noqa: F401
from placelab.evaluation.metrics import (
    aggregate_metrics,
    calibration,
    classification_metrics,
    confusion_matrix,
    metrics_from_confusion,
    pooled_calibration,
)
from placelab.evaluation.report import write_report
from placelab.evaluation.runner import Components, ExperimentResult, Prediction, run_experiment

__all__ = [
    "Components",
    "DataSpec",
    "EvaluationError",
    "Experiment",
    "ExperimentResult",
    "MethodSpec",
    "Prediction",
    "TableSpec",
    "aggregate_metrics",
    "calibration",
    "classification_metrics",
    "confusion_matrix",
    "list_experiments",
    "load_experiment",
    "metrics_from_confusion",
    "parse_experiment",
    "pooled_calibration",
    "run_demo",
    "run_experiment",
    "write_report",
]
