"""The RGB-D protocols (rgbd-random, rgbd-runs, rgbd-lobo) of the one runner: their splits,
the experiment file, the cells against a direct fit, and the report through the CLI."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from placelab.cli.app import main
from placelab.evaluation import (
    Components,
    EvaluationError,
    classification_metrics,
    lbp_configs,
    load_experiment,
    parse_experiment,
    run_experiment,
)
from placelab.evaluation.protocols import SplitData, protocol_for
from placelab.features import LBPConfig, lbp_features
from placelab.models import make_model
from placelab.scan import FrameSet
from placelab.sim import simulate_rgbd
from test_eval_regression import RGBD

#: The small RGB-D experiment of the regression test (two buildings, thetas 2 and 8, three
#: protocols), named "tiny", its random table drawing the example frames.
TINY = RGBD.replace('name = "rgbd-regression"', 'name = "tiny"').replace(
    "figures = []", 'figures = ["examples"]', 1
)
TABLES = "[[tables]]" + TINY.split("[[tables]]", 1)[1]


@pytest.fixture(autouse=True)
def _consoles_follow_capsys(monkeypatch: pytest.MonkeyPatch) -> None:
    """The CLI consoles write to the current (captured) sys.stdout/stderr, even when an
    earlier test left a file bound to them (rich keeps ``_file`` once it is set)."""
    from placelab.cli import _common

    monkeypatch.setattr(_common.out, "_file", None)
    monkeypatch.setattr(_common.err, "_file", None)


@pytest.fixture(scope="module")
def data() -> dict[str, FrameSet]:
    return simulate_rgbd(2, seed=0, frames_per_run=16, size=(64, 48))


def _split_data(data: dict[str, Any], rep: int = 0, seed: int = 1) -> SplitData:
    exp = parse_experiment(TINY.replace("repetitions = 2", f"repetitions = 2\nseed = {seed}"))
    return SplitData(exp, lambda spec, tag: data, lambda s, c: np.zeros((len(s), 1)), rep)


def _table(name: str) -> Any:
    exp = parse_experiment(TINY)
    return next(t for t in exp.tables if t.id == name)


def test_splits_of_each_protocol(data: dict[str, FrameSet]) -> None:
    frames = FrameSet.concat(data.values())
    n = len(frames)
    rnd = protocol_for("rgbd-random")
    (s0, s8) = rnd.splits(_table("random"), _split_data(data, rep=0))
    assert (s0.id, s8.id) == ("theta=2:random", "theta=8:random")  # one split per theta
    assert s0.X_train.shape[1] == 118 and s8.X_train.shape[1] == 512
    for s in (s0, s8):
        assert len(s.train) + len(s.test) == n
        for part in (s.train, s.test):  # time order kept within each run
            for run in part.run_names:
                ts = part.timestamps[part.runs == run]
                assert np.all(np.diff(ts) > 0)
    (r1, _) = rnd.splits(_table("random"), _split_data(data, rep=1))
    assert r1.id == s0.id and not np.array_equal(r1.test.timestamps, s0.test.timestamps)
    # repetition k is the k-th permutation of one generator seeded with the experiment's seed
    rng = np.random.default_rng(1)
    rng.permutation(n)
    want = np.sort(rng.permutation(n)[n // 2 :])
    np.testing.assert_array_equal(r1.X_test, lbp_features(frames, LBPConfig(theta=2))[want])
    runs = protocol_for("rgbd-runs")
    assert not runs.repeated and rnd.repeated
    (by_run, _) = runs.splits(_table("runs"), _split_data(data))
    assert set(by_run.train.run_names) == {"rgbd-0-0/run-0", "rgbd-0-1/run-0"}
    assert set(by_run.test.run_names) == {"rgbd-0-0/run-1", "rgbd-0-1/run-1"}
    lobo = protocol_for("rgbd-lobo").splits(_table("lobo"), _split_data(data))
    assert [s.id for s in lobo[:2]] == ["theta=2:without-rgbd-0-0", "theta=8:without-rgbd-0-0"]
    assert [s.seed_offset for s in lobo] == [0, 0, 1, 1]  # building k seeded seed + k
    for s in lobo:
        b_test = {r.split("/")[0] for r in s.test.run_names}
        b_train = {r.split("/")[0] for r in s.train.run_names}
        assert b_test == {s.test_building} and not b_test & b_train


def test_laser_scans_are_refused_naming_the_source(data: dict[str, FrameSet]) -> None:
    from test_eval_fakes import fake_load

    scans = fake_load(None, 0)  # type: ignore[arg-type]
    with pytest.raises(EvaluationError, match="take frame sets \\(data source 'rgbd-sim'\\)"):
        protocol_for("rgbd-runs").splits(_table("runs"), _split_data(scans))


def test_shipped_experiment_and_field_errors() -> None:
    exp = load_experiment("rgbd")
    assert exp.repetitions == 10 and exp.data.source == "rgbd-sim"
    assert [t.protocol for t in exp.tables] == ["rgbd-random", "rgbd-runs", "rgbd-lobo"]
    assert list(lbp_configs(exp.features)) == [2, 4, 8]
    assert exp.methods["recommended"].model == "dbmm-learned-rgbd"
    assert exp.methods["dbmm"].components
    with pytest.raises(EvaluationError, match=r"unknown field\(s\) \['bins'\]"):
        parse_experiment(TINY.replace("thetas = [2, 8]", "thetas = [2]\nbins = 3"))
    with pytest.raises(EvaluationError, match="theta = -1"):
        parse_experiment(TINY.replace("thetas = [2, 8]", "thetas = [-1]"))
    with pytest.raises(EvaluationError, match="'rgbd-loso'; expected one of"):
        parse_experiment(TINY.replace('"rgbd-lobo"', '"rgbd-loso"'))
    with pytest.raises(EvaluationError, match="figures: 'maps-3d'"):
        parse_experiment(TINY.replace('figures = ["examples"]', 'figures = ["maps-3d"]'))


def test_unknown_data_options_are_named_and_scale_sets_the_frames() -> None:
    from placelab.evaluation.data import load_data

    small = TINY.replace("n_buildings = 2", "n_buildings = 1").replace("[64, 48]", "[32, 24]")
    exp = parse_experiment(small).with_overrides(scale=0.25)
    (frames,) = load_data(exp.data, 0).values()
    assert [int((frames.runs == r).sum()) for r in frames.run_names] == [6, 6]  # 24 x 0.25
    exp = parse_experiment(TINY.replace("n_buildings = 2", "buildings_n = 2"))
    with pytest.raises(EvaluationError, match=r"unknown option\(s\) \['buildings_n'\]"):
        load_data(exp.data, 0)


def test_runner_cells_equal_a_direct_fit(data: dict[str, FrameSet]) -> None:
    """The DBMM cell of the split by run equals fitting the preset on the same frames by
    hand (integer labels, the raw run ids), and its SVM column its first member alone."""
    head = TINY.split("[[tables]]")[0].replace("thetas = [2, 8]", "thetas = [2]")
    runs_table = "[[tables]]" + TABLES.split("[[tables]]")[2]
    exp = parse_experiment(head + runs_table)
    res = run_experiment(exp, components=Components(load_data=lambda spec, seed: data))
    (t,) = res.tables
    cells = {c.column: c for c in protocol_for("rgbd-runs").tables(res, t)}
    assert list(cells) == ["svm", "ann", "mixture", "dbmm", "recommended"]
    fs = FrameSet.concat(data.values())
    runs = np.asarray(fs.runs)
    train = np.char.endswith(runs.astype(str), "run-0")
    X = lbp_features(fs, LBPConfig(theta=2))
    model = make_model("dbmm-rgbd", random_state=0, cv=2)
    model.fit(X[train], fs.labels[train], runs=runs[train])
    pred = model.predict(X[~train], runs=runs[~train])
    want = classification_metrics(fs.labels[~train], pred, fs.class_names)
    assert cells["dbmm"].metrics.accuracy.mean == pytest.approx(want.accuracy)
    assert cells["dbmm"].metrics.f_bar.mean == pytest.approx(want.f_bar)
    svm = np.argmax(model.base_proba(X[~train])["svm"], axis=1)
    want_svm = classification_metrics(fs.labels[~train], svm, fs.class_names)
    assert cells["svm"].metrics.accuracy.mean == pytest.approx(want_svm.accuracy)
    assert cells["dbmm"].metrics.repetitions == 1  # the split by run is drawn once


def test_evaluate_rgbd_through_the_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    toml = tmp_path / "tiny.toml"
    toml.write_text(TINY, encoding="utf-8")
    out = tmp_path / "report"
    assert main(["evaluate", str(toml), "-o", str(out), "-j", "2"]) == 0
    assert "tiny table random: best F-bar" in capsys.readouterr().out
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "| theta | features | SVM | ANN (MLP) | mixture (T=0) | DBMM | learned DBMM |" in md
    assert "leave one building out" in md and "split by run" in md and "91-94 %" in md
    assert "frames of 64 x 48 px" in md
    # the split by run is drawn once: its cells show no spread over repetitions
    runs_section = md.split("### Table runs")[1].split("### Table lobo")[0]
    assert "theta=2:run0->run1" in runs_section and " ± " not in runs_section.replace(
        "mean ± std", ""
    )
    assert (out / "figures" / "tiny" / "table-random_examples.png").stat().st_size > 1000
    res = json.loads((out / "results.json").read_text(encoding="utf-8"))
    (exp,) = res["experiments"]
    cells = [c for t in exp["tables"] for c in t["rgbd"]]
    assert len(cells) == 3 * 2 * 5  # protocols x thetas x columns
    for cell in cells:
        accs = [m["accuracy"] for m in cell["per_split"]]
        assert cell["metrics"]["accuracy"]["mean"] == pytest.approx(np.mean(accs))
        assert len(accs) == {"random": 2, "runs": 1, "lobo": 2}[cell["protocol"]]
    # the table shows the numbers of results.json
    c = next(c for c in cells if (c["protocol"], c["theta"], c["column"]) == ("random", 8, "dbmm"))
    m = c["metrics"]["accuracy"]
    assert f"{m['mean']:.1f} ± {m['std']:.1f}" in md
    # scans in place of the frames are refused, naming what the protocols take
    from placelab.io import write_scanset
    from test_eval_fakes import fake_load

    scans = write_scanset(next(iter(fake_load(None, 0).values())), tmp_path / "scans.npz")
    assert main(["evaluate", str(toml), "-o", str(out), "--input", str(scans)]) == 2
    assert "take frame sets (data source 'rgbd-sim')" in capsys.readouterr().err
