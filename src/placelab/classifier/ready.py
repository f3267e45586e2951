"""Ready models: trained classifiers shipped with placelab for the common laser families, so
that ``placelab classify LOG`` works before any training.

Each ready model is a ``placelab train`` model file (``<name>.skops``, read with skops' trusted
types like every model file, never unpickled) built by ``benchmarks/build_ready_models.py``
from the simulator's default suite in the family's beam layout with the project's default
training settings; its metadata holds, under ``"ready_model"``, the family, the simulator
preset, the seed, the versions of placelab and its libraries and the training report.
``index.json`` beside the files lists them (name, layout, classes, out-of-fold F-bar, size,
SHA-256), so that choosing one reads no model.

A log of another layout is resampled to the chosen model's layout
(:func:`placelab.scan.resample_ranges`). :func:`choose_ready_model` takes the model whose beams
the input covers best (the largest share of the model's beams inside the input's field of
view), then the one whose field of view is widest, then the nearest angular step: a 270 deg
scan goes to the 270 deg model, a 240 deg one to the front 180 deg model (cropped: every beam
of the model is seen) rather than to the 270 deg one with 30 deg of no-return beams.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from placelab.classifier.core import PlaceClassifier
from placelab.classifier.errors import ClassifierError
from placelab.scan import BeamLayout, layout_overlap

#: Key of the ready-model record in a model file's metadata (and of the index's entries).
READY_KEY = "ready_model"
#: Name of the index file beside the ready models.
INDEX_NAME = "index.json"


@dataclass(frozen=True)
class ReadySpec:
    """One family of lasers served by one ready model.

    Attributes
    ----------
    name : str
        The model's name (its file is ``<name>.skops``).
    sensor : str
        The ``placelab simulate --sensor`` preset it is trained with (noise, range).
    layout : BeamLayout
        The beam layout it is trained in (``simulate --angle-min --increment --beams`` over
        the preset's): 1 deg steps for every family, the step whose models classified best
        in benchmarks/bench_resample.py (finer steps lost 3-7 points).
    covers : str
        The real sensors it serves (natively or resampled), for ``placelab models``.
    """

    name: str
    sensor: str
    layout: BeamLayout
    covers: str

    def simulate_options(self) -> list[str]:
        """``placelab simulate`` options of the family's sensor and layout."""
        lay = self.layout
        return [
            "--sensor", self.sensor,
            "--angle-min", f"{math.degrees(lay.angle_min):g}",
            "--increment", f"{math.degrees(lay.angle_increment):g}",
            "--beams", str(lay.n_beams),
        ]  # fmt: skip


#: The ready-model families (docs/sensors.md: why these; benchmarks/bench_resample.py: what
#: resampling to them costs).
READY_SPECS: dict[str, ReadySpec] = {
    s.name: s
    for s in (
        ReadySpec(
            "front-180",
            "intel",
            BeamLayout.from_degrees(-90.0, 1.0, 180),
            "front 180 deg scanners (SICK LMS 1 and 0.5 deg, the Intel and Freiburg logs) "
            "and, cropped to their front 180 deg, 240 deg scanners (Hokuyo URG-04LX)",
        ),
        ReadySpec(
            "wide-270",
            "utm-30lx",
            BeamLayout.from_degrees(-135.0, 1.0, 271),
            "270 deg scanners (Hokuyo UTM-30LX, UST-10/20LX, resampled from 0.25 deg)",
        ),
        ReadySpec(
            "full-360",
            "default",
            BeamLayout.from_degrees(-180.0, 1.0, 360),
            "360 deg scanners (RPLIDAR, two SICKs merged with --laser merge)",
        ),
    )
}


@dataclass(frozen=True)
class ReadyModel:
    """A ready model on disk, as its index entry describes it.

    Attributes
    ----------
    name : str
        Family name (:data:`READY_SPECS`).
    path : Path
        The model file.
    sensor : str
        Simulator preset it was trained in.
    layout : BeamLayout
        Its beam layout.
    range_max : float
        Largest range of its training scans (m).
    classes : tuple of str
        Its classes (sorted).
    oof_fbar : float or None
        Out-of-fold F-bar (percent) of the training report, None if not computed.
    size : int
        File size (bytes).
    sha256 : str
        Hex digest of the file.
    record : Mapping[str, Any]
        The whole ready-model record (seed, versions, training report, build time).
    """

    name: str
    path: Path
    sensor: str
    layout: BeamLayout
    range_max: float
    classes: tuple[str, ...]
    oof_fbar: float | None
    size: int
    sha256: str
    record: Mapping[str, Any]

    @property
    def covers(self) -> str:
        spec = READY_SPECS.get(self.name)
        return spec.covers if spec is not None else ""


def ready_model_dir() -> Path:
    """Folder of the ready models shipped in the package."""
    return Path(str(resources.files("placelab"))) / "ready_models"


def index_entry(path: Path, record: Mapping[str, Any], metadata: Mapping[str, Any]) -> dict:
    """The index entry of one built model file (what :func:`ready_models` reads back).

    Parameters
    ----------
    path : Path
        The built model file.
    record : Mapping[str, Any]
        Its ready-model record (name, sensor, seed, versions, training report, ...).
    metadata : Mapping[str, Any]
        The model file's metadata (layout, range limits, class names, validation).

    Returns
    -------
    dict
        The JSON-like entry of ``index.json``.
    """
    validation = metadata.get("validation") or {}
    fbar = validation.get("f_bar") if isinstance(validation, Mapping) else None
    return {
        "name": record["name"],
        "file": path.name,
        "sensor": record["sensor"],
        "layout": metadata["layout"],
        "range_max": metadata["range_max"],
        "classes": list(metadata["class_names"]),
        "oof_fbar": fbar,
        "size": path.stat().st_size,
        "sha256": file_sha256(path),
        READY_KEY: dict(record),
    }


def file_sha256(path: Path) -> str:
    """Hex SHA-256 of a file.

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    str
        Its hex digest.
    """
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def ready_models(folder: Path | None = None) -> list[ReadyModel]:
    """The ready models listed in ``folder``'s index, in index order.

    Parameters
    ----------
    folder : Path or None, default=None
        The folder holding ``index.json`` and the model files (None: the package's).

    Returns
    -------
    list of ReadyModel
        An absent index means no ready models (empty list).

    Raises
    ------
    ClassifierError
        For an index that is unreadable or names a missing file.
    """
    root = ready_model_dir() if folder is None else Path(folder)
    index = root / INDEX_NAME
    if not index.is_file():
        return []
    try:
        entries = json.loads(index.read_text(encoding="utf-8"))["models"]
        out = []
        for e in entries:
            path = root / str(e["file"])
            if not path.is_file():
                raise ClassifierError(f"{index}: lists {path.name}, which is not in {root}")
            fbar = e.get("oof_fbar")
            out.append(
                ReadyModel(
                    name=str(e["name"]),
                    path=path,
                    sensor=str(e["sensor"]),
                    layout=BeamLayout.from_dict(e["layout"]),
                    range_max=float(e["range_max"]),
                    classes=tuple(str(c) for c in e["classes"]),
                    oof_fbar=None if fbar is None else float(fbar),
                    size=int(e["size"]),
                    sha256=str(e["sha256"]),
                    record=dict(e.get(READY_KEY) or {}),
                )
            )
    except ClassifierError:
        raise
    except (ValueError, KeyError, TypeError) as exc:  # JSON, a missing key, a bad layout
        raise ClassifierError(
            f"{index}: bad ready-model index ({type(exc).__name__}: {exc})"
        ) from exc
    return out


def _rank(model: ReadyModel, layout: BeamLayout) -> tuple[float, float, float]:
    seen = layout_overlap(layout, model.layout)  # share of the model's beams the input sees
    step = abs(math.log(model.layout.angle_increment / layout.angle_increment))
    return (-round(seen, 3), -model.layout.fov, step)


def choose_ready_model(
    layout: BeamLayout, models: Sequence[ReadyModel] | None = None
) -> tuple[ReadyModel, str]:
    """The ready model for scans of ``layout``, and one sentence saying which and why.

    A model of the same layout wins; otherwise the ranking of the module doc (coverage of the
    model's beams, then the widest field of view, then the nearest step).

    Parameters
    ----------
    layout : BeamLayout
        The beam layout of the scans to classify.
    models : sequence of ReadyModel or None, default=None
        The candidates (None: :func:`ready_models` of the package).

    Returns
    -------
    model : ReadyModel
        The chosen model.
    note : str
        One sentence saying which and why.

    Raises
    ------
    ClassifierError
        When no ready model is installed.
    """
    pool = list(ready_models() if models is None else models)
    if not pool:
        raise ClassifierError(
            "no ready models are installed (placelab/ready_models/index.json is missing); "
            "build them with benchmarks/build_ready_models.py or give --model"
        )
    for m in pool:
        if m.layout.matches(layout):
            return m, (
                f"no --model given: using the ready model {m.name} ({m.layout.describe()}, the "
                f"input's layout; classes {', '.join(m.classes)})"
            )
    best = min(pool, key=lambda m: _rank(m, layout))
    seen = layout_overlap(layout, best.layout)
    return best, (
        f"no --model given: using the ready model {best.name} ({best.layout.describe()}; "
        f"classes {', '.join(best.classes)}); the input ({layout.describe()}) is resampled to "
        f"its layout, {100 * seen:.0f} % of its beams inside the input's view"
        + ("" if seen >= 0.999 else ", the others read as no-return")
    )


def load_ready_model(model: ReadyModel) -> PlaceClassifier:
    """Load a ready model, after checking its file against the index's SHA-256.

    Parameters
    ----------
    model : ReadyModel
        The index entry of the model.

    Returns
    -------
    PlaceClassifier
        The loaded classifier.

    Raises
    ------
    ClassifierError
        When the file's SHA-256 differs from the index's.
    """
    digest = file_sha256(model.path)
    if digest != model.sha256:
        raise ClassifierError(
            f"{model.path}: SHA-256 {digest[:12]}... differs from the index's "
            f"{model.sha256[:12]}...; the file was changed after the build (rebuild it with "
            f"benchmarks/build_ready_models.py)"
        )
    return PlaceClassifier.load(model.path)


def ready_model_for(
    layout: BeamLayout, models: Sequence[ReadyModel] | None = None
) -> tuple[PlaceClassifier, str]:
    """The ready classifier for scans of ``layout`` and a note saying which (for stderr).

    Scans of another layout must be resampled to ``classifier.layout`` first
    (``scans.resample(clf.layout)``, or :func:`placelab.scan.resample_ranges` for the raw
    ranges of one scan in an online node).

    Parameters
    ----------
    layout : BeamLayout
        The beam layout of the scans to classify.
    models : sequence of ReadyModel or None, default=None
        The candidates (None: :func:`ready_models` of the package).

    Returns
    -------
    classifier : PlaceClassifier
        The loaded ready classifier.
    note : str
        Which model was chosen and why.

    Raises
    ------
    ClassifierError
        When no ready model is installed.
    """
    chosen, note = choose_ready_model(layout, models)
    return load_ready_model(chosen), note
