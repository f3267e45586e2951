"""The fused model as a user trains, saves and applies it (``placelab train --map``,
``placelab classify --model FUSED.skops``).

:class:`FusedModel` is a fitted :class:`~placelab.mapping.fused.LookupFusedClassifier` with the
labelled map it looks poses up in, so that a saved model classifies a log with nothing else
beside it. :func:`train_fused` fits one on simulated scans of the segmented map (the training
lookup from the map with whole regions relabelled, :func:`~placelab.mapping.fused.
flip_regions`); :meth:`FusedModel.feature_rows` looks every scan of a log up by its pose and
gives the rows its classifier takes, which ``classify`` hands to
:func:`placelab.evaluation.classify_scans` (the predictions CSV that ``placelab score`` reads;
mapping sits beside evaluation, so the CLI joins the two).

The file is a skops file like every placelab model (never a pickle):
``{"format": "placelab-fused-model", "format_version": 1, "model": <fitted learned DBMM>,
"metadata": <the classifier's ModelInfo>, "fused": {...}, "label_codes": <int8 (H, W)>}``;
the label map itself (codes, classes, resolution, origin) is stored in it, and the SHA-256 of
the map and label files it came from for the record. Loading lists the file's types first and
refuses any outside :data:`FUSED_TRUSTED_TYPES` (placelab's model types plus the map-lookup
member).
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
import skops.io as sio
from numpy.typing import NDArray
from sklearn.base import clone

from placelab.classifier import ModelInfo, PlaceClassifier
from placelab.exceptions import PlacelabError
from placelab.features import FeatureConfig
from placelab.io import LabelMap
from placelab.mapping.errors import MappingError
from placelab.mapping.fused import DEFAULT_REGION_ERROR, LookupFusedClassifier, flip_regions
from placelab.mapping.label import PoseLabels, label_poses
from placelab.models import TRUSTED_TYPES
from placelab.scan import ScanSet, world_to_cells

FUSED_FORMAT = "placelab-fused-model"
FUSED_FORMAT_VERSION = 1
#: The map-lookup member's type: the one type a fused model file holds beyond a model file's.
LOOKUP_MEMBER_TYPE = "placelab.classifier.lookup.MapLookupClassifier"
#: Types a fused model file may contain beyond skops' default-trusted set.
FUSED_TRUSTED_TYPES: tuple[str, ...] = (*TRUSTED_TYPES, LOOKUP_MEMBER_TYPE)
#: Largest ``schema.json`` read (bytes, uncompressed), as for a model file.
_MAX_SCHEMA_BYTES = 64 * 2**20
#: Lookup radius (m) of ``placelab label``: a pose takes the nearest labelled cell this near.
DEFAULT_LOOKUP_RADIUS = 0.3


def file_sha256(path: str | PathLike[str]) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@dataclass(frozen=True)
class MapFile:
    """A file a fused model's map came from: its path as given and its SHA-256.

    Attributes
    ----------
    path : str
        The file's path as given.
    sha256 : str
        Hex SHA-256 of its bytes.
    """

    path: str
    sha256: str

    @classmethod
    def of(cls, path: str | PathLike[str]) -> MapFile:
        """The record of an existing file."""
        return cls(str(path), file_sha256(path))


@dataclass(frozen=True)
class MapLookupReport:
    """How the scans of one input were looked up in a fused model's map.

    Attributes
    ----------
    found : PoseLabels
        The per-scan lookup (``""`` where none).
    n_scans : int
        Scans of the input.
    n_no_pose : int
        Scans without a finite pose (no lookup).
    n_unknown : int
        Scans with a pose whose lookup found no class: no labelled cell within the radius (a
        wall, unexplored space) or two classes equally near.
    radius : float
        The lookup radius (m).
    """

    found: PoseLabels
    n_scans: int
    n_no_pose: int
    n_unknown: int
    radius: float

    def describe(self) -> str:
        """One line: how many scans the lookup found a class for, and why not the others."""
        hit = self.n_scans - self.n_no_pose - self.n_unknown
        return (
            f"map lookup: {hit} of {self.n_scans} scans on a labelled cell; unknown "
            f"{self.n_unknown} (no labelled cell within {self.radius:g} m: "
            f"{self.n_unknown - self.found.n_ties}, ties: {self.found.n_ties}), no pose "
            f"{self.n_no_pose}; the map member reads an unknown lookup as its own case"
        )


@dataclass(frozen=True)
class FusedModel:
    """A fitted fused model and the labelled map it looks poses up in.

    Attributes
    ----------
    classifier : LookupFusedClassifier
        The fitted :class:`LookupFusedClassifier`.
    label_map : LabelMap
        The segmentation's labelled map (the log's own built map's frame).
    radius : float, default=DEFAULT_LOOKUP_RADIUS
        Lookup radius (m).
    region_error : float, default=DEFAULT_REGION_ERROR
        The rate at which regions were relabelled for the training lookup.
    map_files : tuple[MapFile, ...], default=()
        The map and label files the map came from (for the record).
    """

    classifier: LookupFusedClassifier
    label_map: LabelMap
    radius: float = DEFAULT_LOOKUP_RADIUS
    region_error: float = DEFAULT_REGION_ERROR
    map_files: tuple[MapFile, ...] = ()

    @property
    def classes_(self) -> NDArray[np.str_]:
        """The classes, the column order of :meth:`predict_proba`."""
        return self.classifier.classes_

    def lookup(self, scans: ScanSet, *, source: str = "") -> MapLookupReport:
        """Look every scan of ``scans`` up in the map by its pose.

        Parameters
        ----------
        scans : ScanSet
            The scans, with poses in the map's frame.
        source : str, default=""
            What the scans are, for messages (default: the scans' own source).

        Returns
        -------
        MapLookupReport
            The lookup of every scan and its counts.

        Raises
        ------
        MappingError
            The scans have no poses, or a finite pose lies outside the map's grid (the log is
            not in the map's frame); the message names ``source``.
        """
        return _lookup(self.label_map, scans, self.radius, source=source)

    def feature_rows(
        self, scans: ScanSet, *, source: str = ""
    ) -> tuple[NDArray[np.float64], MapLookupReport]:
        """The rows ``(M, F + L)`` the fitted classifier (``classifier.classifier_``) takes
        for ``scans``: their features and the one-hot lookup at their poses (what
        ``classify`` hands to :func:`placelab.evaluation.classify_scans`), and the lookup.

        Parameters
        ----------
        scans : ScanSet
            The scans, with poses in the map's frame.
        source : str, default=""
            What the scans are, for messages.

        Returns
        -------
        rows : ndarray of float64
            ``(M, F + L)`` features and one-hot lookup of each scan.
        report : MapLookupReport
            The lookup.

        Raises
        ------
        MappingError
            As :meth:`lookup`.
        """
        rep = self.lookup(scans, source=source)
        return self.classifier.feature_matrix(scans, rep.found), rep

    def predict_proba(
        self, scans: ScanSet, *, smooth: bool = False, lag_m: float | None = None,
        source: str = "",
    ) -> NDArray[np.float64]:  # fmt: skip
        """Posteriors of ``scans`` with the lookup at their poses.

        Parameters
        ----------
        scans : ScanSet
            The scans, with poses in the map's frame.
        smooth : bool, default=False
            As :meth:`PlaceClassifier.predict_proba`.
        lag_m : float or None, default=None
            As :meth:`PlaceClassifier.predict_proba`.
        source : str, default=""
            What the scans are, for messages.

        Returns
        -------
        ndarray of float64, shape (M, K)
            Columns :attr:`classes_`.

        Raises
        ------
        MappingError
            As :meth:`lookup`.
        """
        rep = self.lookup(scans, source=source)
        return self.classifier.predict_proba(scans, rep.found, smooth=smooth, lag_m=lag_m)

    # ------------------------------------------------------------------ file
    def save(self, path: str | PathLike[str]) -> Path:
        """Write the model, its metadata and its labelled map to a skops file.

        Parameters
        ----------
        path : str or PathLike
            The file.

        Returns
        -------
        Path
            The file written.

        Raises
        ------
        MappingError
            The model is not fitted, its label map has codes outside its classes, or the
            file cannot be written.
        """
        clf = self.classifier
        inner = getattr(clf, "classifier_", None)
        if inner is None:
            raise MappingError("only a fitted fused model can be saved")
        lm = self.label_map
        codes = np.asarray(lm.codes)
        if codes.size and (codes.min() < -1 or codes.max() >= len(lm.class_names)):
            raise MappingError(f"label map codes outside -1..{len(lm.class_names) - 1}")
        payload = {
            "format": FUSED_FORMAT,
            "format_version": FUSED_FORMAT_VERSION,
            "model": inner.estimator_,
            "metadata": inner.metadata.to_dict(),
            "fused": {
                "lookup_classes": list(clf.lookup_classes),
                "radius": float(self.radius),
                "region_error": float(self.region_error),
                "weights": dict(clf.weights_.weights),
                "map_files": [{"path": f.path, "sha256": f.sha256} for f in self.map_files],
                "label_map": {
                    "class_names": list(lm.class_names),
                    "resolution": float(lm.resolution),
                    "origin": [float(v) for v in lm.origin],
                    "source": lm.source,
                },
            },
            "label_codes": codes.astype(np.int8),
        }
        out = Path(path)
        try:
            sio.dump(payload, out, compression=zipfile.ZIP_DEFLATED)
        except Exception as exc:
            raise MappingError(f"cannot save the fused model to {out}: {exc}") from exc
        return out

    @classmethod
    def load(cls, path: str | PathLike[str]) -> FusedModel:
        """Read a file written by :meth:`save` (types checked before anything is built).

        Parameters
        ----------
        path : str or PathLike
            The skops file.

        Returns
        -------
        FusedModel
            The model, fitted, with its labelled map.

        Raises
        ------
        MappingError
            A missing or unreadable file, types outside :data:`FUSED_TRUSTED_TYPES`, or a
            file that is not a fused model.
        """
        src = Path(path)
        payload = _load_payload(src)
        try:
            return _from_payload(payload, src)
        except MappingError:
            raise
        except (PlacelabError, KeyError, TypeError, ValueError) as exc:
            raise MappingError(f"{src}: bad fused model file: {exc}") from exc


def _lookup(label_map: LabelMap, scans: ScanSet, radius: float, *, source: str) -> MapLookupReport:
    where = source or scans.info.source or "the input"
    if scans.poses is None or not scans.has_poses:
        raise MappingError(
            f"{where}: the fused model looks each scan up in its map by the scan's pose, but "
            "the input has no poses; give a log with poses in the map's frame (a corrected "
            "log, or a bag with odometry or tf)"
        )
    xy = np.asarray(scans.poses[:, :2], dtype=np.float64)
    has = np.isfinite(xy).all(axis=1)
    _, _, inside = world_to_cells(xy, label_map.origin, label_map.resolution, label_map.shape)
    off = has & ~inside
    if off.any():
        h, w = label_map.shape
        x0, y0 = label_map.origin[0], label_map.origin[1]
        i = int(np.flatnonzero(off)[0])
        raise MappingError(
            f"{where}: {int(off.sum())} of {len(scans)} scan poses lie outside the fused "
            f"model's map (x {x0:.2f}..{x0 + w * label_map.resolution:.2f} m, y {y0:.2f}.."
            f"{y0 + h * label_map.resolution:.2f} m), the first scan {i} at ({xy[i, 0]:.2f}, "
            f"{xy[i, 1]:.2f}); expected poses in the frame of the map the model was trained "
            "with (the log's own mapbuild map)"
        )
    found = label_poses(label_map, xy, radius=radius)
    n_no_pose = int((~has).sum())
    n_unknown = int(((found.names == "") & has).sum())
    return MapLookupReport(found, len(scans), n_no_pose, n_unknown, float(radius))


def _load_payload(src: Path) -> dict[str, Any]:
    if not src.is_file():
        raise MappingError(f"model file not found: {src}")
    try:
        with zipfile.ZipFile(src) as zf:
            size = zf.getinfo("schema.json").file_size
    except (zipfile.BadZipFile, OSError, KeyError) as exc:
        raise MappingError(f"{src}: not a readable skops model file ({exc})") from exc
    if size > _MAX_SCHEMA_BYTES:
        raise MappingError(
            f"{src}: its schema.json has {size} bytes, more than the {_MAX_SCHEMA_BYTES} a "
            "placelab model can have; refusing to parse it"
        )
    try:
        untrusted = sio.get_untrusted_types(file=src)
    except Exception as exc:
        raise MappingError(f"{src}: not a readable skops model file ({exc})") from exc
    refused = sorted(set(untrusted) - set(FUSED_TRUSTED_TYPES))
    if refused:
        raise MappingError(
            f"{src}: refusing to load types outside placelab's trusted list: {', '.join(refused)}"
        )
    try:
        payload = sio.load(src, trusted=list(FUSED_TRUSTED_TYPES))
    except Exception as exc:
        raise MappingError(f"{src}: cannot load the model ({type(exc).__name__}: {exc})") from exc
    if not isinstance(payload, dict) or payload.get("format") != FUSED_FORMAT:
        raise MappingError(f"{src}: not a fused placelab model (no {FUSED_FORMAT!r} header)")
    if payload.get("format_version") != FUSED_FORMAT_VERSION:
        raise MappingError(
            f"{src}: fused model format version {payload.get('format_version')!r}, this "
            f"placelab reads version {FUSED_FORMAT_VERSION}"
        )
    return payload


def _from_payload(payload: Mapping[str, Any], src: Path) -> FusedModel:
    est, fused = payload["model"], payload["fused"]
    info = ModelInfo.from_dict(payload["metadata"], source=str(src))
    cols = [str(c) for c in np.asarray(getattr(est, "classes_", [])).tolist()]
    if sorted(cols) != list(info.class_names) or len(cols) < 2:
        raise MappingError(
            f"{src}: the model's classes {cols} differ from its metadata's class_names "
            f"{list(info.class_names)}"
        )
    lmd = fused["label_map"]
    names = tuple(str(c) for c in lmd["class_names"])
    codes = np.asarray(payload["label_codes"])
    if (
        codes.ndim != 2
        or not np.issubdtype(codes.dtype, np.integer)
        or (codes.size and (codes.min() < -1 or codes.max() >= len(names)))
    ):
        raise MappingError(
            f"{src}: label_codes of shape {codes.shape} ({codes.dtype}); expected a 2-D "
            f"integer grid of codes -1..{len(names) - 1}"
        )
    origin = tuple(float(v) for v in lmd["origin"])
    label_map = LabelMap(
        codes=codes.astype(np.int64), class_names=names, resolution=float(lmd["resolution"]),
        origin=(origin[0], origin[1], origin[2] if len(origin) > 2 else 0.0),
        source=str(lmd.get("source", "")),
    )  # fmt: skip
    # the fitted classifier as PlaceClassifier.load rebuilds one (an estimator that is not a
    # preset is kept as its unfitted copy)
    inner = PlaceClassifier(clone(est), feature_config=info.feature_config)
    inner._set_fitted(est, cols, info)
    inner._smoke_test(src)
    clf = LookupFusedClassifier(
        tuple(str(c) for c in fused["lookup_classes"]), random_state=info.random_state,
        params=dict(info.params), feature_config=info.feature_config,
    )  # fmt: skip
    clf._set_classifier(inner)
    return FusedModel(
        classifier=clf,
        label_map=label_map,
        radius=float(fused["radius"]),
        region_error=float(fused["region_error"]),
        map_files=tuple(MapFile(str(f["path"]), str(f["sha256"])) for f in fused["map_files"]),
    )


def is_fused_model(path: str | PathLike[str]) -> bool:
    """Whether ``path`` is a fused model file (read from its skops schema's header alone,
    nothing built); False for anything else, a plain model file included.

    Parameters
    ----------
    path : str or PathLike
        The file.

    Returns
    -------
    bool
        True for a fused model file.
    """
    try:
        with zipfile.ZipFile(path) as zf:
            if zf.getinfo("schema.json").file_size > _MAX_SCHEMA_BYTES:
                return False
            schema = json.loads(zf.read("schema.json"))
        fmt = schema["content"]["format"]["content"]
        return bool(json.loads(fmt) == FUSED_FORMAT)
    except (OSError, zipfile.BadZipFile, KeyError, TypeError, ValueError):
        return False


def train_fused(
    scans: ScanSet,
    label_map: LabelMap,
    *,
    region_error: float = DEFAULT_REGION_ERROR,
    radius: float = DEFAULT_LOOKUP_RADIUS,
    random_state: int = 0,
    feature_config: FeatureConfig | None = None,
    params: Mapping[str, Any] | None = None,
    validate: bool = False,
    inputs: Sequence[str] = (),
    map_files: Sequence[MapFile] = (),
) -> FusedModel:
    """Fit a fused model on labelled scans simulated in ``label_map`` (poses in its frame).

    The training lookup is ``label_map`` with whole regions relabelled at ``region_error``
    (seeded by ``random_state``, as the members' folds): on scans simulated in the map the
    plain lookup equals their labels and would earn all the weight.

    Parameters
    ----------
    scans : ScanSet
        Labelled scans simulated in ``label_map``, poses in its frame.
    label_map : LabelMap
        The segmentation's labelled map.
    region_error : float, default=DEFAULT_REGION_ERROR
        The rate at which whole regions are relabelled for the training lookup
        (:func:`~placelab.mapping.fused.flip_regions`).
    radius : float, default=DEFAULT_LOOKUP_RADIUS
        Lookup radius (m).
    random_state : int, default=0
        Seed of the relabelling and of the members and folds.
    feature_config : FeatureConfig or None, default=None
        How the scan features are computed (None: ``dbmm-learned``'s, as
        :class:`~placelab.mapping.fused.LookupFusedClassifier`).
    params : Mapping[str, Any] or None, default=None
        Parameters of the learned DBMM (``set_params``).
    validate : bool, default=False
        Also an out-of-fold score of the fit (:meth:`PlaceClassifier.fit`).
    inputs : sequence of str, default=()
        The files the scans came from (recorded in the metadata, named in messages).
    map_files : sequence of MapFile, default=()
        The map and label files the map came from (for the record).

    Returns
    -------
    FusedModel
        The fitted model with ``label_map``.

    Raises
    ------
    MappingError
        The scans have no poses or poses off the map.
    """
    source = ", ".join(str(p) for p in inputs) or "the training scans"
    _lookup(label_map, scans, radius, source=source)  # the poses lie on the map
    flipped = flip_regions(label_map, region_error, seed=random_state)
    assert scans.poses is not None  # checked by _lookup
    train_lookup = label_poses(flipped, scans.poses[:, :2], radius=radius)
    clf = LookupFusedClassifier(
        label_map.class_names, random_state=random_state, params=dict(params or {}),
        feature_config=feature_config,
    ).fit(scans, train_lookup, inputs=[str(p) for p in inputs], validate=validate)  # fmt: skip
    return FusedModel(
        classifier=clf, label_map=label_map, radius=float(radius),
        region_error=float(region_error), map_files=tuple(map_files),
    )  # fmt: skip
