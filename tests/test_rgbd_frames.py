"""FrameSet: validation, selection and concatenation, like ScanSet."""

from __future__ import annotations

import numpy as np
import pytest

from placelab.scan import UNLABELED, FrameSet, ScanError, to_grey


def _fs(m: int = 6, runs: list[str] | None = None) -> FrameSet:
    rng = np.random.default_rng(0)
    return FrameSet(
        rng.integers(0, 256, (m, 4, 5)).astype(np.uint8),
        rng.integers(0, 5000, (m, 4, 5)).astype(np.uint16),
        timestamps=np.arange(m, dtype=float),
        poses=np.zeros((m, 3)),
        labels=["office", "", "kitchen", "office", "kitchen", None][:m],
        runs=runs or ["a", "a", "a", "b", "b", "b"][:m],
        meta={"source": "test"},
    )


def test_columns_and_selection() -> None:
    fs = _fs()
    assert len(fs) == 6 and fs.image_shape == (4, 5)
    assert fs.class_names == ("kitchen", "office")
    assert fs.labels.tolist() == [1, UNLABELED, 0, 1, 0, UNLABELED]
    assert fs.run_names == ("a", "b")
    assert len(fs.by_run("b")) == 3 and fs.by_run("b").timestamps.tolist() == [3, 4, 5]
    assert fs.by_label("kitchen").labels.tolist() == [0, 0]
    assert [r for r, _ in fs.iter_runs()] == ["a", "b"]
    assert fs.class_counts()["a"] == {"kitchen": 1, "office": 1, "unlabeled": 1}
    sub = fs.select(np.array([5, 0]))
    np.testing.assert_array_equal(sub.grey, fs.grey[[5, 0]])
    assert not fs.grey.flags.writeable
    with pytest.raises(ScanError, match="unknown run"):
        fs.by_run("c")
    with pytest.raises(ScanError, match="out of range"):
        fs.select([9])


def test_concat_recodes_labels() -> None:
    a = _fs()
    b = FrameSet(
        np.zeros((2, 4, 5), np.uint8), np.zeros((2, 4, 5), np.uint16), labels=["room", "office"]
    )
    c = FrameSet.concat([a, b])
    assert c.class_names == ("kitchen", "office", "room")
    assert c.label_names.tolist()[-2:] == ["room", "office"]
    assert c.poses is not None and np.isnan(c.poses[-1]).all()
    with pytest.raises(ScanError, match="px"):
        FrameSet.concat([a, FrameSet(np.zeros((1, 3, 3), np.uint8), np.zeros((1, 3, 3)))])


def test_validation_messages() -> None:
    g = np.zeros((2, 4, 5), np.uint8)
    with pytest.raises(ScanError, match="uint8"):
        FrameSet(g.astype(float), np.zeros((2, 4, 5)))
    with pytest.raises(ScanError, match="differs"):
        FrameSet(g, np.zeros((2, 4, 6)))
    with pytest.raises(ScanError, match=r"0\.\.65535"):
        FrameSet(g, np.full((2, 4, 5), -1))
    with pytest.raises(ScanError, match="fractional"):
        FrameSet(g, np.full((2, 4, 5), 1.5))
    with pytest.raises(ScanError, match="empty"):
        FrameSet(g[:0], g[:0])
    with pytest.raises(ScanError, match="not a known class"):
        FrameSet(g, g, labels=["x", "y"], class_names=["x"])
    assert FrameSet(g, np.full((2, 4, 5), 1000.0)).depth.dtype == np.uint16


def test_to_grey_matches_pil() -> None:
    from PIL import Image

    rng = np.random.default_rng(2)
    rgb = rng.integers(0, 256, (6, 7, 3)).astype(np.uint8)
    pil = np.asarray(Image.fromarray(rgb).convert("L"))
    assert np.abs(to_grey(rgb).astype(int) - pil.astype(int)).max() <= 1
    assert to_grey(rgb[..., 0]).dtype == np.uint8
    with pytest.raises(ScanError, match=r"\[0, 1\]"):
        to_grey(np.full((2, 2), 2.0))
