"""Door jambs of the procedural buildings (realism ``doors``): real door passes have side walls
deeper than the bare wall (docs/simulator.md, benchmarks/bench_doorway.py --measure)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from placelab.sim.buildings import generate_building


def _solid_beside_doors(doors: bool, seed: int) -> tuple[int, float]:
    """Doorway regions of a building and the mean non-free area (walls, jambs, leaves) within
    0.35 m of each (m^2)."""
    w = generate_building("compact", seed=seed, doors=doors)
    regs = [r for r in w.regions if r.name.startswith("doorway-")]
    band = [r.polygon.buffer(0.35, join_style="mitre") for r in regs]
    return len(regs), float(np.mean([shapely.difference(b, w.free_space).area for b in band]))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_jambs_add_solid_beside_the_openings(seed: int) -> None:
    n_on, solid_on = _solid_beside_doors(True, seed)
    n_off, solid_off = _solid_beside_doors(False, seed)
    assert n_on == n_off > 5  # the same doors: the jambs draw from a stream of their own
    # two blocks of 0.1-0.3 m x up to 0.4 m per door on average add several hundredths of m^2
    assert solid_on > solid_off + 0.03
