"""Exact motion under a constant twist, and sound bounds on the region a body sweeps.

Under a constant twist ``(v, ω)`` for a time ``t`` the robot's reference point moves along
an arc (a straight segment when ``ω = 0``) and its heading turns by ``ω·t``; integrated in
closed form, ``Δp = v·t·sinc(ω·t/2)·(cos, sin)(θ + ω·t/2)``, which is exact and stable for
every ``ω`` (``sinc`` has no singularity at 0).

A rigid motion of constant twist is a rotation about a fixed centre (or a translation).
Every body point then moves on a circle of radius ``r`` at angular rate ``ω``: its
acceleration is ``r·ω²``, so over an interval of length ``h`` it stays within
``r·ω²·h²/8`` of the linear interpolation of its two end positions (the error bound of
linear interpolation, which holds for vector functions by the integral form of the
remainder). Hence the body at any time of the interval lies in the convex hull of the body
at the two ends grown by :func:`sweep_margin`, whatever translation is added linearly in
time (an object's motion, in the frame of the object): the bound the simulator's collision
test and the shield use, refined by splitting the interval until the margin is negligible.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def integrate(pose: FloatArray, twist: FloatArray, t: float | FloatArray) -> FloatArray:
    """Poses after moving for time ``t`` (s) under constant twists, exactly.

    Parameters
    ----------
    pose
        ``(..., 3)``: x (m), y (m), heading (rad).
    twist
        ``(..., 2)``: forward speed (m/s), turn rate (rad/s); broadcast against ``pose``.
    t
        Time, s (a scalar, or an array broadcast against the leading dimensions).

    Returns
    -------
    ndarray ``(..., 3)``; the heading is not wrapped.
    """
    pose = np.asarray(pose, dtype=float)
    twist = np.asarray(twist, dtype=float)
    t = np.asarray(t, dtype=float)
    v, w = twist[..., 0], twist[..., 1]
    half = 0.5 * w * t
    mid = pose[..., 2] + half
    step = v * t * np.sinc(half / np.pi)
    return np.stack(
        [pose[..., 0] + step * np.cos(mid), pose[..., 1] + step * np.sin(mid), mid + half],
        axis=-1,
    )


def body_at(shape: FloatArray, pose: FloatArray) -> FloatArray:
    """Vertices ``(..., n, 2)`` of the body-frame polygon ``shape`` ``(n, 2)`` at each pose
    ``(..., 3)`` (m)."""
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    x, y = shape[:, 0], shape[:, 1]
    bx = c[..., None] * x - s[..., None] * y + pose[..., 0, None]
    by = s[..., None] * x + c[..., None] * y + pose[..., 1, None]
    return np.stack([bx, by], axis=-1)


def fastest_point_speed(shape: FloatArray, twist: FloatArray) -> FloatArray:
    """The speed (m/s) of the fastest vertex of ``shape`` under each twist ``(..., 2)``:
    a body point at ``(x, y)`` moves at ``(v − ω·y, ω·x)`` in the body frame."""
    v = np.asarray(twist, dtype=float)[..., 0, None]
    w = np.asarray(twist, dtype=float)[..., 1, None]
    return np.hypot(v - w * shape[:, 1], w * shape[:, 0]).max(axis=-1)


def sweep_margin(shape: FloatArray, twist: FloatArray, h: float | FloatArray) -> FloatArray:
    """How far (m) the body ``shape`` may stray, over an interval of ``h`` s under each
    twist, from the convex hull of its two end placements: its points accelerate at
    ``r·ω²`` (``r`` their distance from the centre of rotation), and
    ``r·ω² ≤ (|v/ω| + ρ)·ω² = |v·ω| + ρ·ω²`` with ``ρ`` the farthest vertex from the
    reference point: ``(|v·ω| + ρ·ω²)·h²/8``, finite for every ``ω`` (0 for ``ω = 0``)."""
    tw = np.asarray(twist, dtype=float)
    v, w = tw[..., 0], tw[..., 1]
    rho = float(np.hypot(shape[:, 0], shape[:, 1]).max())
    return (np.abs(v * w) + rho * w * w) * np.asarray(h) ** 2 / 8.0


def swept_hulls(
    pieces: list[FloatArray], pose_a: FloatArray, pose_b: FloatArray
) -> NDArray[np.object_]:
    """``(K, P)`` convex hulls of each convex piece placed at ``pose_a[k]`` and at
    ``pose_b[k]`` (``(K, 3)``): with :func:`sweep_margin`, a bound on what the piece
    sweeps between them."""
    out = np.empty((len(pose_a), len(pieces)), dtype=object)
    for j, piece in enumerate(pieces):
        pts = np.concatenate([body_at(piece, pose_a), body_at(piece, pose_b)], axis=1)
        out[:, j] = shapely.convex_hull(shapely.multipoints(pts))
    return out


#: A robot whose inscribed circle about its reference point is at least this share of its
#: circumscribed one is "round" (a disc-like polygon): see :func:`round_radius`.
ROUND = 0.95


def round_radius(shape: FloatArray) -> float | None:
    """The circumscribed radius (m) of a round body (its inscribed circle about the
    reference point within :data:`ROUND` of it), else None. A round body turned to any
    heading stays within the disc of that radius."""
    shape = np.asarray(shape, dtype=float)
    rho = float(np.hypot(shape[:, 0], shape[:, 1]).max())
    body = shapely.Polygon(shape)
    if not body.contains(shapely.Point(0, 0)):
        return None
    inner = float(shapely.distance(body.exterior, shapely.Point(0, 0)))
    return rho if inner >= ROUND * rho else None


def turning_footprint(shape: FloatArray) -> FloatArray:
    """The body a planner of a robot with a heading plans with: for a round body, a
    regular 16-gon around the disc of its circumscribed radius (what the body covers at
    every heading: a path that touches the walls still leaves it room to turn, which the
    polygon itself, its corners sweeping past its edges, would not); any other body as it
    is (its turns are left to the shield, which tests the turned body exactly)."""
    rho = round_radius(shape)
    if rho is None:
        return np.asarray(shape, dtype=float)
    n = 16
    ang = 2 * np.pi * np.arange(n) / n
    return (rho / np.cos(np.pi / n)) * np.column_stack([np.cos(ang), np.sin(ang)])
