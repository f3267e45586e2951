"""FrameClassifier.online(): one RGB-D frame at a time gives the numbers of batch
predict_proba on the run (the frame counterpart of the laser OnlineClassifier)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placelab.classifier import (
    ClassifierError,
    ClassifierWarning,
    FrameClassifier,
    FrameOnlineClassifier,
    StampedPosterior,
)
from placelab.features import LBPConfig
from placelab.scan import FrameSet
from placelab.sim import simulate_rgbd


@pytest.fixture(scope="module")
def frames() -> FrameSet:
    data = simulate_rgbd(2, seed=4, frames_per_run=20, size=(48, 36))
    return FrameSet.concat(data.values())


@pytest.fixture(scope="module")
def models(frames: FrameSet) -> dict[str, FrameClassifier]:
    """A temporal preset with its own online filter (the learned DBMM over the RGB-D members),
    the seed DBMM, and one without transitions (each frame on its own)."""
    cfg = LBPConfig(theta=2)
    return {
        name: FrameClassifier(
            name, lbp=cfg, params=None if name == "svm-b" else {"cv": 2}, random_state=0
        ).fit(frames)
        for name in ("dbmm-learned-rgbd", "dbmm-rgbd", "svm-b")
    }


def _online(clf: FrameClassifier, frames: FrameSet, idx: np.ndarray) -> np.ndarray:
    """The online posteriors of the rows ``idx`` of ``frames`` (stored order), reset at every
    change of run."""
    live = clf.online()
    out, run = [], None
    for i in idx:
        if frames.runs[i] != run:
            live.reset()
            run = frames.runs[i]
        out.append(live.update(frames.grey[i], frames.depth[i]))
    return np.array(out)


@pytest.mark.parametrize("name", ["dbmm-learned-rgbd", "dbmm-rgbd", "svm-b"])
def test_online_equals_batch_on_every_run(
    name: str, models: dict[str, FrameClassifier], frames: FrameSet
) -> None:
    clf = models[name]
    batch = clf.predict_proba(frames)
    got = _online(clf, frames, np.arange(len(frames)))
    np.testing.assert_allclose(got, batch, rtol=0, atol=1e-12)
    # a temporal model's posteriors depend on the frames before: the test can tell
    if name != "svm-b":
        alone = clf.proba_from_features(clf.features(frames), runs=np.arange(len(frames)))
        assert not np.allclose(batch, alone)


@settings(max_examples=15, deadline=None)
@given(
    data=st.data(),
    name=st.sampled_from(["dbmm-learned-rgbd", "dbmm-rgbd"]),
)
def test_online_equals_batch_on_any_pieces_of_runs(
    data: st.DataObject, name: str, models: dict[str, FrameClassifier], frames: FrameSet
) -> None:
    """Any contiguous piece of every run, in any order of runs: the batch posteriors of that
    frame set are the online ones with a reset at each run."""
    clf = models[name]
    runs = data.draw(st.permutations(list(frames.run_names)))
    runs = runs[: data.draw(st.integers(1, len(runs)))]
    idx = []
    for run in runs:
        rows = np.flatnonzero(frames.runs == run)
        a = data.draw(st.integers(0, len(rows) - 1))
        b = data.draw(st.integers(a + 1, len(rows)))
        idx.extend(rows[a:b].tolist())
    part = frames.select(np.asarray(idx))
    got = _online(clf, part, np.arange(len(part)))
    np.testing.assert_allclose(got, clf.predict_proba(part), rtol=0, atol=1e-12)


def test_push_stamps_and_counts_over_runs(
    models: dict[str, FrameClassifier], frames: FrameSet
) -> None:
    clf = models["dbmm-learned-rgbd"]
    live = clf.online()
    assert isinstance(live, FrameOnlineClassifier)
    assert live.classes_.tolist() == clf.classes_.tolist()
    first = np.flatnonzero(frames.runs == frames.run_names[0])[:3]
    second = np.flatnonzero(frames.runs == frames.run_names[1])[:2]
    got: list[StampedPosterior] = []
    for i in first:
        got.append(live.push(frames.grey[i], frames.depth[i], stamp=("t", float(i))))
    assert live.n_steps == 3
    assert live.reset() == ()  # no lag: nothing pending at a run's end
    assert live.n_steps == 0
    for i in second:
        got.append(live.push(frames.grey[i], frames.depth[i], stamp=("t", float(i))))
    assert [g.index for g in got] == [0, 1, 2, 3, 4]  # resets do not restart the count
    assert [g.stamp for g in got] == [("t", float(i)) for i in [*first, *second]]
    assert all(g.ahead_m == 0.0 for g in got)
    batch = clf.predict_proba(frames.select(np.concatenate([first, second])))
    np.testing.assert_allclose(np.array([g.proba for g in got]), batch, rtol=0, atol=1e-12)
    # the label is the model's decision rule (the learned DBMM's offsets), not the arg-max
    assert [g.label for g in got] == clf.decide(batch).tolist()


def test_bad_frames_are_named_and_other_sizes_noted(
    models: dict[str, FrameClassifier], frames: FrameSet
) -> None:
    clf = models["dbmm-learned-rgbd"]
    live = clf.online()
    with pytest.raises(ClassifierError, match="one frame: expected grey and depth images"):
        live.update(frames.grey[0], frames.depth[0][:-1])
    with pytest.raises(ClassifierError, match=r"one frame: .*uint8"):
        live.update(frames.grey[0].astype(float), frames.depth[0])
    assert live.n_steps == 0  # a refused frame does not move the filter
    small = simulate_rgbd(1, seed=5, n_runs=1, frames_per_run=2, size=(32, 24))
    f = next(iter(small.values()))
    with pytest.warns(ClassifierWarning, match="32 x 24 pixels"):
        p = live.update(f.grey[0], f.depth[0])
    np.testing.assert_allclose(p.sum(), 1.0)
    with pytest.raises(ClassifierError, match="not fitted"):
        FrameClassifier().online()
