"""The class set chosen from the scans: open_view, choose_classes, classify --classes auto."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from placelab.classifier import (
    HALL_CLASS,
    OPEN_SHARE_MIN,
    ClassifierError,
    PlaceClassifier,
    choose_classes,
    load_ready_model,
    restrict_classes,
)
from placelab.cli.app import main
from placelab.features import OPEN_VIEW_M, FeatureError, open_view
from placelab.scan import BeamLayout, ScanSet

FRONT = BeamLayout.from_fov(180.0, 181)


def _scans(n_open: int, n_closed: int, layout: BeamLayout = FRONT) -> ScanSet:
    """Front-laser scans: ``n_open`` in the middle of a 12 m hall (6 m to every wall ahead),
    ``n_closed`` in a 2 m corridor (1 m to the side walls)."""
    a = layout.angles
    hall = 6.0 / np.maximum(np.abs(np.cos(a)), np.abs(np.sin(a)))
    corridor = np.minimum(1.0 / np.maximum(np.abs(np.sin(a)), 1e-9), 25.0)
    ranges = np.vstack([np.repeat(hall[None], n_open, 0), np.repeat(corridor[None], n_closed, 0)])
    return ScanSet(ranges, layout, range_max=30.0)


@pytest.fixture(scope="module")
def with_hall() -> PlaceClassifier:
    """A small model of a simulated building with a hall (classes corridor, doorway, hall,
    room); :func:`choose_classes` looks at the scans only, in any layout."""
    from placelab.sim import simulate_building

    scans = simulate_building("hall", seed=1, n_runs=1, scale=0.1, laser="intel")
    return PlaceClassifier("svm-b", random_state=0).fit(scans)


def test_open_view_is_the_nearest_valid_return_in_front() -> None:
    a = FRONT.angles
    r = np.full((3, a.size), 8.0)
    r[1, np.argmin(np.abs(a - 0.5))] = 2.0  # an obstacle 2 m away, 29 deg to the left
    r[2, :] = np.nan  # no return at all
    r[2, 0] = 0.01  # below range_min: no return either
    got = open_view(r, a, 0.02, 30.0)
    assert got[:2] == pytest.approx([8.0, 2.0]) and got[2] == math.inf
    with pytest.raises(FeatureError, match="must be"):
        open_view(r[:, :-1], a, 0.02, 30.0)


@settings(max_examples=50, deadline=None)
@given(arrays(np.float64, (4, 181), elements=st.floats(0.0, 40.0)))
def test_open_view_property(r: np.ndarray) -> None:
    """The open view is the smallest in-limits reading of the front half (here every beam)."""
    got = open_view(r, FRONT.angles, 0.02, 30.0)
    for row, v in zip(r, got, strict=True):
        ok = row[(row > 0.02) & (row < 30.0)]
        assert v == (ok.min() if ok.size else math.inf)


def test_no_open_area_drops_the_hall(with_hall: PlaceClassifier) -> None:
    assert HALL_CLASS in with_hall.classes_.tolist()
    choice = choose_classes(with_hall, _scans(0, 200))
    assert choice.dropped == (HALL_CLASS,) and HALL_CLASS not in choice.classes
    assert set(choice.classes) | {HALL_CLASS} == set(with_hall.classes_.tolist())
    assert (choice.n_scans, choice.n_open, choice.open_share) == (200, 0, 0.0)
    assert "0 of 200 scans" in choice.reason and "no hall" in choice.reason
    sub = restrict_classes(with_hall, choice.classes)
    assert HALL_CLASS not in set(sub.predict(_scans(5, 200, with_hall.layout)).tolist())


def test_open_areas_keep_the_hall_from_the_threshold_on(with_hall: PlaceClassifier) -> None:
    n = 200
    at = math.ceil(OPEN_SHARE_MIN * n)  # 4 open scans of 200 = 2 %: the hall stays
    kept = choose_classes(with_hall, _scans(at, n - at))
    assert kept.dropped == () and kept.classes == tuple(with_hall.classes_.tolist())
    assert kept.n_open == at and "stays" in kept.reason
    below = choose_classes(with_hall, _scans(at - 1, n - at + 1))
    assert below.dropped == (HALL_CLASS,)
    # the threshold is a parameter: 0 keeps the hall always, 1 only when every scan is open
    assert choose_classes(with_hall, _scans(0, n), open_share_min=0.0).dropped == ()
    assert choose_classes(with_hall, _scans(n - 1, 1), open_share_min=1.0).dropped == ("hall",)
    for bad in (-0.1, 1.5, math.nan):
        with pytest.raises(ClassifierError, match="open_share_min"):
            choose_classes(with_hall, _scans(0, 10), open_share_min=bad)


def test_a_model_without_a_hall_keeps_its_classes(with_hall: PlaceClassifier) -> None:
    no_hall = restrict_classes(with_hall, [c for c in with_hall.classes_ if c != HALL_CLASS])
    choice = choose_classes(no_hall, _scans(0, 50))
    assert choice.dropped == () and choice.classes == tuple(no_hall.classes_.tolist())
    assert "no hall class" in choice.reason


@pytest.mark.shared
@pytest.mark.parametrize(
    ("log", "dropped"),
    [("intel-corrected.log.gz", (HALL_CLASS,)), ("freiburg-101-corrected.log.gz", ())],
)
def test_real_logs(datasets_raw: Path, log: str, dropped: tuple[str, ...]) -> None:
    """The real Intel log (offices and corridors: no scan sees 3.5 m clear ahead) loses the
    hall; the Freiburg 101 log, with its open hall, keeps it."""
    from placelab.classifier import choose_ready_model
    from placelab.io import read_scans

    scans = read_scans(datasets_raw / "radish-carmen-corrected" / log)
    chosen, _ = choose_ready_model(scans.layout)
    clf = load_ready_model(chosen)
    choice = choose_classes(clf, scans.resample(clf.layout))
    assert choice.dropped == dropped, choice.reason
    assert choice.n_scans == len(scans)
    # far from the threshold either way (bench_open_view.py: 0 % and 15.4 % of the raw scans)
    assert choice.open_share == 0.0 if dropped else choice.open_share > 5 * OPEN_SHARE_MIN
    view = open_view(scans.ranges, scans.layout.angles, scans.range_min, scans.range_max)
    assert abs(choice.n_open - int(np.sum(view >= OPEN_VIEW_M))) <= 0.01 * len(scans)


@pytest.mark.shared
def test_classify_classes_auto_through_the_entry_point(
    datasets_raw: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = datasets_raw / "radish-carmen-corrected" / "intel-corrected.log.gz"
    auto, every = tmp_path / "auto.csv", tmp_path / "all.csv"
    capsys.readouterr()
    assert main(["classify", str(log), "-o", str(auto), "--classes", "auto"]) == 0
    err = capsys.readouterr().err
    assert "--classes auto: 0 of 910 scans" in err and "no hall" in err
    with auto.open() as fh:
        header = next(csv.reader(fh))
    assert "p_hall" not in header and {"p_corridor", "p_room", "p_doorway"} <= set(header)
    assert main(["classify", str(log), "-o", str(every), "--classes", "all"]) == 0
    with every.open() as fh:
        assert "p_hall" in next(csv.reader(fh))


@pytest.mark.shared
def test_map_classes_auto_through_the_entry_point(
    datasets_raw: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``placelab map`` takes ``--classes auto`` as ``classify`` does: the semantic map of the
    Intel log has no hall layer."""
    log = datasets_raw / "radish-carmen-corrected" / "intel-corrected.log.gz"
    capsys.readouterr()
    assert main(["map", str(log), "-o", str(tmp_path / "m"), "--classes", "auto"]) == 0
    got = capsys.readouterr()
    assert "no open area, so no hall" in got.err
    assert "(corridor, doorway, room)" in got.out
