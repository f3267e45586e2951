"""The RGB-D experiment (kind = "rgbd"): splits, TOML parsing, the runner and its report."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from placelab.cli.app import main
from placelab.evaluation import (
    RGBD_COLUMNS,
    EvaluationError,
    RGBDExperiment,
    classification_metrics,
    experiment_kind,
    frame_splits,
    load_rgbd_experiment,
    run_rgbd_experiment,
)
from placelab.features import lbp_features
from placelab.models import make_model
from placelab.scan import FrameSet
from placelab.sim import simulate_rgbd

TINY = """
kind = "rgbd"
name = "tiny"
repetitions = 2
protocols = ["random", "runs", "lobo"]
[data]
buildings = 2
frames_per_run = 24
size = [64, 48]
[features]
thetas = [2, 8]
[models]
params = { cv = 2 }
"""


@pytest.fixture(autouse=True)
def _consoles_follow_capsys(monkeypatch: pytest.MonkeyPatch) -> None:
    """The CLI consoles write to the current (captured) sys.stdout/stderr, even when an
    earlier test left a file bound to them (rich keeps ``_file`` once it is set)."""
    from placelab.cli import _common

    monkeypatch.setattr(_common.out, "_file", None)
    monkeypatch.setattr(_common.err, "_file", None)


@pytest.fixture(scope="module")
def frames() -> FrameSet:
    data = simulate_rgbd(2, seed=0, frames_per_run=16, size=(64, 48))
    return FrameSet.concat(data.values())


def test_splits_of_each_protocol(frames: FrameSet) -> None:
    n = len(frames)
    rnd = frame_splits("random", frames, repetitions=3, seed=1)
    assert len(rnd) == 3
    for s in rnd:
        assert np.all(np.diff(s.train) > 0) and np.all(np.diff(s.test) > 0)  # time order kept
        assert np.intersect1d(s.train, s.test).size == 0
        assert s.train.size + s.test.size == n
    assert not np.array_equal(rnd[0].test, rnd[1].test)
    (by_run,) = frame_splits("runs", frames, repetitions=3, seed=1)
    runs = np.asarray(frames.runs)
    assert set(runs[by_run.train]) == {"rgbd-0-0/run-0", "rgbd-0-1/run-0"}
    assert set(runs[by_run.test]) == {"rgbd-0-0/run-1", "rgbd-0-1/run-1"}
    lobo = frame_splits("lobo", frames, repetitions=3, seed=1)
    assert [s.id for s in lobo] == ["without-rgbd-0-0", "without-rgbd-0-1"]
    for s in lobo:
        b_test = {r.split("/")[0] for r in runs[s.test]}
        b_train = {r.split("/")[0] for r in runs[s.train]}
        assert len(b_test) == 1 and not b_test & b_train
    with pytest.raises(EvaluationError, match="unknown protocol"):
        frame_splits("kfold", frames, repetitions=1, seed=0)


def test_shipped_experiment_and_field_errors(tmp_path: Path) -> None:
    assert experiment_kind("rgbd") == "rgbd"
    assert experiment_kind("seed-tables") == "laser"
    exp = load_rgbd_experiment("rgbd")
    assert exp.thetas == (2, 4, 8) and exp.repetitions == 10
    assert set(exp.protocols) == {"random", "runs", "lobo"}
    assert exp.recommended_model == "dbmm-learned-rgbd"
    assert RGBDExperiment.from_dict(exp.to_dict()) == RGBDExperiment.from_dict(exp.to_dict())
    with pytest.raises(EvaluationError, match=r"unknown key\(s\) \['bins'\] in \[features\]"):
        RGBDExperiment.from_dict({"features": {"bins": 3}})
    with pytest.raises(EvaluationError, match="protocols"):
        RGBDExperiment.from_dict({"protocols": ["loso"]})
    with pytest.raises(EvaluationError, match="theta"):
        RGBDExperiment.from_dict({"features": {"thetas": [-1]}})


def test_runner_columns_equal_a_direct_fit(frames: FrameSet) -> None:
    exp = RGBDExperiment.from_dict(
        {"repetitions": 1, "protocols": ["runs"], "features": {"thetas": [2]},
         "models": {"params": {"cv": 2}}}
    )  # fmt: skip
    res = run_rgbd_experiment(exp, frames=frames)
    assert {c.column for c in res.cells} == set(RGBD_COLUMNS)
    # the DBMM cell equals fitting the preset on the same split by hand
    fs = frames.select(np.flatnonzero(frames.labels >= 0))
    (split,) = frame_splits("runs", fs, repetitions=1, seed=0)
    X = lbp_features(fs, exp.lbp_config(2))
    model = make_model("dbmm-rgbd", random_state=0, cv=2)
    model.fit(X[split.train], fs.labels[split.train], runs=fs.runs[split.train])
    pred = model.predict(X[split.test], runs=fs.runs[split.test])
    want = classification_metrics(fs.labels[split.test], pred, fs.class_names)
    got = res.cell("runs", 2, "dbmm").metrics
    assert got.accuracy.mean == pytest.approx(want.accuracy)
    assert got.f_bar.mean == pytest.approx(want.f_bar)


def test_evaluate_rgbd_through_the_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    toml = tmp_path / "tiny.toml"
    toml.write_text(TINY, encoding="utf-8")
    out = tmp_path / "report"
    assert main(["evaluate", str(toml), "-o", str(out), "-j", "2"]) == 0
    assert "tiny random: best accuracy" in capsys.readouterr().out
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "| theta | features | SVM | ANN (MLP) | mixture (T=0) | DBMM | learned DBMM" in md
    assert "leave one building out" in md and "split by run" in md and "91-94 %" in md
    assert (out / "figures" / "tiny" / "examples.png").stat().st_size > 1000
    res = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert res["kind"] == "rgbd"
    assert len(res["cells"]) == 3 * 2 * len(RGBD_COLUMNS)
    for cell in res["cells"]:
        accs = [m["accuracy"] for m in cell["per_split"]]
        assert cell["metrics"]["accuracy"]["mean"] == pytest.approx(np.mean(accs))
        assert len(accs) == {"random": 2, "runs": 1, "lobo": 2}[cell["protocol"]]
    # the table shows the numbers of results.json
    c = next(c for c in res["cells"] if (c["protocol"], c["theta"], c["column"]) ==
             ("random", 8, "dbmm"))  # fmt: skip
    m = c["metrics"]["accuracy"]
    assert f"{m['mean']:.1f} ± {m['std']:.1f}" in md
    # an RGB-D experiment runs alone, and options it cannot honour are refused
    assert main(["evaluate", str(toml), "seed-tables", "-o", str(out)]) == 2
    assert main(["evaluate", str(toml), "-o", str(out), "--input", str(toml)]) == 2
