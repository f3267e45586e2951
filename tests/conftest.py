"""Shared fixtures: where the real data of ../shared lives, and small scan sets."""

from __future__ import annotations

import os
from pathlib import Path

# Benchmark scripts that tests import set NUMBA_NUM_THREADS=1 (setdefault) when imported, for
# their own timings, so the suite has run numba on one thread since. Set mid-run, after numba's
# threads had started (kernels loaded from numba's cache do not reload the setting), numba
# refused it at the next compile; set here, before numba is imported, it holds from the start.
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np
import pytest

from placelab.scan import BeamLayout, ScanSet

REPO = Path(__file__).resolve().parents[1]
#: Real material (read-only). CI places shared/ beside the clone, as on the developers' machines.
SHARED = Path(os.environ.get("PLACELAB_SHARED", REPO.parent / "shared")).resolve()
DATASETS_RAW = SHARED / "datasets-raw"


@pytest.fixture
def datasets_raw() -> Path:
    """Path of ../shared/datasets-raw; skips the test when it is absent."""
    if not DATASETS_RAW.is_dir():
        pytest.skip(f"real data not found at {DATASETS_RAW}")
    return DATASETS_RAW


@pytest.fixture
def small_scans() -> ScanSet:
    """Ten labelled 360-beam scans in two runs, with poses and timestamps."""
    rng = np.random.default_rng(0)
    ranges = rng.uniform(0.5, 10.0, size=(10, 360))
    ranges[0, 5] = np.nan
    ranges[1, 7] = np.inf
    return ScanSet(
        ranges,
        BeamLayout.from_fov(360.0, 360),
        range_min=0.02,
        range_max=30.0,
        timestamps=np.arange(10) * 0.1,
        poses=rng.normal(size=(10, 3)),
        labels=["room"] * 4 + ["doorway"] + ["corridor"] * 5,
        class_names=["corridor", "room", "doorway"],
        runs=["a"] * 5 + ["b"] * 5,
        meta={"source": "test"},
    )


@pytest.fixture(autouse=True)
def _cli_consoles_follow_capture(monkeypatch: pytest.MonkeyPatch) -> None:
    """The CLI's rich consoles write to whatever sys.stdout / sys.stderr are when they print
    (pytest's capture of the running test), not to the streams of the test that first used
    them: every test that runs a command reads its own output."""
    from placelab.cli import _common

    monkeypatch.setattr(_common.out, "_file", None)
    monkeypatch.setattr(_common.err, "_file", None)
