"""Room kinds and building styles, as data.

A :class:`RoomKind` says how big a kind of room is, which class label it carries, how it opens
to the corridor (a door of 0.8-1.2 m, or an open front like a printer alcove) and what furniture
it holds. A :class:`BuildingStyle` names the corridor layout and the mix of room kinds. Add a
style by adding an entry to :data:`STYLES` (``kinds`` and ``weights``) and, when it needs a new
corridor layout, a layout name handled by :func:`placelab.sim.buildings.generate_building`.
"""

from __future__ import annotations

from dataclasses import dataclass

from placelab.sim.errors import SimError


@dataclass(frozen=True)
class Furniture:
    """``count`` (min, max) items of one furniture type (see ``buildings._FURNITURE``)."""

    item: str
    count: tuple[int, int]


@dataclass(frozen=True)
class RoomKind:
    """A kind of room.

    Parameters
    ----------
    name : str
        Kind id, e.g. ``"office"``.
    label : str
        Class label of scans taken inside (``"room"`` in the FR styles, the kind itself
        in the COLD style).
    width : tuple[float, float]
        (min, max) extent along the corridor (m).
    depth : tuple[float, float]
        (min, max) extent away from the corridor (m).
    furniture : tuple[Furniture, ...]
        What stands in it.
    door : tuple[float, float], default=(0.8, 1.2)
        (min, max) door opening (m).
    open_front : bool, default=False
        No door: the room opens to the corridor over most of its width.
    skew : float, default=0.3
        Probability that the back wall is not parallel to the corridor.
    """

    name: str
    label: str
    width: tuple[float, float]
    depth: tuple[float, float]
    furniture: tuple[Furniture, ...]
    door: tuple[float, float] = (0.8, 1.2)
    open_front: bool = False
    skew: float = 0.3


def _f(item: str, lo: int, hi: int) -> Furniture:
    return Furniture(item, (lo, hi))


_OFFICE_FURN = (
    _f("desk", 1, 3),
    _f("shelf", 1, 3),
    _f("cabinet", 0, 2),
    _f("chair", 1, 3),
    _f("bin", 0, 2),
)

#: Rooms of the Freiburg-like styles; all carry the class label ``room``.
FR_KINDS: dict[str, RoomKind] = {
    "office": RoomKind("office", "room", (3.0, 4.5), (4.0, 6.0), _OFFICE_FURN),
    "double-office": RoomKind(
        "double-office", "room", (4.5, 6.5), (4.5, 6.5), (*_OFFICE_FURN, _f("desk", 1, 2))
    ),
    "lab": RoomKind(
        "lab",
        "room",
        (5.5, 8.0),
        (5.0, 7.0),
        (_f("table", 1, 2), _f("shelf", 1, 3), _f("machine", 1, 3), _f("robot", 0, 2)),
    ),
    "meeting": RoomKind(
        "meeting",
        "room",
        (5.0, 7.5),
        (4.5, 6.5),
        (_f("table", 1, 1), _f("chair", 2, 6), _f("shelf", 0, 2)),
    ),
    "storage": RoomKind(
        "storage", "room", (2.5, 3.5), (3.0, 5.0), (_f("shelf", 2, 4), _f("cabinet", 0, 2))
    ),
}

#: COLD-style rooms: the class label is the kind.
COLD_KINDS: dict[str, RoomKind] = {
    "terminal_room": RoomKind(
        "terminal_room",
        "terminal_room",
        (5.0, 7.0),
        (4.5, 6.0),
        (_f("desk", 3, 6), _f("chair", 2, 5), _f("shelf", 0, 1)),
    ),
    "robotics_lab": RoomKind(
        "robotics_lab",
        "robotics_lab",
        (6.0, 8.5),
        (5.0, 7.0),
        (_f("table", 1, 2), _f("machine", 2, 4), _f("robot", 1, 3), _f("shelf", 1, 2)),
    ),
    "one_person_office": RoomKind(
        "one_person_office",
        "one_person_office",
        (2.8, 3.8),
        (3.8, 5.0),
        (_f("desk", 1, 1), _f("shelf", 1, 2), _f("chair", 1, 1), _f("bin", 0, 1)),
    ),
    "two_person_office": RoomKind(
        "two_person_office",
        "two_person_office",
        (4.2, 5.5),
        (4.2, 5.5),
        (_f("desk", 2, 2), _f("shelf", 1, 3), _f("chair", 2, 2), _f("cabinet", 0, 1)),
    ),
    "conference_room": RoomKind(
        "conference_room",
        "conference_room",
        (6.0, 8.0),
        (5.0, 6.5),
        (_f("table", 1, 1), _f("chair", 4, 8)),
        door=(1.0, 1.2),
    ),
    "printer_area": RoomKind(
        "printer_area",
        "printer_area",
        (2.5, 3.5),
        (2.0, 3.0),
        (_f("printer", 1, 2), _f("cabinet", 0, 1)),
        open_front=True,
        skew=0.0,
    ),
    "kitchen": RoomKind(
        "kitchen",
        "kitchen",
        (3.0, 4.5),
        (3.5, 5.0),
        (_f("counter", 1, 2), _f("table", 0, 1), _f("chair", 0, 3), _f("bin", 1, 2)),
    ),
    "bathroom": RoomKind(
        "bathroom",
        "bathroom",
        (2.5, 4.0),
        (3.5, 5.0),
        (_f("stalls", 1, 1), _f("counter", 0, 1)),
        skew=0.0,
    ),
}


#: Furniture of an FR101-like hall (an open area with tables, benches, shelves, exhibits).
HALL_KIND = RoomKind(
    "hall",
    "hall",
    (10.0, 14.0),
    (9.0, 12.0),
    (
        _f("table", 2, 4),
        _f("chair", 2, 8),
        _f("shelf", 1, 3),
        _f("cabinet", 1, 3),
        _f("machine", 0, 2),
        _f("bin", 1, 3),
    ),
)


@dataclass(frozen=True)
class BuildingStyle:
    """A building style.

    Parameters
    ----------
    name : str
        Style id.
    layout : str
        Corridor layout (``"compact"``, ``"long"``, ``"hall"``, ``"cold"``).
    kinds : tuple[tuple[RoomKind, float], ...]
        Room kinds and their relative frequencies.
    required : tuple[RoomKind, ...], default=()
        Kinds that appear at least once (placed first).
    doorway_label : str or None, default='doorway'
        Class of the door regions, or None (doors take the room's label).
    hall_label : str, default='hall'
        Class of the hall (``"hall"`` layout only).
    hall_kind : RoomKind or None, default=None
        The hall's furniture (its size comes from the layout).
    description : str, default=''
        One line for docs and the CLI.
    """

    name: str
    layout: str
    kinds: tuple[tuple[RoomKind, float], ...]
    required: tuple[RoomKind, ...] = ()
    doorway_label: str | None = "doorway"
    hall_label: str = "hall"
    hall_kind: RoomKind | None = None
    description: str = ""


_FR_MIX = (
    (FR_KINDS["office"], 5.0),
    (FR_KINDS["double-office"], 2.0),
    (FR_KINDS["lab"], 1.0),
    (FR_KINDS["meeting"], 0.7),
    (FR_KINDS["storage"], 0.6),
)

#: The building styles. ``fr52``/``fr79``/``fr101`` are aliases of the FR-like styles.
STYLES: dict[str, BuildingStyle] = {
    "compact": BuildingStyle(
        "compact", "compact", _FR_MIX, description="FR52-like: rooms on a short T-shaped corridor"
    ),
    "long": BuildingStyle(
        "long", "long", _FR_MIX, description="FR79-like: one long corridor, rooms on both sides"
    ),
    "hall": BuildingStyle(
        "hall",
        "hall",
        _FR_MIX,
        hall_kind=HALL_KIND,
        description="FR101-like: corridors, rooms and a large hall",
    ),
    "cold": BuildingStyle(
        "cold",
        "cold",
        tuple((k, 2.0 if "office" in k.name else 1.0) for k in COLD_KINDS.values()),
        required=tuple(COLD_KINDS.values()),
        doorway_label=None,
        description="COLD-like: nine classes (corridor + eight room kinds)",
    ),
}
_ALIASES = {"fr52": "compact", "fr79": "long", "fr101": "hall"}


def get_style(name: str) -> BuildingStyle:
    """The style called ``name`` (or one of its aliases ``fr52``, ``fr79``, ``fr101``).

    Parameters
    ----------
    name : str
        A style name of :data:`STYLES` or an alias (``fr52``, ``fr79``, ``fr101``).

    Returns
    -------
    BuildingStyle
        The style.
    """
    key = _ALIASES.get(name, name)
    if key not in STYLES:
        raise SimError(
            f"unknown building style {name!r}; expected one of {sorted(STYLES) + sorted(_ALIASES)}"
        )
    return STYLES[key]
