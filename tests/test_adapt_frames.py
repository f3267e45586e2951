"""FrameClassifier.adapt and smoothing: the label-free self-training of the laser side
(``PlaceClassifier.adapt``, one implementation in the shared base) on RGB-D frames."""

from __future__ import annotations

import numpy as np
import pytest

from placelab.classifier import ClassifierError, FrameClassifier
from placelab.features import LBPConfig
from placelab.scan import UNLABELED, FrameSet
from placelab.sim import simulate_rgbd


@pytest.fixture(scope="module")
def data() -> tuple[FrameSet, FrameSet]:
    """Training frames (the first run of two buildings) and the target (their second runs)."""
    sets = simulate_rgbd(2, seed=3, frames_per_run=30, size=(48, 36))
    frames = FrameSet.concat(sets.values())
    first = np.array([r.endswith("run-0") for r in frames.runs.tolist()])
    return frames.select(np.flatnonzero(first)), frames.select(np.flatnonzero(~first))


@pytest.fixture(scope="module")
def learned(data: tuple[FrameSet, FrameSet]) -> FrameClassifier:
    return FrameClassifier(lbp=LBPConfig(theta=2), params={"cv": 2}, random_state=0).fit(data[0])


def test_adapt_never_reads_the_target_labels(
    learned: FrameClassifier, data: tuple[FrameSet, FrameSet]
) -> None:
    target = data[1]
    rng = np.random.default_rng(0)
    names = list(target.class_names)
    scrambled = target.with_labels(rng.integers(0, len(names), len(target)), names)
    bare = target.with_labels(np.full(len(target), UNLABELED), names)
    a = learned.adapt(scrambled, confidence=0.3, min_scans=3)
    b = learned.adapt(bare, confidence=0.3, min_scans=3)
    assert isinstance(a, FrameClassifier)
    np.testing.assert_array_equal(a.predict_proba(target), b.predict_proba(target))
    rep = a.adapt_report_
    assert rep.n_scans == len(target)
    assert rep.n_pseudo + rep.n_low_confidence + rep.n_rare_class == len(target)
    assert sum(rep.class_counts.values()) == rep.n_pseudo == a.fit_report_.n_fitted
    assert set(a.classes_.tolist()) == set(rep.class_counts)
    assert rep.source_classes == tuple(learned.classes_.tolist())
    assert set(rep.dropped_classes) == set(learned.classes_.tolist()) - set(rep.class_counts)
    # the same preset, parameters, seed and LBP configuration; the source is unchanged
    assert (a.model, a.params, a.random_state, a.lbp) == (
        learned.model, learned.params, learned.random_state, learned.lbp,
    )  # fmt: skip
    assert not hasattr(learned, "adapt_report_")


def test_the_pseudo_labels_are_the_confident_smoothed_arg_max(
    learned: FrameClassifier, data: tuple[FrameSet, FrameSet]
) -> None:
    """An independent computation of what adapt fits on: the arg-max of the posteriors smoothed
    over each run, where the largest is at least ``confidence``, classes with ``min_scans``."""
    target, conf, least = data[1], 0.4, 4
    smooth = learned.predict_proba(target, smooth=True)
    best = learned.classes_[smooth.argmax(axis=1)]
    sure = smooth.max(axis=1) >= conf
    counts = {c: int(((best == c) & sure).sum()) for c in learned.classes_.tolist()}
    kept = {c for c, n in counts.items() if n >= least}
    a = learned.adapt(target, confidence=conf, min_scans=least)
    assert a.adapt_report_.class_counts == {c: counts[c] for c in sorted(kept)}
    assert a.adapt_report_.n_low_confidence == int((~sure).sum())
    assert a.fit_report_.class_counts == {c: counts[c] for c in sorted(kept)}
    # the adapted model is a classifier of the same configuration fitted on those labels
    names = sorted(kept)
    codes = np.array([names.index(c) if s and c in kept else UNLABELED
                      for c, s in zip(best.tolist(), sure.tolist(), strict=True)])  # fmt: skip
    fresh = FrameClassifier(
        learned.model, lbp=learned.lbp, params=learned.params, random_state=learned.random_state
    ).fit(target.with_labels(codes, names))
    np.testing.assert_allclose(a.predict_proba(target), fresh.predict_proba(target), atol=1e-12)


def test_adapt_rejects_bad_settings_naming_frames(
    learned: FrameClassifier, data: tuple[FrameSet, FrameSet]
) -> None:
    with pytest.raises(ClassifierError, match="confidence"):
        learned.adapt(data[1], confidence=1.5)
    with pytest.raises(ClassifierError, match="min_scans"):
        learned.adapt(data[1], min_scans=0)
    with pytest.raises(ClassifierError, match=r"frames have a smoothed posterior.*two classes"):
        learned.adapt(data[1], min_scans=10**6)
    with pytest.raises(ClassifierError, match="frames: expected a FrameSet"):
        learned.adapt(np.zeros((3, 4)))  # type: ignore[arg-type]
    with pytest.raises(ClassifierError, match="not fitted"):
        FrameClassifier().adapt(data[1])


def test_smoothing_is_offline_and_needs_a_smoother(
    learned: FrameClassifier, data: tuple[FrameSet, FrameSet]
) -> None:
    target = data[1]
    causal = learned.predict_proba(target)
    smooth = learned.predict_proba(target, smooth=True)
    np.testing.assert_allclose(smooth.sum(axis=1), 1.0)
    # the last frame of each run has no future: smoothing leaves it as the filter had it
    last = [np.flatnonzero(target.runs == r)[-1] for r in target.run_names]
    np.testing.assert_allclose(smooth[last], causal[last], atol=1e-9)
    assert not np.allclose(smooth, causal)
    pred = learned.classify(target, smooth=True)
    np.testing.assert_array_equal(pred.proba, smooth)
    seed = FrameClassifier("dbmm-rgbd", lbp=LBPConfig(theta=2), params={"cv": 2}).fit(data[0])
    with pytest.raises(ClassifierError, match="no smoother"):
        seed.predict_proba(target, smooth=True)
    # without a smoother adapt pseudo-labels the causal filter's posteriors
    rep = seed.adapt(target, confidence=0.3, min_scans=2).adapt_report_
    assert rep.n_pseudo + rep.n_low_confidence + rep.n_rare_class == len(target)


def test_posteriors_in_another_class_order(
    learned: FrameClassifier, data: tuple[FrameSet, FrameSet]
) -> None:
    target = data[1]
    p = learned.predict_proba(target)
    order = [*learned.classes_.tolist()[::-1], "elsewhere"]
    q = learned.predict_proba(target, classes=order)
    assert q.shape == (len(target), len(order)) and (q[:, -1] == 0).all()
    for k, c in enumerate(learned.classes_.tolist()):
        np.testing.assert_array_equal(q[:, order.index(c)], p[:, k])
    pred = learned.classify(target, classes=order)
    assert pred.class_names == tuple(order)
    assert pred.labels.tolist() == learned.predict(target).tolist()
