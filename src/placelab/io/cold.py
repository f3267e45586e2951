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
corridor/room/doorway classes of the simulated suites), :data:`COLD_PLACES`
(``classes="fine"``: one class per COLD category) or :data:`COLD_NINE` (``classes="nine"``:
the nine COLD-Saarbruecken classes of the DBMM paper, the names of the simulator's ``cold``
style; doorways, stairs and every other code are unlabeled and counted in
``meta["label_codes"]``). ``UN`` (unknown) and ``OC`` (occluded) are always unlabeled. An
unknown code is a bad line.

The layout COLD ships (coldb.org, COLD-Meta): one folder per sequence, named
``<family>_<condition><k>`` (Saarbruecken ``seq1_cloudy1`` ... ``seq4_sunny3``; Freiburg and
Stockholm ``floor4_cloudy_a1``), holding ``data.bag`` (the sequence as a ROS bag) and the
annotations; the COLD-Meta annotations by timestamp are ``labels.dat`` (``timestamp room-id``
or ``id timestamp room-id`` lines are read). :func:`parse_sequence_name` decodes a folder name
(condition, run number, and for Saarbruecken the building portion and path), and
:func:`describe_cold_folder` lists the sequences of a folder from their label files only.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from placelab.io._records import BadRecord, SkipLog, open_text_lines
from placelab.io.errors import InputError
from placelab.io.rosbag import read_rosbag
from placelab.scan import ScanSet, SetInfo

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
    "RL": "robotics_lab",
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

#: COLD codes -> the nine classes of COLD-Saarbruecken (``classes="nine"``), in the order of
#: :data:`NINE_CLASSES`; PT and PA are both the printer area; every other code is unlabeled.
COLD_NINE: dict[str, str | None] = {
    code: None for code in COLD_PLACES
} | {
    "CR": "corridor",
    "TR": "terminal_room",
    "RL": "robotics_lab",
    "1PO": "one_person_office",
    "2PO": "two_person_office",
    "CF": "conference_room",
    "PT": "printer_area",
    "PA": "printer_area",
    "KT": "kitchen",
    "BA": "bathroom",
}
#: The nine classes, in the order of the DBMM paper's COLD figures.
NINE_CLASSES: tuple[str, ...] = (
    "corridor",
    "terminal_room",
    "robotics_lab",
    "one_person_office",
    "two_person_office",
    "conference_room",
    "printer_area",
    "kitchen",
    "bathroom",
)
#: Display names of the nine classes (as the paper writes them).
NINE_CLASS_TITLES: dict[str, str] = dict(
    zip(
        NINE_CLASSES,
        (
            "Corridor",
            "Terminal room",
            "Robotic lab",
            "1-person office",
            "2-persons office",
            "Conference room",
            "Printer area",
            "Kitchen",
            "Bath room",
        ),
        strict=True,
    )
)
_TABLES: dict[str, dict[str, str | None]] = {
    "coarse": COLD_COARSE,
    "fine": COLD_PLACES,
    "nine": COLD_NINE,
}
#: COLD-Saarbruecken sequence families: ``seqN`` -> (building portion, path). Portion A has
#: no Sunny sequences (COLD technical report, Ullah et al. 2007).
SAARBRUECKEN_FAMILIES: dict[str, tuple[str, str]] = {
    "seq1": ("A", "standard"),
    "seq2": ("A", "extended"),
    "seq3": ("B", "standard"),
    "seq4": ("B", "extended"),
}
CONDITIONS = ("cloudy", "night", "sunny")
_SEQ_NAME = re.compile(r"^(?P<family>.+?)_(?P<cond>cloudy|night|sunny)_?(?P<rest>.*)$")


@dataclass(frozen=True)
class ColdSequence:
    """What a COLD sequence name says: ``seq1_cloudy1`` = family ``seq1``, condition
    ``cloudy``, run 1; for Saarbruecken families also ``portion`` (A/B) and ``path``
    (standard/extended); ``None`` where the name does not tell.

    Attributes
    ----------
    name : str
        The folder name.
    family : str
        The sequence family (``seq1``, ``floor4``, ...).
    condition : str
        The lighting condition (``cloudy``, ``night``, ``sunny``).
    index : int or None
        The run number within family and condition.
    portion : str or None, default=None
        Saarbruecken's building portion (``"A"``/``"B"``).
    path : str or None, default=None
        Saarbruecken's path (``"standard"``/``"extended"``).
    """

    name: str
    family: str
    condition: str
    index: int | None
    portion: str | None = None
    path: str | None = None


def parse_sequence_name(name: str) -> ColdSequence | None:
    """Decode a COLD sequence folder name; None when it is not one (see the module doc).

    Parameters
    ----------
    name : str
        A folder name such as ``seq1_cloudy1`` or ``floor4_cloudy_a1``.
    """
    m = _SEQ_NAME.match(name)
    if m is None:
        return None
    family, rest = m.group("family"), m.group("rest")
    digits = re.search(r"(\d+)$", rest)
    # only Saarbruecken's families are decoded; other buildings' names do not say the path
    portion, path = SAARBRUECKEN_FAMILIES.get(family, (None, None))
    return ColdSequence(
        name,
        family,
        m.group("cond"),
        int(digits.group(1)) if digits else None,
        portion,
        path,
    )


@dataclass(frozen=True)
class ColdNodes:
    """A GraphSPN ``nodes.dat``: ``K`` nodes in time order.

    Attributes
    ----------
    ids : np.ndarray
        ``(K,)`` node ids.
    xy : np.ndarray
        ``(K, 2)`` node pose (m, map frame).
    codes : list of str
        ``(K,)`` COLD place codes.
    times : np.ndarray
        ``(K,)`` Unix time (s) of the node's virtual scan.
    source : str, default=''
        The file read.
    """

    ids: np.ndarray
    xy: np.ndarray
    codes: list[str]
    times: np.ndarray
    source: str = ""


def read_cold_nodes(path: str | Path) -> ColdNodes:
    """The nodes of a GraphSPN ``nodes.dat`` sorted by time (the order the robot saw them).

    Parameters
    ----------
    path : str or Path
        The ``nodes.dat`` file.
    """
    rows: list[tuple[int, float, float, str, float]] = []
    for lineno, text in open_text_lines(path):
        parts = text.split()
        if not parts or parts[0].startswith("#"):
            continue
        if len(parts) < 10:
            raise InputError(
                f"{len(parts)} fields; expected at least 10 (id placeholder x y c4 c5 "
                "anchor_x anchor_y CODE timestamp ...)",
                path=path,
                line=lineno,
            )
        try:
            rows.append(
                (int(parts[0]), float(parts[2]), float(parts[3]), _code(parts[8]), float(parts[9]))
            )
        except ValueError as exc:
            raise InputError(f"bad number: {exc}", path=path, line=lineno) from None
    if not rows:
        raise InputError("no nodes", path=path)
    rows.sort(key=lambda r: r[4])
    return ColdNodes(
        ids=np.array([r[0] for r in rows], dtype=np.int64),
        xy=np.array([(r[1], r[2]) for r in rows], dtype=np.float64),
        codes=[r[3] for r in rows],
        times=np.array([r[4] for r in rows], dtype=np.float64),
        source=str(path),
    )


@dataclass
class ColdSequenceInfo:
    """One sequence of a COLD folder: its name decoded, its label file, whether a bag is
    there, and its labels per code and per class (of ``classes``).

    Attributes
    ----------
    sequence : ColdSequence
        The folder name decoded.
    label_file : Path
        The place-label file.
    bag : Path or None
        The sequence's bag (None: not there).
    n_labels : int
        Label rows read.
    codes : dict of str to int, default={}
        Rows per COLD place code.
    classes : dict of str to int, default={}
        Rows per class of ``classes`` (the class set asked for).
    unlabeled : int, default=0
        Rows of codes without a class (unknown, occluded).
    """

    sequence: ColdSequence
    label_file: Path
    bag: Path | None
    n_labels: int
    codes: dict[str, int] = field(default_factory=dict)
    classes: dict[str, int] = field(default_factory=dict)
    unlabeled: int = 0


def _label_file(folder: Path) -> Path | None:
    labels = [folder / n for n in _LABEL_NAMES if (folder / n).is_file()]
    labels += sorted(p for p in folder.glob("*.lst") if p not in labels)
    return labels[0] if labels else None


def describe_cold_folder(
    folder: str | Path, *, classes: Literal["coarse", "fine", "nine"] = "nine"
) -> list[ColdSequenceInfo]:
    """The COLD sequences under ``folder`` (itself, or its sub-folders named as COLD names
    them), each with a place-label file; empty when there is none. Reads label files only.

    Parameters
    ----------
    folder : str or Path
        A COLD sequence folder or a folder of them.
    classes : {'coarse', 'fine', 'nine'}, default='nine'
        The class set the labels are counted in.

    Returns
    -------
    list of ColdSequenceInfo
        One per sequence, in name order.
    """
    folder = Path(folder)
    cands = [folder] if parse_sequence_name(folder.name) else []
    if not cands and folder.is_dir():
        cands = sorted(p for p in folder.iterdir() if p.is_dir() and parse_sequence_name(p.name))
    table = _TABLES[classes]
    out: list[ColdSequenceInfo] = []
    for d in cands:
        seq = parse_sequence_name(d.name)
        lab = _label_file(d)
        if seq is None or lab is None:
            continue
        parts = find_cold_parts(d)
        _t, names, meta = read_cold_labels(lab, classes=classes)
        counts = Counter(n for n in names if n)
        info = ColdSequenceInfo(
            seq, lab, None if parts is None else parts[0], len(names), meta["codes"],
            {c: counts[c] for c in sorted(counts, key=_class_order(table))},
            sum(1 for n in names if not n),
        )  # fmt: skip
        out.append(info)
    return out


def _class_order(table: dict[str, str | None]) -> Any:
    order = list(dict.fromkeys(v for v in table.values() if v))
    return lambda c: order.index(c) if c in order else len(order)


_LABEL_NAMES = (
    "nodes.dat",
    "labels.dat",
    "places.lst",
    "labels.txt",
    "place_labels.txt",
    "labels.csv",
)
_ROOM_ID = re.compile(r"^\d+-([A-Za-z0-9]+)-\d+$")
_T_IN_NAME = re.compile(r"t(\d+(?:\.\d+)?)")


def find_cold_parts(folder: str | Path) -> tuple[Path, Path] | None:
    """``(bag, label file)`` of a COLD sequence folder, or None when it is not one.

    Parameters
    ----------
    folder : str or Path
        A folder that may be one COLD sequence.
    """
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
    classes: Literal["coarse", "fine", "nine"] = "coarse",
    skip_bad: bool = False,
) -> tuple[np.ndarray, list[str], dict[str, Any]]:
    """Timestamps (s) and class names ("" = unlabeled) of a COLD place-label file.

    Returns ``(times (K,), names (K,), meta)`` with ``meta`` holding ``codes`` (count per
    code), ``skipped`` and ``n_skipped``.
    """
    if classes not in _TABLES:
        raise InputError(f"classes={classes!r}; expected one of {list(_TABLES)}", path=path)
    table = _TABLES[classes]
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
    elif len(parts) == 3 and parts[0].isdigit():  # COLD-Meta labels.dat: id timestamp room
        raw_t, raw_code = parts[1], parts[2]
    else:
        raise BadRecord(
            f"{len(parts)} fields; expected 2 (timestamp CODE), 3 (id timestamp CODE) or at "
            "least 10 (nodes.dat)"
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
    classes: Literal["coarse", "fine", "nine"] = "coarse",
    tolerance: float = 2.0,
    skip_bad: bool = False,
    run: str | None = None,
) -> ScanSet:
    """Read a COLD sequence (see the module docstring) into a labelled scan set.

    Parameters
    ----------
    path : str or Path
        The sequence folder, or its bag (then ``label_file`` is needed, or found beside
        the bag).
    label_file : str or Path or None
        The place-label file.
    topic, odom_topic
        As in :func:`~placelab.io.rosbag.read_rosbag`.
    classes : {'coarse', 'fine', 'nine'}
        ``"coarse"`` (corridor/room/doorway), ``"fine"`` (one class per code) or
        ``"nine"`` (the nine COLD-Saarbruecken classes).
    tolerance : float
        Largest time difference (s) between a scan and its label.
    skip_bad : bool
        Skip bad bag messages and bad label lines instead of raising.
    run : str or None
        Run id (default: the sequence folder's or bag's name).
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
    labelled.meta.update(
        bag=str(bag), label_classes=classes, label_codes=lmeta["codes"], label_tolerance=tolerance
    )
    info = labelled.info
    label_skips = SetInfo.from_meta(lmeta).skipped
    labelled.info = replace(
        info,
        format="cold",
        source=str(path),
        labels_source=str(label_file),
        skipped=info.skipped + tuple(replace(r, file=str(label_file)) for r in label_skips),
    )
    return labelled
