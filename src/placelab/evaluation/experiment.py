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
    protocol = "intra"          # a registered protocol: intra | cross | transfer | cold-*
    methods = ["svm-b", "svm-p", "svm-bp"]

An ablation names ``[[variants]]`` of its training data (realism parts switched off, another
range cap, another training source, adaptation to the test log); a transfer table with
``variants = [...]`` runs once per variant, with one row per variant in the report::

    [[variants]]
    id = "no-people"
    realism = { without = ["people"] }   # or "none" / "all" / "default"
    range_cap = "none"                   # metres, "default" (what placelab train stores), "none"

The full schema is in ``docs/evaluation.md``; :func:`Experiment.from_dict` checks every field
and names the offending one.
"""

from __future__ import annotations

import copy
import itertools
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.registry import PROTOCOLS, protocol_rules

if TYPE_CHECKING:
    from placelab.sim import Realism


#: Options of every data source: ``buildings`` (keep these, in this order) and ``class_map``
#: (rename or merge classes, ``""`` = unlabeled), applied after loading.
GENERIC_OPTIONS = ("buildings", "class_map")


def default_data_root() -> Path:
    """``$PLACELAB_SHARED/datasets-raw``, else ``../shared/datasets-raw`` of cwd or source tree."""
    env = os.environ.get("PLACELAB_SHARED")
    if env:
        return Path(env) / "datasets-raw"
    for base in (Path.cwd(), Path(__file__).resolve().parents[3]):
        cand = base.parent / "shared" / "datasets-raw"
        if cand.is_dir():
            return cand
    return Path.cwd().parent / "shared" / "datasets-raw"


@dataclass(frozen=True)
class SourceRules:
    """What the schema and the command-line overrides know of a data source (its loader is
    in :mod:`placelab.evaluation.data`, under the same name)."""

    #: the simulator makes its scans: ``realism`` applies, the report shows the scale
    simulated: bool = False
    #: ``--scale`` multiplies its size
    scalable: bool = False
    #: it reads the real data folder (``--data`` sets its ``root``)
    real_data: bool = False
    #: its scans do not depend on the seed (loaded once for every repetition)
    fixed: bool = False
    #: a list of labelled real logs (``--real-labels``, ``--logs``)
    labelled_logs: bool = False


#: The data sources by name.
DATA_SOURCES: dict[str, SourceRules] = {
    "fr-synthetic": SourceRules(simulated=True, scalable=True),
    "scansets": SourceRules(fixed=True),
    "fr-maps": SourceRules(simulated=True, scalable=True, real_data=True),
    "intel-real": SourceRules(real_data=True, fixed=True),
    "real-logs": SourceRules(real_data=True, fixed=True, labelled_logs=True),
    "cold": SourceRules(scalable=True, real_data=True),
    # RGB-D frames of the Kinect-like renderer (the RGB-D protocols): drawn once with the
    # experiment's seed, the repetitions are the random splits of the same frames
    "rgbd-sim": SourceRules(scalable=True, fixed=True),
}
#: Sources whose scans the simulator makes (``realism`` applies to them).
SIMULATED_SOURCES = tuple(n for n, r in DATA_SOURCES.items() if r.simulated)
#: ``realism = "..."``: the domain randomisation a simulated source starts from.
REALISM_BASES = ("default", "none", "all")
#: Figures of every protocol (``ablation``: tables with variants); a protocol may draw more
#: of its own (:attr:`placelab.evaluation.registry.ProtocolRules.figures`).
COMMON_FIGURES = ("maps", "confusion", "bars", "reliability", "ablation")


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
class RealismSpec:
    """The simulator's domain randomisation for a simulated data source.

    In the TOML either a base name, ``realism = "none"``, or a table
    ``realism = { base = "default", without = ["people", "clutter"] }``.

    Attributes
    ----------
    base : str, default="default"
        ``default`` (``placelab.sim.Realism()``), ``none`` (the clean simulator) or ``all``
        (every part on).
    without : tuple of str
        Parts (names of ``placelab.sim.REALISM_PARTS``) switched off from the base.
    """

    base: str = "default"
    without: tuple[str, ...] = ()

    @classmethod
    def from_value(cls, value: Any, where: str) -> RealismSpec:
        from placelab.sim import REALISM_PARTS

        if isinstance(value, str):
            value = {"base": value}
        if not isinstance(value, Mapping):
            raise EvaluationError(
                f"{where}: expected one of {list(REALISM_BASES)} or a table "
                f"{{ base = ..., without = [...] }}, got {value!r}"
            )
        _check_keys(where, value, {"base", "without"})
        base = _get(where, value, "base", str, "default")
        if base not in REALISM_BASES:
            raise EvaluationError(f"{where}.base: {base!r}; expected one of {list(REALISM_BASES)}")
        without = _get(where, value, "without", list, [])
        bad = [p for p in without if p not in REALISM_PARTS]
        if bad:
            raise EvaluationError(
                f"{where}.without: unknown part(s) {bad}; expected some of {list(REALISM_PARTS)}"
            )
        if without and base == "none":
            raise EvaluationError(f"{where}.without: base 'none' has every part off already")
        return cls(base=base, without=tuple(str(p) for p in without))

    def build(self) -> Realism:
        """The :class:`placelab.sim.Realism` to simulate with."""
        from placelab.sim import Realism

        base = {"default": Realism, "none": Realism.none, "all": Realism.all}[self.base]()
        return base.without(*self.without)

    def to_dict(self) -> dict[str, Any]:
        return {"base": self.base, "without": list(self.without)}


def resolve_range_cap(value: Any, where: str) -> float | None:
    """A ``range_cap`` of an experiment file in metres: a number > 0, ``"default"`` (what
    ``placelab train`` stores, :data:`placelab.classifier.DEFAULT_RANGE_CAP`) or ``"none"``
    (no cap; TOML has no null)."""
    if value == "default":
        from placelab.classifier import DEFAULT_RANGE_CAP

        return float(DEFAULT_RANGE_CAP)
    if value == "none":
        return None
    if isinstance(value, int | float) and not isinstance(value, bool) and value > 0:
        return float(value)
    raise EvaluationError(f"{where}: expected metres > 0, 'default' or 'none', got {value!r}")


#: Keys of one entry of a ``real-logs`` source's ``options.logs`` (or of a logs file).
REAL_LOG_KEYS = frozenset({"name", "log", "labels", "own_labels", "sensor", "format"})


@dataclass(frozen=True)
class RealLogEntry:
    """One labelled real log of a ``real-logs`` source (``options.logs``) or of a logs file.

    Attributes
    ----------
    name : str
        The building it becomes.
    log : str
        The log, relative to the real data folder (``--data``).
    sensor : str
        The simulator laser preset of the log's beam layout (what a ``train_data.laser =
        "match"`` variant simulates for this log).
    labels : str or None
        The label CSV, relative to the real data folder; exactly one of ``labels`` and
        ``own_labels`` is set.
    own_labels : str or None
        The label CSV, relative to the folder of placelab's own label CSVs
        (``--real-labels``).
    format : str or None
        The reader format of the log (:func:`placelab.io.read_scans`' ``format``; None:
        detected from the path).
    """

    name: str
    log: str
    sensor: str
    labels: str | None = None
    own_labels: str | None = None
    format: str | None = None

    @classmethod
    def from_mapping(cls, entry: Any, where: str) -> RealLogEntry:
        """An entry ``{name, log, labels | own_labels, sensor, format?}`` of a file (an error
        naming ``where`` otherwise)."""
        if not isinstance(entry, Mapping):
            raise EvaluationError(f"{where}: expected a table, got {entry!r}")
        unknown = set(entry) - REAL_LOG_KEYS
        need = {"name", "log", "sensor"} - set(entry)
        if unknown or need or ("labels" in entry) == ("own_labels" in entry):
            raise EvaluationError(
                f"{where}: keys {sorted(entry)}; expected name, log, sensor, one of labels / "
                f"own_labels, and optionally format"
            )
        fmt = entry.get("format")
        return cls(
            name=str(entry["name"]),
            log=str(entry["log"]),
            sensor=str(entry["sensor"]),
            labels=None if "labels" not in entry else str(entry["labels"]),
            own_labels=None if "own_labels" not in entry else str(entry["own_labels"]),
            format=None if fmt is None else str(fmt),
        )

    def to_dict(self) -> dict[str, Any]:
        """The entry as an experiment file writes it (the keys that are set)."""
        out = {"name": self.name, "log": self.log}
        if self.labels is not None:
            out["labels"] = self.labels
        if self.own_labels is not None:
            out["own_labels"] = self.own_labels
        out["sensor"] = self.sensor
        if self.format is not None:
            out["format"] = self.format
        return out


def read_real_logs_file(path: str | Path) -> list[RealLogEntry]:
    """The ``[[logs]]`` entries of a TOML file listing labelled real logs (``placelab
    evaluate --logs FILE``): the fields of :class:`RealLogEntry`; ``log`` and ``labels``
    are relative to the real data folder (``--data``), ``own_labels`` to the folder of
    placelab's own label CSVs (``--real-labels``).

    Parameters
    ----------
    path : str or Path
        The TOML file (``[[logs]]`` entries, unique names).
    """
    p = Path(path)
    try:
        d = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise EvaluationError(f"{p}: cannot read the list of real logs: {exc}") from None
    _check_keys(str(p), d, {"logs"})
    logs = d.get("logs")
    if not isinstance(logs, list) or not logs:
        raise EvaluationError(f"{p}: expected [[logs]] entries, got {logs!r}")
    entries = [RealLogEntry.from_mapping(e, f"{p}: logs[{i}]") for i, e in enumerate(logs)]
    names = [e.name for e in entries]
    if len(set(names)) != len(names):
        raise EvaluationError(f"{p}: duplicate log names {names}")
    return entries


def _features_section(d: Mapping[str, Any], where: str = "features") -> dict[str, Any]:
    """``[features]`` with a ``range_cap`` given as ``"default"``/``"none"`` resolved (a
    missing key or ``None`` = no cap, as ``FeatureConfig``)."""
    out = dict(d)
    if isinstance(out.get("range_cap"), str):
        out["range_cap"] = resolve_range_cap(out["range_cap"], f"{where}.range_cap")
    return out


@dataclass(frozen=True)
class DataSpec:
    """Where the scans of an experiment come from.

    Attributes
    ----------
    source : str, default="fr-synthetic"
        A name of :data:`DATA_SOURCES`, e.g. ``fr-synthetic`` (the simulator's suite),
        ``scansets`` (scan-set files; each file's ``meta["building"]`` or its stem names its
        building), ``fr-maps`` (scans ray-cast from the labelled Freiburg maps) or
        ``intel-real`` (the real Intel lab log with per-scan labels).
    suite : str, default="fr-synthetic"
        Simulator suite name.
    scale : float, default=1.0
        Size factor of simulated data (1.0 = the suite's default size).
    laser : str or None
        Simulator laser preset (name in ``placelab.sim.LASER_PRESETS``), ``None`` = default.
    paths : tuple of str
        Scan-set files (``scansets``).
    root : str or None
        Folder of the real data (``fr-maps``/``intel-real``); ``None`` = the default
        ``../shared/datasets-raw`` next to the working directory or the source tree.
    options : dict of str to Any
        Further source-specific options (e.g. buildings, poses per map).
    realism : RealismSpec or None
        The simulator's domain randomisation (simulated sources only); ``None`` = the
        simulator's default.
    """

    source: str = "fr-synthetic"
    suite: str = "fr-synthetic"
    scale: float = 1.0
    laser: str | None = None
    paths: tuple[str, ...] = ()
    root: str | None = None
    options: dict[str, Any] = field(default_factory=dict)
    realism: RealismSpec | None = None

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "data") -> DataSpec:
        keys = {"source", "suite", "scale", "laser", "paths", "root", "options", "realism"}
        _check_keys(where, d, keys)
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
        realism = None
        if "realism" in d:
            if source not in SIMULATED_SOURCES:
                raise EvaluationError(
                    f"{where}.realism: source {source!r} is not simulated; realism applies to "
                    f"{list(SIMULATED_SOURCES)}"
                )
            realism = RealismSpec.from_value(d["realism"], f"{where}.realism")
        return cls(
            source=source,
            suite=_get(where, d, "suite", str, "fr-synthetic"),
            scale=scale,
            laser=_get(where, d, "laser", str, None),
            paths=tuple(str(p) for p in paths),
            root=_get(where, d, "root", str, None),
            options=dict(_get(where, d, "options", dict, {})),
            realism=realism,
        )

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"source": self.source, "suite": self.suite, "scale": self.scale}
        if self.realism is not None:
            d["realism"] = self.realism.to_dict()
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

    Attributes
    ----------
    key : str
        The method's key in ``[methods]`` (``<key>[T=1,alpha=0.1]`` for a swept variant).
    model : str
        The ``placelab.models.make_model`` preset.
    params : dict of str to Any
        The preset's parameters.
    label : str
        The name in the report (default ``""``: the key).
    shares_fit_with : str or None
        The key of the method whose fit this one reuses (``fit_once`` sweeps), else ``None``.
    predict_params : dict of str to Any
        Parameters set after fitting (``fit_once`` sweeps).
    components : bool
        Also report the DBMM's base classifiers and static mixture on the same data.
    """

    key: str
    model: str
    params: dict[str, Any] = field(default_factory=dict)
    label: str = ""
    shares_fit_with: str | None = None
    predict_params: dict[str, Any] = field(default_factory=dict)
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
class VariantSpec:
    """One row of an ablation: a change of the training data, the features or the fit.

    A transfer table that lists variants runs once per variant (its splits are named
    ``<variant id>:<train source>-><test building>``).

    Attributes
    ----------
    id : str
        Short id (``[A-Za-z0-9_.-]``), used in split ids and file names.
    label : str
        Row name in the report (default: the id).
    train_data : DataSpec
        The variant's training data, resolved: the experiment's ``[train_data]`` with the
        variant's ``realism`` (which replaces the section's own), or the variant's own
        ``train_data`` table (e.g. scans simulated from a labelled map).
    features : dict of str to Any
        The feature configuration, resolved: ``[features]`` with the variant's
        ``range_cap`` (metres, ``"default"`` or ``"none"``).
    adapt : bool
        Adapt each fitted classifier to the (unlabelled) test scans before classifying them
        (:meth:`placelab.PlaceClassifier.adapt` with its defaults, as ``placelab classify
        --adapt``); a variant that differs from another only by ``adapt`` shares its fit.
    lag : float or None
        Fixed lag in metres (``classify --lag``; ``inf`` = the whole run, ``--smooth``),
        None = causal. Like ``adapt``, an apply-time switch: the fit is shared.
    align : str, default="none"
        Label-free alignment of the test features (``classify --align``); an apply-time
        switch.

    Notes
    -----
    A further apply-time switch is one more field here, one key in :meth:`from_dict` and
    one argument where the runner applies the fitted classifier (``_predict``).
    """

    id: str
    label: str
    train_data: DataSpec
    features: dict[str, Any]
    adapt: bool = False
    lag: float | None = None
    align: str = "none"

    @property
    def display(self) -> str:
        return self.label or self.id

    @classmethod
    def from_dict(
        cls,
        v: Any,
        where: str,
        *,
        train_data: DataSpec | None,
        features: Mapping[str, Any],
    ) -> VariantSpec:
        if not isinstance(v, Mapping):
            raise EvaluationError(f"{where}: expected a table, got {v!r}")
        _check_keys(
            where, v,
            {"id", "label", "realism", "range_cap", "train_data", "adapt", "lag", "align"},
        )  # fmt: skip
        vid = _get(where, v, "id", str)
        if not vid or not all(ch.isalnum() or ch in "_.-" for ch in vid):
            raise EvaluationError(f"{where}.id: expected letters, digits, '_.-', got {vid!r}")
        if "train_data" in v:
            train = DataSpec.from_dict(_get(where, v, "train_data", dict), f"{where}.train_data")
        elif train_data is not None:
            train = train_data
        else:
            raise EvaluationError(
                f"{where}: a variant needs training data: a [train_data] section or its own "
                f"train_data table"
            )
        if "realism" in v:
            if train.source not in SIMULATED_SOURCES:
                raise EvaluationError(
                    f"{where}.realism: the training source {train.source!r} is not simulated; "
                    f"realism applies to {list(SIMULATED_SOURCES)}"
                )
            train = replace(train, realism=RealismSpec.from_value(v["realism"], f"{where}.realism"))
        feats = dict(features)
        if "range_cap" in v:
            feats["range_cap"] = resolve_range_cap(v["range_cap"], f"{where}.range_cap")
        adapt = _get(where, v, "adapt", bool, False)
        lag = v.get("lag")
        if lag is not None and (
            isinstance(lag, bool) or not isinstance(lag, int | float) or not float(lag) >= 0
        ):
            raise EvaluationError(
                f"{where}.lag: expected metres >= 0 (inf: the whole run), got {lag!r}"
            )
        from placelab.classifier import ALIGN_METHODS

        align = _get(where, v, "align", str, "none")
        if align not in ALIGN_METHODS:
            raise EvaluationError(f"{where}.align: {align!r}; expected one of {ALIGN_METHODS}")
        return cls(
            id=vid,
            label=_get(where, v, "label", str, ""),
            train_data=train,
            features=feats,
            adapt=adapt,
            lag=None if lag is None else float(lag),
            align=align,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON form of the resolved variant (what ran)."""
        return {
            "id": self.id,
            "label": self.display,
            "train_data": self.train_data.to_dict(),
            "features": dict(self.features),
            "adapt": self.adapt,
            "lag": None if self.lag is None else ("inf" if self.lag == float("inf") else self.lag),
            "align": self.align,
        }


@dataclass(frozen=True)
class TableSpec:
    """One table of the report: a protocol over the data and the methods it compares.

    Attributes
    ----------
    id : str
        Short id (e.g. ``"III"``), used in file names.
    title : str
        Heading in report.md.
    protocol : str
        The name of a registered protocol (:mod:`placelab.evaluation.protocols`: ``intra``,
        ``cross``, ``transfer``, ``cold-conditions``, ``cold-paths``, ...), which gives the
        table's splits.
    methods : tuple of str
        Method keys (after sweep expansion, a swept key stands for all its variants).
    best_of : tuple of str
        Optional method keys; adds a column "best of" per split, the one with the highest
        test F-bar (an oracle choice that favours the baseline).
    best_label : str, default="best single SVM"
        The heading of the "best of" column.
    figures : tuple of str, default=("maps", "confusion", "bars")
        Which figures to draw (:data:`COMMON_FIGURES` and the protocol's own).
    map_method : str or None
        The method whose predictions the map figure shows (default: last method).
    note : str
        A note shown under the table's heading in report.md.
    figure_methods : tuple of str
        Methods shown in the confusion and bar figures (default: all); ``"best"`` = the
        best_of choice of each split (keeps figures of wide tables readable).
    show_best_of : bool, default=True
        False: the best_of methods appear only through the "best" column (e.g. Table IV,
        whose single SVMs Table III already shows); they are still in results.json and
        metrics.csv.
    variants : tuple of str
        Ids of ``[[variants]]`` (transfer tables): the table runs once per variant and the
        report shows one row per variant (an ablation table).
    domain_score : bool
        Also compute, per split, the domain score (cross-validated AUC of a classifier
        telling the training scans from the test scans by their features,
        :func:`placelab.evaluation.domain_gap`) and show it beside F-bar (transfer tables).
    tests : tuple of str
        Test buildings of a transfer table with variants (default: every building of
        [data]), e.g. the own-map path of one real log among several.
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
    figure_methods: tuple[str, ...] = ()
    show_best_of: bool = True
    variants: tuple[str, ...] = ()
    domain_score: bool = False
    tests: tuple[str, ...] = ()

    @classmethod
    def from_dict(
        cls,
        t: Any,
        where: str,
        methods: Mapping[str, MethodSpec],
        *,
        default_id: str,
        has_train_data: bool,
        variants: Mapping[str, VariantSpec] | None = None,
    ) -> TableSpec:
        """A table of an experiment file (its keys are this class's field names)."""
        if not isinstance(t, Mapping):
            raise EvaluationError(f"{where}: expected a table, got {t!r}")
        _check_keys(where, t, {f.name for f in fields(cls)})
        protocol = _get(where, t, "protocol", str)
        rules = protocol_rules(protocol, f"{where}.protocol")
        known = variants or {}
        var = [str(x) for x in _get(where, t, "variants", list, [])]
        for x in var:
            if x not in known:
                raise EvaluationError(
                    f"{where}.variants: unknown variant {x!r}; the experiment defines "
                    f"{list(known) or 'none ([[variants]])'}"
                )
        if len(set(var)) != len(var):
            raise EvaluationError(f"{where}.variants: duplicate ids {var}")
        domain = _get(where, t, "domain_score", bool, False)
        if (var or domain) and not rules.takes_variants:
            what = "variants" if var else "domain_score"
            takers = " or ".join(repr(n) for n, r in PROTOCOLS.items() if r.takes_variants)
            raise EvaluationError(f"{where}.{what}: goes with protocol {takers}, got {protocol!r}")
        if rules.needs_train_data and not has_train_data and not var:
            raise EvaluationError(f"{where}.protocol: {protocol!r} needs a [train_data] section")
        keys = [
            k for m in _get(where, t, "methods", list) for k in _resolve_method(where, methods, m)
        ]
        best = [
            k
            for m in _get(where, t, "best_of", list, [])
            for k in _resolve_method(where, methods, m)
        ]
        figs = [str(f) for f in _get(where, t, "figures", list, list(cls.figures))]
        allowed = [*COMMON_FIGURES, *rules.figures]
        for f in figs:
            if f not in allowed:
                raise EvaluationError(
                    f"{where}.figures: {f!r}; protocol {protocol!r} draws some of {allowed}"
                )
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
            variants=tuple(var),
            domain_score=domain,
            tests=tuple(str(x) for x in _get(where, t, "tests", list, [])),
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
    """A parsed experiment file (see the module docstring and docs/evaluation.md).

    Attributes
    ----------
    name : str
        The experiment's name (file names, the report).
    title : str
        Heading in report.md (default: the name).
    description : str
        Text shown under the heading.
    seed : int
        Seed of repetition 0 (repetition ``r`` uses ``seed + r``).
    repetitions : int
        Repetitions (at least 1).
    data : DataSpec
        The evaluation data (``[data]``).
    train_data : DataSpec or None
        The training data of the protocols that need it (``[train_data]``).
    features : dict of str to Any
        The feature configuration (``[features]``, ``range_cap`` resolved to metres or None).
    methods : dict of str to MethodSpec
        The methods by key (after sweep expansion).
    tables : tuple of TableSpec
        The report's tables, in order.
    train_run, test_run : int
        Position of the training and the test run among a building's runs (default 0, 1).
    variants : dict of str to VariantSpec
        ``[[variants]]`` by id (ablation rows of the tables that list them).
    raw : dict of str to Any
        The file's mapping as read (overrides re-validate it).
    source_path : str or None
        The file it came from (None: not from a file).
    """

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
    variants: dict[str, VariantSpec] = field(default_factory=dict)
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
            "variants",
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
        features = _features_section(_get("experiment", d, "features", dict, {}))
        variants: dict[str, VariantSpec] = {}
        for i, v in enumerate(_get("experiment", d, "variants", list, [])):
            spec = VariantSpec.from_dict(
                v, f"variants[{i}]", train_data=train_data, features=features
            )
            if spec.id in variants:
                raise EvaluationError(f"variants[{i}].id: duplicate id {spec.id!r}")
            variants[spec.id] = spec
        methods = _expand_methods(_get("experiment", d, "methods", dict))
        if not methods:
            raise EvaluationError("experiment.methods: no methods defined")
        raw_tables = _get("experiment", d, "tables", list)
        if not raw_tables:
            raise EvaluationError("experiment.tables: no tables defined")
        tables = [
            TableSpec.from_dict(
                t, f"tables[{i}]", methods, default_id=str(i + 1),
                has_train_data=train_data is not None, variants=variants,
            )
            for i, t in enumerate(raw_tables)
        ]  # fmt: skip
        ids = [t.id for t in tables]
        if len(set(ids)) != len(ids):
            raise EvaluationError(f"experiment.tables: duplicate table ids {ids}")
        for i, t in enumerate(tables):
            protocol_rules(t.protocol).check_features(features, f"features (tables[{i}])")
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
            variants=variants,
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
        labels_root: str | None = None,
        logs: Sequence[RealLogEntry] | None = None,
    ) -> Experiment:
        """A copy with command-line overrides applied to the raw configuration (re-validated).

        ``paths`` replaces the evaluation data by scan-set files (source ``scansets``);
        ``labels_root``: the folder of placelab's own label CSVs (``real-logs`` entries with
        ``own_labels``); ``logs``: the labelled real logs of every ``real-logs`` section
        instead of its own list (:func:`read_real_logs_file`).
        """
        raw = copy.deepcopy(self.raw)
        if seed is not None:
            raw["seed"] = int(seed)
        if repetitions is not None:
            raw["repetitions"] = int(repetitions)
        sections = [raw.setdefault("data", {})]
        if "train_data" in raw:
            sections.append(raw["train_data"])
        # a variant's own training data (e.g. a labelled map) scales with the rest
        sections += [
            v["train_data"]
            for v in raw.get("variants", [])
            if isinstance(v, dict) and isinstance(v.get("train_data"), dict)
        ]
        for sec in sections:
            rules = DATA_SOURCES.get(sec.get("source", "fr-synthetic"))
            if rules is None:  # from_dict names the unknown source
                continue
            if scale is not None and rules.scalable:
                sec["scale"] = float(scale) * float(sec.get("scale", 1.0))
            if data_root is not None and rules.real_data:
                sec["root"] = str(data_root)
            if labels_root is not None and rules.labelled_logs:
                sec.setdefault("options", {})["labels_root"] = str(labels_root)
            if logs is not None and rules.labelled_logs:
                sec.setdefault("options", {})["logs"] = [e.to_dict() for e in logs]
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
            "variants": [v.to_dict() for v in self.variants.values()],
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
    """Parse the TOML text of an experiment.

    Parameters
    ----------
    text : str
        The TOML text.
    source : str, default="<string>"
        Names it in error messages (and becomes the experiment's ``source_path``).
    """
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
    """An experiment from a TOML path, or by name from :func:`experiment_dirs`.

    Parameters
    ----------
    name_or_path : str or Path
        A ``.toml`` file, or the name of an experiment found by :func:`list_experiments`.
    """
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
