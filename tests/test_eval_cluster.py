"""Experiments whose fits run elsewhere (local processes, a Dask cluster) give the results of a
run in this process."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from placelab.cli.app import main
from placelab.evaluation import EvaluationError, dask_backend, scheduler_address

TINY = """
name = "tiny-cluster"
title = "tiny protocol run"
seed = 3

[data]
source = "fr-synthetic"
scale = 0.04
options = { buildings = ["synth-fr52", "synth-fr79"] }

[methods.svm-b]
model = "svm-b"

[methods.dbmm]
model = "dbmm"
params = { cv = 2 }

[[tables]]
id = "IV"
title = "intra"
protocol = "intra"
methods = ["svm-b", "dbmm"]
figures = []
"""


def _cells(report: Path) -> dict[str, object]:
    """Every table cell's metrics (wall times left out: they differ from run to run)."""
    doc = json.loads((report / "results.json").read_text())
    out: dict[str, object] = {}
    for exp in doc["experiments"]:
        for table in exp["tables"]:
            for cell in table["cells"]:
                metrics = {k: v for k, v in cell["metrics"].items() if "seconds" not in k}
                out[f"{table['id']}/{cell['split']}/{cell['method']}"] = metrics
    return out


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, object]]:
    d = tmp_path_factory.mktemp("cluster")
    (d / "tiny.toml").write_text(TINY)
    assert main(["evaluate", str(d / "tiny.toml"), "-o", str(d / "local"), "--no-figures"]) == 0
    return d, _cells(d / "local")


def test_parallel_local_fits_equal_the_serial_run(tiny: tuple[Path, dict[str, object]]) -> None:
    d, want = tiny
    args = ["evaluate", str(d / "tiny.toml"), "-o", str(d / "jobs"), "--no-figures", "-j", "2"]
    assert main(args) == 0
    assert _cells(d / "jobs") == want and len(want) >= 4


def test_fits_on_a_dask_cluster_equal_the_local_run(tiny: tuple[Path, dict[str, object]]) -> None:
    distributed = pytest.importorskip("distributed")
    d, want = tiny
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        args = ["evaluate", str(d / "tiny.toml"), "-o", str(d / "dask"), "--no-figures",
                "--scheduler", cluster.scheduler_address]  # fmt: skip
        assert main(args) == 0
        with distributed.Client(cluster.scheduler_address) as client:
            # the fits really ran there: the scheduler keeps a record of their tasks
            prefixes = client.run_on_scheduler(
                lambda dask_scheduler: len(dask_scheduler.task_prefixes)
            )
        assert prefixes > 0
    assert _cells(d / "dask") == want


def test_scheduler_from_the_environment_and_unreachable_scheduler(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("PLACELAB_DASK_SCHEDULER", " tcp://127.0.0.1:1 ")
    assert scheduler_address(None) == "tcp://127.0.0.1:1"
    assert scheduler_address("tcp://h:8786") == "tcp://h:8786"
    pytest.importorskip("distributed")
    with (
        pytest.raises(EvaluationError, match="cannot reach a Dask scheduler"),
        dask_backend("tcp://127.0.0.1:1", timeout=1.0),
    ):
        pass
