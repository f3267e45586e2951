"""Errors of the scan data model."""

from placelab.exceptions import PlacelabError


class ScanError(PlacelabError, ValueError):
    """Invalid scan data: shapes, angles, ranges or labels that do not fit together."""
