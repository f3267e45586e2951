"""Errors of :mod:`placelab.classifier`."""

from __future__ import annotations

from placelab.exceptions import PlacelabError


class ClassifierError(PlacelabError, ValueError):
    """A trained classifier cannot be fitted, applied or loaded as asked: no labelled scans,
    input of another beam layout, a model file of an unknown format version, ..."""


class ClassifierWarning(UserWarning):
    """Input a trained classifier accepts, but whose features may differ from its training
    features (e.g. another maximum range and no range cap)."""
