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
    """One train/test split of a protocol.

    Attributes
    ----------
    id : str
        The split id (e.g. ``fr52`` or ``fr52->fr101``).
    train_building, test_building : str
        The buildings (or training source) of the training and the test records.
    train, test : ScanSet
        The training and the test records (frame sets in the RGB-D protocols).
    X_train, X_test : np.ndarray
        ``(M_train, D)`` and ``(M_test, D)`` features of ``train`` and ``test``.
    features : mapping of str to Any or None
        The feature configuration of ``X_train``/``X_test`` (None: the experiment's).
    variant : str
        The ablation variant the split belongs to (``""``: none).
    adapt : bool
        Adapt the fitted classifier to the test scans before classifying them.
    lag : float or None
        Fixed lag (m) of the test posteriors (None: causal).
    align : str, default="none"
        Label-free alignment of ``X_test``.
    fit_id : str
        Splits with the same ``fit_id`` share their fits (``""``: the split's own ``id``):
        variants that differ only by adaptation train the same classifier.
    seed_offset : int
        Added to the repetition's seed for this split's fits (the RGB-D protocols seed each
        building left out on its own).
    """

    id: str
    train_building: str
    test_building: str
    train: ScanSet
    test: ScanSet
    X_train: np.ndarray
    X_test: np.ndarray
    features: Mapping[str, Any] | None = None
    variant: str = ""
    adapt: bool = False
    lag: float | None = None
    align: str = "none"
    fit_id: str = ""
    seed_offset: int = 0

    @property
    def fit_key(self) -> str:
        return self.fit_id or self.id
