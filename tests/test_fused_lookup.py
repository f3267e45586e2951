"""The map-lookup member (classifier.MapLookupClassifier) and the fused model built on it
(mapping.LookupFusedClassifier, mapping.flip_regions)."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import clone

from placelab.classifier import ClassifierError, MapLookupClassifier, lookup_one_hot
from placelab.io import LabelMap
from placelab.mapping import LookupFusedClassifier, MappingError, PoseLabels, flip_regions
from placelab.sim import simulate_building

CLASSES = ("room", "corridor", "doorway")


def test_one_hot_columns_and_their_checks() -> None:
    x = lookup_one_hot(np.array(["room", "", "doorway"]), CLASSES)
    assert x.tolist() == [[1, 0, 0], [0, 0, 0], [0, 0, 1]]
    with pytest.raises(ClassifierError, match="hall"):
        lookup_one_hot(np.array(["hall"]), CLASSES)


def test_the_member_is_a_counted_smoothed_confusion() -> None:
    X = lookup_one_hot(np.array(["room"] * 4 + ["corridor"] * 2 + [""]), CLASSES)
    y = np.array(["room", "room", "room", "corridor", "corridor", "corridor", "room"])
    m = MapLookupClassifier(CLASSES, smoothing=1.0).fit(X, y)
    assert m.classes_.tolist() == ["corridor", "room"]
    # lookup room: 1 corridor + 3 rooms, +1 each -> 2/6, 4/6
    np.testing.assert_allclose(m.confusion_[0], [2 / 6, 4 / 6])
    np.testing.assert_allclose(m.confusion_[1], [3 / 4, 1 / 4])
    np.testing.assert_allclose(m.confusion_[2], [1 / 2, 1 / 2])  # never seen: the smoothing
    np.testing.assert_allclose(m.confusion_[3], [1 / 3, 2 / 3])  # no lookup
    p = m.predict_proba(X)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)
    assert m.predict(X[:1]).tolist() == ["room"]
    # weights count rows
    w = np.array([1, 1, 1, 10, 1, 1, 1.0])
    mw = MapLookupClassifier(CLASSES).fit(X, y, sample_weight=w)
    assert mw.confusion_[0, 0] == pytest.approx(11 / 15)
    assert clone(m).get_params() == {"lookup_classes": CLASSES, "smoothing": 1.0}


def test_the_member_checks_its_input() -> None:
    m = MapLookupClassifier(CLASSES)
    with pytest.raises(ClassifierError, match="3 one-hot lookup columns"):
        m.fit(np.zeros((2, 2)), np.array(["a", "b"]))
    with pytest.raises(ClassifierError, match="one-hot"):
        m.fit(np.full((2, 3), 0.5), np.array(["a", "b"]))
    with pytest.raises(ClassifierError, match="smoothing"):
        MapLookupClassifier(CLASSES, smoothing=0).fit(np.zeros((2, 3)), np.array(["a", "b"]))


def _stripes() -> LabelMap:
    codes = np.full((20, 40), -1, dtype=np.int64)
    for i in range(10):  # ten 4-cell wide regions, alternating room / corridor
        codes[2:18, 4 * i : 4 * i + 3] = i % 2
    return LabelMap(codes=codes, class_names=CLASSES, resolution=0.1, origin=(0.0, 0.0, 0.0))


def test_flip_regions_relabels_whole_regions_at_the_rate() -> None:
    lm = _stripes()
    assert np.array_equal(flip_regions(lm, 0.0).codes, lm.codes)
    flipped = flip_regions(lm, 0.5, seed=1)
    assert np.array_equal(flipped.codes < 0, lm.codes < 0)
    changed = []
    for i in range(10):
        block = flipped.codes[2:18, 4 * i : 4 * i + 3]
        assert len(np.unique(block)) == 1  # a region is relabelled whole, or not at all
        changed.append(block[0, 0] != i % 2)
    assert 0 < sum(changed) < 10
    rates = [
        np.mean(flip_regions(lm, 0.3, seed=s).codes[lm.codes >= 0] != lm.codes[lm.codes >= 0])
        for s in range(40)
    ]
    assert np.mean(rates) == pytest.approx(0.3, abs=0.06)
    with pytest.raises(MappingError, match="probability"):
        flip_regions(lm, 1.0)


@pytest.mark.slow
def test_the_fused_model_learns_a_weight_for_the_lookup() -> None:
    scans = simulate_building("compact", seed=3, n_runs=2, scale=0.08, name="c")
    assert scans.poses is not None
    names = np.asarray(scans.label_names).astype(str)
    # a lookup that is right on most scans: the truth, with every 5th scan's class replaced
    lookup = names.copy()
    classes = sorted(set(names.tolist()) - {""})
    lookup[::5] = [classes[(classes.index(n) + 1) % len(classes)] if n else n
                   for n in lookup[::5]]  # fmt: skip
    record = PoseLabels(
        names=lookup.astype(np.str_), distance=np.zeros(len(scans)), n_outside=0, n_ties=0,
        n_far=0,
    )  # fmt: skip
    model = LookupFusedClassifier(tuple(classes), random_state=0).fit(scans, record)
    w = model.weights_.weights
    assert set(w) == {"svm_b", "svm_p", "svm_bp", "gbt", "map"}
    assert sum(w.values()) == pytest.approx(1.0)
    assert model.weights_.lookup > 0.05
    # the trees read the horizon block and the cues of the scan features, never the lookup's
    # one-hot columns that follow them
    cols = model.classifier_.estimator_.feature_indices_
    n_scan = model.feature_config.n_columns
    assert cols["gbt"].tolist() == [*range(n_scan - 50, n_scan), *range(50, 60)]
    assert cols["map"].tolist() == list(range(n_scan, n_scan + len(classes)))
    pred = model.predict(scans, record)
    assert pred.shape == (len(scans),)
    assert set(pred.tolist()) <= set(model.classes_.tolist())
    with pytest.raises(MappingError, match="one lookup per scan"):
        model.predict(scans.select(np.arange(3)), record)


def test_a_flipped_region_takes_a_class_in_proportion_to_its_area() -> None:
    """A room is called corridor far more often than a doorway band: the doorway class holds
    a small share of the map, and a class with no cell is never drawn."""
    lm = _stripes()
    codes = lm.codes.copy()
    codes[0, :2] = 2  # two doorway cells
    lm = LabelMap(codes=codes, class_names=CLASSES, resolution=0.1, origin=(0.0, 0.0, 0.0))
    to_door = [np.mean(flip_regions(lm, 0.5, seed=s).codes[lm.codes == 0] == 2) for s in range(30)]
    assert np.mean(to_door) < 0.02
    two = _stripes()  # no doorway cell: room <-> corridor only
    assert not (flip_regions(two, 0.9, seed=3).codes == 2).any()
