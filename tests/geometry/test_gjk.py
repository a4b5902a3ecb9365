"""GJK distances (seed F.5) and exact 2D penetration depth, against tests/naive.py.

The fast code is checked three ways: against brute-force references on random and
degenerate pairs, by the optimality (KKT) conditions of the closest-point problem
(witnesses on their shapes, |p_b - p_a| = d, the normal separates), and on hand-worked
cases.
"""

from __future__ import annotations

import math
import sys
import types

import naive
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import polyworld as pw
from polyworld.geometry.gjk import _gjk2d, _penetration2d, _support2d
from polyworld.results import Status

SEED = 20261213
TOL = 1e-9


def C(V):
    return np.ascontiguousarray(V, dtype=np.float64)


def simple(make, rng, **kw):
    """A random polygon that Polygon accepts (a guard: any draw it rejects is redrawn)."""
    while True:
        V = make(rng, **kw)
        try:
            pw.Polygon(V)
        except pw.GeometryError:
            continue
        return C(V)


def random_pair(rng, convex=True, spread=2.5):
    make = naive.random_convex if convex else naive.random_simple
    A = simple(make, rng, radius=rng.uniform(0.3, 1.5))
    B = simple(make, rng, radius=rng.uniform(0.3, 1.5), center=rng.uniform(-spread, spread, 2))
    return A, B


def check_optimality(A, B, r, tol=1e-9, convex=True):
    """KKT conditions of min |a - b|: witnesses on A and B, |pb - pa| = d, n separates.

    For non-convex shapes the normal separates only the closest pair of convex parts,
    so the slab test is skipped (the distance is checked against the reference).
    """
    pa, pb, n, d = r.point_a, r.point_b, r.normal, r.distance
    assert naive.point_polygon_distance(pa, A) <= tol
    assert naive.point_polygon_distance(pb, B) <= tol
    assert abs(math.hypot(*(pb - pa)) - d) <= tol
    if d > 0:
        assert abs(math.hypot(*n) - 1.0) <= 1e-12
        np.testing.assert_allclose(pb - pa, d * n, atol=tol)
        if not convex:
            return
        # h_A(n) <= n.pa and min_b n.b >= n.pb: the slab between the witnesses is empty.
        assert naive.support_value(A, n) <= float(n @ pa) + tol
        assert -naive.support_value(B, -n) >= float(n @ pb) - tol
    else:
        assert np.all(n == 0.0)


# ----------------------------------------------------------------- references
def test_vectorized_reference_matches_naive():
    rng = np.random.default_rng(SEED)
    for convex in (True, False):
        for _ in range(60):
            A, B = random_pair(rng, convex)
            assert naive.polygon_distance_vec(A, B) == pytest.approx(naive.polygon_distance(A, B), abs=1e-12)


# ----------------------------------------------------------------- hand-worked cases
def test_squares_two_apart():
    sq = pw.Polygon.box(1, 1, center=(0.5, 0.5))
    r = pw.closest_points(sq, sq.translated((2, 0)))
    assert r.distance == 1.0
    assert r.normal.tolist() == [1.0, 0.0]
    assert r.point_a[0] == 1.0 and r.point_b[0] == 2.0
    assert r.status in (Status.CONVERGED, Status.REPEATED_SUPPORT)


def test_vertex_to_edge_hand_worked():
    # Diamond with its left vertex at (3, 0.5), square [0, 1]^2: distance 2 along +x,
    # witnesses (1, 0.5) on the square's right edge and the diamond's vertex.
    sq = pw.Polygon.box(1, 1, center=(0.5, 0.5))
    di = pw.Polygon([(3, 0.5), (4, -0.5), (5, 0.5), (4, 1.5)])
    r = pw.closest_points(sq, di)
    assert r.distance == pytest.approx(2.0, abs=1e-15)
    np.testing.assert_allclose(r.point_a, [1.0, 0.5], atol=1e-15)
    np.testing.assert_allclose(r.point_b, [3.0, 0.5], atol=1e-15)
    np.testing.assert_allclose(r.normal, [1.0, 0.0], atol=1e-15)


def test_corner_to_corner_hand_worked():
    # Squares [0,1]^2 and [2,3]x[3,4]: closest corners (1, 1) and (2, 3), distance sqrt(5).
    a = pw.Polygon.box(1, 1, center=(0.5, 0.5))
    b = pw.Polygon.box(1, 1, center=(2.5, 3.5))
    r = pw.closest_points(a, b)
    assert r.distance == pytest.approx(math.sqrt(5), abs=1e-14)
    np.testing.assert_allclose(r.point_a, [1, 1], atol=1e-14)
    np.testing.assert_allclose(r.point_b, [2, 3], atol=1e-14)
    np.testing.assert_allclose(r.normal, np.array([1, 2]) / math.sqrt(5), atol=1e-14)


def test_pose_places_first_shape():
    """Regression: while the search direction on a segment simplex was being changed to
    the segment's perpendicular (exact for tiny distances), a flipped sign made GJK
    search away from the origin and stop at 0.77 for shapes that overlap; this test
    caught it (seed SEED + 1, first pairs)."""
    rng = np.random.default_rng(SEED + 1)
    for _ in range(50):
        A, B = random_pair(rng)
        pose = (rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-4, 4))
        PA = pw.Polygon(A)
        d = pw.distance(PA, B, pose=pose)
        assert d == pytest.approx(naive.polygon_distance_vec(naive.transform(PA.vertices, pose), B), abs=TOL)
        r = pw.closest_points(PA, B, pose=pose)
        check_optimality(naive.transform(PA.vertices, pose), B, r)


# ----------------------------------------------------------------- random pairs vs naive
@pytest.mark.parametrize("seed", range(4))
def test_random_convex_pairs_match_naive(seed):
    """2,000 random convex pairs (500 per seed), overlapping and apart."""
    rng = np.random.default_rng(SEED + 100 + seed)
    n_overlap = 0
    for _ in range(500):
        A, B = random_pair(rng, convex=True)
        r = pw.closest_points(A, B)
        ref = naive.polygon_distance_vec(A, B)
        assert r.distance == pytest.approx(ref, abs=TOL)
        assert r.status is not Status.MAX_ITERATIONS
        n_overlap += ref == 0.0
        check_optimality(A, B, r)
    assert 50 < n_overlap < 450  # both regimes are exercised


@pytest.mark.parametrize("seed", range(2))
def test_random_nonconvex_pairs_match_naive(seed):
    rng = np.random.default_rng(SEED + 200 + seed)
    for _ in range(250):
        A, B = random_pair(rng, convex=False)
        r = pw.closest_points(A, B)
        ref = naive.polygon_distance_vec(A, B)
        assert r.distance == pytest.approx(ref, abs=TOL)
        check_optimality(A, B, r, convex=False)


def test_kernel_on_point_sets_segments_and_points():
    """_gjk2d works for any point sets: segment-segment and point-polygon distances."""
    rng = np.random.default_rng(SEED + 3)
    for _ in range(300):
        P = rng.uniform(-2, 2, (2, 2))
        Q = rng.uniform(-2, 2, (2, 2))
        d = _gjk2d(P, Q)[0]
        assert d == pytest.approx(naive.segment_segment_distance(P[0], P[1], Q[0], Q[1]), abs=TOL)
        p = rng.uniform(-2, 2, (1, 2))
        V = C(naive.random_convex(rng))
        r = _gjk2d(p, V)
        assert r[0] == pytest.approx(naive.point_polygon_distance(p[0], V), abs=TOL)
        if r[0] > 0:  # apart: the witness on a one-point set is that point
            assert r[1] == p[0, 0] and r[2] == p[0, 1]
        else:  # inside: one common point, the point itself up to round-off
            np.testing.assert_allclose(r[1:5], [p[0, 0], p[0, 1]] * 2, atol=1e-14)


def test_kernel_degenerate_point_sets_no_nan():
    cases = [
        (np.zeros((3, 2)), np.zeros((3, 2))),  # all one point
        (np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), np.array([[0.5, 0.0], [3.0, 0.0]])),  # collinear
        (np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), np.array([[0.5, 1.0], [3.0, 1.0]])),  # parallel
        (np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]]), np.array([[5.0, 5.0]])),  # repeated points
        (np.array([[1e6, 1e6]]), np.array([[1e6, 1e6]])),
    ]
    expected = [0.0, 0.0, 1.0, 4 * math.sqrt(2), 0.0]
    for (P, Q), e in zip(cases, expected):
        r = _gjk2d(C(P), C(Q))
        assert all(math.isfinite(v) for v in r[:5])
        assert r[0] == pytest.approx(e, abs=1e-12)
        assert 0 <= r[6] <= 3


def test_support2d_is_argmax():
    rng = np.random.default_rng(SEED + 4)
    for _ in range(100):
        V = rng.normal(size=(int(rng.integers(1, 12)), 2))
        d = rng.normal(size=2)
        assert _support2d(V, d[0], d[1]) == int(np.argmax(V @ d))


# ----------------------------------------------------------------- degenerate geometry
SQ = pw.Polygon.box(1, 1, center=(0.5, 0.5))


@pytest.mark.parametrize(
    "B",
    [
        pw.Polygon.box(1, 1, center=(1.5, 1.5)),  # corner to corner at (1, 1)
        pw.Polygon([(1, 0.5), (2, -0.5), (3, 0.5), (2, 1.5)]),  # vertex on an edge
        pw.Polygon.box(1, 1, center=(1.5, 0.5)),  # along a whole edge
        pw.Polygon.box(1, 1, center=(1.5, 0.8)),  # along part of an edge
        pw.Polygon([(0.5, 1), (0.5005, 1), (0.6, 2)]),  # an edge 1e-3 long lying on top
    ],
    ids=["vertex-vertex", "vertex-edge", "edge-edge", "edge-partial", "short-edge"],
)
def test_touching_is_distance_zero(B):
    for X, Y in ((SQ, B), (B, SQ)):
        r = pw.closest_points(X, Y)
        assert r.distance == 0.0
        assert r.status is Status.OVERLAP
        np.testing.assert_array_equal(r.point_a, r.point_b)
        assert naive.point_polygon_distance(r.point_a, X.vertices) <= 1e-12
        assert naive.point_polygon_distance(r.point_a, Y.vertices) <= 1e-12
        s = pw.signed_distance(X, Y)
        assert s.distance == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("gap", [1e-3, 1e-6, 1e-9, 0.37])
def test_parallel_edges(gap):
    B = pw.Polygon.box(1, 3, center=(1.5 + gap, 0.2))
    r = pw.closest_points(SQ, B)
    assert r.distance == pytest.approx(gap, abs=1e-14)
    np.testing.assert_allclose(r.normal, [1.0, 0.0], atol=1e-9)
    # The normal (p_b - p_a) / d carries round-off of about 1e-16 / gap.
    check_optimality(SQ.vertices, B.vertices, r, tol=1e-12 + 1e-15 / gap)


def test_short_edge_polygon():
    # A pentagon with an edge 1e-3 long facing B; B's vertex approaches it.
    A = C([(0, 0), (1, 0), (1.0, 0.5), (0.999, 0.5005), (0, 1)])
    A = pw.Polygon(A).vertices
    rng = np.random.default_rng(SEED + 5)
    for _ in range(50):
        c = np.array([1.0, 0.5]) + rng.uniform(0.0, 0.01, 2)
        B = C(naive.random_convex(rng, radius=0.002, center=c + 0.003))
        r = pw.closest_points(A, B)
        assert r.distance == pytest.approx(naive.polygon_distance_vec(A, B), abs=1e-12)
        check_optimality(A, B, r, tol=1e-12)


def test_far_from_origin():
    """Coordinates shifted by 1e6: the distance stays right to ~1e-6."""
    rng = np.random.default_rng(SEED + 6)
    for _ in range(200):
        A, B = random_pair(rng)
        ref = naive.polygon_distance_vec(A, B)
        shift = np.array([1e6, -1e6]) * rng.choice([1, -1], 2)
        d = pw.distance(A + shift, B + shift)
        assert d == pytest.approx(ref, abs=1e-6)
        r = pw.closest_points(A + shift, B + shift)
        np.testing.assert_allclose(r.point_b - r.point_a, r.normal * r.distance, atol=1e-6)


def test_swapped_arguments():
    rng = np.random.default_rng(SEED + 7)
    for _ in range(200):
        A, B = random_pair(rng)
        r = pw.closest_points(A, B)
        s = pw.closest_points(B, A)
        assert s.distance == pytest.approx(r.distance, abs=1e-12)
        if r.distance > 1e-6:  # generic pairs: the closest points are unique
            np.testing.assert_allclose(s.point_a, r.point_b, atol=1e-9)
            np.testing.assert_allclose(s.point_b, r.point_a, atol=1e-9)
            np.testing.assert_allclose(s.normal, -r.normal, atol=1e-9)
        sa, sb = pw.signed_distance(A, B), pw.signed_distance(B, A)
        assert sa.distance == pytest.approx(sb.distance, abs=1e-12)


def test_identical_shapes():
    rng = np.random.default_rng(SEED + 8)
    for _ in range(30):
        A = C(naive.random_convex(rng))
        assert pw.distance(A, A) == 0.0
        s = pw.signed_distance(A, A)
        assert s.distance == pytest.approx(-naive.penetration_depth(A, A), abs=1e-12)


def test_one_inside_the_other():
    big = pw.Polygon.regular(7, 3.0)
    rng = np.random.default_rng(SEED + 9)
    for _ in range(30):
        small = C(naive.random_convex(rng, radius=0.5, center=rng.uniform(-1, 1, 2)))
        for X, Y in ((big.vertices, small), (small, big.vertices)):
            assert pw.distance(X, Y) == 0.0
            s = pw.signed_distance(X, Y)
            assert s.distance == pytest.approx(-naive.penetration_depth(X, Y), abs=1e-12)
            assert s.status is Status.OVERLAP


# ----------------------------------------------------------------- signed distance
def test_signed_distance_matches_naive_depth():
    rng = np.random.default_rng(SEED + 10)
    n = 0
    for _ in range(600):
        A, B = random_pair(rng, spread=1.0)
        s = pw.signed_distance(A, B)
        if naive.polygon_distance_vec(A, B) > 0:
            assert s.distance == pytest.approx(pw.distance(A, B), abs=1e-12)
            continue
        n += 1
        depth = naive.penetration_depth(A, B)
        assert s.distance == pytest.approx(-depth, abs=1e-12)
        assert s.status is Status.OVERLAP
        # Witnesses: on the boundaries, a - b = depth * n.
        np.testing.assert_allclose(s.point_a - s.point_b, depth * s.normal, atol=1e-12)
        assert naive.point_polygon_distance(s.point_a, A) <= 1e-12
        assert naive.point_polygon_distance(s.point_b, B) <= 1e-12
        # Translating B by depth along the normal makes them touch: a little more separates.
        if depth > 1e-6:
            moved = B + (depth * (1 + 1e-6)) * s.normal
            assert naive.polygon_distance_vec(A, moved) > 0
            assert naive.polygon_distance_vec(A, B + (depth * (1 - 1e-6)) * s.normal) == 0
    assert n > 200


def test_penetration_kernel_thin_triangles():
    """Thin triangles turn their normals by nearly pi per edge: the walk must still find the min."""
    rng = np.random.default_rng(SEED + 11)
    for _ in range(200):
        A = C(naive.random_convex(rng, n=3))
        A[:, 1] *= 0.02
        B = C(naive.random_convex(rng, n=int(rng.integers(3, 12)), radius=0.5, center=rng.uniform(-0.3, 0.3, 2)))
        if naive.polygon_distance_vec(A, B) > 0:
            continue
        for X, Y in ((A, B), (B, A)):
            X = pw.Polygon(X).vertices
            Y = pw.Polygon(Y).vertices
            assert _penetration2d(X, Y)[0] == pytest.approx(naive.penetration_depth(X, Y), abs=1e-12)


def test_signed_distance_nonconvex_is_deepest_part_pair():
    L = pw.Polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    B = pw.Polygon.box(0.5, 0.5, center=(1.7, 0.5))  # inside the bottom arm
    s = pw.signed_distance(L, B)
    parts = [p.vertices for p in L.convex_parts()]
    expect = max(naive.penetration_depth(P, B.vertices) for P in parts if naive.polygon_distance_vec(P, B.vertices) == 0)
    assert s.distance == pytest.approx(-expect, abs=1e-12)
    far = pw.signed_distance(L, B.translated((5, 0)))
    assert far.distance == pytest.approx(naive.polygon_distance_vec(L.vertices, B.translated((5, 0)).vertices), abs=1e-12)


# ----------------------------------------------------------------- hypothesis
coord = st.floats(-3, 3, allow_nan=False, allow_infinity=False)


@given(st.lists(st.tuples(coord, coord), min_size=3, max_size=9), st.lists(st.tuples(coord, coord), min_size=3, max_size=9))
def test_hypothesis_hulls(P, Q):
    A = naive.convex_hull(P)
    B = naive.convex_hull(Q)
    if len(A) < 3 or len(B) < 3 or naive.polygon_area(A) < 1e-3 or naive.polygon_area(B) < 1e-3:
        return
    r = _gjk2d(C(A), C(B))
    assert r[0] == pytest.approx(naive.polygon_distance_vec(A, B), abs=1e-9)
    # Hulls of the raw point sets (interior points included) give the same distance.
    assert _gjk2d(C(P), C(Q))[0] == pytest.approx(r[0], abs=1e-9)


# ----------------------------------------------------------------- errors and dispatch
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_input_raises(bad):
    good = SQ.vertices
    V = np.array(good)
    V[1, 0] = bad
    for f in (pw.distance, pw.closest_points, pw.signed_distance):
        with pytest.raises(pw.GeometryError, match="finite"):
            f(V, good)
        with pytest.raises(pw.GeometryError, match="finite"):
            f(good, V)
        with pytest.raises(pw.GeometryError, match="finite"):
            f(good, good, pose=(0.0, bad, 0.0))


def test_bad_shapes_raise():
    with pytest.raises(pw.GeometryError):
        pw.distance([(0, 0), (1, 1)], SQ)  # two vertices
    with pytest.raises(pw.GeometryError):
        pw.distance(SQ, "square")
    with pytest.raises(pw.GeometryError, match="three entries"):
        pw.distance(SQ, SQ, pose=(1.0, 2.0))


def test_polyhedron_dispatch(monkeypatch):
    """Two Polyhedra go to polyworld.geometry.polyhedron's 3D functions; mixing raises."""
    fake = types.ModuleType("polyworld.geometry.polyhedron")

    class Polyhedron:
        pass

    calls = []
    fake.Polyhedron = Polyhedron
    fake.distance3d = lambda A, B, pose: calls.append(("d", pose)) or 1.5
    fake.closest_points3d = lambda A, B, pose: calls.append(("c", pose)) or "c3"
    fake.signed_distance3d = lambda A, B, pose: calls.append(("s", pose)) or "s3"
    monkeypatch.setitem(sys.modules, "polyworld.geometry.polyhedron", fake)
    P, Q = Polyhedron(), Polyhedron()
    pose3 = (np.eye(3), np.zeros(3))
    assert pw.distance(P, Q, pose3) == 1.5
    assert pw.closest_points(P, Q) == "c3"
    assert pw.signed_distance(P, Q) == "s3"
    assert [c[0] for c in calls] == ["d", "c", "s"] and calls[0][1] is pose3
    for f in (pw.distance, pw.closest_points, pw.signed_distance):
        with pytest.raises(pw.GeometryError, match="both shapes must be"):
            f(P, SQ)
        with pytest.raises(pw.GeometryError, match="both shapes must be"):
            f(SQ, Q)


@pytest.mark.xdist_group("kernels3d")  # with test_polyhedron.py: one worker compiles the 3D kernels
def test_polyhedron_dispatch_real_module():
    """With the real polyworld.geometry.polyhedron: two unit tetrahedra 2 apart along x."""
    ph = pytest.importorskip("polyworld.geometry.polyhedron")
    T = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    P, Q = ph.Polyhedron(T), ph.Polyhedron(T + [3.0, 0.0, 0.0])
    assert pw.distance(P, Q) == pytest.approx(2.0, abs=1e-12)
    r = pw.closest_points(P, Q)
    np.testing.assert_allclose(r.normal, [1, 0, 0], atol=1e-12)
    with pytest.raises(pw.GeometryError, match="both shapes must be"):
        pw.distance(P, SQ)


def test_kernels_callable_from_other_kernels():
    """Other modules call _gjk2d / _gjk2d_range from their own njit kernels: the return
    tuples keep their layout (dist, ax, ay, bx, by, iters, status) and
    (dist, ax, ay, bx, by, nx, ny, iters, status)."""
    from numba import njit

    from polyworld.geometry.gjk import _gjk2d_range

    @njit
    def caller(A, B, V):
        r = _gjk2d(A, B)
        q = _gjk2d_range(V, 0, 4, V, 4, 8)  # two squares packed in one array
        return r[0], r[5], r[6], q[0], q[5], q[6]

    sq = SQ.vertices
    far = sq + np.array([2.0, 0.0])
    d, it, st, d2, nx, ny = caller(sq, far, np.ascontiguousarray(np.vstack([sq, far])))
    assert d == 1.0 and d2 == 1.0 and (nx, ny) == (1.0, 0.0)
    assert it >= 1 and st in (0, 1)


def test_compiled_kernel_matches_its_python_source_bit_for_bit():
    """The kernels are compiled with error_model="numpy", _nrt=False and unsigned row
    indices (speed, see the module docstring): none may change a result.  The compiled
    _gjk2d_range must return exactly what its Python source returns, on read-only packed
    arrays with ranges that do not start at row 0 (the batch layout), and on degenerate
    point sets (repeated and collinear points, where a missing division guard would
    now give inf or nan silently instead of raising)."""
    from polyworld.geometry.gjk import _gjk2d_normal, _gjk2d_range

    rng = np.random.default_rng(SEED + 11)
    shapes = [C(naive.random_convex(rng)) + rng.uniform(-3, 3, 2) for _ in range(60)]
    shapes += [
        np.zeros((3, 2)),
        np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]),
        np.array([[0.5, 1.0], [3.0, 1.0], [3.0, 1.0]]),
        np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]]),
        np.array([[1e6, 1e6]]),
    ]
    offs = np.cumsum([0] + [len(V) for V in shapes])
    V = np.ascontiguousarray(np.vstack(shapes))
    V.setflags(write=False)
    compiled = hasattr(_gjk2d_range, "py_func")  # False under NUMBA_DISABLE_JIT: the source is all there is
    for i in range(len(shapes)):
        for j in rng.choice(len(shapes), 8, replace=False):
            args = (V, offs[i], offs[i + 1], V, offs[j], offs[j + 1])
            r = _gjk2d_range(*args)
            if compiled:
                assert r == _gjk2d_range.py_func(*args)
            assert all(math.isfinite(v) for v in r)
            assert r == _gjk2d_normal(C(shapes[i]), C(shapes[j]))
            ref = naive.polygon_distance(naive.convex_hull(shapes[i]), naive.convex_hull(shapes[j]))
            assert abs(r[0] - ref) <= 1e-9 * (1.0 + ref), (i, j, r[0], ref)
