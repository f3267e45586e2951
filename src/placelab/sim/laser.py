"""The simulated laser: beam layout, range limits and the noise model, with named presets.

Noise model, applied to the exact ranges of the ray caster (in this order):

1. moving people: ``n_people`` circles of radius ``person_radius`` (m) walking at ~1 m/s in
   the free space near the robot are cast together with the walls (see :mod:`placelab.sim.scan`);
2. Gaussian range noise with standard deviation ``noise_std + noise_rel * range`` (m);
3. beams that hit nothing within ``max_range`` read ``max_range`` (as the SICK scanners of the
   Freiburg logs, which report 81.91 m);
4. each beam independently becomes an invalid return with probability ``p_invalid`` (it reads
   ``max_range``, or NaN when ``invalid_value="nan"``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from placelab.scan import BeamLayout, ScanError
from placelab.sim.errors import SimError


@dataclass(frozen=True)
class LaserConfig:
    """A 2D laser scanner.

    Parameters
    ----------
    angle_min : float, default=-math.pi
        Angle of beam 0 (rad, 0 = robot forward, counter-clockwise).
    angle_increment : float, default=math.radians(1.0)
        Step between beams (rad).
    n_beams : int, default=360
        Beams per scan.
    max_range : float, default=30.0
        Largest range (m); beams without a hit read this value.
    range_min : float, default=0.02
        Smallest valid range (m).
    noise_std : float, default=0.01
        Gaussian range noise, constant part (m).
    noise_rel : float, default=0.002
        Gaussian range noise, part proportional to the range (fraction).
    p_invalid : float, default=0.002
        Probability that a beam is a random invalid return.
    invalid_value : Literal[max, nan], default='max'
        What an invalid return reads: ``"max"`` (``max_range``) or ``"nan"``.
    n_people : int, default=0
        Moving people (dynamic clutter) around the robot, 0 = none.
    person_radius : float, default=0.2
        Radius of a person's legs-and-body circle (m).
    """

    angle_min: float = -math.pi
    angle_increment: float = math.radians(1.0)
    n_beams: int = 360
    max_range: float = 30.0
    range_min: float = 0.02
    noise_std: float = 0.01
    noise_rel: float = 0.002
    p_invalid: float = 0.002
    invalid_value: Literal["max", "nan"] = "max"
    n_people: int = 0
    person_radius: float = 0.2

    def __post_init__(self) -> None:
        try:
            self.layout  # noqa: B018 - validates angles and beam count
        except ScanError as exc:
            raise SimError(f"laser: {exc}") from None
        if not (math.isfinite(self.max_range) and self.max_range > self.range_min >= 0.0):
            raise SimError(
                f"laser: expected 0 <= range_min < max_range, got range_min={self.range_min!r}, "
                f"max_range={self.max_range!r}"
            )
        if self.noise_std < 0 or self.noise_rel < 0:
            raise SimError(
                f"laser: noise must be >= 0, got noise_std={self.noise_std!r}, "
                f"noise_rel={self.noise_rel!r}"
            )
        if not (0.0 <= self.p_invalid < 1.0):
            raise SimError(f"laser: p_invalid must be in [0, 1), got {self.p_invalid!r}")
        if self.invalid_value not in ("max", "nan"):
            raise SimError(
                f"laser: invalid_value must be 'max' or 'nan', got {self.invalid_value!r}"
            )
        if self.n_people < 0 or self.person_radius <= 0:
            raise SimError(
                f"laser: expected n_people >= 0 and person_radius > 0, got "
                f"n_people={self.n_people!r}, person_radius={self.person_radius!r}"
            )

    @property
    def layout(self) -> BeamLayout:
        return BeamLayout(self.angle_min, self.angle_increment, self.n_beams)

    @classmethod
    def from_fov(cls, fov_deg: float, n_beams: int, **kw: Any) -> LaserConfig:
        """Beams spread evenly from ``-fov/2``; the last one a step short of ``+fov/2``."""
        try:
            lay = BeamLayout.from_fov(fov_deg, n_beams)
        except ScanError as exc:
            raise SimError(f"laser: {exc}") from None
        return cls(
            angle_min=lay.angle_min, angle_increment=lay.angle_increment, n_beams=n_beams, **kw
        )

    def with_(self, **changes: Any) -> LaserConfig:
        """A copy with some fields changed."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def apply_noise(
        self, exact: NDArray[np.float64], rng: np.random.Generator
    ) -> NDArray[np.float64]:
        """Steps 2-4 of the noise model on exact ranges ``(M, N)`` (``inf`` = no hit)."""
        r = np.array(exact, dtype=np.float64)
        hit = np.isfinite(r)
        sigma = self.noise_std + self.noise_rel * np.where(hit, r, 0.0)
        noise = rng.standard_normal(r.shape) * sigma
        r = np.where(hit, np.clip(r + noise, 0.0, self.max_range), self.max_range)
        if self.p_invalid > 0:
            bad = rng.random(r.shape) < self.p_invalid
            r[bad] = np.nan if self.invalid_value == "nan" else self.max_range
        return r


_DEG = math.pi / 180.0

#: Named laser layouts. ``freiburg-front``: the front SICK of the Freiburg CARMEN logs (360
#: beams from -90 deg in 0.5 deg steps, 81.91 m); ``intel``: the Intel lab log (180 beams from
#: -90 deg in 1 deg steps; 81.91 m as the CARMEN reader's default for FLASER lines);
#: ``sick-180``: 181 beams over -90..+90 deg (1 deg), 30 m; ``full-720``: 720 beams over
#: 360 deg (0.5 deg), 30 m; ``default``: 360 beams over 360 deg (1 deg), 30 m. Common sensors
#: without a log here (layouts as their ROS drivers publish them): ``utm-30lx``: Hokuyo
#: UTM-30LX, 1081 beams over -135..+135 deg (0.25 deg), 30 m; ``rplidar``: Slamtec RPLIDAR
#: (A1/A2), 360 beams over 360 deg (1 deg), 12 m; ``urg-04lx``: Hokuyo URG-04LX, 682 beams of
#: 360/1024 deg (0.3516 deg, 240 deg in all, centred), 5.6 m.
LASER_PRESETS: dict[str, LaserConfig] = {
    "default": LaserConfig(),
    "freiburg-front": LaserConfig(
        angle_min=-90.0 * _DEG, angle_increment=0.5 * _DEG, n_beams=360, max_range=81.91
    ),
    "intel": LaserConfig(
        angle_min=-90.0 * _DEG, angle_increment=1.0 * _DEG, n_beams=180, max_range=81.91
    ),
    "sick-361": LaserConfig(
        angle_min=-90.0 * _DEG, angle_increment=0.5 * _DEG, n_beams=361, max_range=81.91
    ),
    "sick-180": LaserConfig(
        angle_min=-90.0 * _DEG, angle_increment=1.0 * _DEG, n_beams=181, max_range=30.0
    ),
    "full-720": LaserConfig(
        angle_min=-math.pi, angle_increment=0.5 * _DEG, n_beams=720, max_range=30.0
    ),
    "utm-30lx": LaserConfig(
        angle_min=-135.0 * _DEG, angle_increment=0.25 * _DEG, n_beams=1081, max_range=30.0
    ),
    "rplidar": LaserConfig(
        angle_min=-math.pi, angle_increment=1.0 * _DEG, n_beams=360, max_range=12.0
    ),
    "urg-04lx": LaserConfig(
        angle_min=-681 / 2 * (360 / 1024) * _DEG,
        angle_increment=(360 / 1024) * _DEG,
        n_beams=682,
        max_range=5.6,
    ),
}


def laser_preset(name: str) -> LaserConfig:
    """The preset called ``name`` (see :data:`LASER_PRESETS`).

    Parameters
    ----------
    name : str
        A name of :data:`LASER_PRESETS`.

    Returns
    -------
    LaserConfig
        The preset's laser.
    """
    try:
        return LASER_PRESETS[name]
    except KeyError:
        raise SimError(
            f"laser: unknown preset {name!r}; expected one of {sorted(LASER_PRESETS)}"
        ) from None
