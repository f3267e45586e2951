"""The learned DBMM (preset dbmm-learned): its parts on arrays, the estimator, online use,
model selection with runs, and online input validation of every filter."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import sklearn
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GridSearchCV, GroupKFold
from sklearn.naive_bayes import GaussianNB

from placelab.models import (
    DBMMClassifier,
    HMMClassifier,
    LearnedDBMMClassifier,
    ModelError,
    RunScorer,
    forward_backward,
    hmm_forward,
    make_model,
)
from placelab.models.learned import (
    OFFSET_GRID,
    fbar_offsets,
    logloss_weights,
    macro_f,
    oof_groups,
    scaled_likelihood,
)
from test_models_dbmm import markov_runs


def bases():
    return [("lr_a", LogisticRegression(), [0, 1, 2]), ("nb_b", GaussianNB(), [3, 4, 5])]


def learned(**kw) -> LearnedDBMMClassifier:
    return LearnedDBMMClassifier(bases(), **kw)


# ---- parts -------------------------------------------------------------------------------------
def test_logloss_weights_prefer_the_informative_classifier() -> None:
    rng = np.random.default_rng(0)
    y = rng.integers(3, size=500)
    good = np.full((500, 3), 0.1)
    good[np.arange(500), y] = 0.8
    noise = rng.dirichlet([1, 1, 1], size=500)
    w = logloss_weights([noise, good], y)
    assert w.sum() == pytest.approx(1.0) and w[1] > 0.9

    # the optimum: no simplex grid point has a lower log loss
    def nll(a: float) -> float:
        q = (1 - a) * noise[np.arange(500), y] + a * good[np.arange(500), y]
        return float(-np.mean(np.log(q)))

    assert nll(w[1]) <= min(nll(a) for a in np.linspace(0, 1, 101)) + 1e-4
    np.testing.assert_array_equal(logloss_weights([good], y), [1.0])


def test_fbar_offsets_find_a_rare_class() -> None:
    # class 2 is rare and always second-best: arg-max never predicts it, an offset does
    y = np.array([0] * 50 + [1] * 50 + [2] * 10)
    p = np.full((110, 3), 0.05)
    p[:100, :2] = 0.0
    p[np.arange(100), y[:100]] = 0.7
    p[np.arange(100), 1 - y[:100]] = 0.05
    p[:100, 2] = 0.25
    p[100:] = [0.6, 0.1, 0.3]
    p /= p.sum(axis=1, keepdims=True)
    before = macro_f(y, p.argmax(axis=1), 3)
    b = fbar_offsets(p, y)
    after = macro_f(y, np.argmax(np.log(p) + b, axis=1), 3)
    assert before < 0.7 and after == pytest.approx(1.0)
    # nothing to gain: offsets stay 0
    np.testing.assert_array_equal(fbar_offsets(np.eye(3)[y] * 0.9 + 0.1 / 3, y), 0.0)


def _fbar_offsets_reference(proba, y_idx, n_passes=3, grid=OFFSET_GRID):
    """The coordinate search written out with macro_f on every candidate's prediction."""
    k = proba.shape[1]
    logp = np.log(np.maximum(proba, 1e-300))
    b = np.zeros(k)
    best = macro_f(y_idx, np.argmax(logp, axis=1), k)
    order = np.argsort(np.abs(grid), kind="stable")
    for _ in range(n_passes):
        changed = False
        for c in range(k):
            shifted = logp + b
            shifted[:, c] = -np.inf
            other = np.argmax(shifted, axis=1)
            other_val = shifted[np.arange(other.size), other]
            for v in grid[order]:
                if v == b[c]:
                    continue
                val = logp[:, c] + v
                tie = (val == other_val) & (c < other)
                f = macro_f(y_idx, np.where((val > other_val) | tie, c, other), k)
                if f > best + 1e-12:
                    best, b[c], changed = f, v, True
        if not changed:
            break
    return b


@pytest.mark.parametrize("seed", range(6))
def test_fbar_offsets_equal_the_plain_search(seed: int) -> None:
    """The compiled candidate scores give the offsets of the plain search, ties included
    (probabilities on a coarse grid, so that many rows tie after an offset)."""
    rng = np.random.default_rng(seed)
    k = 2 + seed % 4
    y = rng.integers(0, k, size=400)
    y[:k] = np.arange(k)
    p = (
        rng.dirichlet(np.full(k, 0.7), size=400)
        + 0.6 * np.eye(k)[y] * (rng.random(400) < 0.5)[:, None]
    )
    if seed % 2:
        p = np.round(p * 5) / 5 + 1e-3  # log-ratios on a grid: exact ties with the offsets
    p /= p.sum(axis=1, keepdims=True)
    np.testing.assert_array_equal(fbar_offsets(p, y), _fbar_offsets_reference(p, y))


def test_macro_f_over_present_classes() -> None:
    y = np.array([0, 0, 1, 1])
    assert macro_f(y, np.array([0, 0, 1, 2]), 3) == pytest.approx((1.0 + 2 / 3) / 2)


def test_oof_groups_deal_contiguous_segments_to_the_folds() -> None:
    codes = np.zeros(20, dtype=np.int64)
    groups, folds = oof_groups(codes, 5, segments=2)  # 10 segments of 2 rows
    np.testing.assert_array_equal(groups, np.repeat(np.arange(10), 2))
    np.testing.assert_array_equal(folds, np.repeat(np.arange(10) % 5, 2))
    groups, folds = oof_groups(codes, 5, segments=1)  # one contiguous block per fold
    np.testing.assert_array_equal(folds, np.repeat(np.arange(5), 4))
    two = np.repeat([0, 1], 10)
    groups, folds = oof_groups(two, 5)  # 2 runs: 2 folds, one run each (as DBMM)
    np.testing.assert_array_equal(groups, two)
    fold_of_run = [np.unique(folds[two == r]).tolist() for r in (0, 1)]
    assert sorted(fold_of_run) == [[0], [1]]
    many = np.repeat(np.arange(6), 3)
    groups, folds = oof_groups(many, 5)
    np.testing.assert_array_equal(groups, many)
    for r in range(6):  # a run is never split between folds
        assert len(np.unique(folds[many == r])) == 1


def test_forward_backward_equals_brute_force() -> None:
    rng = np.random.default_rng(1)
    k, m = 2, 5
    e = rng.random((m, k)) + 0.1
    trans = np.array([[0.8, 0.2], [0.3, 0.7]])
    init = np.array([0.6, 0.4])
    joint = np.zeros((m, k))
    for path in itertools.product(range(k), repeat=m):
        p = init[path[0]] * e[0, path[0]]
        for t in range(1, m):
            p *= trans[path[t - 1], path[t]] * e[t, path[t]]
        for t in range(m):
            joint[t, path[t]] += p
    expected = joint / joint.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(forward_backward(e, trans, init), expected, rtol=1e-10)
    # the last row of a run is the filtered posterior; runs never mix
    runs = np.array([0, 0, 1, 1, 1])
    sm = forward_backward(e, trans, init, runs)
    filt = hmm_forward(e, trans, init, runs)
    np.testing.assert_allclose(sm[[1, 4]], filt[[1, 4]], rtol=1e-12)
    np.testing.assert_allclose(sm[:2], forward_backward(e[:2], trans, init), rtol=1e-12)


# ---- estimator ---------------------------------------------------------------------------------
def test_fit_learns_every_part_and_outputs_are_consistent() -> None:
    X, y, runs = markov_runs(n_runs=4, length=150)
    model = learned().fit(X, y, runs)
    assert model.weights_.shape == (2,) and model.weights_.sum() == pytest.approx(1.0)
    assert 0.02 <= model.tau_ <= 1.0
    np.testing.assert_allclose(model.transmat_.sum(axis=1), 1.0)
    assert np.all(np.diag(model.transmat_) > 0.8)  # sticky chain, stay 0.95
    mixture = model.mixture_proba(X)
    emit = scaled_likelihood(mixture, model.class_prior_, model.tau_)
    post = model.predict_proba(X, runs)
    np.testing.assert_allclose(
        post, hmm_forward(emit, model.transmat_, model.class_prior_, runs), rtol=1e-12
    )
    pred = model.predict(X, runs)
    np.testing.assert_array_equal(
        pred, model.classes_[np.argmax(np.log(post) + model.offsets_, axis=1)]
    )
    assert set(model.oof_scores_) == {
        "mixture_logloss", "filter_logloss", "fbar_argmax", "fbar_offsets", "rows_scored",
    }  # fmt: skip
    assert model.oof_scores_["fbar_offsets"] >= model.oof_scores_["fbar_argmax"]
    # the filter helps on sticky runs: out of fold and on new data
    assert model.oof_scores_["filter_logloss"] < model.oof_scores_["mixture_logloss"]
    Xt, yt, rt = markov_runs(n_runs=2, length=150, seed=7)
    static = learned(transitions="none").fit(X, y, runs)
    f_full = macro_f(yt, model.predict(Xt, rt), 3)
    assert f_full > macro_f(yt, static.predict(Xt, rt), 3) + 0.05


def test_switches_turn_each_part_off() -> None:
    X, y, runs = markov_runs(n_runs=3, length=120)
    none = learned(transitions="none", decision="argmax").fit(X, y, runs)
    np.testing.assert_allclose(none.predict_proba(X, runs), none.mixture_proba(X), rtol=1e-9)
    np.testing.assert_array_equal(none.offsets_, 0.0)
    np.testing.assert_array_equal(
        none.predict(X, runs), none.classes_[none.mixture_proba(X).argmax(axis=1)]
    )
    assert none.tau_ == 1.0
    np.testing.assert_allclose(learned(weighting="uniform").fit(X, y, runs).weights_, 0.5)
    ent = learned(weighting="entropy").fit(X, y, runs)
    w_b = ent.entropies_[1] / ent.entropies_.sum()  # eq. 5 for two classifiers
    np.testing.assert_allclose(ent.weights_, [w_b, 1 - w_b])
    fixed = learned(weighting="fixed", weights=[3, 1], tempering=0.5).fit(X, y, runs)
    np.testing.assert_allclose(fixed.weights_, [0.75, 0.25])
    assert fixed.tau_ == 0.5


def test_tempering_criteria_optimise_what_they_say() -> None:
    X, y, runs = markov_runs(n_runs=4, length=150, noise=2.5)
    by_f = learned(tempering="fbar").fit(X, y, runs)
    by_ll = learned(tempering="logloss").fit(X, y, runs)
    assert by_f.tau_ in np.round(np.arange(0.1, 1.01, 0.1), 2)
    assert by_ll.oof_scores_["filter_logloss"] <= by_f.oof_scores_["filter_logloss"] + 1e-4
    assert by_f.oof_scores_["fbar_offsets"] >= by_ll.oof_scores_["fbar_offsets"] - 1e-9


@pytest.mark.parametrize(
    "params, match",
    [
        ({"weighting": "max"}, "weighting"),
        ({"weights": [1, 1]}, "fixed"),
        ({"transitions": "dwell"}, "transitions"),
        ({"decision": "bayes"}, "decision"),
        ({"tempering": 0.0}, "tempering"),
        ({"tempering": "auto"}, "tempering"),
        ({"transition_smoothing": -1}, "transition_smoothing"),
        ({"cv": 1}, "cv"),
        ({"oof_segments": 0}, "oof_segments"),
    ],
)
def test_bad_parameters(params, match) -> None:
    X, y, runs = markov_runs(n_runs=2, length=30)
    with pytest.raises(ModelError, match=match):
        learned(**params).fit(X, y, runs)


def test_out_of_fold_posteriors_come_from_filtered_held_out_blocks() -> None:
    # one run: the folds are contiguous blocks, so the held-out posteriors are filtered in time
    X, y, _ = markov_runs(n_runs=1, length=400)
    a = learned().fit(X, y)
    b = learned().fit(X, y)
    assert a.tau_ == b.tau_ and np.array_equal(a.offsets_, b.offsets_)  # deterministic
    assert a.oof_scores_["filter_logloss"] < a.oof_scores_["mixture_logloss"]


def test_rows_of_a_class_missing_from_their_training_fold_are_not_scored() -> None:
    X, y, _ = markov_runs(n_runs=1, length=400)
    y = y.copy()
    y[:40] = 3  # class 3 only in the first block: its fold never saw it
    X = X.copy()
    X[:40] += 1.0
    model = learned(cv=5, oof_segments=1).fit(X, y)
    assert model.oof_scores_["rows_scored"] == 360
    assert np.all(np.isfinite(model.offsets_)) and model.oof_scores_["mixture_logloss"] < 5


def test_batch_equals_online_and_online_predict_uses_offsets() -> None:
    X, y, runs = markov_runs(n_runs=3, length=100)
    model = learned().fit(X, y, runs)
    model.offsets_ = np.array([0.0, 1.5, -0.5])  # make the decision rule visible
    batch = model.predict_proba(X, runs)
    labels = model.predict(X, runs)
    mix = model.mixture_proba(X)
    filt = model.online()
    for r in np.unique(runs):
        rows = np.flatnonzero(runs == r)
        filt.reset()
        fused = np.array([filt.update_mixture(mix[i]) for i in rows])
        np.testing.assert_array_equal(fused, batch[rows])
        filt.reset()
        out, got = [], []
        for i in rows:
            out.append(filt.update(X[i]))
            got.append(filt.predict())
        np.testing.assert_allclose(np.array(out), batch[rows], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(got, labels[rows])
    filt.reset()
    with pytest.raises(ModelError, match="at least one update"):
        filt.predict()
    # callers holding the posteriors get predict's labels
    np.testing.assert_array_equal(model.decide(batch), labels)
    with pytest.raises(ModelError, match="shape"):
        model.decide(batch[:, :2])
    dbmm = DBMMClassifier(bases()).fit(X, y, runs)
    p = dbmm.predict_proba(X, runs)
    np.testing.assert_array_equal(dbmm.decide(p), dbmm.predict(X, runs))


def test_smoother_is_opt_in_and_non_causal() -> None:
    X, y, runs = markov_runs(n_runs=2, length=150)
    model = learned().fit(X, y, runs)
    causal = model.predict_proba(X, runs)
    smooth = model.predict_proba(X, runs, smooth=True)
    np.testing.assert_array_equal(model.smooth_proba(X, runs), smooth)
    assert not np.allclose(causal, smooth)
    last = [np.flatnonzero(runs == r)[-1] for r in np.unique(runs)]
    np.testing.assert_allclose(smooth[last], causal[last], rtol=1e-10)
    # changing a later scan changes the smoothed, not the filtered, posterior of earlier ones
    X2 = X.copy()
    X2[100] += 3.0
    np.testing.assert_array_equal(model.predict_proba(X2, runs)[:100], causal[:100])
    assert not np.allclose(model.predict_proba(X2, runs, smooth=True)[:100], smooth[:100])
    assert model.predict(X, runs, smooth=True).shape == (X.shape[0],)


def test_preset_has_three_svms_and_trees_and_fits_on_50_features_cues_and_horizon() -> None:
    rng = np.random.default_rng(0)
    y = np.repeat(np.array(["corridor", "doorway", "room"]), 40)
    X = rng.normal(size=(y.size, 110)) + (y == "room")[:, None] * 1.0
    X[:, 45] += (y == "doorway") * 2.0
    runs = np.repeat(["a", "b", "c"], 40)
    model = make_model("dbmm-learned", random_state=0)
    assert [(s[0], s[2]) for s in model.estimators] == [
        ("svm_b", "B"), ("svm_p", "P"), ("svm_bp", "BP"), ("gbt", "HC"),
    ]  # fmt: skip
    model.fit(X, y, runs)
    assert model.predict(X, runs).shape == (y.size,)


# ---- model selection with runs (issue: a test fold treated as one run) -------------------------
def test_grid_search_routes_runs_to_fit_split_and_scoring() -> None:
    X, y, runs = markov_runs(n_runs=4, length=80)
    seen: list[object] = []

    def metric(y_true, y_pred):
        return float(np.mean(y_true == y_pred))

    class Spy(RunScorer):
        def __call__(self, estimator, X, y, runs=None):
            seen.append(runs)
            return super().__call__(estimator, X, y, runs=runs)

    with sklearn.config_context(enable_metadata_routing=True):
        for model, scoring in (
            (learned(cv=2), Spy(metric)),
            (DBMMClassifier(bases(), cv=2), None),  # the models' score() takes runs
        ):
            model.set_fit_request(runs=True).set_score_request(runs=True)
            grid = GridSearchCV(
                model, {"transition_smoothing": [0.5, 2.0]} if scoring else {"alpha": [0.1, 0.3]},
                cv=GroupKFold(2), scoring=scoring,
            )  # fmt: skip
            grid.fit(X, y, runs=runs, groups=runs)
            assert grid.best_estimator_.n_features_in_ == 6
    # every scored test fold held 2 whole runs, and got them
    assert len(seen) == 4 and all(len(np.unique(r)) == 2 for r in seen)
    # the model's score equals accuracy with runs
    m = learned().fit(X, y, runs)
    assert m.score(X, y, runs=runs) == pytest.approx(np.mean(m.predict(X, runs) == y))


# ---- online input validation (issue 12 item 6) -------------------------------------------------
@pytest.mark.parametrize("kind", ["dbmm", "hmm", "learned"])
def test_bad_online_input_raises_and_leaves_the_state_unchanged(kind: str) -> None:
    X, y, runs = markov_runs(n_runs=2, length=60)
    model = {
        "dbmm": DBMMClassifier(bases(), time_slice=2),
        "hmm": HMMClassifier(bases()),
        "learned": learned(),
    }[kind].fit(X, y, runs)
    mix = model.mixture_proba(X)
    ref = model.online()
    expected = [ref.update_mixture(mix[i]) for i in range(5)]
    filt = model.online()
    for i in range(3):
        filt.update_mixture(mix[i])
    bad_mixtures = [
        np.array([np.nan, 0.5, 0.5]),
        np.array([0.5, -0.1, 0.6]),
        np.zeros(3),
        np.array([np.inf, 0.0, 0.0]),
    ]
    for bad in bad_mixtures:
        with pytest.raises(ModelError, match="finite probabilities"):
            filt.update_mixture(bad)
    with pytest.raises(ModelError, match="shape"):
        filt.update_mixture(np.ones(4) / 4)
    with pytest.raises(ModelError, match="numbers"):
        filt.update_mixture(["a", "b", "c"])
    x_bad = X[3].copy()
    x_bad[4] = np.nan
    with pytest.raises(ModelError, match=r"non-finite features at columns \[4\]"):
        filt.update(x_bad)
    assert filt.n_steps == 3
    np.testing.assert_array_equal(filt.posterior, expected[2])
    got = [filt.update_mixture(mix[i]) for i in (3, 4)]
    np.testing.assert_array_equal(got, expected[3:])


def test_save_load_round_trip_keeps_every_learned_part(tmp_path) -> None:
    from placelab.models import load_model, save_model

    X, y, runs = markov_runs(n_runs=3, length=80)
    model = learned().fit(X, y, runs)
    path = save_model(model, tmp_path / "learned.skops", {"class_names": [0, 1, 2]})
    loaded, meta = load_model(path)
    assert isinstance(loaded, LearnedDBMMClassifier) and meta == {"class_names": [0, 1, 2]}
    for attr in ("weights_", "transmat_", "offsets_", "class_prior_"):
        np.testing.assert_array_equal(getattr(loaded, attr), getattr(model, attr))
    assert loaded.tau_ == model.tau_
    np.testing.assert_array_equal(loaded.predict_proba(X, runs), model.predict_proba(X, runs))
    np.testing.assert_array_equal(loaded.predict(X, runs), model.predict(X, runs))
    np.testing.assert_array_equal(loaded.smooth_proba(X, runs), model.smooth_proba(X, runs))


def test_transitions_per_metre_follow_the_log_spacing() -> None:
    """Fitted with the metres between rows, the filter at the training spacing is the per-scan
    filter, and a log with 5x the spacing is filtered with the 5-step matrix."""
    X, y, runs = markov_runs(n_runs=4, length=150)
    steps = np.full(y.shape[0], 0.1)
    model = learned(random_state=0).fit(X, y, runs, steps=steps)
    assert model.step_length_ == pytest.approx(0.1)
    per_scan = model.predict_proba(X, runs)
    np.testing.assert_allclose(model.predict_proba(X, runs, steps=steps), per_scan, atol=1e-9)
    five = np.linalg.matrix_power(model.transmat_, 5)
    np.testing.assert_allclose(model.transition_matrices(np.array([0.5]))[0], five, atol=1e-9)
    sparse = model.predict_proba(X, runs, steps=np.full(y.shape[0], 0.5))
    assert not np.allclose(sparse, per_scan)
    filt = model.online()
    got = [filt.update(x, 0.5) for x in X[runs == runs[0]][:20]]
    np.testing.assert_allclose(got, sparse[runs == runs[0]][:20], atol=1e-12)
    with pytest.raises(ModelError, match="step must be"):
        filt.update(X[0], -1.0)
    plain = learned(random_state=0).fit(X, y, runs)  # no steps: per scan, steps ignored
    assert plain.step_length_ is None
    np.testing.assert_array_equal(
        plain.predict_proba(X, runs, steps=steps), plain.predict_proba(X, runs)
    )


def test_a_member_set_to_drop_is_left_out_of_the_fit() -> None:
    X, y, runs = markov_runs(seed=2)
    full = learned(random_state=0).fit(X, y, runs=runs)
    one = learned(random_state=0).set_params(nb_b="drop").fit(X, y, runs=runs)
    assert full.names_ == ["lr_a", "nb_b"] and one.names_ == ["lr_a"]
    assert len(one.weights_) == 1
    assert one.predict_proba(X, runs=runs).shape == full.predict_proba(X, runs=runs).shape
    # dropping is a parameter like any other: the estimator list itself is kept
    assert one.get_params()["nb_b"] == "drop"
    with pytest.raises(ModelError, match="expected at least one"):
        learned().set_params(lr_a="drop", nb_b="drop").fit(X, y, runs=runs)
