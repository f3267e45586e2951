"""Semantic maps: accumulation onto a grid, and the files, on the real Intel log with poses."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from placelab.io import apply_label_csv, read_scans
from placelab.mapping import (
    MappingError,
    build_semantic_map,
    label_values,
    write_semantic_map,
)
from placelab.scan import BeamLayout


def test_one_scan_votes_for_the_disc_around_its_pose() -> None:
    smap = build_semantic_map([[0.0, 0.0, 0.0]], [[0.2, 0.8]], ["a", "b"],
                              resolution=0.1, radius=0.3, margin=0.5)  # fmt: skip
    voted = smap.weight > 0
    # cells whose index offset lies within 3 cells of the pose cell: a disc of 29 cells
    assert voted.sum() == 29
    np.testing.assert_allclose(smap.belief[:, voted].T, [[0.2, 0.8]] * 29, rtol=1e-6)
    assert smap.lookup([[0.0, 0.0], [5.0, 5.0]]).tolist() == [1, -1]


def test_beliefs_are_the_weighted_mean_of_the_votes() -> None:
    poses = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.05, 0.0, 0.0]]
    proba = [[1.0, 0.0], [0.0, 1.0], [0.0, 1.0]]
    smap = build_semantic_map(poses, proba, ["a", "b"], resolution=0.1, radius=0.0)
    cell = smap.lookup([[0.0, 0.0]])
    assert cell.tolist() == [1]
    row, col = np.argwhere(smap.weight == smap.weight.max())[0]
    np.testing.assert_allclose(smap.belief[:, row, col], [1 / 3, 2 / 3], rtol=1e-6)
    np.testing.assert_allclose(smap.belief.sum(axis=0)[smap.weight > 0], 1.0, rtol=1e-6)


def test_view_mode_votes_for_what_the_beams_cross_with_less_weight() -> None:
    layout = BeamLayout(angle_min=0.0, angle_increment=0.1, n_beams=1)  # one beam along +x
    smap = build_semantic_map([[0.0, 0.0, 0.0]], [[0.0, 1.0]], ["a", "b"], resolution=0.1,
                              radius=0.0, mode="view", ranges=[[2.0]], layout=layout,
                              view_weight=0.25)  # fmt: skip
    _, col = np.nonzero(smap.weight > 0)
    xs = smap.origin[0] + (col + 0.5) * smap.resolution
    assert xs.min() == pytest.approx(0.05) and xs.max() == pytest.approx(1.95)
    assert sorted(set(np.round(smap.weight[smap.weight > 0], 6).tolist())) == [0.25, 1.0]


def test_bad_input_is_refused_saying_what_was_expected() -> None:
    with pytest.raises(MappingError, match=r"poses: expected \(M, 3\)"):
        build_semantic_map([[0.0, 0.0]], [[1.0]], ["a"])
    with pytest.raises(MappingError, match="posteriors: expected shape"):
        build_semantic_map([[0.0, 0.0, 0.0]], [[1.0, 0.0]], ["a"])
    with pytest.raises(MappingError, match="no scan has a pose"):
        build_semantic_map([[np.nan] * 3], [[1.0]], ["a"])
    with pytest.raises(MappingError, match="needs the scans' ranges"):
        build_semantic_map([[0.0, 0.0, 0.0]], [[1.0]], ["a"], mode="view")


@pytest.mark.shared
def test_the_labels_of_the_real_intel_log_come_back_from_its_map(
    datasets_raw: Path, tmp_path: Path
) -> None:
    """Mapping the Intel log's true labels (as one-hot posteriors) and looking each pose up in
    the map gives back the label of nearly every scan; the files read back as written."""
    log = datasets_raw / "radish-carmen-corrected" / "intel-corrected.log.gz"
    labels = datasets_raw / "intel-place-labels" / "intel-labels.csv"
    scans = apply_label_csv(read_scans(log), labels)
    keep = np.asarray(scans.labels) >= 0
    scans = scans.select(np.flatnonzero(keep))
    names = tuple(scans.class_names)
    onehot = np.eye(len(names))[np.asarray(scans.labels)]
    smap = build_semantic_map(scans.poses, onehot, names, resolution=0.1, radius=0.3,
                              mode="view", ranges=scans.ranges, layout=scans.layout,
                              range_max=scans.range_max)  # fmt: skip
    back = smap.lookup(np.asarray(scans.poses)[:, :2])
    agree = float((back == np.asarray(scans.labels)).mean())
    assert agree > 0.9, agree  # neighbouring scans of other classes overlap near boundaries
    files = write_semantic_map(smap, tmp_path / "out", poses=scans.poses, title="Intel")
    doc = yaml.safe_load(files.yaml.read_text())
    assert doc["resolution"] == pytest.approx(0.1) and doc["classes"] == list(names)
    assert doc["origin"][:2] == pytest.approx(list(smap.origin))
    grey = np.asarray(Image.open(files.labels))[::-1]
    values = label_values(names)
    decoded = np.full(grey.shape, -1)
    for v, c in values.items():
        decoded[grey == v] = names.index(c)
    np.testing.assert_array_equal(decoded, smap.labels())
    with np.load(files.layers) as z:
        np.testing.assert_allclose(z["belief"], smap.belief)
        assert z["class_names"].tolist() == list(names)
    assert files.figure is not None and files.figure.stat().st_size > 10_000


@pytest.mark.shared
def test_map_command_on_the_real_intel_log(datasets_raw: Path, tmp_path: Path) -> None:
    """simulate -> train -> map through the real entry point, on the real Intel log."""
    from placelab.cli.app import main

    log = datasets_raw / "radish-carmen-corrected" / "intel-corrected.log.gz"
    sim, model, out = tmp_path / "sim", tmp_path / "m.skops", tmp_path / "map"
    assert main(["simulate", "--building", "fr52", "--laser", "intel", "--scale", "0.2",
                 "-o", str(sim)]) == 0  # fmt: skip
    assert main(["train", str(sim), "--model", "svm-b", "-o", str(model)]) == 0
    assert main(["map", str(log), "--model", str(model), "-o", str(out), "--view"]) == 0
    doc = yaml.safe_load((out / "semantic_map.yaml").read_text())
    img = np.asarray(Image.open(out / doc["image"]))
    assert img.ndim == 3 and img.shape[2] == 3
    with np.load(out / "semantic_map_layers.npz") as z:
        belief, weight = z["belief"], z["weight"]
        assert z["class_names"].tolist() == doc["classes"]
    assert belief.shape[1:] == weight.shape == img.shape[:2]
    # the Intel lab is about 30 x 30 m: the voted area is of that order, not a speck
    area = (weight > 0).sum() * doc["resolution"] ** 2
    assert 200 < area < 2500, area
    np.testing.assert_allclose(belief.sum(axis=0)[weight > 0], 1.0, atol=1e-5)
    assert main(["map", str(log), "--model", str(model), "--resolution", "0"]) == 2


def test_the_figure_legend_is_below_the_map_not_over_it() -> None:
    from placelab.mapping.files import _draw
    from placelab.viz import class_colours

    poses = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
    smap = build_semantic_map(poses, [[0.9, 0.1], [0.2, 0.8]], ["a", "b"], resolution=0.1)
    rgb = np.zeros((*smap.shape, 3), dtype=np.uint8)
    fig = _draw(smap, rgb, class_colours(["a", "b"]), poses, "t")
    assert all(ax.get_legend() is None for ax in fig.axes)
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["a", "b", "trajectory"]
    fig.canvas.draw()
    box, axbox = legend.get_window_extent(), fig.axes[0].get_window_extent()
    assert box.y1 <= axbox.y0  # entirely below the map
