"""The one cell convention of every grid placelab reads, simulates or writes."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def world_to_cells(
    xy: ArrayLike, origin: tuple[float, ...], res: float, shape: tuple[int, int]
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    """Cells ``(rows, cols, inside)`` of world points ``xy (M, 2)`` (m) in a grid of ``shape``
    ``(H, W)`` with row 0 at ``origin[1]`` and ``res``-metre cells; rows/cols are 0 where the
    point is outside the grid (``inside`` False). Used by the map readers (io), the map
    simulator (sim) and the semantic maps (mapping).

    Parameters
    ----------
    xy : array_like
        ``(M, 2)`` world points (m).
    origin : tuple of float
        World ``(x, y, ...)`` of the lower-left corner of cell (0, 0) (m).
    res : float
        Cell side (m).
    shape : tuple of int
        The grid's ``(H, W)``.

    Returns
    -------
    rows, cols : NDArray[np.int64]
        ``(M,)`` cells (0 where a point is outside).
    inside : NDArray[np.bool_]
        ``(M,)`` True where a point is inside the grid.
    """
    p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    col = np.floor((p[:, 0] - origin[0]) / res)
    row = np.floor((p[:, 1] - origin[1]) / res)
    h, w = shape
    inside = np.isfinite(col) & np.isfinite(row) & (row >= 0) & (row < h) & (col >= 0) & (col < w)
    row = np.where(inside, row, 0).astype(np.int64)
    col = np.where(inside, col, 0).astype(np.int64)
    return row, col, inside
