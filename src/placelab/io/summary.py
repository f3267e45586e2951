"""What is in one input file, read once: its scans counted (a CARMEN log streamed chunk by
chunk, so memory does not grow with the log), poses, time span, clock and runs.

:func:`summarize_input` is what ``placelab info`` calls for a scan input; the command prints
the :class:`InputSummary`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from placelab.io.auto import detect_format, iter_scans
from placelab.io.errors import InputError
from placelab.io.inputs import read_inputs, skipped_note
from placelab.io.options import ReaderOptions
from placelab.scan import ScanSet


@dataclass(frozen=True)
class InputSummary:
    """One input's scans, counted.

    Attributes
    ----------
    path : Path
        The input.
    format : str
        Its format (:data:`placelab.io.FORMATS`).
    n_scans : int
        Its scans.
    n_poses : int
        Scans with a finite pose.
    duration : float or None
        Seconds between its first and last timestamp (None: fewer than two distinct ones).
    clock : str
        A warning about its timestamps (:func:`clock_note`), "" when they look fine.
    runs : tuple of str
        Its runs, in order of appearance.
    scans : ScanSet
        Its first chunk (all of it unless streamed): the layout, range limits, set info and
        labels of the whole input.
    streamed : bool
        Whether it was read chunk by chunk.
    """

    path: Path
    format: str
    n_scans: int
    n_poses: int
    duration: float | None
    clock: str
    runs: tuple[str, ...]
    scans: ScanSet
    streamed: bool


def clock_note(times: NDArray[np.float64]) -> str:
    """A warning when the scans' timestamps cannot be a clock: missing, constant, or so
    coarse that consecutive scans share a value (then "duration" and the seconds between
    scans, which a model without poses turns into metres, mean little); "" when they look
    fine.

    Parameters
    ----------
    times : ndarray, shape (M,)
        The scans' timestamps (s), in scan order.

    Returns
    -------
    str
        The warning, or ``""``.
    """
    t = times[np.isfinite(times)]
    if times.size < 2:
        return ""
    if t.size < times.size:
        return f"{times.size - t.size} of {times.size} scans have no timestamp"
    dt = np.diff(t)
    if np.all(dt == 0):
        return (
            f"all {t.size} timestamps are {t[0]:g} s: the log has no usable clock (the "
            "duration and the time between scans are unknown)"
        )
    n_same = int((dt == 0).sum())
    if n_same * 10 >= dt.size:  # a tenth or more of consecutive scans share their time
        step = float(np.min(dt[dt > 0]))
        return (
            f"timestamps quantised: {n_same} of {dt.size} consecutive scans share a timestamp "
            f"(smallest step {step:g} s), so the duration and the time between scans are "
            "approximate"
        )
    if np.any(dt < 0):
        return f"timestamps go back {int((dt < 0).sum())} time(s): not in time order"
    return ""


def summarize_input(
    path: Path,
    reader: ReaderOptions | None = None,
    *,
    notify: Callable[[str], None] | None = None,
) -> InputSummary:
    """Read one input once and count what is in it.

    Parameters
    ----------
    path : Path
        The input (a file or a bag folder).
    reader : ReaderOptions or None, default=None
        How it is read (None: the defaults); a CARMEN log without ``labels`` is streamed.
    notify : callable or None, default=None
        Called with the :func:`~placelab.io.skipped_note` of the records it left out.

    Returns
    -------
    InputSummary
        The counts, the time span, the clock note and the first chunk.

    Raises
    ------
    InputError
        An input that cannot be read, or one without scans (``option`` ``INPUT``).
    """
    reader = reader or ReaderOptions()
    fmt = reader.format or detect_format(path)
    streamed = fmt == "carmen" and reader.labels is None
    chunks: Iterable[ScanSet]
    if streamed:  # memory does not grow with the log
        chunks = iter_scans(path, reader, format=fmt)
    else:
        each = dataclasses.replace(reader, format=fmt)
        chunks = [read_inputs([path], each, notify=notify)[0]]
    n, n_pose, t_lo, t_hi = 0, 0, math.inf, -math.inf
    runs: dict[str, None] = {}
    first: ScanSet | None = None
    times: list[NDArray[np.float64]] = []  # 8 bytes a scan, for the clock check
    for part in chunks:
        first = first or part
        n += len(part)
        if part.poses is not None:
            n_pose += int(np.isfinite(part.poses).all(axis=1).sum())
        times.append(np.asarray(part.timestamps, dtype=np.float64))
        ts = part.timestamps[np.isfinite(part.timestamps)]
        if ts.size:
            t_lo, t_hi = min(t_lo, float(ts.min())), max(t_hi, float(ts.max()))
        runs.update(dict.fromkeys(part.run_names))
    if first is None:
        raise InputError(f"{path}: no scans", option="INPUT")
    if streamed and notify is not None:
        note = skipped_note(path, first)  # every chunk carries the whole log's skip list
        if note is not None:
            notify(note)
    return InputSummary(
        path=Path(path), format=fmt, n_scans=n, n_poses=n_pose,
        duration=t_hi - t_lo if t_hi > t_lo else None,
        clock=clock_note(np.concatenate(times) if times else np.empty(0)),
        runs=tuple(runs), scans=first, streamed=streamed,
    )  # fmt: skip
