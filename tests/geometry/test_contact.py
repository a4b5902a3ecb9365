"""Tests of the contact-based intersection test (seed F.2, eqs. F.2-F.6)."""

from __future__ import annotations

import math

import naive
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from polyworld import GeometryError, Polygon
from polyworld.geometry.contact import (
    _SCAN_MAX_PAIRS,
    Contact,
    _intersects_convex,
    _intersects_convex_pose,
    _separated_scan,
    _separated_walk,
    contacts,
    intersects,
)

# The robot and obstacle of the contacts() doctest, like the seed's figure F.6.
ROBOT = Polygon([(0.0, -1.0), (1.0, -0.4), (-1.0, 1.0)])
OBSTACLE = Polygon([(0.0, 0.0), (3.0, 0.5), (2.5, 2.5), (0.5, 2.0)])


def random_pair(rng, spread=1.6, nmax=10):
    R = naive.random_convex(rng, int(rng.integers(3, nmax)))
    O = naive.random_convex(rng, int(rng.integers(3, nmax)), radius=rng.uniform(0.3, 1.5),
                            center=rng.uniform(-spread, spread, 2))
    q = (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi))
    return R, O, q


# ---------------------------------------------------------------------- the seed's figure F.7
def test_figure_f7_table():
    C = contacts(ROBOT, OBSTACLE, 0.0)
    got = [(c.kind, c.robot_index, c.obstacle_index) for c in C]
    # The seed's table, 1-based: (E1R, o4), (E2R, o1), (E3R, o3), (E1W, r3), (E2W, r3), (E3W, r1), (E4W, r2).
    assert got == [("A", 0, 3), ("A", 1, 0), ("A", 2, 2), ("B", 2, 0), ("B", 2, 1), ("B", 0, 2), ("B", 1, 3)]
    # F.7(a): all satisfied; F.7(b): exactly one (the first) violated.
    assert all(c.f((1.5, 1.0)) <= 0 for c in C)
    assert [c.f((0.0, 2.8)) > 0 for c in C] == [True] + [False] * 6
    assert intersects(ROBOT, OBSTACLE, (1.5, 1.0, 0.0)) and not intersects(ROBOT, OBSTACLE, (0.0, 2.8, 0.0))


def test_contact_fields_match_the_seed_formulas():
    """halfspace, normal and f() agree with eqs. F.4 and F.6 written out."""
    rng = np.random.default_rng(11)
    for _ in range(100):
        R, O, (x, y, t) = random_pair(rng)
        Rp, Op = Polygon(R), Polygon(O)
        Rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
        for c in contacts(Rp, Op, t):
            assert isinstance(c, Contact)
            assert abs(np.hypot(*c.normal) - 1) < 1e-12
            r_world = Rot @ Rp.vertices[c.robot_index] + (x, y)
            if c.kind == "A":
                i, j = c.robot_index, c.obstacle_index
                np.testing.assert_allclose(c.normal, Rot @ Rp.normals[i], atol=1e-12)
                f = c.normal @ (Op.vertices[j] - r_world)  # eq. F.4
                np.testing.assert_allclose(c.halfspace[:2], -c.normal)
            else:
                i, j = c.robot_index, c.obstacle_index
                np.testing.assert_allclose(c.normal, Op.normals[j])
                f = c.normal @ (r_world - Op.vertices[j])  # eq. F.6
                np.testing.assert_allclose(c.halfspace[:2], c.normal)
            a, b, cc = c.halfspace
            assert abs(a * x + b * y - cc - f) < 1e-12
            assert abs(c.f((x, y)) - f) < 1e-12
            assert abs(c.f((x, y, t)) - f) < 1e-12
            np.testing.assert_array_equal(c.obstacle_vertex, Op.vertices[c.obstacle_index])
            np.testing.assert_array_equal(c.robot_vertex, Rp.vertices[c.robot_index])


def test_contact_f_at_another_heading():
    c = contacts(ROBOT, OBSTACLE, 0.0)[0]
    t = 0.7
    Rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    n = Rot @ ROBOT.normals[c.robot_index]
    r = Rot @ ROBOT.vertices[c.robot_index] + (0.3, -0.2)
    assert abs(c.f((0.3, -0.2, t)) - n @ (OBSTACLE.vertices[c.obstacle_index] - r)) < 1e-12
    assert c.halfspace.flags.writeable is False and c.normal.flags.writeable is False
    assert "robot edge 0" in repr(c)


def applicable(P, Q):
    """Every (edge k of P, vertex j of Q) with ``n_k . (q_{j-1} - q_j) >= 0`` and ``n_k . (q_{j+1} - q_j) >= 0``,
    ``n_k`` the outward normal of edge k: F.3 with P the robot, F.5 with P the obstacle, by brute force."""
    n, m = len(P), len(Q)
    pairs = []
    for k in range(n):
        e = P[(k + 1) % n] - P[k]
        normal = np.array([e[1], -e[0]]) / np.hypot(*e)
        for j in range(m):
            if (Q[j - 1] - Q[j]) @ normal >= 0 and (Q[(j + 1) % m] - Q[j]) @ normal >= 0:
                pairs.append((k, j))
    return pairs


def test_contacts_applicability_brute_force():
    """contacts() lists exactly the pairs satisfying F.3 / F.5, one per edge when no edges are parallel."""
    rng = np.random.default_rng(12)
    for _ in range(200):
        R, O, (_, _, t) = random_pair(rng)
        Rw = naive.transform(R, (0, 0, t))
        expect = [("A", i, j) for i, j in applicable(Rw, O)] + [("B", i, j) for j, i in applicable(O, Rw)]  # F.3, F.5
        got = [(c.kind, c.robot_index, c.obstacle_index) for c in contacts(R, O, t)]
        assert got == expect
        assert len(got) == len(R) + len(O)  # random shapes: no parallel edges


def test_parallel_edges_give_both_contacts():
    """Seed: F.3 holds with equality when an obstacle edge is coincident with a robot edge."""
    sq = Polygon.box(1, 1)
    C = contacts(sq, Polygon.box(2, 2, center=(3, 0)), 0.0)
    assert len(C) == 16  # each of 4 robot edges meets both ends of the parallel obstacle edge, and back
    # Robot edge 1 (x = +0.5, normal +x) touches the obstacle's left edge, vertices 0 and 3.
    A1 = sorted(c.obstacle_index for c in C if c.kind == "A" and c.robot_index == 1)
    assert A1 == [0, 3]
    rows = {tuple(np.round(c.halfspace, 12)) for c in C}
    assert len(rows) == 4  # pairs of coinciding half-spaces: the C-obstacle is a 3 x 3 box
    np.testing.assert_allclose(
        Polygon.from_halfplanes([c.halfspace for c in C]).area, 9.0
    )


# ---------------------------------------------------------------------- intersects vs references
def test_intersects_matches_naive_random_convex():
    rng = np.random.default_rng(1)
    hits = 0
    for _ in range(1500):
        R, O, q = random_pair(rng)
        want = naive.polygons_intersect(naive.transform(R, q), O)
        got = intersects(R, O, q)
        assert got == want, (R.tolist(), O.tolist(), q)
        Rw = naive.transform(R, q)
        assert _intersects_convex(Rw, O) == want
        assert _intersects_convex(O, Rw) == want  # A and B swapped
        assert intersects(O, Rw) == want
        hits += want
    assert 300 < hits < 1200  # both outcomes well represented


def test_intersects_equals_all_contact_halfspaces():
    """Seed F.2: collision iff every applicable half-space F.4 / F.6 holds."""
    rng = np.random.default_rng(2)
    for _ in range(300):
        R, O, q = random_pair(rng)
        C = contacts(R, O, q[2])
        assert intersects(R, O, q) == all(c.f(q[:2]) <= 0 for c in C)


def test_scan_and_walk_agree_on_large_polygons():
    rng = np.random.default_rng(3)
    for _ in range(400):
        n, m = int(rng.integers(3, 40)), int(rng.integers(3, 40))
        P = naive.random_convex(rng, n)
        Q = naive.random_convex(rng, m, radius=rng.uniform(0.2, 2), center=rng.uniform(-2.5, 2.5, 2))
        assert _separated_scan(P, Q, 0.0) == _separated_walk(P, Q, 0.0)
        assert _separated_scan(Q, P, 0.0) == _separated_walk(Q, P, 0.0)
        if len(P) * len(Q) > _SCAN_MAX_PAIRS:
            assert _intersects_convex(P, Q) == naive.polygons_intersect(P, Q)


@pytest.mark.parametrize("shift", [0.0, 1e6])
def test_walk_on_large_touching_polygons(shift):
    """Regular 64-gons (the walk, nearly parallel neighbouring edges) touching edge to edge."""
    P = Polygon.regular(64, 1.0, center=(shift, shift), phase=math.pi / 64)  # vertical edge at x = apothem
    apothem = math.cos(math.pi / 64)
    assert len(P) ** 2 > _SCAN_MAX_PAIRS
    d = np.array([2 * apothem, 0.0])  # edge against edge
    Q = P.vertices + d
    rolled = Polygon.regular(64, 1.0, center=(shift, shift))  # a vertex at angle 0
    assert _intersects_convex(np.asarray(P.vertices), Q)
    assert not _intersects_convex(np.asarray(P.vertices), Q + (1e-5, 0.0))
    assert _intersects_convex(np.asarray(P.vertices), Q - (1e-5, 0.0))
    assert intersects(rolled, rolled.translated((2.0, 0.0)))  # vertex on vertex at (1, 0)
    assert not intersects(rolled, rolled.translated((2.0 + 1e-5, 0.0)))


@pytest.mark.parametrize("nmax", [10, 40])  # scan, then mostly the walk in the robot frame
def test_pose_kernel_matches_world_kernel(nmax):
    rng = np.random.default_rng(4)
    for _ in range(500):
        R, O, (x, y, t) = random_pair(rng, nmax=nmax)
        got = _intersects_convex_pose(R, O, x, y, math.cos(t), math.sin(t))
        assert got == _intersects_convex(naive.transform(R, (x, y, t)), O)
        assert got == naive.polygons_intersect(naive.transform(R, (x, y, t)), O)


# ---------------------------------------------------------------------- degenerate geometry
def touching_offsets():
    """Boxes placed exactly touching: along an edge, at a corner, and just apart."""
    return [((1.0, 0.0), True), ((1.0, 1.0), True), ((0.0, -1.0), True), ((1.0, 0.5), True),
            ((1.0 + 1e-9, 0.0), False), ((1.0 + 1e-9, 1.0 + 1e-9), False), ((0.5, 1.0), True)]


@pytest.mark.parametrize("offset,want", touching_offsets())
def test_touching_boxes(offset, want):
    sq = Polygon.box(1, 1)
    assert intersects(sq, sq, (*offset, 0.0)) is want
    assert intersects(sq, sq.translated(offset)) is want
    assert intersects(sq.translated(offset), sq) is want  # A and B swapped


def test_vertex_touching_edge_after_rotation():
    sq = Polygon.box(1, 1)
    h = math.sqrt(0.5)
    assert intersects(sq, sq, (0.5 + h, 0.0, math.pi / 4))  # corner on the edge
    assert intersects(sq, sq, (0.5 + h, 0.3, math.pi / 4))
    assert not intersects(sq, sq, (0.5 + h + 1e-9, 0.0, math.pi / 4))
    # corner touching corner, diagonal
    assert intersects(sq, sq, (0.5 + h, 0.5 + h, math.pi / 4)) is False
    assert intersects(sq, sq, (0.5 + h - 1e-9, 0.5, math.pi / 4))


def test_vertex_to_vertex_touch():
    tri = Polygon([(0, 0), (1, 0), (0, 1)])
    other = Polygon([(1, 0), (2, -1), (2, 1)])  # shares vertex (1, 0) only
    assert intersects(tri, other) and intersects(other, tri)
    assert not intersects(tri, other.translated((1e-9, 0)))


def test_short_edge_and_far_coordinates():
    rng = np.random.default_rng(5)
    sliver = Polygon([(0, 0), (1e-3, 0), (0.5, 0.4)])  # one edge 1e-3 long
    for shift in (0.0, 1e6):
        d = np.array([shift, -shift])
        for _ in range(200):
            O = naive.random_convex(rng, center=rng.uniform(-1.5, 1.5, 2))
            q = (rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-3, 3))
            want = naive.polygons_intersect(naive.transform(sliver.vertices, q), O)
            assert intersects(sliver, O + d, (q[0] + d[0], q[1] + d[1], q[2])) == want
    # Touching exactly at 1e6: a box resting on another along an edge and at a corner.
    big = 1e6
    a = Polygon.box(1, 1, center=(big, big))
    assert intersects(a, Polygon.box(1, 1, center=(big + 1, big)))
    assert intersects(a, Polygon.box(1, 1, center=(big + 1, big + 1)))
    assert not intersects(a, Polygon.box(1, 1, center=(big + 1 + 1e-5, big)))


def test_repeated_and_collinear_vertices():
    messy = [(0, 0), (0.5, 0), (1, 0), (1, 0), (1, 1), (0, 1), (0, 0.5)]
    clean = Polygon.box(1, 1, center=(0.5, 0.5))
    rng = np.random.default_rng(6)
    for _ in range(100):
        O, q = naive.random_convex(rng, center=rng.uniform(-1.5, 2.5, 2)), tuple(rng.uniform(-1, 1, 3))
        assert intersects(messy, O, q) == intersects(clean, O, q)
    assert len(contacts(messy, Polygon.box(1, 1, center=(5, 5)), 0.3)) == 8


# ---------------------------------------------------------------------- non-convex through parts
@pytest.mark.slow
def test_nonconvex_matches_naive():
    rng = np.random.default_rng(7)
    hits = 0
    for _ in range(1000):
        A = naive.random_simple_checked(rng)
        B = naive.random_simple_checked(rng, center=rng.uniform(-1.8, 1.8, 2))
        q = (rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-math.pi, math.pi))
        want = naive.polygons_intersect(naive.transform(A, q), B)
        assert intersects(A, B, q) == want, (A.tolist(), B.tolist(), q)
        hits += want
    assert 200 < hits < 900


def test_nonconvex_small():
    U = Polygon([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)])  # a U
    pin = Polygon.box(0.8, 0.8)
    assert not intersects(pin, U, (1.5, 2.0, 0.0))  # inside the notch, clear of the walls
    assert intersects(pin, U, (1.5, 2.0, math.pi / 4))  # rotated, its corners reach the walls
    assert intersects(pin, U, (1.5, 1.4, 0.0))  # resting on the notch floor
    assert not intersects(pin, U, (1.5, 1.4 + 1e-9, 0.0))
    assert intersects(pin, U, (1.1, 2.0, 0.0))  # touching the left wall
    assert intersects(U, pin.translated((1.5, 0.5)))  # symmetric, both in the world frame
    assert not intersects(U, pin.translated((1.5, 2.5)))


# ---------------------------------------------------------------------- hypothesis
coord = st.floats(-2, 2, allow_nan=False)


@given(x=coord, y=coord, t=st.floats(-4, 4, allow_nan=False), dx=st.floats(-1e3, 1e3), dy=st.floats(-1e3, 1e3))
def test_translation_invariance(x, y, t, dx, dy):
    """Moving both shapes by the same vector changes nothing (away from touching)."""
    R, O = ROBOT, OBSTACLE
    inter = intersects(R, O, (x, y, t))
    for ex, ey in ((1e-6, 0), (-1e-6, 0), (0, 1e-6), (0, -1e-6)):
        if intersects(R, O, (x + ex, y + ey, t)) != inter:
            return  # within 1e-6 of touching: the shifted answer may differ by round-off
    assert intersects(R, O.translated((dx, dy)), (x + dx, y + dy, t)) == inter


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize("pose", [(0, 0, math.nan), (math.inf, 0, 0), (0, 0), "abc"])
def test_bad_pose(pose):
    with pytest.raises(GeometryError, match="pose"):
        intersects(ROBOT, OBSTACLE, pose)


def test_bad_theta_and_nonconvex_contacts():
    with pytest.raises(GeometryError, match=r"theta \(current value: nan\) must be a finite number"):
        contacts(ROBOT, OBSTACLE, math.nan)
    with pytest.raises(GeometryError, match="must be a finite number"):
        contacts(ROBOT, OBSTACLE, "x")
    L = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
    with pytest.raises(GeometryError, match="obstacle is not convex.*convex_parts"):
        contacts(ROBOT, L, 0.0)
    with pytest.raises(GeometryError, match="robot is not convex"):
        contacts(L, OBSTACLE, 0.0)
    with pytest.raises(GeometryError, match="robot"):
        intersects([(0, 0), (1, 1)], OBSTACLE)
    with pytest.raises(GeometryError, match="pose"):
        contacts(ROBOT, OBSTACLE, 0.0)[0].f((0.0, math.nan))
