"""Per-scan labels by pose from a labelled map, optionally through a registration.

Each scan's pose ``(x, y)`` is carried into the labelled map's frame (by a
:class:`~placelab.mapping.register.Similarity2D` when the map is in another frame) and takes
the class of the nearest labelled cell within ``radius`` (log m): a pose on a labelled cell
takes its class; a pose just outside the labelled area (a label map drawn a little narrow, a
pose on a wall pixel) takes the class beside it; a pose with no labelled cell within
``radius``, or with two classes equally near, is ``unknown`` (unlabelled).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from placelab.io import LabelMap, OccupancyMap
from placelab.mapping.errors import MappingError
from placelab.mapping.register import Registration, Similarity2D, register_scans
from placelab.scan import ScanSet, world_to_cells


@dataclass(frozen=True)
class PoseLabels:
    """Labels of poses looked up in a labelled map.

    Attributes
    ----------
    names : ndarray of str, shape (M,)
        Class per pose, ``""`` = unknown.
    distance : ndarray of float64, shape (M,)
        Distance (log m) from the pose to the nearest cell of its class (``inf`` where
        unknown).
    n_outside : int
        Poses outside the labelled map's grid.
    n_ties : int
        Poses with two classes equally near.
    n_far : int
        Poses with no labelled cell within the radius (outside or not).
    """

    names: NDArray[np.str_]
    distance: NDArray[np.float64]
    n_outside: int
    n_ties: int
    n_far: int


def label_poses(
    label_map: LabelMap,
    xy: NDArray[np.float64],
    *,
    radius: float = 0.3,
    transform: Similarity2D | None = None,
) -> PoseLabels:
    """Class of the nearest labelled cell within ``radius`` of each point (rules in the module
    docstring).

    Parameters
    ----------
    label_map : LabelMap
        The labelled map.
    xy : ndarray of float64, shape (M, 2)
        Positions in the log frame (m); NaN rows are unknown.
    radius : float, default=0.3
        Largest distance (log m) to a labelled cell.
    transform : Similarity2D or None, default=None
        Log frame -> map frame; None = the same frame.

    Returns
    -------
    PoseLabels
        The class of each point and the lookup's counts.

    Raises
    ------
    MappingError
        ``radius`` is not a distance >= 0.
    """
    from scipy import ndimage

    if not radius >= 0:
        raise MappingError(f"radius {radius!r}: expected a distance >= 0 (m)")
    t = transform or Similarity2D()
    q = t.apply(xy)
    m = q.shape[0]
    rows, cols, inside = world_to_cells(q, label_map.origin, label_map.resolution, label_map.shape)
    k = len(label_map.class_names)
    # distance (map cells) from every cell to the nearest cell of each class, read at the poses
    dist = np.full((k, m), np.inf)
    for c in range(k):
        mask = label_map.codes == c
        if not mask.any():
            continue
        d = ndimage.distance_transform_edt(~mask)
        dist[c, inside] = d[rows[inside], cols[inside]]
    dist *= label_map.resolution / t.scale  # cells -> log metres
    order = np.sort(dist, axis=0) if k else np.full((1, m), np.inf)
    best = np.argmin(dist, axis=0) if k else np.zeros(m, dtype=np.int64)
    d1 = order[0]
    d2 = order[1] if k > 1 else np.full(m, np.inf)
    near = d1 <= radius
    tie = near & (d2 <= d1 + 1e-9)  # d2 >= d1 (sorted); inf - inf would be NaN
    ok = near & ~tie
    lut = np.array([*label_map.class_names, ""], dtype=np.str_)
    names = np.where(ok, lut[np.where(ok, best, k)], "")
    return PoseLabels(
        names=names.astype(np.str_),
        distance=np.where(ok, d1, np.inf),
        n_outside=int((~inside).sum()),
        n_ties=int(tie.sum()),
        n_far=int((~near).sum()),
    )


def label_scans(
    scans: ScanSet,
    label_map: LabelMap,
    *,
    radius: float = 0.3,
    transform: Similarity2D | None = None,
) -> tuple[ScanSet, PoseLabels]:
    """A copy of ``scans`` labelled by pose from ``label_map`` (:func:`label_poses`), and the
    lookup's details.

    Parameters
    ----------
    scans : ScanSet
        The scans, with poses.
    label_map : LabelMap
        The labelled map.
    radius : float, default=0.3
        Largest distance (log m) to a labelled cell.
    transform : Similarity2D or None, default=None
        Log frame -> map frame; None = the same frame.

    Returns
    -------
    scans : ScanSet
        The labelled copy (its labels replace the old ones).
    found : PoseLabels
        The lookup's details.

    Raises
    ------
    MappingError
        The scans have no poses.
    """
    if scans.poses is None or not scans.has_poses:
        raise MappingError(
            f"{scans.info.source or 'the input'}: labels by pose need scan poses, but the "
            "input has none"
        )
    found = label_poses(label_map, scans.poses[:, :2], radius=radius, transform=transform)
    labelled = scans.with_labels(
        found.names, class_names=sorted({str(s) for s in found.names if s})
    )
    labelled.meta["labels_source"] = label_map.source or "label map"
    return labelled, found


@dataclass(frozen=True)
class LabelledLog:
    """What :func:`label_log` made.

    Attributes
    ----------
    scans : ScanSet
        The scans, labelled.
    found : PoseLabels
        The lookup's details (distances, ties, poses far from any label).
    registration : Registration or None
        The log -> map fit, or None (the map is in the log's frame).
    """

    scans: ScanSet
    found: PoseLabels
    registration: Registration | None


def label_log(
    scans: ScanSet,
    label_map: LabelMap,
    *,
    occupancy: OccupancyMap | None = None,
    register: bool = False,
    radius: float = 0.3,
    **register_options: Any,
) -> LabelledLog:
    """Label a log by pose from ``label_map``; with ``register``, first fit the similarity
    transform from the log's frame to the map's by registering the scans onto ``occupancy``
    (:func:`placelab.mapping.register_scans`), which refuses a poor fit.

    Parameters
    ----------
    scans : ScanSet
        The log's scans, with poses.
    label_map : LabelMap
        The labelled map.
    occupancy : OccupancyMap or None, default=None
        The occupancy map the labels belong to (needed with ``register``).
    register : bool, default=False
        First register the scans onto ``occupancy``.
    radius : float, default=0.3
        Largest distance (log m) to a labelled cell.
    **register_options : Any
        Go to :func:`placelab.mapping.register_scans`.

    Returns
    -------
    LabelledLog
        The labelled scans, the lookup's details and the registration.

    Raises
    ------
    MappingError
        No poses, ``register`` without ``occupancy``, or a poor fit.
    """
    reg = None
    if register:
        if occupancy is None:
            raise MappingError("registration needs the occupancy map the labels belong to")
        reg = register_scans(scans, occupancy, **register_options)
    labelled, found = label_scans(
        scans, label_map, radius=radius, transform=None if reg is None else reg.transform
    )
    return LabelledLog(scans=labelled, found=found, registration=reg)


def plot_labelled_trajectory(
    scans: ScanSet,
    path: str | Path,
    *,
    occupancy: OccupancyMap | None = None,
    label_map: LabelMap | None = None,
    transform: Similarity2D | None = None,
    title: str = "",
) -> Path:
    """A PNG of the scans' trajectory, each pose a dot coloured by its label (the classes'
    colours of every placelab figure; unknown grey), over the map (walls black, unknown grey)
    and, faintly, the labelled map's classes.

    Parameters
    ----------
    scans : ScanSet
        Labelled scans with poses (``label_scans`` / ``label_log`` output).
    path : str or Path
        The PNG to write.
    occupancy : OccupancyMap or None, default=None
        The map drawn underneath (its frame: the labelled map's).
    label_map : LabelMap or None, default=None
        The labelled map, drawn faintly under the poses.
    transform : Similarity2D or None, default=None
        Log frame -> map frame (a registration's); None = the same frame.
    title : str, default=""
        The figure's title (empty: the number of scans labelled by pose).

    Returns
    -------
    Path
        The PNG written.

    Raises
    ------
    MappingError
        The scans have no poses.
    """
    from placelab.io import atomic_write
    from placelab.viz import class_colours, use_agg

    if scans.poses is None or not scans.has_poses:
        raise MappingError("a trajectory figure needs scan poses, but the input has none")
    use_agg()
    import matplotlib.pyplot as plt

    xy = (transform or Similarity2D()).apply(scans.poses[:, :2])
    names = np.asarray(scans.label_names).astype(str)
    classes = sorted({n for n in names.tolist() if n})
    grid = occupancy if occupancy is not None else label_map
    colours = class_colours(
        tuple(sorted(set(classes) | set(label_map.class_names if label_map else ())))
    )
    fig, ax = plt.subplots(figsize=(8, 8))
    if grid is not None:
        h, w = grid.shape
        rgb = np.full((h, w, 3), 1.0)
        if label_map is not None and label_map.shape == grid.shape:
            for k, c in enumerate(label_map.class_names):
                hexc = colours[c].lstrip("#")
                col = np.array([int(hexc[i : i + 2], 16) / 255 for i in (0, 2, 4)])
                rgb[label_map.codes == k] = 0.72 + 0.28 * col  # faint: the poses are on top
        if occupancy is not None:
            rgb[occupancy.unknown] = 0.8
            rgb[occupancy.occupied] = 0.0
        x0, y0 = grid.origin[0], grid.origin[1]
        extent = (x0, x0 + w * grid.resolution, y0, y0 + h * grid.resolution)
        ax.imshow(rgb, origin="lower", extent=extent, interpolation="nearest")
    ax.plot(xy[:, 0], xy[:, 1], "-", color="0.5", lw=0.4, zorder=1)
    for c in [*classes, ""]:
        sel = names == c
        if sel.any():
            ax.scatter(xy[sel, 0], xy[sel, 1], s=5, zorder=2, color=colours[c] if c else "0.45",
                       label=f"{c or 'unknown'} ({int(sel.sum())})")  # fmt: skip
    pad = 2.0
    ax.set_xlim(float(np.nanmin(xy[:, 0])) - pad, float(np.nanmax(xy[:, 0])) + pad)
    ax.set_ylim(float(np.nanmin(xy[:, 1])) - pad, float(np.nanmax(xy[:, 1])) + pad)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.set_title(title or f"{len(scans)} scans labelled by pose", fontsize=9)
    fig.tight_layout()
    # below the map, not over it
    fig.legend(loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=len(classes) + 1,
               fontsize=8, frameon=False)  # fmt: skip
    out = Path(path)
    with atomic_write(out, "wb") as fh:
        fig.savefig(fh, dpi=110, bbox_inches="tight", format=out.suffix[1:] or "png")
    plt.close(fig)
    return out
