"""A learned scan encoder: a small MLP over the polar range profile, run in NumPy.

:class:`ScanEncoderClassifier` is a base classifier for the mixtures (``dbmm-learned-enc``
reads the range profile of :mod:`placelab.features.profile`, subset ``"R"``). It trains
scikit-learn's :class:`~sklearn.neural_network.MLPClassifier` (log loss, Adam) on
standardised rows and keeps only plain arrays: the scaler's mean and scale and the weight
matrices and biases of every layer. Prediction is a few NumPy matrix products (ReLU hidden
layers, softmax output), so a model file holds nothing of scikit-learn's to trust on load and
the per-scan cost is a few microseconds.

Training rows are thinned evenly in row order to at most ``max_samples`` (consecutive scans
of a drive are near copies; the same thinning as :class:`~placelab.models.CalibratedSVC`'s
subset solver) and, with ``sectors``, each row is also added mirrored left-right (a building
seen in a mirror is as plausible a building; the class does not change), which doubles the
data at no cost of simulation and removes a left/right bias of the simulated drives.
"""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.exceptions import ConvergenceWarning
from sklearn.neural_network import MLPClassifier
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted

from placelab.models.base import check_data, check_sample_weight, thin_rows
from placelab.models.errors import ModelError


def mirror_columns(n_features: int, sectors: int) -> np.ndarray:
    """Column permutation (n_features,) that mirrors a polar profile left-right.

    The columns are blocks of ``sectors`` sectors (sector ``k`` at ``k * 360 / sectors`` deg,
    counter-clockwise, 0 straight ahead); mirroring maps the sector at angle ``a`` to ``-a``,
    i.e. ``k -> (-k) mod sectors`` within every block.

    Parameters
    ----------
    n_features : int
        Columns of the profile (a multiple of ``sectors``).
    sectors : int
        Sectors per block (>= 1).

    Returns
    -------
    ndarray
        ``(n_features,)`` column permutation.

    Raises
    ------
    ModelError
        When ``sectors`` does not divide ``n_features``.
    """
    if sectors < 1 or n_features % sectors:
        raise ModelError(
            f"sectors: got {sectors} for {n_features} columns; expected a divisor of the "
            f"column count (blocks of sectors)"
        )
    k = np.arange(sectors)
    one = (-k) % sectors
    return np.concatenate([b * sectors + one for b in range(n_features // sectors)])


def mlp_proba(
    X: np.ndarray, mean: np.ndarray, scale: np.ndarray,
    coefs: list[np.ndarray], intercepts: list[np.ndarray],
) -> np.ndarray:  # fmt: skip
    """Class probabilities (M, K) of an exported MLP (ReLU hidden layers, softmax output; a
    single output column is the logistic of the second class, as scikit-learn's).

    Parameters
    ----------
    X : ndarray
        ``(M, F)`` raw rows.
    mean, scale : ndarray
        ``(F,)`` the standardisation of the inputs.
    coefs, intercepts : list of ndarray
        The layers' weights ``(F_in, F_out)`` and biases ``(F_out,)``.

    Returns
    -------
    ndarray
        ``(M, K)`` probabilities.
    """
    h = (X - mean) / scale
    last = len(coefs) - 1
    for i, (w, b) in enumerate(zip(coefs, intercepts, strict=True)):
        h = h @ w + b
        if i < last:
            np.maximum(h, 0.0, out=h)
    if h.shape[1] == 1:
        p1 = 1.0 / (1.0 + np.exp(-h[:, 0]))
        return np.column_stack([1.0 - p1, p1])
    h -= h.max(axis=1, keepdims=True)
    np.exp(h, out=h)
    h /= h.sum(axis=1, keepdims=True)
    return h


class ScanEncoderClassifier(ClassifierMixin, BaseEstimator):
    """An MLP over a (range profile) feature vector, kept as NumPy arrays.

    Parameters
    ----------
    hidden_layer_sizes : tuple of int, default=(64, 32)
        Units of the ReLU hidden layers (default two layers of 64 and 32).
    alpha : float, default=1e-2
        L2 penalty of the weights (scikit-learn's ``alpha``); larger than scikit-learn's
        default because consecutive scans are near copies.
    max_iter : int, default=40
        Epochs of Adam at least (fixed: no early stopping, whose random validation rows would
        be near copies of training rows).
    min_steps : int, default=3000
        Adam steps at least: a small training set (a real log's half, ~1 000 scans) runs as
        many more epochs as it needs to take as many steps as a simulated suite does in
        ``max_iter`` epochs, so that the fit does not stop short because the data are few.
    batch_size : int, default=200
        Rows per Adam step.
    learning_rate_init : float, default=1e-3
        Adam's step size.
    max_samples : int, default=8000
        At most this many training rows, thinned evenly in row order (each class kept).
    sectors : int or None, default=None
        The input is a polar profile in blocks of this many sectors (the range profile:
        ``placelab.features.PROFILE_BINS``); each training row is then also used mirrored
        left-right. None: rows are used as they are (any matrix).
    random_state : int or None, default=None
        Seed of the weight initialisation and the batch order.

    Attributes
    ----------
    classes_ : ndarray
        ``(K,)`` the training classes.
    n_features_in_ : int
        F, the number of input columns.
    mean_, scale_ : ndarray
        ``(F,)`` the standardisation of the inputs (a constant column: scale 1).
    coefs_, intercepts_ : list of ndarray
        float64 arrays, the layers' weights ``(F_in, F_out)`` and biases ``(F_out,)``.
    n_iter_ : int
        Epochs run.
    """

    def __init__(
        self,
        *,
        hidden_layer_sizes: tuple[int, ...] = (64, 32),
        alpha: float = 1e-2,
        max_iter: int = 40,
        min_steps: int = 3000,
        batch_size: int = 200,
        learning_rate_init: float = 1e-3,
        max_samples: int = 8000,
        sectors: int | None = None,
        random_state: int | None = None,
    ) -> None:
        self.hidden_layer_sizes = hidden_layer_sizes
        self.alpha = alpha
        self.max_iter = max_iter
        self.min_steps = min_steps
        self.batch_size = batch_size
        self.learning_rate_init = learning_rate_init
        self.max_samples = max_samples
        self.sectors = sectors
        self.random_state = random_state

    def fit(
        self, X: np.ndarray, y: np.ndarray, sample_weight: np.ndarray | None = None
    ) -> ScanEncoderClassifier:
        """Fit on rows X (M, F) and labels y (M,).

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` rows.
        y : ndarray
            ``(M,)`` labels.
        sample_weight : ndarray or None, default=None
            ``(M,)`` > 0, each row counts as that many in the loss (None: every row once).

        Returns
        -------
        ScanEncoderClassifier
            ``self``.
        """
        X, y = check_data(self, X, y)
        sample_weight = check_sample_weight(sample_weight, X.shape[0])
        check_classification_targets(y)
        if int(self.max_samples) < 1:
            raise ModelError(f"max_samples: got {self.max_samples!r}, expected an int >= 1")
        keep = thin_rows(np.asarray(y), int(self.max_samples))
        X, y = X[keep], np.asarray(y)[keep]
        sw = None if sample_weight is None else sample_weight[keep]
        if self.sectors is not None:
            perm = mirror_columns(X.shape[1], int(self.sectors))
            X = np.concatenate([X, X[:, perm]])
            y = np.concatenate([y, y])
            sw = None if sw is None else np.concatenate([sw, sw])
        mean = X.mean(axis=0)
        scale = X.std(axis=0)
        scale[scale < 1e-12] = 1.0  # a constant column (a sector a front laser never sees)
        batch = min(int(self.batch_size), X.shape[0])
        steps_per_epoch = -(-X.shape[0] // batch)
        epochs = max(int(self.max_iter), -(-int(self.min_steps) // steps_per_epoch))
        net = MLPClassifier(
            hidden_layer_sizes=tuple(self.hidden_layer_sizes), alpha=self.alpha,
            batch_size=batch, learning_rate_init=self.learning_rate_init, max_iter=epochs,
            early_stopping=False, n_iter_no_change=epochs + 1, tol=0.0,
            random_state=self.random_state,
        )  # fmt: skip
        with warnings.catch_warnings():
            # a fixed number of epochs is the design: "not converged" is expected
            warnings.simplefilter("ignore", ConvergenceWarning)
            try:
                net.fit((X - mean) / scale, y, sample_weight=sw)
            except ValueError as exc:
                raise ModelError(f"{type(self).__name__}: {exc}") from exc
        self.classes_ = net.classes_
        self.mean_ = mean
        self.scale_ = scale
        self.coefs_ = [np.ascontiguousarray(w, dtype=np.float64) for w in net.coefs_]
        self.intercepts_ = [np.ascontiguousarray(b, dtype=np.float64) for b in net.intercepts_]
        self.n_iter_ = int(net.n_iter_)
        return self

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        """Class probabilities (M, K) of rows X (M, F), columns in ``classes_`` order.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` rows.

        Returns
        -------
        ndarray
            ``(M, K)`` probabilities.
        """
        check_is_fitted(self)
        X = check_data(self, X, reset=False)
        return self.proba_rows(np.asarray(X, dtype=np.float64))

    def proba_rows(self, X: np.ndarray) -> np.ndarray:
        """:meth:`predict_proba` on rows the caller validated: the per-scan path of the online
        filter (:func:`placelab.models.runtime.compile_estimator`).

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` float64 rows, validated by the caller.

        Returns
        -------
        ndarray
            ``(M, K)`` probabilities.
        """
        return mlp_proba(X, self.mean_, self.scale_, self.coefs_, self.intercepts_)

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Most probable class (M,) of every row.

        Parameters
        ----------
        X : ndarray
            ``(M, F)`` rows.

        Returns
        -------
        ndarray
            ``(M,)`` classes.
        """
        proba = self.predict_proba(X)  # first: it checks that the model is fitted
        return self.classes_[np.argmax(proba, axis=1)]


__all__ = ["ScanEncoderClassifier", "mirror_columns", "mlp_proba"]
