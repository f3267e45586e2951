"""The protocol interface the runner calls, the split record it returns, and the data a
protocol splits.

A protocol decides which scans train and which test (:meth:`ScanProtocol.splits`); the runner
fits and applies every method of a table on every split (:meth:`ScanProtocol.fit`,
:meth:`ScanProtocol.predict`: a :class:`~placelab.classifier.PlaceClassifier` on scans by
default, the RGB-D protocols' :class:`~placelab.classifier.FrameClassifier` on frames). A
protocol may add tables of its own computed from the predictions (records, also written to
results.json), a markdown section and figures (the COLD protocols' per-sequence hit rates and
their Fig. 3 / Fig. 4 analogues). Protocols are stateless objects registered by name
(:func:`register_protocol`); :func:`protocol_for` returns the one a table names.
"""

from __future__ import annotations

import json
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar, TypeVar, cast

import numpy as np

from placelab.evaluation.data import layout_summary
from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.experiment import DataSpec, Experiment, MethodSpec, TableSpec
from placelab.evaluation.protocols.fitting import (
    Fit,
    MakeModel,
    Predictions,
    fit_scans,
    predict_scans,
)
from placelab.evaluation.protocols.split import Split
from placelab.evaluation.registry import PROTOCOLS, protocol_rules
from placelab.evaluation.results import ExperimentResult, RecordSummary, SplitInfo, TableResult
from placelab.scan import ScanSet
from placelab.viz import map_background

#: ``(scans, feature configuration) -> (M, D)`` features (the runner's injected extractor).
Extractor = Callable[[ScanSet, Mapping[str, Any]], np.ndarray]


class FeatureCache:
    """Features of scan sets under one configuration, each scan set computed once.

    Parameters
    ----------
    extract : callable
        ``(scans, feature configuration) -> (M, D)`` features.
    config : mapping of str to Any
        The feature configuration.
    """

    def __init__(self, extract: Extractor, config: Mapping[str, Any]) -> None:
        self.extract = extract
        self.config = config
        self._cache: dict[int, tuple[ScanSet, np.ndarray]] = {}

    def __call__(self, s: ScanSet) -> np.ndarray:
        hit = self._cache.get(id(s))
        if hit is None:
            x = np.asarray(self.extract(s, self.config), dtype=np.float64)
            if x.ndim != 2 or x.shape[0] != len(s):
                raise EvaluationError(
                    f"feature extractor returned shape {x.shape} for {len(s)} scans"
                )
            hit = (s, x)  # keep s alive so its id stays unique
            self._cache[id(s)] = hit
        return hit[1]


class SplitData:
    """One repetition's data, what the protocols split: the evaluation data, each distinct
    training data (a variant's or the experiment's) loaded once, and a feature cache per
    feature configuration.

    Parameters
    ----------
    exp : Experiment
        The experiment.
    get : callable
        ``(data section, tag) -> {building: ScanSet}``: the runner's loader (``tag`` names
        the section; data that does not depend on the seed is loaded once per tag).
    extract : callable
        ``(scans, feature configuration) -> (M, D)`` features (the runner's extractor).
    rep : int, default=0
        The repetition (0-based; its seed is ``exp.seed + rep``).
    """

    def __init__(
        self,
        exp: Experiment,
        get: Callable[[DataSpec, str], dict[str, ScanSet]],
        extract: Extractor,
        rep: int = 0,
    ) -> None:
        self.exp = exp
        #: the repetition (0-based; its seed is ``exp.seed + rep``)
        self.rep = rep
        self._get = get
        self._extract = extract
        self._train: dict[str, dict[str, ScanSet]] = {}
        self._feats: dict[str, FeatureCache] = {}
        #: what protocols compute once per repetition and share between their tables, by a
        #: key of their own (the RGB-D protocols' labelled frames)
        self.shared: dict[str, Any] = {}
        self.data = get(exp.data, "data")
        self.train_data = None if exp.train_data is None else self.train_for(exp.train_data)

    def keep_computed(self, previous: SplitData) -> None:
        """Take over the feature caches and shared values of ``previous``, a repetition over
        the very same records (data that does not depend on the seed, loaded once)."""
        self._feats.update(previous._feats)
        self.shared.update(previous.shared)

    def train_for(self, spec: DataSpec) -> dict[str, ScanSet]:
        key = json.dumps(spec.to_dict(), sort_keys=True, default=str)
        if key not in self._train:
            self._train[key] = self._get(spec, f"train:{key}")
        return self._train[key]

    def feats(
        self, config: Mapping[str, Any] | None = None, extract: Extractor | None = None
    ) -> FeatureCache:
        """The feature cache of ``config`` (default: the experiment's ``[features]``) under
        the runner's extractor, or under a protocol's own ``extract`` (LBP of frames)."""
        cfg = self.exp.features if config is None else config
        fn = self._extract if extract is None else extract
        key = json.dumps(
            [getattr(fn, "__qualname__", repr(fn)), dict(cfg)], sort_keys=True, default=str
        )
        if key not in self._feats:
            self._feats[key] = FeatureCache(fn, cfg)
        return self._feats[key]


class ScanProtocol(ABC):
    """A protocol of laser experiments: its splits and what its report section adds.

    Subclasses set the class attributes of
    :class:`~placelab.evaluation.registry.ProtocolRules` and implement :meth:`splits`; the
    other hooks add nothing by default.
    """

    name: ClassVar[str]
    text: ClassVar[str]
    figures: ClassVar[tuple[str, ...]] = ()
    needs_train_data: ClassVar[bool] = False
    takes_variants: ClassVar[bool] = False
    #: the splits are drawn again in every repetition (False: once, in the first: splits
    #: that do not depend on the seed and whose models are seeded per split)
    repeated: ClassVar[bool] = True

    @abstractmethod
    def splits(self, table: TableSpec, data: SplitData) -> list[Split]:
        """The train/test splits of ``table`` over one repetition's ``data``."""

    def check_features(self, features: Mapping[str, Any], where: str) -> None:
        """Check the experiment's ``[features]`` when it is parsed; the laser protocols leave
        them to the runner's extractor (an injected one reads options of its own)."""
        return None

    def fit(
        self, make_model: MakeModel | None, spec: MethodSpec, split: Split,
        features: Mapping[str, Any], seed: int,
    ) -> Fit:  # fmt: skip
        """Method ``spec`` fitted on the split's training records (``features``: the
        split's feature configuration; ``make_model`` None: the preset by its name)."""
        return fit_scans(make_model, spec, split, features, seed)

    def predict(
        self, fit: Fit, m: MethodSpec, split: Split, rep: int, names: list[str], y_te: np.ndarray
    ) -> Predictions:
        """The records of method ``m`` (and of its components) on the split's test records
        (``names``: the class list, ``y_te``: the test labels as codes into it)."""
        return predict_scans(fit, m, split, rep, names, y_te)

    def split_info(self, split: Split) -> SplitInfo:
        """What the report needs about the split's test records (the map behind them)."""
        return SplitInfo(
            building=split.test_building,
            train_building=split.train_building,
            background=map_background(split.test, max_points=60_000),
        )

    def summary(self, records: ScanSet) -> RecordSummary:
        """A short description of one building's records (the report's data list)."""
        return layout_summary(records)

    def describe(self, building: str, info: RecordSummary) -> str:
        """The report's line of one building of the data (``info``: its :meth:`summary`)."""
        return info.line(building)

    def tables(self, res: ExperimentResult, t: TableResult) -> tuple[Any, ...]:
        """Records of the protocol's own tables (computed from ``res``' predictions)."""
        return ()

    def tables_json(self, res: ExperimentResult, t: TableResult) -> dict[str, Any]:
        """Extra keys of the table's entry in results.json."""
        return {}

    def markdown(self, res: ExperimentResult, t: TableResult) -> str:
        """The protocol's own section of report.md after the table ("": none)."""
        return ""

    def draw(
        self, res: ExperimentResult, t: TableResult, fig_dir: Path, rel: Path
    ) -> list[tuple[str, str]]:
        """Draw the protocol's own figures named in ``t.spec.figures`` into ``fig_dir``;
        returns ``(caption, path relative to the report)`` per figure."""
        return []


P = TypeVar("P", bound=type[ScanProtocol])


def register_protocol(cls: P) -> P:
    """Class decorator: register a protocol under its ``name`` (an error if taken)."""
    if cls.name in PROTOCOLS:
        raise EvaluationError(f"protocol {cls.name!r} is registered twice")
    PROTOCOLS[cls.name] = cls()
    return cls


def protocol_for(name: str) -> ScanProtocol:
    """The registered protocol ``name``.

    Parameters
    ----------
    name : str
        The ``protocol`` of a ``[[tables]]`` entry (an error names the known ones).
    """
    return cast(ScanProtocol, protocol_rules(name))
