"""The scan data model: one columnar container for many laser scans of one beam layout."""

from placelab.scan.container import UNLABELED, BeamLayout, ScanSet
from placelab.scan.errors import ScanError

__all__ = ["UNLABELED", "BeamLayout", "ScanError", "ScanSet"]
