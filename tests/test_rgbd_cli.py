"""The RGB-D commands through the real entry point: simulate, features, train, classify."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from placelab.cli.app import main
from placelab.features import LBPConfig, lbp_feature_names
from placelab.io import read_frame_folder


@pytest.fixture(autouse=True)
def _consoles_follow_capsys(monkeypatch: pytest.MonkeyPatch) -> None:
    """The CLI consoles write to the current (captured) sys.stdout/stderr, even when an
    earlier test left a file bound to them (rich keeps ``_file`` once it is set)."""
    from placelab.cli import _common

    monkeypatch.setattr(_common.out, "_file", None)
    monkeypatch.setattr(_common.err, "_file", None)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("rgbd") / "frames"
    code = main(["rgbd", "simulate", "-o", str(out), "--buildings", "2", "--frames", "20",
                 "--width", "64", "--height", "48", "--seed", "1"])  # fmt: skip
    assert code == 0
    return out


def test_simulate_writes_a_frame_folder(folder: Path) -> None:
    fs = read_frame_folder(folder)
    assert len(fs) == 2 * 2 * 20
    assert fs.image_shape == (48, 64)
    assert {r.split("/")[0] for r in fs.run_names} == {"rgbd-1-0", "rgbd-1-1"}


def test_features_table_has_the_lbp_names(folder: Path, tmp_path: Path) -> None:
    out = tmp_path / "x.csv"
    assert main(["rgbd", "features", str(folder), "-o", str(out), "--theta", "4"]) == 0
    with out.open(encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    names = lbp_feature_names(LBPConfig(theta=4))
    assert rows[0] == ["frame_index", "run", "timestamp", "label", *names]
    assert len(rows) == 1 + 80
    assert abs(sum(float(v) for v in rows[1][4 : 4 + len(names) // 2]) - 1.0) < 1e-6
    assert main(["rgbd", "features", str(folder), "-o", str(tmp_path / "x.txt")]) == 2


def test_train_then_classify(
    folder: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    model = tmp_path / "m.skops"
    assert main(["rgbd", "train", str(folder), "-o", str(model), "--model", "dbmm-rgbd",
                 "--theta", "2"]) == 0  # fmt: skip
    text = capsys.readouterr().out
    assert "dbmm-rgbd: 80 labelled frames" in text
    assert "out-of-fold score (" in text and "accuracy" in text  # --validate by default
    pred = tmp_path / "p.csv"
    assert main(["rgbd", "classify", str(folder), "--model", str(model), "-o", str(pred)]) == 0
    summary = " ".join(capsys.readouterr().out.split())
    with pred.open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    # the summary scores by placelab score's rule and says what it counted
    assert main(["score", str(pred), "--json"]) == 0
    (entry,) = json.loads(capsys.readouterr().out)["entries"]
    assert f"accuracy {entry['accuracy']:.1f} %" in summary
    assert f"80 scans, {entry['n']} scored, {entry['n_excluded']} without a true label" in summary
    assert len(rows) == 80
    assert set(rows[0]) >= {"scan_index", "run", "true_label", "label", "p_corridor"}
    # a missing model file and an unknown preset are errors (exit 2), not tracebacks
    assert main(["rgbd", "classify", str(folder), "--model", str(tmp_path / "none.skops")]) == 2
    assert main(["rgbd", "train", str(folder), "-o", str(model), "--model", "nope"]) == 2
