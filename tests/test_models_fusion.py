"""Hand-computed checks of spec eq. 4/5 (entropy weights) and eq. 3 (dynamic posterior)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placelab.models import ModelError, dynamic_posterior, entropy_weights, hmm_forward
from placelab.models.fusion import mean_entropy


def test_entropy_weights_by_hand() -> None:
    # H = (1, 3): sum 4; raw = (1 - 1/4, 1 - 3/4) = (0.75, 0.25), sum 1.
    np.testing.assert_allclose(entropy_weights([1.0, 3.0]), [0.75, 0.25])
    # H = (1, 2, 3): sum 6; raw = (5/6, 4/6, 3/6), sum 2 -> (5/12, 4/12, 3/12).
    np.testing.assert_allclose(entropy_weights([1.0, 2.0, 3.0]), [5 / 12, 4 / 12, 3 / 12])
    # equal entropies -> equal weights; one classifier -> 1; all zero -> uniform.
    np.testing.assert_allclose(entropy_weights([0.7, 0.7]), [0.5, 0.5])
    np.testing.assert_allclose(entropy_weights([0.4]), [1.0])
    np.testing.assert_allclose(entropy_weights([0.0, 0.0, 0.0]), [1 / 3] * 3)
    # a perfectly certain classifier next to an uncertain one takes all the weight (n = 2).
    np.testing.assert_allclose(entropy_weights([0.0, 0.5]), [1.0, 0.0])


def test_entropy_weights_rejects_bad_input() -> None:
    with pytest.raises(ModelError, match="finite"):
        entropy_weights([0.1, np.nan])
    with pytest.raises(ModelError, match="non-empty"):
        entropy_weights([])


@given(st.lists(st.floats(0.0, 5.0), min_size=1, max_size=6))
@settings(max_examples=50, deadline=None)
def test_entropy_weights_are_a_distribution_ordered_against_entropy(h: list[float]) -> None:
    w = entropy_weights(h)
    assert np.all(w >= -1e-15)
    assert w.sum() == pytest.approx(1.0)
    order = np.argsort(h, kind="stable")
    # lower entropy never gets a smaller weight
    assert np.all(np.diff(w[order]) <= 1e-12)


def test_mean_entropy_by_hand() -> None:
    p = np.array([[0.5, 0.5], [1.0, 0.0]])
    # rows: ln 2 and 0 (0 log 0 = 0 through the clip) -> mean ln2 / 2
    assert mean_entropy(p) == pytest.approx(np.log(2) / 2)


# Three steps, two classes: mixtures m_1..m_3.
M3 = np.array([[0.8, 0.2], [0.4, 0.6], [0.3, 0.7]])


def _norm(v: np.ndarray) -> np.ndarray:
    return v / v.sum()


def _s(p: np.ndarray, alpha: float) -> np.ndarray:
    return (1 - alpha) * p + alpha / p.size


def test_eq3_time_slice_0_is_the_static_mixture() -> None:
    np.testing.assert_allclose(dynamic_posterior(M3, time_slice=0, alpha=0.1), M3)


@pytest.mark.parametrize("alpha", [0.0, 0.2])
def test_eq3_time_slice_1_by_hand(alpha: float) -> None:
    p1 = M3[0]
    p2 = _norm(M3[1] * _s(p1, alpha))
    p3 = _norm(M3[2] * _s(p2, alpha))
    got = dynamic_posterior(M3, time_slice=1, alpha=alpha)
    np.testing.assert_allclose(got, [p1, p2, p3], rtol=1e-12)


def test_eq3_time_slice_1_numbers() -> None:
    # alpha = 0: p2 ∝ (0.4*0.8, 0.6*0.2) = (0.32, 0.12) -> (8/11, 3/11);
    # p3 ∝ (0.3*8/11, 0.7*3/11) ∝ (2.4, 2.1) -> (8/15, 7/15).
    got = dynamic_posterior(M3, time_slice=1, alpha=0.0)
    np.testing.assert_allclose(got[1], [8 / 11, 3 / 11], rtol=1e-12)
    np.testing.assert_allclose(got[2], [8 / 15, 7 / 15], rtol=1e-12)


@pytest.mark.parametrize("alpha", [0.0, 0.1])
def test_eq3_time_slice_2_by_hand(alpha: float) -> None:
    p1 = M3[0]
    p2 = _norm(M3[1] * _s(p1, alpha))  # only one previous posterior exists yet
    p3 = _norm(M3[2] * _s(p2, alpha) * _s(p1, alpha))
    got = dynamic_posterior(M3, time_slice=2, alpha=alpha)
    np.testing.assert_allclose(got, [p1, p2, p3], rtol=1e-12)


def test_eq3_empirical_prior_by_hand() -> None:
    prior = np.array([0.25, 0.75])
    alpha = 0.1
    p1 = _norm(prior * M3[0])
    p2 = _norm(prior * M3[1] * _s(p1, alpha))
    p3 = _norm(prior * M3[2] * _s(p2, alpha))
    got = dynamic_posterior(M3, time_slice=1, alpha=alpha, prior=prior)
    np.testing.assert_allclose(got, [p1, p2, p3], rtol=1e-12)


def test_alpha_zero_floors_and_alpha_lets_the_filter_recover() -> None:
    # 50 scans certain of class 0, then 50 certain of class 1 (exact zeros in the mixture).
    m = np.vstack([np.tile([1.0, 0.0], (50, 1)), np.tile([0.0, 1.0], (50, 1))])
    hard = dynamic_posterior(m, time_slice=1, alpha=0.0)
    assert np.all(np.isfinite(hard))
    # The 1e-12 floors meet: the first scan of the second block is a tie, the next flips.
    np.testing.assert_allclose(hard[50], [0.5, 0.5])
    assert hard[51, 1] > 0.99
    # with smoothing the filter follows the very first contradicting scan
    soft = dynamic_posterior(m, time_slice=1, alpha=0.1)
    assert soft[50, 1] > 0.99


def test_reset_at_run_boundaries_and_interleaved_runs() -> None:
    rng = np.random.default_rng(1)
    a = rng.dirichlet([1, 1, 1], size=7)
    b = rng.dirichlet([1, 1, 1], size=5)
    pa = dynamic_posterior(a, time_slice=2, alpha=0.1)
    pb = dynamic_posterior(b, time_slice=2, alpha=0.1)
    # concatenated: the first row of run b equals its mixture row (filter restarted)
    both = dynamic_posterior(np.vstack([a, b]), ["a"] * 7 + ["b"] * 5, time_slice=2, alpha=0.1)
    np.testing.assert_array_equal(both, np.vstack([pa, pb]))
    np.testing.assert_allclose(both[7], b[0] / b[0].sum(), rtol=1e-12)
    # interleaved rows: each run is filtered in its own row order
    perm = rng.permutation(12)
    runs = np.array(["a"] * 7 + ["b"] * 5)
    stacked = np.vstack([a, b])
    # keep each run's internal order while interleaving: sort perm within each run
    rows = np.empty(12, dtype=int)
    for r in ("a", "b"):
        slots = np.sort(perm[runs == r])
        rows[slots] = np.flatnonzero(runs == r)
    inter = dynamic_posterior(stacked[rows], runs[rows], time_slice=2, alpha=0.1)
    np.testing.assert_array_equal(inter, both[rows])
    # without runs the same rows are one run and differ
    assert not np.allclose(dynamic_posterior(np.vstack([a, b]), time_slice=2)[7], both[7])


def test_long_run_with_exact_zeros_stays_finite() -> None:
    # a long run with exact zeros, the hard case for a product of probabilities (the speed of
    # the filter is measured by benchmarks/bench_online.py, not here)
    rng = np.random.default_rng(2)
    m = rng.dirichlet([0.2] * 4, size=200_000)
    m[::7] = [1.0, 0.0, 0.0, 0.0]
    post = dynamic_posterior(m, time_slice=3, alpha=0.0)
    assert np.all(np.isfinite(post))
    np.testing.assert_allclose(post.sum(axis=1), 1.0, rtol=1e-12)


def test_bad_filter_parameters() -> None:
    with pytest.raises(ModelError, match="alpha"):
        dynamic_posterior(M3, alpha=1.0)
    with pytest.raises(ModelError, match="time_slice"):
        dynamic_posterior(M3, time_slice=-1)
    with pytest.raises(ModelError, match="runs"):
        dynamic_posterior(M3, runs=[0, 1])


def test_hmm_forward_by_hand() -> None:
    a = np.array([[0.9, 0.1], [0.2, 0.8]])
    init = np.array([0.5, 0.5])
    e = M3
    f1 = _norm(init * e[0])
    f2 = _norm(e[1] * (a.T @ f1))
    f3 = _norm(e[2] * (a.T @ f2))
    np.testing.assert_allclose(hmm_forward(e, a, init), [f1, f2, f3], rtol=1e-12)
    # a second run restarts from init
    got = hmm_forward(np.vstack([e, e]), a, init, runs=[0, 0, 0, 1, 1, 1])
    np.testing.assert_allclose(got[3:], [f1, f2, f3], rtol=1e-12)


@pytest.mark.parametrize("alpha", [0.0, 0.3])
def test_eq3_with_t1_is_a_forward_filter_with_smoothed_identity_transitions(alpha: float) -> None:
    # s(p) = (1 - alpha) p + alpha/K = A^T p for A = (1 - alpha) I + alpha/K: the two kernels
    # must agree (docs/models.md relates DBMM and the HMM baseline this way).
    rng = np.random.default_rng(4)
    m = rng.dirichlet([1, 1, 1, 1], size=40)
    k = 4
    a = (1 - alpha) * np.eye(k) + alpha / k
    runs = np.repeat([0, 1], 20)
    np.testing.assert_allclose(
        hmm_forward(m, a, np.full(k, 1 / k), runs),
        dynamic_posterior(m, runs, time_slice=1, alpha=alpha),
        rtol=1e-10,
    )


# ---- transitions per metre ------------------------------------------------------------------
def test_generator_reproduces_the_counted_matrix_at_the_training_step() -> None:
    from placelab.models.fusion import step_transmats, transition_generator

    a = np.array([[0.95, 0.04, 0.01], [0.10, 0.85, 0.05], [0.02, 0.03, 0.95]])
    g = transition_generator(a, 0.15)
    assert g is not None
    mats = step_transmats(g, np.array([0.15, 0.30, 0.0, np.nan]), a)
    np.testing.assert_allclose(mats[0], a, atol=1e-9)  # one training step: the counted matrix
    np.testing.assert_allclose(mats[1], a @ a, atol=1e-9)  # twice the distance: two steps
    np.testing.assert_allclose(mats[2], np.eye(3), atol=1e-12)  # standing still: no change
    np.testing.assert_array_equal(mats[3], a)  # unknown step: the per-scan matrix
    assert transition_generator(a, 0.0) is None
    assert transition_generator(a, float("nan")) is None


def test_mean_step_ignores_run_starts_and_unknown_steps() -> None:
    from placelab.models.fusion import mean_step

    codes = np.array([0, 0, 0, 1, 1])
    steps = np.array([9.0, 0.2, 0.4, 7.0, np.nan])
    assert mean_step(steps, codes) == pytest.approx(0.3)
    assert np.isnan(mean_step(np.full(5, np.nan), codes))
    with pytest.raises(ModelError, match=">= 0"):
        mean_step(np.array([0.0, -1.0, 0.1, 0.0, 0.1]), codes)


def test_hmm_forward_with_one_matrix_per_row_equals_the_shared_matrix() -> None:
    rng = np.random.default_rng(3)
    e = rng.dirichlet(np.ones(3), size=20)
    a = np.array([[0.9, 0.05, 0.05], [0.1, 0.8, 0.1], [0.2, 0.2, 0.6]])
    runs = np.repeat([0, 1], 10)
    shared = hmm_forward(e, a, np.full(3, 1 / 3), runs)
    stacked = hmm_forward(e, np.repeat(a[None], 20, axis=0), np.full(3, 1 / 3), runs)
    np.testing.assert_allclose(stacked, shared, atol=1e-14)
    with pytest.raises(ModelError, match="transmat must be"):
        hmm_forward(e, np.ones((5, 3, 3)), np.full(3, 1 / 3), runs)


def _generator(k: int, seed: int) -> np.ndarray:
    """A random rate matrix (K, K): off-diagonal rates >= 0, rows summing to 0."""
    rates = np.random.default_rng(seed).uniform(0.0, 0.5, size=(k, k))
    np.fill_diagonal(rates, 0.0)
    return rates - np.diag(rates.sum(axis=1))


@pytest.mark.parametrize("seed", range(5))
def test_generator_exp_equals_scipy_expm(seed: int) -> None:
    from scipy.linalg import expm

    from placelab.models.fusion import GeneratorExp

    g = _generator(4, seed)
    gexp = GeneratorExp(g)
    assert not gexp.exact
    d = np.array([0.0, 0.05, 0.67, 3.0, 12.0])
    want = np.stack([expm(g * x) for x in d])
    want = np.maximum(want, 0.0)
    want /= want.sum(axis=2, keepdims=True)
    np.testing.assert_allclose(gexp(d), want, atol=1e-12, rtol=0)
    np.testing.assert_allclose(gexp(d).sum(axis=2), 1.0, atol=1e-12)


def test_generator_exp_falls_back_to_expm_when_not_diagonalisable() -> None:
    from scipy.linalg import expm

    from placelab.models.fusion import GeneratorExp

    g = np.array([[-1.0, 1.0], [0.0, 0.0]])
    jordan = np.array([[-1.0, 1.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, 0.0]])
    for gen in (g, jordan):
        gexp = GeneratorExp(gen)
        want = np.maximum(expm(gen * 2.5), 0.0)
        np.testing.assert_allclose(gexp(np.array([2.5]))[0], want / want.sum(1, keepdims=True),
                                   atol=1e-12)  # fmt: skip
    assert GeneratorExp(jordan).exact
