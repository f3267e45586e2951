"""What an estimator takes and offers beyond scikit-learn's ``fit`` / ``predict_proba``.

placelab's models declare it (:meth:`placelab_capabilities`, as scikit-learn estimators
declare their tags in ``__sklearn_tags__``); the layers above ask :func:`capabilities_of`
instead of inspecting signatures. Any other scikit-learn classifier is a per-scan classifier
whose only declared extra is ``sample_weight``, read with scikit-learn's own
:func:`~sklearn.utils.validation.has_fit_parameter`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray
from sklearn.utils.validation import has_fit_parameter


@dataclass(frozen=True)
class Capabilities:
    """The keyword arguments and methods an estimator has, each a yes or no.

    Attributes
    ----------
    runs : bool
        ``fit(X, y, runs=)`` and ``predict_proba(X, runs=)`` take the run (sequence) of each
        row; without it every row is classified on its own.
    drives : bool
        ``fit(drives=)``: the out-of-fold splits keep each drive together, when a drive was
        cut into several runs.
    steps : bool
        ``fit(steps=)`` and ``predict_proba(steps=)`` take the metres driven into each row
        (transitions per metre).
    sample_weight : bool
        ``fit(sample_weight=)``.
    smooth : bool
        ``predict_proba(smooth=True)``: a forward-backward smoother over whole runs.
    lag : bool
        ``lagged_proba(X, runs=, steps=, lag_m=)``: fixed-lag posteriors.
    online : bool
        ``online()`` returns a causal filter fed one row at a time.
    decision_rule : bool
        ``decide(proba)``: a decision other than the arg-max of the posteriors.
    out_of_fold : bool
        ``out_of_fold()`` returns the :class:`OutOfFold` decisions the fit made.
    """

    runs: bool = False
    drives: bool = False
    steps: bool = False
    sample_weight: bool = False
    smooth: bool = False
    lag: bool = False
    online: bool = False
    decision_rule: bool = False
    out_of_fold: bool = False


@dataclass(frozen=True)
class OutOfFold:
    """The decisions a model made for its own training rows while fitting.

    Attributes
    ----------
    decisions : ndarray of int, shape (M,)
        Class index (into ``classes_``) decided for each training row out of fold.
    scored : ndarray of bool, shape (M,)
        Rows whose class was in the training part of their fold (the others cannot be
        predicted and are left out of a score).
    n_splits : int
        Number of out-of-fold splits.
    by_run : bool
        Whether the splits hold out whole runs (else segments of the one run).
    fitted_on : tuple of str
        What the model fitted on these same decisions (so a score of them is optimistic).
    """

    decisions: NDArray[np.int64]
    scored: NDArray[np.bool_]
    n_splits: int
    by_run: bool
    fitted_on: tuple[str, ...] = ()

    def describe(self) -> str:
        """One line saying how the decisions were made, for a validation report."""
        how = "by run" if self.by_run else "segments of the one run"
        text = f"the model's own {self.n_splits} out-of-fold splits ({how})"
        if self.fitted_on:
            names = list(self.fitted_on)
            joined = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
            verb = "is" if len(names) == 1 else "are"
            text += (
                f"; {joined} {verb} fitted on these same predictions, so the score is "
                "slightly optimistic"
            )
        return text


@runtime_checkable
class DeclaresCapabilities(Protocol):
    """An estimator that says what it can do."""

    def placelab_capabilities(self) -> Capabilities:
        """The estimator's :class:`Capabilities`."""
        ...


def capabilities_of(estimator: object) -> Capabilities:
    """What ``estimator`` takes and offers.

    Parameters
    ----------
    estimator : object
        Any estimator.

    Returns
    -------
    Capabilities
        Its own declaration (:meth:`placelab_capabilities`), or for any other scikit-learn
        classifier a per-scan classifier with ``sample_weight`` where its ``fit`` has one.
    """
    if isinstance(estimator, DeclaresCapabilities):
        return estimator.placelab_capabilities()
    try:
        weights = has_fit_parameter(estimator, "sample_weight")
    except (AttributeError, TypeError, ValueError):  # no fit, or a fit without a signature
        weights = False
    return Capabilities(sample_weight=bool(weights))


__all__ = ["Capabilities", "DeclaresCapabilities", "OutOfFold", "capabilities_of"]
