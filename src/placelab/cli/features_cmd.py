"""``placelab features``: the 50 B & P features of every scan, as a CSV or Parquet table."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
import typer

from placelab._version import __version__
from placelab.cli._choices import InvalidPolicy
from placelab.cli._common import _check_output, err, out, table_kind, write_table
from placelab.cli._inputs import load_inputs, reader_options, report_skipped
from placelab.features import (
    FEATURE_NAMES,
    SUBSETS,
    FeatureConfig,
    extract_features,
    subset_indices,
)
from placelab.io import ReaderOptions, atomic_write, check_output_path, detect_format, iter_scans
from placelab.scan import ScanSet

#: ``--help`` example.
EPILOG = "Example: placelab features sim/ -o features.parquet --range-cap 10"


def feature_table(scans: ScanSet, x: np.ndarray, columns: np.ndarray) -> pa.Table:
    """One row per scan: scan_index (the scan's record index in the input as written, as in
    a predictions CSV and what a label CSV's scan_index names), run, timestamp (s, null if
    unknown), label (when the scans carry class names; null if unlabeled), then the chosen
    feature columns.

    Parameters
    ----------
    scans : ScanSet
        The scans.
    x : ndarray, shape (M, F)
        Their features.
    columns : ndarray of int
        The chosen feature columns (indices into ``x`` and :data:`FEATURE_NAMES`), in table
        order.

    Returns
    -------
    pyarrow.Table
        The table, one row per scan.
    """
    ts = np.asarray(scans.timestamps, dtype=np.float64)
    data: dict[str, pa.Array] = {
        "scan_index": pa.array(np.asarray(scans.record_index, dtype=np.int64)),
        "run": pa.array(np.asarray(scans.runs).astype(str)),
        "timestamp": pa.array(ts, mask=np.isnan(ts)),
    }
    if scans.class_names:
        names = np.asarray(scans.label_names).astype(str)
        data["label"] = pa.array(names, mask=names == "")
    for k in columns:
        data[FEATURE_NAMES[k]] = pa.array(x[:, k])
    return pa.table(data)


@reader_options()
def features(
    inputs: list[Path] = typer.Argument(..., help="Scan-set files or robot logs."),
    output: Path = typer.Option(..., "-o", "--out", help="Table to write: .csv or .parquet."),
    range_cap: float | None = typer.Option(
        None, "--range-cap", help="Cap ranges at this many metres before the features."
    ),
    invalid_policy: InvalidPolicy = typer.Option(
        InvalidPolicy("range_max"), "--invalid-policy", help="What replaces invalid readings."
    ),
    subset: str = typer.Option(
        "BP", "--subset", help=f"Feature columns: {', '.join(SUBSETS)} (B 39, P 11, BP all 50)."
    ),
    reader: ReaderOptions = ReaderOptions(),
) -> None:
    """Compute the 50 B & P place features of every scan and write them, one row per scan."""
    # check the options before reading what may be a large log
    table_kind(output)
    _check_output(output, "--out")
    config = FeatureConfig(invalid_policy=invalid_policy.value, range_cap=range_cap)
    columns = subset_indices(subset)
    one = len(inputs) == 1 and reader.labels is None
    if one and (reader.format or detect_format(inputs[0])) == "carmen":
        # one CARMEN log: streamed chunk by chunk, so memory does not grow with the log
        n, seconds, first = _stream_features(inputs[0], output, config, columns, subset, reader)
    else:
        scans = load_inputs(inputs, reader)
        t0 = time.perf_counter()
        x = extract_features(scans, config)
        seconds = time.perf_counter() - t0
        write_table(feature_table(scans, x, columns), output,
                    _metadata(scans, config, subset, inputs))  # fmt: skip
        n, first = len(scans), scans
    err.print(
        f"features of {n} scans ({first.layout.describe()}; {config.describe()}) "
        f"in {seconds:.2f} s",
        markup=False,
    )
    out.print(f"{output}: {n} rows, {len(columns)} features", markup=False)


def _metadata(
    scans: ScanSet, config: FeatureConfig, subset: str, inputs: list[Path]
) -> dict[str, Any]:
    return {
        "placelab_version": __version__,
        "feature_config": config.to_dict(),
        "subset": subset,
        "layout": scans.layout.to_dict(),
        "range_min": scans.range_min,
        "range_max": scans.range_max,
        "class_names": list(scans.class_names),
        "inputs": [str(p) for p in inputs],
    }


#: Scans per chunk of a streamed log: memory grows with the chunk, not with the log.
STREAM_CHUNK = 10_000


def _stream_features(
    path: Path,
    output: Path,
    config: FeatureConfig,
    columns: np.ndarray,
    subset: str,
    reader: ReaderOptions,
) -> tuple[int, float, ScanSet]:
    """Features of one CARMEN log read chunk by chunk, written as they come (atomically):
    ``(scans, feature seconds, first chunk)``."""
    kind = table_kind(output)
    chunks = iter_scans(path, reader, chunk=STREAM_CHUNK, format="carmen")
    n, seconds = 0, 0.0
    first: ScanSet | None = None
    with atomic_write(check_output_path(output), "wb") as fh:
        writer: Any = None
        for chunk in chunks:
            if first is None:
                first = chunk
                report_skipped(path, chunk)  # each chunk carries the whole log's skip list
            t0 = time.perf_counter()
            x = extract_features(chunk, config)
            seconds += time.perf_counter() - t0
            table = feature_table(chunk, x, columns)  # chunks keep the log's record indices
            if writer is None:
                if kind == "csv":
                    writer = pa_csv.CSVWriter(fh, table.schema)
                else:
                    meta = {b"placelab": json.dumps(_metadata(chunk, config, subset, [path]))}
                    writer = pq.ParquetWriter(fh, table.schema.with_metadata(meta))
            writer.write_table(table)
            n += len(chunk)
        if writer is not None:
            writer.close()
    if first is None:
        raise typer.BadParameter(f"{path}: no scans", param_hint="INPUTS")
    return n, seconds, first
