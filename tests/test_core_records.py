"""The one-home conversions and typed records between the layers: label-file kinds, grouping
files into buildings, the map behind a run, table specs, the choice enums."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from placelab.evaluation import (
    group_buildings,
    list_experiments,
    load_experiment,
)
from placelab.evaluation.experiment import TableSpec
from placelab.io import LabelFileKind, label_file_kind
from placelab.scan import BeamLayout, ScanSet
from placelab.viz import map_background


def _scans(building: str | None, run: str, n: int = 5, *, walls: bool = False) -> ScanSet:
    meta: dict[str, object] = {} if building is None else {"building": building}
    if walls:
        meta["walls"] = [[0.0, 0.0, 1.0, 0.0]]
    return ScanSet(
        np.full((n, 8), 2.0), BeamLayout.from_fov(360.0, 8), range_max=10.0,
        poses=np.column_stack([np.arange(n), np.zeros(n), np.zeros(n)]),
        runs=[run] * n, meta=meta,
    )  # fmt: skip


def test_label_file_kind_by_suffix_and_yaml_content(tmp_path: Path) -> None:
    poly = tmp_path / "rooms.yaml"
    poly.write_text("regions:\n  - {label: room, polygon: [[0, 0], [1, 0], [1, 1]]}\n")
    lmap = tmp_path / "labels.yaml"
    lmap.write_text("image: labels.png\nvalues: {77: room}\nresolution: 0.05\n")
    assert label_file_kind(poly) is LabelFileKind.POLYGONS
    assert label_file_kind(lmap) is LabelFileKind.LABELLED_MAP
    assert label_file_kind(tmp_path / "x.json") is LabelFileKind.POLYGONS
    assert label_file_kind(tmp_path / "x.png") is LabelFileKind.LABELLED_MAP
    assert label_file_kind(tmp_path / "x.csv") is LabelFileKind.CSV


def test_group_buildings_by_meta_then_fallback() -> None:
    a0, a1, b = _scans("A", "a/0"), _scans("A", "a/1"), _scans(None, "b/0")
    data = group_buildings([(a0, "f1"), (b, "stem-b"), (a1, "f2")])
    assert list(data) == ["A", "stem-b"]
    assert data["A"].run_names == ("a/0", "a/1") and len(data["A"]) == 10


def test_map_background_walls_else_endpoints() -> None:
    bg = map_background(_scans("A", "r", walls=True))
    assert bg.walls is not None and bg.walls.shape == (1, 4) and bg.endpoints is None
    bg = map_background(_scans("A", "r"))
    assert bg.walls is None and bg.endpoints is not None and bg.endpoints.shape[1] == 2
    assert bg.endpoints.shape == (5 * 8, 2)  # every beam of every scan hit something


# every shipped experiment, the RGB-D one too (its protocols are of the same runner)
LASER_EXPERIMENTS = sorted(list_experiments())


@pytest.mark.parametrize("name", LASER_EXPERIMENTS)
def test_table_specs_round_trip_every_field(name: str) -> None:
    exp = load_experiment(name)
    for t in exp.tables:
        d = json.loads(json.dumps(t.to_dict()))
        assert set(d) | {"map_method"} == set(TableSpec.__dataclass_fields__)
        back = TableSpec.from_dict(
            d, "t", exp.methods, default_id="1", has_train_data=exp.train_data is not None,
            variants=exp.variants,
        )  # fmt: skip
        assert back == t


def test_choice_enums_follow_the_library_lists() -> None:
    from placelab.cli._choices import DEFAULT_TRAIN_MODEL, InvalidPolicy, LaserPreset, ModelPreset
    from placelab.features import INVALID_POLICIES
    from placelab.models import MODEL_NAMES
    from placelab.sim import LASER_PRESETS

    assert [m.value for m in ModelPreset] == list(MODEL_NAMES)
    assert [m.value for m in InvalidPolicy] == list(INVALID_POLICIES)
    assert [m.value for m in LaserPreset] == list(LASER_PRESETS)
    assert DEFAULT_TRAIN_MODEL in MODEL_NAMES


def test_components_are_reported_as_parts_of_their_method() -> None:
    """A DBMM with ``components = true``: its base classifiers and static mixture become
    predictions that name the method they belong to (no key parsing)."""
    from sklearn.linear_model import LogisticRegression

    from placelab.evaluation import Components, parse_experiment, run_experiment
    from placelab.models import DBMMClassifier
    from test_eval_fakes import FAKE_TOML, fake_components

    def make(name: str, params: object, seed: int) -> DBMMClassifier:
        bases = [("lr", LogisticRegression(max_iter=500), [0, 1]),
                 ("lr2", LogisticRegression(max_iter=500), [2, 3])]  # fmt: skip
        return DBMMClassifier(bases, cv=2, random_state=seed)

    text = FAKE_TOML.split("[methods.lr-weak]")[0].replace(
        'label = "LR"', 'label = "LR"\ncomponents = true'
    ) + '[[tables]]\nid = "IV"\nprotocol = "intra"\nmethods = ["lr"]\nfigures = []\n'
    text = text.replace("repetitions = 2", "repetitions = 1")
    fake = fake_components()
    res = run_experiment(
        parse_experiment(text), components=Components(fake.load_data, fake.extract_features, make)
    )
    parts = {p.method: p for p in res.predictions.values() if p.split == "a"}
    assert set(parts) == {"lr", "lr:base-lr", "lr:base-lr2", "lr:static-mixture"}
    mix = parts["lr:static-mixture"]
    assert (mix.base_method, mix.component) == ("lr", "static-mixture")
    assert res.labels["lr:base-lr2"] == "LR base-lr2"
    assert res.tables[0].methods == ["lr", "lr:base-lr", "lr:base-lr2", "lr:static-mixture"]
    np.testing.assert_allclose(mix.proba.sum(axis=1), 1.0)
