"""The beam layout of a 2D laser scan: start angle, angular step and number of beams.

It lives apart from :class:`~placelab.scan.ScanSet` so that the code re-expressing scans in
another layout (:mod:`placelab.scan.resample`) and the container both build on it without
importing each other.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from placelab.scan.errors import ScanError
from placelab.scan.text import fmt_number

_TWO_PI = 2.0 * math.pi
#: Largest difference (rad) of the first beam angles of two layouts that match: float32
#: sensor fields and 6-decimal text both stay well inside it (0.00057 deg).
ANGLE_TOL = 1e-5
#: Largest difference (rad) of the angular steps of two layouts that match (6-decimal text
#: rounds a step by up to 5e-7 rad).
INCREMENT_TOL = 1e-6


@dataclass(frozen=True)
class BeamLayout:
    """Angular layout of a scan, as in ROS ``sensor_msgs/LaserScan``.

    Beam ``i`` points at ``angle_min + i * angle_increment`` radians, counter-clockwise,
    0 = robot forward.

    Attributes
    ----------
    angle_min : float
        Angle of beam 0 (rad).
    angle_increment : float
        Angle between consecutive beams (rad, > 0).
    n_beams : int
        Number of beams per scan (>= 1).
    """

    angle_min: float
    angle_increment: float
    n_beams: int

    def __post_init__(self) -> None:
        try:  # strings or objects from a tampered file must give a ScanError, not a TypeError
            angle_min = float(self.angle_min)
            angle_increment = float(self.angle_increment)
        except (TypeError, ValueError):
            raise ScanError(
                f"beam layout: angle_min and angle_increment must be numbers (rad), got "
                f"angle_min={fmt_number(self.angle_min)}, "
                f"angle_increment={fmt_number(self.angle_increment)}"
            ) from None
        n_beams = self.n_beams
        if isinstance(n_beams, bool) or not isinstance(n_beams, int | np.integer | float):
            raise ScanError(
                f"beam layout: n_beams must be a positive integer, got {fmt_number(n_beams)}"
            )
        object.__setattr__(self, "angle_min", angle_min)
        object.__setattr__(self, "angle_increment", angle_increment)
        if not (math.isfinite(self.angle_min) and math.isfinite(self.angle_increment)):
            raise ScanError(
                f"beam layout: angle_min and angle_increment must be finite, got "
                f"angle_min={fmt_number(self.angle_min)}, "
                f"angle_increment={fmt_number(self.angle_increment)}"
            )
        if self.angle_increment <= 0.0:
            raise ScanError(
                f"beam layout: angles must increase (angle_increment > 0), got "
                f"angle_increment={fmt_number(self.angle_increment)} rad"
            )
        n_ok = math.isfinite(self.n_beams) and int(self.n_beams) == self.n_beams
        if not n_ok or self.n_beams < 1:
            raise ScanError(
                f"beam layout: n_beams must be a positive integer, got {fmt_number(self.n_beams)}"
            )
        if self.n_beams * self.angle_increment > _TWO_PI + 1e-6:
            raise ScanError(
                f"beam layout: {self.n_beams} beams of "
                f"{math.degrees(self.angle_increment):.4g} deg cover more than 360 deg"
            )
        object.__setattr__(self, "n_beams", int(self.n_beams))

    @classmethod
    def from_fov(cls, fov_deg: float, n_beams: int, *, centered: bool = True) -> BeamLayout:
        """Beams spread evenly over ``fov_deg`` degrees, starting at ``-fov_deg / 2``.

        The last beam lies one step short of ``+fov_deg / 2`` (so 360 beams over 360 degrees
        are cyclic and 180 beams over 180 degrees run from -90 to +89 degrees).
        """
        if not (0.0 < fov_deg <= 360.0):
            raise ScanError(
                f"beam layout: fov must be in (0, 360] degrees, got {fmt_number(fov_deg)}"
            )
        inc = math.radians(fov_deg) / n_beams
        start = -math.radians(fov_deg) / 2.0 if centered else 0.0
        return cls(start, inc, n_beams)

    @classmethod
    def from_degrees(cls, angle_min_deg: float, increment_deg: float, n_beams: int) -> BeamLayout:
        """Layout from an angle of beam 0 and a step, both in degrees."""
        return cls(math.radians(angle_min_deg), math.radians(increment_deg), n_beams)

    @property
    def angles(self) -> NDArray[np.float64]:
        """Beam angles, shape ``(n_beams,)``, radians."""
        return self.angle_min + np.arange(self.n_beams, dtype=np.float64) * self.angle_increment

    @property
    def angle_max(self) -> float:
        """Angle of the last beam (rad)."""
        return self.angle_min + (self.n_beams - 1) * self.angle_increment

    @property
    def fov(self) -> float:
        """Angular coverage ``n_beams * angle_increment`` (rad)."""
        return self.n_beams * self.angle_increment

    @property
    def is_cyclic(self) -> bool:
        """True when the scan covers the full circle (last beam neighbours beam 0)."""
        return self.n_beams * self.angle_increment >= _TWO_PI - 1e-6

    def mismatch(
        self,
        expected: BeamLayout,
        *,
        angle_tol: float = ANGLE_TOL,
        increment_tol: float = INCREMENT_TOL,
    ) -> str | None:
        """What differs between this (received) layout and ``expected``, or None if they match.

        Layouts match when they have the same beam count, their first beams lie within
        ``angle_tol`` rad and their steps within ``increment_tol`` rad. The defaults fit the
        precision the inputs store: ROS ``LaserScan`` angles are float32 (about 1e-7 rad off a
        float64 layout at +-pi), CARMEN text writes radians with 6 decimals (up to 5e-7 rad off),
        so the flirtlib fr079 log (-1.570796 at 0.008727 rad, -90.00..89.51 deg) matches the
        SICK layout -90..89.5 deg at 0.5 deg. Beams that far apart are the same beams for the
        features; any real difference in layout is larger by orders of magnitude.

        Returns
        -------
        str or None
            ``None``, or one sentence naming the value that differs, received vs expected
            (degrees), e.g. ``"angle_min -89 deg received, expected -90 deg (tolerance
            0.00057 deg)"``.
        """
        if self.n_beams != expected.n_beams:
            return f"n_beams {self.n_beams} received, expected {expected.n_beams}"
        for name, got, want, tol in (
            ("angle_min", self.angle_min, expected.angle_min, angle_tol),
            ("angle_increment", self.angle_increment, expected.angle_increment, increment_tol),
        ):
            if not abs(got - want) <= tol:
                return (
                    f"{name} {fmt_number(math.degrees(got), 8)} deg received, expected "
                    f"{fmt_number(math.degrees(want), 8)} deg (tolerance "
                    f"{fmt_number(math.degrees(tol), 2)} deg)"
                )
        return None

    def matches(
        self,
        other: BeamLayout,
        *,
        angle_tol: float = ANGLE_TOL,
        increment_tol: float = INCREMENT_TOL,
    ) -> bool:
        """True when ``other`` has the same beams within the stored precision (see
        :meth:`mismatch`, which says what differs)."""
        return self.mismatch(other, angle_tol=angle_tol, increment_tol=increment_tol) is None

    def to_dict(self) -> dict[str, float | int]:
        return {
            "angle_min": self.angle_min,
            "angle_increment": self.angle_increment,
            "n_beams": self.n_beams,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> BeamLayout:
        if not isinstance(d, Mapping):
            raise ScanError(
                f"beam layout: expected an object with angle_min, angle_increment, n_beams; "
                f"got {type(d).__name__}"
            )
        try:
            return cls(d["angle_min"], d["angle_increment"], d["n_beams"])
        except KeyError as exc:
            raise ScanError(
                f"beam layout: missing field {str(exc.args[0])[:40]!r}; expected angle_min, "
                "angle_increment (rad) and n_beams"
            ) from None

    def describe(self) -> str:
        """Human-readable summary, e.g. ``360 beams, -90.0..89.5 deg, step 0.5 deg``."""
        return (
            f"{self.n_beams} beams, {math.degrees(self.angle_min):.2f}.."
            f"{math.degrees(self.angle_max):.2f} deg, "
            f"step {math.degrees(self.angle_increment):.4g} deg"
            + (" (cyclic)" if self.is_cyclic else "")
        )
