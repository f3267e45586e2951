"""The scan encoder member (placelab.models.encoder): its NumPy forward pass gives
scikit-learn's probabilities, the mirror augmentation, saving and loading, and its place in
dbmm-learned-enc (online = batch; PlaceClassifier computes the range profile for it)."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.neural_network import MLPClassifier

from placelab.classifier import PlaceClassifier
from placelab.features import N_CUES, N_FEATURES, N_PROFILE, PROFILE_BINS
from placelab.models import (
    MODEL_NAMES,
    ModelError,
    ScanEncoderClassifier,
    load_model,
    make_model,
    save_model,
)
from placelab.models.encoder import mirror_columns
from placelab.scan import BeamLayout, ScanSet


def data(k: int, m: int = 400, f: int = 6, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(m, f))
    y = np.digitize(X[:, 0] + 0.5 * X[:, 1] + 0.3 * rng.normal(size=m), np.linspace(-1, 1, k - 1))
    return X, np.asarray([f"c{v}" for v in y])


@pytest.mark.parametrize("k", [2, 3, 4])
def test_numpy_forward_pass_equals_sklearn(k: int) -> None:
    X, y = data(k)
    ours = ScanEncoderClassifier(hidden_layer_sizes=(8, 5), max_iter=15, min_steps=0,
                                 random_state=0)  # fmt: skip
    ours.fit(X, y)
    Z = (X - X.mean(axis=0)) / X.std(axis=0)
    sk = MLPClassifier(hidden_layer_sizes=(8, 5), alpha=ours.alpha, batch_size=200,
                       max_iter=15, tol=0.0, n_iter_no_change=16, random_state=0)  # fmt: skip
    with pytest.warns(Warning):  # not converged after 15 epochs
        sk.fit(Z, y)
    Xq = np.random.default_rng(5).normal(size=(50, 6))
    Zq = (Xq - X.mean(axis=0)) / X.std(axis=0)
    assert ours.classes_.tolist() == sk.classes_.tolist()
    np.testing.assert_allclose(ours.predict_proba(Xq), sk.predict_proba(Zq), atol=1e-10)
    assert ours.predict(Xq).tolist() == sk.predict(Zq).tolist()


def test_mirror_columns_and_the_augmentation() -> None:
    perm = mirror_columns(2 * PROFILE_BINS, PROFILE_BINS)
    assert perm[:3].tolist() == [0, PROFILE_BINS - 1, PROFILE_BINS - 2]
    assert np.array_equal(perm[perm], np.arange(perm.size))  # mirroring twice: the identity
    with pytest.raises(ModelError, match="sectors"):
        mirror_columns(10, 4)
    # a class that the drives happen to show on one side only (column 1, sector 45 deg):
    # trained with mirrored copies the encoder answers (nearly) alike for a row and its mirror
    # image, trained without it does not
    rng = np.random.default_rng(1)
    X = rng.uniform(0, 1, size=(600, 8))
    y = np.where(X[:, 1] < 0.3, "near", "far")
    Xq = rng.uniform(0, 1, size=(200, 8))
    flip = mirror_columns(8, 8)
    gaps = []
    for sectors in (8, None):
        enc = ScanEncoderClassifier(sectors=sectors, max_iter=60, min_steps=0, random_state=0)
        enc.fit(X, y)
        gaps.append(np.abs(enc.predict_proba(Xq) - enc.predict_proba(Xq[:, flip])).mean())
    assert gaps[0] < 0.3 * gaps[1]
    assert enc.n_features_in_ == 8 and enc.n_iter_ == 60


def test_thinning_save_load_and_bad_input(tmp_path) -> None:
    X, y = data(3)
    est = ScanEncoderClassifier(max_iter=5, max_samples=100, min_steps=50, random_state=0)
    est.fit(X, y)
    assert set(est.classes_) == set(y)
    assert est.n_iter_ == 50  # 100 rows, one step per epoch: min_steps epochs
    path = save_model(est, tmp_path / "e.skops", {})
    back, _ = load_model(path)
    np.testing.assert_array_equal(back.predict_proba(X[:7]), est.predict_proba(X[:7]))
    with pytest.raises(ValueError, match="features"):
        est.predict_proba(X[:, :4])
    with pytest.raises(ModelError, match="max_samples"):
        ScanEncoderClassifier(max_samples=0).fit(X, y)


def test_member_of_dbmm_learned_enc_online_equals_batch() -> None:
    assert "dbmm-learned-enc" in MODEL_NAMES
    rng = np.random.default_rng(2)
    X, y = data(3, m=600)
    n = N_FEATURES + N_CUES + N_PROFILE
    X = np.column_stack([X, rng.uniform(size=(600, n - 6))])
    model = make_model("dbmm-learned-enc", random_state=0, gbt__max_iter=10, enc__max_iter=5,
                       enc__min_steps=0)  # fmt: skip
    runs = np.repeat([0, 1, 2], 200)
    model.fit(X, y, runs=runs)
    assert model.names_[-1] == "enc"
    assert model.feature_indices_["enc"].tolist() == list(range(n - N_PROFILE, n))
    batch = model.predict_proba(X[:30], runs=np.zeros(30))
    live = model.online()
    online = np.array([live.update(x) for x in X[:30]])
    np.testing.assert_allclose(online, batch, atol=1e-10)


def test_place_classifier_reads_the_profile_and_keeps_dbmm_as_it_is(tmp_path) -> None:
    rng = np.random.default_rng(4)
    m = 120
    ranges = rng.uniform(0.5, 8.0, size=(m, 270))
    labels = np.where(np.arange(m) % 40 < 20, "room", "corridor")
    ranges[labels == "corridor", 80:100] = 1.0  # something that tells the classes apart
    scans = ScanSet(
        ranges, BeamLayout.from_fov(270, 270), range_min=0.02, range_max=30.0,
        timestamps=np.arange(m) * 0.1, labels=labels.tolist(), class_names=["corridor", "room"],
        runs=np.repeat(["a", "b", "c"], m // 3).tolist(),
    )  # fmt: skip
    params = {"gbt__max_iter": 5, "enc__max_iter": 5, "enc__min_steps": 0}
    clf = PlaceClassifier("dbmm-learned-enc", params=params, random_state=0).fit(scans)
    assert clf.feature_config.profile and clf.feature_config.cues and clf.feature_config.horizon
    X = clf.feature_matrix(scans)
    assert X.shape == (m, N_FEATURES + N_CUES + N_PROFILE + N_FEATURES)
    # the 50 features alone (the evaluation runner's cache) are completed with cues, profile
    # and the horizon block
    np.testing.assert_array_equal(clf.feature_matrix(scans, X[:, :N_FEATURES]), X)
    clf.save(tmp_path / "m.skops")
    back = PlaceClassifier.load(tmp_path / "m.skops")
    assert back.feature_config == clf.feature_config
    np.testing.assert_allclose(back.predict_proba(scans), clf.predict_proba(scans), atol=1e-12)
    assert not PlaceClassifier("dbmm").feature_config.profile
    assert not PlaceClassifier("dbmm-learned").feature_config.profile
