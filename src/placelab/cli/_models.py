"""Which model a command applies, and to which scans: ``--model`` / the ready models,
``--resample`` and ``--classes`` of ``classify`` and ``map``.

Rules (docs/sensors.md):

* ``--model FILE`` wins. An input of another beam layout is refused (the message names the
  layouts and the fixes) unless ``--resample`` is given: a user's own model was trained for a
  layout on purpose, and a silent resampling would hide a wrong ``--sensor`` or ``--layout``.
* Without ``--model`` the ready model for the input's layout is used
  (:func:`placelab.classifier.ready_model_for`); an input of another layout is always resampled
  to it, and one line on stderr says which model and whether the input was resampled.
* ``--classes a,b,c`` restricts the model to those classes at classification time
  (:func:`placelab.classifier.restrict_classes`); ``--classes auto`` lets the scans choose
  (:func:`placelab.classifier.choose_classes`: no hall in a log without open areas), and
  ``--classes all`` (the same as leaving it out) keeps every class.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from placelab.classifier import (
    PlaceClassifier,
    choose_classes,
    choose_ready_model,
    load_ready_model,
    restrict_classes,
)
from placelab.cli._common import err
from placelab.cli._inputs import check_model_layout
from placelab.mapping import is_fused_model
from placelab.scan import ScanSet

ModelOpt = Annotated[
    Path | None,
    typer.Option(
        "--model",
        "-m",
        help="Model file written by train. Default: the ready model for the input's beam "
        "layout (placelab models), the input resampled to it where the layouts differ.",
    ),
]
ResampleOpt = Annotated[
    bool,
    typer.Option(
        "--resample",
        help="With --model: an input of another beam layout is resampled to the model's "
        "(interpolated in angle, beams outside the input's view read no-return) instead of "
        "refused. Without --model resampling to the ready model is automatic.",
    ),
]
KeepClassesOpt = Annotated[
    str | None,
    typer.Option(
        "--classes",
        help="Classify with these of the model's classes only, comma separated (e.g. "
        "corridor,room,doorway for a building without halls): the others are conditioned "
        "away at every scan, the temporal filter included. 'auto': no hall class when "
        "hardly any scan sees 3.5 m clear ahead (a log without open areas); 'all': every "
        "class (the default). docs/sensors.md.",
    ),
]


def model_for_input(
    model: Path | None, scans: ScanSet, *, resample: bool, classes: str | None
) -> tuple[PlaceClassifier, ScanSet, str]:
    """The classifier to apply, the scans in its layout and a name for the model (for the
    outputs): the rules of the module doc; notes go to stderr.

    Parameters
    ----------
    model : Path or None
        ``--model``: a model file written by ``train`` (None: the ready model for the
        input's layout).
    scans : ScanSet
        The input's scans.
    resample : bool
        ``--resample``: with ``model``, resample an input of another layout instead of
        refusing it.
    classes : str or None
        ``--classes``: classify with these of the model's classes only, comma separated;
        ``"auto"``: the classes :func:`~placelab.classifier.choose_classes` chooses from the
        scans; None or ``"all"``: every class.

    Returns
    -------
    classifier : PlaceClassifier
        The classifier to apply.
    scans : ScanSet
        The scans in its layout.
    name : str
        A name for the model, for the outputs.

    Raises
    ------
    typer.BadParameter
        ``model`` is a fused model, or (without ``resample``) of another beam layout.
    """
    if model is not None:
        if is_fused_model(model):  # else: "refusing to load types ...", which says nothing
            raise typer.BadParameter(
                f"{model} is a fused model (train --map): only placelab classify applies it "
                "(it looks each scan's pose up in the model's map)",
                param_hint="--model",
            )
        clf = PlaceClassifier.load(model)
        label = f"{clf.model_name} ({model.name})"
        if not resample:
            check_model_layout(clf.metadata.layout, scans, model=model)
        elif not scans.layout.matches(clf.layout):
            err.print(
                f"--resample: the input ({scans.layout.describe()}) is resampled to the "
                f"model's layout ({clf.layout.describe()})",
                markup=False,
            )
    else:
        chosen, note = choose_ready_model(scans.layout)
        err.print(note, markup=False)
        clf = load_ready_model(chosen)
        label = f"{clf.model_name} (ready model {chosen.name})"
    scans = scans.resample(clf.layout)
    if classes is not None and classes.strip() == "auto":
        choice = choose_classes(clf, scans)
        err.print(f"--classes auto: {choice.reason}", markup=False)
        clf = restrict_classes(clf, choice.classes)
    elif classes is not None and classes.strip() != "all":
        keep = [c.strip() for c in classes.split(",") if c.strip()]
        clf = restrict_classes(clf, keep)
        dropped = getattr(clf, "dropped_classes_", ())
        if dropped:
            err.print(
                f"--classes: classifying with {', '.join(clf.classes_)} only (dropped: "
                f"{', '.join(dropped)})",
                markup=False,
            )
    return clf, scans, label
