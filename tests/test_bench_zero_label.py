"""The seed comparison of ``benchmarks/bench_zero_label.py``: means, spreads and recall over
the runs of each variant, and the last variant minus the first."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from bench_zero_label import seed_rows  # noqa: E402


def _run(sim: dict[str, float] | None, room: float = 50.0) -> dict:
    out: dict = {"lookup": {"f_bar": 60.0, "recall": {"corridor": 90.0}}}
    if sim is not None:
        out["sim"] = {"f_bar": sim["f"], "recall": {"corridor": 80.0, "room": room}}
    return out


def test_means_spreads_recall_and_the_difference() -> None:
    before = [{"a": _run({"f": 60.0}, 40.0), "b": _run(None)},
              {"a": _run({"f": 64.0}, 60.0), "b": _run(None)}]  # fmt: skip
    after = [{"a": _run({"f": 65.0}), "b": _run({"f": 70.0})}]
    rows = dict(seed_rows({"before": before, "after": after}))
    assert rows["a"] == ["62.0", "4.0 (n=2)", "80 / 50 / -", "65.0", "0.0 (n=1)",
                         "80 / 50 / -", "+3.0"]  # fmt: skip
    # a log no run of the first variant scored: no mean and no difference
    assert rows["b"][:3] == ["-", "-", "-"] and rows["b"][3] == "70.0" and rows["b"][-1] == "-"


def test_the_seed_record_is_a_result_table(tmp_path: Path) -> None:
    files = []
    for k, f in enumerate((60.0, 61.0, 66.0)):
        files.append(tmp_path / f"r{k}.json")
        files[-1].write_text(json.dumps({"intel-lab": _run({"f": f})}))
    rec = tmp_path / "27-x.json"
    res = subprocess.run(
        [sys.executable, str(REPO / "benchmarks/bench_zero_label.py"), "--variant", "old",
         str(files[0]), str(files[1]), "--variant", "new", str(files[2]),
         "--seed-record", str(rec), "--seed-notes", "N"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert "intel-lab | 60.5 | 1.0 (n=2)" in res.stdout
    (table,) = json.loads(rec.read_text())["tables"]
    assert table["id"] == "x" and table["notes"] == "N"
    assert table["rows"][0]["key"] == "intel-lab" and table["rows"][0]["cells"][-1] == "+5.5"
