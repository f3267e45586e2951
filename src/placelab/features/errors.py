"""Errors of the feature extractor."""

from placelab.exceptions import PlacelabError


class FeatureError(PlacelabError, ValueError):
    """Invalid input to the feature extractor: shapes, layouts, range limits or configuration."""
