"""The per-record columns core shared by ScanSet and FrameSet."""

from __future__ import annotations

import numpy as np
import pytest

from placelab.scan import BeamLayout, FrameSet, RecordColumns, ScanError, ScanSet


def _scans(**kw) -> ScanSet:
    return ScanSet(np.ones((3, 4)), BeamLayout.from_fov(360, 4), range_max=5.0, **kw)


def _frames(**kw) -> FrameSet:
    return FrameSet(np.zeros((3, 4, 4), np.uint8), np.zeros((3, 4, 4), np.uint16), **kw)


@pytest.mark.parametrize("make", [_scans, _frames])
def test_both_sets_share_the_columns_core(make) -> None:
    s = make(labels=["a", "", "b"], runs=["r1", "r2", "r1"], poses=np.zeros((3, 3)))
    assert isinstance(s, RecordColumns) and len(s) == 3
    assert s.run_names == ("r1", "r2")
    assert s.class_counts() == {"r1": {"a": 1, "b": 1}, "r2": {"a": 0, "b": 0, "unlabeled": 1}}
    assert [r for r, _ in s.iter_runs()] == ["r1", "r2"]
    assert type(s.by_label("b")) is type(s) and len(s.by_label("b")) == 1
    assert list(s.select(np.array([True, False, True])).label_names) == ["a", "b"]
    with pytest.raises(ScanError, match=f"out of range for 3 {s.NOUN}s"):
        s.select([3])
    with pytest.raises(ScanError, match=f"every {s.NOUN} needs a non-empty run id"):
        make(runs=["a", "", "b"])
    both = type(s).concat([s, make(labels=["c", "c", "a"])])
    assert both.class_names == ("a", "b", "c") and list(both.label_names[3:]) == ["c", "c", "a"]
    assert both.meta["parts"] == [s.meta, {}]


@pytest.mark.parametrize("make", [_scans, _frames])
def test_default_run_is_run_0(make) -> None:
    assert make().run_names == ("run-0",)
