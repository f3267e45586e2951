"""skops persistence: round trips, metadata, and refusal of untrusted or damaged files."""

from __future__ import annotations

import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest
import skops.io as sio
from sklearn.linear_model import LogisticRegression

from placelab.models import (
    MODEL_NAMES,
    PROFILE_PRESETS,
    ModelError,
    load_model,
    make_model,
    save_model,
)


def _data(seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    y = np.repeat(np.array(["corridor", "room", "doorway"]), 30)
    X = rng.normal(size=(y.size, 110))  # the 50 features, the 10 cues, the horizon 50
    X[:, 0] += (y == "room") * 2.0
    X[:, 40] += (y == "doorway") * 2.0
    runs = np.tile(np.array(["a/run-0", "a/run-1"]), y.size // 2)
    return X, y, runs


METADATA = {
    "features": {"invalid_policy": "range_max", "range_cap": None},
    "layout": {"angle_min": -1.57, "angle_increment": 0.0175, "n_beams": 181},
    "class_names": ["corridor", "doorway", "room"],
    "placelab_version": "0.1.0",
}


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_round_trip_gives_identical_probabilities(name: str, tmp_path: Path) -> None:
    X, y, runs = _data()
    params = {"cv": 2} if name in ("dbmm", "dbmm-rgbd", "hmm") else {}
    if name == "dbmm-rgbd":
        params["mlp__mlp__max_iter"] = 30
    if name in PROFILE_PRESETS:  # + the 72 columns of the range profile (subset "R")
        X = np.column_stack([X, np.random.default_rng(1).uniform(size=(X.shape[0], 72))])
        params["enc__min_steps"] = 50
    model = make_model(name, random_state=0, **params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MLP convergence on 30 iterations
        model.fit(X, y, runs)
    path = save_model(model, tmp_path / "m.skops", METADATA)
    loaded, meta = load_model(path)
    assert meta == METADATA
    assert type(loaded) is type(model)
    np.testing.assert_array_equal(loaded.predict_proba(X, runs), model.predict_proba(X, runs))
    np.testing.assert_array_equal(loaded.classes_, model.classes_)


def test_loaded_dbmm_still_filters_online(tmp_path: Path) -> None:
    X, y, runs = _data()
    model = make_model("dbmm", cv=2, random_state=0).fit(X, y, runs)
    loaded, _ = load_model(save_model(model, tmp_path / "m.skops", {}))
    filt = loaded.online()
    rows = np.flatnonzero(runs == "a/run-0")
    online = np.array([filt.update(X[i]) for i in rows])
    np.testing.assert_allclose(online, model.predict_proba(X, runs)[rows], atol=1e-12)


def test_untrusted_type_is_refused(tmp_path: Path) -> None:
    # a skops file holding a type nobody vetted (a function from the standard library)
    path = tmp_path / "evil.skops"
    sio.dump(
        {"format": "placelab-model", "format_version": 1, "model": Path("x"), "metadata": {}}, path
    )
    with pytest.raises(ModelError, match="refusing to load types outside"):
        load_model(path)


def test_foreign_skops_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "foreign.skops"
    X, y, _ = _data()
    sio.dump(LogisticRegression().fit(X, y), path)
    with pytest.raises(ModelError, match="not a placelab model"):
        load_model(path)


def test_tampered_and_non_skops_files_are_refused(tmp_path: Path) -> None:
    X, y, _ = _data()
    model = make_model("svm-b", random_state=0).fit(X, y)
    good = save_model(model, tmp_path / "m.skops", METADATA)
    # truncate the archive
    data = good.read_bytes()
    cut = tmp_path / "cut.skops"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(ModelError, match="not a readable skops model file"):
        load_model(cut)
    # replace the schema with garbage
    bad = tmp_path / "bad.skops"
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            payload = src.read(item)
            dst.writestr(item, b"{not json" if item.filename == "schema.json" else payload)
    with pytest.raises(ModelError, match="not a readable skops model file"):
        load_model(bad)
    # a pickle is never unpickled
    pkl = tmp_path / "model.pkl"
    import pickle

    pkl.write_bytes(pickle.dumps(model))
    with pytest.raises(ModelError, match="not a readable skops model file"):
        load_model(pkl)
    with pytest.raises(ModelError, match="not found"):
        load_model(tmp_path / "missing.skops")


def test_save_needs_a_fitted_model_and_dict_metadata(tmp_path: Path) -> None:
    with pytest.raises(ModelError, match="fitted"):
        save_model(make_model("dbmm"), tmp_path / "m.skops", {})
    X, y, _ = _data()
    model = make_model("svm-p").fit(X, y)
    with pytest.raises(ModelError, match="dict"):
        save_model(model, tmp_path / "m.skops", [("a", 1)])  # type: ignore[arg-type]

