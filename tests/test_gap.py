"""The sim-to-real domain gap: the library function on synthetic features, and ``placelab gap``
through the real entry point on a small simulated set and a real log of ../shared."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from placelab.cli.app import main
from placelab.evaluation import DomainGap, EvaluationError, domain_gap
from placelab.evaluation.gap import plot_gap, standardised_differences


def test_same_distribution_scores_near_chance_and_shifted_scores_high() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(600, 4)), rng.normal(size=(500, 4))
    same = domain_gap(a, b, feature_names=list("abcd"))
    assert isinstance(same, DomainGap)
    assert 0.4 < same.auc < 0.6
    assert len(same.auc_folds) == 5 and (same.n_sim, same.n_real) == (600, 500)
    b2 = b.copy()
    b2[:, 2] += 3.0  # one feature moved by 3 standard deviations
    moved = domain_gap(a, b2, feature_names=list("abcd"))
    assert moved.auc > 0.95
    top = moved.top(1)[0]
    assert top.name == "c" and top.d == pytest.approx(3.0, abs=0.3)
    d = moved.to_dict()
    assert json.loads(json.dumps(d))["differences"][0]["name"] == "c"


def test_differences_sign_and_constant_features() -> None:
    sim = np.array([[0.0, 1.0], [2.0, 1.0], [4.0, 1.0]])
    real = np.array([[1.0, 1.0], [3.0, 1.0], [5.0, 1.0]])
    diffs = standardised_differences(sim, real, ["x", "const"])
    assert diffs[0].name == "x" and diffs[0].d > 0  # real larger: positive
    assert diffs[1].d == 0.0  # constant and equal in both


def test_subsample_caps_the_classifier_input_but_not_the_differences() -> None:
    rng = np.random.default_rng(1)
    g = domain_gap(rng.normal(size=(300, 2)), rng.normal(size=(80, 2)) + 1.0,
                   feature_names=["u", "v"], max_per_domain=50)  # fmt: skip
    assert (g.n_sim, g.n_real) == (50, 50)
    assert g.differences[0].mean_real == pytest.approx(1.0, abs=0.3)


def test_bad_input_names_the_problem() -> None:
    with pytest.raises(EvaluationError, match="3 feature columns, but 2"):
        domain_gap(np.zeros((10, 3)), np.zeros((10, 3)), feature_names=["a", "b"])
    with pytest.raises(EvaluationError, match="at least 5 scans"):
        domain_gap(np.zeros((3, 2)), np.zeros((10, 2)), feature_names=["a", "b"])


def test_plot_gap_writes_a_png(tmp_path: Path) -> None:
    rng = np.random.default_rng(2)
    g = domain_gap(rng.normal(size=(50, 3)), rng.normal(size=(50, 3)) + 1,
                   feature_names=["a", "b", "c"])  # fmt: skip
    png = plot_gap(g, tmp_path / "g.png", top_k=2)
    img = np.asarray(Image.open(png).convert("L"))
    assert img.shape[0] > 100 and (img < 200).mean() > 0.005


@pytest.mark.shared
def test_gap_command_on_a_real_log(datasets_raw: Path, tmp_path: Path) -> None:
    log = datasets_raw / "radish-carmen-corrected" / "intel-corrected.log.gz"
    sim = tmp_path / "sim"
    args = ["simulate", "--building", "fr52", "--laser", "intel", "--scale", "0.2"]
    assert main([*args, "-o", str(sim)]) == 0
    js, png = tmp_path / "gap.json", tmp_path / "gap.png"
    rc = main(["gap", str(sim), str(log), "-o", str(js), "--plot", str(png),
               "--range-cap", "10"])  # fmt: skip
    assert rc == 0
    res = json.loads(js.read_text())
    g = res[str(log)]
    assert 0.5 <= g["auc"] <= 1.0 and g["n_real"] == 910
    assert g["meta"]["feature_config"]["range_cap"] == 10.0
    ds = [abs(f["d"]) for f in g["differences"]]
    assert len(ds) == 50 and ds == sorted(ds, reverse=True)
    assert png.stat().st_size > 1000


@pytest.mark.shared
def test_gap_command_refuses_another_layout(datasets_raw: Path, tmp_path: Path) -> None:
    log = datasets_raw / "radish-carmen-corrected" / "freiburg-101-corrected.log.gz"
    sim = tmp_path / "sim"
    args = ["simulate", "--building", "fr52", "--laser", "intel", "--scale", "0.1"]
    assert main([*args, "-o", str(sim)]) == 0
    assert main(["gap", str(sim), str(log)]) == 2
