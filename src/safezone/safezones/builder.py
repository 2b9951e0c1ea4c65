"""Build the safe zones of tracked objects in configuration space (MODEL.md §4).

For object ``i`` and horizon step ``k`` (the interval from now to ``k·dt``):

* static: ``SZ = shape``;
* deterministic: ``SZ = shape ⊕ [0, k·v·dt]``, the shape swept along its known motion
  (extrapolated at its observed velocity);
* non-deterministic: ``SZ = shape ⊕ k·K`` with ``K`` the sector of radius ``v_hi·dt``
  and half-angle ``Δθ_p`` around the predicted heading (a whole disc after a stop); for a
  convex ``K``, ``k`` steps of the same bound give ``k·K`` (MODEL.md §4, space-time).

Everything is built in the robot's configuration space: ``SZ ⊕ (−R)``. Minkowski sums are
associative, so each zone is the union of the sums (convex piece of ``shape ⊕ (−R)``) ⊕
(convex piece of ``K``); the first factor is computed once per shape, the second once per
object and step and scaled by ``k``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import NDArray

from safezone.geometry.minkowski import ConvexSumBatch, convex_pieces, prepare_piece
from safezone.prediction.errors import heading_bound, speed_bound, speed_lower_bound
from safezone.prediction.predictors import Forecast
from safezone.safezones.sector import sector_pieces, sector_pieces_many
from safezone.types import ObjectKind, TrackedObject

FloatArray = NDArray[np.float64]


@dataclass
class ZoneSet:
    """The zones of every object for horizon steps ``k = 1..K``.

    Each zone is kept as its convex pieces; exact tests run against them through an
    STRtree, so no union has to be computed on the planning path (:meth:`union` is for
    plots).

    Attributes
    ----------
    hulls
        ``hulls[k - 1]``: array of convex shapely polygons whose union is ``SZ_{t+k}``.
    owners
        ``owners[k - 1]``: index (into the tracked objects) of the object of each hull.
    """

    hulls: list[NDArray[np.object_]]
    owners: list[NDArray[np.int64]]
    _unions: dict[int, shapely.Geometry] = field(default_factory=dict, repr=False)
    _trees: dict[int, shapely.STRtree] = field(default_factory=dict, repr=False)

    @property
    def horizon(self) -> int:
        """Number of horizon steps."""
        return len(self.hulls)

    def _tree(self, k: int) -> shapely.STRtree:
        if k not in self._trees:
            shapely.prepare(self.hulls[k - 1])
            self._trees[k] = shapely.STRtree(self.hulls[k - 1])
        return self._trees[k]

    def meets(self, geoms: NDArray[np.object_], k: int = 1) -> NDArray[np.bool_]:
        """Whether each geometry meets ``SZ_{t+k}`` (closed sets: touching counts).

        The tree gives the pairs whose boxes meet; the hulls, prepared, test them (what
        the tree's own ``intersects`` predicate answers, at about half the cost: it
        prepares every query geometry instead)."""
        out = np.zeros(len(geoms), dtype=bool)
        if len(self.hulls[k - 1]) and len(geoms):
            i, j = self._tree(k).query(geoms)
            out[i[shapely.intersects(self.hulls[k - 1][j], geoms[i])]] = True
        return out

    def meets_segments(self, a: FloatArray, b: FloatArray, k: int = 1) -> NDArray[np.bool_]:
        """Whether each segment ``a[i] -> b[i]`` (m) meets ``SZ_{t+k}``."""
        return self.meets(shapely.linestrings(np.stack([a, b], axis=1)), k)

    def contains_points(self, pts: FloatArray, k: int = 1) -> NDArray[np.bool_]:
        """Whether each point (m) lies in ``SZ_{t+k}``."""
        return self.meets(shapely.points(pts), k)

    def boundary(self, k: int = 1) -> shapely.Geometry:
        """The pieces' boundaries, as one multi-line (for ray casting)."""
        h = self.hulls[k - 1]
        if len(h) == 0:
            return shapely.MultiLineString()
        return shapely.multilinestrings(shapely.get_exterior_ring(h))

    def geometry(self, k: int = 1) -> shapely.Geometry:
        """``SZ_{t+k}`` as a collection of its pieces (cheap; for diagnostics)."""
        return shapely.geometrycollections(self.hulls[k - 1])

    def union(self, k: int = 1) -> shapely.Geometry:
        """``SZ_{t+k}`` as one geometry (computed on demand, for plots)."""
        if k not in self._unions:
            h = self.hulls[k - 1]
            self._unions[k] = shapely.union_all(h) if len(h) else shapely.Polygon()
        return self._unions[k]

    def containing(self, point: FloatArray, k: int = 1) -> NDArray[np.int64]:
        """Indices of the objects whose step-``k`` zone contains ``point`` (m)."""
        h = self.hulls[k - 1]
        if len(h) == 0:
            return np.zeros(0, np.int64)
        inside = shapely.intersects_xy(h, point[0], point[1])
        return np.unique(self.owners[k - 1][inside])


def seen_moving(obj: TrackedObject, steps: int | None) -> bool:
    """Whether ``obj``'s history shows it move (a step of more than 1 µm) within its last
    ``steps`` observed steps (None: at all): unlike :func:`recently_moved`, a history too
    short to tell is no evidence of walking."""
    h = np.asarray(obj.history, dtype=float)
    if steps is not None:
        h = h[-(steps + 1) :]
    return bool(len(h) >= 2 and (np.linalg.norm(np.diff(h, axis=0), axis=1) > 1e-6).any())


def recently_moved(obj: TrackedObject, steps: int | None) -> bool:
    """Whether ``obj`` moved within its last ``steps`` observed steps (None: always True):
    its history shows a step of more than 1 µm among them, or is too short to tell. A
    person who has not is standing (at a destination, say), no longer about to restart."""
    return steps is None or len(obj.history) - 1 < steps or seen_moving(obj, steps)


class SafeZoneBuilder:
    """Safe zones at confidence ``p`` for a robot of a given shape.

    Parameters
    ----------
    robot_shape
        ``(n, 2)`` body-frame robot polygon, m.
    p
        Confidence level of the error bounds, in (0, 1).
    standing_growth
        Largest number of steps a *standing* non-deterministic object's zone keeps growing
        over a horizon (None: grows with every step, as the plain ``k·K`` rule).
    wary_of_paused
        An object that stands still now but was seen moving before may start again, in any
        direction, at the largest speed it was seen to move: a deterministic one (a door, a
        patrol robot at a stop) gets a disc of radius ``k·max_speed·dt``, a non-deterministic
        one the speed bound of ``max_speed``. False: the paper's reading.
    wary_steps
        With ``wary_of_paused``: a non-deterministic object that has stood still for at
        least this many observed steps (its whole recent history) is taken as standing, not
        as about to restart (a person who has reached a destination). None: wary forever.
        Deterministic objects (doors, patrols) stay wary however long they pause.
    annular
        Each step's zone of a moving object holds only where it can be during that step:
        a non-deterministic one's speed bounded below too (``v_lo``,
        :func:`~safezone.prediction.errors.speed_lower_bound`, the annular sector from
        ``v_lo·dt`` to ``v_hi·dt``), a deterministic one its known step, and the zone of
        step ``k`` the hull of ``shape ⊕ (k − 1)·K`` and ``shape ⊕ k·K``. False: the
        paper's ``shape ⊕ k·K`` with ``K`` from the origin, which holds where the object is
        now at every step. A stopped or paused object keeps its whole disc.
    """

    def __init__(
        self,
        robot_shape: FloatArray,
        p: float = 0.95,
        standing_growth: int | None = None,
        wary_of_paused: bool = False,
        wary_steps: int | None = None,
        annular: bool = False,
    ):
        self.annular = bool(annular)
        self.robot_shape = np.asarray(robot_shape, dtype=float)
        self.p = float(p)
        self.standing_growth = standing_growth
        self.wary_of_paused = wary_of_paused
        self.wary_steps = wary_steps
        self._cshape: dict[bytes, list[FloatArray]] = {}
        self._cshape_edges: dict[bytes, list[tuple[FloatArray, FloatArray]]] = {}
        self._reflected = [-q for q in convex_pieces(self.robot_shape)]

    def cspace_pieces(self, shape: FloatArray) -> list[FloatArray]:
        """Convex pieces of ``shape ⊕ (−R)`` around the object's origin (cached)."""
        key = np.ascontiguousarray(shape, dtype=float).tobytes()
        hit = self._cshape.get(key)
        if hit is None:
            hit = []
            for a in convex_pieces(np.asarray(shape, dtype=float)):
                for b in self._reflected:
                    pts = (a[:, None, :] + b[None, :, :]).reshape(-1, 2)
                    hull = shapely.convex_hull(shapely.multipoints(pts))
                    hit.append(np.asarray(hull.exterior.coords)[:-1])
            self._cshape[key] = hit
        return hit

    def _prepared(self, shape: FloatArray) -> list[tuple[FloatArray, FloatArray]]:
        key = np.ascontiguousarray(shape, dtype=float).tobytes()
        hit = self._cshape_edges.get(key)
        if hit is None:
            hit = [prepare_piece(c) for c in self.cspace_pieces(shape)]
            self._cshape_edges[key] = hit
        return hit

    def displacement_pieces(
        self, obj: TrackedObject, forecast: Forecast | None, dt: float, k: int = 1
    ) -> list[FloatArray]:
        """Convex pieces of the displacement set over ``k`` steps (m)."""
        base, standing = self._unit_displacement(obj, forecast, dt)
        steps = k if not standing or self.standing_growth is None else min(k, self.standing_growth)
        return [q * steps for q in base]

    def _unit_displacements(
        self, objects: Sequence[TrackedObject], forecasts: Sequence[Forecast | None], dt: float
    ) -> list[tuple[list[FloatArray], bool]]:
        """:meth:`_unit_displacement` for all objects, with the error bounds of the
        non-deterministic ones computed in one vectorised call."""
        nd = [
            i
            for i, (o, f) in enumerate(zip(objects, forecasts, strict=True))
            if o.kind == ObjectKind.NONDETERMINISTIC and f is not None
        ]
        out: list[tuple[list[FloatArray], bool] | None] = [None] * len(objects)
        if nd:
            fs = [forecasts[i] for i in nd]
            stopped = np.array([f.stopped for f in fs])  # type: ignore[union-attr]
            v = np.array([float(f.speed[0]) for f in fs])  # type: ignore[union-attr]
            if self.wary_of_paused:
                wary = stopped.copy()  # (only a stopped one's history is looked at)
                for j in np.flatnonzero(stopped):
                    wary[j] = recently_moved(objects[nd[j]], self.wary_steps)
                v = np.where(wary, np.maximum(v, [objects[i].max_speed for i in nd]), v)
            half = heading_bound([f.sigma_d for f in fs], self.p, stopped)  # type: ignore[union-attr]
            sig = [f.sigma_v for f in fs]  # type: ignore[union-attr]
            v_hi = speed_bound(v, sig, self.p)
            v_lo = (
                np.where(stopped, 0.0, speed_lower_bound(v, sig, self.p))
                if self.annular
                else np.zeros(len(fs))
            )
            heading = np.array([float(f.heading[0]) for f in fs])  # type: ignore[union-attr]
            sectors = sector_pieces_many(heading, half, v_hi * dt, v_lo * dt)
            for j, i in enumerate(nd):
                out[i] = (sectors[j], bool(stopped[j]))
        for i, o in enumerate(objects):
            if out[i] is None:
                out[i] = (self._fixed_displacement(o, dt), False)
        return out  # type: ignore[return-value]

    def _unit_displacement(
        self, obj: TrackedObject, forecast: Forecast | None, dt: float
    ) -> tuple[list[FloatArray], bool]:
        """One step's displacement pieces and whether the object is standing."""
        return self._unit_displacements([obj], [forecast], dt)[0]

    def _fixed_displacement(self, obj: TrackedObject, dt: float) -> list[FloatArray]:
        """Displacement pieces of a static or deterministic object over one step (m)."""
        if obj.kind == ObjectKind.STATIC:
            return [np.zeros((1, 2))]
        v = np.asarray(obj.velocity, dtype=float)
        speed = float(np.hypot(v[0], v[1]))
        if self.wary_of_paused and speed <= 1e-9 and obj.max_speed > 0:
            return sector_pieces(0.0, np.pi, obj.max_speed * dt)
        inner = speed * dt if self.annular else 0.0
        return sector_pieces(float(np.arctan2(v[1], v[0])), 0.0, speed * dt, inner)

    def build(
        self,
        objects: Sequence[TrackedObject],
        forecasts: Sequence[Forecast | None],
        dt: float,
        horizon: int = 1,
        calibrated: dict[int, tuple[FloatArray, FloatArray]] | None = None,
    ) -> ZoneSet:
        """Zones of every object for ``k = 1..horizon`` (configuration space, m).

        ``calibrated``: object index → ``(predicted, radii)``, its predicted positions
        ``(horizon, 2)`` (m) and calibrated radii ``(horizon,)`` (m;
        :mod:`safezone.prediction.conformal`). Its zone at step ``k`` is then the region
        its configuration-space shape sweeps from the step ``k − 1`` prediction to the
        step ``k`` one, grown by the larger of the two radii (it holds the whole step's
        motion when both ends fall inside their discs), instead of ``shape ⊕ k·K``.
        """
        calibrated = calibrated or {}
        cs_all, base_all, still_all, own_base = [], [], [], []
        units = self._unit_displacements(objects, forecasts, dt)
        for i, (o, (base, standing)) in enumerate(zip(objects, units, strict=True)):
            if i in calibrated:
                continue
            for start, edges in self._prepared(o.shape):
                for q in base:
                    cs_all.append((start + o.position, edges))
                    base_all.append(q)
                    still_all.append(standing)
                    own_base.append(i)
        hulls: list[NDArray[np.object_]] = []
        owners: list[NDArray[np.int64]] = []
        own = np.array(own_base, dtype=np.int64)
        is_still = np.array(still_all, dtype=bool)
        m_idx, s_idx = np.flatnonzero(~is_still), np.flatnonzero(is_still)
        sums_moving = ConvexSumBatch(
            [cs_all[j] for j in m_idx], [base_all[j] for j in m_idx], a_prepared=True, b_ccw=True
        )
        sums_still = ConvexSumBatch(
            [cs_all[j] for j in s_idx], [base_all[j] for j in s_idx], a_prepared=True, b_ccw=True
        )
        cap = self.standing_growth
        hulls: list[NDArray[np.object_]] = []
        owners: list[NDArray[np.int64]] = []
        steps = range(1, horizon + 1)
        still_at = sums_still.polygons_at([float(k if cap is None else min(k, cap)) for k in steps])
        moving_at = None if self.annular else sums_moving.polygons_at([float(k) for k in steps])
        for k in steps:
            h = np.empty(len(own), dtype=object)
            if moving_at is None:
                h[~is_still] = self._during_step(sums_moving, k)
            else:
                h[~is_still] = moving_at[k - 1]
            h[is_still] = still_at[k - 1]
            if calibrated:
                extra, extra_own = self._calibrated_pieces(objects, calibrated, k)
                h = np.concatenate([h, extra])
                hulls.append(h)
                owners.append(np.concatenate([own, extra_own]))
            else:
                hulls.append(h)
                owners.append(own)
        return ZoneSet(hulls=hulls, owners=owners)

    @staticmethod
    def _during_step(sums: ConvexSumBatch, k: int) -> NDArray[np.object_]:
        """Where each piece can be during step ``k`` (between ``t = (k − 1)·dt`` and
        ``k·dt``) when its displacement piece ``b`` excludes the origin (an annular sector:
        the speed bounded below): the hull of ``a ⊕ (k − 1)·b`` and ``a ⊕ k·b``. With ``b``
        holding the origin that is ``a ⊕ k·b`` itself (a convex ``b`` then holds
        ``(k − 1)/k·b``)."""
        if sums.n == 0:
            return np.empty(0, dtype=object)
        both = np.concatenate([sums.vertices(float(k - 1)), sums.vertices(float(k))], axis=1)
        return shapely.convex_hull(shapely.multipoints(both))

    def _calibrated_pieces(
        self,
        objects: Sequence[TrackedObject],
        calibrated: dict[int, tuple[FloatArray, FloatArray]],
        k: int,
    ) -> tuple[NDArray[np.object_], NDArray[np.int64]]:
        """The step-``k`` pieces of the calibrated objects (see :meth:`build`)."""
        hulls, radii, own = [], [], []
        for i, (pred, rad) in calibrated.items():
            o = objects[i]
            a = o.position if k == 1 else pred[k - 2]
            b = pred[k - 1]
            r = float(max(rad[k - 1], 0.0 if k == 1 else rad[k - 2]))
            for piece in self.cspace_pieces(o.shape):
                hulls.append(np.vstack([piece + a, piece + b]))
                radii.append(r)
                own.append(i)
        if not hulls:
            return np.empty(0, dtype=object), np.zeros(0, dtype=np.int64)
        m = max(len(h) for h in hulls)
        pad = np.array([np.vstack([h, np.repeat(h[-1:], m - len(h), axis=0)]) for h in hulls])
        swept = shapely.convex_hull(shapely.multipoints(pad))
        grown = shapely.buffer(swept, np.array(radii), quad_segs=4)
        return np.asarray(grown, dtype=object), np.array(own, dtype=np.int64)


__all__ = ["SafeZoneBuilder", "ZoneSet"]
