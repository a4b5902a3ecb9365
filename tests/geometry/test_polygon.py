"""Polygons as CCW vertex lists and as half-planes (polyworld.geometry.polygon, seed F.1), and SE(2) poses (polyworld.geometry.se2)."""

from __future__ import annotations

import math
import pickle

import naive
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from polyworld import GeometryError, Polygon
from polyworld.constants import REL_EPS, length_scale
from polyworld.geometry.polygon import as_polygon
from polyworld.geometry.se2 import (
    _transform,
    _wrap_angle,
    as_pose,
    inverse_transform_points,
    rotation,
    transform_points,
    wrap_angle,
)

SQUARE = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]


def random_simple(rng, n=None, radius=1.0, center=(0.0, 0.0)) -> np.ndarray:
    """naive.random_simple, resampled until every angular gap about ``center`` is below pi.

    naive.random_simple sorts random angles about the centre; the polygon is star-shaped
    about it (hence simple) only when no gap between consecutive angles reaches pi:
    with a wider gap the closing edges can cross the others (seed 14 of
    test_area_centroid_vs_naive did: Polygon rightly rejected it).
    """
    while True:
        V = naive.random_simple(rng, n, radius, center)
        t = np.sort(np.arctan2(V[:, 1] - center[1], V[:, 0] - center[0]))
        if np.max(np.diff(np.concatenate([t, [t[0] + 2 * np.pi]]))) < np.pi - 1e-6:
            return V


def same_cycle(A, B, atol: float) -> bool:
    """A and B list the same vertices in the same cyclic order (any start)."""
    A, B = np.asarray(A), np.asarray(B)
    if A.shape != B.shape:
        return False
    k = int(np.argmin(np.hypot(*(B - A[0]).T)))
    return bool(np.max(np.abs(np.roll(B, -k, axis=0) - A)) <= atol)


def naive_centroid(V) -> np.ndarray:
    """Centroid as the area-weighted mean of the fan triangles (v0, v_i, v_i+1), signed areas."""
    V = np.asarray(V, dtype=float)
    o = V[0]
    A = 0.0
    c = np.zeros(2)
    for i in range(1, len(V) - 1):
        a = naive.cross(o, V[i], V[i + 1]) / 2
        A += a
        c += a * (o + V[i] + V[i + 1]) / 3
    return c / A


# ====================================================================== orientation and cleaning
def test_ccw_input_kept_as_is():
    P = Polygon(SQUARE)
    assert P.vertices.tolist() == [list(v) for v in SQUARE]
    assert P.vertices.dtype == np.float64 and P.n == 4 and len(P) == 4


def test_cw_input_reversed_first_vertex_kept():
    cw = [(0, 0), (0, 1), (1, 1), (1, 0)]
    P = Polygon(cw)
    assert P.vertices.tolist() == [[0, 0], [1, 0], [1, 1], [0, 1]]
    cw2 = [(1, 1), (1, 0), (0, 0), (0, 1)]
    assert Polygon(cw2).vertices.tolist() == [[1, 1], [0, 1], [0, 0], [1, 0]]
    assert naive.polygon_area(Polygon(cw2).vertices) > 0


@pytest.mark.parametrize("seed", range(10))
def test_cw_random_simple_reversed(seed):
    rng = np.random.default_rng(seed)
    V = random_simple(rng)
    P = Polygon(V[::-1])
    assert P.vertices[0].tolist() == V[-1].tolist()
    assert same_cycle(P.vertices, V, 0.0)
    assert P.area == pytest.approx(naive.polygon_area(V), rel=1e-12)


def test_closing_vertex_dropped():
    assert Polygon(SQUARE + [SQUARE[0]]).vertices.tolist() == [list(v) for v in SQUARE]


def test_repeated_vertices_merged():
    V = [(0, 0), (0, 0), (1, 0), (1, 0), (1, 0), (1, 1), (0, 1), (0, 0)]
    assert Polygon(V).vertices.tolist() == [[0, 0], [1, 0], [1, 1], [0, 1]]
    # Closer than REL_EPS * scale counts as repeated.
    V = [(0, 0), (1, 0), (1 + 1e-14, 1e-14), (1, 1), (0, 1)]
    assert Polygon(V).n == 4


def test_collinear_vertices_removed():
    V = [(0, 0), (0.5, 0), (1, 0), (1, 0.25), (1, 0.5), (1, 1), (0, 1), (0, 0.5)]
    assert Polygon(V).vertices.tolist() == [[0, 0], [1, 0], [1, 1], [0, 1]]
    # Collinear within REL_EPS (distance 1e-14 from the line of its neighbours) too.
    V = [(0, 0), (0.5, 1e-14), (1, 0), (1, 1), (0, 1)]
    assert Polygon(V).n == 4
    # ... but not a vertex 1e-9 off the line: a real (if shallow) vertex.
    V = [(0, 0), (0.5, -1e-9), (1, 0), (1, 1), (0, 1)]
    assert Polygon(V).n == 5


def test_spike_removed():
    # The boundary runs up to (1, 3) and straight back: zero-width spike.
    V = [(0, 0), (2, 0), (2, 2), (1, 2), (1, 3), (1, 2), (0, 2)]
    assert Polygon(V).vertices.tolist() == [[0, 0], [2, 0], [2, 2], [0, 2]]


def test_input_array_copied_and_vertices_read_only():
    V = np.array(SQUARE)
    P = Polygon(V)
    V[0, 0] = 5.0
    assert P.vertices[0, 0] == 0.0
    with pytest.raises(ValueError, match="read-only"):
        P.vertices[0, 0] = 3.0
    assert not P.halfplanes.flags.writeable
    assert not P.centroid.flags.writeable
    with pytest.raises(AttributeError):
        P.vertices = np.zeros((3, 2))


def test_cleaning_far_from_origin():
    # At 1e6 the tolerance is REL_EPS * 1e6 = 1e-6: an edge 1e-3 long survives.
    V = np.array([(0, 0), (1, 0), (1, 1), (1e-3, 1), (0, 1)]) + 1e6
    assert Polygon(V).n == 4  # (1e-3, 1) is collinear with its neighbours: removed
    V = np.array([(0, 0), (1, 0), (1, 1), (1e-3, 1 + 1e-3), (0, 1)]) + 1e6
    assert Polygon(V).n == 5
    assert Polygon(V).area == pytest.approx(naive.polygon_area(V - 1e6), rel=1e-9)


# ====================================================================== errors
@pytest.mark.parametrize(
    "V, match",
    [
        ([(0, 0), (1, 0)], r"at least three distinct vertices, got 2$"),
        ([], r"shape \(n, 2\), got shape \(0,\)"),
        ([(0, 0), (1, 0), (1, 0), (0, 0)], r"at least three distinct vertices, got 2 after merging repeated vertices"),
        ([(0, 0), (1, 0), (2, 0)], r"zero area: all its vertices lie on one line"),
        ([(0, 0), (1, 1), (2, 2), (3, 3.0)], r"zero area"),
        ([(0, 0), (1, 1), (1, 0), (0, 1)], r"edge 0-1 meets edge 2-3 \(input vertex indices\)"),
        ([(0, 0), (2, 0), (2, 2), (0, 2), (3, 1)], r"edge 1-2 meets edge 3-4"),
        ([(0, 0), (1, np.nan), (0, 1)], r"vertices \[1\] are not finite \(vertex 1 is \(1.0, nan\)\)"),
        ([(0, 0), (1, 0), (np.inf, 1), (0, -np.inf)], r"vertices \[2, 3\] are not finite \(vertex 2 is \(inf, 1.0\)\)"),
        ([1, 2, 3], r"shape \(n, 2\), got shape \(3,\)"),
        ([(0, 0, 0), (1, 0, 0), (0, 1, 0)], r"shape \(n, 2\), got shape \(3, 3\)"),
        ("abc", r"vertices must be an \(n, 2\) array of numbers, got 'abc'"),
        ([(0, 0), (1,), (0, 1)], r"array of numbers"),
    ],
)
def test_bad_vertices(V, match):
    with pytest.raises(GeometryError, match=match):
        Polygon(V)
    with pytest.raises(ValueError):  # GeometryError is a ValueError
        Polygon(V)


def test_bowtie_indices_refer_to_input_after_cleaning():
    # A repeated vertex (1 merged into 0) shifts the cleaned indices; the message uses the input's.
    V = [(0, 0), (0, 0), (1, 1), (1, 0), (0, 1)]
    with pytest.raises(GeometryError, match=r"edge 0-2 meets edge 3-4"):
        Polygon(V)


def test_pinched_polygon_is_not_simple():
    # The boundary touches itself at a vertex: closed shapes, so not simple.
    V = [(0, 0), (2, 0), (1, 1), (2, 2), (0, 2), (1, 1.0)]
    with pytest.raises(GeometryError, match="intersects itself"):
        Polygon(V)


def test_as_polygon():
    P = Polygon(SQUARE)
    assert as_polygon(P) is P
    assert as_polygon(SQUARE) == P
    with pytest.raises(GeometryError, match=r"^robot: a polygon needs at least three"):
        as_polygon([(0, 0), (1, 1)], name="robot")


# ====================================================================== properties
@pytest.mark.parametrize("seed", range(20))
def test_area_centroid_vs_naive(seed):
    rng = np.random.default_rng(seed)
    V = random_simple(rng, radius=float(rng.uniform(0.1, 10)), center=rng.uniform(-5, 5, 2))
    P = Polygon(V)
    assert P.area == pytest.approx(naive.polygon_area(P.vertices), rel=1e-12)
    np.testing.assert_allclose(P.centroid, naive_centroid(P.vertices), rtol=0, atol=1e-12 * 10)
    assert P.contains(P.centroid) or not P.is_convex


def test_area_centroid_far_away():
    V = naive.random_convex(np.random.default_rng(5)) + 1e6
    P = Polygon(V)
    assert P.area == pytest.approx(naive.polygon_area(V - 1e6), rel=1e-9)
    np.testing.assert_allclose(P.centroid - 1e6, naive_centroid(V - 1e6), atol=1e-9)
    L = Polygon(naive.LETTERS["L"])
    assert L.area == 4.0
    np.testing.assert_allclose(L.centroid, [(3 * 0.5 * 1.5 + 1 * 1.5 * 0.5) / 4, (3 * 1.5 + 1 * 0.5) / 4])


@pytest.mark.parametrize("seed", range(10))
def test_is_convex_and_reflex_vertices(seed):
    rng = np.random.default_rng(seed)
    C = Polygon(naive.random_convex(rng))
    assert C.is_convex and C.reflex_vertices().size == 0
    S = Polygon(random_simple(rng))
    r = naive.count_reflex(S.vertices)
    assert S.is_convex == (r == 0)
    assert S.reflex_vertices().size == r
    E = Polygon(naive.LETTERS["E"])
    assert not E.is_convex and E.reflex_vertices().tolist() == [3, 4, 7, 8]


def test_edges_normals_bounds_radius():
    P = Polygon([(1, 0), (3, 0), (3, 2), (1, 2)])
    np.testing.assert_array_equal(P.edges, [[2, 0], [0, 2], [-2, 0], [0, -2]])
    np.testing.assert_array_equal(P.normals, [[0, -1], [1, 0], [0, 1], [-1, 0]])
    assert str(P.normals.tolist()) == "[[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]"
    assert P.bounds == (1.0, 0.0, 3.0, 2.0)
    assert P.radius == pytest.approx(math.hypot(3, 2))


def test_repr_eq_hash_array():
    P = Polygon(SQUARE)
    assert repr(P) == "Polygon([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])"
    assert repr(Polygon.regular(8)).endswith(", ...])")
    assert P == Polygon(SQUARE) and hash(P) == hash(Polygon(SQUARE))
    assert P != Polygon(SQUARE[1:] + SQUARE[:1])  # same set, other start: not equal
    assert (P == "square") is False
    np.testing.assert_array_equal(np.asarray(P), P.vertices)


@pytest.mark.parametrize("shape", [SQUARE, naive.LETTERS["E"], naive.comb(3)])
def test_pickle_round_trip(shape):
    P = Polygon(shape)
    _ = P.convex_parts(), P.centroid  # caches are rebuilt, not pickled stale
    Q = pickle.loads(pickle.dumps(P))
    assert Q == P and Q.is_convex == P.is_convex and Q.area == P.area
    assert not Q.vertices.flags.writeable
    assert [p.vertices.tolist() for p in Q.convex_parts()] == [p.vertices.tolist() for p in P.convex_parts()]


# ====================================================================== half-planes (seed F.1)
@pytest.mark.parametrize("seed", range(20))
def test_halfplanes_unit_outward_vertices_on_lines(seed):
    rng = np.random.default_rng(seed)
    P = Polygon(naive.random_convex(rng, radius=float(rng.uniform(0.1, 10)), center=rng.uniform(-10, 10, 2)))
    H = P.halfplanes
    assert H.shape == (P.n, 3)
    np.testing.assert_allclose(np.hypot(H[:, 0], H[:, 1]), 1.0, atol=1e-15)
    V, Vn = P.vertices, np.roll(P.vertices, -1, axis=0)
    tol = 1e-12 * length_scale(V)
    # Row i belongs to edge v_i -> v_{i+1}: both endpoints satisfy it with equality ...
    assert np.max(np.abs(np.einsum("ij,ij->i", H[:, :2], V) - H[:, 2])) <= tol
    assert np.max(np.abs(np.einsum("ij,ij->i", H[:, :2], Vn) - H[:, 2])) <= tol
    # ... the normal is perpendicular to the edge and points outward (centroid inside).
    np.testing.assert_allclose(np.einsum("ij,ij->i", H[:, :2], Vn - V), 0.0, atol=tol)
    assert np.all(H[:, :2] @ P.centroid - H[:, 2] < 0)
    # Every vertex is inside every half-plane: a x + b y - c <= 0.
    assert np.all(V @ H[:, :2].T - H[:, 2] <= tol)


def test_halfplanes_hand_worked():
    # Triangle (0,0), (2,0), (0,2): edges y = 0, x + y = 2, x = 0.
    H = Polygon([(0, 0), (2, 0), (0, 2)]).halfplanes
    s = 1 / math.sqrt(2)
    np.testing.assert_allclose(H, [[0, -1, 0], [s, s, 2 * s], [-1, 0, 0]], atol=1e-15)


def test_halfplanes_of_nonconvex_raises_naming_reflex_vertices():
    with pytest.raises(GeometryError, match=r"convex polygons only; this polygon has reflex vertices \[3\]"):
        _ = Polygon(naive.LETTERS["L"]).halfplanes


def test_from_halfplanes_seed_figure_f2():
    # h1 = -x + y - 3, h2 = -y, h3 = x: the triangle (-3, 0), (0, 0), (0, 3).
    P = Polygon.from_halfplanes([(-1, 1, 3), (0, -1, 0), (1, 0, 0)])
    assert P.vertices.tolist() == [[-3.0, 0.0], [0.0, 0.0], [0.0, 3.0]]
    assert P.area == pytest.approx(4.5)
    # (0, 5) and (3, 5) are in h1's negative half-plane but not in the triangle;
    # (-1, 1) is inside all three.
    assert P.contains((-1, 1)) and not P.contains((0, 5))


def test_from_halfplanes_exact_vertices_for_small_and_far_polygons():
    # Regression: vertices used to be the points where a big box (about 10 units
    # across here) was clipped, so the 1e-9 square came out with the corner
    # 1.000000082740371e-09 (relative error 8e-8).  They are now recomputed from
    # their two lines (Cramer's rule) and exact for these inputs.
    for s in (1e-9, 1e-3, 1.0, 1e3):
        P = Polygon.from_halfplanes([(1, 0, s), (-1, 0, 0), (0, 1, s), (0, -1, 0)])
        assert P.vertices.tolist() == [[0, 0], [s, 0], [s, s], [0, s]]
    P = Polygon.from_halfplanes([(1, 0, 1e6 + 1), (-1, 0, -1e6), (0, 1, -1e6 + 1), (0, -1, 1e6)])
    assert P.vertices.tolist() == [[1e6, -1e6], [1e6 + 1, -1e6], [1e6 + 1, -1e6 + 1], [1e6, -1e6 + 1]]


def test_from_halfplanes_redundant_and_unnormalized_rows():
    base = [(1, 0, 1), (-1, 0, 0), (0, 1, 1), (0, -1, 0)]
    rows = base + [(2, 0, 2), (1, 1, 5), (1, 1, 2), (0, 3, 3), (-1, -1, 0)]  # all redundant (some touch)
    P = Polygon.from_halfplanes(rows)
    assert P.vertices.tolist() == [[0, 0], [1, 0], [1, 1], [0, 1]]
    # Order of the rows does not matter.
    Q = Polygon.from_halfplanes(rows[::-1])
    assert Q == P


def test_from_halfplanes_cuts_corner():
    P = Polygon.from_halfplanes([(1, 0, 1), (-1, 0, 0), (0, 1, 1), (0, -1, 0), (1, 1, 1.5)])
    assert P.vertices.tolist() == [[0, 0], [1, 0], [1, 0.5], [0.5, 1], [0, 1]]


@pytest.mark.parametrize(
    "H, match",
    [
        ([(1, 0, 1), (-1, 0, -2), (0, 1, 1), (0, -1, 0)], r"empty intersection"),
        ([(1, 0, -1), (-1, 0, -1), (0, 1, 1), (0, -1, 1)], r"empty intersection"),
        ([(1, 0, 1), (-1, 0, -1), (0, 1, 1), (0, -1, 0)], r"point or a segment: the intersection has zero area"),
        ([(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)], r"point or a segment"),
        ([(1, 1, 0), (-1, 0, 0), (0, -1, 0)], r"point or a segment"),
        ([(1, 0, 1), (-1, 0, 0), (0, 1, 1)], r"direction \(0.0, -1.0\) free: their intersection is unbounded"),
        ([(1, 0, 1), (-1, 0, 0)], r"direction \(0.0, 1.0\) free"),
        ([(1, 0, 1)], r"unbounded"),
        ([(1, 0, 1), (0, 1, 1), (1, 1, 1)], r"unbounded"),
        ([(1, 0, 1), (-1, 0, 0), (0, 1, 1), (0, -1, np.nan)], r"halfplane rows \[3\] are not finite"),
        ([(1, 0, np.inf), (-1, 0, 0), (0, 1, 1), (0, -1, 0)], r"halfplane rows \[0\] are not finite"),
        ([(0, 0, 1), (-1, 0, 0), (0, 1, 1), (0, -1, 0)], r"halfplane rows \[0\] have a zero normal"),
        (np.zeros((0, 3)), r"shape \(k, 3\) with k >= 1, got shape \(0, 3\)"),
        ([(1, 2)], r"got shape \(1, 2\)"),
        ([1, 2, 3], r"got shape \(3,\)"),
        ([("a", 0, 1)], r"must be an array of rows \(a, b, c\)"),
    ],
)
def test_from_halfplanes_errors(H, match):
    with pytest.raises(GeometryError, match=match):
        Polygon.from_halfplanes(H)


@pytest.mark.parametrize("seed", range(30))
def test_from_halfplanes_round_trip_random(seed):
    rng = np.random.default_rng(seed)
    scale = 10 ** rng.uniform(-3, 3)
    center = rng.uniform(-1e3, 1e3, 2) if seed % 3 else np.zeros(2)
    P = Polygon(naive.random_convex(rng, radius=scale, center=center))
    Q = Polygon.from_halfplanes(P.halfplanes)
    assert same_cycle(P.vertices, Q.vertices, 1e-12 * length_scale(P.vertices) * 10)
    # Shuffled and with redundant rows (each row shifted outward) it is the same polygon.
    H = np.array(P.halfplanes)
    extra = H.copy()
    extra[:, 2] += scale * rng.uniform(0.01, 1.0, len(H))
    R = Polygon.from_halfplanes(rng.permutation(np.concatenate([H, extra])))
    assert same_cycle(P.vertices, R.vertices, 1e-12 * length_scale(P.vertices) * 10)


def test_from_halfplanes_canonical_start_lowest_leftmost():
    P = Polygon.regular(6, phase=0.1)
    Q = Polygon.from_halfplanes(P.halfplanes)
    i = int(np.argmin(P.vertices[:, 1]))
    np.testing.assert_allclose(Q.vertices[0], P.vertices[i], atol=1e-15)


@given(st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=3, max_size=12))
def test_hypothesis_halfplanes_round_trip(points):
    H = naive.convex_hull(points)
    assume(len(H) >= 3)
    try:
        P = Polygon(H)
    except GeometryError:
        assume(False)
    assume(P.is_convex and P.area > 1e-3)
    # Short edges make the line intersection ill-conditioned; keep them reasonable.
    assume(np.min(np.hypot(*P.edges.T)) > 1e-3)
    Q = Polygon.from_halfplanes(P.halfplanes)
    assert same_cycle(P.vertices, Q.vertices, 1e-9)
    assert Q.area == pytest.approx(P.area, rel=1e-9)


# ====================================================================== contains (closed)
def test_contains_boundary_vertices_edges():
    P = Polygon(naive.LETTERS["U"])
    V = P.vertices
    assert P.contains(V).all()
    mids = 0.5 * (V + np.roll(V, -1, axis=0))
    assert P.contains(mids).all()
    quarter = 0.75 * V + 0.25 * np.roll(V, -1, axis=0)
    assert P.contains(quarter).all()
    # Within REL_EPS * s outside still counts as on the boundary; 1e-9 outside does not.
    tol = REL_EPS * length_scale(V)
    assert P.contains((3 + 0.5 * tol, 1.5)) and not P.contains((3 + 1e3 * tol, 1.5))
    assert not P.contains((1.5, 2.0))  # in the U's notch
    assert P.contains((1.5, 1.0)) and not P.contains((1.5, 1.0 + 1e-9))  # notch floor


def test_contains_single_vs_array_and_errors():
    P = Polygon(SQUARE)
    assert P.contains((0.5, 0.5)) is True
    out = P.contains([(0.5, 0.5), (2, 2)])
    assert out.dtype == bool and out.tolist() == [True, False]
    assert P.contains(np.zeros((0, 2))).shape == (0,)
    with pytest.raises(GeometryError, match=r"point \(current value: \[1, 2, 3\]\) must be \(x, y\)"):
        P.contains([1, 2, 3])
    with pytest.raises(GeometryError, match=r"must be finite"):
        P.contains((np.nan, 0))
    with pytest.raises(GeometryError, match=r"must be numbers"):
        P.contains("xy")


@pytest.mark.parametrize("seed", range(15))
def test_contains_vs_naive_random(seed):
    rng = np.random.default_rng(seed)
    V = random_simple(rng, radius=2.0, center=rng.uniform(-3, 3, 2))
    P = Polygon(V)
    pts = rng.uniform(P.vertices.min(0) - 0.2, P.vertices.max(0) + 0.2, size=(300, 2))
    # Keep points clear of the boundary: the fast test has a tolerance, naive has none.
    W = P.vertices
    d = np.array([min(naive.point_segment_distance(p, W[i], W[(i + 1) % len(W)]) for i in range(len(W))) for p in pts])
    pts = pts[d > 1e-9]
    expected = np.array([naive.point_in_polygon(p, W) for p in pts])
    np.testing.assert_array_equal(P.contains(pts), expected)
    assert 0 < expected.sum() < len(expected)


def test_contains_far_from_origin():
    P = Polygon(np.array(naive.LETTERS["E"]) + 1e6)
    assert P.contains((1e6 + 0.5, 1e6 + 0.5))
    assert not P.contains((1e6 + 2, 1e6 + 1.5))
    assert P.contains((1e6 + 3, 1e6 + 0.5))  # on the right edge


# ====================================================================== transforms
@pytest.mark.parametrize("seed", range(10))
def test_transformed_vs_naive(seed):
    rng = np.random.default_rng(seed)
    P = Polygon(random_simple(rng))
    q = (float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5)), float(rng.uniform(-10, 10)))
    Q = P.transformed(q)
    np.testing.assert_allclose(Q.vertices, naive.transform(P.vertices, q), atol=1e-12)
    assert Q.area == pytest.approx(P.area, rel=1e-12)
    assert Q.is_convex == P.is_convex
    # The same polygon under the identity; translated is the theta = 0 case.
    assert P.transformed(None) == P
    np.testing.assert_allclose(P.translated(q[:2]).vertices, P.transformed((q[0], q[1], 0.0)).vertices, atol=1e-15)


def test_transformed_hand_worked_and_errors():
    P = Polygon.box(2, 1)
    Q = P.transformed((1, 0, math.pi / 2))
    np.testing.assert_allclose(Q.vertices, [[1.5, -1], [1.5, 1], [0.5, 1], [0.5, -1]], atol=1e-15)
    with pytest.raises(GeometryError, match=r"pose \(current value: \(0, 0\)\) must have exactly three entries"):
        P.transformed((0, 0))
    with pytest.raises(GeometryError, match=r"must be finite"):
        P.transformed((0, 0, np.inf))
    with pytest.raises(GeometryError, match=r"offset"):
        P.translated((1, 2, 3))


# ====================================================================== constructors
def test_regular_and_box():
    P = Polygon.regular(4, math.sqrt(2), phase=math.pi / 4)
    assert P.area == pytest.approx(4.0) and P.is_convex and P.n == 4
    assert Polygon.regular(3, 2.0, center=(1, 1)).centroid.round(12).tolist() == [1.0, 1.0]
    B = Polygon.box(2, 1, center=(3, 4))
    assert B.vertices.tolist() == [[2, 3.5], [4, 3.5], [4, 4.5], [2, 4.5]]
    for bad in (2, 3.5, "x", math.inf, None):
        with pytest.raises(GeometryError, match=r"must be an integer >= 3"):
            Polygon.regular(bad)
    with pytest.raises(GeometryError, match=r"radius \(current value: 'a'\)"):
        Polygon.regular(4, "a")
    with pytest.raises(GeometryError, match=r"n \(current value: 2\) must be an integer >= 3"):
        Polygon.regular(2)
    with pytest.raises(GeometryError, match=r"radius \(current value: -1\) must be positive and finite"):
        Polygon.regular(5, -1)
    with pytest.raises(GeometryError, match=r"height \(current value: 0\) must be positive and finite"):
        Polygon.box(1, 0)


# ====================================================================== se2
def test_wrap_angle_range():
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(0.0) == 0.0
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle(2 * math.pi + 0.5) == pytest.approx(0.5)
    assert wrap_angle(-2 * math.pi - 0.5) == pytest.approx(-0.5)
    a = np.linspace(-50, 50, 10001)
    w = wrap_angle(a)
    assert isinstance(w, np.ndarray) and w.shape == a.shape
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    assert isinstance(wrap_angle(1.0), float)


@given(st.floats(-1e4, 1e4))
def test_wrap_angle_kernel_matches(theta):
    # Regression: the kernel once called math.fmod, which numba does not compile.
    w = wrap_angle(theta)
    assert -math.pi < w <= math.pi
    assert _wrap_angle(theta) == pytest.approx(w, abs=1e-9)
    assert math.cos(w) == pytest.approx(math.cos(theta), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(theta), abs=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_transforms_inverse_of_each_other(seed):
    rng = np.random.default_rng(seed)
    P = rng.uniform(-10, 10, (50, 2))
    q = rng.uniform(-10, 10, 3)
    W = transform_points(P, q)
    np.testing.assert_allclose(W, naive.transform(P, q), atol=1e-12)
    np.testing.assert_allclose(inverse_transform_points(W, q), P, atol=1e-12)
    np.testing.assert_allclose(transform_points(inverse_transform_points(P, q), q), P, atol=1e-12)
    out = np.empty_like(P)
    _transform(P, q[0], q[1], math.cos(q[2]), math.sin(q[2]), out)
    np.testing.assert_allclose(out, W, atol=1e-12)
    R = rotation(q[2])
    np.testing.assert_allclose(R @ R.T, np.eye(2), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_as_pose():
    assert as_pose(None).tolist() == [0, 0, 0]
    assert as_pose([1, 2, 3]).dtype == np.float64
    with pytest.raises(GeometryError, match=r"pose \(current value: \(1.0, nan, 0.0\)\) must be finite"):
        as_pose((1, np.nan, 0))
    with pytest.raises(GeometryError, match=r"exactly three entries \(x, y, theta\), got shape \(2,\)"):
        as_pose((1, 2))
    with pytest.raises(GeometryError, match=r"exactly three entries"):
        as_pose([[1, 2, 3]])
    with pytest.raises(GeometryError, match=r"q0 \(current value: 'abc'\) must be a sequence"):
        as_pose("abc", name="q0")
