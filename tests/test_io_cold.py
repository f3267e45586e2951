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


# --- the layout COLD ships: sequence folders seqN_<condition><k>, nine classes ------------

from placelab.io import (  # noqa: E402
    COLD_NINE,
    NINE_CLASSES,
    describe_cold_folder,
    parse_sequence_name,
    read_cold_nodes,
)


def test_sequence_names_decode_condition_path_and_portion() -> None:
    s = parse_sequence_name("seq3_sunny2")
    assert s is not None
    assert (s.family, s.condition, s.index, s.portion, s.path) == (
        "seq3",
        "sunny",
        2,
        "B",
        "standard",
    )
    s = parse_sequence_name("seq2_night1")
    assert s is not None and (s.portion, s.path) == ("A", "extended")
    s = parse_sequence_name("floor6_base_cloudy_a1")
    assert s is not None and (s.family, s.condition, s.index, s.path) == (
        "floor6_base", "cloudy", 1, None,
    )  # fmt: skip
    assert parse_sequence_name("run-0") is None


def test_nine_classes_mapping() -> None:
    assert [COLD_NINE[c] for c in ("CR", "TR", "RL", "1PO", "2PO", "CF", "PT", "KT", "BA")] == [
        "corridor", "terminal_room", "robotics_lab", "one_person_office", "two_person_office",
        "conference_room", "printer_area", "kitchen", "bathroom",
    ]  # fmt: skip
    assert COLD_NINE["PA"] == "printer_area"
    assert set(COLD_NINE.values()) - {None} == set(NINE_CLASSES)
    # doorways, stairs, unknown and the other buildings' categories are not among the nine
    assert all(COLD_NINE[c] is None for c in ("DW", "ST", "UN", "OC", "LO", "MR", "EV"))


def _nodes_line(k: int, x: float, y: float, code: str, t: float) -> str:
    nbrs = " ".join("-1 -1.0 0" for _ in range(8))
    return f"{k} 0 {x} {y} {x} {y} {x} {y} {code} {t:.6f} {nbrs}"


def _cold_tree(root: Path) -> Path:
    """Two sequences as COLD ships them: data.bag + labels.dat (COLD-Meta) or nodes.dat."""
    a = root / "seq1_cloudy1"
    a.mkdir(parents=True)
    write_ros1(a / "data.bag", odom=False, times=[100.0, 101.0, 102.0, 103.0, 104.0])
    (a / "labels.dat").write_text(
        "0 100.0 1-CR-1\n1 101.0 1-DW-2\n2 102.0 1-2PO-1\n3 103.0 1-PT-1\n4 104.0 1-UN-1\n"
    )
    b = root / "seq4_night2"
    b.mkdir()
    write_ros1(b / "data.bag", odom=False, times=[200.0, 201.0, 202.0])
    # nodes.dat rows are in node-id order, not time order
    (b / "nodes.dat").write_text(
        "\n".join(
            [
                _nodes_line(0, 1.0, 2.0, "KT", 202.0),
                _nodes_line(1, 0.0, 0.0, "CR", 200.0),
                _nodes_line(2, 0.5, 1.0, "1PO", 201.0),
            ]
        )
        + "\n"
    )
    return root


def test_cold_layout_reads_nine_classes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = _cold_tree(tmp_path / "Saarbrucken")
    a = read_cold(root / "seq1_cloudy1", classes="nine")
    assert detect_format(root / "seq1_cloudy1") == "cold"
    assert a.run_names == ("seq1_cloudy1",)
    assert a.label_names.tolist() == ["corridor", "", "two_person_office", "printer_area", ""]
    assert a.meta["label_codes"] == {"CR": 1, "DW": 1, "2PO": 1, "PT": 1, "UN": 1}
    nodes = read_cold_nodes(root / "seq4_night2" / "nodes.dat")
    assert nodes.times.tolist() == [200.0, 201.0, 202.0] and nodes.codes == ["CR", "1PO", "KT"]
    assert nodes.xy[0].tolist() == [0.0, 0.0]
    infos = {i.sequence.name: i for i in describe_cold_folder(root)}
    assert set(infos) == {"seq1_cloudy1", "seq4_night2"}
    assert infos["seq1_cloudy1"].classes == {
        "corridor": 1, "two_person_office": 1, "printer_area": 1,
    }  # fmt: skip
    assert infos["seq1_cloudy1"].unlabeled == 2 and infos["seq4_night2"].bag is not None
    assert main(["info", str(root)]) == 0
    got = capsys.readouterr().out
    assert "COLD sequences: 2" in got
    assert "seq1_cloudy1: cloudy, standard portion A, data.bag, 5 labels (labels.dat)" in got
    assert "seq4_night2: night, extended portion B" in got
    assert "corridor 1, one_person_office 1, kitchen 1" in got
    # one sequence folder with its bag is still read as scans
    assert main(["info", str(root / "seq1_cloudy1")]) == 0
    got = capsys.readouterr().out
    assert "scans:      5" in got
    assert "sequence:   seq1_cloudy1 (cloudy, standard, portion A)" in got


@pytest.mark.shared
def test_real_saarbruecken_annotations(datasets_raw: Path) -> None:
    """The 32 real sequences: names, conditions (no Sunny in portion A), node counts of
    SOURCE.md, nodes in time order, and every polygon code of labels.json mapped."""
    from placelab.io import read_label_polygons

    topo = datasets_raw / "cold-graphspn-annotations/cold-topomaps/Saarbrucken"
    infos = describe_cold_folder(topo, classes="fine")
    assert len(infos) == 32
    conds = {(i.sequence.portion, i.sequence.path): set() for i in infos}
    for i in infos:
        conds[(i.sequence.portion, i.sequence.path)].add(i.sequence.condition)
    assert conds[("A", "standard")] == conds[("A", "extended")] == {"cloudy", "night"}
    assert conds[("B", "standard")] == conds[("B", "extended")] == {"cloudy", "night", "sunny"}
    codes: dict[str, int] = {}
    for i in infos:
        for c, n in i.codes.items():
            codes[c] = codes.get(c, 0) + n
    assert sum(codes.values()) == 3104
    assert (codes["CR"], codes["TR"], codes["PA"], codes["PT"], codes["DW"]) == (
        1307,
        417,
        26,
        83,
        89,
    )
    nodes = read_cold_nodes(topo / "seq2_cloudy1" / "nodes.dat")
    assert np.all(np.diff(nodes.times) >= 0) and len(nodes.ids) == 222
    gt = datasets_raw / "cold-graphspn-annotations/cold-groundtruth/Saarbrucken/groundtruth"
    for fam in ("seq1", "seq2", "seq3", "seq4"):
        labs = {lab for lab, _ in read_label_polygons(gt / fam / "labels.json")}
        assert labs <= set(COLD_NINE) and "CR" in labs
