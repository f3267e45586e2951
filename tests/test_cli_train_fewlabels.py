"""``placelab train SIM --real LOG --real-labels FEW.csv --real-weight W`` through the real entry
point: simulated scans plus a few weighted labelled scans of a real log."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from placelab.cli.app import main
from placelab.io import write_scanset
from placelab.models import load_model
from test_cli_help import _consoles_follow_capsys  # noqa: F401  (autouse)


@pytest.fixture(scope="module")
def data(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    from placelab.sim import simulate_building

    d = tmp_path_factory.mktemp("fewlabels")
    sim = simulate_building("compact", seed=5, n_runs=2, scale=0.05, name="b1")
    (d / "sim").mkdir()
    write_scanset(sim, d / "sim" / "b1.npz")
    # the "real log": another building, its own labels replaced by a few in a CSV
    real = simulate_building("compact", seed=9, n_runs=1, scale=0.05, name="b2")
    write_scanset(real, d / "real.npz")
    names = np.asarray(real.label_names).astype(str)
    with open(d / "few.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["scan_index", "timestamp", "x", "y", "theta", "label"])
        rows = list(range(0, len(real), max(len(real) // 40, 1)))[:40]
        for i in rows:
            x, y, th = real.poses[i]
            w.writerow([i, f"{real.timestamps[i]:.6f}", x, y, th, names[i]])
        w.writerow([rows[-1] + 1, f"{real.timestamps[rows[-1] + 1]:.6f}", 0, 0, 0, "unknown"])
    return {"sim": d / "sim", "real": d / "real.npz", "few": d / "few.csv", "n_real": len(real)}


def _train(data: dict[str, Any], out: Path, *extra: str) -> int:
    return main([
        "train", str(data["sim"]), "--real", str(data["real"]), "--real-labels",
        str(data["few"]), "--no-validate", "-o", str(out), *extra,
    ])  # fmt: skip


def test_train_with_a_few_real_labels_counts_and_weighs_them(
    data: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "m.skops"
    assert _train(data, out, "--real-weight", "0.5", "--real-balance", "scan") == 0
    err = capsys.readouterr().err
    n_real = data["n_real"]
    assert "40 labelled scan(s) fitted, each weighing" in err
    assert "together 0.5 x the" in err
    assert f"{n_real - 40} of its {n_real} scans unlabelled and left out" in err
    _, meta = load_model(out)
    assert str(data["real"]) in meta["inputs"]


def test_the_real_weight_changes_the_model(data: dict[str, Any], tmp_path: Path) -> None:
    probas = []
    for w in ("0.05", "3"):
        out = tmp_path / f"m{w}.skops"
        assert _train(data, out, "--real-weight", w, "--model", "svm-bp") == 0
        model, _ = load_model(out)
        probas.append(model.predict_proba(np.random.default_rng(0).normal(size=(20, 50))))
    assert np.abs(probas[0] - probas[1]).max() > 1e-3


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--real-labels", "FEW"], "need --real LOG"),
        (["--real", "REAL"], "--real-labels FILE"),
        (["--real", "REAL", "--real-labels", "FEW", "--real-weight", "0"], "expected a weight > 0"),
        (["--real-balance", "class"], "need --real LOG"),
        (["--real", "REAL", "--real-labels", "FEW", "--real-balance", "x"], "scan, class"),
        (["--real", "REAL", "--real-labels", "FEW", "--real-align", "coral"], "none or standard"),
    ],
)
def test_real_options_without_their_partner_are_usage_errors(
    data: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str],
    args: list[str], message: str,
) -> None:  # fmt: skip
    sub = {"FEW": str(data["few"]), "REAL": str(data["real"])}
    argv = ["train", str(data["sim"]), "-o", str(tmp_path / "m.skops")]
    code = main(argv + [sub.get(a, a) for a in args])
    assert code == 2
    assert message in " ".join(capsys.readouterr().err.split())


def test_a_model_that_cannot_take_weights_is_refused(
    data: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = _train(data, tmp_path / "m.skops", "--model", "dbmm-learned-rgbd")
    assert code != 0
    assert "cannot take sample weights" in " ".join(capsys.readouterr().err.split())


def test_class_balance_and_alignment_are_said_and_change_the_model(
    data: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from placelab.classifier import PlaceClassifier
    from placelab.io import read_scans

    real = read_scans(data["real"])
    out = tmp_path / "bal.skops"
    assert _train(data, out, "--real-balance", "class", "--real-align", "standardise") == 0
    err = " ".join(capsys.readouterr().err.split())
    assert " per corridor scan" in err and "x the other scans of its class" in err
    assert "classify it with --align standardise" in err
    plain = tmp_path / "plain.skops"
    assert _train(data, plain, "--real-balance", "scan", "--real-align", "none") == 0
    a = PlaceClassifier.load(out).predict_proba(real, align="standardise")
    b = PlaceClassifier.load(plain).predict_proba(real)
    assert np.abs(a - b).max() > 1e-3
