"""Columnar container for many RGB-D frames of one image size: the camera sibling of ScanSet.

A :class:`FrameSet` holds ``M`` frames of ``H x W`` pixels as two arrays: the grey image
``(M, H, W)`` uint8 (colour images are converted with :func:`to_grey`) and the depth image
``(M, H, W)`` uint16 in millimetres, where 0 marks a pixel without a depth reading (the Kinect
and ROS ``16UC1`` convention). The per-frame columns are those of
:class:`~placelab.scan.ScanSet`: timestamp (s), robot pose ``(x, y, theta)`` when known, label
code into :attr:`FrameSet.class_names` (:data:`~placelab.scan.UNLABELED` = -1 for none) and the
run id. Selection (``select``, ``by_run``, ``by_label``, ``iter_runs``) and ``concat`` behave as
they do for scans.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.scan.errors import ScanError
from placelab.scan.records import RecordColumns

#: ITU-R BT.601 luma weights (R, G, B), the ones PIL's ``convert("L")`` uses.
LUMA_WEIGHTS = (0.299, 0.587, 0.114)


def to_grey(image: ArrayLike) -> NDArray[np.uint8]:
    """An 8-bit grey image from grey ``(..., H, W)`` or colour ``(..., H, W, 3|4)`` pixels.

    Colour is weighted with :data:`LUMA_WEIGHTS` (an alpha channel is dropped) and rounded;
    16-bit input is scaled by 1/257 to 8 bits first; float input must lie in [0, 1].

    Parameters
    ----------
    image : array_like
        Grey ``(..., H, W)`` or colour ``(..., H, W, 3|4)`` pixels (uint8, uint16 or float
        in [0, 1]).
    """
    a = np.asarray(image)
    if a.dtype == np.uint16:
        a = a.astype(np.float64) / 257.0
    elif np.issubdtype(a.dtype, np.floating):
        if a.size and (np.nanmin(a) < 0.0 or np.nanmax(a) > 1.0):
            raise ScanError("to_grey: float images must lie in [0, 1]")
        a = np.nan_to_num(a) * 255.0
    elif a.dtype != np.uint8 and a.dtype != np.bool_:
        raise ScanError(f"to_grey: expected uint8, uint16 or float pixels, got {a.dtype}")
    if a.ndim >= 3 and a.shape[-1] in (3, 4):
        a = np.tensordot(a[..., :3].astype(np.float64), np.asarray(LUMA_WEIGHTS), axes=1)
    if a.dtype == np.uint8:
        return a
    return np.clip(np.rint(a), 0, 255).astype(np.uint8)


class FrameSet(RecordColumns):
    """Many RGB-D frames of one image size, with per-frame metadata.

    Parameters
    ----------
    grey : ArrayLike
        ``(M, H, W)`` uint8 grey images.
    depth : ArrayLike
        ``(M, H, W)`` depth in millimetres (uint16, or any integer / float array of
        whole millimetres in 0..65535); 0 = no reading.
    timestamps : ArrayLike or None
        ``(M,)`` seconds; NaN where unknown. Default: all NaN.
    poses : ArrayLike or None
        ``(M, 3)`` robot poses ``(x, y, theta)`` (m, m, rad), NaN rows where unknown;
        ``None`` when none is known.
    labels : ArrayLike or None
        ``(M,)`` class per frame, as strings (``""``/``None`` = unlabelled) or as integer
        codes into ``class_names`` (:data:`~placelab.scan.UNLABELED` = unlabelled).
    class_names : Sequence[str] or None
        The known classes in a fixed order (inferred, sorted, from string labels
        when omitted).
    runs : ArrayLike or None
        ``(M,)`` run id per frame (strings). Default: every frame in run ``"run-0"``.
    meta : Mapping[str, Any] or None
        JSON-serialisable free-form metadata (source, camera, generator, skipped ...).
    allow_empty : bool
        Accept ``M = 0`` (for slicing; user input must not be empty).
    """

    __slots__ = ("_depth", "_grey")
    NOUN = "frame"

    def __init__(
        self,
        grey: ArrayLike,
        depth: ArrayLike,
        *,
        timestamps: ArrayLike | None = None,
        poses: ArrayLike | None = None,
        labels: ArrayLike | None = None,
        class_names: Sequence[str] | None = None,
        runs: ArrayLike | None = None,
        meta: Mapping[str, Any] | None = None,
        allow_empty: bool = False,
    ) -> None:
        g = np.asarray(grey)
        if g.ndim != 3:
            raise ScanError(f"grey: expected a 3-D array (frames x H x W), got shape {g.shape}")
        if g.dtype != np.uint8:
            raise ScanError(f"grey: expected uint8 pixels, got {g.dtype} (see to_grey)")
        d = _as_depth(depth)
        if d.shape != g.shape:
            raise ScanError(f"depth: shape {d.shape} differs from the grey images' {g.shape}")
        m = g.shape[0]
        if m == 0 and not allow_empty:
            raise ScanError("grey: empty input (0 frames); expected at least one frame")
        if m and (g.shape[1] < 3 or g.shape[2] < 3):
            raise ScanError(f"grey: images of {g.shape[1]}x{g.shape[2]} pixels; expected >= 3x3")
        self._set_columns(m, timestamps=timestamps, poses=poses, labels=labels,
                          class_names=class_names, runs=runs, meta=meta)  # fmt: skip
        self._grey = g
        self._depth = d

    # ----------------------------------------------------------------- columns
    @property
    def grey(self) -> NDArray[np.uint8]:
        """``(M, H, W)`` grey images (read-only view)."""
        return self._ro(self._grey)

    @property
    def depth(self) -> NDArray[np.uint16]:
        """``(M, H, W)`` depth in millimetres, 0 = no reading (read-only view)."""
        return self._ro(self._depth)

    @property
    def image_shape(self) -> tuple[int, int]:
        """``(H, W)`` pixels."""
        return int(self._grey.shape[1]), int(self._grey.shape[2])

    @property
    def record_index(self) -> NDArray[np.int64]:
        """(M,) the index a label file's ``scan_index`` refers to (as ``ScanSet.record_index``):
        the frame's position. Frame folders and bags label frames by name or time stamp, so a
        FrameSet keeps no record numbers of its own and counts the frames it has."""
        return np.arange(len(self), dtype=np.int64)

    @property
    def n_records(self) -> int:
        """Records of the input (= frames)."""
        return len(self)

    def __repr__(self) -> str:
        h, w = self.image_shape
        return (
            f"FrameSet({len(self)} frames, {w}x{h} px, runs={list(self.run_names)}, "
            f"classes={list(self._class_names)})"
        )

    def with_labels(self, labels: ArrayLike, class_names: Sequence[str] | None = None) -> FrameSet:
        """A copy with new labels (strings or codes, as in the constructor)."""
        return FrameSet(
            self._grey,
            self._depth,
            timestamps=self._timestamps,
            poses=self._poses,
            labels=labels,
            class_names=class_names,
            runs=self._runs,
            meta=self.meta,
            allow_empty=True,
        )

    @classmethod
    def concat(cls, sets: Iterable[FrameSet]) -> FrameSet:
        """Concatenate frame sets of one image size.

        Class names are the union in order of first appearance (labels re-coded); run ids are
        kept as they are; ``meta`` is the first set's plus ``"parts"`` (every set's meta).
        """
        sets = list(sets)
        if not sets:
            raise ScanError("concat: no frame sets given")
        first = sets[0]
        for k, s in enumerate(sets[1:], start=1):
            if s.image_shape != first.image_shape:
                raise ScanError(
                    f"concat: frame set {k} has {s.image_shape[1]}x{s.image_shape[0]} px "
                    f"images, expected {first.image_shape[1]}x{first.image_shape[0]}"
                )
        return cls(
            np.concatenate([s._grey for s in sets]),
            np.concatenate([s._depth for s in sets]),
            **cls._concat_columns(sets),
            allow_empty=True,
        )

    def _replace(self, idx: np.ndarray) -> FrameSet:
        out = FrameSet.__new__(FrameSet)
        out._grey = self._grey[idx]
        out._depth = self._depth[idx]
        self._copy_columns(out, idx)
        return out


def _as_depth(depth: ArrayLike) -> NDArray[np.uint16]:
    """Depth as uint16 millimetres; other integer or float input must hold whole mm in range."""
    d = np.asarray(depth)
    if d.dtype == np.uint16:
        return d
    if not (np.issubdtype(d.dtype, np.integer) or np.issubdtype(d.dtype, np.floating)):
        raise ScanError(f"depth: expected millimetres as uint16, got {d.dtype}")
    if d.size:
        if np.issubdtype(d.dtype, np.floating) and not np.isfinite(d).all():
            raise ScanError("depth: NaN or inf; expected millimetres with 0 for no reading")
        lo, hi = float(d.min()), float(d.max())
        if lo < 0 or hi > 65535:
            raise ScanError(
                f"depth: values {lo:g}..{hi:g}; expected millimetres in 0..65535 (0 = no reading)"
            )
        if np.issubdtype(d.dtype, np.floating) and not np.array_equal(d, np.rint(d)):
            raise ScanError("depth: fractional millimetres; round (or convert metres) first")
    return d.astype(np.uint16)
