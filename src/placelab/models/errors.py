"""Errors of the models package."""

from placelab.exceptions import PlacelabError


class ModelError(PlacelabError, ValueError):
    """Invalid model configuration, input that does not fit a fitted model, or a model file
    that cannot be trusted or read."""
