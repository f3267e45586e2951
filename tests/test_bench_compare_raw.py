"""The variant comparison of ``benchmarks/compare_raw.py`` (rows of ``bench_real.py --raw``)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from compare_raw import _rows, compare_table


def _row(log: str, seed: int, f: float, door: float | None = 10.0) -> dict:
    per = {"corridor": {"recall": 80.0}, "room": {"recall": 60.0}}
    if door is not None:
        per["doorway"] = {"recall": door}
    return {"set": log, "path": "default", "cap": "default", "seed": seed,
            "metrics": {"f_bar": f, "per_class": per}}  # fmt: skip


def test_means_over_seeds_spreads_and_differences() -> None:
    old = [_row("a", 0, 50.0), _row("a", 1, 40.0), _row("b", 0, 90.0, None)]
    new = [_row("a", 0, 60.0, 30.0), _row("a", 1, 58.0, 50.0)]
    columns, rows = compare_table([("old", old), ("new", new)])
    assert columns[-1] == "new - old"
    assert rows[0] == ("a", ["45.0", "10.0 (n=2)", "80 / 10 / 60",
                             "59.0", "2.0 (n=2)", "80 / 40 / 60", "+14.0"])  # fmt: skip
    # a log a variant did not run: "-" there and in the difference
    assert rows[1] == ("b", ["90.0", "-", "80 / - / 60", "-", "-", "-", "-"])


def test_a_seed_counted_twice_is_an_error(tmp_path: Path) -> None:
    f = tmp_path / "r.json"
    f.write_text(json.dumps({"results": [_row("a", 0, 50.0)]}))
    assert len(_rows([f], "default")) == 1
    with pytest.raises(SystemExit, match="two files"):
        _rows([f, f], "default")


def test_one_table_per_path_in_the_record(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import compare_raw

    own = {**_row("a", 0, 70.0), "path": "own-map"}
    f = tmp_path / "r.json"
    f.write_text(json.dumps({"results": [_row("a", 0, 50.0), own]}))
    rec = tmp_path / "rec.json"
    argv = ["compare_raw.py", "--variant", "v", str(f), "--path", "default", "--path",
            "own-map", "--record", str(rec), "--id", "cmp", "--title", "T"]  # fmt: skip
    monkeypatch.setattr(sys, "argv", argv)
    compare_raw.main()
    tables = json.loads(rec.read_text())["tables"]
    assert [t["id"] for t in tables] == ["cmp", "cmp-own-map"]
    assert [t["rows"][0]["cells"][0] for t in tables] == ["50.0", "70.0"]
    assert tables[1]["title"] == "T (own-map path)"


def test_a_variant_may_take_the_rows_of_another_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import compare_raw

    other = {**_row("a", 0, 80.0), "path": "default:no-hall"}
    f = tmp_path / "r.json"
    f.write_text(json.dumps({"results": [_row("a", 0, 50.0), other]}))
    rec = tmp_path / "rec.json"
    argv = ["compare_raw.py", "--variant", "hall", str(f), "--variant",
            "no-hall@default:no-hall", str(f), "--record", str(rec)]  # fmt: skip
    monkeypatch.setattr(sys, "argv", argv)
    compare_raw.main()
    (table,) = json.loads(rec.read_text())["tables"]
    assert table["columns"][-1] == "no-hall - hall"
    assert table["rows"][0]["cells"][-1] == "+30.0"


def test_chosen_difference_columns() -> None:
    one = [_row("a", 0, 40.0)]
    two = [_row("a", 0, 55.0)]
    ref = [_row("a", 0, 50.0)]
    columns, rows = compare_table(
        [("one", one), ("two", two), ("ref", ref)], [("two", "one"), ("two", "ref")]
    )
    assert columns[-2:] == ["two - one", "two - ref"]
    assert rows[0][1][-2:] == ["+15.0", "+5.0"]
    with pytest.raises(SystemExit, match="no variant 'three'"):
        compare_table([("one", one)], [("three", "one")])
