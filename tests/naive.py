"""Slow, obviously correct reference implementations to test the fast code against.

Nothing here is clever: every function is the definition written out with loops, in
plain Python floats.  Helpers add their references at the end of the file, one section
per area.
"""

from __future__ import annotations

import heapq
import math

import numpy as np


# --------------------------------------------------------------------- 2D basics
def cross(o, a, b) -> float:
    """z of (a - o) x (b - o)."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def convex_hull(points) -> np.ndarray:
    """Andrew's monotone chain; CCW, collinear points dropped, no closing vertex."""
    P = sorted(set(map(tuple, np.asarray(points, dtype=float).tolist())))
    if len(P) <= 2:
        return np.array(P)
    lower, upper = [], []
    for p in P:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(P):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def minkowski_difference(O, R) -> np.ndarray:
    """``O ⊖ R = {o - r}`` of convex vertex sets, as the hull of all vertex differences."""
    O = np.asarray(O, dtype=float)
    R = np.asarray(R, dtype=float)
    return convex_hull([o - r for o in O for r in R])


def polygon_area(V) -> float:
    V = np.asarray(V, dtype=float)
    s = 0.0
    for i in range(len(V)):
        x0, y0 = V[i]
        x1, y1 = V[(i + 1) % len(V)]
        s += x0 * y1 - x1 * y0
    return 0.5 * s


def point_segment_distance(p, a, b) -> float:
    p, a, b = (np.asarray(v, dtype=float) for v in (p, a, b))
    ab = b - a
    L2 = float(ab @ ab)
    t = 0.0 if L2 == 0.0 else min(1.0, max(0.0, float((p - a) @ ab) / L2))
    return float(np.linalg.norm(a + t * ab - p))


def segments_intersect(p1, p2, q1, q2) -> bool:
    """Closed segments meet (exact orientation predicates on floats)."""
    d1, d2 = cross(q1, q2, p1), cross(q1, q2, p2)
    d3, d4 = cross(p1, p2, q1), cross(p1, p2, q2)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True

    def on(a, b, c):
        return cross(a, b, c) == 0 and min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])

    return on(q1, q2, p1) or on(q1, q2, p2) or on(p1, p2, q1) or on(p1, p2, q2)


def segment_segment_distance(p1, p2, q1, q2) -> float:
    if segments_intersect(p1, p2, q1, q2):
        return 0.0
    return min(
        point_segment_distance(p1, q1, q2),
        point_segment_distance(p2, q1, q2),
        point_segment_distance(q1, p1, p2),
        point_segment_distance(q2, p1, p2),
    )


def point_in_polygon(p, V) -> bool:
    """Closed polygon (any simple polygon): on an edge counts as inside."""
    V = np.asarray(V, dtype=float)
    n = len(V)
    for i in range(n):
        if point_segment_distance(p, V[i], V[(i + 1) % n]) == 0.0:
            return True
    inside = False
    x, y = float(p[0]), float(p[1])
    for i in range(n):
        x0, y0 = V[i]
        x1, y1 = V[(i + 1) % n]
        if (y0 > y) != (y1 > y):
            xi = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
            if x < xi:
                inside = not inside
    return inside


def polygons_intersect(A, B) -> bool:
    """Closed simple polygons meet: some edges meet, or one contains a vertex of the other."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    for i in range(len(A)):
        for j in range(len(B)):
            if segments_intersect(A[i], A[(i + 1) % len(A)], B[j], B[(j + 1) % len(B)]):
                return True
    return point_in_polygon(A[0], B) or point_in_polygon(B[0], A)


def polygon_distance(A, B) -> float:
    """Euclidean distance between closed simple polygons (0 when they meet)."""
    if polygons_intersect(A, B):
        return 0.0
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    return min(
        segment_segment_distance(A[i], A[(i + 1) % len(A)], B[j], B[(j + 1) % len(B)])
        for i in range(len(A))
        for j in range(len(B))
    )


def point_polygon_distance(p, V) -> float:
    """Distance from a point to a closed polygon (0 inside)."""
    if point_in_polygon(p, V):
        return 0.0
    V = np.asarray(V, dtype=float)
    return min(point_segment_distance(p, V[i], V[(i + 1) % len(V)]) for i in range(len(V)))


def transform(V, pose) -> np.ndarray:
    x, y, t = pose
    c, s = math.cos(t), math.sin(t)
    V = np.asarray(V, dtype=float)
    return np.column_stack([c * V[:, 0] - s * V[:, 1] + x, s * V[:, 0] + c * V[:, 1] + y])


# --------------------------------------------------------------------- random shapes
def random_convex(rng: np.random.Generator, n: int | None = None, radius: float = 1.0, center=(0.0, 0.0)) -> np.ndarray:
    """A random convex polygon: hull of random points on an ellipse-ish ring (CCW)."""
    while True:
        k = int(n) if n is not None else int(rng.integers(3, 10))
        t = np.sort(rng.uniform(0, 2 * math.pi, k))
        r = radius * rng.uniform(0.5, 1.0, k)
        P = np.column_stack([r * np.cos(t), r * np.sin(t)]) + np.asarray(center, dtype=float)
        H = convex_hull(P)
        if len(H) >= 3 and polygon_area(H) > 1e-3 * radius * radius:
            return H


def random_simple(rng: np.random.Generator, n: int | None = None, radius: float = 1.0, center=(0.0, 0.0)) -> np.ndarray:
    """A random star-shaped (hence simple) polygon, usually non-convex (CCW)."""
    k = int(n) if n is not None else int(rng.integers(4, 12))
    # Sorted angles around the origin give a simple polygon when every angular gap is
    # in (0, pi): each vertex is then visible from the origin (star-shaped).
    t = np.sort(rng.uniform(0, 2 * math.pi, k))
    while True:
        gaps = np.diff(np.concatenate([t, [t[0] + 2 * math.pi]]))
        if gaps.min() >= 1e-2 and gaps.max() < math.pi - 1e-2:
            break
        t = np.sort(rng.uniform(0, 2 * math.pi, k))
    r = radius * rng.uniform(0.3, 1.0, k)
    return np.column_stack([r * np.cos(t), r * np.sin(t)]) + np.asarray(center, dtype=float)


# --------------------------------------------------------------------- decomposition
def clip_convex(P, Q) -> np.ndarray:
    """``P ∩ Q`` of convex CCW polygons: clip P by each edge line of Q (Sutherland-Hodgman)."""
    out = [tuple(map(float, p)) for p in np.asarray(P, dtype=float)]
    Q = np.asarray(Q, dtype=float)
    for j in range(len(Q)):
        a, b = Q[j], Q[(j + 1) % len(Q)]
        inp, out = out, []
        for i in range(len(inp)):
            p, q = inp[i], inp[(i + 1) % len(inp)]
            hp, hq = cross(a, b, p), cross(a, b, q)  # >= 0: left of a->b, inside
            if hp >= 0:
                out.append(p)
            if (hp > 0 > hq) or (hp < 0 < hq):
                t = hp / (hp - hq)
                out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
        if not out:
            break
    return np.array(out, dtype=float).reshape(-1, 2)


def convex_intersection_area(P, Q) -> float:
    """Area of ``P ∩ Q`` for convex CCW polygons (0 when they only touch)."""
    R = clip_convex(P, Q)
    return polygon_area(R) if len(R) >= 3 else 0.0


def count_reflex(V) -> int:
    """Number of vertices of a CCW polygon where the boundary turns right."""
    V = np.asarray(V, dtype=float)
    n = len(V)
    return sum(cross(V[i - 1], V[i], V[(i + 1) % n]) < 0 for i in range(n))


def comb(teeth: int, tooth_width: float = 1.0, gap: float = 1.0, height: float = 3.0) -> np.ndarray:
    """A comb: a base bar 1 high with ``teeth`` teeth pointing up (CCW, 2 (teeth - 1) reflex)."""
    w, g, h = float(tooth_width), float(gap), float(height)
    right = teeth * w + (teeth - 1) * g
    pts = [(0.0, 0.0), (right, 0.0)]
    for i in reversed(range(teeth)):
        x0 = i * (w + g)
        pts += [(x0 + w, 1.0 + h), (x0, 1.0 + h)]
        if i > 0:
            pts += [(x0, 1.0), (x0 - g, 1.0)]
    return np.array(pts)


def star(points: int, r_out: float = 1.0, r_in: float = 0.4, phase: float = 0.0) -> np.ndarray:
    """A star with ``points`` spikes: radii alternating ``r_out``, ``r_in`` (CCW, ``points`` reflex)."""
    t = phase + np.pi * np.arange(2 * points) / points
    r = np.where(np.arange(2 * points) % 2 == 0, r_out, r_in)
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def spiral(turns: float = 2.0, samples_per_turn: int = 24, width: float = 0.1, pitch: float = 0.5) -> np.ndarray:
    """A thick Archimedean spiral band: centre line r = 1 + pitch t / 2 pi, half-width ``width`` (CCW)."""
    t = np.linspace(0.0, 2 * np.pi * turns, int(samples_per_turn * turns) + 1)
    r = 1.0 + pitch * t / (2 * np.pi)
    outer = np.column_stack([(r + width) * np.cos(t), (r + width) * np.sin(t)])
    inner = np.column_stack([(r - width) * np.cos(t), (r - width) * np.sin(t)])
    ring = np.concatenate([inner[::-1], outer])
    return ring[::-1] if polygon_area(ring) < 0 else ring


#: Letter-shaped polygons, CCW.
LETTERS = {
    "L": np.array([(0, 0), (2, 0), (2, 1), (1, 1), (1, 3), (0, 3)], dtype=float),
    "U": np.array([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)], dtype=float),
    "E": np.array(
        [(0, 0), (3, 0), (3, 1), (1, 1), (1, 2), (2, 2), (2, 3), (1, 3), (1, 4), (3, 4), (3, 5), (0, 5)], dtype=float
    ),
}


# --------------------------------------------------------------------- 2D distances (GJK tests)
def polygon_distance_vec(A, B) -> float:
    """``polygon_distance`` written with numpy arrays, same definition, for many pairs.

    Closed simple polygons meet when two edges cross properly, when a vertex lies on
    the other's boundary, or when one contains a vertex of the other; otherwise the
    distance is the least vertex-to-edge distance (a closest pair of disjoint
    polygons always has a vertex at one end).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)

    def vertex_edge(P, Q):  # distances from each vertex of P to each edge of Q
        Q0, Q1 = Q, np.roll(Q, -1, axis=0)
        E = Q1 - Q0
        rel = P[:, None, :] - Q0[None, :, :]
        t = np.clip(np.einsum("kij,ij->ki", rel, E) / np.einsum("ij,ij->i", E, E), 0.0, 1.0)
        return np.hypot(*np.moveaxis(rel - t[..., None] * E[None], -1, 0))

    def orient(o, a, b):
        return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])

    dmin = min(float(vertex_edge(A, B).min()), float(vertex_edge(B, A).min()))
    p1, p2 = A[:, None, :], np.roll(A, -1, axis=0)[:, None, :]
    q1, q2 = B[None, :, :], np.roll(B, -1, axis=0)[None, :, :]
    d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
    d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
    crossing = bool(np.any((d1 * d2 < 0) & (d3 * d4 < 0)))
    if crossing or dmin == 0.0 or point_in_polygon(A[0], B) or point_in_polygon(B[0], A):
        return 0.0
    return dmin


def penetration_depth(A, B) -> float:
    """Depth of overlapping convex polygons: the distance from the origin (inside) to the
    boundary of ``A ⊖ B`` built as the hull of all vertex differences, i.e. the least
    distance from the origin to the lines of the hull's edges."""
    Z = minkowski_difference(A, B)
    best = math.inf
    for i in range(len(Z)):
        a, b = Z[i], Z[(i + 1) % len(Z)]
        e = b - a
        # signed distance of the origin from the edge line, positive inside (CCW hull)
        best = min(best, cross(a, b, (0.0, 0.0)) / math.hypot(e[0], e[1]))
    return best


def support_value(V, d) -> float:
    """``h_V(d) = max_v v . d`` (seed eq. F.11) by brute force."""
    return max(float(v[0] * d[0] + v[1] * d[1]) for v in np.asarray(V, dtype=float))


# --------------------------------------------------------------------- contact / cspace
def is_simple(P) -> bool:
    """No two non-adjacent edges of the closed polygon P meet (exact predicates)."""
    P = np.asarray(P, dtype=float)
    n = len(P)
    return not any(
        segments_intersect(P[i], P[(i + 1) % n], P[j], P[(j + 1) % n])
        for i in range(n)
        for j in range(i + 2, n)
        if not (i == 0 and j == n - 1)
    )


def random_simple_checked(rng: np.random.Generator, **kw) -> np.ndarray:
    """``random_simple`` redrawn until it is simple.

    ``random_simple`` sorts random angles about a centre; when two consecutive
    angles are more than pi apart the centre is not in the kernel and the boundary
    can cross itself (about 5 % of draws), which ``Polygon`` rightly rejects.
    """
    while True:
        P = random_simple(rng, **kw)
        if is_simple(P):
            return P


# --------------------------------------------------------------------- 3D polyhedra
# Brute force over all point triples / pairs of the INPUT points, so nothing here
# depends on a hull: a triangle or segment of points of a set lies in its convex hull,
# and the hull's boundary is covered by such triangles.  Written with numpy
# broadcasting so that ~1,000 pairs stay quick, but each line is the definition.


def _triples(P):
    n = len(P)
    return np.array([(i, j, k) for i in range(n) for j in range(i + 1, n) for k in range(j + 1, n)], dtype=int)


def _pairs(P):
    n = len(P)
    return np.array([(i, j) for i in range(n) for j in range(i + 1, n)], dtype=int)


def point_segment_distance_3d(p, a, b) -> np.ndarray:
    """Distance from points ``p`` to closed segments ``ab`` (broadcasting over leading axes)."""
    p, a, b = (np.asarray(x, dtype=float) for x in (p, a, b))
    ab = b - a
    L2 = np.sum(ab * ab, axis=-1)
    t = np.where(L2 > 0, np.sum((p - a) * ab, axis=-1) / np.where(L2 > 0, L2, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def point_triangle_distance_3d(p, a, b, c) -> np.ndarray:
    """Distance from points to closed triangles: the plane distance when the foot of the
    perpendicular is inside (all three edge tests), never more than the nearest edge."""
    p, a, b, c = (np.asarray(x, dtype=float) for x in (p, a, b, c))
    n = np.cross(b - a, c - a)
    nn = np.sum(n * n, axis=-1)
    safe = np.where(nn > 0, nn, 1.0)
    h = np.sum((p - a) * n, axis=-1) / safe
    q = p - h[..., None] * n
    inside = (
        (nn > 0)
        & (np.sum(np.cross(b - a, q - a) * n, axis=-1) >= 0)
        & (np.sum(np.cross(c - b, q - b) * n, axis=-1) >= 0)
        & (np.sum(np.cross(a - c, q - c) * n, axis=-1) >= 0)
    )
    plane = np.abs(h) * np.sqrt(nn)
    edges = np.minimum(
        np.minimum(point_segment_distance_3d(p, a, b), point_segment_distance_3d(p, b, c)),
        point_segment_distance_3d(p, c, a),
    )
    return np.where(inside, np.minimum(plane, edges), edges)


def segment_segment_distance_3d(p1, p2, q1, q2) -> np.ndarray:
    """Distance between closed segments: the least of the four endpoint-to-segment
    distances and, for non-parallel segments, the interior stationary point of
    ``|p1 + s d1 - q1 - t d2|^2`` when it has ``0 <= s, t <= 1``."""
    p1, p2, q1, q2 = (np.asarray(x, dtype=float) for x in (p1, p2, q1, q2))
    d1, d2, r = p2 - p1, q2 - q1, p1 - q1
    a = np.sum(d1 * d1, -1)
    b = np.sum(d1 * d2, -1)
    c = np.sum(d2 * d2, -1)
    e = np.sum(d1 * r, -1)
    f = np.sum(d2 * r, -1)
    det = a * c - b * b
    ok = det > 1e-14 * np.maximum(a * c, 1e-300)
    sd = np.where(ok, det, 1.0)
    s = (b * f - c * e) / sd
    t = (a * f - b * e) / sd
    ok &= (s >= 0) & (s <= 1) & (t >= 0) & (t <= 1)
    interior = np.linalg.norm(r + s[..., None] * d1 - t[..., None] * d2, axis=-1)
    ends = np.minimum.reduce(
        [
            point_segment_distance_3d(p1, q1, q2),
            point_segment_distance_3d(p2, q1, q2),
            point_segment_distance_3d(q1, p1, p2),
            point_segment_distance_3d(q2, p1, p2),
        ]
    )
    return np.where(ok, np.minimum(interior, ends), ends)


def hull_distance_3d(PA, PB) -> float:
    """Distance between the convex hulls of two point sets that do NOT intersect:
    the least vertex-triangle and segment-segment distance over all triangles and
    segments of input points (closest points of disjoint polytopes lie on boundary
    faces, whose pieces are such triangles; their distance is a vertex-triangle or an
    edge-edge distance)."""
    PA = np.asarray(PA, dtype=float)
    PB = np.asarray(PB, dtype=float)
    best = np.inf
    for P, Q in ((PA, PB), (PB, PA)):
        T = Q[_triples(Q)]
        d = point_triangle_distance_3d(P[:, None, :], T[None, :, 0], T[None, :, 1], T[None, :, 2])
        best = min(best, float(d.min()))
    SA = PA[_pairs(PA)]
    SB = PB[_pairs(PB)]
    d = segment_segment_distance_3d(SA[:, None, 0], SA[:, None, 1], SB[None, :, 0], SB[None, :, 1])
    return min(best, float(d.min()))


def sat_axes_3d(PA, PB) -> np.ndarray:
    """Unit candidate separating axes: normals of all point triples of each set and
    cross products of all point-pair directions of A with those of B (a superset of
    the face normals and edge-edge crosses of the two hulls)."""
    axes = []
    for P in (PA, PB):
        T = P[_triples(P)]
        axes.append(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]))
    DA = np.diff(PA[_pairs(PA)], axis=1)[:, 0]
    DB = np.diff(PB[_pairs(PB)], axis=1)[:, 0]
    axes.append(np.cross(DA[:, None, :], DB[None, :, :]).reshape(-1, 3))
    X = np.concatenate(axes)
    L = np.linalg.norm(X, axis=1)
    keep = L > 1e-9 * max(1.0, float(L.max()))
    return X[keep] / L[keep][:, None]


def sat_overlap_3d(PA, PB) -> float:
    """Separating-axis test of two convex hulls, exact for convex polyhedra.

    Returns the least overlap ``min(max_A u - min_B u, max_B u - min_A u)`` over the
    candidate axes ``u`` of :func:`sat_axes_3d`: negative when the hulls are
    separated (some axis separates them), otherwise the penetration depth (the
    shortest translation separating them, attained along a facet normal of the
    Minkowski difference, which is a face normal or an edge-edge cross product).
    """
    PA = np.asarray(PA, dtype=float)
    PB = np.asarray(PB, dtype=float)
    U = sat_axes_3d(PA, PB)
    a = PA @ U.T
    b = PB @ U.T
    ov = np.minimum(a.max(0) - b.min(0), b.max(0) - a.min(0))
    return float(ov.min())


def hull_planes_3d(P, tol: float) -> np.ndarray:
    """Face planes ``(nx, ny, nz, c)`` of the hull of ``P`` by brute force: the plane of
    every non-degenerate point triple with all points on its inner side within
    ``tol``, oriented outward; duplicates (same plane within tol) merged."""
    P = np.asarray(P, dtype=float)
    o = P[0]
    Q = P - o  # local origin, for round-off at large coordinates
    T = Q[_triples(Q)]
    N = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    L = np.linalg.norm(N, axis=1)
    ok = L > 1e-12 * max(1e-300, float(L.max()))
    N = N[ok] / L[ok][:, None]
    c = np.sum(N * T[ok, 0], axis=1)
    D = Q @ N.T - c  # (points, planes)
    out = []
    for k in range(N.shape[0]):
        for sgn in (1.0, -1.0):
            if np.all(sgn * D[:, k] <= tol):
                row = np.concatenate([sgn * N[k], [sgn * (c[k] + N[k] @ o)]])
                if not any(np.allclose(row, r, atol=1e3 * tol) for r in out):
                    out.append(row)
    return np.array(out).reshape(-1, 4)


def hull_vertices_3d(P, tol: float) -> np.ndarray:
    """Indices of the extreme points of ``P``: those on three or more hull planes
    (one copy of repeated points: the first)."""
    P = np.asarray(P, dtype=float)
    H = hull_planes_3d(P, tol)
    on = np.abs(P @ H[:, :3].T - H[:, 3]) <= tol
    idx = []
    for i in np.nonzero(on.sum(1) >= 3)[0]:
        if not any(np.linalg.norm(P[i] - P[j]) <= tol for j in idx):
            idx.append(int(i))
    return np.array(idx, dtype=int)


def in_planes_3d(p, H, tol: float) -> np.ndarray:
    """Whether points lie in the intersection of the half-spaces ``n . x - c <= tol``."""
    p = np.atleast_2d(np.asarray(p, dtype=float))
    return np.all(p @ H[:, :3].T - H[:, 3] <= tol, axis=1)


def random_rotation_3d(rng: np.random.Generator) -> np.ndarray:
    """A random proper rotation (QR of a Gaussian matrix, signs fixed, det +1)."""
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    if np.linalg.det(Q) < 0:
        Q[:, 0] = -Q[:, 0]
    return Q


def random_convex_points_3d(rng: np.random.Generator, n: int | None = None, radius: float = 1.0, center=(0.0, 0.0, 0.0)):
    """Random points on a random ellipsoid-ish shell (so most are hull vertices)."""
    k = int(n) if n is not None else int(rng.integers(4, 11))
    while True:
        d = rng.normal(size=(k, 3))
        d /= np.linalg.norm(d, axis=1)[:, None]
        P = d * rng.uniform(0.3, 1.0, 3) * radius * rng.uniform(0.7, 1.0, (k, 1)) + np.asarray(center, dtype=float)
        M = P - P.mean(0)
        if abs(np.linalg.det(M.T @ M)) > 1e-6 * radius**6:
            return P


def robot_collides(world, q) -> bool:
    """The robot of ``world`` (a polyworld World) at pose q meets an obstacle or a wall, or leaves the bounds."""
    R = world.robot.radius
    xmin, ymin, xmax, ymax = world.bounds
    for part in world.robot.convex_parts():
        V = transform(part.vertices, q)
        if V[:, 0].min() < xmin or V[:, 0].max() > xmax or V[:, 1].min() < ymin or V[:, 1].max() > ymax:
            return True
        for O in world.all_obstacles:
            x0, y0, x1, y1 = O.bounds
            if q[0] + R < x0 or q[0] - R > x1 or q[1] + R < y0 or q[1] - R > y1:
                continue
            if polygons_intersect(V, O.vertices):
                return True
    return False


# --------------------------------------------------------------------- egocentric images
def convex_value(V, p) -> float:
    """``max_i n_i . (p - v_i)`` over the edges of the CCW convex polygon V (unit outward normals n_i).

    ``<= 0`` exactly when p lies in the closed polygon; near the boundary it is the
    signed distance to the nearest edge line.
    """
    worst = -math.inf
    for i in range(len(V)):
        ax, ay = float(V[i][0]), float(V[i][1])
        bx, by = float(V[(i + 1) % len(V)][0]), float(V[(i + 1) % len(V)][1])
        ex, ey = bx - ax, by - ay
        L = math.hypot(ex, ey)
        worst = max(worst, (ey * (p[0] - ax) - ex * (p[1] - ay)) / L)
    return worst


def egocentric_image(world, pose, goal, n, extent, success_radius, band):
    """The image observation of NavigateEnv, pixel by pixel, and the pixels in doubt.

    Every pixel centre is placed in the world (robot frame ``u`` forward, ``v`` left,
    ``u_r = h - (r + 1/2) p``, ``v_k = h - (k + 1/2) p``) and tested: channel 0 is set
    when it lies in a convex part of any obstacle or wall, or beyond the walls (outside
    the bounds grown by the wall thickness); channel 1 is 255 within ``success_radius``
    of the goal and, when the goal lies outside the window, 128 within it of the point
    where the segment from the robot to the goal leaves the window; channel 2 is set in
    the robot's footprint.  Returns ``(image, doubt)``: ``doubt[r, k, c]`` is True where
    the centre lies within ``band`` of a boundary of that channel (either answer is
    right there).
    """
    from polyworld.sim.world import WALL_THICKNESS

    x, y, th = (float(v) for v in pose)
    gx, gy = (float(v) for v in goal)
    h = 0.5 * extent
    p = extent / n
    c, s = math.cos(th), math.sin(th)
    img = np.zeros((n, n, 3), dtype=np.uint8)
    doubt = np.zeros((n, n, 3), dtype=bool)
    parts = [part.vertices for O in world.all_obstacles for part in O.convex_parts()]
    rparts = [part.vertices for part in world.robot.convex_parts()]
    xmin, ymin, xmax, ymax = world.bounds
    T = WALL_THICKNESS
    ex, ey = gx - x, gy - y
    gu, gv = c * ex + s * ey, -s * ex + c * ey
    m = max(abs(gu), abs(gv))
    marker = (gu * h / m, gv * h / m) if m > h else None
    for r in range(n):
        u = h - (r + 0.5) * p
        for k in range(n):
            v = h - (k + 0.5) * p
            P = (x + c * u - s * v, y + s * u + c * v)
            val = min((convex_value(V, P) for V in parts), default=math.inf)
            beyond = P[0] < xmin - T or P[0] > xmax + T or P[1] < ymin - T or P[1] > ymax + T
            img[r, k, 0] = 255 if (val <= 0.0 or beyond) else 0
            doubt[r, k, 0] = abs(val) <= band
            dg = math.hypot(u - gu, v - gv) - success_radius
            dm = math.inf if marker is None else math.hypot(u - marker[0], v - marker[1]) - success_radius
            img[r, k, 1] = 255 if dg <= 0.0 else (128 if dm <= 0.0 else 0)
            doubt[r, k, 1] = abs(dg) <= band or abs(dm) <= band
            val = min(convex_value(V, (u, v)) for V in rparts)
            img[r, k, 2] = 255 if val <= 0.0 else 0
            doubt[r, k, 2] = abs(val) <= band
    return img, doubt


# --------------------------------------------------------------------- world generation
def place_circles(rng, n, lo, hi, gap, b, tries):
    """``polyworld.sim.world._place_circles`` by its definition: each new circle tested against every placed one."""
    out = []
    for _k in range(n):
        r = 0.5 * rng.uniform(lo, hi)
        m = r + gap
        if b[2] - b[0] < 2 * m or b[3] - b[1] < 2 * m:
            return out
        for _ in range(tries):
            cx = rng.uniform(b[0] + m, b[2] - m)
            cy = rng.uniform(b[1] + m, b[3] - m)
            if all(math.hypot(cx - x, cy - y) >= r + q + gap for x, y, q in out):
                out.append((cx, cy, r))
                break
        else:
            return out
    return out


# --------------------------------------------------------------------- level doors
def _door_cell(cells, x, y) -> int:
    """The flat cell ``i * n + j`` of a CellGraph that holds ``(x, y)``, clamped to the grid."""
    n = cells.n
    i = min(n - 1, max(0, math.floor((x - cells.x0) / cells.pitch)))
    j = min(n - 1, max(0, math.floor((y - cells.y0) / cells.pitch)))
    return i * n + j


def door_distance(cells, p, g) -> float:
    """polyworld.sim.families.door_distance by Dijkstra (heapq) from p to g over straight segments, each inside one
    cell of ``cells`` (a CellGraph): p to the doors of its cell, a door to the doors sharing a cell with it, the
    goal's cell's doors to g, and p to g when they share a cell."""
    cp, cg = _door_cell(cells, *p), _door_cell(cells, *g)
    pts = [tuple(p)] + [tuple(d) for d in cells.doors] + [tuple(g)]
    goal = len(pts) - 1
    of = [{cp}] + [set(map(int, j)) for j in cells.joins] + [{cg}]
    dist = [math.inf] * len(pts)
    dist[0] = 0.0
    heap = [(0.0, 0)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        if u == goal:
            return d
        for v in range(len(pts)):
            if v != u and of[u] & of[v]:
                nd = d + math.dist(pts[u], pts[v])
                if nd < dist[v]:
                    dist[v] = nd
                    heapq.heappush(heap, (nd, v))
    return math.inf
