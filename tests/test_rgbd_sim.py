"""The Kinect-like renderer: exact geometry without noise, the depth noise model, datasets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from placelab.scan import FrameSet
from placelab.sim import (
    RGBD_CLASSES,
    KinectConfig,
    SimError,
    generate_scene,
    render_frames,
    simulate_rgbd,
)


@pytest.fixture(scope="module")
def scene():
    return generate_scene(0)


def _expected_wall_depth(cam: KinectConfig, dist: float, j: int, rows: np.ndarray) -> np.ndarray:
    """z-depth (m) of a wall ``dist`` m straight ahead, seen by column ``j`` at ``rows``."""
    f = cam.focal
    cx, cy = (cam.width - 1) / 2, (cam.height - 1) / 2
    p = math.radians(cam.pitch_deg)
    cphi = math.cos(math.atan((cx - j) / f))
    s = dist / cphi
    g = ((cy - rows) / f + math.tan(p)) * cphi
    return s * cphi * math.cos(p) + g * s * math.sin(p)


def test_scene_has_the_five_places(scene) -> None:
    assert scene.world.class_names == RGBD_CLASSES
    labels = {r.label for r in scene.world.regions}
    assert labels == set(RGBD_CLASSES)
    assert all(v >= 1 for v in scene.meta["rooms"].values())
    assert scene.boxes.shape[1] == 9 and scene.cylinders.shape[1] == 6
    assert (scene.boxes[:, 6] > scene.boxes[:, 5]).all()


def test_exact_depth_of_a_wall_and_the_floor(scene) -> None:
    cam = KinectConfig(width=160, height=120)
    dist = 3.0  # the corridor's end wall (x = 0) straight ahead
    grey, depth = render_frames(scene, [[dist, 0.0, math.pi]], cam, noise=False)
    j = 80
    col = depth[0, :, j].astype(float) / 1000.0
    rows = np.arange(cam.height)
    want = _expected_wall_depth(cam, dist, j, rows)
    p = math.radians(cam.pitch_deg)
    cy, f = (cam.height - 1) / 2, cam.focal
    g = ((cy - rows) / f + math.tan(p)) * math.cos(math.atan((79.5 - j) / f))
    h_at_wall = cam.camera_height + g * dist / math.cos(math.atan((79.5 - j) / f))
    on_wall = (h_at_wall > 0.01) & (h_at_wall < scene.ceiling - 0.01)
    assert on_wall.sum() > 50
    np.testing.assert_allclose(col[on_wall], want[on_wall], atol=0.0011)
    floor = h_at_wall < -0.05  # these rows meet the floor before the wall
    s_floor = -cam.camera_height / g[floor]
    cphi = math.cos(math.atan((79.5 - j) / f))
    z_floor = s_floor * cphi * math.cos(p) - cam.camera_height * math.sin(p)
    ok = (z_floor >= cam.min_range) & (z_floor <= cam.max_range)
    np.testing.assert_allclose(col[floor][ok], z_floor[ok], atol=0.0011)
    assert grey.dtype == np.uint8 and grey[0].std() > 3  # textured, not flat


def test_kinect_noise_quantisation_and_ranges(scene) -> None:
    cam = KinectConfig(width=160, height=120, edge_dropout=0.0)
    noisy = []
    for dist in (1.0, 4.0):
        _, exact = render_frames(scene, [[dist, 0.0, math.pi]], cam, noise=False)
        _, d = render_frames(scene, [[dist, 0.0, math.pi]] * 4, cam, seed=1)
        rows = slice(40, 80)  # the wall at about dist
        e = exact[0, rows, 60:100].astype(float)
        m = d[:, rows, 60:100].astype(float)
        ok = (m > 0) & (e > 0)
        assert ok.mean() > 0.9
        err = (m - e)[ok]
        noisy.append(err.std())
        levels = np.unique(m[ok])
        steps = np.diff(levels)
        # disparity quantised to 1/8 px: depth steps of Z^2 / (8 f b)
        step_want = (dist * 1000) ** 2 / (8 * cam.focal_ir * cam.baseline) / 1000
        assert np.median(steps) == pytest.approx(step_want, rel=0.35)
    assert noisy[1] > 8 * noisy[0]  # noise grows with distance squared
    _, near = render_frames(scene, [[0.3, 0.0, math.pi]], cam)
    assert (near[0, 40:80, 60:100] == 0).all()  # closer than min_range: no reading
    _, far = render_frames(scene, [[6.0, 0.0, math.pi]], cam)
    assert (far[0, 10:55, 60:100] == 0).all()  # beyond max_range


def test_simulate_rgbd_is_labelled_and_deterministic() -> None:
    a = simulate_rgbd(1, seed=3, frames_per_run=12, size=(64, 48))
    b = simulate_rgbd(1, seed=3, frames_per_run=12, size=(64, 48))
    ((name, fs),) = a.items()
    assert isinstance(fs, FrameSet) and len(fs) == 24
    assert fs.image_shape == (48, 64) and fs.class_names == RGBD_CLASSES
    assert fs.run_names == (f"{name}/run-0", f"{name}/run-1")
    assert fs.is_labeled and fs.poses is not None
    np.testing.assert_array_equal(fs.grey, b[name].grey)
    np.testing.assert_array_equal(fs.depth, b[name].depth)
    assert fs.meta["camera"]["width"] == 64 and fs.meta["walls"]
    assert (fs.depth > 0).mean() > 0.3
    with pytest.raises(SimError, match="n_buildings"):
        simulate_rgbd(0)
    with pytest.raises(SimError, match="pitch"):
        KinectConfig(pitch_deg=80)
