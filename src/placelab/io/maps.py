"""Occupancy maps (ROS map_server YAML + PGM/PNG) and label images over them.

A ROS map YAML names the image and its geometry::

    image: map.pgm            # relative to the YAML file
    resolution: 0.05          # m per pixel
    origin: [-10.0, -5.0, 0.0]  # world pose (x, y, yaw) of the lower-left pixel
    negate: 0
    occupied_thresh: 0.65
    free_thresh: 0.196

As in map_server (``mode: trinary``, the default; ``scale`` is read the same way, as only
occupied/free/unknown matter here; ``raw`` is refused), a pixel of grey value ``v`` has
occupancy probability ``p = (255 - v) / 255`` (``v / 255`` when ``negate`` is 1): occupied when
``p > occupied_thresh``, free when ``p < free_thresh``, unknown otherwise. Grids here are
stored with row 0 at the *bottom* (``y = origin_y``), i.e. the image flipped upside down, so that
``cell (row, col)`` covers ``x in origin_x + [col, col + 1) * res``,
``y in origin_y + [row, row + 1) * res``. The origin's yaw is recorded but must be 0 (as
map_server assumes in practice).

A label image has the map's size; its pixel values name classes through a mapping
``{value: class name}`` (e.g. 77 room, 115 corridor, 179 doorway in the ipa Freiburg maps).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from placelab.io.errors import InputError
from placelab.scan import world_to_cells

_IMAGE_SUFFIXES = (".pgm", ".png", ".bmp", ".tif", ".tiff", ".jpg", ".jpeg", ".ppm")


@dataclass(frozen=True)
class OccupancyMap:
    """An occupancy grid.

    Attributes
    ----------
    occupied : NDArray[np.bool_]
        ``(H, W)`` bool, row 0 at the bottom.
    free : NDArray[np.bool_]
        ``(H, W)`` bool (neither occupied nor free = unknown).
    resolution : float
        Cell side (m).
    origin : tuple[float, float, float]
        World ``(x, y, yaw)`` of the lower-left corner of cell (0, 0) (m, m, rad).
    source : str
        The file read (YAML or image).
    meta : dict[str, Any], default={}
        What the map's YAML said besides the geometry (image, negate, thresholds).
    """

    occupied: NDArray[np.bool_]
    free: NDArray[np.bool_]
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)`` cells."""
        return self.occupied.shape

    @property
    def unknown(self) -> NDArray[np.bool_]:
        return ~(self.occupied | self.free)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(x0, x1, y0, y1)`` of the map in metres (for ``imshow(..., origin="lower")``)."""
        h, w = self.shape
        x0, y0 = self.origin[0], self.origin[1]
        return (x0, x0 + w * self.resolution, y0, y0 + h * self.resolution)

    def cells(
        self, xy: ArrayLike
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
        """``(rows, cols, inside)`` of world points ``(M, 2)``; rows/cols are 0 where not inside."""
        return world_to_cells(xy, self.origin, self.resolution, self.shape)

    def centres(self, rows: ArrayLike, cols: ArrayLike) -> NDArray[np.float64]:
        """World ``(M, 2)`` centres of cells."""
        r = np.asarray(rows, dtype=np.float64)
        c = np.asarray(cols, dtype=np.float64)
        return np.column_stack(
            [
                self.origin[0] + (c + 0.5) * self.resolution,
                self.origin[1] + (r + 0.5) * self.resolution,
            ]
        )


@dataclass(frozen=True)
class LabelMap:
    """Per-cell class labels on an occupancy map's grid.

    Attributes
    ----------
    codes : NDArray[np.int64]
        ``(H, W)`` int64 codes into ``class_names``; -1 = no label.
    class_names : tuple[str, ...]
        The classes, in the order of the value mapping.
    resolution, origin
        As the map's.
    source : str
        The label image read.
    """

    codes: NDArray[np.int64]
    class_names: tuple[str, ...]
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = ""

    @property
    def shape(self) -> tuple[int, int]:
        return self.codes.shape

    def lookup_codes(self, xy: ArrayLike) -> NDArray[np.int64]:
        """Label codes ``(M,)`` at world points ``(M, 2)`` (m); -1 outside the map or unlabeled."""
        row, col, inside = world_to_cells(xy, self.origin, self.resolution, self.shape)
        return np.where(inside, self.codes[row, col], -1)

    def lookup(self, xy: ArrayLike) -> NDArray[np.str_]:
        """Class names ``(M,)`` at world points ``(M, 2)`` (m); ``""`` where there is no label.

        This is how a pose (e.g. from a log) gets the label of the labelled map region it
        stands in.
        """
        lut = np.array([*self.class_names, ""], dtype=np.str_)
        return lut[self.lookup_codes(xy)]


def _read_image(path: Path, *, what: str, context: Path | None = None) -> NDArray[np.uint8]:
    """An 8-bit greyscale image as stored (row 0 = top)."""
    from PIL import Image, UnidentifiedImageError

    where = context or path
    if not path.is_file():
        raise InputError(f"{what}: image file {str(path)!r} not found", path=where)
    try:
        with Image.open(path) as im:
            if im.mode in ("I;16", "I;16B", "I"):
                a = np.asarray(im, dtype=np.float64)
                return np.clip(a / max(a.max(), 1.0) * 255.0, 0, 255).astype(np.uint8)
            grey = im if im.mode == "L" else im.convert("L")
            return np.array(grey, dtype=np.uint8)
    except (UnidentifiedImageError, OSError) as exc:
        raise InputError(
            f"{what}: cannot read {str(path)!r} as an image ({exc})", path=where
        ) from None


def _number(doc: Mapping[str, Any], key: str, default: float | None, path: Path) -> float:
    if key not in doc:
        if default is None:
            raise InputError(f"missing field {key!r} (expected a number)", path=path)
        return default
    v = doc[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise InputError(f"field {key!r}: expected a finite number, got {v!r}", path=path)
    return float(v)


def read_occupancy_map(
    path: str | Path,
    *,
    resolution: float | None = None,
    origin: tuple[float, float, float] | None = None,
    negate: bool | None = None,
    occupied_thresh: float | None = None,
    free_thresh: float | None = None,
) -> OccupancyMap:
    """Read a ROS map_server map: a YAML file, or an image with the geometry given here.

    Parameters
    ----------
    path : str or Path
        ``.yaml``/``.yml`` map description, or the image itself.
    resolution : float or None
        M/pixel; required for a bare image, overrides the YAML when given.
    origin : tuple[float, float, float] or None
        ``(x, y, yaw)`` of the lower-left pixel (default ``(0, 0, 0)`` for an image).
    negate, occupied_thresh, free_thresh
        As in map_server (defaults 0, 0.65, 0.196).

    Raises
    ------
    InputError
        The YAML is malformed or misses a field, the image is missing or
        unreadable, the numbers are out of range (the message names the file and field).
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("no such file (expected a ROS map YAML or an occupancy image)", path=path)
    doc: dict[str, Any] = {}
    if path.suffix.lower() in (".yaml", ".yml"):
        try:
            doc = yaml.safe_load(path.read_text()) or {}
        except (yaml.YAMLError, UnicodeDecodeError) as exc:
            raise InputError(f"not valid YAML ({exc})", path=path) from None
        if not isinstance(doc, dict):
            raise InputError(
                f"expected a mapping of map fields, got {type(doc).__name__}", path=path
            )
        if "image" not in doc or not isinstance(doc["image"], str):
            raise InputError("missing field 'image' (the map image file name)", path=path)
        img_path = Path(doc["image"])
        if not img_path.is_absolute():
            img_path = path.parent / img_path
        image = _read_image(img_path, what="field 'image'", context=path)
    elif path.suffix.lower() in _IMAGE_SUFFIXES:
        if resolution is None:
            raise InputError(
                "an occupancy image without a YAML needs resolution= (m/pixel)", path=path
            )
        img_path = path
        image = _read_image(path, what="occupancy map")
    else:
        raise InputError(
            f"unknown map file type {path.suffix!r}; expected .yaml/.yml or an image "
            f"({', '.join(_IMAGE_SUFFIXES)})",
            path=path,
        )
    res = float(resolution) if resolution is not None else _number(doc, "resolution", None, path)
    if not (res > 0 and math.isfinite(res)):
        raise InputError(f"field 'resolution': expected a positive number, got {res!r}", path=path)
    if origin is None:
        o = doc.get("origin", [0.0, 0.0, 0.0])
        if (
            not isinstance(o, list | tuple)
            or len(o) != 3
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in o)
        ):
            raise InputError(f"field 'origin': expected [x, y, yaw], got {o!r}", path=path)
        origin = (float(o[0]), float(o[1]), float(o[2]))
    if abs(origin[2]) > 1e-9:
        raise InputError(
            f"field 'origin': yaw {origin[2]!r} rad is not supported; expected 0", path=path
        )
    mode = doc.get("mode", "trinary")
    if mode not in ("trinary", "scale"):
        raise InputError(
            f"field 'mode': {mode!r} is not supported; expected trinary or scale", path=path
        )
    neg = bool(doc.get("negate", 0)) if negate is None else bool(negate)
    occ_t = (
        float(occupied_thresh)
        if occupied_thresh is not None
        else _number(doc, "occupied_thresh", 0.65, path)
    )
    free_t = (
        float(free_thresh) if free_thresh is not None else _number(doc, "free_thresh", 0.196, path)
    )
    if not (0.0 <= free_t <= occ_t <= 1.0):
        raise InputError(
            f"thresholds: expected 0 <= free_thresh <= occupied_thresh <= 1, got "
            f"free_thresh={free_t}, occupied_thresh={occ_t}",
            path=path,
        )
    v = np.flipud(image).astype(np.float64)
    p = v / 255.0 if neg else (255.0 - v) / 255.0
    occupied = p > occ_t
    free = p < free_t
    return OccupancyMap(
        occupied=occupied,
        free=free,
        resolution=res,
        origin=origin,
        source=str(path),
        meta={
            "image": str(img_path),
            "negate": neg,
            "occupied_thresh": occ_t,
            "free_thresh": free_t,
        },
    )


def _load_doc(path: Path, what: str) -> Any:
    """The parsed content of a JSON (by suffix) or YAML file; errors name the file and ``what``."""
    if not path.is_file():
        raise InputError(f"no such file (expected {what})", path=path)
    try:
        text = path.read_text()
        return json.loads(text) if path.suffix.lower() == ".json" else yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot parse {what} ({exc})", path=path) from None


def read_label_values(path: str | Path) -> dict[int, str | None]:
    """A value -> class mapping from a small YAML or JSON file.

    Either orientation is accepted: ``{77: room, 115: corridor}`` or ``{room: 77, corridor:
    115}`` (a class may list several values: ``{room: [77, 78]}``); ``null`` marks a value
    without a label.

    Parameters
    ----------
    path : str or Path
        The YAML or JSON file.

    Returns
    -------
    dict of int to str or None
        Pixel value -> class name (None: no label).
    """
    path = Path(path)
    doc = _load_doc(path, "a YAML/JSON value -> class mapping")
    if not isinstance(doc, dict) or not doc:
        raise InputError("expected a non-empty mapping of pixel value -> class name", path=path)
    return parse_label_values(doc, source=str(path))


def parse_label_values(doc: Mapping[Any, Any], *, source: str = "values") -> dict[int, str | None]:
    """Normalise a value mapping (see :func:`read_label_values`) to ``{int value: name}``.

    Parameters
    ----------
    doc : Mapping
        The value mapping, in either orientation.
    source : str, default='values'
        What it came from, for error messages.

    Returns
    -------
    dict of int to str or None
        Pixel value -> class name (None: no label).
    """
    out: dict[int, str | None] = {}

    def as_value(v: Any) -> int:
        try:
            iv = int(v)
        except (TypeError, ValueError):
            raise InputError(f"{source}: pixel value {v!r} is not an integer 0..255") from None
        if not (0 <= iv <= 255) or str(iv) != str(v).strip():
            raise InputError(f"{source}: pixel value {v!r} is not an integer 0..255")
        return iv

    for k, v in doc.items():
        if isinstance(k, int) or (isinstance(k, str) and k.strip().isdigit()):
            if v is not None and not (isinstance(v, str) and v):
                raise InputError(f"{source}: value {k}: expected a class name, got {v!r}")
            out[as_value(k)] = v
        elif isinstance(k, str):
            for iv in v if isinstance(v, list) else [v]:
                out[as_value(iv)] = k
        else:
            raise InputError(
                f"{source}: unexpected key {k!r}; expected pixel values or class names"
            )
    return out


def read_label_map(
    image_path: str | Path,
    values: Mapping[int, str | None],
    *,
    like: OccupancyMap | None = None,
    resolution: float | None = None,
    origin: tuple[float, float, float] | None = None,
    unlabeled: tuple[int, ...] = (0,),
    unknown: Literal["error", "unlabeled"] = "error",
) -> LabelMap:
    """Read a label image: pixel value -> class name through ``values``.

    Parameters
    ----------
    image_path : str or Path
        Greyscale image (PNG/PGM), same size as the map.
    values : Mapping[int, str or None]
        ``{pixel value: class name}``; a value mapped to None has no label.
    like : OccupancyMap or None
        The occupancy map the labels belong to (size, resolution and origin are taken
        from it, and the sizes must agree).
    resolution, origin
        Geometry when ``like`` is not given (resolution required then).
    unlabeled : tuple[int, ...]
        Pixel values that mean "no label" (walls, outside) unless ``values`` names
        them.
    unknown : {'error', 'unlabeled'}
        What to do with other pixel values: ``"error"`` (default) or ``"unlabeled"``.

    Raises
    ------
    InputError
        Missing/unreadable image, a size different from the map's, or a pixel value
        that is neither in ``values`` nor in ``unlabeled`` (with ``unknown="error"``).
    """
    image_path = Path(image_path)
    if not values:
        raise InputError(
            "empty value -> class mapping; expected e.g. {77: 'room'}", path=image_path
        )
    img = _read_image(image_path, what="label image")
    if like is not None:
        if img.shape != like.shape:
            raise InputError(
                f"label image is {img.shape[1]} x {img.shape[0]} pixels, expected "
                f"{like.shape[1]} x {like.shape[0]} like the map {like.source!r}",
                path=image_path,
            )
        res, org = like.resolution, like.origin
    else:
        if resolution is None:
            raise InputError(
                "label image without a map needs resolution= (m/pixel)", path=image_path
            )
        res, org = float(resolution), origin or (0.0, 0.0, 0.0)
    names: list[str] = []
    for v in values.values():
        if v is not None and v not in names:
            names.append(str(v))
    lut = np.full(256, -2, dtype=np.int64)  # -2 = not mapped
    for u in unlabeled:
        lut[int(u)] = -1
    for val, name in values.items():
        if not (0 <= int(val) <= 255):
            raise InputError(f"pixel value {val!r} is not in 0..255", path=image_path)
        lut[int(val)] = -1 if name is None else names.index(str(name))
    codes = lut[np.flipud(img)]
    bad = codes == -2
    if bad.any():
        vals, counts = np.unique(np.flipud(img)[bad], return_counts=True)
        if unknown == "error":
            r, c = np.argwhere(np.flipud(bad))[0]
            listing = ", ".join(
                f"{int(v)} ({int(n)} px)" for v, n in zip(vals, counts, strict=True)
            )
            raise InputError(
                f"pixel values not in the value mapping: {listing}, first at image row {r}, "
                f"column {c}; expected one of {sorted(int(k) for k in values)} "
                f"(or {list(unlabeled)} for no label); pass unknown='unlabeled' to ignore them",
                path=image_path,
            )
        if unknown != "unlabeled":
            raise InputError(f"unknown= must be 'error' or 'unlabeled', got {unknown!r}")
        codes[bad] = -1
    return LabelMap(
        codes=codes, class_names=tuple(names), resolution=res, origin=org, source=str(image_path)
    )


def read_label_polygons(path: str | Path) -> list[tuple[str, NDArray[np.float64]]]:
    """Labelled polygons (world coordinates, m) from a JSON or YAML file.

    Two layouts are read:

    * ``{"regions": [{"label": "room", "polygon": [[x, y], ...]}, ...]}``;
    * COLD ground truth ``labels.json``: ``{"rooms": {"<floor>-<CODE>-<n>": {"outline":
      [[[x0, y0, z], [x1, y1, z]], ...]}}}`` (outline = the polygon's edges); the label is
      ``CODE`` (e.g. ``CR``, ``1PO``, ``DW``).

    Returns ``[(label, (K, 2) vertices), ...]`` in file order.

    Parameters
    ----------
    path : str or Path
        A JSON or YAML file in one of the two layouts.
    """
    path = Path(path)
    doc = _load_doc(path, "labelled polygons, JSON or YAML")
    out: list[tuple[str, NDArray[np.float64]]] = []
    if isinstance(doc, dict) and isinstance(doc.get("regions"), list):
        for k, reg in enumerate(doc["regions"]):
            if not isinstance(reg, dict) or "label" not in reg or "polygon" not in reg:
                raise InputError(
                    f"regions[{k}]: expected {{label: ..., polygon: [[x, y], ...]}}, got {reg!r}",
                    path=path,
                )
            out.append((str(reg["label"]), _vertices(reg["polygon"], f"regions[{k}]", path)))
    elif isinstance(doc, dict) and isinstance(doc.get("rooms"), dict):
        for rid, room in doc["rooms"].items():
            parts = str(rid).split("-")
            if len(parts) < 3 or not isinstance(room, dict) or "outline" not in room:
                raise InputError(
                    f"rooms[{rid!r}]: expected id <floor>-<CODE>-<n> with an 'outline'", path=path
                )
            try:
                edges = np.asarray(room["outline"], dtype=np.float64)
            except (TypeError, ValueError):
                raise InputError(
                    f"rooms[{rid!r}].outline: not a list of edges", path=path
                ) from None
            if edges.ndim != 3 or edges.shape[1] != 2 or edges.shape[2] < 2:
                raise InputError(
                    f"rooms[{rid!r}].outline: expected edges [[x0, y0, z], [x1, y1, z]], got "
                    f"shape {edges.shape}",
                    path=path,
                )
            out.append(("-".join(parts[1:-1]), _vertices(edges[:, 0, :2], f"rooms[{rid!r}]", path)))
    else:
        raise InputError(
            "expected a mapping with 'regions' (list of {label, polygon}) or 'rooms' (COLD "
            "labels.json)",
            path=path,
        )
    if not out:
        raise InputError("no labelled polygons in the file", path=path)
    return out


def _vertices(value: Any, where: str, path: Path) -> NDArray[np.float64]:
    try:
        v = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{where}: polygon is not a list of [x, y] points", path=path) from None
    if v.ndim != 2 or v.shape[1] < 2 or len(v) < 3 or not np.isfinite(v).all():
        raise InputError(
            f"{where}: expected at least 3 finite [x, y] points, got shape {v.shape}", path=path
        )
    return v[:, :2]


def label_map_from_polygons(
    regions: Sequence[tuple[str, ArrayLike]],
    classes: Mapping[str, str | None],
    *,
    like: OccupancyMap,
    source: str = "",
) -> LabelMap:
    """Rasterise labelled polygons onto a map's grid (a cell takes the label of its centre).

    Where polygons overlap, the smaller one wins (doorways and alcoves drawn over rooms).

    Parameters
    ----------
    regions : Sequence[tuple[str, ArrayLike]]
        ``[(label, (K, 2) vertices in m), ...]`` (e.g. from :func:`read_label_polygons`).
    classes : Mapping[str, str or None]
        Polygon label -> class name (None: no label); a label missing from it is an
        error naming the missing labels.
    like : OccupancyMap
        The occupancy map whose grid the labels go on.
    source : str, default=''
        What the polygons came from, kept as the label map's ``source``.
    """
    import shapely

    missing = sorted({lab for lab, _ in regions} - set(classes))
    if missing:
        raise InputError(
            f"polygon labels {missing} are not in the class mapping {sorted(classes)}",
            path=source or None,
        )
    names: list[str] = []
    for c in classes.values():
        if c is not None and c not in names:
            names.append(str(c))
    polys = [(lab, shapely.Polygon(np.asarray(v, dtype=np.float64))) for lab, v in regions]
    polys = [(lab, p if p.is_valid else p.buffer(0)) for lab, p in polys]
    polys.sort(key=lambda lp: -lp[1].area)
    h, w = like.shape
    codes = np.full((h, w), -1, dtype=np.int64)
    res, (ox, oy) = like.resolution, like.origin[:2]
    for lab, poly in polys:
        cls = classes[lab]
        if cls is None or poly.is_empty:
            continue
        x0, y0, x1, y1 = poly.bounds
        c0, c1 = max(int((x0 - ox) / res), 0), min(int((x1 - ox) / res) + 1, w)
        r0, r1 = max(int((y0 - oy) / res), 0), min(int((y1 - oy) / res) + 1, h)
        if c0 >= c1 or r0 >= r1:
            continue
        gx, gy = np.meshgrid(
            ox + (np.arange(c0, c1) + 0.5) * res, oy + (np.arange(r0, r1) + 0.5) * res
        )
        inside = shapely.contains_xy(poly, gx.ravel(), gy.ravel()).reshape(gx.shape)
        codes[r0:r1, c0:c1][inside] = names.index(cls)
    return LabelMap(
        codes=codes, class_names=tuple(names), resolution=res, origin=like.origin, source=source
    )


def write_occupancy_map(occ: OccupancyMap, yaml_path: str | Path) -> Path:
    """Write ``occ`` as a ROS map_server map: ``yaml_path`` and a PNG beside it (same stem).

    Trinary, as map_saver writes it: occupied 0, free 254, unknown 205, with
    ``occupied_thresh`` 0.65 and ``free_thresh`` 0.196, so that :func:`read_occupancy_map` (and
    map_server) read back exactly ``occ.occupied`` / ``occ.free``. Returns the YAML's path.

    Parameters
    ----------
    occ : OccupancyMap
        The map.
    yaml_path : str or Path
        The YAML to write (the PNG goes beside it, same stem).

    Returns
    -------
    Path
        The YAML's path.
    """
    from PIL import Image

    yaml_path = Path(yaml_path)
    if yaml_path.suffix.lower() not in (".yaml", ".yml"):
        raise InputError("a map description must end in .yaml or .yml", path=yaml_path)
    if abs(occ.origin[2]) > 1e-9:
        raise InputError(f"origin yaw {occ.origin[2]!r} rad: expected 0", path=yaml_path)
    yaml_path.parent.mkdir(parents=True, exist_ok=True)
    image = yaml_path.with_suffix(".png")
    grey = np.full(occ.shape, 205, dtype=np.uint8)
    grey[occ.free] = 254
    grey[occ.occupied] = 0
    Image.fromarray(np.flipud(grey)).save(image)  # image row 0 is the top
    doc = {
        "image": image.name,
        "resolution": float(occ.resolution),
        "origin": [round(float(occ.origin[0]), 6), round(float(occ.origin[1]), 6), 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    yaml_path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return yaml_path
