"""``placelab simulate``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from placelab.cli.app import main
from placelab.io import read_scanset, write_scanset
from placelab.scan import BeamLayout, ScanSet
from placelab.sim import MAP_TOURS


@pytest.fixture(autouse=True)
def _consoles_follow_capsys(monkeypatch: pytest.MonkeyPatch) -> None:
    """The CLI consoles write to the current (captured) sys.stdout/stderr, even when an
    earlier test left a file bound to them (rich keeps ``_file`` once it is set)."""
    from placelab.cli import _common

    monkeypatch.setattr(_common.out, "_file", None)
    monkeypatch.setattr(_common.err, "_file", None)


def test_single_building_with_plot_and_layout(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    code = main(
        [
            "simulate", "--building", "fr52", "--seed", "2", "--runs", "3", "--laser",
            "freiburg-front", "--max-range", "40", "--noise", "0.02", "--plot", "-o", str(tmp_path),
        ]
    )  # fmt: skip
    assert code == 0
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["compact-2.npz", "compact-2.png"]
    s = read_scanset(tmp_path / "compact-2.npz")
    assert s.run_names == ("compact-2/run-0", "compact-2/run-1", "compact-2/run-2")
    assert s.layout.n_beams == 360 and math.degrees(s.layout.angle_min) == pytest.approx(-90)
    assert s.range_max == 40.0 and s.meta["laser"]["noise_std"] == 0.02
    out = capsys.readouterr().out
    assert "compact-2: scans per class and run" in out and "run-2" in out
    doorway_row = next(line for line in out.splitlines() if "doorway" in line)
    counts = [int(v) for v in doorway_row.replace("│", " ").split()[1:]]
    assert counts == [int((run.label_names == "doorway").sum()) for _, run in s.iter_runs()]
    with Image.open(tmp_path / "compact-2.png") as im:
        assert im.size[0] > 500


def test_fov_shorthand_and_explicit_layout(tmp_path: Path) -> None:
    assert main(["simulate", "--building", "long", "--fov", "180", "--beams", "90",
                 "-o", str(tmp_path / "a")]) == 0  # fmt: skip
    s = read_scanset(tmp_path / "a" / "long-0.npz")
    assert s.layout.n_beams == 90
    assert math.degrees(s.layout.angle_min) == pytest.approx(-90)
    assert math.degrees(s.layout.angle_max) == pytest.approx(88.0)
    assert main(["simulate", "--building", "compact", "--angle-min", "-45", "--increment", "0.25",
                 "--beams", "360", "-o", str(tmp_path / "b")]) == 0  # fmt: skip
    s = read_scanset(tmp_path / "b" / "compact-0.npz")
    assert np.allclose(np.degrees(s.layout.angles[[0, -1]]), [-45.0, 44.75])


@pytest.mark.slow
def test_default_suite(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["simulate", "-o", str(tmp_path)]) == 0
    # three floor plans of each style by default (--plans 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        f"synth-{b}{k}.npz" for b in ("fr52", "fr79", "fr101") for k in ("", "-2", "-3")
    )
    assert "synth-fr101: scans per class and run" in capsys.readouterr().out


def test_map_with_inline_values(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    occ = np.full((40, 60), 255, dtype=np.uint8)
    occ[[0, -1], :] = 0
    occ[:, [0, -1]] = 0
    occ[20, :] = 0
    occ[20, 25:35] = 255
    lab = np.where(occ == 0, 0, 77).astype(np.uint8)
    lab[21:-1, 1:-1] = 115
    lab[15:26, 25:35] = 179
    lab[occ == 0] = 0
    Image.fromarray(occ).save(tmp_path / "occ.png")
    Image.fromarray(lab).save(tmp_path / "lab.png")
    args = ["simulate", "--map", str(tmp_path / "occ.png"), "--labels", str(tmp_path / "lab.png"),
            "--resolution", "0.1", "-o", str(tmp_path / "out")]  # fmt: skip
    assert main([*args, "--values", "77=room,115=corridor,179=doorway"]) == 0
    s = read_scanset(tmp_path / "out" / "occ.npz")
    assert set(s.class_names) == {"room", "corridor", "doorway"}
    assert s.meta["scale"] == MAP_TOURS  # a map's own default run length
    (tmp_path / "v.yaml").write_text("77: room\n115: corridor\n")
    assert main([*args, "--values", str(tmp_path / "v.yaml")]) == 2
    err = capsys.readouterr().err
    assert "lab.png" in err and "179" in err


def test_a_slam_map_is_simulated_without_clutter_unless_bare(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    # a map speckled with small obstacles (chair legs, broken walls: what a real robot's laser
    # maps) holds its furniture; trinary, as map_saver and mapbuild write it
    occ = np.full((40, 60), 254, dtype=np.uint8)
    occ[:4] = 205
    occ[[4, -1], :] = 0
    occ[4:, [0, -1]] = 0
    occ[10:31:5, 10:51:10] = 0  # 25 one-cell specks on about 19 m^2 of free floor
    Image.fromarray(occ).save(tmp_path / "m.png")
    (tmp_path / "m.yaml").write_text(
        "image: m.png\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    Image.fromarray(np.where(occ == 254, 77, 0).astype(np.uint8)).save(tmp_path / "lab.png")
    args = ["simulate", "--map", str(tmp_path / "m.yaml"), "--labels", str(tmp_path / "lab.png"),
            "--values", "77=room", "--scale", "1"]  # fmt: skip
    assert main([*args, "-o", str(tmp_path / "a")]) == 0
    err = " ".join(capsys.readouterr().err.split())
    assert "specks (occupied pieces under 0.5 m^2) per 100 m^2" in err
    assert "no clutter is simulated" in err
    a = read_scanset(tmp_path / "a" / "m.npz")
    assert a.meta["furnished"] is True and a.meta["realism"]["clutter"] is False
    assert main([*args, "--bare", "-o", str(tmp_path / "b")]) == 0
    assert "no clutter" not in capsys.readouterr().err
    b = read_scanset(tmp_path / "b" / "m.npz")
    assert b.meta["furnished"] is False and b.meta["realism"]["clutter"] is True
    # the same map cleaned of its specks keeps its unknown cells: taken as a plan, and said so
    occ[10:31:5, 10:51:10] = 254
    Image.fromarray(occ).save(tmp_path / "m.png")
    assert main([*args, "-o", str(tmp_path / "c")]) == 0
    err = " ".join(capsys.readouterr().err.split())
    assert "0 specks" in err and "taken as a plan without furniture" in err and "--furnished" in err
    assert read_scanset(tmp_path / "c" / "m.npz").meta["realism"]["clutter"] is True


def _corridor_and_two_rooms(d: Path) -> list[str]:
    """A 16 x 8 m map (0.1 m cells, written as map_server files): a corridor along the bottom,
    rooms west and east above it; the ``simulate`` arguments for it."""
    occ = np.full((80, 160), 254, dtype=np.uint8)
    occ[[0, -1], :] = occ[:, [0, -1]] = 0
    occ[-31, :] = 0  # image row 0 is the map's top: the wall at y = 3 m
    occ[:-31, 80] = 0
    occ[-31, 35:45] = occ[-31, 115:125] = 254
    Image.fromarray(occ).save(d / "m.png")
    (d / "m.yaml").write_text(
        "image: m.png\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    lab = np.where(occ == 254, 77, 0).astype(np.uint8)
    lab[-30:][occ[-30:] == 254] = 115
    Image.fromarray(lab).save(d / "lab.png")
    return ["simulate", "--map", str(d / "m.yaml"), "--labels", str(d / "lab.png"),
            "--values", "77=room,115=corridor", "--scale", "2", "--runs", "1",
            "--bare"]  # fmt: skip


def _log_with_poses(path: Path, xy: np.ndarray | None) -> Path:
    n = 40 if xy is None else len(xy)
    poses = None if xy is None else np.column_stack([xy, np.zeros(len(xy))])
    write_scanset(ScanSet(np.ones((n, 4)), BeamLayout.from_fov(180.0, 4), range_max=5.0,
                          poses=poses), path)  # fmt: skip
    return path


def test_near_keeps_the_runs_near_the_log_and_refuses_one_in_another_frame(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    args = _corridor_and_two_rooms(tmp_path)
    # the robot drove the corridor's west half and into the west room only
    xy = np.vstack([np.column_stack([np.linspace(0.5, 7.5, 30), np.full(30, 1.5)]),
                    np.column_stack([np.full(20, 4.0), np.linspace(1.5, 6.5, 20)])])  # fmt: skip
    log = _log_with_poses(tmp_path / "run.npz", xy)
    assert main([*args, "-o", str(tmp_path / "any")]) == 0
    anywhere = read_scanset(tmp_path / "any" / "m.npz")
    assert anywhere.poses[:, 0].max() > 12.0 and "near_path" not in anywhere.meta
    capsys.readouterr()
    assert main([*args, "--near", str(log), "-o", str(tmp_path / "near")]) == 0
    err = " ".join(capsys.readouterr().err.split())
    assert "keep their waypoints within 1 m of its 50 poses" in err
    near = read_scanset(tmp_path / "near" / "m.npz")
    assert near.meta["near_path"] == str(log) and near.poses[:, 0].max() < 9.0
    # a scan without a pose is left out of the path, and counted
    holed = xy.copy()
    holed[3] = np.nan
    log2 = _log_with_poses(tmp_path / "holed.npz", holed)
    assert main([*args, "--near", str(log2), "-o", str(tmp_path / "holed")]) == 0
    err = " ".join(capsys.readouterr().err.split())
    assert "its 49 poses (1 scan(s) without a pose left out)" in err
    # --near-m widens it
    assert main([*args, "--near", str(log), "--near-m", "3", "-o", str(tmp_path / "w")]) == 0
    assert read_scanset(tmp_path / "w" / "m.npz").meta["near_m"] == 3.0
    # a log in another frame, and one without poses, are refused with the file named
    far = _log_with_poses(tmp_path / "far.npz", xy + 50.0)
    assert main([*args, "--near", str(far), "-o", str(tmp_path / "far")]) == 2
    assert "map's frame" in " ".join(capsys.readouterr().err.replace("│", " ").split())
    bare = _log_with_poses(tmp_path / "bare.npz", None)
    assert main([*args, "--near", str(bare), "-o", str(tmp_path / "bare")]) == 2
    err = " ".join(capsys.readouterr().err.replace("│", " ").split())
    assert "bare.npz" in err and "has no poses" in err


@pytest.mark.parametrize(
    ("args", "msg"),
    [
        (["--building", "castle"], "unknown building style"),
        (["--suite", "x"], "unknown suite"),
        (["--laser", "nope"], "'nope' is not one of 'default'"),
        (["--suite", "fr-synthetic", "--building", "compact"], "one of --suite"),
        (["--map", "m.yaml"], "--map needs --labels"),
        (["--fov", "180", "--increment", "1"], "--fov cannot"),
        (["--building", "compact", "--beams", "800"], "cover more than 360"),
        (["--size", "2"], "--size 2 goes with --building"),
        (["--building", "compact", "--bare"], "--bare goes with --map"),
        (["--near", "x.log"], "--near goes with --map"),
        (["--building", "compact", "--near-m", "0"], "expected metres > 0"),
    ],
)
def test_bad_options(
    tmp_path: Path, capsys: pytest.CaptureFixture, args: list[str], msg: str
) -> None:
    assert main(["simulate", *args, "-o", str(tmp_path)]) == 2
    # usage errors come in a box whose lines wrap
    assert msg in " ".join(capsys.readouterr().err.replace("│", " ").split())


def test_map_with_polygons_and_origin(tmp_path: Path) -> None:
    occ = np.full((40, 60), 255, dtype=np.uint8)
    occ[[0, -1], :] = 0
    occ[:, [0, -1]] = 0
    Image.fromarray(occ).save(tmp_path / "occ.png")
    # origin (10, 20): the map covers x 10..16, y 20..24 m
    (tmp_path / "poly.json").write_text(
        '{"regions": [{"label": "A", "polygon": [[10, 20], [13, 20], [13, 24], [10, 24]]},'
        ' {"label": "B", "polygon": [[13, 20], [16, 20], [16, 24], [13, 24]]}]}'
    )
    args = ["simulate", "--map", str(tmp_path / "occ.png"), "--resolution", "0.1", "--origin",
            "10,20", "--labels", str(tmp_path / "poly.json"), "--values", "A=room,B=hall",
            "-o", str(tmp_path / "out")]  # fmt: skip
    assert main(args) == 0
    s = read_scanset(tmp_path / "out" / "occ.npz")
    assert set(s.class_names) == {"room", "hall"}
    assert (s.poses[:, 0] > 10).all() and (s.poses[:, 1] > 20).all()
    assert (s.label_names[s.poses[:, 0] < 12.9] == "room").all()


def test_simulate_maps_and_chooses_classes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from placelab.io import read_scanset

    base = ["simulate", "--building", "compact", "--scale", "0.05", "--seed", "1"]
    assert main([*base, "-o", str(tmp_path / "a")]) == 0
    (a,) = [read_scanset(p) for p in (tmp_path / "a").glob("*.npz")]
    n_door = int((a.label_names == "doorway").sum())
    assert main([*base, "--map-class", "doorway=corridor", "--classes", "corridor",
                 "-o", str(tmp_path / "b")]) == 0  # fmt: skip
    (b,) = [read_scanset(p) for p in (tmp_path / "b").glob("*.npz")]
    assert b.class_names == ("corridor",)
    assert int((b.label_names == "corridor").sum()) == int(
        (a.label_names == "corridor").sum()
    ) + n_door
    n_room = int((a.label_names == "room").sum())
    assert f"{n_room} labelled scan(s) of other classes are unlabelled" in capsys.readouterr().err
    np.testing.assert_array_equal(a.ranges, b.ranges)  # the same scans, none dropped


def test_simulate_laser_is_a_deprecated_alias_of_sensor(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from placelab.io import read_scanset

    base = ["simulate", "--building", "compact", "--scale", "0.03"]
    assert main([*base, "--laser", "intel", "-o", str(tmp_path / "a")]) == 0
    assert "simulate --laser is now --sensor" in capsys.readouterr().err
    assert main([*base, "--sensor", "intel", "-o", str(tmp_path / "b")]) == 0
    (a,) = [read_scanset(p) for p in (tmp_path / "a").glob("*.npz")]
    (b,) = [read_scanset(p) for p in (tmp_path / "b").glob("*.npz")]
    assert a.layout == b.layout and a.layout.n_beams == 180
    np.testing.assert_array_equal(a.ranges, b.ranges)
    assert main(["simulate", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for name in ("default", "freiburg-front", "intel", "sick-180", "full-720"):
        assert f"{name}:" in text
    assert "intel-corrected.log.gz" in text and "--laser" not in text.split("Presets")[0]


def test_plans_default_to_three_for_a_suite_and_are_refused_for_one_building(
    tmp_path: Path,
) -> None:
    out = tmp_path / "s"
    assert main(["simulate", "--scale", "0.05", "--sensor", "intel", "-o", str(out)]) == 0
    assert len(list(out.glob("*.npz"))) == 9
    one = tmp_path / "one"
    assert main(["simulate", "--plans", "1", "--scale", "0.05", "--sensor", "intel",
                 "-o", str(one)]) == 0  # fmt: skip
    assert sorted(p.name for p in one.glob("*.npz")) == [
        "synth-fr101.npz", "synth-fr52.npz", "synth-fr79.npz",
    ]  # fmt: skip
    assert main(["simulate", "--building", "compact", "--plans", "2", "-o",
                 str(tmp_path / "b")]) == 2  # fmt: skip
    assert main(["simulate", "--plans", "0", "-o", str(tmp_path / "z")]) == 2
