"""Polygons as counter-clockwise vertex lists and as intersections of half-planes (seed F.1).

A line ``h(x, y) = a x + b y - c = 0`` splits the plane into the negative half-plane
``h <= 0`` and the positive one ``h >= 0`` (seed F.1, eq. F.1).  A convex polygon is the
intersection of finitely many negative half-planes; here each row ``(a, b, c)`` has
``(a, b)`` the *unit outward* normal of an edge, so ``c`` is the signed distance of the
edge's line from the origin and ``h(p)`` is the signed distance of ``p`` from it.

For the edge from ``v_i`` to ``v_{i+1}`` of a CCW polygon the outward normal is the
edge direction turned clockwise, ``n_i = (dy, -dx) / |(dx, dy)|``, and
``c_i = n_i . v_i`` (any point of the edge gives the same ``c_i``).
"""

from __future__ import annotations

import math

import numpy as np

from polyworld._attrs import readonly
from polyworld._numba import kernel
from polyworld.constants import ANGLE_EPS, REL_EPS, length_scale
from polyworld.errors import GeometryError
from polyworld.geometry._shape import VertexShape, coerce
from polyworld.geometry.se2 import as_pose, rotation

__all__ = ["Polygon", "as_polygon", "pack_parts"]


def _fmt(p) -> str:
    return f"({float(p[0])!r}, {float(p[1])!r})"


@kernel
def _shape_kernel(V):
    """Twice the signed area (shoelace, about ``v_0`` for round-off) and strict convexity.

    Returns ``(2 A, convex)``; ``2 A > 0`` for CCW.  ``convex`` is true when every turn
    ``(v_i - v_{i-1}) x (v_{i+1} - v_i)`` is positive.
    """
    n = V.shape[0]
    x0 = V[0, 0]
    y0 = V[0, 1]
    a2 = 0.0
    convex = True
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        h = i - 1 if i > 0 else n - 1
        a2 += (V[i, 0] - x0) * (V[j, 1] - y0) - (V[j, 0] - x0) * (V[i, 1] - y0)
        ex0 = V[i, 0] - V[h, 0]
        ey0 = V[i, 1] - V[h, 1]
        ex1 = V[j, 0] - V[i, 0]
        ey1 = V[j, 1] - V[i, 1]
        if ex0 * ey1 - ey0 * ex1 <= 0.0:
            convex = False
    return a2, convex


def _signed_area2(V: np.ndarray) -> float:
    """Twice the signed area (shoelace formula); positive for CCW."""
    # a read-only view, as Polygon._init_clean passes its vertices: one compiled signature
    V = np.ascontiguousarray(V, dtype=np.float64).view()
    V.setflags(write=False)
    return float(_shape_kernel(V)[0])


def _segments_intersect(p1, p2, q1, q2, tol: float) -> bool:
    """Closed segments ``p1p2`` and ``q1q2`` meet (touching within ``tol`` counts)."""

    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    def on_seg(a, b, c, lab):
        # c within tol of segment ab (lab = |b - a|)
        ab = b - a
        ac = c - a
        t = float(ac[0] * ab[0] + ac[1] * ab[1]) / (lab * lab)  # not np.dot: BLAS kernels differ by CPU
        t = min(1.0, max(0.0, t))
        return float(np.hypot(*(a + t * ab - c))) <= tol

    lp = float(np.hypot(*(p2 - p1)))
    lq = float(np.hypot(*(q2 - q1)))
    d1 = orient(q1, q2, p1)
    d2 = orient(q1, q2, p2)
    d3 = orient(p1, p2, q1)
    d4 = orient(p1, p2, q2)
    # Proper crossing: strict sign changes beyond round-off (orient is |seg| x dist).
    if (d1 > tol * lq and d2 < -tol * lq or d1 < -tol * lq and d2 > tol * lq) and (
        d3 > tol * lp and d4 < -tol * lp or d3 < -tol * lp and d4 > tol * lp
    ):
        return True
    return on_seg(q1, q2, p1, lq) or on_seg(q1, q2, p2, lq) or on_seg(p1, p2, q1, lp) or on_seg(p1, p2, q2, lp)


class Polygon(VertexShape):
    """A simple polygon in the plane, convex or not, stored counter-clockwise.

    Parameters
    ----------
    vertices : array_like, shape (n, 2)
        The boundary, in either orientation: a clockwise list is reversed, so
        ``vertices`` always reads counter-clockwise.  No closing vertex is needed; a
        last vertex equal to the first is dropped like any repeated vertex.
        Repeated vertices (closer than ``REL_EPS * s``) are merged and collinear
        vertices (within ``REL_EPS * s`` of the line through their neighbours) are
        removed, where ``s`` is the coordinate scale of
        :func:`polyworld.constants.length_scale`.

    Raises
    ------
    GeometryError
        For non-finite coordinates, fewer than three distinct vertices, zero area,
        or a self-intersecting boundary; the message names the vertex indices (of
        the input as given) involved.

    Notes
    -----
    Shapes are closed sets: the boundary belongs to the polygon, so touching counts
    as intersecting everywhere in polyworld.  A Polygon is immutable.

    Examples
    --------
    A clockwise triangle is stored counter-clockwise (seed F.1):

    >>> P = Polygon([(0, 0), (1, 1), (2, 0)])
    >>> P.vertices.tolist()
    [[0.0, 0.0], [2.0, 0.0], [1.0, 1.0]]
    >>> P.area, P.is_convex
    (1.0, True)

    The half-planes of the seed's figure F.2, ``-x + y - 3 <= 0``, ``-y <= 0`` and
    ``x <= 0``, bound the triangle (0, 0), (0, 3), (-3, 0):

    >>> H = [(-1, 1, 3), (0, -1, 0), (1, 0, 0)]
    >>> Polygon.from_halfplanes(H).vertices.round(12).tolist()
    [[-3.0, 0.0], [0.0, 0.0], [0.0, 3.0]]

    Collinear and repeated vertices are cleaned:

    >>> Polygon([(0, 0), (1, 0), (1, 0), (2, 0), (2, 2), (0, 2)]).vertices.tolist()
    [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]
    """

    __slots__ = ("_v", "_convex", "_parts", "_halfplanes", "_area", "_centroid", "_radius", "__weakref__")

    def __init__(self, vertices):
        V, index = _clean(vertices)
        a2 = _signed_area2(V)
        if a2 < 0.0:
            # Reverse, keeping the first input vertex first.
            V = np.roll(V[::-1], 1, axis=0)
            index = np.roll(index[::-1], 1)
            a2 = -a2
        _check_simple(V, index)
        if a2 <= (REL_EPS * length_scale(V)) ** 2:
            raise GeometryError(f"the polygon has zero area (twice its signed area is {a2!r})")
        self._init_clean(V, a2)

    # ------------------------------------------------------------------ internals
    def _init_clean(self, V: np.ndarray, a2: float | None = None) -> None:
        V = np.ascontiguousarray(V, dtype=np.float64)
        V.setflags(write=False)
        area2, convex = _shape_kernel(V)
        self._v = V
        self._area = 0.5 * (area2 if a2 is None else a2)
        self._convex = bool(convex)
        self._parts = None
        self._halfplanes = None
        self._centroid = None
        self._radius = None

    @classmethod
    def _from_clean(cls, V: np.ndarray) -> Polygon:
        """Wrap an already valid CCW vertex array without re-checking it."""
        P = cls.__new__(cls)
        P._init_clean(V)
        return P

    @classmethod
    def _from_clean_parts(cls, V: np.ndarray, parts) -> Polygon:
        """Wrap an already valid CCW vertex array and a convex decomposition of it (valid CCW convex vertex
        arrays with disjoint interiors whose union is the polygon), neither re-checked: :meth:`convex_parts`
        returns those parts (generators that place a decomposed template shape)."""
        P = cls._from_clean(V)
        P._parts = (P,) if P._convex else tuple(cls._from_clean(Q) for Q in parts)
        return P

    def __getstate__(self):
        return {"vertices": np.array(self._v)}

    def __setstate__(self, state):
        self._init_clean(np.asarray(state["vertices"], dtype=np.float64))

    # ------------------------------------------------------------------ properties
    vertices = readonly("_v", np.ndarray, "Vertices, shape (n, 2), counter-clockwise, read-only, no closing vertex.")

    @property
    def n(self) -> int:
        """Number of vertices."""
        return self._v.shape[0]

    def __len__(self) -> int:
        return self._v.shape[0]

    is_convex = readonly("_convex", bool, "True when every interior angle is below pi (after cleaning, none equals pi).")
    area = readonly("_area", float, "Area (positive).")

    @property
    def centroid(self) -> np.ndarray:
        """Centroid of the enclosed area, shape (2,).

        ``C = sum (v_i + v_{i+1}) w_i / (3 sum w_i)`` with
        ``w_i = v_i x v_{i+1}`` (shoelace weights), taken about ``v_0`` for round-off.
        """
        if self._centroid is None:
            o = self._v[0]
            U = self._v - o
            Un = np.roll(U, -1, axis=0)
            w = U[:, 0] * Un[:, 1] - Un[:, 0] * U[:, 1]
            c = ((U + Un) * w[:, None]).sum(axis=0) / (3.0 * w.sum()) + o
            c.setflags(write=False)
            self._centroid = c
        return self._centroid

    @property
    def edges(self) -> np.ndarray:
        """Edge vectors ``v_{i+1} - v_i``, shape (n, 2)."""
        return np.roll(self._v, -1, axis=0) - self._v

    @property
    def normals(self) -> np.ndarray:
        """Unit outward edge normals ``n_i`` of edge ``v_i -> v_{i+1}``, shape (n, 2)."""
        E = self.edges
        N = np.stack([E[:, 1], -E[:, 0]], axis=1)
        return N / np.hypot(N[:, 0], N[:, 1])[:, None] + 0.0  # + 0.0 turns -0.0 into 0.0

    @property
    def halfplanes(self) -> np.ndarray:
        """Half-plane rows ``(a, b, c)``, shape (n, 3): inside when ``a x + b y - c <= 0``.

        Row ``i`` belongs to edge ``v_i -> v_{i+1}``; ``(a, b)`` is its unit outward
        normal.  Defined for convex polygons only (a non-convex polygon is a union,
        not an intersection, of half-planes: use :meth:`convex_parts`).

        Examples
        --------
        >>> Polygon([(0, 0), (1, 0), (1, 1), (0, 1)]).halfplanes.tolist()
        [[0.0, -1.0, 0.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [-1.0, 0.0, 0.0]]
        """
        if not self._convex:
            raise GeometryError(
                f"halfplanes are defined for convex polygons only; this polygon has reflex vertices "
                f"{self.reflex_vertices().tolist()}: use convex_parts() and take the halfplanes of each part"
            )
        if self._halfplanes is None:
            N = self.normals
            c = np.einsum("ij,ij->i", N, self._v)
            H = np.column_stack([N, c])
            H.setflags(write=False)
            self._halfplanes = H
        return self._halfplanes

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """Axis-aligned bounding box ``(xmin, ymin, xmax, ymax)``."""
        lo = self._v.min(axis=0)
        hi = self._v.max(axis=0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    @property
    def radius(self) -> float:
        """Largest distance of a vertex from the local origin (the reference point).

        Rotating the polygon by ``dtheta`` about its origin moves no point farther
        than ``radius * |dtheta|``: the bound conservative advancement uses.
        """
        if self._radius is None:
            self._radius = float(np.max(np.hypot(self._v[:, 0], self._v[:, 1])))
        return self._radius

    def reflex_vertices(self) -> np.ndarray:
        """Indices of the reflex vertices (interior angle above pi)."""
        V = self._v
        a = V - np.roll(V, 1, axis=0)
        b = np.roll(V, -1, axis=0) - V
        cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        return np.nonzero(cross < 0.0)[0]

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_halfplanes(cls, halfplanes) -> Polygon:
        """Build the convex polygon ``{p : a_i p_x + b_i p_y - c_i <= 0 for all i}``.

        Parameters
        ----------
        halfplanes : array_like, shape (k, 3)
            Rows ``(a, b, c)``.  ``(a, b)`` need not be unit length; it must not be
            zero.  Redundant rows are allowed.

        Raises
        ------
        GeometryError
            When a row is not finite or has a zero normal, when the intersection is
            empty (or has zero area), or when it is unbounded: the message says
            which.

        Notes
        -----
        The intersection is bounded exactly when the unit normals positively span the
        plane: every angular gap between consecutive normals is below pi (a gap within
        ``ANGLE_EPS`` of pi counts as unbounded).  Then every point ``p`` of it has
        ``|p| <= max|c| / cos(g / 2)`` for the widest gap ``g`` (some normal is within
        ``g / 2`` of ``p``'s direction), so a box of twice that size contains it.  The
        box is clipped by each half-plane in turn (Sutherland-Hodgman for one clip
        line), remembering which line carries each edge; each vertex is then
        recomputed as the intersection of the lines of its two edges (Cramer's rule),
        so its accuracy does not depend on the size of the box.

        Examples
        --------
        >>> Polygon.from_halfplanes([(1, 0, 1), (-1, 0, 0), (0, 1, 1), (0, -1, 0)]).area
        1.0
        >>> Polygon.from_halfplanes([(1, 0, 1), (-1, 0, 0)])
        Traceback (most recent call last):
        ...
        polyworld.errors.GeometryError: the half-planes leave the direction (0.0, 1.0) free: their intersection is unbounded
        """
        try:
            H = np.array(halfplanes, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise GeometryError(f"halfplanes must be an array of rows (a, b, c), got {halfplanes!r}") from exc
        if H.ndim != 2 or H.shape[1] != 3 or H.shape[0] == 0:
            raise GeometryError(f"halfplanes must have shape (k, 3) with k >= 1, got shape {H.shape}")
        bad = np.nonzero(~np.all(np.isfinite(H), axis=1))[0]
        if bad.size:
            raise GeometryError(f"halfplane rows {bad.tolist()} are not finite: {H[bad].tolist()}")
        norm = np.hypot(H[:, 0], H[:, 1])
        zero = np.nonzero(norm == 0.0)[0]
        if zero.size:
            raise GeometryError(f"halfplane rows {zero.tolist()} have a zero normal (a, b) = (0, 0)")
        H = H / norm[:, None]
        # Unbounded unless the normals positively span the plane: some angular gap
        # between consecutive normals of pi or more leaves a free direction.
        ang = np.sort(np.arctan2(H[:, 1], H[:, 0]))
        gaps = np.diff(np.concatenate([ang, [ang[0] + 2 * math.pi]]))
        g = int(np.argmax(gaps))
        if gaps[g] >= math.pi - ANGLE_EPS:
            mid = ang[g] + 0.5 * gaps[g]
            d = np.array([math.cos(mid), math.sin(mid)]).round(15) + 0.0
            raise GeometryError(
                f"the half-planes leave the direction ({float(d[0])!r}, {float(d[1])!r}) free: their intersection is unbounded"
            )
        cmax = float(np.max(np.abs(H[:, 2])))
        L = 2.0 * cmax / math.cos(0.5 * float(gaps[g])) + 1.0
        poly = np.array([[-L, -L], [L, -L], [L, L], [-L, L]])
        label = np.array([-1, -2, -3, -4], dtype=np.int64)  # box edges: negative labels
        for k in range(H.shape[0]):
            poly, label = _clip(poly, label, H[k, 0], H[k, 1], H[k, 2], k)
            if poly.shape[0] == 0:
                raise GeometryError("the half-planes have an empty intersection")
        tol = REL_EPS * max(1.0, cmax)
        V, keep = _dedupe(poly[::-1], tol)  # keep the *last* of a run of equal points ...
        V, label = V[::-1], label[::-1][keep][::-1]  # ... which carries the outgoing edge
        if V.shape[0] < 3 or abs(_signed_area2(V)) <= tol * tol:
            raise GeometryError("the half-planes intersect in a point or a segment: the intersection has zero area")
        if np.any(label < 0):
            # Cannot happen for normals that positively span the plane (box large
            # enough); kept as a guard.
            raise GeometryError("the half-planes have an unbounded intersection")
        # Each vertex is where the line of its incoming edge meets that of its outgoing
        # edge: a_i x + b_i y = c_i for both rows (Cramer's rule).
        A = H[np.roll(label, 1)]
        B = H[label]
        det = A[:, 0] * B[:, 1] - A[:, 1] * B[:, 0]
        ok = np.abs(det) > ANGLE_EPS  # lines not parallel (|det| = |sin| of their angle)
        with np.errstate(divide="ignore", invalid="ignore"):
            x = (A[:, 2] * B[:, 1] - B[:, 2] * A[:, 1]) / det
            y = (A[:, 0] * B[:, 2] - B[:, 0] * A[:, 2]) / det
        V = np.where(ok[:, None], np.column_stack([x, y]), V) + 0.0  # + 0.0: no -0.0
        # Canonical start: the lowest vertex, leftmost among those within tol of lowest.
        low = np.nonzero(V[:, 1] <= V[:, 1].min() + tol)[0]
        start = int(low[np.argmin(V[low, 0])])
        return cls(np.roll(V, -start, axis=0))

    @classmethod
    def regular(cls, n: int, radius: float = 1.0, center=(0.0, 0.0), phase: float = 0.0) -> Polygon:
        """A regular ``n``-gon with circumradius ``radius`` and first vertex at angle ``phase``.

        Examples
        --------
        >>> round(Polygon.regular(4, math.sqrt(2), phase=math.pi / 4).area, 12)
        4.0
        """
        if not isinstance(n, (int, np.integer, float, np.floating)) or not math.isfinite(n) or int(n) != n or n < 3:
            raise GeometryError(f"n (current value: {n!r}) must be an integer >= 3")
        if not isinstance(radius, (int, np.integer, float, np.floating)) or not (math.isfinite(radius) and radius > 0):
            raise GeometryError(f"radius (current value: {radius!r}) must be positive and finite")
        t = phase + 2 * math.pi * np.arange(int(n)) / int(n)
        return cls(np.column_stack([np.cos(t), np.sin(t)]) * radius + np.asarray(center, dtype=float))

    @classmethod
    def box(cls, width: float, height: float, center=(0.0, 0.0)) -> Polygon:
        """An axis-aligned rectangle of the given size centred at ``center``.

        Examples
        --------
        >>> Polygon.box(2, 1).vertices.tolist()
        [[-1.0, -0.5], [1.0, -0.5], [1.0, 0.5], [-1.0, 0.5]]
        """
        for name, v in (("width", width), ("height", height)):
            if not (math.isfinite(v) and v > 0):
                raise GeometryError(f"{name} (current value: {v!r}) must be positive and finite")
        cx, cy = float(center[0]), float(center[1])
        w, h = 0.5 * width, 0.5 * height
        return cls([(cx - w, cy - h), (cx + w, cy - h), (cx + w, cy + h), (cx - w, cy + h)])

    # ------------------------------------------------------------------ queries
    def contains(self, point) -> bool | np.ndarray:
        """Whether ``point`` lies in the closed polygon (boundary included).

        ``point`` is one point ``(x, y)`` (returns bool) or an array of shape (k, 2)
        (returns a bool array).  A point within ``REL_EPS * s`` of the boundary
        counts as inside.

        Examples
        --------
        >>> P = Polygon([(0, 0), (2, 0), (2, 2), (1, 1), (0, 2)])
        >>> P.contains((1, 0.5)), P.contains((1, 1.5)), P.contains((2, 1))
        (True, False, True)
        """
        try:
            p = np.asarray(point, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise GeometryError(f"point (current value: {point!r}) must be numbers (x, y) or an array of shape (k, 2)") from exc
        if not (p.shape == (2,) or (p.ndim == 2 and p.shape[1] == 2)):
            raise GeometryError(
                f"point (current value: {point!r}) must be (x, y) or an array of shape (k, 2), got shape {p.shape}"
            )
        single = p.ndim == 1
        P = p.reshape(-1, 2)
        if not np.all(np.isfinite(P)):
            raise GeometryError(f"point (current value: {point!r}) must be finite")
        tol = REL_EPS * length_scale(self._v, P)
        V = self._v
        o = V[0]
        Vl = V - o
        Pl = P - o
        Wn = np.roll(Vl, -1, axis=0)
        E = Wn - Vl
        # Distance from each point to each edge (closed segments).
        rel = Pl[:, None, :] - Vl[None, :, :]
        ee = np.einsum("ij,ij->i", E, E)
        t = np.clip(np.einsum("kij,ij->ki", rel, E) / ee, 0.0, 1.0)
        dvec = rel - t[..., None] * E[None]
        on_boundary = np.min(np.hypot(dvec[..., 0], dvec[..., 1]), axis=1) <= tol
        # Crossing number for strict interior.
        y0, y1 = Vl[:, 1], Wn[:, 1]
        py = Pl[:, 1][:, None]
        px = Pl[:, 0][:, None]
        straddle = (y0[None] > py) != (y1[None] > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xint = Vl[:, 0][None] + (py - y0[None]) * (E[:, 0] / E[:, 1])[None]
        crossings = np.sum(straddle & (px < xint), axis=1)
        inside = on_boundary | (crossings % 2 == 1)
        return bool(inside[0]) if single else inside

    def transformed(self, pose) -> Polygon:
        """The polygon placed at ``pose = (x, y, theta)``: ``R(q) v`` for each vertex.

        Examples
        --------
        >>> Polygon.box(2, 1).transformed((1, 0, math.pi / 2)).vertices.round(12).tolist()
        [[1.5, -1.0], [1.5, 1.0], [0.5, 1.0], [0.5, -1.0]]
        """
        q = as_pose(pose)
        M = rotation(q[2]).T
        P = Polygon._from_clean(self._v @ M + q[:2])
        if self._parts is not None and not self._convex:
            # A rigid motion maps a convex decomposition to one: carry it over.
            P._parts = tuple(Polygon._from_clean(part._v @ M + q[:2]) for part in self._parts)
        return P

    def translated(self, offset) -> Polygon:
        """The polygon moved by ``offset = (dx, dy)``."""
        d = np.asarray(offset, dtype=np.float64)
        if d.shape != (2,) or not np.all(np.isfinite(d)):
            raise GeometryError(f"offset (current value: {offset!r}) must be two finite numbers")
        return Polygon._from_clean(self._v + d)

    def convex_parts(self) -> list[Polygon]:
        """Split into convex CCW polygons with disjoint interiors whose union is this one.

        A convex polygon returns ``[self]``.  Non-convex polygons go through ear
        clipping followed by Hertel-Mehlhorn merging (:mod:`polyworld.geometry.decompose`),
        which gives at most ``2 r + 1`` parts for ``r`` reflex vertices.  The result
        is cached.
        """
        if self._parts is None:
            if self._convex:
                self._parts = (self,)
            else:
                from polyworld.geometry.decompose import convex_decomposition

                self._parts = tuple(Polygon._from_clean(V) for V in convex_decomposition(self._v))
        return list(self._parts)

    # ------------------------------------------------------------------ dunder
    def __repr__(self) -> str:
        pts = ", ".join(_fmt(p) for p in self._v[:6])
        more = ", ..." if self.n > 6 else ""
        return f"Polygon([{pts}{more}])"


def as_polygon(shape, name: str = "shape") -> Polygon:
    """Return ``shape`` as a :class:`Polygon` (a Polygon passes through; arrays are wrapped)."""
    return coerce(Polygon, shape, name)


def pack_parts(polygons, name: str = "polygons") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pack the convex parts of ``polygons`` into the flat arrays the kernels read.

    Returns ``(vertices (M, 2) float64, offsets (K + 1,) int64, owner (K,) int64)``,
    all read-only: part ``j`` has the CCW vertices ``vertices[offsets[j]:offsets[j + 1]]``
    and belongs to ``polygons[owner[j]]``; parts follow the polygons' order and each
    polygon's :meth:`Polygon.convex_parts` order.  Items that are not Polygons are
    wrapped (errors name them ``name[i]``).  The one packer of the package: worlds,
    motion, lidar and :class:`polyworld.geometry.batch.PolygonSet` all use it.

    Examples
    --------
    >>> V, off, own = pack_parts([Polygon.box(1, 1), Polygon.regular(3)])
    >>> V.shape, off.tolist(), own.tolist()
    ((7, 2), [0, 4, 7], [0, 1])
    """
    verts, offsets, owner = [], [0], []
    for k, P in enumerate(polygons):
        for part in as_polygon(P, f"{name}[{k}]").convex_parts():
            verts.append(part.vertices)
            offsets.append(offsets[-1] + part.n)
            owner.append(k)
    V = np.ascontiguousarray(np.concatenate(verts, axis=0) if verts else np.zeros((0, 2)), dtype=np.float64)
    off = np.asarray(offsets, dtype=np.int64)
    own = np.asarray(owner, dtype=np.int64)
    for a in (V, off, own):
        a.setflags(write=False)
    return V, off, own


# ---------------------------------------------------------------------- helpers
def _clip(poly: np.ndarray, label: np.ndarray, a: float, b: float, c: float, k: int):
    """Clip a convex CCW polygon by ``a x + b y - c <= 0`` (Sutherland-Hodgman, one line).

    ``label[i]`` names the line carrying the edge from ``poly[i]`` to ``poly[i + 1]``;
    edges created along the clip line get label ``k``.  Returns the clipped polygon
    and its labels (possibly with repeated points, removed by the caller).
    """
    n = poly.shape[0]
    h = poly @ np.array([a, b]) - c
    out, lab = [], []
    for i in range(n):
        j = (i + 1) % n
        hi, hj = h[i], h[j]
        if hi <= 0.0:
            if hj > 0.0 and hi == 0.0:
                out.append(poly[i])  # leaves along the clip line from this very point
                lab.append(k)
            else:
                out.append(poly[i])
                lab.append(label[i])
                if hj > 0.0:  # exits: the boundary continues along the clip line
                    out.append(poly[i] + hi / (hi - hj) * (poly[j] - poly[i]))
                    lab.append(k)
        elif hj < 0.0:  # enters: the boundary continues along this edge
            out.append(poly[i] + hi / (hi - hj) * (poly[j] - poly[i]))
            lab.append(label[i])
    return np.array(out).reshape(-1, 2), np.array(lab, dtype=np.int64)


def _dedupe(V: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Merge cyclically consecutive vertices closer than ``tol``; return kept rows and their indices."""
    keep = []
    for i in range(V.shape[0]):
        if keep and np.hypot(*(V[i] - V[keep[-1]])) <= tol:
            continue
        keep.append(i)
    while len(keep) > 1 and np.hypot(*(V[keep[-1]] - V[keep[0]])) <= tol:
        keep.pop()
    idx = np.array(keep, dtype=np.int64)
    return V[idx], idx


def _clean(vertices) -> tuple[np.ndarray, np.ndarray]:
    """Validate coordinates, merge repeated vertices and drop collinear ones.

    Returns the cleaned vertices and, for each, its index in the input.
    """
    try:
        V = np.array(vertices, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"vertices must be an (n, 2) array of numbers, got {vertices!r}") from exc
    if V.ndim != 2 or V.shape[1] != 2:
        raise GeometryError(f"vertices must have shape (n, 2), got shape {V.shape}")
    bad = np.nonzero(~np.all(np.isfinite(V), axis=1))[0]
    if bad.size:
        i = int(bad[0])
        raise GeometryError(
            f"vertices {bad.tolist()} are not finite (vertex {i} is {_fmt(V[i])}): coordinates must be finite numbers"
        )
    if V.shape[0] < 3:
        raise GeometryError(f"a polygon needs at least three distinct vertices, got {V.shape[0]}")
    tol = REL_EPS * length_scale(V)
    V, idx = _dedupe(V, tol)
    if V.shape[0] < 3:
        raise GeometryError(
            f"a polygon needs at least three distinct vertices, got {V.shape[0]} after merging repeated vertices "
            f"(distinct vertices kept: {idx.tolist()})"
        )
    # Drop collinear vertices (distance from the line through the neighbours below tol),
    # repeating until none is left; a spike (the boundary doubling back) is dropped too.
    changed = True
    while changed and V.shape[0] >= 3:
        changed = False
        n = V.shape[0]
        for i in range(n):
            a, b, c = V[i - 1], V[i], V[(i + 1) % n]
            ac = c - a
            lac = math.hypot(ac[0], ac[1])
            cross = ac[0] * (b[1] - a[1]) - ac[1] * (b[0] - a[0])
            if lac == 0.0 or abs(cross) <= tol * lac:
                V = np.delete(V, i, axis=0)
                idx = np.delete(idx, i)
                changed = True
                break
        if changed:
            V, k = _dedupe(V, tol)
            idx = idx[k]
    if V.shape[0] < 3:
        raise GeometryError(
            "the polygon has zero area: all its vertices lie on one line"
        )
    return V, idx


def _check_simple(V: np.ndarray, index: np.ndarray) -> None:
    """Raise GeometryError if two non-adjacent edges meet (a self-intersecting boundary)."""
    n = V.shape[0]
    if n <= 3:
        return
    tol = REL_EPS * length_scale(V)
    o = V[0]
    W = V - o  # local origin for round-off
    # Bounding-box prefilter, vectorized; exact test on the surviving pairs.
    A = W
    B = np.roll(W, -1, axis=0)
    lo = np.minimum(A, B) - tol
    hi = np.maximum(A, B) + tol
    ov = (lo[:, None, 0] <= hi[None, :, 0]) & (lo[None, :, 0] <= hi[:, None, 0])
    ov &= (lo[:, None, 1] <= hi[None, :, 1]) & (lo[None, :, 1] <= hi[:, None, 1])
    I, J = np.nonzero(np.triu(ov, 2))
    for i, j in zip(I.tolist(), J.tolist()):
        if i == 0 and j == n - 1:
            continue  # adjacent through the closing edge
        if _segments_intersect(A[i], B[i], A[j], B[j], tol):
            e1 = (int(index[i]), int(index[(i + 1) % n]))
            e2 = (int(index[j]), int(index[(j + 1) % n]))
            raise GeometryError(
                f"the boundary intersects itself: edge {e1[0]}-{e1[1]} meets edge {e2[0]}-{e2[1]} "
                f"(input vertex indices); a polygon must be simple"
            )
    # Adjacent edges folding back onto each other are removed as spikes by _clean.
