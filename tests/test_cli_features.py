"""``placelab features INPUT... -o OUTPUT`` through ``placelab.cli.app.main``."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
import pytest

from placelab.cli.app import main
from placelab.features import FEATURE_NAMES, FeatureConfig, extract_features
from placelab.io import write_scanset


@pytest.fixture
def scanset_file(tmp_path, small_scans):
    path = tmp_path / "scans.npz"
    write_scanset(small_scans, path)
    return path


def test_csv_has_one_row_per_scan(tmp_path, scanset_file, small_scans):
    out = tmp_path / "f.csv"
    assert main(["features", str(scanset_file), "-o", str(out)]) == 0
    table = pa_csv.read_csv(out)
    assert table.column_names == ["scan_index", "run", "timestamp", "label", *FEATURE_NAMES]
    assert table.num_rows == len(small_scans)
    assert table["scan_index"].to_pylist() == list(range(10))
    assert table["run"].to_pylist() == list(small_scans.runs)
    assert table["label"].to_pylist() == list(small_scans.label_names)
    np.testing.assert_allclose(table["timestamp"].to_numpy(), small_scans.timestamps)
    x = np.column_stack([table[n].to_numpy() for n in FEATURE_NAMES])
    np.testing.assert_array_equal(x, extract_features(small_scans))  # round-trip precision


def test_parquet_options_and_metadata(tmp_path, scanset_file, small_scans):
    out = tmp_path / "sub" / "f.parquet"
    args = ["features", str(scanset_file), "-o", str(out), "--range-cap", "5"]
    assert main([*args, "--invalid-policy", "zero", "--subset", "P"]) == 0
    table = pq.read_table(out)
    assert table.column_names == ["scan_index", "run", "timestamp", "label", *FEATURE_NAMES[39:]]
    cfg = FeatureConfig(invalid_policy="zero", range_cap=5.0)
    expected = extract_features(small_scans, cfg)[:, 39:]
    x = np.column_stack([table[n].to_numpy() for n in FEATURE_NAMES[39:]])
    np.testing.assert_array_equal(x, expected)
    meta = json.loads(table.schema.metadata[b"placelab"])
    assert FeatureConfig.from_dict(meta["feature_config"]) == cfg
    assert meta["layout"]["n_beams"] == 360 and meta["range_max"] == 30.0
    assert meta["subset"] == "P"


def test_several_inputs_are_concatenated(tmp_path, scanset_file, small_scans):
    out = tmp_path / "f.csv"
    assert main(["features", str(scanset_file), str(scanset_file), "-o", str(out)]) == 0
    table = pa_csv.read_csv(out)
    assert table.num_rows == 2 * len(small_scans)
    assert table["scan_index"].to_pylist() == list(range(20))


def test_unlabelled_scans_have_no_label_column(tmp_path, small_scans):
    path = tmp_path / "u.npz"
    write_scanset(small_scans.with_labels(np.full(10, -1), class_names=[]), path)
    out = tmp_path / "u.csv"
    assert main(["features", str(path), "-o", str(out)]) == 0
    assert "label" not in pa_csv.read_csv(out).column_names


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["-o", "f.txt"], "expected one of ['.csv', '.parquet', '.pq']"),
        (["-o", "f.csv", "--invalid-policy", "drop"], "'drop' is not one of 'range_max', 'zero'"),
        (["-o", "f.csv", "--range-cap", "-1"], "range_cap: got -1.0 m"),
        (["-o", "f.csv", "--subset", "X"], "unknown feature subset 'X'"),
    ],
)
def test_bad_options_exit_2_with_a_message(tmp_path, scanset_file, capsys, extra, message):
    extra = [str(tmp_path / a) if a.startswith("f.") else a for a in extra]
    assert main(["features", str(scanset_file), *extra]) == 2
    # rich wraps long lines (and usage errors in a box)
    assert message in " ".join(capsys.readouterr().err.replace("│", " ").split())


@pytest.mark.shared
def test_real_carmen_log(tmp_path, datasets_raw):
    log = datasets_raw / "radish-carmen-corrected" / "orebro-corrected.log.gz"
    out = tmp_path / "orebro.parquet"
    assert main(["features", str(log), "-o", str(out)]) == 0
    table = pq.read_table(out)
    assert table.num_rows > 100 and "label" not in table.column_names
    x = np.column_stack([table[n].to_numpy() for n in FEATURE_NAMES])
    assert np.all(np.isfinite(x))
    assert np.all(np.diff(table["timestamp"].to_numpy()) >= 0)
