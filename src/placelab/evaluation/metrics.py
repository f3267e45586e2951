"""Classification metrics as the seed paper reports them, plus calibration of the posteriors.

All rates are in percent (0..100), as in the seed's tables. Labels are integer codes into a list
of class names; a true label of ``-1`` (unlabeled) is left out of every metric.

Conventions (fixed here so that every report computes the same numbers):

- precision of a class that is never predicted is 0; recall of a class that never occurs is not
  defined and the class is left out of the average F-measure;
- F-measure = ``2 P R / (P + R)``, 0 when ``P + R = 0``;
- F-bar (the seed's average F-measure) = the mean F-measure over the classes that occur in the
  ground truth (support > 0) -- scikit-learn's ``f1_score(..., labels=<present classes>,
  average="macro", zero_division=0)``;
- accuracy = the share of labelled scans whose predicted class is the true one;
- the standard deviation over repetitions is the sample standard deviation (``ddof=1``; 0 for a
  single repetition).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.evaluation.errors import EvaluationError


@dataclass(frozen=True)
class ClassMetrics:
    """One class's scores (percent); ``recall``/``f_measure`` are None without support.

    Attributes
    ----------
    precision : float
        Percent of the scans predicted as the class that are of it (0 when never predicted).
    recall : float or None
        Percent of the class's scans predicted as it; None without support.
    f_measure : float or None
        ``2 P R / (P + R)`` in percent (0 when ``P + R = 0``); None without support.
    support : int
        Labelled scans of the class.
    """

    precision: float
    recall: float | None
    f_measure: float | None
    support: int

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class Metrics:
    """The seed's metrics of one prediction (see the module docstring for the conventions).

    Attributes
    ----------
    class_names : tuple of str
        The K classes (order of ``confusion``).
    n : int
        Labelled scans counted.
    accuracy, f_bar : float
        Percent (NaN when ``n == 0``).
    per_class : dict of str to ClassMetrics
        ``{class: ClassMetrics}``.
    confusion : NDArray[np.int64]
        ``(K, K)`` counts, rows true class, columns predicted.
    """

    class_names: tuple[str, ...]
    n: int
    accuracy: float
    f_bar: float
    per_class: dict[str, ClassMetrics]
    confusion: NDArray[np.int64]

    def to_dict(self) -> dict[str, Any]:
        """JSON form (as results.json stores it)."""
        return {
            "class_names": list(self.class_names),
            "n": self.n,
            "accuracy": self.accuracy,
            "f_bar": self.f_bar,
            "per_class": {c: m.to_dict() for c, m in self.per_class.items()},
            "confusion": np.asarray(self.confusion).tolist(),
        }


@dataclass(frozen=True)
class Stat:
    """Mean and sample standard deviation (``ddof=1``; 0 for one value) of ``n`` values.

    Attributes
    ----------
    mean : float
        The mean (NaN without any value).
    std : float
        The sample standard deviation (``ddof=1``; 0 for one value, NaN without any).
    n : int
        The finite values counted.
    """

    mean: float
    std: float
    n: int

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class ClassStats:
    """One class's scores over repetitions.

    Attributes
    ----------
    precision, recall, f_measure : Stat
        The class's :class:`ClassMetrics` values over the repetitions (percent); a
        repetition without support is left out of ``recall`` and ``f_measure``.
    """

    precision: Stat
    recall: Stat
    f_measure: Stat

    def to_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k).to_dict() for k in CLASS_METRICS}


@dataclass(frozen=True)
class AggregateMetrics:
    """:class:`Metrics` over repetitions (one cell of a report table).

    ``ece`` (percent) and ``fit_seconds`` are filled in by the runner from the predictions'
    calibration and fit times.

    Attributes
    ----------
    class_names : tuple of str
        The K classes (order of ``confusion``).
    repetitions : int
        The repetitions aggregated.
    accuracy, f_bar : Stat
        Percent, over the repetitions.
    per_class : dict of str to ClassStats
        ``{class: ClassStats}``.
    confusion : NDArray[np.int64]
        ``(K, K)`` counts summed over the repetitions, rows true class, columns predicted.
    ece : Stat or None
        Expected calibration error (percent) over the repetitions; None until the runner
        fills it in.
    fit_seconds : Stat or None
        Fit wall time (s) over the repetitions; None until the runner fills it in.
    """

    class_names: tuple[str, ...]
    repetitions: int
    accuracy: Stat
    f_bar: Stat
    per_class: dict[str, ClassStats]
    confusion: NDArray[np.int64]
    ece: Stat | None = None
    fit_seconds: Stat | None = None

    def stat(self, metric: str) -> Stat | None:
        """A top-level statistic by name (``"f_bar"``, ``"accuracy"``, ``"ece"``, ...)."""
        value = getattr(self, metric)
        return value if isinstance(value, Stat) else None

    def to_dict(self) -> dict[str, Any]:
        """JSON form (as results.json stores it)."""
        out: dict[str, Any] = {k: getattr(self, k).to_dict() for k in SCALAR_METRICS}
        out["per_class"] = {c: m.to_dict() for c, m in self.per_class.items()}
        out["confusion"] = np.asarray(self.confusion).tolist()
        out["class_names"] = list(self.class_names)
        out["repetitions"] = self.repetitions
        for extra in ("ece", "fit_seconds"):
            v = getattr(self, extra)
            if v is not None:
                out[extra] = {"mean": v.mean, "std": v.std}
        return out


#: Top-level keys of :func:`classification_metrics` that are one number each.
SCALAR_METRICS = ("accuracy", "f_bar")
#: Per-class keys of :func:`classification_metrics`.
CLASS_METRICS = ("precision", "recall", "f_measure")


def _codes(name: str, values: ArrayLike, n_classes: int, *, allow_unlabeled: bool) -> np.ndarray:
    arr = np.asarray(values)
    if arr.ndim != 1:
        raise EvaluationError(f"{name}: expected a 1-D array of class codes, got shape {arr.shape}")
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        raise EvaluationError(f"{name}: expected integer class codes, got dtype {arr.dtype}")
    arr = arr.astype(np.int64)
    lo = -1 if allow_unlabeled else 0
    bad = (arr < lo) | (arr >= n_classes)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise EvaluationError(
            f"{name}: code {arr[i]} at position {i} is outside {lo}..{n_classes - 1} "
            f"({n_classes} classes)"
        )
    return arr


def confusion_matrix(y_true: ArrayLike, y_pred: ArrayLike, n_classes: int) -> NDArray[np.int64]:
    """Counts ``C[i, j]`` of scans of true class ``i`` predicted as ``j``, shape ``(K, K)``.

    Scans with ``y_true == -1`` (unlabeled) are not counted.

    Parameters
    ----------
    y_true : array_like of int
        ``(M,)`` true class codes in ``0..K-1``; ``-1`` = unlabeled (not counted).
    y_pred : array_like of int
        ``(M,)`` predicted class codes in ``0..K-1``.
    n_classes : int
        ``K``, the number of classes.
    """
    t = _codes("y_true", y_true, n_classes, allow_unlabeled=True)
    p = _codes("y_pred", y_pred, n_classes, allow_unlabeled=False)
    if t.shape != p.shape:
        raise EvaluationError(
            f"y_true has {t.shape[0]} labels but y_pred has {p.shape[0]}; expected one per scan"
        )
    keep = t >= 0
    flat = t[keep] * n_classes + p[keep]
    return np.bincount(flat, minlength=n_classes * n_classes).reshape(n_classes, n_classes)


def metrics_from_confusion(cm: ArrayLike, class_names: Sequence[str]) -> Metrics:
    """The seed's metrics from a confusion matrix (rows = true class, columns = predicted).

    ``recall`` and ``f_measure`` of a class with no support are None; see :class:`Metrics`.

    Parameters
    ----------
    cm : array_like of int
        ``(K, K)`` counts, rows true class, columns predicted.
    class_names : sequence of str
        The ``K`` class names, in the order of ``cm``'s rows and columns.
    """
    c = np.asarray(cm, dtype=np.int64)
    k = len(class_names)
    if c.shape != (k, k):
        raise EvaluationError(
            f"confusion matrix of shape {c.shape}, expected ({k}, {k}) for classes "
            f"{list(class_names)}"
        )
    tp = np.diag(c).astype(np.float64)
    support = c.sum(axis=1)
    predicted = c.sum(axis=0)
    n = int(c.sum())
    per_class: dict[str, ClassMetrics] = {}
    f_present: list[float] = []
    for i, name in enumerate(class_names):
        prec = 100.0 * tp[i] / predicted[i] if predicted[i] else 0.0
        if support[i]:
            rec = 100.0 * tp[i] / support[i]
            f = 2.0 * prec * rec / (prec + rec) if prec + rec > 0 else 0.0
            f_present.append(f)
            per_class[name] = ClassMetrics(float(prec), float(rec), float(f), int(support[i]))
        else:
            per_class[name] = ClassMetrics(float(prec), None, None, 0)
    return Metrics(
        class_names=tuple(class_names),
        n=n,
        accuracy=100.0 * float(tp.sum()) / n if n else float("nan"),
        f_bar=float(np.mean(f_present)) if f_present else float("nan"),
        per_class=per_class,
        confusion=c,
    )


def classification_metrics(
    y_true: ArrayLike, y_pred: ArrayLike, class_names: Sequence[str]
) -> Metrics:
    """Per-class precision/recall/F-measure, F-bar, accuracy and confusion matrix (percent).

    Parameters
    ----------
    y_true : array_like of int
        ``(M,)`` true class codes into ``class_names``; ``-1`` = unlabeled (ignored).
    y_pred : array_like of int
        ``(M,)`` predicted class codes into ``class_names``.
    class_names : sequence of str
        The ``K`` class names (the order of the confusion matrix).
    """
    return metrics_from_confusion(confusion_matrix(y_true, y_pred, len(class_names)), class_names)


def mean_std(values: Sequence[float | None]) -> Stat:
    """:class:`Stat` of the finite values (None and NaN left out; NaN stats without any)."""
    v = np.asarray([x for x in values if x is not None and np.isfinite(x)], dtype=np.float64)
    if v.size == 0:
        return Stat(float("nan"), float("nan"), 0)
    std = float(v.std(ddof=1)) if v.size > 1 else 0.0
    return Stat(float(v.mean()), std, int(v.size))


def aggregate_metrics(runs: Sequence[Metrics]) -> AggregateMetrics:
    """Mean and sample standard deviation over repetitions of :func:`classification_metrics`.

    Per-class values that are undefined in a repetition (no support) are left out of that
    class's mean; the confusion matrices are summed.

    Parameters
    ----------
    runs : sequence of Metrics
        One :class:`Metrics` per repetition, all over the same classes.
    """
    if not runs:
        raise EvaluationError("aggregate_metrics: no repetitions given")
    names = runs[0].class_names
    for k, r in enumerate(runs[1:], start=1):
        if r.class_names != names:
            raise EvaluationError(
                f"aggregate_metrics: repetition {k} has classes {list(r.class_names)}, "
                f"expected {list(names)}"
            )
    per_class = {
        c: ClassStats(
            *(mean_std([getattr(r.per_class[c], m) for r in runs]) for m in CLASS_METRICS)
        )
        for c in names
    }
    return AggregateMetrics(
        class_names=names,
        repetitions=len(runs),
        accuracy=mean_std([r.accuracy for r in runs]),
        f_bar=mean_std([r.f_bar for r in runs]),
        per_class=per_class,
        confusion=np.sum([np.asarray(r.confusion) for r in runs], axis=0),
    )


@dataclass(frozen=True)
class CalibrationBin:
    """One confidence bin of :func:`calibration`.

    Parameters
    ----------
    lo, hi : float
        The bin's edges on the top-class posterior, ``0 <= lo < hi <= 1`` (right-closed,
        with confidence 0 in the first bin).
    count : int
        Labelled scans whose top-class posterior falls into the bin.
    confidence : float
        Their mean top-class posterior (NaN for an empty bin).
    accuracy : float
        The share of them whose top class is the true one, 0..1 (NaN for an empty bin).
    """

    lo: float
    hi: float
    count: int
    confidence: float
    accuracy: float

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (as results.json stores it)."""
        return {"lo": self.lo, "hi": self.hi, "count": self.count,
                "confidence": self.confidence, "accuracy": self.accuracy}  # fmt: skip


@dataclass(frozen=True)
class Calibration:
    """Reliability of class posteriors (:func:`calibration`, :func:`pooled_calibration`).

    Parameters
    ----------
    ece : float
        Expected calibration error, percent (NaN when ``n == 0``).
    brier : float
        Mean squared error of the probability vector, 0..2 (NaN when ``n == 0``).
    nll : float
        Mean negative log-likelihood of the true class, nats, probabilities floored at
        1e-12 (NaN when ``n == 0``).
    n : int
        Labelled scans counted.
    bins : tuple of CalibrationBin
        The equal-width confidence bins, in order.
    """

    ece: float
    brier: float
    nll: float
    n: int
    bins: tuple[CalibrationBin, ...]

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (as results.json stores it)."""
        return {"ece": self.ece, "brier": self.brier, "nll": self.nll, "n": self.n,
                "bins": [b.to_dict() for b in self.bins]}  # fmt: skip


def pooled_calibration(
    parts: Sequence[tuple[ArrayLike, ArrayLike]], *, n_bins: int = 10
) -> Calibration:
    """:func:`calibration` over several parts that may have different class counts.

    Parameters
    ----------
    parts : sequence of (y_true, proba)
        ``(M_i,)`` true class codes and ``(M_i, K_i)`` class probabilities of each part
        (splits of different buildings).
    n_bins : int, default=10
        Equal-width confidence bins on ``[0, 1]``.

    Returns
    -------
    Calibration
        The bins pool the scans of all parts; Brier score and log loss are the
        scan-weighted means of the parts'.
    """
    cals = [calibration(y, p, n_bins=n_bins) for y, p in parts]
    if not cals:
        raise EvaluationError("pooled_calibration: no parts given")
    n = sum(c.n for c in cals)
    bins = []
    ece = 0.0
    for b in range(n_bins):
        cnt = sum(c.bins[b].count for c in cals)
        conf = sum(c.bins[b].count * np.nan_to_num(c.bins[b].confidence) for c in cals)
        acc = sum(c.bins[b].count * np.nan_to_num(c.bins[b].accuracy) for c in cals)
        c_b = float(conf / cnt) if cnt else float("nan")
        a_b = float(acc / cnt) if cnt else float("nan")
        if cnt:
            ece += cnt / n * abs(a_b - c_b)
        bins.append(CalibrationBin(cals[0].bins[b].lo, cals[0].bins[b].hi, int(cnt), c_b, a_b))

    def wmean(key: str) -> float:
        return float(sum(getattr(c, key) * c.n for c in cals if c.n) / n) if n else float("nan")

    return Calibration(
        ece=100.0 * ece if n else float("nan"),
        brier=wmean("brier"),
        nll=wmean("nll"),
        n=n,
        bins=tuple(bins),
    )


def calibration(y_true: ArrayLike, proba: ArrayLike, *, n_bins: int = 10) -> Calibration:
    """Reliability of class posteriors: expected calibration error, Brier score, log loss.

    The top-label confidence ``max_c p(c|x)`` of every labelled scan is binned into ``n_bins``
    equal-width bins on ``[0, 1]``; ECE = ``sum_b (n_b / n) |acc_b - conf_b|`` in percent.

    Parameters
    ----------
    y_true : array_like of int
        ``(M,)`` true class codes (``-1`` = unlabeled, ignored).
    proba : array_like of float
        ``(M, K)`` class probabilities (rows sum to 1).
    n_bins : int, default=10
        Equal-width confidence bins on ``[0, 1]``.

    Returns
    -------
    Calibration
        ECE (percent), Brier score, log loss (nats), the count and the bins; empty bins
        carry NaN. :meth:`Calibration.to_dict` is its JSON form.

    Raises
    ------
    EvaluationError
        ``proba`` not 2-D, a length mismatch, an unknown class code or ``n_bins < 1``.
    """
    p = np.asarray(proba, dtype=np.float64)
    if p.ndim != 2:
        raise EvaluationError(f"proba: expected shape (M, K), got {p.shape}")
    t = _codes("y_true", y_true, p.shape[1], allow_unlabeled=True)
    if t.shape[0] != p.shape[0]:
        raise EvaluationError(f"y_true has {t.shape[0]} labels but proba has {p.shape[0]} rows")
    if n_bins < 1:
        raise EvaluationError(f"n_bins: expected >= 1, got {n_bins}")
    keep = t >= 0
    t, p = t[keep], p[keep]
    n = int(t.size)
    conf = p.max(axis=1) if n else np.zeros(0)
    correct = (p.argmax(axis=1) == t) if n else np.zeros(0, dtype=bool)
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    # Right-closed bins, with confidence 0 falling into the first one.
    which = np.clip(np.searchsorted(edges, conf, side="left") - 1, 0, n_bins - 1)
    bins = []
    ece = 0.0
    for b in range(n_bins):
        sel = which == b
        cnt = int(sel.sum())
        c_b = float(conf[sel].mean()) if cnt else float("nan")
        a_b = float(correct[sel].mean()) if cnt else float("nan")
        if cnt:
            ece += cnt / n * abs(a_b - c_b)
        bins.append(CalibrationBin(float(edges[b]), float(edges[b + 1]), cnt, c_b, a_b))
    onehot = np.zeros_like(p)
    if n:
        onehot[np.arange(n), t] = 1.0
    return Calibration(
        ece=100.0 * ece if n else float("nan"),
        brier=float(((p - onehot) ** 2).sum(axis=1).mean()) if n else float("nan"),
        nll=float(-np.log(np.clip(p[np.arange(n), t], 1e-12, 1.0)).mean()) if n else float("nan"),
        n=n,
        bins=tuple(bins),
    )
