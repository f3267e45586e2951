"""``placelab.features.write_feature_table`` and ``placelab.io.write_table`` / ``table_kind``
called as a library (no CLI): the request in, the table written and the result's fields out."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
import pytest

from placelab.features import (
    FEATURE_NAMES,
    FeatureConfig,
    FeatureTableRequest,
    extract_features,
    subset_indices,
    write_feature_table,
)
from placelab.io import InputError, ReaderOptions, read_scans, table_kind, write_scanset
from placelab.scan import ScanSet


def _carmen_log(path: Path, n: int = 7) -> Path:
    """A tiny old-format CARMEN log: n FLASER scans of 3 beams, one bad line in the middle."""
    lines = [f"FLASER 3 1.0 2.0 1.5 {i * 0.1:g} 0 0 0 0 0 {i:.1f} host 0.0" for i in range(n)]
    lines.insert(3, "FLASER 3 1.0 oops 1.5 0 0 0 0 0 0 9.0 host 0.0")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_write_feature_table_of_scan_sets(small_scans: ScanSet, tmp_path: Path) -> None:
    write_scanset(small_scans, tmp_path / "a.npz")
    out = tmp_path / "f.parquet"
    config = FeatureConfig(range_cap=3.0)
    heard: list[str] = []
    res = write_feature_table(
        FeatureTableRequest(inputs=(tmp_path / "a.npz",), output=out, config=config, subset="B"),
        notify=heard.append,
    )
    assert res.output == out and res.n_scans == len(small_scans) and res.n_features == 39
    assert not res.streamed and res.layout.matches(small_scans.layout) and res.seconds >= 0
    assert res.summary == f"{out}: {len(small_scans)} rows, 39 features"
    assert tuple(heard) == res.notes and res.notes[-1].startswith(
        f"features of {len(small_scans)} scans ("
    )
    table = pq.read_table(out)
    want = extract_features(small_scans, config)[:, subset_indices("B")]
    got = np.column_stack([table.column(FEATURE_NAMES[k]).to_numpy() for k in range(39)])
    np.testing.assert_array_equal(got, want)
    assert table.column("label").to_pylist() == small_scans.label_names.tolist()
    assert b"placelab" in (table.schema.metadata or {})


def test_write_feature_table_streams_one_carmen_log(tmp_path: Path) -> None:
    log = _carmen_log(tmp_path / "tiny.log")
    reader = ReaderOptions(skip_bad=True, layout="-90:90")
    res = write_feature_table(
        FeatureTableRequest(inputs=(log,), output=tmp_path / "f.csv", reader=reader, chunk=2)
    )
    whole = read_scans(log, reader)
    assert res.streamed and res.n_scans == len(whole) == 7 and res.n_features == 50
    assert res.notes[0].startswith(f"{log}: skipped 1 record(s): line 4")
    table = pa_csv.read_csv(tmp_path / "f.csv")
    assert table.num_rows == 7  # every chunk of 2 written under one header
    got = np.column_stack([table.column(n).to_numpy() for n in FEATURE_NAMES])
    np.testing.assert_allclose(got, extract_features(whole, FeatureConfig()), rtol=1e-12)


def test_table_kind_names_the_option(tmp_path: Path) -> None:
    assert table_kind(tmp_path / "x.PQ") == "parquet" and table_kind(tmp_path / "x.csv") == "csv"
    with pytest.raises(InputError, match="cannot tell the output format") as info:
        table_kind(tmp_path / "x.txt")
    assert info.value.option == "--out"
