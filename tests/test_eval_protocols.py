"""Protocols are plug-ins: a protocol registered from outside runs through the same runner,
schema and report, and no module outside ``evaluation/protocols`` names a protocol."""

from __future__ import annotations

import ast
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import placelab.evaluation
from placelab.evaluation import EvaluationError, parse_experiment, run_experiment, write_report
from placelab.evaluation.experiment import TableSpec
from placelab.evaluation.protocols import (
    ScanProtocol,
    Split,
    SplitData,
    protocol_for,
    register_protocol,
)
from placelab.evaluation.protocols.runs import part_split
from placelab.evaluation.registry import PROTOCOLS
from placelab.evaluation.results import ExperimentResult, TableResult
from test_eval_fakes import fake_components

SRC = Path(placelab.evaluation.__file__).resolve().parents[1]

TOML = """
name = "plugin"
title = "a protocol from outside"
[data]
source = "fr-synthetic"
[methods.a]
model = "a"
[[tables]]
id = "L"
title = "train on every other building's first run"
protocol = "leave-one-out"
methods = ["a"]
figures = ["confusion"]
"""


@pytest.fixture
def leave_one_out() -> Iterator[type[ScanProtocol]]:
    @register_protocol
    class LeaveOneOut(ScanProtocol):
        name = "leave-one-out"
        text = "train on the first run of every other building, test on the building's second"

        def splits(self, table: TableSpec, data: SplitData) -> list[Split]:
            d = data.data
            out = []
            for b, s in d.items():
                (a,) = [x for x in d if x != b]  # the fakes have two buildings
                out.append(part_split(data, f"not-{b}", a, b, d[a].by_run(d[a].run_names[0]),
                                      s.by_run(s.run_names[1])))  # fmt: skip
            return out

        def tables(self, res: ExperimentResult, t: TableResult) -> tuple[Any, ...]:
            return tuple(sorted(t.splits))

        def tables_json(self, res: ExperimentResult, t: TableResult) -> dict[str, Any]:
            return {"left_out": list(self.tables(res, t))}

        def markdown(self, res: ExperimentResult, t: TableResult) -> str:
            return "Left out in turn: " + ", ".join(self.tables(res, t)) + "."

    yield LeaveOneOut
    del PROTOCOLS["leave-one-out"]


def test_a_registered_protocol_runs_through_runner_and_report(
    leave_one_out: type[ScanProtocol], tmp_path: Path
) -> None:
    res = run_experiment(parse_experiment(TOML), components=fake_components())
    (t,) = res.tables
    assert t.splits == ["not-a", "not-b"]
    assert {s for (s, _m) in t.cells} == {"not-a", "not-b"}
    write_report(res, tmp_path, figures=False)
    md = (tmp_path / "report.md").read_text()
    assert "Protocol: train on the first run of every other building" in md
    assert "Left out in turn: not-a, not-b." in md
    (entry,) = json.loads((tmp_path / "results.json").read_text())["experiments"][0]["tables"]
    assert entry["protocol"] == "leave-one-out" and entry["left_out"] == ["not-a", "not-b"]


def test_the_schema_reads_a_protocols_declared_rules(leave_one_out: type[ScanProtocol]) -> None:
    with pytest.raises(EvaluationError, match="goes with protocol 'transfer'"):
        parse_experiment(TOML.replace('figures = ["confusion"]', "domain_score = true"))
    with pytest.raises(EvaluationError, match="draws some of"):
        parse_experiment(TOML.replace('["confusion"]', '["cold-paths"]'))
    with pytest.raises(EvaluationError, match="registered twice"):
        register_protocol(leave_one_out)
    with pytest.raises(EvaluationError, match=r"expected one of \[.*'leave-one-out'"):
        parse_experiment(TOML.replace('"leave-one-out"', '"leave-two-out"'))
    assert protocol_for("leave-one-out").text.startswith("train on the first run")


def test_no_module_outside_the_protocols_names_a_protocol() -> None:
    """String constants (docstrings aside) equal to a registered protocol's name appear only
    in ``evaluation/protocols/``: the runner, schema and report ask the registry."""
    found = []
    for path in sorted(SRC.rglob("*.py")):
        if "protocols" in path.relative_to(SRC).parts:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        docs = {
            id(node.body[0].value)
            for node in ast.walk(tree)
            if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
            and node.body and isinstance(node.body[0], ast.Expr)
        }  # fmt: skip
        found += [
            f"{path.relative_to(SRC)}:{node.lineno} {node.value!r}"
            for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and node.value in PROTOCOLS and id(node) not in docs
        ]
    assert set(PROTOCOLS) >= {"intra", "cross", "transfer", "cold-conditions", "cold-paths"}
    assert found == []


FIXED = """
name = "fixed"
repetitions = 3
[data]
source = "scansets"
paths = ["a.npz"]
[methods.a]
model = "a"
[[tables]]
id = "III"
protocol = "intra"
methods = ["a"]
[[tables]]
id = "L"
protocol = "leave-one-out"
methods = ["a"]
"""


def test_data_loaded_once_keeps_its_features_and_a_fixed_protocol_runs_once(
    leave_one_out: type[ScanProtocol], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Over data that does not depend on the seed the repetitions reuse the features of the
    first; a protocol with ``repeated = False`` draws its splits in the first repetition
    only (its cells have one repetition, the others three)."""
    from test_eval_fakes import fake_features

    calls: list[int] = []

    def counting(scans: Any, config: Any) -> Any:
        calls.append(len(scans))
        return fake_features(scans, config)

    comp = fake_components()
    comp.extract_features = counting
    monkeypatch.setattr(leave_one_out, "repeated", False)
    res = run_experiment(parse_experiment(FIXED), components=comp)
    assert len(calls) == 2  # the two buildings, once (three repetitions)
    intra, once = res.tables
    assert {c.f_bar.n for c in intra.cells.values()} == {3}
    assert {c.f_bar.n for c in once.cells.values()} == {1}
    assert {r for (_s, _m, r) in res.predictions if _s in once.splits} == {0}
