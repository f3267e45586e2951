"""Metrics against scikit-learn on known and random confusion matrices."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.metrics import accuracy_score, f1_score, precision_recall_fscore_support
from sklearn.metrics import confusion_matrix as sk_confusion

from placelab.evaluation import (
    EvaluationError,
    aggregate_metrics,
    calibration,
    classification_metrics,
    confusion_matrix,
    metrics_from_confusion,
)

NAMES = ["corridor", "room", "doorway", "hall"]


def _labels_from_confusion(cm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t, p = [], []
    for i in range(cm.shape[0]):
        for j in range(cm.shape[1]):
            t += [i] * int(cm[i, j])
            p += [j] * int(cm[i, j])
    return np.array(t, dtype=np.int64), np.array(p, dtype=np.int64)


def _check_against_sklearn(cm: np.ndarray) -> None:
    k = cm.shape[0]
    names = NAMES[:k]
    y_true, y_pred = _labels_from_confusion(cm)
    m = classification_metrics(y_true, y_pred, names)
    assert m.confusion.tolist() == sk_confusion(y_true, y_pred, labels=range(k)).tolist()
    assert m.accuracy == pytest.approx(100 * accuracy_score(y_true, y_pred))
    present = [i for i in range(k) if cm[i].sum() > 0]
    prec, rec, f1, sup = precision_recall_fscore_support(
        y_true, y_pred, labels=range(k), zero_division=0
    )
    for i, c in enumerate(names):
        pc = m.per_class[c]
        assert pc.precision == pytest.approx(100 * prec[i])
        assert pc.support == sup[i]
        if i in present:
            assert pc.recall == pytest.approx(100 * rec[i])
            assert pc.f_measure == pytest.approx(100 * f1[i])
        else:
            assert pc.recall is None and pc.f_measure is None
    f_bar = f1_score(y_true, y_pred, labels=present, average="macro", zero_division=0)
    assert m.f_bar == pytest.approx(100 * f_bar)


def test_known_confusion_matrix() -> None:
    cm = np.array([[50, 3, 2, 0], [4, 30, 6, 0], [1, 2, 7, 0], [5, 0, 0, 20]])
    _check_against_sklearn(cm)
    m = metrics_from_confusion(cm, NAMES)
    # corridor: P = 50/60, R = 50/55
    p, r = 50 / 60, 50 / 55
    assert m.per_class["corridor"].f_measure == pytest.approx(100 * 2 * p * r / (p + r))
    assert m.accuracy == pytest.approx(100 * 107 / 130)


def test_class_never_predicted_and_class_absent() -> None:
    # doorway never predicted (precision 0, F 0); hall absent (left out of F-bar).
    cm = np.array([[10, 2, 0, 0], [3, 9, 0, 0], [4, 1, 0, 0], [0, 0, 0, 0]])
    _check_against_sklearn(cm)
    m = metrics_from_confusion(cm, NAMES)
    assert m.per_class["doorway"].f_measure == 0.0
    assert m.per_class["hall"].recall is None


@settings(max_examples=60, deadline=None)
@given(
    st.integers(2, 4).flatmap(
        lambda k: st.lists(st.integers(0, 9), min_size=k * k, max_size=k * k).map(
            lambda v: np.array(v).reshape(k, k)
        )
    )
)
def test_random_confusions_match_sklearn(cm: np.ndarray) -> None:
    if cm.sum() == 0:
        return
    _check_against_sklearn(cm)


def test_unlabeled_scans_are_ignored() -> None:
    y_true = np.array([0, 1, -1, 1, -1])
    y_pred = np.array([0, 1, 0, 0, 1])
    m = classification_metrics(y_true, y_pred, ["a", "b"])
    assert m.n == 3
    assert m.confusion.tolist() == [[1, 0], [1, 1]]


def test_bad_codes_are_errors() -> None:
    with pytest.raises(EvaluationError, match=r"outside 0\.\.1"):
        confusion_matrix([0, 1], [0, 2], 2)
    with pytest.raises(EvaluationError, match="y_pred has 1"):
        confusion_matrix([0, 1], [0], 2)
    with pytest.raises(EvaluationError, match="integer class codes"):
        confusion_matrix([0.5, 1.0], [0, 1], 2)


def test_aggregate_mean_and_sample_std() -> None:
    a = classification_metrics([0, 0, 1, 1], [0, 0, 1, 1], ["a", "b"])  # 100 %
    b = classification_metrics([0, 0, 1, 1], [0, 1, 1, 1], ["a", "b"])  # 75 %
    agg = aggregate_metrics([a, b])
    assert agg.accuracy.mean == pytest.approx(87.5)
    assert agg.accuracy.std == pytest.approx(np.std([100, 75], ddof=1))
    assert agg.per_class["a"].recall.mean == pytest.approx(75.0)
    assert agg.confusion.tolist() == [[3, 1], [0, 4]]
    one = aggregate_metrics([a])
    assert one.f_bar.std == 0.0
    # the JSON form keeps the keys results.json always had
    d = agg.to_dict()
    assert d["per_class"]["a"]["recall"]["mean"] == pytest.approx(75.0)
    assert d["accuracy"]["n"] == 2 and d["repetitions"] == 2
    assert a.to_dict()["per_class"]["b"] == {
        "precision": 100.0, "recall": 100.0, "f_measure": 100.0, "support": 2,
    }  # fmt: skip


def test_calibration_perfect_and_overconfident() -> None:
    y = np.array([0, 1, 0, 1])
    perfect = np.eye(2)[y]
    cal = calibration(y, perfect)
    assert cal.ece == pytest.approx(0.0)
    assert cal.brier == pytest.approx(0.0)
    # Always 90 % sure, right half of the time: ECE = |0.5 - 0.9| = 40 %.
    p = np.array([[0.9, 0.1]] * 4)
    cal = calibration(y, p, n_bins=10)
    assert cal.ece == pytest.approx(40.0)
    assert sum(b.count for b in cal.bins) == 4
    assert cal.nll == pytest.approx(-(math.log(0.9) + math.log(0.1)) / 2)
    # the JSON form results.json stores, keys in the order it had as a dict; 0.9 is in the
    # right-closed bin (0.8, 0.9]
    d = cal.to_dict()
    assert list(d) == ["ece", "brier", "nll", "n", "bins"] and d["n"] == 4
    assert list(d["bins"][0]) == ["lo", "hi", "count", "confidence", "accuracy"]
    assert d["bins"][8]["count"] == 4 and math.isnan(d["bins"][0]["accuracy"])
    json.dumps(d)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cal.ece = 0.0  # type: ignore[misc]


def test_pooled_calibration_equals_calibration_of_the_concatenation() -> None:
    from placelab.evaluation.metrics import pooled_calibration

    rng = np.random.default_rng(1)
    p1 = rng.dirichlet(np.ones(3), size=30)
    y1 = rng.integers(0, 3, size=30)
    p2 = rng.dirichlet(np.ones(3), size=20)
    y2 = rng.integers(0, 3, size=20)
    whole = calibration(np.concatenate([y1, y2]), np.concatenate([p1, p2]))
    pooled = pooled_calibration([(y1, p1), (y2, p2)])
    for key in ("ece", "brier", "nll"):
        assert getattr(pooled, key) == pytest.approx(getattr(whole, key))
    assert [b.count for b in pooled.bins] == [b.count for b in whole.bins]
    # parts with different class counts pool too
    p3 = rng.dirichlet(np.ones(4), size=10)
    assert pooled_calibration([(y1, p1), (rng.integers(0, 4, size=10), p3)]).n == 40
