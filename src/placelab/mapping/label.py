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

    Attributes:
        names: ``(M,)`` class per pose, ``""`` = unknown.
        distance: ``(M,)`` distance (log m) from the pose to the nearest cell of its class
            (``inf`` where unknown).
        n_outside: poses outside the labelled map's grid.
        n_ties: poses with two classes equally near.
        n_far: poses with no labelled cell within the radius (outside or not).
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

    Args:
        label_map: the labelled map.
        xy: ``(M, 2)`` positions in the log frame (m); NaN rows are unknown.
        radius: largest distance (log m) to a labelled cell.
        transform: log frame -> map frame; None = the same frame.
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

    Raises:
        MappingError: the scans have no poses.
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

    Attributes:
        scans: the scans, labelled.
        found: the lookup's details (distances, ties, poses far from any label).
        registration: the log -> map fit, or None (the map is in the log's frame).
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
    (:func:`placelab.mapping.register_scans`; ``register_options`` go to it), which refuses a
    poor fit.

    Raises:
        MappingError: no poses, ``register`` without ``occupancy``, or a poor fit.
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
