"""Errors of the semantic-map layer."""

from placelab.exceptions import PlacelabError


class MappingError(PlacelabError, ValueError):
    """Input a semantic map cannot be built from (no poses, shapes that disagree, ...)."""
