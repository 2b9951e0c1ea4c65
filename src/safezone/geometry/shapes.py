"""Shapes as exact simple polygons (no bounding boxes anywhere).

A shape is an ``(n, 2)`` float array of vertices in metres, counter-clockwise, without the
closing vertex repeated. Discs are regular polygons that *circumscribe* the circle, so that
a disc robot is never smaller than the circle it stands for (collision checks stay safe).
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from safezone.errors import GeometryError

FloatArray = NDArray[np.float64]

#: Largest coordinate magnitude accepted, in metres (beyond it float64 loses millimetres).
MAX_COORDINATE = 1e7


def disc_vertices(radius: float, resolution: int = 16) -> FloatArray:
    """Vertices of a regular polygon circumscribing a circle centred at the origin.

    Parameters
    ----------
    radius
        Radius of the circle, m (> 0).
    resolution
        Number of vertices (>= 3).

    Returns
    -------
    ndarray of shape (resolution, 2)
        Counter-clockwise vertices, m. The polygon's inscribed radius equals ``radius``.
    """
    if not np.isfinite(radius) or radius <= 0:
        raise GeometryError(f"disc radius must be a positive finite number, got {radius}")
    if resolution < 3:
        raise GeometryError(f"disc resolution must be at least 3, got {resolution}")
    outer = radius / np.cos(np.pi / resolution)
    ang = (np.arange(resolution) + 0.5) * (2 * np.pi / resolution)
    return np.column_stack([outer * np.cos(ang), outer * np.sin(ang)])


def rectangle_vertices(width: float, height: float) -> FloatArray:
    """Vertices of an axis-aligned rectangle centred at the origin.

    Parameters
    ----------
    width, height
        Side lengths along x and y, m (> 0).
    """
    if not (np.isfinite(width) and np.isfinite(height)) or width <= 0 or height <= 0:
        raise GeometryError(f"rectangle sides must be positive, got {width} x {height}")
    w, h = width / 2, height / 2
    return np.array([[-w, -h], [w, -h], [w, h], [-w, h]], dtype=float)


def signed_area(vertices: FloatArray) -> float:
    """Signed area of a polygon ring (m², positive when counter-clockwise)."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def validate_vertices(vertices: ArrayLike) -> FloatArray:
    """Check a polygon and return it as a counter-clockwise float array.

    Parameters
    ----------
    vertices
        Sequence of ``(x, y)`` pairs, m. A repeated closing vertex is dropped.

    Raises
    ------
    GeometryError
        If the polygon has fewer than 3 distinct vertices, non-finite or huge coordinates,
        zero area, or is self-intersecting. The message says which.
    """
    try:
        v = np.asarray(vertices, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"vertices must be a list of [x, y] pairs ({exc})") from None
    if v.ndim != 2 or v.shape[1] != 2:
        raise GeometryError(f"vertices must be a list of [x, y] pairs, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise GeometryError("vertices must be finite numbers (no NaN or inf)")
    if np.abs(v).max(initial=0.0) > MAX_COORDINATE:
        raise GeometryError(f"coordinates must be within ±{MAX_COORDINATE:g} m")
    if len(v) >= 2 and np.array_equal(v[0], v[-1]):
        v = v[:-1]
    keep = np.any(v != np.roll(v, 1, axis=0), axis=1)  # drop consecutive duplicates
    v = v[keep] if keep.any() else v[:1]
    if len(v) < 3:
        raise GeometryError(f"a polygon needs at least 3 distinct vertices, got {len(v)}")
    scale = max(float(np.ptp(v, axis=0).max()), 1.0)
    if np.linalg.matrix_rank(v - v[0], tol=1e-12 * scale) < 2:
        raise GeometryError("polygon has zero area (degenerate: all vertices on one line)")
    poly = shapely.Polygon(v)
    if not poly.is_valid:
        raise GeometryError(f"polygon is self-intersecting ({shapely.is_valid_reason(poly)})")
    area = signed_area(v)
    if abs(area) <= 1e-12 * scale**2:
        raise GeometryError("polygon has zero area (degenerate)")
    return v if area > 0 else v[::-1].copy()


def centroid(vertices: FloatArray) -> FloatArray:
    """Area centroid of a simple polygon, m."""
    c = shapely.Polygon(vertices).centroid
    return np.array([c.x, c.y])


def polygon_from_vertices(vertices: FloatArray, offset: ArrayLike = (0.0, 0.0)) -> shapely.Polygon:
    """A shapely polygon of body-frame ``vertices`` translated by ``offset`` (m)."""
    return shapely.Polygon(np.asarray(vertices, dtype=float) + np.asarray(offset, dtype=float))


def max_radius(vertices: FloatArray) -> float:
    """Largest distance of a vertex from the body-frame origin, m."""
    return float(np.sqrt((np.asarray(vertices) ** 2).sum(axis=1)).max())


def point_segment_distance(p: ArrayLike, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distance (m) from points ``p`` to segments ``a → b``, all ``(..., 2)`` and broadcast
    against one another (a degenerate segment is its end point)."""
    p = np.asarray(p, dtype=float)
    d = b - a
    den = np.maximum((d**2).sum(axis=-1), 1e-18)
    t = np.clip(((p - a) * d).sum(axis=-1) / den, 0.0, 1.0)
    c = a + t[..., None] * d - p
    return np.hypot(c[..., 0], c[..., 1])
