"""Writing a semantic map: ROS map_server YAML + PNG coloured by class, a grey label image
with its value table, per-class probability layers (.npz) and a figure."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray
from PIL import Image

from placelab.mapping.grid import SemanticMap
from placelab.viz import MapBackground, class_colours, use_agg

#: Grey value of class k in the label image (0 = no information): 1-based, spread over 0-255.
UNKNOWN_VALUE = 0


def label_values(class_names: tuple[str, ...]) -> dict[int, str]:
    """``{grey value: class name}`` of the label image: evenly spread, 0 kept for unknown.

    Parameters
    ----------
    class_names : tuple[str, ...]
        The K classes, in code order.

    Returns
    -------
    dict[int, str]
        Class ``k`` at grey value ``(k + 1) * (255 // (K + 1))``.
    """
    step = 255 // (len(class_names) + 1)
    return {step * (k + 1): c for k, c in enumerate(class_names)}


@dataclass(frozen=True)
class SemanticMapFiles:
    """The files :func:`write_semantic_map` wrote.

    Attributes
    ----------
    yaml : Path
        The map_server YAML (``<name>.yaml``).
    image : Path
        The RGB image coloured by class (``<name>.png``).
    labels : Path
        The grey label image (``<name>_labels.png``).
    layers : Path
        The per-class probability layers (``<name>_layers.npz``).
    figure : Path or None
        The figure (``<name>_figure.png``), or None (``figure=False``).
    """

    yaml: Path
    image: Path
    labels: Path
    layers: Path
    figure: Path | None


def _hex_rgb(colour: str) -> tuple[int, int, int]:
    c = colour.lstrip("#")
    return (int(c[0:2], 16), int(c[2:4], 16), int(c[4:6], 16))


def write_semantic_map(
    smap: SemanticMap,
    out_dir: str | Path,
    *,
    name: str = "semantic_map",
    poses: ArrayLike | None = None,
    title: str = "",
    figure: bool = True,
    background: MapBackground | None = None,
) -> SemanticMapFiles:
    """Write ``smap`` into ``out_dir`` (created if missing).

    - ``<name>.yaml`` + ``<name>.png``: map_server geometry (resolution, origin) over an RGB
      image coloured by class (white = no information), so the map overlays the robot's own
      map in RViz; the YAML also lists the classes and the label image's values.
    - ``<name>_labels.png``: one grey value per class (``label_values``; 0 = no information).
    - ``<name>_layers.npz``: ``belief`` (K, H, W), ``weight`` (H, W), ``class_names``,
      ``resolution``, ``origin`` (row 0 at the bottom, as the grids of :mod:`placelab.io`).
    - ``<name>_figure.png`` (unless ``figure=False``): the map with a legend outside it,
      over the occupancy of ``background`` (the building's walls, else the scans' end points:
      :func:`placelab.viz.map_background`) so that it can be compared with the building, and,
      given ``poses`` (M, 3), the trajectory.

    Parameters
    ----------
    smap : SemanticMap
        The map.
    out_dir : str or Path
        Folder of the files (created if missing).
    name : str, default="semantic_map"
        Stem of the files.
    poses : array-like of shape (M, 3), or None, default=None
        The trajectory drawn on the figure (None: none).
    title : str, default=""
        The figure's title (empty: "semantic map: most probable class per cell").
    figure : bool, default=True
        Write the figure.
    background : MapBackground or None, default=None
        The occupancy drawn under the figure's class colours (None: none).

    Returns
    -------
    SemanticMapFiles
        The files written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    codes = smap.labels()
    colours = class_colours(list(smap.class_names))
    lut = np.array([_hex_rgb(colours[c]) for c in smap.class_names] + [(255, 255, 255)],
                   dtype=np.uint8)  # fmt: skip
    rgb = lut[np.where(codes >= 0, codes, len(smap.class_names))]
    image = out / f"{name}.png"
    Image.fromarray(rgb[::-1]).save(image)  # image row 0 is the top: flip the grid
    values = label_values(smap.class_names)
    grey_lut = np.array([*values, UNKNOWN_VALUE], dtype=np.uint8)
    labels = out / f"{name}_labels.png"
    Image.fromarray(grey_lut[np.where(codes >= 0, codes, len(smap.class_names))][::-1]).save(labels)
    doc = {
        "image": image.name,
        "resolution": smap.resolution,
        "origin": [smap.origin[0], smap.origin[1], 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        "classes": list(smap.class_names),
        "label_image": labels.name,
        "label_values": {int(v): c for v, c in values.items()},
    }
    yml = out / f"{name}.yaml"
    yml.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    layers = out / f"{name}_layers.npz"
    np.savez_compressed(
        layers,
        belief=smap.belief,
        weight=smap.weight,
        class_names=np.array(smap.class_names, dtype=str),
        resolution=np.float64(smap.resolution),
        origin=np.array(smap.origin, dtype=np.float64),
    )
    fig_path = out / f"{name}_figure.png" if figure else None
    if fig_path is not None:
        _figure(smap, rgb, fig_path, colours, poses, title, background)
    return SemanticMapFiles(yml, image, labels, layers, fig_path)


def _figure(
    smap: SemanticMap,
    rgb: NDArray[np.uint8],
    path: Path,
    colours: dict[str, str],
    poses: ArrayLike | None,
    title: str,
    background: MapBackground | None = None,
) -> None:
    import matplotlib.pyplot as plt

    fig = _draw(smap, rgb, colours, poses, title, background)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def _draw(
    smap: SemanticMap,
    rgb: NDArray[np.uint8],
    colours: dict[str, str],
    poses: ArrayLike | None,
    title: str,
    background: MapBackground | None = None,
) -> Any:
    """The semantic-map figure (a matplotlib Figure): the occupancy (walls or scan end points)
    first, the class colours over it (cells without votes transparent, so the walls around
    the coloured cells show), the trajectory, and the legend below the map."""
    use_agg()
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    h, w = smap.shape
    aspect = h / max(w, 1)
    fig, ax = plt.subplots(figsize=(8, max(3.0, min(12.0, 8 * aspect))))
    handles: list[Any] = []
    if background is not None and background.walls is not None and len(background.walls):
        from matplotlib.collections import LineCollection

        segs = np.asarray(background.walls, dtype=np.float64).reshape(-1, 2, 2)
        ax.add_collection(LineCollection(list(segs), colors="black", linewidths=0.8, zorder=1))
        handles.append(Line2D([], [], color="black", lw=0.8, label="walls"))
    elif background is not None and background.endpoints is not None:
        e = np.asarray(background.endpoints, dtype=np.float64).reshape(-1, 2)
        ax.scatter(e[:, 0], e[:, 1], s=0.3, c="#222222", alpha=0.5, linewidths=0, zorder=1)
        handles.append(Line2D([], [], color="#222222", marker=".", ls="", label="laser hits"))
    rgba = np.zeros((*rgb.shape[:2], 4), dtype=np.uint8)
    rgba[..., :3] = rgb
    rgba[..., 3] = np.where(smap.labels() >= 0, 230, 0)  # no information: transparent
    ax.imshow(rgba, origin="lower", extent=smap.extent, interpolation="nearest", zorder=2)
    if poses is not None:
        p = np.asarray(poses, dtype=np.float64)
        ax.plot(p[:, 0], p[:, 1], "-", color="k", lw=0.6, alpha=0.6, label="trajectory", zorder=3)
    handles = [Patch(color=colours[c], label=c) for c in smap.class_names] + handles
    if poses is not None:
        handles.append(Line2D([], [], color="k", lw=0.6, alpha=0.6, label="trajectory"))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.set_title(title or "semantic map: most probable class per cell")
    fig.tight_layout()
    # below the map, not over it: a legend inside the axes hides cells of the map
    fig.legend(
        handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0),
        ncol=max(1, min(5, len(handles))), fontsize=8, frameon=False,
    )  # fmt: skip
    return fig
