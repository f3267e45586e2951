"""Tempering per metre (``LearnedDBMMClassifier(temper_per="metre")``): the exponent of a scan
follows the metres since the previous one, so a log recorded with sparse scans (one per
0.67 m, the radish Intel log) is not discounted as if its scans were 0.14 m apart."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from sklearn.linear_model import LogisticRegression
from sklearn.naive_bayes import GaussianNB

from placelab.models import LearnedDBMMClassifier, ModelError
from placelab.models.fusion import step_tempering
from placelab.models.learned import scaled_likelihood
from test_models_dbmm import markov_runs


def learned(**kw) -> LearnedDBMMClassifier:
    bases = [("lr_a", LogisticRegression(), [0, 1, 2]), ("nb_b", GaussianNB(), [3, 4, 5])]
    return LearnedDBMMClassifier(bases, random_state=0, **kw)


# ---- the exponents -----------------------------------------------------------------------------
def test_step_tempering_at_the_unit_below_it_and_unknown_steps() -> None:
    # steps shorter than the training mean step (a turn on the spot) keep tau
    got = step_tempering(0.7, np.array([0.14, 0.0, 0.05, np.nan, 0.28]), 0.14, 5)
    np.testing.assert_allclose(got, [0.7, 0.7, 0.7, 0.7, 1 - 0.3**2], atol=1e-12)
    # no tempering stays none; a model without a unit (fitted without steps) keeps tau
    np.testing.assert_array_equal(step_tempering(1.0, np.array([0.0, 3.0]), 0.1, 2), [1.0, 1.0])
    np.testing.assert_array_equal(step_tempering(0.4, np.array([0.0, 3.0]), None, 2), [0.4, 0.4])
    np.testing.assert_array_equal(step_tempering(0.4, None, 0.1, 3), [0.4, 0.4, 0.4])


def test_step_tempering_refuses_bad_steps() -> None:
    with pytest.raises(ModelError, match=r"shape \(3,\)"):
        step_tempering(0.5, np.zeros(2), 0.1, 3)
    with pytest.raises(ModelError, match=">= 0 metres"):
        step_tempering(0.5, np.array([0.1, -0.2]), 0.1, 2)


@given(
    tau=st.floats(0.05, 0.95),
    unit=st.floats(0.01, 2.0),
    d=st.lists(st.floats(0.0, 10.0), min_size=2, max_size=20),
)
def test_step_tempering_grows_with_the_metres_and_stays_in_0_1(
    tau: float, unit: float, d: list[float]
) -> None:
    steps = np.sort(np.asarray(d))
    t = step_tempering(tau, steps, unit, steps.size)
    assert np.all(np.diff(t) >= -1e-12)
    assert np.all((t >= tau - 1e-12) & (t <= 1.0))
    # above the unit the shared part of two scans decays as exp(-d / l): two steps of d are
    # one of 2 d
    steps = unit + steps
    two = 1 - (1 - step_tempering(tau, steps, unit, steps.size)) ** 2
    np.testing.assert_allclose(step_tempering(tau, 2 * steps, unit, steps.size), two, atol=1e-9)


# ---- the estimator -----------------------------------------------------------------------------
def test_metre_tempering_discounts_sparse_scans_less_and_online_equals_batch() -> None:
    X, y, runs = markov_runs(n_runs=4, length=150)
    steps = np.full(y.shape[0], 0.1)
    metre = learned(tempering=0.5).fit(X, y, runs, steps=steps)
    scan = learned(tempering=0.5, temper_per="scan").fit(X, y, runs, steps=steps)
    assert metre.get_params()["temper_per"] == "metre" and metre.tau_ == scan.tau_ == 0.5
    # at the training spacing both filters are the same
    np.testing.assert_allclose(
        metre.predict_proba(X, runs, steps=steps), scan.predict_proba(X, runs, steps=steps),
        atol=1e-9,
    )  # fmt: skip
    # 0.5 m apart: every scan's exponent is 1 - 0.5 ** 5, the per-scan model keeps 0.5
    sparse = np.where(np.arange(y.size) % 7 == 0, np.nan, 0.5)
    m = metre.mixture_proba(X)
    want = scaled_likelihood(m, metre.class_prior_, np.where(np.isnan(sparse), 0.5, 1 - 0.5**5))
    np.testing.assert_allclose(metre._emission(m, sparse), want, atol=1e-12)
    np.testing.assert_allclose(
        scan._emission(m, sparse), scaled_likelihood(m, scan.class_prior_, 0.5), atol=1e-12
    )
    # the evidence of each sparse scan counts more: the posterior of the true class is
    # higher on average (the mixture is informative about y)
    p_metre = metre.predict_proba(X, runs, steps=sparse)[np.arange(y.size), y]
    p_scan = scan.predict_proba(X, runs, steps=sparse)[np.arange(y.size), y]
    assert p_metre.mean() > p_scan.mean()
    # online with the same steps gives the batch numbers; a lag of 0 is the filter
    first = runs == runs[0]
    filt = metre.online()
    got = [
        filt.update(x, None if np.isnan(d) else float(d))
        for x, d in zip(X[first], sparse[first], strict=True)
    ]
    batch = metre.predict_proba(X, runs, steps=sparse)
    np.testing.assert_allclose(got, batch[first], atol=1e-12)
    np.testing.assert_allclose(
        metre.lagged_proba(X, runs, steps=sparse, lag_m=0.0), batch, atol=1e-12
    )


def test_a_model_saved_before_temper_per_tempers_per_scan() -> None:
    X, y, runs = markov_runs(n_runs=3, length=100)
    steps = np.full(y.shape[0], 0.1)
    model = learned(tempering=0.5).fit(X, y, runs, steps=steps)
    sparse = np.full(y.shape[0], 0.5)
    new = model.predict_proba(X, runs, steps=sparse)
    del model.temper_per  # what a file written before the parameter existed holds
    assert model.get_params()["temper_per"] == "scan"
    old = model.predict_proba(X, runs, steps=sparse)
    m = model.mixture_proba(X)
    np.testing.assert_allclose(
        model._emission(m, sparse), scaled_likelihood(m, model.class_prior_, 0.5), atol=1e-12
    )
    assert not np.allclose(new, old)


def test_temper_per_is_validated() -> None:
    X, y, runs = markov_runs(n_runs=2, length=60)
    with pytest.raises(ValueError, match="temper_per"):
        learned(temper_per="second").fit(X, y, runs)
