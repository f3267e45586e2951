"""What a new user is told (issue 22, items 3-5), through the CLI: the path ``info`` suggests,
the classes a model has or will have and how to choose them, a note when the metres between
scans are guessed from time, and a flag on timestamps that are no clock."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from placelab.cli.app import main
from placelab.io import write_scanset
from placelab.scan import ScanSet


@pytest.fixture(autouse=True)
def _consoles_follow_capsys(monkeypatch: pytest.MonkeyPatch) -> None:
    """The CLI consoles write to the current (captured) sys.stdout/stderr."""
    from placelab.cli import _common

    monkeypatch.setattr(_common.out, "_file", None)
    monkeypatch.setattr(_common.err, "_file", None)


def _flat(text: str) -> str:
    return " ".join(text.split())


def _log(path: Path, times: list[float]) -> Path:
    line = "FLASER 180 " + " ".join(["2.5"] * 180) + " {x} 2 0.1 1 2 0.1 {t} host {t}\n"
    path.write_text("".join(line.format(x=0.1 * k, t=t) for k, t in enumerate(times)))
    return path


def test_info_suggests_the_default_suite_and_its_classes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["info", str(_log(tmp_path / "run.log", [0.0, 0.2, 0.4]))]) == 0
    out = _flat(capsys.readouterr().out)
    assert "simulate: placelab simulate --sensor intel -o sim/ (the intel preset; the default " \
        "suite of nine buildings" in out  # fmt: skip
    assert "--building" not in out  # the one-small-building path scores far lower
    assert "then placelab train sim/ -o model.skops" in out
    assert "a model of the default suite has corridor, doorway, hall and room" in out
    assert "--classes corridor,doorway,room, or --map-class hall=room" in out
    assert "clock:" not in out


@pytest.mark.parametrize(
    ("times", "flag"),
    [
        ([5.0] * 6, "clock: all 6 timestamps are 5 s: the log has no usable clock"),
        ([0, 0, 0, 1, 1, 1, 2, 2], "clock: timestamps quantised: 5 of 7 consecutive scans share"),
        ([0.0, 0.2, 0.1, 0.3], "clock: timestamps go back 1 time(s)"),
    ],
)
def test_info_flags_timestamps_that_are_no_clock(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], times: list[float], flag: str
) -> None:
    assert main(["info", str(_log(tmp_path / "run.log", times))]) == 0
    assert flag in _flat(capsys.readouterr().out)


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, ScanSet]:
    from placelab.sim import simulate_building

    d = tmp_path_factory.mktemp("notes")
    s = simulate_building("compact", seed=7, n_runs=2, scale=0.05, name="c")
    folder = d / "sim"
    folder.mkdir()
    write_scanset(s.by_run(s.run_names[0]), folder / "train.npz")
    model = d / "hmm.skops"
    assert main(["train", str(folder), "--model", "hmm", "--param", "cv=3", "--no-validate",
                 "-o", str(model)]) == 0  # fmt: skip
    return model, folder, s.by_run(s.run_names[1])


def test_train_and_info_say_which_classes_and_how_to_choose(
    trained: tuple[Path, Path, ScanSet], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    model, folder, test = trained
    names = ", ".join(test.class_names)
    capsys.readouterr()
    assert main(["info", str(model)]) == 0
    out = _flat(capsys.readouterr().out)
    assert "(it answers only these; choose the classes a model will have with train " \
        "--classes A,B,... (keep those; simulate takes it too) or --map-class OLD=NEW" in out
    assert main(["info", str(folder)]) == 0
    out = _flat(capsys.readouterr().out)
    assert "a model trained on these has the classes" in out and "--map-class OLD=NEW" in out
    again = tmp_path / "again.skops"
    assert main(["train", str(folder), "--model", "svm-b", "--no-validate", "--map-class",
                 "doorway=room", "-o", str(again)]) == 0  # fmt: skip
    err = _flat(capsys.readouterr().err)
    assert "classes: the model will have" in err and "doorway" not in err.split("will have")[1][:40]
    assert names  # the simulated building has classes at all


def test_classify_without_poses_notes_where_the_metres_come_from(
    trained: tuple[Path, Path, ScanSet], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    model, _, test = trained
    bare = ScanSet(
        np.asarray(test.ranges), test.layout, range_min=test.range_min,
        range_max=test.range_max, timestamps=test.timestamps,
    )  # fmt: skip
    write_scanset(bare, tmp_path / "bare.npz")
    write_scanset(test, tmp_path / "posed.npz")
    capsys.readouterr()
    out = tmp_path / "p.csv"
    assert main(["classify", str(tmp_path / "bare.npz"), "-m", str(model), "-o", str(out)]) == 0
    err = _flat(capsys.readouterr().err)
    assert err.count("the input has no poses") == 1  # once, not per run or scan
    assert "the seconds between scans x the training runs' mean speed (" in err
    assert "its labels can differ from those of the same run with poses" in err
    assert main(["classify", str(tmp_path / "posed.npz"), "-m", str(model), "-o", str(out)]) == 0
    assert "no poses" not in capsys.readouterr().err


def test_classify_plot_of_a_long_thin_building_fills_the_figure(
    trained: tuple[Path, Path, ScanSet], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """A 60 m x 3 m drive with a few beams far out (a door to the outside): the panels are
    stacked, sized to the map, and show the building, not the stray end points."""
    from placelab.evaluation.plots import read_figure_record

    model, _, test = trained
    m = len(test)
    poses = np.c_[np.linspace(0.0, 60.0, m), 1.5 + 0.3 * np.sin(np.arange(m) / 9.0), np.zeros(m)]
    ranges = np.minimum(np.asarray(test.ranges), 1.5)  # walls close on both sides
    ranges[::40, ranges.shape[1] // 2] = 25.0  # a few beams far out through a door
    thin = ScanSet(
        ranges, test.layout, range_min=test.range_min, range_max=test.range_max,
        timestamps=test.timestamps, poses=poses, labels=test.label_names,
        class_names=test.class_names, runs=test.runs,
    )  # fmt: skip
    write_scanset(thin, tmp_path / "thin.npz")
    png = tmp_path / "map.png"
    args = ["classify", str(tmp_path / "thin.npz"), "-m", str(model), "-o", str(tmp_path / "p.csv")]
    assert main([*args, "--plot", str(png)]) == 0
    rec = read_figure_record(png)
    truth, pred = rec["panels"]
    assert truth["title"] == "ground truth" and pred["title"].startswith("predicted")
    for panel in (truth, pred):
        (x0, x1), (y0, y1) = panel["xlim"], panel["ylim"]
        assert -4.0 < x0 < -1.0 and 61.0 < x1 < 64.0  # the drive and its walls, padded
        assert y0 > -3.5 and y1 < 6.5  # not the 25 m beams
    fw, fh = rec["size"]
    drawn = sum(p["box"][0] * p["box"][1] for p in rec["panels"]) / (fw * fh * rec["dpi"] ** 2)
    assert drawn > 0.35  # the maps fill the figure (side by side they filled under 0.15)
    assert truth["box"][0] > 0.8 * fw * rec["dpi"]  # stacked: each map as wide as the figure
