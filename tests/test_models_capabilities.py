"""Declared capabilities (what an estimator takes beyond fit/predict_proba), the out-of-fold
record of the learned DBMM, and the declared parameter constraints of the mixture models."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.linear_model import LogisticRegression
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from placelab.classifier import PlaceClassifier
from placelab.models import (
    Capabilities,
    DeclaresCapabilities,
    LearnedDBMMClassifier,
    ModelError,
    OutOfFold,
    capabilities_of,
    make_model,
)
from placelab.sim import simulate_building


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("dbmm", dict(runs=True, sample_weight=True, online=True, decision_rule=True)),
        ("voting", dict(runs=True, sample_weight=True, online=True, decision_rule=True)),
        (
            "hmm",
            dict(runs=True, sample_weight=True, online=True, decision_rule=True, steps=True,
                 lag=True),
        ),
        (
            "dbmm-learned",
            dict(runs=True, sample_weight=True, online=True, decision_rule=True, steps=True,
                 lag=True, drives=True, smooth=True, out_of_fold=True),
        ),
        ("svm-b", dict(runs=True, sample_weight=True)),
    ],
)  # fmt: skip
def test_every_preset_declares_what_it_takes(name: str, expected: dict[str, bool]) -> None:
    model = make_model(name, random_state=0)
    assert isinstance(model, DeclaresCapabilities)
    assert capabilities_of(model) == Capabilities(**expected)


def test_other_estimators_are_per_scan_with_their_own_sample_weight() -> None:
    assert capabilities_of(LogisticRegression()) == Capabilities(sample_weight=True)
    assert capabilities_of(KNeighborsClassifier()) == Capabilities()
    # a Pipeline routes weights to its steps by name, which a caller cannot know
    assert capabilities_of(make_pipeline(StandardScaler(), LogisticRegression())) == Capabilities()
    assert capabilities_of(object()) == Capabilities()
    # a baseline wrapper passes on what its estimator can take
    assert capabilities_of(make_model("svm-b").set_params(estimator=KNeighborsClassifier())) == (
        Capabilities(runs=True)
    )


def test_out_of_fold_record_says_how_it_was_made() -> None:
    oof = OutOfFold(
        decisions=np.zeros(3, dtype=np.int64), scored=np.ones(3, dtype=bool), n_splits=5,
        by_run=True, fitted_on=("weights", "transitions", "offsets"),
    )  # fmt: skip
    assert oof.describe() == (
        "the model's own 5 out-of-fold splits (by run); weights, transitions and offsets are "
        "fitted on these same predictions, so the score is slightly optimistic"
    )
    one = OutOfFold(oof.decisions, oof.scored, 3, by_run=False, fitted_on=("weights",))
    assert one.describe().startswith("the model's own 3 out-of-fold splits (segments of the one")
    assert "weights is fitted" in one.describe()


def _markov(n_runs: int = 4, length: int = 60, seed: int = 0):
    rng = np.random.default_rng(seed)
    y = np.empty(n_runs * length, dtype=object)
    state = 0
    for i in range(y.size):
        if rng.random() < 0.1:
            state = 1 - state
        y[i] = ("corridor", "room")[state]
    X = rng.normal(size=(y.size, 50)) + (y == "room")[:, None] * 1.5
    return X, y.astype(str), np.repeat(np.arange(n_runs), length)


def _learned(**params) -> LearnedDBMMClassifier:
    members = [("a", LogisticRegression(), list(range(10))), ("b", LogisticRegression(), None)]
    return LearnedDBMMClassifier(members, **params)


def test_learned_dbmm_out_of_fold_matches_its_training_rows() -> None:
    X, y, runs = _markov()
    model = _learned().fit(X, y, runs)
    oof = model.out_of_fold()
    assert oof.decisions.shape == oof.scored.shape == (len(y),)
    assert oof.n_splits == 4 and oof.by_run  # one fold per run (GroupKFold(min(5, 4)))
    assert oof.fitted_on == ("weights", "transitions", "tempering", "offsets")
    # the decisions are those the out-of-fold F-bar was measured on
    pred = model.classes_[oof.decisions]
    assert (pred[oof.scored] == y[oof.scored]).mean() > 0.8
    argmax = _learned(decision="argmax")
    assert argmax.fit(X, y, runs).out_of_fold().fitted_on == ("weights", "transitions", "tempering")


@pytest.mark.parametrize(
    ("name", "params", "match"),
    [
        ("dbmm-learned", {"tempering": 1.5}, r"'tempering' parameter .* Got 1.5"),
        ("dbmm-learned", {"oof_segments": 0}, r"'oof_segments' parameter"),
        ("dbmm", {"time_slice": -1}, r"'time_slice' parameter"),
        ("dbmm", {"alpha": 1.0}, r"'alpha' parameter"),
        ("dbmm", {"prior": "flat"}, r"'prior' parameter .* \{.*'empirical'.*\}"),
        ("hmm", {"emission": "raw"}, r"'emission' parameter"),
        ("hmm", {"transition_smoothing": -0.5}, r"'transition_smoothing' parameter"),
    ],
)
def test_declared_constraints_name_the_parameter(name: str, params: dict, match: str) -> None:
    X, y, runs = _markov(n_runs=2, length=30)
    with pytest.raises(ModelError, match=match):
        make_model(name, random_state=0, **params).fit(X, y, runs)


class _RunCounter(ClassifierMixin, BaseEstimator):
    """A per-run majority classifier that declares it takes runs."""

    def placelab_capabilities(self) -> Capabilities:
        return Capabilities(runs=True)

    def fit(self, X, y, runs=None):
        self.classes_ = np.unique(y)
        self.fit_runs_ = None if runs is None else np.asarray(runs).copy()
        return self

    def predict_proba(self, X, runs=None):
        assert runs is not None, "a model that declares runs gets them"
        out = np.zeros((len(X), len(self.classes_)))
        out[:, 0] = 1.0
        return out


def test_place_classifier_passes_runs_to_a_model_that_declares_them() -> None:
    scans = simulate_building("compact", seed=0, n_runs=2, scale=0.05, name="b0")
    clf = PlaceClassifier(_RunCounter()).fit(scans)
    assert clf.estimator_.fit_runs_ is not None
    assert len(np.unique(clf.estimator_.fit_runs_)) >= 2
    assert clf.predict(scans).shape == (len(scans),)
