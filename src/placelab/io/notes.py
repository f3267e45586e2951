"""The notes of a library run: what a command prints on stderr, kept in order and passed on
as they happen (a fit or a long read takes seconds to minutes)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field


@dataclass
class NoteLog:
    """Notes collected in order and handed to ``notify`` as each is said.

    Attributes
    ----------
    notify : callable or None, default=None
        Called with each note as it happens (None: only collected).
    lines : list of str
        The notes said so far, in order; empty notes are not kept.
    """

    notify: Callable[[str], None] | None = None
    lines: list[str] = field(default_factory=list)

    def say(self, line: str) -> None:
        """Keep ``line`` and pass it to ``notify``; an empty line is ignored.

        Parameters
        ----------
        line : str
            The note.
        """
        if not line:
            return
        self.lines.append(line)
        if self.notify is not None:
            self.notify(line)
