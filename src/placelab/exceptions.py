"""Root of placelab's exception hierarchy.

Every package derives its own errors from :class:`PlacelabError`, so a caller can catch
everything placelab raises on bad input with one ``except`` clause, and the CLI can turn
them into a one-line message instead of a traceback.
"""


class PlacelabError(Exception):
    """Base class of every error placelab raises on purpose."""
