"""``placelab.evaluation.train_model`` and ``placelab.mapping.train_fused_model`` called as a
library (no CLI): the request in, the model written and the result record's fields out."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from placelab.classifier import PlaceClassifier, RealMix
from placelab.evaluation import RealLogOptions, TrainRequest, real_mix_note, train_model
from placelab.io import ClassChoice, InputError, write_scanset
from placelab.mapping import FusedModel, FusedTrainRequest, train_fused_model
from placelab.scan import ScanSet


@pytest.fixture(scope="module")
def sim(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, ScanSet]:
    """A folder of two simulated runs (two files) and their scans together."""
    from placelab.sim import simulate_building

    d = tmp_path_factory.mktemp("sim")
    s = simulate_building("compact", seed=5, n_runs=2, scale=0.05, name="b1")
    write_scanset(s.by_run(s.run_names[0]), d / "b1-run0.npz")
    write_scanset(s.by_run(s.run_names[1]), d / "b1-run1.npz")
    return d, s


def test_train_model_fits_saves_and_reports(sim: tuple[Path, ScanSet], tmp_path: Path) -> None:
    folder, scans = sim
    out = tmp_path / "m.skops"
    heard: list[str] = []
    res = train_model(
        TrainRequest(
            inputs=(folder,), output=out, model="svm-b", range_cap=8.0, relative_cap=None,
            train_caps=(), classes=ClassChoice(keep=("corridor", "room")), seed=3,
            validate=False,
        ),
        notify=heard.append,
    )  # fmt: skip
    assert res.output == out and out.is_file()
    n_door = int((scans.label_names == "doorway").sum())
    assert n_door > 0 and res.n_class_dropped == n_door
    assert res.real_mix is None and res.validation is None
    rep = res.report
    assert rep.n_scans == len(scans) and rep.n_unlabelled == n_door
    assert dict(rep.class_counts) == {
        c: int((scans.label_names == c).sum()) for c in ("corridor", "room")
    }
    assert res.classifier.classes_.tolist() == ["corridor", "room"]
    assert res.classifier.feature_config.range_cap == 8.0
    assert res.summary.startswith(f"{out}: svm-b on {rep.n_fitted} scans, 2 run(s)")
    # every note was heard as it happened, in order, and is in the result
    assert tuple(heard) == res.notes
    assert (
        res.notes[0] == f"--classes: {n_door} labelled scan(s) of other classes are unlabelled now"
    )
    assert res.notes[1].startswith(f"fitting svm-b on {len(scans)} scans")
    assert res.notes[-1] == rep.unlabelled_note and str(n_door) in rep.unlabelled_note
    # what was written is what was fitted
    saved = PlaceClassifier.load(out)
    assert saved.classes_.tolist() == ["corridor", "room"]
    assert len(saved.metadata.inputs) == 2


def test_train_model_validates_and_stores_the_score(
    sim: tuple[Path, ScanSet], tmp_path: Path
) -> None:
    folder, _ = sim
    res = train_model(
        TrainRequest(inputs=(folder,), output=tmp_path / "v.skops", model="svm-b", train_caps=())
    )
    assert res.validation is not None
    assert res.validation == PlaceClassifier.load(tmp_path / "v.skops").metadata.validation


def test_train_model_with_a_real_log(sim: tuple[Path, ScanSet], tmp_path: Path) -> None:
    from placelab.sim import simulate_building

    folder, _ = sim
    real = simulate_building("compact", seed=9, n_runs=1, scale=0.05, name="b2")
    write_scanset(real, tmp_path / "real.npz")
    few = tmp_path / "few.csv"
    names = np.asarray(real.label_names).astype(str)
    with few.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["scan_index", "label"])
        for i in range(0, 40):
            w.writerow([i, names[i]])
    res = train_model(
        TrainRequest(
            inputs=(folder,), output=tmp_path / "r.skops", model="svm-b", train_caps=(),
            validate=False,
            real=RealLogOptions(tmp_path / "real.npz", few, weight=0.5, balance="scan"),
        )
    )  # fmt: skip
    mix = res.real_mix
    assert isinstance(mix, RealMix)
    assert mix.n_real == len(real) and mix.n_real_labelled == 40
    assert mix.n_real_unlabelled == len(real) - 40 and mix.real_share == 0.5
    assert real_mix_note(tmp_path / "real.npz", mix) in res.notes
    assert str(tmp_path / "real.npz") in res.classifier.metadata.inputs


def test_train_model_names_the_option_of_an_unknown_class(
    sim: tuple[Path, ScanSet], tmp_path: Path
) -> None:
    folder, _ = sim
    with pytest.raises(InputError, match="hall: not a class of the input") as info:
        train_model(
            TrainRequest(
                inputs=(folder,), output=tmp_path / "x.skops", model="svm-b",
                classes=ClassChoice(keep=("hall", "room")),
            )
        )  # fmt: skip
    assert info.value.option == "--classes"
    assert not (tmp_path / "x.skops").exists()


def test_train_fused_model(tmp_path: Path) -> None:
    from placelab.cli.app import main
    from test_fused_cli import VALUES, _write_map

    yml, labels = _write_map(tmp_path / "map")
    sim = tmp_path / "sim"
    assert main(["simulate", "--map", str(yml), "--labels", str(labels), "--values", VALUES,
                 "--scale", "0.3", "-o", str(sim)]) == 0  # fmt: skip
    out = tmp_path / "fused.skops"
    res = train_fused_model(
        FusedTrainRequest(
            inputs=(sim,), output=out, map_path=yml, map_labels=labels,
            values={77: "room", 115: "corridor", 179: "doorway"}, region_error=0.0,
            validate=False, classes=ClassChoice(rename=(("doorway", "room"),)),
        )
    )  # fmt: skip
    assert res.output == out and out.is_file()
    assert isinstance(FusedModel.load(out), FusedModel)
    assert res.validation is None and res.n_class_dropped == 0
    rep = res.report
    assert set(rep.class_counts) == {"corridor", "room"} and rep.n_fitted > 0
    assert res.model.classifier.classifier_.classes_.tolist() == ["corridor", "room"]
    assert res.summary.startswith(f"{out}: fused model on {rep.n_fitted} scans")
    assert "relabelled at 0" in res.summary and "learned member weights" in res.summary
    assert res.notes[0].startswith("fitting the fused model (dbmm-learned + the lookup in")
