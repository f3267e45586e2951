"""FrameClassifier: fit / predict / save / load on simulated frames, errors, the preset."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from placelab.classifier import ClassifierError, ClassifierWarning, FrameClassifier
from placelab.features import LBPConfig, lbp_features
from placelab.models import MODEL_DESCRIPTIONS, LearnedDBMMClassifier, make_model
from placelab.scan import FrameSet
from placelab.sim import simulate_rgbd


@pytest.fixture(scope="module")
def frames() -> FrameSet:
    data = simulate_rgbd(2, seed=3, frames_per_run=24, size=(64, 48))
    return FrameSet.concat(data.values())


@pytest.fixture(scope="module")
def fitted(frames: FrameSet) -> FrameClassifier:
    return FrameClassifier(lbp=LBPConfig(theta=4), params={"cv": 2}).fit(frames)


def test_preset_is_the_learned_dbmm_over_dbmm_rgbd_members() -> None:
    learned = make_model("dbmm-learned-rgbd", random_state=0)
    seed = make_model("dbmm-rgbd", random_state=0)
    assert isinstance(learned, LearnedDBMMClassifier)
    assert [n for n, *_ in learned.estimators] == [n for n, *_ in seed.estimators]
    assert "dbmm-learned-rgbd" in MODEL_DESCRIPTIONS


def test_fit_predict_and_round_trip(
    fitted: FrameClassifier, frames: FrameSet, tmp_path: Path
) -> None:
    assert fitted.classes_.tolist() == sorted(set(frames.label_names.tolist()))
    p = fitted.predict_proba(frames)
    assert p.shape == (len(frames), len(fitted.classes_))
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-9)
    # training frames are mostly recognised (a model that does not learn fails this)
    assert (fitted.predict(frames) == frames.label_names).mean() > 0.7
    # the features argument gives the same numbers
    X = lbp_features(frames, LBPConfig(theta=4))
    np.testing.assert_array_equal(fitted.predict_proba(frames, features=X), p)
    path = fitted.save(tmp_path / "m.skops")
    back = FrameClassifier.load(path)
    assert back.metadata.lbp == LBPConfig(theta=4)
    assert back.metadata.image_size == (64, 48)
    np.testing.assert_array_equal(back.predict_proba(frames), p)
    pred = back.classify(frames)
    assert pred.labels.tolist() == fitted.predict(frames).tolist()
    assert pred.true_labels.tolist() == frames.label_names.tolist()


def test_errors_name_what_was_wrong(
    fitted: FrameClassifier, frames: FrameSet, tmp_path: Path
) -> None:
    with pytest.raises(ClassifierError, match="not fitted"):
        FrameClassifier().predict(frames)
    with pytest.raises(ClassifierError, match="expected a FrameSet"):
        fitted.predict_proba(np.zeros((3, 4)))  # type: ignore[arg-type]
    with pytest.raises(ClassifierError, match=r"features: shape \(2, 3\)"):
        fitted.predict_proba(frames, features=np.zeros((2, 3)))
    one = frames.select(np.flatnonzero(frames.labels == frames.labels[0]))
    with pytest.raises(ClassifierError, match="at least two"):
        FrameClassifier().fit(one)
    small = simulate_rgbd(1, seed=5, n_runs=1, frames_per_run=3, size=(32, 24))
    with pytest.warns(ClassifierWarning, match="32 x 24 pixels"):
        fitted.predict_proba(next(iter(small.values())))
