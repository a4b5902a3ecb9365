"""Tests of the star algorithm (seed F.3) and the SE(2) slices (seed F.4)."""

from __future__ import annotations

import math

import naive
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from polyworld import GeometryError, Polygon, cobstacle, cobstacle_slices, contacts, intersects
from polyworld.geometry.cspace import _star, _star_slices, cobstacle_parts


def rot(V, t):
    return naive.transform(V, (0.0, 0.0, t))


def assert_same_polygon(P, V, atol=1e-9):
    """P (Polygon) has exactly the vertices V (any start), CCW, up to atol."""
    V = np.asarray(V, dtype=float)
    W = P.vertices
    assert W.shape == V.shape, (W.tolist(), V.tolist())
    k = int(np.argmin(np.hypot(*(V - W[0]).T)))
    np.testing.assert_allclose(np.roll(V, -k, axis=0), W, atol=atol, rtol=0)


def assert_strictly_convex(V):
    """CCW with every turn strictly left: no repeated or collinear vertex."""
    a = V - np.roll(V, 1, axis=0)
    b = np.roll(V, -1, axis=0) - V
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    assert np.all(cross > 0), cross


def random_case(rng, spread=1.6):
    R = naive.random_convex(rng)
    O = naive.random_convex(rng, radius=rng.uniform(0.3, 1.5), center=rng.uniform(-spread, spread, 2))
    return R, O, float(rng.uniform(-math.pi, math.pi))


# ---------------------------------------------------------------------- against the reference
def test_star_matches_minkowski_reference():
    rng = np.random.default_rng(21)
    for _ in range(1200):
        R, O, t = random_case(rng)
        CO = cobstacle(R, O, t)
        ref = naive.minkowski_difference(O, rot(R, t))  # hull of all o - r
        assert_same_polygon(CO, ref)
        assert abs(CO.area - naive.polygon_area(ref)) <= 1e-12 * max(1.0, CO.area)
        assert len(CO) <= len(R) + len(O)
        assert_strictly_convex(CO.vertices)


def test_star_kernel_direct_and_vertices_are_differences():
    """Every vertex is exactly some o_j - r_i(0, 0, theta) (seed F.3), not accumulated."""
    rng = np.random.default_rng(22)
    for _ in range(200):
        R, O, t = random_case(rng)
        Rv = rot(R, t)
        out = np.empty((len(R) + len(O), 2))
        k = _star(Rv, O, out)
        D = {tuple(o - r) for o in O for r in Rv}
        assert all(tuple(v) in D for v in out[:k])
        # starts at the lowest, then leftmost vertex
        lo = np.lexsort((out[:k, 0], out[:k, 1]))[0]
        assert lo == 0


def test_membership_consistency_random_points():
    """(x, y) in CO(theta)  <=>  intersects(R, O, (x, y, theta))  <=>  naive."""
    rng = np.random.default_rng(23)
    for _ in range(150):
        R, O, t = random_case(rng)
        CO = cobstacle(R, O, t)
        Rp, Op = Polygon(R), Polygon(O)
        lo, hi = np.array(CO.bounds[:2]) - 0.3, np.array(CO.bounds[2:]) + 0.3
        P = rng.uniform(lo, hi, (20, 2))
        inside = CO.contains(P)
        for p, ins in zip(P, inside):
            q = (p[0], p[1], t)
            assert intersects(Rp, Op, q) == ins
            assert naive.polygons_intersect(naive.transform(R, q), O) == ins
        assert inside.any() and not inside.all()


def test_boundary_points_are_touching():
    """On CO's boundary the shapes touch (counts as intersecting); 1e-7 outside they do not."""
    rng = np.random.default_rng(24)
    for _ in range(150):
        R, O, t = random_case(rng)
        R, O = Polygon(R), Polygon(O)
        CO = cobstacle(R, O, t)
        V, N = CO.vertices, CO.normals
        Vn = np.roll(V, -1, axis=0)
        for i in range(len(V)):
            for p in (V[i], 0.5 * (V[i] + Vn[i]), 0.9 * V[i] + 0.1 * Vn[i]):
                assert intersects(R, O, (p[0], p[1], t)), "touching counts"
                assert CO.contains(p)
                out = p + 1e-7 * N[i]
                assert not intersects(R, O, (out[0], out[1], t))
                assert not CO.contains(out)
                u = CO.centroid - p
                inn = p + 1e-7 * u / np.hypot(*u)
                assert intersects(R, O, (inn[0], inn[1], t))


def test_contact_halfplanes_give_the_same_polygon():
    """Polygon.from_halfplanes of the contact half-spaces (F.4, F.6) is the star polygon."""
    rng = np.random.default_rng(25)
    for _ in range(300):
        R, O, t = random_case(rng)
        H = [c.halfspace for c in contacts(R, O, t)]
        assert len(H) == len(cobstacle(R, O, t))  # one contact per edge of CO (no parallel edges)
        assert_same_polygon(Polygon.from_halfplanes(H), cobstacle(R, O, t).vertices, atol=1e-8)
    # With parallel edges: repeated rows, same box.
    sq = Polygon.box(1, 1)
    ob = Polygon.box(2, 1, center=(3, 0))
    H = [c.halfspace for c in contacts(sq, ob, 0.0)]
    assert_same_polygon(Polygon.from_halfplanes(H), cobstacle(sq, ob, 0.0).vertices)


def test_swap_is_point_reflection():
    """With both in the world frame, O ⊖ R = -(R ⊖ O)."""
    rng = np.random.default_rng(26)
    for _ in range(100):
        R, O, _ = random_case(rng)
        A = cobstacle(R, O)
        B = cobstacle(O, R)
        assert_same_polygon(A, -B.vertices, atol=1e-12)


ipoints = st.lists(st.tuples(st.integers(-4, 4), st.integers(-4, 4)), min_size=3, max_size=9)


@given(ipoints, ipoints, st.sampled_from([0.0, math.pi / 2, math.pi, -math.pi / 2]))
def test_star_integer_shapes_exact(A, B, theta):
    """Small integer shapes: many parallel and collinear edges, every difference exact.

    At multiples of pi/2 the rotation is exact up to 6e-17 terms, and the star
    polygon must equal the reference hull (collinear points dropped) vertex for vertex.
    """
    R = naive.convex_hull(A)
    O = naive.convex_hull(B)
    if len(R) < 3 or len(O) < 3 or naive.polygon_area(R) <= 0 or naive.polygon_area(O) <= 0:
        return
    CO = cobstacle(R, O, theta)
    ref = naive.convex_hull(np.round(naive.minkowski_difference(O, rot(R, theta)), 9))
    assert_same_polygon(CO, ref, atol=1e-9)
    assert_strictly_convex(CO.vertices)
    assert intersects(Polygon(R), Polygon(O), (*ref[0], theta))  # a vertex of CO: touching


# ---------------------------------------------------------------------- degenerate geometry
@pytest.mark.parametrize("theta", [0.0, math.pi / 2, math.pi, -math.pi / 2, 2 * math.pi])
def test_parallel_edges_box_box(theta):
    """Parallel normals (within ANGLE_EPS): one edge each, 4 edges, no collinear vertex."""
    sq = Polygon.box(1, 2)
    ob = Polygon.box(3, 1, center=(5, -1))
    CO = cobstacle(sq, ob, theta)
    assert len(CO) == 4
    assert_strictly_convex(CO.vertices)
    w, h = (1, 2) if abs(math.sin(theta)) < 0.5 else (2, 1)
    np.testing.assert_allclose(CO.bounds, (5 - 1.5 - w / 2, -1 - 0.5 - h / 2, 5 + 1.5 + w / 2, -1 + 0.5 + h / 2), atol=1e-12)
    np.testing.assert_allclose(CO.area, (3 + w) * (1 + h), rtol=1e-12)


def test_parallel_edges_general():
    """O = c - Rot(t) R: every obstacle normal is a negated robot normal, all edges pair up."""
    rng = np.random.default_rng(27)
    for _ in range(100):
        R = naive.random_convex(rng)
        t = float(rng.uniform(-3, 3))
        c = rng.uniform(-2, 2, 2)
        Rv = rot(R, t)
        CO = cobstacle(R, c - Rv, t)  # = c - 2 Rot(t) R, with len(R) vertices
        assert len(CO) == len(R)
        assert_strictly_convex(CO.vertices)
        assert_same_polygon(CO, c - 2 * Rv, atol=1e-12)


def test_nearly_parallel_edges_far_away_stay_strictly_convex():
    """Edges 1e-11 rad from parallel at 1e6: no vertex may turn the wrong way under round-off."""
    rng = np.random.default_rng(31)
    for _ in range(200):
        R = naive.random_convex(rng)
        t = float(rng.uniform(-3, 3))
        c = np.array([1e6, 1e6]) + rng.uniform(-1, 1, 2)
        O = c - rot(R, t + rng.choice([5e-12, 2e-11, 1e-10]))  # almost -Rot(t) R
        CO = cobstacle(R, O, t)
        assert CO.is_convex
        assert_strictly_convex(CO.vertices - CO.vertices[0])
        assert len(CO) <= 2 * len(R)
        assert Polygon(CO.vertices).n == CO.n  # the full constructor keeps every vertex
        np.testing.assert_allclose(CO.area, 4 * naive.polygon_area(R), rtol=1e-6)


def test_parallel_first_and_last_edge_merge():
    """The start is the exact lowest vertex; a bottom edge tilted by 1e-14 is still one edge."""
    sq = Polygon.box(1, 1)
    tilted = Polygon([(0.0, 1e-14), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])  # lowest vertex: (1, 0)
    CO = cobstacle(sq, tilted, 0.0)
    assert len(CO) == 4
    assert_strictly_convex(CO.vertices)
    np.testing.assert_allclose(CO.area, 4.0, rtol=1e-12)
    mirrored = Polygon([(0.0, 0.0), (1.0, 1e-14), (1.0, 1.0), (0.0, 1.0)])
    assert len(cobstacle(sq, mirrored, 0.0)) == 4


def test_rotated_square_octagon():
    S = cobstacle(Polygon.box(1, 1), Polygon.box(1, 1), math.pi / 4)
    assert len(S) == 8
    np.testing.assert_allclose(S.area, 2 + 2 * math.sqrt(2), rtol=1e-12)


def test_touching_vertex_and_edge():
    """Configurations at CO's vertices are vertex-vertex contacts; on edges, vertex-edge."""
    tri = Polygon([(0, 0), (1, 0), (0, 1)])
    ob = Polygon([(2, 0), (3, 0), (3, 1)])
    CO = cobstacle(tri, ob, 0.0)
    for v in CO.vertices:
        placed = naive.transform(tri.vertices, (v[0], v[1], 0.0))
        assert naive.polygon_distance(placed, ob.vertices) == 0.0
        assert intersects(tri, ob, (v[0], v[1], 0.0))
    # (2 - 1, 0): the triangle's right corner on the obstacle's left corner
    assert CO.contains((1.0, 0.0)) and intersects(tri, ob, (1.0, 0.0, 0.0))
    assert not CO.contains((1.0 - 1e-9, -1e-9))


def test_short_edge_and_far_coordinates():
    rng = np.random.default_rng(28)
    sliver = np.array([(0.0, 0.0), (1e-3, 0.0), (0.5, 0.4)])  # one edge 1e-3 long
    for _ in range(200):
        O = naive.random_convex(rng, center=rng.uniform(-1, 1, 2))
        t = float(rng.uniform(-3, 3))
        near = cobstacle(sliver, O, t)
        assert_same_polygon(near, naive.minkowski_difference(O, rot(sliver, t)), atol=1e-12)
        assert_strictly_convex(near.vertices)
        d = np.array([1e6, -1e6])
        far = cobstacle(sliver, O + d, t)
        # At 1e6 a vertex within REL_EPS * 1e6 = 1e-6 of its neighbours' chord counts as
        # collinear (constants.REL_EPS) and is dropped, as Polygon itself would drop it:
        # compare with the reference cleaned by Polygon, and the area with the near slice.
        ref = Polygon(naive.minkowski_difference(O + d, rot(sliver, t)))
        assert_same_polygon(far, ref.vertices, atol=1e-9)
        assert len(near) - 1 <= len(far) <= len(near)
        np.testing.assert_allclose(far.area, near.area, rtol=1e-6)
        assert far.is_convex


def test_repeated_and_collinear_input_vertices():
    messy = [(0, 0), (0.5, 0), (1, 0), (1, 0), (1, 1), (0.5, 1), (0, 1), (0, 1 - 1e-15)]
    CO = cobstacle(messy, Polygon.box(1, 1, center=(3, 3)), 0.0)
    assert len(CO) == 4
    np.testing.assert_allclose(CO.area, 4.0)


# ---------------------------------------------------------------------- non-convex and slices
@pytest.mark.slow
def test_nonconvex_parts_membership_random():
    """(x, y) in some part  <=>  the placed non-convex shapes meet (naive)."""
    rng = np.random.default_rng(29)
    for _ in range(60):
        A = Polygon(naive.random_simple_checked(rng))
        B = Polygon(naive.random_simple_checked(rng, center=rng.uniform(-1.0, 1.0, 2)))
        t = float(rng.uniform(-math.pi, math.pi))
        parts = cobstacle_parts(A, B, t)
        assert all(P.is_convex for P in parts)
        pts = rng.uniform(-2.5, 2.5, (20, 2))
        for p in pts:
            want = naive.polygons_intersect(naive.transform(A.vertices, (p[0], p[1], t)), B.vertices)
            assert any(P.contains(p) for P in parts) == want
            assert intersects(A, B, (p[0], p[1], t)) == want


def test_nonconvex_parts_small():
    L = Polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    sq = Polygon.box(0.5, 0.5)
    parts = cobstacle_parts(sq, L, 0.0)
    inside = lambda p: any(P.contains(p) for P in parts)  # noqa: E731
    assert inside((1.5, 1.25)) and inside((1.25, 1.5)) and inside((-0.25, -0.25))
    assert not inside((1.6, 1.6))
    assert inside((1.25, 1.25))  # the robot's corner at the L's reflex corner (touching)
    assert not inside((1.25 + 1e-9, 1.25 + 1e-9))
    assert cobstacle_parts(sq, Polygon.box(1, 1), 0.3)[0] == cobstacle(sq, Polygon.box(1, 1), 0.3)


def test_slices_match_single_calls():
    rng = np.random.default_rng(30)
    R, O, _ = random_case(rng)
    T = np.linspace(-math.pi, math.pi, 37)
    S = cobstacle_slices(R, O, T)
    assert len(S) == 37
    for P, t in zip(S, T):
        assert_same_polygon(P, cobstacle(R, O, t).vertices, atol=1e-12)
    # the kernel directly
    out = np.empty((3, len(R) + len(O), 2))
    counts = np.empty(3, dtype=np.int64)
    _star_slices(R, O, np.cos(T[:3]), np.sin(T[:3]), out, counts)
    assert_same_polygon(S[1], out[1, : counts[1]], atol=1e-12)
    # a scalar theta gives one slice, no theta none
    assert len(cobstacle_slices(R, O, 0.5)) == 1
    assert cobstacle_slices(R, O, []) == []


def test_slices_nonconvex_give_parts():
    L = Polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    S = cobstacle_slices(Polygon.box(0.5, 0.5), L, [0.0, 1.0])
    assert len(S) == 2 and all(isinstance(s, list) and len(s) == 2 for s in S)


# ---------------------------------------------------------------------- bad input
def test_bad_input():
    L = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
    tri = [(0, 0), (1, 0), (0, 1)]
    with pytest.raises(GeometryError, match="obstacle is not convex.*cobstacle_parts"):
        cobstacle(tri, L)
    with pytest.raises(GeometryError, match="robot is not convex.*cobstacle_parts"):
        cobstacle(L, tri)
    with pytest.raises(GeometryError, match=r"theta \(current value: nan\) must be a finite number"):
        cobstacle(tri, tri, math.nan)
    with pytest.raises(GeometryError, match=r"theta \(current value: inf\) must be a finite number"):
        cobstacle_parts(tri, tri, math.inf)
    with pytest.raises(GeometryError, match=r"thetas \[1\] \(values \[nan\]\) must be finite"):
        cobstacle_slices(tri, tri, [0.0, math.nan])
    with pytest.raises(GeometryError, match="1-D"):
        cobstacle_slices(tri, tri, [[0.0, 1.0]])
    with pytest.raises(GeometryError, match="thetas"):
        cobstacle_slices(tri, tri, ["a"])
    with pytest.raises(GeometryError, match="robot"):
        cobstacle([(0, 0), (1, 1), (2, 2)], tri)
