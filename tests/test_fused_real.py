"""The fused model's whole CLI chain on a real log of ../shared (CSAIL, a development log):
``mapbuild`` -> ``segment`` -> ``simulate --map`` -> ``train --map`` -> ``classify -m`` ->
``score``, the simulation at a small scale to keep it short."""

from __future__ import annotations

import csv
import io
import json
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np
import pytest

from placelab.cli.app import main
from placelab.io import read_scans
from placelab.mapping import FusedModel

VALUES = "77=room,115=corridor,179=doorway"
LABELS = Path(__file__).resolve().parents[1] / "benchmarks/real-labels/csail-labels.csv"


def _run(*args: str) -> str:
    buf = io.StringIO()
    with redirect_stdout(buf):
        assert main(list(args)) == 0, args
    return buf.getvalue()


@pytest.mark.shared
@pytest.mark.slow
def test_fused_chain_on_the_csail_log(datasets_raw: Path, tmp_path: Path) -> None:
    log = str(datasets_raw / "radish-carmen-corrected/csail-corrected.log.gz")
    _run("mapbuild", log, "-o", str(tmp_path / "map"))
    yml, seg = tmp_path / "map/map.yaml", tmp_path / "seg/labels.png"
    _run("segment", str(yml), "-o", str(seg))
    _run("simulate", "--map", str(yml), "--labels", str(seg), "--values", VALUES,
         "--sensor", "sick-361", "--scale", "0.2", "-o", str(tmp_path / "sim"))  # fmt: skip
    model = tmp_path / "fused.skops"
    text = _run("train", str(tmp_path / "sim"), "--map", str(yml), "--map-labels", str(seg),
                "--values", VALUES, "-o", str(model), "--no-validate")  # fmt: skip
    assert "fused model on" in text and ", map " in text
    pred = tmp_path / "pred.csv"
    text = _run("classify", log, "-m", str(model), "-o", str(pred))
    # the log's own built map holds every pose: no pose is refused, every scan looked up
    assert "of 406 scans on a labelled cell" in text and "no pose 0" in text
    scored = json.loads(_run("score", str(pred), "--labels", str(LABELS), "--json"))
    entry = scored["entries"][0]
    assert entry["n"] > 350
    # the lookup alone scores 60.1 on this log, the fused model 69.1 trained at full scale
    # and 56.8 at this scale when the test was written (docs/own-building.md); one far below
    # would mean the lookup's columns were read wrong
    assert entry["f_bar"] > 45.0
    # the file gives the CSV's posteriors again on the real log
    back = FusedModel.load(model)
    with pred.open() as fh:
        rows = list(csv.DictReader(fh))
    cols = [f"p_{c}" for c in back.classes_.tolist()]
    got = np.array([[float(r[c]) for c in cols] for r in rows])
    assert np.allclose(got, back.predict_proba(read_scans(log)), atol=1e-6)
