"""The scan-set file format round-trips exactly and refuses what it is not."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from placelab.io import InputError, read_scanset, write_scanset
from placelab.scan import BeamLayout, ScanSet


def test_round_trip_is_exact(small_scans: ScanSet, tmp_path: Path) -> None:
    path = write_scanset(small_scans, tmp_path / "s")
    assert path.suffix == ".npz"
    back = read_scanset(path)
    np.testing.assert_array_equal(back.ranges, small_scans.ranges)  # NaN == NaN here
    np.testing.assert_array_equal(back.timestamps, small_scans.timestamps)
    np.testing.assert_array_equal(back.poses, small_scans.poses)
    np.testing.assert_array_equal(back.labels, small_scans.labels)
    np.testing.assert_array_equal(back.runs, small_scans.runs)
    assert back.class_names == small_scans.class_names
    assert back.layout == small_scans.layout
    assert (back.range_min, back.range_max) == (small_scans.range_min, small_scans.range_max)
    assert back.meta == small_scans.meta


def test_no_poses_round_trip(tmp_path: Path) -> None:
    s = ScanSet(np.ones((2, 4)), BeamLayout.from_fov(180, 4), range_max=5.0)
    back = read_scanset(write_scanset(s, tmp_path / "s.npz"))
    assert back.poses is None and not back.is_labeled


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such file"):
        read_scanset(tmp_path / "none.npz")


def test_not_a_zip(tmp_path: Path) -> None:
    p = tmp_path / "bad.npz"
    p.write_text("hello")
    with pytest.raises(InputError, match=r"bad\.npz: not a placelab scan set") as exc:
        read_scanset(p)
    assert "refusing" not in str(exc.value)  # a text file is not a scan set, nothing to refuse


def test_foreign_npz(tmp_path: Path) -> None:
    p = tmp_path / "foreign.npz"
    np.savez(p, a=np.ones(3))
    with pytest.raises(InputError, match="missing members"):
        read_scanset(p)


def test_pickled_member_is_refused(tmp_path: Path, small_scans: ScanSet) -> None:
    p = tmp_path / "evil.npz"
    n = len(small_scans)
    np.savez(
        p,
        meta=np.array("{}"),
        ranges=small_scans.ranges,
        timestamps=np.zeros(n),
        poses=np.zeros((n, 3)),
        labels=np.array([object()] * n, dtype=object),
        runs=small_scans.runs,
    )
    with pytest.raises(InputError, match="member 'labels' holds Python objects"):
        read_scanset(p)


# ----------------------------------------------------------------- issue 12 regressions
def _tampered(tmp_path: Path, small_scans: ScanSet, **header_changes: object) -> Path:
    import json
    import zipfile

    good = write_scanset(small_scans, tmp_path / "good.npz")
    with np.load(good) as z:
        arrays = {k: z[k] for k in z.files}
    header = json.loads(str(arrays["meta"]))
    for key, value in header_changes.items():
        if key.startswith("layout."):
            header["layout"][key.split(".", 1)[1]] = value
        else:
            header[key] = value
    arrays["meta"] = np.array(json.dumps(header))
    p = tmp_path / "tampered.npz"
    np.savez(p, **arrays)
    assert zipfile.is_zipfile(p)
    return p


@pytest.mark.parametrize(
    "change",
    [
        {"layout.angle_min": "abc"},
        {"layout.n_beams": "abc"},
        {"layout.angle_increment": None},
        {"layout": "abc"},
        {"range_max": "abc"},
        {"range_min": [1]},
        {"class_names": "abc"},
        {"class_names": [1, 2]},
        {"meta": [1]},
        {"n_records": "many"},
        {"n_records": 3},
    ],
)
def test_tampered_header_is_an_input_error(
    tmp_path: Path, small_scans: ScanSet, change: dict[str, object]
) -> None:
    p = _tampered(tmp_path, small_scans, **change)
    with pytest.raises(InputError, match=r"tampered\.npz: "):
        read_scanset(p)


def test_record_index_round_trips(tmp_path: Path, small_scans: ScanSet) -> None:
    sub = small_scans.select([1, 4, 7])
    back = read_scanset(write_scanset(sub, tmp_path / "sub.npz"))
    np.testing.assert_array_equal(back.record_index, [1, 4, 7])
    assert back.n_records == 10


def test_write_is_atomic(
    tmp_path: Path, small_scans: ScanSet, monkeypatch: pytest.MonkeyPatch
) -> None:
    p = write_scanset(small_scans, tmp_path / "s.npz")
    before = p.read_bytes()

    def boom(*args: object, **kw: object) -> None:
        raise KeyboardInterrupt  # the run is killed while writing

    monkeypatch.setattr(np, "savez_compressed", boom)
    with pytest.raises(KeyboardInterrupt):
        write_scanset(small_scans.select([0]), p)
    assert p.read_bytes() == before  # the earlier file survives, no partial file
    assert sorted(x.name for x in tmp_path.iterdir()) == ["s.npz"]
