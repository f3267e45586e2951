"""The scan data model: one columnar container for many laser scans of one beam layout."""

from placelab.scan.container import ScanSet
from placelab.scan.errors import ScanError
from placelab.scan.frames import LUMA_WEIGHTS, FrameSet, to_grey
from placelab.scan.grid import world_to_cells
from placelab.scan.info import SetInfo, SkippedRecord
from placelab.scan.layout import ANGLE_TOL, INCREMENT_TOL, BeamLayout
from placelab.scan.records import UNLABELED, RecordColumns
from placelab.scan.resample import JUMP_ABS, JUMP_REL, layout_overlap, resample_ranges
from placelab.scan.text import fmt_number

__all__ = [
    "ANGLE_TOL",
    "INCREMENT_TOL",
    "JUMP_ABS",
    "JUMP_REL",
    "LUMA_WEIGHTS",
    "UNLABELED",
    "BeamLayout",
    "FrameSet",
    "RecordColumns",
    "ScanError",
    "ScanSet",
    "SetInfo",
    "SkippedRecord",
    "fmt_number",
    "layout_overlap",
    "resample_ranges",
    "to_grey",
    "world_to_cells",
]
