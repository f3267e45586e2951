"""The demo: the seed's Tables III-V on the simulated fr-synthetic suite, no files needed.

The experiment is the shipped ``seed-tables`` (package data, so a fresh install has it) run
smaller and once: a column added there shows up in the demo too.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from placelab.evaluation.experiment import Experiment, load_experiment
from placelab.evaluation.report import write_report
from placelab.evaluation.results import ExperimentResult
from placelab.evaluation.runner import Components, Progress, run_experiment

#: Run length factor of the simulated suite in the demo (the simulator's ``scale``; 0.5 gives
#: ~500-1700 scans per run).
DEMO_SCALE = 0.5
#: ``--quick`` multiplies the scale by this.
QUICK_FACTOR = 0.3
#: Training rows of every SVM of the demo: each trains on at most this many rows thinned
#: evenly in row order, with C scaled by the thinning factor (the ``solver="auto"`` of
#: ``CalibratedSVC``, docs/models.md "Fast training"). The exact SVMs cost about n^2 and took
#: most of the demo's time; the data (scans, runs, buildings, test sets) stay as they are.
DEMO_MAX_SAMPLES = 600
#: The SVMs inside each shipped method (``set_params`` prefixes of its CalibratedSVCs).
_SVMS = {
    "svm-b": ("estimator",),
    "svm-p": ("estimator",),
    "svm-bp": ("estimator",),
    "dbmm": ("svm_b", "svm_p"),
    "hmm": ("svm_b", "svm_p"),
    "dbmm-learned": ("svm_b", "svm_p", "svm_bp"),
}

#: The shipped experiment the demo is a smaller run of (package data, found without a checkout).
SEED_TABLES = Path(__file__).resolve().parents[1] / "experiments" / "seed-tables.toml"
DEMO_TITLE = "Seed Tables III-V on the simulated fr-synthetic suite"


def seed_tables() -> Experiment:
    """The shipped ``seed-tables`` experiment (full size, with repetitions)."""
    return load_experiment(SEED_TABLES)


def demo_experiment(
    *, seed: int = 0, scale: float | None = None, quick: bool = False
) -> Experiment:
    """The demo experiment: :func:`seed_tables` with one repetition at :data:`DEMO_SCALE`,
    every SVM trained on at most :data:`DEMO_MAX_SAMPLES` rows and fewer figures; methods,
    tables and features otherwise as shipped.

    Parameters
    ----------
    seed : int, default=0
        The experiment's seed.
    scale : float or None
        Replaces :data:`DEMO_SCALE` (the simulator's run length factor).
    quick : bool
        Shrink the scale by :data:`QUICK_FACTOR`.
    """
    exp = seed_tables()
    s = DEMO_SCALE if scale is None else float(scale)
    if quick:
        s *= QUICK_FACTOR
    raw = dict(exp.raw)
    raw.update(name="demo", title=DEMO_TITLE, seed=int(seed), repetitions=1)
    raw["data"] = {**raw["data"], "scale": s}
    methods = {}
    for key, spec in raw["methods"].items():
        fast = {
            f"{svm}__{name}": value
            for svm in _SVMS.get(str(spec.get("model", key)), ())
            for name, value in (("solver", "auto"), ("max_samples", DEMO_MAX_SAMPLES))
        }
        methods[key] = {**spec, "params": {**spec.get("params", {}), **fast}}
    raw["methods"] = methods
    # fewer figures (each costs seconds of matplotlib): Table IV draws its maps, confusions,
    # bars and reliability; Table III's SVMs are in Table IV's figures, Table V keeps its bars
    raw["tables"] = [
        {**t, "figures": [f for f in t.get("figures", []) if f in _DEMO_FIGURES[str(t["id"])]]}
        if str(t.get("id")) in _DEMO_FIGURES else t
        for t in raw["tables"]
    ]  # fmt: skip
    return Experiment.from_dict(raw, source_path=None)


#: Figures the demo draws per table (the shipped experiment draws more).
_DEMO_FIGURES: dict[str, tuple[str, ...]] = {
    "III": (),
    "IV": ("maps", "confusion", "bars", "reliability"),
    "V": ("bars",),
}


#: Methods of the demo's summary beside the best single SVM (preset names), in table order.
SUMMARY_METHODS: tuple[str, ...] = ("dbmm", "hmm", "dbmm-learned")
#: Columns of ``summary.csv`` (percent values).
SUMMARY_COLUMNS: tuple[str, ...] = ("protocol", "split", "method", "fbar", "doorway_recall")


@dataclass(frozen=True)
class SummaryRow:
    """One method on one split of the demo's summary (F-bar and doorway recall in percent).

    Attributes
    ----------
    protocol : str
        The table's protocol (``intra``, ``cross``).
    split : str
        The split id.
    method : str
        The preset name (``svm-b``, ``dbmm``, ``dbmm-learned``, ...).
    label : str
        The method's display label.
    fbar : float
        F-bar, percent.
    doorway_recall : float or None
        Doorway recall, percent; None without doorways.
    best_svm : bool
        Marks the best single SVM of the split.
    """

    protocol: str
    split: str
    method: str
    label: str
    fbar: float
    doorway_recall: float | None
    best_svm: bool = False


def summary_rows(res: ExperimentResult) -> list[SummaryRow]:
    """The best single SVM, the paper's DBMM, the HMM and the learned DBMM on every split of
    the tables that compare them (Tables IV and V).

    Parameters
    ----------
    res : ExperimentResult
        The demo's results.
    """
    rows: list[SummaryRow] = []
    methods = res.experiment.methods
    for t in res.tables:
        if "dbmm" not in t.spec.methods or not t.best:
            continue
        for s in t.splits:
            best = t.best.get(s)
            if best is None:
                continue
            keys = [best, *(m for m in SUMMARY_METHODS if m in t.spec.methods)]
            for key in keys:
                cell = t.cells.get((s, key))
                if cell is None:
                    continue
                door = cell.per_class.get("doorway")
                rows.append(
                    SummaryRow(
                        protocol=t.spec.protocol,
                        split=s,
                        method=methods[key].model if key in methods else key,
                        label=res.labels.get(key, key),
                        fbar=cell.f_bar.mean,
                        doorway_recall=None if door is None else door.recall.mean,
                        best_svm=key == best,
                    )
                )
    return rows


def write_summary_csv(rows: Sequence[SummaryRow], path: str | Path) -> Path:
    """``summary.csv``: one row per split and method (:data:`SUMMARY_COLUMNS`).

    Parameters
    ----------
    rows : sequence of SummaryRow
        The rows (:func:`summary_rows`).
    path : str or Path
        The CSV file to write.

    Returns
    -------
    Path
        ``path``.
    """
    out = Path(path)
    with out.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(SUMMARY_COLUMNS)
        for r in rows:
            door = "" if r.doorway_recall is None else f"{r.doorway_recall:.2f}"
            w.writerow([r.protocol, r.split, r.method, f"{r.fbar:.2f}", door])
    return out


def run_demo(
    out_dir: str | Path = "placelab-report",
    *,
    seed: int = 0,
    scale: float | None = None,
    quick: bool = False,
    progress: Progress | None = None,
    components: Components | None = None,
    command: Sequence[str] | None = None,
) -> tuple[ExperimentResult, Path]:
    """Simulate fr-synthetic, extract features, train the SVMs, DBMMs and the HMM, run Tables
    III-V and write the report to ``out_dir`` (with ``summary.csv``, see :func:`summary_rows`).

    Parameters
    ----------
    out_dir : str or Path, default="placelab-report"
        The report's folder.
    seed, scale, quick
        The experiment's seed, scale and size (:func:`demo_experiment`).
    progress : Progress or None
        Progress hook of :func:`run_experiment`.
    components : Components or None
        What the runner calls (default: the real packages).
    command : sequence of str or None
        The command line the report states (:func:`write_report`).

    Returns
    -------
    results : ExperimentResult
        The results.
    report : Path
        The path of report.md.
    """
    exp = demo_experiment(seed=seed, scale=scale, quick=quick)
    res = run_experiment(exp, components=components, progress=progress)
    path = write_report(res, out_dir, command=command)
    write_summary_csv(summary_rows(res), Path(out_dir) / "summary.csv")
    return res, path
