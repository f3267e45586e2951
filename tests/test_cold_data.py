"""COLD-Saarbruecken scans ray-cast from the real maps along the real sequences."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from placelab.evaluation.cold import CONDITIONS, build_cold, sequence_poses
from placelab.io import NINE_CLASSES


def test_sequence_poses_follow_the_nodes() -> None:
    xy = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 3.0]])
    poses, t = sequence_poses(xy, np.array([10.0, 13.0, 16.0]), 0.5)
    assert len(poses) == 13 and poses[0, :2].tolist() == [0.0, 0.0]
    assert poses[-1, :2].tolist() == pytest.approx([3.0, 3.0])
    assert np.all(np.hypot(*np.diff(poses[:, :2], axis=0).T) == pytest.approx(0.5))
    assert t[0] == 10.0 and t[-1] == 16.0 and np.all(np.diff(t) > 0)
    assert poses[1, 2] == pytest.approx(0.0) and poses[-2, 2] == pytest.approx(np.pi / 2)


def test_conditions_differ_where_a_laser_sees_it() -> None:
    c, n, s = CONDITIONS["cloudy"], CONDITIONS["night"], CONDITIONS["sunny"]
    assert n.people_per_100m2 < c.people_per_100m2 < s.people_per_100m2
    assert n.door_closed > c.door_closed


@pytest.mark.shared
def test_real_saarbruecken_sequences(datasets_raw: Path) -> None:
    data = build_cold(datasets_raw, spacing=0.5, families=("seq1",), max_sequences=1)
    s = data["seq1"]
    assert s.run_names == ("seq1_cloudy1", "seq1_night1")
    assert set(s.class_names) <= set(NINE_CLASSES) and "corridor" in s.class_names
    assert s.meta["portion"] == "A" and s.meta["path"] == "standard"
    assert s.layout.n_beams == 181  # the sick-180 preset: -90..90 deg at 1 deg
    for run, info in s.meta["sequences"].items():
        part = s.by_run(run)
        # every scan is labelled or counted as unlabeled (doorway or outside every room)
        assert (part.labels >= 0).sum() + sum(info["unlabeled"].values()) == len(part)
        # the polygon labels agree with the COLD annotators' node labels
        assert info["node_label_agreement"] >= 0.95
    assert (
        s.meta["sequences"]["seq1_night1"]["people"] < s.meta["sequences"]["seq1_cloudy1"]["people"]
    )
    # the scans see walls: most beams return within the laser's range
    assert np.mean(s.ranges < s.range_max) > 0.8
    again = build_cold(datasets_raw, spacing=0.5, families=("seq1",), max_sequences=1)
    assert np.array_equal(again["seq1"].ranges, s.ranges)
