"""Saving and loading fitted models as skops files (never pickle).

A model file holds ``{"format": "placelab-model", "format_version": 1, "model": <estimator>,
"metadata": {...}}``. Loading first lists the file's types without building anything and
refuses the file unless every type is skops' default-safe set or :data:`TRUSTED_TYPES`.
"""

from __future__ import annotations

import zipfile
from os import PathLike
from pathlib import Path
from typing import Any

import skops.io as sio
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from placelab.models.errors import ModelError

FORMAT = "placelab-model"
FORMAT_VERSION = 1

#: Types a placelab model file may contain beyond skops' own default-trusted set: placelab's
#: estimators and the scikit-learn / NumPy internals that fitted presets hold.
TRUSTED_TYPES: tuple[str, ...] = (
    "placelab.models.base.CalibratedSVC",
    "placelab.models.base.SubsetClassifier",
    "placelab.models.dbmm.DBMMClassifier",
    "placelab.models.dbmm.HMMClassifier",
    "placelab.models.encoder.ScanEncoderClassifier",
    "placelab.models.learned.LearnedDBMMClassifier",
    "placelab.models.trees.BoostedTreesClassifier",
    "sklearn.calibration._CalibratedClassifier",
    "sklearn.calibration._SigmoidCalibration",
    "sklearn.frozen._frozen.FrozenEstimator",
    "sklearn.model_selection._split.StratifiedKFold",
    "sklearn.neural_network._stochastic_optimizers.AdamOptimizer",
    "sklearn.neural_network._stochastic_optimizers.SGDOptimizer",
    "sklearn.preprocessing._label.LabelBinarizer",
    "sklearn.preprocessing._label.LabelEncoder",
    "numpy.random._mt19937.MT19937",
    "numpy.random.mtrand.RandomState",
)


def save_model(model: BaseEstimator, path: str | PathLike[str], metadata: dict[str, Any]) -> Path:
    """Write fitted ``model`` and ``metadata`` to ``path`` (.skops).

    Parameters
    ----------
    model : BaseEstimator
        A fitted estimator.
    path : str or PathLike
        The file to write (.skops).
    metadata : dict
        Plain dicts/lists/str/numbers: feature config, beam layout, class names, placelab
        version, filled in by the caller.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    ModelError
        For an unfitted model, metadata that is not a dict, or a file that cannot be written.
    """
    try:
        check_is_fitted(model)
    except Exception as exc:
        raise ModelError(f"only fitted models can be saved: {exc}") from exc
    if not isinstance(metadata, dict):
        raise ModelError(f"metadata must be a dict, got {type(metadata).__name__}")
    out = Path(path)
    payload = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "model": model,
        "metadata": dict(metadata),
    }
    try:
        sio.dump(payload, out)
    except Exception as exc:
        raise ModelError(f"cannot save model to {out}: {exc}") from exc
    return out


#: Largest ``schema.json`` a model file may hold (bytes, uncompressed): a real one is tens of
#: kilobytes; skops parses it whole into memory before anything can be checked.
MAX_SCHEMA_BYTES = 64 * 2**20


def _check_zip(src: Path) -> None:
    """Refuse a model file whose schema would be parsed whole into memory at an absurd size
    (a 300 MB ``schema.json`` was loaded), before skops reads it."""
    try:
        with zipfile.ZipFile(src) as zf:
            info = zf.getinfo("schema.json")
    except (zipfile.BadZipFile, OSError) as exc:
        raise ModelError(f"{src}: not a readable skops model file ({exc})") from exc
    except KeyError:
        raise ModelError(f"{src}: not a skops model file (no schema.json inside)") from None
    if info.file_size > MAX_SCHEMA_BYTES:
        raise ModelError(
            f"{src}: its schema.json has {info.file_size} bytes, more than the "
            f"{MAX_SCHEMA_BYTES} a placelab model can have; refusing to parse it"
        )


def load_model(path: str | PathLike[str]) -> tuple[BaseEstimator, dict[str, Any]]:
    """Read a model file written by :func:`save_model`.

    Parameters
    ----------
    path : str or PathLike
        The model file (.skops).

    Returns
    -------
    model : BaseEstimator
        The fitted estimator.
    metadata : dict
        The metadata saved with it.

    Raises
    ------
    ModelError
        For a missing, unreadable or tampered file, for types outside :data:`TRUSTED_TYPES`,
        and for skops files that are not placelab models.
    """
    src = Path(path)
    if not src.is_file():
        raise ModelError(f"model file not found: {src}")
    _check_zip(src)
    try:
        untrusted = sio.get_untrusted_types(file=src)
    except Exception as exc:
        raise ModelError(
            f"{src}: not a readable skops model file ({type(exc).__name__}: {exc})"
        ) from exc
    refused = sorted(set(untrusted) - set(TRUSTED_TYPES))
    if refused:
        raise ModelError(
            f"{src}: refusing to load types outside placelab's trusted list: {', '.join(refused)}"
        )
    try:
        payload = sio.load(src, trusted=list(TRUSTED_TYPES))
    except Exception as exc:
        raise ModelError(f"{src}: cannot load model ({type(exc).__name__}: {exc})") from exc
    if (
        not isinstance(payload, dict)
        or payload.get("format") != FORMAT
        or "model" not in payload
        or not isinstance(payload.get("metadata"), dict)
    ):
        raise ModelError(f"{src}: a skops file, but not a placelab model (no {FORMAT!r} header)")
    if payload.get("format_version") != FORMAT_VERSION:
        raise ModelError(
            f"{src}: model format version {payload.get('format_version')!r}, this placelab "
            f"reads version {FORMAT_VERSION}"
        )
    model = payload["model"]
    if not isinstance(model, BaseEstimator):
        raise ModelError(f"{src}: 'model' is a {type(model).__name__}, expected an estimator")
    return model, payload["metadata"]

