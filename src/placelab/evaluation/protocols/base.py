"""The protocol interface the runner calls, the split record it returns, and the data a
protocol splits.

A protocol decides which scans train and which test (:meth:`ScanProtocol.splits`); the runner
fits and applies every method of a table on every split, the same way for every protocol. A
protocol may add tables of its own computed from the predictions (records, also written to
results.json), a markdown section and figures (the COLD protocols' per-sequence hit rates and
their Fig. 3 / Fig. 4 analogues). Protocols are stateless objects registered by name
(:func:`register_protocol`); :func:`protocol_for` returns the one a table names.
"""

from __future__ import annotations

import json
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, TypeVar, cast

import numpy as np

from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.experiment import DataSpec, Experiment, TableSpec
from placelab.evaluation.registry import PROTOCOLS, protocol_rules
from placelab.evaluation.results import ExperimentResult, TableResult
from placelab.scan import ScanSet


@dataclass
class Split:
    """One train/test split of a protocol (``id`` e.g. ``fr52`` or ``fr52->fr101``)."""

    id: str
    train_building: str
    test_building: str
    train: ScanSet
    test: ScanSet
    X_train: np.ndarray
    X_test: np.ndarray
    #: the feature configuration of ``X_train``/``X_test`` (None: the experiment's)
    features: Mapping[str, Any] | None = None
    #: the ablation variant the split belongs to (``""``: none)
    variant: str = ""
    #: adapt the fitted classifier to the test scans before classifying them
    adapt: bool = False
    #: fixed lag (m) of the test posteriors (None: causal); label-free alignment of X_test
    lag: float | None = None
    align: str = "none"
    #: splits with the same ``fit_id`` share their fits (``""``: the split's own ``id``):
    #: variants that differ only by adaptation train the same classifier
    fit_id: str = ""

    @property
    def fit_key(self) -> str:
        return self.fit_id or self.id


#: ``(scans, feature configuration) -> (M, D)`` features (the runner's injected extractor).
Extractor = Callable[[ScanSet, Mapping[str, Any]], np.ndarray]


class FeatureCache:
    """Features of scan sets under one configuration, each scan set computed once."""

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
    feature configuration."""

    def __init__(
        self,
        exp: Experiment,
        get: Callable[[DataSpec, str], dict[str, ScanSet]],
        extract: Extractor,
    ) -> None:
        self.exp = exp
        self._get = get
        self._extract = extract
        self._train: dict[str, dict[str, ScanSet]] = {}
        self._feats: dict[str, FeatureCache] = {}
        self.data = get(exp.data, "data")
        self.train_data = None if exp.train_data is None else self.train_for(exp.train_data)

    def train_for(self, spec: DataSpec) -> dict[str, ScanSet]:
        key = json.dumps(spec.to_dict(), sort_keys=True, default=str)
        if key not in self._train:
            self._train[key] = self._get(spec, f"train:{key}")
        return self._train[key]

    def feats(self, config: Mapping[str, Any] | None = None) -> FeatureCache:
        cfg = self.exp.features if config is None else config
        key = json.dumps(dict(cfg), sort_keys=True, default=str)
        if key not in self._feats:
            self._feats[key] = FeatureCache(self._extract, cfg)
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

    @abstractmethod
    def splits(self, table: TableSpec, data: SplitData) -> list[Split]:
        """The train/test splits of ``table`` over one repetition's ``data``."""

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
    """The registered protocol ``name``."""
    return cast(ScanProtocol, protocol_rules(name))
