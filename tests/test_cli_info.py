"""``placelab info`` on every kind of input, ``--skip-bad`` reporting, and bad input errors."""

from __future__ import annotations

from pathlib import Path

import pytest
from rosbags.rosbag2 import StoragePlugin

from placelab.cli._inputs import load_inputs
from placelab.cli.app import main
from placelab.io import ReaderOptions, write_scanset
from test_io_rosbag import write_ros1, write_ros2


@pytest.fixture(autouse=True)
def _consoles_follow_capsys(monkeypatch: pytest.MonkeyPatch) -> None:
    """Let the CLI consoles write to the current sys.stdout/stderr (captured by capsys) even
    if an earlier test left a file bound to them (rich keeps ``_file`` once it is set)."""
    from placelab.cli import _common

    monkeypatch.setattr(_common.out, "_file", None)
    monkeypatch.setattr(_common.err, "_file", None)


def _flat(text: str) -> str:
    """stderr without the console's line wrapping."""
    return " ".join(text.split())


def _flaser(n: int, t: float) -> str:
    return f"FLASER {n} " + " ".join(["2.5"] * n) + f" 1 2 0.1 1 2 0.1 {t} host {t}\n"


def test_info_carmen_with_skip_bad(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "run.log"
    log.write_text(_flaser(180, 0.0) + "FLASER 180 1 2\n" + _flaser(180, 2.0))
    assert main(["info", str(log)]) == 2
    err = _flat(capsys.readouterr().err)
    assert "run.log, line 2" in err and "needs 191 fields, got 4" in err
    assert main(["info", str(log), "--skip-bad"]) == 0
    cap = capsys.readouterr()
    assert "scans:      2" in cap.out and "skipped:    1" in cap.out
    assert "180 beams, -90.00..89.00 deg" in cap.out and "poses:      yes" in cap.out
    assert "duration:   2.0 s" in cap.out
    assert "skipped 1 record(s): line 2 (truncated line?" in _flat(cap.err)
    assert main(["info", str(log), "--skip-bad", "--layout", "-45:0.5"]) == 0
    assert "-45.00..44.50 deg" in capsys.readouterr().out


@pytest.mark.shared
def test_info_real_log(datasets_raw: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = datasets_raw / "radish-carmen-corrected/csail-corrected.log.gz"
    assert main(["info", str(log)]) == 0
    out = capsys.readouterr().out
    assert "scans:      406" in out and "361 beams" in out and "layout from: PARAM" in out
    assert "range:      0 .. 81.91 m" in out and "FLASER 406" in out
    assert "no return:  front laser code 81.91 m, 3907 readings read as +inf" in out


def test_info_bags_list_topics(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = write_ros1(tmp_path / "a.bag")
    assert main(["info", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "/scan  sensor_msgs/msg/LaserScan  (12 messages)" in out
    assert "/odom  nav_msgs/msg/Odometry" in out and "poses:      yes" in out
    folder = write_ros2(tmp_path / "b", StoragePlugin.MCAP)
    assert main(["info", str(folder), "--topic", "/nope"]) == 2
    cap = capsys.readouterr()
    assert "/chatter  std_msgs/msg/String" in cap.out
    assert "bag has no topic '/nope'" in _flat(cap.err)


def test_info_scanset_and_labels(
    tmp_path: Path, small_scans, capsys: pytest.CaptureFixture[str]
) -> None:
    p = write_scanset(small_scans, tmp_path / "s.npz")
    assert main(["info", str(p)]) == 0
    assert "labels a: corridor 0, room 4, doorway 1" in capsys.readouterr().out
    csv = tmp_path / "l.csv"
    csv.write_text("scan_index,label\n0,hall\n9,room\n")
    assert main(["info", str(p), "--labels", str(csv)]) == 0
    out = capsys.readouterr().out
    assert "labels b: hall 0, room 1, unlabeled 4" in out and "labels from:" in out


def test_load_inputs_concatenates_and_reports(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a, b = tmp_path / "a.log", tmp_path / "b.log.gz"
    a.write_text(_flaser(180, 0.0) + "junk line here\n")
    import gzip

    with gzip.open(b, "wt") as fh:
        fh.write(_flaser(180, 5.0) + "FLASER x\n")
    scans = load_inputs([a, b], ReaderOptions(skip_bad=True))
    assert len(scans) == 2 and scans.run_names == ("a", "b")
    err = _flat(capsys.readouterr().err)
    assert "b.log.gz: skipped 1 record(s): line 2" in err
    assert main(["info", str(tmp_path / "unknown.xyz")]) == 2
    assert "cannot tell the format" in _flat(capsys.readouterr().err)


def test_info_on_a_model_and_a_folder_of_scan_sets(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from placelab.classifier import PlaceClassifier

    sim = tmp_path / "sim"
    assert main(["simulate", "--building", "compact", "--scale", "0.05", "--sensor", "intel",
                 "-o", str(sim)]) == 0  # fmt: skip
    capsys.readouterr()
    assert main(["info", str(sim)]) == 0
    text = _flat(capsys.readouterr().out)
    (npz,) = sim.glob("*.npz")
    assert "1 scan-set file(s)" in text and npz.name in text
    assert "layout: 180 beams, -90.00..89.00 deg, step 1 deg (1 file(s))" in text
    model = tmp_path / "m.skops"
    assert main(["train", str(sim), "-m", "svm-b", "--range-cap", "10", "-o", str(model)]) == 0
    capsys.readouterr()
    assert main(["info", str(model)]) == 0
    text = _flat(capsys.readouterr().out)
    m = PlaceClassifier.load(model).metadata
    assert m.validation is not None
    assert f"classes: {', '.join(m.class_names)}" in text
    assert "beams: 180 beams, -90.00..89.00 deg" in text and "range cap 10 m" in text
    assert f"out-of-fold F-bar {m.validation.f_bar:.1f} %" in text
    assert f"placelab: {m.placelab_version}" in text
    n = sum(v for c in m.class_counts.values() for k, v in c.items() if k != "unlabeled")
    assert f"trained on: {n} labelled scans" in text


@pytest.mark.shared
def test_info_log_names_the_matching_simulator_sensor(
    datasets_raw: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    logs = datasets_raw / "radish-carmen-corrected"
    cases = (
        ("intel", "--sensor intel "),
        ("freiburg-079", "--sensor freiburg-front "),
        ("csail", "--sensor sick-361 "),
    )
    for name, sensor in cases:
        assert main(["info", str(logs / f"{name}-corrected.log.gz")]) == 0
        assert f"placelab simulate {sensor}" in _flat(capsys.readouterr().out)
