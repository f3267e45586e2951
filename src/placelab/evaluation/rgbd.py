"""The RGB-D experiment (the seed's Table VI analogue) on :class:`~placelab.scan.FrameSet`s.

An experiment TOML with ``kind = "rgbd"`` (shipped: ``experiments/rgbd.toml``)::

    kind = "rgbd"
    name = "rgbd"
    seed = 0
    repetitions = 10            # random splits per theta
    protocols = ["random", "runs", "lobo"]

    [data]                      # simulate_rgbd arguments
    buildings = 3
    frames_per_run = 120
    size = [320, 240]

    [features]                  # LBPConfig fields; theta is swept over `thetas`
    thetas = [2, 4, 8]

    [models]
    dbmm = "dbmm-rgbd"          # the seed's DBMM; its members give the SVM and ANN columns
    recommended = "dbmm-learned-rgbd"
    params = { cv = 2 }         # set on both models (out-of-fold folds, for time)

Protocols (every split keeps the test frames in their run and time order, which the temporal
terms need):

- ``random``: the seed's: a random half of the labelled frames trains, the other half tests,
  ``repetitions`` times. Neighbouring frames of a run fall on both sides, so the split leaks;
- ``runs``: train on run 0 of every building, test on run 1 (one split);
- ``lobo``: leave one building out (one split per building).

Columns: ``svm`` and ``ann`` are the fitted DBMM's two members alone (the seed's SVM and ANN
columns: the same fitted classifiers, arg-max of their posteriors), ``mixture`` their
entropy-weighted mixture without the temporal term, ``dbmm`` the seed's DBMM and
``recommended`` the learned DBMM (its own decision rule). Features are computed once per theta;
the fits of all splits run in parallel through joblib (``n_jobs``, as :func:`run_experiment`).
"""

from __future__ import annotations

import json
import time
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from joblib import Parallel, delayed

from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.experiment import list_experiments
from placelab.evaluation.metrics import (
    AggregateMetrics,
    Metrics,
    aggregate_metrics,
    classification_metrics,
)
from placelab.evaluation.report import format_cell, json_default, json_safe, paper_names, versions

if TYPE_CHECKING:
    from placelab.evaluation.runner import Progress
    from placelab.scan import FrameSet

RGBD_KIND = "rgbd"
RGBD_PROTOCOLS: dict[str, str] = {
    "random": "random 50/50 frame-level splits (the seed's protocol; neighbouring frames of a "
    "run fall on both sides, so it leaks)",
    "runs": "split by run: train on run 0 of every building, test on run 1",
    "lobo": "leave one building out",
}
#: Column keys of the tables, in order, and their headers.
RGBD_COLUMNS: dict[str, str] = {
    "svm": "SVM",
    "ann": "ANN (MLP)",
    "mixture": "mixture (T=0)",
    "dbmm": "DBMM",
    "recommended": "learned DBMM",
}
#: The seed's Table VI (its own Kinect data), as far as the spec gives it: DBMM's range.
PAPER_DBMM = "91-94 %"


@dataclass(frozen=True)
class RGBDExperiment:
    """A parsed ``kind = "rgbd"`` experiment (see the module docstring for the fields)."""

    name: str = "rgbd"
    title: str = "RGB-D place classification (seed Table VI analogue)"
    description: str = ""
    seed: int = 0
    repetitions: int = 10
    protocols: tuple[str, ...] = ("random", "runs", "lobo")
    buildings: int = 3
    frames_per_run: int = 120
    size: tuple[int, int] = (320, 240)
    thetas: tuple[int, ...] = (2, 4, 8)
    lbp: dict[str, Any] = field(default_factory=dict)
    dbmm_model: str = "dbmm-rgbd"
    recommended_model: str = "dbmm-learned-rgbd"
    model_params: dict[str, Any] = field(default_factory=dict)
    source_path: str | None = None

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, source_path: str | None = None) -> RGBDExperiment:
        """Check every field (unknown keys are an error naming the key)."""
        where = source_path or "<rgbd experiment>"

        def check(section: str, m: Any, allowed: set[str]) -> Mapping[str, Any]:
            if not isinstance(m, Mapping):
                raise EvaluationError(f"{where}: [{section}] must be a table, got {m!r}")
            bad = sorted(set(m) - allowed)
            if bad:
                raise EvaluationError(
                    f"{where}: unknown key(s) {bad} in [{section}]; expected some of "
                    f"{sorted(allowed)}"
                )
            return m

        top = check(
            "top level",
            d,
            {"kind", "name", "title", "description", "seed", "repetitions", "protocols",
             "data", "features", "models"},
        )  # fmt: skip
        if top.get("kind", RGBD_KIND) != RGBD_KIND:
            raise EvaluationError(f"{where}: kind = {top.get('kind')!r}, expected {RGBD_KIND!r}")
        data = check("data", top.get("data", {}), {"buildings", "frames_per_run", "size"})
        feats = dict(check("features", top.get("features", {}), _lbp_keys() | {"thetas"}))
        models = check("models", top.get("models", {}), {"dbmm", "recommended", "params"})
        protocols = tuple(top.get("protocols", cls.protocols))
        bad = [p for p in protocols if p not in RGBD_PROTOCOLS]
        if bad or not protocols:
            raise EvaluationError(
                f"{where}: protocols {list(protocols)}; expected some of {list(RGBD_PROTOCOLS)}"
            )
        thetas = tuple(int(t) for t in feats.pop("thetas", cls.thetas))
        feats.pop("theta", None)
        size = tuple(int(v) for v in data.get("size", cls.size))
        if len(size) != 2:
            raise EvaluationError(f"{where}: [data] size = {size!r}, expected [width, height]")
        exp = cls(
            name=str(top.get("name", cls.name)),
            title=str(top.get("title", cls.title)),
            description=str(top.get("description", "")).strip(),
            seed=int(top.get("seed", cls.seed)),
            repetitions=int(top.get("repetitions", cls.repetitions)),
            protocols=protocols,
            buildings=int(data.get("buildings", cls.buildings)),
            frames_per_run=int(data.get("frames_per_run", cls.frames_per_run)),
            size=(size[0], size[1]),
            thetas=thetas,
            lbp=feats,
            dbmm_model=str(models.get("dbmm", cls.dbmm_model)),
            recommended_model=str(models.get("recommended", cls.recommended_model)),
            model_params=dict(models.get("params", {})),
            source_path=source_path,
        )
        if exp.repetitions < 1 or exp.buildings < 1 or exp.frames_per_run < 1:
            raise EvaluationError(
                f"{where}: repetitions, buildings and frames_per_run must be >= 1, got "
                f"{exp.repetitions}, {exp.buildings}, {exp.frames_per_run}"
            )
        if "lobo" in protocols and exp.buildings < 2:
            raise EvaluationError(f"{where}: protocol 'lobo' needs >= 2 buildings")
        for t in thetas:
            exp.lbp_config(t)  # validates the LBP fields
        return exp

    def lbp_config(self, theta: int) -> Any:
        """The :class:`~placelab.features.LBPConfig` of one theta."""
        from placelab.features import FeatureError, LBPConfig

        try:
            return LBPConfig.from_dict({**self.lbp, "theta": theta})
        except (FeatureError, TypeError, ValueError) as exc:
            raise EvaluationError(f"{self.source_path or self.name}: [features]: {exc}") from exc

    def with_overrides(
        self, *, seed: int | None = None, scale: float | None = None, repetitions: int | None = None
    ) -> RGBDExperiment:
        """A copy with the ``placelab evaluate`` overrides applied (``scale`` multiplies the
        frames per run)."""
        from dataclasses import replace

        return replace(
            self,
            seed=self.seed if seed is None else seed,
            repetitions=self.repetitions if repetitions is None else repetitions,
            frames_per_run=(
                self.frames_per_run if scale is None else max(2, round(self.frames_per_run * scale))
            ),
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": RGBD_KIND, "name": self.name, "title": self.title,
            "description": self.description, "seed": self.seed,
            "repetitions": self.repetitions, "protocols": list(self.protocols),
            "data": {"buildings": self.buildings, "frames_per_run": self.frames_per_run,
                     "size": list(self.size)},
            "features": {**self.lbp, "thetas": list(self.thetas)},
            "models": {"dbmm": self.dbmm_model, "recommended": self.recommended_model,
                       "params": self.model_params},
        }  # fmt: skip


def _lbp_keys() -> set[str]:
    from dataclasses import fields

    from placelab.features import LBPConfig

    return {f.name for f in fields(LBPConfig)}


def experiment_kind(name_or_path: str | Path) -> str:
    """The ``kind`` of an experiment given by path or name (``"laser"`` without the field).

    Names not found are ``"laser"`` too (the laser loader then reports them)."""
    p = Path(name_or_path)
    if not (p.suffix == ".toml" or p.exists()):
        p = list_experiments().get(str(name_or_path), p)
    if not p.is_file():
        return "laser"
    try:
        d = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError:
        return "laser"  # the laser loader reports the syntax error
    return str(d.get("kind", "laser"))


def load_rgbd_experiment(name_or_path: str | Path) -> RGBDExperiment:
    """An RGB-D experiment from a TOML path, or by name from the experiment directories."""
    p = Path(name_or_path)
    if not (p.suffix == ".toml" or p.exists()):
        known = list_experiments()
        if str(name_or_path) not in known:
            raise EvaluationError(f"no experiment named {str(name_or_path)!r}")
        p = known[str(name_or_path)]
    try:
        d = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise EvaluationError(f"{p}: cannot read the experiment: {exc}") from None
    return RGBDExperiment.from_dict(d, source_path=str(p))


# ---- protocol ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class FrameSplit:
    """One train/test split over the rows of the experiment's frames (sorted indices, so the
    frames of a run stay in time order)."""

    protocol: str
    index: int
    id: str
    train: np.ndarray
    test: np.ndarray


def frame_splits(
    protocol: str, frames: FrameSet, *, repetitions: int, seed: int
) -> list[FrameSplit]:
    """The splits of ``protocol`` (see :data:`RGBD_PROTOCOLS`) over ``frames``' rows.

    ``frames`` run ids are ``"<building>/run-<k>"`` (as :func:`~placelab.sim.simulate_rgbd`
    names them); ``runs`` uses each building's first and second run, ``lobo`` the buildings.
    """
    runs = np.asarray(frames.runs, dtype=str)
    building = np.array([r.rsplit("/", 1)[0] for r in runs])
    n = len(frames)
    if protocol == "random":
        rng = np.random.default_rng(seed)
        out = []
        for k in range(repetitions):
            perm = rng.permutation(n)
            out.append(
                FrameSplit(
                    protocol, k, f"random-{k}", np.sort(perm[: n // 2]), np.sort(perm[n // 2 :])
                )
            )
        return out
    if protocol == "runs":
        first = np.zeros(n, dtype=bool)
        second = np.zeros(n, dtype=bool)
        for b in np.unique(building):
            names = list(dict.fromkeys(runs[building == b]))
            if len(names) < 2:
                raise EvaluationError(
                    f"building {b!r} has runs {names}; the split by run needs two runs"
                )
            first |= runs == names[0]
            second |= runs == names[1]
        return [FrameSplit(protocol, 0, "run0->run1", np.flatnonzero(first),
                           np.flatnonzero(second))]  # fmt: skip
    if protocol == "lobo":
        return [
            FrameSplit(protocol, k, f"without-{b}", np.flatnonzero(building != b),
                       np.flatnonzero(building == b))
            for k, b in enumerate(np.unique(building))
        ]  # fmt: skip
    raise EvaluationError(f"unknown protocol {protocol!r}; expected one of {list(RGBD_PROTOCOLS)}")


@dataclass(frozen=True)
class FrameFit:
    """What one fit on a split produced: predicted codes (into the experiment's classes) per
    column key, and the fit's wall time (s)."""

    theta: int
    split: FrameSplit
    model: str  # "dbmm" or "recommended"
    predictions: dict[str, np.ndarray]
    fit_seconds: float


def _fit_split(
    model_name: str,
    role: str,
    params: Mapping[str, Any],
    seed: int,
    X: np.ndarray,
    y: np.ndarray,
    runs: np.ndarray,
    theta: int,
    split: FrameSplit,
) -> FrameFit:
    from placelab.models import make_model

    model = make_model(model_name, random_state=seed + split.index, **dict(params))
    t = time.perf_counter()
    tr, te = split.train, split.test
    try:
        model.fit(X[tr], y[tr], runs=runs[tr])
    except ValueError as exc:  # e.g. too few frames of a class for the calibration folds
        raise EvaluationError(
            f"theta={theta}, split {split.id}: fitting {model_name!r} on {tr.size} frames "
            f"(per class {np.bincount(y[tr]).tolist()}) failed: {exc}"
        ) from exc
    seconds = time.perf_counter() - t
    Xt, rt = X[te], runs[te]
    preds: dict[str, np.ndarray] = {role: np.asarray(model.predict(Xt, runs=rt))}
    if role == "dbmm":
        classes = np.asarray(model.classes_)
        members = model.base_proba(Xt)
        for col, name in zip(("svm", "ann"), members, strict=False):
            preds[col] = classes[np.argmax(members[name], axis=1)]
        preds["mixture"] = classes[np.argmax(model.mixture_proba(Xt), axis=1)]
    return FrameFit(theta, split, role, preds, seconds)


# ---- results ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class RGBDCell:
    """One table cell: the metrics of one column over a protocol's splits at one theta."""

    protocol: str
    theta: int
    column: str
    n_features: int
    metrics: AggregateMetrics
    per_split: tuple[Metrics, ...]
    fit_seconds: float  # mean over the splits of the fit that produced the column


@dataclass
class RGBDResult:
    """Everything an RGB-D report shows."""

    experiment: RGBDExperiment
    class_names: tuple[str, ...]
    class_counts: dict[str, int]
    n_frames: int
    n_unlabelled: int
    buildings: tuple[str, ...]
    cells: list[RGBDCell]
    n_features: dict[int, int]
    seconds: dict[str, float]
    examples: FrameSet | None = None

    def cell(self, protocol: str, theta: int, column: str) -> RGBDCell:
        for c in self.cells:
            if (c.protocol, c.theta, c.column) == (protocol, theta, column):
                return c
        raise KeyError((protocol, theta, column))


def run_rgbd_experiment(
    exp: RGBDExperiment,
    *,
    frames: FrameSet | None = None,
    n_jobs: int = 1,
    progress: Progress | None = None,
) -> RGBDResult:
    """Simulate (or take) the frames, compute the LBP features once per theta, fit DBMM and the
    recommended model on every split of every protocol (in parallel, ``n_jobs`` as joblib) and
    aggregate the metrics per (protocol, theta, column).

    ``frames``: the experiment's frames instead of ``simulate_rgbd`` (runs named
    ``"<building>/<run>"``); unlabelled frames are counted and left out.
    """
    from placelab.features import lbp_features
    from placelab.scan import FrameSet

    t0 = time.perf_counter()
    if frames is None:
        from placelab.sim import simulate_rgbd

        data = simulate_rgbd(
            exp.buildings, seed=exp.seed, frames_per_run=exp.frames_per_run, size=exp.size
        )
        frames = FrameSet.concat(data.values())
    t_sim = time.perf_counter() - t0
    labelled = np.flatnonzero(frames.labels >= 0)
    n_unlabelled = len(frames) - labelled.size
    fs = frames.select(labelled)
    names = tuple(fs.class_names)
    y = np.asarray(fs.labels, dtype=np.int64)
    runs = np.asarray(fs.runs, dtype=str)
    splits = [
        s
        for p in exp.protocols
        for s in frame_splits(p, fs, repetitions=exp.repetitions, seed=exp.seed)
    ]
    roles = (("dbmm", exp.dbmm_model), ("recommended", exp.recommended_model))
    t1 = time.perf_counter()
    feats = {t: lbp_features(fs, exp.lbp_config(t)) for t in exp.thetas}
    t_feat = time.perf_counter() - t1
    prog = progress
    if prog is not None:
        prog.start(len(feats) * len(splits) * len(roles))
    tasks = (
        delayed(_fit_split)(model, role, exp.model_params, exp.seed, X, y, runs, t, s)
        for t, X in feats.items()
        for s in splits
        for role, model in roles
    )
    t2 = time.perf_counter()
    fits: list[FrameFit] = []
    for fit in Parallel(n_jobs=n_jobs, return_as="generator")(tasks):
        fits.append(fit)
        if prog is not None:
            prog.step(f"theta={fit.theta} {fit.split.id}: fitted {fit.model}")
    t_fit = time.perf_counter() - t2
    cells = []
    for p in exp.protocols:
        for t in exp.thetas:
            for col in RGBD_COLUMNS:
                got = [
                    (f, f.predictions[col])
                    for f in fits
                    if f.split.protocol == p and f.theta == t and col in f.predictions
                ]
                if not got:
                    continue
                per = tuple(classification_metrics(y[f.split.test], yp, names) for f, yp in got)
                cells.append(
                    RGBDCell(p, t, col, feats[t].shape[1], aggregate_metrics(per), per,
                             float(np.mean([f.fit_seconds for f, _ in got])))
                )  # fmt: skip
    return RGBDResult(
        experiment=exp,
        class_names=names,
        class_counts={c: int((y == k).sum()) for k, c in enumerate(names)},
        n_frames=len(fs),
        n_unlabelled=int(n_unlabelled),
        buildings=tuple(dict.fromkeys(r.rsplit("/", 1)[0] for r in runs)),
        cells=cells,
        n_features={t: int(X.shape[1]) for t, X in feats.items()},
        seconds={
            "data": t_sim,
            "features": t_feat,
            "fits": t_fit,
            "total": time.perf_counter() - t0,
        },
        examples=_examples(fs),
    )


def _examples(fs: FrameSet) -> FrameSet:
    """One frame per class (the middle one of the class's frames) for the example figure."""
    idx = []
    for k in range(len(fs.class_names)):
        rows = np.flatnonzero(fs.labels == k)
        if rows.size:
            idx.append(int(rows[rows.size // 2]))
    return fs.select(np.asarray(idx, dtype=np.int64))


# ---- report -----------------------------------------------------------------------------------
def plot_rgbd_examples(frames: FrameSet, path: Path, *, P: int = 8, R: float = 1.0) -> Path:
    """A figure of frames with their LBP images: one row per frame (grey, depth in m, LBP codes
    of the grey image, LBP codes of the depth image as the features see it)."""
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


def rgbd_tables_markdown(res: RGBDResult, metric: str = "accuracy") -> str:
    """One markdown table per protocol: rows theta, columns :data:`RGBD_COLUMNS`, cells
    ``mean ± std`` of ``metric`` (percent) over the protocol's splits."""
    exp = res.experiment
    cols = [c for c in RGBD_COLUMNS if any(x.column == c for x in res.cells)]
    heads = [RGBD_COLUMNS[c] + (f" ({exp.recommended_model})" if c == "recommended" else "")
             for c in cols]  # fmt: skip
    lines: list[str] = []
    for p in exp.protocols:
        reps = next(x.metrics.repetitions for x in res.cells if x.protocol == p)
        lines += [f"**{RGBD_PROTOCOLS[p]}** (x{reps}; {metric.replace('_', '-')} %, mean ± std)",
                  "", "| theta | features | " + " | ".join(heads) + " |",
                  "|---|---|" + "---|" * len(cols)]  # fmt: skip
        for t in exp.thetas:
            cells = [format_cell(res.cell(p, t, c).metrics.stat(metric), reps) for c in cols]
            lines.append(f"| {t} | {res.n_features[t]} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def write_rgbd_report(
    res: RGBDResult, out: str | Path, *, figures: bool = True, command: Sequence[str] = ()
) -> Path:
    """Write ``report.md``, ``results.json`` and ``figures/<name>/examples.png`` to ``out``;
    returns the report.md path. The RGB-D section is separate from the laser report's (it has
    other protocols and columns)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    exp = res.experiment
    fig_rel = f"figures/{exp.name}/examples.png"
    if figures and res.examples is not None and len(res.examples):
        lbp = exp.lbp_config(exp.thetas[0])
        plot_rgbd_examples(res.examples, out / fig_rel, P=lbp.P, R=lbp.R)
    counts = ", ".join(f"{c} {n}" for c, n in res.class_counts.items())
    md = [
        f"# {exp.title}",
        "",
        f"Command: `{' '.join(command)}`" if command else "",
        "",
        "## RGB-D: Table VI analogue of Premebida et al. (IROS 2015)",
        "",
        exp.description,
        "",
        f"Data: {res.n_frames} labelled frames ({res.n_unlabelled} unlabelled left out) from "
        f"{len(res.buildings)} simulated buildings ({', '.join(res.buildings)}; "
        f"`simulate_rgbd(seed={exp.seed}, frames_per_run={exp.frames_per_run})`, "
        f"{exp.size[0]} x {exp.size[1]}); classes: {counts}.",
        "",
        f"Models: DBMM = `{exp.dbmm_model}`; SVM and ANN are its two fitted members alone "
        f"(arg-max), mixture (T=0) their entropy-weighted mixture without the temporal term; "
        f"learned DBMM = `{exp.recommended_model}` (its own decision rule). Parameters set on "
        f"both: {exp.model_params or 'none'}.",
        "",
        f"The paper's Table VI (its own Kinect data, random splits): DBMM {PAPER_DBMM}.",
        "",
        "**Read the random split with care**: it splits at frame level, so each test frame's "
        "neighbours in time (near-copies) are in the training set. The split by run and leave "
        "one building out do not leak that way; leave one building out is the generalisation "
        "to a new building.",
        "",
        rgbd_tables_markdown(res, "accuracy"),
        "Average F-measure (F-bar) of the same predictions:",
        "",
        rgbd_tables_markdown(res, "f_bar"),
        f"Time: data {res.seconds['data']:.0f} s, features {res.seconds['features']:.0f} s, "
        f"fits {res.seconds['fits']:.0f} s, total {res.seconds['total']:.0f} s.",
        "",
    ]
    if figures and (out / fig_rel).exists():
        md += ["Example frames (one per class) with their LBP code images:", "",
               f"![examples]({fig_rel})", ""]  # fmt: skip
    report = out / "report.md"
    report.write_text(paper_names("\n".join(md)), encoding="utf-8")
    results = {
        "kind": RGBD_KIND,
        "experiment": exp.to_dict(),
        "versions": versions(),
        "command": list(command),
        "data": {"n_frames": res.n_frames, "n_unlabelled": res.n_unlabelled,
                 "class_counts": res.class_counts, "buildings": list(res.buildings)},
        "n_features": {str(t): n for t, n in res.n_features.items()},
        "seconds": res.seconds,
        "paper": {"dbmm_accuracy": PAPER_DBMM},
        "cells": [
            {"protocol": c.protocol, "theta": c.theta, "column": c.column,
             "label": RGBD_COLUMNS[c.column], "n_features": c.n_features,
             "fit_seconds": c.fit_seconds, "metrics": c.metrics.to_dict(),
             "per_split": [m.to_dict() for m in c.per_split]}
            for c in res.cells
        ],
    }  # fmt: skip
    (out / "results.json").write_text(
        json.dumps(json_safe(results), indent=1, default=json_default), encoding="utf-8"
    )
    return report
