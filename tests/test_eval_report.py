"""The runner and the report writer on fake components: files exist, parse, and every number
equals what the metrics compute on the saved per-scan predictions."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from placelab.evaluation import (
    Components,
    EvaluationError,
    MixtureInfo,
    aggregate_metrics,
    classification_metrics,
    parse_experiment,
    run_experiment,
    write_report,
)
from test_eval_fakes import FAKE_TOML, FakeModel, fake_components, fake_features, fake_load


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    exp = parse_experiment(FAKE_TOML)
    res = run_experiment(exp, components=fake_components())
    out = tmp_path_factory.mktemp("report")
    write_report(res, out)
    return out


def _read_predictions(path: Path) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    pcols = [c for c in rows[0] if c.startswith("p_")]
    names = [c[2:] for c in pcols]
    y_true = np.array([names.index(r["true_label"]) if r["true_label"] else -1 for r in rows])
    y_pred = np.array([names.index(r["label"]) for r in rows])
    proba = np.array([[float(r[c]) for c in pcols] for r in rows])
    assert [int(r["scan_index"]) for r in rows] == list(range(len(rows)))
    return names, y_true, y_pred, proba


def test_report_files_exist(report: Path) -> None:
    md = (report / "report.md").read_text()
    for tid in ("III", "IV", "V"):
        assert f"### Table {tid}:" in md
    assert "best single SVM*" in md
    figs = sorted((report / "figures" / "fake").glob("*.png"))
    names = {f.name for f in figs}
    assert {"table-IV_map_a.png", "table-IV_reliability.png", "table-V_confusion.png"} <= names
    for f in figs:  # real PNGs, not empty files
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f.stat().st_size > 5000
    # every figure linked from report.md exists
    for line in md.splitlines():
        if line.startswith("!["):
            assert (report / line.split("](")[1].rstrip(")")).is_file()


def test_results_json_matches_saved_predictions(report: Path) -> None:
    js = json.loads((report / "results.json").read_text())
    assert js["versions"]["placelab"] and js["versions"]["scikit-learn"]
    exp = js["experiments"][0]
    assert exp["seed"] == 3 and exp["repetitions"] == 2
    assert exp["config"]["methods"]["lr"]["model"] == "svm-b"
    by_key: dict[tuple[str, str], list[dict]] = {}
    for entry in exp["predictions"]:
        names, y_true, y_pred, proba = _read_predictions(report / entry["file"])
        assert np.allclose(proba.sum(axis=1), 1.0, atol=1e-4)
        m = classification_metrics(y_true, y_pred, names)
        assert m.confusion.tolist() == entry["metrics"]["confusion"]
        assert m.f_bar == pytest.approx(entry["metrics"]["f_bar"])
        by_key.setdefault((entry["split"], entry["method"]), []).append(m)
    for table in exp["tables"]:
        for cell in table["cells"]:
            agg = aggregate_metrics(by_key[(cell["split"], cell["method"])])
            got = cell["metrics"]
            assert got["f_bar"]["mean"] == pytest.approx(agg.f_bar.mean)
            assert got["f_bar"]["std"] == pytest.approx(agg.f_bar.std)
            assert got["accuracy"]["mean"] == pytest.approx(agg.accuracy.mean)
    assert {tuple(s) for s in [exp["tables"][2]["splits"]]} == {("a->b", "b->a")}


def test_report_md_and_csv_carry_the_same_numbers(report: Path) -> None:
    js = json.loads((report / "results.json").read_text())
    cell = js["experiments"][0]["tables"][0]["cells"][0]
    fbar = cell["metrics"]["f_bar"]
    md = (report / "report.md").read_text()
    assert f"{fbar['mean']:.1f} ± {fbar['std']:.1f}" in md
    with (report / "metrics.csv").open(newline="") as fh:
        rows = [
            r
            for r in csv.DictReader(fh)
            if r["table"] == "III"
            and r["split"] == cell["split"]
            and r["method"] == cell["method"]
            and r["metric"] == "f_bar"
        ]
    assert len(rows) == 1 and float(rows[0]["mean"]) == pytest.approx(fbar["mean"])


def test_best_of_picks_the_highest_test_fbar(report: Path) -> None:
    js = json.loads((report / "results.json").read_text())
    t4 = js["experiments"][0]["tables"][1]
    # lr-weak is only in best_of, not in the table's methods: it is run and measured anyway
    assert {c["method"] for c in t4["cells"]} >= {"lr", "lr-weak"}
    for split, chosen in t4["best"].items():
        cells = {
            c["method"]: c["metrics"]["f_bar"]["mean"]
            for c in js["experiments"][0]["tables"][0]["cells"]
            if c["split"] == split
        }
        assert cells[chosen] == max(cells.values())


@pytest.mark.parametrize(
    ("patch", "match"),
    [
        (('protocol = "cross"', 'protocol = "sideways"'), "protocol"),
        (('methods = ["lr"]\n', 'methods = ["nope"]\n'), "unknown method 'nope'"),
        (("repetitions = 2", "repetitions = 0"), "repetitions"),
        (("[data]", "bogus = 1\n[data]"), "unknown field"),
        (('source = "fr-synthetic"', 'source = "mars"'), "data.source"),
    ],
)
def test_bad_experiment_files_name_the_field(patch: tuple[str, str], match: str) -> None:
    with pytest.raises(EvaluationError, match=match):
        parse_experiment(FAKE_TOML.replace(*patch), source="x.toml")


def test_sweep_expands_and_shares_one_fit() -> None:
    exp = parse_experiment(FAKE_TOML)
    keys = [k for k in exp.methods if k.startswith("sweep[")]
    assert keys == ["sweep[C=0.01]", "sweep[C=1.0]"]
    assert exp.methods[keys[1]].shares_fit_with == keys[0]
    assert exp.methods[keys[1]].predict_params == {"C": 1.0}


def test_layout_mismatch_between_train_and_test_is_an_error() -> None:
    from placelab.evaluation import Components
    from placelab.scan import BeamLayout, ScanSet
    from test_eval_fakes import fake_building

    def load(spec, seed):  # building b has 8 beams, a has 16
        b = fake_building("b", seed)
        b8 = ScanSet(
            np.asarray(b.ranges)[:, :8],
            BeamLayout.from_fov(180.0, 8),
            range_max=20.0,
            labels=b.labels,
            class_names=b.class_names,
            runs=b.runs,
        )
        return {"a": fake_building("a", seed), "b": b8}

    comp = fake_components()
    comp = Components(load, comp.extract_features, comp.make_model)
    text = (
        FAKE_TOML.split("[[tables]]")[0] + '[[tables]]\nid="V"\nprotocol="cross"\nmethods=["lr"]\n'
    )
    with pytest.raises(EvaluationError, match="beam layout"):
        run_experiment(parse_experiment(text), components=comp)


def _hall_in_b_only(figures: bool, repetitions: int = 1) -> Any:
    """The fake experiment where only building b has a 'hall'."""
    from placelab.evaluation import Components
    from test_eval_fakes import fake_building

    def load(spec, seed):
        b = fake_building("b", seed + 1)
        names = np.asarray(b.label_names).astype(object)
        names[::7] = "hall"
        return {"a": fake_building("a", seed), "b": b.with_labels(names.tolist())}

    comp = fake_components()
    comp = Components(load, comp.extract_features, comp.make_model)
    text = FAKE_TOML.replace("repetitions = 2", f"repetitions = {repetitions}")
    if not figures:
        text = text.replace(
            'figures = ["maps", "confusion", "bars", "reliability"]', "figures = []"
        )
    return run_experiment(parse_experiment(text), components=comp)


def test_buildings_with_different_classes(tmp_path: Path) -> None:
    """Only one building has a 'hall': rows, figures and the cross split still work."""
    res = _hall_in_b_only(figures=False)
    write_report(res, tmp_path)
    md = (tmp_path / "report.md").read_text()
    assert "| Re hall |" in md
    cross = next(t for t in res.tables if t.spec.id == "V")
    # the a->b model never saw a hall: recall 0 for it, counted in F-bar
    assert cross.cells[("a->b", "lr")].per_class["hall"].recall.mean == 0.0
    assert (tmp_path / "figures" / "fake" / "table-V_confusion.png").is_file()


def test_show_best_of_false_keeps_only_the_best_column(tmp_path: Path) -> None:
    text = FAKE_TOML.replace(
        'best_of = ["lr", "lr-weak"]', 'best_of = ["lr", "lr-weak"]\nshow_best_of = false'
    )
    res = run_experiment(parse_experiment(text), components=fake_components())
    from placelab.evaluation.report import table_markdown

    t4 = next(t for t in res.tables if t.spec.id == "IV")
    header = table_markdown(t4, res.labels, 2).splitlines()[0]
    assert "best single SVM*" in header and "<br>LR |" not in header
    assert ("a", "lr") in t4.cells  # still measured


def test_report_defines_its_terms_and_names_the_paper(report: Path) -> None:
    md = (report / "report.md").read_text()
    first_table = md.index("| |")
    for term in ("**F-bar** =", "**Re** *class* =", "**ECE** ="):
        assert md.index(term) < first_table  # defined before the first table uses it
    assert "Premebida et al., IROS 2015" in md
    assert "the seed" not in md.lower().replace("seed ", "seed_")  # "seed 3" (the RNG) is fine


def test_paper_names_replace_the_seed() -> None:
    from placelab.evaluation.report import paper_names

    assert paper_names("Seed Tables III-V") == "Premebida et al. (IROS 2015), Tables III-V"
    assert paper_names("as the seed's Table IV") == "as Premebida et al. (IROS 2015)'s Table IV"
    assert paper_names("Beyond the seed: x") == "Beyond Premebida et al. (IROS 2015): x"


def test_wide_tables_are_split_per_split(monkeypatch: pytest.MonkeyPatch) -> None:
    from placelab.evaluation import report as rep

    text = FAKE_TOML.replace("repetitions = 2", "repetitions = 1")
    res = run_experiment(parse_experiment(text), components=fake_components())
    cross = next(t for t in res.tables if t.spec.id == "V")
    one = rep.table_markdown(cross, res.labels, 1)
    n_cols = one.splitlines()[0].count("|") - 2
    assert one.count("|---|") == 1
    monkeypatch.setattr(rep, "MAX_TABLE_COLUMNS", n_cols - 1)
    split = rep.table_markdown(cross, res.labels, 1)
    assert split.count("|---|") == len(cross.splits) > 1
    for s in cross.splits:
        assert f"train -> test = `{s}`:" in split
    for line in split.splitlines():
        if line.startswith("| |"):
            assert line.count("|") - 2 <= n_cols - 1 and "<br>" not in line


def test_cross_cells_with_classes_the_training_never_had_are_flagged(tmp_path: Path) -> None:
    from placelab.evaluation.report import unseen_test_classes

    res = _hall_in_b_only(figures=False)
    unseen = unseen_test_classes(list(res.predictions.values()))
    assert unseen.get("a->b") == ["hall"]  # a has no hall; b's own model (b->a, intra b) has
    assert "b->a" not in unseen and "b" not in unseen
    write_report(res, tmp_path)
    md = (tmp_path / "report.md").read_text()
    header = next(line for line in md.splitlines() if line.startswith("| |") and "a->b" in line)
    cells = header.split(" | ")
    assert all(("†" in c) == c.startswith("a->b") for c in cells[1:])
    assert "† the test data has classes the training data never had (a->b: hall)" in md


MIXTURE_TOML = """
name = "mixture"
seed = 1
[data]
source = "fr-synthetic"
[methods.lr]
model = "svm-b"
[methods.mix]
model = "dbmm"
label = "MIX"
[[tables]]
id = "M"
protocol = "intra"
methods = ["lr", "mix"]
figures = []
"""


def test_a_mixtures_weights_reach_results_json_and_the_report(tmp_path: Path) -> None:
    """What a fitted mixture says about itself (``names_``, ``weights_``, ``entropies_``) is a
    :class:`MixtureInfo` on its predictions, written as results.json's ``model_info`` and as
    the report's weights line; a model without weights writes ``{}``."""

    class Mixture(FakeModel):
        names_ = ("svm_b", "svm_p")

        def fit(self, X: np.ndarray, y: np.ndarray, runs: Any = None) -> Mixture:
            super().fit(X, y, runs)
            self.weights_ = np.array([0.25, 0.75])
            self.entropies_ = np.array([0.5, 1.0])
            return self

    comps = Components(
        load_data=fake_load,
        extract_features=fake_features,
        make_model=lambda name, params, seed: Mixture() if name == "dbmm" else FakeModel(),
    )
    res = run_experiment(parse_experiment(MIXTURE_TOML), components=comps)
    info = {m: p.model_info for (_s, m, _r), p in res.predictions.items()}
    assert info == {
        "lr": MixtureInfo(),
        "mix": MixtureInfo({"svm_b": 0.25, "svm_p": 0.75}, {"svm_b": 0.5, "svm_p": 1.0}),
    }
    write_report(res, tmp_path, figures=False)
    preds = json.loads((tmp_path / "results.json").read_text())["experiments"][0]["predictions"]
    written = {p["method"]: json.dumps(p["model_info"]) for p in preds}
    assert written == {
        "lr": "{}",
        "mix": '{"weights": {"svm_b": 0.25, "svm_p": 0.75}, '
        '"entropies": {"svm_b": 0.5, "svm_p": 1.0}}',
    }
    md = (tmp_path / "report.md").read_text()
    assert "Mixture weights (repetition 0): " in md
    assert "MIX: svm_b 0.25 / svm_p 0.75 (H 0.50 / 1.00 nats)" in md
