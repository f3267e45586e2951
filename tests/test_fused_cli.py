"""The fused model through the real entry point: ``placelab train SIM --map MAP.yaml
--map-labels LABELS.png --values ...``, ``placelab classify LOG --model FUSED.skops`` and
``placelab score``, on a small simulated map (two floors of rooms off a corridor)."""

from __future__ import annotations

import io
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import placelab
from placelab.cli.app import main
from placelab.io import read_label_map, read_occupancy_map, read_scans, write_scanset
from placelab.mapping import FusedModel, MappingError, is_fused_model, train_fused
from placelab.scan import ScanSet

VALUES = "77=room,115=corridor,179=doorway"
#: A pillar (occupied, unlabelled) whose centre lies 0.5 m from every labelled cell.
PILLAR = (slice(55, 65), slice(100, 110))


def _write_map(d: Path) -> tuple[Path, Path]:
    """A 16 x 8 m map at 0.1 m: four rooms above a corridor, a door into each, a pillar in
    the corridor; map.yaml + map.png + labels.png (ipa values)."""
    h, w = 80, 160
    occ = np.full((h, w), 255, np.uint8)
    occ[[0, -1], :] = 0
    occ[:, [0, -1]] = 0
    occ[40, :] = 0  # image row 40: rooms above (rows < 40), the corridor below
    occ[:40, [40, 80, 120]] = 0
    lab = np.full((h, w), 77, np.uint8)
    lab[41:, :] = 115
    for x in (15, 55, 95, 135):
        occ[40, x : x + 9] = 255
        lab[36:45, x : x + 9] = 179
    occ[PILLAR] = 0
    lab[occ == 0] = 0
    d.mkdir(parents=True, exist_ok=True)
    Image.fromarray(occ).save(d / "map.png")
    Image.fromarray(lab).save(d / "labels.png")
    yml = d / "map.yaml"
    yml.write_text(
        "image: map.png\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return yml, d / "labels.png"


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The map, scans simulated in it for training (sim/) and a log of another seed."""
    d = tmp_path_factory.mktemp("fused")
    yml, labels = _write_map(d / "map")
    common = ["simulate", "--map", str(yml), "--labels", str(labels), "--values", VALUES]
    assert main([*common, "--scale", "0.3", "-o", str(d / "sim")]) == 0
    assert main([*common, "--scale", "0.2", "--runs", "1", "--seed", "7", "-o",
                 str(d / "log")]) == 0  # fmt: skip
    return {"dir": d, "map": yml, "labels": labels, "sim": d / "sim",
            "log": d / "log" / "map.npz"}  # fmt: skip


def _train(world: dict[str, Path], out: Path, *extra: str) -> int:
    return main([
        "train", str(world["sim"]), "--map", str(world["map"]), "--map-labels",
        str(world["labels"]), "--values", VALUES, "-o", str(out), "--no-validate", *extra,
    ])  # fmt: skip


@pytest.fixture(scope="module")
def fused(world: dict[str, Path]) -> tuple[Path, str]:
    """A fused model trained with no relabelled region (the lookup is exact on the training
    scans, so it earns all the weight), and what train printed."""
    from placelab.cli import _common

    path = world["dir"] / "fused.skops"
    buf = io.StringIO()
    # a module fixture runs before the per-test reset of the CLI's console (conftest): point
    # it at the current stdout here, or it prints to the stream of an earlier test
    kept, _common.out._file = _common.out._file, None
    try:
        with redirect_stdout(buf):
            assert _train(world, path, "--region-error", "0") == 0
    finally:
        _common.out._file = kept
    return path, buf.getvalue()


def _log(world: dict[str, Path]) -> ScanSet:
    return read_scans(world["log"])


def _with_poses(scans: ScanSet, poses: np.ndarray | None, path: Path) -> Path:
    """``scans`` with other poses (None: without), written as a scan set."""
    s = ScanSet(
        scans.ranges, scans.layout, range_min=scans.range_min, range_max=scans.range_max,
        timestamps=scans.timestamps, poses=poses, labels=list(scans.label_names),
        class_names=list(scans.class_names), runs=list(scans.runs),
    )  # fmt: skip
    return write_scanset(s, path)


def test_train_classify_score_follow_the_lookup(
    world: dict[str, Path],
    fused: tuple[Path, str],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    model, text = fused
    assert "fused model on" in text and "map 1.00" in text
    assert is_fused_model(model)
    pred = tmp_path / "pred.csv"
    assert main(["classify", str(world["log"]), "--model", str(model), "-o", str(pred)]) == 0
    text = capsys.readouterr().out
    n = len(_log(world))
    assert f"map lookup: {n} of {n} scans on a labelled cell" in text
    import csv

    with pred.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == n and {"p_corridor", "p_room", "p_doorway"} <= set(rows[0])
    agree = np.mean([r["label"] == r["true_label"] for r in rows])
    # the exact lookup with all the weight: the simulated log's own labels, up to the scans
    # within 0.3 m of a region border (the lookup takes the nearest labelled cell)
    assert agree > 0.9
    assert main(["score", str(pred), "--json"]) == 0
    assert '"f_bar"' in capsys.readouterr().out


def test_saved_fused_model_gives_identical_posteriors(
    world: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    occ = read_occupancy_map(world["map"])
    vals = {77: "room", 115: "corridor", 179: "doorway"}
    lab = read_label_map(world["labels"], vals, like=occ, unknown="unlabeled")
    sim = read_scans(world["sim"] / "map.npz")
    fitted = train_fused(sim, lab, region_error=0.3, random_state=0)
    assert 0.0 < fitted.classifier.weights_.lookup < 1.0 + 1e-12
    path = fitted.save(tmp_path / "f.skops")
    back = FusedModel.load(path)
    log = _log(world)
    p0, p1 = fitted.predict_proba(log), back.predict_proba(log)
    assert np.array_equal(p0, p1)
    assert np.array_equal(back.label_map.codes, lab.codes)
    assert back.classifier.weights_ == fitted.classifier.weights_
    assert np.array_equal(
        fitted.predict_proba(log, smooth=True), back.predict_proba(log, smooth=True)
    )
    # the CLI's CSV carries the same posteriors
    pred = tmp_path / "pred.csv"
    assert main(["classify", str(world["log"]), "-m", str(path), "-o", str(pred)]) == 0
    import csv

    with pred.open() as fh:
        rows = list(csv.DictReader(fh))
    cols = [f"p_{c}" for c in back.classes_.tolist()]
    got = np.array([[float(r[c]) for c in cols] for r in rows])
    assert np.allclose(got, p1, atol=1e-6)


def test_a_plain_model_file_is_not_fused(tmp_path: Path) -> None:
    (tmp_path / "x.skops").write_bytes(b"not a zip")
    assert not is_fused_model(tmp_path / "x.skops")
    assert not is_fused_model(tmp_path / "missing.skops")
    ready = Path(placelab.__file__).parent / "ready_models" / "front-180.skops"
    assert ready.is_file() and not is_fused_model(ready)
    with pytest.raises(MappingError, match="not a fused placelab model"):
        FusedModel.load(ready)


def test_a_fused_file_with_an_untrusted_type_is_refused(tmp_path: Path) -> None:
    """Nothing of a type outside the trusted list is ever built from a file."""
    import skops.io as sio

    from placelab.mapping import FusedWeights

    path = tmp_path / "bad.skops"
    sio.dump({"format": "placelab-fused-model", "format_version": 1,
              "model": FusedWeights({"map": 1.0})}, path)  # fmt: skip
    assert is_fused_model(path)
    with pytest.raises(MappingError, match=r"refusing to load types.*FusedWeights"):
        FusedModel.load(path)


def test_unknown_lookups_are_counted(
    world: dict[str, Path],
    fused: tuple[Path, str],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    model, _ = fused
    log = _log(world)
    assert log.poses is not None
    poses = log.poses.copy()
    poses[0, :2] = (10.5, 2.0)  # the pillar's centre (map y = (80 - 60) * 0.1 = 2 m)
    poses[1, :2] = np.nan  # a scan without a pose
    path = _with_poses(log, poses, tmp_path / "odd.npz")
    capsys.readouterr()
    pred = tmp_path / "pred.csv"
    assert main(["classify", str(path), "-m", str(model), "-o", str(pred)]) == 0
    text = " ".join(capsys.readouterr().out.split())
    n = len(log)
    assert f"map lookup: {n - 2} of {n} scans on a labelled cell; unknown 1" in text
    assert "no pose 1" in text


def test_no_poses_and_poses_off_the_map_are_refused(
    world: dict[str, Path],
    fused: tuple[Path, str],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    model, _ = fused
    log = _log(world)
    assert log.poses is not None
    bare = _with_poses(log, None, tmp_path / "bare.npz")
    capsys.readouterr()
    assert main(["classify", str(bare), "-m", str(model), "-o", str(tmp_path / "p.csv")]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "bare.npz" in err and "no poses" in err
    moved = log.poses.copy()
    moved[:5, 0] += 100.0
    off = _with_poses(log, moved, tmp_path / "off.npz")
    assert main(["classify", str(off), "-m", str(model), "-o", str(tmp_path / "p.csv")]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "off.npz" in err and "5 of" in err and "outside the fused model's map" in err
    assert not (tmp_path / "p.csv").exists()


@pytest.mark.parametrize(
    ("args", "msg"),
    [
        (["--map-labels", "x.png"], "belong to --map"),
        (["--region-error", "0.2"], "belong to --map"),
        (["--map", "m.yaml", "--real-labels", "few.csv"], "need --real LOG"),
        (["--map", "m.yaml"], "--map-labels"),
        (["--map", "m.yaml", "--map-labels", "l.png", "--values", VALUES, "--model", "dbmm"],
         "dbmm-learned plus the map lookup"),
        (["--map", "m.yaml", "--map-labels", "l.png", "--values", VALUES, "--train-caps",
          "3,5"], "every row at --range-cap"),
    ],
)  # fmt: skip
def test_train_map_option_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], msg: str
) -> None:
    assert main(["train", str(tmp_path), "-o", str(tmp_path / "m.skops"), *args]) == 2
    assert msg in " ".join(capsys.readouterr().err.replace("│", " ").split())


def test_classify_fused_refuses_what_it_does_not_support(
    world: dict[str, Path],
    fused: tuple[Path, str],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    model, _ = fused
    for extra in (["--adapt"], ["--align", "standardise"], ["--classes", "room,corridor"]):
        args = ["classify", str(world["log"]), "-m", str(model), "-o", str(tmp_path / "p.csv")]
        assert main([*args, *extra]) == 2
        assert "fused model" in " ".join(capsys.readouterr().err.replace("│", " ").split())


def test_classify_fused_smooths_and_plots(
    world: dict[str, Path],
    fused: tuple[Path, str],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    model, _ = fused
    back = FusedModel.load(model)
    log = _log(world)
    pred, png = tmp_path / "pred.csv", tmp_path / "map.png"
    args = ["classify", str(world["log"]), "-m", str(model), "-o", str(pred)]
    assert main([*args, "--smooth", "--plot", str(png)]) == 0
    assert png.stat().st_size > 0 and f"map: {png}" in capsys.readouterr().out
    import csv

    with pred.open() as fh:
        rows = list(csv.DictReader(fh))
    got = np.array([[float(r[f"p_{c}"]) for c in back.classes_.tolist()] for r in rows])
    assert np.allclose(got, back.predict_proba(log, smooth=True), atol=1e-6)
    assert not np.allclose(got, back.predict_proba(log), atol=1e-6)


def test_info_describes_and_map_refuses_a_fused_model(
    world: dict[str, Path],
    fused: tuple[Path, str],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    model, _ = fused
    assert main(["info", str(model)]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "fused: dbmm-learned + the map lookup" in text and "map 1.00" in text
    assert "160 x 80 cells of 0.1 m" in text and "labels.png (sha256" in text
    assert main(["map", str(world["log"]), "-m", str(model), "-o", str(tmp_path / "m")]) == 2
    assert "only placelab classify applies it" in " ".join(
        capsys.readouterr().err.replace("│", " ").split()
    )


def test_classify_fused_lag_and_another_layout(
    world: dict[str, Path],
    fused: tuple[Path, str],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    from placelab.scan import BeamLayout

    model, _ = fused
    args = ["-m", str(model), "-o", str(tmp_path / "p.csv")]
    assert main(["classify", str(world["log"]), *args, "--lag", "2"]) == 0
    capsys.readouterr()
    narrow = write_scanset(_log(world).resample(BeamLayout.from_fov(180.0, 181)),
                           tmp_path / "narrow.npz")  # fmt: skip
    assert main(["classify", str(narrow), *args]) == 2
    assert "--resample" in " ".join(capsys.readouterr().err.replace("│", " ").split())
    assert main(["classify", str(narrow), *args, "--resample"]) == 0
