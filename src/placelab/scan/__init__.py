"""The scan data model: one columnar container for many laser scans of one beam layout."""

from placelab.scan.container import UNLABELED, BeamLayout, ScanSet
from placelab.scan.errors import ScanError
from placelab.scan.frames import LUMA_WEIGHTS, FrameSet, to_grey

__all__ = [
    "LUMA_WEIGHTS",
    "UNLABELED",
    "BeamLayout",
    "FrameSet",
    "ScanError",
    "ScanSet",
    "to_grey",
]
