"""Shared code of the RGB-D commands: frame loading (private to the CLI, so that command
modules need not import each other)."""

from __future__ import annotations

from pathlib import Path

from placelab.scan import FrameSet


def load_frames(path: Path, *, skip_bad: bool = False) -> FrameSet:
    """A frame folder (labels.csv + PNGs) or a ROS bag of Image topics -> FrameSet.

    Parameters
    ----------
    path : Path
        The frame folder, or the bag (a folder with ``metadata.yaml``, or a file).
    skip_bad : bool, default=False
        Skip bad frames instead of stopping.

    Returns
    -------
    FrameSet
        The frames.
    """
    from placelab.io import read_frame_folder, read_rgbd_bag

    if path.is_dir() and not (path / "metadata.yaml").exists():
        return read_frame_folder(path, skip_bad=skip_bad)
    return read_rgbd_bag(path, skip_bad=skip_bad)
