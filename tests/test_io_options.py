"""The reader-options record: the readers take it, and the CLI's option block builds it."""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from placelab.cli._choices import CarmenLaser
from placelab.cli._inputs import READER_PARAMETERS, load_inputs, reader_options
from placelab.io import ReaderOptions, iter_scans, read_scans, write_label_csv


def _log(tmp_path: Path) -> Path:
    lines = []
    for k in range(4):
        front = " ".join(["2"] * 180)
        rear = " ".join(["3"] * 180)
        lines.append(f"FLASER 180 {front} 1 2 0.5 1 2 0.5 {k} host {k}\n")
        lines.append(f"RLASER 180 {rear} 1 2 0.5 1 2 0.5 {k + 0.01} host {k + 0.01}\n")
    lines.append("FLASER 3 1 2\n")  # a bad line
    p = tmp_path / "x.log"
    p.write_text("".join(lines))
    return p


def test_record_equals_keywords(tmp_path: Path) -> None:
    p = _log(tmp_path)
    opts = ReaderOptions(skip_bad=True, laser=CarmenLaser.merge, layout="-90:1", range_max=20.0)
    assert opts.laser == "merge" and isinstance(opts.laser, str)
    a = read_scans(p, opts)
    b = read_scans(p, skip_bad=True, laser="merge", layout="-90:1", range_max=20.0)
    assert a.n_beams == b.n_beams == 360 and a.range_max == 20.0
    np.testing.assert_array_equal(a.ranges, b.ranges)
    assert a.meta["n_skipped"] == 1
    # a keyword overrides the record
    assert read_scans(p, opts, laser="rear").n_beams == 180
    with pytest.raises(ValueError, match="laser='side'"):
        ReaderOptions(laser="side")


def test_labels_of_the_record(tmp_path: Path, small_scans) -> None:
    from placelab.io import write_scanset

    p = write_scanset(small_scans.with_labels([""] * 10, class_names=[]), tmp_path / "s.npz")
    csv = write_label_csv(small_scans, tmp_path / "labels.csv")
    got = read_scans(p, ReaderOptions(labels=csv))
    assert list(got.label_names) == list(small_scans.label_names)
    # two inputs: the CSV's scan indices count through both
    both = load_inputs([p, p], ReaderOptions(labels=csv))
    assert list(both.label_names[:10]) == list(small_scans.label_names)
    with pytest.raises(ValueError, match="labels="):
        next(iter_scans(p, ReaderOptions(labels=csv)))


def test_option_block_builds_the_record() -> None:
    got: list[ReaderOptions] = []

    @reader_options(leave_out=("labels",))
    def cmd(
        name: str = typer.Argument(...),
        reader: ReaderOptions = ReaderOptions(),
        last: int = typer.Option(0, "--last"),
    ) -> None:
        got.append(reader)

    names = list(inspect.signature(cmd).parameters)
    assert names == ["name", *(n for n in READER_PARAMETERS if n != "labels"), "last"]
    app = typer.Typer()
    app.command()(cmd)
    res = CliRunner().invoke(app, ["x", "--skip-bad", "--laser", "rear", "--topic", "/scan"])
    assert res.exit_code == 0, res.output
    assert got == [ReaderOptions(skip_bad=True, laser="rear", topic="/scan")]
    res = CliRunner().invoke(app, ["x", "--labels", "a.csv"])
    assert res.exit_code != 0 and "--labels" in res.output
    with pytest.raises(ValueError, match="unknown reader option"):
        reader_options(only=("lables",))
