"""Errors of :mod:`placelab.evaluation`: bad experiment files, missing data, inconsistent inputs."""

from __future__ import annotations

from placelab.exceptions import PlacelabError


class EvaluationError(PlacelabError, ValueError):
    """An experiment, its data or its predictions are not what the evaluation expects."""
