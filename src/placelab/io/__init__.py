"""Readers and writers: files on disk -> :class:`~placelab.scan.ScanSet` and back."""

from placelab.io.errors import InputError
from placelab.io.scanset import SCANSET_FORMAT_VERSION, read_scanset, write_scanset

__all__ = ["SCANSET_FORMAT_VERSION", "InputError", "read_scanset", "write_scanset"]
