"""Segmenting an occupancy map named by a file, as ``placelab segment`` promises: the map read,
segmented into rooms, corridors and doorways (no labels), the label image (and figure)
written and the regions counted.

:func:`segment_map_file` takes a :class:`SegmentRequest` (what the command line says, typed)
and returns a :class:`SegmentResult`; the command only parses its options and prints it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from placelab.io import read_occupancy_map
from placelab.mapping.segment import (
    IPA_VALUES,
    Segmentation,
    SegmentParams,
    segment_map,
    write_segmentation,
)


@dataclass(frozen=True)
class SegmentRequest:
    """Which map to segment, how, and where to write its labels.

    Attributes
    ----------
    map_path : Path
        The occupancy map: a ROS map YAML, or an image (with ``resolution``).
    output : Path
        The label image to write (PNG; a .yaml with its geometry beside it).
    plot : Path or None, default=None
        Also write a figure of the segmentation over the map.
    resolution : float or None, default=None
        Map metres per pixel (image maps; overrides the YAML's).
    params : SegmentParams, default=SegmentParams()
        The method's parameters (m).
    """

    map_path: Path
    output: Path
    plot: Path | None = None
    resolution: float | None = None
    params: SegmentParams = field(default_factory=SegmentParams)


@dataclass(frozen=True)
class SegmentResult:
    """What :func:`segment_map_file` found and wrote.

    Attributes
    ----------
    segmentation : Segmentation
        The segmentation.
    output : Path
        The label image written.
    plot : Path or None
        The figure written, or None.
    n_rooms : int
        Room regions.
    n_corridors : int
        Corridor regions.
    n_doorways : int
        Doorways.
    areas : dict[str, float]
        Area of each class (m^2).
    lines : tuple of str
        What the command prints on stdout: the counts and areas, then the label values.
    """

    segmentation: Segmentation
    output: Path
    plot: Path | None
    n_rooms: int
    n_corridors: int
    n_doorways: int
    areas: dict[str, float]
    lines: tuple[str, ...]


def _n(n: int, what: str) -> str:
    return f"{n} {what}{'' if n == 1 else 's'}"


def segment_map_file(request: SegmentRequest) -> SegmentResult:
    """Read the map, segment it, write the label image (and figure) and count the regions.

    Parameters
    ----------
    request : SegmentRequest
        The map, the method's parameters and the outputs.

    Returns
    -------
    SegmentResult
        The segmentation, its counts and areas and the lines that describe them.

    Raises
    ------
    placelab.io.InputError
        A map that cannot be read.
    """
    occ = read_occupancy_map(request.map_path, resolution=request.resolution)
    seg = segment_map(occ, request.params)
    write_segmentation(seg, request.output, plot=request.plot, background=occ)
    counts = seg.counts()
    area = {c: counts[c] * seg.resolution**2 for c in seg.class_names}
    n_rooms = sum(r.label == "room" for r in seg.region_info)
    n_corr = len(seg.region_info) - n_rooms
    n_door = len(seg.doorways)
    values = ",".join(f"{v}={c}" for c, v in IPA_VALUES.items())
    plot = request.plot
    lines = (
        f"{request.output}: {_n(n_rooms, 'room')} ({area['room']:.0f} m²), "
        f"{_n(n_corr, 'corridor')} ({area['corridor']:.0f} m²), "
        f"{_n(n_door, 'doorway')} ({area['doorway']:.1f} m²)",
        f"values: {values}{f'; figure {plot}' if plot else ''}",
    )
    return SegmentResult(seg, request.output, plot, n_rooms, n_corr, n_door, area, lines)
