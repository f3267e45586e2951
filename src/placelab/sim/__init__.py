"""Simulator: procedural buildings and real labelled maps -> labelled laser scans.

Public API (see ``docs/simulator.md``):

* :func:`simulate_suite` - the named benchmark suites (``fr-synthetic``: three FR-like
  buildings; ``cold-synthetic``: two COLD-like nine-class buildings), building -> ScanSet;
* :func:`simulate_building` - one procedural building of a style;
* :func:`simulate_map` - runs through a real occupancy map with a label image;
* :class:`LaserConfig`, :data:`LASER_PRESETS` - the sensor model;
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
from placelab.sim.mapworld import grid_world
from placelab.sim.plot import plot_building
from placelab.sim.rooms import COLD_KINDS, FR_KINDS, STYLES, BuildingStyle, RoomKind, get_style
from placelab.sim.simulate import (
    SUITES,
    scan_world,
    simulate_building,
    simulate_map,
    simulate_suite,
)
from placelab.sim.trajectory import DriveConfig, drive
from placelab.sim.world import GridWorld, PolygonWorld, World

__all__ = [
    "COLD_KINDS",
    "FR_KINDS",
    "LASER_PRESETS",
    "STYLES",
    "SUITES",
    "BuildingStyle",
    "DriveConfig",
    "GridWorld",
    "LaserConfig",
    "PolygonWorld",
    "RoomKind",
    "SimError",
    "World",
    "drive",
    "generate_building",
    "get_style",
    "grid_world",
    "laser_preset",
    "plot_building",
    "scan_world",
    "simulate_building",
    "simulate_map",
    "simulate_suite",
]
