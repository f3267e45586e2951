"""Readers and writers: files on disk -> :class:`~placelab.scan.ScanSet` and back."""

from placelab.io.auto import FORMATS, detect_format, read_scans
from placelab.io.carmen import DEFAULT_LAYOUTS, DEFAULT_RANGE_MAX, read_carmen
from placelab.io.errors import InputError
from placelab.io.labels import UNLABELED_NAMES, apply_label_csv, labels_from_map, read_labels_for
from placelab.io.scanset import SCANSET_FORMAT_VERSION, read_scanset, write_scanset

__all__ = [
    "DEFAULT_LAYOUTS",
    "DEFAULT_RANGE_MAX",
    "FORMATS",
    "SCANSET_FORMAT_VERSION",
    "UNLABELED_NAMES",
    "InputError",
    "apply_label_csv",
    "detect_format",
    "labels_from_map",
    "read_carmen",
    "read_labels_for",
    "read_scans",
    "read_scanset",
    "write_scanset",
]
