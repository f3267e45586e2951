"""The seed paper's protocols over the runs of buildings (Tables III-V): ``intra`` and
``cross``."""

from __future__ import annotations

from abc import abstractmethod

import numpy as np

from placelab.evaluation.errors import EvaluationError
from placelab.evaluation.experiment import TableSpec
from placelab.evaluation.protocols.base import ScanProtocol, Split, SplitData, register_protocol
from placelab.scan import ScanSet


def split_runs(data: SplitData, building: str, s: ScanSet) -> tuple[ScanSet, ScanSet]:
    """The training run and the test run of a building (the experiment's ``train_run`` and
    ``test_run``, indices into its runs)."""
    exp = data.exp
    runs = s.run_names
    need = max(exp.train_run, exp.test_run) + 1
    if len(runs) < need:
        raise EvaluationError(
            f"building {building!r} has runs {list(runs)}; the intra-building protocol needs "
            f"run {exp.train_run} for training and run {exp.test_run} for testing"
        )
    return s.by_run(runs[exp.train_run]), s.by_run(runs[exp.test_run])


def run_rows(s: ScanSet, sub: ScanSet) -> np.ndarray:
    """The rows of ``s`` in the runs of ``sub`` (``sub`` selects whole runs of ``s``)."""
    return np.isin(s.runs, np.unique(sub.runs))


def part_split(
    data: SplitData, split_id: str, a: str, b: str, train: ScanSet, test: ScanSet
) -> Split:
    """A split training on ``train`` (runs of building ``a``) and testing on ``test`` (runs
    of building ``b``), with their rows of the buildings' cached features."""
    d, feats = data.data, data.feats()
    return Split(split_id, a, b, train, test, feats(d[a])[run_rows(d[a], train)],
                 feats(d[b])[run_rows(d[b], test)])  # fmt: skip


class _RunProtocol(ScanProtocol):
    """A protocol of (training building, test building) pairs over the buildings' runs."""

    @abstractmethod
    def pairs(self, buildings: list[str], table: TableSpec) -> list[tuple[str, str]]:
        """The ``(training building, test building)`` pairs, in table order."""

    def splits(self, table: TableSpec, data: SplitData) -> list[Split]:
        parts = {b: split_runs(data, b, s) for b, s in data.data.items()}
        return [
            part_split(data, a if a == b else f"{a}->{b}", a, b, parts[a][0], parts[b][1])
            for a, b in self.pairs(list(data.data), table)
        ]


@register_protocol
class IntraProtocol(_RunProtocol):
    """Per building: train on run ``train_run``, test on run ``test_run``."""

    name = "intra"
    text = (
        "intra-building: train on one run of the building, test on another run of the same building"
    )

    def pairs(self, buildings: list[str], table: TableSpec) -> list[tuple[str, str]]:
        return [(b, b) for b in buildings]


@register_protocol
class CrossProtocol(_RunProtocol):
    """Every ordered pair of buildings A != B: train on A's training run, test on B's test
    run."""

    name = "cross"
    text = (
        "cross-building: train on the training run of building A, test on the test run of "
        "building B (column A->B)"
    )

    def pairs(self, buildings: list[str], table: TableSpec) -> list[tuple[str, str]]:
        out = [(a, b) for a in buildings for b in buildings if a != b]
        if not out:
            raise EvaluationError(
                f"table {table.id}: the cross-building protocol needs at least two buildings, "
                f"got {buildings}"
            )
        return out
