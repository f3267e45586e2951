"""The demo: the seed's Tables III-V on the simulated fr-synthetic suite, no files needed.

The experiment is the shipped ``seed-tables`` (package data, so a fresh install has it) run
smaller and once: a column added there shows up in the demo too.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from placelab.evaluation.experiment import Experiment, load_experiment
from placelab.evaluation.report import write_report
from placelab.evaluation.runner import Components, ExperimentResult, Progress, run_experiment

#: Run length factor of the simulated suite in the demo (the simulator's ``scale``; 0.5 gives
#: ~500-1700 scans per run), chosen so that the demo takes about a minute on two cores.
DEMO_SCALE = 0.5
#: ``--quick`` multiplies the scale by this.
QUICK_FACTOR = 0.3

#: The shipped experiment the demo is a smaller run of (package data, found without a checkout).
SEED_TABLES = Path(__file__).resolve().parents[1] / "experiments" / "seed-tables.toml"
DEMO_TITLE = "Seed Tables III-V on the simulated fr-synthetic suite"


def seed_tables() -> Experiment:
    """The shipped ``seed-tables`` experiment (full size, with repetitions)."""
    return load_experiment(SEED_TABLES)


def demo_experiment(
    *, seed: int = 0, scale: float | None = None, quick: bool = False
) -> Experiment:
    """The demo experiment: :func:`seed_tables` with one repetition at :data:`DEMO_SCALE`
    (``scale`` replaces it, ``quick`` shrinks it); methods, tables and features as shipped."""
    exp = seed_tables()
    s = DEMO_SCALE if scale is None else float(scale)
    if quick:
        s *= QUICK_FACTOR
    raw = dict(exp.raw)
    raw.update(name="demo", title=DEMO_TITLE, seed=int(seed), repetitions=1)
    raw["data"] = {**raw["data"], "scale": s}
    return Experiment.from_dict(raw, source_path=None)


@dataclass
class SummaryRow:
    """F-bar (percent) of the best single SVM and of DBMM on one split."""

    split: str
    protocol: str
    svm_method: str
    svm_f_bar: float
    dbmm_f_bar: float


def summary_rows(res: ExperimentResult) -> list[SummaryRow]:
    """Best-SVM vs DBMM F-bar for every split of the tables that compare them (IV, V)."""
    rows: list[SummaryRow] = []
    for t in res.tables:
        if "dbmm" not in t.spec.methods or not t.best:
            continue
        for s in t.splits:
            best = t.best.get(s)
            if best is None or (s, "dbmm") not in t.cells:
                continue
            rows.append(
                SummaryRow(
                    split=s,
                    protocol=t.spec.protocol,
                    svm_method=res.labels.get(best, best),
                    svm_f_bar=t.cells[(s, best)].f_bar.mean,
                    dbmm_f_bar=t.cells[(s, "dbmm")].f_bar.mean,
                )
            )
    return rows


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
    """Simulate fr-synthetic, extract features, train the SVMs and DBMM, run Tables III-V and
    write the report to ``out_dir``. Returns the results and the path of report.md."""
    exp = demo_experiment(seed=seed, scale=scale, quick=quick)
    res = run_experiment(exp, components=components, progress=progress)
    path = write_report(res, out_dir, command=command)
    return res, path
