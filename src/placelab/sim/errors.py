"""Errors of the simulator."""

from __future__ import annotations

from placelab.exceptions import PlacelabError


class SimError(PlacelabError, ValueError):
    """A simulator request that cannot be met: unknown building style or suite, a laser
    layout that makes no sense, a world without free space, a route that cannot be planned.

    The message says what was received and what was expected.
    """
