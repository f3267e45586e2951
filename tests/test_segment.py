"""The zero-label map segmentation (placelab.mapping.segment_map) and its scores."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from placelab.io import OccupancyMap, read_label_map, read_labelled_map, read_occupancy_map
from placelab.mapping import (
    IPA_VALUES,
    MappingError,
    SegmentParams,
    pixel_scores,
    room_overlap,
    score_segmentation,
    segment_map,
    segments_from_drawn_borders,
    write_segmentation,
)

RES = 0.05


def _box(free: np.ndarray, x0: float, x1: float, y0: float, y1: float) -> None:
    free[round(y0 / RES) : round(y1 / RES), round(x0 / RES) : round(x1 / RES)] = True


def building(door: float = 0.9) -> OccupancyMap:
    """A 20 x 11 m floor: a 2 m x 16 m corridor (y 4-6) with two 5 x 4 m rooms above it
    (walls 0.2 m), each entered by a door ``door`` m wide centred at x = 5 and x = 12."""
    h, w = int(11 / RES), int(20 / RES)
    free = np.zeros((h, w), dtype=bool)
    _box(free, 2.0, 18.0, 4.0, 6.0)  # corridor
    _box(free, 2.5, 7.5, 6.2, 10.2)  # room A
    _box(free, 9.5, 14.5, 6.2, 10.2)  # room B
    for x in (5.0, 12.0):
        _box(free, x - door / 2, x + door / 2, 5.9, 6.3)  # door gaps through the wall
    return OccupancyMap(occupied=~free, free=free, resolution=RES, source="synthetic")


def _label_at(seg, x: float, y: float) -> str:  # type: ignore[no-untyped-def]
    code = seg.codes[int(y / RES), int(x / RES)]
    return seg.class_names[code] if code >= 0 else ""


def test_rooms_corridor_and_doorways_of_a_simple_floor() -> None:
    seg = segment_map(building())
    assert len(seg.doorways) == 2
    for d, x in zip(sorted(seg.doorways, key=lambda d: d.centre[0]), (5.0, 12.0), strict=True):
        assert abs(d.centre[0] - x) < 0.3 and abs(d.centre[1] - 6.1) < 0.4
        assert 0.7 <= d.width <= 1.1
    assert _label_at(seg, 5.0, 6.1) == "doorway"
    assert _label_at(seg, 10.0, 5.0) == "corridor"
    assert _label_at(seg, 5.0, 8.5) == "room" and _label_at(seg, 12.0, 8.5) == "room"
    assert _label_at(seg, 1.0, 1.0) == ""  # a wall cell has no label
    assert sorted(r.label for r in seg.region_info) == ["corridor", "room", "room"]
    # the band is about door_band thick along the passage, and does not spill along the walls
    # (at most the diagonal of a 0.9 m x door_band rectangle across)
    rows, cols = np.nonzero(seg.codes == seg.class_names.index("doorway"))
    left = cols * RES < 8.5
    assert np.ptp(rows[left]) * RES == pytest.approx(seg.params.door_band, abs=0.2)
    assert np.ptp(cols[left]) * RES <= np.hypot(0.9, seg.params.door_band) + 2 * RES


def test_a_gap_wider_than_a_door_is_no_doorway_but_the_rooms_stay_rooms() -> None:
    seg = segment_map(building(door=2.0))
    assert seg.doorways == ()
    # the rooms join the corridor through the open side, and are carved out of it again as
    # places much wider than the corridor
    assert _label_at(seg, 5.0, 8.5) == "room" and _label_at(seg, 12.0, 8.5) == "room"
    assert _label_at(seg, 10.0, 5.0) == "corridor"
    assert not seg.counts()["doorway"]


def test_clutter_and_rays_through_windows_change_nothing() -> None:
    plain = segment_map(building())
    m = building()
    free = m.free.copy()
    free[int(8.0 / RES) : int(8.2 / RES), int(4.0 / RES) : int(4.2 / RES)] = False  # a bin
    free[int(8.5 / RES), int(0.5 / RES) : int(2.5 / RES)] = True  # a ray out of room A
    seg = segment_map(OccupancyMap(occupied=~free, free=free, resolution=RES))
    assert len(seg.doorways) == 2
    assert sorted(r.label for r in seg.region_info) == ["corridor", "room", "room"]
    assert _label_at(seg, 1.0, 8.5) == ""  # the ray is trimmed
    same = (seg.codes == plain.codes).mean()
    assert same > 0.995


def test_label_image_uses_the_ipa_values_top_row_first() -> None:
    seg = segment_map(building())
    img = seg.label_image()
    assert img.dtype == np.uint8 and img.shape == seg.shape
    assert set(np.unique(img)) == {0, *IPA_VALUES.values()}
    np.testing.assert_array_equal(np.flipud(img)[seg.codes < 0], 0)
    assert np.flipud(img)[int(5.0 / RES), int(10.0 / RES)] == IPA_VALUES["corridor"]


def test_room_segments_give_each_doorway_to_a_neighbour() -> None:
    seg = segment_map(building())
    segs = seg.room_segments()
    assert set(np.unique(segs)) == {0, 1, 2, 3}
    assert (segs > 0).sum() == (seg.codes >= 0).sum()


def test_parameters_are_checked() -> None:
    with pytest.raises(MappingError, match="door_band"):
        SegmentParams(door_band=-1.0)
    with pytest.raises(MappingError, match="door_width_min"):
        SegmentParams(door_width_min=2.0, door_width_max=1.0)
    empty = OccupancyMap(
        occupied=np.ones((5, 5), bool), free=np.zeros((5, 5), bool), resolution=RES
    )
    with pytest.raises(MappingError, match="no free cell"):
        segment_map(empty)
    coarse = OccupancyMap(occupied=~building().free, free=building().free, resolution=0.5)
    with pytest.raises(MappingError, match="too coarse"):
        segment_map(coarse)


def test_pixel_scores_by_hand() -> None:
    truth = np.array([[0, 0, 1, 1, -1]])
    found = np.array([[0, 1, 1, 1, 0]])
    s = pixel_scores(found, truth, ("room", "corridor"))
    assert s["room"].precision == 1.0 and s["room"].recall == 0.5  # the -1 cell is left out
    assert s["corridor"].precision == pytest.approx(2 / 3) and s["corridor"].recall == 1.0
    assert s["corridor"].f_measure == pytest.approx(0.8)
    with pytest.raises(MappingError, match="same grid"):
        pixel_scores(found[:, :3], truth, ("room",))


def test_room_overlap_by_hand() -> None:
    truth = np.array([[1, 1, 1, 1, 2, 2]])
    found = np.array([[5, 5, 5, 7, 7, 7]])
    rec, prec, nt, nf = room_overlap(found, truth)
    # true 1: best 3/4; true 2: best 2/2; found 5: 3/3; found 7: 2/3
    assert rec == pytest.approx((0.75 + 1.0) / 2)
    assert prec == pytest.approx((1.0 + 2 / 3) / 2)
    assert (nt, nf) == (2, 2)


def test_segments_from_drawn_borders() -> None:
    img = np.full((4, 30), 255, np.uint8)
    img[:, 10] = 0  # a drawn border
    img[0, :] = 128  # a wall row
    segs = segments_from_drawn_borders(img, 0.1, min_segment_area=0.05)
    assert len(np.unique(segs)) == 3  # two segments and 0
    assert (np.flipud(segs)[0] == 0).all()  # row 0 of the image is the top


def test_scores_against_its_own_labels_are_perfect(tmp_path: Path) -> None:
    seg = segment_map(building())
    png = write_segmentation(seg, tmp_path / "labels.png", plot=tmp_path / "fig.png")
    assert (tmp_path / "fig.png").stat().st_size > 0
    # the YAML beside the PNG makes it a labelled map placelab reads
    lab = read_labelled_map(png)
    np.testing.assert_array_equal(lab.codes >= 0, seg.codes >= 0)
    score = score_segmentation(seg, lab, true_segments=seg.room_segments())
    assert all(c.f_measure == 1.0 for c in score.per_class.values())
    assert score.room_recall == 1.0 and score.room_precision == 1.0


@pytest.mark.shared
def test_fr52_meets_the_targets(datasets_raw: Path) -> None:
    base = datasets_raw / "ipa-freiburg-labeled-maps"
    vrf = base / "training_maps/voronoi_random_field_training"
    occ = read_occupancy_map(vrf / "original_maps/Fr52_original.png", resolution=0.05)
    values = {v: c for c, v in IPA_VALUES.items()}
    truth = read_label_map(vrf / "training_maps/training_Fr52.png", values, like=occ)
    gt = np.asarray(Image.open(base / "test_maps/Freiburg52_scan_gt_segmentation.png"))
    score = score_segmentation(
        segment_map(occ), truth, true_segments=segments_from_drawn_borders(gt, 0.05)
    )
    assert score.per_class["room"].f_measure >= 0.85
    assert score.per_class["corridor"].f_measure >= 0.85
    assert score.per_class["doorway"].f_measure >= 0.70
    assert score.room_recall >= 0.9 and score.room_precision >= 0.9


def crossing(plaza: float = 5.0) -> OccupancyMap:
    """Four 2 m wide, 8 m long corridors meeting at a square plaza ``plaza`` m wide (no
    door anywhere)."""
    size = 2 * 8.0 + plaza + 2.0
    n = int(size / RES)
    free = np.zeros((n, n), dtype=bool)
    mid = size / 2.0
    _box(free, 1.0, size - 1.0, mid - 1.0, mid + 1.0)  # west-east corridor
    _box(free, mid - 1.0, mid + 1.0, 1.0, size - 1.0)  # south-north corridor
    _box(free, mid - plaza / 2, mid + plaza / 2, mid - plaza / 2, mid + plaza / 2)
    return OccupancyMap(occupied=~free, free=free, resolution=RES, source="crossing")


def test_a_wide_crossing_of_corridors_is_corridor_not_a_room() -> None:
    """The plaza is much wider than the corridors, but they meet it along more than its own
    width (four mouths of 2 m against 5 m): a place the corridor runs through, not a room off
    it, which meets the corridor through one mouth no longer than it is wide."""
    seg = segment_map(crossing())
    mid = (2 * 8.0 + 5.0 + 2.0) / 2.0
    assert _label_at(seg, mid, mid) == "corridor"
    assert _label_at(seg, mid + 1.5, mid + 1.5) == "corridor"
    assert [r.label for r in seg.region_info] == ["corridor"]
    # with the mouths asked to be longer than the four of them are, it is carved as a room
    strict = segment_map(crossing(), SegmentParams(room_opening_ratio=2.0))
    assert _label_at(strict, mid, mid) == "room"


def test_the_figure_writes_each_doorway_width_at_its_gap() -> None:
    from placelab.mapping import plot_segmentation

    seg = segment_map(building())
    fig = plot_segmentation(seg, background=building())
    try:
        notes = sorted((t.xy, t.get_text()) for t in fig.axes[0].texts)
        assert len(notes) == len(seg.doorways) == 2
        assert notes == sorted((d.centre, f"{d.width:.2f}") for d in seg.doorways)
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)
