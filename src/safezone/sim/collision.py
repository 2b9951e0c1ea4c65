"""Continuous (swept) collision tests between translating polygons.

Over one step every body translates linearly. In the frame of an object, the robot then
translates by the *relative* displacement, so the robot collides with the object during the
step exactly when the region the robot sweeps along that relative displacement meets the
object's shape (at its position at the start of the step). A fast thin object therefore
cannot tunnel through the robot between two step ends.

Collision means the interiors intersect (DE-9IM ``T********``): touching is not a collision,
so a robot may pass as close as exactly zero clearance (the paper's "no bounding boxes").
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.geometry.minkowski import swept_pieces

if TYPE_CHECKING:
    from safezone.world.world import World

FloatArray = NDArray[np.float64]

_INTERIORS = "T********"


def swept_region(
    pieces: Sequence[FloatArray], start: FloatArray, displacement: FloatArray
) -> shapely.Geometry:
    """Region swept by a shape (convex ``pieces`` around the origin) placed at ``start``
    and translated by ``displacement`` (m)."""
    hulls = swept_pieces([p + start for p in pieces], displacement)
    return hulls[0] if len(hulls) == 1 else shapely.union_all(hulls)


def overlaps(a: shapely.Geometry, b: shapely.Geometry | NDArray[np.object_]) -> NDArray[np.bool_]:
    """Whether interiors intersect (vectorised over ``b``)."""
    return np.asarray(shapely.relate_pattern(a, b, _INTERIORS))


def first_contact(
    robot_pieces: Sequence[FloatArray],
    p0: FloatArray,
    d_robot: FloatArray,
    obstacle: shapely.Geometry,
    d_obstacle: FloatArray,
    iterations: int = 30,
) -> float | None:
    """Fraction of the step in [0, 1] at which the robot first overlaps an obstacle.

    Parameters
    ----------
    robot_pieces
        Convex pieces of the robot around its reference point, m.
    p0
        Robot position at the start of the step, m.
    d_robot, d_obstacle
        Displacements of the robot and the obstacle over the step, m.
    obstacle
        The obstacle's shape at the start of the step, m.
    iterations
        Bisection steps on the time of contact.

    Returns
    -------
    float or None
        None when they do not collide during the step.
    """
    rel = np.asarray(d_robot, dtype=float) - np.asarray(d_obstacle, dtype=float)
    if not overlaps(obstacle, swept_region(robot_pieces, p0, rel)):
        return None
    lo, hi = 0.0, 1.0
    if overlaps(obstacle, swept_region(robot_pieces, p0, rel * 0.0)):
        return 0.0
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if overlaps(obstacle, swept_region(robot_pieces, p0, rel * mid)):
            hi = mid
        else:
            lo = mid
    return hi


def goal_reached_fraction(
    p0: FloatArray, p1: FloatArray, goal: FloatArray, tol: float
) -> float | None:
    """First fraction of the step at which the segment p0 → p1 comes within ``tol`` of goal."""
    d = p1 - p0
    f = p0 - goal
    if float(f @ f) <= tol * tol:
        return 0.0
    a = float(d @ d)
    if a == 0.0:
        return None
    b = 2.0 * float(f @ d)
    c = float(f @ f) - tol * tol
    disc = b * b - 4 * a * c
    if disc < 0:
        return None
    s = (-b - np.sqrt(disc)) / (2 * a)
    return float(s) if 0.0 <= s <= 1.0 else None


#: A turning robot's step is cut into this many chords for the goal test.
GOAL_CHORDS = 8


def goal_fraction_along(
    p0: FloatArray,
    p1: FloatArray,
    goal: FloatArray,
    tol: float,
    arc: tuple[float, FloatArray, float] | None = None,
) -> float | None:
    """:func:`goal_reached_fraction` along the step ``p0 → p1``, or for a robot that
    turns (``arc`` = its heading (rad), twist ``(v, ω)`` and the step ``dt`` (s)) along
    :data:`GOAL_CHORDS` chords of its arc."""
    if arc is None or arc[1][1] == 0:
        return goal_reached_fraction(p0, p1, goal, tol)
    from safezone.kinematics.arcs import integrate

    theta, twist, dt = arc
    f = np.linspace(0.0, 1.0, GOAL_CHORDS + 1)
    pts = integrate(np.array([p0[0], p0[1], theta]), twist, f * dt)[:, :2]
    for j in range(GOAL_CHORDS):
        g = goal_reached_fraction(pts[j], pts[j + 1], goal, tol)
        if g is not None:
            return float(f[j] + g / GOAL_CHORDS)
    return None


def step_contact(
    world: World,
    robot_pieces: Sequence[FloatArray],
    p0: FloatArray,
    d_robot: FloatArray,
    states: Sequence[Any],
    new_states: Sequence[Any],
) -> tuple[float | None, str | None]:
    """Earliest contact of the robot (convex ``robot_pieces``) moving from ``p0`` by
    ``d_robot`` (m) while the world's objects move from ``states`` to ``new_states``:
    (fraction of the step, what was hit: ``"wall"`` or an object's name), or (None, None).
    Objects absent at the start of the step are not hit; one that leaves during it is tested
    where it was."""
    f, name, _ = step_contact_detail(world, robot_pieces, p0, d_robot, states, new_states)
    return f, name


def step_contact_detail(
    world: World,
    robot_pieces: Sequence[FloatArray],
    p0: FloatArray,
    d_robot: FloatArray,
    states: Sequence[Any],
    new_states: Sequence[Any],
) -> tuple[float | None, str | None, int | None]:
    """:func:`step_contact` with the index of the object hit (-1: a wall; None: nothing)."""
    best: tuple[float | None, str | None, int | None] = (None, None, None)
    swept = swept_region(robot_pieces, p0, d_robot)
    if overlaps(world.walls, swept):
        f = first_contact(robot_pieces, p0, d_robot, world.walls, np.zeros(2))
        if f is not None:
            best = (f, "wall", -1)
    return _objects_contact(
        world,
        swept,
        states,
        new_states,
        best,
        lambda shape, d: first_contact(robot_pieces, p0, d_robot, shape, d),
    )


def _objects_contact(
    world: World,
    swept: shapely.Geometry,
    states: Sequence[Any],
    new_states: Sequence[Any],
    best: tuple[float | None, str | None, int | None],
    contact: Any,
) -> tuple[float | None, str | None, int | None]:
    """``best`` or the earlier first contact with an object present at the start of the
    step: ``contact(shape, displacement)`` (the fraction of the step, or None) for each
    object whose swept hull can reach ``swept``, the region the robot sweeps (broad
    phase); one that leaves during the step is tested where it was."""
    here = [i for i, s in enumerate(states) if s.present]
    if not here:
        return best
    q0 = np.array([states[i].position for i in here])
    q1 = np.array(
        [new_states[i].position if new_states[i].present else q0[j] for j, i in enumerate(here)]
    )
    reach = shapely.buffer(swept, float(np.linalg.norm(q1 - q0, axis=1).max()) + 1e-9)
    shapes = [world.shape_at(world.objects[i], q) for i, q in zip(here, q0, strict=True)]
    near = np.flatnonzero(shapely.intersects(reach, np.array(shapes, dtype=object)))
    for j in near:
        f = contact(shapes[j], q1[j] - q0[j])
        if f is not None and (best[0] is None or f < best[0]):
            best = (f, world.objects[here[j]].name, here[j])
    return best


# ---------------------------------------------------------------- robots that turn


def arc_first_contact(
    robot_pieces: Sequence[FloatArray],
    pose0: FloatArray,
    twist: FloatArray,
    dt: float,
    obstacle: shapely.Geometry,
    d_obstacle: FloatArray,
    depth: int = 30,
) -> float | None:
    """:func:`first_contact` for a robot that turns: fraction of the step in [0, 1] at
    which the robot, moving from ``pose0`` (x, y, heading) under the constant ``twist``
    ``(v, ω)`` for ``dt`` s, first overlaps ``obstacle`` translating by ``d_obstacle`` (m).

    In the obstacle's frame each interval of the step is bounded by the hull of the robot
    at its two ends grown by the sweep margin (:mod:`safezone.kinematics.arcs`): an
    interval whose bound stays clear holds no contact; any other is split in two, earlier
    half first, down to ``2**-depth`` of a step, where the robot's own placement decides.
    The answer is exact up to that resolution (for ``ω = 0`` the bound is the exact swept
    region, as in :func:`first_contact`).
    """
    from safezone.kinematics.arcs import body_at, integrate, sweep_margin, swept_hulls

    pose0 = np.asarray(pose0, dtype=float)
    twist = np.asarray(twist, dtype=float)
    d_obs = np.asarray(d_obstacle, dtype=float)
    verts = np.vstack(robot_pieces)
    shapely.prepare(obstacle)

    def pose(f: float) -> FloatArray:
        p = integrate(pose0, twist, f * dt)
        return np.array([p[0] - d_obs[0] * f, p[1] - d_obs[1] * f, p[2]])

    def body(f: float) -> shapely.Geometry:
        parts = [shapely.polygons(body_at(pc, pose(f))) for pc in robot_pieces]
        return parts[0] if len(parts) == 1 else shapely.union_all(parts)

    def maybe(fa: float, fb: float) -> bool:
        hulls = swept_hulls(list(robot_pieces), pose(fa)[None], pose(fb)[None])[0]
        margin = float(sweep_margin(verts, twist, (fb - fa) * dt))
        if margin == 0.0:
            return bool(overlaps(obstacle, np.asarray(hulls)).any())
        return bool((shapely.distance(obstacle, hulls) <= margin).any())

    if overlaps(obstacle, body(0.0)):
        return 0.0
    stack = [(0.0, 1.0, 0)]
    while stack:  # depth first, the earlier half first: the first leaf found is earliest
        fa, fb, lvl = stack.pop()
        if not maybe(fa, fb):
            continue
        if lvl >= depth:
            if overlaps(obstacle, body(fb)):
                return fb
            continue
        mid = 0.5 * (fa + fb)
        stack.append((mid, fb, lvl + 1))
        stack.append((fa, mid, lvl + 1))
    return None


def arc_step_contact_detail(
    world: World,
    robot_pieces: Sequence[FloatArray],
    pose0: FloatArray,
    twist: FloatArray,
    dt: float,
    states: Sequence[Any],
    new_states: Sequence[Any],
) -> tuple[float | None, str | None, int | None]:
    """:func:`step_contact_detail` for a robot moving from ``pose0`` under ``twist`` for
    ``dt`` s (see :func:`arc_first_contact`)."""
    from safezone.kinematics.arcs import integrate, sweep_margin, swept_hulls

    best: tuple[float | None, str | None, int | None] = (None, None, None)
    pose0 = np.asarray(pose0, dtype=float)
    pose1 = integrate(pose0, twist, dt)
    margin = float(sweep_margin(np.vstack(robot_pieces), np.asarray(twist, float), dt))
    hulls = swept_hulls(list(robot_pieces), pose0[None], pose1[None])[0]
    bound = shapely.buffer(shapely.union_all(hulls), margin + 1e-9)
    if overlaps(world.walls, bound):
        f = arc_first_contact(robot_pieces, pose0, twist, dt, world.walls, np.zeros(2))
        if f is not None:
            best = (f, "wall", -1)
    return _objects_contact(
        world,
        bound,
        states,
        new_states,
        best,
        lambda shape, d: arc_first_contact(robot_pieces, pose0, twist, dt, shape, d),
    )
