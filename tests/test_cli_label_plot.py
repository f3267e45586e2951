"""``placelab label ... --plot FIG``: the trajectory coloured by the labels."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from placelab.cli.app import main
from placelab.mapping import MappingError, plot_labelled_trajectory
from placelab.scan import BeamLayout, ScanSet
from test_cli_label import _scans, _write_floor


def test_label_writes_the_trajectory_figure(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    yml, lab = _write_floor(tmp_path)
    log, _ = _scans(tmp_path)
    fig = tmp_path / "traj.png"
    code = main(["label", str(log), "--map", str(yml), "--labels", str(lab),
                 "--values", "77=room,115=corridor", "-o", str(tmp_path / "out.csv"),
                 "--plot", str(fig)])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    assert f"figure {fig}" in capsys.readouterr().out
    img = np.asarray(Image.open(fig).convert("RGB"))
    assert img.shape[0] > 200 and img.shape[1] > 200
    # the poses are drawn in the class colours: the corridor's and the room's both appear
    from placelab.viz import class_colours

    cols = class_colours(("corridor", "room"))
    for c in ("corridor", "room"):
        rgb = np.array([int(cols[c].lstrip("#")[i : i + 2], 16) for i in (0, 2, 4)])
        assert (np.abs(img.astype(int) - rgb).sum(axis=2) < 30).sum() > 5, c


def test_a_trajectory_figure_needs_poses(tmp_path: Path) -> None:
    scans = ScanSet(np.ones((2, 4)), BeamLayout.from_fov(180.0, 4), range_max=5.0)
    with pytest.raises(MappingError, match="poses"):
        plot_labelled_trajectory(scans, tmp_path / "x.png")
