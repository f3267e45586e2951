"""Shared bits of the CLI: consoles (results on stdout, progress and messages on stderr)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer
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


def _check_output(path: Path, option: str, *, create_parent: bool = True) -> Path:
    """Check an output file path before the work that fills it: it must not be a folder nor
    lie under a file; its missing parent folders are created. Fails at once with a usage
    error naming ``option`` and the path (the one place the commands check their outputs)."""
    if path.is_dir():
        raise typer.BadParameter(f"{path} is a folder; expected a file name", param_hint=option)
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise typer.BadParameter(
                    f"{path}: {parent} is a file, so nothing can be written under it",
                    param_hint=option,
                )
            break
    if create_parent:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise typer.BadParameter(
                f"{path}: cannot create its folder {path.parent}: {exc}", param_hint=option
            ) from None
    return path
