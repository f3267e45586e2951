"""A class set that fits the building: a trained classifier restricted to some of its classes
at classification time (``placelab classify --classes corridor,room,doorway``).

Definition (one rule for every output): the dropped classes are conditioned away at every
scan. Each scan's static mixture (the base classifiers' combined class probabilities) has its
dropped columns set to 0 and the kept ones renormalised to sum 1; the temporal filter then runs
on that mixture as it is, so it restricts itself: a class whose evidence is 0 at every scan has
posterior 0 (up to the filter's 1e-12 floor), and the transitions act between kept classes only
(the sub-matrix of the kept classes, each step renormalised: the filter of the same model
conditioned on "the place is one of the kept classes at every scan"). The forward-backward
smoother (``smooth=True``) and the online filter (:meth:`PlaceClassifier.online`) use the same
masked mixture, so batch, smoothed and online posteriors stay consistent. The output has one
column per kept class (each row sums to 1), and the decision rule (the learned DBMM's F-bar
offsets included) chooses among the kept classes only. A model without a mixture (any
scikit-learn classifier, which classifies each scan on its own) has its posteriors
renormalised over the kept classes, which is the same rule without a filter.

:func:`choose_classes` chooses the set from the scans themselves, without labels
(``placelab classify --classes auto``): a hall is an open area, so a log in which the robot
hardly ever sees :data:`~placelab.features.OPEN_VIEW_M` clear ahead is classified without the
hall class (docs/sensors.md, "Letting the scans choose").
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.classifier.core import PlaceClassifier
from placelab.classifier.errors import ClassifierError
from placelab.classifier.estimators import decide_by_estimator, proba_for
from placelab.features import OPEN_VIEW_M, open_view
from placelab.models import capabilities_of
from placelab.scan import ScanSet

#: :func:`choose_classes`: the class that needs an open area.
HALL_CLASS = "hall"
#: :func:`choose_classes`: the smallest share of a log's scans that must see
#: :data:`~placelab.features.OPEN_VIEW_M` clear ahead for the hall class to stay. The real
#: logs with open areas reach 13.8-22.2 % (freiburg-101, edmonton, acapulco), the others
#: 0-1.0 % (intel, csail, aces, fhw, ... ; ``benchmarks/bench_open_view.py``): a factor of
#: seven below the first group, twice the most open of the second.
OPEN_SHARE_MIN = 0.02


def _renormalise(p: NDArray[np.float64], keep: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Rows of ``p`` (M, K) with the columns outside ``keep`` zeroed and the rest summing to 1
    (uniform over the kept columns where they were all 0)."""
    q = np.where(keep[None, :], p, 0.0)
    s = q.sum(axis=1, keepdims=True)
    uniform = keep[None, :] / keep.sum()
    return np.where(s > 0, q / np.where(s > 0, s, 1.0), uniform)


class _MaskedOnline:
    """The estimator's online filter fed the masked mixture of each scan."""

    def __init__(
        self,
        estimator: Any,
        mixture: Callable[[np.ndarray], np.ndarray],
        keep: NDArray[np.bool_],
    ) -> None:
        self._inner = estimator.online()
        self._mixture = mixture
        self._keep = keep
        self.classes_ = self._inner.classes_

    @property
    def n_steps(self) -> int:
        return int(self._inner.n_steps)

    @property
    def posterior(self) -> np.ndarray | None:
        return self._inner.posterior

    def reset(self) -> None:
        self._inner.reset()

    def update(self, x: ArrayLike, step: float | None = None) -> np.ndarray:
        row = np.asarray(x, dtype=np.float64).reshape(1, -1)
        if not np.isfinite(row).all():
            raise ClassifierError(
                f"update got non-finite features at columns "
                f"{np.flatnonzero(~np.isfinite(row[0]))[:10].tolist()}; the filter state is "
                f"unchanged"
            )
        return self.update_mixture(self._mixture(row)[0], step)

    def update_mixture(self, mixture_t: ArrayLike, step: float | None = None) -> np.ndarray:
        m = _renormalise(np.asarray(mixture_t, dtype=np.float64)[None, :], self._keep)[0]
        return self._inner.update_mixture(m, step)

    def predict(self) -> Any:
        return self._inner.predict()


def _masked_estimator(estimator: Any, keep_est: NDArray[np.bool_]) -> Any:
    """A shallow copy of ``estimator`` whose static mixture has the dropped classes conditioned
    away (``keep_est``: kept classes in the estimator's own column order)."""
    est = copy.copy(estimator)
    full_mixture = getattr(estimator, "mixture_proba", None)
    if full_mixture is None:  # no mixture and no filter: the output mask is the whole rule
        return est

    def mixture_proba(X: np.ndarray) -> np.ndarray:
        return _renormalise(np.asarray(full_mixture(X), dtype=np.float64), keep_est)

    # predict_proba (filter and smoother) reads self.mixture_proba: the copy's own attribute
    est.mixture_proba = mixture_proba
    if capabilities_of(estimator).online:

        def online() -> _MaskedOnline:
            return _MaskedOnline(estimator, full_mixture, keep_est)

        est.online = online
    return est


class RestrictedClassifier(PlaceClassifier):
    """A fitted :class:`PlaceClassifier` applied with some of its classes only (see the module
    doc for the rule). It classifies (batch, smoothed, online) and adapts like the full model;
    it is not saved (the subset is a classification-time choice: save the full model and
    restrict it again).

    Parameters
    ----------
    model, feature_config, params, random_state
        The constructor is :class:`PlaceClassifier`'s, inherited; build a restricted
        classifier with :func:`restrict_classes` instead.

    Attributes
    ----------
    classes_ : ndarray of str
        ``(K_kept,)`` the kept classes (sorted).
    dropped_classes_ : tuple of str
        The others.
    metadata : ModelInfo
        The full model's.
    """

    dropped_classes_: tuple[str, ...]
    _full_classes: NDArray[np.str_]
    _full_perm: NDArray[np.int64]
    _keep_sorted: NDArray[np.bool_]

    def _columns(self, raw: NDArray[Any], classes: Sequence[str] | None) -> NDArray[np.float64]:
        full = np.asarray(raw, dtype=np.float64)[:, self._full_perm]
        p = _renormalise(full, self._keep_sorted)[:, self._keep_sorted]
        return p if classes is None else proba_for(p, self.classes_, classes)

    def decide(self, proba: ArrayLike, *, classes: Sequence[str] | None = None) -> NDArray[np.str_]:
        """Class names (M,) for posteriors (M, K): the full model's decision rule applied with
        the dropped classes at 0, so it chooses among the kept classes only.

        Parameters
        ----------
        proba : ArrayLike
            ``(M, K)`` posteriors, columns in ``classes_`` order or in ``classes`` order.
        classes : sequence of str or None, default=None
            The column order of ``proba``; it must hold every kept class.

        Returns
        -------
        NDArray[np.str_]
            ``(M,)`` kept class names.
        """
        p = np.asarray(proba, dtype=np.float64)
        names = self.classes_.tolist() if classes is None else [str(c) for c in classes]
        pos = {c: k for k, c in enumerate(names)}
        kept = self.classes_.tolist()
        if p.ndim != 2 or p.shape[1] != len(names) or any(c not in pos for c in kept):
            raise ClassifierError(
                f"posteriors over {names} (shape {p.shape}): expected every kept class "
                f"{kept} among them"
            )
        full = np.zeros((p.shape[0], len(self._full_classes)))
        full[:, np.flatnonzero(self._keep_sorted)] = p[:, [pos[c] for c in kept]]
        return decide_by_estimator(self.estimator_, full, self._full_classes, self._full_perm)

    def save(self, path: str | PathLike[str]) -> Path:
        """Refused: a restricted classifier is not saved.

        Parameters
        ----------
        path : str or PathLike
            The file that would have been written (named in the error).

        Raises
        ------
        ClassifierError
            Always: the class set is chosen at classification time; save the full model.
        """
        raise ClassifierError(
            f"{path}: a classifier restricted to {self.classes_.tolist()} is not saved (the "
            f"class set is chosen at classification time); save the full model instead"
        )

    def __repr__(self) -> str:
        return f"{super().__repr__()[:-1]}, without {list(self.dropped_classes_)})"


def restrict_classes(classifier: PlaceClassifier, classes: Sequence[str]) -> PlaceClassifier:
    """``classifier`` applied with the kept ``classes`` only (module doc: the dropped classes
    are conditioned away at every scan, for the temporal filter too).

    Parameters
    ----------
    classifier : PlaceClassifier
        A fitted (or loaded) classifier; unchanged.
    classes : sequence of str
        The classes to keep: at least two of ``classifier.classes_``, no repeats. All of them
        returns ``classifier`` itself.

    Returns
    -------
    PlaceClassifier
        A :class:`RestrictedClassifier` whose ``classes_`` are the kept classes, sorted.
    """
    info = classifier._fitted()
    full = classifier.classes_.tolist()
    want = [str(c).strip() for c in classes]
    unknown = [c for c in want if c not in full]
    if unknown:
        raise ClassifierError(
            f"classes: {unknown} not known to the model; it knows {full} (choose among them)"
        )
    if len(set(want)) != len(want):
        raise ClassifierError(f"classes: {want} repeats a class; expected each class once")
    if len(want) < 2:
        raise ClassifierError(
            f"classes: {want} keeps {len(want)} class; expected at least two of {full}"
        )
    if set(want) == set(full):
        return classifier
    est_cols = np.asarray([str(c) for c in np.asarray(classifier.estimator_.classes_).tolist()])
    out = RestrictedClassifier.__new__(RestrictedClassifier)
    out.__dict__.update(classifier.__dict__)
    out._full_classes = classifier.classes_
    out._full_perm = classifier._perm
    out._keep_sorted = np.isin(classifier.classes_, want)
    out.classes_ = classifier.classes_[out._keep_sorted]
    out.dropped_classes_ = tuple(c for c in full if c not in want)
    out.estimator_ = _masked_estimator(classifier.estimator_, np.isin(est_cols, want))
    out.metadata = info
    return out


@dataclass(frozen=True)
class ClassChoice:
    """The class set :func:`choose_classes` chose for some scans, and why.

    Attributes
    ----------
    classes : tuple of str
        The classes to classify with (the model's, in its order, without ``dropped``).
    dropped : tuple of str
        The model's classes left out (empty: every class kept).
    n_scans : int
        Scans looked at.
    n_open : int
        Of them, the scans that see :data:`~placelab.features.OPEN_VIEW_M` clear ahead.
    reason : str
        One sentence for the user (what was measured, what follows).
    """

    classes: tuple[str, ...]
    dropped: tuple[str, ...]
    n_scans: int
    n_open: int
    reason: str

    @property
    def open_share(self) -> float:
        """``n_open / n_scans`` (0 for no scans)."""
        return self.n_open / self.n_scans if self.n_scans else 0.0


def choose_classes(
    classifier: PlaceClassifier, scans: ScanSet, *, open_share_min: float = OPEN_SHARE_MIN
) -> ClassChoice:
    """The classes to classify ``scans`` with, from the scans alone (no label is read).

    A hall is an open area: a robot in it sees :data:`~placelab.features.OPEN_VIEW_M` (3.5 m)
    clear ahead now and then, which no office corridor (narrower than 7 m) and no furnished
    room allows. So when fewer than ``open_share_min`` of the scans do, the building the log
    went through has no hall, and the model's :data:`HALL_CLASS` is left out: any hall answer
    there would be an error (a model of the default simulator learnt furnished halls and
    answers hall in large real rooms). Every other class is kept, and so is the hall when the
    log has open areas.

    Parameters
    ----------
    classifier : PlaceClassifier
        A fitted (or loaded) classifier.
    scans : ScanSet
        The scans to classify (any beam layout; nothing is resampled).
    open_share_min : float, default=OPEN_SHARE_MIN
        The smallest share of open scans (in ``[0, 1]``) that keeps the hall.

    Returns
    -------
    ClassChoice
        The classes, and the measurement behind them.

    Raises
    ------
    ClassifierError
        ``open_share_min`` outside ``[0, 1]``.
    """
    if not 0.0 <= open_share_min <= 1.0:
        raise ClassifierError(
            f"open_share_min: expected a share in [0, 1], got {open_share_min!r}"
        )
    full = tuple(str(c) for c in classifier.classes_.tolist())
    view = open_view(scans.ranges, scans.layout.angles, scans.range_min, scans.range_max)
    n, n_open = int(view.size), int(np.sum(view >= OPEN_VIEW_M))
    seen = (
        f"{n_open} of {n} scans ({100.0 * n_open / max(n, 1):.1f} %) see {OPEN_VIEW_M:g} m "
        f"clear ahead"
    )
    if HALL_CLASS not in full or len(full) <= 2:
        why = "the model has no hall class" if HALL_CLASS not in full else "two classes only"
        return ClassChoice(full, (), n, n_open, f"{seen}; every class kept ({why})")
    if n == 0 or n_open >= open_share_min * n:
        return ClassChoice(
            full, (), n, n_open,
            f"{seen}: open areas, so the hall class stays",
        )  # fmt: skip
    kept = tuple(c for c in full if c != HALL_CLASS)
    return ClassChoice(
        kept, (HALL_CLASS,), n, n_open,
        f"{seen} (a hall needs at least {100.0 * open_share_min:g} %): no open area, so no "
        f"hall",
    )  # fmt: skip
