"""``placelab train`` and ``placelab classify`` on simulated scan-set files."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from placelab.cli.app import main
from placelab.io import read_scanset, write_scanset
from placelab.models import load_model
from test_cli_help import _consoles_follow_capsys  # noqa: F401  (autouse)


@pytest.fixture(scope="module")
def sim_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from placelab.sim import simulate_building

    d = tmp_path_factory.mktemp("sim")
    s = simulate_building("compact", seed=5, n_runs=2, scale=0.05, name="b1")
    write_scanset(s.by_run(s.run_names[0]), d / "b1-run0.npz")
    write_scanset(s.by_run(s.run_names[1]), d / "b1-run1.npz")
    return d


@pytest.fixture(scope="module")
def model_path(sim_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("model") / "m.skops"
    code = main([
        "train", str(sim_dir / "b1-run0.npz"), "--model", "dbmm", "--param", "cv=3",
        "--param", "time_slice=2", "-o", str(out),
    ])  # fmt: skip
    assert code == 0
    return out


def test_train_stores_what_classify_needs(model_path: Path, sim_dir: Path) -> None:
    model, meta = load_model(model_path)
    train = read_scanset(sim_dir / "b1-run0.npz")
    assert meta["layout"] == train.layout.to_dict()
    # the classes the model was fitted on, sorted: the columns of its probabilities
    assert meta["class_names"] == sorted(set(train.label_names.tolist()) - {""})
    assert meta["classifier_format"] == 2
    # the default range cap (the smallest sim-to-real gap on the real logs) is stored
    assert meta["feature_config"] == {
        "invalid_policy": "range_max", "range_cap": 5.0, "cues": False
    }
    assert meta["placelab_version"]
    assert meta["model"] == "dbmm" and meta["params"] == {"cv": 3, "time_slice": 2}
    assert model.time_slice == 2
    assert list(model.classes_) == meta["class_names"]  # fitted on names


def test_train_reads_a_simulate_folder(sim_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "svm.skops"
    assert main(["train", str(sim_dir), "--model", "svm-b", "-o", str(out)]) == 0
    _, meta = load_model(out)
    assert len(meta["inputs"]) == 2  # both .npz files of the folder


def test_classify_writes_one_row_per_scan(model_path: Path, sim_dir: Path, tmp_path: Path) -> None:
    test = read_scanset(sim_dir / "b1-run1.npz")
    pred = tmp_path / "pred.csv"
    png = tmp_path / "map.png"
    code = main([
        "classify", str(sim_dir / "b1-run1.npz"), "--model", str(model_path), "-o", str(pred),
        "--plot", str(png),
    ])  # fmt: skip
    assert code == 0
    with pred.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    names = list(test.class_names)
    names = sorted(names)
    assert list(rows[0]) == [
        "scan_index", "run", "timestamp", "x", "y", "theta", "true_label", "label",
        *[f"p_{c}" for c in names],
    ]  # fmt: skip
    assert [r["true_label"] for r in rows] == test.label_names.tolist()
    # scan_index is the record index in the input as written (what label CSVs index)
    assert [int(r["scan_index"]) for r in rows] == test.record_index.tolist()
    assert np.allclose([float(r["timestamp"]) for r in rows], test.timestamps, atol=1e-6)
    proba = np.array([[float(r[f"p_{c}"]) for c in names] for r in rows])
    assert np.allclose(proba.sum(axis=1), 1.0, atol=1e-4)
    labels = [r["label"] for r in rows]
    assert labels == [names[k] for k in proba.argmax(axis=1)]
    acc = np.mean(np.array(labels) == test.label_names)
    assert acc > 0.6  # a working model on the same building's other run
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_classify_refuses_another_beam_layout(model_path: Path, tmp_path: Path) -> None:
    from placelab.sim import simulate_building

    other = simulate_building("compact", seed=6, n_runs=1, scale=0.05, laser="intel")
    path = tmp_path / "intel-layout.npz"
    write_scanset(other, path)
    code = main(["classify", str(path), "--model", str(model_path), "-o", str(tmp_path / "p.csv")])
    assert code == 2
    assert not (tmp_path / "p.csv").exists()


def test_train_needs_labels(tmp_path: Path, sim_dir: Path) -> None:
    s = read_scanset(sim_dir / "b1-run0.npz")
    unl = s.with_labels(np.full(len(s), -1), class_names=s.class_names)
    write_scanset(unl, tmp_path / "unl.npz")
    assert main(["train", str(tmp_path / "unl.npz"), "-o", str(tmp_path / "m.skops")]) == 2


def test_train_reports_unlabelled_scans_it_leaves_out(
    tmp_path: Path, sim_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    s = read_scanset(sim_dir / "b1-run0.npz")
    codes = np.asarray(s.labels).copy()
    codes[:7] = -1
    write_scanset(s.with_labels(codes, class_names=s.class_names), tmp_path / "part.npz")
    out = tmp_path / "m.skops"
    assert main(["train", str(tmp_path / "part.npz"), "--model", "svm-b", "-o", str(out)]) == 0
    err = " ".join(capsys.readouterr().err.split())
    assert f"7 of {len(s)} input scans are unlabelled and left out of training" in err


def test_train_prints_and_stores_an_out_of_fold_score(
    sim_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from placelab.classifier import PlaceClassifier

    out = tmp_path / "v.skops"
    capsys.readouterr()
    assert main(["train", str(sim_dir), "--model", "svm-b", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "out-of-fold score (GroupKFold over runs, 2 folds (2 runs))" in text
    v = PlaceClassifier.load(out).metadata.validation
    assert v is not None and v.n == sum(len(read_scanset(p)) for p in sim_dir.glob("*.npz"))
    assert f"{v.f_bar:.1f}" in text.split("F-bar")[1].splitlines()[0]
    out2 = tmp_path / "nv.skops"
    assert main(["train", str(sim_dir), "--model", "svm-b", "--no-validate", "-o", str(out2)]) == 0
    assert "out-of-fold" not in capsys.readouterr().out
    assert PlaceClassifier.load(out2).metadata.validation is None


def test_train_chooses_and_merges_classes(
    sim_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from placelab.classifier import PlaceClassifier

    scans = [read_scanset(p) for p in sorted(sim_dir.glob("*.npz"))]
    n_door = sum(int((s.label_names == "doorway").sum()) for s in scans)
    n_room = sum(int((s.label_names == "room").sum()) for s in scans)
    assert n_door > 0
    out = tmp_path / "cr.skops"
    capsys.readouterr()
    assert main(["train", str(sim_dir), "-m", "svm-b", "--no-validate",
                 "--classes", "corridor,room", "-o", str(out)]) == 0  # fmt: skip
    assert f"{n_door} labelled scan(s) of other classes are unlabelled" in capsys.readouterr().err
    clf = PlaceClassifier.load(out)
    assert clf.classes_.tolist() == ["corridor", "room"]
    merged = tmp_path / "m.skops"
    assert main(["train", str(sim_dir), "-m", "svm-b", "--no-validate",
                 "--map-class", "doorway=room", "-o", str(merged)]) == 0  # fmt: skip
    clf = PlaceClassifier.load(merged)
    assert clf.classes_.tolist() == ["corridor", "room"]
    assert main(["train", str(sim_dir), "-m", "svm-b", "--classes", "hall,room",
                 "-o", str(tmp_path / "x.skops")]) == 2  # fmt: skip
    msg = " ".join(capsys.readouterr().err.replace("│", " ").split())
    assert "'hall' is not a class" not in msg  # the message names it once, without quotes
    assert "hall: not a class of the input" in msg and "doorway" in msg
    assert not (tmp_path / "x.skops").exists()
    # the merged model saw every room and doorway scan as room
    counts = PlaceClassifier.load(merged).metadata.class_counts
    assert sum(c.get("room", 0) for c in counts.values()) == n_room + n_door


def test_outputs_are_checked_before_the_work(
    sim_dir: Path, model_path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A missing parent folder is created; a folder or a path under a file fails at once,
    naming the path, before any fitting, classifying or simulating."""
    nested = tmp_path / "missing_dir" / "deeper" / "m.skops"
    args = ["train", str(sim_dir / "b1-run0.npz"), "-m", "svm-b", "--no-validate"]
    assert main([*args, "-o", str(nested)]) == 0 and nested.is_file()
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    for bad, what in ((tmp_path, "is a folder"), (a_file / "m.skops", "is a file")):
        capsys.readouterr()
        assert main([*args, "-o", str(bad)]) == 2
        err = " ".join(capsys.readouterr().err.replace("│", " ").split())
        assert what in err and "--out" in err and "fitting" not in err
    capsys.readouterr()
    png = a_file / "map.png"
    assert main(["classify", str(sim_dir / "b1-run1.npz"), "-m", str(model_path),
                 "-o", str(tmp_path / "p.csv"), "--plot", str(png)]) == 2  # fmt: skip
    assert "--plot" in capsys.readouterr().err and not (tmp_path / "p.csv").exists()
    assert main(["simulate", "--building", "compact", "-o", str(a_file)]) == 2
    err = " ".join(capsys.readouterr().err.replace("│", " ").split())
    assert "is a file; expected a folder" in err


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["map", "{sim}", "-m", "{missing}", "-o", "{under_file}"], "--out"),
        (["gap", "{missing}", "{missing}", "-o", "{under_file}"], "--out"),
        (["gap", "{missing}", "{missing}", "--plot", "{under_file}"], "--plot"),
        (["rgbd", "simulate", "-o", "{a_file}"], "--out"),
        (["rgbd", "features", "{missing}", "-o", "{under_file}"], "--out"),
        (["rgbd", "train", "{missing}", "-o", "{under_file}"], "--out"),
        (["rgbd", "classify", "{missing}", "-m", "{missing}", "-o", "{under_file}"], "--out"),
    ],
)
def test_every_writing_command_checks_its_output_first(
    argv: list[str], option: str, sim_dir: Path, tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The output is checked before anything is read: the inputs here do not even exist, and
    the error is about the output option."""
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    names = {"sim": str(sim_dir), "missing": str(tmp_path / "missing.npz"),
             "under_file": str(a_file / "out"), "a_file": str(a_file)}  # fmt: skip
    capsys.readouterr()
    assert main([a.format(**names) for a in argv]) == 2
    err = " ".join(capsys.readouterr().err.replace("│", " ").split())
    assert option in err and "missing.npz" not in err, err


def test_train_drops_a_member_by_param(sim_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "no-trees.skops"
    code = main([
        "train", str(sim_dir / "b1-run0.npz"), "--param", "gbt=drop", "--param", "cv=2",
        "--no-validate", "-o", str(out),
    ])  # fmt: skip
    assert code == 0
    model, meta = load_model(out)
    assert meta["model"] == "dbmm-learned" and meta["params"]["gbt"] == "drop"
    assert model.names_ == ["svm_b", "svm_p", "svm_bp"]


def test_train_with_the_trail_stores_it_and_classify_applies_it(
    sim_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "trail.skops"
    code = main([
        "train", str(sim_dir / "b1-run0.npz"), "--trail", "--param", "cv=2",
        "--param", "gbt__max_iter=10", "--no-validate", "-o", str(out),
    ])  # fmt: skip
    assert code == 0
    _, meta = load_model(out)
    assert meta["feature_config"]["trail"] is True
    pred = tmp_path / "pred.csv"
    assert main(["classify", str(sim_dir / "b1-run1.npz"), "-m", str(out), "-o", str(pred)]) == 0
    with pred.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(read_scanset(sim_dir / "b1-run1.npz"))
    # a preset without trees has no member to read it; the fused model neither
    capsys.readouterr()
    assert main(["train", str(sim_dir), "--trail", "--model", "svm-b", "-o", str(out)]) != 0
    assert "trail" in capsys.readouterr().err
