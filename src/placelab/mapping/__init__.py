"""Semantic maps: where each kind of place is, from a classified run with poses, or from the
map's own shape.

:func:`build_semantic_map` accumulates the posteriors of the scans onto a grid
(:class:`SemanticMap`); :func:`write_semantic_map` writes it as a ROS map_server YAML + PNG
coloured by class, a label image, per-class probability layers and a figure; :func:`map_run`
does both for a :class:`~placelab.classifier.ScanPredictions` (what ``placelab map`` calls);
:class:`SemanticMapAccumulator` builds the same map one scan at a time (the ROS node's live map).
:func:`segment_map` segments an occupancy map into rooms, corridors and doorways with no labels
(:class:`Segmentation`; :func:`segment_map_file` is ``placelab segment`` from a map file, a
:class:`SegmentRequest` in, a :class:`SegmentResult` out); :func:`score_segmentation` scores it
against a labelled map. Sits above the classifier layer (it maps what a classifier said),
beside ``evaluation``.

Occupancy maps and labels by pose: :func:`build_occupancy` ray-casts a log with poses into a
log-odds :class:`OccupancyGrid` (streamed); :func:`mapbuild` writes it as map_server files (what
``placelab mapbuild`` calls). :func:`register_scans` fits the similarity transform that lays a
log onto a map (:class:`Registration`); :func:`label_scans` / :func:`label_log` label each scan
by the nearest labelled cell at its pose (:func:`label_log_files` is ``placelab label`` from
files: a :class:`LabelRequest` in, a :class:`LabelResult` out), and
:func:`plot_labelled_trajectory` draws them (``label --plot``).

Fused with the lookup: :class:`LookupFusedClassifier` is the learned DBMM with the segmented
map's class at each pose as one more member (:class:`placelab.classifier.MapLookupClassifier`),
trained on simulated scans with a lookup whose regions :func:`flip_regions` relabelled.
:class:`FusedModel` is such a model with its labelled map, saved to and loaded from a skops
file; :func:`train_fused` and :meth:`FusedModel.feature_rows` are what ``placelab train --map``
and ``placelab classify --model FUSED.skops`` call (:func:`is_fused_model` tells the files apart);
:func:`train_fused_model` is ``train --map`` from files (a :class:`FusedTrainRequest` in, a
:class:`FusedTrainResult` out).
"""

from placelab.mapping.build import MapBuild, mapbuild, plot_occupancy
from placelab.mapping.errors import MappingError
from placelab.mapping.files import SemanticMapFiles, label_values, write_semantic_map
from placelab.mapping.fused import (
    DEFAULT_REGION_ERROR,
    FusedWeights,
    LookupFusedClassifier,
    flip_regions,
)
from placelab.mapping.fused_model import (
    FUSED_TRUSTED_TYPES,
    FusedModel,
    MapFile,
    MapLookupReport,
    is_fused_model,
    train_fused,
)
from placelab.mapping.fused_training import (
    FusedTrainRequest,
    FusedTrainResult,
    train_fused_model,
)
from placelab.mapping.grid import MapMode, SemanticMap, build_semantic_map
from placelab.mapping.label import (
    LabelledLog,
    PoseLabels,
    label_log,
    label_poses,
    label_scans,
    plot_labelled_trajectory,
)
from placelab.mapping.label_files import LabelRequest, LabelResult, label_log_files
from placelab.mapping.live import SemanticMapAccumulator
from placelab.mapping.occupancy import OccupancyGrid, OccupancyParams, build_occupancy
from placelab.mapping.register import (
    Registration,
    Similarity2D,
    register_points,
    register_scans,
    scan_endpoints,
    wall_cells,
)
from placelab.mapping.run import map_run, map_scans
from placelab.mapping.segment import (
    IPA_VALUES,
    SEGMENT_CLASSES,
    ClassScore,
    Doorway,
    RegionInfo,
    Segmentation,
    SegmentParams,
    SegmentScore,
    pixel_scores,
    plot_segmentation,
    room_overlap,
    score_segmentation,
    segment_map,
    segments_from_drawn_borders,
    write_segmentation,
)
from placelab.mapping.segment_files import SegmentRequest, SegmentResult, segment_map_file

__all__ = [
    "DEFAULT_REGION_ERROR",
    "FUSED_TRUSTED_TYPES",
    "IPA_VALUES",
    "SEGMENT_CLASSES",
    "ClassScore",
    "Doorway",
    "FusedModel",
    "FusedTrainRequest",
    "FusedTrainResult",
    "FusedWeights",
    "LabelRequest",
    "LabelResult",
    "LabelledLog",
    "LookupFusedClassifier",
    "MapBuild",
    "MapFile",
    "MapLookupReport",
    "MapMode",
    "MappingError",
    "OccupancyGrid",
    "OccupancyParams",
    "PoseLabels",
    "RegionInfo",
    "Registration",
    "SegmentParams",
    "SegmentRequest",
    "SegmentResult",
    "SegmentScore",
    "Segmentation",
    "SemanticMap",
    "SemanticMapAccumulator",
    "SemanticMapFiles",
    "Similarity2D",
    "build_occupancy",
    "build_semantic_map",
    "flip_regions",
    "is_fused_model",
    "label_log",
    "label_log_files",
    "label_poses",
    "label_scans",
    "label_values",
    "map_run",
    "map_scans",
    "mapbuild",
    "pixel_scores",
    "plot_labelled_trajectory",
    "plot_occupancy",
    "plot_segmentation",
    "register_points",
    "register_scans",
    "room_overlap",
    "scan_endpoints",
    "score_segmentation",
    "segment_map",
    "segment_map_file",
    "segments_from_drawn_borders",
    "train_fused",
    "train_fused_model",
    "wall_cells",
    "write_segmentation",
    "write_semantic_map",
]
