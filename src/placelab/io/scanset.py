"""The placelab scan-set file (``.npz``): labelled scans with their layout, exactly round-tripped.

Format (version 1), a NumPy ``.npz`` archive (zip, compressed) read with ``allow_pickle=False``:

=============  ===============  ===========================================================
member         dtype / shape    meaning
=============  ===============  ===========================================================
``meta``       0-d unicode      JSON object: ``format`` = ``"placelab-scanset"``,
                                ``version`` = 1, ``layout`` {angle_min, angle_increment,
                                n_beams} (rad), ``range_min``, ``range_max`` (m),
                                ``class_names`` (list of str), ``has_poses`` (bool),
                                ``meta`` (free-form object)
``ranges``     float64 (M, N)   ranges in metres; NaN/inf kept as they are
``timestamps`` float64 (M,)     seconds, NaN where unknown
``poses``      float64 (M, 3)   x, y (m), theta (rad); NaN rows where unknown (all NaN when
                                ``has_poses`` is false)
``labels``     int64 (M,)       codes into ``class_names``; -1 = unlabeled
``runs``       unicode (M,)     run id of every scan
=============  ===============  ===========================================================
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from placelab.io.errors import InputError
from placelab.scan import BeamLayout, ScanError, ScanSet

SCANSET_FORMAT_VERSION = 1
_FORMAT = "placelab-scanset"
_MEMBERS = ("meta", "ranges", "timestamps", "poses", "labels", "runs")


def write_scanset(scans: ScanSet, path: str | Path) -> Path:
    """Write ``scans`` to ``path`` (the ``.npz`` suffix is added when missing); returns the path."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    path.parent.mkdir(parents=True, exist_ok=True)
    header = {
        "format": _FORMAT,
        "version": SCANSET_FORMAT_VERSION,
        "layout": scans.layout.to_dict(),
        "range_min": scans.range_min,
        "range_max": scans.range_max,
        "class_names": list(scans.class_names),
        "has_poses": scans.poses is not None,
        "meta": scans.meta,
    }
    poses = scans.poses if scans.poses is not None else np.full((len(scans), 3), np.nan)
    with path.open("wb") as fh:
        np.savez_compressed(
            fh,
            meta=np.array(json.dumps(header, default=_json_default)),
            ranges=np.ascontiguousarray(scans.ranges),
            timestamps=np.ascontiguousarray(scans.timestamps),
            poses=np.ascontiguousarray(poses),
            labels=np.ascontiguousarray(scans.labels),
            runs=np.ascontiguousarray(scans.runs),
        )
    return path


def read_scanset(path: str | Path) -> ScanSet:
    """Read a scan-set file written by :func:`write_scanset`."""
    path = Path(path)
    if not path.is_file():
        raise InputError("no such file (expected a placelab scan-set .npz)", path=path)
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in _MEMBERS if k not in z.files]
            if missing:
                raise InputError(
                    f"not a placelab scan-set: missing members {missing} (has {z.files})", path=path
                )
            arrays = {k: z[k] for k in _MEMBERS}
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise InputError(f"not a readable .npz archive ({exc})", path=path) from None
    except ValueError as exc:  # object arrays need pickle: refuse, never unpickle
        raise InputError(f"refusing to load: {exc}", path=path) from None
    try:
        header = json.loads(str(arrays["meta"]))
    except json.JSONDecodeError as exc:
        raise InputError(f"member 'meta' is not valid JSON ({exc})", path=path) from None
    if not isinstance(header, dict) or header.get("format") != _FORMAT:
        raise InputError(f"not a placelab scan-set (format={header.get('format')!r})", path=path)
    if header.get("version") != SCANSET_FORMAT_VERSION:
        raise InputError(
            f"scan-set format version {header.get('version')!r}; this placelab reads version "
            f"{SCANSET_FORMAT_VERSION}",
            path=path,
        )
    try:
        return ScanSet(
            arrays["ranges"],
            BeamLayout.from_dict(header["layout"]),
            range_min=header["range_min"],
            range_max=header["range_max"],
            timestamps=arrays["timestamps"],
            poses=arrays["poses"] if header.get("has_poses") else None,
            labels=arrays["labels"],
            class_names=header["class_names"],
            runs=arrays["runs"],
            meta=header.get("meta") or {},
            allow_empty=True,
        )
    except (ScanError, KeyError) as exc:
        raise InputError(f"invalid scan-set content: {exc}", path=path) from None


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"meta value of type {type(obj).__name__} is not JSON-serialisable")
