"""The COLD protocols (Figs. 3 and 4): splits, the tables behind the figures, the report, the
real-COLD layout as data (``--data``), and the nine-class problem in the models."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from placelab.evaluation import Components, parse_experiment, run_experiment, write_report
from placelab.evaluation.data import load_data
from placelab.evaluation.protocols.cold import cold_split_parts, conditions_table, paths_table
from placelab.io import NINE_CLASSES
from placelab.scan import BeamLayout, ScanSet
from test_eval_fakes import FakeModel, fake_features
from test_io_rosbag import write_ros1

SEQS = {
    "seq1": ["seq1_cloudy1", "seq1_cloudy2", "seq1_night1", "seq1_night2"],
    "seq2": ["seq2_cloudy1", "seq2_night1", "seq2_night2"],
}
CLASSES = {"seq1": NINE_CLASSES[:3], "seq2": ("corridor", "one_person_office", "bathroom")}


def fake_family(fam: str, seed: int, n: int = 30) -> ScanSet:
    rng = np.random.default_rng(seed)
    parts = []
    for run in SEQS[fam]:
        labels = np.repeat(np.arange(3), [n // 2, n // 4, n - n // 2 - n // 4])
        ranges = np.abs(rng.normal(np.array([6.0, 3.0, 1.2])[labels][:, None], 0.9, (n, 16)))
        parts.append(
            ScanSet(
                ranges + 0.1,
                BeamLayout.from_fov(360.0, 16),
                range_min=0.0,
                range_max=20.0,
                timestamps=np.arange(n, dtype=np.float64),
                poses=np.column_stack([np.arange(n) * 0.3, np.zeros(n), np.zeros(n)]),
                labels=labels,
                class_names=CLASSES[fam],
                runs=[run] * n,
            )
        )
    s = ScanSet.concat(parts)
    s.meta["building"] = fam
    return s


TOML = """
name = "cold-test"
title = "cold"
[data]
source = "cold"
[methods.a]
model = "a"
[methods.b]
model = "b"
[methods.dbmm]
model = "dbmm"
[methods.rec]
model = "dbmm-learned"
label = "recommended"
[[tables]]
id = "F3"
title = "conditions"
protocol = "cold-conditions"
methods = ["dbmm", "rec"]
best_of = ["a", "b"]
figures = ["cold-conditions"]
[[tables]]
id = "F4"
title = "paths"
protocol = "cold-paths"
methods = ["dbmm", "rec"]
best_of = ["a", "b"]
figures = ["cold-paths"]
"""


def _components(load) -> Components:  # type: ignore[no-untyped-def]
    return Components(
        load_data=load,
        # the test bags have invalid (NaN) beams, which the real features handle
        extract_features=lambda s, c: np.nan_to_num(fake_features(s, c), nan=20.0),
        make_model=lambda name, params, seed: FakeModel(C=0.3 if name == "a" else 1.0),
    )


def test_splits_of_the_cold_protocols() -> None:
    data = {f: fake_family(f, k) for k, f in enumerate(SEQS)}
    f3 = cold_split_parts("cold-conditions", data)
    assert [p[0] for p in f3] == [
        "seq1_cloudy1->seq1", "seq1_night1->seq1", "seq2_cloudy1->seq2", "seq2_night1->seq2",
    ]  # fmt: skip
    _sid, _a, _b, tr, te = f3[0]
    assert tr.run_names == ("seq1_cloudy1",)
    assert te.run_names == ("seq1_cloudy2", "seq1_night1", "seq1_night2")
    f4 = cold_split_parts("cold-paths", data)
    assert [(p[0], p[1], p[2]) for p in f4] == [
        ("seq1_cloudy1->seq2", "seq1", "seq2"), ("seq2_cloudy1->seq1", "seq2", "seq1"),
    ]  # fmt: skip
    assert f4[0][4].run_names == tuple(SEQS["seq2"])


def test_cold_tables_are_the_per_sequence_hit_rates(tmp_path: Path) -> None:
    exp = parse_experiment(TOML)
    res = run_experiment(
        exp,
        components=_components(
            lambda spec, seed: {f: fake_family(f, k) for k, f in enumerate(SEQS)}
        ),
    )
    f3, f4 = res.tables
    assert "rec" in f3.spec.methods  # the recommended model beside DBMM
    rows = conditions_table(res, f3)
    row = next(
        r for r in rows if r.train == "seq1_cloudy1" and r.test_condition == "night"
        and r.method == "dbmm"
    )  # fmt: skip
    p = res.predictions[("seq1_cloudy1->seq1", "dbmm", 0)]
    want = [
        100.0 * np.mean(p.y_pred[p.runs == r] == p.y_true[p.runs == r])
        for r in ("seq1_night1", "seq1_night2")
    ]
    assert row.hit_rate.n == 2
    assert row.hit_rate.mean == pytest.approx(np.mean(want))
    assert row.hit_rate.std == pytest.approx(np.std(want, ddof=1))
    assert {r.method for r in rows} >= {"dbmm", "best"}
    # Fig. 4: classes absent from the test path are empty, present ones are exact-class hits
    rows4 = paths_table(res, f4)
    toilet = next(r for r in rows4 if r.split == "seq2_cloudy1->seq1" and r.class_name == "toilet")
    assert toilet.hit_rate.n == 0 and toilet.hit_rate.mean is None
    office = next(
        r for r in rows4 if r.split == "seq1_cloudy1->seq2" and r.class_name == "person office"
        and r.method == "dbmm"
    )  # fmt: skip
    p4 = res.predictions[("seq1_cloudy1->seq2", "dbmm", 0)]
    # seq1 trains on two_person_office only: seq2's one-person office is never hit
    assert "one_person_office" not in CLASSES["seq1"]
    assert office.hit_rate.mean == 0.0 and office.hit_rate.n == len(SEQS["seq2"])
    assert p4.proba.shape[1] == len(p4.class_names)
    out = tmp_path / "rep"
    write_report(res, out)
    md = (out / "report.md").read_text()
    assert "Hit rate (%) per test condition" in md and "Per-class hit rate" in md
    for fig in ("table-F3_cold-conditions.png", "table-F4_cold-paths.png"):
        assert (out / "figures" / "cold-test" / fig).stat().st_size > 5000
    js = json.loads((out / "results.json").read_text())
    t3 = js["experiments"][0]["tables"][0]
    assert t3["protocol"] == "cold-conditions" and len(t3["cold"]) == len(rows)


def _real_layout(root: Path) -> Path:
    """Three Saarbruecken sequences as COLD ships them (data.bag + labels.dat)."""
    for k, name in enumerate(("seq1_cloudy1", "seq1_cloudy2", "seq1_night1")):
        d = root / name
        d.mkdir(parents=True)
        times = [1000.0 * k + t for t in range(12)]
        write_ros1(d / "data.bag", odom=False, times=times)
        codes = ["1-CR-1", "1-2PO-1", "1-DW-1"]
        (d / "labels.dat").write_text(
            "".join(f"{i} {t:.3f} {codes[i % 3]}\n" for i, t in enumerate(times))
        )
    return root


def test_data_source_cold_reads_real_cold_folders(tmp_path: Path) -> None:
    """With the data root holding COLD sequence folders, the source reads the real scans."""
    root = _real_layout(tmp_path / "cold")
    exp = parse_experiment(TOML.replace('source = "cold"', f'source = "cold"\nroot = "{root}"'))
    data = load_data(exp.data, 0)
    assert list(data) == ["seq1"]
    s = data["seq1"]
    assert s.run_names == ("seq1_cloudy1", "seq1_cloudy2", "seq1_night1")
    assert s.class_names == ("corridor", "two_person_office")
    assert (s.labels == -1).sum() == 12  # the doorway scans: unlabeled
    assert s.meta["portion"] == "A" and s.meta["path"] == "standard"
    exp = parse_experiment(TOML.replace('source = "cold"', f'source = "cold"\nroot = "{root}"'))
    exp = type(exp).from_dict({**exp.raw, "tables": [exp.raw["tables"][0]]})
    res = run_experiment(exp, components=_components(load_data))
    assert res.tables[0].splits == ["seq1_cloudy1->seq1", "seq1_night1->seq1"]


def test_nine_classes_with_a_class_missing_from_training() -> None:
    """DBMM with nine classes when a training sequence lacks one: weights sum to 1, the
    posteriors are finite and normalised over the fitted classes, the missing class gets
    probability 0 in the nine-class list, and the reliability is computed over nine."""
    from placelab.classifier import proba_for
    from placelab.evaluation import calibration
    from placelab.models import make_model

    rng = np.random.default_rng(0)
    k = len(NINE_CLASSES)
    centres = rng.normal(0, 3, (k, 50))
    y = np.repeat(np.arange(k), 40)
    train = y != 6  # no printer area in the training sequence
    X = centres[y] + rng.normal(0, 1.0, (len(y), 50))
    runs = np.repeat(["s1", "s2"], len(y) // 2)
    model = make_model("dbmm", random_state=0).fit(X[train], y[train], runs=runs[train])
    assert len(model.classes_) == k - 1 and 6 not in model.classes_
    w = np.asarray(model.weights_)
    assert np.all(w >= 0) and w.sum() == pytest.approx(1.0)
    p = model.predict_proba(X, runs=runs)
    assert np.isfinite(p).all() and np.allclose(p.sum(axis=1), 1.0)
    full = proba_for(p, np.asarray(NINE_CLASSES)[model.classes_], NINE_CLASSES)
    assert full.shape == (len(y), k) and np.all(full[:, 6] == 0.0)
    assert (full.argmax(axis=1)[train] == y[train]).mean() > 0.9
    cal = calibration(y, full)
    assert 0.0 <= cal.ece <= 100.0  # percent
    hmm = make_model("hmm", random_state=0).fit(X[train], y[train], runs=runs[train])
    t = np.asarray(hmm.transmat_)
    assert t.shape == (k - 1, k - 1) and np.allclose(t.sum(axis=1), 1.0)


@pytest.mark.slow
@pytest.mark.shared
def test_evaluate_cold_through_the_cli(datasets_raw: Path, tmp_path: Path) -> None:
    """`placelab evaluate cold` on the real annotations (smaller: a scan every 0.6 m)."""
    from placelab.cli.app import main

    out = tmp_path / "rep"
    code = main(
        ["evaluate", "cold", "-o", str(out), "--data", str(datasets_raw), "--scale", "0.25"]
    )
    assert code == 0
    for f in ("report.md", "results.json", "figures/cold/table-F3_cold-conditions.png",
              "figures/cold/table-F4_cold-paths.png"):  # fmt: skip
        assert (out / f).is_file(), f
    js = json.loads((out / "results.json").read_text())
    f3 = js["experiments"][0]["tables"][0]
    assert len(f3["splits"]) == 10  # 2 + 2 + 3 + 3 training conditions
    assert {r["tag"] for r in f3["cold"]} == {"StdA", "ExtA", "StdB", "ExtB"}
    assert js["experiments"][0]["config"]["data"]["options"] == {"spacing": 0.15}
