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
    with pytest.raises(ClassifierError, match="frames: expected a FrameSet"):
        fitted.predict_proba(np.zeros((3, 4)))  # type: ignore[arg-type]
    with pytest.raises(ClassifierError, match=r"features: shape \(2, 3\)"):
        fitted.predict_proba(frames, features=np.zeros((2, 3)))
    one = frames.select(np.flatnonzero(frames.labels == frames.labels[0]))
    with pytest.raises(ClassifierError, match="at least two"):
        FrameClassifier().fit(one)
    small = simulate_rgbd(1, seed=5, n_runs=1, frames_per_run=3, size=(32, 24))
    with pytest.warns(ClassifierWarning, match="32 x 24 pixels"):
        fitted.predict_proba(next(iter(small.values())))


def test_fit_report_and_the_laser_defaults(fitted: FrameClassifier, frames: FrameSet) -> None:
    rep = fitted.fit_report_
    assert rep.n_scans == len(frames) and rep.n_unlabelled == 0 and rep.n_fitted == len(frames)
    assert rep.n_runs == len(frames.run_names) and rep.n_segments == rep.n_runs
    assert rep.class_counts == {c: int((frames.label_names == c).sum()) for c in fitted.classes_}
    assert rep.seconds > 0
    # the same default seed as PlaceClassifier (None: not seeded), stored as given
    assert FrameClassifier().random_state is None
    assert fitted.metadata.random_state is None
    # columns: sorted class names, as PlaceClassifier orders them
    assert fitted.classes_.tolist() == sorted(fitted.classes_.tolist())


def test_unlabelled_frames_are_counted_not_fitted(frames: FrameSet) -> None:
    labels = np.asarray(frames.labels).copy()
    labels[:5] = -1
    part = frames.with_labels(labels, list(frames.class_names))
    clf = FrameClassifier("dbmm-rgbd", lbp=LBPConfig(theta=2), params={"cv": 2}, random_state=1)
    rep = clf.fit(part).fit_report_
    assert (rep.n_unlabelled, rep.n_fitted) == (5, len(frames) - 5)
    # the first run is cut where its first five frames were left out: still one segment
    assert rep.n_segments == len(frames.run_names)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"model": "no-such-preset"}, "model: expected a preset name"),
        ({"lbp": {"theta": 2}}, "lbp: expected an LBPConfig, got dict"),
        ({"random_state": 1.5}, "random_state: expected an integer or None, got 1.5"),
        ({"random_state": True}, "random_state: expected an integer or None, got True"),
    ],
)
def test_bad_parameters_are_named_at_fit(
    frames: FrameSet, kwargs: dict[str, object], match: str
) -> None:
    with pytest.raises(ClassifierError, match=match):
        FrameClassifier(**kwargs).fit(frames)  # type: ignore[arg-type]


def test_bad_features_and_posteriors_are_named(fitted: FrameClassifier, frames: FrameSet) -> None:
    X = lbp_features(frames, LBPConfig(theta=4))
    X[0, 0] = np.nan
    with pytest.raises(ClassifierError, match="features: 1 values are not finite"):
        fitted.predict_proba(frames, features=X)
    with pytest.raises(ClassifierError, match=r"expected shape \(M, 5\)"):
        fitted.decide(np.zeros((3, 2)))
    none = frames.with_labels(np.full(len(frames), -1), list(frames.class_names))
    with pytest.raises(ClassifierError, match="none labelled"):
        FrameClassifier().fit(none)


def test_decide_in_another_class_order(fitted: FrameClassifier, frames: FrameSet) -> None:
    p = fitted.predict_proba(frames)
    order = [*fitted.classes_.tolist()[::-1], "elsewhere"]
    q = np.zeros((len(p), len(order)))
    for k, c in enumerate(fitted.classes_.tolist()):
        q[:, order.index(c)] = p[:, k]
    assert fitted.decide(q, classes=order).tolist() == fitted.decide(p).tolist()


def test_a_file_of_the_earlier_frame_classifier_loads(
    fitted: FrameClassifier, frames: FrameSet, tmp_path: Path
) -> None:
    """The file format is kept: metadata written by the FrameClassifier before the shared base
    (same keys, the estimator fitted on names) loads and classifies as it did."""
    from placelab.models import save_model

    meta = {
        "kind": "rgbd-frames", "model": "dbmm-learned-rgbd", "params": {"cv": 2},
        "random_state": 0, "lbp": LBPConfig(theta=4).to_dict(), "image_size": [64, 48],
        "class_names": fitted.classes_.tolist(), "class_counts": {}, "placelab_version": "0.1",
        "created": "2026-12-19T00:00:00Z",
    }  # fmt: skip
    path = save_model(fitted.estimator_, tmp_path / "old.skops", meta)
    back = FrameClassifier.load(path)
    assert back.random_state == 0 and back.metadata.params == {"cv": 2}
    np.testing.assert_array_equal(back.predict_proba(frames), fitted.predict_proba(frames))


def test_a_damaged_file_is_refused_naming_it(fitted: FrameClassifier, tmp_path: Path) -> None:
    from placelab.models import save_model

    meta = fitted.metadata.to_dict()
    wrong = {**meta, "class_names": meta["class_names"][:-1]}
    path = save_model(fitted.estimator_, tmp_path / "fewer.skops", wrong)
    with pytest.raises(ClassifierError, match="differ from its metadata's class_names"):
        FrameClassifier.load(path)
    with pytest.raises(ClassifierError, match="not an RGB-D frame model"):
        FrameClassifier.load(save_model(fitted.estimator_, tmp_path / "l.skops", {"kind": "x"}))


def test_validate_stores_an_out_of_fold_score_in_the_file(
    frames: FrameSet, tmp_path: Path
) -> None:
    """``fit(validate=True)``: the learned DBMM's own out-of-fold decisions, as for scans; the
    score goes into the file and back."""
    clf = FrameClassifier(lbp=LBPConfig(theta=2), params={"cv": 2}, random_state=0)
    clf.fit(frames, validate=True)
    v = clf.metadata.validation
    assert v is not None and v.n > 0 and 0.0 <= v.accuracy <= 100.0
    assert clf.fit_report_.validation_note == ""
    back = FrameClassifier.load(clf.save(tmp_path / "v.skops"))
    assert back.metadata.validation == v
    # without validate the file has no score and reads as one of an earlier version
    plain = FrameClassifier(lbp=LBPConfig(theta=2), params={"cv": 2}, random_state=0).fit(frames)
    assert plain.metadata.validation is None and "validation" not in plain.metadata.to_dict()
