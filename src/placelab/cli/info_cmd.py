"""``placelab info``: what is in an input file."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import typer

from placelab.classifier import PlaceClassifier
from placelab.cli._choices import matching_sensor
from placelab.cli._common import note, out, usage_errors
from placelab.cli._inputs import expand_inputs, reader_options
from placelab.io import InputError, ReaderOptions, detect_format, read_scanset, summarize_input
from placelab.mapping import FusedModel, is_fused_model

#: :class:`~placelab.scan.SetInfo` fields printed as their own lines (when set), in this order.
_META_LINES = (
    ("format", "format"),
    ("message", "message"),
    ("topic", "topic"),
    ("layout_source", "layout from"),
    ("pose_source", "poses from"),
    ("labels_source", "labels from"),
)


#: ``--help`` example.
EPILOG = (
    "Example: placelab info intel-corrected.log.gz   |   placelab info model.skops   |   "
    "placelab info sim/"
)


@reader_options()
def info(
    input: Path = typer.Argument(
        ...,
        help="Input: scan-set .npz, a folder of them (what train reads), CARMEN log, ROS bag, "
        "COLD, or a model file (.skops) written by train.",
    ),
    reader: ReaderOptions = ReaderOptions(),
) -> None:
    """Describe an input: scans, beams, field of view, range limits, poses, duration, topics,
    and the simulate options of a matching sensor; a folder of scan sets: what train would read;
    a model file: classes, layout, feature settings, training size, score, version; a folder of
    COLD sequences (seq1_cloudy1/ ...): its sequences."""
    if input.suffix.lower() == ".skops":
        _info_model(input)
        return
    if input.is_dir() and any(input.glob("*.npz")):
        _info_folder(input)
        return
    if reader.format is None and input.is_dir() and _print_cold_folder(input):
        return
    fmt = reader.format or detect_format(input)
    out.print(f"[bold]{input}[/bold]")
    if fmt in ("ros1", "ros2", "cold"):
        _print_topics(input, fmt)
    with usage_errors():
        summary = summarize_input(input, replace(reader, format=fmt), notify=note)
    n, n_pose, scans = summary.n_scans, summary.n_poses, summary.scans
    duration = "unknown" if summary.duration is None else f"{summary.duration:.1f} s"
    meta = scans.meta
    out.print(f"  scans:      {n}")
    out.print(f"  beams:      {scans.layout.describe()}")
    out.print(f"  fov:        {math.degrees(scans.layout.fov):.1f} deg")
    out.print(f"  range:      {scans.range_min:g} .. {scans.range_max:g} m")
    out.print(f"  poses:      {'yes' if n_pose else 'no'} ({n_pose} of {n})")
    out.print(f"  duration:   {duration}")
    if summary.clock:
        out.print(f"  clock:      {summary.clock}", markup=False)
    out.print(f"  runs:       {', '.join(summary.runs)}", markup=False)
    info = scans.info
    for key, title in _META_LINES:
        if getattr(info, key) is not None:
            out.print(f"  {title + ':':<11} {getattr(info, key)}", markup=False)
    if fmt == "cold":
        _print_cold_sequence(input)
    if isinstance(meta.get("counts"), dict) and meta["counts"]:
        records = ", ".join(f"{k} {v}" for k, v in meta["counts"].items())
        out.print(f"  records:    {records}", markup=False)
    for side, code in (meta.get("max_range_code") or {}).items():
        out.print(
            f"  no return:  {side} laser code {code['value']:g} m, "
            f"{code['count']} readings read as +inf"
        )
    if "n_skipped" in meta:
        out.print(f"  skipped:    {info.n_skipped}")
    if scans.class_names:
        for run, counts in scans.class_counts().items():
            per_class = ", ".join(f"{c} {k}" for c, k in counts.items())
            out.print(f"  labels {run}: {per_class}", markup=False)
    sensor = matching_sensor(scans.layout, scans.range_max)
    preset = sensor.split()[1] if sensor.startswith("--sensor") else None
    which = f"the {preset} preset" if preset else "no preset has this layout"
    # the whole default suite (three floor plans of each style), not one small building: on
    # the labelled real logs it is placelab's best path without a map of the building
    out.print(
        f"  simulate:   placelab simulate {sensor} -o sim/ ({which}; the default suite of "
        "nine buildings, three floor plans of each style: the best-scoring training set "
        "without a map of this building), "
        "then placelab train sim/ -o model.skops",
        markup=False,
    )
    out.print(f"  classes:    {SUITE_CLASS_NOTE}", markup=False)


#: What a model trained on the default suite classifies, and how to choose otherwise.
SUITE_CLASS_NOTE = (
    "a model of the default suite has corridor, doorway, hall and room; for a building "
    "without a hall (or another class), choose: simulate or train --classes "
    "corridor,doorway,room, or --map-class hall=room"
)
#: How to choose the classes of a model (``info`` of a model or of a scan folder).
CHOOSE_NOTE = (
    "choose the classes a model will have with train --classes A,B,... (keep those; simulate "
    "takes it too) or --map-class OLD=NEW (merge, e.g. hall=room)"
)


def _info_model(path: Path) -> None:
    """A model file: what it classifies, what input it expects, how it was trained and scored
    (a fused model also its members' weights and the map it looks poses up in)."""
    fused = FusedModel.load(path) if is_fused_model(path) else None
    clf = PlaceClassifier.load(path) if fused is None else fused.classifier.classifier_
    m = clf.metadata
    totals: dict[str, int] = {}
    for counts in m.class_counts.values():
        for c, n in counts.items():
            totals[c] = totals.get(c, 0) + int(n)
    n_unl = totals.pop("unlabeled", 0)
    out.print(f"[bold]{path}[/bold]")
    out.print(f"  model:      {m.model_name}  params {dict(m.params)}  seed {m.random_state}",
              markup=False)  # fmt: skip
    out.print(f"  classes:    {', '.join(m.class_names)} (it answers only these; "
              f"{CHOOSE_NOTE})", markup=False)  # fmt: skip
    out.print(f"  beams:      {m.layout.describe()}", markup=False)
    out.print(f"  range:      {m.range_min:g} .. {m.range_max:g} m", markup=False)
    out.print(f"  features:   {m.feature_config.describe()}", markup=False)
    size = f"{sum(totals.values())} labelled scans in {len(m.class_counts)} run(s)"
    out.print(f"  trained on: {size}" + (f" (+{n_unl} unlabelled)" if n_unl else ""),
              markup=False)  # fmt: skip
    out.print(f"  counts:     {', '.join(f'{c} {n}' for c, n in totals.items())}", markup=False)
    if m.inputs:
        out.print(f"  inputs:     {', '.join(m.inputs)}", markup=False)
    v = m.validation
    if v is None:
        out.print("  score:      none stored (trained with --no-validate or by an older placelab)")
    else:
        per = ", ".join(f"{c} {s.f_measure:.1f}" for c, s in v.per_class.items())
        out.print(
            f"  score:      out-of-fold F-bar {v.f_bar:.1f} %, accuracy {v.accuracy:.1f} % "
            f"on {v.n} scans ({v.protocol}); F-measure {per}",
            markup=False,
        )
    out.print(f"  placelab:   {m.placelab_version} (format {m.format_version}), {m.created}",
              markup=False)  # fmt: skip
    if fused is not None:
        lm, w = fused.label_map, fused.classifier.weights_.weights
        h, wd = lm.shape
        out.print(
            "  fused:      dbmm-learned + the map lookup (train --map); learned weights "
            + ", ".join(f"{k} {v:.2f}" for k, v in w.items())
            + f"; training regions relabelled at {fused.region_error:g}",
            markup=False,
        )
        out.print(
            f"  map:        {wd} x {h} cells of {lm.resolution:g} m from ({lm.origin[0]:g}, "
            f"{lm.origin[1]:g}) m, classes {', '.join(lm.class_names)}, stored in the file; "
            f"classify looks each scan's pose up in it (within {fused.radius:g} m)",
            markup=False,
        )
        for f in fused.map_files:
            out.print(f"  from:       {f.path} (sha256 {f.sha256[:12]}...)", markup=False)


def _info_folder(folder: Path) -> None:
    """A folder of scan sets: the files train would read, their scans, classes and layouts."""
    paths = expand_inputs([folder])
    out.print(f"[bold]{folder}[/bold]: {len(paths)} scan-set file(s), as train reads them")
    layouts: dict[str, int] = {}
    classes: dict[str, int] = {}
    n = 0
    for p in paths:
        s = read_scanset(p)
        n += len(s)
        layouts[s.layout.describe()] = layouts.get(s.layout.describe(), 0) + 1
        counts: dict[str, int] = {}
        for per_run in s.class_counts().values():
            for c, k in per_run.items():
                counts[c] = counts.get(c, 0) + k
        for c, k in counts.items():
            classes[c] = classes.get(c, 0) + k
        summary = ", ".join(f"{c} {k}" for c, k in counts.items())
        out.print(f"  {p.name}: {len(s)} scans, {len(s.run_names)} run(s); {summary}",
                  markup=False)  # fmt: skip
    out.print(f"  scans:      {n}")
    out.print(f"  classes:    {', '.join(f'{c} {k}' for c, k in classes.items())}", markup=False)
    have = ", ".join(sorted(set(classes) - {"unlabeled"}))
    out.print(f"  a model trained on these has the classes {have}; {CHOOSE_NOTE}", markup=False)
    for lay, k in layouts.items():
        out.print(f"  layout:     {lay} ({k} file(s))", markup=False)
    if len(layouts) > 1:
        out.print("  note:       several beam layouts: train needs one (it will refuse these)")


def _print_topics(path: Path, fmt: str | None) -> None:
    """Every topic of the bag (of a COLD sequence: its bag), with type and message count."""
    from placelab.io import find_cold_parts, list_topics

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
