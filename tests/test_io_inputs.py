"""``placelab.io.read_inputs``, ``expand_inputs``, ``choose_classes`` and ``skipped_note``
called as a library: the same reading and class choice every command and entry point use."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from placelab.io import (
    ClassChoice,
    InputError,
    ReaderOptions,
    choose_classes,
    expand_inputs,
    read_inputs,
    skipped_note,
    write_scanset,
)
from placelab.scan import ScanSet


def test_read_inputs_keeps_runs_apart_and_names_sources(
    small_scans: ScanSet, tmp_path: Path
) -> None:
    write_scanset(small_scans, tmp_path / "a.npz")
    write_scanset(small_scans, tmp_path / "b.npz")
    paths = expand_inputs([tmp_path])
    assert paths == [tmp_path / "a.npz", tmp_path / "b.npz"]
    scans, sources = read_inputs(paths, ReaderOptions())
    assert len(scans) == 2 * len(small_scans)
    assert sources.tolist() == [str(paths[0])] * 10 + [str(paths[1])] * 10
    # the second file's runs a and b are renamed, so no run joins the two files
    assert list(scans.run_names) == ["a", "b", "b/a", "b/b"]
    with pytest.raises(InputError, match="no input given"):
        read_inputs([])


def test_choose_classes_renames_then_keeps(small_scans: ScanSet) -> None:
    other = small_scans.map_classes({"doorway": "hall"})
    (a, b), n = choose_classes(
        [small_scans, other], ClassChoice(rename=(("hall", "room"),), keep=("room", "corridor"))
    )
    # the doorway scan of the first set becomes unlabelled; the second's (now hall) is room
    assert n == 1
    assert a.label_names.tolist().count("") == 1 and "doorway" not in a.class_names
    assert b.label_names.tolist().count("room") == 5
    assert ClassChoice().is_all and not ClassChoice(keep=("room",)).is_all
    (same,), n = choose_classes([small_scans], ClassChoice())
    assert n == 0 and np.array_equal(same.labels, small_scans.labels)


@pytest.mark.parametrize(
    ("choice", "option", "text"),
    [
        (ClassChoice(rename=(("hall", "room"),)), "--map-class", "'hall' is not a class"),
        (ClassChoice(keep=("hall",)), "--classes", "hall: not a class of the input"),
    ],
)
def test_choose_classes_names_the_option(
    small_scans: ScanSet, choice: ClassChoice, option: str, text: str
) -> None:
    with pytest.raises(InputError, match=text) as info:
        choose_classes([small_scans], choice)
    assert info.value.option == option
    assert "corridor, room, doorway" in str(info.value)


def test_skipped_note_counts_and_lists(small_scans: ScanSet, tmp_path: Path) -> None:
    log = tmp_path / "bad.log"
    log.write_text(
        "FLASER 3 1.0 1.0 1.0 0 0 0 0 0 0 1.0 host 0.0\n"
        "FLASER 3 1.0 oops 1.0 0 0 0 0 0 0 2.0 host 0.0\n"
        "FLASER 3 1.0 1.0 1.0 0 0 0 0 0 0 3.0 host 0.0\n"
    )
    heard: list[str] = []
    scans, _ = read_inputs([log], ReaderOptions(skip_bad=True, layout="-90:90"),
                           notify=heard.append)  # fmt: skip
    note = skipped_note(log, scans)
    assert note is not None and note.startswith(f"{log}: skipped 1 record(s): line 2")
    assert heard == [note]
    assert skipped_note(log, small_scans) is None  # nothing left out: no note
