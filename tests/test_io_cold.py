"""COLD: a bag + a place-label file (the real GraphSPN annotations) -> labelled scans."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from placelab.cli.app import main
from placelab.io import InputError, detect_format, read_scans
from placelab.io.cold import COLD_COARSE, COLD_PLACES, read_cold, read_cold_labels
from test_io_rosbag import write_ros1


@pytest.fixture(autouse=True)
def _consoles_follow_capsys(monkeypatch: pytest.MonkeyPatch) -> None:
    """Let the CLI consoles write to the current sys.stdout/stderr (captured by capsys) even
    if an earlier test left a file bound to them (rich keeps ``_file`` once it is set)."""
    from placelab.cli import _common

    monkeypatch.setattr(_common.out, "_file", None)
    monkeypatch.setattr(_common.err, "_file", None)


SEQ = "cold-graphspn-annotations/cold-topomaps/Saarbrucken/seq1_cloudy1/nodes.dat"


def _nodes(path: Path) -> list[tuple[float, str]]:
    rows = [line.split() for line in path.read_text().splitlines() if line.strip()]
    return [(float(r[9]), r[8]) for r in rows]


@pytest.mark.shared
def test_every_code_of_the_real_annotations_is_mapped(datasets_raw: Path) -> None:
    codes = set()
    for nodes in (datasets_raw / "cold-graphspn-annotations/cold-topomaps").glob("*/*/nodes.dat"):
        codes |= {code for _, code in _nodes(nodes)}
    assert codes and codes <= set(COLD_PLACES)
    assert set(COLD_COARSE.values()) == {"corridor", "room", "doorway", None}


@pytest.mark.shared
def test_cold_sequence_labels_by_timestamp(datasets_raw: Path, tmp_path: Path) -> None:
    nodes = _nodes(datasets_raw / SEQ)
    times, _names, meta = read_cold_labels(datasets_raw / SEQ)
    assert len(times) == len(nodes) and meta["n_skipped"] == 0
    # scans at 40 node times with a unique code per time, plus one far from every node
    by_time: dict[float, set[str]] = {}
    for t, code in nodes:
        by_time.setdefault(t, set()).add(code)
    picked = sorted(t for t, c in by_time.items() if len(c) == 1)[::7][:40]
    lone = max(by_time) + 100.0
    bag = write_ros1(tmp_path / "seq1_cloudy1.bag", odom=False, times=[*picked, lone])
    scans = read_cold(bag, label_file=datasets_raw / SEQ)
    want = [COLD_COARSE[next(iter(by_time[t]))] or "" for t in picked] + [""]
    assert scans.label_names.tolist() == want
    assert scans.meta["format"] == "cold" and scans.meta["label_codes"]["CR"] > 0
    fine = read_cold(bag, label_file=datasets_raw / SEQ, classes="fine")
    assert fine.label_names[: len(picked)].tolist() == [
        COLD_PLACES[next(iter(by_time[t]))] or "" for t in picked
    ]


def test_cold_folder_detection_and_label_shapes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    seq = tmp_path / "seq"
    seq.mkdir()
    write_ros1(seq / "scans.bag", odom=False, times=[10.0, 11.0, 12.0, 30.0])
    (seq / "places.lst").write_text(
        "# COLD places.lst\n"
        "t10.000000_x0.0_y0.0_a0.0.jpeg CR\n"
        "t11.100000_x0.0_y0.0_a0.0.jpeg 1-DW-2\n"
        "t12.000000_x0.0_y0.0_a0.0.jpeg KT\n"
    )
    assert detect_format(seq) == "cold"
    assert main(["info", str(seq)]) == 0
    assert "/scan  sensor_msgs/msg/LaserScan  (4 messages)" in capsys.readouterr().out
    scans = read_scans(seq)
    assert scans.label_names.tolist() == ["corridor", "doorway", "room", ""]
    (seq / "places.lst").write_text("10.0 CR\n11.0 XYZ\n12.0 UN\n")
    with pytest.raises(InputError, match="line 2: unknown COLD place code 'XYZ'"):
        read_scans(seq)
    skipped = read_cold(seq, skip_bad=True)
    assert skipped.meta["n_skipped"] == 1 and skipped.meta["skipped"][0]["line"] == 2
    assert skipped.label_names.tolist() == ["corridor", "corridor", "", ""]
    (seq / "places.lst").write_text("")
    with pytest.raises(InputError, match="no place labels"):
        read_scans(seq)
    with pytest.raises(InputError, match="not a COLD sequence"):
        read_cold(tmp_path)
    assert np.isfinite(scans.timestamps).all()
