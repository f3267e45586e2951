"""Simulator: procedural buildings and real labelled maps -> labelled laser scans.

Public API (see ``docs/simulator.md``):

* :func:`simulate_suite` - the named benchmark suites (``fr-synthetic``: three FR-like
  buildings; ``cold-synthetic``: two COLD-like nine-class buildings), building -> ScanSet;
* :func:`simulate_building` - one procedural building of a style;
* :func:`simulate_map` - runs through a real occupancy map with a label grid (records read
  by the caller with :mod:`placelab.io`, or :class:`OccupancyGrid` / :class:`LabelGrid`);
* :func:`simulate_scans` - one entry for the three above (what ``placelab simulate`` calls),
  with :func:`laser_from` / :func:`realism_from` building the sensor and the randomisation;
* :class:`LaserConfig`, :data:`LASER_PRESETS` - the sensor model;
* :class:`Realism` - domain randomisation (clutter, people, doors, glass, sensor effects,
  robot motion), on by default (but keyframes, open_halls and corridor_corners), each part
  switchable;
* :func:`generate_building`, :func:`scan_world`, :func:`drive` - the steps, for custom use;
* :func:`plot_building` - a PNG of a building with its runs coloured by class.
"""

from placelab.sim.buildings import generate_building
from placelab.sim.errors import SimError
from placelab.sim.kinect import RGBD_CLASSES as RGBD_CLASSES
from placelab.sim.kinect import KinectConfig as KinectConfig
from placelab.sim.kinect import Scene3D as Scene3D
from placelab.sim.kinect import generate_scene as generate_scene
from placelab.sim.kinect import render_frames as render_frames
from placelab.sim.kinect import simulate_rgbd as simulate_rgbd
from placelab.sim.laser import LASER_PRESETS, LaserConfig, laser_preset
from placelab.sim.mapworld import (
    FURNISHED_SPECKS,
    LabelGrid,
    LabelGridLike,
    OccupancyGrid,
    OccupancyGridLike,
    grid_world,
    map_is_furnished,
    map_specks,
)
from placelab.sim.plot import plot_building
from placelab.sim.realism import PARTS as REALISM_PARTS
from placelab.sim.realism import Realism
from placelab.sim.rooms import COLD_KINDS, FR_KINDS, STYLES, BuildingStyle, RoomKind, get_style
from placelab.sim.simulate import (
    DEFAULT_PLANS,
    MAP_TOURS,
    NEAR_MIN_SHARE,
    REALISM_BASES,
    SUITES,
    laser_from,
    realism_from,
    scan_world,
    simulate_building,
    simulate_map,
    simulate_scans,
    simulate_suite,
)
from placelab.sim.trajectory import NEAR_PATH_M, DriveConfig, NearPath, drive
from placelab.sim.world import GridWorld, PolygonWorld, World

__all__ = [
    "COLD_KINDS",
    "DEFAULT_PLANS",
    "FR_KINDS",
    "FURNISHED_SPECKS",
    "LASER_PRESETS",
    "MAP_TOURS",
    "NEAR_MIN_SHARE",
    "NEAR_PATH_M",
    "REALISM_BASES",
    "REALISM_PARTS",
    "STYLES",
    "SUITES",
    "BuildingStyle",
    "DriveConfig",
    "GridWorld",
    "LabelGrid",
    "LabelGridLike",
    "LaserConfig",
    "NearPath",
    "OccupancyGrid",
    "OccupancyGridLike",
    "PolygonWorld",
    "Realism",
    "RoomKind",
    "SimError",
    "World",
    "drive",
    "generate_building",
    "get_style",
    "grid_world",
    "laser_from",
    "laser_preset",
    "map_is_furnished",
    "map_specks",
    "plot_building",
    "realism_from",
    "scan_world",
    "simulate_building",
    "simulate_map",
    "simulate_scans",
    "simulate_suite",
]
