"""Building geometry of the real labelled maps: corridor widths, room sizes, door widths.

Run: ``python benchmarks/measure_maps.py [--data ../shared/datasets-raw]``. Reads the
human-labelled ipa maps ``training_{Fr52,Fr101,intel}.png`` (77 room, 115 corridor, 179
doorway; 0.05 m/pixel as the ipa code assumes) and prints, per map and pooled:

* corridor width: twice the distance to the nearest non-corridor pixel, sampled on the
  corridor's skeleton (its medial axis), so each point of the centre line counts once;
* rooms: area (m^2) and the two sides of the minimum-area rectangle around each connected
  room component (>= 2 m^2), the shorter as "width";
* doors: the longer side of the minimum-area rectangle of each doorway component (the opening
  width; the shorter side is how deep the labeller drew it).

The simulator's realism part ``geometry`` draws corridor and door widths from these
measurements (``FITTED_CORRIDOR_WIDTH``, ``FITTED_DOOR_WIDTH`` in ``placelab.sim.buildings``);
the procedural room sizes already span the measured ones (docs/simulator.md).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from PIL import Image
from scipy import ndimage
from skimage.measure import label, regionprops
from skimage.morphology import skeletonize

REPO = Path(__file__).resolve().parents[1]
VRF = "ipa-freiburg-labeled-maps/training_maps/voronoi_random_field_training/training_maps"
RES = 0.05


def _rect_sides(coords: np.ndarray) -> tuple[float, float]:
    """Sides (m, shorter first) of the minimum-area rectangle of pixel coordinates."""
    import shapely

    pts = shapely.MultiPoint((coords[:, ::-1] + 0.5) * RES)
    rect = pts.buffer(RES / 2, cap_style="square").minimum_rotated_rectangle
    xy = np.asarray(rect.exterior.coords)
    a, b = np.hypot(*(xy[1] - xy[0])), np.hypot(*(xy[2] - xy[1]))
    return (min(a, b), max(a, b))


def measure(img: np.ndarray) -> dict[str, np.ndarray]:
    corridor = img == 115
    dt = ndimage.distance_transform_edt(corridor) * RES
    skel = skeletonize(corridor)
    widths = 2.0 * dt[skel]
    widths = widths[widths > 0.6]  # skeleton spurs at the corridor's corners
    rooms, doors_w = [], []
    for reg in regionprops(label(img == 77, connectivity=1)):
        area = reg.area * RES**2
        if area >= 2.0:
            w, d = _rect_sides(reg.coords)
            rooms.append((area, w, d))
    for reg in regionprops(label(img == 179, connectivity=2)):
        if reg.area * RES**2 >= 0.05:
            doors_w.append(_rect_sides(reg.coords)[1])
    r = np.asarray(rooms).reshape(-1, 3)
    return {
        "corridor_width": widths,
        "room_area": r[:, 0],
        "room_width": r[:, 1],
        "room_depth": r[:, 2],
        "door_width": np.asarray(doors_w),
    }


def _q(v: np.ndarray) -> str:
    if len(v) == 0:
        return "-"
    p = np.percentile(v, [10, 50, 90])
    return f"{p[0]:.2f} / {p[1]:.2f} / {p[2]:.2f} (n={len(v)})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=REPO.parent / "shared" / "datasets-raw")
    args = ap.parse_args()
    pooled: dict[str, list[np.ndarray]] = {}
    print("| map | quantity | p10 / median / p90 |")
    print("|---|---|---|")
    for name in ("Fr52", "Fr101", "intel"):
        img = np.asarray(Image.open(args.data / VRF / f"training_{name}.png").convert("L"))
        m = measure(img)
        for k, v in m.items():
            print(f"| {name} | {k} | {_q(v)} |")
            pooled.setdefault(k, []).append(v)
    for k, vs in pooled.items():
        print(f"| all | {k} | {_q(np.concatenate(vs))} |")


if __name__ == "__main__":
    main()
