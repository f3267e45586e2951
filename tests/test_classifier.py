"""placelab.classifier: the trained place classifier on scan sets (fit, predict, save/load,
the online filter) and its conversions."""

from __future__ import annotations

import itertools
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import placelab
from placelab.classifier import (
    DEFAULT_RANGE_CAP,
    ClassifierError,
    ClassifierWarning,
    ModelInfo,
    PlaceClassifier,
    labelled_segments,
    proba_for,
)
from placelab.features import FeatureConfig, extract_features
from placelab.models import make_model, save_model
from placelab.scan import BeamLayout, ScanSet


@pytest.fixture(scope="module")
def building() -> ScanSet:
    from placelab.sim import simulate_building

    return simulate_building("compact", seed=5, n_runs=2, scale=0.05, name="b1")


@pytest.fixture(scope="module")
def train(building: ScanSet) -> ScanSet:
    return building.by_run(building.run_names[0])


@pytest.fixture(scope="module")
def test(building: ScanSet) -> ScanSet:
    return building.by_run(building.run_names[1])


@pytest.fixture(scope="module")
def dbmm(train: ScanSet) -> PlaceClassifier:
    return PlaceClassifier("dbmm", params={"cv": 2}, random_state=0).fit(train)


def test_classes_are_names_and_columns_follow_them(dbmm: PlaceClassifier, test: ScanSet) -> None:
    assert dbmm.classes_.tolist() == sorted(set(test.label_names.tolist()) - {""})
    assert np.asarray(dbmm.estimator_.classes_).tolist() == dbmm.classes_.tolist()
    p = dbmm.predict_proba(test)
    assert p.shape == (len(test), len(dbmm.classes_))
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-9)
    pred = dbmm.predict(test)
    assert pred.tolist() == dbmm.classes_[p.argmax(axis=1)].tolist()
    assert np.mean(pred == test.label_names) > 0.5  # a working model on the other run


def test_metadata_is_a_typed_record(dbmm: PlaceClassifier, train: ScanSet) -> None:
    info = dbmm.metadata
    assert isinstance(info, ModelInfo)
    assert dbmm.layout == train.layout and dbmm.range_max == train.range_max
    assert dbmm.model_name == "dbmm" and dict(info.params) == {"cv": 2}
    assert dbmm.placelab_version == placelab.__version__
    # the library's default is the CLI's: the same range cap as placelab train
    assert info.feature_config == FeatureConfig(range_cap=DEFAULT_RANGE_CAP)
    assert ModelInfo.from_dict(info.to_dict()) == info


def test_fit_reports_and_splits_runs_at_unlabelled_gaps(train: ScanSet) -> None:
    codes = np.asarray(train.labels).copy()
    codes[:5] = -1
    codes[100:110] = -1  # a gap inside the run
    part = train.with_labels(codes, class_names=train.class_names)
    seen: dict[str, Any] = {}

    class Spy(type(make_model("svm-b"))):  # type: ignore[misc]
        def fit(self, X: np.ndarray, y: np.ndarray, runs: Any = None) -> Any:
            seen["runs"], seen["y"] = np.asarray(runs), np.asarray(y)
            return super().fit(X, y, runs)

    base = make_model("svm-b")
    clf = PlaceClassifier(Spy(**base.get_params(deep=False))).fit(part)
    rep = clf.fit_report_
    assert (rep.n_scans, rep.n_unlabelled, rep.n_fitted) == (len(train), 15, len(train) - 15)
    assert rep.n_runs == 1 and rep.n_segments == 2
    assert sum(rep.class_counts.values()) == rep.n_fitted
    # the two labelled stretches are separate runs for the estimator, fitted on names
    assert np.unique(seen["runs"]).size == 2
    assert (seen["runs"][:95] == seen["runs"][0]).all() and seen["runs"][95] != seen["runs"][0]
    assert seen["y"].dtype.kind == "U"


def test_labelled_segments_split_each_run_and_handle_interleaving() -> None:
    runs = np.array(["a", "b", "a", "a", "b", "a", "b"])
    keep = np.array([1, 1, 0, 1, 1, 1, 0], dtype=bool)
    seg = labelled_segments(runs, keep)
    # run a: rows 0 | gap (2) | 3, 5 ; run b: rows 1, 4 | 6 unlabelled
    assert seg[2] == -1 and seg[6] == -1
    assert seg[0] != seg[3] and seg[3] == seg[5]
    assert seg[1] == seg[4] and len({seg[0], seg[3], seg[1]}) == 3


def test_fit_needs_labels_and_two_classes(train: ScanSet) -> None:
    unl = train.with_labels(np.full(len(train), -1), class_names=train.class_names)
    with pytest.raises(ClassifierError, match="none labelled"):
        PlaceClassifier("svm-b").fit(unl)
    one = train.with_labels(np.zeros(len(train), dtype=np.int64), class_names=train.class_names)
    with pytest.raises(ClassifierError, match="one class"):
        PlaceClassifier("svm-b").fit(one)
    with pytest.raises(ClassifierError, match="unknown model"):
        PlaceClassifier("no-such-model").fit(train)
    with pytest.raises(ClassifierError, match="not fitted"):
        PlaceClassifier().predict_proba(train)


def test_other_layout_is_refused_and_other_range_max_warned(
    dbmm: PlaceClassifier, train: ScanSet, test: ScanSet
) -> None:
    half = test.with_ranges(test.ranges[:, ::2], BeamLayout.from_fov(360.0, test.n_beams // 2))
    with pytest.raises(ClassifierError, match="beam layout"):
        dbmm.predict_proba(half)
    longer = ScanSet(
        test.ranges, test.layout, range_min=test.range_min, range_max=test.range_max + 10,
        runs=test.runs,
    )  # fmt: skip
    # no warning with the default range cap (both sides are capped alike) ...
    with warnings.catch_warnings():
        warnings.simplefilter("error", ClassifierWarning)
        dbmm.predict_proba(longer)
    # ... and one without a cap
    uncapped = PlaceClassifier(
        "dbmm", feature_config=FeatureConfig(range_cap=None), params={"cv": 2}, random_state=0
    ).fit(train)
    with pytest.warns(ClassifierWarning, match="range_max"):
        uncapped.predict_proba(longer)


def test_given_features_and_class_order(dbmm: PlaceClassifier, test: ScanSet) -> None:
    X = extract_features(test, dbmm.feature_config)
    p = dbmm.predict_proba(test)
    np.testing.assert_array_equal(dbmm.predict_proba(test, features=X), p)
    target = ["room", "hall", "corridor", "doorway"]
    q = dbmm.predict_proba(test, classes=target)
    assert q.shape == (len(test), 4) and (q[:, 1] == 0).all()
    for k, c in enumerate(target):
        if c in dbmm.classes_:
            np.testing.assert_array_equal(q[:, k], p[:, dbmm.classes_.tolist().index(c)])
    with pytest.raises(ClassifierError, match="shape"):
        dbmm.predict_proba(test, features=X[:10])


def test_proba_for_rejects_missing_classes() -> None:
    p = np.array([[0.2, 0.8]])
    np.testing.assert_array_equal(proba_for(p, ["a", "b"], ["b", "c", "a"]), [[0.8, 0.0, 0.2]])
    with pytest.raises(ClassifierError, match="not all in"):
        proba_for(p, ["a", "b"], ["a", "c"])


@pytest.mark.parametrize("name", ["dbmm", "hmm", "svm-b"])
def test_online_equals_batch(name: str, building: ScanSet, train: ScanSet) -> None:
    clf = PlaceClassifier(name, params={"cv": 2} if name != "svm-b" else None, random_state=1)
    clf.fit(train)
    # two runs, the second interleaved with nothing: reset between them
    batch = clf.predict_proba(building)
    live = clf.online()
    steps = building.steps()  # batch filters with the metres between the poses: feed them too
    for run in building.run_names:
        live.reset()
        idx = np.flatnonzero(building.runs == run)[:120]
        got = np.array(
            [
                live.update(r, None if np.isnan(d) else float(d))
                for r, d in zip(building.ranges[idx], steps[idx], strict=True)
            ]
        )
        np.testing.assert_allclose(got, batch[idx], rtol=0, atol=1e-12)
    assert live.classes_.tolist() == clf.classes_.tolist()


def test_save_load_round_trip(dbmm: PlaceClassifier, test: ScanSet, tmp_path: Path) -> None:
    path = dbmm.save(tmp_path / "m.skops")
    back = PlaceClassifier.load(path)
    assert back.metadata == dbmm.metadata
    np.testing.assert_array_equal(back.predict_proba(test), dbmm.predict_proba(test))
    assert back.classes_.tolist() == dbmm.classes_.tolist()


def _format1_file(train: ScanSet, path: Path) -> Any:
    """A model file as ``placelab train`` wrote it before the classifier layer: estimator
    fitted on integer codes, metadata without a version."""
    est = make_model("svm-b", random_state=0)
    est.fit(extract_features(train), np.asarray(train.labels), runs=np.asarray(train.runs))
    meta = {
        "placelab_version": "0.1.0", "created": "2026-01-01T00:00:00Z", "model": "svm-b",
        "params": {}, "seed": 0, "feature_config": FeatureConfig().to_dict(),
        "layout": train.layout.to_dict(), "range_min": train.range_min,
        "range_max": train.range_max, "class_names": list(train.class_names),
        "class_counts": train.class_counts(), "inputs": ["x.npz"],
    }  # fmt: skip
    save_model(est, path, meta)
    return est


def test_format1_files_still_load(train: ScanSet, test: ScanSet, tmp_path: Path) -> None:
    est = _format1_file(train, tmp_path / "old.skops")
    old = PlaceClassifier.load(tmp_path / "old.skops")
    assert old.metadata.format_version == 1
    names = sorted(train.class_names)
    assert old.classes_.tolist() == names
    # the code-fitted estimator's columns, re-ordered into the sorted names
    raw = est.predict_proba(extract_features(test))
    col = {train.class_names[int(c)]: k for k, c in enumerate(est.classes_)}
    want = raw[:, [col[n] for n in names]]
    np.testing.assert_array_equal(old.predict_proba(test), want)
    assert old.predict(test).tolist() == [names[k] for k in want.argmax(axis=1)]


def test_unknown_format_version_is_named(train: ScanSet, tmp_path: Path) -> None:
    clf = PlaceClassifier("svm-b").fit(train)
    meta = clf.metadata.to_dict()
    meta["classifier_format"] = 7
    save_model(clf.estimator_, tmp_path / "new.skops", meta)
    with pytest.raises(ClassifierError, match="format version 7"):
        PlaceClassifier.load(tmp_path / "new.skops")
    with pytest.raises(ClassifierError, match="not found"):
        PlaceClassifier.load(tmp_path / "missing.skops")


def test_any_estimator_with_runs_keyword(train: ScanSet, test: ScanSet, tmp_path: Path) -> None:
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    from placelab.models import SubsetClassifier

    lr = make_pipeline(StandardScaler(), LogisticRegression(max_iter=2000))
    clf = PlaceClassifier(SubsetClassifier(lr, "B")).fit(train)
    assert clf.model_name == "SubsetClassifier"
    back = PlaceClassifier.load(clf.save(tmp_path / "lr.skops"))
    np.testing.assert_array_equal(back.predict_proba(test), clf.predict_proba(test))
    assert isinstance(back.model, SubsetClassifier)  # refittable: the same kind of model
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert clf.predict_proba(test).shape == (len(test), len(clf.classes_))
    assert clf.model.__dict__.get("estimator_") is None  # the given estimator stays unfitted


def test_plain_sklearn_estimator_without_runs(train: ScanSet, test: ScanSet) -> None:
    from sklearn.ensemble import RandomForestClassifier

    clf = PlaceClassifier(RandomForestClassifier(n_estimators=20, random_state=0)).fit(train)
    p = clf.predict_proba(test)
    assert clf.estimator_.classes_.tolist() == clf.classes_.tolist()
    live = clf.online()
    live.reset()
    np.testing.assert_allclose(live.update(test.ranges[3]), p[3])


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.sampled_from("abc"), st.booleans()), min_size=1, max_size=40))
def test_segments_never_span_a_gap(rows: list[tuple[str, bool]]) -> None:
    runs = np.array([r for r, _ in rows])
    keep = np.array([k for _, k in rows])
    seg = labelled_segments(runs, keep)
    assert ((seg >= 0) == keep).all()
    for run in set(runs.tolist()):
        idx = np.flatnonzero(runs == run)
        for a, b in itertools.pairwise(idx):  # neighbours within the run
            if keep[a] and keep[b]:
                assert seg[a] == seg[b]
        # a segment is one contiguous stretch of one run
        for code in set(seg[idx][keep[idx]].tolist()):
            pos = np.flatnonzero(seg[idx] == code)
            assert (np.diff(pos) == 1).all()
    assert len(set(seg[keep].tolist())) == len(set(seg.tolist()) - {-1})


def test_out_of_fold_validation_over_runs_matches_an_independent_computation(
    building: ScanSet, tmp_path: Path
) -> None:
    """fit(validate=True) with two runs: GroupKFold over runs, each fold fitted afresh; the
    stored record equals scikit-learn's numbers on folds built here by hand, and survives a
    save/load round trip."""
    from sklearn.metrics import confusion_matrix, precision_recall_fscore_support
    from sklearn.naive_bayes import GaussianNB

    from placelab.classifier import Validation
    from placelab.evaluation import metrics_from_confusion

    clf = PlaceClassifier(GaussianNB()).fit(building, validate=True)
    v = clf.metadata.validation
    assert isinstance(v, Validation)
    assert v.protocol.startswith("GroupKFold over runs, 2 folds")
    X = extract_features(building, clf.feature_config)
    y = np.asarray(building.label_names)
    runs = np.asarray(building.runs)
    keep = y != ""
    pred = np.empty(len(y), dtype=object)
    for r in building.run_names:  # 2 runs -> 2 folds, each run held out once
        tr, te = keep & (runs != r), keep & (runs == r)
        pred[te] = GaussianNB().fit(X[tr], y[tr]).predict(X[te])
    classes = list(clf.classes_)
    cm = confusion_matrix(y[keep], pred[keep].astype(str), labels=classes)
    assert [list(r) for r in v.confusion] == cm.tolist()
    p, r, f, s = precision_recall_fscore_support(
        y[keep], pred[keep].astype(str), labels=classes, zero_division=0
    )
    for k, c in enumerate(classes):
        assert v.per_class[c].precision == pytest.approx(100 * p[k])
        assert v.per_class[c].recall == pytest.approx(100 * r[k])
        assert v.per_class[c].f_measure == pytest.approx(100 * f[k])
        assert v.per_class[c].support == s[k]
    # the same conventions as placelab.evaluation
    m = metrics_from_confusion(cm, classes)
    assert v.f_bar == pytest.approx(m.f_bar) and v.accuracy == pytest.approx(m.accuracy)
    assert v.n == int(keep.sum())
    path = clf.save(tmp_path / "v.skops")
    assert PlaceClassifier.load(path).metadata.validation == v


def test_validation_of_one_run_uses_three_blocks_and_old_files_have_none(
    train: ScanSet,
) -> None:
    from placelab.classifier import validation_folds

    folds, protocol = validation_folds(train.runs, train.labels >= 0)
    assert "3 contiguous blocks" in protocol
    lab = folds[folds >= 0]
    assert sorted(set(lab.tolist())) == [0, 1, 2] and np.all(np.diff(lab) >= 0)  # contiguous
    clf = PlaceClassifier("svm-b", random_state=0).fit(train)
    assert clf.metadata.validation is None  # not asked
    d = clf.metadata.to_dict()
    d.pop("validation")  # as a file written before validation existed
    assert ModelInfo.from_dict(d).validation is None


def test_library_and_cli_defaults_are_one_configuration() -> None:
    """PlaceClassifier() stores what placelab train stores: the default range cap, and the
    clearance cues and the horizon block for the presets that read them (also when a
    configuration without them is given)."""
    from placelab.classifier import default_feature_config

    assert PlaceClassifier().feature_config == default_feature_config() == FeatureConfig(
        range_cap=DEFAULT_RANGE_CAP, cues=True, horizon=True
    )
    assert PlaceClassifier("dbmm").feature_config == FeatureConfig(range_cap=DEFAULT_RANGE_CAP)
    given = PlaceClassifier("dbmm-learned", feature_config=FeatureConfig(range_cap=None))
    assert given.feature_config == FeatureConfig(range_cap=None, cues=True, horizon=True)


def test_given_50_features_are_completed_with_the_cues(train: ScanSet) -> None:
    """A caller with the 50 features only (the evaluation runner's cache) gets the same model
    as one that lets the classifier extract them with the cues."""
    X50 = extract_features(train, FeatureConfig(range_cap=DEFAULT_RANGE_CAP))
    params = {"cv": 2, "gbt__max_iter": 10}
    a = PlaceClassifier("dbmm-learned", params=params, random_state=0).fit(train, features=X50)
    b = PlaceClassifier("dbmm-learned", params=params, random_state=0).fit(train)
    np.testing.assert_allclose(
        a.predict_proba(train, features=X50), b.predict_proba(train), rtol=0, atol=1e-12
    )
