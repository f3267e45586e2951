"""The RGB-D protocols (the seed's Table VI analogue) on :class:`~placelab.scan.FrameSet`s:
``rgbd-random``, ``rgbd-runs`` and ``rgbd-lobo``, plug-ins of the one runner.

An experiment over RGB-D frames is an experiment file as any other (shipped:
``experiments/rgbd.toml``): data source ``rgbd-sim`` (the Kinect-like renderer,
:func:`~placelab.sim.simulate_rgbd`, drawn once with the experiment's seed), ``[features]``
the :class:`~placelab.features.LBPConfig` fields with ``thetas = [...]`` swept (one split per
theta and split of the protocol), methods of the RGB-D presets (``dbmm-rgbd`` with
``components = true`` gives the seed's SVM and ANN columns, its fitted members alone, and the
mixture without the temporal term; ``dbmm-learned-rgbd`` the recommended model), one table per
protocol::

    [data]
    source = "rgbd-sim"
    options = { n_buildings = 3, frames_per_run = 120, size = [320, 240] }
    [features]
    thetas = [2, 4, 8]
    [methods.dbmm]
    model = "dbmm-rgbd"
    components = true
    [[tables]]
    id = "VI-random"
    protocol = "rgbd-random"
    methods = ["dbmm"]
    figures = ["examples"]

Protocols (every split keeps the test frames in their run and time order, which the temporal
terms need; frames without a label are counted and left out):

- ``rgbd-random``: the seed's: a random half of the labelled frames trains, the other half
  tests, one split per repetition (``repetitions``; split ``k`` is the ``k``-th permutation of
  ``numpy.random.default_rng(seed)``). Neighbouring frames of a run fall on both sides, so the
  split leaks;
- ``rgbd-runs``: train on run 0 of every building, test on run 1 (one split);
- ``rgbd-lobo``: leave one building out (one split per building, building ``k`` seeded
  ``seed + k``).

The runs and lobo splits are drawn once, whatever ``repetitions`` says (they are fixed); the
table of each protocol has rows theta and a column per method and component, mean ± std over
its splits (:func:`rgbd_cells`).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from placelab.classifier import ClassifierError, FrameClassifier
from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.experiment import MethodSpec, TableSpec
from placelab.evaluation.metrics import AggregateMetrics, Metrics, aggregate_metrics
from placelab.evaluation.protocols.base import ScanProtocol, Split, SplitData, register_protocol
from placelab.evaluation.protocols.fitting import (
    Fit,
    MakeModel,
    Predictions,
    component_records,
    decided_codes,
    make_record,
    model_info,
)
from placelab.evaluation.results import ExperimentResult, FrameSummary, SplitInfo, TableResult
from placelab.features import FeatureError, LBPConfig, lbp_feature_names, lbp_features
from placelab.scan import FrameSet
from placelab.viz import MapBackground

#: Column keys of a method's parts (``components = true`` on ``dbmm-rgbd``) and their headers:
#: the seed's SVM and ANN columns are the fitted DBMM's two members alone.
PART_COLUMNS: dict[str, tuple[str, str]] = {
    "base-svm": ("svm", "SVM"),
    "base-mlp": ("ann", "ANN (MLP)"),
    "static-mixture": ("mixture", "mixture (T=0)"),
}
#: The seed's Table VI (its own Kinect data), as far as the spec gives it: DBMM's range.
PAPER_DBMM = "91-94 %"
#: ``[features]`` key swept over (one split per value and split of the protocol).
THETAS_KEY = "thetas"


def lbp_configs(features: Mapping[str, Any], where: str = "features") -> dict[int, LBPConfig]:
    """The :class:`LBPConfig` of each theta of an experiment's ``[features]`` (its LBP fields
    and ``thetas = [...]``; an error naming the field).

    Parameters
    ----------
    features : mapping of str to Any
        The ``[features]`` section: :class:`LBPConfig` fields and ``thetas`` (a list of
        integers; default: its ``theta``, else LBPConfig's).
    where : str, default="features"
        Names the section in error messages.
    """
    allowed = {f.name for f in fields(LBPConfig)} | {THETAS_KEY}
    bad = sorted(set(features) - allowed)
    if bad:
        raise EvaluationError(
            f"{where}: unknown field(s) {bad} for the RGB-D protocols; expected some of "
            f"{sorted(allowed)}"
        )
    rest = {k: v for k, v in features.items() if k not in (THETAS_KEY, "theta")}
    thetas = features.get(THETAS_KEY, [features.get("theta", LBPConfig().theta)])
    if not isinstance(thetas, list | tuple) or not thetas:
        raise EvaluationError(f"{where}.{THETAS_KEY}: expected a list of integers, got {thetas!r}")
    out: dict[int, LBPConfig] = {}
    for t in thetas:
        try:
            out[int(t)] = LBPConfig.from_dict({**rest, "theta": int(t)})
        except (FeatureError, TypeError, ValueError) as exc:
            raise EvaluationError(f"{where} (theta = {t!r}): {exc}") from exc
    return out


@dataclass(frozen=True)
class Frames:
    """One repetition's labelled frames, shared by the RGB-D tables: every building's frames
    in one set (rows in building and run order), how many unlabelled frames were left out,
    and each building's runs."""

    frames: FrameSet
    n_unlabelled: int
    building: np.ndarray  # (M,) building of each row


def labelled_frames(data: SplitData) -> Frames:
    """The labelled frames of the repetition's data (computed once per repetition)."""
    hit = data.shared.get("rgbd-frames")
    if isinstance(hit, Frames):
        return hit
    bad = [b for b, s in data.data.items() if not isinstance(s, FrameSet)]
    if bad:
        raise EvaluationError(
            f"the RGB-D protocols take frame sets (data source 'rgbd-sim'); buildings {bad} "
            f"hold {type(data.data[bad[0]]).__name__}"
        )
    frames: list[FrameSet] = list(data.data.values())  # type: ignore[arg-type]
    allf = frames[0] if len(frames) == 1 else FrameSet.concat(frames)
    keep = np.flatnonzero(np.asarray(allf.labels) >= 0)
    fs = allf.select(keep)
    rows = np.concatenate([np.full(len(s), b, dtype=object) for b, s in data.data.items()])
    out = Frames(fs, len(allf) - keep.size, rows[keep].astype(str))
    data.shared["rgbd-frames"] = out
    return out


def _split(
    data: SplitData, f: Frames, sid: str, train: np.ndarray, test: np.ndarray, tb: str,
    sb: str, seed_offset: int = 0,
) -> list[Split]:  # fmt: skip
    """The split over rows ``train``/``test`` of the labelled frames, once per theta."""
    configs = lbp_configs(data.exp.features)
    tr, te = f.frames.select(train), f.frames.select(test)
    out = []
    for t, cfg in configs.items():
        X = data.feats(cfg.to_dict(), extract=_lbp)(f.frames)  # type: ignore[arg-type]
        out.append(
            Split(f"theta={t}:{sid}", tb, sb, tr, te, X[train], X[test],  # type: ignore[arg-type]
                  features={**cfg.to_dict(), "theta": t}, seed_offset=seed_offset)
        )  # fmt: skip
    return out


def _lbp(frames: Any, config: Mapping[str, Any]) -> np.ndarray:
    return lbp_features(frames, LBPConfig.from_dict(dict(config)))


def split_theta(split_id: str) -> tuple[int, str]:
    """``(theta, split of the protocol)`` of an RGB-D split id (``theta=2:random``)."""
    head, _, rest = split_id.partition(":")
    return int(head.removeprefix("theta=")), rest


@dataclass(frozen=True)
class RGBDCell:
    """One cell of a protocol's Table VI: the metrics of one column (method or part) over
    the protocol's splits at one theta.

    Attributes
    ----------
    protocol : str
        The protocol's name without ``rgbd-`` (``random``, ``runs``, ``lobo``).
    theta : int
        The LBP theta of the cell's row.
    column : str
        The column key (a method, or a part of :data:`PART_COLUMNS`).
    label : str
        The column's header.
    n_features : int
        Features per frame at this theta.
    metrics : AggregateMetrics
        The metrics of every split and repetition of the theta aggregated (percent).
    per_split : tuple of Metrics
        The metrics of each split and repetition, in split order.
    fit_seconds : float
        Mean over the splits of the fit that produced the column (s).
    """

    protocol: str
    theta: int
    column: str
    label: str
    n_features: int
    metrics: AggregateMetrics
    per_split: tuple[Metrics, ...]
    fit_seconds: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "protocol": self.protocol, "theta": self.theta, "column": self.column,
            "label": self.label, "n_features": self.n_features, "fit_seconds": self.fit_seconds,
            "metrics": self.metrics.to_dict(), "per_split": [m.to_dict() for m in self.per_split],
        }  # fmt: skip


def _column(res: ExperimentResult, method: str) -> tuple[str, str]:
    """``(column key, header)`` of a prediction's method (a part: :data:`PART_COLUMNS`)."""
    base, _, part = method.partition(":")
    if part:
        return PART_COLUMNS.get(part, (method, res.labels.get(method, method)))
    return base, res.labels.get(base, base)


def rgbd_cells(res: ExperimentResult, t: TableResult) -> list[RGBDCell]:
    """The table's cells by (theta, column): the metrics of every split and repetition of
    the theta aggregated (rows in theta order, columns parts first, then the methods).

    Parameters
    ----------
    res : ExperimentResult
        The experiment's results.
    t : TableResult
        One table of an RGB-D protocol.
    """
    configs = lbp_configs(res.experiment.features)
    preds = [p for (s, _m, _r), p in res.predictions.items() if s in t.splits]
    order = [m for m in t.methods if ":" in m] + [m for m in t.methods if ":" not in m]
    order.sort(key=lambda m: list(PART_COLUMNS).index(m.split(":", 1)[1]) if ":" in m else 9)
    name = t.spec.protocol.removeprefix("rgbd-")
    cells = []
    for theta, cfg in configs.items():
        for m in order:
            got = [p for p in preds if p.method == m and split_theta(p.split)[0] == theta]
            got.sort(key=lambda p: (t.splits.index(p.split), p.repetition))
            if not got:
                continue
            per = tuple(p.metrics for p in got if p.metrics is not None)
            col, label = _column(res, m)
            cells.append(
                RGBDCell(name, theta, col, label, len(lbp_feature_names(cfg)),
                         aggregate_metrics(per), per,
                         float(np.mean([p.fit_seconds for p in got])))
            )  # fmt: skip
    return cells


def format_stat(mean: float, std: float, n: int) -> str:
    """``mean ± std`` (percent, one decimal), the mean alone over one split."""
    return f"{mean:.1f}" if n == 1 else f"{mean:.1f} ± {std:.1f}"


def cells_markdown(cells: list[RGBDCell], metric: str, heading: str) -> str:
    """A protocol's table: rows theta, one column per column key, ``mean ± std`` of
    ``metric`` (percent) over its splits."""
    if not cells:
        return ""
    cols = list(dict.fromkeys(c.column for c in cells))
    heads = [next(c.label for c in cells if c.column == k) for k in cols]
    reps = cells[0].metrics.repetitions
    lines = [f"**{heading}** (x{reps}; {metric.replace('_', '-')} %, mean ± std)", "",
             "| theta | features | " + " | ".join(heads) + " |",
             "|---|---|" + "---|" * len(cols)]  # fmt: skip
    for theta in dict.fromkeys(c.theta for c in cells):
        by = {c.column: c for c in cells if c.theta == theta}
        row = [
            "-" if k not in by else format_stat(*_stat(by[k].metrics, metric), reps) for k in cols
        ]
        nf = next(iter(by.values())).n_features
        lines.append(f"| {theta} | {nf} | " + " | ".join(row) + " |")
    return "\n".join(lines)


def _stat(m: AggregateMetrics, metric: str) -> tuple[float, float]:
    s = m.stat(metric)
    if s is None:
        raise EvaluationError(f"metric {metric!r}: not in the aggregate metrics")
    return s.mean, s.std


class _FrameProtocol(ScanProtocol):
    """An RGB-D protocol: splits over the labelled frames (one per theta), a
    :class:`FrameClassifier` per method and split, the Table VI cells, their markdown and
    the example-frames figure."""

    figures: ClassVar[tuple[str, ...]] = ("examples",)
    #: the protocol's name in the tables (``random``, ``runs``, ``lobo``)
    heading: ClassVar[str]

    def check_features(self, features: Mapping[str, Any], where: str) -> None:
        lbp_configs(features, where)

    def fit(
        self, make_model: MakeModel | None, spec: MethodSpec, split: Split,
        features: Mapping[str, Any], seed: int,
    ) -> Fit:  # fmt: skip
        """A :class:`FrameClassifier` of the method's preset on the split's LBP rows (the
        runner's model factory does not apply: frames have their own presets)."""
        cfg = LBPConfig.from_dict({k: v for k, v in features.items()})
        clf = FrameClassifier(spec.model, lbp=cfg, params={**spec.params, **spec.predict_params},
                              random_state=seed)  # fmt: skip
        t = time.perf_counter()
        try:
            clf.fit(split.train, features=split.X_train)  # type: ignore[arg-type]
        except (ClassifierError, ValueError) as exc:  # e.g. too few frames for the folds
            counts = clf.fit_report_.class_counts if hasattr(clf, "fit_report_") else None
            raise EvaluationError(
                f"split {split.id}: fitting {spec.model!r} on {len(split.train)} frames "
                f"(per class {counts or split.train.class_counts()}) failed: {exc}"
            ) from exc
        return Fit(clf, time.perf_counter() - t)

    def predict(
        self, fit: Fit, m: MethodSpec, split: Split, rep: int, names: list[str], y_te: np.ndarray
    ) -> Predictions:
        clf: FrameClassifier = fit.classifier
        t = time.perf_counter()
        proba = clf.proba_from_features(split.X_test, runs=np.asarray(split.test.runs),
                                        classes=names)  # fmt: skip
        pred_s = time.perf_counter() - t
        decided = decided_codes(clf, proba, names)
        rec = make_record(split, m.key, rep, names, y_te, proba, fit.seconds, pred_s,
                          y_pred=decided)  # fmt: skip
        rec.model_info = model_info(clf.estimator_)
        out = {(split.id, m.key, rep): rec}
        out.update(component_records(clf, fit, m, split, rep, names, y_te, split.X_test))
        return out

    def split_info(self, split: Split) -> SplitInfo:
        return SplitInfo(split.test_building, split.train_building, MapBackground(),
                         examples=_examples(split.test))  # type: ignore[arg-type]  # fmt: skip

    def summary(self, records: Any) -> FrameSummary:
        h, w = records.image_shape
        return FrameSummary(len(records), (int(w), int(h)), records.class_counts())

    def tables(self, res: ExperimentResult, t: TableResult) -> tuple[RGBDCell, ...]:
        return tuple(rgbd_cells(res, t))

    def tables_json(self, res: ExperimentResult, t: TableResult) -> dict[str, Any]:
        return {"rgbd": [c.to_dict() for c in self.tables(res, t)], "paper_dbmm": PAPER_DBMM}

    def markdown(self, res: ExperimentResult, t: TableResult) -> str:
        cells = list(self.tables(res, t))
        return "\n\n".join(
            [
                f"Table VI layout: rows theta (LBP uniformity threshold), columns the methods and "
                f"the DBMM's parts (SVM and ANN: its two fitted members alone, arg-max; mixture "
                f"(T=0): their entropy-weighted mixture without the temporal term). The paper's "
                f"Table VI (its own Kinect data, random splits): DBMM {PAPER_DBMM}.",
                cells_markdown(cells, "accuracy", self.text),
                "Average F-measure (F-bar) of the same predictions:",
                cells_markdown(cells, "f_bar", self.text),
            ]
        )

    def draw(
        self, res: ExperimentResult, t: TableResult, fig_dir: Path, rel: Path
    ) -> list[tuple[str, str]]:
        if "examples" not in t.spec.figures or not t.splits:
            return []
        info = res.test_meta.get(t.splits[0])
        frames = None if info is None else info.examples
        if frames is None or not len(frames):
            return []
        cfg = next(iter(lbp_configs(res.experiment.features).values()))
        name = f"table-{t.spec.id}_examples.png"
        plot_rgbd_examples(frames, fig_dir / name, P=cfg.P, R=cfg.R)
        return [("Example frames (one per class) with their LBP code images", str(rel / name))]


@register_protocol
class RGBDRandom(_FrameProtocol):
    """The seed's random 50/50 frame-level splits, one per repetition."""

    name = "rgbd-random"
    text = (
        "random 50/50 frame-level splits (the seed's protocol; neighbouring frames of a run "
        "fall on both sides, so it leaks)"
    )

    def splits(self, table: TableSpec, data: SplitData) -> list[Split]:
        f = labelled_frames(data)
        n = len(f.frames)
        # split k is the k-th permutation of one generator (the repetitions share the frames)
        rng = np.random.default_rng(data.exp.seed)
        for _ in range(data.rep):
            rng.permutation(n)
        perm = rng.permutation(n)
        return _split(data, f, "random", np.sort(perm[: n // 2]), np.sort(perm[n // 2 :]),
                      "random half", "other half")  # fmt: skip


@register_protocol
class RGBDRuns(_FrameProtocol):
    """Train on run 0 of every building, test on run 1."""

    name = "rgbd-runs"
    text = "split by run: train on run 0 of every building, test on run 1"
    repeated = False

    def splits(self, table: TableSpec, data: SplitData) -> list[Split]:
        f = labelled_frames(data)
        runs = np.asarray(f.frames.runs, dtype=str)
        first = np.zeros(len(runs), dtype=bool)
        second = np.zeros(len(runs), dtype=bool)
        for b in dict.fromkeys(f.building.tolist()):
            names = list(dict.fromkeys(runs[f.building == b]))
            if len(names) < 2:
                raise EvaluationError(
                    f"building {b!r} has runs {names}; the split by run needs two runs"
                )
            first |= runs == names[0]
            second |= runs == names[1]
        return _split(data, f, "run0->run1", np.flatnonzero(first), np.flatnonzero(second),
                      "run 0", "run 1")  # fmt: skip


@register_protocol
class RGBDLobo(_FrameProtocol):
    """Leave one building out: one split per building (building ``k`` seeded ``seed + k``)."""

    name = "rgbd-lobo"
    text = "leave one building out"
    repeated = False

    def splits(self, table: TableSpec, data: SplitData) -> list[Split]:
        f = labelled_frames(data)
        blds = list(dict.fromkeys(f.building.tolist()))
        if len(blds) < 2:
            raise EvaluationError(
                f"table {table.id}: leave one building out needs >= 2 buildings, got {blds}"
            )
        return [
            s
            for k, b in enumerate(sorted(blds))
            for s in _split(data, f, f"without-{b}", np.flatnonzero(f.building != b),
                            np.flatnonzero(f.building == b), "the others", b, seed_offset=k)
        ]  # fmt: skip


def _examples(fs: FrameSet) -> FrameSet:
    """One frame per class (the middle one of the class's frames) for the example figure."""
    idx = []
    for k in range(len(fs.class_names)):
        rows = np.flatnonzero(fs.labels == k)
        if rows.size:
            idx.append(int(rows[rows.size // 2]))
    return fs.select(np.asarray(idx, dtype=np.int64))


def plot_rgbd_examples(frames: FrameSet, path: Path, *, P: int = 8, R: float = 1.0) -> Path:
    """A figure of frames with their LBP images: one row per frame (grey, depth in m, LBP codes
    of the grey image, LBP codes of the depth image as the features see it).

    Parameters
    ----------
    frames : FrameSet
        The frames (at least one); a labelled set's classes label the rows.
    path : Path
        The PNG to write.
    P : int, default=8
        LBP sampling points.
    R : float, default=1.0
        LBP radius (pixels).

    Returns
    -------
    Path
        The figure written.
    """
    from placelab.evaluation.plots import get_pyplot, save_figure, set_suptitle
    from placelab.features import depth_to_8bit, lbp_codes

    plt = get_pyplot()

    n = len(frames)
    if n == 0:
        raise EvaluationError("plot_rgbd_examples: no frames given")
    fig, axes = plt.subplots(n, 4, figsize=(10, 2.0 * n + 0.4), squeeze=False)
    label_names = frames.label_names if frames.is_labeled else [""] * n
    titles = ("grey", "depth (m; black = no reading)", f"LBP grey (P={P}, R={R})", "LBP depth")
    depth_cmap = plt.get_cmap("viridis").with_extremes(bad="black")  # no reading (0 mm)
    for i in range(n):
        g = frames.grey[i]
        d = frames.depth[i]
        panels = (
            (g, "gray", 0, 255),
            (np.ma.masked_equal(d, 0) / 1000.0, depth_cmap, 0, 5),
            (lbp_codes(g, P, R), "gray", 0, 2**P - 1),
            (lbp_codes(depth_to_8bit(d), P, R), "gray", 0, 2**P - 1),
        )
        for j, (img, cmap, lo, hi) in enumerate(panels):
            ax = axes[i, j]
            ax.imshow(img, cmap=cmap, vmin=lo, vmax=hi, interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if i == 0:
                ax.set_title(titles[j], fontsize=8)
        axes[i, 0].set_ylabel(str(label_names[i]), fontsize=9)
    set_suptitle(fig, f"one example frame per class ({n} classes; row label = the frame's class)")
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 0.45 / fig.get_figheight()))
    return save_figure(fig, path)


__all__ = [
    "PAPER_DBMM",
    "PART_COLUMNS",
    "RGBDCell",
    "RGBDLobo",
    "RGBDRandom",
    "RGBDRuns",
    "lbp_configs",
    "plot_rgbd_examples",
    "rgbd_cells",
]
