"""Real RGB-D recordings -> :class:`~placelab.scan.FrameSet`: frame folders and ROS bags.

**Frame folder** (:func:`read_frame_folder`): a folder with a labels CSV (default
``labels.csv``; ``,``, ``;`` or tab separated, ``#`` lines are comments) whose header names at
least the columns

* ``frame`` (or ``image``, ``rgb``, ``grey``, ``color``): the colour or grey image, a path
  relative to the folder (8-bit grey ``L``, ``RGB``/``RGBA`` or palette PNG; colour is turned
  to grey with :func:`~placelab.scan.to_grey`);
* ``sequence`` (or ``run``, ``seq``): the run the frame belongs to (frames keep file order
  within a run);
* ``class`` (or ``label``, ``place``, ``category``): the place class (lower-cased;
  ``unknown``, empty, ... = unlabelled, as :data:`~placelab.io.UNLABELED_NAMES`);

and optionally ``depth`` (the 16-bit depth PNG in millimetres, 0 = no reading; default: the
frame's file name in the folder ``depth/`` beside the frame's folder), ``timestamp`` (or
``time``, ``stamp``; seconds) and ``x``, ``y``, ``theta`` (the robot pose; m, m, rad). Every
image must have the size of the first one. A ``meta.json`` beside the CSV is kept as
``meta["recorded"]``. :func:`write_frame_folder` writes this layout (simulated frames to disk).

**ROS bags** (:func:`read_rgbd_bag`; ROS 1 ``.bag``, ROS 2 folders, ``.db3``, ``.mcap``, through
``rosbags``): ``sensor_msgs/Image`` messages of a colour topic (encodings ``mono8``, ``rgb8``,
``bgr8``, ``rgba8``, ``bgra8``, ``mono16``) and a depth topic (``16UC1`` / ``mono16`` in mm, or
``32FC1`` in metres, converted to mm with NaN / inf / <= 0 as no reading). Without explicit
topics, the Image topics are told apart by the encoding of their first message and there must
be one of each. Each depth image is paired with the colour image nearest in time (header stamp,
else bag time) within ``max_dt`` s; depth images without a partner are left out and listed in
``meta["skipped"]`` (they are not errors). Labels: :func:`~placelab.io.apply_label_csv` works on
frame sets as on scans (frame index or timestamp, label).

**Errors** follow the laser readers: an :class:`~placelab.io.InputError` naming the file and the
CSV line (1-based) or the message index (0-based among the image topics' messages); with
``skip_bad`` the item is left out and recorded in ``meta["skipped"]`` (``{"line"|"index": ...,
"reason": ...}``) with ``meta["n_skipped"]``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from placelab.io._records import SkipLog
from placelab.io.errors import InputError
from placelab.io.labels import UNLABELED_NAMES, _csv_rows
from placelab.io.rosbag import _choose, _decode, _describe, _open, _raw_messages, _stamp, _topics
from placelab.scan import FrameSet, ScanError, SetInfo, to_grey

IMAGE = "sensor_msgs/msg/Image"
COLOUR_ENCODINGS = ("mono8", "rgb8", "bgr8", "rgba8", "bgra8", "mono16")
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
_FRAME_COLS = ("frame", "image", "rgb", "grey", "color", "colour")
_SEQ_COLS = ("sequence", "run", "seq")
_CLASS_COLS = ("class", "label", "place", "category")
_TIME_COLS = ("timestamp", "time", "stamp")


class _Bad(Exception):
    """One frame that cannot be used; the message says why."""


# ----------------------------------------------------------------------------- images
def _load_png(path: Path, depth: bool) -> NDArray[Any]:
    """A grey uint8 (``depth=False``) or uint16 mm (``depth=True``) image from a file."""
    from PIL import Image, UnidentifiedImageError

    if not path.is_file():
        raise _Bad(f"no such {'depth' if depth else 'image'} file {str(path)!r}")
    try:
        with Image.open(path) as im:
            im.load()
            mode = im.mode
            if depth:
                if mode not in ("I;16", "I;16B", "I;16L", "I"):
                    raise _Bad(
                        f"depth image {path.name!r} has mode {mode!r}; expected a 16-bit "
                        "grey PNG of millimetres"
                    )
                a = np.asarray(im)
                if a.min(initial=0) < 0 or a.max(initial=0) > 65535:
                    raise _Bad(f"depth image {path.name!r}: values outside 0..65535 mm")
                return a.astype(np.uint16)
            pic: Image.Image = im
            if mode == "P":
                pic = im.convert("RGBA" if "transparency" in im.info else "RGB")
                mode = pic.mode
            if mode not in ("L", "RGB", "RGBA", "LA", "I;16"):
                raise _Bad(f"image {path.name!r} has mode {mode!r}; expected 8-bit grey or RGB")
            a = np.asarray(pic)
            if mode == "LA":
                a = a[..., 0]
            return to_grey(a)
    except (UnidentifiedImageError, OSError) as exc:
        raise _Bad(f"cannot read {path.name!r} as an image ({exc})") from None


def _column(names: list[str], options: tuple[str, ...]) -> int | None:
    return next((names.index(n) for n in options if n in names), None)


def _pose(row: list[str], cols: list[int | None]) -> tuple[float, float, float]:
    """``(x, y, theta)`` from a CSV row (empty cells: NaN, unknown)."""
    cells = [row[c].strip() for c in cols if c is not None]
    try:
        x, y, th = (float(c) if c else math.nan for c in cells)
    except ValueError:
        raise _Bad(f"pose {cells}; expected numbers x, y (m), theta (rad)") from None
    if any(math.isinf(v) for v in (x, y, th)):
        raise _Bad(f"pose {cells}; expected finite numbers")
    return x, y, th


def _label(cell: str) -> str:
    s = cell.strip().lower()
    return "" if s in UNLABELED_NAMES else s


def read_frame_folder(
    folder: str | Path,
    *,
    labels: str | Path | None = None,
    skip_bad: bool = False,
) -> FrameSet:
    """Read a folder of grey/colour and depth PNGs listed in a labels CSV (module docstring).

    Parameters
    ----------
    folder : str or Path
        The folder.
    labels : str or Path or None
        The CSV (default ``<folder>/labels.csv``; a relative path is taken from the
        folder).
    skip_bad : bool
        Leave out frames whose row or images are bad (listed in ``meta["skipped"]``)
        instead of raising.

    Returns
    -------
    FrameSet
        The frames in CSV order; ``meta`` has ``source``, ``format`` (``"frames"``),
        ``labels_source``, ``skipped``, ``n_skipped``.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError("no such folder (expected a folder of RGB-D frames)", path=folder)
    csv_path = folder / (labels if labels is not None else "labels.csv")
    if not csv_path.is_file():
        raise InputError(
            "no labels CSV; expected a file naming frame, sequence and class per row",
            path=csv_path,
        )
    rows = [
        (k, row)
        for k, row in enumerate(
            _csv_rows(csv_path.read_text(encoding="utf-8", errors="replace")), 1
        )
        if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")
    ]
    if not rows:
        raise InputError("empty labels CSV; expected a header and one row per frame", path=csv_path)
    head_line, head = rows[0]
    names = [c.strip().lower() for c in head]
    cols = {
        "frame": _column(names, _FRAME_COLS),
        "sequence": _column(names, _SEQ_COLS),
        "class": _column(names, _CLASS_COLS),
    }
    missing = [k for k, v in cols.items() if v is None]
    if missing:
        raise InputError(
            f"header {head}: no {' / '.join(missing)} column; expected columns frame, "
            "sequence, class (optional: depth, timestamp)",
            path=csv_path,
            line=head_line,
        )
    depth_col = _column(names, ("depth",))
    time_col = _column(names, _TIME_COLS)
    pose_cols = [_column(names, (c,)) for c in ("x", "y", "theta")]
    has_pose = all(c is not None for c in pose_cols)
    poses: list[tuple[float, float, float]] = []
    log = SkipLog(csv_path, skip_bad=skip_bad, where="line")
    greys: list[np.ndarray] = []
    depths: list[np.ndarray] = []
    runs: list[str] = []
    classes: list[str] = []
    times: list[float] = []
    shape: tuple[int, ...] | None = None
    need = 1 + max(c for c in (*cols.values(), depth_col, time_col, *pose_cols) if c is not None)
    for line, row in rows[1:]:
        try:
            if len(row) < need:
                raise _Bad(f"{len(row)} columns; expected at least {need} (header {head})")
            frame = row[cols["frame"]].strip()  # type: ignore[index]
            run = row[cols["sequence"]].strip()  # type: ignore[index]
            if not frame:
                raise _Bad("empty frame name")
            if not run:
                raise _Bad("empty sequence; every frame needs a sequence (run) id")
            fpath = folder / frame
            dname = row[depth_col].strip() if depth_col is not None else ""
            dpath = folder / dname if dname else fpath.parent.parent / "depth" / fpath.name
            t = math.nan
            if time_col is not None and row[time_col].strip():
                try:
                    t = float(row[time_col])
                except ValueError:
                    raise _Bad(f"timestamp {row[time_col].strip()!r}; expected seconds") from None
                if not math.isfinite(t):
                    raise _Bad(f"timestamp {row[time_col].strip()!r}; expected a finite number")
            pose = _pose(row, pose_cols) if has_pose else (math.nan, math.nan, math.nan)
            g = _load_png(fpath, depth=False)
            d = _load_png(dpath, depth=True)
            if g.shape != d.shape:
                raise _Bad(
                    f"image {frame!r} is {g.shape[1]}x{g.shape[0]} px but its depth image "
                    f"{dpath.name!r} is {d.shape[1]}x{d.shape[0]}"
                )
            if shape is not None and g.shape != shape:
                raise _Bad(
                    f"image {frame!r} is {g.shape[1]}x{g.shape[0]} px; expected the first "
                    f"frame's {shape[1]}x{shape[0]}"
                )
        except _Bad as bad:
            log.bad(line, str(bad))
            continue
        shape = g.shape
        greys.append(g)
        depths.append(d)
        runs.append(run)
        classes.append(_label(row[cols["class"]]))  # type: ignore[index]
        times.append(t)
        poses.append(pose)
    if not greys:
        raise InputError(f"no usable frames ({len(log.items)} skipped)", path=csv_path)
    info = SetInfo(source=str(folder), format="frames", labels_source=str(csv_path))
    meta = {**info.to_meta(), **log.to_meta()}
    extra = folder / "meta.json"
    if extra.is_file():
        try:
            meta["recorded"] = json.loads(extra.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise InputError(f"not valid JSON ({exc})", path=extra) from None
    return _frameset(
        greys, depths, times, runs, classes, meta, csv_path, poses if has_pose else None
    )


def write_frame_folder(frames: FrameSet, folder: str | Path) -> Path:
    """Write frames as a folder :func:`read_frame_folder` reads back (the same frames).

    Layout: ``grey/<k>.png`` (8-bit), ``depth/<k>.png`` (16-bit mm), ``labels.csv`` with
    columns ``frame, depth, sequence, class, timestamp, x, y, theta`` (empty class =
    unlabelled, empty pose = unknown) and ``meta.json`` (the frames' ``meta``). The folder must
    not exist or be empty.

    Parameters
    ----------
    frames : FrameSet
        The frames to write.
    folder : str or Path
        The folder (created; it must not exist or be empty).

    Returns
    -------
    Path
        The folder.
    """
    from PIL import Image

    folder = Path(folder)
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        raise InputError("exists and is not an empty folder; expected a new folder", path=folder)
    (folder / "grey").mkdir(parents=True, exist_ok=True)
    (folder / "depth").mkdir(exist_ok=True)
    width = max(len(str(len(frames) - 1)), 6)
    poses = frames.poses
    lines = ["frame,depth,sequence,class,timestamp,x,y,theta"]
    for k in range(len(frames)):
        name = f"{k:0{width}d}.png"
        Image.fromarray(frames.grey[k]).save(folder / "grey" / name)
        Image.fromarray(frames.depth[k]).save(folder / "depth" / name)
        p = [
            "" if poses is None or not np.isfinite(v) else repr(float(v))
            for v in (poses[k] if poses is not None else (math.nan,) * 3)
        ]
        t = frames.timestamps[k]
        run = str(frames.runs[k])
        if any(c in run for c in ',;\t"\n'):
            raise InputError(f"run id {run!r} contains a separator; expected a plain name")
        lines.append(
            f"grey/{name},depth/{name},{run},{frames.label_names[k]},"
            f"{'' if not np.isfinite(t) else repr(float(t))},{','.join(p)}"
        )
    (folder / "labels.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    (folder / "meta.json").write_text(json.dumps(frames.meta, default=_jsonable), encoding="utf-8")
    return folder


def _jsonable(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    raise TypeError(f"not JSON-serialisable: {type(v).__name__}")


def _frameset(
    greys: list[np.ndarray],
    depths: list[np.ndarray],
    times: list[float],
    runs: list[str],
    classes: list[str] | None,
    meta: dict[str, Any],
    path: Path,
    poses: list[tuple[float, float, float]] | None = None,
) -> FrameSet:
    try:
        return FrameSet(
            np.stack(greys),
            np.stack(depths),
            timestamps=np.asarray(times, dtype=np.float64),
            poses=None if poses is None else np.asarray(poses, dtype=np.float64),
            labels=None if classes is None else np.asarray(classes, dtype=object),
            class_names=None if classes is None else sorted({c for c in classes if c}),
            runs=np.asarray(runs),
            meta=meta,
        )
    except ScanError as exc:
        raise InputError(f"cannot build frames: {exc}", path=path) from None


# ----------------------------------------------------------------------------- bags
def image_from_msg(msg: Any) -> tuple[NDArray[Any], str]:
    """Pixels of a ``sensor_msgs/Image``: ``(grey uint8, "colour")`` or ``(mm uint16, "depth")``.

    Raises ``ValueError`` with the reason for an unknown encoding or a size that does not fit.

    Parameters
    ----------
    msg : Any
        A deserialised ``sensor_msgs/Image``.

    Returns
    -------
    pixels : NDArray
        ``(H, W)`` grey uint8 or depth uint16 (mm).
    kind : str
        ``"colour"`` or ``"depth"``.
    """
    enc = str(msg.encoding)
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.asarray(msg.data, dtype=np.uint8)
    sizes = {
        "mono8": (1, "u1"), "rgb8": (3, "u1"), "bgr8": (3, "u1"), "rgba8": (4, "u1"),
        "bgra8": (4, "u1"), "mono16": (1, "u2"), "16UC1": (1, "u2"), "32FC1": (1, "f4"),
    }  # fmt: skip
    if enc not in sizes:
        raise ValueError(
            f"encoding {enc!r}; expected one of {', '.join((*COLOUR_ENCODINGS, '16UC1', '32FC1'))}"
        )
    ch, kind = sizes[enc]
    item = ch * np.dtype(kind).itemsize
    if h < 1 or w < 1 or step < w * item or data.size < step * h:
        raise ValueError(
            f"{w}x{h} px {enc} image with step {step} needs {step * h} bytes (step >= "
            f"{w * item}), got {data.size}"
        )
    rows = data[: step * h].reshape(h, step)[:, : w * item]
    order: Literal[">", "<"] = ">" if int(msg.is_bigendian) else "<"
    px = np.ascontiguousarray(rows).view(np.dtype(kind).newbyteorder(order)).reshape(h, w, ch)
    if enc == "32FC1":
        m = px[..., 0].astype(np.float64)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(m) & (m > 0)
        mm = np.where(ok, np.rint(np.where(ok, m, 0.0) * 1000.0), 0.0)
        return np.clip(mm, 0, 65535).astype(np.uint16), "depth"
    if enc == "16UC1":
        return px[..., 0].astype(np.uint16), "depth"
    if enc in ("bgr8", "bgra8"):
        px = px[..., [2, 1, 0]]
    if enc == "mono16":
        return to_grey(px[..., 0].astype(np.uint16)), "colour"
    return to_grey(px if ch > 1 else px[..., 0]), "colour"


def _image_topics(reader: Any, topics: list[tuple[str, str, int]], path: Path) -> dict[str, str]:
    """Image topic -> ``"colour"`` / ``"depth"`` by the encoding of its first message."""
    out: dict[str, str] = {}
    for t, mt, _ in topics:
        if mt != IMAGE:
            continue
        for index, conn, _t, raw in _raw_messages(reader, {t}, path):
            try:
                enc = str(_decode(reader, conn, raw, index, path).encoding)
            except InputError:
                continue  # an undecodable first message: try the next one
            out[t] = "depth" if enc in ("16UC1", "32FC1") else "colour"
            break
    return out


def read_rgbd_bag(
    path: str | Path,
    *,
    colour_topic: str | None = None,
    depth_topic: str | None = None,
    max_dt: float = 0.05,
    skip_bad: bool = False,
    run: str | None = None,
    format: str | None = None,
) -> FrameSet:
    """Read paired colour and depth ``sensor_msgs/Image`` messages of a bag (module docstring).

    Parameters
    ----------
    path : str or Path
        ``.bag``, ROS 2 bag folder, ``.db3`` or ``.mcap``.
    colour_topic, depth_topic
        The Image topics (default: told apart by encoding).
    max_dt : float
        Largest time difference (s) between a depth image and its colour image.
    skip_bad : bool
        Leave out bad messages (listed in ``meta["skipped"]``) instead of raising.
    run : str or None
        Run id (default: the bag's name without suffix).
    format : str or None
        ``"ros1"`` / ``"ros2"`` (default: by suffix).

    Returns
    -------
    FrameSet
        One frame per paired depth image, in time order, unlabelled; timestamps are the depth
        images'. ``meta``: ``source``, ``format``, ``colour_topic``, ``depth_topic``,
        ``topics``, ``skipped``, ``n_skipped``.
    """
    path = Path(path)
    if not (math.isfinite(max_dt) and max_dt >= 0):
        raise InputError(f"max_dt must be >= 0 s, got {max_dt!r}", path=path)
    log = SkipLog(path, skip_bad=skip_bad, where="index")
    with _open(path, format) as reader:
        topics = _topics(reader)
        kinds = None
        if colour_topic is None or depth_topic is None:
            kinds = _image_topics(reader, topics, path)
        picked = {}
        for what, wanted in (("colour", colour_topic), ("depth", depth_topic)):
            if wanted is not None:
                picked[what] = _choose(topics, IMAGE, wanted, f"{what}-topic", path)
                continue
            assert kinds is not None
            cands = [t for t, k in kinds.items() if k == what]
            if len(cands) != 1:
                raise InputError(
                    f"{'no' if not cands else 'several'} {what} {IMAGE} topics "
                    f"{cands if cands else ''}; choose one with --{what}-topic; its topics: "
                    f"{_describe(topics)}",
                    path=path,
                )
            picked[what] = cands[0]
        c_topic, d_topic = str(picked["colour"]), str(picked["depth"])
        if c_topic == d_topic:
            raise InputError(f"colour and depth topic are both {c_topic!r}", path=path)
        images: dict[str, list[tuple[float, int, np.ndarray]]] = {"colour": [], "depth": []}
        for index, conn, t_ns, raw in _raw_messages(reader, {c_topic, d_topic}, path):
            want = "colour" if conn.topic == c_topic else "depth"
            try:
                msg = _decode(reader, conn, raw, index, path)
                px, kind = image_from_msg(msg)
            except InputError as bad:
                log.bad(index, bad.reason)
                continue
            except ValueError as exc:
                log.bad(index, f"{conn.topic}: {exc}")
                continue
            if kind != want:
                log.bad(
                    index, f"{conn.topic}: a {kind} encoding {msg.encoding!r} on the {want} topic"
                )
                continue
            images[want].append((_stamp(msg.header, t_ns), index, px))
    greys, depths, times = _pair(images, max_dt, log)
    if not greys:
        raise InputError(
            f"no colour/depth pairs within {max_dt} s on {c_topic!r} and {d_topic!r} "
            f"({len(images['colour'])} colour, {len(images['depth'])} depth images, "
            f"{len(log.items)} skipped)",
            path=path,
        )
    meta = {
        **SetInfo(source=str(path), format="rgbd-bag").to_meta(),
        "colour_topic": c_topic,
        "depth_topic": d_topic,
        "topics": [list(t) for t in topics],
        **log.to_meta(),
    }
    runs = [run or path.stem or "run-0"] * len(greys)
    return _frameset(greys, depths, times, runs, None, meta, path)


def _pair(
    images: dict[str, list[tuple[float, int, np.ndarray]]], max_dt: float, log: SkipLog
) -> tuple[list[np.ndarray], list[np.ndarray], list[float]]:
    """Each depth image with the nearest colour image in time (within ``max_dt``)."""
    colour = sorted(images["colour"], key=lambda e: e[0])
    ct = np.array([e[0] for e in colour])
    greys, depths, times = [], [], []
    shape: tuple[int, ...] | None = None
    for t, index, d in sorted(images["depth"], key=lambda e: e[0]):
        if ct.size == 0:
            log.note(index, "depth image without a colour image")
            continue
        k = int(np.argmin(np.abs(ct - t)))
        if abs(ct[k] - t) > max_dt:
            log.note(index, f"no colour image within {max_dt} s (nearest {abs(ct[k] - t):.3g} s)")
            continue
        g = colour[k][2]
        if g.shape != d.shape:
            log.bad(index, f"depth {d.shape[1]}x{d.shape[0]} px, colour {g.shape[1]}x{g.shape[0]}")
            continue
        if shape is not None and d.shape != shape:
            log.bad(index, f"{d.shape[1]}x{d.shape[0]} px; expected {shape[1]}x{shape[0]}")
            continue
        shape = d.shape
        greys.append(g)
        depths.append(d)
        times.append(t)
    return greys, depths, times
