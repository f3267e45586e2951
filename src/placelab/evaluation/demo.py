"""The demo: the seed's Tables III-V on the simulated fr-synthetic suite, no files needed.

:data:`DEMO_TOML` is the experiment (built in, so the demo runs on a fresh install without the
repository's ``experiments/`` folder); ``experiments/seed-tables.toml`` is the same experiment
at full size with repetitions (a test keeps the two in step).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from placelab.evaluation.experiment import Experiment, parse_experiment
from placelab.evaluation.report import write_report
from placelab.evaluation.runner import Components, ExperimentResult, Progress, run_experiment

#: Run length factor of the simulated suite in the demo (the simulator's ``scale``; 0.5 gives
#: ~500-1700 scans per run), chosen so that the demo takes about a minute on two cores.
DEMO_SCALE = 0.5
#: ``--quick`` multiplies the scale by this.
QUICK_FACTOR = 0.3

DEMO_TOML = """\
name = "demo"
title = "Seed Tables III-V on the simulated fr-synthetic suite"
description = '''
The seed paper's laser experiments (Tables III, IV and V) on placelab's simulated FR-style
buildings: single SVMs on the B, P and all 50 features, the laser DBMM (SVM-B + SVM-P,
entropy weights, T = 1, alpha = 0.1), intra- and cross-building.
'''
seed = 0
repetitions = 1

[data]
source = "fr-synthetic"
scale = 0.5

[features]
invalid_policy = "range_max"

[methods.svm-b]
model = "svm-b"
label = "SVM (B)"

[methods.svm-p]
model = "svm-p"
label = "SVM (P)"

[methods.svm-bp]
model = "svm-bp"
label = "SVM (B+P)"

[methods.dbmm]
model = "dbmm"
label = "DBMM"

[[tables]]
id = "III"
title = "single SVM on the B, P and all 50 features, intra-building"
protocol = "intra"
methods = ["svm-b", "svm-p", "svm-bp"]
figures = ["confusion", "bars"]

[[tables]]
id = "IV"
title = "best single SVM against the laser DBMM, intra-building"
protocol = "intra"
methods = ["svm-b", "svm-p", "svm-bp", "dbmm"]
best_of = ["svm-b", "svm-p", "svm-bp"]
show_best_of = false
map_method = "dbmm"
figures = ["maps", "confusion", "bars", "reliability"]
figure_methods = ["best", "dbmm"]

[[tables]]
id = "V"
title = "cross-building: train on building A, test on building B"
protocol = "cross"
methods = ["svm-b", "svm-p", "svm-bp", "dbmm"]
best_of = ["svm-b", "svm-p", "svm-bp"]
map_method = "dbmm"
figures = ["confusion", "bars"]
figure_methods = ["best", "dbmm"]
"""


def demo_experiment(
    *, seed: int = 0, scale: float | None = None, quick: bool = False
) -> Experiment:
    """The demo experiment; ``scale`` replaces :data:`DEMO_SCALE`, ``quick`` shrinks it."""
    exp = parse_experiment(DEMO_TOML, source="<built-in demo>")
    s = DEMO_SCALE if scale is None else float(scale)
    if quick:
        s *= QUICK_FACTOR
    raw = dict(exp.raw)
    raw["seed"] = int(seed)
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
                    svm_f_bar=t.cells[(s, best)]["f_bar"]["mean"],
                    dbmm_f_bar=t.cells[(s, "dbmm")]["f_bar"]["mean"],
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
