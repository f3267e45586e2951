"""Tiny stand-ins for the simulator, feature extractor and models, to test the evaluation
runner and reports in isolation (the real components are exercised by the CLI tests)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from sklearn.linear_model import LogisticRegression

from placelab.evaluation import Components, DataSpec
from placelab.scan import BeamLayout, ScanSet

CLASSES = ("corridor", "room", "doorway")


def fake_building(name: str, seed: int, n: int = 40, n_runs: int = 2) -> ScanSet:
    """``n`` scans per run; the class sets the mean range, so a classifier can learn it."""
    rng = np.random.default_rng(seed)
    parts = []
    for r in range(n_runs):
        labels = np.repeat(np.arange(3), [n // 2, n // 3, n - n // 2 - n // 3])
        means = np.array([6.0, 3.0, 1.2])[labels]
        ranges = np.abs(rng.normal(means[:, None], 0.8, size=(n, 16))) + 0.1
        t = np.arange(n, dtype=np.float64)
        poses = np.column_stack([t * 0.3, np.sin(t / 5.0) + r, np.zeros(n)])
        parts.append(
            ScanSet(
                ranges,
                BeamLayout.from_fov(360.0, 16),
                range_min=0.0,
                range_max=20.0,
                timestamps=t,
                poses=poses,
                labels=labels,
                class_names=CLASSES,
                runs=[f"{name}/run-{r}"] * n,
                meta={"building": name, "walls": [[0.0, -1.0, 12.0, -1.0], [0.0, 3.0, 12.0, 3.0]]},
            )
        )
    return ScanSet.concat(parts)


def fake_load(spec: DataSpec, seed: int) -> dict[str, ScanSet]:
    return {b: fake_building(b, seed + k) for k, b in enumerate(("a", "b"))}


def fake_features(scans: ScanSet, config: Mapping[str, Any]) -> np.ndarray:
    r = np.asarray(scans.ranges)
    return np.column_stack([r.mean(axis=1), r.std(axis=1), r.min(axis=1), r.max(axis=1)])


class FakeModel:
    """A LogisticRegression with the models' ``runs`` keyword (ignores it)."""

    def __init__(self, C: float = 1.0) -> None:
        self.C = C

    def set_params(self, **kw: Any) -> FakeModel:
        for k, v in kw.items():
            setattr(self, k, v)
        return self

    def fit(self, X: np.ndarray, y: np.ndarray, runs: Any = None) -> FakeModel:
        self.lr_ = LogisticRegression(C=self.C, max_iter=500).fit(X, y)
        self.classes_ = self.lr_.classes_
        return self

    def predict_proba(self, X: np.ndarray, runs: Any = None) -> np.ndarray:
        return self.lr_.predict_proba(X)


def fake_components() -> Components:
    return Components(
        load_data=fake_load,
        extract_features=fake_features,
        make_model=lambda name, params, seed: FakeModel(**dict(params)),
    )


FAKE_TOML = """
name = "fake"
title = "Fake experiment"
seed = 3
repetitions = 2

[data]
source = "fr-synthetic"

[methods.lr]
model = "svm-b"
label = "LR"

[methods.lr-weak]
model = "svm-p"
label = "LR weak"
params = { C = 0.001 }

[methods.sweep]
model = "dbmm"
sweep = { C = [0.01, 1.0] }
fit_once = true

[[tables]]
id = "III"
title = "intra"
protocol = "intra"
methods = ["lr", "lr-weak"]
figures = ["bars"]

[[tables]]
id = "IV"
title = "best vs sweep"
protocol = "intra"
methods = ["lr", "sweep"]
best_of = ["lr", "lr-weak"]
figures = ["maps", "confusion", "bars", "reliability"]

[[tables]]
id = "V"
title = "cross"
protocol = "cross"
methods = ["lr"]
figures = ["confusion"]
"""
