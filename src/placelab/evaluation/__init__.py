"""Evaluation: the seed paper's metrics, protocols (TOML experiments), reports and the demo.

- :func:`classification_metrics`, :func:`aggregate_metrics`, :func:`calibration`: metrics in
  percent, as in the seed's tables; mean and std over repetitions; reliability of posteriors
  (a :class:`Calibration` record; ``to_dict`` is its JSON form).
- :func:`load_experiment` / :func:`parse_experiment`: an experiment file of ``experiments/``.
- :func:`run_experiment`: fit every method on every split of every table (components injectable);
  an :class:`ExperimentResult` holds the predictions (each with its :class:`MixtureInfo`), the
  tables and a :class:`DataSummary` of the data (records; ``to_dict`` is their JSON form).
- :func:`write_report`: report.md (seed Tables III-V layout), results.json, CSVs, figures.
- the RGB-D protocols (``rgbd-random``, ``rgbd-runs``, ``rgbd-lobo``; the seed's Table VI
  analogue on frame sets, :mod:`placelab.evaluation.protocols.rgbd`) run by the same
  :func:`run_experiment` and written by the same :func:`write_report`.
- :func:`run_demo`: the whole pipeline on the simulated fr-synthetic suite.
- :func:`build_results_page`: the current results page from measured :class:`ResultTable`
  records (benchmark records or reports' results.json); :func:`figure` looks a cell up.
- :func:`score_predictions`: predictions CSVs against true labels (``placelab score``);
  :func:`score_scan_predictions`, the same rule on predictions in memory (``classify``).
"""

from placelab.evaluation.apply import ClassifyResult, classify_scans
from placelab.evaluation.cluster import SCHEDULER_ENV, dask_backend, scheduler_address
from placelab.evaluation.data import building_name, group_buildings
from placelab.evaluation.demo import (
    DEMO_SCALE,
    SUMMARY_COLUMNS,
    SUMMARY_METHODS,
    SummaryRow,
    demo_experiment,
    run_demo,
    summary_rows,
    write_summary_csv,
)
from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.evaluate import EvaluateRequest, EvaluateResult, evaluate_experiments
from placelab.evaluation.experiment import (
    DataSpec,
    Experiment,
    MethodSpec,
    RealismSpec,
    RealLogEntry,
    TableSpec,
    VariantSpec,
    list_experiments,
    load_experiment,
    parse_experiment,
    read_real_logs_file,
)
from placelab.evaluation.gap import DomainGap, domain_gap, plot_gap, scan_domain_gaps  # noqa: F401
from placelab.evaluation.gap_files import GapRequest, GapResult, measure_gap_files
from placelab.evaluation.metrics import (
    AggregateMetrics,
    Calibration,
    CalibrationBin,
    ClassMetrics,
    ClassStats,
    Metrics,
    Stat,
    aggregate_metrics,
    calibration,
    classification_metrics,
    confusion_matrix,
    metrics_from_confusion,
    pooled_calibration,
)
from placelab.evaluation.protocols.rgbd import (
    PAPER_DBMM,
    PART_COLUMNS,
    RGBDCell,
    lbp_configs,
    plot_rgbd_examples,
    rgbd_cells,
)
from placelab.evaluation.report import write_report
from placelab.evaluation.results import (
    DataSummary,
    ExperimentResult,
    FrameSummary,
    LayoutSummary,
    MixtureInfo,
    Prediction,
)
from placelab.evaluation.results_page import (
    ResultRow,
    ResultTable,
    build_results_page,
    figure,
    quoted_figures,
    read_result_tables,
    render_results_page,
    write_result_tables,
)
from placelab.evaluation.runner import Components, run_experiment
from placelab.evaluation.score import (
    ScoreEntry,
    ScoreReport,
    format_score,
    plot_score,
    score_predictions,
    score_scan_predictions,
    validation_report,
)
from placelab.evaluation.simulation import SimulateRequest, SimulateResult, simulate_sets
from placelab.evaluation.training import (
    RealLogOptions,
    TrainRequest,
    TrainResult,
    real_mix_note,
    train_model,
)

__all__ = [
    "DEMO_SCALE",
    "PAPER_DBMM",
    "PART_COLUMNS",
    "SCHEDULER_ENV",
    "SUMMARY_COLUMNS",
    "SUMMARY_METHODS",
    "AggregateMetrics",
    "Calibration",
    "CalibrationBin",
    "ClassMetrics",
    "ClassStats",
    "ClassifyResult",
    "Components",
    "DataSpec",
    "DataSummary",
    "EvaluateRequest",
    "EvaluateResult",
    "EvaluationError",
    "Experiment",
    "ExperimentResult",
    "FrameSummary",
    "GapRequest",
    "GapResult",
    "LayoutSummary",
    "MethodSpec",
    "Metrics",
    "MixtureInfo",
    "Prediction",
    "RGBDCell",
    "RealLogEntry",
    "RealLogOptions",
    "RealismSpec",
    "ResultRow",
    "ResultTable",
    "ScoreEntry",
    "ScoreReport",
    "SimulateRequest",
    "SimulateResult",
    "Stat",
    "SummaryRow",
    "TableSpec",
    "TrainRequest",
    "TrainResult",
    "VariantSpec",
    "aggregate_metrics",
    "build_results_page",
    "building_name",
    "calibration",
    "classification_metrics",
    "classify_scans",
    "confusion_matrix",
    "dask_backend",
    "demo_experiment",
    "evaluate_experiments",
    "figure",
    "format_score",
    "group_buildings",
    "lbp_configs",
    "list_experiments",
    "load_experiment",
    "measure_gap_files",
    "metrics_from_confusion",
    "parse_experiment",
    "plot_rgbd_examples",
    "plot_score",
    "pooled_calibration",
    "quoted_figures",
    "read_real_logs_file",
    "read_result_tables",
    "real_mix_note",
    "render_results_page",
    "rgbd_cells",
    "run_demo",
    "run_experiment",
    "scheduler_address",
    "score_predictions",
    "score_scan_predictions",
    "simulate_sets",
    "summary_rows",
    "train_model",
    "validation_report",
    "write_report",
    "write_result_tables",
    "write_summary_csv",
]
