"""How much of a place the robot has seen: coverage of the reachable free area.

The reachable free area is where the robot's body can be: the free cells (centre outside
every wall) within the robot's radius of a cell its reference point can reach from the start
(its configuration space on the true map, on the same grid as the robot's map). Coverage is
the fraction of those cells the robot's grid has observed.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.ndimage import binary_dilation

from safezone.mapping.occupancy import GridSnapshot
from safezone.planning.grid_geodesic import GridGeodesicMap
from safezone.scenario.scenario import Scenario

BoolArray = NDArray[np.bool_]


def true_snapshot(scenario: Scenario, like: GridSnapshot) -> GridSnapshot:
    """The scenario's static walls rasterised on the grid of ``like`` (all observed)."""
    xs, ys = like.centres()
    gx, gy = np.meshgrid(xs, ys)
    occ = shapely.intersects_xy(scenario.world.static, gx.ravel(), gy.ravel()).reshape(gx.shape)
    return GridSnapshot(like.origin, like.cell, occ, np.ones_like(occ))


def true_reach(
    scenario: Scenario, like: GridSnapshot
) -> tuple[GridGeodesicMap, BoolArray, BoolArray]:
    """The robot's shortest paths on the true map (the grid of ``like``), the ``(ny, nx)``
    cells its reference point can reach from the start, and the reachable free area (see
    the module docstring)."""
    truth = true_snapshot(scenario, like)
    r = float(np.sqrt((scenario.robot.shape**2).sum(axis=1)).max())
    geo = GridGeodesicMap.build(truth, scenario.world.bounds, r)
    reach = np.isfinite(geo.to_goal(scenario.start).cell_dist)
    k = int(np.ceil(r / like.cell))
    body = binary_dilation(reach, np.ones((3, 3), bool), iterations=k) if k else reach
    return geo, reach, body & ~truth.occupied


def reachable_area(scenario: Scenario, like: GridSnapshot) -> BoolArray:
    """``(ny, nx)`` cells of the reachable free area (see the module docstring)."""
    return true_reach(scenario, like)[2]


def covered_fraction(area: BoolArray, observed: BoolArray) -> float:
    """Fraction of the cells of ``area`` that are ``observed`` (1 for an empty area)."""
    total = int(area.sum())
    return float((area & observed).sum() / total) if total else 1.0


def coverage(scenario: Scenario, seen: GridSnapshot) -> float:
    """Fraction of the reachable free area that ``seen`` has observed."""
    return covered_fraction(reachable_area(scenario, seen), seen.observed)
