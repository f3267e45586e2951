"""COLD sequences: a sequence's ROS bag plus its place-label file -> a labelled ScanSet.

A COLD input is either a folder holding one bag (``.bag``, ``.db3``, ``.mcap`` or a ROS 2 bag
folder) and one place-label file, or a bag given with ``label_file=``. The bag is read by
:func:`placelab.io.rosbag.read_rosbag`; each scan gets the label whose timestamp is nearest to
the scan's time, when within ``tolerance`` seconds (else it is unlabeled).

Place-label files (one label per line, ``#`` lines are comments), told apart line by line:

* GraphSPN ``nodes.dat``: ``id placeholder x y c4 c5 anchor_x anchor_y CODE timestamp ...``
  (10 or more fields; the code is field 9, the Unix time field 10);
* COLD ``places.lst``: ``<file name with t<unix time>> CODE``, e.g.
  ``t1152886490.955028_x-0.40_y-0.56_a0.00.jpeg CR``;
* two columns ``timestamp CODE`` (space, tab or comma separated).

A code may also be a room id ``<floor>-<CODE>-<n>`` (as in ``rooms.dat``/``labels.json``).
Codes become class names through :data:`COLD_COARSE` (``classes="coarse"``, default: the
corridor/room/doorway classes of the simulated suites) or :data:`COLD_PLACES`
(``classes="fine"``: one class per COLD category). ``UN`` (unknown) and ``OC`` (occluded)
are unlabeled. An unknown code is a bad line.
"""

from __future__ import annotations

import re
from collections import Counter
from pathlib import Path
from typing import Any, Literal

import numpy as np

from placelab.io._records import BadRecord, SkipLog, open_text_lines
from placelab.io.errors import InputError
from placelab.io.rosbag import read_rosbag
from placelab.scan import ScanSet

#: COLD place codes -> fine class names (``classes="fine"``); None = unlabeled.
COLD_PLACES: dict[str, str | None] = {
    "CR": "corridor",
    "DW": "doorway",
    "1PO": "one_person_office",
    "2PO": "two_person_office",
    "MPO": "multi_person_office",
    "PRO": "professor_office",
    "LO": "large_office",
    "TR": "terminal_room",
    "RL": "robot_lab",
    "LAB": "lab",
    "CF": "conference_room",
    "MR": "meeting_room",
    "LMR": "large_meeting_room",
    "LR": "living_room",
    "PT": "printer_area",
    "PA": "printer_area",
    "KT": "kitchen",
    "BA": "bathroom",
    "ST": "stairs",
    "AT": "anteroom",
    "EV": "elevator",
    "WS": "workshop",
    "UN": None,
    "OC": None,
}

#: COLD place codes -> the classes of the simulated suites (``classes="coarse"``). Stairs,
#: anterooms and elevator areas join the corridor (as in GraphSPN's ``full.yaml``); every
#: office, lab, kitchen, bathroom, meeting room and printer area is a room.
COLD_COARSE: dict[str, str | None] = {
    code: (
        None
        if name is None
        else "corridor"
        if code in ("CR", "ST", "AT", "EV")
        else "doorway"
        if code == "DW"
        else "room"
    )
    for code, name in COLD_PLACES.items()
}

_LABEL_NAMES = ("nodes.dat", "places.lst", "labels.txt", "place_labels.txt", "labels.csv")
_ROOM_ID = re.compile(r"^\d+-([A-Za-z0-9]+)-\d+$")
_T_IN_NAME = re.compile(r"t(\d+(?:\.\d+)?)")


def find_cold_parts(folder: str | Path) -> tuple[Path, Path] | None:
    """``(bag, label file)`` of a COLD sequence folder, or None when it is not one."""
    folder = Path(folder)
    if (folder / "metadata.yaml").exists():
        return None  # a plain ROS 2 bag folder
    labels = [folder / n for n in _LABEL_NAMES if (folder / n).is_file()]
    labels += sorted(p for p in folder.glob("*.lst") if p not in labels)
    bags = sorted(p for ext in ("*.bag", "*.db3", "*.mcap") for p in folder.glob(ext))
    bags += sorted(p for p in folder.iterdir() if p.is_dir() and (p / "metadata.yaml").exists())
    if len(labels) >= 1 and len(bags) == 1:
        return bags[0], labels[0]
    return None


def _code(raw: str) -> str:
    m = _ROOM_ID.match(raw)
    return (m.group(1) if m else raw).upper()


def read_cold_labels(
    path: str | Path,
    *,
    classes: Literal["coarse", "fine"] = "coarse",
    skip_bad: bool = False,
) -> tuple[np.ndarray, list[str], dict[str, Any]]:
    """Timestamps (s) and class names ("" = unlabeled) of a COLD place-label file.

    Returns ``(times (K,), names (K,), meta)`` with ``meta`` holding ``codes`` (count per
    code), ``skipped`` and ``n_skipped``.
    """
    if classes not in ("coarse", "fine"):
        raise InputError(f"classes={classes!r}; expected 'coarse' or 'fine'", path=path)
    table = COLD_COARSE if classes == "coarse" else COLD_PLACES
    log = SkipLog(path, skip_bad=skip_bad, where="line")
    times: list[float] = []
    names: list[str] = []
    codes: Counter[str] = Counter()
    n_lines = 0
    for lineno, text in open_text_lines(path):
        n_lines = lineno
        parts = text.replace(",", " ").split()
        if not parts or parts[0].startswith("#"):
            continue
        try:
            t, code = _parse_label_line(parts)
            if code not in table:
                raise BadRecord(
                    f"unknown COLD place code {code!r}; expected one of {sorted(table)}"
                )
        except BadRecord as bad:
            log.bad(lineno, bad.reason)
            continue
        codes[code] += 1
        times.append(t)
        names.append(table[code] or "")
    if n_lines == 0 or not times:
        raise InputError(
            "no place labels found; expected lines 'timestamp CODE', COLD places.lst or "
            "GraphSPN nodes.dat",
            path=path,
        )
    return np.array(times), names, {"codes": dict(codes), **log.to_meta()}


def _parse_label_line(parts: list[str]) -> tuple[float, str]:
    if len(parts) >= 10:  # GraphSPN nodes.dat
        raw_code, raw_t = parts[8], parts[9]
    elif len(parts) == 2:
        raw_t, raw_code = parts
        try:
            float(raw_t)
        except ValueError:
            m = _T_IN_NAME.search(raw_t)
            if m is None:
                raise BadRecord(
                    f"{raw_t[:40]!r} is neither a timestamp nor a COLD file name with t<unix time>"
                ) from None
            raw_t = m.group(1)
    else:
        raise BadRecord(
            f"{len(parts)} fields; expected 2 (timestamp CODE) or at least 10 (nodes.dat)"
        )
    try:
        t = float(raw_t)
    except ValueError:
        raise BadRecord(f"timestamp {raw_t[:40]!r}; expected a number (s)") from None
    if not np.isfinite(t):
        raise BadRecord(f"timestamp {raw_t!r}; expected a finite number (s)")
    return t, _code(raw_code)


def read_cold(
    path: str | Path,
    *,
    label_file: str | Path | None = None,
    topic: str | None = None,
    odom_topic: str | None = None,
    classes: Literal["coarse", "fine"] = "coarse",
    tolerance: float = 2.0,
    skip_bad: bool = False,
    run: str | None = None,
) -> ScanSet:
    """Read a COLD sequence (see the module docstring) into a labelled scan set.

    Args:
        path: the sequence folder, or its bag (then ``label_file`` is needed, or found beside
            the bag).
        label_file: the place-label file.
        topic, odom_topic: as in :func:`~placelab.io.rosbag.read_rosbag`.
        classes: ``"coarse"`` (corridor/room/doorway) or ``"fine"`` (one class per code).
        tolerance: largest time difference (s) between a scan and its label.
        skip_bad: skip bad bag messages and bad label lines instead of raising.
        run: run id (default: the sequence folder's or bag's name).
    """
    path = Path(path)
    bag = path
    if label_file is None:
        parts = find_cold_parts(path if path.is_dir() else path.parent)
        if parts is None or (not path.is_dir() and parts[0] != path):
            raise InputError(
                "not a COLD sequence: expected a folder with one bag and a place-label file "
                f"({', '.join(_LABEL_NAMES)}, *.lst), or a bag with label_file=",
                path=path,
            )
        bag, label_file = parts
    label_file = Path(label_file)
    scans = read_rosbag(
        bag,
        topic=topic,
        odom_topic=odom_topic,
        skip_bad=skip_bad,
        run=run or (path.name if path.is_dir() else path.stem),
    )
    ltimes, lnames, lmeta = read_cold_labels(label_file, classes=classes, skip_bad=skip_bad)
    order = np.argsort(ltimes, kind="stable")
    lt = ltimes[order]
    ln = np.array(lnames, dtype=object)[order]
    st = scans.timestamps
    j = np.clip(np.searchsorted(lt, st), 1, max(lt.size - 1, 1))
    lo, hi = np.clip(j - 1, 0, lt.size - 1), np.clip(j, 0, lt.size - 1)
    near = np.where(np.abs(lt[lo] - st) <= np.abs(lt[hi] - st), lo, hi)
    ok = np.abs(lt[near] - st) <= tolerance
    names = np.where(ok, ln[near], "").astype(str)
    labelled = scans.with_labels(names, class_names=sorted({s for s in names if s}))
    meta = labelled.meta
    meta.update(
        format="cold",
        source=str(path),
        bag=str(bag),
        labels_source=str(label_file),
        label_classes=classes,
        label_codes=lmeta["codes"],
        label_tolerance=tolerance,
    )
    meta["skipped"] = list(meta.get("skipped", [])) + [
        {**item, "file": str(label_file)} for item in lmeta["skipped"]
    ]
    meta["n_skipped"] = len(meta["skipped"])
    return labelled
