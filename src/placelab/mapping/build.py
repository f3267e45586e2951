"""One call from a log with poses to its occupancy-map files (what ``placelab mapbuild`` does)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from placelab.io import OccupancyMap, iter_scans, write_occupancy_map
from placelab.mapping.occupancy import OccupancyGrid, OccupancyParams, build_occupancy


@dataclass(frozen=True)
class MapBuild:
    """What :func:`mapbuild` made.

    Attributes
    ----------
    grid : OccupancyGrid
        The log-odds grid.
    yaml : Path
        The ROS map_server YAML written (the PNG beside it has the same stem).
    figure : Path or None
        The figure (map + trajectory), or None.
    poses : ndarray of float64, shape (M, 3)
        Poses of the scans mapped (for plots).
    """

    grid: OccupancyGrid
    yaml: Path
    figure: Path | None
    poses: NDArray[np.float64]


def mapbuild(
    path: str | Path,
    out_dir: str | Path,
    *,
    params: OccupancyParams | None = None,
    name: str = "map",
    figure: str | Path | None = None,
    chunk: int = 500,
    **reader_options: Any,
) -> MapBuild:
    """Build the occupancy map of the log at ``path`` (streamed in chunks of ``chunk`` scans)
    and write ``<out_dir>/<name>.yaml`` + ``.png`` (ROS map_server, trinary) and, given
    ``figure``, a figure of the map with the trajectory.

    Parameters
    ----------
    path : str or Path
        The log, with poses.
    out_dir : str or Path
        Folder of the map files.
    params : OccupancyParams or None, default=None
        How to build the grid (None: the defaults of :class:`OccupancyParams`).
    name : str, default="map"
        Stem of the map files.
    figure : str, Path or None, default=None
        Where to write the figure of the map with the trajectory (None: no figure).
    chunk : int, default=500
        Scans read at a time.
    **reader_options : Any
        Go to :func:`placelab.io.iter_scans` (``layout``, ``laser``, ``range_max``,
        ``topic``, ``odom_topic``, ``skip_bad``, ...).

    Returns
    -------
    MapBuild
        The grid, the files written and the poses.
    """
    poses: list[NDArray[np.float64]] = []

    def chunks() -> Any:
        for scans in iter_scans(path, chunk=chunk, **reader_options):
            if scans.poses is not None and scans.has_poses:
                poses.append(np.asarray(scans.poses, dtype=np.float64).copy())
            yield scans

    grid = build_occupancy(chunks(), params)
    occ = grid.to_map(source=str(path))
    yaml_path = write_occupancy_map(occ, Path(out_dir) / f"{name}.yaml")
    all_poses = np.concatenate(poses) if poses else np.zeros((0, 3))
    fig = None
    if figure is not None:
        fig = plot_occupancy(occ, all_poses, figure, title=f"{Path(path).name}: occupancy map")
    return MapBuild(grid=grid, yaml=yaml_path, figure=fig, poses=all_poses)


def plot_occupancy(
    occ: OccupancyMap,
    poses: NDArray[np.float64] | None,
    path: str | Path,
    *,
    title: str = "",
) -> Path:
    """A PNG of ``occ`` (occupied black, free white, unknown grey) with the trajectory.

    Parameters
    ----------
    occ : OccupancyMap
        The map.
    poses : ndarray of float64 of shape (M, 3), or None
        The trajectory's poses (None or empty: no trajectory).
    path : str or Path
        The PNG to write (its folder is made).
    title : str, default=""
        Title of the figure (empty: none).

    Returns
    -------
    Path
        The PNG written.
    """
    from placelab.viz import use_agg

    use_agg()
    import matplotlib.pyplot as plt

    img = np.where(occ.occupied, 0.0, np.where(occ.free, 1.0, 0.8))
    h, w = occ.shape
    fig, ax = plt.subplots(figsize=(8, max(3.0, min(12.0, 8 * h / max(w, 1)))))
    ax.imshow(img, origin="lower", extent=occ.extent, cmap="gray", vmin=0, vmax=1,
              interpolation="nearest")  # fmt: skip
    if poses is not None and len(poses):
        ax.plot(poses[:, 0], poses[:, 1], "-", color="tab:blue", lw=0.8, label="trajectory")
        ax.plot(poses[0, 0], poses[0, 1], "o", color="tab:green", ms=4, label="start")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize=8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
