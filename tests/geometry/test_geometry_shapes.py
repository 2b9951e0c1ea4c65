import numpy as np
import pytest
import shapely

from safezone.errors import GeometryError
from safezone.geometry.shapes import disc_vertices, rectangle_vertices, validate_vertices


def test_disc_circumscribes_circle():
    v = disc_vertices(0.3, 16)
    poly = shapely.Polygon(v)
    assert poly.contains(shapely.Point(0, 0).buffer(0.3 - 1e-9, quad_segs=64))
    # Inscribed radius is exactly r: edge midpoints lie on the circle.
    mid = 0.5 * (v + np.roll(v, -1, axis=0))
    assert np.allclose(np.linalg.norm(mid, axis=1), 0.3)


def test_validate_orients_ccw_and_drops_closing_vertex():
    cw = [[0, 0], [0, 1], [1, 1], [1, 0], [0, 0]]
    v = validate_vertices(cw)
    assert len(v) == 4
    assert shapely.Polygon(v).exterior.is_ccw


@pytest.mark.parametrize(
    ("verts", "words"),
    [
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "self-intersecting"),
        ([[0, 0], [1, 1], [2, 2]], "zero area"),
        ([[0, 0], [1, 0]], "at least 3"),
        ([[0, 0], [1, float("nan")], [0, 1]], "finite"),
        ([[0, 0], [1e9, 0], [0, 1]], "within"),
    ],
)
def test_validate_rejects_bad_polygons(verts, words):
    with pytest.raises(GeometryError, match=words):
        validate_vertices(verts)


def test_rectangle_rejects_nonpositive():
    with pytest.raises(GeometryError):
        rectangle_vertices(0, 1)
