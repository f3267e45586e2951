"""``placelab train``: fit a model preset on labelled scans and save it as a skops file."""

from __future__ import annotations

import datetime as _dt
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import typer

from placelab import __version__
from placelab.cli._common import err, out
from placelab.cli._inputs import (
    FormatOpt,
    LabelsOpt,
    LaserOpt,
    LayoutOpt,
    OdomTopicOpt,
    RangeMaxOpt,
    SkipBadOpt,
    TopicOpt,
    load_inputs,
)
from placelab.evaluation import EvaluationError
from placelab.features import FeatureConfig, extract_features
from placelab.models import MODEL_NAMES, make_model, save_model
from placelab.scan import ScanSet


def expand_inputs(paths: list[Path]) -> list[Path]:
    """Folders of scan-set files (what ``placelab simulate`` writes) become their ``.npz``
    files, sorted; other paths (files, bag folders) stay as they are."""
    outp: list[Path] = []
    for p in paths:
        npz = sorted(p.glob("*.npz")) if p.is_dir() else []
        outp.extend(npz or [p])
    return outp


def parse_params(items: list[str] | None) -> dict[str, Any]:
    """``--param key=value`` pairs; values are JSON when they parse (numbers, true, lists)."""
    params: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise EvaluationError(f"--param {item!r}: expected key=value, e.g. time_slice=2")
        try:
            params[key.strip()] = json.loads(value)
        except json.JSONDecodeError:
            params[key.strip()] = value
    return params


def train(
    inputs: list[Path] = typer.Argument(
        ..., help="Labelled scan-set files, folders of them (placelab simulate), or robot logs."
    ),
    model: str = typer.Option(
        "dbmm", "--model", "-m", help=f"Model preset: {', '.join(MODEL_NAMES)}."
    ),
    output: Path = typer.Option(..., "-o", "--out", help="Model file to write (.skops)."),
    param: list[str] = typer.Option(
        None, "--param", help="Model parameter key=value (repeatable), e.g. time_slice=2."
    ),
    range_cap: float | None = typer.Option(
        None, "--range-cap", help="Cap ranges at this many metres before the features."
    ),
    invalid_policy: str = typer.Option(
        "range_max", "--invalid-policy", help="What replaces invalid readings: range_max, zero."
    ),
    seed: int = typer.Option(0, "--seed", help="Seed of the model's internal folds."),
    format: FormatOpt = None,
    labels: LabelsOpt = None,
    skip_bad: SkipBadOpt = False,
    topic: TopicOpt = None,
    odom_topic: OdomTopicOpt = None,
    layout: LayoutOpt = None,
    laser: LaserOpt = "front",
    range_max: RangeMaxOpt = None,
) -> None:
    """Train a model on labelled scans; stores the feature config, beam layout, range limits,
    class names and placelab version with it."""
    paths = expand_inputs(list(inputs))
    scans = load_inputs(
        paths, format=format, labels=labels, skip_bad=skip_bad, topic=topic,
        odom_topic=odom_topic, layout=layout, laser=laser, range_max=range_max,
    )  # fmt: skip
    keep = np.asarray(scans.labels) >= 0
    if not keep.any():
        raise EvaluationError(
            f"{len(scans)} input scans, none labelled; training needs labels (--labels FILE "
            f"for a log, or labelled scan sets)"
        )
    classes = sorted(set(np.asarray(scans.labels)[keep].tolist()))
    if len(classes) < 2:
        raise EvaluationError(
            f"the labelled scans have one class ({scans.class_names[classes[0]]!r}); "
            f"expected at least two"
        )
    config = FeatureConfig(invalid_policy=invalid_policy, range_cap=range_cap)
    params = parse_params(param)
    est = make_model(model, random_state=seed, **params)
    t0 = time.perf_counter()
    err.print(f"features of {len(scans)} scans ({scans.layout.describe()}) ...", markup=False)
    X = extract_features(scans, config)
    n_left_out = int((~keep).sum())
    if n_left_out:  # say so: a scan that does not take part must never vanish silently
        err.print(
            f"{n_left_out} of {len(scans)} input scans are unlabelled and left out of training",
            markup=False,
        )
    err.print(f"fitting {model} on {int(keep.sum())} labelled scans ...", markup=False)
    est.fit(X[keep], np.asarray(scans.labels)[keep], runs=np.asarray(scans.runs)[keep])
    seconds = time.perf_counter() - t0
    save_model(est, output, model_metadata(scans, model, params, config, paths, seed))
    counts = {scans.class_names[c]: int((np.asarray(scans.labels) == c).sum()) for c in classes}
    out.print(
        f"{output}: {model} on {int(keep.sum())} scans, {len(scans.run_names)} run(s), "
        f"classes {counts}, {seconds:.1f} s",
        markup=False,
    )


def model_metadata(
    scans: ScanSet,
    model: str,
    params: dict[str, Any],
    config: FeatureConfig,
    inputs: list[Path],
    seed: int,
) -> dict[str, Any]:
    """What ``classify`` needs to apply the model correctly (and what a reader wants to know).

    ``class_names`` are the names of the label codes the model was fitted on (its
    ``classes_`` index into them).
    """
    return {
        "placelab_version": __version__,
        "created": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "model": model,
        "params": params,
        "seed": seed,
        "feature_config": config.to_dict(),
        "layout": scans.layout.to_dict(),
        "range_min": scans.range_min,
        "range_max": scans.range_max,
        "class_names": list(scans.class_names),
        "class_counts": scans.class_counts(),
        "inputs": [str(p) for p in inputs],
    }
