"""The tables of ``benchmarks/bench_halves.py``: its F-bar is the scoring rule's, and the
record's cells are the means over both ways of what each row measured."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from sklearn.metrics import f1_score

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_halves import fbar, write_record


def test_fbar_is_the_macro_f_over_the_true_classes() -> None:
    rng = np.random.default_rng(0)
    truth = rng.choice(["corridor", "room", "doorway"], size=300, p=[0.5, 0.45, 0.05])
    pred = rng.choice(["corridor", "room", "doorway", "hall"], size=300)  # hall: never true
    present = sorted(set(truth.tolist()))
    want = 100 * f1_score(truth, pred, labels=present, average="macro")
    assert abs(fbar(truth, pred) - want) < 1e-9
    assert fbar(truth, truth) == 100.0


def _half(direction: str, filt: float, svm_b: float, probe: float) -> dict:
    members = {"svm_b": svm_b, "svm_p": 40.0, "svm_bp": 45.0, "gbt": 50.0}
    return {"set": "intel-lab", "direction": direction, "variant": "dbmm-learned",
            "filter_test": filt, "members_test": members, "probe_hgb_test": probe}  # fmt: skip


def test_the_record_has_the_means_of_both_ways(tmp_path) -> None:
    rows = [
        _half("1->2", 70.0, 60.0, 55.0), _half("2->1", 60.0, 50.0, 53.0),
        {"sim": "intel-0.3", "variant": "dbmm-learned", "oof_fbar_offsets": 66.25,
         "intel-lab": 64.6, "intel-lab_recall": "corr 77", "aces": 97.3},
    ]  # fmt: skip
    path = tmp_path / "16-halves.json"
    write_record(path, rows)
    tables = json.loads(path.read_text())["tables"]
    cells = tables[0]["rows"][0]["cells"]
    assert tables[0]["rows"][0]["key"] == "intel-lab:dbmm-learned"
    assert cells[:3] == ["65.0", "70.0 / 60.0", "55.0 (svm_b)"]
    assert cells[3].startswith("svm_b 55.0 / svm_p 40.0") and cells[4] == "54.0"
    sim = tables[1]
    assert sim["columns"] == ["model", "intel-lab", "aces", "oof intel-0.3"]
    assert sim["rows"] == [{"key": "dbmm-learned", "cells": ["64.6", "97.3", "66.2"]}]
