"""Every result table of a small run is unchanged by a refactor of the evaluation package.

The expected files under ``tests/data/eval-regression/`` were written by the code before the
protocols became plug-ins (commit 2c8b476, ``python tests/test_eval_regression.py``): the
seed-table protocols (intra, cross), a transfer table with ablation variants and the domain
score, the two COLD protocols and the RGB-D experiment, on the tiny fakes of
``test_eval_fakes`` / ``test_cold_protocol`` (and the real LBP features and RGB-D models at a
tiny size). What a run cannot repeat (times, dates, versions, paths) is left out of the
comparison; numbers are compared to 9 significant digits. ``rgbd.json`` is the results.json of
the former RGB-D runner (its own schema, ``kind = "rgbd"``); the RGB-D protocols of the one
runner are compared with it cell by cell (:func:`rgbd_tables`).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from placelab.evaluation import Components, parse_experiment, run_experiment, write_report
from test_cold_protocol import SEQS, fake_family
from test_eval_fakes import FakeModel, fake_features, fake_load

EXPECTED = Path(__file__).parent / "data" / "eval-regression"

LASER = """
name = "regression"
title = "every protocol of the laser runner on fakes"
seed = 3
repetitions = 2
[train_data]
source = "fr-synthetic"
[data]
source = "fr-synthetic"
[methods.a]
model = "a"
label = "model A"
[methods.b]
model = "b"
params = { C = 0.2 }
[methods.c]
model = "c"
sweep = { C = [0.5, 2.0] }
[[variants]]
id = "plain"
[[variants]]
id = "capped"
range_cap = 5.0
[[variants]]
id = "aligned"
align = "standardise"
[[tables]]
id = "III"
title = "intra"
protocol = "intra"
methods = ["a", "b", "c"]
best_of = ["a", "b"]
[[tables]]
id = "V"
title = "cross"
protocol = "cross"
methods = ["a", "b"]
[[tables]]
id = "T"
title = "transfer"
protocol = "transfer"
methods = ["a"]
domain_score = true
[[tables]]
id = "S"
title = "ablation"
protocol = "transfer"
methods = ["a", "b"]
variants = ["plain", "capped", "aligned"]
tests = ["b"]
domain_score = true
"""

COLD = """
name = "cold-regression"
title = "the COLD protocols on fakes"
[data]
source = "cold"
[methods.a]
model = "a"
[methods.b]
model = "b"
[methods.dbmm]
model = "dbmm"
[[tables]]
id = "F3"
title = "conditions"
protocol = "cold-conditions"
methods = ["dbmm"]
best_of = ["a", "b"]
[[tables]]
id = "F4"
title = "paths"
protocol = "cold-paths"
methods = ["dbmm"]
best_of = ["a", "b"]
"""

#: The RGB-D experiment of the pinned run (then ``kind = "rgbd"`` with its own schema and
#: runner; ``repetitions = 2`` random splits, two buildings, thetas 2 and 8, cv = 2 on both
#: models) in the schema of every experiment: the RGB-D protocols of the one runner.
RGBD = """
name = "rgbd-regression"
repetitions = 2
[data]
source = "rgbd-sim"
options = { n_buildings = 2, frames_per_run = 24, size = [64, 48] }
[features]
thetas = [2, 8]
[methods.dbmm]
model = "dbmm-rgbd"
label = "DBMM"
params = { cv = 2 }
components = true
[methods.recommended]
model = "dbmm-learned-rgbd"
label = "learned DBMM"
params = { cv = 2 }
[[tables]]
id = "random"
protocol = "rgbd-random"
methods = ["dbmm", "recommended"]
figures = []
[[tables]]
id = "runs"
protocol = "rgbd-runs"
methods = ["dbmm", "recommended"]
figures = []
[[tables]]
id = "lobo"
protocol = "rgbd-lobo"
methods = ["dbmm", "recommended"]
figures = []
"""

#: Keys whose values a rerun cannot repeat.
VOLATILE = {
    "created", "versions", "command", "seconds", "fit_seconds", "predict_seconds",
    "source_path", "placelab_version",
}  # fmt: skip


def _model(name: str, params: Any, seed: int) -> FakeModel:
    return FakeModel(C={"a": 1.0, "b": 0.3, "dbmm": 3.0}.get(name, 1.0) * params.get("C", 1.0))


def _cold_load(spec: Any, seed: int) -> dict[str, Any]:
    return {fam: fake_family(fam, seed + k) for k, fam in enumerate(SEQS)}


def run_all(out: Path) -> dict[str, Path]:
    """Run the three experiments; returns ``{name: results.json}``."""
    laser = Components(load_data=fake_load, extract_features=fake_features, make_model=_model)
    cold = Components(load_data=_cold_load, extract_features=fake_features, make_model=_model)
    paths = {}
    for name, text, comp in (("laser", LASER, laser), ("cold", COLD, cold)):
        res = run_experiment(parse_experiment(text), components=comp)
        write_report(res, out / name, figures=False)
        paths[name] = out / name / "results.json"
    res_rgbd = run_experiment(parse_experiment(RGBD))
    write_report(res_rgbd, out / "rgbd", figures=False)
    paths["rgbd"] = out / "rgbd" / "results.json"
    return paths


def normalised(o: Any) -> Any:
    """``o`` without the volatile keys, floats to 9 significant digits."""
    if isinstance(o, dict):
        return {k: normalised(v) for k, v in o.items() if k not in VOLATILE}
    if isinstance(o, list):
        return [normalised(v) for v in o]
    if isinstance(o, float):
        return float(f"{o:.9g}")
    return o


def _diff(a: Any, b: Any, where: str = "") -> str | None:
    """Where ``a`` and ``b`` first differ (None: equal)."""
    if isinstance(a, dict) and isinstance(b, dict):
        if list(a) != list(b):
            return f"{where}: keys {list(a)} != {list(b)}"
        for k in a:
            d = _diff(a[k], b[k], f"{where}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{where}: {len(a)} items != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            d = _diff(x, y, f"{where}[{i}]")
            if d:
                return d
        return None
    if isinstance(a, float) and isinstance(b, float):
        # to 1e-8 relative, not the rounded digits alone: a value on a rounding boundary of its
        # ninth digit flips with the last bit a new NumPy or BLAS gives it (a Brier score of
        # 0.00347454271 against the stored ...72 after a package update)
        same = math.isclose(a, b, rel_tol=1e-8, abs_tol=1e-12)
        return None if same else f"{where}: {a!r} != {b!r}"
    return None if a == b else f"{where}: {a!r} != {b!r}"


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    return run_all(tmp_path_factory.mktemp("regression"))


@pytest.mark.parametrize("name", ["laser", "cold"])
def test_results_equal_the_pre_refactor_run(results: dict[str, Path], name: str) -> None:
    got = normalised(json.loads(results[name].read_text()))
    want = json.loads((EXPECTED / f"{name}.json").read_text())
    assert _diff(got, want) is None, _diff(got, want)


def rgbd_tables(results_json: dict[str, Any]) -> dict[str, Any]:
    """What the pinned RGB-D run's results.json held, from a results.json of the one runner:
    every (protocol, theta, column) cell with its per-split metrics, the features per theta and
    the frames."""
    (exp,) = results_json["experiments"]
    cells = [c for t in exp["tables"] for c in t["rgbd"]]
    data = exp["data"]["data"]
    counts: dict[str, int] = {}
    for b in data.values():
        for run in b["class_counts"].values():
            for c, n in run.items():
                counts[c] = counts.get(c, 0) + n
    return {
        "data": {"n_frames": sum(b["frames"] for b in data.values()),
                 "class_counts": dict(sorted(counts.items())), "buildings": list(data)},
        "n_features": {str(c["theta"]): c["n_features"] for c in cells},
        "cells": cells,
    }  # fmt: skip


def test_rgbd_results_equal_the_run_of_the_former_rgbd_runner(results: dict[str, Path]) -> None:
    """The RGB-D experiment, now protocols of the one runner, gives every cell of the pinned
    run of its former runner (``kind = "rgbd"``, evaluation/rgbd.py) to 9 digits."""
    got = normalised(rgbd_tables(json.loads(results["rgbd"].read_text())))
    old = json.loads((EXPECTED / "rgbd.json").read_text())
    want = {
        "data": {k: old["data"][k] for k in ("n_frames", "class_counts", "buildings")},
        "n_features": old["n_features"],
        "cells": old["cells"],
    }
    assert want["cells"] and len(want["cells"]) == 3 * 2 * 5  # protocols x thetas x columns
    assert _diff(got, want) is None, _diff(got, want)


def test_the_comparison_sees_a_changed_cell() -> None:
    want = json.loads((EXPECTED / "laser.json").read_text())
    changed = json.loads(json.dumps(want))
    cell = changed["experiments"][0]["tables"][0]["cells"][0]["metrics"]
    cell["f_bar"]["mean"] = float(np.nextafter(cell["f_bar"]["mean"], 200.0)) + 1e-6
    assert _diff(changed, want) is not None


if __name__ == "__main__":  # write the expected files (only with the code they pin)
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        # rgbd.json stays the run of the former RGB-D runner (its layout is not the runner's)
        for name, path in run_all(Path(tmp)).items():
            if name == "rgbd":
                continue
            js = normalised(json.loads(path.read_text()))
            (EXPECTED / f"{name}.json").write_text(json.dumps(js, indent=0, sort_keys=False))
    sys.exit(0)
