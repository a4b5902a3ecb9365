"""Tests of polyworld.sim.motion (dynamics, conservative advancement) and polyworld.geometry.lidar (ray casting).

Every overlap and tunnelling check is made with tests/naive.py (edge-by-edge tests in
plain Python), independently of the GJK and contact kernels under test.
"""

from __future__ import annotations

import math

import naive
import numpy as np
import pytest

from polyworld.constants import CONTACT_SKIN
from polyworld.errors import GeometryError
from polyworld.geometry.lidar import (  # fmt: skip
    G_NE,
    G_NX,
    G_NY,
    _cast_rays,
    _cast_rays_grid,
    _cast_rays_grid_scaled,
    _ray_edge,
    cast_rays,
    lidar_grid,
    ray_angles,
)
from polyworld.geometry.polygon import Polygon, pack_parts
from polyworld.sim.motion import _wrap_angle, advance, integrate

BOX = Polygon.box(0.5, 0.3)
LSHAPE = Polygon([(-0.3, -0.3), (0.3, -0.3), (0.3, -0.1), (-0.1, -0.1), (-0.1, 0.3), (-0.3, 0.3)])


def random_polygon(rng, convex: bool, radius: float, center=(0.0, 0.0)) -> Polygon:
    """A random Polygon from tests/naive.py, retried where the generator gives a non-simple one."""
    while True:
        V = naive.random_convex(rng, radius=radius, center=center) if convex else naive.random_simple(rng, radius=radius, center=center)
        try:
            return Polygon(V)
        except GeometryError:
            continue


def overlaps(robot: Polygon, pose, obstacles) -> bool:
    """The robot at ``pose`` meets an obstacle: tests/naive.py, closed shapes."""
    V = naive.transform(robot.vertices, pose)
    return any(naive.polygons_intersect(V, np.asarray(O.vertices)) for O in obstacles)


def clearance(robot: Polygon, pose, obstacles) -> float:
    V = naive.transform(robot.vertices, pose)
    return min(naive.polygon_distance(V, np.asarray(O.vertices)) for O in obstacles)


def swept_overlaps(robot, q0, dq, t, obstacles, n=200) -> bool:
    """Any of ``n + 1`` poses ``q0 + s dq``, ``s`` in ``[0, t]``, meets an obstacle."""
    q0 = np.asarray(q0, dtype=float)
    dq = np.asarray(dq, dtype=float)
    return any(overlaps(robot, q0 + s * dq, obstacles) for s in np.linspace(0.0, t, n + 1))


# ----------------------------------------------------------------------------- dynamics
def test_integrate_hand_cases():
    # straight ahead, at heading pi/2: moves along +y
    assert np.allclose(integrate((1, 2, math.pi / 2), (1.0, 0.0, 0.0), 0.5), [1.0, 2.5, math.pi / 2])
    # strafe left at heading 0: +y
    assert np.allclose(integrate((0, 0, 0), (0.0, 2.0, 0.0), 0.25), [0.0, 0.5, 0.0])
    # turning: midpoint heading; w dt = pi/2, heading at midpoint pi/4
    q = integrate((0, 0, 0), (1.0, 0.0, math.pi), 0.5)
    assert np.allclose(q, [0.5 * math.cos(math.pi / 4), 0.5 * math.sin(math.pi / 4), math.pi / 2])
    # angle wraps to (-pi, pi]
    q = integrate((0, 0, 3.0), (0.0, 0.0, 1.0), 1.0)
    assert -math.pi < q[2] <= math.pi and math.isclose(q[2], 4.0 - 2 * math.pi)


@pytest.mark.parametrize(
    "bad, match",
    [
        (dict(velocity=(np.nan, 0, 0)), "velocity"),
        (dict(velocity=(1, 0)), "velocity"),
        (dict(dt=0.0), "dt"),
        (dict(dt=math.inf), "dt"),
        (dict(pose=(0, 0)), "pose"),
    ],
)
def test_integrate_bad_input(bad, match):
    args = dict(pose=(0, 0, 0), velocity=(1, 0, 0), dt=0.1) | bad
    with pytest.raises(GeometryError, match=match):
        integrate(args["pose"], args["velocity"], args["dt"])


def test_wrap_angle_kernel():
    for t in [0.0, math.pi, -math.pi, 1.5 * math.pi, -1.5 * math.pi, 7.0, -7.0, 1e6, 2 * math.pi]:
        w = _wrap_angle(t)
        assert -math.pi < w <= math.pi
        assert math.isclose(math.cos(w), math.cos(t), abs_tol=1e-9) and math.isclose(math.sin(w), math.sin(t), abs_tol=1e-9)
    assert _wrap_angle(-math.pi) == math.pi


# ----------------------------------------------------------------------------- advancement
def test_free_motion_is_exact():
    O = [Polygon.box(1, 1, center=(5, 5))]
    r = advance(BOX, O, (0, 0, 0.3), (1.0, -0.5, 0.2))
    assert not r.collided and r.t == 1.0
    assert np.allclose(r.pose, [1.0, -0.5, 0.5], atol=0, rtol=0)  # nothing in reach: q0 + dq exactly
    assert math.isclose(r.clearance, clearance(BOX, r.pose, O), rel_tol=1e-9)


def test_no_motion():
    O = [Polygon.box(1, 1, center=(2, 0))]
    r = advance(BOX, O, (0, 0, 0), (0, 0, 0))
    assert not r.collided and r.t == 1.0 and np.array_equal(r.pose, [0.0, 0.0, 0.0])


@pytest.mark.parametrize("shift", [0.0, 1e6])
@pytest.mark.parametrize("robot", [BOX, LSHAPE, Polygon.box(0.8, 0.05)], ids=["box", "lshape", "rod"])
@pytest.mark.parametrize("dtheta", [0.0, 0.7, -2.0])
def test_thin_wall_never_tunnels(robot, dtheta, shift):
    """Driven far past a wall 0.005 thick, the robot stops before it, never on or beyond it."""
    wall = Polygon.box(0.005, 6.0, center=(shift + 2.0, shift))
    for speed in (0.5, 3.0, 50.0):
        q0 = (shift, shift, 0.2)
        r = advance(robot, [wall], q0, (speed, 0.0, dtheta))
        # a speed of 0.5 cannot reach the wall with this robot; the others must hit it
        assert r.collided == (speed > 1.0)
        assert r.pose[0] < shift + 2.0  # never on the far side
        assert not overlaps(robot, r.pose, [wall])
        assert not swept_overlaps(robot, q0, (speed, 0.0, dtheta), r.t, [wall], n=100)
        if r.collided:
            # stopped at first contact: clearance of the order of CONTACT_SKIN
            assert CONTACT_SKIN * 0.5 <= r.clearance <= 1e-4 * max(1.0, shift * 1e-6)


def test_thin_wall_diagonal_and_fast_spin():
    wall = Polygon([(2, -3), (2.005, -3), (2.005, 3), (2, 3)])
    robot = Polygon.box(1.0, 0.1)  # a long rod: rotation sweeps far
    for q0, dq in [((0, 0, 0), (10, 10, 0)), ((1.6, 0, math.pi / 2), (0, 0, 40.0)), ((0, 1, 0), (5, -1, 3))]:
        r = advance(robot, [wall], q0, dq)
        assert r.collided
        assert not overlaps(robot, r.pose, [wall])
        assert not swept_overlaps(robot, q0, dq, r.t, [wall], n=400)


def test_escape_after_contact():
    """At contact the robot can move away (but not further in)."""
    wall = Polygon.box(0.005, 6.0, center=(2.0, 0.0))
    r = advance(BOX, [wall], (0, 0, 0), (3, 0, 0))
    assert r.collided
    again = advance(BOX, [wall], r.pose, (0.5, 0, 0))
    assert again.collided and again.t < 1e-3 and not overlaps(BOX, again.pose, [wall])
    back = advance(BOX, [wall], r.pose, (-0.5, 0.1, 0))
    assert not back.collided and back.t == 1.0
    # sliding along the wall (tangential motion) is not closing in
    slide = advance(BOX, [wall], r.pose, (0.0, 1.0, 0.0))
    assert not slide.collided and slide.t == 1.0


def test_touching_edge_and_vertex_start_raise():
    O = [Polygon.box(1, 1, center=(1.0, 0.0))]
    with pytest.raises(GeometryError, match="contact"):
        advance(Polygon.box(1, 1), O, (0, 0, 0), (-1, 0, 0))  # edge on edge
    with pytest.raises(GeometryError, match="contact"):
        advance(Polygon.box(1, 1), O, (0, 1.0, 0), (-1, 0, 0))  # corner on corner


@pytest.mark.parametrize("seed", range(4))
def test_random_sweeps_against_naive(seed):
    """Random robots (convex and not), obstacles and motions: no overlap anywhere along the path."""
    rng = np.random.default_rng(seed)
    n_collided = 0
    for trial in range(25):
        robot = random_polygon(rng, convex=trial % 2 == 0, radius=0.4)
        obstacles = [random_polygon(rng, rng.random() < 0.5, 0.6, rng.uniform(-3, 3, 2)) for _ in range(5)]
        if rng.random() < 0.5:  # a sliver 1e-3 thick
            c = rng.uniform(-2, 2, 2)
            obstacles.append(Polygon.box(1e-3, 3.0, center=c))
        for _ in range(50):
            q0 = np.array([*rng.uniform(-4, 4, 2), rng.uniform(-math.pi, math.pi)])
            if not overlaps(robot, q0, obstacles):
                break
        dq = np.array([*rng.uniform(-4, 4, 2), rng.uniform(-3, 3)])
        r = advance(robot, obstacles, q0, dq)
        n_collided += r.collided
        assert 0.0 <= r.t <= 1.0
        assert not overlaps(robot, r.pose, obstacles)
        assert not swept_overlaps(robot, q0, dq, r.t, obstacles, n=60)
        if not r.collided:
            assert r.t == 1.0
        else:
            assert r.clearance <= 1e-4
    assert n_collided >= 3  # the test exercised contacts


def test_advance_bad_input():
    O = [Polygon.box(1, 1, center=(5, 5))]
    with pytest.raises(GeometryError, match="delta"):
        advance(BOX, O, (0, 0, 0), (np.nan, 0, 0))
    with pytest.raises(GeometryError, match="pose"):
        advance(BOX, O, (0, np.inf, 0), (1, 0, 0))
    with pytest.raises(GeometryError, match="robot"):
        advance([(0, 0), (1, 0)], O, (0, 0, 0), (1, 0, 0))


def test_pack_parts_nonconvex():
    V, off, own = pack_parts([LSHAPE, BOX])
    assert off[0] == 0 and off[-1] == V.shape[0]
    assert own.tolist().count(1) == 1 and own.tolist().count(0) >= 2
    area = sum(naive.polygon_area(V[off[j] : off[j + 1]]) for j in range(len(off) - 1) if own[j] == 0)
    assert math.isclose(area, LSHAPE.area)


# ----------------------------------------------------------------------------- lidar
def naive_ray(p, u, obstacles, max_range):
    """Smallest t >= 0 with p + t u on an obstacle edge, by solving each edge's 2x2 system."""
    best = max_range
    for O in obstacles:
        V = np.asarray(O.vertices)
        for i in range(len(V)):
            a, b = V[i], V[(i + 1) % len(V)]
            M = np.array([[u[0], a[0] - b[0]], [u[1], a[1] - b[1]]])
            if abs(np.linalg.det(M)) < 1e-15:
                for q in (a, b):  # parallel: the end vertices, if on the ray
                    w = q - p
                    t = float(w @ u)
                    if t >= 0 and abs(w[0] * u[1] - w[1] * u[0]) < 1e-12:
                        best = min(best, t)
                continue
            t, s = np.linalg.solve(M, a - p)
            if t >= 0 and -1e-12 <= s <= 1 + 1e-12:
                best = min(best, t)
    return best


def test_lidar_hand_cases():
    sq = Polygon.box(1, 1, center=(2.0, 0.0))
    # straight at the face, grazing the corner (1.5, 0.5) exactly, and missing
    r = cast_rays([sq], (0.0, 0.0), [0.0, math.atan2(0.5, 1.5), math.atan2(0.6, 1.5)], 10.0)
    assert math.isclose(r[0], 1.5) and math.isclose(r[1], math.hypot(1.5, 0.5)) and r[2] == 10.0
    # a ray along an edge's line hits the edge's near end vertex
    assert math.isclose(cast_rays([sq], (0.0, 0.5), [0.0], 10.0)[0], 1.5)
    # the ray starts on an edge: range 0
    assert cast_rays([sq], (1.5, 0.0), [0.0], 10.0)[0] == 0.0
    # with a pose, angles are relative to the heading
    assert math.isclose(cast_rays([sq], (0.0, 0.0, math.pi / 2), [-math.pi / 2], 10.0)[0], 1.5)
    # capped at max_range
    assert cast_rays([sq], (0.0, 0.0), [0.0], 1.0)[0] == 1.0


@pytest.mark.parametrize("seed", range(3))
def test_lidar_against_naive(seed):
    rng = np.random.default_rng(seed)
    obstacles = [random_polygon(rng, False, 0.8, rng.uniform(-4, 4, 2)) for _ in range(6)]
    angles = ray_angles(24)
    cast = 0
    for _ in range(10):
        p = rng.uniform(-5, 5, 2)
        if any(naive.point_in_polygon(p, O.vertices) for O in obstacles):
            continue
        theta = rng.uniform(-math.pi, math.pi)
        r = cast_rays(obstacles, (*p, theta), angles, 6.0)
        for a, ri in zip(angles, r):
            u = np.array([math.cos(theta + a), math.sin(theta + a)])
            assert math.isclose(ri, naive_ray(p, u, obstacles, 6.0), abs_tol=1e-9)
        cast += 1
    assert cast >= 5  # most origins fall outside the obstacles: the comparison ran


def brute_and_culled(W, woff, ox, oy, theta, angles, max_range):
    """The brute force (every ray against every edge) and the grid-culled ranges."""
    brute = np.empty(len(angles))
    culled = np.empty(len(angles))
    _cast_rays(W, woff, ox, oy, theta, angles, max_range, brute)
    G, C = lidar_grid(W, woff)
    _cast_rays_grid(G, C, ox, oy, theta, angles, max_range, culled)
    return brute, culled


@pytest.mark.parametrize("seed", range(4))
def test_culled_lidar_equals_brute_force_on_random_worlds(seed):
    """Bit for bit, from random origins (inside obstacles too), ranges and headings."""
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(1, 40))
    obstacles = [
        random_polygon(rng, bool(rng.uniform() < 0.5), rng.uniform(0.1, 1.5), rng.uniform(-6, 6, 2)) for _ in range(n)
    ]
    W, woff, _ = pack_parts(obstacles)
    angles = np.concatenate([ray_angles(int(rng.integers(1, 64))), rng.uniform(-7, 7, 8)])
    hits = 0
    for _ in range(60):
        ox, oy = rng.uniform(-9, 9, 2)
        theta = rng.uniform(-math.pi, math.pi)
        max_range = float(rng.choice([0.05, 1.0, 4.0, 30.0]))
        brute, culled = brute_and_culled(W, woff, ox, oy, theta, angles, max_range)
        np.testing.assert_array_equal(culled, brute)
        hits += int(np.sum(brute < max_range))
    assert hits > 100


def test_culled_lidar_equals_brute_force_on_degenerate_rays():
    """Rays from vertices, along edges, through the grid's cell corners, from outside the
    grid, grazing vertices; far from the origin; and a world with one edge."""
    walls = [Polygon.box(10, 0.2, center=(0, 5)), Polygon.box(10, 0.2, center=(0, -5)),
             Polygon.box(0.2, 10, center=(5, 0)), Polygon.box(0.2, 10, center=(-5, 0))]
    boxes = [Polygon.box(1, 1, center=(x, y)) for x in (-3, -1, 1, 3) for y in (-2, 0, 2)]
    tri = [Polygon([(0, 0), (1e-6, 0), (0, 1e-6)])]  # a tiny obstacle
    for shift in ((0.0, 0.0), (1e5, -1e5)):
        obstacles = [O.translated(shift) for O in walls + boxes + tri]
        W, woff, _ = pack_parts(obstacles)
        G, C = lidar_grid(W, woff)
        nx, ny = int(G[G_NX]), int(G[G_NY])
        h = G[2]
        corners = [(G[0] + i * h, G[1] + j * h) for i in range(0, nx + 1, 3) for j in range(0, ny + 1, 3)]
        origins = [tuple(v) for v in W[::3]] + corners + [(0.5 + shift[0], 0.5 + shift[1]), (20 + shift[0], 20 + shift[1])]
        angles = np.concatenate([ray_angles(16), [math.pi / 4, -3 * math.pi / 4, math.atan2(1, 2), 1e-17]])
        for ox, oy in origins:
            for max_range in (2.0, 40.0):
                brute, culled = brute_and_culled(W, woff, ox, oy, 0.0, angles, max_range)
                np.testing.assert_array_equal(culled, brute)
        # rays aimed at every vertex (grazing the corners of the boxes, or through them), from origins
        # between the boxes, on a box's edge line and on a vertex
        for ox, oy in ((0.0 + shift[0], 1.0 + shift[1]), (-2.0 + shift[0], 0.5 + shift[1]), tuple(W[5])):
            aims = np.array([math.atan2(vy - oy, vx - ox) for vx, vy in W if (vx, vy) != (ox, oy)])
            brute, culled = brute_and_culled(W, woff, ox, oy, 0.0, aims, 40.0)
            np.testing.assert_array_equal(culled, brute)
    one = Polygon([(0, 0), (1, 0), (0.5, 1e-9)])
    W, woff, _ = pack_parts([one])
    brute, culled = brute_and_culled(W, woff, 0.5, -1.0, 0.0, ray_angles(360), 5.0)
    np.testing.assert_array_equal(culled, brute)
    assert np.sum(brute < 5.0) > 0
    empty, eoff = np.zeros((0, 2)), np.zeros(1, dtype=np.int64)
    G, C = lidar_grid(empty, eoff)
    assert G[G_NE] == 0.0
    out = np.empty(3)
    _cast_rays_grid(G, C, 0.0, 0.0, 0.0, ray_angles(3), 2.5, out)
    assert out.tolist() == [2.5, 2.5, 2.5]


def branching_ray_edge(px, py, ex, ey, ox, oy, ux, uy, best):
    """polyworld.geometry.lidar._ray_edge as it was written before it went branch-free, in plain Python floats
    (the same IEEE operations in the same order)."""
    den = ux * ey - uy * ex
    if den == 0.0:
        return best
    wx = px - ox
    wy = py - oy
    t = (wx * ey - wy * ex) / den
    if t < 0.0 or t >= best:
        return best
    s = (wx * uy - wy * ux) / den
    if s >= 0.0 and s <= 1.0:
        return t
    return best


def same_float(a, b) -> bool:
    """Bit for bit: -0.0 differs from 0.0, a NaN equals a NaN."""
    return np.array(a, dtype=np.float64).view(np.int64) == np.array(b, dtype=np.float64).view(np.int64) or (
        math.isnan(a) and math.isnan(b)
    )


def test_branch_free_ray_edge_equals_the_branching_test():
    """The branch-free ray-edge test against the branching one it replaced, bit for bit, on inputs drawn
    from small sets so that the degenerate cases come up often: rays through vertices (s = 0 or 1 exactly),
    parallel and collinear edges (den = 0), grazing, origins on an edge or at a vertex (t = 0, also -0.0),
    hits exactly at best, tiny and huge coordinates, and non-finite values."""
    coords = [-2.0, -1.0, -0.5, -0.0, 0.0, 0.5, 1.0, 2.0, 3e-17, -1e-300, 1e150]
    units = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (math.cos(math.pi / 4), math.sin(math.pi / 4)),
             (math.cos(2.0), math.sin(2.0)), (1.0, 1.0), (2.0, -1.0), (1e-17, 1.0)]
    bests = [0.0, 0.5, 1.0, 2.0, 4.0, math.inf]
    rng = np.random.default_rng(7)
    cases = [
        (1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 4.0),  # through the vertex (1, 0): s = 0, t = 1
        (1.0, -1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 4.0),  # through the end vertex (1, 0): s = 1
        (1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 4.0),  # collinear with the ray: parallel, none
        (1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 4.0),  # parallel, offset
        (0.0, -1.0, 0.0, 2.0, 0.0, 0.0, 1.0, 0.0, 4.0),  # origin on the edge: t = 0
        (1.0, -1.0, 0.0, 2.0, 0.0, 0.0, 1.0, 0.0, 1.0),  # the hit exactly at best: kept out
        (1.0, -1.0, 0.0, 2.0, 0.0, 0.0, 1.0, 0.0, math.nan),  # best NaN
        (math.inf, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 4.0),  # non-finite input
        (math.nan, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 4.0),
    ]
    for _ in range(20000):
        px, py, ex, ey, ox, oy = rng.choice(coords, 6)
        ux, uy = units[rng.integers(len(units))]
        cases.append((px, py, ex, ey, ox, oy, ux, uy, bests[rng.integers(len(bests))]))
    kept = 0
    for c in cases:
        c = tuple(float(v) for v in c)
        want = branching_ray_edge(*c)
        got = _ray_edge(*c)
        assert same_float(got, want), (c, got, want)
        kept += not same_float(want, c[-1])
    assert kept > 1000  # hits, not only misses


def test_scaled_lidar_writes_ranges_over_scale_at_an_offset():
    """_cast_rays_grid_scaled (all the rays in one call, as the environments' observation uses it) equals
    _cast_rays_grid divided by the scale, written from index i0, into float32 too."""
    sq = Polygon.box(1, 1, center=(2.0, 0.0))
    W, woff, _ = pack_parts([sq, Polygon.box(0.5, 2.0, center=(-1.5, 0.5))])
    G, C = lidar_grid(W, woff)
    angles = ray_angles(24)
    ref = np.empty(24)
    _cast_rays_grid(G, C, 0.1, -0.2, 0.3, angles, 4.0, ref)
    for dtype in (np.float64, np.float32):
        out = np.full(30, -7.0, dtype=dtype)
        _cast_rays_grid_scaled(G, C, 0.1, -0.2, 0.3, angles, 4.0, 4.0, out, 3)
        np.testing.assert_array_equal(out[3:27], (ref / 4.0).astype(dtype))
        assert np.all(out[:3] == -7.0) and np.all(out[27:] == -7.0)


def test_lidar_bad_input():
    sq = Polygon.box(1, 1)
    with pytest.raises(GeometryError, match="origin"):
        cast_rays([sq], (np.nan, 0.0), [0.0], 1.0)
    with pytest.raises(GeometryError, match="angles"):
        cast_rays([sq], (5.0, 0.0), [np.inf], 1.0)
    with pytest.raises(GeometryError, match="max_range"):
        cast_rays([sq], (5.0, 0.0), [0.0], -1.0)
    with pytest.raises(GeometryError, match="n "):
        ray_angles(0)
