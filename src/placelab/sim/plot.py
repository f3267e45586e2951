"""A building's map with its runs coloured by class (seed Fig. 2), as a PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from placelab.scan import ScanSet
from placelab.sim.errors import SimError
from placelab.viz import draw_run, use_agg


def plot_building(
    scans: ScanSet, path: str | Path, *, runs: list[str] | None = None, dpi: int = 130
) -> Path:
    """Draw the walls of ``scans.meta["walls"]`` and every run's poses coloured by class.

    One panel per run (default: all runs), stacked for wide buildings, side by side for tall
    ones. Returns the PNG path.

    Parameters
    ----------
    scans : ScanSet
        Simulated scans (their walls from ``scans.info``).
    path : str or Path
        The PNG to write.
    runs : list of str or None, default=None
        The runs to draw (None: all).
    dpi : int, default=130
        Resolution of the PNG.

    Returns
    -------
    Path
        The PNG's path.
    """
    if scans.poses is None:
        raise SimError("plot: the scans have no poses to draw")
    use_agg()
    import matplotlib.pyplot as plt

    names = runs or list(scans.run_names)
    walls = scans.info.wall_array()
    p = scans.poses
    span = np.ptp(walls[:, [0, 2]]) if len(walls) else np.ptp(p[:, 0])
    height = np.ptp(walls[:, [1, 3]]) if len(walls) else np.ptp(p[:, 1])
    wide = span >= height
    n = len(names)
    aspect = height / max(span, 1e-6)
    if wide:
        fig, axes = plt.subplots(n, 1, figsize=(11, min(max(11 * aspect * n + 0.8 * n, 3), 16)))
    else:
        fig, axes = plt.subplots(1, n, figsize=(min(max(7 / aspect * n, 4), 18), 7))
    axes = np.atleast_1d(axes)
    for ax, run in zip(axes, names, strict=True):
        sub = scans.by_run(run)
        assert sub.poses is not None
        draw_run(
            ax,
            sub.poses,
            sub.labels,
            sub.class_names,
            walls=walls,
            title=f"{run}  ({len(sub)} scans)",
            marker_size=4.0,
        )
    fig.suptitle(f"{scans.info.building or ''} ({scans.meta.get('style', '')})", fontsize=10)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
