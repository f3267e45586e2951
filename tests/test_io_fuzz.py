"""Hostile input for every reader: no traceback, only placelab's own errors, exact skip counts,
and every kept scan keeps its own label and timestamp.

The corpus is written by the tests: CARMEN logs with injected bad lines (hypothesis chooses
which and where), arbitrary bytes, ROS 1 bags written with rosbags (odd layouts, inverted
range limits, negative ranges, undecodable messages), label CSVs and tampered scan-set files.
"""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from placelab.exceptions import PlacelabError
from placelab.io import (
    InputError,
    apply_label_csv,
    iter_carmen_chunks,
    read_carmen,
    read_rosbag,
    read_scans,
    read_scanset,
    write_scanset,
)
from placelab.scan import BeamLayout, ScanSet

FUZZ = settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
N_BEAMS = 8


def _only_placelab_errors(fn: Any, *args: Any, **kw: Any) -> Any:
    """Call ``fn``; a PlacelabError is fine (returned), anything else fails the test."""
    try:
        return fn(*args, **kw)
    except PlacelabError as exc:
        assert len(str(exc)) < 2000, "an error message must stay short"
        return exc


# ----------------------------------------------------------------- CARMEN
def _good(k: int) -> str:
    r = " ".join(f"{1.0 + 0.01 * k + 0.1 * b:.2f}" for b in range(N_BEAMS))
    t = 100.0 + k
    return f"FLASER {N_BEAMS} {r} {k * 0.1} 1 0.5 0 0 0 {t:.3f} host {t:.3f}\n"


#: Bad lines: (text, is it a record of the scan message type, i.e. does it take an index?)
BAD_LINES = {
    "truncated": ("FLASER 8 1.0 2.0\n", True),
    "count not a number": ("FLASER eight 1 2 3 4 5 6 7 8 0 0 0 0 0 0 1 h 1\n", True),
    "range not a number": (
        "FLASER 8 1 2 x 4 5 6 7 8 0 0 0 0 0 0 1 h 1\n",
        True,
    ),
    "negative range": ("FLASER 8 1 2 -3 4 5 6 7 8 0 0 0 0 0 0 1 h 1\n", True),
    "timestamp inf": ("FLASER 8 1 2 3 4 5 6 7 8 0 0 0 0 0 0 inf h 1\n", True),
    "other beam count": ("FLASER 3 1 2 3 0 0 0 0 0 0 1 h 1\n", True),
    "zero readings": ("FLASER 0 0 0 0 0 0 0 1 h 1\n", True),
    "bad odom": ("ODOM 1 2 three 0 0 0 1 h 1\n", False),
    "short odom": ("ODOM 1 2\n", False),
    "short param": ("PARAM laser_front_laser_resolution\n", False),
}
HARMLESS = ["# a comment\n", "\n", "NEFF 10\n", "SYNC 1 2 3\n", "   \t \n"]


@st.composite
def carmen_logs(draw: Any) -> tuple[str, list[int], list[int], int, int]:
    """A log: good FLASER lines with bad and harmless lines injected.

    Returns (text, indices of the good scans among the FLASER records, their numbers,
    bad lines injected, FLASER records)."""
    n_good = draw(st.integers(3, 30))
    events: list[tuple[str, str | None]] = [("good", None)] * n_good
    bad = draw(st.lists(st.sampled_from(sorted(BAD_LINES)), max_size=8))
    # the odd beam count must stay a minority
    bad = [b for b in bad if b != "other beam count"] + [
        b for b in bad if b == "other beam count"
    ][: max(0, n_good // 2 - 1)]
    events += [("bad", b) for b in bad]
    events += [("harmless", h) for h in draw(st.lists(st.sampled_from(HARMLESS), max_size=5))]
    order = draw(st.permutations(events))
    lines, good_records, good_numbers = [], [], []
    record = 0
    k = 0
    for kind, what in order:
        if kind == "good":
            lines.append(_good(k))
            good_records.append(record)
            good_numbers.append(k)
            record += 1
            k += 1
        elif kind == "bad":
            assert what is not None
            text, is_record = BAD_LINES[what]
            lines.append(text)
            record += is_record
        else:
            assert what is not None
            lines.append(what)
    head = "PARAM laser_front_laser_resolution 1.0 nohost 0\n"  # the layout of 8 beams
    return head + "".join(lines), good_records, good_numbers, len(bad), record


@FUZZ
@given(log=carmen_logs(), gz=st.booleans())
def test_carmen_skip_counts_labels_and_times(
    tmp_path_factory: pytest.TempPathFactory,
    log: tuple[str, list[int], list[int], int, int],
    gz: bool,
) -> None:
    text, good_records, good_numbers, n_bad, n_records = log
    folder = tmp_path_factory.mktemp("carmen")
    path = folder / ("fuzz.log.gz" if gz else "fuzz.log")
    if gz:
        with gzip.open(path, "wt") as fh:
            fh.write(text)
    else:
        path.write_text(text)
    strict = _only_placelab_errors(read_carmen, path)
    assert isinstance(strict, InputError) == (n_bad > 0)
    scans = read_carmen(path, skip_bad=True)
    assert scans.meta["n_skipped"] == n_bad
    assert len(scans) == len(good_numbers)
    np.testing.assert_array_equal(scans.record_index, good_records)
    np.testing.assert_allclose(scans.timestamps, [100.0 + k for k in good_numbers])
    assert scans.n_records == n_records
    # an index-only label file: each record labelled by its own number
    csv = folder / "labels.csv"
    csv.write_text("scan_index,label\n" + "".join(f"{i},c{i % 3}\n" for i in range(n_records)))
    labelled = apply_label_csv(scans, csv)
    assert labelled.label_names.tolist() == [f"c{i % 3}" for i in good_records]
    # the chunked reader agrees
    chunks = list(iter_carmen_chunks(path, chunk=4, skip_bad=True))
    joined = ScanSet.concat(chunks, same_input=True)
    np.testing.assert_array_equal(joined.ranges, scans.ranges)
    np.testing.assert_array_equal(joined.record_index, scans.record_index)


@FUZZ
@given(data=st.binary(max_size=3000), head=st.sampled_from([b"", b"FLASER 8 ", b"ROBOTLASER1 0 "]))
def test_carmen_arbitrary_bytes(
    tmp_path_factory: pytest.TempPathFactory, data: bytes, head: bytes
) -> None:
    path = tmp_path_factory.mktemp("bytes") / "junk.log"
    path.write_bytes(head + data)
    for skip in (False, True):
        got = _only_placelab_errors(read_carmen, path, skip_bad=skip)
        assert isinstance(got, ScanSet | PlacelabError)
        if isinstance(got, ScanSet):
            assert got.meta["n_skipped"] == len(got.meta["skipped"])


@FUZZ
@given(
    tokens=st.lists(
        st.one_of(
            st.floats(allow_nan=True, allow_infinity=True).map(repr),
            st.integers(-5, 400).map(str),
            st.sampled_from(["x", "nan", "-inf", "1e999", "0x10", "1_0", "", "#"]),
        ),
        max_size=40,
    ),
    tag=st.sampled_from(["FLASER", "RLASER", "ROBOTLASER1", "RAWLASER1", "ODOM", "VERTEX2",
                         "EDGE2", "PARAM"]),
)  # fmt: skip
def test_carmen_tokens_of_known_messages(
    tmp_path_factory: pytest.TempPathFactory, tokens: list[str], tag: str
) -> None:
    path = tmp_path_factory.mktemp("tokens") / "t.log"
    path.write_text(f"{_good(0)}{tag} {' '.join(tokens)}\n{_good(1)}")
    got = _only_placelab_errors(read_carmen, path, skip_bad=True)
    assert isinstance(got, ScanSet | PlacelabError)


_GZ_HEAD = "PARAM laser_front_laser_resolution 1.0 nohost 0\n"


@FUZZ
@given(n=st.integers(1, 60), where=st.floats(0.0, 1.0), members=st.integers(1, 3))
@example(n=25, where=0.517578125, members=2)  # cut exactly where the first member ends
def test_carmen_gzip_cut_short_keeps_every_complete_line(
    tmp_path_factory: pytest.TempPathFactory, n: int, where: float, members: int
) -> None:
    """A gzip log cut at any byte: the scans of every line that decompresses whole are kept,
    the damage is one bad record naming the last complete line; without skip_bad the error
    names it too."""
    import zlib

    text = (_GZ_HEAD + "".join(_good(k) for k in range(n))).encode()
    step = -(-len(text) // members)
    whole = b"".join(gzip.compress(text[i : i + step]) for i in range(0, len(text), step))
    cut = 2 + int(where * (len(whole) - 3))  # from just the magic bytes to all but one byte
    path = tmp_path_factory.mktemp("cut") / "cut.log.gz"
    path.write_bytes(whole[:cut])
    readable = b""  # what the stream holds before the cut, member after member
    rest = whole[:cut]
    while rest:
        d = zlib.decompressobj(31)
        readable += d.decompress(rest)
        rest = d.unused_data if d.eof else b""
    last = readable.count(b"\n")  # the last complete line
    strict = _only_placelab_errors(read_carmen, path)
    assert isinstance(strict, InputError)
    if last >= 2:  # at least one scan line before the cut
        # a cut inside a line's text says so as a sentence of its own ("... cut short? The
        # last complete line ..."), a cut in the gzip stream in the damage message
        text = str(strict).lower()
        assert strict.line == last + 1 and f"the last complete line is line {last}" in text
    got = _only_placelab_errors(read_carmen, path, skip_bad=True)
    if last < 2:  # no scan line whole: the error says the file was cut (in the stream or a line)
        msg = str(got).lower()
        assert isinstance(got, InputError) and ("damage" in msg or "cut short" in msg)
        return
    assert isinstance(got, ScanSet)
    assert len(got) == last - 1 and got.meta["n_skipped"] == 1
    np.testing.assert_allclose(got.timestamps, [100.0 + k for k in range(last - 1)])
    item = got.meta["skipped"][0]
    # cut in the gzip stream, or inside the text of the line after the last complete one
    reason = item["reason"].lower()
    assert item["line"] == last + 1 and ("truncated gzip stream" in reason or "cut short" in reason)
    if "truncated gzip stream" in reason:
        assert got.meta["stream_damage"]["last_line"] == last
    else:
        # cut exactly at the end of a gzip member: the stream is whole, its text ends inside
        # a line, which is the one bad record (no stream damage to report)
        assert "stream_damage" not in got.meta
    chunks = list(iter_carmen_chunks(path, chunk=7, skip_bad=True))
    np.testing.assert_array_equal(ScanSet.concat(chunks, same_input=True).ranges, got.ranges)


@FUZZ
@given(at=st.floats(0.0, 1.0), xor=st.integers(1, 255), width=st.integers(1, 40))
def test_carmen_gzip_corrupt_bytes(
    tmp_path_factory: pytest.TempPathFactory, at: float, xor: int, width: int
) -> None:
    """Flipped bytes in a gzip log: placelab's own errors only; with skip_bad what is kept
    is a prefix of the log's scans (plus at most what the damage garbled into a valid line)
    and the damage is reported."""
    n = 40
    raw = bytearray(gzip.compress((_GZ_HEAD + "".join(_good(k) for k in range(n))).encode()))
    lo = int(at * (len(raw) - 1))
    for i in range(lo, min(lo + width, len(raw))):
        raw[i] ^= xor
    path = tmp_path_factory.mktemp("flip") / "flip.log.gz"
    path.write_bytes(bytes(raw))
    assert isinstance(_only_placelab_errors(read_carmen, path), ScanSet | PlacelabError)
    got = _only_placelab_errors(read_carmen, path, skip_bad=True)
    if isinstance(got, ScanSet):
        assert got.meta["n_skipped"] == len(got.meta["skipped"])
        if "stream_damage" in got.meta:
            assert any("gzip stream" in d["reason"] for d in got.meta["skipped"])


@FUZZ
@given(n=st.integers(1, 20), where=st.floats(0.0, 1.0))
def test_carmen_plain_log_cut_mid_line(
    tmp_path_factory: pytest.TempPathFactory, n: int, where: float
) -> None:
    text = _GZ_HEAD + "".join(_good(k) for k in range(n))
    cut = len(_GZ_HEAD) + int(where * (len(text) - len(_GZ_HEAD) - 1)) + 1
    path = tmp_path_factory.mktemp("plain") / "cut.log"
    path.write_text(text[:cut])
    complete = text[:cut].count("\n")  # lines that end with their newline
    got = _only_placelab_errors(read_carmen, path, skip_bad=True)
    if isinstance(got, InputError):  # nothing but the PARAM line and a broken first scan
        assert complete <= 1
        return
    # the open last line is a bad record, or (cut in its last field) still a whole scan
    assert len(got) in (complete - 1, complete)
    for item in got.meta["skipped"]:
        assert item["line"] == complete + 1
        assert f"the file ends in this line (no newline after it): cut short? The last " \
            f"complete line is line {complete}" in item["reason"]


HOSTILE_FILES = {
    "empty.log": b"",
    "blank.log": b"\n\n\n",
    "nul.log": b"\x00" * 5000,
    "half.gz": gzip.compress(_good(0).encode() * 200)[:300],
    "fake.gz": b"\x1f\x8bnot gzip at all",
    "utf16.log": _good(0).encode("utf-16"),
    "crlf.log": _good(0).replace("\n", "\r\n").encode() * 3,
    "not-a-bag.bag": b"#ROSBAG V2.0\n" + b"\x00" * 100,
    "text.npz": b"hello",
    "zip.npz": b"PK\x05\x06" + b"\x00" * 18,
}


@pytest.mark.parametrize("name", sorted(HOSTILE_FILES))
def test_hostile_files(tmp_path: Path, name: str) -> None:
    path = tmp_path / name
    path.write_bytes(HOSTILE_FILES[name])
    for skip in (False, True):
        opts = {} if name.endswith(".npz") else {"skip_bad": skip}
        got = _only_placelab_errors(read_scans, path, **opts)
        assert isinstance(got, ScanSet | PlacelabError)


def test_folders_and_missing_paths(tmp_path: Path) -> None:
    (tmp_path / "dir.log").mkdir()
    for p in (tmp_path / "dir.log", tmp_path / "missing.log", tmp_path / "missing.npz"):
        assert isinstance(_only_placelab_errors(read_scans, p), InputError)


@pytest.mark.slow
def test_carmen_huge_line_is_bounded(tmp_path: Path) -> None:
    import resource

    path = tmp_path / "huge.log"
    with path.open("w") as fh:
        fh.write(_good(0))
        chunk = "1.5 " * 250_000
        fh.write("FLASER 50000000 ")
        for _ in range(200):  # a 200 MB line
            fh.write(chunk)
        fh.write("\n" + _good(1))
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    scans = read_carmen(path, skip_bad=True, layout="-90:1")
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert len(scans) == 2 and scans.meta["n_skipped"] == 1
    assert grown_mb < 100


# ----------------------------------------------------------------- bags
@pytest.fixture(scope="module")
def bag_writer() -> Any:
    from test_io_rosbag import write_scan_bag

    return write_scan_bag


BAG_BAD = {
    "odd layout": {"n": 91},
    "inverted limits": {"range_min": 5.0, "range_max": 1.0},
    "nan limit": {"range_max": math.nan},
    "negative range": {"ranges": -np.ones(90)},
    "zero increment": {"angle_increment": 0.0},
    "undecodable": {"raw": b"\x00\x01\x02"},
}


@settings(FUZZ, max_examples=12)
@given(
    n_good=st.integers(3, 12),
    bad=st.lists(st.sampled_from(sorted(BAG_BAD)), max_size=4),
    data=st.data(),
)
def test_bag_skip_counts_and_times(
    tmp_path_factory: pytest.TempPathFactory,
    bag_writer: Any,
    n_good: int,
    bad: list[str],
    data: Any,
) -> None:
    specs: list[dict[str, Any]] = [{}] * n_good
    for b in bad:
        specs.insert(data.draw(st.integers(0, len(specs))), BAG_BAD[b])
    path = bag_writer(tmp_path_factory.mktemp("bag") / "fuzz.bag", specs)
    strict = _only_placelab_errors(read_rosbag, path)
    assert isinstance(strict, InputError) == bool(bad)
    scans = read_rosbag(path, skip_bad=True)
    good = [k for k, s in enumerate(specs) if not s]
    assert scans.meta["n_skipped"] == len(bad)
    np.testing.assert_array_equal(scans.record_index, good)
    np.testing.assert_allclose(scans.timestamps, [10.0 + 0.1 * k for k in good], atol=1e-6)
    assert scans.layout.matches(BeamLayout(-math.pi / 2, math.pi / 90, 90))


@settings(FUZZ, max_examples=15)
@given(cut=st.integers(0, 4000), flip=st.integers(0, 4000))
def test_damaged_bag_bytes(
    tmp_path_factory: pytest.TempPathFactory, bag_writer: Any, cut: int, flip: int
) -> None:
    folder = tmp_path_factory.mktemp("damaged")
    good = bag_writer(folder / "good.bag", [{}] * 5)
    raw = bytearray(good.read_bytes())
    if raw:
        raw[flip % len(raw)] ^= 0xFF
    bad = folder / "bad.bag"
    bad.write_bytes(bytes(raw[: max(13, len(raw) - cut)]))
    for skip in (False, True):
        got = _only_placelab_errors(read_rosbag, bad, skip_bad=skip)
        assert isinstance(got, ScanSet | PlacelabError)


# ----------------------------------------------------------------- label CSVs
def _scans(m: int = 5) -> ScanSet:
    return ScanSet(np.ones((m, 4)), BeamLayout.from_fov(180.0, 4), range_max=10.0,
                   timestamps=10.0 + np.arange(m))  # fmt: skip


@FUZZ
@given(text=st.text(max_size=400), bom=st.booleans())
def test_label_csv_arbitrary_text(
    tmp_path_factory: pytest.TempPathFactory, text: str, bom: bool
) -> None:
    path = tmp_path_factory.mktemp("csv") / "labels.csv"
    path.write_bytes(("\ufeff" if bom else "").encode() + text.encode("utf-8", "surrogatepass"))
    got = _only_placelab_errors(apply_label_csv, _scans(), path)
    assert isinstance(got, ScanSet | PlacelabError)


@FUZZ
@given(
    rows=st.lists(
        st.tuples(st.integers(-2, 7), st.sampled_from(["room", "corridor", "", "unknown"])),
        max_size=12,
    ),
    sep=st.sampled_from([",", ";", "\t"]),
)
def test_label_csv_rows_keep_their_scan(
    tmp_path_factory: pytest.TempPathFactory, rows: list[tuple[int, str]], sep: str
) -> None:
    scans = _scans(5).select([0, 2, 3, 4])  # record 1 was skipped by a reader
    path = tmp_path_factory.mktemp("rows") / "labels.csv"
    path.write_text(f"scan_index{sep}label\n" + "".join(f"{i}{sep}{lab}\n" for i, lab in rows))
    got = _only_placelab_errors(apply_label_csv, scans, path)
    if isinstance(got, ScanSet):
        want: dict[int, str] = {}
        for i, lab in rows:
            want[i] = "" if lab == "unknown" else lab
        assert got.label_names.tolist() == [want.get(r, "") for r in (0, 2, 3, 4)]


_KNOWN_COLUMNS = {"scan_index", "timestamp", "label"}


@FUZZ
@given(
    names=st.lists(
        st.one_of(
            st.sampled_from(["idx", "index", "scan", "place", "class", "time", "t", "x", "id"]),
            st.from_regex(r"[a-z_]{1,12}", fullmatch=True),
        ),
        min_size=1,
        max_size=5,
    ),
)
def test_label_csv_wrong_header_is_an_error(
    tmp_path_factory: pytest.TempPathFactory, names: list[str]
) -> None:
    """A header without the names placelab reads (scan_index or timestamp, and label) is an
    error at line 1 naming the columns found and the ones expected, never a silent guess."""
    if "label" in names and _KNOWN_COLUMNS & set(names) - {"label"}:
        return  # a header placelab reads
    path = tmp_path_factory.mktemp("head") / "labels.csv"
    path.write_text(",".join(names) + "\n" + "".join(f"{i},room\n" for i in range(3)))
    got = _only_placelab_errors(apply_label_csv, _scans(), path)
    assert isinstance(got, InputError) and got.line == 1
    assert f"columns {names[0]!r}" in str(got)
    assert "expected a column scan_index or timestamp, and a column label" in str(got)


# ----------------------------------------------------------------- scan sets
JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-3, 10**6) | st.floats() | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=6,
)


@FUZZ
@given(
    key=st.sampled_from(["layout", "range_min", "range_max", "class_names", "has_poses", "meta",
                         "n_records", "version", "format", "layout.angle_min", "layout.n_beams",
                         "layout.angle_increment"]),
    value=JSON_VALUES,
    member=st.sampled_from([None, "ranges", "labels", "runs", "timestamps", "record_index"]),
    dtype=st.sampled_from(["U3", "f8", "i8", "bool", "complex128"]),
)  # fmt: skip
def test_tampered_scan_sets(
    tmp_path_factory: pytest.TempPathFactory, key: str, value: Any, member: str | None, dtype: str
) -> None:
    folder = tmp_path_factory.mktemp("npz")
    scans = _scans(3).with_labels(["a", "b", ""])
    good = write_scanset(scans, folder / "good.npz")
    with np.load(good) as z:
        arrays = {k: z[k] for k in z.files}
    header = json.loads(str(arrays["meta"]))
    if key.startswith("layout."):
        header["layout"][key.split(".")[1]] = value
    else:
        header[key] = value
    arrays["meta"] = np.array(json.dumps(header, allow_nan=True))
    if member is not None:
        arrays[member] = np.zeros(arrays[member].shape, dtype=dtype)
    path = folder / "tampered.npz"
    np.savez(path, **arrays)
    got = _only_placelab_errors(read_scanset, path)
    assert isinstance(got, ScanSet | PlacelabError)
