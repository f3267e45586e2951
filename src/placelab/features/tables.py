"""The place features of every scan of some files, written as a table, as ``placelab features``
promises: one row per scan, CSV or Parquet by the output's suffix.

:func:`write_feature_table` takes a :class:`FeatureTableRequest` (what the command line says,
typed) and returns a :class:`FeatureTableResult`; the command only parses its options and
prints the result. One CARMEN log (without a labels file) is streamed chunk by chunk, so
memory does not grow with the log.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from placelab._version import __version__
from placelab.features.config import FeatureConfig
from placelab.features.extract import extract_features
from placelab.features.names import FEATURE_NAMES, subset_indices
from placelab.io import (
    InputError,
    NoteLog,
    ReaderOptions,
    atomic_write,
    check_output_path,
    detect_format,
    iter_scans,
    read_inputs,
    skipped_note,
    table_kind,
    write_table,
)
from placelab.scan import BeamLayout, ScanSet

#: Scans per chunk of a streamed log: memory grows with the chunk, not with the log.
STREAM_CHUNK = 10_000


@dataclass(frozen=True)
class FeatureTableRequest:
    """Which scans' features to write, and where (the options of ``placelab features``).

    Attributes
    ----------
    inputs : tuple of Path
        Scan-set files or robot logs, at least one.
    output : Path
        The table to write: ``.csv``, ``.parquet`` or ``.pq``.
    config : FeatureConfig, default=FeatureConfig()
        How the features are computed (invalid readings, range cap).
    subset : str, default="BP"
        The feature columns (:data:`placelab.features.SUBSETS`).
    reader : ReaderOptions, default=ReaderOptions()
        How the inputs are read.
    chunk : int, default=STREAM_CHUNK
        Scans per chunk when one CARMEN log is streamed.
    """

    inputs: tuple[Path, ...]
    output: Path
    config: FeatureConfig = field(default_factory=FeatureConfig)
    subset: str = "BP"
    reader: ReaderOptions = field(default_factory=ReaderOptions)
    chunk: int = STREAM_CHUNK


@dataclass(frozen=True)
class FeatureTableResult:
    """What :func:`write_feature_table` computed and wrote.

    Attributes
    ----------
    output : Path
        The table written.
    n_scans : int
        Rows written (one per scan).
    n_features : int
        Feature columns written.
    seconds : float
        Wall time of the feature extraction (s), reading and writing left out.
    layout : BeamLayout
        The scans' beam layout.
    streamed : bool
        Whether the input was streamed chunk by chunk.
    notes : tuple of str
        The notes of the run, in order (records the reader left out, then the line that
        says what was computed): what the command prints on stderr.
    summary : str
        One line: the table, its rows and feature columns.
    """

    output: Path
    n_scans: int
    n_features: int
    seconds: float
    layout: BeamLayout
    streamed: bool
    notes: tuple[str, ...]
    summary: str


def feature_table(scans: ScanSet, x: NDArray[np.float64], columns: NDArray[np.intp]) -> Any:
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
    import pyarrow as pa

    ts = np.asarray(scans.timestamps, dtype=np.float64)
    data: dict[str, Any] = {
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


def _metadata(
    scans: ScanSet, config: FeatureConfig, subset: str, inputs: tuple[Path, ...]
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


def write_feature_table(
    request: FeatureTableRequest, *, notify: Callable[[str], None] | None = None
) -> FeatureTableResult:
    """Compute the features of every input scan and write them, one row per scan.

    Parameters
    ----------
    request : FeatureTableRequest
        The inputs, the table and the feature settings.
    notify : callable or None, default=None
        Called with each note as it happens; the notes are in the result too.

    Returns
    -------
    FeatureTableResult
        The table written, its size and the notes.

    Raises
    ------
    placelab.io.InputError
        An output suffix that is no table format (``option`` ``--out``), an input that
        cannot be read, or a streamed log without scans (``option`` ``INPUTS``).
    """
    log = NoteLog(notify)
    say = log.say

    table_kind(request.output)
    columns = subset_indices(request.subset)
    reader, config = request.reader, request.config
    one = len(request.inputs) == 1 and reader.labels is None
    streamed = one and (reader.format or detect_format(request.inputs[0])) == "carmen"
    if streamed:
        n, seconds, first = _stream(request, columns, say)
    else:
        scans = read_inputs(request.inputs, reader, notify=say)[0]
        t0 = time.perf_counter()
        x = extract_features(scans, config)
        seconds = time.perf_counter() - t0
        meta = _metadata(scans, config, request.subset, request.inputs)
        write_table(feature_table(scans, x, columns), request.output, meta)
        n, first = len(scans), scans
    say(
        f"features of {n} scans ({first.layout.describe()}; {config.describe()}) in {seconds:.2f} s"
    )
    return FeatureTableResult(
        output=request.output, n_scans=n, n_features=len(columns), seconds=seconds,
        layout=first.layout, streamed=streamed, notes=tuple(log.lines),
        summary=f"{request.output}: {n} rows, {len(columns)} features",
    )  # fmt: skip


def _stream(
    request: FeatureTableRequest, columns: NDArray[np.intp], say: Callable[[str], None]
) -> tuple[int, float, ScanSet]:
    """Features of one CARMEN log read chunk by chunk, written as they come (atomically):
    ``(scans, feature seconds, first chunk)``."""
    import pyarrow.csv as pa_csv
    import pyarrow.parquet as pq

    path, output, config = request.inputs[0], request.output, request.config
    kind = table_kind(output)
    chunks = iter_scans(path, request.reader, chunk=request.chunk, format="carmen")
    n, seconds = 0, 0.0
    first: ScanSet | None = None
    with atomic_write(check_output_path(output), "wb") as fh:
        writer: Any = None
        for chunk in chunks:
            if first is None:
                first = chunk
                note = skipped_note(path, chunk)  # each chunk carries the whole log's skips
                if note is not None:
                    say(note)
            t0 = time.perf_counter()
            x = extract_features(chunk, config)
            seconds += time.perf_counter() - t0
            table = feature_table(chunk, x, columns)  # chunks keep the log's record indices
            if writer is None:
                if kind == "csv":
                    writer = pa_csv.CSVWriter(fh, table.schema)
                else:
                    meta = _metadata(chunk, config, request.subset, (path,))
                    writer = pq.ParquetWriter(
                        fh, table.schema.with_metadata({b"placelab": json.dumps(meta)})
                    )
            writer.write_table(table)
            n += len(chunk)
        if writer is not None:
            writer.close()
    if first is None:
        raise InputError(f"{path}: no scans", option="INPUTS")
    return n, seconds, first
