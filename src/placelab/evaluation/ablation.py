"""Ablation tables: one row per variant of a transfer table (``variants = [...]``).

A variant changes one thing about how the training data is made or used (a realism part of
the simulator off, another range cap, another training source, adaptation to the test log);
the runner fits every method of the table once per variant (split
``<variant>:<train source>-><test building>``). The rows here put, for each test building and
method, the variants below each other: F-bar and its difference to the first variant (the
reference), the domain score of the variant's training scans against the test scans (when
the table asks for it), per-class recall and accuracy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from placelab.evaluation.metrics import Stat

if TYPE_CHECKING:
    from placelab.evaluation.results import ExperimentResult, TableResult

#: Figure kind of ``[[tables]].figures`` drawn here.
ABLATION_FIGURE = "ablation"


@dataclass(frozen=True)
class AblationRow:
    """One variant x method x test building of an ablation table (percent; AUC in [0, 1]).

    Attributes
    ----------
    variant, label : str
        The variant's id and row name.
    method, method_label : str
        The method key and its display label.
    split : str
        The split id.
    test : str
        The test building.
    train_scans : int
        Scans of the variant's training data (repetition 0).
    f_bar, accuracy : Stat
        Over repetitions.
    delta_f_bar : float
        ``f_bar.mean`` minus that of the table's first variant (same method and test
        building); 0 for the first variant itself.
    domain_auc : Stat or None
        The domain score of the split (None: the table has no ``domain_score``).
    recall : dict of str to Stat
        Class -> recall, for the classes of the test data.
    """

    variant: str
    label: str
    method: str
    method_label: str
    split: str
    test: str
    train_scans: int
    f_bar: Stat
    delta_f_bar: float
    domain_auc: Stat | None
    recall: dict[str, Stat]
    accuracy: Stat

    def to_dict(self) -> dict[str, Any]:
        return {
            "variant": self.variant,
            "label": self.label,
            "method": self.method,
            "method_label": self.method_label,
            "split": self.split,
            "test": self.test,
            "train_scans": self.train_scans,
            "f_bar": self.f_bar.to_dict(),
            "delta_f_bar": self.delta_f_bar,
            "domain_auc": None if self.domain_auc is None else self.domain_auc.to_dict(),
            "recall": {c: s.to_dict() for c, s in self.recall.items()},
            "accuracy": self.accuracy.to_dict(),
        }


def _test_classes(res: ExperimentResult, t: TableResult) -> list[str]:
    """Classes with test scans, in the order of the first cell's class list."""
    names: list[str] = []
    for c in t.cells.values():
        for cname in c.class_names:
            pc = c.per_class.get(cname)
            if cname not in names and pc is not None and math.isfinite(pc.recall.mean):
                names.append(cname)
    return names


def ablation_rows(res: ExperimentResult, t: TableResult) -> list[AblationRow]:
    """The rows of an ablation table: per test building and method, one per variant in the
    table's order (the first is the reference of ``delta_f_bar``)."""
    if not t.spec.variants:
        return []
    classes = _test_classes(res, t)
    summary = res.data_summary.variants
    exp = res.experiment
    rows: list[AblationRow] = []
    tests = list(dict.fromkeys(res.test_meta[s].building for s in t.splits))
    for test in tests:
        for m in t.methods:
            ref: float | None = None
            for vid in t.spec.variants:
                split = next(
                    (
                        s
                        for s in t.splits
                        if t.variant_of.get(s) == vid and res.test_meta[s].building == test
                    ),
                    None,
                )
                if split is None or (split, m) not in t.cells:
                    continue
                c = t.cells[(split, m)]
                ref = c.f_bar.mean if ref is None else ref
                rows.append(
                    AblationRow(
                        variant=vid,
                        label=exp.variants[vid].display,
                        method=m,
                        method_label=res.labels.get(m, m),
                        split=split,
                        test=test,
                        train_scans=sum(b.scans for b in summary.get(vid, {}).values()),
                        f_bar=c.f_bar,
                        delta_f_bar=c.f_bar.mean - ref,
                        domain_auc=t.domain.get(split),
                        recall={k: c.per_class[k].recall for k in classes if k in c.per_class},
                        accuracy=c.accuracy,
                    )
                )
    return rows


def _fmt(stat: Stat | None, reps: int, digits: int = 1) -> str:
    if stat is None or not math.isfinite(stat.mean):
        return "-"
    if reps > 1:
        return f"{stat.mean:.{digits}f} ± {stat.std:.{digits}f}"
    return f"{stat.mean:.{digits}f}"


def ablation_markdown(res: ExperimentResult, t: TableResult) -> str:
    """One markdown table per test building and method: a row per variant."""
    rows = ablation_rows(res, t)
    reps = res.experiment.repetitions
    classes = _test_classes(res, t)
    domain = t.spec.domain_score
    parts = []
    groups = list(dict.fromkeys((r.test, r.method) for r in rows))
    for test, m in groups:
        mine = [r for r in rows if (r.test, r.method) == (test, m)]
        heads = ["variant", "train scans", "**F-bar**", "Δ F-bar"]
        heads += ["domain AUC"] if domain else []
        heads += [f"Re {c}" for c in classes] + ["accuracy"]
        lines = [
            f"{mine[0].method_label}, test `{test}`:",
            "",
            "| " + " | ".join(heads) + " |",
            "|---|" + "---:|" * (len(heads) - 1),
        ]
        for r in mine:
            cells = [r.label, str(r.train_scans), _fmt(r.f_bar, reps), f"{r.delta_f_bar:+.1f}"]
            cells += [_fmt(r.domain_auc, reps, 3)] if domain else []
            cells += [_fmt(r.recall.get(c), reps) for c in classes]
            cells.append(_fmt(r.accuracy, reps))
            lines.append("| " + " | ".join(cells) + " |")
        parts.append("\n".join(lines))
    out = "\n\n".join(parts)
    if rows:
        first = res.experiment.variants[t.spec.variants[0]].display
        out += f"\n\nΔ F-bar: difference to the first row ({first}), in F-bar points."
        if domain:
            out += (
                " Domain AUC: cross-validated ROC AUC of a classifier (gradient-boosted trees, "
                "5 folds) telling the row's training scans from the test scans by their 50 "
                "features (0.5 = indistinguishable, 1 = every scan gives away its domain); "
                "no label is used."
            )
    return out


def ablation_figure(
    res: ExperimentResult, t: TableResult, fig_dir: Path, rel: Path
) -> list[tuple[str, str]]:
    """``figures = ["ablation"]``: per test building, F-bar of each method per variant (bars)
    and, for ``domain_score`` tables, the domain AUC beside it."""
    from placelab.evaluation.plots import fit_layout, get_pyplot, save_figure
    from placelab.evaluation.results import safe_name

    if ABLATION_FIGURE not in t.spec.figures:
        return []
    rows = ablation_rows(res, t)
    out: list[tuple[str, str]] = []
    plt = get_pyplot()
    for test in dict.fromkeys(r.test for r in rows):
        mine = [r for r in rows if r.test == test]
        variants = list(dict.fromkeys(r.variant for r in mine))
        labels = {r.variant: r.label for r in mine}
        methods = list(dict.fromkeys(r.method_label for r in mine))
        ncols = 2 if t.spec.domain_score else 1
        h = max(2.6, 0.9 + 0.32 * len(variants) * max(1, len(methods)) ** 0.5)
        fig, axes = plt.subplots(1, ncols, figsize=(5.0 * ncols + 2, h), squeeze=False)
        y = np.arange(len(variants))[::-1]
        width = 0.8 / max(1, len(methods))
        cmap = plt.get_cmap("tab10")
        ax = axes[0, 0]
        for i, m in enumerate(methods):
            v = {r.variant: r.f_bar.mean for r in mine if r.method_label == m}
            ax.barh(
                y + ((len(methods) - 1) / 2 - i) * width,
                [v.get(k, np.nan) for k in variants],
                width,
                label=m,
                color=cmap(i % 10),
            )
        ax.set_yticks(y, [labels[k] for k in variants], fontsize=8)
        ax.set_xlim(0, 100)
        ax.set_xlabel("F-bar [%]")
        ax.grid(axis="x", alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
        if t.spec.domain_score:
            ax2 = axes[0, 1]
            auc = {r.variant: r.domain_auc.mean for r in mine if r.domain_auc is not None}
            ax2.barh(y, [auc.get(k, np.nan) for k in variants], 0.6, color="0.5")
            ax2.axvline(0.5, color="k", lw=0.8, ls="--")
            ax2.set_yticks(y, [""] * len(variants))
            ax2.set_xlim(0.4, 1.0)
            ax2.set_xlabel("domain AUC (0.5 = no gap)")
            ax2.grid(axis="x", alpha=0.3)
        fig.suptitle(f"Table {t.spec.id}: ablation, test {test}", fontsize=10)
        fit_layout(fig)
        name = f"table-{safe_name(t.spec.id)}_ablation_{safe_name(test)}.png"
        path = save_figure(fig, fig_dir / name)
        out.append((f"Ablation on {test}: F-bar per variant", str(rel / path.name)))
    return out


def domain_rows(t: TableResult) -> Sequence[tuple[str, Stat]]:
    """``(split, domain AUC)`` of a ``domain_score`` table, in split order."""
    return [(s, t.domain[s]) for s in t.splits if s in t.domain]
