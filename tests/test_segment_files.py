"""``placelab.mapping.segment_map_file`` called as a library (no CLI): a map file segmented,
the label image, its YAML and the figure written, the result's counts and lines."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from placelab.mapping import SegmentRequest, segment_map_file
from test_fused_cli import _write_map


def test_segment_map_file(tmp_path: Path) -> None:
    yml, _ = _write_map(tmp_path / "map")
    out, fig = tmp_path / "labels.png", tmp_path / "seg.png"
    res = segment_map_file(SegmentRequest(yml, out, plot=fig))
    assert res.output == out and res.plot == fig and fig.is_file()
    assert out.with_suffix(".yaml").is_file()
    seg = res.segmentation
    assert res.n_rooms + res.n_corridors == len(seg.region_info) and res.n_rooms >= 1
    assert res.n_doorways == len(seg.doorways)
    img = np.asarray(Image.open(out))
    assert set(np.unique(img).tolist()) <= {0, 77, 115, 179}
    cells = int((img == 77).sum())
    assert res.areas["room"] == cells * seg.resolution**2
    assert res.lines[0].startswith(f"{out}: {res.n_rooms} room")
    assert res.lines[1] == f"values: 77=room,115=corridor,179=doorway; figure {fig}"
