"""Running an experiment's fits on a Dask cluster, through joblib's Dask backend.

The runner hands its fits to :class:`joblib.Parallel`; inside :func:`dask_backend` joblib sends
them to the cluster's workers instead of local processes. Each fit is seeded, so the results
equal those of a local run.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

from placelab.evaluation.errors import EvaluationError

#: Environment variable naming a Dask scheduler when ``--scheduler`` is not given.
SCHEDULER_ENV = "PLACELAB_DASK_SCHEDULER"


def scheduler_address(option: str | None) -> str | None:
    """The scheduler to use: the option, else ``$PLACELAB_DASK_SCHEDULER``, else None (local).

    Parameters
    ----------
    option : str or None
        The ``--scheduler`` option (None or ``""``: not given).
    """
    addr = option or os.environ.get(SCHEDULER_ENV) or None
    return addr.strip() if addr else None


@contextmanager
def dask_backend(address: str, *, timeout: float = 10.0) -> Iterator[int]:
    """Connect to the Dask scheduler at ``address`` and make joblib run on it while the
    context is open.

    Parameters
    ----------
    address : str
        The scheduler's address (``tcp://host:8786``).
    timeout : float, default=10.0
        Seconds to wait for the scheduler.

    Yields
    ------
    int
        The ``n_jobs`` to give the runner (-1: all workers).

    Raises
    ------
    EvaluationError
        dask.distributed is not installed or the scheduler cannot be reached within
        ``timeout`` seconds.
    """
    try:
        from distributed import Client
        from joblib import parallel_config
    except ImportError as exc:
        raise EvaluationError(
            f'--scheduler {address}: Dask is not installed; pip install "placelab[dask]"'
        ) from exc
    try:
        client = Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        raise EvaluationError(
            f"--scheduler {address}: cannot reach a Dask scheduler there within {timeout:g} s "
            f"({exc}); start one with 'dask scheduler' and workers with 'dask worker ADDRESS'"
        ) from exc
    try:
        with parallel_config(backend="dask"):
            yield -1
    finally:
        client.close()
