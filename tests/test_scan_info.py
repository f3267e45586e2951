"""The typed contract of a set's meta (``scans.info``): building, walls, skipped records."""

from __future__ import annotations

import dataclasses
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from placelab.io import read_scans, read_scanset, write_scanset
from placelab.scan import ScanError, SetInfo, SkippedRecord


def test_info_reads_and_writes_the_meta_entries() -> None:
    meta = {
        "source": "x.log",
        "building": "fr52",
        "walls": [[0, 0, 1, 0], [1, 0, 1, 2]],
        "skipped": [{"line": np.int64(3), "reason": "bad"}, {"index": 7, "reason": "odd",
                                                             "file": "labels.dat"}],
        "n_skipped": 2,
        "other": {"kept": True},
    }
    info = SetInfo.from_meta(meta)
    assert info.building == "fr52" and info.source == "x.log"
    assert info.wall_array().shape == (2, 4) and info.walls[1] == (1.0, 0.0, 1.0, 2.0)
    assert info.skipped == (SkippedRecord("bad", line=3), SkippedRecord("odd", index=7,
                                                                        file="labels.dat"))
    assert [s.where for s in info.skipped] == ["line 3", "message 7"]
    assert info.n_skipped == 2
    back = info.to_meta()
    assert SetInfo.from_meta(back) == info
    assert back["walls"] == [[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 1.0, 2.0]]
    assert back["building"] == "fr52" and back["n_skipped"] == 2 and "other" not in back
    assert SetInfo.from_meta({}) == SetInfo()
    assert SetInfo().wall_array().shape == (0, 4)


@pytest.mark.parametrize(
    ("meta", "key"),
    [
        ({"walls": [[0, 1, 2]]}, "meta['walls']"),
        ({"skipped": "3 lines"}, "meta['skipped']"),
        ({"skipped": [{"line": 2}]}, "meta['skipped'][0]"),
        ({"skipped": [{"line": "two", "reason": "x"}]}, "meta['skipped'][0]['line']"),
        ({"building": ["a"]}, "meta['building']"),
    ],
)
def test_bad_entries_name_their_key(meta: dict, key: str) -> None:
    with pytest.raises(ScanError) as exc:
        SetInfo.from_meta(meta)
    assert key in str(exc.value)


def test_readers_and_files_carry_the_info(tmp_path: Path, small_scans) -> None:
    log = tmp_path / "x.log"
    good = " ".join(["2"] * 180)
    log.write_text(f"FLASER 180 {good} 1 2 0.5 1 2 0.5 0 h 0\nFLASER 3 1 2\n"
                   f"FLASER 180 {good} 1 2 0.5 1 2 0.5 1 h 1\n")
    scans = read_scans(log, skip_bad=True)
    assert scans.info.source == str(log)
    assert [(s.line, s.where) for s in scans.info.skipped] == [(2, "line 2")]
    # a scan-set file written with these meta entries (as every earlier version wrote them)
    small_scans.meta.update({"building": "b1", "walls": [[0, 0, 3, 0]]})
    back = read_scanset(write_scanset(small_scans, tmp_path / "s.npz"))
    assert back.info.building == "b1" and back.info.walls == ((0.0, 0.0, 3.0, 0.0),)
    assert back.select([0, 1]).info == back.info


def test_writing_the_info_rewrites_only_the_changed_entries(small_scans) -> None:
    s = small_scans.select(np.arange(len(small_scans)))
    s.meta.update({"skipped": [{"line": 4, "reason": "bad", "extra": 1}], "n_skipped": 1,
                   "style": "compact"})  # fmt: skip
    s.info = replace(s.info, building="fr52", sensor="front-180")
    assert s.info.building == "fr52" and s.info.sensor == "front-180"
    assert s.meta["building"] == "fr52" and s.meta["sensor"] == "front-180"
    # unchanged fields keep their entries exactly (a reader's extra key, other keys)
    assert s.meta["skipped"] == [{"line": 4, "reason": "bad", "extra": 1}]
    assert s.meta["style"] == "compact"
    s.info = replace(s.info, building=None, skipped=(SkippedRecord("odd", index=2),))
    assert "building" not in s.meta and s.info.building is None
    assert s.meta["skipped"] == [{"index": 2, "reason": "odd"}] and s.meta["n_skipped"] == 1
    s.info = replace(s.info, skipped=())
    assert "skipped" not in s.meta and "n_skipped" not in s.meta
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.info.building = "x"  # type: ignore[misc]


def test_provenance_fields_read_old_meta_and_reject_junk() -> None:
    meta = {"format": "carmen", "message": "FLASER", "layout_source": "PARAM lines",
            "pose_source": "line", "labels_source": "a.csv", "topic": "/scan", "sensor": 7}
    info = SetInfo.from_meta(meta)
    assert (info.format, info.message, info.layout_source, info.pose_source) == (
        "carmen", "FLASER", "PARAM lines", "line")  # fmt: skip
    assert info.labels_source == "a.csv" and info.topic == "/scan" and info.sensor == "7"
    assert SetInfo.from_meta(info.to_meta()) == info
    with pytest.raises(ScanError, match=r"meta\['pose_source'\]"):
        SetInfo.from_meta({"pose_source": {"odom": 1}})


def test_the_simulator_and_readers_write_through_the_record(tmp_path: Path) -> None:
    from placelab.sim import simulate_scans

    (s,) = simulate_scans(building="compact", scale=0.05, seed=1, n_runs=1).values()
    assert s.info.building == s.meta["building"] and s.info.walls
    assert s.info.wall_array().shape[1] == 4
    log = tmp_path / "x.log"
    good = " ".join(["2"] * 180)
    log.write_text(f"FLASER 180 {good} 1 2 0.5 1 2 0.5 0 h 0\n")
    r = read_scans(log)
    assert r.info.format == "carmen" and r.info.message == "FLASER"
    assert r.info.pose_source is not None and r.meta["n_skipped"] == 0
