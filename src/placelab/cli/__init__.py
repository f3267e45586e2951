"""The ``placelab`` command line (typer). Each command lives in its own module."""

from placelab.cli.app import app, main

__all__ = ["app", "main"]
