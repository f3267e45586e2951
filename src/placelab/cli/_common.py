"""Shared bits of the CLI: consoles (results on stdout, progress and messages on stderr)."""

from __future__ import annotations

from rich.console import Console

#: Tables and results go to stdout, so they can be piped.
out = Console(highlight=False, soft_wrap=True)
#: Progress bars, warnings and errors go to stderr.
err = Console(stderr=True, highlight=False, soft_wrap=True)  # error lines stay whole
