"""Training the fused model from files and writing it, as ``placelab train --map`` promises:
the map and its labels read, the scans simulated in it read and their classes chosen, the
model fitted (:func:`~placelab.mapping.fused_model.train_fused`) and saved.

:func:`train_fused_model` takes a :class:`FusedTrainRequest` (what the command line says,
typed) and returns a :class:`FusedTrainResult`; the command only parses its options and
prints the result. The other presets train through :func:`placelab.evaluation.train_model`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from placelab.classifier import DEFAULT_RANGE_CAP, DEFAULT_RELATIVE_CAP, FitReport, Validation
from placelab.classifier import default_feature_config as feature_config_of
from placelab.io import (
    ClassChoice,
    NoteLog,
    ReaderOptions,
    choose_classes,
    expand_inputs,
    read_inputs,
    read_label_map,
    read_occupancy_map,
)
from placelab.mapping.fused import DEFAULT_REGION_ERROR
from placelab.mapping.fused_model import FusedModel, MapFile, train_fused


@dataclass(frozen=True)
class FusedTrainRequest:
    """What fused model to train and where to write it (``placelab train --map``, typed).

    Attributes
    ----------
    inputs : tuple of Path
        Labelled scans simulated in the map (files or folders of them), poses in its frame.
    output : Path
        The model file to write (.skops).
    map_path : Path
        The occupancy map (a ROS map_server YAML).
    map_labels : Path
        Its label image (``placelab segment``'s labels.png).
    values : Mapping[int, str or None]
        Grey value of the label image -> class (None: no label).
    region_error : float, default=DEFAULT_REGION_ERROR
        Share of the map's regions relabelled at random in the training lookup.
    params : Mapping[str, Any], default={}
        Parameters of the dbmm-learned members.
    reader : ReaderOptions, default=ReaderOptions()
        How the inputs are read.
    invalid_policy : str, default="range_max"
        What replaces invalid readings before the features.
    range_cap : float or None, default=DEFAULT_RANGE_CAP
        Ranges capped at this many metres before the features (None: no cap).
    relative_cap : float or None, default=DEFAULT_RELATIVE_CAP
        Each scan also capped at this many times its median valid reading (None: off).
    classes : ClassChoice, default=ClassChoice()
        The classes the model gets (renamed, merged, kept).
    seed : int, default=0
        Seed of the relabelled regions and of the members' folds.
    validate : bool, default=True
        Score the model out of fold and store the score in it.
    """

    inputs: tuple[Path, ...]
    output: Path
    map_path: Path
    map_labels: Path
    values: Mapping[int, str | None]
    region_error: float = DEFAULT_REGION_ERROR
    params: Mapping[str, Any] = field(default_factory=dict)
    reader: ReaderOptions = field(default_factory=ReaderOptions)
    invalid_policy: str = "range_max"
    range_cap: float | None = DEFAULT_RANGE_CAP
    relative_cap: float | None = DEFAULT_RELATIVE_CAP
    classes: ClassChoice = field(default_factory=ClassChoice)
    seed: int = 0
    validate: bool = True


@dataclass(frozen=True)
class FusedTrainResult:
    """What :func:`train_fused_model` fitted and wrote.

    Attributes
    ----------
    output : Path
        The model file written.
    model : FusedModel
        The fitted fused model with its map (what ``output`` holds).
    report : FitReport
        What the fit did with its input (scans fitted, left out, runs, classes, time).
    n_class_dropped : int
        Labelled scans that became unlabelled by the class choice.
    notes : tuple of str
        The notes of the run, in order (progress, counts of what was left out, warnings):
        what the command prints on stderr.
    summary : str
        One line: the file, the scans, runs and classes fitted, the time and the members'
        learned weights.
    """

    output: Path
    model: FusedModel
    report: FitReport
    n_class_dropped: int
    notes: tuple[str, ...]
    summary: str

    @property
    def validation(self) -> Validation | None:
        """The out-of-fold score stored in the model, or None (not asked, or not possible:
        the reason is the last note)."""
        return self.model.classifier.classifier_.metadata.validation


def train_fused_model(
    request: FusedTrainRequest, *, notify: Callable[[str], None] | None = None
) -> FusedTrainResult:
    """Read the map, its labels and the scans simulated in it, choose the classes, fit the
    fused model, save it and say what took part.

    Parameters
    ----------
    request : FusedTrainRequest
        What to train and where to write it.
    notify : callable or None, default=None
        Called with each note as it happens; the notes are in the result too.

    Returns
    -------
    FusedTrainResult
        The model written, its fit report and the notes.

    Raises
    ------
    placelab.io.InputError
        A map, label image or input that cannot be read, or a class chosen that the inputs
        do not have (its ``option`` names ``--classes`` or ``--map-class``).
    """
    log = NoteLog(notify)
    say = log.say

    occ = read_occupancy_map(request.map_path)
    lab_map = read_label_map(request.map_labels, request.values, like=occ, unknown="unlabeled")
    paths = expand_inputs(list(request.inputs))
    (scans,), n_dropped = choose_classes(
        [read_inputs(paths, request.reader, notify=say)[0]], request.classes
    )
    if n_dropped:
        say(f"--classes: {n_dropped} labelled scan(s) of other classes are unlabelled now")
    say(
        f"fitting the fused model (dbmm-learned + the lookup in {request.map_labels}) on "
        f"{len(scans)} scans ({scans.layout.describe()}); classes "
        f"{', '.join(scans.class_names)} ..."
    )
    fused = train_fused(
        scans, lab_map, region_error=request.region_error, random_state=request.seed,
        feature_config=feature_config_of(
            "dbmm-learned", invalid_policy=request.invalid_policy,
            range_cap=request.range_cap, relative_cap=request.relative_cap,
        ),
        params=dict(request.params), validate=request.validate,
        inputs=[str(p) for p in paths],
        map_files=[MapFile.of(request.map_path), MapFile.of(request.map_labels)],
    )  # fmt: skip
    rep = fused.classifier.classifier_.fit_report_
    say(rep.unlabelled_note)
    fused.save(request.output)
    if rep.validation_note:
        say(f"warning: {rep.validation_note}")
    weights = fused.classifier.weights_.weights
    summary = (
        f"{request.output}: fused model on {rep.n_fitted} scans, {rep.n_runs} run(s), classes "
        f"{dict(rep.class_counts)}, {rep.seconds:.1f} s; learned member weights "
        + ", ".join(f"{k} {v:.2f}" for k, v in weights.items())
        + f" (map = the lookup, its training regions relabelled at {request.region_error:g})"
    )
    return FusedTrainResult(
        output=Path(request.output), model=fused, report=rep, n_class_dropped=n_dropped,
        notes=tuple(log.lines), summary=summary,
    )  # fmt: skip
