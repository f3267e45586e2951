"""The record of one train/test split a protocol returns (apart from the protocol interface,
so that the fit and apply helpers of :mod:`.fitting` can take it without importing the
interface that calls them)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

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
    #: added to the repetition's seed for this split's fits (the RGB-D protocols seed each
    #: building left out on its own)
    seed_offset: int = 0

    @property
    def fit_key(self) -> str:
        return self.fit_id or self.id
