"""CARMEN logs: the real logs of ../shared parse completely; layouts, merge, bad input."""

from __future__ import annotations

import gzip
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from placelab.io import InputError, read_carmen, read_scans
from placelab.io.carmen import parse_layout

RADISH = "radish-carmen-corrected"
FLIRT = "flirtlib-robotlaser1-logs"


def _lines(path: Path) -> list[list[str]]:
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt") as fh:
        return [line.split() for line in fh if line.strip()]


# ----------------------------------------------------------------- real logs
@pytest.mark.shared
@pytest.mark.parametrize(
    ("name", "n_scans", "n_beams"),
    [
        ("freiburg-079-corrected.log.gz", 4791, 360),
        ("intel-corrected.log.gz", 910, 180),
        ("csail-corrected.log.gz", 406, 361),
    ],
)
def test_issue_counts(datasets_raw: Path, name: str, n_scans: int, n_beams: int) -> None:
    scans = read_carmen(datasets_raw / RADISH / name)
    assert len(scans) == n_scans
    assert scans.n_beams == n_beams
    assert scans.meta["n_skipped"] == 0


@pytest.mark.shared
def test_every_radish_log_parses_completely(datasets_raw: Path) -> None:
    logs = sorted((datasets_raw / RADISH).glob("*.log.gz"))
    assert len(logs) == 13
    for log in logs:
        lines = _lines(log)
        flaser = [p for p in lines if p[0] == "FLASER"]
        scans = read_carmen(log)
        # counted from the file itself, independently of the reader
        assert len(scans) == len(flaser), log.name
        assert scans.meta["counts"]["FLASER"] == len(flaser)
        assert scans.meta["counts"].get("ODOM", 0) == sum(p[0] == "ODOM" for p in lines)
        n = int(flaser[0][1])
        assert scans.n_beams == n
        assert all(int(p[1]) == n for p in flaser)
        first, last = flaser[0], flaser[-1]
        raw = np.array([p[2 : 2 + n] for p in (first, last)], dtype=float)
        # the log's "no return" code (81.91, 81.83, 51.1x, 32.77 ...) reads as +inf
        code = scans.meta["max_range_code"]["front"]["value"]
        assert 30.0 < code <= raw.max() or code <= 81.91
        want = np.where(raw >= code, np.inf, raw)
        np.testing.assert_allclose(scans.ranges[[0, -1]], want)
        np.testing.assert_allclose(scans.poses[-1], np.array(last[2 + n : 5 + n], dtype=float))
        assert scans.timestamps[-1] == pytest.approx(float(last[8 + n]))
        # the layout: 180 degrees in front, beam 0 at -90 degrees
        assert math.degrees(scans.layout.angle_min) == pytest.approx(-90.0)
        step = 0.5 if n in (360, 361) else 1.0
        assert math.degrees(scans.layout.angle_increment) == pytest.approx(step)
        assert scans.range_max == pytest.approx(81.91)
        assert scans.meta["n_skipped"] == 0 and scans.meta["source"] == str(log)
        r = scans.ranges
        assert (np.isfinite(r) | np.isposinf(r)).all() and (r[np.isfinite(r)] < code).all()
        assert scans.meta["max_range_code"]["front"]["count"] == int(np.isposinf(r).sum())


@pytest.mark.shared
def test_robotlaser1_poses_come_from_vertex2(datasets_raw: Path) -> None:
    expected = {
        "fr079.log": (1464, 360),
        "intel-lab.log": (2672, 180),
        "mit-cscail.log": (1051, 361),
    }
    for name, (n_scans, n_beams) in expected.items():
        log = datasets_raw / FLIRT / name
        lines = _lines(log)
        lasers = [p for p in lines if p[0] == "ROBOTLASER1"]
        vertices = {int(p[1]): [float(v) for v in p[2:5]] for p in lines if p[0] == "VERTEX2"}
        scans = read_carmen(log)
        assert len(scans) == len(lasers) == n_scans
        assert scans.n_beams == n_beams
        assert scans.meta["pose_source"] == "VERTEX2"
        np.testing.assert_allclose(scans.poses, np.array([vertices[k] for k in range(n_scans)]))
        # the layout and range_max come from the line itself
        assert scans.layout.angle_min == pytest.approx(float(lasers[0][2]))
        assert scans.layout.angle_increment == pytest.approx(float(lasers[0][4]))
        assert scans.range_max == pytest.approx(float(lasers[0][5]))
        assert scans.timestamps[5] == pytest.approx(float(lasers[5][-3]))


# ----------------------------------------------------------------- synthetic logs
def _flaser(ranges: list[float], t: float, tag: str = "FLASER", pose=(1.0, 2.0, 0.5)) -> str:
    x, y, th = pose
    r = " ".join(f"{v:g}" for v in ranges)
    return f"{tag} {len(ranges)} {r} {x} {y} {th} {x} {y} {th} {t} host {t}\n"


def _robotlaser(ranges: list[float], t: float, tag: str = "ROBOTLASER1", rem: int = 0) -> str:
    n = len(ranges)
    r = " ".join(f"{v:g}" for v in ranges)
    rems = " ".join(["0.5"] * rem)
    head = f"{tag} 0 -1.570796 3.141593 {math.pi / n:.9f} 30.0 0.1 0 {n} {r} {rem} {rems} "
    return head + f"1 2 0.1 1 2 0.1 0 0 0 0 0 {t} host {t}\n"


def _write(tmp_path: Path, text: str, name: str = "x.log") -> Path:
    p = tmp_path / name
    if name.endswith(".gz"):
        with gzip.open(p, "wt") as fh:
            fh.write(text)
    else:
        p.write_text(text)
    return p


def test_param_layout_and_option(tmp_path: Path) -> None:
    text = "PARAM laser_front_laser_resolution 0.25 nohost 0\n" + _flaser([1.0] * 720, 1.0)
    scans = read_carmen(_write(tmp_path, text))
    assert scans.meta["layout_source"] == "PARAM"
    assert math.degrees(scans.layout.angle_increment) == pytest.approx(0.25)
    assert math.degrees(scans.layout.angle_min) == pytest.approx(-90.0)
    opt = read_carmen(_write(tmp_path, text), layout="-45:0.125")
    assert opt.meta["layout_source"] == "option"
    assert math.degrees(opt.layout.angle_min) == pytest.approx(-45.0)
    with pytest.raises(InputError, match="no default for 100 beams"):
        read_carmen(_write(tmp_path, _flaser([1.0] * 100, 0.0), "y.log"))
    assert parse_layout("-90:1", 100).n_beams == 100
    with pytest.raises(InputError, match="START:STEP"):
        parse_layout("ninety", 100)


def test_max_range_code(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    text = ""
    for k in range(40):
        r = rng.uniform(0.5, 20.0, 180)
        r[rng.random(180) < 0.1] = 81.91
        r[0] = 81.83
        text += _flaser(list(r), float(k))
    p = _write(tmp_path, text)
    scans = read_carmen(p)
    assert scans.meta["max_range_code"]["front"]["value"] == pytest.approx(81.83)
    assert np.isposinf(scans.ranges[:, 0]).all() and np.isfinite(scans.ranges).mean() > 0.8
    assert np.isfinite(read_carmen(p, max_range_code="off").ranges).all()
    explicit = read_carmen(p, max_range_code=20.0)
    assert (explicit.ranges[np.isfinite(explicit.ranges)] < 20.0).all()
    assert read_carmen(p, range_max=30.0).meta["max_range_code"] == {}  # the user decides
    # long readings that thin out are real: no code
    smooth = "".join(_flaser(list(rng.uniform(0.5, 40.0, 180)), float(k)) for k in range(40))
    assert read_carmen(_write(tmp_path, smooth, "s.log")).meta["max_range_code"] == {}
    with pytest.raises(InputError, match="max_range_code"):
        read_carmen(p, max_range_code="high")


def test_gzip_plain_and_robotlaser_remissions(tmp_path: Path) -> None:
    text = _robotlaser([1.0, 2.0, 3.0, 4.0], 1.0, rem=4) + _robotlaser([1.5] * 4, 2.0)
    with pytest.raises(TypeError, match="skipbad"):
        read_scans(_write(tmp_path, text), skipbad=True)
    assert len(read_scans(_write(tmp_path, text), topic="/scan", skip_bad=True)) == 2
    for name in ("a.log", "a.log.gz", "a.clf"):
        scans = read_scans(_write(tmp_path, text, name))
        assert len(scans) == 2
        np.testing.assert_allclose(scans.ranges[0], [1, 2, 3, 4])
        assert scans.range_max == 30.0 and scans.meta["pose_source"] == "ROBOTLASER1"
        np.testing.assert_allclose(scans.poses[0], [1, 2, 0.1])


def test_front_rear_merge(tmp_path: Path) -> None:
    text = ""
    for k in range(3):
        text += _flaser([1.0 + k] * 180, k * 0.2)
        text += _flaser([5.0 + k] * 180, k * 0.2 + 0.01, tag="RLASER")
    text += _flaser([9.0] * 180, 10.0, tag="RLASER")  # no front partner
    p = _write(tmp_path, text)
    merged = read_carmen(p, laser="merge")
    assert len(merged) == 3 and merged.n_beams == 360 and merged.layout.is_cyclic
    angles = np.degrees(merged.layout.angles)
    front = (angles >= -90) & (angles < 90)
    np.testing.assert_allclose(merged.ranges[1, front], 2.0)
    np.testing.assert_allclose(merged.ranges[1, ~front], 6.0)
    assert (
        merged.meta["n_skipped"] == 1 and "rear scan without" in merged.meta["skipped"][0]["reason"]
    )
    rear = read_carmen(p, laser="rear")
    assert len(rear) == 4
    assert math.degrees(rear.layout.angle_min) == pytest.approx(90.0)
    assert len(read_carmen(p)) == 3


def test_merge_of_361_beam_lasers_has_no_duplicate_beam(tmp_path: Path) -> None:
    text = _flaser([1.0] * 361, 0.0) + _flaser([2.0] * 361, 0.0, tag="RLASER")
    merged = read_carmen(_write(tmp_path, text), laser="merge")
    assert merged.n_beams == 720
    assert np.isfinite(merged.ranges).all()
    assert merged.ranges[0, 360] == 1.0  # +90 deg: front wins


def test_only_rear_asks_for_laser_option(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="try laser='rear'"):
        read_carmen(_write(tmp_path, _flaser([1.0] * 180, 0.0, tag="RLASER")))


def test_rawlaser_gets_odometry_poses(tmp_path: Path) -> None:
    raw = "RAWLASER1 0 -1.570796 3.141593 0.785398 20.0 0.1 0 4 1 2 3 4 2 0.5 0.5 1.0 host 1.0\n"
    text = "ODOM 0 0 0 0 0 0 0.0 h 0\nODOM 2 2 0 0 0 0 2.0 h 2\n" + raw
    scans = read_carmen(_write(tmp_path, text))
    np.testing.assert_allclose(scans.ranges, [[1, 2, 3, 4]])
    assert scans.range_max == 20.0 and scans.meta["message"] == "RAWLASER1"
    np.testing.assert_allclose(scans.poses, [[1.0, 1.0, 0.0]])
    both = read_carmen(_write(tmp_path, text + _flaser([1.0] * 180, 1.0), "b.log"))
    assert both.meta["message"] == "FLASER" and both.meta["ignored"]["RAWLASER1"] == 1


def test_odom_poses_when_lines_carry_none(tmp_path: Path) -> None:
    text = "ODOM 0 0 0 0 0 0 0.0 h 0\nODOM 2 0 0 0 0 0 2.0 h 2\n"
    text += _flaser([1.0] * 180, 1.0, pose=(0, 0, 0))
    scans = read_carmen(_write(tmp_path, text))
    assert scans.meta["pose_source"] == "ODOM (interpolated)"
    np.testing.assert_allclose(scans.poses[0], [1.0, 0.0, 0.0])


@pytest.mark.parametrize(
    ("line", "match"),
    [
        ("FLASER 180 1 2 3\n", "truncated line"),
        (_flaser([1.0] * 180, 1.0).replace(" host ", " host extra "), "needs 191 fields, got 192"),
        (_flaser([1.0] * 180, 1.0).replace("FLASER 180 1 1", "FLASER 180 1 abc", 1), "abc"),
        ("FLASER x\n", "expected a whole number"),
        (_flaser([1.0] * 180, 1.0).replace("FLASER 180 1 1", "FLASER 180 1 -1", 1), "negative"),
        ("ODOM 1 2\n", "ODOM"),
        (_robotlaser([1.0] * 4, 1.0)[:60] + "\n", "truncated line"),
        ("VERTEX2 0 1 2\n", "VERTEX2"),
    ],
)
def test_bad_lines_name_the_line(tmp_path: Path, line: str, match: str) -> None:
    good = _flaser([1.0] * 180, 0.0)
    p = _write(tmp_path, good + line + good)
    with pytest.raises(InputError, match=match) as info:
        read_carmen(p)
    assert info.value.line == 2 and info.value.path == str(p)
    skipped = read_carmen(p, skip_bad=True)
    assert len(skipped) == 2
    assert skipped.meta["n_skipped"] == 1 and skipped.meta["skipped"][0]["line"] == 2


def test_beam_count_change_mid_log(tmp_path: Path) -> None:
    text = _flaser([1.0] * 180, 0.0) * 3 + _flaser([1.0] * 360, 1.0) + _flaser([1.0] * 180, 2.0)
    p = _write(tmp_path, text)
    with pytest.raises(InputError, match="360 beams, but the scans before it have 180") as info:
        read_carmen(p)
    assert info.value.line == 4
    scans = read_carmen(p, skip_bad=True)
    assert len(scans) == 4 and scans.meta["skipped"] == [
        {"line": 4, "reason": "FLASER with 360 beams; most scans have 180 beams"}
    ]


def test_empty_no_scans_and_corrupt_gzip(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="empty file"):
        read_carmen(_write(tmp_path, ""))
    with pytest.raises(InputError, match="no front laser scans"):
        read_carmen(_write(tmp_path, "# only a comment\nODOM 0 0 0 0 0 0 0 h 0\n"))
    p = _write(tmp_path, _flaser([1.0] * 180, 0.0) * 200, "c.log.gz")
    data = p.read_bytes()
    (tmp_path / "cut.log.gz").write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match="gzip"):
        read_carmen(tmp_path / "cut.log.gz")
    broken = bytearray(data)
    broken[40:60] = b"\x00" * 20
    (tmp_path / "bad.log.gz").write_bytes(bytes(broken))
    with pytest.raises(InputError):
        read_carmen(tmp_path / "bad.log.gz")
    with pytest.raises(InputError, match="no such file"):
        read_carmen(tmp_path / "missing.log")


_tokens = st.one_of(
    st.sampled_from(["FLASER", "RLASER", "ROBOTLASER1", "ODOM", "VERTEX2", "EDGE2", "PARAM"]),
    st.integers(-5, 400).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(alphabet="0123456789.-+eE nainf#x", max_size=8),
)


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    lines=st.lists(st.lists(_tokens, min_size=1, max_size=30), min_size=0, max_size=6),
    keep=st.booleans(),
    skip=st.booleans(),
)
def test_malformed_lines_raise_only_input_error(
    tmp_path: Path, lines: list[list[str]], keep: bool, skip: bool
) -> None:
    good = _flaser([1.0] * 180, 0.0) if keep else ""
    p = tmp_path / "h.log"
    p.write_text(good + "".join(" ".join(t) + "\n" for t in lines) + good)
    try:
        scans = read_carmen(p, skip_bad=skip)
    except InputError:
        return
    assert len(scans) >= 1
    assert np.isfinite(scans.timestamps).all()
