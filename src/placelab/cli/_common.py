"""Shared bits of the CLI: consoles (results on stdout, progress and messages on stderr)."""

from __future__ import annotations

from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

#: Tables and results go to stdout, so they can be piped.
out = Console(highlight=False, soft_wrap=True)
#: Progress bars, warnings and errors go to stderr.
err = Console(stderr=True, highlight=False, soft_wrap=True)  # error lines stay whole


class RichProgress:
    """A rich progress bar on stderr for :func:`placelab.evaluation.run_experiment`."""

    def __init__(self, label: str) -> None:
        self.label = label
        self._bar = Progress(
            TextColumn("[bold]{task.fields[label]}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TextColumn("{task.description}"),
            console=err,
            transient=False,
        )
        self._task: Any = None

    def __enter__(self) -> RichProgress:
        self._bar.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._bar.stop()

    def start(self, total: int) -> None:
        self._task = self._bar.add_task("", total=total, label=self.label)

    def step(self, description: str) -> None:
        if self._task is not None:
            self._bar.update(self._task, advance=1, description=description)
