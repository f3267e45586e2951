"""The RGB-D classifier has what the laser one has (issue 23, item 3): the same defaults, the
same column order, the same methods and keywords, from the one fitted-classifier base."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from placelab.classifier import (
    FrameClassifier,
    FrameOnlineClassifier,
    OnlineClassifier,
    PlaceClassifier,
)
from placelab.classifier.fitted import FittedClassifier, OnlineBase
from placelab.features import LBPConfig
from placelab.scan import FrameSet
from placelab.sim import simulate_rgbd


def _defaults(cls: type) -> dict[str, object]:
    return {
        n: p.default
        for n, p in inspect.signature(cls.__init__).parameters.items()  # type: ignore[misc]
        if n != "self"
    }


def test_the_same_defaults_and_bases() -> None:
    frame, laser = _defaults(FrameClassifier), _defaults(PlaceClassifier)
    for name in ("params", "random_state"):
        assert frame[name] is None and laser[name] is None, name
    assert issubclass(FrameClassifier, FittedClassifier)
    assert issubclass(PlaceClassifier, FittedClassifier)
    # one implementation of adapt, save, decide, predict: neither subclass overrides them
    for name in ("adapt", "save", "decide", "predict"):
        assert getattr(FrameClassifier, name) is getattr(FittedClassifier, name), name
        assert getattr(PlaceClassifier, name) is getattr(FittedClassifier, name), name
    # one online stepping: both filters are the shared base's
    assert issubclass(OnlineClassifier, OnlineBase)
    assert issubclass(FrameOnlineClassifier, OnlineBase)
    assert FrameOnlineClassifier.reset is OnlineBase.reset


@pytest.mark.parametrize("method", ["predict_proba", "classify", "adapt", "fit"])
def test_the_laser_keywords_of_the_frame_methods(method: str) -> None:
    """Every keyword the RGB-D method shares with the laser one has the same default."""
    frame = inspect.signature(getattr(FrameClassifier, method)).parameters
    laser = inspect.signature(getattr(PlaceClassifier, method)).parameters
    common = {"features", "classes", "smooth", "validate", "confidence", "min_scans"}
    for name in common & set(frame):
        assert name in laser and frame[name].default == laser[name].default, name
    if method in ("predict_proba", "classify"):
        assert {"features", "classes", "smooth"} <= set(frame)


def test_columns_are_the_sorted_names_whatever_the_input_codes() -> None:
    """Classes coded in another order in the input (``class_names`` reversed) give the same
    ``classes_`` and the same posteriors, as for scans."""
    data = simulate_rgbd(2, seed=6, frames_per_run=16, size=(40, 30))
    frames = FrameSet.concat(data.values())
    names = list(frames.class_names)
    flipped_names = names[::-1]
    codes = np.array([flipped_names.index(c) for c in frames.label_names.tolist()])
    flipped = frames.with_labels(codes, flipped_names)
    assert flipped.label_names.tolist() == frames.label_names.tolist()
    assert list(flipped.class_names) != list(frames.class_names)
    kw = {"lbp": LBPConfig(theta=2), "params": {"cv": 2}, "random_state": 0}
    a = FrameClassifier(**kw).fit(frames)  # type: ignore[arg-type]
    b = FrameClassifier(**kw).fit(flipped)  # type: ignore[arg-type]
    present = sorted(set(frames.label_names.tolist()))
    assert a.classes_.tolist() == b.classes_.tolist() == present
    assert list(a.metadata.class_names) == present
    np.testing.assert_allclose(a.predict_proba(frames), b.predict_proba(frames), atol=1e-12)
    assert a.classify(frames).class_names == tuple(present)
    assert a.online().classes_.tolist() == present
