"""Figures of a report (matplotlib, Agg): run maps, confusion matrices, per-class bars,
reliability diagrams. Every function writes one PNG and returns its path.

Conventions every figure keeps (so that a reader can read it):

- a class absent from a panel's test data gets no slot (no empty bar group, no all-zero row
  and column of a confusion matrix);
- legends sit outside the axes (below the panels), one per figure, never over the data;
- the title says what a figure pools (splits, repetitions, test sequences).

Every PNG records what was drawn (per panel: title, tick labels, legend entries, bars; per
legend: entries, font size, panels it overlaps) as JSON in a PNG text chunk
(:data:`FIGURE_RECORD_KEY`); :func:`read_figure_record` reads it back. Tests check the
figures through it, not through pixels.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.evaluation.metrics import Calibration
from placelab.viz import draw_run, use_agg


def get_pyplot() -> Any:
    use_agg()
    import matplotlib.pyplot as plt

    return plt


def wrap_title(text: str, width_in: float, fontsize: float = 10.0) -> str:
    """``text`` broken into lines that fit ``width_in`` inches at ``fontsize`` points (a
    character is ~0.55 em wide), so long titles that say what is pooled stay readable."""
    import textwrap

    chars = max(20, int(72.0 * width_in / (0.55 * fontsize)))
    return "\n".join(textwrap.wrap(text, chars)) or text


def set_suptitle(fig: Any, title: str, fontsize: float = 10.0) -> None:
    if title:
        fig.suptitle(wrap_title(title, fig.get_figwidth(), fontsize), fontsize=fontsize)


def fit_layout(fig: Any) -> None:
    """tight_layout (it keeps room for the suptitle's lines itself)."""
    fig.tight_layout()


#: PNG text key of the JSON record of what a figure drew (:func:`describe_figure`).
FIGURE_RECORD_KEY = "placelab-figure"

#: Smallest legend font size (points) a figure uses.
LEGEND_FONTSIZE = 8


def _texts(labels: Sequence[Any]) -> list[str]:
    return [t.get_text() for t in labels if t.get_text()]


def describe_figure(fig: Any) -> dict[str, Any]:
    """What ``fig`` shows, read back from its artists after drawing: the suptitle; per visible
    panel its title, x/y tick labels, legend entries and number of bars (height != 0); per
    legend (a panel's or the figure's) its entries, font size and the panels whose plotting
    area it overlaps (by index into ``panels``; empty = outside every axes)."""
    from matplotlib.patches import Rectangle

    fig.draw_without_rendering()  # lays out every artist (legends, ticks) without pixels
    renderer = fig.canvas.get_renderer()
    axes = [ax for ax in fig.axes if ax.axison]
    panels = []
    for ax in axes:
        bars = [
            p for p in ax.patches
            if isinstance(p, Rectangle) and np.isfinite(p.get_height()) and p.get_height() != 0
        ]  # fmt: skip
        leg = ax.get_legend()
        panels.append({
            "title": " ".join(ax.get_title().split()),
            "xticks": _texts(ax.get_xticklabels()),
            "yticks": _texts(ax.get_yticklabels()),
            "legend": [] if leg is None else _texts(leg.get_texts()),
            "n_bars": len(bars),
            "xlim": [float(v) for v in ax.get_xlim()],
            "ylim": [float(v) for v in ax.get_ylim()],
            "box": [float(v) for v in ax.get_window_extent(renderer).size],
        })  # fmt: skip
    legends = [ax.get_legend() for ax in axes if ax.get_legend() is not None] + list(fig.legends)
    records = []
    for leg in legends:
        box = leg.get_window_extent(renderer)
        over = []
        for k, ax in enumerate(axes):
            a = ax.get_window_extent(renderer)
            w = min(box.x1, a.x1) - max(box.x0, a.x0)
            h = min(box.y1, a.y1) - max(box.y0, a.y0)
            if w > 1 and h > 1:  # more than a pixel's touch
                over.append(k)
        sizes = [t.get_fontsize() for t in leg.get_texts()]
        records.append({
            "entries": _texts(leg.get_texts()),
            "fontsize": float(min(sizes)) if sizes else 0.0,
            "overlaps_panels": over,
        })  # fmt: skip
    return {"suptitle": " ".join(fig.get_suptitle().split()), "panels": panels,
            "legends": records, "size": [float(v) for v in fig.get_size_inches()],
            "dpi": float(fig.dpi)}  # fmt: skip


def read_figure_record(path: str | Path) -> dict[str, Any]:
    """The :func:`describe_figure` record a figure of this module stored in its PNG."""
    from PIL import Image

    with Image.open(path) as im:
        text = getattr(im, "text", {}).get(FIGURE_RECORD_KEY)
    if text is None:
        from placelab.evaluation.errors import EvaluationError

        raise EvaluationError(f"{path}: no {FIGURE_RECORD_KEY} record; not a placelab figure")
    rec: dict[str, Any] = json.loads(text)
    return rec


def save_figure(fig: Any, path: Path, *, dpi: int = 90) -> Path:
    """Write ``fig`` (tight bounding box, so legends below the panels are kept) with its
    :func:`describe_figure` record; close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    record = json.dumps(describe_figure(fig), ensure_ascii=True)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", metadata={FIGURE_RECORD_KEY: record})
    get_pyplot().close(fig)
    return path


def legend_below(
    fig: Any, axes: Sequence[Any], *, max_cols: int = 4, markerscale: float = 1.0
) -> None:
    """One legend for the whole figure, centred below the panels (outside every axes): the
    entries of all ``axes`` in order of first appearance, at most ``max_cols`` per row."""
    handles: list[Any] = []
    labels: list[str] = []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab and not lab.startswith("_") and lab not in labels:
                handles.append(h)
                labels.append(lab)
    if not handles:
        return
    fig.legend(
        handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0),
        ncol=max(1, min(max_cols, len(labels))), fontsize=LEGEND_FONTSIZE, frameon=False,
        markerscale=markerscale,
    )  # fmt: skip


def present_classes(
    counts: ArrayLike, class_names: Sequence[str]
) -> tuple[list[str], NDArray[np.int64]]:
    """The classes of a (K, K) confusion matrix that occur as a true or a predicted class,
    and the matrix restricted to them (a class absent from both gets no row and column)."""
    c = np.asarray(counts, dtype=np.int64)
    keep = np.flatnonzero((c.sum(axis=0) > 0) | (c.sum(axis=1) > 0))
    return [class_names[int(k)] for k in keep], c[np.ix_(keep, keep)]


def plot_run_map(
    path: Path,
    poses: ArrayLike,
    y_true: ArrayLike | None,
    y_pred: ArrayLike,
    class_names: Sequence[str],
    *,
    walls: ArrayLike | None = None,
    endpoints: ArrayLike | None = None,
    title: str = "",
    pred_title: str = "predicted",
) -> Path:
    """Ground truth (left) next to the predicted classes (right) of one run (seed Fig. 2).

    Parameters
    ----------
    path : Path
        The PNG to write.
    poses : array_like
        ``(M, 3)`` robot poses (m, m, rad); scans without a finite pose are not drawn.
    y_true : array_like or None
        ``(M,)`` true class codes into ``class_names`` (-1 = unlabeled, grey), or ``None``
        for unlabeled input (then only the predictions are drawn).
    y_pred : array_like
        ``(M,)`` predicted class codes.
    class_names : sequence of str
        The classes the codes index.
    walls, endpoints : array_like or None
        ``(K, 4)`` wall segments (m), or ``(P, 2)`` scan end points, drawn behind.
    title : str
        The figure's title.
    pred_title : str, default="predicted"
        The title of the predictions' panel.
    """
    plt = get_pyplot()
    p = np.asarray(poses, dtype=np.float64)
    ok = np.isfinite(p[:, :2]).all(axis=1)
    yp = np.asarray(y_pred)[ok]
    panels = []
    if y_true is not None:
        yt = np.asarray(y_true)[ok]
        lab = yt >= 0
        acc = float((yt[lab] == yp[lab]).mean() * 100) if lab.any() else float("nan")
        panels = [(yt, "ground truth"), (yp, f"{pred_title} (accuracy {acc:.1f} %)")]
    else:
        panels = [(yp, pred_title)]
    lo, hi = map_extent(p[ok, :2], walls=walls, endpoints=endpoints)
    span = np.maximum(hi - lo, 1e-6)
    aspect = float(span[1] / span[0])  # height / width of the map
    n = len(panels)
    # Panels stacked for a wide map, side by side for a tall or square one, each sized to the
    # map's aspect: a long, thin building fills its panels instead of a thin band in them.
    stacked = n > 1 and aspect < 0.6
    if stacked:
        w = 10.0
        h = float(np.clip(w * aspect, 1.2, 6.0))
        fig, axes = plt.subplots(n, 1, figsize=(w + 1.2, n * (h + 0.9) + 1.0), squeeze=False)
        axes = axes[:, 0]
    else:
        h = float(np.clip(6.0 if aspect >= 0.6 else 10.0 * aspect, 1.5, 7.0))
        w = float(np.clip(h / aspect, 2.5, 9.0))
        fig, axes = plt.subplots(1, n, figsize=(n * (w + 1.1), h + 1.6), squeeze=False)
        axes = axes[0]
    for ax, (lab_codes, ttl) in zip(axes, panels, strict=True):
        draw_run(
            ax, p[ok], lab_codes, class_names, walls=walls, endpoints=endpoints, title=ttl,
            marker_size=7.0, legend=False,
        )  # fmt: skip
    # Same view on every panel (shared axes are not allowed with equal aspect): the map's
    # extent, not the far beam end points that autoscaling would include.
    for ax in axes:
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    set_suptitle(fig, title, 11.0)
    fit_layout(fig)
    legend_below(fig, axes, max_cols=6, markerscale=3.0)
    return save_figure(fig, path)


def map_extent(
    xy: ArrayLike,
    *,
    walls: ArrayLike | None = None,
    endpoints: ArrayLike | None = None,
    pad: float = 0.04,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The ``(lo, hi)`` corners (m) a map figure shows: the robot's positions ``xy`` (M, 2)
    and the walls, or the scans' end points without their farthest 1 % on each side (beams
    through doors and windows that would leave most of the figure empty), padded by ``pad``
    of the larger side (at least 0.5 m)."""
    pts = [np.asarray(xy, dtype=np.float64).reshape(-1, 2)]
    w = None if walls is None else np.asarray(walls, dtype=np.float64).reshape(-1, 2)
    e = None if endpoints is None else np.asarray(endpoints, dtype=np.float64).reshape(-1, 2)
    if w is not None and len(w):
        pts.append(w)
    elif e is not None and len(e):
        pts.append(np.percentile(e, [1.0, 99.0], axis=0))
    allp = np.concatenate(pts)
    allp = allp[np.isfinite(allp).all(axis=1)]
    if not len(allp):
        return np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    margin = max(0.5, pad * float((hi - lo).max()))
    return lo - margin, hi + margin


def plot_confusions(
    path: Path,
    cells: Sequence[tuple[str, Sequence[Sequence[int]], Sequence[str]]],
    *,
    title: str = "",
    ncols: int | None = None,
) -> Path:
    """A grid of confusion matrices, each ``(label, counts (K, K), K class names)``; colour =
    row-normalised percent, text = percent and count. Rows are the true classes, columns the
    predicted ones. A class that is neither a true nor a predicted class of a cell gets no row
    and column there (:func:`present_classes`).
    """
    plt = get_pyplot()
    shown = [(lab, *present_classes(c, list(names))) for lab, c, names in cells]
    n = len(shown)
    ncols = ncols or min(n, 4)
    nrows = int(np.ceil(n / ncols))
    size = 1.0 + 0.75 * max(1, *(len(c[1]) for c in shown))
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(size * ncols + 0.5, size * nrows + 0.6), squeeze=False
    )
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax, (label, class_names, counts) in zip(axes.ravel(), shown, strict=False):
        k = len(class_names)
        c = np.asarray(counts, dtype=np.float64)
        rows = c.sum(axis=1, keepdims=True)
        pct = np.divide(100.0 * c, rows, out=np.zeros_like(c), where=rows > 0)
        ax.imshow(pct, cmap="Blues", vmin=0, vmax=100)
        for i in range(k):
            for j in range(k):
                ax.text(
                    j,
                    i,
                    f"{pct[i, j]:.0f}%\n{int(c[i, j])}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white" if pct[i, j] > 55 else "black",
                )
        ax.set_xticks(range(k), class_names, rotation=45, ha="right", fontsize=7)
        ax.set_yticks(range(k), class_names, fontsize=7)
        ax.set_xlabel("predicted", fontsize=7)
        ax.set_ylabel("true", fontsize=7)
        ax.set_title(label, fontsize=8)
    set_suptitle(fig, title)
    fit_layout(fig)
    return save_figure(fig, path)


def plot_class_bars(
    path: Path,
    groups: Sequence[tuple[str, Mapping[str, Mapping[str, float | None]]]],
    class_names: Sequence[str],
    *,
    metric: str = "recall",
    title: str = "",
) -> Path:
    """Per-class bars of ``metric`` (percent), one panel per split, then a ``mean`` group
    (the ``"__mean__"`` value, e.g. F-bar).

    A class whose value is None for every method of a panel (absent from that split's test
    data) gets no slot in that panel. One legend (the methods, same colour in every panel)
    below the panels.

    Parameters
    ----------
    path : Path
        The PNG to write.
    groups : sequence of (str, mapping)
        ``(split label, {method label: {class: value or None}})`` per panel.
    class_names : sequence of str
        The order of the classes.
    metric : str, default="recall"
        The metric's name (the y axis).
    title : str
        The figure's title.
    """
    plt = get_pyplot()
    n = len(groups)
    ncols = min(n, 3)
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.2 * ncols, 3.6 * nrows), squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    cmap = plt.get_cmap("tab10")
    colour: dict[str, Any] = {}
    for _, by_method in groups:
        for m in by_method:
            colour.setdefault(m, cmap(len(colour) % 10))
    for ax, (label, by_method) in zip(axes.ravel(), groups, strict=False):
        methods = list(by_method)
        shown = [c for c in class_names if any(by_method[m].get(c) is not None for m in methods)]
        width = 0.8 / max(1, len(methods))
        x = np.arange(len(shown) + 1)  # last group: F-bar / mean
        for i, m in enumerate(methods):
            vals = [by_method[m].get(c) for c in shown]
            vals.append(by_method[m].get("__mean__"))
            v = np.array([np.nan if a is None else a for a in vals], dtype=np.float64)
            ax.bar(
                x + (i - (len(methods) - 1) / 2) * width, np.nan_to_num(v), width, label=m,
                color=colour[m],
            )  # fmt: skip
        ax.set_xticks(x, [*shown, "mean"], fontsize=8, rotation=20 if len(shown) > 5 else 0)
        ax.set_ylim(0, 105)
        ax.set_ylabel(f"{metric} [%]")
        ax.set_title(label, fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    set_suptitle(fig, title)
    fit_layout(fig)
    legend_below(fig, list(axes.ravel()[:n]), max_cols=4)
    return save_figure(fig, path)


def plot_reliability(
    path: Path,
    curves: Sequence[tuple[str, Calibration]],
    *,
    title: str = "",
    ncols: int | None = None,
) -> Path:
    """Reliability diagram, one panel per method (lines of several methods on one panel
    cross into a tangle): per confidence bin a bar of the accuracy against the diagonal of
    perfect calibration, the gap to it shaded, the method's ECE in the panel title, and below
    each panel the share of scans per bin.

    Parameters
    ----------
    path : Path
        The PNG to write.
    curves : sequence of (str, Calibration)
        ``(method label, Calibration of metrics.calibration)``.
    title : str
        The figure's title.
    ncols : int or None
        Panels per row (default: up to 4).
    """
    plt = get_pyplot()
    n = max(1, len(curves))
    ncols = ncols or min(n, 4)
    nrows = int(np.ceil(n / ncols))
    height = 3.7 * nrows + 0.9
    fig = plt.figure(figsize=(3.2 * ncols, height))
    lines = wrap_title(title, 3.2 * ncols).count("\n") + 1 if title else 0
    top = 1.0 - (0.25 + 0.2 * lines + 0.35) / height  # room for the suptitle and panel titles
    outer = fig.add_gridspec(nrows, ncols, hspace=0.45, wspace=0.25, top=top, bottom=0.6 / height)
    cmap = plt.get_cmap("tab10")
    first = None
    for k, (label, cal) in enumerate(curves):
        inner = outer[k // ncols, k % ncols].subgridspec(2, 1, height_ratios=[3, 1], hspace=0.08)
        ax = fig.add_subplot(inner[0])
        axh = fig.add_subplot(inner[1], sharex=ax)
        first = first or ax
        lo = np.array([b.lo for b in cal.bins], dtype=np.float64)
        hi = np.array([b.hi for b in cal.bins], dtype=np.float64)
        conf = np.array([b.confidence for b in cal.bins], dtype=np.float64)
        acc = np.array([b.accuracy for b in cal.bins], dtype=np.float64)
        cnt = np.array([b.count for b in cal.bins], dtype=np.float64)
        ok = cnt > 0
        ax.plot([0, 1], [0, 1], color="grey", ls="--", lw=1,
                label="perfectly calibrated" if k == 0 else "_")  # fmt: skip
        ax.bar(lo[ok], acc[ok], width=(hi - lo)[ok], align="edge", color=cmap(k % 10), alpha=0.8,
               edgecolor="white", label="accuracy per bin" if k == 0 else "_")  # fmt: skip
        # the gap between each bin's mean confidence and its accuracy: what ECE averages
        ax.bar(lo[ok], (conf - acc)[ok], bottom=acc[ok], width=(hi - lo)[ok], align="edge",
               color="none", edgecolor="crimson", hatch="///", lw=0.0,
               label="gap to the mean confidence" if k == 0 else "_")  # fmt: skip
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_title(f"{label}\nECE {cal.ece:.1f} %", fontsize=9)
        ax.set_ylabel("accuracy" if k % ncols == 0 else "")
        ax.tick_params(labelsize=7, labelbottom=False)  # the histogram below has the axis
        ax.grid(alpha=0.3)
        share = cnt / max(1.0, cnt.sum())
        axh.bar(lo, share, width=hi - lo, align="edge", color=cmap(k % 10), alpha=0.6)
        axh.set_xlim(0, 1)
        axh.set_ylim(0, max(0.05, float(share.max()) * 1.15) if share.size else 1)
        axh.set_xlabel("confidence (top-class posterior)", fontsize=8)
        axh.set_ylabel("share of scans" if k % ncols == 0 else "", fontsize=8)
        axh.tick_params(labelsize=7)
        axh.grid(alpha=0.3)
    set_suptitle(fig, title)
    legend_below(fig, [] if first is None else [first], max_cols=3)
    return save_figure(fig, path)
