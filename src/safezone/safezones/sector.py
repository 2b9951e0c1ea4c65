"""The displacement set ``K`` of MODEL.md §4: a circular sector from the origin.

``K = { s·(cos φ, sin φ) : φ ∈ [d − Δθ, d + Δθ], 0 <= s <= ρ }``. It is returned as convex
polygons whose union *contains* the sector: the arc is replaced by tangent segments (a
circumscribing polyline), so a zone built from it is never smaller than the exact one, and
at most about 0.6% larger in area. Sectors wider than π are split into convex sub-sectors;
a full turn is one circumscribing disc.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Largest angle (rad) of one tangent segment of the arc.
MAX_ARC_STEP = np.pi / 12


def sector_pieces(
    heading: float, half_angle: float, radius: float, inner: float = 0.0
) -> list[FloatArray]:
    """Convex pieces covering the sector of ``radius`` m around ``heading`` ± ``half_angle``.

    Parameters
    ----------
    heading
        Central direction, rad.
    half_angle
        Half the opening, rad, in [0, π]; π gives a whole disc.
    radius
        Largest displacement ρ, m (0 gives the point at the origin).
    inner
        Smallest displacement, m (0: the sector from the origin). With ``inner > 0`` each
        piece's vertex at the origin is replaced by its two points at ``inner`` on its edge
        rays: the pieces cover the annular sector ``inner <= s <= ρ`` (the inner arc by
        its chords, so still a cover), except that a whole disc stays whole.

    Returns
    -------
    list of ndarray
        Counter-clockwise vertex arrays. A zero-width sector is the segment to ``ρ·(cos d,
        sin d)`` (a degenerate two-vertex piece, fine for Minkowski sums).
    """
    if radius <= 0:
        return [np.zeros((1, 2))]
    half = float(np.clip(half_angle, 0.0, np.pi))
    r_in = float(np.clip(inner, 0.0, radius))
    if half <= 1e-12:
        tip = [radius * np.cos(heading), radius * np.sin(heading)]
        if r_in <= 0:
            return [np.array([[0.0, 0.0], tip])]
        if r_in >= radius:
            return [np.array([tip])]
        return [np.array([[r_in * np.cos(heading), r_in * np.sin(heading)], tip])]
    if half >= np.pi - 1e-12:
        n = int(np.ceil(2 * np.pi / MAX_ARC_STEP))
        ang = heading + (np.arange(n) + 0.5) * (2 * np.pi / n)
        r = radius / np.cos(np.pi / n)
        return [np.column_stack([r * np.cos(ang), r * np.sin(ang)])]
    width = 2 * half
    parts = int(np.ceil(width / (np.pi - 1e-9)))  # each sub-sector at most π: convex
    edges = heading - half + width * np.arange(parts + 1) / parts
    return _arc_pieces(edges[:-1], edges[1:], np.full(parts, radius), np.full(parts, r_in))


def _arc_pieces(
    a0: FloatArray, a1: FloatArray, radius: FloatArray, r_in: FloatArray
) -> list[FloatArray]:
    """The convex piece of each sub-sector from angle ``a0[i]`` to ``a1[i]`` (rad, at most
    π apart) of ``radius[i]`` (m, > 0) and inner radius ``r_in[i]`` (m, 0: from the
    origin), counter-clockwise: the arc by tangent segments of at most
    :data:`MAX_ARC_STEP`, computed at once for the pieces of each number of segments."""
    out: list[FloatArray] = [np.zeros((0, 2))] * len(a0)
    arcs = np.maximum(1, np.ceil((a1 - a0) / MAX_ARC_STEP)).astype(int)
    for n in np.unique(arcs):
        sel = np.flatnonzero(arcs == n)
        g0, g1, rad, rin = a0[sel], a1[sel], radius[sel], r_in[sel]
        step = (g1 - g0) / n
        mids = g0[:, None] + (np.arange(n) + 0.5)[None, :] * step[:, None]
        r_mid = rad / np.cos(step / 2)
        holed = rin > 0
        pts = np.empty((len(sel), n + 3 + 1, 2))
        pts[:, 0] = 0.0
        pts[holed, 0, 0] = rin[holed] * np.cos(g0[holed])
        pts[holed, 0, 1] = rin[holed] * np.sin(g0[holed])
        pts[:, 1, 0], pts[:, 1, 1] = rad * np.cos(g0), rad * np.sin(g0)
        pts[:, 2 : n + 2, 0] = r_mid[:, None] * np.cos(mids)
        pts[:, 2 : n + 2, 1] = r_mid[:, None] * np.sin(mids)
        pts[:, n + 2, 0], pts[:, n + 2, 1] = rad * np.cos(g1), rad * np.sin(g1)
        pts[:, n + 3, 0], pts[:, n + 3, 1] = rin * np.cos(g1), rin * np.sin(g1)
        for j, i in enumerate(sel):
            out[i] = pts[j] if holed[j] else pts[j, : n + 3]
    return out


def sector_pieces_many(
    headings: FloatArray, half_angles: FloatArray, radii: FloatArray, inners: FloatArray
) -> list[list[FloatArray]]:
    """:func:`sector_pieces` of many sectors, the same arrays value for value: the sectors
    of one convex piece (opening at most π, not a whole turn, radius > 0) are computed at
    once (:func:`_arc_pieces`, which :func:`sector_pieces` uses for its pieces), the others
    one by one (a step builds a sector for every person near the robot; one by one, that
    was most of building its zones).

    Parameters
    ----------
    headings, half_angles, radii, inners
        ``(n,)`` each: :func:`sector_pieces`'s arguments, rad and m.
    """
    headings = np.asarray(headings, dtype=float)
    n_all = len(headings)
    half = np.clip(np.asarray(half_angles, dtype=float), 0.0, np.pi)
    radii = np.asarray(radii, dtype=float)
    r_in = np.clip(np.asarray(inners, dtype=float), 0.0, np.maximum(radii, 0.0))
    width = 2 * half
    out: list[list[FloatArray]] = [[] for _ in range(n_all)]
    simple = (radii > 0) & (half > 1e-12) & (half < np.pi - 1e-12)
    simple &= np.ceil(width / (np.pi - 1e-9)) == 1
    for i in np.flatnonzero(~simple):
        out[i] = sector_pieces(
            float(headings[i]), float(half_angles[i]), float(radii[i]), float(inners[i])
        )
    idx = np.flatnonzero(simple)
    if len(idx) == 0:
        return out
    # (the scalar code's operations in its order: edges = heading − half + width·[0, 1]/1)
    base = headings[idx] - half[idx]
    pieces = _arc_pieces(
        base + width[idx] * 0.0 / 1, base + width[idx] * 1.0 / 1, radii[idx], r_in[idx]
    )
    for i, piece in zip(idx, pieces, strict=True):
        out[i] = [piece]
    return out
