"""The scan-set file format round-trips exactly and refuses what it is not."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from placelab.io import InputError, read_scanset, write_scanset
from placelab.scan import BeamLayout, ScanSet


def test_round_trip_is_exact(small_scans: ScanSet, tmp_path: Path) -> None:
    path = write_scanset(small_scans, tmp_path / "s")
    assert path.suffix == ".npz"
    back = read_scanset(path)
    np.testing.assert_array_equal(back.ranges, small_scans.ranges)  # NaN == NaN here
    np.testing.assert_array_equal(back.timestamps, small_scans.timestamps)
    np.testing.assert_array_equal(back.poses, small_scans.poses)
    np.testing.assert_array_equal(back.labels, small_scans.labels)
    np.testing.assert_array_equal(back.runs, small_scans.runs)
    assert back.class_names == small_scans.class_names
    assert back.layout == small_scans.layout
    assert (back.range_min, back.range_max) == (small_scans.range_min, small_scans.range_max)
    assert back.meta == small_scans.meta


def test_no_poses_round_trip(tmp_path: Path) -> None:
    s = ScanSet(np.ones((2, 4)), BeamLayout.from_fov(180, 4), range_max=5.0)
    back = read_scanset(write_scanset(s, tmp_path / "s.npz"))
    assert back.poses is None and not back.is_labeled


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such file"):
        read_scanset(tmp_path / "none.npz")


def test_not_a_zip(tmp_path: Path) -> None:
    p = tmp_path / "bad.npz"
    p.write_text("hello")
    with pytest.raises(InputError, match=r"bad\.npz"):
        read_scanset(p)


def test_foreign_npz(tmp_path: Path) -> None:
    p = tmp_path / "foreign.npz"
    np.savez(p, a=np.ones(3))
    with pytest.raises(InputError, match="missing members"):
        read_scanset(p)


def test_pickled_member_is_refused(tmp_path: Path, small_scans: ScanSet) -> None:
    p = tmp_path / "evil.npz"
    n = len(small_scans)
    np.savez(
        p,
        meta=np.array("{}"),
        ranges=small_scans.ranges,
        timestamps=np.zeros(n),
        poses=np.zeros((n, 3)),
        labels=np.array([object()] * n, dtype=object),
        runs=small_scans.runs,
    )
    with pytest.raises(InputError, match="refusing"):
        read_scanset(p)
