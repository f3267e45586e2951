"""The choice options of the commands as enums, so that ``--help`` lists the choices and a typo
fails at once with the list. Each enum is built from the library's own list of names."""

from __future__ import annotations

from enum import StrEnum
from typing import TYPE_CHECKING

from placelab.classifier import DEFAULT_MODEL
from placelab.features import INVALID_POLICIES
from placelab.models import MODEL_NAMES
from placelab.sim import LASER_PRESETS

if TYPE_CHECKING:  # the members come from the library's lists at run time

    class ModelPreset(StrEnum):
        """A preset of placelab.models.MODEL_NAMES."""

    class InvalidPolicy(StrEnum):
        """A policy of placelab.features.INVALID_POLICIES."""

    class LaserPreset(StrEnum):
        """A simulator laser of placelab.sim.LASER_PRESETS."""

else:
    ModelPreset = StrEnum("ModelPreset", [(n, n) for n in MODEL_NAMES])
    InvalidPolicy = StrEnum("InvalidPolicy", [(n, n) for n in INVALID_POLICIES])
    LaserPreset = StrEnum("LaserPreset", [(n, n) for n in LASER_PRESETS])


class CarmenLaser(StrEnum):
    """Which laser of a CARMEN log (``merge``: front + rear -> 360 deg)."""

    front = "front"
    rear = "rear"
    merge = "merge"


class UnknownLabels(StrEnum):
    """What a label value outside ``--values`` becomes."""

    error = "error"
    unlabeled = "unlabeled"


class ScoreBy(StrEnum):
    """What one ``placelab score`` covers: a whole predictions file or each of its runs."""

    file = "file"
    run = "run"


#: ``placelab train --model`` default (one constant, so switching the default is one line).
DEFAULT_TRAIN_MODEL: str = DEFAULT_MODEL
