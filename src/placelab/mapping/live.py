"""A semantic map built one scan at a time (a robot's live map), with the votes of
:func:`~placelab.mapping.build_semantic_map`.

:class:`SemanticMapAccumulator` takes each scan's pose and posterior as it comes and keeps the
summed votes on a grid that grows (by whole cells, so no vote moves) when the robot drives
off its edge; :meth:`~SemanticMapAccumulator.snapshot` is the :class:`SemanticMap` of the scans
so far, cut to the box around their poses that the batch map has. Given the batch map's
origin, the snapshot after the scans of a run equals ``build_semantic_map`` of that run
(tested), so the live map and ``placelab map`` agree.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from placelab.mapping.errors import MappingError
from placelab.mapping.grid import (
    MapMode,
    SemanticMap,
    disc_offsets,
    scan_votes,
    view_ranges,
)
from placelab.scan import BeamLayout


class SemanticMapAccumulator:
    """Accumulate the class beliefs of scans onto a growing grid, one scan at a time.

    Parameters
    ----------
    class_names : sequence of str
        The K classes (columns of every posterior).
    resolution : float, default=0.1
        Cell side (m), as in :func:`~placelab.mapping.build_semantic_map`.
    radius : float, default=0.5
        Cells within this distance (m) of a pose get the scan's vote (as there).
    mode : {"trajectory", "view"}, default="trajectory"
        As there; ``mode="view"`` needs ``layout`` and each scan's ranges.
    layout : BeamLayout or None, default=None
        Beam layout of the scans' ranges (``mode="view"``).
    range_max : float, default=inf
        The sensor's maximum range (m), as there.
    view_range : float, default=4.0
        Seen cells farther than this (m) from the pose are not voted for (as there).
    view_weight : float, default=0.25
        Weight of a seen cell's vote (as there).
    margin : float, default=1.0
        Free border around what was voted for (m), as there.
    origin : tuple[float, float] or None, default=None
        World (x, y) (m) of a cell corner of the grid's lattice (None: the first pose minus
        the reach, as the batch map of a run starting there).
    grow : float, default=10.0
        Metres added beyond the needed area when the grid grows (fewer copies).

    Attributes
    ----------
    n_scans : int
        Scans placed so far.
    n_skipped : int
        Scans left out because their pose was unknown (NaN).

    Raises
    ------
    MappingError
        A bad ``resolution``, ``radius`` or ``mode``, ``mode="view"`` without ``layout``, or
        no class.
    """

    def __init__(
        self,
        class_names: Sequence[str],
        *,
        resolution: float = 0.1,
        radius: float = 0.5,
        mode: MapMode = "trajectory",
        layout: BeamLayout | None = None,
        range_max: float = float("inf"),
        view_range: float = 4.0,
        view_weight: float = 0.25,
        margin: float = 1.0,
        origin: tuple[float, float] | None = None,
        grow: float = 10.0,
    ) -> None:
        if not resolution > 0 or not radius >= 0:
            raise MappingError(
                f"resolution and radius: expected resolution > 0 and radius >= 0 (m), got "
                f"{resolution} and {radius}"
            )
        if mode not in ("trajectory", "view"):
            raise MappingError(f"mode: expected 'trajectory' or 'view', got {mode!r}")
        if mode == "view" and layout is None:
            raise MappingError("mode 'view' needs the scans' beam layout")
        if len(class_names) < 1:
            raise MappingError("class_names: expected at least one class")
        self.class_names = tuple(str(c) for c in class_names)
        self.resolution = float(resolution)
        self.mode: MapMode = mode
        self.layout = layout
        self.range_max = float(range_max)
        self.view_range = float(view_range)
        self.view_weight = float(view_weight)
        self.reach = max(radius, view_range if mode == "view" else 0.0) + margin
        self._grow = max(0.0, float(grow))
        self._dr, self._dc = disc_offsets(radius, resolution)
        self._anchor = origin
        k = len(self.class_names)
        # the grid's cell (0, 0) is lattice cell (_r0, _c0) counted from the anchor
        self._r0 = self._c0 = 0
        self._acc = np.zeros((k, 0, 0))
        self._wsum = np.zeros((0, 0))
        self._lo = np.array([math.inf, math.inf])
        self._hi = np.array([-math.inf, -math.inf])
        self.n_scans = 0
        #: scans left out because their pose was unknown (NaN)
        self.n_skipped = 0

    def _lattice(self, x: float, y: float) -> tuple[int, int]:
        """Lattice (row, col) of a world point, counted from the anchor."""
        assert self._anchor is not None
        return (
            math.floor((y - self._anchor[1]) / self.resolution),
            math.floor((x - self._anchor[0]) / self.resolution),
        )

    def _cover(self, x: float, y: float) -> None:
        """Grow the grid (by whole cells) so that it holds the reach box around (x, y)."""
        if self._anchor is None:
            self._anchor = (x - self.reach, y - self.reach)
        lo_r, lo_c = self._lattice(x - self.reach, y - self.reach)
        hi_r, hi_c = self._lattice(x + self.reach, y + self.reach)
        h, w = self._wsum.shape
        if (
            h
            and lo_r >= self._r0
            and lo_c >= self._c0
            and hi_r < self._r0 + h
            and (hi_c < self._c0 + w)
        ):
            return
        extra = math.ceil(self._grow / self.resolution)
        if h == 0:
            r0, c0, r1, c1 = lo_r, lo_c, hi_r + 1, hi_c + 1
        else:
            r0 = min(self._r0, lo_r - (extra if lo_r < self._r0 else 0))
            c0 = min(self._c0, lo_c - (extra if lo_c < self._c0 else 0))
            r1 = max(self._r0 + h, hi_r + 1 + (extra if hi_r >= self._r0 + h else 0))
            c1 = max(self._c0 + w, hi_c + 1 + (extra if hi_c >= self._c0 + w else 0))
        acc = np.zeros((len(self.class_names), r1 - r0, c1 - c0))
        wsum = np.zeros((r1 - r0, c1 - c0))
        if h:
            dr, dc = self._r0 - r0, self._c0 - c0
            acc[:, dr : dr + h, dc : dc + w] = self._acc
            wsum[dr : dr + h, dc : dc + w] = self._wsum
        self._acc, self._wsum, self._r0, self._c0 = acc, wsum, r0, c0

    def add(self, pose: ArrayLike, posterior: ArrayLike, ranges: ArrayLike | None = None) -> bool:
        """Add one scan.

        Parameters
        ----------
        pose : array-like, shape (3,)
            The scan's pose x, y, theta (m, m, rad).
        posterior : array-like, shape (K,)
            The scan's posterior, columns :attr:`class_names`.
        ranges : array-like of shape (N,), or None, default=None
            Its ranges (m), for ``mode="view"``.

        Returns
        -------
        bool
            False (and counted in :attr:`n_skipped`) when the pose is not finite: the scan
            cannot be placed.

        Raises
        ------
        MappingError
            A pose, posterior or ranges of the wrong shape, a posterior that is not finite
            probabilities >= 0, or ``mode="view"`` without ranges.
        """
        p = np.asarray(pose, dtype=np.float64).reshape(-1)
        q = np.asarray(posterior, dtype=np.float64).reshape(-1)
        if p.shape != (3,):
            raise MappingError(f"pose: expected x, y, theta (3,), got shape {p.shape}")
        if q.shape != (len(self.class_names),) or not np.isfinite(q).all() or (q < 0).any():
            raise MappingError(
                f"posterior: expected {len(self.class_names)} finite probabilities >= 0 for "
                f"classes {list(self.class_names)}, got {q.tolist()}"
            )
        if not np.isfinite(p).all():
            self.n_skipped += 1
            return False
        view = None
        if self.mode == "view":
            assert self.layout is not None
            if ranges is None:
                raise MappingError("mode 'view' needs each scan's ranges")
            r = np.asarray(ranges, dtype=np.float64).reshape(-1)
            if r.shape != (self.layout.n_beams,):
                raise MappingError(
                    f"ranges: expected ({self.layout.n_beams},) for the layout, got {r.shape}"
                )
            r = view_ranges(r, self.range_max, self.view_range)
        self._cover(float(p[0]), float(p[1]))
        assert self._anchor is not None
        h, w = self._wsum.shape
        origin = (
            self._anchor[0] + self._c0 * self.resolution,
            self._anchor[1] + self._r0 * self.resolution,
        )
        row, col = self._lattice(float(p[0]), float(p[1]))
        if self.mode == "view":
            assert self.layout is not None
            view = (p, r, self.layout.angles, origin, self.resolution)
        flat, weights = scan_votes(
            row - self._r0, col - self._c0, self._dr, self._dc, (h, w), view, self.view_weight
        )
        wflat = self._wsum.reshape(-1)
        np.add.at(wflat, flat, weights)
        acc = self._acc.reshape(len(self.class_names), -1)
        acc[:, flat] += q[:, None] * weights[None, :]
        self._lo = np.minimum(self._lo, p[:2])
        self._hi = np.maximum(self._hi, p[:2])
        self.n_scans += 1
        return True

    def add_many(self, poses: ArrayLike, proba: ArrayLike, ranges: ArrayLike | None = None) -> int:
        """:meth:`add` every row.

        Parameters
        ----------
        poses : array-like, shape (M, 3)
            The pose x, y, theta (m, m, rad) of each scan.
        proba : array-like, shape (M, K)
            Their posteriors.
        ranges : array-like of shape (M, N), or None, default=None
            Their ranges (m), for ``mode="view"``.

        Returns
        -------
        int
            The number of scans placed.
        """
        p = np.asarray(poses, dtype=np.float64)
        q = np.asarray(proba, dtype=np.float64)
        if p.ndim != 2 or q.ndim != 2 or p.shape[0] != q.shape[0]:
            raise MappingError(
                f"poses (M, 3) and posteriors (M, K): got shapes {p.shape} and {q.shape}"
            )
        r = None if ranges is None else np.asarray(ranges, dtype=np.float64)
        return sum(self.add(p[i], q[i], None if r is None else r[i]) for i in range(p.shape[0]))

    def snapshot(self) -> SemanticMap:
        """The semantic map of the scans so far, on the box of their poses plus the reach
        (the batch map's extent).

        Returns
        -------
        SemanticMap
            The map.

        Raises
        ------
        MappingError
            Before the first placed scan.
        """
        if self.n_scans == 0 or self._anchor is None:
            raise MappingError("no scan with a pose has been added yet; the map is empty")
        res = self.resolution
        lo_r, lo_c = self._lattice(self._lo[0] - self.reach, self._lo[1] - self.reach)
        x0 = self._anchor[0] + lo_c * res
        y0 = self._anchor[1] + lo_r * res
        w = int(np.ceil((self._hi[0] + self.reach - x0) / res))
        h = int(np.ceil((self._hi[1] + self.reach - y0) / res))
        # what lies outside the stored grid holds no votes
        out_acc = np.zeros((len(self.class_names), h, w))
        out_w = np.zeros((h, w))
        gh, gw = self._wsum.shape
        a_r, a_c = max(lo_r, self._r0), max(lo_c, self._c0)
        b_r, b_c = min(lo_r + h, self._r0 + gh), min(lo_c + w, self._c0 + gw)
        if a_r < b_r and a_c < b_c:
            src = (slice(a_r - self._r0, b_r - self._r0), slice(a_c - self._c0, b_c - self._c0))
            dst = (slice(a_r - lo_r, b_r - lo_r), slice(a_c - lo_c, b_c - lo_c))
            out_acc[:, dst[0], dst[1]] = self._acc[:, src[0], src[1]]
            out_w[dst] = self._wsum[src]
        with np.errstate(invalid="ignore", divide="ignore"):
            belief = np.where(out_w > 0, out_acc / np.where(out_w > 0, out_w, 1.0), 0.0)
        return SemanticMap(
            class_names=self.class_names,
            belief=belief.astype(np.float32),
            weight=out_w.astype(np.float32),
            resolution=res,
            origin=(float(x0), float(y0)),
        )
