"""The per-record columns core under :class:`~placelab.scan.ScanSet` and
:class:`~placelab.scan.FrameSet`.

A record is one laser scan or one RGB-D frame. Every record carries the same columns: its
timestamp (s), the robot pose ``(x, y, theta)`` (m, m, rad) when known, a label code into
``class_names`` (:data:`UNLABELED` = -1 for none) and the id of its run. :class:`RecordColumns`
checks and holds those columns and does what only needs them: selection (``select``,
``by_run``, ``by_label``, ``iter_runs``), class codes and counts, and the joined columns of a
concatenation. A subclass adds its own data (ranges, images) and builds its copies.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, ClassVar, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.scan.errors import ScanError
from placelab.scan.info import SetInfo

#: Label code of a record whose class is not known.
UNLABELED = -1


class RecordColumns:
    """Per-record columns (timestamps, poses, labels, runs) and what is done with them alone.

    Not used on its own: :class:`~placelab.scan.ScanSet` and :class:`~placelab.scan.FrameSet`
    set the columns with :meth:`_set_columns` and implement :meth:`_replace` (the records at
    some indices, with their own data).
    """

    __slots__ = ("_class_names", "_labels", "_poses", "_runs", "_timestamps", "meta")

    #: What one record is called in messages ("scan", "frame").
    NOUN: ClassVar[str] = "record"

    _class_names: tuple[str, ...]
    _labels: NDArray[np.int64]
    _poses: NDArray[np.float64] | None
    _runs: NDArray[np.str_]
    _timestamps: NDArray[np.float64]
    meta: dict[str, Any]

    def _set_columns(
        self,
        m: int,
        *,
        timestamps: ArrayLike | None,
        poses: ArrayLike | None,
        labels: ArrayLike | None,
        class_names: Sequence[str] | None,
        runs: ArrayLike | None,
        meta: Mapping[str, Any] | None,
    ) -> None:
        """Check and set the columns of ``m`` records (arguments as the subclasses' constructors).

        Raises
        ------
        ScanError
            A column of the wrong shape, an infinite timestamp or pose, an unknown label, an
            empty run id.
        """
        ts = (
            np.full(m, np.nan)
            if timestamps is None
            else _as_1d("timestamps", timestamps, m, np.float64)
        )
        if np.isinf(ts).any():
            raise ScanError("timestamps: infinite value; expected finite seconds or NaN (unknown)")
        p: np.ndarray | None = None
        if poses is not None:
            p = np.asarray(poses, dtype=np.float64)
            if p.shape != (m, 3):
                raise ScanError(f"poses: expected shape ({m}, 3) (x, y, theta), got {p.shape}")
            if np.isinf(p).any():
                raise ScanError("poses: infinite value; expected finite values or NaN (unknown)")
        codes, names = _encode_labels(labels, class_names, m)
        if runs is None:
            run_arr = np.full(m, "run-0")  # (dtype=np.str_ would keep only its first letter)
        else:
            run_arr = _as_1d("runs", np.asarray(runs).astype(np.str_), m, np.str_)
            if m and (np.char.str_len(run_arr) == 0).any():
                raise ScanError(
                    f"runs: empty run id; every {self.NOUN} needs a non-empty run id"
                )
        self._timestamps = ts
        self._poses = p
        self._labels = codes
        self._class_names = names
        self._runs = run_arr
        self.meta = dict(meta or {})

    def _replace(self, idx: np.ndarray) -> Self:
        """The records at ``idx`` (integer positions), sharing nothing writable."""
        raise NotImplementedError

    def _copy_columns(self, out: RecordColumns, idx: np.ndarray) -> None:
        """Set ``out``'s columns to the records at ``idx`` (for :meth:`_replace`)."""
        out._timestamps = self._timestamps[idx]
        out._poses = None if self._poses is None else self._poses[idx]
        out._labels = self._labels[idx]
        out._class_names = self._class_names
        out._runs = self._runs[idx]
        out.meta = dict(self.meta)

    # ----------------------------------------------------------------- columns
    @staticmethod
    def _ro(a: np.ndarray) -> np.ndarray:
        v = a.view()
        v.flags.writeable = False
        return v

    @property
    def timestamps(self) -> NDArray[np.float64]:
        """``(M,)`` timestamps in seconds (NaN where unknown), read-only."""
        return self._ro(self._timestamps)

    @property
    def poses(self) -> NDArray[np.float64] | None:
        """``(M, 3)`` poses ``(x, y, theta)`` (m, m, rad), or ``None`` when none is known."""
        return None if self._poses is None else self._ro(self._poses)

    @property
    def labels(self) -> NDArray[np.int64]:
        """``(M,)`` integer label codes into :attr:`class_names`; :data:`UNLABELED` = unknown."""
        return self._ro(self._labels)

    @property
    def class_names(self) -> tuple[str, ...]:
        """The known classes, in the order of their codes."""
        return self._class_names

    @property
    def runs(self) -> NDArray[np.str_]:
        """``(M,)`` run id of every record, read-only."""
        return self._ro(self._runs)

    @property
    def info(self) -> SetInfo:
        """The entries of :attr:`meta` other layers read and write (provenance, building,
        sensor, walls, skipped records), typed and checked: :class:`~placelab.scan.SetInfo`.

        Set it (``s.info = dataclasses.replace(s.info, building="fr52")``) to rewrite the
        entries of the fields that changed; the rest of :attr:`meta` is kept.
        """
        return SetInfo.from_meta(self.meta)

    @info.setter
    def info(self, value: SetInfo) -> None:
        value.write_into(self.meta)

    @property
    def is_labeled(self) -> bool:
        """True when every record has a label."""
        return bool(len(self) and (self._labels != UNLABELED).all())

    @property
    def label_names(self) -> NDArray[np.str_]:
        """``(M,)`` class name of every record (``""`` for unlabeled records)."""
        lut = np.array([*self._class_names, ""], dtype=np.str_)
        return lut[self._labels]  # UNLABELED = -1 indexes the trailing ""

    @property
    def run_names(self) -> tuple[str, ...]:
        """Run ids in order of first appearance."""
        _, first = np.unique(self._runs, return_index=True)
        return tuple(str(self._runs[i]) for i in np.sort(first))

    def __len__(self) -> int:
        return int(self._runs.shape[0])

    # ----------------------------------------------------------------- slicing
    def select(self, index: ArrayLike) -> Self:
        """Records picked by an integer index array or a boolean mask of length M (keeps
        order).

        Parameters
        ----------
        index : array_like
            ``(K,)`` integer positions (negative ones count from the end) or an ``(M,)``
            boolean mask.

        Returns
        -------
        Same type as ``self``
            The ``K`` records.
        """
        idx = np.asarray(index)
        if idx.dtype == bool:
            if idx.shape != (len(self),):
                raise ScanError(
                    f"select: boolean mask of shape {idx.shape}, expected ({len(self)},)"
                )
            idx = np.flatnonzero(idx)
        elif idx.size and not np.issubdtype(idx.dtype, np.integer):
            raise ScanError(f"select: expected integer indices or a boolean mask, got {idx.dtype}")
        idx = idx.astype(np.intp).ravel()
        if idx.size and (idx.min() < -len(self) or idx.max() >= len(self)):
            raise ScanError(f"select: index out of range for {len(self)} {self.NOUN}s")
        return self._replace(idx)

    def by_run(self, run: str) -> Self:
        """The records of one run, in stored order."""
        if run not in self.run_names:
            raise ScanError(f"by_run: unknown run {run!r}; runs are {list(self.run_names)}")
        return self._replace(np.flatnonzero(self._runs == run))

    def by_label(self, name: str) -> Self:
        """The records labelled ``name`` (possibly none)."""
        return self._replace(np.flatnonzero(self._labels == self.class_code(name)))

    def iter_runs(self) -> Iterator[tuple[str, Self]]:
        """``(run id, records of that run)`` for every run, in order of first appearance."""
        for run in self.run_names:
            yield run, self._replace(np.flatnonzero(self._runs == run))

    def class_code(self, name: str) -> int:
        """Integer code of a class name (error for an unknown class)."""
        try:
            return self._class_names.index(name)
        except ValueError:
            raise ScanError(
                f"unknown class {name!r}; known classes are {list(self._class_names)}"
            ) from None

    def class_counts(self) -> dict[str, dict[str, int]]:
        """Records per run and class: ``{run: {class: count}}`` (with ``"unlabeled"``)."""
        out: dict[str, dict[str, int]] = {}
        for run in self.run_names:
            codes = self._labels[self._runs == run]
            counts = {c: int((codes == k).sum()) for k, c in enumerate(self._class_names)}
            n_unl = int((codes == UNLABELED).sum())
            if n_unl:
                counts["unlabeled"] = n_unl
            out[run] = counts
        return out

    @staticmethod
    def _concat_columns(sets: Sequence[RecordColumns]) -> dict[str, Any]:
        """The columns of ``sets`` joined, as constructor keywords: class names are the union
        in order of first appearance (labels re-coded), run ids are kept, poses are NaN for
        the sets without, ``meta`` is the first set's plus ``"parts"`` (every set's meta)."""
        names: list[str] = []
        for s in sets:
            names.extend(c for c in s._class_names if c not in names)
        labels = []
        for s in sets:
            lut = np.array([names.index(c) for c in s._class_names] + [UNLABELED], dtype=np.int64)
            labels.append(lut[s._labels])
        poses = (
            np.concatenate(
                [s._poses if s._poses is not None else np.full((len(s), 3), np.nan) for s in sets]
            )
            if any(s._poses is not None for s in sets)
            else None
        )
        meta = dict(sets[0].meta)
        if len(sets) > 1:
            meta["parts"] = [s.meta for s in sets]
        return {
            "timestamps": np.concatenate([s._timestamps for s in sets]),
            "poses": poses,
            "labels": np.concatenate(labels),
            "class_names": names,
            "runs": np.concatenate([s._runs for s in sets]),
            "meta": meta,
        }


def _as_1d(name: str, values: ArrayLike, m: int, dtype: Any) -> np.ndarray:
    arr = np.asarray(values, dtype=dtype)
    if arr.ndim != 1 or arr.shape[0] != m:
        raise ScanError(f"{name}: expected shape ({m},) (one value per scan), got {arr.shape}")
    return arr


def _encode_labels(
    labels: ArrayLike | None, class_names: Sequence[str] | None, m: int
) -> tuple[np.ndarray, tuple[str, ...]]:
    """Turn string labels or integer codes into ``(codes, class_names)``."""
    names: tuple[str, ...] | None = None
    if class_names is not None:
        names = tuple(str(c) for c in class_names)
        if len(set(names)) != len(names):
            raise ScanError(f"class_names: duplicate names in {list(names)}")
        if any(not c for c in names):
            raise ScanError("class_names: empty class name; expected non-empty strings")
    if labels is None:
        return np.full(m, UNLABELED, dtype=np.int64), names or ()
    arr = np.asarray(labels)
    if arr.ndim != 1 or arr.shape[0] != m:
        raise ScanError(f"labels: expected shape ({m},) (one label per scan), got {arr.shape}")
    if m and np.issubdtype(arr.dtype, np.integer):
        if names is None:
            raise ScanError("labels: integer label codes need class_names")
        codes = arr.astype(np.int64)
        bad = (codes < UNLABELED) | (codes >= len(names))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ScanError(
                f"labels: code {codes[i]} at scan {i} is not a known class; expected -1 "
                f"(unlabeled) or 0..{len(names) - 1} for {list(names)}"
            )
        return codes, names
    strs = ["" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v) for v in arr]
    if names is None:
        names = tuple(sorted({s for s in strs if s}))
    lut = {c: k for k, c in enumerate(names)}
    codes = np.empty(m, dtype=np.int64)
    for i, s in enumerate(strs):
        if not s:
            codes[i] = UNLABELED
        elif s in lut:
            codes[i] = lut[s]
        else:
            raise ScanError(
                f"labels: {s!r} at scan {i} is not a known class; expected one of {list(names)}"
            )
    return codes, names
