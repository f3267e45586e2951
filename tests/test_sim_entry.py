"""The one entry of the simulator (``simulate_scans``) and the option builders."""

from __future__ import annotations

import math

import numpy as np
import pytest

from placelab.sim import (
    REALISM_BASES,
    LaserConfig,
    Realism,
    SimError,
    laser_from,
    laser_preset,
    realism_from,
    simulate_building,
    simulate_scans,
)


def test_realism_from_bases_and_parts() -> None:
    assert realism_from() == Realism()
    assert realism_from("none") == Realism.none()
    assert realism_from("all", ["people"]) == Realism.all().without("people")
    assert set(REALISM_BASES) == {"default", "none", "all"}
    with pytest.raises(SimError, match="expected one of default, none, all"):
        realism_from("some")
    with pytest.raises(SimError, match="every part off already"):
        realism_from("none", ["people"])
    with pytest.raises(SimError, match="furniture"):
        realism_from("default", ["furniture"])


def test_laser_from_changes_only_what_is_given() -> None:
    assert laser_from("intel") == laser_preset("intel")
    las = laser_from("intel", fov=180, n_beams=90, max_range=20.0, n_people=2)
    ref = laser_preset("intel")
    assert las.n_beams == 90 and las.max_range == 20.0 and las.n_people == 2
    assert las.layout.matches(LaserConfig.from_fov(180, 90).layout)
    assert las.noise_std == ref.noise_std
    step = laser_from(angle_min=-45, increment=0.25, n_beams=361)
    assert math.isclose(step.angle_min, math.radians(-45))
    assert math.isclose(step.angle_increment, math.radians(0.25))
    with pytest.raises(SimError, match="fov cannot be combined"):
        laser_from(fov=180, angle_min=-90)


def test_simulate_is_the_building_suite_or_map_call() -> None:
    kw = dict(seed=3, n_runs=1, laser="intel", scale=0.02, realism=Realism.none())
    got = simulate_scans(building="fr52", **kw)
    ref = simulate_building("fr52", **kw)
    ((name, s),) = got.items()
    assert name == ref.meta["building"]
    np.testing.assert_array_equal(s.ranges, ref.ranges)
    with pytest.raises(SimError, match="give one of"):
        simulate_scans(suite="fr-synthetic", building="fr52")
    with pytest.raises(SimError, match="size=2 goes with building"):
        simulate_scans(size=2.0)
    with pytest.raises(SimError, match="both occupancy and labels"):
        simulate_scans(labels=object())  # type: ignore[arg-type]
