"""One call from a classified run to the semantic-map files (what ``placelab map`` does)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from placelab.classifier import PlaceClassifier, ScanPredictions
from placelab.mapping.errors import MappingError
from placelab.mapping.files import SemanticMapFiles, write_semantic_map
from placelab.mapping.grid import MapMode, build_semantic_map
from placelab.scan import ScanSet
from placelab.viz import map_background


def map_run(
    predictions: ScanPredictions,
    out_dir: str | Path,
    *,
    scans: ScanSet | None = None,
    resolution: float = 0.1,
    radius: float = 0.5,
    mode: MapMode = "trajectory",
    view_range: float = 4.0,
    title: str = "",
) -> SemanticMapFiles:
    """Build and write the semantic map of ``predictions`` (which need poses).

    Parameters
    ----------
    predictions : ScanPredictions
        The classified run, with poses.
    out_dir : str or Path
        Folder of the files (:func:`write_semantic_map`).
    scans : ScanSet or None, default=None
        The classified scans themselves, needed for ``mode="view"`` (their ranges and
        layout); their count must equal the predictions'. Given them, the figure draws their
        walls (simulated sets) or laser hits under the class colours.
    resolution : float, default=0.1
        Cell side (m).
    radius : float, default=0.5
        Cells within this distance (m) of a pose get the scan's vote.
    mode : {"trajectory", "view"}, default="trajectory"
        As :func:`build_semantic_map`.
    view_range : float, default=4.0
        Seen cells farther than this (m) from the pose are not voted for (``mode="view"``).
    title : str, default=""
        The figure's title.

    Returns
    -------
    SemanticMapFiles
        The files written.

    Raises
    ------
    MappingError
        The predictions have no poses, or ``mode="view"`` without ``scans`` or with a
        different number of them.
    """
    if predictions.poses is None:
        raise MappingError(
            "the predictions have no poses (x, y, theta); a semantic map needs a log with "
            "odometry or corrected poses"
        )
    ranges = layout = None
    range_max = float("inf")
    if mode == "view":
        if scans is None:
            raise MappingError(
                "mode 'view' needs the scans (ranges), not only a predictions CSV; "
                "give the log and the model"
            )
        if len(scans) != len(predictions):
            raise MappingError(
                f"{len(scans)} scans but {len(predictions)} predictions; expected the same"
            )
        ranges, layout, range_max = np.asarray(scans.ranges), scans.layout, scans.range_max
    smap = build_semantic_map(
        predictions.poses, predictions.proba, predictions.class_names,
        resolution=resolution, radius=radius, mode=mode, ranges=ranges, layout=layout,
        range_max=range_max, view_range=view_range,
    )  # fmt: skip
    background = None if scans is None else map_background(scans)
    return write_semantic_map(
        smap, out_dir, poses=predictions.poses, title=title, background=background
    )


def map_scans(
    classifier: PlaceClassifier,
    scans: ScanSet,
    out_dir: str | Path,
    *,
    resolution: float = 0.1,
    radius: float = 0.5,
    mode: MapMode = "trajectory",
    view_range: float = 4.0,
    title: str = "",
    smooth: bool = False,
    lag_m: float | None = None,
    align: str | None = None,
) -> SemanticMapFiles:
    """Classify ``scans`` (which need poses) with ``classifier`` and write their semantic map
    (see :func:`map_run`).

    Parameters
    ----------
    classifier : PlaceClassifier
        The fitted classifier.
    scans : ScanSet
        The scans, with poses.
    out_dir : str or Path
        Folder of the files.
    resolution : float, default=0.1
        Cell side (m).
    radius : float, default=0.5
        Cells within this distance (m) of a pose get the scan's vote.
    mode : {"trajectory", "view"}, default="trajectory"
        As :func:`build_semantic_map`.
    view_range : float, default=4.0
        Seen cells farther than this (m) from the pose are not voted for (``mode="view"``).
    title : str, default=""
        The figure's title (empty: the model's name and "most probable class").
    smooth : bool, default=False
        As for :meth:`PlaceClassifier.predict_proba`: smooth over the whole run.
    lag_m : float or None, default=None
        As there: a fixed lag in metres.
    align : str or None, default=None
        As there: label-free feature alignment.

    Returns
    -------
    SemanticMapFiles
        The files written.

    Raises
    ------
    MappingError
        The scans have no poses.
    """
    if not scans.has_poses:
        raise MappingError(
            "the scans have no poses (x, y, theta); a semantic map needs a log with odometry "
            "or corrected poses"
        )
    preds = classifier.classify(scans, smooth=smooth, lag_m=lag_m, align=align)
    return map_run(
        preds, out_dir, scans=scans, resolution=resolution, radius=radius, mode=mode,
        view_range=view_range, title=title or f"{classifier.model_name}: most probable class",
    )  # fmt: skip
