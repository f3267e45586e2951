"""How a method is fitted on a split and applied to its test records: the laser default of
every protocol (:class:`~placelab.classifier.PlaceClassifier` on scans), and the record of a
prediction, which every protocol's own fit and apply also write.

The runner calls :meth:`~placelab.evaluation.protocols.ScanProtocol.fit` and
:meth:`~placelab.evaluation.protocols.ScanProtocol.predict` of a table's protocol; the
defaults are :func:`fit_scans` and :func:`predict_scans` here, and a protocol over other
records (the RGB-D frames) overrides them.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from placelab.classifier import ClassifierError, PlaceClassifier, known_steps, proba_for
from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.experiment import MethodSpec
from placelab.evaluation.metrics import calibration, classification_metrics
from placelab.evaluation.protocols.split import Split
from placelab.evaluation.results import MixtureInfo, Prediction, component_key

if TYPE_CHECKING:
    from placelab.features import FeatureConfig

#: ``(preset name, parameters, seed) -> unfitted model`` (the runner's injected factory).
MakeModel = Callable[[str, Mapping[str, Any], int], Any]
#: The predictions of one method on one split: ``(split id, method key, repetition)``.
Predictions = dict[tuple[str, str, int], Prediction]


@dataclass
class Fit:
    """A fitted classifier of one method on one split, and the fit's wall time (s).

    Attributes
    ----------
    classifier : Any
        The fitted classifier (a ``PlaceClassifier``, or a protocol's own).
    seconds : float
        Wall time of the fit (s).
    """

    classifier: Any
    seconds: float


def make_record(
    split: Split,
    key: str,
    rep: int,
    names: list[str],
    y_te: np.ndarray,
    proba: np.ndarray,
    fit_s: float,
    pred_s: float,
    component: str = "",
    y_pred: np.ndarray | None = None,
) -> Prediction:
    """The :class:`Prediction` of a method (or of a ``component`` of it) on the split's test
    records, with its metrics and calibration.

    Parameters
    ----------
    split : Split
        The split (its id and test records' runs, times and poses).
    key : str
        The method key.
    rep : int
        The repetition.
    names : list of str
        The ``K`` classes the codes index.
    y_te : np.ndarray
        ``(M,)`` test labels as codes into ``names`` (``-1`` = unlabeled).
    proba : np.ndarray
        ``(M, K)`` posteriors over ``names``.
    fit_s, pred_s : float
        Wall time of the fit and of the prediction (s).
    component : str
        The part of the method (``"base-svm_b"``, ``"static-mixture"``; ``""``: the method).
    y_pred : np.ndarray or None
        The method's decisions as codes into ``names`` (default: arg-max of ``proba``).
    """
    if y_pred is None:
        y_pred = proba.argmax(axis=1).astype(np.int64)
    pred = Prediction(
        split=split.id,
        method=component_key(key, component) if component else key,
        base_method=key if component else "",
        component=component,
        repetition=rep,
        class_names=names,
        y_true=y_te,
        y_pred=y_pred,
        proba=proba,
        runs=np.asarray(split.test.runs),
        timestamps=np.asarray(split.test.timestamps),
        poses=None if split.test.poses is None else np.asarray(split.test.poses),
        fit_seconds=fit_s,
        predict_seconds=pred_s,
    )
    pred.metrics = classification_metrics(y_te, y_pred, names)
    pred.calibration = calibration(y_te, proba)
    return pred


def decided_codes(clf: Any, proba: np.ndarray, names: list[str]) -> np.ndarray:
    """The classifier's own decisions (its decision rule: the learned DBMM's F-bar offsets)
    on posteriors over ``names``, as codes into ``names``."""
    lut = {c: k for k, c in enumerate(names)}
    return np.array([lut[str(c)] for c in clf.decide(proba, classes=names)], dtype=np.int64)


def model_info(model: Any) -> MixtureInfo:
    """Mixture weights ``{base name: w}`` and mean out-of-fold entropies (nats), if any."""
    names = getattr(model, "names_", None)
    w = getattr(model, "weights_", None)
    if names is None or w is None:
        return MixtureInfo()
    h = getattr(model, "entropies_", None)
    return MixtureInfo(
        weights={str(n): float(v) for n, v in zip(names, w, strict=True)},
        entropies=None if h is None else {str(n): float(v) for n, v in zip(names, h, strict=True)},
    )


def component_records(
    clf: Any,
    fit: Fit,
    m: MethodSpec,
    split: Split,
    rep: int,
    names: list[str],
    y_te: np.ndarray,
    X_test: np.ndarray,
) -> Predictions:
    """The records of a DBMM's parts on the same test records (``components = true``): each
    base classifier alone and the static mixture (the seed compares them with the dynamic
    model); none for a model without parts. ``clf`` has ``classes_`` and
    ``proba_from_features(X, classes=, method=)``."""
    est = clf.estimator_
    if not (m.components and hasattr(est, "base_proba")):
        return {}
    parts = {
        f"base-{name}": proba_for(p, clf.classes_, names)
        for name, p in est.base_proba(X_test).items()  # {base name: (M, K)}
    }
    parts["static-mixture"] = clf.proba_from_features(X_test, classes=names, method="mixture_proba")
    out: Predictions = {}
    for part, p in parts.items():
        r = make_record(split, m.key, rep, names, y_te, p, fit.seconds, 0.0, component=part)
        out[(split.id, r.method, rep)] = r
    return out


def feature_config(features: Mapping[str, Any]) -> FeatureConfig | None:
    """The laser :class:`~placelab.features.FeatureConfig` of a ``[features]`` mapping."""
    from placelab.features import FeatureConfig

    try:
        return FeatureConfig.from_dict(dict(features)) if features else None
    except ValueError:  # a fake extractor's own options: not the real features' config
        return None


def fit_scans(
    make_model: MakeModel | None, spec: MethodSpec, split: Split, features: Mapping[str, Any],
    seed: int,
) -> Fit:  # fmt: skip
    """The :class:`PlaceClassifier` of method ``spec`` fitted on the split's training scans
    (``make_model`` None: the preset by its name, as ``placelab train`` makes it)."""
    config = feature_config(features)
    if make_model is None:
        # the preset by its name, as `placelab train` makes it, so that adapt() refits that
        # preset with its parameters, as it does for a model file
        params = {**spec.params, **spec.predict_params}
        clf = PlaceClassifier(spec.model, params=params, random_state=seed, feature_config=config)
    else:
        est = make_model(spec.model, spec.params, seed)
        if spec.predict_params:
            est.set_params(**spec.predict_params)
        clf = PlaceClassifier(est, feature_config=config)
    t = time.perf_counter()
    try:
        clf.fit(split.train, features=split.X_train)
    except ClassifierError as exc:
        raise EvaluationError(f"split {split.id}: {exc}") from exc
    return Fit(clf, time.perf_counter() - t)


def predict_scans(
    fit: Fit, m: MethodSpec, split: Split, rep: int, names: list[str], y_te: np.ndarray
) -> Predictions:
    """Predictions of method ``m`` (and its components, if asked) on the split's test scans."""
    clf = fit.classifier
    try:
        clf.check_input(split.test)
    except ClassifierError as exc:
        raise EvaluationError(
            f"split {split.id}: {exc}; a model is valid only for the beam layout it was "
            f"trained on (simulate the training data with the test layout)"
        ) from exc
    if m.predict_params:
        clf.estimator_.set_params(**m.predict_params)
    runs = np.asarray(split.test.runs)
    t = time.perf_counter()
    X_test = clf.feature_matrix(split.test, split.X_test)  # + the cues of a model that reads them
    if split.adapt:
        # self-training on the test scans' own smoothed confident predictions, as
        # `classify --adapt` does; the test labels are never read (the fit is shared with the
        # variant without adaptation and stays unchanged)
        try:
            clf = clf.adapt(split.test, features=X_test)
        except ClassifierError as exc:
            raise EvaluationError(f"split {split.id}: {exc}") from exc
        if m.predict_params:
            clf.estimator_.set_params(**m.predict_params)
    try:
        proba = clf.proba_from_features(
            clf.aligned_features(X_test, split.align), runs=runs, classes=names,
            steps=known_steps(split.test, clf.metadata.speed), lag_m=split.lag,
        )  # fmt: skip
    except ClassifierError as exc:  # a lag for a model without transitions, ...
        raise EvaluationError(f"split {split.id}, {m.display}: {exc}") from exc
    pred_s = time.perf_counter() - t
    # the model's own decision rule (the learned DBMM's F-bar offsets), as classify applies it
    decided = decided_codes(clf, proba, names)
    rec = make_record(split, m.key, rep, names, y_te, proba, fit.seconds, pred_s, y_pred=decided)
    rec.model_info = model_info(clf.estimator_)
    out = {(split.id, m.key, rep): rec}
    out.update(component_records(clf, fit, m, split, rep, names, y_te, X_test))
    return out
