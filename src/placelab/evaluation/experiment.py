"""Experiments: one TOML file each (shipped under ``experiments/``), parsed into dataclasses.

An experiment names its data, the feature configuration, the methods it compares, and one or
more tables (each a protocol over the data and a list of methods)::

    name = "seed-tables"
    title = "Seed Tables III-V on the fr-synthetic suite"
    seed = 0
    repetitions = 1

    [data]                      # the evaluation data
    source = "fr-synthetic"     # fr-synthetic | scansets | fr-maps | intel-real
    scale = 1.0

    [features]                  # FeatureConfig fields
    invalid_policy = "range_max"

    [methods.svm-b]             # key -> a models preset and its parameters
    model = "svm-b"
    label = "SVM (B)"

    [[tables]]
    id = "III"
    protocol = "intra"          # intra | cross | transfer
    methods = ["svm-b", "svm-p", "svm-bp"]

The full schema is in ``docs/evaluation.md``; :func:`Experiment.from_dict` checks every field
and names the offending one.
"""

from __future__ import annotations

import copy
import itertools
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from placelab.evaluation.errors import EvaluationError

DATA_SOURCES = ("fr-synthetic", "scansets", "fr-maps", "intel-real", "cold")
PROTOCOLS = ("intra", "cross", "transfer", "cold-conditions", "cold-paths")
FIGURES = ("maps", "confusion", "bars", "reliability", "cold-conditions", "cold-paths")


def _check_keys(where: str, d: Mapping[str, Any], allowed: set[str]) -> None:
    extra = sorted(set(d) - allowed)
    if extra:
        raise EvaluationError(f"{where}: unknown field(s) {extra}; expected only {sorted(allowed)}")


def _get(
    where: str, d: Mapping[str, Any], key: str, typ: type | tuple[type, ...], default: Any = ...
) -> Any:
    if key not in d:
        if default is ...:
            raise EvaluationError(f"{where}: missing field {key!r}")
        return default
    v = d[key]
    if isinstance(typ, tuple):
        ok = isinstance(v, typ) and not (isinstance(v, bool) and bool not in typ)
    else:
        ok = isinstance(v, typ) and not (isinstance(v, bool) and typ is not bool)
    if not ok:
        names = typ.__name__ if isinstance(typ, type) else " or ".join(t.__name__ for t in typ)
        raise EvaluationError(f"{where}.{key}: expected {names}, got {v!r}")
    return v


@dataclass(frozen=True)
class DataSpec:
    """Where the scans of an experiment come from.

    Attributes:
        source: ``fr-synthetic`` (the simulator's suite), ``scansets`` (scan-set files; each
            file's ``meta["building"]`` or its stem names its building), ``fr-maps`` (scans
            ray-cast from the labelled Freiburg maps) or ``intel-real`` (the real Intel lab log
            with per-scan labels).
        suite: simulator suite name (``fr-synthetic``).
        scale: size factor of simulated data (1.0 = the suite's default size).
        laser: simulator laser preset (name in ``placelab.sim.LASER_PRESETS``), ``None`` = default.
        paths: scan-set files (``scansets``).
        root: folder of the real data (``fr-maps``/``intel-real``); ``None`` = the default
            ``../shared/datasets-raw`` next to the working directory or the source tree.
        options: further source-specific options (e.g. buildings, poses per map).
    """

    source: str = "fr-synthetic"
    suite: str = "fr-synthetic"
    scale: float = 1.0
    laser: str | None = None
    paths: tuple[str, ...] = ()
    root: str | None = None
    options: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "data") -> DataSpec:
        _check_keys(where, d, {"source", "suite", "scale", "laser", "paths", "root", "options"})
        source = _get(where, d, "source", str, "fr-synthetic")
        if source not in DATA_SOURCES:
            raise EvaluationError(
                f"{where}.source: {source!r}; expected one of {list(DATA_SOURCES)}"
            )
        scale = float(_get(where, d, "scale", (int, float), 1.0))
        if not scale > 0:
            raise EvaluationError(f"{where}.scale: expected > 0, got {scale}")
        paths = _get(where, d, "paths", list, [])
        if source == "scansets" and not paths:
            raise EvaluationError(f"{where}.paths: source 'scansets' needs at least one file")
        return cls(
            source=source,
            suite=_get(where, d, "suite", str, "fr-synthetic"),
            scale=scale,
            laser=_get(where, d, "laser", str, None),
            paths=tuple(str(p) for p in paths),
            root=_get(where, d, "root", str, None),
            options=dict(_get(where, d, "options", dict, {})),
        )

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"source": self.source, "suite": self.suite, "scale": self.scale}
        if self.laser is not None:
            d["laser"] = self.laser
        if self.paths:
            d["paths"] = list(self.paths)
        if self.root is not None:
            d["root"] = self.root
        if self.options:
            d["options"] = copy.deepcopy(self.options)
        return d


@dataclass(frozen=True)
class MethodSpec:
    """One method of an experiment: a ``placelab.models.make_model`` preset and parameters.

    ``sweep`` (in the TOML) expands one entry into one method per combination, keyed
    ``<key>[T=1,alpha=0.1]``. With ``fit_once = true`` the variants share one fit and differ
    only by ``set_params`` before prediction: valid only for parameters the model reads at
    prediction time (DBMM's time slice and smoothing), which saves the base classifiers' fits.
    """

    key: str
    model: str
    params: dict[str, Any] = field(default_factory=dict)
    label: str = ""
    #: the key of the method whose fit this one reuses (``fit_once`` sweeps), else ``None``
    shares_fit_with: str | None = None
    #: parameters set after fitting (``fit_once`` sweeps)
    predict_params: dict[str, Any] = field(default_factory=dict)
    #: also report the DBMM's base classifiers and static mixture on the same data
    components: bool = False

    @property
    def display(self) -> str:
        return self.label or self.key

    def to_dict(self) -> dict[str, Any]:
        """JSON form of the resolved method (what ran)."""
        return {
            "model": self.model,
            "params": self.params,
            "label": self.display,
            "predict_params": self.predict_params,
            "shares_fit_with": self.shares_fit_with,
            "components": self.components,
        }


def _expand_methods(d: Mapping[str, Any]) -> dict[str, MethodSpec]:
    out: dict[str, MethodSpec] = {}
    for key, spec in d.items():
        where = f"methods.{key}"
        if not isinstance(spec, Mapping):
            raise EvaluationError(f"{where}: expected a table, got {spec!r}")
        _check_keys(where, spec, {"model", "params", "label", "sweep", "fit_once", "components"})
        model = _get(where, spec, "model", str)
        params = dict(_get(where, spec, "params", dict, {}))
        label = _get(where, spec, "label", str, "")
        components = _get(where, spec, "components", bool, False)
        sweep = _get(where, spec, "sweep", dict, {})
        fit_once = _get(where, spec, "fit_once", bool, False)
        if not sweep:
            out[key] = MethodSpec(key, model, params, label, components=components)
            continue
        names = list(sweep)
        for n in names:
            if not isinstance(sweep[n], list) or not sweep[n]:
                raise EvaluationError(f"{where}.sweep.{n}: expected a non-empty list of values")
        first: str | None = None
        for combo in itertools.product(*(sweep[n] for n in names)):
            var = dict(zip(names, combo, strict=True))
            tag = ",".join(f"{n}={v}" for n, v in var.items())
            k = f"{key}[{tag}]"
            lab = f"{label or key} {tag}"
            if fit_once:
                out[k] = MethodSpec(
                    k,
                    model,
                    params,
                    lab,
                    shares_fit_with=first,
                    predict_params=var,
                    components=components,
                )
                first = first or k
            else:
                out[k] = MethodSpec(k, model, {**params, **var}, lab, components=components)
    return out


@dataclass(frozen=True)
class TableSpec:
    """One table of the report: a protocol over the data and the methods it compares.

    Attributes:
        id: short id (e.g. ``"III"``), used in file names.
        title: heading in report.md.
        protocol: ``intra`` (per building: train on run ``train_run``, test on run
            ``test_run``), ``cross`` (every ordered pair of buildings A != B: train on A's
            training run, test on B's test run) or ``transfer`` (train on every building of
            ``train_data``, test on every scan of every building of ``data``).
        methods: method keys (after sweep expansion, a swept key stands for all its variants).
        best_of: optional method keys; adds a column "best of" per split, the one with the
            highest test F-bar (an oracle choice that favours the baseline).
        figures: which figures to draw (``maps``, ``confusion``, ``bars``, ``reliability``).
        map_method: the method whose predictions the map figure shows (default: last method).
    """

    id: str
    title: str
    protocol: str
    methods: tuple[str, ...]
    best_of: tuple[str, ...] = ()
    best_label: str = "best single SVM"
    figures: tuple[str, ...] = ("maps", "confusion", "bars")
    map_method: str | None = None
    note: str = ""
    #: methods shown in the confusion and bar figures (default: all); ``"best"`` = the
    #: best_of choice of each split (keeps figures of wide tables readable)
    figure_methods: tuple[str, ...] = ()
    #: False: the best_of methods appear only through the "best" column (e.g. Table IV, whose
    #: single SVMs Table III already shows); they are still in results.json and metrics.csv
    show_best_of: bool = True

    @classmethod
    def from_dict(
        cls,
        t: Any,
        where: str,
        methods: Mapping[str, MethodSpec],
        *,
        default_id: str,
        has_train_data: bool,
    ) -> TableSpec:
        """A table of an experiment file (its keys are this class's field names)."""
        if not isinstance(t, Mapping):
            raise EvaluationError(f"{where}: expected a table, got {t!r}")
        _check_keys(where, t, {f.name for f in fields(cls)})
        protocol = _get(where, t, "protocol", str)
        if protocol not in PROTOCOLS:
            raise EvaluationError(
                f"{where}.protocol: {protocol!r}; expected one of {list(PROTOCOLS)}"
            )
        if protocol == "transfer" and not has_train_data:
            raise EvaluationError(f"{where}.protocol: 'transfer' needs a [train_data] section")
        keys = [
            k for m in _get(where, t, "methods", list) for k in _resolve_method(where, methods, m)
        ]
        best = [
            k
            for m in _get(where, t, "best_of", list, [])
            for k in _resolve_method(where, methods, m)
        ]
        figs = [str(f) for f in _get(where, t, "figures", list, list(cls.figures))]
        for f in figs:
            if f not in FIGURES:
                raise EvaluationError(f"{where}.figures: {f!r}; expected some of {list(FIGURES)}")
        mm = _get(where, t, "map_method", str, None)
        if mm is not None and mm not in keys:
            raise EvaluationError(
                f"{where}.map_method: {mm!r} is not one of the table's methods {keys}"
            )
        return cls(
            id=str(_get(where, t, "id", str, default_id)),
            title=_get(where, t, "title", str, f"Table {default_id}"),
            protocol=protocol,
            methods=tuple(keys),
            best_of=tuple(best),
            best_label=_get(where, t, "best_label", str, cls.best_label),
            figures=tuple(figs),
            map_method=mm,
            note=_get(where, t, "note", str, cls.note),
            figure_methods=tuple(_figure_methods(where, t, keys)),
            show_best_of=_get(where, t, "show_best_of", bool, cls.show_best_of),
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON form: every field that is set (tuples as lists), the keys of an experiment
        file; :meth:`from_dict` reads it back."""
        return {
            f.name: list(v) if isinstance(v, tuple) else v
            for f in fields(self)
            for v in [getattr(self, f.name)]
            if v is not None
        }


@dataclass(frozen=True)
class Experiment:
    """A parsed experiment file (see the module docstring and docs/evaluation.md)."""

    name: str
    title: str
    description: str
    seed: int
    repetitions: int
    data: DataSpec
    train_data: DataSpec | None
    features: dict[str, Any]
    methods: dict[str, MethodSpec]
    tables: tuple[TableSpec, ...]
    train_run: int = 0
    test_run: int = 1
    raw: dict[str, Any] = field(default_factory=dict, compare=False)
    source_path: str | None = field(default=None, compare=False)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, source_path: str | None = None) -> Experiment:
        top = {
            "name",
            "title",
            "description",
            "seed",
            "repetitions",
            "data",
            "train_data",
            "features",
            "methods",
            "tables",
            "train_run",
            "test_run",
        }
        _check_keys("experiment", d, top)
        name = _get("experiment", d, "name", str)
        seed = _get("experiment", d, "seed", int, 0)
        reps = _get("experiment", d, "repetitions", int, 1)
        if reps < 1:
            raise EvaluationError(f"experiment.repetitions: expected >= 1, got {reps}")
        data = DataSpec.from_dict(_get("experiment", d, "data", dict, {}), "data")
        td = d.get("train_data")
        train_data = None if td is None else DataSpec.from_dict(td, "train_data")
        features = dict(_get("experiment", d, "features", dict, {}))
        methods = _expand_methods(_get("experiment", d, "methods", dict))
        if not methods:
            raise EvaluationError("experiment.methods: no methods defined")
        raw_tables = _get("experiment", d, "tables", list)
        if not raw_tables:
            raise EvaluationError("experiment.tables: no tables defined")
        tables = [
            TableSpec.from_dict(
                t, f"tables[{i}]", methods, default_id=str(i + 1),
                has_train_data=train_data is not None,
            )
            for i, t in enumerate(raw_tables)
        ]  # fmt: skip
        ids = [t.id for t in tables]
        if len(set(ids)) != len(ids):
            raise EvaluationError(f"experiment.tables: duplicate table ids {ids}")
        return cls(
            name=name,
            title=_get("experiment", d, "title", str, name),
            description=_get("experiment", d, "description", str, ""),
            seed=seed,
            repetitions=reps,
            data=data,
            train_data=train_data,
            features=features,
            methods=methods,
            tables=tuple(tables),
            train_run=_get("experiment", d, "train_run", int, 0),
            test_run=_get("experiment", d, "test_run", int, 1),
            raw=copy.deepcopy(dict(d)),
            source_path=source_path,
        )

    def with_overrides(
        self,
        *,
        seed: int | None = None,
        scale: float | None = None,
        repetitions: int | None = None,
        data_root: str | None = None,
        paths: list[str] | None = None,
    ) -> Experiment:
        """A copy with command-line overrides applied to the raw configuration (re-validated).

        ``paths`` replaces the evaluation data by scan-set files (source ``scansets``).
        """
        raw = copy.deepcopy(self.raw)
        if seed is not None:
            raw["seed"] = int(seed)
        if repetitions is not None:
            raw["repetitions"] = int(repetitions)
        for section in ("data", "train_data"):
            if section not in raw and section == "train_data":
                continue
            sec = raw.setdefault(section, {})
            if scale is not None and sec.get("source", "fr-synthetic") in (
                "fr-synthetic",
                "fr-maps",
                "cold",
            ):
                sec["scale"] = float(scale) * float(sec.get("scale", 1.0))
            if data_root is not None and sec.get("source") in ("fr-maps", "intel-real", "cold"):
                sec["root"] = str(data_root)
        if paths:
            raw["data"] = {"source": "scansets", "paths": [str(p) for p in paths]}
        return Experiment.from_dict(raw, source_path=self.source_path)

    def to_dict(self) -> dict[str, Any]:
        """The resolved configuration (what ran), JSON-serialisable."""
        return {
            "name": self.name,
            "title": self.title,
            "description": self.description,
            "seed": self.seed,
            "repetitions": self.repetitions,
            "train_run": self.train_run,
            "test_run": self.test_run,
            "data": self.data.to_dict(),
            "train_data": None if self.train_data is None else self.train_data.to_dict(),
            "features": dict(self.features),
            "methods": {k: m.to_dict() for k, m in self.methods.items()},
            "tables": [t.to_dict() for t in self.tables],
            "source_path": self.source_path,
        }


def _figure_methods(where: str, t: Mapping[str, Any], keys: list[str]) -> list[str]:
    out: list[str] = []
    for m in _get(where, t, "figure_methods", list, []):
        if m == "best":
            if not t.get("best_of"):
                raise EvaluationError(f"{where}.figure_methods: 'best' needs best_of")
            out.append(m)
        elif m in keys:
            out.append(m)
        else:
            swept = [k for k in keys if k.startswith(f"{m}[")]
            if not swept:
                raise EvaluationError(
                    f"{where}.figure_methods: {m!r} is not one of the table's methods {keys}"
                )
            out += swept
    return out


def _resolve_method(where: str, methods: Mapping[str, MethodSpec], key: Any) -> list[str]:
    if not isinstance(key, str):
        raise EvaluationError(f"{where}.methods: expected method keys (strings), got {key!r}")
    if key in methods:
        return [key]
    swept = [k for k in methods if k.startswith(key + "[")]
    if swept:
        return swept
    raise EvaluationError(
        f"{where}: unknown method {key!r}; the experiment defines {sorted(methods)}"
    )


def parse_experiment(text: str, *, source: str = "<string>") -> Experiment:
    """Parse the TOML text of an experiment (``source`` names it in error messages)."""
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise EvaluationError(f"{source}: not valid TOML: {exc}") from None
    try:
        return Experiment.from_dict(d, source_path=source)
    except EvaluationError as exc:
        raise EvaluationError(f"{source}: {exc}") from None


def experiment_dirs() -> list[Path]:
    """Where experiments are looked up by name: ``./experiments``, then the shipped ones.

    The shipped experiments are package data (``placelab/experiments/*.toml``), so a plain
    ``pip install`` finds them by name too; ``experiments/`` at the repository root links there.
    """
    shipped = Path(__file__).resolve().parents[1] / "experiments"
    dirs = [Path.cwd() / "experiments"]
    if shipped.resolve() != dirs[0].resolve():
        dirs.append(shipped)
    return [d for d in dirs if d.is_dir()]


def list_experiments() -> dict[str, Path]:
    """Experiments findable by name: ``{name: path}`` (first directory wins)."""
    found: dict[str, Path] = {}
    for d in experiment_dirs():
        for p in sorted(d.glob("*.toml")):
            found.setdefault(p.stem, p)
    return found


def load_experiment(name_or_path: str | Path) -> Experiment:
    """An experiment from a TOML path, or by name from :func:`experiment_dirs`."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise EvaluationError(f"{p}: experiment file not found")
        return parse_experiment(p.read_text(encoding="utf-8"), source=str(p))
    known = list_experiments()
    if str(name_or_path) in known:
        path = known[str(name_or_path)]
        return parse_experiment(path.read_text(encoding="utf-8"), source=str(path))
    raise EvaluationError(
        f"no experiment named {str(name_or_path)!r}; known: {sorted(known) or 'none'} "
        f"(looked in {[str(d) for d in experiment_dirs()] or ['./experiments']}); "
        f"or give the path of a .toml file"
    )
