"""Errors of the readers and writers."""

from __future__ import annotations

from pathlib import Path

from placelab.exceptions import PlacelabError


class InputError(PlacelabError, ValueError):
    """A file that cannot be read as what it claims to be.

    The message names the file and, where it applies, the line (1-based) or message index, and
    says what was expected. ``option`` names the command-line option a bad value came from,
    when it came from one (the CLI shows the error as a usage error on that option).
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | Path | None = None,
        line: int | None = None,
        index: int | None = None,
        option: str | None = None,
    ) -> None:
        self.option = option
        self.path = None if path is None else str(path)
        self.line = line
        self.index = index
        where = ""
        if self.path is not None:
            where = self.path
            if line is not None:
                where += f", line {line}"
            if index is not None:
                where += f", message {index}"
            where += ": "
        super().__init__(where + message)
        self.reason = message
