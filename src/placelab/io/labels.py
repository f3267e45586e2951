"""Labels for any run: a CSV of (scan index or timestamp, label), or a labelled map at each pose.

CSV files (``,``, ``;`` or tab separated; ``#`` lines are comments):

* with a header: the label column is ``label``; the scan column is ``scan_index`` (0-based
  order of the scans as read) and/or ``timestamp`` (seconds, matched to the nearest scan within
  ``tolerance``). With both, the index is used and the timestamp must agree with the scan's.
  Other columns (e.g. ``x,y,theta``) are ignored. A header without these names (``idx,place``)
  is an error naming the columns found and the ones expected.
* without a header: two columns, ``index,label`` when the first column holds whole numbers,
  else ``timestamp,label``.

Labels are stripped and lower-cased. :data:`UNLABELED_NAMES` (``unknown``, ``unlabeled``, empty,
...) mark a scan as unlabeled. The file replaces every label of the scans: scans without a row
are unlabeled.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from enum import StrEnum
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from placelab.io._records import quote
from placelab.io.errors import InputError
from placelab.scan import ScanSet, fmt_number

#: Label strings that mean "no label" (compared after strip + lower-case).
UNLABELED_NAMES = frozenset({"", "unknown", "unlabeled", "unlabelled", "none", "un", "-", "?"})

#: The header names of a label CSV (no other spelling: a guessed column could mislabel).
_INDEX_COL = "scan_index"
#: The index column of RGB-D frames (what ``placelab rgbd features`` writes): the same meaning.
_FRAME_INDEX_COL = "frame_index"
_TIME_COL = "timestamp"
_LABEL_COL = "label"
_MAP_SUFFIXES = (".png", ".pgm", ".yaml", ".yml", ".bmp", ".tif", ".tiff")


class LabelLookup(Protocol):
    """What :func:`labels_from_map` needs of a labelled map (see ``placelab.io.maps``)."""

    def lookup(self, xy: np.ndarray) -> Any:
        """Class at each world point ``xy`` ``(K, 2)`` (m)."""
        ...


def _clean(label: str, mapping: Mapping[str, str | None] | None) -> str:
    s = label.strip().lower()
    if mapping is not None and s in mapping:
        s = (mapping[s] or "").strip().lower()
    return "" if s in UNLABELED_NAMES else s


def _nearest(times: np.ndarray, t: float) -> tuple[int, float]:
    """Index of the scan time nearest ``t`` and the distance (s); ``times`` need not be sorted."""
    d = np.abs(times - t)
    if not np.isfinite(d).any():
        return -1, math.inf
    k = int(np.nanargmin(d))
    return k, float(d[k])


@dataclass(frozen=True)
class LabelRows:
    """The rows of a label CSV, read and checked, not yet matched to scans.

    Attributes
    ----------
    source : str
        The CSV's path.
    lines : np.ndarray
        ``(R,)`` 1-based line of each row in the CSV.
    labels : tuple[str, ...]
        ``(R,)`` label of each row, cleaned (``""`` = unlabeled).
    index : np.ndarray or None
        ``(R,)`` record index of each row's scan, or None (no index column).
    times : np.ndarray or None
        ``(R,)`` timestamp of each row (s), or None (no timestamp column).
    """

    source: str
    lines: np.ndarray
    labels: tuple[str, ...]
    index: np.ndarray | None
    times: np.ndarray | None


def read_label_rows(
    path: str | Path, *, mapping: Mapping[str, str | None] | None = None
) -> LabelRows:
    """Read and check the rows of a label CSV (format in the module docstring).

    Parameters
    ----------
    path : str or Path
        The CSV.
    mapping : Mapping[str, str or None] or None, default=None
        Optional renaming of labels (after lower-casing), ``None`` = unlabeled.

    Returns
    -------
    LabelRows
        The rows, checked.

    Raises
    ------
    InputError
        Naming the line, for a row with too few columns, a non-numeric index or
        timestamp, or an empty file.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("no such label file", path=path)
    # utf-8-sig: a byte-order mark written by spreadsheet programs must not hide the header
    text = path.read_text(encoding="utf-8-sig", errors="replace")
    rows = [
        (k, row)
        for k, row in enumerate(_csv_rows(text), start=1)
        if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")
    ]
    if not rows:
        raise InputError(
            "empty label file; expected rows of (scan index or timestamp, label)", path=path
        )
    header = [c.strip().lower() for c in rows[0][1]]
    if "true_label" in header and any(c.startswith("p_") for c in header):
        # a predictions CSV: its "label" column is what a model predicted, and reading it as
        # ground truth would score the model against itself (100 %)
        raise InputError(
            "this is a predictions CSV (columns true_label and p_<class>, as placelab classify "
            "writes): its label column holds a model's predictions, not true labels; expected "
            "a label file (scan index or timestamp, label); to score predictions use "
            "placelab score PRED.csv --labels LABELS",
            path=path,
        )
    idx_col, time_col, label_col, body = _columns(rows, path)
    need = 1 + max(c for c in (idx_col, time_col, label_col) if c is not None)
    lines, labels, index, times = [], [], [], []
    for line, row in body:
        if need > len(row):
            raise InputError(
                f"{len(row)} columns; expected at least {need}", path=path, line=line
            )
        lines.append(line)
        labels.append(_clean(row[label_col], mapping))
        if idx_col is not None:
            cell = row[idx_col].strip()
            try:
                index.append(int(cell))
            except ValueError:
                raise InputError(
                    f"scan index {quote(cell)}; expected a whole number", path=path, line=line
                ) from None
        if time_col is not None:
            times.append(_float(row[time_col], "timestamp", path, line))
    return LabelRows(
        str(path),
        np.array(lines, dtype=np.int64),
        tuple(labels),
        None if idx_col is None else np.array(index, dtype=object),
        None if time_col is None else np.array(times, dtype=np.float64),
    )


def apply_label_csv(
    scans: ScanSet,
    path: str | Path,
    *,
    tolerance: float = 0.05,
    mapping: Mapping[str, str | None] | None = None,
) -> ScanSet:
    """A copy of ``scans`` labelled from the CSV at ``path`` (format in the module docstring).

    Parameters
    ----------
    scans : ScanSet
        The scans, in the order they were read.
    path : str or Path
        The CSV.
    tolerance : float
        Largest difference (s) between a row's timestamp and its scan's.
    mapping : Mapping[str, str or None] or None
        Optional renaming of labels (after lower-casing), ``None`` = unlabeled.

    Raises
    ------
    InputError
        Naming the line, for a row without a label, a non-numeric or out-of-range
        index, a timestamp no scan is near, two different labels for one scan, or an
        empty file.
    """
    rows = read_label_rows(path, mapping=mapping)
    return apply_label_rows(scans, rows, tolerance=tolerance)


def apply_label_rows(
    scans: ScanSet, rows: LabelRows, *, tolerance: float = 0.05, part: bool = False
) -> ScanSet:
    """A copy of ``scans`` labelled from label rows (:func:`read_label_rows`).

    Index rows name record indices of the input as written (``ScanSet.record_index``): rows
    of records a reader skipped are left out and counted in
    ``meta["label_rows_of_skipped_records"]``. With ``part`` the scans are one part of the
    input the rows label (a chunk of ``iter_carmen_chunks``): rows whose record or time is
    not in this part belong to another part and are left alone instead of being errors (an
    index past the input's ``n_records`` still is one).

    Parameters
    ----------
    scans : ScanSet
        The scans to label.
    rows : LabelRows
        The rows of a label CSV (:func:`read_label_rows`).
    tolerance : float, default=0.05
        Largest difference (s) between a row's timestamp and its scan's.
    part : bool, default=False
        The scans are one part (chunk) of the input the rows label.

    Returns
    -------
    ScanSet
        A labelled copy.

    Raises
    ------
    InputError
        Naming the line, for an out-of-range index, a timestamp no scan is near
        (not with ``part``), a timestamp that does not match its indexed scan, or two
        different labels for one scan.
    """
    path = rows.source
    m = len(scans)
    times = scans.timestamps
    out = np.full(m, "", dtype=object)
    seen = np.zeros(m, dtype=bool)
    # scan indices are record indices of the input as written: a skipped record keeps its
    # number, so the scans after it keep their own labels
    rec = scans.record_index
    rec_order = np.argsort(rec, kind="stable")
    rec_sorted = rec[rec_order]
    n_records = scans.n_records
    rows_of_skipped = 0
    # a log cut short by damage (read with skip_bad) lost its records after the damage: rows
    # past its end label those and are counted, not errors
    cut_short = bool(scans.meta.get("stream_damage"))
    rows_past_end = 0
    for r, (line, label) in enumerate(zip(rows.lines.tolist(), rows.labels, strict=True)):
        t = None if rows.times is None else float(rows.times[r])
        if rows.index is not None:
            k = int(rows.index[r])
            if cut_short and k >= n_records:
                rows_past_end += 0 if part else 1
                continue
            if not 0 <= k < n_records:
                raise InputError(
                    f"scan index {k} is out of range; the input has {n_records} scan records "
                    f"(0..{n_records - 1})",
                    path=path,
                    line=line,
                )
            lo, hi = np.searchsorted(rec_sorted, [k, k + 1])
            if lo == hi:  # the record was skipped (bad, or left out by --laser merge)
                rows_of_skipped += 0 if part else 1
                continue
            positions = rec_order[lo:hi]
            if t is not None:
                tk = times[positions[0]]
                if not abs(tk - t) <= tolerance:
                    raise InputError(
                        f"timestamp {fmt_number(t)} s of scan {k} does not match the scan's "
                        f"{fmt_number(tk)} s (tolerance {fmt_number(tolerance)} s); is this the "
                        "label file of this input?",
                        path=path,
                        line=line,
                    )
        else:
            assert t is not None
            k, dt = _nearest(times, t)
            if dt > tolerance:
                if part:
                    continue
                raise InputError(
                    f"no scan within {fmt_number(tolerance)} s of timestamp {fmt_number(t)} s "
                    f"(nearest is {fmt_number(dt, 3)} s away)",
                    path=path,
                    line=line,
                )
            positions = np.array([k])
        if seen[positions].any() and (out[positions] != label).any():
            raise InputError(
                f"scan {k} labelled {quote(label)} here but "
                f"{quote(out[positions][seen[positions]][0])} on an earlier line",
                path=path,
                line=line,
            )
        out[positions] = label
        seen[positions] = True
    labelled = scans.with_labels(out.astype(str), class_names=sorted({s for s in out if s}))
    labelled.info = replace(labelled.info, labels_source=str(path))
    labelled.meta["label_rows_of_skipped_records"] = rows_of_skipped
    if cut_short:
        labelled.meta["label_rows_past_damage"] = rows_past_end
    return labelled


def _csv_rows(text: str) -> list[list[str]]:
    lines = text.splitlines()
    sample = "\n".join(ln for ln in lines[:50] if not ln.lstrip().startswith("#"))
    try:
        dialect: Any = csv.Sniffer().sniff(sample, delimiters=",;\t")
    except csv.Error:
        dialect = csv.excel
    return list(csv.reader(lines, dialect))


def _float(cell: str, what: str, path: Path, line: int) -> float:
    try:
        v = float(cell)
    except ValueError:
        raise InputError(
            f"{what} {quote(cell.strip())}; expected a number", path=path, line=line
        ) from None
    if not math.isfinite(v):
        raise InputError(
            f"{what} {quote(cell.strip())}; expected a finite number", path=path, line=line
        )
    return v


def _columns(
    rows: list[tuple[int, list[str]]], path: Path
) -> tuple[int | None, int | None, int, list[tuple[int, list[str]]]]:
    """(index column, time column, label column, data rows) from the header or the shape.

    A header must name its columns as placelab does: a guessed meaning (``idx``, ``place``)
    could label every scan wrongly without a word, so a header it does not read is an error.
    """
    line0, first = rows[0]
    names = [c.strip().lower() for c in first]
    found = ", ".join(quote(c.strip(), 40) for c in first[:8]) + (" ..." if len(first) > 8 else "")
    expected = f"a column {_INDEX_COL} or {_TIME_COL}, and a column {_LABEL_COL}"
    if _LABEL_COL in names:
        idx_name = _INDEX_COL if _INDEX_COL in names else _FRAME_INDEX_COL
        idx_col = names.index(idx_name) if idx_name in names else None
        time_col = names.index(_TIME_COL) if _TIME_COL in names else None
        if idx_col is None and time_col is None:
            raise InputError(
                f"header with columns {found}: no scan column; expected {expected}",
                path=path,
                line=line0,
            )
        return idx_col, time_col, names.index(_LABEL_COL), rows[1:]
    if first and not _is_number(first[0]):  # a header, but not one that names the columns
        raise InputError(
            f"header with columns {found}: not recognised; expected {expected} "
            f"(e.g. '{_INDEX_COL},{_LABEL_COL}'), or no header and two columns (scan index or "
            "timestamp, label)",
            path=path,
            line=line0,
        )
    if len(first) != 2:
        raise InputError(
            f"no header and {len(first)} columns; expected a header naming the columns "
            f"(label and scan_index or timestamp) or two columns (index or timestamp, label)",
            path=path,
            line=line0,
        )
    whole = all(r[0].strip().lstrip("-").isdigit() for _, r in rows if r)
    return (0, None, 1, rows) if whole else (None, 0, 1, rows)


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def labels_from_map(
    scans: ScanSet,
    label_map: LabelLookup,
    *,
    mapping: Mapping[str, str | None] | None = None,
) -> ScanSet:
    """A copy of ``scans`` labelled by looking up each scan's pose ``(x, y)`` in ``label_map``.

    ``label_map.lookup(xy)`` takes ``(K, 2)`` world points (m) and returns one class per point:
    names (``""``/``None`` = none) or integer codes into ``label_map.class_names`` (-1 = none).
    Scans without a pose, or whose pose falls outside the labelled area, are unlabeled.

    Parameters
    ----------
    scans : ScanSet
        The scans to label (they need poses).
    label_map : LabelLookup
        Anything with ``lookup(xy)`` (and ``class_names`` for integer codes).
    mapping : Mapping[str, str or None] or None, default=None
        Optional renaming of labels (after lower-casing), ``None`` = unlabeled.

    Returns
    -------
    ScanSet
        A labelled copy.

    Raises
    ------
    InputError
        The scans have no poses.
    """
    if scans.poses is None or not scans.has_poses:
        raise InputError(
            "labels from a map need scan poses, but the input has none; give a label CSV "
            "(scan index or timestamp, label) instead",
            path=scans.info.source,
        )
    poses = scans.poses
    ok = np.isfinite(poses[:, :2]).all(axis=1)
    found = np.asarray(label_map.lookup(poses[ok, :2]))
    if found.size and np.issubdtype(found.dtype, np.integer):
        lut = np.array([*getattr(label_map, "class_names", ()), ""], dtype=np.str_)
        found = lut[found]
    names = np.full(len(scans), "", dtype=object)
    names[ok] = [_clean("" if v is None else str(v), mapping) for v in found.tolist()]
    labelled = scans.with_labels(names.astype(str), class_names=sorted({s for s in names if s}))
    labelled.info = replace(
        labelled.info, labels_source=str(getattr(label_map, "source", "label map"))
    )
    return labelled


def read_labelled_map(path: str | Path) -> Any:
    """A labelled map from its YAML description (or a label image with a same-named YAML).

    The YAML names the label image, its geometry and the pixel-value -> class mapping::

        image: labels.png            # label image, relative to the YAML
        values: {77: room, 115: corridor, 179: doorway}   # null = no label
        resolution: 0.05             # m per pixel, with origin: [x, y, 0] ...
        origin: [-10.0, -5.0, 0.0]
        map: map.yaml                # ... or the ROS occupancy map YAML it belongs to
        unknown: unlabeled           # pixel values not in `values`: error (default)/unlabeled

    Returns the ``placelab.io.maps.LabelMap``.

    Parameters
    ----------
    path : str or Path
        The YAML description, or a label image with a YAML of the same name beside it.
    """
    import yaml

    from placelab.io.maps import parse_label_values, read_label_map, read_occupancy_map

    path = Path(path)
    if path.suffix.lower() not in (".yaml", ".yml"):
        side = [p for p in (path.with_suffix(".yaml"), path.with_suffix(".yml")) if p.is_file()]
        if not side:
            raise InputError(
                "a label image needs a YAML beside it (same name, .yaml) giving its "
                "resolution/origin (or map) and its pixel values -> classes",
                path=path,
            )
        path = side[0]
    if not path.is_file():
        raise InputError("no such labelled-map YAML", path=path)
    try:
        doc = yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot parse the labelled-map YAML ({exc})", path=path) from None
    if not isinstance(doc, dict) or "image" not in doc or "values" not in doc:
        raise InputError(
            "labelled-map YAML needs 'image' (the label image) and 'values' (pixel value -> "
            "class), plus 'resolution'/'origin' or 'map'",
            path=path,
        )
    if not isinstance(doc["values"], dict):
        raise InputError("'values' must map pixel values to class names", path=path)
    values = parse_label_values(doc["values"], source=f"{path}: values")
    like = read_occupancy_map(path.parent / str(doc["map"])) if doc.get("map") else None
    origin = doc.get("origin")
    try:
        origin_t = None if origin is None else tuple(float(v) for v in origin)[:3]
        resolution = None if doc.get("resolution") is None else float(doc["resolution"])
    except (TypeError, ValueError):
        raise InputError(
            f"resolution {doc.get('resolution')!r} / origin {origin!r}: expected numbers",
            path=path,
        ) from None
    return read_label_map(
        path.parent / str(doc["image"]),
        values,
        like=like,
        resolution=resolution,
        origin=origin_t,  # type: ignore[arg-type]
        unknown="unlabeled" if doc.get("unknown") == "unlabeled" else "error",
    )


def labels_from_polygons(
    scans: ScanSet,
    path: str | Path,
    *,
    mapping: Mapping[str, str | None] | None = None,
) -> ScanSet:
    """A copy of ``scans`` labelled by the polygon each scan's ``(x, y)`` lies in.

    ``path``: labelled polygons read by ``placelab.io.maps.read_label_polygons`` — a
    ``{"regions": [{"label", "polygon"}]}`` JSON/YAML, or a COLD ground-truth ``labels.json``
    (room polygons ``<floor>-<CODE>-<n>``, in the COLD map frame). Where polygons overlap the
    smallest wins (doorways drawn over rooms). COLD codes are mapped with
    ``placelab.io.cold.COLD_COARSE`` when every label is a COLD code, unless ``mapping`` is
    given; other labels are used as they are (lower-cased). Scans without a pose or outside
    every polygon are unlabeled.
    """
    import shapely

    from placelab.io.cold import COLD_COARSE
    from placelab.io.maps import read_label_polygons

    path = Path(path)
    if scans.poses is None or not scans.has_poses:
        raise InputError("labels from polygons need scan poses, but the input has none",
                         path=path)  # fmt: skip
    regions = read_label_polygons(path)
    if mapping is None and all(lab.upper() in COLD_COARSE for lab, _ in regions):
        mapping = {k.lower(): v for k, v in COLD_COARSE.items()}
    polys = [shapely.Polygon(v) for _, v in regions]
    polys = [p if p.is_valid else p.buffer(0) for p in polys]
    order = np.argsort([p.area for p in polys], kind="stable")[::-1]  # small ones last: win
    xy = scans.poses[:, :2]
    ok = np.isfinite(xy).all(axis=1)
    names = np.full(len(scans), "", dtype=object)
    for k in order:
        inside = np.zeros(len(scans), dtype=bool)
        inside[ok] = shapely.contains_xy(polys[k], xy[ok, 0], xy[ok, 1])
        names[inside] = _clean(regions[k][0], mapping)
    labelled = scans.with_labels(names.astype(str), class_names=sorted({s for s in names if s}))
    labelled.info = replace(labelled.info, labels_source=str(path))
    return labelled


class LabelFileKind(StrEnum):
    """What a label file is (see :func:`label_file_kind`)."""

    CSV = "csv"  # scan_index or timestamp, label
    POLYGONS = "polygons"  # labelled polygons (.json, or .yaml with 'regions')
    LABELLED_MAP = "labelled-map"  # a labelled-map YAML, or a label image with its YAML


def label_file_kind(path: str | Path) -> LabelFileKind:
    """Decide once what the label file ``path`` is: by suffix, and by content for ``.yaml``
    (a mapping with ``regions`` is polygons, anything else a labelled-map description).

    Parameters
    ----------
    path : str or Path
        The label file.

    Returns
    -------
    LabelFileKind
        Polygons, a labelled map or a CSV.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".json":
        return LabelFileKind.POLYGONS
    if suffix in (".yaml", ".yml") and path.is_file():
        import yaml

        try:
            doc = yaml.safe_load(path.read_text())
        except (yaml.YAMLError, UnicodeDecodeError) as exc:
            raise InputError(f"cannot parse the label YAML ({exc})", path=path) from None
        if isinstance(doc, dict) and "regions" in doc:
            return LabelFileKind.POLYGONS
    if suffix in _MAP_SUFFIXES:
        return LabelFileKind.LABELLED_MAP
    return LabelFileKind.CSV


def read_labels_for(scans: ScanSet, path: str | Path, **options: Any) -> ScanSet:
    """Label ``scans`` from ``path``: labelled polygons, a labelled map (YAML / label image)
    or a CSV, as :func:`label_file_kind` decides.

    Parameters
    ----------
    scans : ScanSet
        The scans to label.
    path : str or Path
        Labelled polygons (JSON/YAML), a labelled map (YAML / label image) or a CSV.
    **options
        Passed to the labeller of that kind (``mapping``, ``tolerance``, ...).

    Returns
    -------
    ScanSet
        A labelled copy.
    """
    path = Path(path)
    kind = label_file_kind(path)
    if kind is LabelFileKind.POLYGONS:
        return labels_from_polygons(scans, path, **options)
    if kind is LabelFileKind.LABELLED_MAP:
        return labels_from_map(scans, read_labelled_map(path), **options)
    return apply_label_csv(scans, path, **options)


def write_label_csv(scans: ScanSet, path: str | Path) -> Path:
    """Write ``scan_index,timestamp,x,y,theta,label`` rows, one per scan (the layout
    :func:`read_label_rows` reads): ``scan_index`` is the scan's record index in its input,
    ``x y theta`` its pose (empty without one), ``label`` its class or ``unknown``.

    Written atomically (a reader never sees half a file). Returns ``path``.

    Parameters
    ----------
    scans : ScanSet
        The scans (their labels, poses and record indices).
    path : str or Path
        The CSV to write.

    Returns
    -------
    Path
        ``path``.
    """
    from placelab.io.output import atomic_write

    path = Path(path)
    names = scans.label_names
    poses = scans.poses if scans.has_poses else None
    lines = ["scan_index,timestamp,x,y,theta,label"]
    for k in range(len(scans)):
        pose = ("", "", "") if poses is None else tuple(f"{v:.6f}" for v in poses[k])
        label = str(names[k]) or "unknown"
        lines.append(
            f"{int(scans.record_index[k])},{scans.timestamps[k]:.6f},{','.join(pose)},{label}"
        )
    with atomic_write(path, newline="") as fh:
        fh.write("\n".join(lines) + "\n")
    return path
