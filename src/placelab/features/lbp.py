"""Local binary pattern (LBP) histograms of grey and depth images, the seed's RGB-D features.

Per image (grey, and depth converted to 8 bits) and per cell of an optional ``grid``:

1. **Codes.** The LBP code of a pixel compares it with ``P`` neighbours on a circle of radius
   ``R`` pixels, neighbour ``p`` at row offset ``-R sin(2 pi p / P)`` and column offset
   ``R cos(2 pi p / P)`` (offsets rounded to 5 decimals), sampled by bilinear interpolation
   with 0 outside the image; bit ``p`` is set when ``neighbour - centre >= 0``. This is
   scikit-image's ``local_binary_pattern(image, P, R, method="default")``, arithmetic for
   arithmetic (tested equal); the kernel here is compiled with numba and histograms in the
   same pass.
2. **Uniformity.** ``U(code)`` is the number of 0/1 transitions around the circular ``P``-bit
   pattern (0, 2, 4, ..., at most ``P``). Patterns with ``U <= theta`` keep a bin each, in
   increasing code order; all other patterns share one last bin ("other"), which is left out
   when no pattern is left over (``theta >= P``: all ``2**P`` patterns kept). For ``P = 8``:
   theta 2 -> 58 + 1 bins, theta 4 -> 198 + 1, theta 6 -> 254 + 1, theta 8 -> 256.
3. **Histograms** are normalised to sum 1 over the pixels counted in the cell. Grey: every
   pixel. Depth: pixels whose depth is missing (0) are not counted when
   ``depth_missing="exclude"`` (the default; a cell without any depth gets an all-zero
   histogram), or counted as the 8-bit value 0 when ``depth_missing="zero"``.

**Depth to 8 bits** (:func:`depth_to_8bit`): depth ``d`` in mm is clipped to
``[depth_min, depth_max]`` and mapped linearly to 1..255
(``1 + round(254 * (d - depth_min) / (depth_max - depth_min))``); missing depth (0) becomes 0,
so a missing neighbour reads as "darker" than any valid centre, like the image border.

**Feature order**: for each channel in ``channels`` (default grey then depth), for each cell in
row-major order, the bins as above. :func:`lbp_feature_names` spells it out, e.g.
``grey_lbp007`` (pattern 7 of the grey image), ``depth_r0c1_other`` (the depth image's "other"
bin in grid cell row 0, column 1).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.features.errors import FeatureError
from placelab.scan import FrameSet

CHANNELS = ("grey", "depth")
DEPTH_MISSING = ("exclude", "zero")


@dataclass(frozen=True)
class LBPConfig:
    """LBP histogram features.

    Parameters
    ----------
    P : int, default=8
        Neighbours on the circle (1..16).
    R : float, default=1.0
        Circle radius (pixels, > 0).
    theta : int, default=2
        Uniformity threshold: patterns with at most this many 0/1 transitions keep a
        bin of their own (the seed uses 2, 4 and 8).
    depth_min, depth_max : float, default=500.0, 4500.0
        Depth range (mm) mapped to the 8-bit values 1..255.
    depth_missing : str, default='exclude'
        ``"exclude"`` (missing-depth pixels are not counted) or ``"zero"``.
    grid : tuple[int, int], default=(1, 1)
        ``(rows, cols)`` cells, one histogram each (``(1, 1)`` = whole image).
    channels : tuple[str, ...], default=CHANNELS
        Which images, in feature order: ``"grey"`` and/or ``"depth"``.
    """

    P: int = 8
    R: float = 1.0
    theta: int = 2
    depth_min: float = 500.0
    depth_max: float = 4500.0
    depth_missing: str = "exclude"
    grid: tuple[int, int] = (1, 1)
    channels: tuple[str, ...] = CHANNELS

    def __post_init__(self) -> None:
        if int(self.P) != self.P or not 1 <= self.P <= 16:
            raise FeatureError(f"LBP: P must be a whole number in 1..16, got {self.P!r}")
        if not (np.isfinite(self.R) and self.R > 0):
            raise FeatureError(f"LBP: R must be > 0 pixels, got {self.R!r}")
        if int(self.theta) != self.theta or self.theta < 0:
            raise FeatureError(f"LBP: theta must be a whole number >= 0, got {self.theta!r}")
        if not (0 <= self.depth_min < self.depth_max <= 65535):
            raise FeatureError(
                f"LBP: depth range must satisfy 0 <= depth_min < depth_max <= 65535 mm, got "
                f"{self.depth_min!r}..{self.depth_max!r}"
            )
        if self.depth_missing not in DEPTH_MISSING:
            raise FeatureError(
                f"LBP: depth_missing must be one of {DEPTH_MISSING}, got {self.depth_missing!r}"
            )
        grid = tuple(int(g) for g in self.grid)
        if len(grid) != 2 or min(grid) < 1:
            raise FeatureError(f"LBP: grid must be (rows, cols) >= 1, got {self.grid!r}")
        chans = tuple(self.channels)
        if not chans or any(c not in CHANNELS for c in chans) or len(set(chans)) != len(chans):
            raise FeatureError(
                f"LBP: channels must be distinct names from {CHANNELS}, got {self.channels!r}"
            )
        object.__setattr__(self, "P", int(self.P))
        object.__setattr__(self, "R", float(self.R))
        object.__setattr__(self, "theta", int(self.theta))
        object.__setattr__(self, "grid", grid)
        object.__setattr__(self, "channels", chans)

    @property
    def n_bins(self) -> int:
        """Bins of one histogram (one channel, one cell)."""
        _lut, n = bin_lut(self.P, self.theta)
        return n

    @property
    def n_features(self) -> int:
        return self.n_bins * self.grid[0] * self.grid[1] * len(self.channels)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["grid"] = list(self.grid)
        d["channels"] = list(self.channels)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> LBPConfig:
        known = set(cls.__dataclass_fields__)
        bad = set(d) - known
        if bad:
            raise FeatureError(f"LBP config: unknown keys {sorted(bad)}; expected {sorted(known)}")
        kw = dict(d)
        if "grid" in kw:
            kw["grid"] = tuple(kw["grid"])
        if "channels" in kw:
            kw["channels"] = tuple(kw["channels"])
        return cls(**kw)


def uniformity(P: int) -> NDArray[np.int64]:
    """``(2**P,)`` number of 0/1 transitions around each circular P-bit pattern."""
    codes = np.arange(2**P)
    bits = (codes[:, None] >> np.arange(P)) & 1
    return (bits != np.roll(bits, -1, axis=1)).sum(axis=1).astype(np.int64)


def bin_lut(P: int, theta: int) -> tuple[NDArray[np.int64], int]:
    """Code -> histogram bin ``(2**P,)`` and the number of bins (see the module docstring)."""
    keep = uniformity(P) <= theta
    lut = np.full(2**P, int(keep.sum()), dtype=np.int64)
    lut[keep] = np.arange(int(keep.sum()))
    return lut, int(keep.sum()) + (0 if keep.all() else 1)


def lbp_feature_names(config: LBPConfig | None = None) -> tuple[str, ...]:
    """Names of the columns of :func:`lbp_features`, in order (see the module docstring).

    Parameters
    ----------
    config : LBPConfig or None, default=None
        The LBP configuration (None: :class:`LBPConfig()`).
    """
    cfg = config or LBPConfig()
    kept = np.flatnonzero(uniformity(cfg.P) <= cfg.theta)
    width = len(str(2**cfg.P - 1))
    bins = [f"lbp{int(c):0{width}d}" for c in kept]
    if len(kept) < 2**cfg.P:
        bins.append("other")
    gr, gc = cfg.grid
    cells = [""] if (gr, gc) == (1, 1) else [f"r{i}c{j}_" for i in range(gr) for j in range(gc)]
    return tuple(f"{ch}_{cell}{b}" for ch in cfg.channels for cell in cells for b in bins)


def depth_to_8bit(
    depth: ArrayLike, depth_min: float = 500.0, depth_max: float = 4500.0
) -> NDArray[np.uint8]:
    """Depth in mm -> 8-bit image: missing (0) -> 0, else clipped and scaled to 1..255.

    Parameters
    ----------
    depth : array_like
        Depth image(s) in mm (0 = missing).
    depth_min, depth_max : float, default=500.0, 4500.0
        The depths (mm) mapped to 1 and 255.

    Returns
    -------
    NDArray[np.uint8]
        The 8-bit image(s), same shape.
    """
    d = np.asarray(depth, dtype=np.float64)
    out = np.empty(d.shape, dtype=np.float64)
    _depth8(d.reshape(-1), float(depth_min), float(depth_max), out.reshape(-1))
    return out.astype(np.uint8)


@nb.njit(cache=True, nogil=True)
def _depth8(d, lo, hi, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The depth -> 1..255 mapping of :func:`depth_to_8bit` on flat arrays (float64 out)."""
    k = 254.0 / (hi - lo)
    for i in range(d.shape[0]):
        v = d[i]
        if v > 0:
            out[i] = 1.0 + np.rint(k * (min(max(v, lo), hi) - lo))
        else:
            out[i] = 0.0


def _offsets(P: int, R: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Neighbour row and column offsets, exactly as scikit-image computes them."""
    k = np.arange(P, dtype=np.float64)
    rp = np.round(-R * np.sin(2 * np.pi * k / P), 5)
    cp = np.round(R * np.cos(2 * np.pi * k / P), 5)
    return rp, cp


@nb.njit(cache=True, nogil=True)
def _lbp_image(img, rp, cp, pad, codes_out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """LBP codes of one padded float64 image (``pad`` zero pixels on each side)."""
    h = img.shape[0] - 2 * pad
    w = img.shape[1] - 2 * pad
    P = rp.shape[0]
    codes_out[:, :] = 0
    dr = np.empty(h)
    dc = np.empty(w)
    for i in range(P):
        # floor(r + rp) = r + floor(rp) for whole r, but the fraction (r + rp) - floor(r + rp)
        # differs in its last bits from row to row; it is kept per row and per column, as
        # scikit-image computes it per pixel, because ties (flat regions) depend on it
        r_lo = int(np.floor(rp[i]))
        r_hi = int(np.ceil(rp[i]))
        c_lo = int(np.floor(cp[i]))
        c_hi = int(np.ceil(cp[i]))
        for r in range(h):
            x = r + rp[i]
            dr[r] = x - np.floor(x)
        for c in range(w):
            x = c + cp[i]
            dc[c] = x - np.floor(x)
        bit = np.int32(1) << i
        exact = r_lo == r_hi and c_lo == c_hi  # a pixel itself: interpolation returns it
        for r in range(h):
            centre = img[r + pad, pad : pad + w]
            top = img[r + pad + r_lo]
            bot = img[r + pad + r_hi]
            out = codes_out[r]
            if exact:
                nbr = top[pad + c_lo : pad + c_lo + w]
                for c in range(w):
                    if nbr[c] - centre[c] >= 0:
                        out[c] |= bit
                continue
            d = dr[r]
            tl = top[pad + c_lo : pad + c_lo + w]
            tr = top[pad + c_hi : pad + c_hi + w]
            bl = bot[pad + c_lo : pad + c_lo + w]
            br = bot[pad + c_hi : pad + c_hi + w]
            for c in range(w):
                e = dc[c]
                t = (1 - d) * ((1 - e) * tl[c] + e * tr[c]) + d * ((1 - e) * bl[c] + e * br[c])
                if t - centre[c] >= 0:
                    out[c] |= bit


@nb.njit(cache=True, nogil=True)
def _histograms(  # type: ignore[no-untyped-def]
    codes, lut, n_bins, row_cell, col_cell, gc, valid, use_valid, out
):  # pragma: no cover
    """Normalised per-cell histograms of a code image into ``out`` (cells x bins, flat)."""
    h, w = codes.shape
    n_cells = out.shape[0] // n_bins
    counts = np.zeros(n_cells)
    for k in range(out.shape[0]):
        out[k] = 0.0
    for r in range(h):
        base = row_cell[r] * gc
        for c in range(w):
            if use_valid and not valid[r, c]:
                continue
            cell = base + col_cell[c]
            out[cell * n_bins + lut[codes[r, c]]] += 1.0
            counts[cell] += 1.0
    for cell in range(n_cells):
        if counts[cell] > 0:
            for b in range(n_bins):
                out[cell * n_bins + b] /= counts[cell]


def lbp_codes(image: ArrayLike, P: int = 8, R: float = 1.0) -> NDArray[np.int64]:
    """LBP codes ``(H, W)`` of one 2-D image (equal to scikit-image's ``method="default"``).

    Parameters
    ----------
    image : array_like
        ``(H, W)`` grey image.
    P : int, default=8
        Neighbours on the circle.
    R : float, default=1.0
        Radius of the circle (pixels).

    Returns
    -------
    NDArray[np.int64]
        ``(H, W)`` codes.
    """
    img = np.asarray(image)
    if img.ndim != 2:
        raise FeatureError(f"lbp_codes: expected a 2-D image, got shape {img.shape}")
    LBPConfig(P=P, R=R)  # validates P and R
    rp, cp = _offsets(P, R)
    pad = int(np.ceil(R)) + 1
    padded = np.pad(img.astype(np.float64), pad)
    out = np.empty(img.shape, dtype=np.int32)
    _lbp_image(padded, rp, cp, pad, out)
    return out.astype(np.int64)


def _cells(n: int, k: int) -> NDArray[np.int64]:
    """Cell index of each of ``n`` pixels split into ``k`` near-equal parts."""
    return (np.arange(n) * k // n).astype(np.int64)


def lbp_features(
    frames: FrameSet | tuple[ArrayLike, ArrayLike],
    config: LBPConfig | None = None,
) -> NDArray[np.float64]:
    """LBP histogram features of RGB-D frames, ``(M, config.n_features)`` float64.

    Parameters
    ----------
    frames : FrameSet or tuple[ArrayLike, ArrayLike]
        A :class:`~placelab.scan.FrameSet`, or ``(grey, depth)`` arrays of shape
        ``(M, H, W)`` (grey uint8; depth in mm, 0 = missing); a single ``(H, W)`` pair is
        taken as one frame. With ``channels=("grey",)`` the depth may be ``None``, and the
        other way round.
    config : LBPConfig or None, default=None
        The LBP parameters (default :class:`LBPConfig`).

    Returns
    -------
    NDArray[np.float64]
        One row per frame; columns named by :func:`lbp_feature_names`.
    """
    cfg = config or LBPConfig()
    if isinstance(frames, FrameSet):
        grey: Any = frames.grey
        depth: Any = frames.depth
    else:
        try:
            grey, depth = frames
        except (TypeError, ValueError):
            raise FeatureError(
                f"lbp_features: expected a FrameSet or a (grey, depth) pair, got "
                f"{type(frames).__name__}"
            ) from None
    imgs: dict[str, np.ndarray] = {}
    for name, arr in (("grey", grey), ("depth", depth)):
        if name not in cfg.channels:
            continue
        if arr is None:
            raise FeatureError(f"lbp_features: the {name} images are missing")
        a = np.asarray(arr)
        if a.ndim == 2:
            a = a[None]
        if a.ndim != 3:
            raise FeatureError(f"lbp_features: {name}: expected (M, H, W), got shape {a.shape}")
        if name == "grey" and a.dtype != np.uint8:
            raise FeatureError(f"lbp_features: grey images must be uint8, got {a.dtype}")
        if name == "depth" and not (
            np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)
        ):
            raise FeatureError(f"lbp_features: depth must be numeric mm, got {a.dtype}")
        imgs[name] = a
    shapes = {a.shape for a in imgs.values()}
    if len(shapes) != 1:
        raise FeatureError(f"lbp_features: grey and depth shapes differ: {sorted(shapes)}")
    m, h, w = shapes.pop()
    gr, gc = cfg.grid
    if gr > h or gc > w:
        raise FeatureError(f"lbp_features: grid {cfg.grid} has more cells than {h}x{w} pixels")
    lut, n_bins = bin_lut(cfg.P, cfg.theta)
    rp, cp = _offsets(cfg.P, cfg.R)
    pad = int(np.ceil(cfg.R)) + 1
    row_cell, col_cell = _cells(h, gr), _cells(w, gc)
    per = n_bins * gr * gc
    out = np.empty((m, per * len(cfg.channels)))
    padded = np.zeros((h + 2 * pad, w + 2 * pad))
    codes = np.empty((h, w), dtype=np.int32)
    no_mask = np.zeros((1, 1), dtype=np.bool_)
    flat8 = np.empty(h * w)
    for k, name in enumerate(cfg.channels):
        a = imgs[name]
        for i in range(m):
            if name == "depth":
                di = np.ascontiguousarray(a[i], dtype=np.float64)
                _depth8(di.reshape(-1), cfg.depth_min, cfg.depth_max, flat8)
                padded[pad : pad + h, pad : pad + w] = flat8.reshape(h, w)
                exclude = cfg.depth_missing == "exclude"
                valid = a[i] > 0 if exclude else no_mask
            else:
                exclude, valid = False, no_mask
                padded[pad : pad + h, pad : pad + w] = a[i]
            _lbp_image(padded, rp, cp, pad, codes)
            _histograms(
                codes,
                lut,
                n_bins,
                row_cell,
                col_cell,
                gc,
                valid,
                exclude,
                out[i, k * per : (k + 1) * per],
            )
    return out
