"""The choice options of the commands as enums, so that ``--help`` lists the choices and a typo
fails at once with the list. Each enum is built from the library's own list of names."""

from __future__ import annotations

import math
from enum import StrEnum
from typing import TYPE_CHECKING

from placelab.classifier import ALIGN_METHODS, DEFAULT_MODEL
from placelab.features import INVALID_POLICIES
from placelab.models import MODEL_NAMES
from placelab.scan import BeamLayout
from placelab.sim import LASER_PRESETS

if TYPE_CHECKING:  # the members come from the library's lists at run time

    class ModelPreset(StrEnum):
        """A preset of placelab.models.MODEL_NAMES."""

    class InvalidPolicy(StrEnum):
        """A policy of placelab.features.INVALID_POLICIES."""

    class LaserPreset(StrEnum):
        """A simulator laser of placelab.sim.LASER_PRESETS."""

    class AlignMethod(StrEnum):
        """A label-free alignment of placelab.classifier.ALIGN_METHODS."""

        none = "none"

else:
    ModelPreset = StrEnum("ModelPreset", [(n, n) for n in MODEL_NAMES])
    InvalidPolicy = StrEnum("InvalidPolicy", [(n, n) for n in INVALID_POLICIES])
    LaserPreset = StrEnum("LaserPreset", [(n, n) for n in LASER_PRESETS])
    AlignMethod = StrEnum("AlignMethod", [(n, n) for n in ALIGN_METHODS])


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


#: The real sensor or log each simulator preset matches (shown by ``simulate --help`` and
#: ``info LOG``; beams, field of view and range come from the presets themselves).
SENSOR_MATCHES: dict[str, str] = {
    "default": "a generic 360 deg scanner (no particular real log)",
    "freiburg-front": "front SICK LMS of the Freiburg CARMEN logs (freiburg-079 and "
    "freiburg-101-corrected.log.gz)",
    "intel": "the Intel Research Lab (Seattle) CARMEN log (intel-corrected.log.gz)",
    "sick-361": "a SICK LMS 2xx in 0.5 deg mode with both end beams (361 readings: the MIT "
    "CSAIL logs, csail-corrected.log.gz and flirtlib mit-cscail.log)",
    "sick-180": "a SICK LMS 2xx in 1 deg mode with both end beams (181 readings)",
    "full-720": "a 360 deg scanner at 0.5 deg (e.g. two SICKs merged, --laser merge)",
    "utm-30lx": "a Hokuyo UTM-30LX (270 deg at 0.25 deg, 30 m; no log here)",
    "rplidar": "a Slamtec RPLIDAR A1/A2 (360 deg at 1 deg, 12 m; no log here)",
    "urg-04lx": "a Hokuyo URG-04LX (240 deg at 0.352 deg, 5.6 m; no log here)",
}


def sensor_lines() -> list[str]:
    """One line per simulator preset: name, beams, field of view, max range, match."""
    lines = []
    for name, cfg in LASER_PRESETS.items():
        lay = cfg.layout
        fov = math.degrees(lay.angle_increment * lay.n_beams)
        lines.append(
            f"{name}: {lay.n_beams} beams from {math.degrees(lay.angle_min):g} deg, step "
            f"{math.degrees(lay.angle_increment):g} deg ({fov:g} deg), max range "
            f"{cfg.max_range:g} m; {SENSOR_MATCHES.get(name, '')}"
        )
    return lines


def matching_sensor(layout: BeamLayout, range_max: float) -> str:
    """The ``placelab simulate`` sensor options that reproduce ``layout`` and ``range_max``:
    ``--sensor PRESET`` when a preset has the layout (plus ``--max-range`` when only the range
    differs), else explicit ``--angle-min/--increment/--beams/--max-range``.

    Parameters
    ----------
    layout : BeamLayout
        The beam layout to reproduce.
    range_max : float
        The largest range (m); not finite: no ``--max-range``.

    Returns
    -------
    str
        The options, e.g. ``--sensor intel``.
    """
    rng = f" --max-range {range_max:g}" if math.isfinite(range_max) else ""
    for name, cfg in LASER_PRESETS.items():
        if cfg.layout.matches(layout):
            same = math.isfinite(range_max) and math.isclose(cfg.max_range, range_max)
            return f"--sensor {name}" + ("" if same else rng)
    return (
        # degrees rounded to what the logs store (radians in text lose the last digits)
        f"--angle-min {round(math.degrees(layout.angle_min), 3):g} --increment "
        f"{round(math.degrees(layout.angle_increment), 4):g} --beams {layout.n_beams}{rng}"
    )
