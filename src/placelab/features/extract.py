"""The public entry points of the feature extractor: batch, scan-set and single-scan paths.

All paths run the same compiled kernel (:mod:`placelab.features._kernels`), with the arguments
normalised to one set of types (C-contiguous float64 arrays, Python floats and bools), so numba
compiles it once per process (and caches the machine code on disk, ``cache=True``).
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.features import _kernels
from placelab.features.clearance import N_CUES, cue_kernel
from placelab.features.config import HORIZON_CAP, FeatureConfig
from placelab.features.errors import FeatureError
from placelab.features.names import N_FEATURES
from placelab.features.profile import N_PROFILE, profile_kernel, sector_of_beams
from placelab.features.trail import (
    TRAIL_GAP,
    TRAIL_LAYOUT,
    TRAIL_M,
    TRAIL_TRAIN_GAPS,
    TrailBuffer,
    trail_scans,
)
from placelab.scan import BeamLayout, ScanSet

#: Largest accepted range_max (m).
_RANGE_LIMIT = 1e15
# Below this many scans a parallel batch is not worth waking the threads.
_PARALLEL_MIN_SCANS = 2048
# range_max of the trail's virtual scans: above any distance one can hold (a bin without an
# end point is inf, an invalid reading; the block is capped at HORIZON_CAP)
_TRAIL_RANGE_MAX = 1e3


@lru_cache(maxsize=32)
def _beam_tables(angle_min: float, angle_increment: float, n_beams: int) -> tuple[np.ndarray, ...]:
    """Read-only ``cos`` and ``sin`` of the beam angles ``angle_min + i * angle_increment``."""
    angles = angle_min + np.arange(n_beams, dtype=np.float64) * angle_increment
    cosb = np.cos(angles)
    sinb = np.sin(angles)
    cosb.flags.writeable = False
    sinb.flags.writeable = False
    return cosb, sinb


def _check_limits(range_min: float, range_max: float) -> tuple[float, float]:
    try:
        rmin = float(range_min)
        rmax = float(range_max)
    except (TypeError, ValueError):
        raise FeatureError(
            f"range limits: expected numbers of metres, got range_min={range_min!r}, "
            f"range_max={range_max!r}"
        ) from None
    if not (math.isfinite(rmin) and rmin >= 0.0):
        raise FeatureError(f"range_min: got {rmin!r} m, expected a finite value >= 0")
    if not (math.isfinite(rmax) and rmax > rmin):
        raise FeatureError(f"range_max: got {rmax!r} m, expected a finite value > range_min={rmin}")
    if rmax > _RANGE_LIMIT:  # keeps r^4 (kurtosis) and r^2 (area) far from overflow
        raise FeatureError(f"range_max: got {rmax!r} m, expected at most {_RANGE_LIMIT:g} m")
    return rmin, rmax


@numba.njit(cache=True)
def _relative_cap_kernel(
    r: np.ndarray, rmin: float, rmax: float, factor: float, fill_cap: bool, out: np.ndarray
) -> None:
    """:func:`relative_capped` row by row (a median of a few hundred values: microseconds,
    where NumPy's ``nanmedian`` of one scan costs half a millisecond)."""
    n = r.shape[1]
    buf = np.empty(n)
    for i in range(r.shape[0]):
        k = 0
        for j in range(n):
            v = r[i, j]
            if (v > rmin) & (v < rmax):  # NaN fails both
                buf[k] = v
                k += 1
        if k == 0:  # no valid reading: left to the policy and range_cap
            out[i] = r[i]
            continue
        cap = factor * np.median(buf[:k])
        for j in range(n):
            v = r[i, j]
            if (v > rmin) & (v < rmax):
                out[i, j] = v if v < cap else cap
            else:
                out[i, j] = cap if fill_cap else v


def relative_capped(
    ranges: ArrayLike, range_min: float, range_max: float, factor: float, invalid_policy: str
) -> NDArray[np.float64]:
    """The ranges ``(M, N)`` (m) with each scan capped at ``factor`` x the median of its own
    valid readings (``range_min < r < range_max``); under the ``"range_max"`` policy its
    invalid readings take that cap too (under ``"zero"`` they stay invalid, for the policy).
    A row without a valid reading is returned as it is. The first step of
    ``FeatureConfig(relative_cap=factor)``; the rest (policy, ``range_cap``) is the kernel's.

    Parameters
    ----------
    ranges : array_like
        ``(M, N)`` ranges (m).
    range_min, range_max : float
        The sensor's valid range limits (m).
    factor : float
        The cap as a factor of each scan's median valid range.
    invalid_policy : str
        ``"range_max"`` or ``"zero"`` (:data:`INVALID_POLICIES`).
    """
    r = np.ascontiguousarray(ranges, dtype=np.float64)
    if r.ndim != 2:
        raise FeatureError(f"ranges: expected shape (M, N), got {r.shape}")
    out = np.empty_like(r)
    _relative_cap_kernel(
        _readonly(r), float(range_min), float(range_max), float(factor),
        invalid_policy == "range_max", out,
    )  # fmt: skip
    return out


def _readonly(a: np.ndarray) -> np.ndarray:
    """A read-only view: numba compiles a separate kernel for read-only arrays (ScanSet's
    columns are read-only), so every input is passed as one, and the kernel compiles once."""
    v = a.view()
    v.flags.writeable = False
    return v


class FeatureExtractor:
    """The features of scans of one beam layout and range limits, set up once.

    Meant for the online filter: ``extractor(ranges)`` computes the 50 features of one scan
    ``(N,)`` with little per-call overhead (a few microseconds); ``extractor.batch(ranges)`` does
    the same for ``(M, N)``. One extractor must not be called from several threads at once (the
    single-scan path reuses a scratch buffer); ``batch`` is safe.

    Parameters
    ----------
    layout : BeamLayout
        The beam layout of the scans.
    range_min : float
        Smallest valid range (m); readings ``<= range_min`` are invalid.
    range_max : float
        Largest valid range (m); readings ``>= range_max`` are invalid.
    config : FeatureConfig or None, default=None
        Invalid-reading policy and range cap (default :class:`FeatureConfig()`). With
        ``config.trail`` the extractor needs the scans' poses for the trail block
        (:mod:`placelab.features.trail`): ``batch(ranges, poses=..., runs=...)``, and one
        scan at a time ``extractor(ranges, pose=...)`` in driving order, which keeps the
        last scans (:meth:`reset` at a run's start); without poses each scan's trail is the
        scan alone.
    """

    __slots__ = (
        "_cosb",
        "_cyclic",
        "_h_copy",
        "_n_out",
        "_par",
        "_par_h",
        "_scan_ro",
        "_scan_w",
        "_sector",
        "_shape1",
        "_sinb",
        "_trail_buf",
        "_trail_fx",
        "_work",
        "config",
        "layout",
        "range_max",
        "range_min",
    )

    def __init__(
        self,
        layout: BeamLayout,
        range_min: float,
        range_max: float,
        config: FeatureConfig | None = None,
    ) -> None:
        if not isinstance(layout, BeamLayout):
            raise FeatureError(f"layout: expected a BeamLayout, got {type(layout).__name__}")
        if config is None:
            config = FeatureConfig()
        elif not isinstance(config, FeatureConfig):
            raise FeatureError(f"config: expected a FeatureConfig, got {type(config).__name__}")
        self.layout = layout
        self.config = config
        self.range_min, self.range_max = _check_limits(range_min, range_max)
        cosb, sinb = _beam_tables(layout.angle_min, layout.angle_increment, layout.n_beams)
        repl = self.range_max if config.invalid_policy == "range_max" else 0.0
        cap = math.inf if config.range_cap is None else float(config.range_cap)
        self._cosb = cosb
        self._sinb = sinb
        self._cyclic = bool(layout.is_cyclic)
        self._shape1 = (layout.n_beams,)
        self._n_out = config.n_columns
        self._sector = (
            sector_of_beams(layout.angle_min, layout.angle_increment, layout.n_beams)
            if config.profile
            else None
        )
        spread = 1.0 if layout.angle_increment >= 1e-6 else 0.0
        self._par = np.array([self.range_min, self.range_max, repl, cap, spread])
        # the horizon block: the 50 at HORIZON_CAP from the raw scan; a copy of the 50 when
        # they were computed that way already (no relative cap, the cap equal to it)
        self._par_h = (
            np.array([self.range_min, self.range_max, repl, HORIZON_CAP, spread])
            if config.horizon
            else None
        )
        self._h_copy = config.relative_cap is None and cap == HORIZON_CAP
        # the trail block: the 50 of each scan's virtual full circle at HORIZON_CAP
        self._trail_fx = _trail_extractor(config.invalid_policy) if config.trail else None
        self._trail_buf = (
            TrailBuffer(layout, self.range_min, self.range_max) if config.trail else None
        )
        # scratch of the single-scan path (so one scan costs no allocation; not thread-safe)
        self._work = np.empty(_kernels.work_shape(layout.n_beams))
        self._scan_w = np.empty((1, layout.n_beams))  # the single scan, written here ...
        self._scan_ro = _readonly(self._scan_w)  # ... and passed as this (one kernel type)

    def _as_ranges(self, ranges: ArrayLike, ndim: int) -> np.ndarray:
        r = np.ascontiguousarray(ranges, dtype=np.float64)
        n = self.layout.n_beams
        if r.ndim != ndim or r.shape[-1] != n:
            want = f"({n},)" if ndim == 1 else f"(M, {n})"
            raise FeatureError(
                f"ranges: got shape {r.shape}, expected {want} for the layout "
                f"{self.layout.describe()}"
            )
        return r

    def reset(self) -> None:
        """Forget the scans of the trail (a new run starts); nothing to do without one."""
        if self._trail_buf is not None:
            self._trail_buf.reset()

    def __call__(self, ranges: ArrayLike, pose: ArrayLike | None = None) -> NDArray[np.float64]:
        """The 50 features of one scan ``ranges (N,)`` (m) as a ``(50,)`` float64 array
        (``(50 + N_CUES,)`` with ``config.cues``, the cues last; then the ``N_PROFILE``
        profile columns with ``config.profile``; then the trail's 50 with ``config.trail``;
        then the 50 at the horizon cap with ``config.horizon``).

        ``pose`` ``(3,)``: the scan's ``x, y`` (m) and ``theta`` (rad), for the trail (None or
        not finite: the trail restarts at this scan); unused without ``config.trail``."""
        # an ndarray of the right shape is copied into the scan buffer as it is (any float
        # dtype, any strides); anything else is validated first
        if not (type(ranges) is np.ndarray and ranges.shape == self._shape1):
            ranges = self._as_ranges(ranges, 1)
        self._scan_w[0] = ranges
        scan = self._scan_ro
        if self.config.relative_cap is not None:  # the cues read the raw scan, as in batch
            scan = _readonly(self._relative(self._scan_ro))
        out = np.empty((1, N_FEATURES))
        _kernels.batch_features(
            scan, self._cosb, self._sinb, self._cyclic, self._par, self._work, out
        )
        if self._n_out == N_FEATURES:
            return out[0]
        trail = None
        if self._trail_buf is not None and self._trail_fx is not None:
            trail = self._trail_fx(self._trail_buf.push(self._scan_w[0], pose))[None, :]
        return self._with_extras(self._scan_ro, out, work=self._work, trail=trail)[0]

    def _relative(self, r: np.ndarray) -> np.ndarray:
        """``r (M, N)`` after the configuration's relative cap (:func:`relative_capped`); as
        it is without one."""
        k = self.config.relative_cap
        if k is None:
            return r
        return relative_capped(r, self.range_min, self.range_max, k, self.config.invalid_policy)

    def _with_extras(
        self,
        r: np.ndarray,
        feats: np.ndarray,
        parallel: bool = False,
        work: np.ndarray | None = None,
        trail: np.ndarray | None = None,
    ) -> np.ndarray:
        """``feats`` (M, 50) with the cues of ``r`` (M, N) appended (M, 50 + N_CUES), then
        its range profile, the trail block ``trail`` (M, 50) and its horizon block when the
        configuration has them (``work``: the kernel's scratch, the single-scan path's own;
        None: a fresh one)."""
        parts = [feats, np.empty((r.shape[0], N_CUES))]
        if self._sector is not None:
            parts.append(np.empty((r.shape[0], N_PROFILE)))
        if r.shape[0]:
            cue_kernel(r, self._cosb, self._sinb, self.range_min, self.range_max, parts[1])
            if self._sector is not None:
                profile_kernel(r, self._sector, self.range_min, self.range_max, parts[2])
        if self.config.trail:
            if trail is None:
                raise FeatureError("internal: the trail block was not computed")
            parts.append(trail)
        if self._par_h is not None:
            parts.append(feats if self._h_copy else self._fifty(r, self._par_h, parallel, work))
        return np.concatenate(parts, axis=1)

    def _fifty(
        self, r: np.ndarray, par: np.ndarray, parallel: bool, work: np.ndarray | None = None
    ) -> np.ndarray:
        """The 50 features (M, 50) of the read-only ranges ``r`` (M, N) under ``par``
        (``work``: the kernel's scratch; None: a fresh one, so batches share no state)."""
        out = np.empty((r.shape[0], N_FEATURES))
        if parallel and r.shape[0] >= _PARALLEL_MIN_SCANS and numba.get_num_threads() > 1:
            n_chunks = min(r.shape[0], 4 * numba.get_num_threads())
            _kernels.batch_features_parallel(
                r, self._cosb, self._sinb, self._cyclic, par, out, n_chunks
            )
        elif r.shape[0]:
            if work is None:
                work = np.empty(self._work.shape)
            _kernels.batch_features(r, self._cosb, self._sinb, self._cyclic, par, work, out)
        return out

    def batch(
        self,
        ranges: ArrayLike,
        *,
        parallel: bool = False,
        poses: ArrayLike | None = None,
        runs: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """The features of every scan of ``ranges (M, N)`` (m) as an ``(M, 50)`` float64 array
        (``(M, 50 + N_CUES)`` with ``config.cues``, then the profile, the trail and the
        horizon block when the configuration has them).

        ``parallel=True`` splits large batches over numba's threads (``NUMBA_NUM_THREADS``).
        ``poses`` ``(M, 3)`` (``x, y`` m, ``theta`` rad) and ``runs`` ``(M,)`` place the
        trail's scans (:func:`~placelab.features.trail.trail_scans`; rows of a run in driving
        order); unused without ``config.trail``, and without them each trail is its scan.
        """
        r = _readonly(self._as_ranges(ranges, 2))
        # the 50 features read the relatively capped ranges, the cues the raw ones
        rk = (
            r
            if self.config.relative_cap is None or not r.shape[0]
            else _readonly(self._relative(r))
        )
        out = self._fifty(rk, self._par, parallel)
        if self._n_out == N_FEATURES:
            return out
        trail = None
        if self._trail_fx is not None:
            virtual = trail_scans(r, self.layout, self.range_min, self.range_max, poses, runs)
            trail = self._trail_fx.batch(virtual, parallel=parallel)
        return self._with_extras(r, out, parallel, trail=trail)


def compute_features(
    ranges: ArrayLike,
    layout: BeamLayout,
    range_min: float,
    range_max: float,
    config: FeatureConfig | None = None,
    *,
    parallel: bool = False,
    poses: ArrayLike | None = None,
    runs: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """The 50 B & P features of a batch of scans.

    Parameters
    ----------
    ranges : ArrayLike
        ``(M, N)`` ranges (m), ``N = layout.n_beams``; invalid readings (NaN, +/-inf,
        ``<= range_min``, ``>= range_max``) are handled by ``config.invalid_policy``.
    layout : BeamLayout
        The beam layout (angles) of every scan.
    range_min, range_max : float
        The sensor's valid range limits (m).
    config : FeatureConfig or None, default=None
        Invalid-reading policy and range cap; default :class:`FeatureConfig()`.
    parallel : bool, default=False
        Split large batches over numba's threads (default: one thread).
    poses, runs : array_like or None, default=None
        ``(M, 3)`` poses and ``(M,)`` runs of the scans for the trail block
        (``config.trail``; :meth:`FeatureExtractor.batch`).

    Returns
    -------
    NDArray[np.float64]
        ``(M, 50)`` float64, columns in the order of :data:`FEATURE_NAMES` (with
        ``config.cues``: ``(M, 50 + N_CUES)``, then :data:`CUE_NAMES`).
    """
    return FeatureExtractor(layout, range_min, range_max, config).batch(
        ranges, parallel=parallel, poses=poses, runs=runs
    )


def compute_features_one(
    ranges: ArrayLike,
    layout: BeamLayout,
    range_min: float,
    range_max: float,
    config: FeatureConfig | None = None,
) -> NDArray[np.float64]:
    """The 50 features of one scan ``ranges (N,)`` as a ``(50,)`` float64 array.

    For many calls with one layout, build a :class:`FeatureExtractor` once instead.

    Parameters
    ----------
    ranges : array_like
        ``(N,)`` ranges (m), ``N = layout.n_beams``.
    layout : BeamLayout
        The beam layout of the scan.
    range_min, range_max : float
        The sensor's valid range limits (m).
    config : FeatureConfig or None, default=None
        Invalid-reading policy and range cap; default :class:`FeatureConfig()`.
    """
    return FeatureExtractor(layout, range_min, range_max, config)(ranges)


def extract_features(
    scans: ScanSet, config: FeatureConfig | None = None, *, parallel: bool = False
) -> NDArray[np.float64]:
    """The ``(M, 50)`` features of every scan of a :class:`ScanSet` (its layout and limits).

    Parameters
    ----------
    scans : ScanSet
        The scans.
    config : FeatureConfig or None, default=None
        Invalid-reading policy, range cap and extra columns (default :class:`FeatureConfig()`).
    parallel : bool, default=False
        Split large batches over numba's threads.

    Returns
    -------
    NDArray[np.float64]
        ``(M, 50)`` (more columns with ``config.cues`` / ``config.profile``).
    """
    if not isinstance(scans, ScanSet):
        raise FeatureError(f"scans: expected a ScanSet, got {type(scans).__name__}")
    trail = config is not None and config.trail
    return compute_features(
        scans.ranges, scans.layout, scans.range_min, scans.range_max, config, parallel=parallel,
        poses=trail_poses(scans) if trail else None, runs=scans.runs if trail else None,
    )  # fmt: skip


def trail_poses(scans: ScanSet) -> NDArray[np.float64] | None:
    """The poses the trail block places ``scans`` by.

    Parameters
    ----------
    scans : ScanSet
        The scans.

    Returns
    -------
    ndarray or None
        ``(M, 3)``: the stored poses, NaN for every scan of a run that never moves (a log
        whose poses are all zero has no odometry, :meth:`ScanSet.steps`); None when the
        scans have no poses.
    """
    if not scans.has_poses:
        return None
    poses = np.array(scans.poses, dtype=np.float64)
    steps = scans.steps()
    runs = np.asarray(scans.runs)
    for run in scans.run_names:
        rows = runs == run
        if not np.isfinite(steps[rows]).any():
            poses[rows] = np.nan
    return poses


def trail_features(
    scans: ScanSet,
    config: FeatureConfig | None = None,
    *,
    d_max: float = TRAIL_M,
    gap: float = TRAIL_GAP,
) -> NDArray[np.float64]:
    """The trail block alone: the ``(M, 50)`` features of every scan's trail
    (:mod:`placelab.features.trail`) at :data:`~placelab.features.config.HORIZON_CAP` under
    ``config``'s invalid policy (default ``"range_max"``), the 50 columns before the horizon
    block that ``extract_features`` gives with ``config.trail``.

    Parameters
    ----------
    scans : ScanSet
        The scans (each run in driving order).
    config : FeatureConfig or None, default=None
        The configuration whose invalid policy applies.
    d_max, gap : float
        Metres of driving back and between the scans taken (:func:`trail_scans`; the
        feature block of a model uses the defaults, other values are for exploring).

    Returns
    -------
    NDArray[np.float64]
        ``(M, 50)``, columns in the order of :data:`FEATURE_NAMES`.
    """
    if not isinstance(scans, ScanSet):
        raise FeatureError(f"scans: expected a ScanSet, got {type(scans).__name__}")
    policy = "range_max" if config is None else config.invalid_policy
    virtual = trail_scans(
        scans.ranges, scans.layout, scans.range_min, scans.range_max, trail_poses(scans),
        scans.runs, d_max=d_max, gap=gap,
    )  # fmt: skip
    return _trail_extractor(policy).batch(virtual)


def _trail_extractor(invalid_policy: str) -> FeatureExtractor:
    """The extractor of the trail block: the 50 of the virtual scans at HORIZON_CAP."""
    return FeatureExtractor(
        TRAIL_LAYOUT, 0.0, _TRAIL_RANGE_MAX,
        FeatureConfig(invalid_policy=invalid_policy, range_cap=HORIZON_CAP),
    )  # fmt: skip


def horizon_features(scans: ScanSet, config: FeatureConfig) -> NDArray[np.float64]:
    """The horizon block alone: the ``(M, 50)`` features of every scan at
    :data:`~placelab.features.config.HORIZON_CAP` under ``config``'s invalid policy (its range
    cap, relative cap and training caps do not apply), the last 50 columns that
    ``extract_features`` gives with ``config.horizon``.

    Parameters
    ----------
    scans : ScanSet
        The scans.
    config : FeatureConfig
        The configuration whose invalid policy applies.

    Returns
    -------
    NDArray[np.float64]
        ``(M, 50)``, columns in the order of :data:`FEATURE_NAMES`.
    """
    return extract_features(
        scans, FeatureConfig(invalid_policy=config.invalid_policy, range_cap=HORIZON_CAP)
    )


def training_features(
    scans: ScanSet, config: FeatureConfig, *, seed: int | None = None
) -> NDArray[np.float64]:
    """The feature rows a model is fitted on: :func:`extract_features` with ``config``, but
    with ``config.train_caps`` each scan's row at one of those range caps drawn at random
    (the clearance cues, the trail and the horizon block do not depend on the cap), and with
    ``config.trail`` each scan's trail block from the scans at least one of
    :data:`~placelab.features.trail.TRAIL_TRAIN_GAPS` metres apart, drawn at random (logs
    keep a scan every 0.15-1 m, so a model must not hinge on how many scans its trails
    hold; applying a model takes every scan, gap 0).

    Parameters
    ----------
    scans : ScanSet
        The training scans.
    config : FeatureConfig
        The model's feature configuration.
    seed : int or None, default=None
        Seed of the caps and the trail gaps drawn per scan (two streams of it).

    Returns
    -------
    NDArray[np.float64]
        ``(M, F)`` feature rows.
    """
    if not (config.train_caps or config.trail):
        return extract_features(scans, config)
    if not isinstance(scans, ScanSet):
        raise FeatureError(f"scans: expected a ScanSet, got {type(scans).__name__}")
    # every column but the trail's: a trail reads the scans before it, so it is not computed
    # from a subset of the rows (the caps' groups), and its gaps are drawn once below
    rest = replace(config, trail=False)
    if not rest.train_caps:
        X = extract_features(scans, rest)
    else:
        pick = np.random.default_rng(seed).integers(len(rest.train_caps), size=len(scans))
        X = np.empty((len(scans), rest.n_columns))
        for j, cap in enumerate(rest.train_caps):
            rows = np.flatnonzero(pick == j)
            if rows.size:
                cfg = replace(rest, range_cap=cap, train_caps=())
                X[rows] = compute_features(
                    scans.ranges[rows], scans.layout, scans.range_min, scans.range_max, cfg
                )
    if not config.trail:
        return X
    at = rest.n_columns - N_FEATURES  # the trail block precedes the horizon block
    return np.concatenate([X[:, :at], training_trail(scans, config, seed=seed), X[:, at:]], axis=1)


def training_trail(
    scans: ScanSet,
    config: FeatureConfig | None = None,
    *,
    seed: int | None = None,
    d_max: float = TRAIL_M,
) -> NDArray[np.float64]:
    """The trail block of training rows: each scan's :func:`trail_features` at one of
    :data:`~placelab.features.trail.TRAIL_TRAIN_GAPS` drawn at random.

    Parameters
    ----------
    scans : ScanSet
        The training scans (each run in driving order).
    config : FeatureConfig or None, default=None
        The configuration whose invalid policy applies.
    seed : int or None, default=None
        Seed of the gaps (a stream of its own: ``[seed, 1]``, so the caps of ``train_caps``
        drawn from ``seed`` stay what they were).
    d_max : float, default=TRAIL_M
        Metres of driving back (a model's block uses the default; others are for exploring).

    Returns
    -------
    NDArray[np.float64]
        ``(M, 50)``.
    """
    rng = np.random.default_rng(None if seed is None else [seed, 1])
    pick = rng.integers(len(TRAIL_TRAIN_GAPS), size=len(scans))
    out = np.empty((len(scans), N_FEATURES))
    for j, gap in enumerate(TRAIL_TRAIN_GAPS):
        rows = pick == j
        if rows.any():
            out[rows] = trail_features(scans, config, d_max=d_max, gap=gap)[rows]
    return out
