"""``placelab train``: fit a model preset on labelled scans and save it as a skops file."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import typer

from placelab.classifier import (
    DEFAULT_RANGE_CAP,
    DEFAULT_REAL_ALIGN,
    DEFAULT_REAL_BALANCE,
    DEFAULT_REAL_SHARE,
    DEFAULT_RELATIVE_CAP,
    DEFAULT_TRAIN_CAPS,
    REAL_BALANCES,
)
from placelab.cli._choices import DEFAULT_TRAIN_MODEL, InvalidPolicy, ModelPreset
from placelab.cli._common import _check_output, label_values_option, note, out, usage_errors
from placelab.cli._inputs import ClassesOpt, MapClassOpt, class_choice, reader_options
from placelab.evaluation import (
    RealLogOptions,
    TrainRequest,
    format_score,
    train_model,
    validation_report,
)
from placelab.io import ReaderOptions
from placelab.mapping import DEFAULT_REGION_ERROR, FusedTrainRequest, train_fused_model

#: ``--help`` example.
EPILOG = (
    "Example: placelab train sim/ --model dbmm --range-cap 10 --classes "
    "corridor,room,doorway -o model.skops"
)


def parse_params(items: list[str] | None) -> dict[str, Any]:
    """``--param key=value`` pairs; values are JSON when they parse (numbers, true, lists).

    Parameters
    ----------
    items : list of str or None
        The ``--param`` values as given (None: none).

    Returns
    -------
    dict[str, Any]
        ``{key: value}``; a value that is not JSON stays a string.

    Raises
    ------
    typer.BadParameter
        An item that is not ``key=value`` (a usage error on ``--param``).
    """
    params: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise typer.BadParameter(
                f"{item!r}: expected key=value, e.g. time_slice=2", param_hint="--param"
            )
        try:
            params[key.strip()] = json.loads(value)
        except json.JSONDecodeError:
            params[key.strip()] = value
    return params


#: ``--train-caps``'s default, as it is typed.
_TRAIN_CAPS_DEFAULT = ",".join("none" if c is None else f"{c:g}" for c in DEFAULT_TRAIN_CAPS)


def parse_train_caps(text: str) -> tuple[float | None, ...]:
    """``--train-caps``: comma-separated metres or ``none``; ``off`` (or nothing) = ().

    Parameters
    ----------
    text : str
        The option's value as given.

    Returns
    -------
    tuple of (float or None)
        The caps (m), None for ``none``.

    Raises
    ------
    typer.BadParameter
        An item that is neither metres > 0 nor ``none`` (a usage error on ``--train-caps``).
    """
    if text.strip().lower() in ("", "off"):  # an empty default shows as ""
        return ()
    caps: list[float | None] = []
    for item in text.split(","):
        item = item.strip().lower()
        if item == "none":
            caps.append(None)
            continue
        try:
            v = float(item)
        except ValueError:
            v = math.nan
        if not (math.isfinite(v) and v > 0):
            raise typer.BadParameter(
                f"{item!r} in {text!r}: expected metres > 0 or none, e.g. 3,5,10,none (or off)",
                param_hint="--train-caps",
            )
        caps.append(v)
    return tuple(caps)


@reader_options()
def train(
    inputs: list[Path] = typer.Argument(
        ..., help="Labelled scan-set files, folders of them (placelab simulate), or robot logs."
    ),
    model: ModelPreset = typer.Option(
        ModelPreset(DEFAULT_TRAIN_MODEL), "--model", "-m", help="Model preset."
    ),
    output: Path = typer.Option(..., "-o", "--out", help="Model file to write (.skops)."),
    param: list[str] = typer.Option(
        None, "--param", help="Model parameter key=value (repeatable), e.g. time_slice=2."
    ),
    range_cap: float = typer.Option(
        DEFAULT_RANGE_CAP,
        "--range-cap",
        help="Cap ranges at this many metres before the features (stored in the model, applied "
        "by classify); the default is the cap with the smallest sim-to-real gap on the real "
        "logs placelab was measured on; 0 = no cap.",
    ),
    relative_cap: float = typer.Option(
        DEFAULT_RELATIVE_CAP or 0.0,
        "--relative-cap",
        help="Also cap each scan's ranges (and its readings without a return) at this many "
        "times the median of its own valid readings, before --range-cap (stored in the model, "
        "applied by classify); a cap that follows the scan, not the sensor; 0 = off.",
    ),
    train_caps: str = typer.Option(
        _TRAIN_CAPS_DEFAULT,
        "--train-caps",
        help="Fit on feature rows computed at these range caps, one drawn per scan (seeded), "
        "e.g. 3,5,10,none: the model does not hinge on one cap; classify still applies "
        "--range-cap. off = every row at --range-cap.",
    ),
    invalid_policy: InvalidPolicy = typer.Option(
        InvalidPolicy("range_max"), "--invalid-policy", help="What replaces invalid readings."
    ),
    trail: bool = typer.Option(
        False,
        "--trail/--no-trail",
        help="The trees also read the trail: the scans of the last 1.5 m of driving, placed by "
        "their poses, as one full circle around the robot (what a front laser saw beside and "
        "behind it; stored in the model, applied by classify; needs poses in the logs it "
        "classifies, or each scan is its own trail). dbmm-learned presets only.",
    ),
    seed: int = typer.Option(0, "--seed", help="Seed of the model's internal folds."),
    validate: bool = typer.Option(
        True,
        "--validate/--no-validate",
        help="Score the model out of fold at the end and store the score in the model: folds "
        "hold out whole runs (3 contiguous blocks for a single run). Costs one more fit per "
        "fold, 2-3 in all (dbmm on 1158 scans: 2.8 s without, 8.0 s with); --no-validate "
        "skips it.",
    ),
    classes: ClassesOpt = None,
    map_class: MapClassOpt = None,
    reader: ReaderOptions = ReaderOptions(),
    real: Path | None = typer.Option(
        None,
        "--real",
        help="A real robot log of the target building whose labelled scans (--real-labels) "
        "join the training scans, weighted by --real-weight; read with the reader options "
        "above (--layout, --laser, --topic, ...), its format from the path.",
    ),
    real_labels: Path | None = typer.Option(
        None,
        "--real-labels",
        help="Labels of a few --real scans: a CSV scan_index,timestamp,x,y,theta,label (or "
        "any --labels file); scans it does not label (or labels unknown) are left out and "
        "counted.",
    ),
    real_weight: float | None = typer.Option(
        None,
        "--real-weight",
        help=f"Total weight of the labelled --real scans over that of the other (simulated) "
        f"labelled scans, > 0: each real scan weighs W * n_sim / n_real, a simulated one 1 "
        f"(default {DEFAULT_REAL_SHARE:g}, measured on the labelled real logs: "
        f"docs/few-labels.md).",
    ),
    real_balance: str | None = typer.Option(
        None,
        "--real-balance",
        help="How --real-weight is shared among the labelled --real scans: 'scan' (each the "
        "same) or 'class' (the real scans of each class together weigh W times the other "
        "scans of that class, so the few doorway scans of a stretch count; default "
        f"{DEFAULT_REAL_BALANCE}, docs/few-labels.md).",
    ),
    real_align: str | None = typer.Option(
        None,
        "--real-align",
        help="'standardise': fit the --real log's labelled scans with its features "
        "standardised onto the simulated ones (all its scans, no labels read); classify the "
        f"log with --align standardise then. 'none': as read (default {DEFAULT_REAL_ALIGN}).",
    ),
    map_path: Path | None = typer.Option(
        None,
        "--map",
        help="Train the fused model: dbmm-learned plus the class of this segmented map at "
        "each scan's pose as one more member, its weight learned like the others' (for a "
        "robot whose poses are known in the map: the log's own mapbuild map.yaml). The "
        "inputs are scans simulated in it (simulate --map); give its label image with "
        "--map-labels. The map is stored in the model; classify LOG -m MODEL looks the "
        "log's poses up in it.",
    ),
    map_labels: Path | None = typer.Option(
        None,
        "--map-labels",
        help="With --map: its label image (placelab segment's labels.png), read with --values.",
    ),
    values: str | None = typer.Option(
        None,
        "--values",
        help="With --map: label values -> classes, e.g. 77=room,115=corridor,179=doorway "
        "(or a YAML file).",
    ),
    region_error: float | None = typer.Option(
        None,
        "--region-error",
        min=0.0,
        max=0.99,
        help="With --map: share of the map's regions relabelled at random in the training "
        "lookup (on scans simulated in the map the plain lookup equals their labels and "
        "would take all the weight); the default is about the share of scans the lookup "
        f"of a built and segmented map gets wrong on the development logs (default "
        f"{DEFAULT_REGION_ERROR:g}).",
    ),
) -> None:
    """Train a model on labelled scans; stores the feature config, beam layout, range limits,
    class names, placelab version and (unless --no-validate) an out-of-fold score with it.

    Every run of every input is used for training (a simulate folder's run 0 and run 1 alike);
    the score printed at the end comes from models fitted without the run (fold) scored."""
    _check_output(output, "--out")
    if real is None and (
        real_labels is not None
        or real_weight is not None
        or real_balance is not None
        or real_align is not None
    ):
        raise typer.BadParameter(
            "--real-labels, --real-weight, --real-balance and --real-align need --real LOG "
            "(the real log they label)",
            param_hint="--real",
        )
    if real_balance is not None and real_balance not in REAL_BALANCES:
        raise typer.BadParameter(
            f"{real_balance!r}: expected one of {', '.join(REAL_BALANCES)}",
            param_hint="--real-balance",
        )
    if real_align is not None and real_align not in ("none", "standardise"):
        raise typer.BadParameter(
            f"{real_align!r}: expected none or standardise", param_hint="--real-align"
        )
    if real is not None and real_labels is None:
        raise typer.BadParameter(
            f"--real {real}: give its labelled scans with --real-labels FILE "
            f"(scan_index,timestamp,x,y,theta,label)",
            param_hint="--real-labels",
        )
    if real_weight is not None and not real_weight > 0:
        raise typer.BadParameter(
            f"{real_weight:g}: expected a weight > 0", param_hint="--real-weight"
        )
    request = TrainRequest(
        inputs=tuple(inputs), output=output, model=model.value, params=parse_params(param),
        reader=reader, invalid_policy=invalid_policy.value,
        range_cap=range_cap if range_cap > 0 else None,
        relative_cap=relative_cap if relative_cap > 0 else None,
        train_caps=parse_train_caps(train_caps), classes=class_choice(classes, map_class),
        seed=seed, validate=validate, trail=trail,
        real=None if real is None or real_labels is None else RealLogOptions(
            real, real_labels, weight=DEFAULT_REAL_SHARE if real_weight is None else real_weight,
            balance=real_balance or DEFAULT_REAL_BALANCE, align=real_align or DEFAULT_REAL_ALIGN,
        ),
    )  # fmt: skip
    if (
        map_path is not None
        or map_labels is not None
        or values is not None
        or (region_error is not None)
    ):
        _train_fused_cli(
            request, map_path=map_path, map_labels=map_labels, values=values,
            train_caps=train_caps,
            region_error=DEFAULT_REGION_ERROR if region_error is None else region_error,
        )  # fmt: skip
        return
    with usage_errors():
        res = train_model(request, notify=note)
    out.print(res.summary, markup=False)
    if (v := res.validation) is not None:
        out.print(f"out-of-fold score ({v.protocol}):", markup=False)
        out.print(format_score(validation_report(v)), markup=False, highlight=False)


def _train_fused_cli(
    request: TrainRequest, *, map_path: Path | None, map_labels: Path | None,
    values: str | None, region_error: float, train_caps: str,
) -> None:  # fmt: skip
    """``train --map``: the options checked, then :func:`placelab.mapping.train_fused_model`
    (the options of ``request`` that the fused model takes, with the map's)."""
    if map_path is None:
        raise typer.BadParameter(
            "--map-labels, --values and --region-error belong to --map MAP.yaml (the fused model)",
            param_hint="--map",
        )
    if map_labels is None or values is None:
        raise typer.BadParameter(
            f"--map {map_path}: give its label image with --map-labels LABELS.png and its "
            "values with --values, e.g. 77=room,115=corridor,179=doorway",
            param_hint="--map-labels",
        )
    if request.model != "dbmm-learned":
        raise typer.BadParameter(
            f"--model {request.model}: the fused model is dbmm-learned plus the map lookup; "
            "drop --model (or give dbmm-learned)",
            param_hint="--model",
        )
    if request.real is not None:
        raise typer.BadParameter(
            "--real cannot go with --map: the fused model is trained on scans simulated in "
            "the map only",
            param_hint="--real",
        )
    if request.train_caps:
        raise typer.BadParameter(
            f"{train_caps!r}: the fused model computes every row at --range-cap; give "
            "--train-caps off (the default) with --map",
            param_hint="--train-caps",
        )
    if request.trail:
        raise typer.BadParameter(
            "--trail cannot go with --map: the fused model's members read the features without "
            "the trail",
            param_hint="--trail",
        )
    fused = FusedTrainRequest(
        inputs=request.inputs, output=request.output, map_path=map_path, map_labels=map_labels,
        values=label_values_option(values, polygons=False), region_error=region_error,
        params=request.params, reader=request.reader, invalid_policy=request.invalid_policy,
        range_cap=request.range_cap, relative_cap=request.relative_cap,
        classes=request.classes, seed=request.seed, validate=request.validate,
    )  # fmt: skip
    with usage_errors():
        res = train_fused_model(fused, notify=note)
    out.print(res.summary, markup=False)
    if (v := res.validation) is not None:
        out.print(
            f"out-of-fold score on the simulated scans, with their relabelled training lookup "
            f"({v.protocol}):",
            markup=False,
        )
        out.print(format_score(validation_report(v)), markup=False, highlight=False)
