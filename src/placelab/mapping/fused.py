"""A fused model: the learned DBMM with the segmented map's class at the scan's pose as one
more base classifier (``docs/mapping.md``, "Fused with the map lookup").

Where the robot's poses are known in a map (a log registered to, or built into, its own map),
the segmentation's class at each pose (:func:`placelab.mapping.label_poses`) is evidence of its
own. :class:`LookupFusedClassifier` gives it to the learned DBMM as a member,
:class:`placelab.classifier.MapLookupClassifier` on the one-hot lookup columns appended to the
scan features; its weight, like the others', is learned out of fold.

Training without labels: on scans simulated in the segmented map (``simulate --map``), the
lookup equals the simulated labels by construction and would earn all the weight. The
training lookup therefore comes from the same segmentation with whole regions relabelled at
random (:func:`flip_regions`, a rate of :data:`DEFAULT_REGION_ERROR`, the new class drawn in
proportion to the classes' areas): the segmentation of a built map errs by region (a room
called corridor, a door missed), not by scan. At prediction, the lookup is the plain
segmentation's class at each real pose.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from placelab.classifier import (
    MapLookupClassifier,
    PlaceClassifier,
    default_feature_config,
    lookup_one_hot,
)
from placelab.features import FeatureConfig, extract_features
from placelab.io import LabelMap
from placelab.mapping.errors import MappingError
from placelab.mapping.label import PoseLabels
from placelab.models import make_model, resolve_subset
from placelab.scan import ScanSet

#: Share of regions relabelled in the training lookup by default: about the share of scans
#: the lookup from a log's own built and segmented map gets wrong on the development logs
#: (fr101 39 %, csail 25 %, mit-cscail 29 %; docs/mapping.md). Intel is not among them.
DEFAULT_REGION_ERROR = 0.3

_FOUR = ndimage.generate_binary_structure(2, 1)


def flip_regions(label_map: LabelMap, error: float, *, seed: int = 0) -> LabelMap:
    """``label_map`` with each region (4-connected cells of one class) relabelled, with
    probability ``error``, to another of its classes drawn in proportion to their areas.

    Parameters
    ----------
    label_map : LabelMap
        A segmentation's labelled map (codes ``(H, W)``, -1 = none).
    error : float
        Probability in [0, 1) that a region's class is replaced.
    seed : int, default=0
        Seed of the draws.

    Returns
    -------
    LabelMap
        The same grid; cells without a label keep none.

    Raises
    ------
    MappingError
        ``error`` is not a probability in [0, 1).
    """
    if not (isinstance(error, int | float) and 0.0 <= float(error) < 1.0):
        raise MappingError(f"region error {error!r}: expected a probability in [0, 1)")
    rng = np.random.default_rng(seed)
    codes = np.asarray(label_map.codes, dtype=np.int64)
    out = codes.copy()
    k = len(label_map.class_names)
    area = np.bincount(codes[codes >= 0], minlength=k).astype(np.float64)
    for c in range(k):
        regions, n = ndimage.label(codes == c, structure=_FOUR)
        others = np.array([o for o in range(k) if o != c and area[o] > 0])
        if not n or not len(others):
            continue
        flip = rng.random(n) < error
        # the new class in proportion to the other classes' areas: a segmentation calls a
        # room corridor, or misses a door, but never calls a whole room a doorway band
        new = rng.choice(others, size=n, p=area[others] / area[others].sum())
        lut = np.full(n + 1, c, dtype=np.int64)
        lut[1:] = np.where(flip, new, c)
        sel = regions > 0
        out[sel] = lut[regions[sel]]
    return replace(label_map, codes=out)


@dataclass(frozen=True)
class FusedWeights:
    """The learned mixture weights of a fused model's members (sum 1), the map lookup's
    under ``"map"``.

    Attributes
    ----------
    weights : dict[str, float]
        Weight of each member, by member name (the map lookup's under ``"map"``).
    """

    weights: dict[str, float]

    @property
    def lookup(self) -> float:
        """The map lookup member's weight."""
        return self.weights["map"]


class LookupFusedClassifier:
    """The learned DBMM (``dbmm-learned``'s members) plus a map-lookup member.

    Parameters
    ----------
    lookup_classes : sequence of str, default=("room", "corridor", "doorway")
        The classes a lookup can give (the segmentation's: room, corridor, doorway).
    random_state : int or None, default=None
        Seed of the members and folds.
    params : dict or None, default=None
        Parameters of the learned DBMM (``set_params``), e.g. ``{"map__smoothing": 2.0}``.
    feature_config : FeatureConfig or None, default=None
        How the scan features are computed (default: ``dbmm-learned``'s,
        :func:`placelab.classifier.default_feature_config`); training caps
        (``train_caps``) are not supported: every row is computed at the stored cap.

    Attributes
    ----------
    classes_ : ndarray of str, shape (K,)
        The classes (set by :meth:`fit`).
    classifier_ : PlaceClassifier
        The fitted classifier on ``[scan features | one-hot lookup]`` (set by :meth:`fit`).
    weights_ : FusedWeights
        The learned member weights (set by :meth:`fit`).

    Raises
    ------
    MappingError
        ``feature_config`` has training caps.
    """

    def __init__(
        self,
        lookup_classes: Sequence[str] = ("room", "corridor", "doorway"),
        *,
        random_state: int | None = None,
        params: dict[str, Any] | None = None,
        feature_config: FeatureConfig | None = None,
    ) -> None:
        self.lookup_classes = tuple(lookup_classes)
        self.random_state = random_state
        self.params = dict(params or {})
        cfg = default_feature_config("dbmm-learned") if feature_config is None else feature_config
        if cfg.train_caps:  # fit would draw rows at other caps than feature_matrix computes
            raise MappingError(
                f"feature_config.train_caps {cfg.train_caps}: the fused model computes every "
                "row at the stored range cap; expected no training caps"
            )
        self.feature_config = cfg

    def feature_matrix(self, scans: ScanSet, lookup: PoseLabels) -> NDArray[np.float64]:
        """The matrix the fitted classifier takes: the scan features, then the one-hot
        lookup columns.

        Parameters
        ----------
        scans : ScanSet
            The scans.
        lookup : PoseLabels
            The map lookup at each scan's pose, one per scan.

        Returns
        -------
        ndarray of float64, shape (M, F + L)
            The features, then the lookup columns (:attr:`lookup_classes` order; all zero
            where the lookup found no class).

        Raises
        ------
        MappingError
            Not one lookup per scan.
        """
        names = np.asarray(lookup.names, dtype=str)
        if names.shape != (len(scans),):
            raise MappingError(
                f"map lookup has {names.shape[0]} poses, the scans {len(scans)}; expected one "
                "lookup per scan"
            )
        base = extract_features(scans, self.feature_config)
        return np.concatenate([base, lookup_one_hot(names, self.lookup_classes)], axis=1)

    def fit(
        self,
        scans: ScanSet,
        lookup: PoseLabels,
        *,
        inputs: Sequence[str] = (),
        validate: bool = False,
    ) -> LookupFusedClassifier:
        """Fit on the labelled scans of ``scans`` with their lookups (one per scan).

        Parameters
        ----------
        scans : ScanSet
            The training scans, labelled.
        lookup : PoseLabels
            The map lookup at each scan's pose, one per scan.
        inputs : sequence of str, default=()
            The files the scans came from (recorded in the metadata).
        validate : bool, default=False
            Also an out-of-fold score of the fit (:meth:`PlaceClassifier.fit`).

        Returns
        -------
        LookupFusedClassifier
            ``self``, fitted.
        """
        X = self.feature_matrix(scans, lookup)
        n_base = X.shape[1] - len(self.lookup_classes)
        model = make_model("dbmm-learned", random_state=self.random_state)
        # named subsets resolved on the scan features: the lookup columns come after them
        # (the horizon block of "HC" is the last 50 of the scan features, not of X)
        members = [
            *((name, est, resolve_subset(sub, n_base).tolist()) for name, est, sub in
              model.estimators),
            ("map", MapLookupClassifier(self.lookup_classes), list(range(n_base, X.shape[1]))),
        ]  # fmt: skip
        model.set_params(estimators=members, **self.params)
        clf = PlaceClassifier(
            model, feature_config=self.feature_config, random_state=self.random_state
        )
        clf.fit(scans, features=X, inputs=list(inputs), validate=validate)
        self._set_classifier(clf)
        return self

    def _set_classifier(self, clf: PlaceClassifier) -> None:
        """Take ``clf`` (fitted on :meth:`feature_matrix` rows) as the fitted state."""
        est = clf.estimator_
        self.classifier_ = clf
        self.classes_ = clf.classes_
        self.weights_ = FusedWeights(
            {str(n): float(w) for n, w in zip(est.names_, est.weights_, strict=True)}
        )

    def predict_proba(
        self,
        scans: ScanSet,
        lookup: PoseLabels,
        *,
        smooth: bool = False,
        lag_m: float | None = None,
    ) -> NDArray[np.float64]:
        """Filtered posteriors, each run on its own.

        Parameters
        ----------
        scans : ScanSet
            The scans.
        lookup : PoseLabels
            The map lookup at each scan's pose, one per scan.
        smooth : bool, default=False
            As :meth:`PlaceClassifier.predict_proba`.
        lag_m : float or None, default=None
            As :meth:`PlaceClassifier.predict_proba`.

        Returns
        -------
        ndarray of float64, shape (M, K)
            Columns :attr:`classes_`.
        """
        return self.classifier_.predict_proba(
            scans, features=self.feature_matrix(scans, lookup), smooth=smooth, lag_m=lag_m
        )

    def predict(self, scans: ScanSet, lookup: PoseLabels) -> NDArray[np.str_]:
        """Class names ``(M,)`` by the learned DBMM's decision rule."""
        return self.classifier_.decide(self.predict_proba(scans, lookup))
