"""Offline use of a recorded log: smoothing over whole runs and self-training adaptation to the
unlabelled target log (``PlaceClassifier.adapt``, ``classify --smooth / --adapt``)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from placelab.classifier import ClassifierError, PlaceClassifier
from placelab.cli.app import main
from placelab.io import write_scanset
from placelab.scan import UNLABELED, ScanSet


@pytest.fixture(scope="module")
def data() -> tuple[ScanSet, ScanSet]:
    from placelab.sim import simulate_building

    s = simulate_building("compact", seed=3, n_runs=2, scale=0.08, name="c")
    return s.by_run(s.run_names[0]), s.by_run(s.run_names[1])


@pytest.fixture(scope="module")
def learned(data: tuple[ScanSet, ScanSet]) -> PlaceClassifier:
    return PlaceClassifier("dbmm-learned", params={"cv": 3}, random_state=0).fit(data[0])


def test_adapt_never_reads_the_target_labels(
    learned: PlaceClassifier, data: tuple[ScanSet, ScanSet]
) -> None:
    target = data[1]
    rng = np.random.default_rng(0)
    names = target.class_names
    scrambled = target.with_labels(rng.integers(0, len(names), len(target)), names)
    bare = target.with_labels(np.full(len(target), UNLABELED), names)
    a = learned.adapt(scrambled, confidence=0.3)
    b = learned.adapt(bare, confidence=0.3)
    np.testing.assert_array_equal(a.predict_proba(target), b.predict_proba(target))
    rep = a.adapt_report_
    assert rep.n_pseudo + rep.n_low_confidence + rep.n_rare_class == len(target)
    assert sum(rep.class_counts.values()) == rep.n_pseudo
    assert set(a.classes_.tolist()) == set(rep.class_counts)
    assert rep.source_classes == tuple(learned.classes_.tolist())
    assert set(rep.dropped_classes) == set(learned.classes_.tolist()) - set(rep.class_counts)
    assert a.model == learned.model and a.params == learned.params  # same preset, parameters


def test_adapt_rejects_bad_settings(
    learned: PlaceClassifier, data: tuple[ScanSet, ScanSet]
) -> None:
    with pytest.raises(ClassifierError, match="confidence"):
        learned.adapt(data[1], confidence=1.5)
    with pytest.raises(ClassifierError, match="min_scans"):
        learned.adapt(data[1], min_scans=0)
    with pytest.raises(ClassifierError, match="at least two classes"):
        learned.adapt(data[1], min_scans=10**6)


def test_smoothing_is_offline_and_needs_a_smoother(
    learned: PlaceClassifier, data: tuple[ScanSet, ScanSet]
) -> None:
    target = data[1]
    causal = learned.predict_proba(target)
    smooth = learned.predict_proba(target, smooth=True)
    np.testing.assert_allclose(smooth.sum(axis=1), 1.0)
    # the last scan of a run has no future: smoothing leaves it as the filter had it
    np.testing.assert_allclose(smooth[-1], causal[-1], atol=1e-9)
    assert not np.allclose(smooth, causal)
    # the HMM's forward filter smooths as the longest fixed lag; DBMM's eq. 3 has no smoother
    hmm = PlaceClassifier("hmm", params={"cv": 3}, random_state=0).fit(data[0])
    np.testing.assert_allclose(
        hmm.predict_proba(target, smooth=True), hmm.predict_proba(target, lag_m=float("inf"))
    )
    dbmm = PlaceClassifier("dbmm", params={"cv": 3}, random_state=0).fit(data[0])
    with pytest.raises(ClassifierError, match="no smoother"):
        dbmm.predict_proba(target, smooth=True)


def test_classify_adapt_and_smooth_through_the_cli(
    learned: PlaceClassifier, data: tuple[ScanSet, ScanSet], tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    model = learned.save(tmp_path / "m.skops")
    write_scanset(data[1], tmp_path / "t.npz")
    out = tmp_path / "p.csv"
    code = main(["classify", str(tmp_path / "t.npz"), "-m", str(model), "-o", str(out),
                 "--adapt", "--adapt-confidence", "0.3", "--smooth"])  # fmt: skip
    assert code == 0
    captured = capsys.readouterr()
    assert "adapted to the input" in captured.err and "pseudo-labelled" in captured.err
    with out.open(newline="") as fh:
        assert len(list(csv.DictReader(fh))) == len(data[1])
    dbmm = PlaceClassifier("dbmm", params={"cv": 3}, random_state=0).fit(data[0])
    hmm_path = dbmm.save(tmp_path / "h.skops")
    out2 = tmp_path / "q.csv"
    code = main(["classify", str(tmp_path / "t.npz"), "-m", str(hmm_path), "-o", str(out2),
                 "--smooth"])  # fmt: skip
    assert code != 0 and not out2.exists()
    assert "no smoother" in capsys.readouterr().err


def test_the_adapted_model_is_a_fresh_fit_on_the_confident_smoothed_arg_max(
    learned: PlaceClassifier, data: tuple[ScanSet, ScanSet]
) -> None:
    """An independent computation of adapt (one implementation for scans and frames, in the
    shared base): pseudo-labels are the arg-max of the posteriors smoothed over each run where
    the largest is at least ``confidence``, in classes with ``min_scans`` of them; the adapted
    model is a classifier of the same configuration fitted on them."""
    target, conf, least = data[1], 0.4, 10
    smooth = learned.predict_proba(target, smooth=True)
    best = learned.classes_[smooth.argmax(axis=1)]
    sure = smooth.max(axis=1) >= conf
    counts = {c: int(((best == c) & sure).sum()) for c in learned.classes_.tolist()}
    kept = sorted(c for c, n in counts.items() if n >= least)
    codes = np.array([kept.index(c) if s and c in kept else UNLABELED
                      for c, s in zip(best.tolist(), sure.tolist(), strict=True)])  # fmt: skip
    fresh = PlaceClassifier(
        learned.model, feature_config=learned.feature_config, params=learned.params,
        random_state=learned.random_state,
    ).fit(target.with_labels(codes, kept))  # fmt: skip
    a = learned.adapt(target, confidence=conf, min_scans=least)
    assert a.adapt_report_.class_counts == {c: counts[c] for c in kept}
    np.testing.assert_allclose(a.predict_proba(target), fresh.predict_proba(target), atol=1e-12)
