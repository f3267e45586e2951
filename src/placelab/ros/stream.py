"""The robot side without ROS: one ``sensor_msgs/LaserScan``-like message in, label out.

:class:`ScanStream` holds what a node needs between messages (the online classifier, the last
time stamp, the beam layout it checked) so that the ROS node itself is only subscriptions and
publishers, and everything it decides can be tested without a ROS installation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.classifier import (
    DEFAULT_PRIOR_SCANS,
    ClassifierError,
    PlaceClassifier,
    StampedPosterior,
)
from placelab.exceptions import PlacelabError
from placelab.models import reduced_set
from placelab.scan import BeamLayout, resample_ranges


@dataclass(frozen=True)
class PlaceEstimate:
    """The classification of one scan.

    Parameters
    ----------
    stamp : float
        The scan's time stamp (s).
    label : str
        The most probable class name.
    posterior : NDArray[np.float64]
        (K,) class probabilities in the order of ``class_names``.
    class_names : tuple[str, ...]
        The classifier's classes (K,).
    reset : bool
        True when this scan started a new run (first scan, a time gap, time going
        backwards as when a bag is replayed again, or an explicit reset).
    step : float or None, default=None
        The metres driven since the previous scan the filter used (None: not known, the
        model's per-scan transition).
    step_source : str, default='none'
        Where ``step`` came from: ``"pose"`` (odometry or tf), ``"given"``,
        ``"time x speed"`` (no pose source: the seconds since the previous scan times the
        training speed) or ``"none"``.
    lagged : tuple of LaggedEstimate, default=()
        The fixed-lag posteriors this scan completed (with ``lag_m``), oldest first.
    """

    stamp: float
    label: str
    posterior: NDArray[np.float64]
    class_names: tuple[str, ...]
    reset: bool
    step: float | None = None
    step_source: str = "none"
    lagged: tuple[LaggedEstimate, ...] = ()


@dataclass(frozen=True)
class LaggedEstimate:
    """The fixed-lag posterior of an earlier scan, final once the robot drove ``lag_m`` metres
    past it (or its run ended).

    Parameters
    ----------
    stamp : float
        The stamp of the scan it belongs to, as that scan's ``update`` got it.
    label : str
        Its class by the model's decision rule.
    posterior : NDArray[np.float64]
        (K,) class probabilities in the order of ``class_names``.
    ahead_m : float
        Metres past the scan the posterior has seen (< ``lag_m`` when a run's end
        flushed it).
    """

    stamp: float
    label: str
    posterior: NDArray[np.float64]
    ahead_m: float


class ScanStream:
    """Classify a live stream of laser scans, one message at a time.

    Parameters
    ----------
    classifier : PlaceClassifier
        A fitted :class:`~placelab.classifier.PlaceClassifier`.
    reset_gap : float, default=2.0
        A pause longer than this (s) between two scans starts a new run, so the
        temporal filter never bridges a gap in the data (as the batch path splits runs);
        ``math.inf`` never resets on time.
    svm_budget : int or None, default=None
        Evaluate the model's SVMs by their reduced-set approximation with this
        many kernel centres per SVM (:class:`placelab.models.reduced_set`: faster, the
        posteriors no longer equal ``placelab classify``'s; docs/ros.md has the measured
        cost); None: exact.
    lag_m : float or None, default=None
        Also give each scan's fixed-lag posterior, conditioned on the scans of the next
        ``lag_m`` metres of its run (:meth:`PlaceClassifier.online`), in
        :attr:`PlaceEstimate.lagged` of the scan that completes it; None or 0: none.
    align : str or None, default=None
        ``"standardise"``: label-free alignment of each scan's features onto the
        model's training statistics with running statistics of the scans seen so far
        (:meth:`PlaceClassifier.online`; the first scans are aligned mostly by the
        training statistics, ``prior_scans`` pseudo-scans of them; the statistics persist
        over runs and resets); None or ``"none"``: off.
    prior_scans : int, default=DEFAULT_PRIOR_SCANS
        The pseudo-scans the running statistics start from (with ``align``).
    resample : bool, default=False
        Scans of another beam layout are resampled to the model's
        (:func:`placelab.scan.resample_ranges`, as ``placelab classify`` does for a ready
        model) instead of refused.
    """

    def __init__(
        self,
        classifier: PlaceClassifier,
        *,
        reset_gap: float = 2.0,
        svm_budget: int | None = None,
        lag_m: float | None = None,
        align: str | None = None,
        prior_scans: int = DEFAULT_PRIOR_SCANS,
        resample: bool = False,
    ) -> None:
        if not reset_gap > 0:
            raise ClassifierError(
                f"reset_gap: expected a positive number of seconds, got {reset_gap}"
            )
        try:
            self._budget = reduced_set(svm_budget)
        except PlacelabError as exc:
            raise ClassifierError(f"svm_budget: {exc}") from exc
        self.svm_budget = svm_budget
        self.classifier = classifier
        self.class_names = tuple(str(c) for c in classifier.classes_)
        self.reset_gap = float(reset_gap)
        if lag_m is not None and not (math.isfinite(lag_m) and lag_m >= 0):
            raise ClassifierError(f"lag_m: expected a distance >= 0 in metres, got {lag_m}")
        self.lag_m = lag_m if lag_m else None
        self.align = "none" if align is None else align
        self._online = classifier.online(
            lag_m=self.lag_m, align=self.align, prior_scans=prior_scans
        )
        self.resample = bool(resample)
        self._last_stamp: float | None = None
        self._last_pose: NDArray[np.float64] | None = None
        self._checked: tuple[float, float, int] | None = None
        #: the layout of the scans resampled to the model's (None: the model's own layout)
        self.source_layout: BeamLayout | None = None
        self.n_scans = 0
        self.n_resets = 0

    def reset(self) -> None:
        """Start a new run with the next scan (e.g. the robot was carried elsewhere)."""
        self._last_stamp = None

    def check_layout(self, angle_min: float, angle_increment: float, n_beams: int) -> None:
        """Raise :class:`ClassifierError` when scans of this layout cannot be classified by the
        model (checked once per distinct layout, so the per-scan cost is a tuple compare);
        with ``resample``, remember the layout to resample from instead."""
        key = (float(angle_min), float(angle_increment), int(n_beams))
        if key == self._checked:
            return
        got = BeamLayout(n_beams=int(n_beams), angle_min=float(angle_min),
                         angle_increment=float(angle_increment))  # fmt: skip
        why = got.mismatch(self.classifier.layout)
        if why is not None and self.resample:
            self.source_layout = got
        elif why is not None:
            raise ClassifierError(
                f"LaserScan layout {got.describe()} does not match the model's "
                f"{self.classifier.layout.describe()}: {why}; the scans are not classified. "
                f"Train a model in this laser's layout: placelab simulate "
                f"--angle-min {math.degrees(angle_min):.6g} "
                f"--increment {math.degrees(angle_increment):.6g} --beams {int(n_beams)} "
                f"-o sim/ && placelab train sim/ -o model.skops (or check scan_topic: another "
                f"laser's topic?)"
            )
        else:
            self.source_layout = None
        self._checked = key

    def update(
        self,
        stamp: float,
        ranges: ArrayLike,
        *,
        angle_min: float,
        angle_increment: float,
        step: float | None = None,
        pose: ArrayLike | None = None,
        range_min: float = 0.0,
        range_max: float = math.inf,
    ) -> PlaceEstimate:
        """Classify one scan of raw ranges (N,) in metres taken at ``stamp`` (s).

        The metres driven since the previous scan, so that a model whose transitions follow
        the distance (dbmm-learned, hmm) filters at the laser's real rate: ``step`` when
        given; else from ``pose`` (3,) x, y, yaw (m, m, rad) at ``stamp`` (odometry or tf),
        the distance from the previous scan's pose, as the batch path takes it from a log's
        poses (:meth:`ScanSet.steps`; a NaN pose, or the previous one, is an unknown step:
        the model's per-scan transition, as batch does for a NaN step); with neither, the
        seconds since the previous scan times the training runs' mean speed
        (:attr:`ModelInfo.speed`; a model without one: the per-scan transition). A model with
        the trail block (``feature_config.trail``) also places the last metres' scans by
        ``pose``.

        ``range_min``, ``range_max``: the laser's valid range limits (m; the LaserScan's), used
        only when the scan is resampled to the model's layout (``resample``): readings outside
        them are never interpolated."""
        r = np.asarray(ranges, dtype=np.float64)
        if r.ndim != 1:
            raise ClassifierError(f"ranges: expected one scan (N,), got shape {r.shape}")
        self.check_layout(angle_min, angle_increment, r.shape[0])
        if self.source_layout is not None:
            r = resample_ranges(
                r[None, :], self.source_layout, self.classifier.layout,
                range_min=float(range_min), range_max=float(range_max),
            )[0]  # fmt: skip
        if not math.isfinite(stamp):
            raise ClassifierError(f"stamp: expected a finite time in seconds, got {stamp}")
        last = self._last_stamp
        reset = last is None or stamp < last or stamp - last > self.reset_gap
        flushed: tuple[LaggedEstimate, ...] = ()
        if reset:
            flushed = self._lagged(self._online.reset())  # the previous run's pending scans
            self.n_resets += 1
        source = "given" if step is not None else "none"
        p: NDArray[np.float64] | None = None
        if pose is not None:
            p = np.asarray(pose, dtype=np.float64).reshape(3)
            prev = self._last_pose
            if step is None and not reset and prev is not None:
                d = math.hypot(p[0] - prev[0], p[1] - prev[1])
                if math.isfinite(d):
                    step, source = d, "pose"
            self._last_pose = p
        else:
            speed = self.classifier.metadata.speed
            if step is None and not reset and last is not None and speed is not None:
                step, source = (stamp - last) * speed, "time x speed"
        if reset:
            step, source = None, "none"
        with self._budget:
            if self.lag_m is None:
                post = self._online.update(r, step, pose=p)
            else:
                res = self._online.push(r, step, stamp=float(stamp), pose=p)
                post = res.immediate.proba
                flushed += self._lagged(res.lagged)
        self._last_stamp = float(stamp)
        self.n_scans += 1
        label = str(self.classifier.decide(post[None, :])[0])  # the model's decision rule
        return PlaceEstimate(
            float(stamp), label, post, self.class_names, reset, step, source, flushed
        )

    def _lagged(self, records: Sequence[StampedPosterior]) -> tuple[LaggedEstimate, ...]:
        return tuple(
            LaggedEstimate(float(r.stamp), r.label, r.proba, float(r.ahead_m)) for r in records
        )
