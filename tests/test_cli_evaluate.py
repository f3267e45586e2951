"""``placelab evaluate`` on a tiny suite, end to end through the CLI entry point."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from placelab.cli.app import main
from placelab.evaluation import classification_metrics

TINY = """
name = "tiny"
title = "tiny protocol run"
seed = 2

[data]
source = "fr-synthetic"
scale = 0.05
options = { buildings = ["synth-fr52", "synth-fr79"] }

[methods.svm-b]
model = "svm-b"

[methods.dbmm]
model = "dbmm"
params = { cv = 3 }

[[tables]]
id = "IV"
title = "intra"
protocol = "intra"
methods = ["svm-b", "dbmm"]
figures = ["maps"]

[[tables]]
id = "V"
title = "cross"
protocol = "cross"
methods = ["svm-b"]
figures = []
"""


@pytest.fixture(scope="module")
def tiny_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("tiny")
    (d / "tiny.toml").write_text(TINY)
    assert main(["evaluate", str(d / "tiny.toml"), "-o", str(d / "out")]) == 0
    return d / "out"


def test_evaluate_writes_parseable_files(tiny_report: Path) -> None:
    md = (tiny_report / "report.md").read_text()
    assert "### Table IV: intra" in md and "### Table V: cross" in md
    assert (tiny_report / "config" / "tiny.toml").read_text() == TINY
    assert (tiny_report / "figures" / "tiny" / "table-IV_map_synth-fr52.png").is_file()
    js = json.loads((tiny_report / "results.json").read_text())
    assert js["command"][:2] == ["placelab", "evaluate"] or js["command"][0] == "placelab"
    exp = js["experiments"][0]
    assert exp["config"]["seed"] == 2
    assert exp["tables"][1]["splits"] == ["synth-fr52->synth-fr79", "synth-fr79->synth-fr52"]
    with (tiny_report / "metrics.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["table"] for r in rows} == {"IV", "V"}


def test_report_numbers_equal_metrics_on_saved_predictions(tiny_report: Path) -> None:
    exp = json.loads((tiny_report / "results.json").read_text())["experiments"][0]
    md = (tiny_report / "report.md").read_text()
    for entry in exp["predictions"]:
        with (tiny_report / entry["file"]).open(newline="") as fh:
            rows = list(csv.DictReader(fh))
        names = entry["class_names"]
        y_true = np.array([names.index(r["true_label"]) if r["true_label"] else -1 for r in rows])
        y_pred = np.array([names.index(r["label"]) for r in rows])
        m = classification_metrics(y_true, y_pred, names)
        assert m.confusion.tolist() == entry["metrics"]["confusion"]
        assert f"{m.f_bar:.1f}" in md
        # the csv's label is the arg-max of its probabilities
        proba = np.array([[float(r[f"p_{c}"]) for c in names] for r in rows])
        assert (proba.argmax(axis=1) == y_pred).all()


def test_evaluate_list_and_unknown_experiment(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evaluate", "--list"]) == 0
    assert main(["evaluate", "no-such-experiment", "-o", "/tmp/never"]) == 2


def test_real_data_experiments_say_when_the_data_is_absent(tmp_path: Path) -> None:
    for name in ("fr-maps", "intel-real"):
        code = main(["evaluate", name, "--data", str(tmp_path / "nowhere"), "-o", str(tmp_path)])
        assert code == 2
    assert not (tmp_path / "report.md").exists()


def test_evaluate_on_given_scan_set_files(tmp_path: Path) -> None:
    from placelab.io import write_scanset
    from placelab.sim import simulate_building

    for k, name in enumerate(("house-a", "house-b")):
        s = simulate_building("compact", seed=10 + k, n_runs=2, scale=0.05, name=name)
        write_scanset(s, tmp_path / f"{name}.npz")
    (tmp_path / "tiny.toml").write_text(TINY)
    out = tmp_path / "out"
    code = main([
        "evaluate", str(tmp_path / "tiny.toml"), "--input", str(tmp_path / "house-a.npz"),
        "--input", str(tmp_path / "house-b.npz"), "-o", str(out), "--no-figures",
    ])  # fmt: skip
    assert code == 0
    exp = json.loads((out / "results.json").read_text())["experiments"][0]
    assert exp["config"]["data"]["source"] == "scansets"
    assert exp["tables"][0]["splits"] == ["house-a", "house-b"]
    assert exp["tables"][1]["splits"] == ["house-a->house-b", "house-b->house-a"]
    assert not (out / "figures").exists()


def test_no_figures_report_names_no_figures(tmp_path: Path) -> None:
    """--no-figures: no figures/ folder, and report.md neither links nor names one."""
    from test_report_figures import _named

    small = TINY.split("[methods.dbmm]")[0] + """
[[tables]]
id = "IV"
title = "intra"
protocol = "intra"
methods = ["svm-b"]
figures = ["maps", "confusion", "bars", "reliability"]
"""
    (tmp_path / "small.toml").write_text(small)
    out = tmp_path / "out"
    assert main(["evaluate", str(tmp_path / "small.toml"), "-o", str(out), "--no-figures"]) == 0
    md = (out / "report.md").read_text()
    assert not (out / "figures").exists() and "figures/" not in md and "![" not in md
    assert "`config/`" in md  # the experiment file was copied, so it is named
    for name in _named(md):
        assert (out / name).exists(), name


def test_evaluate_logs_file_replaces_the_real_logs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``--logs FILE`` reaches the real-logs source: its log, absent here, is the one named."""
    (tmp_path / "raw").mkdir()
    logs = tmp_path / "logs.toml"
    entry = 'name = "x"\nlog = "x-only.log"\nlabels = "x.csv"\nsensor = "intel"\n'
    logs.write_text("[[logs]]\n" + entry)
    args = ["evaluate", "sim2real", "--data", str(tmp_path / "raw"), "-o", str(tmp_path / "o")]
    assert main([*args, "--logs", str(logs)]) == 2
    assert "x-only.log" in capsys.readouterr().err
    logs.write_text('[[logs]]\nname = "x"\n')
    assert main([*args, "--logs", str(logs)]) == 2
    assert "expected name, log, sensor" in capsys.readouterr().err
