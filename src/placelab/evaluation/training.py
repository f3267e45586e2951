"""Training a classifier from files and writing it, as ``placelab train`` promises: the inputs
read, the classes chosen, the model fitted (with the labelled scans of a real log when asked)
and saved, and the notes that say what took part.

:func:`train_model` takes a :class:`TrainRequest` (what the command line says, typed) and
returns a :class:`TrainResult`; the command only parses its options and prints the result.
The fused model (``train --map``) has its own entry point beside the map lookup,
:func:`placelab.mapping.train_fused_model`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from placelab.classifier import (
    DEFAULT_MODEL,
    DEFAULT_RANGE_CAP,
    DEFAULT_REAL_ALIGN,
    DEFAULT_REAL_BALANCE,
    DEFAULT_REAL_SHARE,
    DEFAULT_RELATIVE_CAP,
    DEFAULT_TRAIN_CAPS,
    FitReport,
    PlaceClassifier,
    RealMix,
    Validation,
    default_feature_config,
    fit_with_real,
)
from placelab.io import (
    ClassChoice,
    NoteLog,
    ReaderOptions,
    choose_classes,
    expand_inputs,
    read_inputs,
)


@dataclass(frozen=True)
class RealLogOptions:
    """A real robot log of the target building whose labelled scans join the training scans
    (:func:`placelab.classifier.fit_with_real`).

    Attributes
    ----------
    path : Path
        The log, read with the request's reader options, its format from the path.
    labels : Path
        Labels of a few of its scans (any labels file of :func:`placelab.io.read_labels_for`);
        scans it does not label are left out and counted.
    weight : float, default=DEFAULT_REAL_SHARE
        Total weight of its labelled scans over that of the other labelled scans, > 0.
    balance : str, default=DEFAULT_REAL_BALANCE
        How the weight is shared among them (:data:`placelab.classifier.REAL_BALANCES`).
    align : str, default=DEFAULT_REAL_ALIGN
        ``"standardise"``: its features standardised onto the simulated ones; ``"none"``.
    """

    path: Path
    labels: Path
    weight: float = DEFAULT_REAL_SHARE
    balance: str = DEFAULT_REAL_BALANCE
    align: str = DEFAULT_REAL_ALIGN


@dataclass(frozen=True)
class TrainRequest:
    """What to train and where to write it (the options of ``placelab train``, typed).

    Attributes
    ----------
    inputs : tuple of Path
        Labelled scan-set files, folders of them (:func:`placelab.io.expand_inputs`) or logs.
    output : Path
        The model file to write (.skops).
    model : str, default=DEFAULT_MODEL
        The model preset.
    params : Mapping[str, Any], default={}
        The preset's parameters.
    reader : ReaderOptions, default=ReaderOptions()
        How the inputs (and the real log) are read.
    invalid_policy : str, default="range_max"
        What replaces invalid readings before the features.
    range_cap : float or None, default=DEFAULT_RANGE_CAP
        Ranges capped at this many metres before the features (None: no cap).
    relative_cap : float or None, default=DEFAULT_RELATIVE_CAP
        Each scan also capped at this many times its median valid reading (None: off).
    train_caps : tuple of (float or None), default=DEFAULT_TRAIN_CAPS
        The range caps (m, None: none) the training rows are drawn at, one per scan; ():
        every row at ``range_cap``.
    classes : ClassChoice, default=ClassChoice()
        The classes the model gets (renamed, merged, kept).
    seed : int, default=0
        Seed of the model's internal folds.
    validate : bool, default=True
        Score the model out of fold and store the score in it.
    real : RealLogOptions or None, default=None
        A real log whose labelled scans join the training scans.
    trail : bool, default=False
        The trees also read the trail block (``FeatureConfig(trail=True)``: the last metres'
        scans as one full circle, placed by the poses).
    """

    inputs: tuple[Path, ...]
    output: Path
    model: str = DEFAULT_MODEL
    params: Mapping[str, Any] = field(default_factory=dict)
    reader: ReaderOptions = field(default_factory=ReaderOptions)
    invalid_policy: str = "range_max"
    range_cap: float | None = DEFAULT_RANGE_CAP
    relative_cap: float | None = DEFAULT_RELATIVE_CAP
    train_caps: tuple[float | None, ...] = DEFAULT_TRAIN_CAPS
    classes: ClassChoice = field(default_factory=ClassChoice)
    seed: int = 0
    validate: bool = True
    real: RealLogOptions | None = None
    trail: bool = False


@dataclass(frozen=True)
class TrainResult:
    """What :func:`train_model` fitted and wrote.

    Attributes
    ----------
    output : Path
        The model file written.
    classifier : PlaceClassifier
        The fitted classifier (what ``output`` holds).
    report : FitReport
        What the fit did with its input (scans fitted, left out, runs, classes, time).
    real_mix : RealMix or None
        How the real log's scans took part, or None without one.
    n_class_dropped : int
        Labelled scans that became unlabelled by the class choice.
    notes : tuple of str
        The notes of the run, in order (progress, counts of what was left out, warnings):
        what the command prints on stderr.
    summary : str
        One line: the file, the preset, the scans, runs and classes fitted, the time.
    """

    output: Path
    classifier: PlaceClassifier
    report: FitReport
    real_mix: RealMix | None
    n_class_dropped: int
    notes: tuple[str, ...]
    summary: str

    @property
    def validation(self) -> Validation | None:
        """The out-of-fold score stored in the model, or None (not asked, or not possible:
        the reason is the last note)."""
        return self.classifier.metadata.validation


def real_mix_note(real: Path, mix: RealMix) -> str:
    """The note that says how a real log's scans took part in the fit.

    Parameters
    ----------
    real : Path
        The real log, named in the note.
    mix : RealMix
        What :func:`placelab.classifier.fit_with_real` did with it.

    Returns
    -------
    str
        The note: scans fitted, their weights, scans left out and the alignment.
    """
    weighing = (
        f"each weighing {mix.weight_per_real_scan:.3g} (together {mix.real_share:g} x the "
        f"{mix.n_sim_labelled} other labelled scans)"
        if mix.balance == "scan"
        else "weighing "
        + ", ".join(f"{w:.3g} per {c} scan" for c, w in mix.class_weights)
        + f" (each class {mix.real_share:g} x the other scans of its class)"
    )
    aligned = (
        "; its features standardised onto the simulated ones: classify it with --align standardise"
        if mix.align == "standardise"
        else ""
    )
    return (
        f"--real {real}: {mix.n_real_labelled} labelled scan(s) fitted, {weighing}; "
        f"{mix.n_real_unlabelled} of its {mix.n_real} scans unlabelled and left out{aligned}"
    )


def train_model(
    request: TrainRequest, *, notify: Callable[[str], None] | None = None
) -> TrainResult:
    """Read the inputs, choose the classes, fit the preset (with the real log's labelled
    scans when ``request.real``), save the model and say what took part.

    Parameters
    ----------
    request : TrainRequest
        What to train and where to write it.
    notify : callable or None, default=None
        Called with each note as it happens (the fit takes seconds to minutes); the notes are
        in the result too.

    Returns
    -------
    TrainResult
        The model written, its fit report and the notes.

    Raises
    ------
    placelab.io.InputError
        An input that cannot be read, or a class chosen that the inputs do not have (its
        ``option`` names ``--classes`` or ``--map-class``).
    """
    log = NoteLog(notify)
    say = log.say

    paths = expand_inputs(list(request.inputs))
    sets = [read_inputs(paths, request.reader, notify=say)[0]]
    real = request.real
    if real is not None:
        log_reader = replace(request.reader, format=None, labels=real.labels)
        sets.append(read_inputs([real.path], log_reader, notify=say)[0])
    sets, n_dropped = choose_classes(sets, request.classes)
    scans = sets[0]
    if n_dropped:
        say(f"--classes: {n_dropped} labelled scan(s) of other classes are unlabelled now")
    clf = PlaceClassifier(
        request.model,
        feature_config=default_feature_config(
            request.model,
            invalid_policy=request.invalid_policy,
            range_cap=request.range_cap,
            relative_cap=request.relative_cap,
            train_caps=request.train_caps,
            trail=request.trail,
        ),
        params=dict(request.params),
        random_state=request.seed,
    )
    n_in = sum(len(s) for s in sets)
    say(f"fitting {request.model} on {n_in} scans ({scans.layout.describe()}) ...")
    # the model answers only its classes, on any building: say which, and how to choose them
    say(
        f"classes: the model will have {', '.join(scans.class_names)} (choose with --classes "
        "A,B,... or --map-class OLD=NEW, e.g. hall=room for a building without a hall)"
    )
    mix = None
    if real is None:
        clf.fit(scans, inputs=paths, validate=request.validate)
    else:
        clf, mix = fit_with_real(
            clf, scans, sets[1], real_share=real.weight, balance=real.balance,
            align=real.align, inputs=[*paths, real.path], validate=request.validate,
        )  # fmt: skip
        say(real_mix_note(real.path, mix))
    rep = clf.fit_report_
    say(rep.unlabelled_note)
    clf.save(request.output)
    if rep.validation_note:
        say(f"warning: {rep.validation_note}")
    summary = (
        f"{request.output}: {request.model} on {rep.n_fitted} scans, {rep.n_runs} run(s), "
        f"classes {dict(rep.class_counts)}, {rep.seconds:.1f} s"
    )
    return TrainResult(
        output=Path(request.output), classifier=clf, report=rep, real_mix=mix,
        n_class_dropped=n_dropped, notes=tuple(log.lines), summary=summary,
    )  # fmt: skip
