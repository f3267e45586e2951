"""A Kinect-like RGB-D camera on the robot: grey and depth images of a :class:`Scene3D`.

**Projection.** A pinhole camera ``width x height`` pixels with horizontal field of view
``hfov_deg`` (square pixels), at ``camera_height`` m above the floor, looking along the robot's
heading, pitched by ``pitch_deg`` (negative = down). Walls and furniture sides are vertical, so
each image column is one 2-D ray in the floor plan: the column's ray is intersected once with
every box (slab test in the box frame) and cylinder, the hits are sorted by distance, and the
column's pixels are filled from them: a pixel sees the side of the first object whose height
band contains the pixel ray's height at the object, or its top (bottom) where the ray crosses
the top (bottom) plane inside the object's footprint; floor and ceiling are planes solved
analytically. Pitch is applied as a vertical shift of the principal point (the "y-shearing"
of column renderers), exact for the image geometry at pitch 0 and a close approximation for
the small pitches of a robot camera; depth is the exact z-depth of the hit point along the
pitched optical axis.

**Grey image.** ``albedo x texture x place light x (0.45 + 0.55 cos(incidence)) / (1 +
(d / 12 m)^2)`` per pixel, with procedural per-material textures (wood grain, tiles, books,
cabinet fronts, carpet, screens, ceiling tiles with light panels ...; ``scenes3d.MATERIALS``),
plus Gaussian sensor noise of ``grey_noise`` levels, in 8 bits.

**Depth** (millimetres, 0 = no reading), after Khoshelham & Elberink (2012): the IR camera
measures disparity ``D = f_ir b / Z`` (``f_ir`` = ``focal_ir`` px, baseline ``b`` m) with
Gaussian noise of ``disparity_noise`` px, quantised to ``subpixel`` px (1/8 on the Kinect); so
the depth step and the noise grow with ``Z^2`` (step 2.9 mm at 1 m, 5.8 cm at 4.5 m). No reading:
closer than ``min_range`` or farther than ``max_range`` m, on glass, with a per-material IR
dropout probability (dark and shiny surfaces), at grazing incidence (``cos < grazing_cos``),
in the projector's shadow beside near edges (a pixel whose projector column is hidden by a
nearer pixel to its left, with the projector ``b`` to the right), and at depth discontinuities
with probability ``edge_dropout``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from placelab.scan import FrameSet
from placelab.sim.errors import SimError
from placelab.sim.scenes3d import MATERIAL_NAMES, MATERIALS, RGBD_CLASSES, Scene3D, generate_scene
from placelab.sim.trajectory import DriveConfig, drive

_MAX_HITS = 96


@dataclass(frozen=True)
class KinectConfig:
    """The RGB-D camera (defaults: a Kinect v1 at QVGA on a robot).

    Parameters
    ----------
    width, height : int, default=320, 240
        Image size (pixels).
    hfov_deg : float, default=57.0
        Horizontal field of view (deg).
    camera_height : float, default=1.0
        Lens height above the floor (m).
    pitch_deg : float, default=-8.0
        Tilt of the optical axis (deg, negative = down).
    min_range, max_range : float, default=0.5, 4.5
        Depth readings outside this z-depth range are missing (m).
    baseline : float, default=0.075
        IR projector to IR camera distance (m).
    focal_ir : float, default=580.0
        IR camera focal length (px) that sets the disparity quantisation.
    subpixel : float, default=0.125
        Disparity quantisation step (px).
    disparity_noise : float, default=0.07
        Standard deviation of the disparity (px).
    grazing_cos : float, default=0.1
        No depth where the cosine of the incidence angle is below this.
    edge_dropout : float, default=0.5
        Probability of a missing reading at a depth discontinuity.
    grey_noise : float, default=2.0
        Standard deviation of the grey image noise (levels of 255).
    render_distance : float, default=30.0
        Objects farther than this are not drawn (m).
    """

    width: int = 320
    height: int = 240
    hfov_deg: float = 57.0
    camera_height: float = 1.0
    pitch_deg: float = -8.0
    min_range: float = 0.5
    max_range: float = 4.5
    baseline: float = 0.075
    focal_ir: float = 580.0
    subpixel: float = 0.125
    disparity_noise: float = 0.07
    grazing_cos: float = 0.1
    edge_dropout: float = 0.5
    grey_noise: float = 2.0
    render_distance: float = 30.0

    def __post_init__(self) -> None:
        if int(self.width) != self.width or int(self.height) != self.height:
            raise SimError(
                f"camera: width/height must be whole pixels, got {self.width}x{self.height}"
            )
        if not (8 <= self.width <= 4096 and 8 <= self.height <= 4096):
            raise SimError(f"camera: image size {self.width}x{self.height}; expected 8..4096 px")
        if not 10.0 <= self.hfov_deg <= 120.0:
            raise SimError(f"camera: hfov_deg must be in [10, 120], got {self.hfov_deg!r}")
        if not 0.1 <= self.camera_height <= 2.4:
            raise SimError(
                f"camera: camera_height must be in [0.1, 2.4] m, got {self.camera_height!r}"
            )
        if not -30.0 <= self.pitch_deg <= 30.0:
            raise SimError(f"camera: pitch_deg must be in [-30, 30], got {self.pitch_deg!r}")
        if not 0.0 < self.min_range < self.max_range:
            raise SimError(
                f"camera: need 0 < min_range < max_range, got {self.min_range!r}, "
                f"{self.max_range!r}"
            )
        for name in ("baseline", "focal_ir", "subpixel", "render_distance"):
            if not getattr(self, name) > 0:
                raise SimError(f"camera: {name} must be > 0, got {getattr(self, name)!r}")
        for name in ("disparity_noise", "grey_noise"):
            if not getattr(self, name) >= 0:
                raise SimError(f"camera: {name} must be >= 0, got {getattr(self, name)!r}")
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))

    @property
    def focal(self) -> float:
        """Focal length of the output image (px)."""
        return 0.5 * self.width / math.tan(math.radians(self.hfov_deg) / 2)

    def with_size(self, width: int, height: int) -> KinectConfig:
        return replace(self, width=width, height=height)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# ----------------------------------------------------------------------------- kernels
@nb.njit(cache=True, inline="always")
def _hash(i, j, k):  # pragma: no cover - numba
    n = np.int64(i) * 374761393 + np.int64(j) * 668265263 + np.int64(k) * 982451653
    n = (n ^ (n >> 13)) * 1274126177
    n = n ^ (n >> 16)
    return (n & 0xFFFFFF) / 16777216.0


@nb.njit(cache=True)
def _texture(kind, c, u, v, obj):  # pragma: no cover - numba
    """Texture factor (about 1) of material texture ``kind`` with contrast ``c`` at (u, v) m."""
    fl = math.floor
    if kind == 0:  # plaster, paint
        return 1.0 + c * (_hash(fl(u * 40), fl(v * 40), obj) - 0.5)
    if kind == 1:  # wood: grain along u, planks 0.14 m wide across v
        plank = fl(v / 0.14)
        g = math.sin(u * 55.0 + 6.0 * _hash(plank, 1, obj) + 2.0 * math.sin(v * 9.0))
        seam = 0.6 if (v / 0.14 - plank) < 0.04 else 1.0
        return seam * (1.0 + c * (0.4 * g + 0.6 * (_hash(plank, 2, obj) - 0.5)))
    if kind == 2:  # tiles: grout lines every 0.3 m
        a, b = u / 0.3, v / 0.3
        if (a - fl(a)) < 0.05 or (b - fl(b)) < 0.05:
            return 1.0 - c
        return 1.0 + 0.3 * c * (_hash(fl(a), fl(b), obj) - 0.5)
    if kind == 3:  # books on shelf boards every 0.38 m
        row = fl(v / 0.38)
        fv = v / 0.38 - row
        if fv < 0.07:
            return 1.5
        book = fl(u / 0.035 + 7.0 * _hash(row, 3, obj))
        if fv > 0.55 + 0.4 * _hash(book, row, obj + 1):
            return 0.25  # the gap above the book
        return 0.35 + 1.4 * _hash(book, row, obj)
    if kind == 4:  # cabinet fronts: 0.5 m doors with seams and handles
        fu = u / 0.5 - fl(u / 0.5)
        fv = v / 0.7 - fl(v / 0.7)
        if fu < 0.03 or fv < 0.03:
            return 1.0 - c
        if abs(fu - 0.85) < 0.03 and abs(fv - 0.75) < 0.08:
            return 0.3
        return 1.0 + 0.1 * c * (_hash(fl(u * 30), fl(v * 30), obj) - 0.5)
    if kind == 5:  # brushed metal: a soft vertical sheen and fine streaks
        return 1.0 + c * (
            0.6 * math.sin(v * 5.0 + u * 2.0) + 0.4 * (_hash(fl(u * 80), 0, obj) - 0.5)
        )
    if kind == 6:  # screen: dark, a few bright blocks of content
        return 1.0 + 4.0 * c * (_hash(fl(u * 12), fl(v * 16), obj) > 0.7)
    if kind == 7:  # carpet, cork, speckled floor
        return 1.0 + c * (_hash(fl(u * 120), fl(v * 120), obj) - 0.5) * 2.0
    if kind == 8:  # glass: the bright outside, mullions every 0.8 m
        if (u / 0.8 - fl(u / 0.8)) < 0.05:
            return 0.4
        return 1.0 + c * (_hash(fl(u * 4), fl(v * 4), obj) - 0.5)
    if kind == 9:  # ceiling tiles, every third a light panel
        a, b = u / 0.6, v / 0.6
        if (a - fl(a)) < 0.03 or (b - fl(b)) < 0.03:
            return 0.7
        if int(fl(a)) % 3 == 0 and int(fl(b)) % 2 == 0:
            return 1.6
        return 1.0 + c * (_hash(fl(u * 50), fl(v * 50), obj) - 0.5)
    if kind == 10:  # door: wood grain, a handle
        fu = u - fl(u / 0.9) * 0.9
        if abs(fu - 0.78) < 0.04 and abs(v - 1.0) < 0.03:
            return 0.2
        return 1.0 + c * math.sin(v * 40.0 + 3.0 * _hash(fl(u * 5), 0, obj))
    if kind == 11:  # fabric: weave and seams
        return 1.0 + c * (
            0.5 * math.sin(u * 90.0) * math.sin(v * 90.0) + _hash(fl(u * 50), fl(v * 50), obj) - 0.5
        )
    if kind == 12:  # checker floor
        return 1.0 + (0.5 * c if (fl(u / 0.3) + fl(v / 0.3)) % 2 == 0 else -0.5 * c)
    if kind == 13:  # leaves
        return 1.0 + 2.0 * c * (_hash(fl(u * 15), fl(v * 15), obj) - 0.5)
    if kind == 14:  # whiteboard with some writing
        return 0.35 if _hash(fl(u * 18), fl(v * 30), obj) > 0.94 else 1.0
    # kind 15: instrument panel: knobs, displays and LEDs on a 6 cm grid
    h = _hash(fl(u / 0.06), fl(v / 0.06), obj)
    if h > 0.85:
        return 2.5
    if h < 0.2:
        return 0.4
    return 1.0 + c * (h - 0.5)


@nb.njit(cache=True, nogil=True)
def _render(  # pragma: no cover - numba
    x,
    y,
    yaw,
    cam_h,
    tan_p,
    sin_p,
    cos_p,
    f,
    cx,
    cy,
    boxes,
    cyls,
    floor,
    light,
    ox0,
    oy0,
    res,
    ceil,
    ceil_mat,
    alb,
    tex,
    con,
    maxd,
    grey,
    zd,
    mat,
    cosi,
):
    """Noise-free grey (0..1+), z-depth (m, 0 = nothing), material and incidence per pixel."""
    H, W = grey.shape
    nb_ = boxes.shape[0]
    nc = cyls.shape[0]
    # objects near enough to matter
    cand_b = np.empty(nb_, np.int64)
    n_cb = 0
    for k in range(nb_):
        rr = boxes[k, 2] + boxes[k, 3]
        if math.hypot(boxes[k, 0] - x, boxes[k, 1] - y) - rr < maxd:
            cand_b[n_cb] = k
            n_cb += 1
    cand_c = np.empty(nc, np.int64)
    n_cc = 0
    for k in range(nc):
        if math.hypot(cyls[k, 0] - x, cyls[k, 1] - y) - cyls[k, 2] < maxd:
            cand_c[n_cc] = k
            n_cc += 1
    cab = np.empty(nb_)
    sab = np.empty(nb_)
    for k in range(nb_):
        cab[k] = math.cos(boxes[k, 4])
        sab[k] = math.sin(boxes[k, 4])
    s_in = np.empty(_MAX_HITS)
    s_out = np.empty(_MAX_HITS)
    obj = np.empty(_MAX_HITS, np.int64)
    hcos = np.empty(_MAX_HITS)
    hu = np.empty(_MAX_HITS)
    fh, fw = floor.shape
    for j in range(W):
        lat = (cx - j) / f
        phi = math.atan(lat)
        cphi = math.cos(phi)
        dx = math.cos(yaw + phi)
        dy = math.sin(yaw + phi)
        n = 0
        for q in range(n_cb):
            k = cand_b[q]
            ca, sa = cab[k], sab[k]
            px, py = x - boxes[k, 0], y - boxes[k, 1]
            lx = ca * px + sa * py
            ly = -sa * px + ca * py
            ux = ca * dx + sa * dy
            uy = -sa * dx + ca * dy
            hl, hw = boxes[k, 2], boxes[k, 3]
            t0, t1 = -1e30, 1e30
            axis = -1
            if abs(ux) < 1e-12:
                if abs(lx) > hl:
                    continue
            else:
                a = (-hl - lx) / ux
                b = (hl - lx) / ux
                if a > b:
                    a, b = b, a
                if a > t0:
                    t0, axis = a, 0
                t1 = min(t1, b)
            if abs(uy) < 1e-12:
                if abs(ly) > hw:
                    continue
            else:
                a = (-hw - ly) / uy
                b = (hw - ly) / uy
                if a > b:
                    a, b = b, a
                if a > t0:
                    t0, axis = a, 1
                t1 = min(t1, b)
            if t0 >= t1 or t1 <= 1e-6 or t0 >= maxd or n >= _MAX_HITS:
                continue
            if t0 < 0.0:
                t0, axis = 0.0, -1
            s_in[n] = t0
            s_out[n] = t1
            obj[n] = k
            if axis == 0:
                hcos[n] = abs(ux)
                hu[n] = ly + t0 * uy + hw
            elif axis == 1:
                hcos[n] = abs(uy)
                hu[n] = lx + t0 * ux + hl
            else:
                hcos[n] = -1.0  # inside the footprint: no side face
                hu[n] = 0.0
            n += 1
        for q in range(n_cc):
            k = cand_c[q]
            px, py = x - cyls[k, 0], y - cyls[k, 1]
            r = cyls[k, 2]
            b = px * dx + py * dy
            c = px * px + py * py - r * r
            disc = b * b - c
            if disc <= 0.0 or n >= _MAX_HITS:
                continue
            sq = math.sqrt(disc)
            t0, t1 = -b - sq, -b + sq
            if t1 <= 1e-6 or t0 >= maxd:
                continue
            s_out[n] = t1
            obj[n] = -1 - k
            if t0 < 0.0:
                s_in[n] = 0.0
                hcos[n] = -1.0
                hu[n] = 0.0
            else:
                s_in[n] = t0
                nx = (px + t0 * dx) / r
                ny = (py + t0 * dy) / r
                hcos[n] = abs(nx * dx + ny * dy)
                hu[n] = (math.atan2(ny, nx) + math.pi) * r
            n += 1
        # sort the hits by distance (insertion sort: few hits per column)
        for a in range(1, n):
            v0, v1, v2, v3, v4 = s_in[a], s_out[a], obj[a], hcos[a], hu[a]
            b = a - 1
            while b >= 0 and s_in[b] > v0:
                s_in[b + 1], s_out[b + 1], obj[b + 1] = s_in[b], s_out[b], obj[b]
                hcos[b + 1], hu[b + 1] = hcos[b], hu[b]
                b -= 1
            s_in[b + 1], s_out[b + 1], obj[b + 1], hcos[b + 1], hu[b + 1] = v0, v1, v2, v3, v4
        for i in range(H):
            g = ((cy - i) / f + tan_p) * cphi  # height change per metre of horizontal travel
            if g < -1e-9:
                s_pl = -cam_h / g
            elif g > 1e-9:
                s_pl = (ceil - cam_h) / g
            else:
                s_pl = 1e30
            norm = math.sqrt(1.0 + g * g)
            s = -1.0
            face = 0  # 1 side, 2 top, 3 bottom, 4 floor, 5 ceiling
            hit = -1
            for q in range(n):
                if s_in[q] >= s_pl:
                    break
                k = obj[q]
                if k >= 0:
                    z0, z1 = boxes[k, 5], boxes[k, 6]
                else:
                    z0, z1 = cyls[-1 - k, 3], cyls[-1 - k, 4]
                h = cam_h + g * s_in[q]
                if z0 <= h <= z1:
                    if hcos[q] < 0.0:
                        continue  # the camera inside an object's band: not drawn
                    s, face, hit = s_in[q], 1, q
                    break
                if h > z1 and g < 0.0:
                    st = (z1 - cam_h) / g
                    if st <= s_out[q]:
                        s, face, hit = st, 2, q
                        break
                elif h < z0 and g > 0.0:
                    sb = (z0 - cam_h) / g
                    if sb <= s_out[q]:
                        s, face, hit = sb, 3, q
                        break
            if hit < 0:
                if s_pl < maxd:
                    s = s_pl
                    face = 4 if g < 0.0 else 5
                else:
                    grey[i, j] = 0.05
                    zd[i, j] = 0.0
                    mat[i, j] = -1
                    cosi[i, j] = 0.0
                    continue
            hx = x + dx * s
            hy = y + dy * s
            hz = cam_h + g * s
            seed = 0
            if face == 1:
                k = obj[hit]
                m = int(boxes[k, 7]) if k >= 0 else int(cyls[-1 - k, 5])
                u, v = hu[hit], hz
                ci = hcos[hit] / norm
                seed = k
            elif face <= 3:
                k = obj[hit]
                m = int(boxes[k, 8]) if k >= 0 else int(cyls[-1 - k, 5])
                u, v = hx, hy
                ci = abs(g) / norm
                seed = k
            else:
                u, v = hx, hy
                ci = abs(g) / norm
                if face == 5:
                    m = ceil_mat
                else:
                    r_ = int((hy - oy0) / res)
                    c_ = int((hx - ox0) / res)
                    r_ = min(max(r_, 0), fh - 1)
                    c_ = min(max(c_, 0), fw - 1)
                    m = floor[r_, c_]
                    if m < 0:
                        m = 0
            r_ = min(max(int((hy - oy0) / res), 0), fh - 1)
            c_ = min(max(int((hx - ox0) / res), 0), fw - 1)
            lf = light[r_, c_]
            t = _texture(tex[m], con[m], u, v, seed)
            grey[i, j] = alb[m] * t * lf * (0.45 + 0.55 * ci) / (1.0 + (s / 12.0) ** 2)
            zd[i, j] = s * cphi * cos_p + (hz - cam_h) * sin_p
            mat[i, j] = m
            cosi[i, j] = ci


@nb.njit(cache=True, inline="always")
def _lcg(state):  # pragma: no cover - numba
    """Advance a 64-bit LCG (Knuth's MMIX constants) and return its new state."""
    s = state[0] * 6364136223846793005 + 1442695040888963407
    state[0] = s
    return s


@nb.njit(cache=True, nogil=True)
def _sensor(  # pragma: no cover - numba
    grey,
    zd,
    mat,
    cosi,
    drop,
    f_out,
    f_ir,
    base,
    sub,
    sd_disp,
    zmin,
    zmax,
    graze,
    edge_p,
    grey_sd,
    gauss,
    state,
    grey_out,
    depth_out,
):
    """Grey noise and 8 bits; the Kinect depth model (module docstring) to uint16 mm.

    Random numbers: a 64-bit LCG per frame stream; normal deviates are drawn from the
    table ``gauss`` (2**16 standard normal samples) by the LCG's high bits, uniform ones are
    its top 31 bits - a per-pixel Mersenne-Twister draw would cost more than the rendering.
    """
    H, W = grey.shape
    fb = f_ir * base
    mask = gauss.shape[0] - 1
    for i in range(H):
        run_max = -1e30
        for j in range(W):
            r = _lcg(state)
            gv = grey[i, j] * 255.0 + grey_sd * gauss[(r >> 40) & mask]
            grey_out[i, j] = np.uint8(min(max(gv + 0.5, 0.0), 255.0))
            z = zd[i, j]
            depth_out[i, j] = 0
            if z <= 0.0:
                continue
            # projector shadow: the projector sits ``base`` to the right; a pixel whose
            # projector column lies left of one already seen is hidden from the projector
            q = j + f_out * base / z
            shadow = q < run_max - 0.5
            if q > run_max:
                run_max = q
            if shadow:
                continue
            m = mat[i, j]
            u1 = ((_lcg(state) >> 40) & 0xFFFFFF) / 16777216.0
            if m < 0 or u1 < drop[m] or cosi[i, j] < graze:
                continue
            if edge_p > 0.0:
                jump = False
                for di, dj in ((0, -1), (0, 1), (-1, 0), (1, 0)):
                    a, b = i + di, j + dj
                    if 0 <= a < H and 0 <= b < W:
                        zn = zd[a, b]
                        if zn <= 0.0 or abs(zn - z) > 0.04 * z:
                            jump = True
                if jump:
                    u2 = ((_lcg(state) >> 40) & 0xFFFFFF) / 16777216.0
                    if u2 < edge_p:
                        continue
            r2 = _lcg(state)
            d = fb / z + sd_disp * gauss[(r2 >> 40) & mask]
            d = math.floor(d / sub + 0.5) * sub
            if d <= 0.0:
                continue
            zm = fb / d
            if zm < zmin or zm > zmax:
                continue
            depth_out[i, j] = np.uint16(min(zm * 1000.0 + 0.5, 65535.0))


def _material_tables() -> tuple[
    NDArray[np.float64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]
]:
    vals = [MATERIALS[n] for n in MATERIAL_NAMES]
    return (
        np.array([v[0] for v in vals]),
        np.array([v[1] for v in vals], dtype=np.int64),
        np.array([v[2] for v in vals]),
        np.array([v[3] for v in vals]),
    )


def render_frames(
    scene: Scene3D,
    poses: ArrayLike,
    camera: KinectConfig | None = None,
    *,
    seed: int | None = 0,
    noise: bool = True,
) -> tuple[NDArray[np.uint8], NDArray[np.uint16]]:
    """Grey ``(M, H, W)`` uint8 and depth ``(M, H, W)`` uint16 (mm, 0 = none) at robot poses.

    Parameters
    ----------
    scene : Scene3D
        The building.
    poses : ArrayLike
        ``(M, 3)`` robot poses ``(x, y, theta)`` (m, m, rad); the camera looks along
        ``theta``.
    camera : KinectConfig or None, default=None
        The camera (default :class:`KinectConfig`).
    seed : int or None, default=0
        Seed of the sensor noise (frames rendered in order from one stream).
    noise : bool, default=True
        False: exact depth (no noise, quantisation or dropouts; only the range limits)
        and grey without noise.
    """
    cam = camera or KinectConfig()
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise SimError(f"render_frames: poses must be (M, 3) (x, y, theta), got shape {p.shape}")
    if not np.isfinite(p).all():
        raise SimError("render_frames: poses must be finite")
    W, H = cam.width, cam.height
    alb, tex, con, drop = _material_tables()
    pitch = math.radians(cam.pitch_deg)
    f = cam.focal
    grey = np.empty((len(p), H, W), dtype=np.uint8)
    depth = np.empty((len(p), H, W), dtype=np.uint16)
    g = np.empty((H, W))
    zd = np.empty((H, W))
    mat = np.empty((H, W), dtype=np.int64)
    ci = np.empty((H, W))
    rng = np.random.default_rng(seed)
    gauss = rng.standard_normal(2**16)
    state = rng.integers(1, 2**62, size=1, dtype=np.int64)
    ceil_mat = MATERIAL_NAMES.index("ceiling")
    for k, (x, y, th) in enumerate(p):
        _render(
            x,
            y,
            th,
            cam.camera_height,
            math.tan(pitch),
            math.sin(pitch),
            math.cos(pitch),
            f,
            (W - 1) / 2.0,
            (H - 1) / 2.0,
            scene.boxes,
            scene.cylinders,
            scene.floor,
            scene.light,
            scene.origin[0],
            scene.origin[1],
            scene.resolution,
            scene.ceiling,
            ceil_mat,
            alb,
            tex,
            con,
            cam.render_distance,
            g,
            zd,
            mat,
            ci,
        )
        if noise:
            _sensor(
                g,
                zd,
                mat,
                ci,
                drop,
                f,
                cam.focal_ir,
                cam.baseline,
                cam.subpixel,
                cam.disparity_noise,
                cam.min_range,
                cam.max_range,
                cam.grazing_cos,
                cam.edge_dropout,
                cam.grey_noise,
                gauss,
                state,
                grey[k],
                depth[k],
            )
        else:
            grey[k] = np.clip(np.rint(g * 255.0), 0, 255).astype(np.uint8)
            ok = (zd >= cam.min_range) & (zd <= cam.max_range) & (mat >= 0)
            depth[k] = np.where(ok, np.rint(zd * 1000.0), 0).astype(np.uint16)
    return grey, depth


def simulate_rgbd(
    n_buildings: int = 3,
    *,
    seed: int = 0,
    n_runs: int = 2,
    frames_per_run: int | None = 300,
    size: tuple[int, int] = (320, 240),
    camera: KinectConfig | None = None,
    scale: float = 1.0,
    frame_period: float = 0.5,
) -> dict[str, FrameSet]:
    """RGB-D frames of ``n_runs`` robot runs through each of ``n_buildings`` buildings.

    Parameters
    ----------
    n_buildings : int, default=3
        Procedural buildings (:func:`~placelab.sim.scenes3d.generate_scene`,
        seeds ``seed * 1000 + b``), named ``"rgbd-<seed>-<b>"``.
    seed : int, default=0
        Seed of the buildings, routes and sensor noise.
    n_runs : int, default=2
        Runs per building (run ids ``"<building>/run-<k>"``; 0 = training, 1 = test).
    frames_per_run : int or None, default=300
        Frames kept per run, evenly spaced in time (None: every frame).
    size : tuple[int, int], default=(320, 240)
        ``(width, height)`` pixels (overrides the camera's).
    camera : KinectConfig or None, default=None
        The camera (default :class:`KinectConfig`).
    scale : float, default=1.0
        Route length factor (number of place visits, as in the laser simulator).
    frame_period : float, default=0.5
        Time between frames along the route (s).

    Returns
    -------
    dict[str, FrameSet]
        building name -> frames with labels (class names :data:`RGBD_CLASSES`), poses,
        timestamps and ``meta`` (building, seed, camera, walls, rooms).
    """
    if int(n_buildings) != n_buildings or n_buildings < 1:
        raise SimError(f"n_buildings must be a positive integer, got {n_buildings!r}")
    if int(n_runs) != n_runs or n_runs < 1:
        raise SimError(f"n_runs must be a positive integer, got {n_runs!r}")
    if frames_per_run is not None and (int(frames_per_run) != frames_per_run or frames_per_run < 1):
        raise SimError(f"frames_per_run must be a positive integer or None, got {frames_per_run!r}")
    if not (math.isfinite(frame_period) and frame_period > 0):
        raise SimError(f"frame_period must be > 0 s, got {frame_period!r}")
    cam = (camera or KinectConfig()).with_size(int(size[0]), int(size[1]))
    out: dict[str, FrameSet] = {}
    for b in range(int(n_buildings)):
        bseed = int(seed) * 1000 + b
        name = f"rgbd-{seed}-{b}"
        scene = generate_scene(bseed, name=name)
        parts = []
        t0 = 0.0
        for k in range(int(n_runs)):
            poses, times = drive(
                scene.world,
                seed=[bseed, k, 1],
                scale=scale,
                config=DriveConfig(scan_period=frame_period),
            )
            n_route = len(poses)
            if frames_per_run is not None and n_route > frames_per_run:
                keep = np.unique(
                    np.linspace(0, n_route - 1, int(frames_per_run)).round().astype(int)
                )
                poses, times = poses[keep], times[keep]
            grey, depth = render_frames(scene, poses, cam, seed=bseed * 100 + k)
            labels = scene.world.label_codes(poses[:, :2])
            parts.append(
                FrameSet(
                    grey,
                    depth,
                    timestamps=times + t0,
                    poses=poses,
                    labels=labels,
                    class_names=RGBD_CLASSES,
                    runs=np.full(len(poses), f"{name}/run-{k}"),
                    meta={"route_frames": n_route},
                )
            )
            t0 += float(times[-1]) + 60.0
        fs = FrameSet.concat(parts)
        fs.meta = {
            **scene.meta,
            "building": name,
            "seed": bseed,
            "generator": "placelab.sim.kinect",
            "camera": cam.to_dict(),
            "n_runs": int(n_runs),
            "frame_period": float(frame_period),
            "scale": float(scale),
            "route_frames": [p.meta["route_frames"] for p in parts],
        }
        out[name] = fs
    return out
