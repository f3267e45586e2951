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
``record_index`` int64 (M,)     optional: index of each scan's record in the input it was
                                read from (``ScanSet.record_index``); with the header's
                                ``n_records``. Files without it: ``0..M-1``.
=============  ===============  ===========================================================

Files are written atomically (a temporary file beside the target, then renamed), so a killed
run leaves the earlier file or none, never a partial one.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from placelab.io._records import quote
from placelab.io.errors import InputError
from placelab.io.output import atomic_write
from placelab.scan import BeamLayout, ScanError, ScanSet

SCANSET_FORMAT_VERSION = 1
_FORMAT = "placelab-scanset"
_MEMBERS = ("meta", "ranges", "timestamps", "poses", "labels", "runs")


def write_scanset(scans: ScanSet, path: str | Path) -> Path:
    """Write ``scans`` to ``path`` (the ``.npz`` suffix is added when missing); returns the path.

    Parameters
    ----------
    scans : ScanSet
        The scans (``meta`` must be JSON-shaped).
    path : str or Path
        The file (``.npz`` is added when missing).

    Returns
    -------
    Path
        The file written.
    """
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    header = {
        "format": _FORMAT,
        "version": SCANSET_FORMAT_VERSION,
        "layout": scans.layout.to_dict(),
        "range_min": scans.range_min,
        "range_max": scans.range_max,
        "class_names": list(scans.class_names),
        "has_poses": scans.poses is not None,
        "n_records": scans.n_records,
        "meta": scans.meta,
    }
    poses = scans.poses if scans.poses is not None else np.full((len(scans), 3), np.nan)
    with atomic_write(path, "wb") as fh:
        np.savez_compressed(
            fh,
            meta=np.array(json.dumps(header, default=_json_default)),
            ranges=np.ascontiguousarray(scans.ranges),
            timestamps=np.ascontiguousarray(scans.timestamps),
            poses=np.ascontiguousarray(poses),
            labels=np.ascontiguousarray(scans.labels),
            runs=np.ascontiguousarray(scans.runs),
            record_index=np.ascontiguousarray(scans.record_index),
        )
    return path


def read_scanset(path: str | Path) -> ScanSet:
    """Read a scan-set file written by :func:`write_scanset`.

    Parameters
    ----------
    path : str or Path
        The ``.npz`` file.

    Returns
    -------
    ScanSet
        The scans as written, ``meta`` included.

    Raises
    ------
    InputError
        Naming the file, for a missing file, a file that is not a ``.npz``
        archive or not a placelab scan set, a member holding Python objects (never
        unpickled), and any content that does not fit the format (wrong types, shapes,
        values).
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("no such file (expected a placelab scan-set .npz)", path=path)
    if not zipfile.is_zipfile(path):
        raise InputError(
            "not a placelab scan set: not a .npz (zip) archive; expected a file written by "
            "write_scanset / placelab features --save-scans",
            path=path,
        )
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in _MEMBERS if k not in z.files]
            if missing:
                raise InputError(
                    f"not a placelab scan set: missing members {missing} "
                    f"(has {quote(z.files)})",
                    path=path,
                )
            arrays = {}
            for k in (*_MEMBERS, "record_index"):
                if k not in z.files:
                    continue
                try:
                    arrays[k] = z[k]
                except ValueError:  # object arrays need pickle: refuse, never unpickle
                    raise InputError(
                        f"member {k!r} holds Python objects; a placelab scan set holds only "
                        "numbers and strings (such members are never unpickled)",
                        path=path,
                    ) from None
    except InputError:
        raise
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
        raise InputError(f"not a readable .npz archive ({quote(exc)})", path=path) from None
    try:
        header = json.loads(str(arrays["meta"]))
    except (json.JSONDecodeError, RecursionError) as exc:
        raise InputError(f"member 'meta' is not valid JSON ({quote(exc)})", path=path) from None
    if not isinstance(header, dict) or header.get("format") != _FORMAT:
        fmt = header.get("format") if isinstance(header, dict) else None
        raise InputError(
            f"not a placelab scan set (format={quote(fmt)}; expected {_FORMAT!r})", path=path
        )
    if header.get("version") != SCANSET_FORMAT_VERSION:
        raise InputError(
            f"scan-set format version {quote(header.get('version'))}; this placelab reads "
            f"version {SCANSET_FORMAT_VERSION}",
            path=path,
        )
    # dtype kinds each member may have: numbers, whole numbers, strings
    for name, kinds, what in (
        ("ranges", "fiu", "numbers"),
        ("timestamps", "fiu", "numbers"),
        ("poses", "fiu", "numbers"),
        ("labels", "iu", "whole numbers"),
        ("record_index", "iu", "whole numbers"),
        ("runs", "U", "strings"),
    ):
        if name in arrays and arrays[name].dtype.kind not in kinds:
            raise InputError(
                f"member {name!r} has dtype {arrays[name].dtype}; expected {what}", path=path
            )
    class_names = header.get("class_names")
    if not isinstance(class_names, list) or not all(isinstance(c, str) for c in class_names):
        raise InputError(
            f"class_names {quote(class_names)}; expected a list of strings", path=path
        )
    meta = header.get("meta") or {}
    if not isinstance(meta, dict):
        raise InputError(f"meta {quote(meta)}; expected a JSON object", path=path)
    for key in ("range_min", "range_max"):
        v = header.get(key)
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise InputError(f"{key} {quote(v)}; expected a number (m)", path=path)
    n_records = header.get("n_records")
    if n_records is not None and (isinstance(n_records, bool) or not isinstance(n_records, int)):
        raise InputError(f"n_records {quote(n_records)}; expected a whole number", path=path)
    try:
        return ScanSet(
            arrays["ranges"],
            BeamLayout.from_dict(header.get("layout")),  # type: ignore[arg-type]
            range_min=header["range_min"],
            range_max=header["range_max"],
            timestamps=arrays["timestamps"],
            poses=arrays["poses"] if header.get("has_poses") else None,
            labels=arrays["labels"],
            class_names=class_names,
            runs=arrays["runs"],
            meta=meta,
            record_index=arrays.get("record_index"),
            n_records=n_records,
            allow_empty=True,
        )
    except (ScanError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"invalid scan-set content: {quote(exc, 200)}", path=path) from None


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"meta value of type {type(obj).__name__} is not JSON-serialisable")
