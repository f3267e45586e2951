"""The ``transfer`` protocol: train on every scan of ``[train_data]``, test on every scan of
each building of ``[data]``; with ``variants``, once per ablation variant (its own training
data, features and apply-time switches), one row per variant in the report."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.experiment import DataSpec, TableSpec, VariantSpec
from placelab.evaluation.protocols.base import (
    FeatureCache,
    ScanProtocol,
    Split,
    SplitData,
    register_protocol,
)
from placelab.scan import ScanSet

#: ``train_data.laser = "match"``: simulate the training scans in each test log's own beam
#: layout (its ``meta["sensor"]``, set by the ``real-logs`` source), so one variant covers
#: real logs of different lasers.
MATCH_LASER = "match"


def matched_train_specs(spec: DataSpec, data: Mapping[str, ScanSet]) -> dict[str, DataSpec]:
    """The training data of each test building: ``spec`` itself, or with ``laser =
    "match"`` the building's own laser preset (an error when a building names none).

    Parameters
    ----------
    spec : DataSpec
        The training data section.
    data : mapping of str to ScanSet
        The test buildings (a ``real-logs`` source sets each one's ``meta["sensor"]``).
    """
    if spec.laser != MATCH_LASER:
        return {b: spec for b in data}
    out = {}
    for b, s in data.items():
        sensor = s.meta.get("sensor")
        if not sensor:
            raise EvaluationError(
                f'train_data.laser = "match": test building {b!r} names no sensor (the '
                f"real-logs source sets one per log entry)"
            )
        out[b] = replace(spec, laser=_layout_laser(str(sensor), s))
    return out


def _layout_laser(preset: str, scans: ScanSet) -> str:
    """``preset``, or ``preset@angle_min,increment,n_beams`` (radians) with the log's own beam
    layout when the preset's differs (361 beams over 180 deg where the preset has 360)."""
    from placelab.sim import laser_preset

    try:
        base = laser_preset(preset)
    except ValueError as exc:
        raise EvaluationError(f"real log sensor {preset!r}: {exc}") from exc
    lay = scans.layout
    if base.layout.matches(lay):
        return preset
    return f"{preset}@{lay.angle_min!r},{lay.angle_increment!r},{lay.n_beams}"


def _transfer_splits(
    tag: str, train_data: dict[str, ScanSet], data: dict[str, ScanSet], feats: FeatureCache
) -> list[Split]:
    """Train on every building of ``train_data``, test on each building of ``data``."""
    src = list(train_data)
    train_sets = [train_data[b] for b in src]
    train = train_sets[0] if len(train_sets) == 1 else ScanSet.concat(train_sets)
    x_train = np.concatenate([feats(s) for s in train_sets])
    name = "+".join(src)
    return [Split(f"{tag}->{b}", name, b, train, s, x_train, feats(s)) for b, s in data.items()]


def _variant_fit_id(v: VariantSpec, test: str) -> str:
    """What a variant's fit depends on: its training data and features (not ``adapt``)."""
    return json.dumps([v.train_data.to_dict(), v.features, test], sort_keys=True, default=str)


def tested_buildings(table: TableSpec, data: SplitData) -> dict[str, ScanSet]:
    """The test buildings of a table: its ``tests``, else every building of the data."""
    missing = [b for b in table.tests if b not in data.data]
    if missing:
        raise EvaluationError(
            f"table {table.id}: tests {missing} are not buildings of the data {list(data.data)}"
        )
    return {b: s for b, s in data.data.items() if not table.tests or b in table.tests}


def variant_train_data(table: TableSpec, data: SplitData, variant: str) -> dict[str, ScanSet]:
    """Every training building of ``variant`` over the table's test buildings (for the
    data summary).

    Parameters
    ----------
    table : TableSpec
        A table that lists ``variant``.
    data : SplitData
        The repetition's data.
    variant : str
        The variant's id.
    """
    spec = data.exp.variants[variant].train_data
    specs = matched_train_specs(spec, tested_buildings(table, data))
    unique = {json.dumps(sp.to_dict(), sort_keys=True): sp for sp in specs.values()}
    return {b: s for spec in unique.values() for b, s in data.train_for(spec).items()}


@register_protocol
class TransferProtocol(ScanProtocol):
    """Train on ``[train_data]`` (or each variant's), test on each building of ``[data]``."""

    name = "transfer"
    text = (
        "transfer: train on every scan of the training data, test on every scan of the "
        "evaluation data"
    )
    needs_train_data = True
    takes_variants = True

    def splits(self, table: TableSpec, data: SplitData) -> list[Split]:
        if table.variants:
            return self._variant_splits(table, data)
        exp = data.exp
        assert data.train_data is not None and exp.train_data is not None
        # short column names: the training source ("fr-synthetic") rather than every building
        return _transfer_splits(exp.train_data.source, data.train_data, data.data, data.feats())

    def _variant_splits(self, table: TableSpec, data: SplitData) -> list[Split]:
        """The splits of every variant of ``table`` (``<variant>:<source>-><test>``)."""
        out: list[Split] = []
        for vid in table.variants:
            v = data.exp.variants[vid]
            feats = data.feats(v.features)
            tag = f"{v.id}:{v.train_data.source}"
            tests = tested_buildings(table, data)
            for test, spec in matched_train_specs(v.train_data, tests).items():
                for split in _transfer_splits(
                    tag, data.train_for(spec), {test: data.data[test]}, feats
                ):
                    out.append(
                        replace(
                            split,
                            features=v.features,
                            variant=v.id,
                            adapt=v.adapt,
                            lag=v.lag,
                            align=v.align,
                            fit_id=_variant_fit_id(v, split.test_building),
                        )
                    )
        return out
