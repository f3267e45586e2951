"""Shared code of the RGB-D commands: frame loading and ``placelab evaluate``'s
dispatch to the RGB-D experiment (private to the CLI, so that command modules need not import
each other)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import typer

from placelab.cli._common import RichProgress, err, out
from placelab.scan import FrameSet


def load_frames(path: Path, *, skip_bad: bool = False) -> FrameSet:
    """A frame folder (labels.csv + PNGs) or a ROS bag of Image topics -> FrameSet."""
    from placelab.io import read_frame_folder, read_rgbd_bag

    if path.is_dir() and not (path / "metadata.yaml").exists():
        return read_frame_folder(path, skip_bad=skip_bad)
    return read_rgbd_bag(path, skip_bad=skip_bad)


def evaluate_rgbd(
    names: list[str],
    output: Path,
    *,
    seed: int | None,
    scale: float | None,
    repetitions: int | None,
    figures: bool,
    jobs: int,
    unsupported: dict[str, Any] | None = None,
) -> None:
    """``placelab evaluate`` for ``kind = "rgbd"`` experiments (one per call); the options in
    ``unsupported`` (name -> value) must be unset: the RGB-D experiment simulates its frames
    and runs its fits through joblib."""
    from placelab.evaluation import (
        RGBD_KIND,
        experiment_kind,
        load_rgbd_experiment,
        run_rgbd_experiment,
        write_rgbd_report,
    )

    if len(names) != 1 or experiment_kind(names[0]) != RGBD_KIND:
        raise typer.BadParameter(
            f"got {names}: an RGB-D experiment (kind = 'rgbd') runs alone; run it separately",
            param_hint="EXPERIMENTS",
        )
    given = [k for k, v in (unsupported or {}).items() if v]
    if given:
        raise typer.BadParameter(
            f"{', '.join(given)} not supported for the RGB-D experiment {names[0]!r} (it "
            f"simulates its frames; use -j for parallel fits)",
            param_hint=given[0],
        )
    if jobs == 0 or jobs < -1:
        raise typer.BadParameter(
            f"expected a positive number or -1, got {jobs}", param_hint="--jobs"
        )
    exp = load_rgbd_experiment(names[0]).with_overrides(
        seed=seed, scale=scale, repetitions=repetitions
    )
    with RichProgress(exp.name) as prog:
        res = run_rgbd_experiment(exp, n_jobs=jobs, progress=prog)
    report = write_rgbd_report(res, output, figures=figures, command=["placelab", *sys.argv[1:]])
    for p in exp.protocols:
        best = max((c for c in res.cells if c.protocol == p), key=lambda c: c.metrics.accuracy.mean)
        out.print(
            f"{exp.name} {p}: best accuracy {best.metrics.accuracy.mean:.1f} % "
            f"({best.column}, theta={best.theta})",
            markup=False,
        )
    err.print(f"{res.seconds['total']:.0f} s", markup=False)
    out.print(f"report: {report}", markup=False)
