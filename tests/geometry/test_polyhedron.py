"""Tests of polyworld.geometry.polyhedron: the 3D hull, GJK distance and EPA depth (seed F.5).

References are the brute-force functions of the "3D polyhedra" section of
tests/naive.py, which never use a hull: all point triples and pairs of the input.
"""

from __future__ import annotations

import itertools
import math
import pickle

import naive
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import polyworld as pw
from polyworld.constants import HULL_REL_EPS, length_scale
from polyworld.errors import GeometryError
from polyworld.geometry.polyhedron import (
    Polyhedron,
    _gjk3d,
    _signed3d,
    closest_points3d,
    distance3d,
    signed_distance3d,
)
from polyworld.results import Status

# Every test here runs the 3D kernels, whose first compile on a cold cache takes about
# 20 s: one xdist group, so that one worker compiles them (make test runs --dist loadgroup).
pytestmark = pytest.mark.xdist_group("kernels3d")

CUBE = np.array([(x, y, z) for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)])
I3 = np.eye(3)


def rot_z(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# ============================================================================ hull checks
def check_hull(P: Polyhedron, points, vol_ref=None):
    """Validate a hull against the brute-force references of tests/naive.py."""
    pts = np.asarray(points, dtype=float)
    tol = HULL_REL_EPS * length_scale(pts)
    V, F = P.vertices, P.faces
    # closed, consistently oriented triangle mesh: every directed edge once, its reverse once
    directed = [(int(a), int(b)) for f in F for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))]
    assert len(set(directed)) == len(directed)
    assert all((b, a) in set(directed) for a, b in directed)
    assert len(V) - len(directed) // 2 + len(F) == 2  # Euler
    assert sorted(set(F.ravel().tolist())) == list(range(len(V)))
    # every face plane has every input point on its inner side, outward normals
    D = pts @ P.face_normals.T - P.face_offsets
    assert D.max() <= 10 * tol
    assert np.all(P.centroid @ P.face_normals.T - P.face_offsets < 0)
    Dh = pts @ P.halfspaces[:, :3].T - P.halfspaces[:, 3]
    assert Dh.max() <= 10 * tol
    # every input point is inside; vertices are input points and exactly the naive extreme points
    assert np.all(P.contains(pts))
    for v in V:
        assert np.min(np.linalg.norm(pts - v, axis=1)) == 0.0
    if len(pts) <= 40:
        ext = naive.hull_vertices_3d(pts, tol)
        assert len(ext) == len(V)
        for i in ext:
            assert np.min(np.linalg.norm(V - pts[i], axis=1)) <= 10 * tol
        H = naive.hull_planes_3d(pts, tol)
        assert len(H) == len(P.halfspaces)
    if vol_ref is not None:
        assert P.volume == pytest.approx(vol_ref, rel=1e-9, abs=1e-12)
    assert P.volume > 0


def test_cube_with_face_centres_edge_midpoints_and_duplicates():
    centres = [(0.5, 0.5, 0), (0.5, 0.5, 1), (0, 0.5, 0.5), (1, 0.5, 0.5), (0.5, 0, 0.5), (0.5, 1, 0.5)]
    mids = [(0.5, 0, 0), (0, 0.5, 1), (1, 1, 0.5)]
    pts = np.array(centres + mids + CUBE.tolist() + CUBE[:3].tolist() + [(0.5, 0.5, 0.5)])
    rng = np.random.default_rng(1)
    for _ in range(5):
        rng.shuffle(pts)
        P = Polyhedron(pts)
        assert len(P.vertices) == 8 and len(P.faces) == 12
        assert len(P.halfspaces) == 6 and len(P.edges) == 12
        assert P.volume == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(P.centroid, [0.5, 0.5, 0.5], atol=1e-14)
        check_hull(P, pts, 1.0)


def test_cube_faces_with_grids_of_coplanar_points():
    g = np.linspace(0, 1, 5)
    pts = []
    for a, b in itertools.product(g, g):
        for fixed in (0.0, 1.0):
            pts += [(fixed, a, b), (a, fixed, b), (a, b, fixed)]
    pts = np.array(pts)
    P = Polyhedron(pts)
    assert len(P.vertices) == 8 and len(P.halfspaces) == 6
    assert P.volume == pytest.approx(1.0, abs=1e-14)
    check_hull(P, pts)


@pytest.mark.parametrize("seed,n", [(0, 4), (1, 5), (2, 8), (3, 12), (4, 20), (5, 35)])
def test_random_clouds_against_naive_hull(seed, n):
    rng = np.random.default_rng(seed)
    pts = naive.random_convex_points_3d(rng, n)
    inner = pts.mean(0) + 0.2 * (pts[: n // 2] - pts.mean(0))  # interior points
    allp = np.concatenate([pts, inner])
    rng.shuffle(allp)
    check_hull(Polyhedron(allp), allp)


def test_volume_against_monte_carlo():
    rng = np.random.default_rng(7)
    pts = naive.random_convex_points_3d(rng, 12)
    P = Polyhedron(pts)
    H = naive.hull_planes_3d(pts, 1e-10)
    lo, hi = pts.min(0), pts.max(0)
    N = 200_000
    X = rng.uniform(lo, hi, size=(N, 3))
    frac = naive.in_planes_3d(X, H, 0.0).mean()
    box = float(np.prod(hi - lo))
    sigma = box * math.sqrt(frac * (1 - frac) / N)
    assert abs(P.volume - frac * box) <= 5 * sigma
    # centroid likewise
    inside = X[naive.in_planes_3d(X, H, 0.0)]
    np.testing.assert_allclose(P.centroid, inside.mean(0), atol=0.02 * np.max(hi - lo))


def test_large_random_cloud():
    rng = np.random.default_rng(11)
    pts = rng.normal(size=(300, 3))
    P = Polyhedron(pts)
    check_hull(P, pts)


def test_offset_1e6_and_tiny_edge():
    rng = np.random.default_rng(3)
    base = np.concatenate([CUBE, rng.uniform(0.1, 0.9, (10, 3))])
    P = Polyhedron(base + 1e6)
    assert len(P.vertices) == 8
    assert P.volume == pytest.approx(1.0, rel=1e-6)
    np.testing.assert_allclose(P.centroid, [1e6 + 0.5] * 3, atol=1e-6)
    check_hull(P, base + 1e6)
    # a box with a 1e-3 edge
    T = Polyhedron.box(1e-3, 2.0, 3.0, center=(5.0, -2.0, 1.0))
    assert len(T.vertices) == 8 and T.volume == pytest.approx(6e-3, rel=1e-12)


def test_sphere_of_points_on_one_circle_plus_poles():
    t = np.linspace(0, 2 * math.pi, 17)[:-1]
    ring = np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)])
    pts = np.concatenate([ring, [(0, 0, 1), (0, 0, -1)]])
    P = Polyhedron(pts)
    assert len(P.vertices) == 18 and len(P.faces) == 32
    area = 0.5 * 16 * math.sin(2 * math.pi / 16)
    assert P.volume == pytest.approx(2 * area / 3, rel=1e-12)
    check_hull(P, pts)


@settings(max_examples=60)
@given(st.lists(st.tuples(*[st.integers(-2, 2)] * 3), min_size=4, max_size=14))
def test_hypothesis_integer_points(raw):
    pts = np.array(raw, dtype=float)
    M = pts - pts.mean(0)
    flat = np.linalg.matrix_rank(M, tol=1e-9) < 3
    if flat:
        with pytest.raises(GeometryError, match="zero volume"):
            Polyhedron(pts)
        return
    P = Polyhedron(pts)
    check_hull(P, pts)


def test_constructors_and_regular_tetrahedron():
    T = Polyhedron.tetrahedron(2.0, center=(1, 2, 3))
    assert len(T.vertices) == 4 and len(T.faces) == 4 and len(T.edges) == 6
    assert T.volume == pytest.approx(8 / (6 * math.sqrt(2)), rel=1e-12)
    np.testing.assert_allclose(T.centroid, [1, 2, 3], atol=1e-14)
    for i, j in T.edges:
        assert np.linalg.norm(T.vertices[i] - T.vertices[j]) == pytest.approx(2.0, rel=1e-12)
    B = Polyhedron.box(2, 3, 4, center=(1, 1, 1))
    assert B.volume == pytest.approx(24.0)
    assert B.bounds[0].tolist() == [0.0, -0.5, -1.0]


def test_contains_closed():
    P = Polyhedron(CUBE)
    assert P.contains((0.5, 0.5, 0.5)) and P.contains((1, 1, 1)) and P.contains((1, 0.5, 0.3))
    assert not P.contains((1 + 1e-6, 0.5, 0.5))
    assert P.contains(np.array([[0, 0, 0], [2, 0, 0]])).tolist() == [True, False]
    with pytest.raises(GeometryError, match="finite"):
        P.contains((np.nan, 0, 0))
    with pytest.raises(GeometryError, match="shape"):
        P.contains((0, 0))


def test_transformed_and_pickle():
    rng = np.random.default_rng(5)
    P = Polyhedron(naive.random_convex_points_3d(rng, 10))
    R = naive.random_rotation_3d(rng)
    t = np.array([1.0, -2.0, 3.0])
    Q = P.transformed(R, t)
    np.testing.assert_allclose(Q.vertices, P.vertices @ R.T + t, atol=1e-14)
    assert Q.volume == pytest.approx(P.volume, rel=1e-12)
    np.testing.assert_allclose(Q.centroid, R @ P.centroid + t, atol=1e-12)
    check_hull(Q, Q.vertices)
    assert np.all(Q.contains(Q.vertices))
    P2 = pickle.loads(pickle.dumps(P))
    assert P2 == P and np.array_equal(P2.faces, P.faces)
    with pytest.raises(ValueError):
        P.vertices[0, 0] = 1.0


def test_public_namespace():
    assert pw.Polyhedron is Polyhedron


# ============================================================================= bad input
@pytest.mark.parametrize(
    "points,match",
    [
        ([(0, 0), (1, 0), (0, 1), (1, 1)], r"shape \(n, 3\)"),
        ([(0, 0, 0), (1, 0, 0), (0, 1, 0)], "at least 4 points"),
        ([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, np.nan), (np.inf, 0, 0)], r"rows \[3, 4\] are not finite"),
        ([(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (0.3, 0.3, 0)], "coplanar.*zero volume"),
        ([(0, 0, 0), (1, 1, 1), (2, 2, 2), (3, 3, 3)], "collinear.*zero volume"),
        ([(1, 1, 1)] * 5, "coincide.*zero volume"),
        ("abc", "must be an array"),
        ([[0, 0, 0], [1, 0, 0], [0, 1], [0, 0, 1]], "must be an array"),
    ],
)
def test_bad_points(points, match):
    with pytest.raises(GeometryError, match=match):
        Polyhedron(points)


def test_bad_constructor_arguments_and_rotations():
    with pytest.raises(GeometryError, match="sx"):
        Polyhedron.box(-1, 1, 1)
    with pytest.raises(GeometryError, match="sz"):
        Polyhedron.box(1, 1, math.inf)
    with pytest.raises(GeometryError, match="edge"):
        Polyhedron.tetrahedron(0.0)
    with pytest.raises(GeometryError, match="center"):
        Polyhedron.box(1, 1, 1, center=(0, 0))
    P = Polyhedron(CUBE)
    with pytest.raises(GeometryError, match="orthonormal"):
        P.transformed(2 * I3)
    with pytest.raises(GeometryError, match="reflection"):
        P.transformed(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(GeometryError, match="3 x 3"):
        P.transformed(np.eye(2))
    with pytest.raises(GeometryError, match="finite"):
        P.transformed(np.full((3, 3), np.nan))
    with pytest.raises(GeometryError, match="translation"):
        P.transformed(I3, (0, 0, np.nan))


@pytest.mark.parametrize(
    "pose,match",
    [
        ((I3,), "pair"),
        ("xyz", "pair"),
        ((1.1 * I3, (0, 0, 0)), "orthonormal"),
        ((I3, (0, 0)), "translation"),
        ((I3, (0, 0, math.inf)), "translation.*finite"),
        ((np.diag([-1.0, 1, 1]), (0, 0, 0)), "reflection"),
    ],
)
def test_bad_poses(pose, match):
    C = Polyhedron(CUBE)
    for f in (distance3d, closest_points3d, signed_distance3d):
        with pytest.raises(GeometryError, match=match):
            f(C, C, pose=pose)


def test_bad_shapes_in_queries():
    C = Polyhedron(CUBE)
    with pytest.raises(GeometryError, match="B: .*coplanar"):
        distance3d(C, [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)])
    with pytest.raises(GeometryError, match=r"A: points rows \[0\] are not finite"):
        signed_distance3d([(np.nan, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)], C)


# ================================================================ distance: hand-worked
def test_hand_worked_cubes_and_tetrahedron():
    C = Polyhedron.box(1, 1, 1)
    assert distance3d(C, C, pose=(I3, (2, 0, 0))) == 1.0
    T = Polyhedron([(2, 0, 0), (3, 0, 0), (2, 1, 0), (2, 0, 1)])
    r = closest_points3d(C, T)
    assert r.distance == pytest.approx(1.5, abs=1e-14)
    # the face x = 2 of T faces the cube's face x = 0.5: witnesses are not unique
    assert r.point_b[0] == pytest.approx(2.0, abs=1e-14) and T.contains(r.point_b) and C.contains(r.point_a)
    assert r.point_a[0] == pytest.approx(0.5)
    np.testing.assert_allclose(r.normal, [1, 0, 0], atol=1e-14)
    s = signed_distance3d(C, C, pose=(I3, (-0.75, 0, 0)))
    assert s.distance == pytest.approx(-0.25, abs=1e-12)
    np.testing.assert_allclose(s.normal, [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(s.point_a - s.point_b, 0.25 * s.normal, atol=1e-12)
    assert s.status is Status.OVERLAP
    # a vertex of a rotated cube pointing at a face: distance along the diagonal
    Rz = rot_z(math.pi / 4)
    r = closest_points3d(C, C, pose=(Rz, (-2.0, 0, 0)))  # A's edge (vertical) points at +x
    assert r.distance == pytest.approx(2.0 - 0.5 - math.sqrt(0.5), abs=1e-12)


def test_touching_cases():
    C = Polyhedron(CUBE)
    cases = {
        "face-face": (I3, (1.0, 0.0, 0.0)),
        "face-face shifted": (I3, (1.0, 0.4, -0.3)),
        "edge-edge": (I3, (1.0, 1.0, 0.0)),
        "vertex-vertex": (I3, (1.0, 1.0, 1.0)),
    }
    for name, pose in cases.items():
        r = closest_points3d(C, C, pose=pose)
        assert r.distance == 0.0 and r.status is Status.OVERLAP, name
        np.testing.assert_allclose(r.point_a, r.point_b, atol=1e-12)
        s = signed_distance3d(C, C, pose=pose)
        assert abs(s.distance) <= 1e-12, name
    # vertex of a tetrahedron on the cube's top face; edge of a rotated cube on a face
    T = Polyhedron([(0.5, 0.5, 1.0), (0, 0, 2), (1, 0, 2), (0, 1, 2)])
    assert distance3d(C, T) == 0.0 and abs(signed_distance3d(C, T).distance) <= 1e-12
    Rx = np.array([[1, 0, 0], [0, math.cos(math.pi / 4), -math.sin(math.pi / 4)], [0, math.sin(math.pi / 4), math.cos(math.pi / 4)]])
    D = Polyhedron.box(1, 1, 1).transformed(Rx, (0.5, 0.5, 1.0 + math.sqrt(0.5)))
    assert distance3d(C, D) <= 1e-12
    assert abs(signed_distance3d(C, D).distance) <= 1e-12


def test_parallel_faces_and_gaps():
    C = Polyhedron(CUBE)
    for gap in (1e-9, 1e-3, 0.5, 7.0):
        for off in ((0.0, 0.0), (0.3, -0.9), (0.99, 0.99)):
            r = closest_points3d(C, C, pose=(I3, (-(1 + gap), off[0], off[1])))
            assert r.distance == pytest.approx(gap, rel=1e-9, abs=1e-15)
            np.testing.assert_allclose(r.normal, [1, 0, 0], atol=1e-9)
            assert r.point_b[0] == pytest.approx(0.0, abs=1e-15)


def test_offset_1e6():
    rng = np.random.default_rng(9)
    for _ in range(20):
        PA = naive.random_convex_points_3d(rng, 8)
        PB = naive.random_convex_points_3d(rng, 8, center=rng.uniform(-3, 3, 3))
        sat = naive.sat_overlap_3d(PA, PB)
        if abs(sat) < 1e-3:
            continue
        s0 = signed_distance3d(PA, PB)
        s1 = signed_distance3d(PA + 1e6, PB + 1e6)
        assert s1.distance == pytest.approx(s0.distance, abs=1e-8)
        np.testing.assert_allclose(s1.point_a - 1e6, s0.point_a, atol=1e-5)
        np.testing.assert_allclose(s1.normal, s0.normal, atol=1e-6)


def test_swapped_arguments():
    rng = np.random.default_rng(21)
    for _ in range(30):
        PA = naive.random_convex_points_3d(rng, 7)
        PB = naive.random_convex_points_3d(rng, 7, center=rng.uniform(-2.5, 2.5, 3))
        r1, r2 = closest_points3d(PA, PB), closest_points3d(PB, PA)
        assert r1.distance == pytest.approx(r2.distance, rel=1e-9, abs=1e-12)
        if r1.distance > 0:
            np.testing.assert_allclose(r1.normal, -r2.normal, atol=1e-6)
        s1, s2 = signed_distance3d(PA, PB), signed_distance3d(PB, PA)
        assert s1.distance == pytest.approx(s2.distance, rel=1e-7, abs=1e-10)


def test_dispatch_from_polyworld_distance():
    C = Polyhedron.box(1, 1, 1)
    D = C.transformed(translation=(3, 0, 0))
    assert pw.distance(C, D) == pytest.approx(2.0)
    assert pw.signed_distance(C, C.transformed(translation=(0.5, 0, 0))).distance == pytest.approx(-0.5)


# ======================================================================== random pairs
def check_pair(PA, PB, R, t):
    """Distance / depth of (A placed by R, t) and B vs the naive references, plus optimality."""
    WA = PA @ R.T + t
    A, B = Polyhedron(PA), Polyhedron(PB)
    sat = naive.sat_overlap_3d(WA, PB)
    s = length_scale(WA, PB)
    r = closest_points3d(A, B, pose=(R, t))
    sd = signed_distance3d(A, B, pose=(R, t))
    assert np.all(np.isfinite(r.point_a)) and np.all(np.isfinite(sd.normal))
    Aw = A.transformed(R, t)
    if sat < -1e-9 * s:  # separated
        ref = naive.hull_distance_3d(WA, PB)
        assert r.distance == pytest.approx(ref, rel=1e-8, abs=1e-12)
        assert distance3d(A, B, pose=(R, t)) == r.distance
        assert np.linalg.norm(r.point_b - r.point_a) == pytest.approx(r.distance, rel=1e-9, abs=1e-12)
        tol = 1e-9 * s
        assert Aw.contains(r.point_a) and B.contains(r.point_b)
        n = r.normal
        assert np.linalg.norm(n) == pytest.approx(1.0)
        # the normal separates: A below the plane through point_a, B beyond the one through point_b
        assert np.max(WA @ n) <= n @ r.point_a + tol
        assert np.min(PB @ n) >= n @ r.point_b - tol
        assert sd.distance == pytest.approx(r.distance, rel=1e-12)
        return "separated"
    if sat > 1e-9 * s:  # overlapping
        assert r.distance == 0.0 and r.status is Status.OVERLAP
        np.testing.assert_allclose(r.point_a, r.point_b, atol=1e-9 * s)
        assert Aw.contains(r.point_a) and B.contains(r.point_b)
        depth = -sd.distance
        assert depth == pytest.approx(sat, rel=1e-7, abs=1e-10)
        n = sd.normal
        assert np.linalg.norm(n) == pytest.approx(1.0)
        np.testing.assert_allclose(sd.point_a - sd.point_b, depth * n, atol=1e-8 * s)
        # point_a on A's supporting plane along n, point_b on B's along -n.  (Neither
        # need lie inside the other shape: for a sharp vertex of A in a face of B,
        # point_b is the vertex's foot on that face, outside A.)
        assert Aw.contains(sd.point_a) and B.contains(sd.point_b)
        assert np.min(PB @ n) == pytest.approx(n @ sd.point_b, abs=1e-8 * s)
        assert np.max(WA @ n) == pytest.approx(n @ sd.point_a, abs=1e-8 * s)
        # translating B by the depth along the normal makes them touch, not overlap
        moved = naive.sat_overlap_3d(WA, PB + depth * n)
        assert abs(moved) <= 1e-7 * s
        return "overlap"
    return "touching"


def _random_pairs(seed, count):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        PA = naive.random_convex_points_3d(rng, int(rng.integers(4, 10)), radius=rng.uniform(0.3, 2.0))
        PB = naive.random_convex_points_3d(rng, int(rng.integers(4, 10)), radius=rng.uniform(0.3, 2.0))
        R = naive.random_rotation_3d(rng)
        t = rng.uniform(-0.9, 0.9, 3)
        yield PA, PB, R, t


def test_random_pairs_quick():
    kinds = [check_pair(*args) for args in _random_pairs(100, 60)]
    assert kinds.count("separated") >= 10 and kinds.count("overlap") >= 10


@pytest.mark.slow
def test_random_pairs_1000():
    kinds = [check_pair(*args) for args in _random_pairs(2026, 1000)]
    assert kinds.count("separated") >= 200 and kinds.count("overlap") >= 200


@pytest.mark.slow
def test_random_pairs_boxes_and_tetrahedra():
    rng = np.random.default_rng(77)
    shapes = [Polyhedron.box(1, 2, 0.5).vertices, Polyhedron.tetrahedron(1.5).vertices, Polyhedron.box(1e-3, 1, 1).vertices]
    for _ in range(300):
        PA = shapes[rng.integers(3)]
        PB = shapes[rng.integers(3)] + rng.uniform(-1, 1, 3)
        check_pair(np.array(PA), np.array(PB), naive.random_rotation_3d(rng), rng.uniform(-1, 1, 3))


# ========================================================================== kernel edges
def test_kernels_never_nan_on_degenerate_arrays():
    one = np.zeros((1, 3))
    flat = np.array([(0.0, 0, 0), (1, 0, 0), (0, 1, 0)])
    seg = np.array([(0.0, 0, 0), (2.0, 0, 0)])
    for A, B in [(one, one), (flat, flat), (seg, seg + [1, 0, 0]), (flat, seg + [0.2, 0.2, 0]), (one, flat + [0, 0, 1])]:
        out = _gjk3d(A.copy(), B.copy())
        assert all(math.isfinite(v) for v in out[:7])
        out = _signed3d(A.copy(), B.copy())
        assert all(math.isfinite(v) for v in out[:10])
    d = _gjk3d(one.copy(), flat + [0, 0, 1.0])[0]
    assert d == pytest.approx(1.0)


def test_iterations_and_status_reported():
    C = Polyhedron.box(1, 1, 1)
    r = closest_points3d(C, C.transformed(rot_z(0.3), (3, 0.2, 0.1)))
    assert r.status in (Status.CONVERGED, Status.REPEATED_SUPPORT) and 1 <= r.iterations <= 64
    s = signed_distance3d(C, C.transformed(rot_z(0.3), (0.3, 0.2, 0.1)))
    assert s.status is Status.OVERLAP and s.iterations >= 1


# ====================================================================== more degenerate
def test_crossing_edges_touching_and_apart():
    """A's top edge runs along y, B's bottom edge along x: they cross at one point."""
    c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    Ry = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    Rx = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    C = Polyhedron.box(1, 1, 1)
    A = C.transformed(Ry)  # top edge along y at z = sqrt(1/2)
    h = math.sqrt(0.5)
    for gap in (0.0, 1e-7, 0.3):
        B = C.transformed(Rx, (0, 0, 2 * h + gap))  # bottom edge along x at z = sqrt(1/2) + gap
        r = closest_points3d(A, B)
        assert r.distance == pytest.approx(gap, abs=1e-12)
        if gap > 0:
            np.testing.assert_allclose(r.point_a, [0, 0, h], atol=1e-9)
            np.testing.assert_allclose(r.point_b, [0, 0, h + gap], atol=1e-9)
            np.testing.assert_allclose(r.normal, [0, 0, 1], atol=1e-9)
        assert signed_distance3d(A, B).distance == pytest.approx(gap, abs=1e-12)
    B = C.transformed(Rx, (0, 0, 2 * h - 0.1))  # crossing edges pushed 0.1 into each other
    sd = signed_distance3d(A, B)
    assert sd.distance == pytest.approx(-0.1, abs=1e-10)
    np.testing.assert_allclose(sd.normal, [0, 0, 1], atol=1e-9)
    assert sd.distance == pytest.approx(-naive.sat_overlap_3d(A.vertices, B.vertices), abs=1e-12)


def test_identical_and_shared_vertex_overlaps():
    """Deep overlaps, and GJK's first vertex a_0 - b_0 = 0 (EPA grows a one-point simplex)."""
    for P in (Polyhedron.box(1, 2, 3), Polyhedron.tetrahedron(1.0), Polyhedron(naive.random_convex_points_3d(np.random.default_rng(4), 9))):
        sd = signed_distance3d(P, P)
        assert -sd.distance == pytest.approx(naive.sat_overlap_3d(P.vertices, P.vertices), rel=1e-9)
        v0 = P.vertices[0]
        Q = P.transformed(rot_z(0.5), v0 - rot_z(0.5) @ v0)  # rotated about its own vertex 0
        assert np.allclose(Q.vertices[0], v0)
        sd = signed_distance3d(P, Q)
        assert -sd.distance == pytest.approx(naive.sat_overlap_3d(P.vertices, Q.vertices), rel=1e-9, abs=1e-12)
        assert closest_points3d(P, Q).distance == 0.0


def test_regression_witness_in_coplanar_neighbour_triangle():
    """Regression (found by test_random_pairs_1000 when it drew translations in +-2.5: pair 635, seed 2026).

    EPA took the triangle of its polytope with the smallest plane distance and read
    the witness points off that triangle.  The nearest facet of Z here is split into
    coplanar triangles and the origin's projection ``p = depth * n`` fell in the
    neighbour triangle, so the nearest point of the chosen triangle was on its edge:
    the depth and normal were right but ``point_a - point_b`` was off by 0.106.  The
    witness now comes from the triangle nearest the origin among the nearest planes.
    """
    A = [
        [1.827846105999543, -1.4692672740279276, 0.10631659841560476],
        [1.2335685846317856, 0.22958762178885717, 0.7064869077741206],
        [1.2259514727304182, 0.14694240744262554, 1.1467900018587711],
        [1.6175969074909333, 0.17225961930598344, 0.7579361120616357],
        [1.574436975238548, -1.4961953746063845, 0.12108243638013583],
        [-0.07127913726542934, 0.0327751381145327, 0.4290160409240585],
        [-0.15233550084841108, -1.2083489426691076, -0.03710688677877738],
        [0.7871332371818266, -1.2550829680571907, 1.2626107160159437],
    ]
    B = [
        [0.10271578939318697, -0.8705835725738087, -0.4597375139892769],
        [0.19499633879808345, 1.1966917042352765, -0.0191828590493839],
        [-0.09912004865958757, -0.7859684903292176, 0.7627788419119915],
        [0.0022021883921921823, 0.5768629093410974, 0.6630882962740213],
        [-0.5629933418572656, 0.2687465645380087, 0.26211152642484187],
    ]
    sd = signed_distance3d(A, B)
    depth = naive.sat_overlap_3d(np.array(A), np.array(B))
    assert -sd.distance == pytest.approx(depth, rel=1e-9)
    np.testing.assert_allclose(sd.point_a - sd.point_b, depth * sd.normal, atol=1e-12)


_int_points = st.lists(st.tuples(*[st.integers(-2, 2)] * 3), min_size=4, max_size=8, unique=True)


@settings(max_examples=80)
@given(_int_points, _int_points, st.tuples(*[st.integers(-3, 3)] * 3))
def test_hypothesis_integer_pairs(pa, pb, shift):
    """Small integer polytopes: touching faces, edges and vertices and parallel faces are common."""
    PA, PB = np.array(pa, dtype=float), np.array(pb, dtype=float) + np.array(shift, dtype=float)
    if min(np.linalg.matrix_rank(P - P.mean(0), tol=1e-9) for P in (PA, PB)) < 3:
        return
    A, B = Polyhedron(PA), Polyhedron(PB)
    sat = naive.sat_overlap_3d(A.vertices, B.vertices)
    r = closest_points3d(A, B)
    sd = signed_distance3d(A, B)
    if sat < 0:
        assert r.distance == pytest.approx(naive.hull_distance_3d(A.vertices, B.vertices), rel=1e-9)
        assert sd.distance == pytest.approx(r.distance, rel=1e-12)
    elif sat == 0:  # exactly touching
        assert r.distance == 0.0 and abs(sd.distance) <= 1e-12
    else:
        assert r.distance == 0.0
        assert -sd.distance == pytest.approx(sat, rel=1e-9)
        np.testing.assert_allclose(sd.point_a - sd.point_b, sat * sd.normal, atol=1e-9)
    # swapped: same distance
    assert signed_distance3d(B, A).distance == pytest.approx(sd.distance, rel=1e-9, abs=1e-12)
