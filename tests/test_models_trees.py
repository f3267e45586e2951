"""The boosted-trees member (placelab.models.trees): the flat trees give scikit-learn's
probabilities, it saves and loads, and it plugs into the learned DBMM and its online filter."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.ensemble import HistGradientBoostingClassifier

from placelab.models import BoostedTreesClassifier, load_model, make_model, save_model
from placelab.models.trees import FlatTrees, raw_to_proba


def data(k: int, m: int = 400, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(m, 6))
    y = np.digitize(X[:, 0] + 0.5 * X[:, 1] + 0.3 * rng.normal(size=m), np.linspace(-1, 1, k - 1))
    return X, np.asarray([f"c{v}" for v in y])


@pytest.mark.parametrize("k", [2, 3, 4])
def test_flat_trees_equal_sklearn(k: int) -> None:
    X, y = data(k)
    sk = HistGradientBoostingClassifier(
        max_iter=20,
        max_leaf_nodes=7,
        min_samples_leaf=40,
        l2_regularization=1.0,
        early_stopping=False,
        random_state=0,
    ).fit(X, y)  # the member's own defaults for the rest
    Xq = np.random.default_rng(5).normal(size=(50, 6))
    np.testing.assert_allclose(raw_to_proba(FlatTrees.from_sklearn(sk).raw(Xq)),
                               sk.predict_proba(Xq), atol=1e-9)  # fmt: skip
    ours = BoostedTreesClassifier(max_iter=20, max_leaf_nodes=7, random_state=0).fit(X, y)
    assert ours.classes_.tolist() == sk.classes_.tolist()
    np.testing.assert_allclose(ours.predict_proba(Xq), sk.predict_proba(Xq), atol=1e-9)


def test_class_weight_and_max_features_are_sklearns() -> None:
    # a rare class (the doorways of a drive): "balanced" weights as the boosting's own
    # class_weight, combined with the caller's sample weights, and feature subsampling
    X, y = data(3, m=500)
    y = np.where((y == "c2") & (np.arange(500) % 4 > 0), "c1", y)  # c2 rare
    sw = np.random.default_rng(1).uniform(0.5, 2.0, size=500)
    kw = dict(max_iter=20, max_leaf_nodes=7, min_samples_leaf=40, l2_regularization=1.0)
    sk = HistGradientBoostingClassifier(
        **kw, class_weight="balanced", max_features=0.5, early_stopping=False, random_state=0
    ).fit(X, y, sample_weight=sw)
    ours = BoostedTreesClassifier(
        **kw, class_weight="balanced", max_features=0.5, random_state=0
    ).fit(X, y, sample_weight=sw)
    Xq = np.random.default_rng(5).normal(size=(50, 6))
    np.testing.assert_allclose(ours.predict_proba(Xq), sk.predict_proba(Xq), atol=1e-9)
    plain = BoostedTreesClassifier(**kw, random_state=0).fit(X, y)
    rare = y == "c2"
    assert ours.predict_proba(X)[rare, 2].mean() > plain.predict_proba(X)[rare, 2].mean()
    with pytest.raises(ValueError, match="class_weight"):
        BoostedTreesClassifier(class_weight="often").fit(X, y)


def test_a_file_written_before_class_weight_loads_with_the_defaults(tmp_path) -> None:
    X, y = data(3)
    est = BoostedTreesClassifier(max_iter=10).fit(X, y)
    old = est.__getstate__()
    del old["class_weight"], old["max_features"]  # as a model file of the previous version
    back = BoostedTreesClassifier.__new__(BoostedTreesClassifier)
    back.__setstate__(old)
    assert back.get_params()["class_weight"] is None
    assert back.get_params()["max_features"] == 1.0
    np.testing.assert_array_equal(back.predict_proba(X[:7]), est.predict_proba(X[:7]))


def test_save_load_and_bad_input(tmp_path) -> None:
    X, y = data(3)
    est = BoostedTreesClassifier(max_iter=10).fit(X, y)
    path = save_model(est, tmp_path / "t.skops", {})
    back, _ = load_model(path)
    np.testing.assert_array_equal(back.predict_proba(X[:7]), est.predict_proba(X[:7]))
    with pytest.raises(ValueError, match="features"):
        est.predict_proba(X[:, :4])


def test_member_of_the_learned_dbmm_online_equals_batch() -> None:
    rng = np.random.default_rng(2)
    X, y = data(3, m=600)
    X = np.column_stack([X, rng.normal(size=(600, 104))])  # the 50, 10 cues, the horizon 50
    model = make_model("dbmm-learned", random_state=0, gbt__max_iter=15)
    runs = np.repeat([0, 1, 2], 200)
    model.fit(X, y, runs=runs)
    assert "gbt" in model.names_
    batch = model.predict_proba(X[:30], runs=np.zeros(30))
    live = model.online()
    online = np.array([live.update(x) for x in X[:30]])
    np.testing.assert_allclose(online, batch, atol=1e-10)


def test_the_boosting_fits_on_one_openmp_thread_and_gives_the_same_trees(monkeypatch) -> None:
    # HGB spins its OpenMP threads while it waits, so on a machine with busy cores a fit on
    # every core took 2.5-4x as long (benchmarks/bench_trees_threads.py); the fit runs on
    # FIT_THREADS and the limit ends with it
    from threadpoolctl import threadpool_info

    from placelab.models import trees

    seen: list[list[int]] = []

    class Spy(HistGradientBoostingClassifier):
        def fit(self, X, y, sample_weight=None):  # type: ignore[no-untyped-def]
            seen.append([i["num_threads"] for i in threadpool_info() if i["user_api"] == "openmp"])
            return super().fit(X, y, sample_weight=sample_weight)

    X, y = data(3)
    before = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "openmp"]
    monkeypatch.setattr(trees, "HistGradientBoostingClassifier", Spy)
    one = BoostedTreesClassifier(max_iter=20, random_state=0).fit(X, y)
    assert seen and seen[0] and all(n == trees.FIT_THREADS == 1 for n in seen[0])
    assert [i["num_threads"] for i in threadpool_info() if i["user_api"] == "openmp"] == before
    monkeypatch.setattr(trees, "FIT_THREADS", None)  # OpenMP's own number of threads
    every = BoostedTreesClassifier(max_iter=20, random_state=0).fit(X, y)
    assert seen[1] == before
    assert one.trees_.keys() == every.trees_.keys()
    for name, arr in one.trees_.items():
        np.testing.assert_array_equal(arr, every.trees_[name])
