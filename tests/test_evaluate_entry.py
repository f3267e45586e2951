"""``placelab.evaluation.evaluate_experiments`` called as a library (no CLI): experiments
with overrides run on given scan-set files, the report written and the result's fields."""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from placelab.evaluation import EvaluateRequest, EvaluationError, evaluate_experiments
from test_cli_evaluate import TINY


class _Steps:
    """A progress sink that counts the runner's steps."""

    def __init__(self) -> None:
        self.total = 0
        self.steps: list[str] = []

    def start(self, total: int) -> None:
        self.total = total

    def step(self, description: str) -> None:
        self.steps.append(description)


def test_evaluate_experiments_on_scan_set_files(tmp_path: Path) -> None:
    from placelab.io import write_scanset
    from placelab.sim import simulate_building

    inputs = []
    for k, name in enumerate(("house-a", "house-b")):
        s = simulate_building("compact", seed=10 + k, n_runs=2, scale=0.05, name=name)
        inputs.append(write_scanset(s, tmp_path / f"{name}.npz"))
    (tmp_path / "tiny.toml").write_text(TINY)
    bars: dict[str, _Steps] = {}

    @contextmanager
    def progress(name: str) -> Iterator[_Steps]:
        bars[name] = _Steps()
        yield bars[name]

    out = tmp_path / "out"
    res = evaluate_experiments(
        EvaluateRequest(
            experiments=(str(tmp_path / "tiny.toml"),), output=out, inputs=tuple(inputs),
            seed=4, figures=False, command=("placelab", "evaluate"),
        ),
        progress=progress,
    )  # fmt: skip
    (exp,) = res.results
    assert exp.experiment.name == "tiny" and exp.experiment.seed == 4
    assert res.report == out / "report.md" and res.report.is_file()
    assert list(bars) == ["tiny"] and bars["tiny"].total == len(bars["tiny"].steps) > 0
    doc = json.loads((out / "results.json").read_text())["experiments"][0]
    assert doc["config"]["data"]["source"] == "scansets"
    assert doc["tables"][0]["splits"] == ["house-a", "house-b"]
    assert [t.spec.id for t in exp.tables] == ["IV", "V"]
    assert res.lines[0].startswith("tiny table IV: best F-bar ")
    assert res.lines[1].startswith("tiny table V: best F-bar ")
    assert res.lines[-1] == f"report: {res.report}"


def test_evaluate_experiments_refuses_an_unknown_experiment(tmp_path: Path) -> None:
    with pytest.raises(EvaluationError):
        evaluate_experiments(EvaluateRequest(experiments=("no-such-experiment",), output=tmp_path))
