"""Figures of a report (matplotlib, Agg): run maps, confusion matrices, per-class bars,
reliability diagrams. Every function writes one PNG and returns its path.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from placelab.viz import draw_run, use_agg


def _plt() -> Any:
    use_agg()
    import matplotlib.pyplot as plt

    return plt


def _layout(fig: Any) -> None:
    """tight_layout that leaves ~0.45 inch at the top for the suptitle (any figure height)."""
    top = 1.0 - 0.45 / fig.get_figheight()
    fig.tight_layout(rect=(0.0, 0.0, 1.0, top))


def _save(fig: Any, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90, bbox_inches="tight")
    _plt().close(fig)
    return path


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

    Args:
        poses: ``(M, 3)`` robot poses (m, m, rad); scans without a finite pose are not drawn.
        y_true: ``(M,)`` true class codes into ``class_names`` (-1 = unlabeled, grey), or
            ``None`` for unlabeled input (then only the predictions are drawn).
        y_pred: ``(M,)`` predicted class codes.
        walls: ``(K, 4)`` wall segments (m), or ``endpoints`` ``(P, 2)`` scan end points.
    """
    plt = _plt()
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
    # Figure height from the map's aspect ratio, so wide buildings get no empty band.
    pts = [p[ok, :2]]
    w = None if walls is None else np.asarray(walls, dtype=np.float64).reshape(-1, 2)
    e = None if endpoints is None else np.asarray(endpoints, dtype=np.float64).reshape(-1, 2)
    if w is not None and len(w):
        pts.append(w)
    elif e is not None and len(e):
        pts.append(e)
    allp = np.concatenate(pts)
    span = np.ptp(allp, axis=0) if len(allp) else np.ones(2)
    aspect = float(span[1] / span[0]) if span[0] > 0 else 1.0
    height = float(np.clip(6.0 * aspect + 1.2, 3.0, 9.0))
    fig, axes = plt.subplots(1, len(panels), figsize=(6 * len(panels), height), squeeze=False)
    axes = axes[0]
    for k, (ax, (lab_codes, ttl)) in enumerate(zip(axes, panels, strict=True)):
        draw_run(
            ax, p[ok], lab_codes, class_names, walls=walls, endpoints=endpoints, title=ttl,
            marker_size=7.0, legend=k == 0,
        )  # fmt: skip
    # Same view on both panels (shared axes are not allowed with equal aspect).
    xs = np.array([ax.get_xlim() for ax in axes])
    ys = np.array([ax.get_ylim() for ax in axes])
    for ax in axes:
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlim(xs[:, 0].min(), xs[:, 1].max())
        ax.set_ylim(ys[:, 0].min(), ys[:, 1].max())
    if title:
        fig.suptitle(title)
    _layout(fig)
    return _save(fig, path)


def plot_confusions(
    path: Path,
    cells: Sequence[tuple[str, Sequence[Sequence[int]], Sequence[str]]],
    *,
    title: str = "",
    ncols: int | None = None,
) -> Path:
    """A grid of confusion matrices, each ``(label, counts (K, K), K class names)``; colour =
    row-normalised percent, text = percent and count. Rows are the true classes, columns the
    predicted ones.
    """
    plt = _plt()
    n = len(cells)
    ncols = ncols or min(n, 4)
    nrows = int(np.ceil(n / ncols))
    size = 1.0 + 0.75 * max(len(c[2]) for c in cells)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(size * ncols + 0.5, size * nrows + 0.6), squeeze=False
    )
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax, (label, counts, class_names) in zip(axes.ravel(), cells, strict=False):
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
    if title:
        fig.suptitle(title, fontsize=10)
    _layout(fig)
    return _save(fig, path)


def plot_class_bars(
    path: Path,
    groups: Sequence[tuple[str, Mapping[str, Mapping[str, float | None]]]],
    class_names: Sequence[str],
    *,
    metric: str = "recall",
    title: str = "",
) -> Path:
    """Per-class bars of ``metric`` (percent), one panel per split.

    Args:
        groups: ``(split label, {method label: {class: value or None}})`` per panel.
    """
    plt = _plt()
    n = len(groups)
    ncols = min(n, 3)
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.2 * ncols, 3.6 * nrows), squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    cmap = plt.get_cmap("tab10")
    for ax, (label, by_method) in zip(axes.ravel(), groups, strict=False):
        methods = list(by_method)
        width = 0.8 / max(1, len(methods))
        x = np.arange(len(class_names) + 1)  # last group: F-bar / mean
        for i, m in enumerate(methods):
            vals = [by_method[m].get(c) for c in class_names]
            vals.append(by_method[m].get("__mean__"))
            v = np.array([np.nan if a is None else a for a in vals], dtype=np.float64)
            ax.bar(
                x + (i - (len(methods) - 1) / 2) * width,
                np.nan_to_num(v),
                width,
                label=m,
                color=cmap(i % 10),
            )
        ax.set_xticks(x, [*class_names, "mean"], fontsize=8)
        ax.set_ylim(0, 105)
        ax.set_ylabel(f"{metric} [%]")
        ax.set_title(label, fontsize=9)
        ax.grid(axis="y", alpha=0.3)
        ax.legend(
            fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=min(4, len(methods))
        )
    if title:
        fig.suptitle(title, fontsize=10)
    _layout(fig)
    return _save(fig, path)


def plot_reliability(
    path: Path,
    curves: Sequence[tuple[str, Mapping[str, Any]]],
    *,
    title: str = "",
) -> Path:
    """Reliability diagram: accuracy against top-label confidence per bin, one line per method.

    Args:
        curves: ``(method label, calibration dict of metrics.calibration)``.
    """
    plt = _plt()
    fig, (ax, axh) = plt.subplots(
        2, 1, figsize=(6, 6.5), sharex=True, gridspec_kw={"height_ratios": [3, 1]}
    )
    ax.plot([0, 1], [0, 1], color="grey", ls="--", lw=1, label="perfectly calibrated")
    cmap = plt.get_cmap("tab10")
    for i, (label, cal) in enumerate(curves):
        bins = cal["bins"]
        conf = np.array([b["confidence"] for b in bins], dtype=np.float64)
        acc = np.array([b["accuracy"] for b in bins], dtype=np.float64)
        cnt = np.array([b["count"] for b in bins], dtype=np.float64)
        ok = cnt > 0
        ax.plot(
            conf[ok],
            acc[ok],
            marker="o",
            ms=3,
            color=cmap(i % 10),
            label=f"{label} (ECE {cal['ece']:.1f} %)",
        )
        centres = np.array([(b["lo"] + b["hi"]) / 2 for b in bins])
        axh.plot(centres, cnt / max(1.0, cnt.sum()), marker=".", color=cmap(i % 10))
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_ylabel("accuracy")
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    axh.set_xlabel("confidence (top-class posterior)")
    axh.set_ylabel("share of scans")
    axh.grid(alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)
