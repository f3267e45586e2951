"""What a user says about reading an input, as one record: :class:`ReaderOptions`.

Every command that reads scans takes the same options (``--format``, ``--skip-bad``,
``--topic``, ``--odom-topic``, ``--layout``, ``--laser``, ``--range-max``, ``--labels``); the CLI
builds one :class:`ReaderOptions` from them and the readers take it
(:func:`placelab.io.read_scans`, :func:`placelab.io.iter_scans`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

#: The laser choices of a CARMEN log.
LASERS = ("front", "rear", "merge")


@dataclass(frozen=True)
class ReaderOptions:
    """The reader options of one or more inputs.

    Each option applies to the formats whose reader takes it (see
    :data:`placelab.io.auto.READER_OPTIONS`) and is ignored for the others, so one record
    serves a command line that mixes, say, a CARMEN log and a bag. ``None`` means "the
    reader's default".

    Parameters
    ----------
    format : str or None
        Input format, one of :data:`placelab.io.FORMATS`; ``None``: from the path.
    skip_bad : bool
        Skip bad records (lines, messages) instead of raising; they are counted and listed
        in the scans' meta (``skipped``).
    topic : str or None
        ``sensor_msgs/LaserScan`` topic of a bag (default: the only one).
    odom_topic : str or None
        ``nav_msgs/Odometry`` topic for poses (default: the only one, else ``/tf``).
    layout : str or None
        Beam angles of a CARMEN log, ``"START:STEP"`` in degrees (e.g. ``"-90:0.5"``).
    laser : str or None
        CARMEN laser: ``"front"``, ``"rear"`` or ``"merge"`` (front + rear -> 360 degrees).
    range_max : float or None
        Largest valid range (m); default: from the input.
    labels : Path or None
        Labels applied after reading (:func:`placelab.io.read_labels_for`): a label CSV, a
        labelled map or labelled polygons. Scan indices of a CSV count through all inputs
        read together, in the order given.
    """

    format: str | None = None
    skip_bad: bool = False
    topic: str | None = None
    odom_topic: str | None = None
    layout: str | None = None
    laser: str | None = None
    range_max: float | None = None
    labels: Path | None = None

    def __post_init__(self) -> None:
        if self.laser is not None:
            # a StrEnum member (the CLI's choice) is stored as its plain value
            object.__setattr__(self, "laser", str(self.laser))
            if self.laser not in LASERS:
                raise ValueError(f"laser={self.laser!r}; expected one of {list(LASERS)}")
        if self.labels is not None:
            object.__setattr__(self, "labels", Path(self.labels))

    def reader_kwargs(self) -> dict[str, Any]:
        """The per-format reader options as keyword arguments (no ``format``, no ``labels``).

        Returns
        -------
        dict
            ``skip_bad``, ``topic``, ``odom_topic``, ``layout``, ``laser``, ``range_max``.
        """
        kw = asdict(self)
        del kw["format"], kw["labels"]
        return kw
