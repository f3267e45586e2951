"""``placelab features`` on one CARMEN log streams it chunk by chunk (memory independent of the
log's length); the table equals the one computed from the whole log."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from placelab.cli import features_cmd
from placelab.cli.app import main
from placelab.features import extract_features
from placelab.io import read_scans

pytestmark = pytest.mark.shared


def test_streamed_features_equal_the_whole_log(
    datasets_raw: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    log = datasets_raw / "radish-carmen-corrected" / "intel-corrected.log.gz"
    monkeypatch.setattr(features_cmd, "STREAM_CHUNK", 128)  # 910 scans: 8 chunks
    out = tmp_path / "f.parquet"
    assert main(["features", str(log), "-o", str(out), "--range-cap", "10"]) == 0
    table = pq.read_table(out)
    whole = read_scans(log)
    from placelab.features import FEATURE_NAMES, FeatureConfig

    want = extract_features(whole, FeatureConfig(range_cap=10.0))
    assert table.num_rows == len(whole) == 910
    assert table.column("scan_index").to_numpy().tolist() == list(range(910))
    got = np.column_stack([table.column(n).to_numpy() for n in FEATURE_NAMES])
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(table.column("timestamp").to_numpy(), whole.timestamps)
    assert b"placelab" in (table.schema.metadata or {})
