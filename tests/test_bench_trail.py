"""``benchmarks/bench_trail.py``: the trees with and without the trail block, per scan."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_trail import main, score


def test_score_counts_an_answer_outside_the_labels_as_wrong() -> None:
    truth = np.array(["corridor", "corridor", "room", "room"])
    f, rec = score(truth, np.array(["corridor", "hall", "room", "room"]))
    assert rec == {"corridor": 50.0, "room": 100.0}
    assert 0.0 < f < 100.0
    _, rec1 = score(truth[:2], np.array(["corridor", "hall"]))  # one labelled class
    assert rec1 == {"corridor": 50.0}


def test_prints_both_inputs_per_log_and_protocol(datasets_raw: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    main(["--set", "csail", "--scale", "0.05", "--d-max", "1.5"])
    lines = capsys.readouterr().out.strip().splitlines()
    protos = [ln.split()[1] for ln in lines]
    assert protos == ["sim", "1->2", "2->1"]
    for ln in lines:
        assert "HC " in ln and "HCT " in ln and "HCTg " in ln
        assert "HCT - HC" in ln and "HCTg - HC" in ln
        assert "d_max 1.5 gap 0" in ln
