"""ROS map_server maps and label images (placelab.io.maps)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from placelab.io import (
    InputError,
    parse_label_values,
    read_label_map,
    read_label_values,
    read_occupancy_map,
)

FR = {77: "room", 115: "corridor", 179: "doorway"}


def _write_map(tmp_path: Path, img: np.ndarray, **fields: object) -> Path:
    Image.fromarray(img.astype(np.uint8)).save(tmp_path / "map.pgm")
    doc = {"image": "map.pgm", "resolution": 0.5, "origin": [-1.0, -2.0, 0.0], "negate": 0}
    doc.update(fields)
    text = "\n".join(f"{k}: {v}" for k, v in doc.items())
    (tmp_path / "map.yaml").write_text(text + "\n")
    return tmp_path / "map.yaml"


def test_yaml_map_geometry_and_thresholds(tmp_path: Path) -> None:
    img = np.full((4, 6), 254, dtype=np.uint8)  # free
    img[0, :] = 0  # top image row: occupied
    img[1, 0] = 205  # unknown grey of map_saver
    m = read_occupancy_map(_write_map(tmp_path, img))
    assert m.shape == (4, 6) and m.resolution == 0.5 and m.origin == (-1.0, -2.0, 0.0)
    # image top row = highest y: row 3 of the grid
    assert m.occupied[3].all() and not m.occupied[:3].any()
    assert m.unknown[2, 0] and m.free[0].all()
    assert m.extent == (-1.0, 2.0, -2.0, 0.0)
    rows, cols, inside = m.cells([[-0.9, -1.9], [1.9, -0.1], [5.0, 0.0]])
    assert rows.tolist()[:2] == [0, 3] and cols.tolist()[:2] == [0, 5]
    assert inside.tolist() == [True, True, False]


def test_negate_flips_occupancy(tmp_path: Path) -> None:
    img = np.zeros((3, 3), dtype=np.uint8)
    m = read_occupancy_map(_write_map(tmp_path, img, negate=1))
    assert m.free.all()


def test_missing_image_names_yaml_and_image(tmp_path: Path) -> None:
    (tmp_path / "m.yaml").write_text("image: nothere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(InputError, match=r"m\.yaml.*field 'image'.*nothere\.pgm.*not found"):
        read_occupancy_map(tmp_path / "m.yaml")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("resolution: 0.05\n", "missing field 'image'"),
        ("image: map.pgm\n", "missing field 'resolution'"),
        ("image: map.pgm\nresolution: -1\n", "positive"),
        ("image: map.pgm\nresolution: 0.1\norigin: [1, 2]\n", r"origin.*\[x, y, yaw\]"),
        ("image: map.pgm\nresolution: 0.1\norigin: [0, 0, 0.5]\n", "yaw"),
        ("image: [\n", "not valid YAML"),
        ("image: map.pgm\nresolution: 0.1\nmode: raw\n", "mode.*raw"),
    ],
)
def test_bad_yaml_fields(tmp_path: Path, text: str, match: str) -> None:
    Image.fromarray(np.zeros((2, 2), dtype=np.uint8)).save(tmp_path / "map.pgm")
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(InputError, match=match) as info:
        read_occupancy_map(tmp_path / "bad.yaml")
    assert "bad.yaml" in str(info.value)


def test_bare_image_needs_resolution(tmp_path: Path) -> None:
    Image.fromarray(np.zeros((2, 2), dtype=np.uint8)).save(tmp_path / "m.png")
    with pytest.raises(InputError, match="resolution"):
        read_occupancy_map(tmp_path / "m.png")
    assert read_occupancy_map(tmp_path / "m.png", resolution=0.05).occupied.all()


def test_label_map_lookup(tmp_path: Path) -> None:
    occ = np.full((4, 4), 255, dtype=np.uint8)
    Image.fromarray(occ).save(tmp_path / "occ.png")
    lab = np.array([[77, 77, 115, 115], [77, 77, 115, 115], [0, 179, 179, 0], [0, 0, 0, 0]])
    Image.fromarray(lab.astype(np.uint8)).save(tmp_path / "lab.png")
    m = read_occupancy_map(tmp_path / "occ.png", resolution=1.0)
    lm = read_label_map(tmp_path / "lab.png", FR, like=m)
    assert lm.class_names == ("room", "corridor", "doorway")
    # image row 0 is the top: y in [3, 4)
    got = lm.lookup([[0.5, 3.5], [2.5, 3.5], [1.5, 1.5], [0.5, 0.5], [9.0, 9.0]])
    assert got.tolist() == ["room", "corridor", "doorway", "", ""]
    assert lm.lookup_codes([[0.5, 3.5]]).tolist() == [0]


def test_label_image_of_another_size(tmp_path: Path) -> None:
    Image.fromarray(np.zeros((4, 5), dtype=np.uint8)).save(tmp_path / "occ.png")
    Image.fromarray(np.zeros((4, 6), dtype=np.uint8)).save(tmp_path / "lab.png")
    m = read_occupancy_map(tmp_path / "occ.png", resolution=1.0)
    with pytest.raises(InputError, match=r"lab\.png.*6 x 4 pixels, expected 5 x 4.*occ\.png"):
        read_label_map(tmp_path / "lab.png", FR, like=m)


def test_unknown_label_value(tmp_path: Path) -> None:
    lab = np.array([[77, 200], [0, 200]], dtype=np.uint8)
    Image.fromarray(lab).save(tmp_path / "lab.png")
    with pytest.raises(
        InputError, match=r"lab\.png.*200 \(2 px\).*row 0, column 1.*\[77, 115, 179\]"
    ):
        read_label_map(tmp_path / "lab.png", FR, resolution=1.0)
    lm = read_label_map(tmp_path / "lab.png", FR, resolution=1.0, unknown="unlabeled")
    assert (lm.codes == -1).sum() == 3


def test_value_mapping_files(tmp_path: Path) -> None:
    (tmp_path / "v.yaml").write_text("77: room\n115: corridor\n179: doorway\n")
    assert read_label_values(tmp_path / "v.yaml") == FR
    (tmp_path / "v.json").write_text('{"room": [77, 78], "corridor": 115, "wall": null}')
    with pytest.raises(InputError, match="not an integer"):
        read_label_values(tmp_path / "v.json")
    assert parse_label_values({"room": [77, 78], "corridor": 115}) == {
        77: "room",
        78: "room",
        115: "corridor",
    }
    with pytest.raises(InputError, match=r"v2\.yaml"):
        (tmp_path / "v2.yaml").write_text("- 1\n")
        read_label_values(tmp_path / "v2.yaml")


@pytest.mark.shared
def test_real_freiburg_label_maps(datasets_raw: Path) -> None:
    base = datasets_raw / "ipa-freiburg-labeled-maps/training_maps/voronoi_random_field_training"
    for b in ("Fr52", "Fr101", "intel"):
        orig = "lab_intel" if b == "intel" else b
        occ = read_occupancy_map(base / f"original_maps/{orig}_original.png", resolution=0.05)
        lm = read_label_map(
            base / f"training_maps/training_{b}.png", FR, like=occ, unknown="unlabeled"
        )
        labelled = lm.codes >= 0
        # labels sit on free space, and every free cell has a label
        assert not (labelled & occ.occupied).any()
        assert set(np.unique(lm.codes[labelled])) == {0, 1, 2}
    # Fr101 carries two stray pixel values (79, 82): the default is to say so
    with pytest.raises(InputError, match=r"training_Fr101\.png.*79 \(1 px\), 82 \(1 px\)"):
        read_label_map(base / "training_maps/training_Fr101.png", FR, resolution=0.05)


def test_label_polygons_generic_and_cold(tmp_path: Path) -> None:
    from placelab.io import label_map_from_polygons, read_label_polygons

    Image.fromarray(np.full((20, 40), 255, dtype=np.uint8)).save(tmp_path / "occ.png")
    occ = read_occupancy_map(tmp_path / "occ.png", resolution=0.5, origin=(-10.0, 0.0, 0.0))
    (tmp_path / "p.yaml").write_text(
        "regions:\n"
        "  - {label: room, polygon: [[-10, 0], [0, 0], [0, 10], [-10, 10]]}\n"
        "  - {label: door, polygon: [[-1, 4], [1, 4], [1, 5], [-1, 5]]}\n"
    )
    regions = read_label_polygons(tmp_path / "p.yaml")
    assert [r[0] for r in regions] == ["room", "door"]
    lm = label_map_from_polygons(regions, {"room": "room", "door": "doorway"}, like=occ)
    got = lm.lookup([[-5.0, 5.0], [-0.5, 4.5], [0.5, 4.5], [5.0, 5.0]])
    # the smaller polygon (the door) wins where they overlap
    assert got.tolist() == ["room", "doorway", "doorway", ""]
    with pytest.raises(InputError, match=r"polygon labels \['door'\] are not in"):
        label_map_from_polygons(regions, {"room": "room"}, like=occ)
    edges = [
        [[0, 0, 0], [4, 0, 0]],
        [[4, 0, 0], [4, 3, 0]],
        [[4, 3, 0], [0, 3, 0]],
        [[0, 3, 0], [0, 0, 0]],
    ]
    (tmp_path / "labels.json").write_text(json.dumps({"rooms": {"1-CR-1": {"outline": edges}}}))
    ((code, verts),) = read_label_polygons(tmp_path / "labels.json")
    assert code == "CR" and verts.shape == (4, 2)
    (tmp_path / "bad.json").write_text(json.dumps({"rooms": {"1-CR-1": {"outline": [[1, 2]]}}}))
    with pytest.raises(InputError, match=r"bad\.json.*outline"):
        read_label_polygons(tmp_path / "bad.json")
    (tmp_path / "none.json").write_text("{}")
    with pytest.raises(InputError, match=r"none\.json.*'regions'"):
        read_label_polygons(tmp_path / "none.json")
