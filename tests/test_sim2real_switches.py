"""The classifier's switches in an ablation (``lag``, ``align`` variants), training data in
each test log's own layout (``laser = "match"``), a table's ``tests`` and the ``real-logs``
data source."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from sklearn.linear_model import LogisticRegression

from placelab.classifier import DEFAULT_RANGE_CAP
from placelab.evaluation import (
    DataSpec,
    EvaluationError,
    Experiment,
    RealLogEntry,
    load_experiment,
    read_real_logs_file,
    run_experiment,
)
from placelab.evaluation.ablation import ablation_rows
from placelab.evaluation.data import load_real_logs, resolve_laser
from placelab.models import HMMClassifier
from placelab.scan import ScanSet
from test_eval_fakes import fake_building, fake_features

MATCH = {"source": "fr-synthetic", "laser": "match"}
BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


class _Recorder:
    def __init__(self) -> None:
        self.lasers: list[str | None] = []

    def load(self, spec: DataSpec, seed: int) -> dict[str, ScanSet]:
        if spec.source == "real-logs":
            out = {}
            for k, (b, sensor) in enumerate((("a", "intel"), ("b", "freiburg-front"))):
                s = fake_building(b, 90 + k, n_runs=1)
                s.meta["sensor"] = sensor
                out[b] = s
            return out
        self.lasers.append(spec.laser)
        return {b: fake_building(b, seed + k) for k, b in enumerate(("s1", "s2"))}


def _exp(**table: Any) -> dict[str, Any]:
    return {
        "name": "switches",
        "data": {"source": "real-logs"},
        "methods": {"hmm": {"model": "hmm"}},
        "variants": [
            {"id": "off", "train_data": MATCH},
            {"id": "lag-2", "train_data": MATCH, "lag": 2.0},
            {"id": "smooth", "train_data": MATCH, "lag": float("inf")},
            {"id": "std", "train_data": MATCH, "align": "standardise"},
        ],
        "tables": [
            {
                "id": "S",
                "protocol": "transfer",
                "methods": ["hmm"],
                "variants": ["off", "lag-2", "smooth", "std"],
                **table,
            }
        ],
    }


def _components(rec: _Recorder, fits: list[int]) -> Any:
    from placelab.evaluation import Components

    def make(name: str, params: Mapping[str, Any], seed: int) -> Any:
        fits.append(seed)
        return HMMClassifier([("lr", LogisticRegression(max_iter=500))], weighting="uniform")

    return Components(load_data=rec.load, extract_features=fake_features, make_model=make)


def test_switches_share_the_fit_of_each_log_and_change_its_posteriors() -> None:
    rec, fits = _Recorder(), []
    res = run_experiment(Experiment.from_dict(_exp()), components=_components(rec, fits))
    # one training set per laser of the logs, in each log's own beam layout (16 beams here:
    # the preset with the log's layout), one fit per log (apply-time switches share it)
    assert sorted(str(x).split("@")[0] for x in rec.lasers) == ["freiburg-front", "intel"]
    laser = resolve_laser(rec.lasers[0])
    assert laser.layout.matches(fake_building("a", 0).layout)
    assert len(fits) == 2
    (t,) = res.tables
    assert t.splits == [f"{v}:fr-synthetic->{b}" for v in t.spec.variants for b in "ab"]
    p = {s: res.predictions[(s, "hmm", 0)].proba for s in t.splits}
    for b in "ab":
        off = p[f"off:fr-synthetic->{b}"]
        for v in ("lag-2", "smooth", "std"):
            assert np.abs(p[f"{v}:fr-synthetic->{b}"] - off).max() > 1e-6, v
    rows = ablation_rows(res, t)
    assert [(r.test, r.variant) for r in rows] == [(b, v) for b in "ab" for v in t.spec.variants]


def test_a_table_can_name_its_test_logs() -> None:
    rec, fits = _Recorder(), []
    exp = Experiment.from_dict(_exp(tests=["b"]))
    res = run_experiment(exp, components=_components(rec, fits))
    (t,) = res.tables
    assert all(s.endswith("->b") for s in t.splits) and len(fits) == 1
    assert [str(x).split("@")[0] for x in rec.lasers] == ["freiburg-front"]
    with pytest.raises(EvaluationError, match="not buildings"):
        run_experiment(Experiment.from_dict(_exp(tests=["z"])), components=_components(rec, []))


def test_bad_switches_are_errors_naming_the_field() -> None:
    d = _exp()
    d["variants"][1]["lag"] = -1.0
    with pytest.raises(EvaluationError, match=r"variants\[1\]\.lag"):
        Experiment.from_dict(d)
    d = _exp()
    d["variants"][3]["align"] = "whiten"
    with pytest.raises(EvaluationError, match=r"variants\[3\]\.align"):
        Experiment.from_dict(d)


def test_real_logs_entries(tmp_path: Path) -> None:
    from placelab.io import write_scanset

    s = fake_building("x", 3, n_runs=1)
    (tmp_path / "raw").mkdir()
    log = write_scanset(s.with_labels(np.full(len(s), -1), []), tmp_path / "raw" / "x.npz")
    (tmp_path / "own").mkdir()
    rows = [f"{i},{c}" for i, c in enumerate(s.label_names.tolist())]
    (tmp_path / "own" / "x-labels.csv").write_text("scan_index,label\n" + "\n".join(rows) + "\n")
    spec = DataSpec.from_dict({
        "source": "real-logs", "root": str(tmp_path / "raw"),
        "options": {"labels_root": str(tmp_path / "own"), "logs": [
            {"name": "x", "log": Path(log).name, "own_labels": "x-labels.csv", "sensor": "s"},
        ]},
    })  # fmt: skip
    (got,) = load_real_logs(spec, 0).values()
    assert got.meta["sensor"] == "s" and list(got.run_names) == ["x/run-0"]
    np.testing.assert_array_equal(got.label_names, s.label_names)
    bad = DataSpec.from_dict({**spec.to_dict(), "options": {
        "labels_root": str(tmp_path / "own"),
        "logs": [{"name": "x", "log": Path(log).name, "sensor": "s"}],
    }})  # fmt: skip
    with pytest.raises(EvaluationError, match="one of labels / own_labels"):
        load_real_logs(bad, 0)
    missing = DataSpec.from_dict({**spec.to_dict(), "options": {
        "labels_root": str(tmp_path), "logs": spec.options["logs"],
    }})  # fmt: skip
    with pytest.raises(EvaluationError, match="--real-labels"):
        load_real_logs(missing, 0)


def test_the_shipped_s3_covers_every_listed_log_with_the_switches() -> None:
    exp = load_experiment("sim2real")
    assert exp.data.source == "real-logs"
    names = [e["name"] for e in exp.data.options["logs"]]
    assert "intel" in names and len(set(names)) == len(names)
    s3 = next(t for t in exp.tables if t.id == "S3")
    assert not s3.tests  # every log
    rows = [exp.variants[v] for v in s3.variants]
    assert all(v.train_data.laser == "match" for v in rows)
    assert {v.lag for v in rows} >= {None, 1.0, 2.0, 4.0, 8.0, float("inf")}
    assert {v.align for v in rows} == {"none", "standardise", "coral"}
    assert {v.features["range_cap"] for v in rows} == {DEFAULT_RANGE_CAP, None, 10.0}
    # lag rows need a forward filter: the paper's DBMM has none
    assert {exp.methods[m].model for m in s3.methods} == {"dbmm-learned", "dbmm-learned-enc", "hmm"}
    # the members on and off: the learned DBMM without its trees (its doorway cues)
    assert [exp.methods[m].params for m in s3.methods].count({"gbt": "drop"}) == 1
    # the switches differ from the first row by the switch alone
    first = rows[0]
    assert first.lag is None and first.align == "none"
    assert all(v.train_data == first.train_data for v in rows)
    for v in rows:
        changed = [v.lag != first.lag or v.align != first.align,
                   v.features != first.features]  # fmt: skip
        assert changed.count(True) == 1 or v is first, v.id
        if v.features != first.features:
            assert {k for k in v.features if v.features[k] != first.features[k]} == {"range_cap"}


def _bench_real_sets(monkeypatch: pytest.MonkeyPatch) -> Any:
    import sys

    monkeypatch.syspath_prepend(str(BENCH))
    sys.modules.pop("real_sets", None)
    import real_sets

    return real_sets


def test_the_benchmarks_logs_file_lists_the_real_sets(monkeypatch: pytest.MonkeyPatch) -> None:
    """benchmarks/real-logs.toml (``evaluate --logs``) is benchmarks/real_sets.py's list."""
    real_sets = _bench_real_sets(monkeypatch)
    entries = read_real_logs_file(BENCH / "real-logs.toml")
    assert [e.name for e in entries] == list(real_sets.REAL_SETS)
    for e in entries:
        s = real_sets.REAL_SETS[e.name]
        assert real_sets.RAW / e.log == s.log and e.sensor == s.sensor
        labels = (
            real_sets.RAW / e.labels
            if e.labels is not None
            else real_sets.LABELS_DIR / str(e.own_labels)
        )
        assert labels == s.labels


def test_a_logs_file_replaces_the_experiments_logs(tmp_path: Path) -> None:
    f = tmp_path / "logs.toml"
    f.write_text('[[logs]]\nname = "x"\nlog = "x.log"\nown_labels = "x.csv"\nsensor = "intel"\n')
    exp = load_experiment("sim2real").with_overrides(logs=read_real_logs_file(f))
    assert read_real_logs_file(f) == [RealLogEntry("x", "x.log", "intel", own_labels="x.csv")]
    # the experiment's configuration (results.json's) holds the entry as the file wrote it
    assert json.dumps(exp.data.options["logs"]) == json.dumps(
        [{"name": "x", "log": "x.log", "own_labels": "x.csv", "sensor": "intel"}]
    )
    assert exp.variants["real-default"].train_data.laser == "match"  # the rest unchanged
    f.write_text('[[logs]]\nname = "x"\nlog = "x.log"\nsensor = "intel"\n')
    with pytest.raises(EvaluationError, match=r"logs\[0\]: .*one of labels / own_labels"):
        read_real_logs_file(f)
    f.write_text('[[logs]]\nname = "x"\nlog = "a"\nlabels = "b"\nsensor = "s"\n' * 2)
    with pytest.raises(EvaluationError, match="duplicate log names"):
        read_real_logs_file(f)
    f.write_text('log = "a"\n')
    with pytest.raises(EvaluationError, match="unknown field"):
        read_real_logs_file(f)


def test_a_preset_that_matches_the_log_keeps_its_name() -> None:
    from placelab.evaluation.protocols import matched_train_specs
    from placelab.sim import laser_preset

    lay = laser_preset("intel").layout
    s = ScanSet(np.ones((3, lay.n_beams)), lay, range_min=0.0, range_max=50.0)
    s.meta["sensor"] = "intel"
    (spec,) = matched_train_specs(DataSpec.from_dict(MATCH), {"x": s}).values()
    assert spec.laser == "intel"
    with pytest.raises(EvaluationError, match="PRESET@"):
        resolve_laser("intel@1,2")
