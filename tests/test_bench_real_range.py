"""The range table of ``benchmarks/bench_real.py`` (``--caps`` choices, ``--record``)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_real import cap_args, range_table


def test_a_range_choice_is_train_options() -> None:
    assert cap_args("default") == []
    assert cap_args("none") == ["--range-cap", "0"]
    assert cap_args("10+r2") == ["--range-cap", "10", "--relative-cap", "2"]
    assert cap_args("none+t3/5/none") == ["--range-cap", "0", "--train-caps", "3,5,none"]
    with pytest.raises(SystemExit, match="expected"):
        cap_args("5+x1")


def _row(name: str, path: str, cap: str, f: float) -> dict:
    return {"set": name, "path": path, "cap": cap, "metrics": {"f_bar": f}}


def test_the_table_has_a_spread_per_setting_and_the_own_map_margin() -> None:
    caps = ["default", "none", "5+t3/none", "none+t3/none"]
    results = [
        _row("a", "default", "default", 50.0), _row("a", "default", "none", 44.0),
        _row("a", "default", "5+t3/none", 52.0), _row("a", "default", "none+t3/none", 51.0),
        _row("a", "own-map", "default", 49.0), _row("a", "own-map", "none", 47.5),
    ]  # fmt: skip
    columns, rows = range_table(results, caps)
    assert columns == [*caps, "spread (cap only)", "spread+t3/none", "own map - default (worst)"]
    assert rows[0] == ("a:default", ["50.0", "44.0", "52.0", "51.0", "6.0", "1.0", "-"])
    # own map - default: 49 - 50 and 47.5 - 44; the worst is -1.0; a choice not run is "-"
    assert rows[1] == ("a:own-map", ["49.0", "47.5", "-", "-", "1.5", "-", "-1.0"])


def test_seeds_are_averaged_and_their_spread_is_a_column() -> None:
    caps = ["default", "none"]
    results = [
        {**_row("a", "default", "default", 50.0), "seed": 0},
        {**_row("a", "default", "default", 56.0), "seed": 1},
        {**_row("a", "default", "none", 44.0), "seed": 0},
        {**_row("a", "default", "none", 46.0), "seed": 1},
    ]
    columns, rows = range_table(results, caps)
    assert columns[-1] == "seed spread (default)"
    # means 53 and 45: a cap spread of 8; the seeds of the first choice 6 apart
    assert rows[0] == ("a:default", ["53.0", "45.0", "8.0", "-", "6.0 (n=2)"])


def test_a_halves_row_has_the_mean_both_ways_and_the_margin_over_the_best_svm() -> None:
    from bench_real import halves_row

    scores = {"dbmm-learned": [60.0, 70.0], "svm-b": [50.0, 52.0], "svm-p": [55.0, 57.0],
              "svm-bp": [40.0, 80.0]}  # fmt: skip
    row = halves_row("a", "dbmm-learned", scores)
    # svm-bp averages 60, above svm-p (56) and svm-b (51): the margin is 65 - 60
    assert row == {"key": "a", "cells": ["65.0", "60.0 / 70.0", "60.0", "svm-bp", "+5.0"]}
    # the model with the trail (--halves-trail): its mean, both ways and margin after them
    row = halves_row("a", "dbmm-learned", {**scores, "dbmm-learned+trail": [66.0, 72.0]})
    assert row["cells"][5:] == ["69.0", "66.0 / 72.0", "+9.0"]


def test_the_halves_record_names_the_trail_columns(tmp_path) -> None:  # type: ignore[no-untyped-def]
    import json

    from bench_real import write_halves_record

    path = tmp_path / "h.json"
    write_halves_record(path, [{"key": "a", "cells": ["1"] * 8}], "dbmm-learned", trail=True)
    table = json.loads(path.read_text())["tables"][0]
    assert table["columns"][-3:] == ["dbmm-learned + trail", "trail: 1->2 / 2->1", "trail margin"]
    assert "--halves-trail" in table["command"]


def test_the_map_plus_suite_path_is_compared_with_the_default_path_too() -> None:
    results = [_row("a", "default", "default", 60.0), _row("a", "own-map+suite", "default", 58.5)]
    _, rows = range_table(results, ["default"])
    assert rows[1] == ("a:own-map+suite", ["58.5", "-1.5"])
