"""The results page: result tables as JSON records, the rendered page, figure look-ups, and the
project's own docs held equal to their sources."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from placelab.cli.app import main
from placelab.evaluation import (
    EvaluationError,
    ResultRow,
    ResultTable,
    figure,
    quoted_figures,
    read_result_tables,
    write_result_tables,
)


def _table(tid: str = "real") -> ResultTable:
    return ResultTable(
        id=tid,
        title="Real logs",
        command="python benchmarks/bench_real.py",
        measured="2026-12-20, abc1234, load 1.0",
        columns=("log", "F-bar", "recall doorway"),
        rows=(ResultRow("intel", ("51.2", "4.2")), ResultRow("fr101", ("60.0", "-"))),
        notes="Doorways are rare.",
    )


def test_round_trip_and_lookup(tmp_path: Path) -> None:
    path = write_result_tables(tmp_path / "t.json", [_table()])
    (back,) = read_result_tables(path)
    assert back == _table()
    assert figure([back], "real/intel/F-bar") == "51.2"
    assert figure([back], "real/fr101/recall doorway") == "-"
    with pytest.raises(EvaluationError, match="no row 'csail'"):
        figure([back], "real/csail/F-bar")
    with pytest.raises(EvaluationError, match="no column 'accuracy'"):
        figure([back], "real/intel/accuracy")
    with pytest.raises(EvaluationError, match="no table 'sim'"):
        figure([back], "sim/intel/F-bar")


def test_malformed_tables_are_refused(tmp_path: Path) -> None:
    with pytest.raises(EvaluationError, match="1 cells for 2 value columns"):
        ResultTable("t", "T", "c", "m", ("a", "b", "c"), (ResultRow("x", ("1",)),))
    with pytest.raises(EvaluationError, match="repeated"):
        ResultTable("t", "T", "c", "m", ("a", "b"), (ResultRow("x", ("1",)),) * 2)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "placelab-results/1", "tables": [{"id": "t"}]}))
    with pytest.raises(EvaluationError, match=r"bad\.json: a result table needs"):
        read_result_tables(bad)
    other = tmp_path / "other.json"
    other.write_text("[1, 2]")
    with pytest.raises(EvaluationError, match="neither result tables"):
        read_result_tables(other)


@given(st.floats(min_value=-1000, max_value=1000, allow_nan=False), st.integers(0, 3))
def test_quoted_figures_find_marked_values(value: float, digits: int) -> None:
    text = f"F-bar **{value:.{digits}f}**<!-- r:real/intel/F-bar --> and 12 unmarked"
    assert quoted_figures(text) == [(1, f"{value:.{digits}f}", "real/intel/F-bar")]


def test_quoted_figures_take_a_mean_and_its_spread_whole() -> None:
    text = "gain +1.2 ± 1.3<!-- r:few/k=100/gain --> and 4.0 ± 2.6 unmarked, 7<!-- r:a/b/c -->"
    assert quoted_figures(text) == [(1, "+1.2 ± 1.3", "few/k=100/gain"), (1, "7", "a/b/c")]


def test_page_from_a_report_results_json(tmp_path: Path) -> None:
    """A report's results.json (the structure write_results_json writes) becomes a table per
    experiment table, a row per split and method."""
    cell = {
        "split": "synth-fr52",
        "method": "dbmm",
        "metrics": {
            "class_names": ["corridor", "room"],
            "f_bar": {"mean": 56.04, "std": 0.0, "n": 1},
            "accuracy": {"mean": 70.0, "std": 0.0, "n": 1},
            "per_class": {
                "corridor": {"recall": {"mean": 80.0, "std": 0.0, "n": 1}},
                "room": {"recall": {"mean": 60.0, "std": 0.0, "n": 1}},
            },
        },
    }
    js = {
        "placelab_version": "0.1.0",
        "created": "2026-12-20T15:00:00",
        "command": ["placelab", "demo"],
        "experiments": [
            {
                "name": "demo",
                "title": "Demo",
                "tables": [{"id": "III", "title": "Within", "cells": [cell]}],
            }
        ],
    }
    (tmp_path / "results.json").write_text(json.dumps(js))
    (t,) = read_result_tables(tmp_path)
    assert t.id == "demo.III"
    assert figure([t], "demo.III/synth-fr52:dbmm/F-bar") == "56.0"
    assert figure([t], "demo.III/synth-fr52:dbmm/recall room") == "60.0"


def test_cli_writes_and_checks_the_page(tmp_path: Path) -> None:
    src = tmp_path / "src"
    write_result_tables(src / "a.json", [_table("a")])
    write_result_tables(src / "b.json", [_table("b")])
    pre = tmp_path / "pre.md"
    pre.write_text("# Results\n\nWhat is measured.\n")
    page = tmp_path / "page.md"
    assert main(["results", str(src), "--preamble", str(pre), "-o", str(page)]) == 0
    text = page.read_text()
    assert text.startswith("# Results")
    assert text.index("`a`") < text.index("`b`")
    assert "| intel | 51.2 | 4.2 |" in text
    assert main(["results", str(src), "--preamble", str(pre), "-o", str(page), "--check"]) == 0
    page.write_text(text.replace("51.2", "51.3"))
    assert main(["results", str(src), "--preamble", str(pre), "-o", str(page), "--check"]) == 1
    write_result_tables(src / "c.json", [_table("a")])
    assert main(["results", str(src), "-o", str(page)]) == 2  # table "a" twice
