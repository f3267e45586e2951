"""The ``sim2real`` experiment: ablation variants, their schema, the runner and the report."""

from __future__ import annotations

import copy
import csv
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from placelab.classifier import DEFAULT_RANGE_CAP, PlaceClassifier
from placelab.evaluation import (
    DataSpec,
    EvaluationError,
    Experiment,
    load_experiment,
    run_experiment,
    write_report,
)
from placelab.evaluation.ablation import ablation_rows
from placelab.evaluation.experiment import RealismSpec
from placelab.scan import ScanSet
from placelab.sim import REALISM_PARTS, Realism
from test_eval_fakes import fake_building, fake_components, fake_features

SHIPPED = Path(__file__).resolve().parents[1] / "src/placelab/experiments/sim2real.toml"


def _base(**extra: Any) -> dict[str, Any]:
    d: dict[str, Any] = {
        "name": "abl",
        "train_data": {"source": "fr-synthetic", "laser": "intel"},
        "data": {"source": "intel-real"},
        "features": {"range_cap": "default"},
        "methods": {"m": {"model": "svm-b"}},
        "variants": [
            {"id": "default"},
            {"id": "no-people", "realism": {"without": ["people"]}},
            {"id": "no-cap", "range_cap": "none"},
            {"id": "clean", "realism": "none", "label": "clean simulator"},
            {"id": "adapt", "adapt": True},
        ],
        "tables": [
            {
                "id": "A",
                "protocol": "transfer",
                "methods": ["m"],
                "variants": ["default", "no-people", "no-cap", "clean", "adapt"],
                "domain_score": True,
                "figures": ["ablation"],
            }
        ],
    }
    d.update(extra)
    return d


# ----------------------------------------------------------------------------- schema
def test_variants_resolve_their_training_data_and_features() -> None:
    exp = Experiment.from_dict(_base())
    assert list(exp.variants) == ["default", "no-people", "no-cap", "clean", "adapt"]
    default, nop, nocap, clean, adapt = exp.variants.values()
    assert adapt.adapt and not default.adapt
    assert adapt.train_data == default.train_data and adapt.features == default.features
    assert exp.features["range_cap"] == DEFAULT_RANGE_CAP
    assert default.train_data == exp.train_data and default.train_data.realism is None
    assert default.features == {"range_cap": DEFAULT_RANGE_CAP}
    assert nop.train_data.realism == RealismSpec("default", ("people",))
    assert nop.train_data.realism.build() == Realism().without("people")
    assert nop.train_data.laser == "intel"
    assert nocap.features == {"range_cap": None} and nocap.train_data == exp.train_data
    assert clean.train_data.realism is not None
    assert clean.train_data.realism.build() == Realism.none()
    assert clean.display == "clean simulator" and nop.display == "no-people"
    assert exp.tables[0].variants == ("default", "no-people", "no-cap", "clean", "adapt")
    # what ran goes into results.json, and a table's JSON form parses again
    js = exp.to_dict()
    assert js["variants"][1]["train_data"]["realism"] == {"base": "default", "without": ["people"]}
    again = Experiment.from_dict({**exp.raw, "tables": [exp.tables[0].to_dict()]})
    assert again.tables == exp.tables


def test_realism_on_a_data_section_reaches_the_simulator() -> None:
    spec = DataSpec.from_dict({"source": "fr-synthetic", "realism": {"base": "all"}})
    assert spec.realism is not None and spec.realism.build() == Realism.all()
    assert DataSpec.from_dict(spec.to_dict()) == spec


def test_every_data_source_has_a_loader_and_declared_rules() -> None:
    from placelab.evaluation.data import LOADERS
    from placelab.evaluation.experiment import DATA_SOURCES, SIMULATED_SOURCES

    assert list(LOADERS) == list(DATA_SOURCES)
    assert SIMULATED_SOURCES == ("fr-synthetic", "fr-maps")
    d = {"name": "x", "data": {"source": "intel-real"}, "train_data": {"source": "cold"},
         "methods": {"a": {"model": "a"}}, "tables": [{"protocol": "intra", "methods": ["a"]}]}
    exp = Experiment.from_dict(d).with_overrides(scale=0.5, data_root="/d")
    assert exp.data.root == "/d" and exp.data.scale == 1.0  # real, not scalable
    assert exp.train_data is not None and exp.train_data.scale == 0.5


def test_scale_and_data_overrides_reach_a_variants_own_training_data() -> None:
    d = _base()
    d["variants"].append(
        {"id": "map", "train_data": {"source": "fr-maps", "scale": 2.0,
                                     "options": {"buildings": ["intel"]}}}
    )  # fmt: skip
    exp = Experiment.from_dict(d).with_overrides(scale=0.25, data_root="/data")
    assert exp.variants["map"].train_data.scale == 0.5
    assert exp.variants["map"].train_data.root == "/data"
    assert exp.variants["no-people"].train_data.scale == 0.25
    assert exp.data.root == "/data"


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        (lambda d: d["variants"][1].update(realism={"without": ["furniture"]}), "furniture"),
        (lambda d: d["variants"][1].update(realism="some"), "expected one of"),
        (lambda d: d["variants"][1].update(realism={"base": "none", "without": ["people"]}),
         "every part off already"),
        (lambda d: d["variants"][2].update(range_cap=-3), "expected metres > 0"),
        (lambda d: d["variants"][2].update(range_cap="off"), "'default' or 'none'"),
        (lambda d: d["variants"][0].update(colour="red"), "unknown field(s) ['colour']"),
        (lambda d: d["variants"][0].update(id="a b"), "variants[0].id"),
        (lambda d: d["variants"].append({"id": "default"}), "duplicate id 'default'"),
        (lambda d: d["tables"][0].update(variants=["default", "nope"]), "unknown variant 'nope'"),
        (lambda d: d["tables"][0].update(protocol="intra"), "goes with protocol 'transfer'"),
        (lambda d: d["variants"][1].update(train_data={"source": "intel-real"}),
         "not simulated"),
        (lambda d: d["data"].update(realism="none"), "data.realism: source 'intel-real'"),
        (lambda d: d["features"].update(range_cap="big"), "features.range_cap"),
        (lambda d: d.pop("train_data"), "a variant needs training data"),
        (lambda d: d["variants"][4].update(adapt="yes"), "variants[4].adapt: expected bool"),
    ],
)
def test_bad_variants_are_errors_naming_the_field(change: Any, needle: str) -> None:
    d = copy.deepcopy(_base())
    change(d)
    with pytest.raises(EvaluationError) as exc:
        Experiment.from_dict(d)
    assert needle in str(exc.value)
    if "furniture" in needle:
        assert all(p in str(exc.value) for p in REALISM_PARTS)


def test_the_shipped_experiment_is_the_ablation_of_the_default_path() -> None:
    exp = load_experiment("sim2real")
    assert exp.source_path is not None and Path(exp.source_path).samefile(SHIPPED)
    assert exp.train_data is not None and exp.train_data.source == "fr-synthetic"
    assert exp.train_data.laser == "intel" and exp.train_data.scale == 1.0
    assert exp.train_data.options == {}  # the whole default suite, as `simulate` writes it
    assert exp.data.source == "real-logs"
    assert exp.features == {"invalid_policy": "range_max", "range_cap": DEFAULT_RANGE_CAP}
    assert {"dbmm", "dbmm-learned"} <= {m.model for m in exp.methods.values()}
    s1, s2 = exp.tables[:2]
    assert s1.domain_score and s2.domain_score
    assert s1.tests == ("intel",) and s2.tests[0] == "intel"
    first = exp.variants[s1.variants[0]]
    assert first.train_data == exp.train_data and first.features == exp.features
    # every part the default has on is switched off in exactly one row
    off = [exp.variants[v].train_data.realism for v in s1.variants]
    parts = [r.without[0] for r in off if r is not None and r.base == "default"]
    assert sorted(parts) == sorted(Realism().enabled)
    rows = [exp.variants[v] for v in s1.variants]
    assert any(v.features["range_cap"] is None and v.train_data == exp.train_data for v in rows)
    assert any(v.train_data.realism == RealismSpec("none") for v in rows)
    (adapt,) = [v for v in rows if v.adapt]
    assert adapt.train_data == first.train_data and adapt.features == first.features
    own = exp.variants[s2.variants[0]]
    assert own.train_data.source == "fr-maps" and own.train_data.options["buildings"] == ["intel"]
    assert own.train_data.laser == "intel" and own.train_data.realism is None
    assert [exp.variants[v].adapt for v in s2.variants][:4] == [False, False, False, True]
    assert {exp.variants[v].align for v in s2.variants} == {"none", "standardise", "coral"}


# ----------------------------------------------------------------------------- runner
class _Recorder:
    """Fake data and features that record what the runner asked for."""

    def __init__(self) -> None:
        self.loads: list[DataSpec] = []
        self.configs: list[dict[str, Any]] = []

    def load(self, spec: DataSpec, seed: int) -> dict[str, ScanSet]:
        self.loads.append(spec)
        if spec.source == "intel-real":
            return {"intel": fake_building("intel", 99, n_runs=1)}
        return {b: fake_building(b, seed + k) for k, b in enumerate(("s1", "s2"))}

    def features(self, scans: ScanSet, config: Mapping[str, Any]) -> np.ndarray:
        self.configs.append(dict(config))
        x = fake_features(scans, config)
        if config.get("range_cap") is None:
            x = x * 1.5
        return x


def test_a_tiny_ablation_end_to_end(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    rec = _Recorder()
    comp = fake_components()
    comp.load_data, comp.extract_features = rec.load, rec.features
    fits: list[int] = []
    make = comp.make_model

    def counting(name: str, params: Mapping[str, Any], seed: int) -> Any:
        fits.append(seed)
        return make(name, params, seed)

    comp.make_model = counting
    adapted: list[int] = []
    real_adapt = PlaceClassifier.adapt

    def spy(self: PlaceClassifier, scans: ScanSet, **kw: Any) -> PlaceClassifier:
        adapted.append(len(scans))
        return real_adapt(self, scans, **kw)

    monkeypatch.setattr(PlaceClassifier, "adapt", spy)
    exp = Experiment.from_dict(_base(repetitions=2))
    res = run_experiment(exp, components=comp)
    # each distinct training data is loaded once per repetition, the test log once
    train_loads = [s for s in rec.loads if s.source != "intel-real"]
    assert len(train_loads) == 2 * 3  # default (shared by no-cap), no-people, clean
    assert len([s for s in rec.loads if s.source == "intel-real"]) == 1
    assert {c["range_cap"] for c in rec.configs} == {DEFAULT_RANGE_CAP, None}
    # one fit per distinct (training data, features) and repetition: "adapt" shares
    # the default's; the adaptation ran once per repetition, on the 40 test scans
    assert len(fits) == 2 * 4
    assert adapted == [40, 40]
    (t,) = res.tables
    assert t.splits == [f"{v}:fr-synthetic->intel" for v in t.spec.variants]
    assert t.variant_of == {s: s.split(":")[0] for s in t.splits}
    assert set(t.domain) == set(t.splits)
    assert all(0.0 <= st.mean <= 1.0 and st.n == 2 for st in t.domain.values())
    rows = ablation_rows(res, t)
    assert [r.variant for r in rows] == list(t.spec.variants)
    assert rows[0].delta_f_bar == 0.0 and rows[0].train_scans == 2 * 2 * 40
    for r in rows:
        assert set(r.recall) == {"corridor", "room", "doorway"}
        for st in (r.f_bar, r.accuracy, r.domain_auc, *r.recall.values()):
            assert st is not None and math.isfinite(st.mean) and st.n == 2
        assert r.delta_f_bar == pytest.approx(r.f_bar.mean - rows[0].f_bar.mean)
    # the features of each variant's own configuration went into its fits
    assert res.predictions[(t.splits[2], "m", 0)].metrics is not None

    report = write_report(res, tmp_path)
    md = report.read_text()
    header = next(line for line in md.splitlines() if line.startswith("| variant"))
    for col in ("train scans", "**F-bar**", "Δ F-bar", "domain AUC", "Re corridor", "Re room",
                "Re doorway", "accuracy"):  # fmt: skip
        assert col in header
    table_rows = [line for line in md.splitlines() if line.startswith("| clean simulator")]
    assert len(table_rows) == 1
    cells = [c.strip() for c in table_rows[0].strip("|").split("|")]
    assert all(c.replace("±", "").replace(" ", "").replace(".", "").replace("+", "").replace(
        "-", "").isdigit() for c in cells[1:])  # fmt: skip
    assert (tmp_path / "figures/abl/table-A_ablation_intel.png").stat().st_size > 5000
    js = json.loads((tmp_path / "results.json").read_text())
    entry = js["experiments"][0]["tables"][0]
    assert [r["variant"] for r in entry["ablation"]] == list(t.spec.variants)
    assert set(entry["domain"]) == set(t.splits)
    with (tmp_path / "metrics.csv").open() as fh:
        auc = [r for r in csv.DictReader(fh) if r["metric"] == "domain_auc"]
    assert [r["split"] for r in auc] == t.splits
    assert [float(r["mean"]) for r in auc] == pytest.approx([t.domain[s].mean for s in t.splits])


def test_a_domain_score_beside_an_ordinary_transfer_table(tmp_path: Path) -> None:
    rec = _Recorder()
    comp = fake_components()
    comp.load_data, comp.extract_features = rec.load, rec.features
    d = _base()
    d.pop("variants")
    d["tables"] = [{"id": "T", "protocol": "transfer", "methods": ["m"], "domain_score": True}]
    res = run_experiment(Experiment.from_dict(d), components=comp)
    (t,) = res.tables
    assert list(t.domain) == ["fr-synthetic->intel"]
    md = write_report(res, tmp_path, figures=False).read_text()
    assert "Domain score (AUC, 0.5 = no gap): `fr-synthetic->intel` 0." in md


# ----------------------------------------------------------------------------- real data
@pytest.mark.slow
@pytest.mark.shared
def test_the_shipped_experiment_tiny_on_the_real_intel_log(
    datasets_raw: Path, tmp_path: Path
) -> None:
    """The shipped TOML, cut to one simulated building, four rows and one model, run on
    the real Intel log through the real simulator, features and models."""
    raw = copy.deepcopy(load_experiment("sim2real").raw)
    raw["train_data"]["options"] = {"buildings": ["synth-fr52"]}
    raw["methods"] = {"dbmm": raw["methods"]["dbmm"]}
    raw["data"]["options"]["logs"] = [
        e for e in raw["data"]["options"]["logs"] if e["name"] == "intel"
    ]
    keep = ["default", "no-clutter", "no-range-cap", "clean", "adapt"]
    raw["tables"] = [
        {**raw["tables"][0], "methods": ["dbmm"], "variants": keep},
        {**raw["tables"][1], "methods": ["dbmm"], "variants": ["own-map"], "tests": ["intel"]},
    ]
    exp = Experiment.from_dict(raw).with_overrides(scale=0.03, data_root=str(datasets_raw))
    res = run_experiment(exp)
    report = write_report(res, tmp_path)
    s1, s2 = res.tables
    for t, n in ((s1, len(keep)), (s2, 1)):
        rows = ablation_rows(res, t)
        assert len(rows) == n and all(r.test == "intel" for r in rows)
        for r in rows:
            assert set(r.recall) == {"corridor", "room", "doorway"}
            assert 0 < r.f_bar.mean <= 100 and 0 < r.accuracy.mean <= 100
            assert r.domain_auc is not None and 0.5 <= r.domain_auc.mean <= 1.0
            assert r.train_scans > 100
    # the clean simulator is told from the real log more easily than the default one
    auc = {r.variant: r.domain_auc.mean for r in ablation_rows(res, s1) if r.domain_auc}
    assert auc["clean"] > auc["default"]
    assert "own map (default realism)" in report.read_text()


@pytest.mark.shared
def test_the_own_map_rows_cast_what_simulate_map_writes(
    datasets_raw: Path, tmp_path: Path
) -> None:
    """``fr-maps`` with ``buildings = ["intel"]`` is the README's own-map command."""
    from placelab.cli.app import main
    from placelab.evaluation.data import load_fr_maps
    from placelab.io import read_scanset

    maps = datasets_raw / "ipa-freiburg-labeled-maps/training_maps/voronoi_random_field_training"
    assert main(["simulate", "--map", str(maps / "original_maps/lab_intel_original.png"),
                 "--labels", str(maps / "training_maps/training_intel.png"),
                 "--values", "77=room,115=corridor,179=doorway", "--resolution", "0.0438",
                 "--sensor", "intel", "--scale", "0.05", "-o", str(tmp_path)]) == 0  # fmt: skip
    cli = read_scanset(tmp_path / "lab_intel_original.npz")
    spec = DataSpec(source="fr-maps", laser="intel", scale=0.05, root=str(datasets_raw),
                    options={"buildings": ["intel"]})  # fmt: skip
    lib = load_fr_maps(spec, 0)["intel"]
    np.testing.assert_array_equal(lib.ranges, cli.ranges)
    np.testing.assert_array_equal(lib.label_names, cli.label_names)
