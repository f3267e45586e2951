"""Heading-aware clearance cues: doorway geometry beside the 50 B & P features.

The 50 features of docs/features.md describe a scan without regard to the robot's
heading. A doorway is a narrow passage *across* the direction of travel: the robot passes
between two door jambs 0.7-1.0 m apart, with more room ahead of and behind the frame. These
cues measure that directly from the beam end points in the robot frame (x forward, y left):

* the free lateral distance on each side at the robot (the nearest end point in a strip
  ``|x| <= 0.5 m`` with ``y > 0``, resp. ``y < 0``) and the passage width (their sum; for a
  front laser this is ``r(+90 deg) + r(-90 deg)`` made robust to the angular resolution, for a
  360 deg laser the narrowest chord through the robot);
* the same width in strips 0.5-1.5 m and 1.5-2.5 m ahead and 0.5-1.5 m behind (the dip of
  the width at the robot against its neighbours is the door frame);
* the free distance straight ahead and behind (end points in a strip ``|y| <= 0.3 m``, the
  robot's half width).

Why they should transfer from simulation to real scans: they are metric lengths of the
building's structure near the robot, not statistics over every beam. Far walls, glass,
clutter beyond a few metres and the sensor's maximum range do not enter: every end point
farther than :data:`CUE_HORIZON` from the robot is ignored, as is every beam without a
return (NaN, inf, ``<= range_min``, ``>= range_max``), and a strip without an end point
reads :data:`CUE_HORIZON` per side. So the cues are the same for any range cap of at least
:data:`CUE_HORIZON` metres (none, 5, 10 m) and for any beam layout's maximum range.

They work on any beam layout (a strip is a region of the plane, not a set of beam indices):
a front 180 deg laser has no end points behind it, so its behind-cues read the horizon on
every scan (constant columns, which the classifiers ignore).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from placelab.features.errors import FeatureError

#: End points farther than this (m) from the robot are ignored by every cue, and a strip
#: without an end point reads this distance per side (a room's far wall, a corridor's end).
CUE_HORIZON = 5.0
#: Half-length (m) along the heading of the lateral strip at the robot.
STRIP_HALF = 0.5
#: Half-width (m) of the strip straight ahead / behind (about the robot's half width).
BODY_HALF = 0.3
#: Longitudinal windows (m, along the heading) of the lateral widths:
#: at the robot, 0.5-1.5 m and 1.5-2.5 m ahead, 0.5-1.5 m behind.
WIDTH_WINDOWS: tuple[tuple[float, float], ...] = (
    (-STRIP_HALF, STRIP_HALF),
    (0.5, 1.5),
    (1.5, 2.5),
    (-1.5, -0.5),
)

#: Names of the cue columns, in order (appended after the 50 features by
#: :class:`~placelab.features.FeatureExtractor` when ``FeatureConfig(cues=True)``).
CUE_NAMES: tuple[str, ...] = (
    "C1_width_here",
    "C2_side_min_here",
    "C3_side_max_here",
    "C4_width_ahead_1m",
    "C5_width_ahead_2m",
    "C6_width_behind_1m",
    "C7_width_dip",
    "C8_front_clearance",
    "C9_back_clearance",
    "C10_side_min_ahead_1m",
)
#: Number of cue columns.
N_CUES = len(CUE_NAMES)

_WINDOWS = np.array(WIDTH_WINDOWS, dtype=np.float64)


@njit(cache=True)
def _cues_into(  # type: ignore[no-untyped-def]
    ranges, cosb, sinb, rmin, rmax, horizon, strip, body, windows, out
):  # pragma: no cover
    """Cues (M, N_CUES) of ranges (M, N) into ``out``; see the module docstring."""
    m, n = ranges.shape
    n_win = windows.shape[0]
    left = np.empty(n_win)
    right = np.empty(n_win)
    for s in range(m):
        for w in range(n_win):
            left[w] = horizon
            right[w] = horizon
        front = horizon
        back = horizon
        for i in range(n):
            r = ranges[s, i]
            # no return (NaN, inf, outside the valid limits) or beyond the horizon: no point
            if not (r > rmin and r < rmax and r <= horizon):
                continue
            x = r * cosb[i]
            y = r * sinb[i]
            for w in range(n_win):
                if x >= windows[w, 0] and x <= windows[w, 1]:
                    if y > 0.0:
                        if y < left[w]:
                            left[w] = y
                    elif -y < right[w]:
                        right[w] = -y
            if abs(y) <= body:
                if x > 0.0:
                    if x < front:
                        front = x
                elif -x < back:
                    back = -x
        here = left[0] + right[0]
        ahead1 = left[1] + right[1]
        out[s, 0] = here
        out[s, 1] = min(left[0], right[0])
        out[s, 2] = max(left[0], right[0])
        out[s, 3] = ahead1
        out[s, 4] = left[2] + right[2]
        out[s, 5] = left[3] + right[3]
        # how much wider the passage is just ahead than at the robot: a door frame
        out[s, 6] = ahead1 - here
        out[s, 7] = front
        out[s, 8] = back
        out[s, 9] = min(left[1], right[1])


def compute_cues(
    ranges: ArrayLike,
    angles: ArrayLike,
    range_min: float,
    range_max: float,
) -> NDArray[np.float64]:
    """The clearance cues of a batch of scans.

    Parameters
    ----------
    ranges : array_like, shape (M, N)
        Ranges in metres; NaN, inf, values ``<= range_min`` or ``>= range_max`` are beams
        without a return and contribute no end point.
    angles : array_like, shape (N,)
        Beam angles in radians in the robot frame (0 = straight ahead, positive to the left).
    range_min, range_max : float
        The sensor's valid range limits (m).

    Returns
    -------
    ndarray, shape (M, N_CUES)
        float64, columns :data:`CUE_NAMES`, all in metres, each in ``[0, 2 * CUE_HORIZON]``
        (``C7_width_dip`` in ``[-2 * CUE_HORIZON, 2 * CUE_HORIZON]``).
    """
    r = np.ascontiguousarray(ranges, dtype=np.float64)
    a = np.ascontiguousarray(angles, dtype=np.float64)
    if r.ndim != 2 or a.ndim != 1 or r.shape[1] != a.shape[0]:
        raise FeatureError(f"cues: ranges {r.shape} and angles {a.shape} must be (M, N) and (N,)")
    rmin, rmax = float(range_min), float(range_max)
    if not (math.isfinite(rmin) and rmin >= 0.0 and rmax > rmin):
        raise FeatureError(
            f"cues: range limits must satisfy 0 <= range_min < range_max, got {rmin!r}, {rmax!r}"
        )
    out = np.empty((r.shape[0], N_CUES))
    cue_kernel(r, np.cos(a), np.sin(a), rmin, rmax, out)
    return out


#: Metres of clear view ahead that no corridor narrower than twice this allows: a scan whose
#: :func:`open_view` is at least this long was taken in an open area (a hall, an atrium, a
#: wide crossing), never in an office corridor or a furnished room.
OPEN_VIEW_M = 3.5


def open_view(
    ranges: ArrayLike, angles: ArrayLike, range_min: float, range_max: float
) -> NDArray[np.float64]:
    """How far each scan sees clear ahead: its nearest valid return among the beams within
    90 degrees of the heading (a front laser's whole field of view, a 360-degree laser's
    front half).

    A robot in the middle of a hall 10 m across sees about 5 m, one in a corridor or a
    furnished room about a metre (``benchmarks/bench_open_view.py`` prints it for the real
    logs and the simulator). Unlike the cues it has no horizon.

    Parameters
    ----------
    ranges : array_like, shape (M, N)
        Ranges in metres; NaN, inf, values ``<= range_min`` or ``>= range_max`` are beams
        without a return and are left out.
    angles : array_like, shape (N,)
        Beam angles in radians (0 = straight ahead).
    range_min, range_max : float
        The sensor's valid range limits (m).

    Returns
    -------
    ndarray, shape (M,)
        Metres; inf for a scan without a valid return in front.
    """
    r = np.asarray(ranges, dtype=np.float64)
    a = np.asarray(angles, dtype=np.float64)
    if r.ndim != 2 or a.ndim != 1 or r.shape[1] != a.shape[0]:
        raise FeatureError(
            f"open view: ranges {r.shape} and angles {a.shape} must be (M, N) and (N,)"
        )
    r = r[:, np.abs(a) <= math.pi / 2 + 1e-9]
    valid = (r > range_min) & (r < range_max)  # NaN compares False: no return
    return np.where(valid, r, np.inf).min(axis=1, initial=np.inf)


def cue_kernel(
    ranges: np.ndarray,
    cosb: np.ndarray,
    sinb: np.ndarray,
    range_min: float,
    range_max: float,
    out: np.ndarray,
) -> None:
    """:func:`compute_cues` on checked arrays into ``out`` (M, N_CUES): the path of the
    feature extractor, which has the beam tables already (no allocation per call)."""
    _cues_into(
        ranges, cosb, sinb, float(range_min), float(range_max), CUE_HORIZON, STRIP_HALF,
        BODY_HALF, _WINDOWS, out,
    )  # fmt: skip


__all__ = [
    "BODY_HALF",
    "CUE_HORIZON",
    "CUE_NAMES",
    "N_CUES",
    "OPEN_VIEW_M",
    "STRIP_HALF",
    "WIDTH_WINDOWS",
    "compute_cues",
    "cue_kernel",
    "open_view",
]
