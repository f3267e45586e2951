"""``placelab classify`` on inputs without labels or poses, and a temporal model over runs."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from placelab.cli.app import main
from placelab.io import read_scanset, write_scanset
from placelab.scan import ScanSet


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, ScanSet]:
    from placelab.sim import simulate_building

    d = tmp_path_factory.mktemp("cls")
    s = simulate_building("compact", seed=7, n_runs=2, scale=0.05, name="c")
    write_scanset(s.by_run(s.run_names[0]), d / "train.npz")
    test = s.by_run(s.run_names[1])
    model = d / "hmm.skops"
    assert main(["train", str(d / "train.npz"), "--model", "hmm", "--param", "cv=3",
                 "-o", str(model)]) == 0  # fmt: skip
    return model, test


def test_unlabeled_input_without_poses(trained: tuple[Path, ScanSet], tmp_path: Path) -> None:
    model, test = trained
    bare = ScanSet(
        np.asarray(test.ranges), test.layout, range_min=test.range_min,
        range_max=test.range_max, timestamps=test.timestamps,
    )  # fmt: skip
    write_scanset(bare, tmp_path / "bare.npz")
    out = tmp_path / "p.csv"
    assert (
        main(["classify", str(tmp_path / "bare.npz"), "--model", str(model), "-o", str(out)]) == 0
    )
    with out.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(test)
    # --plot needs poses: a clear error, and nothing written
    out2 = tmp_path / "q.csv"
    code = main(["classify", str(tmp_path / "bare.npz"), "--model", str(model), "-o", str(out2),
                 "--plot", str(tmp_path / "m.png")])  # fmt: skip
    assert code == 2 and not out2.exists()


def test_runs_are_filtered_separately(trained: tuple[Path, ScanSet], tmp_path: Path) -> None:
    """Two copies of the test run as two runs: the temporal model restarts at the second."""
    model, test = trained
    twice = ScanSet.concat([test, test.with_runs(np.full(len(test), "copy"))])
    write_scanset(twice, tmp_path / "twice.npz")
    out = tmp_path / "p.csv"
    assert (
        main(["classify", str(tmp_path / "twice.npz"), "--model", str(model), "-o", str(out)]) == 0
    )
    with out.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    names = [c for c in rows[0] if c.startswith("p_")]
    p = np.array([[float(r[c]) for c in names] for r in rows])
    n = len(test)
    assert np.allclose(p[:n], p[n:], atol=1e-6)
    assert read_scanset(tmp_path / "twice.npz").run_names == (str(test.runs[0]), "copy")


def test_several_inputs_keep_runs_apart_with_a_source_column_and_a_map_per_run(
    trained: tuple[Path, ScanSet], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The same run id in two input files stays two runs: the CSV names each scan's input,
    the temporal model restarts in the second file, and --plot draws one titled map per run."""
    import placelab.evaluation.plots as plots

    model, test = trained
    write_scanset(test, tmp_path / "first.npz")
    write_scanset(test, tmp_path / "second.npz")
    titles: list[str] = []
    real = plots.plot_run_map

    def spy(path: Path, *args: object, **kw: object) -> Path:
        titles.append(str(kw["title"]))
        return real(path, *args, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(plots, "plot_run_map", spy)
    out, png = tmp_path / "p.csv", tmp_path / "map.png"
    assert main(["classify", str(tmp_path / "first.npz"), str(tmp_path / "second.npz"),
                 "-m", str(model), "-o", str(out), "--plot", str(png)]) == 0  # fmt: skip
    with out.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    n = len(test)
    assert [r["source"] for r in rows] == [str(tmp_path / "first.npz")] * n + [
        str(tmp_path / "second.npz")
    ] * n
    runs = [r["run"] for r in rows]
    assert len(set(runs[:n])) == 1 and len(set(runs[n:])) == 1 and runs[0] != runs[n]
    p = np.array([[float(r[c]) for c in r if c.startswith("p_")] for r in rows])
    assert np.allclose(p[:n], p[n:], atol=1e-6)  # filtered separately, so the same numbers
    maps = sorted(tmp_path.glob("map-*.png"))
    assert len(maps) == 2 and not png.exists()
    assert len(titles) == 2
    assert all(f"hmm ({model.name}) on " in t for t in titles)
    assert "first.npz" in titles[0] and "second.npz" in titles[1]
    # what the PNGs show (their stored record): that title, truth next to the predictions,
    # one legend below the panels naming only classes that occur
    recs = [plots.read_figure_record(m) for m in maps]
    assert sorted(r["suptitle"] for r in recs) == sorted(" ".join(t.split()) for t in titles)
    for rec in recs:
        assert [p["title"].split(" (")[0] for p in rec["panels"]] == ["ground truth", "predicted"]
        (leg,) = rec["legends"]
        assert leg["overlaps_panels"] == [] and leg["fontsize"] >= plots.LEGEND_FONTSIZE
        assert set(leg["entries"]) <= set(test.label_names.tolist()) | {
            r["label"] for r in rows
        }
    # the CSV with its source column reads back for scoring, one entry per run
    from placelab.classifier import ScanPredictions

    back = ScanPredictions.read_csv(out)
    assert back.sources is not None and back.sources.tolist() == [r["source"] for r in rows]
    assert main(["score", str(out), "--by", "run"]) == 0


@pytest.mark.shared
def test_a_layout_mismatch_names_the_value_and_the_option_that_fixes_it(
    datasets_raw: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """On the real Intel log: angles read wrong (here forced with --layout) are refused with
    the differing value and the --layout that matches the model; that --layout works. Another
    beam count names the simulate options of the input's layout instead."""
    from test_cli_help import _flat

    log = str(datasets_raw / "radish-carmen-corrected" / "intel-corrected.log.gz")
    sim, model = tmp_path / "sim", tmp_path / "m.skops"
    assert main(["simulate", "--building", "compact", "--sensor", "intel", "--scale", "0.05",
                 "-o", str(sim)]) == 0  # fmt: skip
    assert main(["train", str(sim), "-m", "svm-b", "--no-validate", "-o", str(model)]) == 0
    out = tmp_path / "p.csv"
    capsys.readouterr()
    assert main(["classify", log, "-m", str(model), "-o", str(out), "--layout", "-89:1"]) == 2
    msg = _flat(capsys.readouterr().err)
    assert "angle_min -89 deg received, expected -90 deg" in msg
    assert "--layout -90:1" in msg and "any CARMEN log" in msg and not out.exists()
    assert main(["classify", log, "-m", str(model), "-o", str(out), "--layout", "-90:1"]) == 0
    assert out.is_file()
    # a model of another beam count: no --layout can help; the simulate options can
    other = tmp_path / "m360.skops"
    assert main(["simulate", "--building", "compact", "--scale", "0.05", "-o",
                 str(tmp_path / "s360")]) == 0  # fmt: skip
    assert main(["train", str(tmp_path / "s360"), "-m", "svm-b", "--no-validate",
                 "-o", str(other)]) == 0  # fmt: skip
    capsys.readouterr()
    assert main(["classify", log, "-m", str(other), "-o", str(tmp_path / "q.csv")]) == 2
    msg = _flat(capsys.readouterr().err)
    assert "n_beams 180 received, expected 360" in msg and "--layout" not in msg
    assert "placelab simulate --sensor intel -o sim/" in msg


def test_skip_bad_keeps_label_rows_on_their_scans_in_classify_and_score(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A CARMEN log with a broken line, read with --skip-bad: a label CSV by scan_index (the
    k-th laser record) labels the same scans in classify --labels and in score --labels,
    because the predictions' scan_index is the record index (the broken one is missing)."""
    import json

    from placelab.sim import simulate_building

    s = simulate_building("compact", seed=2, n_runs=1, scale=0.05, laser="intel", name="c")
    write_scanset(s, tmp_path / "train.npz")
    model = tmp_path / "m.skops"
    assert main(["train", str(tmp_path / "train.npz"), "-m", "svm-b", "--no-validate",
                 "-o", str(model)]) == 0  # fmt: skip
    n, bad = 60, 10
    log, labels = tmp_path / "run.log", tmp_path / "labels.csv"
    with log.open("w") as fh, labels.open("w") as lab:
        lab.write("scan_index,label\n")
        for k in range(n):
            r = np.nan_to_num(np.asarray(s.ranges[k]), posinf=81.91)
            x, y, th = s.poses[k]
            if k == bad:
                fh.write("FLASER 180 1 2 3\n")  # truncated: skipped, still record 10
            else:
                fh.write(f"FLASER 180 {' '.join(f'{v:.3f}' for v in r)} {x} {y} {th} {x} {y} "
                         f"{th} {k * 0.2:.2f} host {k * 0.2:.2f}\n")  # fmt: skip
            lab.write(f"{k},{s.label_names[k]}\n")
    pred = tmp_path / "p.csv"
    capsys.readouterr()
    assert main(["classify", str(log), "-m", str(model), "-o", str(pred), "--skip-bad",
                 "--labels", str(labels)]) == 0  # fmt: skip
    summary = " ".join(capsys.readouterr().out.split())
    with pred.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["scan_index"]) for r in rows] == [k for k in range(n) if k != bad]
    assert [r["true_label"] for r in rows] == [s.label_names[k] for k in range(n) if k != bad]
    assert main(["score", str(pred), "--labels", str(labels), "--json"]) == 0
    (entry,) = json.loads(capsys.readouterr().out)["entries"]
    assert entry["n"] == n - 1 and entry["n_excluded"] == 0
    assert f"accuracy {entry['accuracy']:.1f} %, F-bar {entry['f_bar']:.1f} %" in summary
