"""The inputs of a task: one or more files of any supported format -> one ScanSet, and the
classes chosen on them.

:func:`read_inputs` reads and concatenates the inputs (runs kept apart, labels counted through
all of them), :func:`expand_inputs` turns folders of scan-set files into their files, and
:func:`choose_classes` renames, merges and keeps classes (:class:`ClassChoice`). Every command
of the CLI and every library entry point that reads scans goes through them, so they all accept
the same formats and options.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from placelab.io.auto import read_scans
from placelab.io.errors import InputError
from placelab.io.labels import read_labels_for
from placelab.io.options import ReaderOptions
from placelab.scan import ScanSet

#: How many skipped records :func:`skipped_note` lists per input (all are in
#: ``ScanSet.info.skipped``).
SHOW_SKIPPED = 10


@dataclass(frozen=True)
class ClassChoice:
    """Which classes the scans keep: renamings and merges first, then the classes kept.

    Attributes
    ----------
    rename : tuple of (str, str), default=()
        ``(old, new)`` pairs, lower case (``--map-class OLD=NEW``); two olds with one new
        merge them.
    keep : tuple of str or None, default=None
        The classes kept after the renaming (``--classes``), lower case; scans of the others
        become unlabelled. None: all.
    """

    rename: tuple[tuple[str, str], ...] = ()
    keep: tuple[str, ...] | None = None

    @property
    def is_all(self) -> bool:
        """True when the choice changes nothing (no renaming, every class kept)."""
        return not self.rename and self.keep is None


def choose_classes(sets: Sequence[ScanSet], choice: ClassChoice) -> tuple[list[ScanSet], int]:
    """Rename and merge, then keep classes (:class:`ClassChoice`), the same for every input
    (the simulated scans and a real log), through :meth:`ScanSet.map_classes`.

    Parameters
    ----------
    sets : sequence of ScanSet
        The labelled inputs.
    choice : ClassChoice
        The renamings and the classes kept; a class named must be a class of one input.

    Returns
    -------
    sets : list of ScanSet
        The inputs with the classes chosen, in the order given.
    n_unlabelled : int
        How many labelled scans of all of them became unlabelled.

    Raises
    ------
    InputError
        A class named that no input has (the message lists those they have); its ``option``
        is ``--map-class`` or ``--classes``.
    """
    have = list(dict.fromkeys(c for s in sets for c in s.class_names))
    mapping: dict[str, str | None] = {}
    for old, new in choice.rename:
        if old not in have:
            raise InputError(
                f"{old!r} is not a class of the input; its classes are {', '.join(have)}",
                option="--map-class",
            )
        mapping[old] = new
    out = [s.map_classes(mapping) for s in sets] if mapping else list(sets)
    before = sum(int((s.labels >= 0).sum()) for s in out)
    if choice.keep is not None:
        have = list(dict.fromkeys(c for s in out for c in s.class_names))
        unknown = [c for c in choice.keep if c not in have]
        if not choice.keep or unknown:
            raise InputError(
                f"{', '.join(unknown) or repr(','.join(choice.keep))}: not a class of the input "
                f"(after --map-class); its classes are {', '.join(have)}",
                option="--classes",
            )
        keep = choice.keep
        out = [s.map_classes({c: None for c in s.class_names if c not in keep}) for s in out]
    return out, before - sum(int((s.labels >= 0).sum()) for s in out)


def skipped_note(path: Path, scans: ScanSet) -> str | None:
    """The line that reports an input's left-out records: how many and where (the first
    :data:`SHOW_SKIPPED`).

    Parameters
    ----------
    path : Path
        The input, named in the line.
    scans : ScanSet
        Its scans (their ``info.skipped`` records).

    Returns
    -------
    str or None
        The line, or None when no record was left out.
    """
    skipped = scans.info.skipped
    if not skipped:
        return None
    where = [f"{item.where} ({item.reason})" for item in skipped[:SHOW_SKIPPED]]
    more = f"; and {len(skipped) - SHOW_SKIPPED} more" if len(skipped) > SHOW_SKIPPED else ""
    return f"{path}: skipped {len(skipped)} record(s): " + "; ".join(where) + more


def read_inputs(
    paths: Sequence[Path],
    reader: ReaderOptions | None = None,
    *,
    notify: Callable[[str], None] | None = None,
) -> tuple[ScanSet, NDArray[np.str_]]:
    """Read every path and concatenate them (they must share one beam layout).

    Reader options apply to the inputs whose format takes them. ``reader.labels`` (CSV or
    labelled map) is applied to the concatenated scans: scan indices count through all inputs
    in the order given. Inputs keep their runs apart: a run id that an earlier input has
    already is renamed ``<file stem>/<run>``, so no sequence joins scans of two files.

    Parameters
    ----------
    paths : sequence of Path
        The inputs (files or bag folders), at least one.
    reader : ReaderOptions or None, default=None
        The reader options (None: the defaults of :class:`ReaderOptions`).
    notify : callable or None, default=None
        Called with the :func:`skipped_note` of each input that left records out (bad ones
        with ``skip_bad``, unpaired front/rear scans), as it is read.

    Returns
    -------
    scans : ScanSet
        The scans of all inputs, in the order given.
    sources : ndarray of str, shape (M,)
        The input file of every scan.

    Raises
    ------
    InputError
        No input given, or an input that cannot be read.
    """
    if not paths:
        raise InputError("no input given; expected at least one file or bag")
    reader = reader or ReaderOptions()
    each = dataclasses.replace(reader, labels=None)  # labels count through all inputs
    sets = []
    seen: set[str] = set()
    for p in paths:
        scans = read_scans(p, each)
        note = skipped_note(p, scans)
        if notify is not None and note is not None:
            notify(note)
        runs = np.asarray(scans.runs).astype(str)
        clash = {r for r in runs.tolist() if r in seen}
        if clash:  # the same run id in two inputs: keep them two runs
            scans = scans.with_runs(
                np.array([f"{Path(p).stem}/{r}" if r in clash else r for r in runs.tolist()])
            )
        seen.update(np.asarray(scans.runs).astype(str).tolist())
        sets.append(scans)
    sources = np.concatenate([np.full(len(s), str(p)) for s, p in zip(sets, paths, strict=True)])
    scans = sets[0] if len(sets) == 1 else ScanSet.concat(sets)
    if reader.labels is not None:
        scans = read_labels_for(scans, reader.labels)
    return scans, sources.astype(np.str_)


def expand_inputs(paths: Sequence[Path]) -> list[Path]:
    """Folders of scan-set files (what ``placelab simulate`` writes) become their ``.npz``
    files, sorted; other paths (files, bag folders) stay as they are.

    Parameters
    ----------
    paths : sequence of Path
        The inputs as given.

    Returns
    -------
    list of Path
        The inputs, folders expanded.
    """
    outp: list[Path] = []
    for p in paths:
        npz = sorted(p.glob("*.npz")) if p.is_dir() else []
        outp.extend(npz or [p])
    return outp
