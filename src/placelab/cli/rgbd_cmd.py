"""``placelab rgbd simulate|features|train|classify``: the RGB-D (Kinect frame) commands.

One sub-command group rather than ``--rgbd`` flags on the laser commands: frames and scans have
different inputs (a frame folder or an Image bag vs. a scan log), options (image size, theta vs.
beam layout, range limits) and models, so a group keeps each command's options meaningful and
``placelab rgbd --help`` lists everything RGB-D in one place. ``placelab evaluate rgbd`` runs the
experiment, an experiment file as any other (the RGB-D protocols of the one runner).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from placelab.classifier import DEFAULT_FRAME_MODEL, FrameClassifier
from placelab.cli._common import _check_output, out, write_table
from placelab.cli._rgbd import load_frames
from placelab.features import LBPConfig
from placelab.scan import FrameSet

app = typer.Typer(
    name="rgbd",
    help="RGB-D place classification from Kinect-like frames (grey + depth images).",
    no_args_is_help=True,
)


SkipBad = typer.Option(False, "--skip-bad", help="Skip (and count) bad frames instead of failing.")


#: ``--help`` examples, one per sub-command.
EPILOGS = {
    "simulate": "Example: placelab rgbd simulate --buildings 3 --frames 120 -o frames/",
    "features": "Example: placelab rgbd features frames/ -o lbp.parquet --theta 2",
    "train": "Example: placelab rgbd train frames/ -o rgbd.skops",
    "classify": "Example: placelab rgbd classify frames/ -m rgbd.skops -o pred.csv   |   then: "
    "placelab score pred.csv",
}


@app.command("simulate", epilog=EPILOGS["simulate"])
def simulate(
    output: Path = typer.Option(..., "-o", "--out", help="Folder to write the frames to."),
    buildings: int = typer.Option(3, "--buildings", min=1, help="Number of buildings."),
    frames_per_run: int = typer.Option(120, "--frames", min=1, help="Frames per run."),
    runs: int = typer.Option(2, "--runs", min=1, help="Runs (drives) per building."),
    width: int = typer.Option(320, "--width", min=8, help="Image width (pixels)."),
    height: int = typer.Option(240, "--height", min=8, help="Image height (pixels)."),
    seed: int = typer.Option(0, "--seed", help="Random seed (same seed, same frames)."),
) -> None:
    """Render Kinect-like frames of simulated buildings into a frame folder (grey/, depth/,
    labels.csv): all buildings in one folder, run ids '<building>/run-<k>'."""
    from placelab.io import write_frame_folder
    from placelab.sim import simulate_rgbd

    _check_output(output, "--out", folder=True)
    data = simulate_rgbd(
        buildings, seed=seed, n_runs=runs, frames_per_run=frames_per_run, size=(width, height)
    )
    frames = FrameSet.concat(data.values())
    write_frame_folder(frames, output)
    codes = np.asarray(frames.labels)
    counts = ", ".join(f"{c} {int((codes == k).sum())}" for k, c in enumerate(frames.class_names))
    out.print(f"{len(frames)} frames of {buildings} buildings -> {output} ({counts})", markup=False)


@app.command("features", epilog=EPILOGS["features"])
def features(
    source: Path = typer.Argument(..., help="Frame folder or ROS bag with Image topics."),
    output: Path = typer.Option(..., "-o", "--out", help="Feature table (.csv or .parquet)."),
    theta: int = typer.Option(2, "--theta", min=0, help="LBP uniformity threshold."),
    P: int = typer.Option(8, "--neighbours", min=1, max=16, help="LBP neighbours P."),
    R: float = typer.Option(1.0, "--radius", help="LBP radius R (pixels)."),
    skip_bad: bool = SkipBad,
) -> None:
    """The LBP histograms (grey + depth) of every frame as a table: frame_index, run,
    timestamp, label, then one column per bin named as lbp_feature_names."""
    import pyarrow as pa

    from placelab.features import LBPConfig, lbp_feature_names, lbp_features

    _check_output(output, "--out")
    frames = load_frames(source, skip_bad=skip_bad)
    config = LBPConfig(P=P, R=R, theta=theta)
    x = lbp_features(frames, config)
    ts = np.asarray(frames.timestamps, dtype=np.float64)
    cols: dict[str, pa.Array] = {
        "frame_index": pa.array(np.arange(len(frames), dtype=np.int64)),
        "run": pa.array(np.asarray(frames.runs).astype(str)),
        "timestamp": pa.array(ts, mask=np.isnan(ts)),
    }
    if frames.class_names:
        names = np.asarray(frames.label_names).astype(str)
        cols["label"] = pa.array(names, mask=names == "")
    for k, name in enumerate(lbp_feature_names(config)):
        cols[name] = pa.array(x[:, k])
    write_table(pa.table(cols), output, {"lbp": config.to_dict(), "source": str(source)})
    out.print(f"{len(frames)} frames x {x.shape[1]} features -> {output}", markup=False)


@app.command("train", epilog=EPILOGS["train"])
def train(
    source: Path = typer.Argument(..., help="Labelled frame folder or ROS bag."),
    output: Path = typer.Option(..., "-o", "--out", help="Model file to write (.skops)."),
    model: str = typer.Option(
        DEFAULT_FRAME_MODEL, "--model", "-m", help="Models preset (dbmm-learned-rgbd, dbmm-rgbd)."
    ),
    theta: int = typer.Option(2, "--theta", min=0, help="LBP uniformity threshold."),
    seed: int = typer.Option(0, "--seed", help="Random seed of the model."),
    validate: bool = typer.Option(
        True,
        "--validate/--no-validate",
        help="Score the model out of fold and store the score in the model file, as placelab "
        "train does: the learned DBMM's own out-of-fold decisions (no extra fit), other presets "
        "one more fit per fold of whole runs.",
    ),
    skip_bad: bool = SkipBad,
) -> None:
    """Fit an RGB-D place classifier on the labelled frames and save it."""
    from placelab.cli._common import err
    from placelab.evaluation import format_score, validation_report

    _check_output(output, "--out")
    frames = load_frames(source, skip_bad=skip_bad)
    clf = FrameClassifier(model, lbp=LBPConfig(theta=theta), random_state=seed)
    clf.fit(frames, validate=validate)
    path = clf.save(output)
    rep = clf.fit_report_
    counts = ", ".join(f"{c} {n}" for c, n in rep.class_counts.items())
    out.print(
        f"{model}: {rep.n_fitted} labelled frames ({counts}; {rep.n_unlabelled} unlabelled "
        f"left out), {rep.seconds:.1f} s -> {path}",
        markup=False,
    )
    if rep.validation_note:
        err.print(f"warning: {rep.validation_note}", markup=False)
    v = clf.metadata.validation
    if v is not None:
        out.print(f"out-of-fold score ({v.protocol}):", markup=False)
        out.print(format_score(validation_report(v)), markup=False, highlight=False)


@app.command("classify", epilog=EPILOGS["classify"])
def classify(
    source: Path = typer.Argument(..., help="Frame folder or ROS bag."),
    model: Path = typer.Option(..., "--model", "-m", help="Model file of 'placelab rgbd train'."),
    output: Path = typer.Option(
        Path("predictions.csv"), "-o", "--out", help="Predictions CSV (as placelab classify)."
    ),
    skip_bad: bool = SkipBad,
) -> None:
    """Classify every frame: a predictions CSV with one row per frame (frame index as
    scan_index), the decided label and the posterior of every class."""
    from placelab.evaluation import score_scan_predictions

    _check_output(output, "--out")
    clf = FrameClassifier.load(model)
    frames = load_frames(source, skip_bad=skip_bad)
    pred = clf.classify(frames)
    pred.write_csv(output)
    counts = ", ".join(f"{c} {n}" for c, n in pred.counts().items())
    acc = ""
    if (pred.true_labels != "").any():  # the rule of placelab score (and of classify)
        (entry,) = score_scan_predictions([(str(output), pred, None)]).entries
        acc = f"; accuracy {entry.metrics.accuracy:.1f} % ({entry.accounting()})"
    out.print(f"{len(pred)} frames ({counts}{acc}) -> {output}", markup=False)
