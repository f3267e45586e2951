"""``placelab.io.summarize_input`` and ``clock_note`` called as a library (no CLI): one input
read once and counted (a CARMEN log streamed), as ``placelab info`` prints it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from placelab.io import (
    InputError,
    ReaderOptions,
    clock_note,
    read_scans,
    summarize_input,
    write_scanset,
)
from placelab.scan import ScanSet


def test_summarize_a_scan_set(small_scans: ScanSet, tmp_path: Path) -> None:
    write_scanset(small_scans, tmp_path / "a.npz")
    heard: list[str] = []
    s = summarize_input(tmp_path / "a.npz", notify=heard.append)
    assert s.format == "scanset" and not s.streamed and s.n_scans == len(small_scans)
    assert s.n_poses == len(small_scans) and s.runs == ("a", "b")
    ts = small_scans.timestamps
    assert s.duration == pytest.approx(float(ts.max() - ts.min()))
    assert s.clock == clock_note(np.asarray(ts, dtype=np.float64))
    assert s.scans.label_names.tolist() == small_scans.label_names.tolist()
    assert heard == []  # nothing left out


def test_summarize_streams_a_carmen_log(tmp_path: Path) -> None:
    log = tmp_path / "tiny.log"
    log.write_text(
        "FLASER 3 1.0 2.0 1.5 0 0 0 0 0 0 1.0 host 0.0\n"
        "FLASER 3 1.0 oops 1.5 0 0 0 0 0 0 2.0 host 0.0\n"
        "FLASER 3 1.0 2.0 1.5 0.1 0 0 0 0 0 3.0 host 0.0\n"
    )
    reader = ReaderOptions(skip_bad=True, layout="-90:90")
    heard: list[str] = []
    s = summarize_input(log, reader, notify=heard.append)
    assert s.format == "carmen" and s.streamed and s.n_scans == len(read_scans(log, reader)) == 2
    assert s.duration == pytest.approx(2.0) and s.n_poses == 2
    assert len(heard) == 1 and heard[0].startswith(f"{log}: skipped 1 record(s): line 2")


def test_summarize_passes_the_readers_error_on(tmp_path: Path) -> None:
    log = tmp_path / "empty.log"
    log.write_text("PARAM robot_name x\n")
    with pytest.raises(InputError, match="no front laser scans found") as info:
        summarize_input(log, ReaderOptions(layout="-90:90"))
    assert str(log) in str(info.value) and info.value.option is None


@pytest.mark.parametrize(
    ("times", "text"),
    [
        ([0.0, 1.0, 2.0], ""),
        ([0.0, np.nan, 2.0], "1 of 3 scans have no timestamp"),
        ([5.0, 5.0, 5.0], "all 3 timestamps are 5 s"),
        ([0.0, 0.0, 1.0, 1.0], "timestamps quantised: 2 of 3"),
        ([0.0, 2.0, 1.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0], "timestamps go back 1 time(s)"),
    ],
)
def test_clock_note(times: list[float], text: str) -> None:
    note = clock_note(np.asarray(times, dtype=np.float64))
    assert note.startswith(text) and (note == "") == (text == "")
