"""Low-level drawing of runs on a map (matplotlib, Agg backend), shared by ``sim`` and
``evaluation``.

Colours follow Fig. 2 of the seed paper: corridor red, room blue, doorway yellow, hall cyan;
other classes get distinct colours from a fixed palette (stable across figures for the same
class list).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.scan import ScanSet

if TYPE_CHECKING:  # matplotlib is imported lazily: it costs ~0.3 s at start-up
    from matplotlib.axes import Axes

#: Colours of the seed's Fig. 2.
SEED_COLOURS: dict[str, str] = {
    "corridor": "#d62728",
    "room": "#1f4fd6",
    "doorway": "#f2c200",
    "hall": "#17becf",
}
_PALETTE = (
    "#2ca02c",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#7f7f7f",
    "#bcbd22",
    "#ff7f0e",
    "#393b79",
    "#637939",
    "#8c6d31",
    "#843c39",
    "#7b4173",
)
UNLABELED_COLOUR = "#b0b0b0"


def class_colours(class_names: Sequence[str]) -> dict[str, str]:
    """A colour for every class: the seed's colours where they apply, then a fixed palette.

    Parameters
    ----------
    class_names : sequence of str
        The classes.

    Returns
    -------
    dict of str to str
        Class name -> matplotlib colour.
    """
    out: dict[str, str] = {}
    k = 0
    for name in class_names:
        if name in SEED_COLOURS:
            out[name] = SEED_COLOURS[name]
        else:
            out[name] = _PALETTE[k % len(_PALETTE)]
            k += 1
    return out


def use_agg() -> None:
    """Select the non-interactive Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg", force=True)


def scan_endpoints(
    ranges: ArrayLike,
    angles: ArrayLike,
    poses: ArrayLike,
    *,
    range_max: float,
    max_points: int = 200_000,
    seed: int = 0,
) -> NDArray[np.float64]:
    """World coordinates ``(P, 2)`` of valid beam end points, to draw a map from the scans.

    Parameters
    ----------
    ranges : ArrayLike
        ``(M, N)`` ranges (m); readings that are not finite or ``>= range_max`` are
        left out (they hit nothing).
    angles : ArrayLike
        ``(N,)`` beam angles (rad) in the robot frame.
    poses : ArrayLike
        ``(M, 3)`` robot poses ``(x, y, theta)``; scans with a NaN pose are left out.
    range_max : float
        The sensor's maximum range (m).
    max_points : int, default=200000
        Subsample to at most this many points (uniformly, seeded).
    seed : int, default=0
        Seed of the subsample.
    """
    r = np.asarray(ranges, dtype=np.float64)
    a = np.asarray(angles, dtype=np.float64)
    p = np.asarray(poses, dtype=np.float64)
    ok_pose = np.isfinite(p).all(axis=1)
    r, p = r[ok_pose], p[ok_pose]
    glob = p[:, 2:3] + a[None, :]
    x = p[:, 0:1] + r * np.cos(glob)
    y = p[:, 1:2] + r * np.sin(glob)
    valid = np.isfinite(r) & (r > 0) & (r < range_max)
    pts = np.column_stack([x[valid], y[valid]])
    if len(pts) > max_points:
        rng = np.random.default_rng(seed)
        pts = pts[rng.choice(len(pts), size=max_points, replace=False)]
    return pts


@dataclass(frozen=True)
class MapBackground:
    """What a map figure draws behind a run: the building's wall segments ``(K, 4)`` (m) when
    the scans know them (simulated sets), else the scans' own end points ``(P, 2)`` (m).

    Parameters
    ----------
    walls : NDArray[np.float64] or None, default=None
        ``(K, 4)`` wall segments ``x0, y0, x1, y1`` (m).
    endpoints : NDArray[np.float64] or None, default=None
        ``(P, 2)`` beam end points (m), drawn when there are no walls.
    """

    walls: NDArray[np.float64] | None = None
    endpoints: NDArray[np.float64] | None = None


def scan_walls(scans: ScanSet) -> NDArray[np.float64] | None:
    """The wall segments ``(K, 4)`` (x0, y0, x1, y1 in m) a scan set carries (``meta["walls"]``
    of simulated sets), or None.

    Parameters
    ----------
    scans : ScanSet
        The scans (walls from ``scans.info``).
    """
    walls = scans.info.wall_array()
    return walls if len(walls) else None


def map_background(scans: ScanSet, *, max_points: int = 80_000) -> MapBackground:
    """The one place that decides what is drawn as the map of ``scans``: their walls, else the
    end points of their beams (needs poses; None of both without them).

    Parameters
    ----------
    scans : ScanSet
        The scans.
    max_points : int, default=80000
        End points kept at most (subsampled, seeded).
    """
    walls = scan_walls(scans)
    if walls is not None:
        return MapBackground(walls=walls)
    if scans.poses is None:
        return MapBackground()
    pts = scan_endpoints(
        scans.ranges, scans.layout.angles, scans.poses, range_max=scans.range_max,
        max_points=max_points,
    )  # fmt: skip
    return MapBackground(endpoints=pts)


def draw_run(
    ax: Axes,
    poses: ArrayLike,
    labels: ArrayLike,
    class_names: Sequence[str],
    *,
    walls: ArrayLike | None = None,
    endpoints: ArrayLike | None = None,
    title: str | None = None,
    marker_size: float = 6.0,
    legend: bool = True,
) -> None:
    """Draw one run on ``ax``: the map, then every pose as a dot coloured by its class.

    Parameters
    ----------
    ax : matplotlib Axes
        The axes to draw on.
    poses : ArrayLike
        ``(M, 3)`` or ``(M, 2)`` robot positions (m).
    labels : ArrayLike
        ``(M,)`` integer codes into ``class_names`` (-1 = unlabeled, drawn grey).
    class_names : sequence of str
        The classes (their colours from :func:`class_colours`).
    walls : ArrayLike or None, default=None
        Optional ``(K, 4)`` wall segments ``x0, y0, x1, y1`` (m), drawn black.
    endpoints : ArrayLike or None, default=None
        Optional ``(P, 2)`` scan end points (m), drawn as a light grey map when no
        walls are known (see :func:`scan_endpoints`).
    title : str or None, default=None
        Title of the axes.
    marker_size : float, default=6.0
        Size of the pose dots (points^2).
    legend : bool, default=True
        Draw a legend of the classes shown.
    """
    from matplotlib.collections import LineCollection

    p = np.asarray(poses, dtype=np.float64)
    lab = np.asarray(labels, dtype=np.int64)
    colours = class_colours(class_names)
    w = None if walls is None else np.asarray(walls, dtype=np.float64).reshape(-1, 2, 2)
    if w is not None and len(w):
        ax.add_collection(LineCollection(list(w), colors="black", linewidths=0.8, zorder=1))
    e = None if endpoints is None else np.asarray(endpoints, dtype=np.float64).reshape(-1, 2)
    if e is not None and len(e):
        ax.scatter(e[:, 0], e[:, 1], s=0.2, c="#444444", alpha=0.35, linewidths=0, zorder=1)
    handles: list[Any] = []
    for k, name in enumerate(class_names):
        sel = lab == k
        if sel.any():
            handles.append(
                ax.scatter(
                    p[sel, 0],
                    p[sel, 1],
                    s=marker_size,
                    c=colours[name],
                    label=name,
                    linewidths=0,
                    zorder=2,
                )
            )
    sel = lab < 0
    if sel.any():
        handles.append(
            ax.scatter(
                p[sel, 0],
                p[sel, 1],
                s=marker_size,
                c=UNLABELED_COLOUR,
                label="unlabeled",
                linewidths=0,
                zorder=2,
            )
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title)
    if legend and handles:
        ax.legend(loc="best", fontsize=7, markerscale=2.0, framealpha=0.8)
