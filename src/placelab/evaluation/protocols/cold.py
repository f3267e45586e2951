"""The COLD protocols (the DBMM paper's Figs. 3 and 4), the tables behind their figures, the
figures and their report section.

Buildings are COLD sequence families (``seq1`` = portion A Standard path, ``seq2`` = A
Extended, ``seq3`` = B Standard, ``seq4`` = B Extended) whose runs are the COLD sequences
(``seq1_cloudy1``, ...); see :mod:`placelab.evaluation.cold`.

- ``cold-conditions`` (Fig. 3): for every family and every illumination condition, train on
  the condition's first sequence (``seq1_cloudy1``) and test on every other sequence of the
  family; scores per test condition, mean and spread over the test sequences.
- ``cold-paths`` (Fig. 4): train on the first Cloudy sequence of a portion's Standard path,
  test on every sequence of its Extended path, and the reverse; per-class hit rates.

A split's test scans hold several sequences; the tables here break its predictions down by
sequence (``Prediction.runs``), so one fit serves every test sequence.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.experiment import TableSpec
from placelab.evaluation.plots import (
    fit_layout,
    get_pyplot,
    legend_below,
    save_figure,
    set_suptitle,
)
from placelab.evaluation.protocols.base import (
    ScanProtocol,
    Split,
    SplitData,
    protocol_for,
    register_protocol,
)
from placelab.evaluation.protocols.runs import part_split
from placelab.evaluation.results import ExperimentResult, Prediction, TableResult
from placelab.scan import ScanSet

#: Family -> the paper's short name of its path and portion.
FAMILY_TAGS = {"seq1": "StdA", "seq2": "ExtA", "seq3": "StdB", "seq4": "ExtB"}
#: Standard family -> Extended family of the same portion.
PATH_PAIRS = (("seq1", "seq2"), ("seq3", "seq4"))
#: Fig. 4's classes: name -> the nine classes it pools (a hit = the exact class predicted).
FIG4_CLASSES: dict[str, tuple[str, ...]] = {
    "corridor": ("corridor",),
    "person office": ("one_person_office", "two_person_office"),
    "printer area": ("printer_area",),
    "toilet": ("bathroom",),
}


def _condition(run: str) -> str:
    from placelab.io import parse_sequence_name

    seq = parse_sequence_name(run)
    return seq.condition if seq else run


def _first_of(s: ScanSet, condition: str) -> str | None:
    from placelab.io import parse_sequence_name

    runs = [r for r in s.run_names if _condition(r) == condition]
    runs.sort(key=lambda r: (getattr(parse_sequence_name(r), "index", None) or 0, r))
    return runs[0] if runs else None


def cold_split_parts(
    protocol: str, data: Mapping[str, ScanSet]
) -> list[tuple[str, str, str, ScanSet, ScanSet]]:
    """``(split id, train building, test building, train scans, test scans)`` per split of
    the COLD protocol named ``protocol``."""
    return _cold(protocol).parts(data)


def _runs(s: ScanSet, runs: list[str]) -> ScanSet:
    return s.select(np.isin(s.runs, runs))


@dataclass(frozen=True)
class Cell:
    """Mean, sample std and count of a rate (%) over test sequences."""

    mean: float | None
    std: float | None
    n: int

    def to_dict(self) -> dict[str, Any]:
        return {"mean": self.mean, "std": self.std, "n": self.n}

    def text(self) -> str:
        """``mean ± std (n=N)``, ``-`` without a value."""
        if self.mean is None:
            return "-"
        return f"{self.mean:.1f} ± {self.std:.1f} (n={self.n})"


@dataclass(frozen=True)
class ConditionRow:
    """A row of Fig. 3's table: the hit rate of one method trained on one sequence of a
    family, over the family's other sequences of one test condition."""

    family: str
    #: the paper's short name of the family (``StdA``, ...)
    tag: str
    train: str
    train_condition: str
    test_condition: str
    #: method key, ``"best"`` for the best single SVM of each split
    method: str
    label: str
    hit_rate: Cell

    def to_dict(self) -> dict[str, Any]:
        return {
            "family": self.family, "tag": self.tag, "train": self.train,
            "train_condition": self.train_condition, "test_condition": self.test_condition,
            "method": self.method, "label": self.label, "hit_rate": self.hit_rate.to_dict(),
        }  # fmt: skip


@dataclass(frozen=True)
class PathRow:
    """A row of Fig. 4's table: the hit rate of one method on one class (of
    :data:`FIG4_CLASSES`, or ``overall``) between the Standard and the Extended path."""

    split: str
    train: str
    train_family: str
    test_family: str
    method: str
    label: str
    class_name: str
    hit_rate: Cell

    def to_dict(self) -> dict[str, Any]:
        return {
            "split": self.split, "train": self.train, "train_family": self.train_family,
            "test_family": self.test_family, "method": self.method, "label": self.label,
            "class": self.class_name, "hit_rate": self.hit_rate.to_dict(),
        }  # fmt: skip


def _stat(v: list[float]) -> Cell:
    if not v:
        return Cell(None, None, 0)
    a = np.asarray(v)
    return Cell(float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else 0.0, int(a.size))


def _hit_rates(p: Prediction, classes: tuple[str, ...] | None = None) -> dict[str, float]:
    """Hit rate (%) per test sequence (of scans whose true class is in ``classes``)."""
    out: dict[str, float] = {}
    names = np.asarray(p.class_names, dtype=object)
    lab = p.y_true >= 0
    if classes is not None:
        lab &= np.isin(names[np.maximum(p.y_true, 0)], classes)
    for run in dict.fromkeys(p.runs.tolist()):
        m = lab & (p.runs == run)
        if m.any():
            out[str(run)] = 100.0 * float(np.mean(p.y_pred[m] == p.y_true[m]))
    return out


def shown_methods(t: TableResult) -> list[tuple[str, str]]:
    """``(role, method key)``: ``dbmm`` (wide bars), ``best`` (best SVM), then the rest."""
    out: list[tuple[str, str]] = []
    for m in t.methods:
        if ":" in m:  # DBMM parts
            continue
        out.append(("dbmm" if m == "dbmm" else "method", m))
    if t.best:
        out.append(("best", "best"))
    return out


def _pred(
    res: ExperimentResult, t: TableResult, split: str, method: str, rep: int
) -> Prediction | None:
    key = t.best.get(split) if method == "best" else method
    return None if key is None else res.predictions.get((split, key, rep))


def conditions_table(res: ExperimentResult, t: TableResult) -> list[ConditionRow]:
    """Fig. 3's numbers: one row per (family, training sequence, test condition, method)."""
    rows: list[ConditionRow] = []
    for split in t.splits:
        train, fam = split.split("->")
        for _role, m in shown_methods(t):
            per: dict[str, list[float]] = {}
            for rep in range(res.experiment.repetitions):
                p = _pred(res, t, split, m, rep)
                if p is None:
                    continue
                for run, rate in _hit_rates(p).items():
                    per.setdefault(_condition(run), []).append(rate)
            for cond, v in per.items():
                rows.append(
                    ConditionRow(
                        family=fam, tag=FAMILY_TAGS.get(fam, fam), train=train,
                        train_condition=_condition(train), test_condition=cond, method=m,
                        label=_label(res, split, m), hit_rate=_stat(v),
                    )
                )  # fmt: skip
    return rows


def paths_table(res: ExperimentResult, t: TableResult) -> list[PathRow]:
    """Fig. 4's numbers: one row per (split, method, class) plus ``overall``."""
    rows: list[PathRow] = []
    for split in t.splits:
        train, fam = split.split("->")
        for _role, m in shown_methods(t):
            for cname, members in [*FIG4_CLASSES.items(), ("overall", None)]:
                v: list[float] = []
                for rep in range(res.experiment.repetitions):
                    p = _pred(res, t, split, m, rep)
                    if p is not None:
                        v += list(_hit_rates(p, members).values())
                rows.append(
                    PathRow(
                        split=split, train=train,
                        train_family=FAMILY_TAGS.get(train.split("_")[0], train),
                        test_family=FAMILY_TAGS.get(fam, fam), method=m,
                        label=_label(res, split, m), class_name=cname, hit_rate=_stat(v),
                    )
                )  # fmt: skip
    return rows


def _label(res: ExperimentResult, split: str, m: str) -> str:
    if m == "best":
        return "best SVM"
    return res.labels.get(m, m)


def _pooled(res: ExperimentResult) -> str:
    reps = res.experiment.repetitions
    return "the test sequences" + (f" and {reps} repetitions" if reps > 1 else "")


class _ColdProtocol(ScanProtocol):
    """A COLD protocol: splits over the sequences of the families, a table of per-sequence
    hit rates (records), its markdown and its figure."""

    takes_variants = False

    @abstractmethod
    def parts(self, data: Mapping[str, ScanSet]) -> list[tuple[str, str, str, ScanSet, ScanSet]]:
        """``(split id, train building, test building, train scans, test scans)``."""

    def splits(self, table: TableSpec, data: SplitData) -> list[Split]:
        parts = self.parts(data.data)
        if not parts:
            raise EvaluationError(
                f"protocol {self.name!r}: no split in the data (buildings {list(data.data)}); "
                "expected COLD sequence families seq1..seq4 with runs named as COLD names them"
            )
        return [part_split(data, i, a, b, tr, te) for i, a, b, tr, te in parts]

    def tables_json(self, res: ExperimentResult, t: TableResult) -> dict[str, Any]:
        return {"cold": [r.to_dict() for r in self.tables(res, t)]}


@register_protocol
class ColdConditions(_ColdProtocol):
    """Fig. 3: per family and illumination condition, train on the condition's first
    sequence, test on every other sequence of the family."""

    name = "cold-conditions"
    text = (
        "per COLD sequence family, train on the first sequence of one illumination condition, "
        "test on every other sequence of the family; hit rate per test condition, mean "
        "± std over the test sequences"
    )
    figures = ("cold-conditions",)

    def parts(self, data: Mapping[str, ScanSet]) -> list[tuple[str, str, str, ScanSet, ScanSet]]:
        out = []
        for b, s in data.items():
            conds = list(dict.fromkeys(_condition(r) for r in s.run_names))
            for c in conds:
                tr = _first_of(s, c)
                rest = [r for r in s.run_names if r != tr]
                if tr is None or not rest:
                    continue
                out.append((f"{tr}->{b}", b, b, s.by_run(tr), _runs(s, rest)))
        return out

    def tables(self, res: ExperimentResult, t: TableResult) -> tuple[ConditionRow, ...]:
        return tuple(conditions_table(res, t))

    def markdown(self, res: ExperimentResult, t: TableResult) -> str:
        rows = self.tables(res, t)
        if not rows:
            return ""
        methods = list(dict.fromkeys(r.label for r in rows))
        conds = list(dict.fromkeys(r.test_condition for r in rows))
        head = ["path/portion", "trained on", "tested on", *methods]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        by = {(r.train, r.test_condition, r.label): r.hit_rate for r in rows}
        for train in dict.fromkeys(r.train for r in rows):
            tag = next(r.tag for r in rows if r.train == train)
            for c in conds:
                cells = [by.get((train, c, m)) for m in methods]
                if all(x is None for x in cells):
                    continue
                lines.append(
                    f"| {tag} | {train} | {c} | "
                    + " | ".join("-" if x is None else x.text() for x in cells)
                    + " |"
                )
        avg = _averages(rows, methods)
        lines.append(
            "| all | | average of the cells | "
            + " | ".join(f"{avg[m]:.2f}" if m in avg else "-" for m in methods)
            + " |"
        )
        return (
            "Hit rate (%) per test condition (Fig. 3 analogue); mean ± sample std over the "
            "test sequences of that condition (the training sequence excluded).\n\n"
            + "\n".join(lines)
        )

    def draw(
        self, res: ExperimentResult, t: TableResult, fig_dir: Path, rel: Path
    ) -> list[tuple[str, str]]:
        if "cold-conditions" not in t.spec.figures:
            return []
        name = f"table-{t.spec.id}_cold-conditions.png"
        title = (
            f"Table {t.spec.id} (Fig. 3 analogue): hit rate per test condition, grouped by the "
            f"training sequence; bar = mean over {_pooled(res)} of that condition, whisker = "
            f"std (the training sequence excluded)"
        )
        _fig_conditions(list(self.tables(res, t)), fig_dir / name, title=title)
        return [("hit rate per test condition, grouped by training condition", str(rel / name))]


@register_protocol
class ColdPaths(_ColdProtocol):
    """Fig. 4: train on the first Cloudy sequence of a portion's Standard path, test on every
    sequence of its Extended path, and the reverse."""

    name = "cold-paths"
    text = (
        "train on the first Cloudy sequence of a portion's Standard path, test on every "
        "sequence of its Extended path, and the reverse; per-class hit rate, mean ± std over "
        "the test sequences"
    )
    figures = ("cold-paths",)

    def parts(self, data: Mapping[str, ScanSet]) -> list[tuple[str, str, str, ScanSet, ScanSet]]:
        out = []
        for std, ext in PATH_PAIRS:
            if std not in data or ext not in data:
                continue
            for a, b in ((std, ext), (ext, std)):
                tr = _first_of(data[a], "cloudy") or data[a].run_names[0]
                out.append((f"{tr}->{b}", a, b, data[a].by_run(tr), data[b]))
        return out

    def tables(self, res: ExperimentResult, t: TableResult) -> tuple[PathRow, ...]:
        return tuple(paths_table(res, t))

    def markdown(self, res: ExperimentResult, t: TableResult) -> str:
        rows = self.tables(res, t)
        if not rows:
            return ""
        methods = list(dict.fromkeys(r.label for r in rows))
        classes = list(dict.fromkeys(r.class_name for r in rows))
        head = ["trained on", "tested on", "class", *methods]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        by = {(r.split, r.class_name, r.label): r.hit_rate for r in rows}
        for split in dict.fromkeys(r.split for r in rows):
            r0 = next(r for r in rows if r.split == split)
            for c in classes:
                cells = [by.get((split, c, m)) for m in methods]
                lines.append(
                    f"| {r0.train_family} ({r0.train}) | {r0.test_family} | {c} | "
                    + " | ".join("-" if x is None else x.text() for x in cells)
                    + " |"
                )
        return (
            "Per-class hit rate (%) between the Standard and the Extended path (Fig. 4 "
            "analogue); mean ± std over the test sequences; '-' = the class is not in the test "
            "sequences. 'person office' pools the 1- and 2-person offices (a hit is the exact "
            "class).\n\n" + "\n".join(lines)
        )

    def draw(
        self, res: ExperimentResult, t: TableResult, fig_dir: Path, rel: Path
    ) -> list[tuple[str, str]]:
        if "cold-paths" not in t.spec.figures:
            return []
        name = f"table-{t.spec.id}_cold-paths.png"
        title = (
            f"Table {t.spec.id} (Fig. 4 analogue): per-class hit rate between the Standard and "
            f"the Extended path; bar = mean over {_pooled(res)}, whisker = std; classes absent "
            f"from a panel's test sequences have no bars"
        )
        _fig_paths(list(self.tables(res, t)), fig_dir / name, title=title)
        return [("per-class hit rate, Standard <-> Extended path", str(rel / name))]


def _cold(protocol: str) -> _ColdProtocol:
    p = protocol_for(protocol)
    if not isinstance(p, _ColdProtocol):
        raise EvaluationError(f"protocol {protocol!r} is not a COLD protocol")
    return p


_COND_COLOURS = {"cloudy": "#7f9fbf", "night": "#3b3b6d", "sunny": "#e0b040"}


def _averages(rows: tuple[ConditionRow, ...], methods: list[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for m in methods:
        v = [r.hit_rate.mean for r in rows if r.label == m and r.hit_rate.mean is not None]
        if v:
            out[m] = float(np.mean(v))
    return out


def _fig_conditions(rows: list[ConditionRow], png: Path, *, title: str = "") -> None:
    """Fig. 3 analogue: a panel per path/portion; groups = training condition, bars = test
    condition; DBMM wide, best SVM narrow inside it, other methods (the recommended model)
    hatched beside."""
    plt = get_pyplot()
    fams = list(dict.fromkeys(r.family for r in rows))
    fig, axes = plt.subplots(1, len(fams), figsize=(4.2 * len(fams), 3.8), squeeze=False)
    for ax, fam in zip(axes[0], fams, strict=True):
        fr = [r for r in rows if r.family == fam]
        trains = list(dict.fromkeys(r.train for r in fr))
        # the same condition order in every panel (colours tell the condition)
        conds = [c for c in _COND_COLOURS if any(r.test_condition == c for r in fr)]
        conds += sorted({r.test_condition for r in fr} - set(conds))
        others = list(dict.fromkeys(r.method for r in fr if r.method not in ("dbmm", "best")))
        width = 0.8 / len(conds)
        for gi, train in enumerate(trains):
            for ci, c in enumerate(conds):
                x = gi + (ci - (len(conds) - 1) / 2) * width
                get = {
                    r.method: r.hit_rate for r in fr if r.train == train and r.test_condition == c
                }
                col = _COND_COLOURS.get(c, "grey")
                w_main = width * (0.6 if others else 0.9)
                xm = x - (width * 0.2 if others else 0.0)
                d = get.get("dbmm")
                if d and d.mean is not None:
                    lab = f"DBMM, test {c}" if gi == 0 else None
                    ax.bar(xm, d.mean, w_main, color=col, edgecolor="k", lw=0.5,
                           yerr=d.std, capsize=2, label=lab)  # fmt: skip
                b = get.get("best")
                if b and b.mean is not None:
                    ax.bar(xm, b.mean, w_main * 0.35, color="white", edgecolor="k", lw=0.6,
                           yerr=b.std, capsize=1.5, error_kw={"ecolor": "0.4"},
                           label="best SVM" if gi == 0 and ci == 0 else None)  # fmt: skip
                for k, m in enumerate(others):
                    o = get.get(m)
                    if o and o.mean is not None:
                        lab = next(r.label for r in fr if r.method == m)
                        ax.bar(x + width * 0.3 + k * 0.02, o.mean, width * 0.25, color=col,
                               hatch="///", edgecolor="k", lw=0.5,
                               label=lab if gi == 0 and ci == 0 else None)  # fmt: skip
        ax.set_xticks(range(len(trains)))
        ax.set_xticklabels([f"train\n{t.split('_', 1)[1]}" for t in trains], fontsize=8)
        ax.set_ylim(0, 100)
        ax.set_title(FAMILY_TAGS.get(fam, fam))
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].set_ylabel("hit rate (%)")
    set_suptitle(fig, title)
    fit_layout(fig)
    legend_below(fig, list(axes[0]), max_cols=4)
    save_figure(fig, png, dpi=110)


def _fig_paths(rows: list[PathRow], png: Path, *, title: str = "") -> None:
    """Fig. 4 analogue: a panel per split (Std->Ext, Ext->Std per portion), bars = methods
    per class."""
    plt = get_pyplot()
    splits = list(dict.fromkeys(r.split for r in rows))
    methods = list(dict.fromkeys(r.method for r in rows))
    fig, axes = plt.subplots(1, len(splits), figsize=(3.8 * len(splits), 3.6), squeeze=False)
    colours = ["#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3"]
    width = 0.8 / max(len(methods), 1)
    for ax, split in zip(axes[0], splits, strict=True):
        sr = [r for r in rows if r.split == split]
        classes = [  # a class without test scans in this panel gets no slot
            c for c in FIG4_CLASSES
            if any(r.class_name == c and r.hit_rate.mean is not None for r in sr)
        ]  # fmt: skip
        for k, m in enumerate(methods):
            vals = []
            errs = []
            for c in classes:
                h = next((r.hit_rate for r in sr if r.method == m and r.class_name == c), None)
                vals.append(np.nan if h is None or h.mean is None else h.mean)
                errs.append(0.0 if h is None or h.std is None else h.std)
            lab = next(r.label for r in sr if r.method == m)
            ax.bar(np.arange(len(classes)) + (k - (len(methods) - 1) / 2) * width, vals, width,
                   yerr=errs, capsize=2, color=colours[k % len(colours)], label=lab)  # fmt: skip
        r0 = sr[0]
        ax.set_title(f"{r0.train_family} -> {r0.test_family}", fontsize=10)
        ax.set_xticks(range(len(classes)))
        ax.set_xticklabels(classes, rotation=20, fontsize=8)
        ax.set_xlim(-0.6, max(len(classes), 2) - 0.4)  # one class: bars keep their width
        ax.set_ylim(0, 100)
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].set_ylabel("hit rate (%)")
    set_suptitle(fig, title)
    fit_layout(fig)
    legend_below(fig, list(axes[0]), max_cols=5)
    save_figure(fig, png, dpi=110)
