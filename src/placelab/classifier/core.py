"""The trained place classifier: estimator + feature configuration + beam layout + range limits
+ class names, fitted and applied on :class:`~placelab.scan.ScanSet`s.

Everything that applies a model to scans goes through :class:`PlaceClassifier` (``placelab
train`` / ``classify``, the evaluation runner, the demo, user scripts, an online node), so the
checks (beam layout, range limits, classes) and the conversions (labels to class names, columns
to class order) exist once.
"""

from __future__ import annotations

import copy
import math
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from os import PathLike
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab._version import __version__
from placelab.classifier.align import (
    DEFAULT_PRIOR_SCANS,
    FeatureStats,
    RunningStandardiser,
    align_features,
    check_align,
)
from placelab.classifier.errors import ClassifierError, ClassifierWarning
from placelab.classifier.estimators import fit_estimator
from placelab.classifier.fitted import FittedClassifier, OnlineBase, StampedPosterior
from placelab.classifier.predictions import ScanPredictions
from placelab.classifier.records import ModelInfo, utc_now
from placelab.classifier.validation import labelled_segments
from placelab.exceptions import PlacelabError
from placelab.features import (
    N_CUES,
    N_FEATURES,
    FeatureConfig,
    FeatureExtractor,
    compute_cues,
    compute_profile,
    extract_features,
    horizon_features,
    trail_features,
    training_features,
)
from placelab.models import (
    CUE_PRESETS,
    MODEL_NAMES,
    PROFILE_PRESETS,
    FixedLagBuffer,
    ModelError,
    batch_jobs,
    capabilities_of,
    check_sample_weight,
    make_model,
)
from placelab.scan import UNLABELED, BeamLayout, ScanSet

#: Preset fitted when no model is named (``placelab train``'s default too).
DEFAULT_MODEL = "dbmm-learned"
#: Range cap (m) ``placelab train`` stores in a model unless told otherwise: of no cap, 5, 10
#: and 20 m, 5 m gives the smallest sim-to-real domain gap (cross-validated AUC of a
#: classifier telling the default simulated suite from real scans) on nearly every real log,
#: measured without their labels (docs/simulator.md, "Range handling measured on all real
#: logs"). Real logs have rare far readings the simulator's walls do not.
DEFAULT_RANGE_CAP = 5.0
#: Relative cap (``FeatureConfig.relative_cap``: a factor of each scan's median valid range)
#: stored unless told otherwise; None = off.
DEFAULT_RELATIVE_CAP: float | None = None
#: Range caps the training rows are drawn from (``FeatureConfig.train_caps``) unless told
#: otherwise; empty = off (every row at the stored cap).
DEFAULT_TRAIN_CAPS: tuple[float | None, ...] = ()


def default_feature_config(
    model: str | Any = DEFAULT_MODEL,
    *,
    invalid_policy: str = "range_max",
    range_cap: float | None = DEFAULT_RANGE_CAP,
    relative_cap: float | None = DEFAULT_RELATIVE_CAP,
    train_caps: tuple[float | None, ...] = DEFAULT_TRAIN_CAPS,
    trail: bool = False,
) -> FeatureConfig:
    """The feature configuration a model is trained with unless told otherwise.

    The same for :class:`PlaceClassifier` and ``placelab train``: the
    :data:`DEFAULT_RANGE_CAP`, :data:`DEFAULT_RELATIVE_CAP` and :data:`DEFAULT_TRAIN_CAPS`,
    and the clearance cues and the horizon block for the presets whose members read them
    (:data:`CUE_PRESETS`), the range profile for those that read it (:data:`PROFILE_PRESETS`).

    Parameters
    ----------
    model : str or estimator, default=DEFAULT_MODEL
        The preset name (an estimator gets neither cues nor profile).
    invalid_policy : str, default="range_max"
        What an invalid reading becomes (:class:`~placelab.features.FeatureConfig`).
    range_cap : float or None, default=DEFAULT_RANGE_CAP
        Ranges beyond it are capped (m); None: no cap.
    relative_cap : float or None, default=DEFAULT_RELATIVE_CAP
        A cap as a factor of each scan's median valid range; None: off.
    train_caps : tuple of float or None, default=DEFAULT_TRAIN_CAPS
        Range caps the training rows are drawn from; empty: every row at ``range_cap``.
    trail : bool, default=False
        The trail block for the trees (``FeatureConfig(trail=True)``; presets of
        :data:`CUE_PRESETS` only, an error for the others).

    Returns
    -------
    FeatureConfig
        The configuration.
    """
    cues = isinstance(model, str) and model in CUE_PRESETS
    profile = isinstance(model, str) and model in PROFILE_PRESETS
    if trail and not cues:
        raise ClassifierError(_no_trail_member(model))
    return FeatureConfig(
        invalid_policy=invalid_policy, range_cap=range_cap, cues=cues, profile=profile,
        relative_cap=relative_cap, train_caps=train_caps, horizon=cues, trail=trail,
    )  # fmt: skip


def _no_trail_member(model: str | Any) -> str:
    name = model if isinstance(model, str) else type(model).__name__
    return (
        f"the trail block (FeatureConfig(trail=True)) is read by the trees of "
        f"{sorted(CUE_PRESETS)}; model {name!r} has no member that reads it"
    )


def known_steps(scans: ScanSet, speed: float | None = None) -> NDArray[np.float64] | None:
    """Metres driven into each scan, what the estimators' ``steps`` take.

    From the poses (:meth:`ScanSet.steps`); for an input without poses, with a ``speed``,
    the seconds since the previous scan of the run times that speed.

    Parameters
    ----------
    scans : ScanSet
        The scans, in stored order within each run.
    speed : float, optional
        Metres per second (the training runs' :attr:`ModelInfo.speed`), for scans without
        poses.

    Returns
    -------
    ndarray of shape (M,) or None
        Metres into each scan (NaN where unknown, e.g. a run's first scan); None when
        neither poses nor a speed are known.
    """
    steps = scans.steps()
    if np.isfinite(steps).any():
        return steps
    if speed is None or not (math.isfinite(speed) and speed > 0):
        return None
    return scans.intervals() * float(speed)


def mean_speed(scans: ScanSet) -> float | None:
    """Mean speed (m/s) over the consecutive scans of each run with a known step and time
    (None when there is none)."""
    steps, dt = scans.steps(), scans.intervals()
    ok = np.isfinite(steps) & np.isfinite(dt)
    if not ok.any() or dt[ok].sum() <= 0 or steps[ok].sum() <= 0:
        return None
    return float(steps[ok].sum() / dt[ok].sum())


def _fresh(model: Any) -> Any:
    """An unfitted copy of ``model`` (clone for scikit-learn estimators)."""
    if hasattr(model, "get_params"):
        from sklearn.base import clone

        return clone(model)
    return copy.deepcopy(model)


class PlaceClassifier(FittedClassifier[ScanSet, ModelInfo]):
    """A place classifier trained on laser scans (the shared fitted state, decisions, file
    and report: :class:`~placelab.classifier.fitted.FittedClassifier`).

    Parameters
    ----------
    model : str or estimator, default="dbmm-learned"
        A preset name of :data:`placelab.models.MODEL_NAMES` (:data:`DEFAULT_MODEL`) or an
        unfitted estimator with ``fit(X, y, runs=)`` / ``predict_proba(X, runs=)`` (a copy is
        fitted); one without ``runs`` (any scikit-learn classifier) classifies each scan on
        its own.
    feature_config : FeatureConfig, optional
        How ranges are cleaned before the 50 features; default
        :func:`default_feature_config` (the :data:`DEFAULT_RANGE_CAP` of ``placelab train``,
        so both give the same model from the same scans). A preset whose members read the
        clearance cues (:data:`~placelab.models.CUE_PRESETS`) always gets them and the
        horizon block its trees read (``cues=True, horizon=True``), whatever the given
        configuration says; one whose members read the range profile
        (:data:`~placelab.models.PROFILE_PRESETS`) the profile too.
    params : mapping, optional
        Parameters of the preset (``{"time_slice": 2, "svm_b__C": 10}``); with an estimator
        they are applied by ``set_params`` to the copy.
    random_state : int, optional
        Seed of the preset's internal folds (None: not seeded).

    Attributes
    ----------
    classes_ : ndarray of str, shape (K,)
        Class names, sorted; the column order of :meth:`predict_proba` (after :meth:`fit`
        or :meth:`load`).
    estimator_ : object
        The fitted estimator (fitted on class names).
    metadata : ModelInfo
        Layout, range limits, feature configuration, preset, version, ...
    fit_report_ : FitReport
        What the fit did (only after :meth:`fit`).
    adapt_report_ : AdaptReport
        How the pseudo-labels were chosen (only on a classifier returned by :meth:`adapt`).
    """

    what = "PlaceClassifier"
    writer = "placelab train"
    noun = "scans"

    def __init__(
        self,
        model: str | Any = DEFAULT_MODEL,
        *,
        feature_config: FeatureConfig | None = None,
        params: Mapping[str, Any] | None = None,
        random_state: int | None = None,
    ) -> None:
        self.model = model
        if feature_config is None:
            feature_config = default_feature_config(model)
        elif isinstance(model, str) and model in CUE_PRESETS and not (
            feature_config.cues and feature_config.horizon
        ):
            feature_config = replace(feature_config, cues=True, horizon=True)
        if isinstance(model, str) and model in PROFILE_PRESETS and not feature_config.profile:
            feature_config = replace(feature_config, profile=True)
        if feature_config.trail and isinstance(model, str) and model not in CUE_PRESETS:
            raise ClassifierError(_no_trail_member(model))
        self.feature_config = feature_config
        self.params = dict(params or {})
        self.random_state = random_state

    # ---------------------------------------------------------------- fitted state
    @property
    def layout(self) -> BeamLayout:
        """Beam layout the model was trained on."""
        return self._fitted().layout

    @property
    def range_min(self) -> float:
        """Smallest valid range of the training scans (m)."""
        return self._fitted().range_min

    @property
    def range_max(self) -> float:
        """Largest valid range of the training scans (m)."""
        return self._fitted().range_max

    @property
    def model_name(self) -> str:
        """Preset name or estimator class name."""
        return self._fitted().model_name

    @property
    def placelab_version(self) -> str:
        """placelab version that fitted the model."""
        return self._fitted().placelab_version

    def _set_fitted(self, estimator: Any, column_names: Sequence[str], info: ModelInfo) -> None:
        super()._set_fitted(estimator, column_names, info)
        self.feature_config = info.feature_config
        self.params = dict(info.params)
        self.random_state = info.random_state

    # ---------------------------------------------------------------- fit
    def _make_estimator(self) -> tuple[Any, str]:
        if isinstance(self.model, str):
            try:
                est = make_model(
                    self.model, random_state=self.random_state,
                    trail=self.feature_config.trail, **self.params,
                )  # fmt: skip
            except ValueError as exc:
                raise ClassifierError(str(exc)) from exc
            return est, self.model
        if not (hasattr(self.model, "fit") and hasattr(self.model, "predict_proba")):
            raise ClassifierError(
                f"model: expected a preset name or an estimator with fit/predict_proba, got "
                f"{type(self.model).__name__}"
            )
        est = _fresh(self.model)
        if self.params:
            est.set_params(**self.params)
        return est, type(self.model).__name__

    def fit(
        self,
        scans: ScanSet,
        *,
        features: ArrayLike | None = None,
        inputs: Sequence[str | PathLike[str]] = (),
        validate: bool = False,
        sample_weight: ArrayLike | None = None,
    ) -> PlaceClassifier:
        """Fit on the labelled scans; unlabelled ones are left out and counted.

        Parameters
        ----------
        scans : ScanSet
            The training scans (labelled scans of at least two classes).
        features : array-like of shape (M, F), optional
            The scans' feature matrix when the caller has it already (it must come from this
            classifier's ``feature_config``; the 50 features alone are completed with the
            clearance cues when the configuration has them; they are fitted as given, so with
            ``train_caps`` or ``trail`` pass :func:`~placelab.features.training_features`
            rows; without
            ``features`` fit computes those).
        inputs : sequence of str or PathLike, default=()
            The files the scans came from, recorded in :attr:`metadata`.
        validate : bool, default=False
            Also compute an out-of-fold score (:func:`out_of_fold`; costs one more fit per
            fold, 2-3 in all) and store it as ``metadata.validation``.
        sample_weight : array-like of shape (M,), optional
            One weight per scan of ``scans`` (unlabelled ones included, their weights unused),
            finite and > 0; a scan of weight w counts as w scans in the estimator's fit
            (scikit-learn's ``sample_weight``; what each preset weighs: docs/few-labels.md). A
            model whose ``fit`` takes no ``sample_weight`` is an error.

        Returns
        -------
        PlaceClassifier
            ``self``, fitted, with :attr:`fit_report_`.
        """
        _check_scans(scans)
        t0 = time.perf_counter()
        labels = np.asarray(scans.labels)
        keep = labels != UNLABELED
        if not keep.any():
            raise ClassifierError(
                f"{len(scans)} input scans, none labelled; training needs labels (--labels FILE "
                f"for a log, or labelled scan sets)"
            )
        names = np.asarray(scans.label_names)
        present = sorted(set(names[keep].tolist()))
        if len(present) < 2:
            raise ClassifierError(
                f"the labelled scans have one class ({present[0]!r}); expected at least two"
            )
        weights = _check_weights(sample_weight, len(scans))
        est, model_name = self._make_estimator()
        cfg = self.feature_config
        if features is None and (cfg.train_caps or cfg.trail):  # rows at several caps / gaps
            X = training_features(scans, cfg, seed=self.random_state)
        else:
            X = self._features(scans, features)
        segments = labelled_segments(scans.runs, keep)
        steps = known_steps(scans)
        try:
            fit_estimator(
                est, X[keep], names[keep], segments[keep], np.asarray(scans.runs)[keep],
                None if steps is None else steps[keep],
                None if weights is None else weights[keep],
            )  # fmt: skip
        except PlacelabError as exc:
            if weights is None:
                raise
            raise ClassifierError(f"{model_name} with sample weights: {exc}") from exc
        cols = [str(c) for c in np.asarray(est.classes_).tolist()]
        if set(cols) != set(present):
            raise ClassifierError(
                f"{model_name}: fitted classes {cols}, expected the training classes {present}"
            )
        info = ModelInfo(
            model_name=model_name,
            params=dict(self.params),
            random_state=self.random_state,
            feature_config=self.feature_config,
            layout=scans.layout,
            range_min=float(scans.range_min),
            range_max=float(scans.range_max),
            class_names=tuple(sorted(cols)),
            placelab_version=__version__,
            created=utc_now(),
            class_counts=scans.class_counts(),
            inputs=tuple(str(p) for p in inputs),
            speed=mean_speed(scans),
            feature_stats=FeatureStats.from_features(X[keep]) if keep.sum() >= 2 else None,
        )
        note = ""
        if validate:
            v, note = self._out_of_fold(est, X, names, np.asarray(scans.runs), keep, weights)
            info = replace(info, validation=v)
        self._set_fitted(est, cols, info)
        self.fit_report_ = self._fit_report(
            scans, keep, segments, names, time.perf_counter() - t0, note
        )
        return self

    def feature_matrix(
        self, scans: ScanSet, features: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """The feature matrix this classifier's estimator takes for ``scans``.

        Parameters
        ----------
        scans : ScanSet
            The scans.
        features : array-like of shape (M, F), optional
            Their features as given (the 50 features alone are completed with the clearance
            cues and the range profile when the configuration has them); None: extracted
            with :attr:`feature_config`.

        Returns
        -------
        ndarray of shape (M, F)
            The estimator's input rows.
        """
        _check_scans(scans)
        return self._features(scans, features)

    def _features(self, scans: ScanSet, features: ArrayLike | None) -> NDArray[np.float64]:
        if features is None:
            return extract_features(scans, self.feature_config)
        X = np.asarray(features, dtype=np.float64)
        if X.ndim != 2 or X.shape[0] != len(scans):
            raise ClassifierError(
                f"features: expected shape ({len(scans)}, F) for {len(scans)} scans, got {X.shape}"
            )
        cfg = self.feature_config
        if cfg.cues and X.shape[1] == N_FEATURES:
            # the 50 features of a caller that computed them without the cues (the evaluation
            # runner's cache): the cues come from the scans, as the extractor appends them
            cues = compute_cues(scans.ranges, scans.layout.angles, scans.range_min, scans.range_max)
            X = np.concatenate([X, cues], axis=1)
        if cfg.profile and X.shape[1] == N_FEATURES + N_CUES:
            profile = compute_profile(
                scans.ranges, scans.layout.angles, scans.range_min, scans.range_max
            )
            X = np.concatenate([X, profile], axis=1)
        blocks = N_FEATURES * (int(cfg.trail) + int(cfg.horizon))
        if blocks and X.shape[1] == cfg.n_columns - blocks:  # the trail, then the horizon
            extra = [trail_features(scans, cfg)] if cfg.trail else []
            extra += [horizon_features(scans, cfg)] if cfg.horizon else []
            X = np.concatenate([X, *extra], axis=1)
        return X

    # ---------------------------------------------------------------- apply
    def check_input(self, scans: ScanSet) -> list[str]:
        """Whether the model can be applied to ``scans``, and with what care.

        Parameters
        ----------
        scans : ScanSet
            The scans to be classified.

        Returns
        -------
        list of str
            Warnings about input the model can be applied to with care (another range limit
            without a range cap); empty when there is none.

        Raises
        ------
        ClassifierError
            When the model cannot be applied (another beam layout).
        """
        info = self._fitted()
        _check_scans(scans)
        if not info.layout.matches(scans.layout):
            raise ClassifierError(
                f"the model was trained on scans with {info.layout.describe()}, but the input "
                f"has {scans.layout.describe()}; the features depend on the beam layout, so "
                f"train a model on scans of this layout (e.g. simulate with a matching --sensor "
                f"preset)"
            )
        notes = []
        if (
            info.feature_config.range_cap is None
            and info.feature_config.relative_cap is None  # each scan capped by its own median
            and math.isfinite(info.range_max)
            and not math.isclose(info.range_max, scans.range_max)
        ):
            notes.append(
                f"the model was trained with range_max {info.range_max:g} m, the input has "
                f"{scans.range_max:g} m and no range cap is set; features of long readings will "
                f"differ (train with --range-cap)"
            )
        return notes

    def steps_note(self, scans: ScanSet) -> str | None:
        """A note for input without poses given to a model that filters over metres driven.

        For a bag without odometry and a DBMM, HMM or learned DBMM: where those metres come
        from (:func:`known_steps`: seconds x the training speed), since its labels then differ
        from those of the same run with poses. The CLI prints it once per command.

        Parameters
        ----------
        scans : ScanSet
            The scans to be classified.

        Returns
        -------
        str or None
            The note; None when the input has poses or the model does not filter over
            distance.
        """
        info = self._fitted()
        if not capabilities_of(self.estimator_).steps or len(scans) < 2:
            return None
        if np.isfinite(scans.steps()).any():
            return None
        speed = info.speed
        how = (
            f"the seconds between scans x the training runs' mean speed ({speed:.2f} m/s)"
            if speed is not None and math.isfinite(speed) and speed > 0
            else "nowhere (the model stores no training speed): the filter steps once per scan"
        )
        return (
            f"the input has no poses, so the metres between scans that {self.model_name}'s "
            f"filter uses come from {how}; its labels can differ from those of the same run "
            "with poses (odometry)"
        )

    def predict_proba(
        self,
        scans: ScanSet,
        *,
        features: ArrayLike | None = None,
        classes: Sequence[str] | None = None,
        smooth: bool = False,
        n_jobs: int | None = None,
        lag_m: float | None = None,
        align: str | None = None,
    ) -> NDArray[np.float64]:
        """Posterior of every scan.

        Each run of ``scans`` is filtered on its own, in stored order, with the metres between
        its poses where it has them (:meth:`ScanSet.steps`). Warns
        (:class:`ClassifierWarning`) for input that :meth:`check_input` has notes about.

        Parameters
        ----------
        scans : ScanSet
            The scans to classify.
        features : array-like of shape (M, F), optional
            Their feature matrix when the caller has it already (:meth:`feature_matrix`).
        classes : sequence of str, optional
            Column order of the result: a superset of ``classes_`` (unknown classes 0).
        smooth : bool, default=False
            Each scan conditioned on its whole run (forward-backward; offline labelling of
            recorded logs, not what a robot has online), for estimators that have a smoother
            or a forward filter (the learned DBMM, the HMM).
        n_jobs : int, optional
            Threads of the base classifiers' batch evaluation (joblib's convention, None = 1;
            the numbers do not depend on it).
        lag_m : float, optional
            Fixed-lag smoothing, each scan conditioned on the scans of its run up to the first
            one ``lag_m`` metres further on (what a robot knows ``lag_m`` metres later;
            :meth:`online` with the same ``lag_m`` gives the same numbers); 0 is the causal
            filter, ``inf`` the whole run (``smooth``); models with transitions only (the
            learned DBMM, the HMM).
        align : str, optional
            Label-free alignment of the input's features onto the training statistics first
            (:meth:`aligned_features`: ``"standardise"``, ``"coral"``; None or ``"none"``:
            off); the input as a whole is the domain.

        Returns
        -------
        ndarray of shape (M, K)
            Posteriors, columns in ``classes_`` order (or ``classes``).
        """
        for note in self.check_input(scans):
            warnings.warn(note, ClassifierWarning, stacklevel=2)
        X = self.aligned_features(self._features(scans, features), align)
        return self.proba_from_features(
            X, runs=np.asarray(scans.runs), classes=classes,
            steps=known_steps(scans, self._fitted().speed), smooth=smooth, n_jobs=n_jobs,
            lag_m=lag_m,
        )  # fmt: skip

    def proba_from_features(
        self,
        X: ArrayLike,
        *,
        runs: ArrayLike | None = None,
        classes: Sequence[str] | None = None,
        method: str = "predict_proba",
        steps: ArrayLike | None = None,
        smooth: bool = False,
        n_jobs: int | None = None,
        lag_m: float | None = None,
    ) -> NDArray[np.float64]:
        """Like :meth:`predict_proba` on a feature matrix the caller checked itself.

        Parameters
        ----------
        X : array-like of shape (M, F)
            The estimator's input rows.
        runs : array-like of shape (M,), optional
            Run of each row (None: one run).
        classes : sequence of str, optional
            Column order of the result (a superset of ``classes_``).
        method : str, default="predict_proba"
            Another estimator output with the same columns (the DBMM's ``mixture_proba``;
            ``base_proba`` returns a dict and is not accepted here).
        steps : array-like of shape (M,), optional
            Metres driven into each row (:meth:`ScanSet.steps`), for estimators whose
            transitions follow the distance (ignored by the others).
        smooth, n_jobs, lag_m
            See :meth:`predict_proba`.

        Returns
        -------
        ndarray of shape (M, K)
            Posteriors, columns in ``classes_`` order (or ``classes``).
        """
        self._fitted()
        if lag_m is not None:
            return self._lagged(X, runs, classes, method, steps, smooth, n_jobs, lag_m)
        fn = getattr(self.estimator_, method, None)
        if fn is None:
            raise ClassifierError(f"{self.model_name} has no {method}()")
        can = capabilities_of(self.estimator_)
        with_runs = method == "predict_proba" and can.runs
        kwargs: dict[str, Any] = {"runs": runs} if with_runs else {}
        if with_runs and steps is not None and can.steps:
            kwargs["steps"] = np.asarray(steps, dtype=np.float64)
        if smooth:
            if not (with_runs and can.smooth):
                if method == "predict_proba" and can.lag:
                    # a forward filter without its own smoother (the HMM): the whole run is
                    # the longest lag
                    return self._lagged(
                        X, runs, classes, method, steps, False, n_jobs, float("inf")
                    )  # fmt: skip
                raise ClassifierError(
                    f"{self.model_name} has no smoother (smooth=True / --smooth); it needs a "
                    f"model with a forward-backward pass, such as dbmm-learned"
                )
            kwargs["smooth"] = True
        try:
            jobs = batch_jobs(n_jobs)
        except ValueError as exc:  # the models package's error class
            raise ClassifierError(str(exc)) from exc
        with jobs:
            raw = np.asarray(fn(X, **kwargs))
        return self._columns(raw, classes)

    def aligned_features(self, X: ArrayLike, align: str | None) -> NDArray[np.float64]:
        """The feature matrix of one target domain (a log) mapped onto the training features'
        statistics stored in the model (:func:`placelab.classifier.align.align_features`).
        Reads no label.

        Parameters
        ----------
        X : array-like of shape (M, F)
            The domain's feature rows.
        align : str or None
            One of :data:`~placelab.classifier.align.ALIGN_METHODS`; None = ``"none"``.

        Returns
        -------
        ndarray of shape (M, F)
            The aligned rows (``X`` itself for ``"none"``).
        """
        method = check_align(align)
        x = np.asarray(X, dtype=np.float64)
        if method == "none":
            return x
        stats = self._fitted().feature_stats
        if stats is None:
            raise ClassifierError(
                f"align={method!r}: the model stores no training feature statistics (a file "
                f"written by placelab {self.placelab_version or '?'}, before models stored "
                f"them); train it again"
            )
        return align_features(x, stats, method)

    def _lagged(
        self, X: ArrayLike, runs: ArrayLike | None, classes: Sequence[str] | None, method: str,
        steps: ArrayLike | None, smooth: bool, n_jobs: int | None, lag_m: float,
    ) -> NDArray[np.float64]:  # fmt: skip
        """The ``lag_m`` path of :meth:`proba_from_features`."""
        lag = check_lag_m(lag_m)
        if smooth or method != "predict_proba":
            raise ClassifierError(
                f"lag_m={lag_m!r} goes with the posteriors of predict_proba alone, not with "
                f"smooth=True (the whole run: lag_m=inf) or method={method!r}"
            )
        if not capabilities_of(self.estimator_).lag:
            if lag == 0.0:  # conditioned on nothing later: the model's own posteriors
                return self.proba_from_features(
                    X, runs=runs, classes=classes, steps=steps, n_jobs=n_jobs
                )
            raise ClassifierError(
                f"{self.model_name} has no transitions to smooth with (lag_m={lag_m!r}); a "
                f"fixed lag needs a model with a forward filter, such as dbmm-learned or hmm"
            )
        try:
            with batch_jobs(n_jobs):
                raw = np.asarray(
                    self.estimator_.lagged_proba(
                        np.asarray(X), runs=runs, lag_m=lag,
                        steps=None if steps is None else np.asarray(steps, dtype=np.float64),
                    )
                )  # fmt: skip
        except ValueError as exc:  # the models package's error class
            raise ClassifierError(str(exc)) from exc
        return self._columns(raw, classes)

    def classify(
        self,
        scans: ScanSet,
        *,
        features: ArrayLike | None = None,
        classes: Sequence[str] | None = None,
        smooth: bool = False,
        n_jobs: int | None = None,
        lag_m: float | None = None,
        align: str | None = None,
    ) -> ScanPredictions:
        """:meth:`predict_proba` with each scan's run, time, pose and own label.

        The record the predictions CSV is written from (:meth:`ScanPredictions.write_csv`).

        Parameters
        ----------
        scans : ScanSet
            The scans to classify.
        features, classes, smooth, n_jobs, lag_m, align
            As for :meth:`predict_proba`.

        Returns
        -------
        ScanPredictions
            The predictions record.
        """
        proba = self.predict_proba(
            scans, features=features, classes=classes, smooth=smooth, n_jobs=n_jobs,
            lag_m=lag_m, align=align,
        )  # fmt: skip
        return self._predictions(scans, proba, classes)

    # ---------------------------------------------------------------- hooks of the base
    def _check_records(self, records: object) -> None:
        _check_scans(records)

    def _clone(self) -> PlaceClassifier:
        return PlaceClassifier(
            self.model, feature_config=self.feature_config, params=self.params,
            random_state=self.random_state,
        )  # fmt: skip

    def _refit(self, adapted: PlaceClassifier, records: ScanSet, X: NDArray[np.float64]) -> None:
        adapted.fit(records, features=X, inputs=self._fitted().inputs)

    def online(
        self, *, lag_m: float | None = None, align: str | None = None,
        prior_scans: int = DEFAULT_PRIOR_SCANS, range_min: float | None = None,
        range_max: float | None = None, layout: BeamLayout | None = None,
    ) -> OnlineClassifier:  # fmt: skip
        """A filter that takes one scan's raw ranges at a time (same numbers as batch).

        Parameters
        ----------
        lag_m : float, optional
            Also the fixed-lag posterior of every scan, once the robot has driven ``lag_m``
            metres past it (:meth:`OnlineClassifier.push`; the numbers of
            ``predict_proba(lag_m=...)``).
        align : str, optional
            ``"standardise"``: per-domain standardisation with running statistics of the scans
            seen so far (:class:`~placelab.classifier.align.RunningStandardiser`).
        prior_scans : int, default=DEFAULT_PRIOR_SCANS
            The training statistics the running ones start from, as this many pseudo-scans.
        range_min, range_max : float, optional
            The input sensor's valid range limits (m), what batch :meth:`predict_proba`
            takes from the scans (default: the training scans'; give the sensor's own to get
            the batch numbers on its log).
        layout : BeamLayout, optional
            The input sensor's beam angles (default: the training scans'; must match the
            model's, :meth:`BeamLayout.matches`).

        Returns
        -------
        OnlineClassifier
            The filter, at the start of a run.
        """
        self._fitted()
        return OnlineClassifier(
            self, lag_m=lag_m, align=align, prior_scans=prior_scans, range_min=range_min,
            range_max=range_max, layout=layout,
        )  # fmt: skip

    # ---------------------------------------------------------------- files
    @classmethod
    def load(cls, path: str | PathLike[str]) -> PlaceClassifier:
        """Read a model file written by :meth:`save` or by an earlier ``placelab train``.

        Classifier format 1 (the estimator fitted on integer codes) is converted on load.

        Parameters
        ----------
        path : str or PathLike
            The model file.

        Returns
        -------
        PlaceClassifier
            The fitted classifier.

        Raises
        ------
        ClassifierError
            Naming the file, for metadata that does not match the estimator or an estimator
            that cannot classify.
        """
        est, meta = cls._read(path)
        try:
            info = ModelInfo.from_dict(meta, source=str(path))
        except PlacelabError as exc:  # a tampered field (a layout of strings, ...)
            raise ClassifierError(f"{path}: bad model metadata: {exc}") from exc
        raw = cls._fitted_classes(path, est)
        if info.format_version == 1:
            # format 1: classes_ are codes into class_names (every class of the training input,
            # also those without scans); keep the fitted ones and store them sorted
            if (
                not np.issubdtype(raw.dtype, np.integer)
                or raw.min() < 0
                or raw.max() >= len(info.class_names)
            ):
                raise ClassifierError(
                    f"{path}: classifier format 1 expects integer classes into class_names "
                    f"{list(info.class_names)}, the model has {raw.tolist()}"
                )
            cols = [info.class_names[int(c)] for c in raw]
            info = _replace_classes(info, sorted(cols))
        else:
            cols = [str(c) for c in raw.tolist()]
            cls._check_columns(path, cols, info)
        # a preset stays a preset; another estimator is kept as its unfitted copy, so that
        # fit() on the loaded object trains the same kind of model again
        clf = cls(info.model_name if info.model_name in MODEL_NAMES else _fresh(est))
        clf._set_fitted(est, cols, info)
        clf._smoke_test(path)
        return clf

    def _smoke_proba(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.proba_from_features(X)

    def __repr__(self) -> str:
        info = getattr(self, "metadata", None)
        if info is None:
            return f"PlaceClassifier(model={self.model!r}, unfitted)"
        return (
            f"PlaceClassifier({info.model_name}, classes={self.classes_.tolist()}, "
            f"{info.layout.describe()})"
        )


def check_lag_m(lag_m: object) -> float:
    """A fixed lag in metres, checked.

    Parameters
    ----------
    lag_m : object
        A number >= 0 (``inf`` for the whole run).

    Returns
    -------
    float
        The lag.

    Raises
    ------
    ClassifierError
        Naming what was received, for anything else.
    """
    if isinstance(lag_m, bool) or not isinstance(lag_m, int | float | np.integer | np.floating):
        raise ClassifierError(f"lag_m: expected a number of metres >= 0, got {lag_m!r}")
    lag = float(lag_m)
    if math.isnan(lag) or lag < 0:
        raise ClassifierError(f"lag_m: expected a number of metres >= 0, got {lag_m!r}")
    return lag


def _replace_classes(info: ModelInfo, names: Sequence[str]) -> ModelInfo:
    return replace(info, class_names=tuple(names))


def _check_weights(sample_weight: ArrayLike | None, n: int) -> NDArray[np.float64] | None:
    """``sample_weight`` of :meth:`PlaceClassifier.fit` as (M,) float64 (None stays None), or a
    :class:`ClassifierError` saying what was received (the models' one check, per scan)."""
    try:
        return check_sample_weight(sample_weight, n)
    except ModelError as exc:
        raise ClassifierError(f"{exc} (one weight per scan)") from exc


def _check_scans(scans: object) -> None:
    if not isinstance(scans, ScanSet):
        raise ClassifierError(f"scans: expected a ScanSet, got {type(scans).__name__}")


@dataclass(frozen=True)
class OnlineStep:
    """What :meth:`OnlineClassifier.push` returns for one scan.

    Attributes
    ----------
    immediate : StampedPosterior
        The new scan's causal posterior (what the filter knows now).
    lagged : tuple of StampedPosterior
        The scans that became final with this one, oldest first: each scan's posterior
        conditioned on the scans up to the first one ``lag_m`` metres past it (the new scan
        itself when ``lag_m`` is 0); empty without a lag.
    """

    immediate: StampedPosterior
    lagged: tuple[StampedPosterior, ...]


class OnlineClassifier(OnlineBase):
    """One scan at a time, with the posteriors of batch :meth:`PlaceClassifier.predict_proba`.

    ``update(ranges)`` with one scan's raw ranges (N,) returns its posterior (K,) in
    ``classes_`` order; ``reset()`` at the start of every run. Built by
    :meth:`PlaceClassifier.online`. The features come from a
    :class:`~placelab.features.FeatureExtractor` set up once (the per-input part); the
    estimator's stepping, the reset and the stamped posteriors are the shared
    :class:`~placelab.classifier.fitted.OnlineBase` (as the RGB-D frames' filter). The
    posteriors equal :meth:`PlaceClassifier.predict_proba` on the same run.

    With ``lag_m`` (metres >= 0) use :meth:`push`, which returns the scan's immediate
    posterior and the lagged posteriors of the earlier scans the robot has now driven
    ``lag_m`` metres past (each with the index and stamp of its own scan); :meth:`reset`
    at a run's end returns the scans still pending. They equal
    ``predict_proba(scans, lag_m=lag_m)`` on the same run.

    Parameters
    ----------
    classifier : PlaceClassifier
        The fitted classifier.
    lag_m : float, optional
        Fixed lag in metres (>= 0, ``inf`` for the whole run); None: no lagged posteriors.
    align : str, optional
        ``"standardise"``: per-domain standardisation with running statistics of the scans
        seen so far; None or ``"none"``: off (``"coral"`` needs the whole log).
    prior_scans : int, default=DEFAULT_PRIOR_SCANS
        Weight of the training statistics, in pseudo-scans, that the running statistics
        start from.
    range_min, range_max : float, optional
        The input sensor's valid range limits in metres (default: the training scans').
    layout : BeamLayout, optional
        The input sensor's beam angles (default: the training scans'; must match the
        model's, :meth:`BeamLayout.matches`).
    """

    def __init__(
        self, classifier: PlaceClassifier, *, lag_m: float | None = None,
        align: str | None = None, prior_scans: int = DEFAULT_PRIOR_SCANS,
        range_min: float | None = None, range_max: float | None = None,
        layout: BeamLayout | None = None,
    ) -> None:  # fmt: skip
        info = classifier._fitted()
        if layout is not None and not info.layout.matches(layout):
            raise ClassifierError(
                f"the model was trained on scans with {info.layout.describe()}, the sensor has "
                f"{layout.describe()}"
            )
        self._extractor = FeatureExtractor(
            info.layout if layout is None else layout,
            info.range_min if range_min is None else float(range_min),
            info.range_max if range_max is None else float(range_max),
            info.feature_config,
        )
        super().__init__(classifier)
        self._warned_pose = False
        self.lag_m = None if lag_m is None else check_lag_m(lag_m)
        self._buffer: FixedLagBuffer | None = None
        if self.lag_m is not None and self.lag_m > 0:
            if not self._can.lag or self._filter is None:
                raise ClassifierError(
                    f"{classifier.model_name} has no transitions to smooth with (lag_m="
                    f"{lag_m!r}); a fixed lag needs a model with a forward filter, such as "
                    f"dbmm-learned or hmm"
                )
            self._buffer = FixedLagBuffer(len(self.classes_), self.lag_m)
            self._unit = getattr(classifier.estimator_, "step_length_", None)
        method = check_align(align)
        self._align: RunningStandardiser | None = None
        if method == "coral":
            raise ClassifierError(
                'align="coral" needs the whole log (batch); online alignment is "standardise" '
                "with running statistics"
            )
        if method == "standardise":
            if info.feature_stats is None:
                raise ClassifierError(
                    'align="standardise": the model stores no training feature statistics; '
                    "train it again"
                )
            self._align = RunningStandardiser(info.feature_stats, prior_scans)

    def reset(self) -> tuple[StampedPosterior, ...]:
        """Forget the past: the next scan starts a new run.

        Call it at a run's end too.

        Returns
        -------
        tuple of StampedPosterior
            The scans of the run that were still waiting for their lag (oldest first; each
            conditioned on every scan of the run); empty without a lag.
        """
        pending = () if self._buffer is None else self._stamped(self._buffer.flush())
        super().reset()
        self._extractor.reset()  # the trail restarts with the run
        return pending

    def update(
        self, ranges: ArrayLike, step: float | None = None, *, pose: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """The posterior after one more scan.

        Batch :meth:`PlaceClassifier.predict_proba` uses the poses of the scans, so feed the
        same steps (and, for a model with the trail block, the same poses) to get its
        numbers. With ``lag_m`` use :meth:`push` (this would drop the lagged posteriors).

        Parameters
        ----------
        ranges : array-like of shape (N,)
            One scan's raw ranges in metres.
        step : float, optional
            Metres driven since the previous scan (odometry), for models whose transitions
            follow the distance (None: as if the robot moved the training scans' mean step).
        pose : array-like of shape (3,), optional
            The scan's ``x, y`` (m) and heading (rad) in any fixed frame (odometry), for a
            model whose features include the trail (``feature_config.trail``): the scans of
            the last metres are placed by them. None: the trail restarts at this scan, which
            a model with a trail reads as a scan seen alone (warned once).

        Returns
        -------
        ndarray of shape (K,)
            The scan's causal posterior in ``classes_`` order.
        """
        if self.lag_m is not None:
            raise ClassifierError(
                f"this online classifier has lag_m={self.lag_m:g}: call push(ranges, step, "
                f"stamp=...), which returns the lagged posteriors too"
            )
        return self._in_classes(self._immediate(ranges, step, pose))

    def _immediate(
        self, ranges: ArrayLike, step: float | None, pose: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """The estimator's posterior (K,) of one more scan, in the estimator's column order."""
        if pose is None and self._extractor.config.trail and not self._warned_pose:
            self._warned_pose = True
            warnings.warn(
                "this model's features include the trail of the last metres, which needs the "
                "scans' poses: pass pose=(x, y, theta) from odometry; without one each scan's "
                "trail is the scan alone",
                ClassifierWarning,
                stacklevel=3,
            )
        x = self._extractor(ranges, pose)
        if self._align is not None:  # running statistics persist over runs and resets
            x = self._align(x)
        return self._advance(x, step)

    def push(
        self,
        ranges: ArrayLike,
        step: float | None = None,
        *,
        stamp: Any = None,
        pose: ArrayLike | None = None,
    ) -> OnlineStep:
        """One more scan: its immediate posterior and the lagged posteriors that became final.

        Parameters
        ----------
        ranges : array-like of shape (N,)
            One scan's raw ranges in metres.
        step : float, optional
            Metres driven since the previous scan (odometry; None: the training scans' mean
            step, also for the lag's distance).
        stamp : object, optional
            Anything that identifies the scan (returned with its posteriors).
        pose : array-like of shape (3,), optional
            The scan's pose, for the trail (:meth:`update`).

        Returns
        -------
        OnlineStep
            The immediate posterior and the lagged ones (oldest first).
        """
        raw = self._immediate(ranges, step, pose)
        index = self._next_index()
        immediate = self._stamped([((index, stamp), raw, 0.0)])[0]
        if self.lag_m is None:
            return OnlineStep(immediate, ())
        if self._buffer is None:  # lag 0: the immediate posterior is final
            return OnlineStep(immediate, (immediate,))
        assert self._filter is not None  # checked in __init__
        terms = self._filter.last_terms()
        assert terms is not None  # a forward filter after an update
        if self.n_steps == 1:  # a run's first scan: no distance into it
            dist = 0.0
        elif step is not None:
            dist = float(step)
        elif self._unit is not None:
            dist = float(self._unit)
        else:
            raise ClassifierError(
                "a lag in metres needs the metres between scans: push(ranges, step=...) from "
                "odometry (the model has no mean training step to stand in for them)"
            )
        done = self._buffer.push((index, stamp), terms[0], terms[1], raw, dist)
        return OnlineStep(immediate, self._stamped(done))
