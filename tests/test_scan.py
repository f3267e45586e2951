"""The scan data model: validation, slicing, concatenation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from placelab.exceptions import PlacelabError
from placelab.scan import UNLABELED, BeamLayout, ScanError, ScanSet


def _layout(n: int = 4) -> BeamLayout:
    return BeamLayout.from_fov(180.0, n)


class TestBeamLayout:
    def test_from_fov_spreads_from_minus_half(self) -> None:
        lay = BeamLayout.from_fov(180.0, 180)
        assert lay.angle_min == pytest.approx(-math.pi / 2)
        assert math.degrees(lay.angle_max) == pytest.approx(89.0)
        assert not lay.is_cyclic

    def test_full_circle_is_cyclic(self) -> None:
        assert BeamLayout.from_fov(360.0, 720).is_cyclic
        assert not BeamLayout.from_degrees(-90, 0.5, 361).is_cyclic

    @pytest.mark.parametrize(
        ("amin", "inc", "n", "match"),
        [
            (0.0, 0.0, 10, "increase"),
            (0.0, -0.1, 10, "increase"),
            (float("nan"), 0.1, 10, "finite"),
            (0.0, float("inf"), 10, "finite"),
            (0.0, 0.1, 0, "positive integer"),
            (0.0, 0.1, 100, "more than 360"),
        ],
    )
    def test_rejects_bad_angles(self, amin: float, inc: float, n: int, match: str) -> None:
        with pytest.raises(ScanError, match=match):
            BeamLayout(amin, inc, n)

    def test_dict_round_trip(self) -> None:
        lay = BeamLayout.from_degrees(-90, 0.5, 361)
        assert BeamLayout.from_dict(lay.to_dict()) == lay


class TestScanSetValidation:
    def test_errors_are_placelab_errors(self) -> None:
        with pytest.raises(PlacelabError):
            ScanSet(np.ones((0, 4)), _layout(), range_max=10)

    def test_empty(self) -> None:
        with pytest.raises(ScanError, match="empty input"):
            ScanSet(np.ones((0, 4)), _layout(), range_max=10)

    def test_beam_count_mismatch(self) -> None:
        with pytest.raises(ScanError, match=r"5 beams per scan.*n_beams=4"):
            ScanSet(np.ones((2, 5)), _layout(4), range_max=10)

    def test_not_2d(self) -> None:
        with pytest.raises(ScanError, match="2-D"):
            ScanSet(np.ones(4), _layout(4), range_max=10)

    def test_negative_range_is_named(self) -> None:
        r = np.ones((3, 4))
        r[2, 1] = -0.5
        with pytest.raises(ScanError, match="scan 2, beam 1"):
            ScanSet(r, _layout(), range_max=10)

    def test_invalid_readings_are_legal(self) -> None:
        r = np.array([[np.nan, np.inf, -np.inf, 0.0]])
        s = ScanSet(r, _layout(), range_max=10)
        assert np.isnan(s.ranges[0, 0])

    @pytest.mark.parametrize(
        ("kw", "match"),
        [
            ({"timestamps": [0.0]}, "timestamps: expected shape"),
            ({"poses": np.zeros((2, 2))}, "poses: expected shape"),
            ({"runs": ["a"]}, "runs: expected shape"),
            ({"labels": ["room"]}, "labels: expected shape"),
            ({"labels": ["room", "hall"], "class_names": ["room"]}, "'hall' at scan 1"),
            ({"labels": [0, 3], "class_names": ["room"]}, "code 3 at scan 1"),
            ({"labels": [0, 1]}, "need class_names"),
            ({"range_max": 0.0}, "range_max"),
            ({"range_min": -1.0}, "range_min"),
            ({"runs": ["a", ""]}, "empty run id"),
            ({"class_names": ["a", "a"]}, "duplicate"),
        ],
    )
    def test_bad_columns(self, kw: dict, match: str) -> None:
        kw = {"range_max": 10.0, **kw}
        with pytest.raises(ScanError, match=match):
            ScanSet(np.ones((2, 4)), _layout(), **kw)

    def test_ranges_are_read_only(self, small_scans: ScanSet) -> None:
        with pytest.raises(ValueError):
            small_scans.ranges[0, 0] = 1.0


class TestScanSetSlicing:
    def test_string_labels_and_codes(self, small_scans: ScanSet) -> None:
        assert small_scans.class_names == ("corridor", "room", "doorway")
        assert small_scans.label_names[4] == "doorway"
        assert small_scans.labels[4] == 2
        assert small_scans.is_labeled

    def test_inferred_class_names_are_sorted(self) -> None:
        s = ScanSet(np.ones((3, 4)), _layout(), range_max=10, labels=["room", None, "corridor"])
        assert s.class_names == ("corridor", "room")
        assert s.labels.tolist() == [1, UNLABELED, 0]
        assert not s.is_labeled
        assert s.label_names.tolist() == ["room", "", "corridor"]

    def test_by_run_and_label(self, small_scans: ScanSet) -> None:
        assert small_scans.run_names == ("a", "b")
        b = small_scans.by_run("b")
        assert len(b) == 5 and set(b.label_names) == {"corridor"}
        np.testing.assert_array_equal(b.ranges, small_scans.ranges[5:])
        assert len(small_scans.by_label("room")) == 4
        assert len(small_scans.by_run("a").by_label("corridor")) == 0
        with pytest.raises(ScanError, match="unknown run 'c'"):
            small_scans.by_run("c")
        with pytest.raises(ScanError, match="unknown class 'hall'"):
            small_scans.by_label("hall")

    def test_select_mask_and_index(self, small_scans: ScanSet) -> None:
        m = small_scans.select(small_scans.labels == 1)
        assert len(m) == 4
        sel = small_scans.select([9, 0])
        assert sel.label_names.tolist() == ["corridor", "room"]
        np.testing.assert_array_equal(sel.poses, small_scans.poses[[9, 0]])
        with pytest.raises(ScanError, match="out of range"):
            small_scans.select([10])
        with pytest.raises(ScanError, match="mask of shape"):
            small_scans.select(np.ones(3, dtype=bool))

    def test_iter_runs_and_counts(self, small_scans: ScanSet) -> None:
        assert [r for r, _ in small_scans.iter_runs()] == ["a", "b"]
        counts = small_scans.class_counts()
        assert counts["a"] == {"corridor": 0, "room": 4, "doorway": 1}
        assert counts["b"]["corridor"] == 5

    def test_concat_unions_and_recodes_classes(self, small_scans: ScanSet) -> None:
        other = ScanSet(
            np.ones((2, 360)),
            small_scans.layout,
            range_min=small_scans.range_min,
            range_max=small_scans.range_max,
            labels=["hall", "room"],
            runs=["c", "c"],
        )
        both = ScanSet.concat([small_scans, other])
        assert both.class_names == ("corridor", "room", "doorway", "hall")
        assert both.label_names[-2:].tolist() == ["hall", "room"]
        assert both.label_names[:10].tolist() == small_scans.label_names.tolist()
        assert both.run_names == ("a", "b", "c")
        assert np.isnan(both.poses[-1]).all()

    def test_concat_rejects_other_layout(self, small_scans: ScanSet) -> None:
        other = ScanSet(np.ones((1, 180)), BeamLayout.from_fov(180, 180), range_max=30.0)
        with pytest.raises(ScanError, match="layout"):
            ScanSet.concat([small_scans, other])

    def test_map_classes(self, small_scans: ScanSet) -> None:
        m = small_scans.map_classes({"doorway": None, "corridor": "hall"})
        assert set(m.class_names) == {"hall", "room"}
        assert m.labels[4] == UNLABELED
        assert m.label_names[9] == "hall"


class TestLayoutMatch:
    """One comparison for every layout check: float32 sensor fields and 6-decimal text match."""

    def test_float32_laserscan_angles_match_the_float64_layout(self) -> None:
        lay = BeamLayout.from_fov(360.0, 720)
        f32 = BeamLayout(
            float(np.float32(lay.angle_min)), float(np.float32(lay.angle_increment)), 720
        )
        assert abs(f32.angle_min - lay.angle_min) > 1e-9  # the case the old 1e-9 check refused
        assert f32.matches(lay) and lay.matches(f32)
        assert f32.mismatch(lay) is None

    def test_six_decimal_text_layout_matches(self) -> None:
        # flirtlib fr079: start -1.570796 rad at 0.008727 rad (-90.00..89.51 deg)
        text = BeamLayout(-1.570796, 0.008727, 360)
        sick = BeamLayout.from_degrees(-90.0, 0.5, 360)
        assert f"{math.degrees(text.angle_max):.2f}" == "89.51"
        assert text.matches(sick)

    @pytest.mark.parametrize(
        ("other", "names"),
        [
            (BeamLayout.from_degrees(-89.0, 0.5, 360), "angle_min -89 deg received, expected -90"),
            (BeamLayout.from_degrees(-90.0, 0.25, 360), "angle_increment 0.25 deg received"),
            (BeamLayout.from_degrees(-90.0, 0.5, 361), "n_beams 361 received, expected 360"),
        ],
    )
    def test_mismatch_names_the_value(self, other: BeamLayout, names: str) -> None:
        sick = BeamLayout.from_degrees(-90.0, 0.5, 360)
        assert not other.matches(sick)
        why = other.mismatch(sick)
        assert why is not None and names in why and "np." not in why

    def test_concat_says_what_differs(self) -> None:
        a = ScanSet(np.ones((1, 4)), _layout(4), range_max=5.0)
        b = ScanSet(np.ones((1, 4)), BeamLayout(0.0, 0.1, 4), range_max=5.0)
        with pytest.raises(ScanError, match="angle_min 0 deg received"):
            ScanSet.concat([a, b])

    @pytest.mark.parametrize(
        "fields",
        [
            {"angle_min": "abc", "angle_increment": 0.1, "n_beams": 4},
            {"angle_min": 0.0, "angle_increment": [1], "n_beams": 4},
            {"angle_min": 0.0, "angle_increment": 0.1, "n_beams": "four"},
            {"angle_min": 0.0, "angle_increment": 0.1, "n_beams": None},
            {"angle_min": 0.0, "angle_increment": 0.1},
        ],
    )
    def test_layout_from_bad_fields_is_a_scan_error(self, fields: dict[str, object]) -> None:
        with pytest.raises(ScanError):
            BeamLayout.from_dict(fields)

    def test_messages_print_plain_numbers(self) -> None:
        with pytest.raises(ScanError) as exc:
            ScanSet(np.array([[np.float64(-1.5)]]), BeamLayout(0.0, 0.1, 1), range_max=5.0)
        assert "-1.5 m" in str(exc.value) and "np.float64" not in str(exc.value)
        with pytest.raises(ScanError, match="expected numbers"):
            ScanSet(np.ones((1, 1)), BeamLayout(0.0, 0.1, 1), range_max="abc")  # type: ignore[arg-type]


def test_steps_are_metres_between_poses_of_a_run() -> None:
    ranges = np.ones((5, 4))
    poses = np.array([[0, 0, 0], [3, 4, 0], [3, 4, 1], [0, 0, 0], [0, 0, 0]], dtype=float)
    s = ScanSet(
        ranges,
        BeamLayout.from_fov(180, 4),
        range_max=10.0,
        poses=poses,
        runs=np.array(["a", "a", "a", "b", "b"]),
    )
    steps = s.steps()
    assert np.isnan(steps[0]) and steps[1] == 5.0 and steps[2] == 0.0  # a turn on the spot
    assert np.isnan(steps[3:]).all()  # a run that never moves has no odometry
    dt = ScanSet(
        ranges, BeamLayout.from_fov(180, 4), range_max=10.0,
        timestamps=[0.0, 0.5, 0.5, 2.0, 3.0], runs=np.array(["a", "a", "a", "b", "b"]),
    ).intervals()  # fmt: skip
    assert np.isnan(dt[[0, 2, 3]]).all() and dt[1] == 0.5 and dt[4] == 1.0  # no time, new run
    assert np.isnan(ScanSet(ranges, BeamLayout.from_fov(180, 4), range_max=10.0).steps()).all()


def test_world_to_cells_rows_count_up_from_the_origin() -> None:
    from placelab.scan import world_to_cells

    rows, cols, inside = world_to_cells(
        [[0.05, 0.05], [0.25, 0.15], [-0.1, 0.0], [np.nan, 0.0]], (0.0, 0.0), 0.1, (2, 3)
    )
    assert rows.tolist() == [0, 1, 0, 0] and cols.tolist() == [0, 2, 0, 0]
    assert inside.tolist() == [True, True, False, False]
