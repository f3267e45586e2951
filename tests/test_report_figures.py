"""Report figures read back through the record every PNG stores (what was drawn, not pixels):
no slot for a class absent from a panel's test data, legends outside the axes and legible,
titles that say what a figure pools; report.md names only what the run wrote."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from placelab.evaluation import (
    Calibration,
    CalibrationBin,
    parse_experiment,
    run_experiment,
    write_report,
)
from placelab.evaluation.plots import (
    LEGEND_FONTSIZE,
    plot_class_bars,
    plot_confusions,
    plot_reliability,
    plot_run_map,
    read_figure_record,
)
from test_eval_fakes import FAKE_TOML, fake_components


def _legible(rec: dict[str, Any]) -> None:
    """Every legend lies outside every panel and uses a readable font."""
    for leg in rec["legends"]:
        assert leg["overlaps_panels"] == [], leg
        assert leg["fontsize"] >= LEGEND_FONTSIZE, leg


def test_bars_give_an_absent_class_no_slot(tmp_path: Path) -> None:
    groups = [
        ("a", {"m1": {"corridor": 50.0, "room": 60.0, "hall": None, "__mean__": 55.0},
               "m2": {"corridor": 40.0, "room": 70.0, "hall": None, "__mean__": 55.0}}),
        ("b", {"m1": {"corridor": 50.0, "room": 0.0, "hall": 10.0, "__mean__": 20.0},
               "m2": {"corridor": 30.0, "room": 20.0, "hall": 0.0, "__mean__": 16.7}}),
    ]  # fmt: skip
    png = plot_class_bars(tmp_path / "bars.png", groups, ["corridor", "room", "hall"],
                          metric="F-measure", title="per class")  # fmt: skip
    rec = read_figure_record(png)
    a, b = rec["panels"]
    assert a["xticks"] == ["corridor", "room", "mean"]  # hall: not in a's test data
    assert b["xticks"] == ["corridor", "room", "hall", "mean"]  # a 0 score is still a slot
    assert a["n_bars"] == 2 * 3 and b["n_bars"] == 2 * 4 - 2  # zero-height bars are not drawn
    (leg,) = rec["legends"]  # one legend for the figure, the methods once
    assert leg["entries"] == ["m1", "m2"] and a["legend"] == b["legend"] == []
    _legible(rec)


def test_confusion_drops_classes_neither_true_nor_predicted(tmp_path: Path) -> None:
    cells = [
        ("no hall", [[3, 1, 0], [2, 5, 0], [0, 0, 0]], ["corridor", "room", "hall"]),
        ("hall predicted only", [[3, 0, 1], [2, 5, 0], [0, 0, 0]], ["corridor", "room", "hall"]),
    ]
    rec = read_figure_record(plot_confusions(tmp_path / "c.png", cells, title="t"))
    first, second = rec["panels"]
    assert first["xticks"] == first["yticks"] == ["corridor", "room"]
    assert second["xticks"] == ["corridor", "room", "hall"]  # a wrong prediction is shown


def test_run_map_and_reliability_legends_are_outside(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    poses = np.c_[rng.uniform(0, 10, (40, 2)), np.zeros(40)]
    truth = np.r_[np.zeros(20, int), np.ones(18, int), -1, -1]
    rec = read_figure_record(plot_run_map(
        tmp_path / "m.png", poses, truth, np.zeros(40, int), ["corridor", "room", "hall"],
        title="a long title that says which run and which repetition the map shows " * 2,
    ))  # fmt: skip
    (leg,) = rec["legends"]
    assert leg["entries"] == ["corridor", "room", "unlabeled"]  # no hall: none in the run
    _legible(rec)
    cal = Calibration(ece=3.0, brier=0.1, nll=0.3, n=20, bins=tuple(
        CalibrationBin(lo=k / 4, hi=(k + 1) / 4, count=5, confidence=k / 4 + 0.1, accuracy=k / 4)
        for k in range(4)
    ))  # fmt: skip
    rec = read_figure_record(plot_reliability(tmp_path / "r.png", [("svm", cal), ("dbmm", cal)]))
    assert rec["legends"][0]["entries"] == [
        "perfectly calibrated", "accuracy per bin", "gap to the mean confidence",
    ]  # fmt: skip
    # one panel per method (lines of several on one panel tangle), its ECE in the title
    titles = [p["title"] for p in rec["panels"] if p["title"]]
    assert titles == ["svm ECE 3.0 %", "dbmm ECE 3.0 %"]
    _legible(rec)


def _hall_in_b(repetitions: int = 2) -> Any:
    from test_eval_report import _hall_in_b_only

    return _hall_in_b_only(figures=True, repetitions=repetitions)


@pytest.fixture(scope="module")
def hall_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("hall")
    write_report(_hall_in_b(), out)
    return out


def test_report_figures_have_no_slot_for_absent_classes(hall_report: Path) -> None:
    figs = hall_report / "figures" / "fake"
    bars = read_figure_record(figs / "table-IV_per-class.png")
    by_split = {p["title"]: p["xticks"] for p in bars["panels"]}
    assert "hall" not in by_split["a"] and "hall" in by_split["b"]
    conf = read_figure_record(figs / "table-V_confusion.png")
    for p in conf["panels"]:  # cross: a->b tests on b (halls, never predicted), b->a on a
        assert ("hall" in p["yticks"]) == p["title"].startswith("a->b"), p
    for png in figs.glob("*.png"):
        _legible(read_figure_record(png))


def test_report_figure_titles_say_what_they_pool(hall_report: Path) -> None:
    figs = hall_report / "figures" / "fake"
    rel = read_figure_record(figs / "table-IV_reliability.png")
    title = rel["suptitle"]  # one panel per method below it, each titled with its ECE
    assert "pooled over splits a, b and 2 repetitions" in title
    assert all("ECE" in p["title"] for p in rel["panels"] if p["title"])
    conf = read_figure_record(figs / "table-V_confusion.png")["suptitle"]
    assert "summed over 2 repetitions" in conf and "one per split and method" in conf
    bars_rec = read_figure_record(figs / "table-IV_per-class.png")
    bars = bars_rec["suptitle"]
    assert "mean over 2 repetitions" in bars and "one panel per split" in bars
    maps = read_figure_record(figs / "table-IV_map_a.png")["suptitle"]
    assert "repetition 0" in maps


def test_the_best_of_column_is_one_legend_entry(tmp_path: Path) -> None:
    """The best-of column (a different SVM per split) keeps one name and colour in every
    panel; each panel's title names the method it was on that split."""
    best = 'best_of = ["lr", "lr-weak"]'
    text = FAKE_TOML.replace(best, best + '\nfigure_methods = ["best", "sweep"]')
    assert text != FAKE_TOML
    write_report(run_experiment(parse_experiment(text), components=fake_components()), tmp_path)
    rec = read_figure_record(tmp_path / "figures" / "fake" / "table-IV_per-class.png")
    (leg,) = rec["legends"]
    assert [e for e in leg["entries"] if e.startswith("best")] == ["best single SVM"]
    assert all("(best single SVM: " in p["title"] for p in rec["panels"])


def _named(md: str) -> set[str]:
    """Files and folders report.md names: links and `code` spans that look like paths."""
    names = set(re.findall(r"\]\(([^)]+)\)", md))
    for tok in re.findall(r"`([^`\s]+)`", md):
        if tok.endswith("/") or re.search(r"\.(json|csv|png|toml|md)$", tok):
            names.add(tok)
    return names


def test_report_names_only_what_the_run_wrote(tmp_path: Path) -> None:
    res = _hall_in_b(repetitions=1)
    bare = tmp_path / "bare"
    write_report(res, bare, figures=False)
    md = (bare / "report.md").read_text()
    assert "figures/" not in md and "![" not in md and not (bare / "figures").exists()
    assert "config/" not in md and not (bare / "config").exists()  # not from a file
    assert "`predictions/`" in md and "`results.json`" in md and "`metrics.csv`" in md
    for name in _named(md):
        assert (bare / name).exists(), name
    # from an experiment file: config/ is written and named; every figure link exists
    src = tmp_path / "fake.toml"
    src.write_text(FAKE_TOML)
    res = run_experiment(parse_experiment(src.read_text(), source=str(src)),
                         components=fake_components())  # fmt: skip
    full = tmp_path / "full"
    write_report(res, full)
    md = (full / "report.md").read_text()
    assert "`config/`" in md and (full / "config").is_dir()
    assert "figures/" in md
    for name in _named(md):
        assert (full / name).exists(), name


def test_cold_figures_pool_in_the_title_and_skip_absent_classes(tmp_path: Path) -> None:
    from test_cold_protocol import SEQS, TOML, _components, fake_family

    res = run_experiment(
        parse_experiment(TOML),
        components=_components(lambda spec, seed: {f: fake_family(f, k) for k, f in
                                                   enumerate(SEQS)}),
    )  # fmt: skip
    out = tmp_path / "rep"
    write_report(res, out)
    figs = out / "figures" / "cold-test"
    f4 = read_figure_record(figs / "table-F4_cold-paths.png")
    from placelab.evaluation.protocols.cold import paths_table

    rows = paths_table(res, res.tables[1])
    for panel, split in zip(f4["panels"], dict.fromkeys(r.split for r in rows), strict=True):
        present = [
            c for c in dict.fromkeys(r.class_name for r in rows if r.split == split)
            if c != "overall" and any(r.hit_rate.mean is not None for r in rows
                                      if r.split == split and r.class_name == c)
        ]  # fmt: skip
        assert panel["xticks"] == present
    assert "toilet" not in f4["panels"][1]["xticks"]  # seq2 -> seq1: seq1 has no toilet
    assert "mean over the test sequences" in f4["suptitle"]
    f3 = read_figure_record(figs / "table-F3_cold-conditions.png")
    assert "mean over the test sequences" in f3["suptitle"]
    for rec in (f3, f4):
        _legible(rec)
