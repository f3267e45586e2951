"""Where the robot was at a scan's stamp, from timed pose messages (odometry, a localiser's
pose), without ROS.

:class:`PoseHistory` keeps the timed planar poses (x, y, yaw) of one source and answers the pose
at a time stamp, interpolated as the bag reader of ``placelab classify`` does
(:func:`placelab.io.read_rosbag`: linearly between the two poses around the stamp, yaw
unwrapped), so that a node fed the messages of a bag places the scans where the batch path
does.

Online, the pose after a scan's stamp has often not arrived yet when the scan does. A stamp
past the newest pose by at most ``hold`` seconds takes the newest pose (no waiting, so no
latency; the error is the distance driven in that time); a stamp further out, or more than
``max_gap`` from every pose, has no pose (NaN).
"""

from __future__ import annotations

import math
from bisect import bisect_left, insort
from collections import deque

import numpy as np
from numpy.typing import NDArray

#: A pose unknown at a stamp.
NO_POSE = np.full(3, np.nan)


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def yaw_of(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rad) of a quaternion (x, y, z, w): the rotation about z of its projection onto the
    plane, as the bag reader computes it."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class PoseHistory:
    """Timed planar poses of one source, oldest first, at most ``maxlen`` of them.

    Parameters
    ----------
    max_gap : float, default=1.0
        A stamp farther than this (s) from the nearest pose has no pose (the bag
        reader's 1 s).
    hold : float, default=0.2
        A stamp past the newest pose by at most this (s) takes the newest pose.
    maxlen : int, default=4096
        Poses kept (the oldest are forgotten: a scan older than them has no pose).
    """

    def __init__(self, *, max_gap: float = 1.0, hold: float = 0.2, maxlen: int = 4096) -> None:
        self.max_gap = float(max_gap)
        self.hold = float(hold)
        self._t: deque[float] = deque(maxlen=maxlen)
        self._p: deque[tuple[float, float, float]] = deque(maxlen=maxlen)

    def __len__(self) -> int:
        return len(self._t)

    def add(self, stamp: float, x: float, y: float, yaw: float) -> None:
        """Add the pose (m, m, rad) at ``stamp`` (s); a stamp older than the newest is put in
        its place (messages may arrive out of order); time going back by more than
        ``max_gap`` (a bag played again) forgets the past."""
        if not (math.isfinite(stamp) and math.isfinite(x) and math.isfinite(y)):
            return
        pose = (float(x), float(y), _wrap(float(yaw)))
        if not self._t or stamp >= self._t[-1]:
            self._t.append(float(stamp))
            self._p.append(pose)
            return
        if stamp < self._t[-1] - self.max_gap:
            self.clear()
            self._t.append(float(stamp))
            self._p.append(pose)
            return
        t = list(self._t)
        i = bisect_left(t, stamp)
        insort(t, float(stamp))
        p = list(self._p)
        p.insert(i, pose)
        self._t = deque(t, maxlen=self._t.maxlen)
        self._p = deque(p, maxlen=self._p.maxlen)

    def clear(self) -> None:
        """Forget every pose."""
        self._t.clear()
        self._p.clear()

    def at(self, stamp: float) -> NDArray[np.float64]:
        """Pose (3,) x, y, yaw at ``stamp`` (s), :data:`NO_POSE` (NaN) when unknown."""
        n = len(self._t)
        if n == 0 or not math.isfinite(stamp):
            return NO_POSE.copy()
        t_last = self._t[-1]
        if stamp >= t_last:
            if stamp - t_last <= self.hold and stamp - t_last <= self.max_gap:
                return np.array(self._p[-1], dtype=np.float64)
            return NO_POSE.copy()
        if stamp < self._t[0]:
            return NO_POSE.copy()
        # newest first: a scan's stamp is nearly always among the last few poses
        j = n - 1
        while j > 0 and self._t[j - 1] > stamp:
            j -= 1
        if j == 0:
            j = 1
        t0, t1 = self._t[j - 1], self._t[j]
        if min(stamp - t0, t1 - stamp) > self.max_gap:
            return NO_POSE.copy()
        p0, p1 = self._p[j - 1], self._p[j]
        if t1 == t0 or stamp == t0:
            return np.array(p0, dtype=np.float64)
        f = (stamp - t0) / (t1 - t0)
        # yaw unwrapped across the two poses, then wrapped (as the bag reader does)
        dyaw = _wrap(p1[2] - p0[2])
        return np.array(
            [p0[0] + f * (p1[0] - p0[0]), p0[1] + f * (p1[1] - p0[1]), _wrap(p0[2] + f * dyaw)],
            dtype=np.float64,
        )
