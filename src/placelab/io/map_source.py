"""A labelled occupancy map named by files: the map, its label image or labelled polygons and
their values, read into the two grids (what ``simulate --map`` and ``label`` read)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from placelab.io.errors import InputError
from placelab.io.labels import LabelFileKind, label_file_kind
from placelab.io.maps import (
    LabelMap,
    OccupancyMap,
    label_map_from_polygons,
    read_label_map,
    read_label_polygons,
    read_occupancy_map,
)


@dataclass(frozen=True)
class MapSource:
    """A labelled occupancy map to simulate runs through.

    Attributes
    ----------
    path : Path
        The occupancy map: a ROS map YAML, or an image (with ``resolution``).
    labels : Path
        Its label image (of the map's size) or labelled polygons (.json/.yaml,
        :func:`placelab.io.label_file_kind`).
    values : Mapping[Any, str or None] or None, default=None
        Label value -> class: grey values (int) for an image, polygon labels (str) for
        polygons; a class of None: no label. None: each polygon's label is its class (an
        image needs values).
    resolution : float or None, default=None
        Metres per pixel of an image map (None: from the YAML).
    origin : tuple of float or None, default=None
        ``(x, y, theta)`` of the lower-left pixel (m, rad) of an image map.
    unknown : str, default="error"
        What a label value not in ``values`` becomes: ``"error"`` or ``"unlabeled"``.
    """

    path: Path
    labels: Path
    values: Mapping[Any, str | None] | None = None
    resolution: float | None = None
    origin: tuple[float, float, float] | None = None
    unknown: Literal["error", "unlabeled"] = "error"


def read_map_source(source: MapSource) -> tuple[OccupancyMap, LabelMap]:
    """A labelled map read into the simulator's two grid records.

    Parameters
    ----------
    source : MapSource
        The map, its labels and their values.

    Returns
    -------
    occupancy : OccupancyMap
        The occupancy map.
    labels : LabelMap
        Its labels on the same grid (polygons rasterised onto it).

    Raises
    ------
    placelab.io.InputError
        A file that cannot be read, a label image without ``values`` (``option``
        ``--values``), or (``unknown="error"``) a label value not in ``source.values``.
    """
    occ = read_occupancy_map(source.path, resolution=source.resolution, origin=source.origin)
    if label_file_kind(source.labels) is LabelFileKind.POLYGONS:
        regions = read_label_polygons(source.labels)
        if source.values is None:
            classes: dict[str, str | None] = {lab: lab for lab, _ in regions}
        else:
            classes = {str(k): v for k, v in source.values.items()}
        return occ, label_map_from_polygons(regions, classes, like=occ, source=str(source.labels))
    if source.values is None:
        raise InputError("a label image needs --values (e.g. 77=room,...)", option="--values")
    return occ, read_label_map(source.labels, source.values, like=occ, unknown=source.unknown)
