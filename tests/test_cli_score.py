"""``placelab score`` through the real entry point: numbers checked against scikit-learn on a
predictions CSV read independently of placelab."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from sklearn.metrics import accuracy_score, confusion_matrix, precision_recall_fscore_support

from placelab.cli.app import main
from placelab.io import write_scanset
from test_cli_help import _consoles_follow_capsys  # noqa: F401  (autouse)


def _read(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _check_against_sklearn(entry: dict, y_true: list[str], y_pred: list[str]) -> None:
    """``entry`` (score --json) agrees with scikit-learn on the labelled scans."""
    classes = entry["class_names"]
    p, r, f, s = precision_recall_fscore_support(
        y_true, y_pred, labels=classes, zero_division=0
    )
    for k, c in enumerate(classes):
        pc = entry["per_class"][c]
        assert pc["support"] == s[k]
        if s[k]:
            assert pc["precision"] == pytest.approx(100 * p[k])
            assert pc["recall"] == pytest.approx(100 * r[k])
            assert pc["f_measure"] == pytest.approx(100 * f[k])
    present = [c for k, c in enumerate(classes) if s[k]]
    _, _, f_macro, _ = precision_recall_fscore_support(
        y_true, y_pred, labels=present, average="macro", zero_division=0
    )
    assert entry["f_bar"] == pytest.approx(100 * f_macro)
    assert entry["accuracy"] == pytest.approx(100 * accuracy_score(y_true, y_pred))
    assert entry["confusion"] == confusion_matrix(y_true, y_pred, labels=classes).tolist()


@pytest.fixture(scope="module")
def predicted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    """Two models' predictions (with true_label) on a labelled simulated test run."""
    from placelab.sim import simulate_building

    d = tmp_path_factory.mktemp("score")
    s = simulate_building("compact", seed=3, n_runs=2, scale=0.05, name="c")
    write_scanset(s.by_run(s.run_names[0]), d / "train.npz")
    write_scanset(s.by_run(s.run_names[1]), d / "test.npz")
    preds = []
    for name in ("svm-b", "svm-p"):
        model = d / f"{name}.skops"
        assert main(["train", str(d / "train.npz"), "-m", name, "--no-validate",
                     "-o", str(model)]) == 0  # fmt: skip
        pred = d / f"{name}.csv"
        assert main(["classify", str(d / "test.npz"), "-m", str(model), "-o", str(pred)]) == 0
        preds.append(pred)
    return d, preds[0], preds[1]


def test_score_uses_the_true_label_column_and_matches_sklearn(
    predicted: tuple[Path, Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    _, a, b = predicted
    capsys.readouterr()
    assert main(["score", str(a), str(b), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert [e["source"] for e in rep["entries"]] == [str(a), str(b)]
    for path, entry in zip((a, b), rep["entries"], strict=True):
        rows = [r for r in _read(path) if r["true_label"]]
        assert entry["n"] == len(rows) and entry["n_excluded"] == 0
        _check_against_sklearn(entry, [r["true_label"] for r in rows], [r["label"] for r in rows])
    # the table: one column block per file, every class a row
    assert main(["score", str(a), str(b)]) == 0
    text = capsys.readouterr().out
    assert "[1]" in text and "[2]" in text and "F-bar" in text and "accuracy" in text
    head = next(line for line in text.splitlines() if line.startswith("class"))
    assert head.count("precision") == 2


def test_score_counts_unlabelled_scans_and_scores_by_run(
    predicted: tuple[Path, Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, a, _ = predicted
    rows = _read(a)
    # a label file by scan_index: the first five scans unknown, one without a row
    labels = tmp_path / "labels.csv"
    with labels.open("w") as fh:
        fh.write("scan_index,label\n")
        for i, r in enumerate(rows):
            if i == 5:
                continue
            fh.write(f"{r['scan_index']},{'unknown' if i < 5 else r['true_label']}\n")
    capsys.readouterr()
    assert main(["score", str(a), "--labels", str(labels), "--json", "--by", "run"]) == 0
    rep = json.loads(capsys.readouterr().out)
    (entry,) = rep["entries"]  # one run in the file
    assert entry["run"] == rows[0]["run"]
    assert entry["n_excluded"] == 6 and entry["n"] == len(rows) - 6
    kept = rows[6:]
    _check_against_sklearn(entry, [r["true_label"] for r in kept], [r["label"] for r in kept])
    assert main(["score", str(a), "--labels", str(labels)]) == 0
    assert "6 without a true label left out" in capsys.readouterr().out


def test_score_plot_and_bad_inputs(
    predicted: tuple[Path, Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, a, b = predicted
    png = tmp_path / "figs" / "conf.png"
    assert main(["score", str(a), str(b), "--plot", str(png)]) == 0
    assert png.stat().st_size > 1000
    from placelab.evaluation.plots import read_figure_record

    rec = read_figure_record(png)
    assert [p["title"].split(" ")[0] for p in rec["panels"]] == ["[1]", "[2]"]
    assert "one per file, over all its scans with a true label" in rec["suptitle"]
    for path, panel in zip((a, b), rec["panels"], strict=True):
        rows = _read(path)  # a class neither true nor predicted in a file gets no row there
        seen = {r["true_label"] for r in rows if r["true_label"]} | {r["label"] for r in rows}
        assert set(panel["yticks"]) == seen and panel["xticks"] == panel["yticks"]
    bad = tmp_path / "bad.csv"
    bad.write_text("scan_index,label\n0,room\n")
    capsys.readouterr()
    assert main(["score", str(bad)]) == 2
    assert "lacks the column(s)" in capsys.readouterr().err
    # a file whose label is none of its probability columns' classes is refused, naming the
    # line (a label that is not the arg-max is fine: the learned DBMM decides with offsets)
    text = a.read_text().splitlines()
    cells = text[1].split(",")
    cols = text[0].split(",")
    li = cols.index("label")
    cells[li] = "kitchen"
    edited = tmp_path / "edited.csv"
    edited.write_text("\n".join([text[0], ",".join(cells), *text[2:]]) + "\n")
    assert main(["score", str(edited)]) == 2
    assert "line 2" in capsys.readouterr().err


@pytest.mark.shared
def test_score_the_real_intel_log(
    datasets_raw: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """simulate -> train -> classify the real Intel log -> score against its labels."""
    log = datasets_raw / "radish-carmen-corrected" / "intel-corrected.log.gz"
    label_csv = datasets_raw / "intel-place-labels" / "intel-labels.csv"
    sim, model, pred = tmp_path / "sim", tmp_path / "m.skops", tmp_path / "pred.csv"
    assert main(["simulate", "--building", "fr52", "--sensor", "intel", "--scale", "0.15",
                 "-o", str(sim)]) == 0  # fmt: skip
    assert main(["train", str(sim), "-m", "svm-bp", "--range-cap", "10", "--no-validate",
                 "-o", str(model)]) == 0  # fmt: skip
    assert main(["classify", str(log), "-m", str(model), "-o", str(pred)]) == 0
    capsys.readouterr()
    assert main(["score", str(pred), "--labels", str(label_csv), "--json"]) == 0
    (entry,) = json.loads(capsys.readouterr().out)["entries"]
    # the labels read independently: scan_index -> label; 'unknown' rows are left out
    truth = {int(r["scan_index"]): r["label"] for r in _read(label_csv)}
    rows = _read(pred)
    assert len(rows) == 910
    keep = [r for r in rows if truth.get(int(r["scan_index"]), "unknown") != "unknown"]
    assert entry["n_excluded"] == len(rows) - len(keep) == 2
    _check_against_sklearn(
        entry, [truth[int(r["scan_index"])] for r in keep], [r["label"] for r in keep]
    )


def test_classify_summary_scores_like_score(
    predicted: tuple[Path, Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``classify --labels``' summary line uses score's rule: scans without a label are left
    out and counted, scans of a class the model does not know are scored as errors (before,
    classify dropped them silently and printed a better score than ``score`` did)."""
    d, _, _ = predicted
    model = tmp_path / "no-door.skops"
    assert main(["train", str(d / "train.npz"), "-m", "svm-b", "--classes", "corridor,room",
                 "--no-validate", "-o", str(model)]) == 0  # fmt: skip
    pred = tmp_path / "pred.csv"
    # a label file by scan_index (the test run's record indices in the simulated set it was
    # cut from: not 0..M-1): the first three scans 'unknown', the rest as simulated
    rows0 = _read(predicted[1])
    assert rows0[0]["scan_index"] != "0"
    truth = [r["true_label"] for r in rows0]
    assert "doorway" in truth
    labels = tmp_path / "labels.csv"
    labels.write_text(
        "scan_index,label\n"
        + "".join(
            f"{r['scan_index']},{'unknown' if i < 3 else r['true_label']}\n"
            for i, r in enumerate(rows0)
        )
    )
    capsys.readouterr()
    png = tmp_path / "map.png"
    assert main(["classify", str(d / "test.npz"), "-m", str(model), "-o", str(pred),
                 "--labels", str(labels), "--plot", str(png)]) == 0  # fmt: skip
    summary = capsys.readouterr().out
    assert main(["score", str(pred), "--json"]) == 0
    (entry,) = json.loads(capsys.readouterr().out)["entries"]
    n_door = truth[3:].count("doorway")
    assert entry["n_excluded"] == 3 and entry["n"] == len(truth) - 3
    assert entry["unseen_classes"] == ["doorway"] and entry["n_unseen"] == n_door
    # the doorway scans count as errors: independently, accuracy over every labelled scan
    rows = _read(pred)[3:]
    _check_against_sklearn(entry, [r["true_label"] for r in rows], [r["label"] for r in rows])
    line = next(x for x in summary.splitlines() if x.startswith("against the input's labels"))
    flat = " ".join(line.split())
    assert f"accuracy {entry['accuracy']:.1f} %, F-bar {entry['f_bar']:.1f} %" in flat
    assert f"{len(truth)} scans, {len(truth) - 3} scored, 3 without a true label left out" in flat
    assert f"{n_door} of class doorway unknown to the model (scored as errors)" in flat
    # the map draws the doorways in their own colour (not as unlabelled) and its accuracy is
    # the score's
    from placelab.evaluation.plots import read_figure_record

    rec = read_figure_record(png)
    assert "doorway" in rec["legends"][0]["entries"]
    assert f"(accuracy {entry['accuracy']:.1f} %)" in rec["panels"][1]["title"]
    # the features table indexes scans as the predictions do (the input's record indices)
    feats = tmp_path / "f.csv"
    assert main(["features", str(d / "test.npz"), "-o", str(feats)]) == 0
    assert [r["scan_index"] for r in _read(feats)] == [r["scan_index"] for r in _read(pred)]
    # score's own table says the same, and the label file finds the same scans through the
    # predictions' scan_index as classify found them
    assert main(["score", str(pred)]) == 0
    table = " ".join(capsys.readouterr().out.split())
    assert f"{n_door} of class doorway unknown to the model (scored as errors)" in table
    assert main(["score", str(pred), "--labels", str(labels), "--json"]) == 0
    (again,) = json.loads(capsys.readouterr().out)["entries"]
    assert {k: again[k] for k in ("n", "n_excluded", "n_unseen", "f_bar", "confusion")} == {
        k: entry[k] for k in ("n", "n_excluded", "n_unseen", "f_bar", "confusion")
    }
