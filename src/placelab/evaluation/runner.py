"""Running an experiment: data -> features -> fit every method on every split -> predictions.

The runner asks each table's protocol (:mod:`placelab.evaluation.protocols`, by the table's
``protocol`` name) for its splits and knows nothing about particular protocols or models: it
calls the injected :class:`Components` (by default the real simulator/readers, feature
extractor and ``placelab.models.make_model``), so tests can run it on tiny fakes. A fit is
shared between tables that ask for the same method on the same split (Table IV reuses Table
III's SVMs).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np
from joblib import Parallel, delayed

from placelab.evaluation.data import is_fixed, layout_summary, load_data
from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.experiment import DataSpec, Experiment, TableSpec
from placelab.evaluation.metrics import (
    AggregateMetrics,
    Stat,
    aggregate_metrics,
)
from placelab.evaluation.protocols import (
    Fit,
    Split,
    SplitData,
    protocol_for,
    variant_train_data,
)
from placelab.evaluation.results import (
    DataSummary,
    ExperimentResult,
    LayoutSummary,
    Prediction,
    SplitInfo,
    TableResult,
)
from placelab.scan import UNLABELED, ScanSet


class Progress(Protocol):
    """Progress hook: ``start(total)`` once, then ``step(description)`` per finished unit."""

    def start(self, total: int) -> None: ...

    def step(self, description: str) -> None: ...


class _NoProgress:
    def start(self, total: int) -> None:
        pass

    def step(self, description: str) -> None:
        pass


def _default_features(scans: ScanSet, config: Mapping[str, Any]) -> np.ndarray:
    from placelab.features import FeatureConfig, extract_features

    return extract_features(scans, FeatureConfig.from_dict(dict(config)) if config else None)


def _default_make_model(name: str, params: Mapping[str, Any], seed: int) -> Any:
    from placelab.models import make_model

    return make_model(name, random_state=seed, **dict(params))


@dataclass
class Components:
    """What the runner calls; defaults are the real packages.

    Attributes
    ----------
    load_data : callable
        ``(data section, seed) -> {building: ScanSet}``.
    extract_features : callable
        ``(scans, feature configuration) -> (M, D)`` features.
    make_model : callable
        ``(preset name, parameters, seed) -> unfitted model``.
    """

    load_data: Callable[[DataSpec, int], dict[str, ScanSet]] = load_data
    extract_features: Callable[[ScanSet, Mapping[str, Any]], np.ndarray] = _default_features
    #: ``(preset name, parameters, seed) -> unfitted model``
    make_model: Callable[[str, Mapping[str, Any], int], Any] = _default_make_model


def _align(train: ScanSet, test: ScanSet) -> tuple[list[str], np.ndarray]:
    """Common class list (training classes first) and the test labels re-coded into it."""
    names = list(train.class_names) + [c for c in test.class_names if c not in train.class_names]
    lut_te = np.array([names.index(c) for c in test.class_names] + [UNLABELED], dtype=np.int64)
    return names, lut_te[np.asarray(test.labels)]


def _count_units(exp: Experiment, planned: list[tuple[TableSpec, list[Split]]]) -> int:
    """Progress units: one per repetition for data and features, one per domain score, one
    per fit and one per (split, method) prediction (the splits of the first repetition)."""
    units = exp.repetitions  # data and features
    fits: dict[tuple[str, str], int] = {}  # shared between tables: counted once
    for t, splits in planned:
        keys = set(t.methods) | set(t.best_of)
        reps = exp.repetitions if protocol_for(t.protocol).repeated else 1
        units += reps * len(splits) * (len(keys) + int(t.domain_score))
        for fit in {(s.fit_key, exp.methods[k].shares_fit_with or k) for s in splits for k in keys}:
            fits[fit] = max(fits.get(fit, 0), reps)
    return units + sum(fits.values())


def run_experiment(
    exp: Experiment,
    *,
    components: Components | None = None,
    progress: Progress | None = None,
    n_jobs: int = 1,
) -> ExperimentResult:
    """Run every table of ``exp`` for every repetition; returns predictions and aggregates.

    Repetition ``r`` uses seed ``exp.seed + r`` for the simulated data. Data that does not
    depend on the seed (files, real logs) is loaded once and the repetitions differ only by
    the models' seeds, if any.

    Parameters
    ----------
    exp : Experiment
        The experiment.
    components : Components or None
        What the runner calls (default: the real packages).
    progress : Progress or None
        Progress hook: ``start(total)`` once, then ``step(description)`` per finished unit.
    n_jobs : int, default=1
        Fits run in parallel through joblib (``1`` in this process, ``-1`` one per core);
        inside ``joblib.parallel_config(backend="dask")`` (see :func:`dask_backend`) they run
        on a Dask cluster. Every fit is seeded, so the results do not depend on where it ran.

    Returns
    -------
    ExperimentResult
        The predictions, the tables' aggregated cells and the data summary.
    """
    comp = components or Components()
    prog = progress or _NoProgress()
    t0 = time.perf_counter()
    predictions: dict[tuple[str, str, int], Prediction] = {}
    splits_of: dict[str, list[str]] = {t.id: [] for t in exp.tables}
    data_summary = DataSummary(data={})
    variant_summary: dict[str, dict[str, LayoutSummary]] = {}
    test_meta: dict[str, SplitInfo] = {}
    cached: dict[str, dict[str, ScanSet]] = {}
    domain: dict[tuple[str, int], float] = {}
    variant_of: dict[str, str] = {}
    started = False
    previous: SplitData | None = None
    # every data section loaded once (no seed): the repetitions see the very same records
    sections = [exp.data, *([exp.train_data] if exp.train_data else [])]
    sections += [v.train_data for v in exp.variants.values()]
    all_fixed = all(is_fixed(d) for d in sections)
    for rep in range(exp.repetitions):
        seed = exp.seed + rep

        def get(spec: DataSpec, tag: str, seed: int = seed) -> dict[str, ScanSet]:
            if is_fixed(spec) and tag in cached:
                return cached[tag]
            d = comp.load_data(spec, seed)
            cached[tag] = d
            return d

        rd = SplitData(exp, get, comp.extract_features, rep)
        if previous is not None and all_fixed:
            rd.keep_computed(previous)  # the same records: their features are computed already
        previous = rd
        data, train_data = rd.data, rd.train_data
        # each table's splits, then its domain scores, table by table (the order of the
        # computations before the protocols were plug-ins: the pinned results depend on it
        # at the last digits)
        planned: list[tuple[TableSpec, list[Split]]] = []
        scored: list[str] = []
        for tspec in exp.tables:
            protocol = protocol_for(tspec.protocol)
            drawn = protocol.splits(tspec, rd) if rep == 0 or protocol.repeated else []
            planned.append((tspec, drawn))
            if tspec.domain_score:
                for split in planned[-1][1]:
                    # splits of one fit have the same scans (variants differing by adapt)
                    if (split.fit_key, rep) not in domain:
                        domain[(split.fit_key, rep)] = _domain_score(split, seed)
                    domain[(split.id, rep)] = domain[(split.fit_key, rep)]
                    scored.append(f"{split.id}: domain score")
        if not started:
            prog.start(_count_units(exp, planned))
            started = True
            summary = protocol_for(exp.tables[0].protocol).summary
            data_summary = DataSummary(
                data={b: summary(s) for b, s in data.items()},
                train_data=None
                if train_data is None
                else {b: summary(s) for b, s in train_data.items()},
            )
        prog.step(f"rep {rep + 1}: data and features")
        for step in scored:
            prog.step(step)
        # plan every (split, method) of this repetition first, so that the fits, the slow
        # part, can run in parallel (locally or on a Dask cluster); predictions follow in order
        plan: list[tuple[TableSpec, Split, str]] = []
        for table, splits in planned:
            if rep == 0:
                splits_of[table.id] = [s.id for s in splits]
                variant_of.update({s.id: s.variant for s in splits if s.variant})
                for v in table.variants:
                    if v not in variant_summary:
                        variant_summary[v] = {
                            b: layout_summary(s)
                            for b, s in variant_train_data(table, rd, v).items()
                        }
            for split in splits:
                if split.id not in test_meta:
                    test_meta[split.id] = protocol_for(table.protocol).split_info(split)
                # best_of methods must run even when the table does not list them
                for key in dict.fromkeys([*table.methods, *table.best_of]):
                    plan.append((table, split, key))
        fitted = _fit_all(comp, exp, plan, seed, n_jobs, prog)
        done: set[tuple[str, str]] = set()
        for table, split, key in plan:
            if (split.id, key) in done:
                prog.step(f"{split.id}: {key} (shared)")
                continue
            done.add((split.id, key))
            m = exp.methods[key]
            names, y_te = _align(split.train, split.test)
            fit = fitted[(split.fit_key, m.shares_fit_with or m.key)]
            predictions.update(
                protocol_for(table.protocol).predict(fit, m, split, rep, names, y_te)
            )
            prog.step(f"{split.id}: {m.display}")
    tables = [_aggregate(t, splits_of[t.id], predictions, exp) for t in exp.tables]
    for t in tables:
        t.variant_of = {k: v for k, v in variant_of.items() if k in t.splits}
        if t.spec.domain_score:
            t.domain = {
                s: _mean([domain[(s, r)] for r in range(exp.repetitions)]) for s in t.splits
            }
    labels = {k: m.display for k, m in exp.methods.items()}
    for p in predictions.values():
        if p.method not in labels:  # DBMM components
            labels[p.method] = f"{labels.get(p.base_method, p.base_method)} {p.component}"
    return ExperimentResult(
        experiment=exp,
        predictions=predictions,
        tables=tables,
        labels=labels,
        data_summary=replace(data_summary, variants=variant_summary),
        seconds=time.perf_counter() - t0,
        test_meta=test_meta,
    )


def _domain_score(split: Split, seed: int) -> float:
    """The domain score of a split: cross-validated AUC of a classifier telling its training
    scans from its test scans by their features (0.5 = no gap; no label is used)."""
    from placelab.evaluation.gap import domain_gap
    from placelab.features import FEATURE_NAMES

    n = split.X_train.shape[1]
    # an injected feature extractor's columns have no names of their own
    names = list(FEATURE_NAMES) if n == len(FEATURE_NAMES) else [f"feature {j}" for j in range(n)]
    try:
        return domain_gap(split.X_train, split.X_test, feature_names=names, random_state=seed).auc
    except EvaluationError as exc:
        raise EvaluationError(f"split {split.id}: domain score: {exc}") from exc


def _fit_all(
    comp: Components,
    exp: Experiment,
    plan: list[tuple[TableSpec, Split, str]],
    seed: int,
    n_jobs: int,
    prog: Progress,
) -> dict[tuple[str, str], Fit]:
    """Fit each classifier the plan needs once per (split, owner of the fit), by the table's
    protocol."""
    jobs: dict[tuple[str, str], tuple[TableSpec, Split]] = {}
    for table, split, key in plan:
        jobs.setdefault((split.fit_key, exp.methods[key].shares_fit_with or key), (table, split))
    # the preset by its name unless the runner was given another model factory
    make = None if comp.make_model is _default_make_model else comp.make_model
    tasks = (
        delayed(protocol_for(table.protocol).fit)(
            make, exp.methods[owner], split, split.features or exp.features,
            seed + split.seed_offset,
        )
        for (_, owner), (table, split) in jobs.items()
    )  # fmt: skip
    fitted: dict[tuple[str, str], Fit] = {}
    results = Parallel(n_jobs=n_jobs, return_as="generator")(tasks)
    for job, fit in zip(jobs, results, strict=True):
        fitted[job] = fit
        prog.step(f"{jobs[job][1].id}: fitted {exp.methods[job[1]].display}")
    return fitted


def _aggregate(
    table: TableSpec,
    splits: list[str],
    predictions: Mapping[tuple[str, str, int], Prediction],
    exp: Experiment,
) -> TableResult:
    methods = list(table.methods)
    extra = sorted({p.method for p in predictions.values() if p.base_method in methods})
    methods += extra
    measured = methods + [m for m in table.best_of if m not in methods]
    cells: dict[tuple[str, str], AggregateMetrics] = {}
    for s in splits:
        for m in measured:
            reps = [
                predictions[(s, m, r)] for r in range(exp.repetitions) if (s, m, r) in predictions
            ]
            if reps:
                cells[(s, m)] = replace(
                    aggregate_metrics([p.metrics for p in reps if p.metrics is not None]),
                    ece=_mean([p.calibration.ece for p in reps if p.calibration is not None]),
                    fit_seconds=_mean([p.fit_seconds for p in reps]),
                )
    best: dict[str, str] = {}
    if table.best_of:
        for s in splits:
            cand = [m for m in table.best_of if (s, m) in cells]
            if cand:
                best[s] = max(cand, key=lambda m: cells[(s, m)].f_bar.mean)
    return TableResult(table, splits, methods, cells, best)


def _mean(v: list[float]) -> Stat:
    a = np.asarray(v, dtype=np.float64)
    return Stat(float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else 0.0, int(a.size))
