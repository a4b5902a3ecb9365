"""Slow, obviously correct reference implementations to test the fast code against.

Nothing here is clever: every function is the definition written out with loops, in
plain Python floats.  Helpers add their references at the end of the file, one section
per area.
"""

from __future__ import annotations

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
    t = np.sort(rng.uniform(0, 2 * math.pi, k))
    while np.any(np.diff(np.concatenate([t, [t[0] + 2 * math.pi]])) < 1e-2):
        t = np.sort(rng.uniform(0, 2 * math.pi, k))
    r = radius * rng.uniform(0.3, 1.0, k)
    return np.column_stack([r * np.cos(t), r * np.sin(t)]) + np.asarray(center, dtype=float)
