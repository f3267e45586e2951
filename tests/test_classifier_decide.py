"""The trained classifier decides by its estimator's rule: the learned DBMM's F-bar offsets
reach predict, the predictions CSV, reports and the robot, not only the estimator's own
predict."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from placelab.classifier import DEFAULT_MODEL, PlaceClassifier, ScanPredictions
from placelab.features import extract_features
from placelab.scan import ScanSet


@pytest.fixture(scope="module")
def building() -> ScanSet:
    from placelab.sim import simulate_building

    return simulate_building("compact", seed=3, n_runs=2, scale=0.08, name="b")


@pytest.fixture(scope="module")
def learned(building: ScanSet) -> PlaceClassifier:
    # the F-bar offsets are an option of the preset (its default decides by arg-max)
    clf = PlaceClassifier("dbmm-learned", params={"cv": 2, "decision": "fbar"}, random_state=0)
    return clf.fit(building.by_run(building.run_names[0]))


def test_the_default_model_is_the_learned_dbmm() -> None:
    assert DEFAULT_MODEL == "dbmm-learned"


def test_predict_is_the_estimators_decision_with_offsets(
    learned: PlaceClassifier, building: ScanSet
) -> None:
    test = building.by_run(building.run_names[1])
    est = learned.estimator_
    X = extract_features(test, learned.feature_config)
    want = np.asarray(est.predict(X, runs=np.asarray(test.runs), steps=test.steps()))
    assert learned.predict(test).tolist() == want.tolist()
    assert np.any(np.asarray(est.offsets_) != 0)  # the rule is more than the arg-max here
    # classify keeps the same decisions, in a superset class order too
    preds = learned.classify(test, classes=[*learned.classes_.tolist(), "kitchen"])
    assert preds.labels.tolist() == want.tolist()


def test_the_csv_keeps_the_decisions(
    learned: PlaceClassifier, building: ScanSet, tmp_path: Path
) -> None:
    test = building.by_run(building.run_names[1])
    preds = learned.classify(test)
    path = preds.write_csv(tmp_path / "p.csv")
    back = ScanPredictions.read_csv(path)
    assert back.labels.tolist() == preds.labels.tolist()


def test_validation_of_the_learned_dbmm_reuses_its_own_out_of_fold_decisions(
    building: ScanSet, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No refit per fold: the learned DBMM decided every training scan out of fold already."""
    from placelab.classifier import fitted

    def no_refit(*args: object, **kwargs: object) -> None:
        raise AssertionError("the model was refitted per fold")

    monkeypatch.setattr(fitted, "out_of_fold", no_refit)
    train = building.by_run(building.run_names[0])
    clf = PlaceClassifier("dbmm-learned", params={"cv": 2}, random_state=0)
    clf.fit(train, validate=True)
    v = clf.metadata.validation
    assert v is not None and "out-of-fold" in v.protocol and "optimistic" in v.protocol
    est = clf.estimator_
    scored = np.asarray(est.oof_scored_)
    assert v.n == int(scored.sum())
    assert v.f_bar == pytest.approx(est.oof_scores_["fbar_offsets"], abs=1e-6)
