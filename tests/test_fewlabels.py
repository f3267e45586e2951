"""Sample weights through PlaceClassifier.fit down to the estimators, and training on simulated
scans plus a few weighted real ones (docs/few-labels.md)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.neighbors import KNeighborsClassifier

from placelab.classifier import (
    ClassifierError,
    PlaceClassifier,
    fit_with_real,
    join_real,
    real_share_weights,
)
from placelab.models import ModelError, make_model
from placelab.models.base import CalibratedSVC, thin_rows, thin_weighted_rows
from placelab.models.fusion import count_transitions
from placelab.models.learned import (
    fbar_offsets,
    logloss_weights,
    macro_f,
    weighted_transitions,
)
from placelab.scan import ScanSet

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


def _data(m: int = 480, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(m, 110))  # the 50 features, the 10 cues, the horizon 50 (dbmm-learned)
    y = np.where(X[:, 0] + 0.5 * rng.normal(size=m) > 0, "corridor", "room")
    y[X[:, 1] > 1.3] = "doorway"
    runs = np.repeat(np.arange(4), m // 4)
    return X, y, runs


PRESETS = ["dbmm-learned", "dbmm", "hmm", "voting", "svm-b", "svm-bp"]


@pytest.mark.parametrize("name", PRESETS)
def test_unit_weights_change_nothing_and_heavy_rows_do(name: str) -> None:
    X, y, runs = _data()
    kw = {} if name.startswith("svm") else {"runs": runs}
    plain = make_model(name, random_state=0).fit(X, y, **kw).predict_proba(X, **kw)
    ones = make_model(name, random_state=0)
    ones.fit(X, y, sample_weight=np.ones(len(y)), **kw)
    np.testing.assert_array_equal(ones.predict_proba(X, **kw), plain)
    heavy = make_model(name, random_state=0)
    heavy.fit(X, y, sample_weight=np.where(runs == 3, 30.0, 1.0), **kw)
    assert np.abs(heavy.predict_proba(X, **kw) - plain).max() > 0.05


def test_learned_dbmm_weights_reach_prior_transitions_and_offsets() -> None:
    X, y, runs = _data()
    w = np.where(y == "doorway", 10.0, 1.0)
    m = make_model("dbmm-learned", random_state=0).fit(X, y, runs=runs, sample_weight=w)
    k = list(m.classes_).index("doorway")
    counts = np.array([(w * (y == c)).sum() for c in m.classes_])
    np.testing.assert_allclose(m.class_prior_, counts / counts.sum())
    assert m.class_prior_[k] > 0.3 > np.mean(y == "doorway")


def test_subset_solver_keeps_heavy_rows_and_unit_weights_match_scaled_c() -> None:
    X, y, _ = _data(600)
    a = CalibratedSVC(solver="subset", max_samples=200, random_state=0).fit(X, y)
    b = CalibratedSVC(solver="subset", max_samples=200, random_state=0)
    b.fit(X, y, sample_weight=np.ones(600))
    np.testing.assert_allclose(b.predict_proba(X), a.predict_proba(X), atol=1e-12)
    w = np.ones(600)
    w[590:] = 50.0  # ten "real" rows among many: every one is kept
    keep, stands = thin_weighted_rows(y, w, 200)
    assert set(range(590, 600)) <= set(keep.tolist())
    assert stands.sum() == pytest.approx(w.sum())


@given(st.lists(st.floats(0.1, 20.0), min_size=5, max_size=80), st.integers(2, 40))
@settings(max_examples=60, deadline=None)
def test_weighted_thinning_accounts_for_every_row(weights: list[float], n: int) -> None:
    w = np.asarray(weights)
    y = np.arange(w.size) % 3
    keep, stands = thin_weighted_rows(y, w, n)
    assert np.all(np.diff(keep) > 0) and keep[0] == 0
    assert set(np.unique(y[keep])) == set(np.unique(y))
    assert stands.sum() == pytest.approx(w.sum())
    if w.size > n:
        unit_keep, _ = thin_weighted_rows(y, np.ones(w.size), n)
        np.testing.assert_array_equal(unit_keep, thin_rows(y, n))


@given(st.lists(st.integers(1, 4), min_size=6, max_size=40), st.integers(0, 2**31 - 1))
@settings(max_examples=50, deadline=None)
def test_integer_weights_equal_repeated_rows(counts: list[int], seed: int) -> None:
    # a row of weight w counts as w rows: in the F-measure, the offsets, the mixture weights
    rng = np.random.default_rng(seed)
    m, k = len(counts), 3
    y = rng.integers(0, k, size=m)
    y[:k] = np.arange(k)
    p = rng.dirichlet(np.ones(k), size=m)
    q = rng.dirichlet(np.ones(k), size=m)
    w = np.asarray(counts, dtype=float)
    rep = np.repeat(np.arange(m), counts)
    pred = np.argmax(p, axis=1)
    assert macro_f(y, pred, k, w) == pytest.approx(macro_f(y[rep], pred[rep], k))
    np.testing.assert_allclose(fbar_offsets(p, y, sample_weight=w), fbar_offsets(p[rep], y[rep]))
    np.testing.assert_allclose(
        logloss_weights([p, q], y, w), logloss_weights([p[rep], q[rep]], y[rep]), atol=1e-4
    )


def test_weighted_transitions_count_the_row_led_into() -> None:
    y = np.array([0, 0, 1, 1, 0, 2, 2])
    codes = np.array([0, 0, 0, 0, 1, 1, 1])
    np.testing.assert_allclose(
        weighted_transitions(y, codes, 3, 1.0, np.ones(7)), count_transitions(y, codes, 3, 1.0)
    )
    a = weighted_transitions(y, codes, 3, 0.0, np.array([1, 1, 5, 1, 1, 1, 1.0]))
    assert a[0, 1] == pytest.approx(5 / 7)  # from 0: to 0 (weight 1), 1 (5), 2 (1)


def test_a_model_that_cannot_take_weights_is_a_clear_error() -> None:
    X, y, runs = _data(120)
    with pytest.raises(ModelError, match=r"mlp .*cannot take sample weights"):
        make_model("dbmm-learned-rgbd", random_state=0).fit(
            X, y, runs=runs, sample_weight=np.ones(len(y))
        )
    scans = _scans(120)
    with pytest.raises(ClassifierError, match="KNeighborsClassifier cannot take sample weights"):
        PlaceClassifier(KNeighborsClassifier()).fit(scans, sample_weight=np.ones(len(scans)))


@pytest.mark.parametrize(
    ("weights", "match"),
    [(np.ones(5), r"shape \(120,\)"), (np.r_[np.ones(119), 0.0], "> 0"),
     (np.r_[np.ones(119), np.nan], "> 0")],
)  # fmt: skip
def test_bad_weights_name_what_was_received(weights: np.ndarray, match: str) -> None:
    with pytest.raises(ClassifierError, match=match):
        PlaceClassifier("svm-b").fit(_scans(120), sample_weight=weights)
    with pytest.raises(ModelError, match=match.replace("120", "120")):
        make_model("svm-b").fit(*_data(120)[:2], sample_weight=weights)


def _scans(m: int, seed: int = 0, labelled: slice | None = None) -> ScanSet:
    from placelab.sim import simulate_building

    s = simulate_building("compact", seed=seed, n_runs=1, scale=0.05, name=f"b{seed}")
    s = s.select(np.unique(np.linspace(0, len(s) - 1, m).astype(int)))  # every class
    if labelled is not None:
        names = np.asarray(s.label_names).astype(str).copy()
        keep = np.zeros(len(s), dtype=bool)
        keep[labelled] = True
        names[~keep] = ""
        s = s.with_labels(names, class_names=sorted(set(names[keep])))
    return s


def test_real_share_weights_give_the_real_scans_their_share() -> None:
    is_real = np.r_[np.zeros(900, bool), np.ones(100, bool)]
    lab = np.r_[np.ones(900, bool), np.ones(40, bool), np.zeros(60, bool)]
    w, w_real = real_share_weights(is_real, lab, 0.25)
    assert w_real == pytest.approx(0.25 * 900 / 40)
    assert w[is_real & lab].sum() == pytest.approx(0.25 * w[~is_real].sum())
    with pytest.raises(ClassifierError, match="no labelled scan"):
        real_share_weights(is_real, ~is_real, 0.25)
    with pytest.raises(ClassifierError, match="> 0"):
        real_share_weights(is_real, lab, 0.0)


def test_fit_with_real_counts_the_left_out_real_scans() -> None:
    sim = _scans(400, seed=1)
    real = _scans(200, seed=2, labelled=slice(50, 110))
    joined, mask = join_real(sim, real)
    assert mask.sum() == len(real) and len(set(joined.runs[mask]) & set(joined.runs[~mask])) == 0
    clf, mix = fit_with_real(
        PlaceClassifier(random_state=0), sim, real, real_share=0.5, balance="scan"
    )
    assert (mix.n_real, mix.n_real_labelled, mix.n_real_unlabelled) == (200, 60, 140)
    assert mix.weight_per_real_scan == pytest.approx(0.5 * int((sim.labels >= 0).sum()) / 60)
    assert clf.fit_report_.n_unlabelled == 140 + int((sim.labels < 0).sum())
    assert clf.predict(real).shape == (200,)


def test_pick_stretches_leave_a_gap_around_the_picked_scans() -> None:
    from bench_fewlabels import pick_stretches

    labelled = np.ones(900, dtype=bool)
    labelled[[5, 400]] = False
    rng = np.random.default_rng(0)
    for k in (25, 100, 200):
        picked, test = pick_stretches(labelled, k, rng, gap=10)
        assert picked.sum() == k and not (picked & test).any()
        assert not (picked & ~labelled).any()
        dist = np.abs(np.flatnonzero(test)[:, None] - np.flatnonzero(picked)[None, :]).min(1)
        assert dist.min() > 10
        starts = np.flatnonzero(picked & ~np.r_[False, picked[:-1]])
        assert len(starts) <= -(-k // 50) + 2  # a few stretches (a skipped unlabelled scan
        # inside a stretch splits it)


@pytest.mark.slow
@pytest.mark.shared
def test_the_learning_curve_bench_prints_a_row_per_k(
    datasets_raw: Path, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    # the script of docs/few-labels.md, at a tiny scale: every row it prints comes from here
    import bench_fewlabels
    import real_sets

    if not real_sets.REAL_SETS["intel"].available():
        pytest.skip("the Intel log or its labels are not on disk")
    rec = tmp_path / "few.json"
    bench_fewlabels.main([
        "--set", "intel", "--scale", "0.05", "--ks", "0,25", "--picks", "1", "--variants",
        "scan,class+align", "--no-real-only", "--record", str(rec),
    ])  # fmt: skip
    out = capsys.readouterr().out
    assert "== intel:" in out
    rows = [line.split() for line in out.splitlines()]
    assert any(r[:3] == ["25", "scan", "0.3"] for r in rows)
    assert any(r[:3] == ["25", "class+align", "0.3"] for r in rows)
    assert any(r[:2] == ["0", "scan+align"] for r in rows)
    from placelab.evaluation.results_page import read_result_tables

    (table,) = read_result_tables(rec)
    assert [r.key for r in table.rows] == [
        "intel k=0 scan",
        "intel k=0 scan+align",
        "intel k=25 scan",
        "intel k=25 class+align",
    ]


@pytest.mark.slow
@pytest.mark.shared
def test_the_alignment_bench_prints_batch_and_online_per_log(
    datasets_raw: Path, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    import bench_align
    import real_sets

    if not real_sets.REAL_SETS["fr101"].available():
        pytest.skip("the fr101 log or its labels are not on disk")
    bench_align.main(["--set", "fr101", "--record", str(tmp_path / "a.json")])
    out = capsys.readouterr().out
    for name in ("none", "batch standardise", "batch coral", "online standardise (100)"):
        assert f"  {name} " in out
    assert "online - batch" in out and "the running alignment step alone" in out


def test_class_balance_gives_each_real_class_the_share_of_its_simulated_class() -> None:
    is_real = np.r_[np.zeros(1000, bool), np.ones(100, bool)]
    lab = np.ones(1100, bool)
    names = np.array(
        ["corridor"] * 600 + ["room"] * 300 + ["doorway"] * 100  # simulated
        + ["corridor"] * 70 + ["room"] * 28 + ["doorway"] * 2  # the stretches a user labelled
    )  # fmt: skip
    w, w_max = real_share_weights(is_real, lab, 0.3, names=names, balance="class")
    for c, n_sim in (("corridor", 600), ("room", 300), ("doorway", 100)):
        rows = is_real & (names == c)
        assert w[rows].sum() == pytest.approx(0.3 * n_sim)  # each class its own share
    assert w_max == pytest.approx(0.3 * 100 / 2)  # two doorway scans weigh 15 each
    np.testing.assert_array_equal(w[~is_real], 1.0)
    # the class prior of the weighted set is the simulated one
    prior = {c: w[names == c].sum() / w.sum() for c in ("corridor", "room", "doorway")}
    assert prior == pytest.approx({"corridor": 0.6, "room": 0.3, "doorway": 0.1})
    # a real class the simulation lacks keeps the per-scan weight
    odd = names.copy()
    odd[-1] = "hall"
    w2, _ = real_share_weights(is_real, lab, 0.3, names=odd, balance="class")
    assert w2[-1] == pytest.approx(0.3 * 1000 / 100)
    with pytest.raises(ClassifierError, match="balance"):
        real_share_weights(is_real, lab, 0.3, names=names, balance="per-class")
    with pytest.raises(ClassifierError, match="names"):
        real_share_weights(is_real, lab, 0.3, balance="class")


def test_fit_with_real_aligned_fits_the_real_scans_where_classify_aligns_them() -> None:
    sim = _scans(400, seed=1)
    real = _scans(200, seed=2, labelled=slice(50, 110))
    # a real log whose ranges are all 20 % longer: the features move, the labels do not
    real = ScanSet(
        np.asarray(real.ranges) * 1.2, real.layout, range_min=real.range_min,
        range_max=real.range_max * 1.2, timestamps=real.timestamps, poses=real.poses,
        labels=real.labels, class_names=real.class_names, runs=real.runs,
    )  # fmt: skip
    from placelab.features import FeatureConfig, extract_features

    # the 50 features given, as bench_fewlabels and train give them; the model completes them
    # with its clearance cues, and every column it fits is aligned
    cfg = FeatureConfig(invalid_policy="range_max", range_cap=5.0)
    clf, mix = fit_with_real(
        PlaceClassifier(feature_config=cfg, random_state=0), sim, real, real_share=0.5,
        balance="class", align="standardise", sim_features=extract_features(sim, cfg),
        real_features=extract_features(real, cfg),
    )  # fmt: skip
    assert mix.align == "standardise" and mix.balance == "class"
    assert {c for c, _ in mix.class_weights} == set(np.asarray(real.label_names)[50:110])
    from placelab.classifier import FeatureStats, align_features

    xr = clf.feature_matrix(real)
    fitted = align_features(xr, FeatureStats.from_features(clf.feature_matrix(sim)), "standardise")
    # the model stores the simulated statistics the real log was aligned onto: the log
    # aligned by classify is the log the fit saw
    np.testing.assert_allclose(clf.aligned_features(xr, "standardise"), fitted)
    assert np.abs(fitted - xr).max() > 0.1  # and the alignment moved the features
    assert clf.predict_proba(real, align="standardise").shape == (200, len(clf.classes_))
    with pytest.raises(ClassifierError, match="standardise"):
        fit_with_real(PlaceClassifier(random_state=0), sim, real, align="coral")
