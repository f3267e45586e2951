"""``placelab features``: the 50 B & P features of every scan, as a CSV or Parquet table."""

from __future__ import annotations

from pathlib import Path

import typer

from placelab.cli._choices import InvalidPolicy
from placelab.cli._common import _check_output, note, out, table_kind, usage_errors
from placelab.cli._inputs import reader_options
from placelab.features import (
    STREAM_CHUNK,
    SUBSETS,
    FeatureConfig,
    FeatureTableRequest,
    write_feature_table,
)
from placelab.io import ReaderOptions

#: ``--help`` example.
EPILOG = "Example: placelab features sim/ -o features.parquet --range-cap 10"

__all__ = ["EPILOG", "STREAM_CHUNK", "features"]  # STREAM_CHUNK: the chunk the command asks for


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
    request = FeatureTableRequest(
        inputs=tuple(inputs), output=output, subset=subset, reader=reader, chunk=STREAM_CHUNK,
        config=FeatureConfig(invalid_policy=invalid_policy.value, range_cap=range_cap),
    )  # fmt: skip
    with usage_errors():
        res = write_feature_table(request, notify=note)
    out.print(res.summary, markup=False)
