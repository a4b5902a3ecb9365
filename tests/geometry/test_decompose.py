"""Convex decomposition (polyworld.geometry.decompose): ear clipping + Hertel-Mehlhorn.

Every decomposition is checked for the same properties: the pieces are strictly
convex CCW arrays that Polygon accepts unchanged, their vertices are vertices of the
polygon, their areas add up to the polygon's, their interiors are pairwise disjoint
(the area of each pairwise intersection, by a naive convex clip, is ~0), they cover the
polygon (random points: inside the polygon <=> inside some piece) and there are at
most 2 r + 1 of them for r reflex vertices (Hertel & Mehlhorn 1983).
"""

from __future__ import annotations

import math

import naive
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from polyworld import GeometryError, Polygon
from polyworld.geometry.decompose import convex_decomposition, triangulate


def _area(V, o) -> float:
    """Shoelace area about the local origin ``o`` (round-off at coordinates 1e6)."""
    return naive.polygon_area(np.asarray(V) - o)


def check_decomposition(V, n_points: int = 400, seed: int = 0) -> list[np.ndarray]:
    P = Polygon(V)
    W = P.vertices
    o = W[0]
    parts = convex_decomposition(W)
    r = naive.count_reflex(W)
    assert 1 <= len(parts) <= 2 * r + 1
    if r == 0:
        assert len(parts) == 1
    vertex_set = {tuple(v) for v in W.tolist()}
    for part in parts:
        assert isinstance(part, np.ndarray) and part.dtype == np.float64
        assert part.ndim == 2 and part.shape[1] == 2 and part.shape[0] >= 3
        # Clean: Polygon keeps it exactly as given (CCW, no repeated/collinear vertex).
        Q = Polygon(part)
        assert np.array_equal(Q.vertices, part)
        assert Q.is_convex
        k = len(part)
        for i in range(k):  # strictly convex: every vertex turns left
            assert naive.cross(part[i - 1] - o, part[i] - o, part[(i + 1) % k] - o) > 0.0
        assert {tuple(v) for v in part.tolist()} <= vertex_set
    total = sum(_area(p, o) for p in parts)
    assert total == pytest.approx(P.area, rel=1e-9)
    for i in range(len(parts)):
        for j in range(i):
            assert naive.convex_intersection_area(parts[i] - o, parts[j] - o) <= 1e-9 * P.area
    rng = np.random.default_rng(seed)
    lo, hi = W.min(axis=0), W.max(axis=0)
    pts = rng.uniform(lo, hi, size=(n_points, 2))
    inside = P.contains(pts)
    in_some = np.zeros(n_points, dtype=bool)
    for part in parts:
        in_some |= Polygon._from_clean(part).contains(pts)
    np.testing.assert_array_equal(inside, in_some)
    return parts


def plus_shape(scale: float = 1.0) -> np.ndarray:
    return scale * np.array(
        [(1, 0), (2, 0), (2, 1), (3, 1), (3, 2), (2, 2), (2, 3), (1, 3), (1, 2), (0, 2), (0, 1), (1, 1)], dtype=float
    )


# ---------------------------------------------------------------------- hand-worked cases
def test_convex_polygon_is_one_piece_a_copy():
    V = Polygon.regular(7).vertices
    parts = convex_decomposition(V)
    assert len(parts) == 1 and np.array_equal(parts[0], V)
    assert parts[0] is not V and parts[0].flags.writeable


def test_l_shape_two_pieces():
    parts = check_decomposition(naive.LETTERS["L"])
    assert len(parts) == 2


def test_plus_sign_drops_180_degree_vertices():
    # Merging the vertical bar lines up its edges at the four inner corners: the
    # corners become 180-degree vertices of that piece and must be dropped.
    parts = check_decomposition(plus_shape())
    assert len(parts) == 3
    assert sorted(len(p) for p in parts) == [4, 4, 4]


def test_triangle_and_square_notch():
    # A square with a triangular notch in its top edge (one reflex vertex).
    V = [(0, 0), (2, 0), (2, 2), (1, 1), (0, 2)]
    parts = check_decomposition(V)
    assert len(parts) == 2


@pytest.mark.parametrize("name", sorted(naive.LETTERS))
def test_letters(name):
    check_decomposition(naive.LETTERS[name])


@pytest.mark.parametrize("teeth", [2, 3, 5, 12])
def test_combs(teeth):
    parts = check_decomposition(naive.comb(teeth))
    # Hertel-Mehlhorn on a comb: every tooth is one piece at best; the bar in between
    # is cut at reflex vertices.  Bound: 2 r + 1 = 4 teeth - 3.
    assert teeth <= len(parts) <= 4 * teeth - 3


def test_thin_long_comb():
    check_decomposition(naive.comb(20, tooth_width=0.01, gap=0.02, height=10.0))


@pytest.mark.parametrize("points", [3, 5, 8, 17])
def test_stars(points):
    check_decomposition(naive.star(points, 1.0, 0.35, phase=0.3))


@pytest.mark.parametrize("turns", [1.0, 2.5])
def test_spirals(turns):
    check_decomposition(naive.spiral(turns, samples_per_turn=16))


@pytest.mark.slow
def test_big_spiral_and_star():
    parts = check_decomposition(naive.spiral(6.0, samples_per_turn=60), n_points=200)
    assert len(parts) <= 2 * naive.count_reflex(Polygon(naive.spiral(6.0, 60)).vertices) + 1
    rng = np.random.default_rng(3)
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    r = rng.uniform(0.3, 1.0, t.size)
    check_decomposition(np.column_stack([r * np.cos(t), r * np.sin(t)]), n_points=200)


@pytest.mark.parametrize("seed", range(40))
def test_random_simple(seed):
    rng = np.random.default_rng(seed)
    V = naive.random_simple(rng, int(rng.integers(4, 25)), radius=float(rng.uniform(0.1, 5)))
    check_decomposition(V, seed=seed)


@pytest.mark.parametrize("seed", range(10))
def test_random_convex_one_piece(seed):
    rng = np.random.default_rng(100 + seed)
    parts = check_decomposition(naive.random_convex(rng))
    assert len(parts) == 1


def test_hertel_mehlhorn_count_close_to_reflex_bound_on_average():
    # A quality figure, not just the bound: on star-shaped random 30-gons the greedy
    # longest-diagonal-first order gives about r + 1 pieces (the optimum is at least
    # ceil(r / 2) + 1).  Measured mean ratio parts / (r + 1): ~1.0.
    rng = np.random.default_rng(7)
    ratios = []
    for _ in range(30):
        W = Polygon(naive.random_simple(rng, 30)).vertices
        ratios.append(len(convex_decomposition(W)) / (naive.count_reflex(W) + 1))
    assert np.mean(ratios) < 1.3


@given(
    st.lists(st.floats(0.2, 1.0), min_size=4, max_size=16),
    st.floats(0.0, 0.9),
    st.floats(-5.0, 5.0),
)
def test_hypothesis_star_shaped(radii, jitter, shift):
    k = len(radii)
    t = 2 * np.pi * (np.arange(k) + jitter * np.sin(np.arange(k) * 1.7) * 0.45) / k
    r = np.asarray(radii)
    V = np.column_stack([r * np.cos(t), r * np.sin(t)]) + shift
    check_decomposition(V, n_points=100)


# ---------------------------------------------------------------------- degenerate input
def test_collinear_input_vertices_cleaned_by_polygon_first():
    V = naive.LETTERS["U"]
    # Insert midpoints on every edge: Polygon drops them again.
    W = np.concatenate([np.stack([V, 0.5 * (V + np.roll(V, -1, axis=0))], axis=1).reshape(-1, 2)])
    P = Polygon(W)
    np.testing.assert_array_equal(P.vertices, V)
    parts = P.convex_parts()
    assert all(isinstance(p, Polygon) and p.is_convex for p in parts)
    check_decomposition(W)


def test_collinear_vertices_given_directly_are_dropped_from_pieces():
    # convex_decomposition tolerates collinear vertices (it is documented to expect
    # clean input, but must not emit a collinear vertex even then).
    rect = np.array([(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (0, 1)], dtype=float)
    parts = convex_decomposition(rect)
    assert len(parts) == 1
    assert sorted(map(tuple, parts[0].tolist())) == [(0.0, 0.0), (0.0, 1.0), (2.0, 0.0), (2.0, 1.0)]
    V = naive.LETTERS["E"]
    W = np.stack([V, 0.5 * (V + np.roll(V, -1, axis=0))], axis=1).reshape(-1, 2)
    parts = convex_decomposition(W)
    for p in parts:
        assert np.array_equal(Polygon(p).vertices, p)
    assert sum(naive.polygon_area(p) for p in parts) == pytest.approx(naive.polygon_area(V), rel=1e-12)


@pytest.mark.parametrize("width", [1e-3, 1e-6, 1e-9])
def test_very_thin_spike(width):
    # A unit square with a spike 3 long and `width` wide at its base on the top edge.
    V = [(0, 0), (1, 0), (1, 1), (0.5 + width / 2, 1), (0.5, 4), (0.5 - width / 2, 1), (0, 1)]
    check_decomposition(V)


def test_very_thin_star_spikes():
    check_decomposition(naive.star(12, 1.0, 1e-3))


@pytest.mark.parametrize("name", ["L", "E"])
def test_shifted_by_1e6(name):
    V = naive.LETTERS[name] + 1e6
    parts = check_decomposition(V)
    assert len(parts) == len(convex_decomposition(naive.LETTERS[name]))


def test_shifted_comb_and_star_1e6():
    check_decomposition(naive.comb(4) + np.array([1e6, -1e6]))
    check_decomposition(naive.star(7) * 3 + 1e6)


def test_edge_1e_3_long():
    # A U whose inner corner is cut by an edge 1e-3 long.
    V = np.array([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1.001), (1.999, 1), (1, 1), (1, 3), (0, 3)])
    Ve = np.array([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1 + 1e-3), (2 - 1e-3, 1), (1, 1), (1, 3), (0, 3)])
    for W in (V, Ve, Ve + 1e6):
        check_decomposition(W)


def test_nearly_collinear_reflex_vertex():
    # A reflex vertex 1e-9 below the line of its neighbours (well above REL_EPS).
    V = [(0, 0), (2, 0), (2, 1), (1, 1 - 1e-9), (0, 1)]
    parts = check_decomposition(V)
    assert len(parts) == 2


def test_cw_input_through_polygon():
    V = naive.LETTERS["E"][::-1]
    parts = Polygon(V).convex_parts()
    assert sum(p.area for p in parts) == pytest.approx(10.0, rel=1e-12)


# ---------------------------------------------------------------------- Polygon.convex_parts
def test_convex_parts_convex_returns_self_and_caches():
    P = Polygon.box(2, 1)
    assert P.convex_parts() == [P] and P.convex_parts()[0] is P
    Q = Polygon(naive.comb(3))
    a, b = Q.convex_parts(), Q.convex_parts()
    assert a == b and all(x is y for x, y in zip(a, b))
    assert all(np.array_equal(p.vertices, Polygon(p.vertices).vertices) for p in a)


# ---------------------------------------------------------------------- triangulate
@pytest.mark.parametrize("seed", range(10))
def test_triangulate_random(seed):
    rng = np.random.default_rng(500 + seed)
    W = Polygon(naive.random_simple(rng, 15)).vertices
    T = triangulate(W)
    assert T.shape == (W.shape[0] - 2, 3) and T.dtype == np.int64
    areas = [naive.polygon_area(W[t]) for t in T]
    assert min(areas) > 0.0
    assert sum(areas) == pytest.approx(naive.polygon_area(W), rel=1e-12)
    for i in range(len(T)):
        for j in range(i):
            assert naive.convex_intersection_area(W[T[i]], W[T[j]]) <= 1e-12


# ---------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    "V, match",
    [
        ([[0, 0], [1, 0]], r"shape \(n, 2\) with n >= 3, got shape \(2, 2\)"),
        ([0, 1, 2], r"got shape \(3,\)"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], r"got shape \(3, 3\)"),
        ([[0, 0], [1, np.nan], [0, 1]], r"vertices \[1\] of V are not finite"),
        ([[0, 0], [1, np.inf], [0, 1], [-np.inf, 0]], r"vertices \[1, 3\] of V are not finite"),
        ([[0, 0], [0, 1], [1, 0]], r"counter-clockwise with positive area"),
        ([[0, 0], [1, 0], [2, 0]], r"counter-clockwise with positive area"),
        ([["a", "b"], [1, 0], [0, 1]], r"V must be an \(n, 2\) array of numbers"),
    ],
)
def test_errors(V, match):
    with pytest.raises(GeometryError, match=match):
        convex_decomposition(V)
    with pytest.raises(ValueError):
        triangulate(V)


def test_accepts_polygon():
    P = Polygon(naive.LETTERS["U"])
    assert [p.tolist() for p in convex_decomposition(P)] == [p.tolist() for p in convex_decomposition(P.vertices)]
    assert math.isclose(sum(naive.polygon_area(p) for p in convex_decomposition(P)), 7.0)
