"""Model selection with runs: scoring that passes each test fold's runs to the temporal models.

A temporal model's prediction for a row depends on the earlier rows of its run, so a grid
search or cross-validation must (1) split by run (``GroupKFold`` with ``groups=runs``), (2) fit
with the training rows' runs and (3) predict each test fold with its runs. scikit-learn's
metadata routing does all three::

    import sklearn
    sklearn.set_config(enable_metadata_routing=True)
    model = make_model("dbmm-learned").set_fit_request(runs=True).set_score_request(runs=True)
    search = GridSearchCV(model, grid, cv=GroupKFold(3))          # score(): accuracy with runs
    search = GridSearchCV(model, grid, cv=GroupKFold(3), scoring=RunScorer())  # F-bar with runs
    search.fit(X, y, runs=runs, groups=runs)

Without routing (the default configuration), ``GridSearchCV(...).fit(X, y, runs=runs)`` slices
the runs for ``fit`` only, and scorers call ``predict(X_test)``: every test fold is then one run
in row order (wrong at the run boundaries inside a fold).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from sklearn.metrics import f1_score
from sklearn.utils.metadata_routing import MetadataRequest


def _fbar(y_true: np.ndarray, y_pred: np.ndarray) -> float:
    """Average F-measure over the classes present in ``y_true`` (fraction)."""
    return float(f1_score(y_true, y_pred, labels=np.unique(y_true), average="macro"))


class RunScorer:
    """A scorer ``(estimator, X, y, runs=None) -> float`` that predicts with the test fold's
    runs, ``metric(y, estimator.predict(X, runs=runs))``; requests ``runs`` through
    scikit-learn's metadata routing.

    Parameters
    ----------
    metric : callable, default=F-bar
        ``metric(y_true, y_pred) -> float``. Default: the average F-measure (F-bar) over the
        classes present in ``y_true``, as a fraction.
    """

    def __init__(self, metric: Callable[[np.ndarray, np.ndarray], float] = _fbar) -> None:
        self.metric = metric

    def __call__(self, estimator: Any, X: np.ndarray, y: np.ndarray, runs: object = None) -> float:
        return float(self.metric(np.asarray(y), estimator.predict(X, runs=runs)))

    def get_metadata_routing(self) -> MetadataRequest:
        """Routing request: ``runs`` for ``score``."""
        req = MetadataRequest(owner=type(self).__name__)
        req.score.add_request(param="runs", alias=True)
        return req
