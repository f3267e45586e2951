"""Tampered model files are refused with one clear error naming the file, never a traceback
and never by running anything: metadata of the wrong type, class lists that disagree, trusted
types with a broken state, and an oversized schema."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import skops.io as sio

from placelab.classifier import ClassifierError, PlaceClassifier
from placelab.cli.app import main
from placelab.models import TRUSTED_TYPES
from placelab.scan import ScanSet


@pytest.fixture(scope="module")
def building() -> ScanSet:
    from placelab.sim import simulate_building

    return simulate_building("compact", seed=2, n_runs=1, scale=0.05)


@pytest.fixture(scope="module")
def model_file(building: ScanSet, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("m") / "m.skops"
    PlaceClassifier("svm-b", random_state=0).fit(building).save(path)
    return path


def _rewrite(src: Path, dst: Path, change: Any) -> Path:
    payload = sio.load(src, trusted=list(TRUSTED_TYPES))
    change(payload)
    sio.dump(payload, dst)
    return dst


def _layout_of_strings(p: dict) -> None:
    p["metadata"]["layout"]["n_beams"] = "abc"


def _fewer_class_names(p: dict) -> None:
    p["metadata"]["class_names"] = p["metadata"]["class_names"][:1]


def _broken_state(p: dict) -> None:
    del p["model"].estimator_  # a trusted type whose fitted state is gone


def _no_classes(p: dict) -> None:
    del p["model"].classes_


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (_layout_of_strings, "bad model metadata"),
        (_fewer_class_names, "differ from its metadata's class_names"),
        (_broken_state, "cannot classify"),
        (_no_classes, "no fitted classes"),
    ],
    ids=["layout-strings", "fewer-class-names", "broken-state", "no-classes"],
)
def test_tampered_model_is_a_clear_error(
    model_file: Path, tmp_path: Path, change: Any, message: str, building: ScanSet,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    bad = _rewrite(model_file, tmp_path / "bad.skops", change)
    with pytest.raises(ClassifierError, match=message) as info:
        PlaceClassifier.load(bad)
    assert str(bad) in str(info.value)
    from placelab.io import write_scanset

    scans = tmp_path / "s.npz"
    write_scanset(building, scans)
    capsys.readouterr()
    assert main(["classify", str(scans), "--model", str(bad), "-o", str(tmp_path / "p.csv")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and message in err and len(err.splitlines()) == 1


def test_an_oversized_schema_is_not_parsed(
    model_file: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from placelab.models import persistence

    monkeypatch.setattr(persistence, "MAX_SCHEMA_BYTES", 100)
    with pytest.raises(ClassifierError, match=r"schema\.json has"):
        PlaceClassifier.load(model_file)


def test_a_file_that_is_not_a_zip(tmp_path: Path) -> None:
    bad = tmp_path / "x.skops"
    bad.write_bytes(b"not a zip at all")
    with pytest.raises(ClassifierError, match="not a readable skops model file"):
        PlaceClassifier.load(bad)
