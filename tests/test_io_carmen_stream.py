"""The streaming CARMEN reader: the real logs read exactly as before, in chunks too; bounded
lines and messages."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from placelab.io import MAX_LINE_BYTES, InputError, iter_carmen_chunks, read_carmen
from placelab.io._tokenize import tokenize
from placelab.scan import ScanSet

# Scan counts of the logs in ../shared (their SOURCE.md tables, docs/io.md), and digests of
# the ranges / timestamps / poses as the line-by-line reader that came before the streaming
# one read them (sha256 of the float64 bytes, first 16 hex digits).
PINNED = [
    ("acapulco-corrected.log.gz", 861, 181, "b2e6b1ee459f44b5", "4003ec486249c752", "b6fb10ef59043809"),  # noqa: E501
    ("aces-corrected.log.gz", 440, 180, "f6afc832e626652b", "95c1f05281c71c42", "4b7ab30945dec287"),
    ("belgioioso-corrected.log.gz", 395, 361, "fe1c4816f1fddd04", "ee4199c16fc0e79e", "ac8daff162182f73"),  # noqa: E501
    ("csail-corrected.log.gz", 406, 361, "d066885d2e58da7e", "e29b34e68e3ac2ee", "2bb0481b25f92bc3"),  # noqa: E501
    ("edmonton-corrected.log.gz", 340, 180, "6953a5cffa9ae669", "be08be83c5331a0c", "4a172318e6a10275"),  # noqa: E501
    ("fhw-corrected.log.gz", 488, 180, "41e6c59f96f2182a", "06f701ae17552245", "3531bf8b46106768"),
    ("freiburg-079-corrected.log.gz", 4791, 360, "2518b320195508b5", "1a6f1bf3f15f594f", "eb0bb5c6954842d8"),  # noqa: E501
    ("freiburg-101-corrected.log.gz", 292, 360, "861867a7785ba06a", "5bb9eef59c6107f5", "1befb016e6af7ebd"),  # noqa: E501
    ("freiburg-campus-corrected.log.gz", 2008, 360, "cf9e7d169ef614ab", "fbb0f88bfd2651da", "f8fdb1bcbd10b7e0"),  # noqa: E501
    ("infinite-corridor-corrected.log.gz", 1941, 180, "324c11eb033f326a", "311cc98a6ca49f81", "094dd942664d3a4a"),  # noqa: E501
    ("intel-corrected.log.gz", 910, 180, "94bbbef275467e7c", "17f57cbc00e39ac9", "a7d32370ac68053e"),  # noqa: E501
    ("orebro-corrected.log.gz", 237, 181, "8d8a02d5bb880287", "43a994de8e61bfab", "2f03559f3950cbcb"),  # noqa: E501
    ("seattle-corrected.log.gz", 241, 361, "c3568c3cd0d144c3", "3e7e0c529f0aa457", "9ce01419d34eb00d"),  # noqa: E501
    ("fr079.log", 1464, 360, "cd62196322b4c06e", "0c3e6127bcaa4cc9", "74bc4bbfe3acbb76"),
    ("intel-lab.log", 2672, 180, "9c3bc9a4582d4d3a", "a2bbb9c781c1fe36", "0489f1fbe6aac773"),
    ("mit-cscail.log", 1051, 361, "80790e7b595c2c7b", "6f997f6dbcddc6ee", "806b0c423c5675b4"),
]  # fmt: skip


def _digest(a: np.ndarray | None) -> str:
    assert a is not None
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:16]


def _log(datasets_raw: Path, name: str) -> Path:
    folder = "flirtlib-robotlaser1-logs" if name.endswith(".log") else "radish-carmen-corrected"
    return datasets_raw / folder / name


@pytest.mark.shared
@pytest.mark.parametrize(("name", "n", "beams", "ranges", "times", "poses"), PINNED)
def test_real_logs_read_as_before(
    datasets_raw: Path, name: str, n: int, beams: int, ranges: str, times: str, poses: str
) -> None:
    scans = read_carmen(_log(datasets_raw, name))
    assert (len(scans), scans.n_beams, scans.meta["n_skipped"]) == (n, beams, 0)
    assert _digest(scans.ranges) == ranges
    assert _digest(scans.timestamps) == times
    assert _digest(scans.poses) == poses
    np.testing.assert_array_equal(scans.record_index, np.arange(n))


@pytest.mark.shared
@pytest.mark.parametrize(
    "name", ["intel-corrected.log.gz", "fr079.log", "seattle-corrected.log.gz"]
)
def test_chunks_equal_the_whole_read(datasets_raw: Path, name: str) -> None:
    path = _log(datasets_raw, name)
    whole = read_carmen(path)
    chunks = list(iter_carmen_chunks(path, chunk=200))
    assert [len(c) for c in chunks[:-1]] == [200] * (len(chunks) - 1)
    assert [c.meta["chunk"] for c in chunks] == list(range(len(chunks)))
    joined = ScanSet.concat(chunks, same_input=True)
    np.testing.assert_array_equal(joined.ranges, whole.ranges)
    np.testing.assert_array_equal(joined.poses, whole.poses)
    np.testing.assert_array_equal(joined.timestamps, whole.timestamps)
    np.testing.assert_array_equal(joined.record_index, whole.record_index)
    assert joined.layout == whole.layout and joined.range_max == whole.range_max
    assert {k: v for k, v in chunks[0].meta.items() if k != "chunk"} == whole.meta


def _flaser(ranges: list[float], t: float) -> str:
    r = " ".join(f"{v:g}" for v in ranges)
    return f"FLASER {len(ranges)} {r} 1 2 0.5 1 2 0.5 {t} host {t}\n"


def test_chunks_with_bad_lines_and_odometry_poses(tmp_path: Path) -> None:
    lines = []
    for k in range(50):
        lines.append(f"ODOM {0.1 * k} 0 0 0 0 0 {k - 0.05} host 0\n")
        zero_pose = _flaser([1.0 + k] * 180, float(k)).replace(" 1 2 0.5 1 2 0.5 ", " 0 " * 6)
        lines.append(zero_pose.replace("  ", " "))
        if k % 7 == 3:
            lines.append("FLASER 180 1 2 oops\n")
    lines.append(_flaser([1.0] * 181, 99.0))  # a beam count most scans do not have
    p = tmp_path / "odd.log"
    p.write_text("".join(lines))
    whole = read_carmen(p, skip_bad=True)
    assert whole.meta["pose_source"] == "ODOM (interpolated)"
    joined = ScanSet.concat(list(iter_carmen_chunks(p, chunk=7, skip_bad=True)), same_input=True)
    np.testing.assert_array_equal(joined.ranges, whole.ranges)
    np.testing.assert_array_equal(joined.poses, whole.poses)
    assert whole.meta["n_skipped"] == 8
    with pytest.raises(InputError, match=r"line 9: truncated line\? FLASER with 180 readings"):
        next(iter_carmen_chunks(p))


def test_a_line_over_the_bound_is_a_bad_record_not_memory(tmp_path: Path) -> None:
    p = tmp_path / "long.log"
    with p.open("w") as fh:
        fh.write(_flaser([1.0] * 180, 1.0))
        fh.write("FLASER 180 " + "1.5 " * (MAX_LINE_BYTES // 2) + "\n")  # 2 MB on one line
        fh.write(_flaser([2.0] * 180, 2.0))
        fh.write("x" * (3 * MAX_LINE_BYTES))  # and a last one without a newline
    bound = rf"line 2: line of \d+ bytes; lines longer than {MAX_LINE_BYTES}"
    with pytest.raises(InputError, match=bound):
        read_carmen(p)
    scans = read_carmen(p, skip_bad=True)
    assert len(scans) == 2 and [d["line"] for d in scans.meta["skipped"]] == [2, 4]
    assert all(len(d["reason"]) < 200 for d in scans.meta["skipped"])


def test_junk_tags_are_bounded_in_meta_and_messages(tmp_path: Path) -> None:
    p = tmp_path / "junk.log"
    p.write_text("".join(f"JUNK{k}{'y' * 500} 1 2 3\n" for k in range(5000)))
    with pytest.raises(InputError) as exc:
        read_carmen(p)
    assert len(str(exc.value)) < 1000 and "more type(s)" in str(exc.value)
    p.write_text(p.read_text() + _flaser([1.0] * 180, 1.0))
    scans = read_carmen(p)
    assert len(scans.meta["counts"]) <= 22 and sum(scans.meta["ignored"].values()) == 5000
    assert all(len(k) <= 40 for k in scans.meta["counts"])


def test_messages_quote_numbers_plainly(tmp_path: Path) -> None:
    p = tmp_path / "neg.log"
    p.write_text(_flaser([1.0, -1.5, 2.0], 1.0))
    with pytest.raises(InputError, match=r"negative range -1\.5 m at beam 1") as exc:
        read_carmen(p, layout="-1:1")
    assert "np.float64" not in str(exc.value)


@pytest.mark.parametrize(
    "token",
    ["0", "-0", "1.65", "2.85e-05", "81.91", "0.00123601", "1e22", "1e23", "9007199254740993",
     "123456789012345678901", ".5", "5.", "-.25", "1E+3"],
)  # fmt: skip
def test_tokenizer_values_are_exactly_float(token: str) -> None:
    *_, vals, status, _slow = tokenize(f"X {token}\n".encode())
    if status[1]:
        assert vals[1] == float(token) and np.signbit(vals[1]) == np.signbit(float(token))
    else:  # left to the exact parser
        assert np.isnan(vals[1])


def test_arrays_grow_when_the_log_gets_denser(tmp_path: Path) -> None:
    """The whole read preallocates from the first block's density; a log whose scans come
    later than that (here after 4 MB of odometry) grows its arrays and loses nothing."""
    p = tmp_path / "dense-later.log"
    odom = "".join(f"ODOM {k * 1e-3:.3f} 0 0 0 0 0 {k * 1e-3:.3f} host 0\n" for k in range(90_000))
    scans = "".join(_flaser([1.0 + 0.001 * k] * 180, 100.0 + k) for k in range(3000))
    p.write_text(_flaser([5.0] * 180, 99.0) + odom + scans)
    got = read_carmen(p)
    assert len(got) == 3001
    np.testing.assert_allclose(got.timestamps, [99.0] + [100.0 + k for k in range(3000)])
    np.testing.assert_allclose(got.ranges[1:, 0], 1.0 + 0.001 * np.arange(3000))
    joined = ScanSet.concat(list(iter_carmen_chunks(p, chunk=1000)), same_input=True)
    np.testing.assert_array_equal(joined.ranges, got.ranges)


def test_iter_scans_streams_carmen_and_slices_the_rest(tmp_path: Path) -> None:
    from placelab.io import iter_scans, write_scanset

    p = tmp_path / "x.log"
    p.write_text("".join(_flaser([1.0 + k] * 180, float(k)) for k in range(25)))
    chunks = list(iter_scans(p, chunk=10, skip_bad=True, topic="/ignored"))
    assert [len(c) for c in chunks] == [10, 10, 5]
    whole = read_carmen(p)
    npz = write_scanset(whole, tmp_path / "x.npz")
    parts = list(iter_scans(npz, chunk=10))
    assert [c.meta["chunk"] for c in parts] == [0, 1, 2]
    np.testing.assert_array_equal(ScanSet.concat(parts, same_input=True).ranges, whole.ranges)
    with pytest.raises(TypeError, match="unknown option"):
        next(iter_scans(p, bogus=1))
