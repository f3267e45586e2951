"""``placelab classify``: apply a saved model to scans; per-scan predictions as CSV."""

from __future__ import annotations

from pathlib import Path

import typer

from placelab.cli._choices import AlignMethod
from placelab.cli._common import _check_output, err, out
from placelab.cli._inputs import (
    check_model_layout,
    expand_inputs,
    load_inputs_with_sources,
    reader_options,
)
from placelab.cli._models import KeepClassesOpt, ModelOpt, ResampleOpt, model_for_input
from placelab.evaluation import ClassifyResult, classify_scans
from placelab.io import ReaderOptions
from placelab.mapping import FusedModel, is_fused_model
from placelab.scan import ScanSet

#: ``--help`` example.
EPILOG = (
    "Example: placelab classify intel-corrected.log.gz -o pred.csv"
    " --classes corridor,room,doorway --plot map.png (no --model: a ready model, placelab models)"
)


@reader_options()
def classify(
    inputs: list[Path] = typer.Argument(..., help="Scan-set files, folders of them, or logs."),
    model: ModelOpt = None,
    output: Path = typer.Option(
        Path("predictions.csv"), "-o", "--out", help="Predictions CSV to write."
    ),
    plot: Path | None = typer.Option(
        None,
        "--plot",
        help="Also draw the map of each run coloured by predicted class (PNG; several runs: "
        "one file per run, NAME-<run>.png).",
    ),
    reader: ReaderOptions = ReaderOptions(),
    range_cap: float | None = typer.Option(None, "--range-cap", hidden=True),
    resample: ResampleOpt = False,
    classes: KeepClassesOpt = None,
    smooth: bool = typer.Option(
        False,
        "--smooth",
        help="Condition each scan on its whole run (forward-backward), for recorded logs; "
        "the default is causal, what a robot has online. Needs dbmm-learned.",
    ),
    lag: float | None = typer.Option(
        None,
        "--lag",
        min=0.0,
        metavar="METRES",
        help="Fixed lag: condition each scan on the scans of the next METRES metres of its "
        "run (what a robot knows that far on; 0 = the causal default, --smooth = the whole "
        "run). Needs a model with transitions (dbmm-learned, hmm).",
    ),
    align: AlignMethod = typer.Option(
        AlignMethod.none,
        "--align",
        help="Label-free alignment of the input's features onto the model's training "
        "statistics: standardise (each feature z-scored by the input's own mean and spread, "
        "given the training ones) or coral (also the correlations). docs/temporal.md "
        "measures both per real log.",
    ),
    adapt: bool = typer.Option(
        False,
        "--adapt",
        help="Adapt the model to the input first: self-training on its own unlabelled scans "
        "(pseudo-labels from smoothed confident posteriors; the input's labels are never "
        "read). Measured on the real Intel log it loses F-bar (docs/results.md).",
    ),
    adapt_confidence: float = typer.Option(
        0.5,
        "--adapt-confidence",
        min=0.0,
        max=0.999,
        help="With --adapt: smallest smoothed posterior a pseudo-label needs.",
    ),
) -> None:
    """Classify every input scan: CSV with scan_index, run, timestamp, x, y, theta,
    true_label, label and one probability column per class (p_<class>), in input order.
    Labelled inputs also get their scores, by the rule of placelab score."""
    if range_cap is not None:  # a train option: say where it lives instead of "no such option"
        raise typer.BadParameter(
            "classify takes no range cap: the cap is a training setting stored in the model "
            "(train --range-cap) and applied to every input automatically (placelab info "
            "MODEL shows it). --range-max is something else: the input's largest valid range.",
            param_hint="--range-cap",
        )
    _check_output(output, "--out")
    if plot is not None:
        _check_output(plot, "--plot")
    paths = expand_inputs(list(inputs))
    scans, sources = load_inputs_with_sources(paths, reader)
    if model is not None and is_fused_model(model):
        _classify_fused_cli(
            model, scans, paths, output=output, plot=plot, sources=sources.tolist(),
            resample=resample, classes=classes, smooth=smooth, lag=lag, align=align,
            adapt=adapt,
        )  # fmt: skip
        return
    clf, scans, model_name = model_for_input(model, scans, resample=resample, classes=classes)
    if plot is not None and not scans.has_poses:
        raise typer.BadParameter(
            f"{plot}: the input has no poses, so there is no map to draw", param_hint="--plot"
        )
    res = classify_scans(
        clf, scans, output, plot=plot, sources=sources.tolist(),
        model_name=model_name, smooth=smooth, adapt=adapt,
        adapt_confidence=adapt_confidence, lag_m=lag, align=align.value,
    )  # fmt: skip
    for note in res.notes:
        err.print(f"warning: {note}", markup=False)
    if (steps := clf.steps_note(scans)) is not None:
        err.print(f"note: {steps}", markup=False)
    if res.adapt is not None:
        a = res.adapt
        dropped = f"; classes without pseudo-labels: {', '.join(a.dropped_classes)}" * bool(
            a.dropped_classes
        )
        err.print(
            f"adapted to the input in {a.seconds:.1f} s: {a.n_pseudo} of {a.n_scans} scans "
            f"pseudo-labelled {dict(a.class_counts)}, {a.n_low_confidence} below "
            f"--adapt-confidence, {a.n_rare_class} in a class too rare to learn{dropped}",
            markup=False,
        )
    _print_result(res, output, len(scans))


def _classify_fused_cli(
    model: Path, scans: ScanSet, paths: list[Path], *, output: Path, plot: Path | None,
    sources: list[str], resample: bool, classes: str | None, smooth: bool,
    lag: float | None, align: AlignMethod, adapt: bool,
) -> None:  # fmt: skip
    """``classify --model FUSED.skops``: the lookup of each scan's pose in the model's map
    (:meth:`placelab.mapping.FusedModel.feature_rows`), then the fused posteriors as for any
    model (:func:`placelab.evaluation.classify_scans`)."""
    for given, name in ((classes is not None, "--classes"), (adapt, "--adapt"),
                        (align is not AlignMethod.none, "--align")):  # fmt: skip
        if given:
            raise typer.BadParameter(
                f"{model} is a fused model (train --map): {name} is not supported with it",
                param_hint=name,
            )
    fused = FusedModel.load(model)
    clf = fused.classifier.classifier_
    if not resample:
        check_model_layout(clf.metadata.layout, scans, model=model)
    scans = scans.resample(clf.layout)
    rows, lookup = fused.feature_rows(scans, source=", ".join(str(p) for p in paths))
    res = classify_scans(
        clf, scans, output, plot=plot, sources=sources, model_name=f"fused ({model.name})",
        smooth=smooth, lag_m=lag, features=rows,
    )  # fmt: skip
    for note in res.notes:
        err.print(f"warning: {note}", markup=False)
    out.print(lookup.describe(), markup=False)
    _print_result(res, output, len(scans))


def _print_result(res: ClassifyResult, output: Path, n_scans: int) -> None:
    """What ``classify`` prints on stdout after either branch: the predicted counts, the score
    against the input's own labels (the rule and wording of ``placelab score``), the maps."""
    out.print(f"{output}: {n_scans} scans, predicted {res.predictions.counts()}", markup=False)
    if res.score is not None:
        m = res.score.metrics
        out.print(
            f"against the input's labels: accuracy {m.accuracy:.1f} %, F-bar {m.f_bar:.1f} % "
            f"({res.score.accounting()})",
            markup=False,
        )
    for png in res.plots:
        out.print(f"map: {png}", markup=False)
