"""Readers and writers: files on disk -> :class:`~placelab.scan.ScanSet` and back."""

from placelab.io.auto import FORMATS, detect_format, iter_scans, read_scans
from placelab.io.carmen import (
    DEFAULT_LAYOUTS,
    DEFAULT_RANGE_MAX,
    MAX_LINE_BYTES,
    iter_carmen_chunks,
    read_carmen,
)
from placelab.io.cold import COLD_COARSE, COLD_PLACES, read_cold
from placelab.io.errors import InputError
from placelab.io.labels import (
    UNLABELED_NAMES,
    LabelFileKind,
    LabelRows,
    apply_label_csv,
    apply_label_rows,
    label_file_kind,
    labels_from_map,
    read_label_rows,
    read_labelled_map,
    read_labels_for,
)
from placelab.io.maps import (
    LabelMap,
    OccupancyMap,
    label_map_from_polygons,
    parse_label_values,
    read_label_map,
    read_label_polygons,
    read_label_values,
    read_occupancy_map,
    world_to_cells,
)
from placelab.io.output import atomic_write, check_output_path
from placelab.io.rgbd import image_from_msg, read_frame_folder, read_rgbd_bag, write_frame_folder
from placelab.io.rosbag import list_topics, read_rosbag
from placelab.io.scanset import SCANSET_FORMAT_VERSION, read_scanset, write_scanset

__all__ = [
    "COLD_COARSE",
    "COLD_PLACES",
    "DEFAULT_LAYOUTS",
    "DEFAULT_RANGE_MAX",
    "FORMATS",
    "MAX_LINE_BYTES",
    "SCANSET_FORMAT_VERSION",
    "UNLABELED_NAMES",
    "InputError",
    "LabelFileKind",
    "LabelMap",
    "LabelRows",
    "OccupancyMap",
    "apply_label_csv",
    "apply_label_rows",
    "atomic_write",
    "check_output_path",
    "detect_format",
    "image_from_msg",
    "iter_carmen_chunks",
    "iter_scans",
    "label_file_kind",
    "label_map_from_polygons",
    "labels_from_map",
    "list_topics",
    "parse_label_values",
    "read_carmen",
    "read_cold",
    "read_frame_folder",
    "read_label_map",
    "read_label_polygons",
    "read_label_rows",
    "read_label_values",
    "read_labelled_map",
    "read_labels_for",
    "read_occupancy_map",
    "read_rgbd_bag",
    "read_rosbag",
    "read_scans",
    "read_scanset",
    "world_to_cells",
    "write_frame_folder",
    "write_scanset",
]
