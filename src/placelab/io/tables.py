"""Tables of one row per scan (or frame) written as CSV or Parquet, by the file's suffix."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from placelab.io.errors import InputError
from placelab.io.output import atomic_write, check_output_path

#: Output table formats by file suffix (``placelab features``, ``placelab rgbd features``).
TABLE_SUFFIXES = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}


def table_kind(path: Path) -> str:
    """``"csv"`` or ``"parquet"`` from the suffix of ``path``.

    Parameters
    ----------
    path : Path
        The output table (:data:`TABLE_SUFFIXES`).

    Returns
    -------
    str
        ``"csv"`` or ``"parquet"``.

    Raises
    ------
    InputError
        Another suffix (its ``option`` is ``--out``).
    """
    kind = TABLE_SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise InputError(
            f"{path}: cannot tell the output format from the suffix {path.suffix!r}; expected "
            f"one of {sorted(TABLE_SUFFIXES)}",
            option="--out",
        )
    return kind


def write_table(table: Any, path: Path, metadata: dict[str, Any]) -> None:
    """A pyarrow table as CSV or Parquet by the suffix of ``path``, written atomically (a
    killed run leaves the earlier file, not a header without rows); Parquet keeps
    ``metadata`` (JSON, key ``placelab``) in its schema.

    Parameters
    ----------
    table : pyarrow.Table
        The table.
    path : Path
        The file, ``.csv``, ``.parquet`` or ``.pq`` (:func:`table_kind`).
    metadata : dict[str, Any]
        Kept in a Parquet file's schema (a CSV has none).
    """
    import pyarrow.csv as pa_csv
    import pyarrow.parquet as pq

    kind = table_kind(path)
    with atomic_write(check_output_path(path), "wb") as fh:
        if kind == "csv":
            pa_csv.write_csv(table, fh)
        else:
            schema_meta = {b"placelab": json.dumps(metadata).encode()}
            pq.write_table(table.replace_schema_metadata(schema_meta), fh)
