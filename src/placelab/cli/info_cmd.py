"""``placelab info``: what is in an input file."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import typer

from placelab.cli._choices import CarmenLaser
from placelab.cli._common import out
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
from placelab.io import InputError, detect_format

#: meta keys printed as their own lines (when present), in this order.
_META_LINES = (
    ("format", "format"),
    ("message", "message"),
    ("topic", "topic"),
    ("layout_source", "layout from"),
    ("pose_source", "poses from"),
    ("labels_source", "labels from"),
)


def info(
    input: Path = typer.Argument(..., help="Input: scan-set .npz, CARMEN log, ROS bag, COLD."),
    format: FormatOpt = None,
    skip_bad: SkipBadOpt = False,
    topic: TopicOpt = None,
    odom_topic: OdomTopicOpt = None,
    labels: LabelsOpt = None,
    layout: LayoutOpt = None,
    laser: LaserOpt = CarmenLaser.front,
    range_max: RangeMaxOpt = None,
) -> None:
    """Describe an input: scans, beams, field of view, range limits, poses, duration, topics.

    A folder of COLD sequences (``seq1_cloudy1/`` ...) lists its sequences instead."""
    if format is None and input.is_dir() and _print_cold_folder(input):
        return
    fmt = format or detect_format(input)
    out.print(f"[bold]{input}[/bold]")
    if fmt in ("ros1", "ros2", "cold"):
        _print_topics(input, fmt)
    scans = load_inputs(
        [input],
        format=fmt,
        skip_bad=skip_bad,
        topic=topic,
        odom_topic=odom_topic,
        labels=labels,
        layout=layout,
        laser=laser,
        range_max=range_max,
    )
    ts = scans.timestamps
    finite = ts[np.isfinite(ts)]
    duration = f"{finite.max() - finite.min():.1f} s" if finite.size > 1 else "unknown"
    meta = scans.meta
    out.print(f"  scans:      {len(scans)}")
    out.print(f"  beams:      {scans.layout.describe()}")
    out.print(f"  fov:        {math.degrees(scans.layout.fov):.1f} deg")
    out.print(f"  range:      {scans.range_min:g} .. {scans.range_max:g} m")
    n_pose = 0 if scans.poses is None else int(np.isfinite(scans.poses).all(axis=1).sum())
    out.print(f"  poses:      {'yes' if scans.has_poses else 'no'} ({n_pose} of {len(scans)})")
    out.print(f"  duration:   {duration}")
    out.print(f"  runs:       {', '.join(scans.run_names)}", markup=False)
    for key, title in _META_LINES:
        if isinstance(meta.get(key), str | int | float):
            out.print(f"  {title + ':':<11} {meta[key]}", markup=False)
    if fmt == "cold":
        _print_cold_sequence(input)
    if isinstance(meta.get("counts"), dict) and meta["counts"]:
        summary = ", ".join(f"{k} {v}" for k, v in meta["counts"].items())
        out.print(f"  records:    {summary}", markup=False)
    for side, code in (meta.get("max_range_code") or {}).items():
        out.print(
            f"  no return:  {side} laser code {code['value']:g} m, "
            f"{code['count']} readings read as +inf"
        )
    if "n_skipped" in meta:
        out.print(f"  skipped:    {meta['n_skipped']}")
    if scans.class_names:
        for run, counts in scans.class_counts().items():
            summary = ", ".join(f"{c} {n}" for c, n in counts.items())
            out.print(f"  labels {run}: {summary}", markup=False)


def _print_topics(path: Path, fmt: str | None) -> None:
    """Every topic of the bag (of a COLD sequence: its bag), with type and message count."""
    from placelab.io import list_topics
    from placelab.io.cold import find_cold_parts

    if fmt == "cold":
        parts = find_cold_parts(path if path.is_dir() else path.parent)
        path, fmt = (parts[0], None) if parts else (path, None)
    try:
        topics = list_topics(path, format=fmt)
    except InputError:
        return  # the reader reports the problem in full
    out.print("  topics:")
    for name, msgtype, count in topics:
        out.print(f"    {name}  {msgtype}  ({count} messages)", markup=False)


def _print_cold_folder(path: Path) -> bool:
    """List the COLD sequences of a folder (name, condition, path, portion, class counts);
    False when it holds none or is itself one sequence with its bag (read as scans)."""
    from placelab.io import describe_cold_folder

    infos = describe_cold_folder(path)
    if not infos or (len(infos) == 1 and infos[0].sequence.name == path.name and infos[0].bag):
        return False
    out.print(f"[bold]{path}[/bold]")
    out.print(f"  COLD sequences: {len(infos)} (classes: the nine COLD-Saarbruecken classes)")
    for i in infos:
        s = i.sequence
        where = " ".join(x for x in (s.path, f"portion {s.portion}" if s.portion else None) if x)
        bag = i.bag.name if i.bag else "no bag"
        counts = ", ".join(f"{c} {n}" for c, n in i.classes.items())
        out.print(
            f"  {s.name}: {s.condition}, {where or 'path/portion unknown'}, {bag}, "
            f"{i.n_labels} labels ({i.label_file.name}): {counts}; unlabeled {i.unlabeled}",
            markup=False,
        )
    return True


def _print_cold_sequence(path: Path) -> None:
    """Condition, path and portion of one COLD sequence, from its folder's name."""
    from placelab.io import parse_sequence_name

    seq = parse_sequence_name((path if path.is_dir() else path.parent).name)
    if seq is not None:
        where = ", ".join(
            x for x in (seq.path, f"portion {seq.portion}" if seq.portion else None) if x
        )
        out.print(f"  sequence:   {seq.name} ({seq.condition}{', ' + where if where else ''})")
