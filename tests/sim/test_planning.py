"""Planner over theta-slices of the C-obstacles: lattice, certified plans, distance field, tasks.

Plans are checked by an independent test: tests/naive.py's polygons_intersect (edge
crossings and point-in-polygon, plain Python) on the robot's convex parts at dense
samples along the path, never by the planner's own kernels.
"""

from __future__ import annotations

import math

import naive
import numpy as np
import pytest

from polyworld.errors import GeometryError
from polyworld.sim.planning import DistanceField, Planner, _field_lookup, densify, get_planner
from polyworld.sim.world import LAYOUTS, InfeasibleError, World, _extent


# ============================================================================ helpers
def clearance_naive(world: World, q) -> float:
    """Distance between the robot at q and every obstacle and wall (naive reference)."""
    best = math.inf
    for part in world.robot.convex_parts():
        V = naive.transform(part.vertices, q)
        for O in world.all_obstacles:
            best = min(best, naive.polygon_distance_vec(V, O.vertices))
    return best


def assert_path_collision_free(world: World, poses, step=0.02):
    """Dense samples along the path, no point of the robot moving more than ``step`` between them."""
    D = densify(poses, step, radius=world.robot.radius)
    for q in D:
        assert not naive.robot_collides(world, q), f"the robot at {q.tolist()} meets an obstacle"
    return D


def path_length(poses) -> float:
    P = np.asarray(poses)
    return float(np.sum(np.hypot(np.diff(P[:, 0]), np.diff(P[:, 1]))))


@pytest.fixture(scope="module")
def cluttered():
    return get_planner(World.layout("cluttered"))


@pytest.fixture(scope="module")
def piano():
    return get_planner(World.layout("piano"))


# ============================================================================ lattice
def test_lattice_geometry(cluttered):
    P = cluttered
    assert P.shape == (100, 100, 16) and P.resolution == 0.1 and P.n_theta == 16
    x0, y0 = P.origin
    assert x0 == pytest.approx(0.05) and y0 == pytest.approx(0.05)
    np.testing.assert_allclose(P.node_pose(3, 4, 4), (0.35, 0.45, math.pi / 2))
    assert P.free.shape == P.edges.shape == P.clearance_grid.shape == P.shape
    assert P.build_seconds > 0


def test_node_clearance_is_the_distance_to_the_cobstacle_slice(cluttered):
    """Seed eq. F.10: the clearance of node (x, y, theta_k) is the robot-obstacle distance."""
    P = cluttered
    w = P.world
    rng = np.random.default_rng(0)
    for _ in range(60):
        i, j, k = (int(rng.integers(0, n)) for n in P.shape)
        q = P.node_pose(i, j, k)
        ref = min(P._cap, clearance_naive(w, q))
        assert P.clearance_grid[i, j, k] == pytest.approx(ref, abs=1e-9)
        # free nodes are exactly those with clearance above the margin (naive collision agrees)
        if P.free[i, j, k]:
            assert not naive.robot_collides(w, q)


def test_free_cells_near_obstacles_match_naive(cluttered):
    """Nodes right around an obstacle: blocked iff the robot (inflated by the margin) meets it."""
    P = cluttered
    w = P.world
    O = w.obstacles[0]
    x0, y0, x1, y1 = O.bounds
    rng = np.random.default_rng(1)
    n_free = n_blocked = 0
    for _ in range(120):
        x, y = rng.uniform(x0 - 0.4, x1 + 0.4), rng.uniform(y0 - 0.4, y1 + 0.4)
        i = int(round((x - P.origin[0]) / P.resolution))
        j = int(round((y - P.origin[1]) / P.resolution))
        k = int(rng.integers(0, P.n_theta))
        q = P.node_pose(i, j, k)
        c = clearance_naive(w, q)
        if abs(c - P.margin) < 1e-9:
            continue
        assert bool(P.free[i, j, k]) == (c > P.margin)
        n_free += c > P.margin
        n_blocked += c <= P.margin
    assert n_free > 10 and n_blocked > 10


def test_edges_are_symmetric(cluttered):
    E = cluttered.edges
    from polyworld.sim.planning import _DI, _DJ, _DK

    nx, ny, T = E.shape
    rng = np.random.default_rng(2)
    checked = 0
    for _ in range(2000):
        i, j, k = int(rng.integers(1, nx - 1)), int(rng.integers(1, ny - 1)), int(rng.integers(0, T))
        for b in range(10):
            if (E[i, j, k] >> b) & 1:
                i2, j2, k2 = i + _DI[b], j + _DJ[b], (k + _DK[b]) % T
                assert (E[i2, j2, k2] >> (b ^ 1)) & 1
                assert cluttered.free[i, j, k] and cluttered.free[i2, j2, k2]
                checked += 1
    assert checked > 5000  # the nodes drawn have edges (a lattice without any would pass the loop)


def test_certified_edges_are_collision_free(cluttered):
    """Random certified lattice edges near obstacles, checked densely by the naive test."""
    P = cluttered
    from polyworld.sim.planning import _DI, _DJ, _DK

    near = np.argwhere(P.free & (P.clearance_grid < 0.15))
    rng = np.random.default_rng(3)
    checked = 0
    for idx in rng.permutation(len(near))[:150]:
        i, j, k = (int(v) for v in near[idx])
        m = int(P.edges[i, j, k])
        for b in range(10):
            if (m >> b) & 1:
                qa = P.node_pose(i, j, k)
                qb = P.node_pose(i + _DI[b], j + _DJ[b], (k + _DK[b]) % P.n_theta)
                for q in densify([qa, qb], 0.01, radius=P.world.robot.radius):
                    assert not naive.robot_collides(P.world, q)
                checked += 1
                break
    assert checked > 50


# ============================================================================ exact queries
def test_is_free_matches_naive(cluttered):
    P = cluttered
    w = P.world
    rng = np.random.default_rng(4)
    n_coll = 0
    for _ in range(400):
        q = (rng.uniform(-0.5, 10.5), rng.uniform(-0.5, 10.5), rng.uniform(-math.pi, math.pi))
        ref = naive.robot_collides(w, q)
        assert P.is_free(q) == (not ref)
        n_coll += ref
    assert 20 < n_coll < 380


def test_is_free_touching_counts_as_collision():
    w = World([[(5, 0), (6, 0), (6, 10), (5, 10)]], robot="box")  # a slab at x in [5, 6]
    P = Planner(w, resolution=0.25, n_theta=8)
    assert not P.is_free((5 - 0.25, 5, 0))  # the box's right edge lies on x = 5
    assert P.is_free((5 - 0.25 - 1e-9, 5, 0))
    assert not P.is_free((0.25, 5, 0))  # touching the left wall
    assert P.is_free((0.25 + 1e-9, 5, 0))
    assert not P.is_free((5 - 0.25 * math.sqrt(0.5) - 0.15 * math.sqrt(0.5) + 1e-12, 5, math.pi / 4))  # a corner on the slab
    assert not P.is_free((50, 50, 0))  # beyond the walls: outside the bounds


def test_clearance_matches_naive(cluttered):
    rng = np.random.default_rng(5)
    for _ in range(40):
        q = (rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5), rng.uniform(-math.pi, math.pi))
        assert cluttered.clearance(q) == pytest.approx(clearance_naive(cluttered.world, q), abs=1e-9)


# ============================================================================ plans
def test_empty_world_plan_is_the_straight_line():
    P = get_planner(World.layout("empty"))
    r = P.plan((1, 1, 0), (8, 5, 1.0))
    assert r.success and r.status == "ok"
    np.testing.assert_allclose(r.poses[0], (1, 1, 0))
    np.testing.assert_allclose(r.poses[-1], (8, 5, 1.0))
    assert r.length == pytest.approx(math.hypot(7, 4))
    assert r.cost == pytest.approx(r.length + P.rotation_weight * 1.0)


@pytest.mark.parametrize("name", LAYOUTS)
def test_every_layout_has_feasible_tasks_with_collision_free_plans(name):
    P = get_planner(World.layout(name))
    rng = np.random.default_rng(6)
    for _ in range(3):
        s, g, L = P.sample_task(rng, min_distance=2.0)
        assert P.is_free(s) and P.is_free(g) and not naive.robot_collides(P.world, s) and not naive.robot_collides(P.world, g)
        r = P.plan(s, g)
        assert r.success
        np.testing.assert_allclose(r.poses[0], s)
        np.testing.assert_allclose(r.poses[-1], g)
        assert r.length == pytest.approx(L) and r.length == pytest.approx(path_length(r.poses))
        assert r.length >= math.hypot(*(g[:2] - s[:2])) - 1e-12
        assert np.all(np.abs(np.diff(np.unwrap(r.poses[:, 2]))) <= math.pi / 2 + 1e-12)
        assert_path_collision_free(P.world, r.poses)


@pytest.mark.parametrize("robot", ["box", "triangle", "lshape", "rod"])
def test_plans_for_every_robot_in_the_maze(robot):
    P = get_planner(World.layout("maze", robot=robot))
    rng = np.random.default_rng(7)
    s, g, L = P.sample_task(rng, min_distance=4.0)
    r = P.plan(s, g)
    assert r.success and r.length >= math.hypot(*(g[:2] - s[:2]))
    assert_path_collision_free(P.world, r.poses, step=0.03)


def test_corridor_plan_follows_the_serpentine():
    P = get_planner(World.layout("corridor"))
    s, g = (1.0, 1.0, 0.0), (1.0, 9.0, 0.0)
    r = P.plan(s, g)
    assert r.success
    # the baffles force three crossings of the world: far longer than the straight line
    assert r.length > 3 * 6.0 > 8.0
    assert_path_collision_free(P.world, r.poses)


def test_piano_is_solved_only_by_rotating(piano):
    P = piano
    w = P.world
    length, width = _extent(w.robot)
    lower, upper = sorted(w.obstacles, key=lambda O: O.bounds[1])
    gap = upper.bounds[1] - lower.bounds[3]
    assert width < gap < length  # the gap is narrower than the rod
    # Rod along the wall (theta = pi / 2): in that slice the wall's columns are blocked
    # all the way across, so no translation at that heading crosses x = 5.
    k_along = P.n_theta // 4
    xs = P.origin[0] + P.resolution * np.arange(P.shape[0])
    cols = np.nonzero(np.abs(xs - 5.0) <= 0.15)[0]
    assert cols.size and not P.free[cols, :, k_along].any()
    # Turned across the wall (theta = 0) the gap is open.
    assert P.free[cols, :, 0].any(axis=1).all()
    # The plan from a vertical rod on the left to a vertical rod on the right exists...
    s, g = (2.5, 5.0, math.pi / 2), (7.5, 5.0, math.pi / 2)
    r = P.plan(s, g)
    assert r.success
    D = assert_path_collision_free(w, r.poses, step=0.01)
    # ... and turns: where the rod crosses the wall it lies across it.
    crossing = D[np.abs(D[:, 0] - 5.0) <= 0.15]
    assert crossing.size and np.all(np.abs(np.sin(crossing[:, 2])) * length + width <= gap + 1e-9)
    assert np.max(np.abs(np.sin(D[:, 2]))) == pytest.approx(1.0)
    assert r.length >= 5.0


def test_piano_for_another_robot_and_shifted_coordinates():
    """The piano shifted by 1e6 (round-off at large coordinates) with the triangle."""
    base = World.layout("piano", robot="triangle")
    off = np.array([1e6, -1e6])
    w = World([O.vertices + off for O in base.obstacles], bounds=(1e6, -1e6, 1e6 + 10, -1e6 + 10), robot="triangle")
    P = Planner(w)
    s = (1e6 + 2.0, -1e6 + 5.0, math.pi / 2)
    g = (1e6 + 8.0, -1e6 + 5.0, -math.pi / 2)
    r = P.plan(s, g)
    assert r.success
    assert_path_collision_free(w, r.poses, step=0.02)


def test_plan_failures_say_why():
    wall = [(4.8, 0), (5.2, 0), (5.2, 10), (4.8, 10)]  # closes the world in two halves
    P = Planner(World([wall], robot="box"), resolution=0.2, n_theta=8)
    r = P.plan((2, 5, 0), (8, 5, 0))
    assert not r.success and "not connected" in r.status and r.length == math.inf and r.poses.shape == (0, 3)
    r = P.plan((5, 5, 0), (8, 5, 0))
    assert not r.success and "start" in r.status and "collision" in r.status
    r = P.plan((2, 5, 0), (5.0, 5.0, 0))
    assert not r.success and "goal" in r.status
    r = P.plan((2, 5, 0), (4.8 - 0.25 - 1e-12, 5.0, 0))  # touching within round-off: GJK says 0
    assert not r.success and "goal" in r.status
    # Free but closer than the margin (a robot stopped just short of the wall): still
    # planned, by links that keep half the clearance.
    near = (4.8 - 0.25 - P.margin / 4, 5.0, 0.0)
    r = P.plan(near, (1.0, 2.0, 1.0))
    assert r.success
    assert_path_collision_free(P.world, r.poses, step=0.002)
    r = P.plan((1.0, 2.0, 1.0), near)
    assert r.success
    with pytest.raises(GeometryError, match="start"):
        P.plan((2, 5), (8, 5, 0))
    with pytest.raises(GeometryError, match="goal"):
        P.plan((2, 5, 0), (8, float("nan"), 0))


def test_swapped_start_and_goal():
    P = get_planner(World.layout("maze"))
    s, g = (1.0, 1.0, 0.0), (9.0, 9.0, 1.0)
    a, b = P.plan(s, g), P.plan(g, s)
    assert a.success and b.success
    # both are certified and close to the same geodesic (lattice + shortcut slack)
    assert abs(a.length - b.length) <= 0.1 * a.length
    assert_path_collision_free(P.world, b.poses, step=0.03)


def test_plan_without_shortcut_is_a_lattice_path(cluttered):
    s, g = (1.0, 1.0, 0.0), (9.0, 9.0, 2.0)
    r = cluttered.plan(s, g, shortcut=False)
    r2 = cluttered.plan(s, g)
    assert r.success and r2.success and r2.length <= r.length + 1e-9
    steps = np.hypot(np.diff(r.poses[1:-1, 0]), np.diff(r.poses[1:-1, 1]))
    assert np.all(steps <= math.sqrt(2) * cluttered.resolution + 1e-9)


# ============================================================================ distance field
def test_distance_field_zero_at_goal_and_monotone_along_the_path(cluttered):
    P = cluttered
    s, g = np.array([1.0, 1.5, 0.3]), np.array([8.5, 8.0, -2.0])
    F = P.distance_field(g)
    assert isinstance(F, DistanceField)
    assert F.grid.shape == P.shape and F.origin == P.origin and F.n_theta == P.n_theta
    assert F.value(g) == 0.0
    # strictly decreasing along the lattice nodes of an optimal (unshortcut) path
    r = P.plan(s, g, shortcut=False)
    h = P.resolution
    vals = []
    for q in r.poses[1:-1]:
        i = int(round((q[0] - P.origin[0]) / h))
        j = int(round((q[1] - P.origin[1]) / h))
        k = int(round((q[2] % (2 * math.pi)) / P.dtheta)) % P.n_theta
        vals.append(F.grid[i, j, k])
    vals = np.array(vals)
    assert np.all(np.isfinite(vals)) and np.all(np.diff(vals) < 0)
    # the field is a geodesic: never below the straight-line distance, close to the plan cost
    fin = np.isfinite(F.grid)
    ii, jj, _ = np.nonzero(fin)
    d = np.hypot(P.origin[0] + ii * h - g[0], P.origin[1] + jj * h - g[1])
    assert np.all(F.grid[fin] >= d - 1e-9)
    assert math.hypot(*(g[:2] - s[:2])) <= F.value(s) <= r.cost + 2 * h
    # lookup at a node returns its value (a reached node: the check must not be skipped)
    i, j, k = 40, 60, 3
    assert fin[i, j, k]
    x, y, t = P.node_pose(i, j, k)
    assert _field_lookup(F.grid, P.origin[0], P.origin[1], h, P.n_theta, x, y, t) == pytest.approx(F.grid[i, j, k])
    # blocked nodes are unreachable
    assert np.all(np.isinf(F.grid[~P.free]))


def test_distance_field_of_a_goal_in_collision_raises(cluttered):
    O = cluttered.world.obstacles[0]
    with pytest.raises(InfeasibleError, match="collision"):
        cluttered.distance_field((*O.centroid, 0.0))


def test_field_lookup_unreachable_and_borders():
    grid = np.full((3, 3, 4), np.inf)
    assert _field_lookup(grid, 0.0, 0.0, 1.0, 4, 1.0, 1.0, 0.0) == np.inf
    grid[1, 1, 0] = 2.0
    # only one finite corner: value plus the distance to it
    assert _field_lookup(grid, 0.0, 0.0, 1.0, 4, 1.5, 1.0, 0.0) == pytest.approx(2.5)
    grid[:] = 1.0
    assert _field_lookup(grid, 0.0, 0.0, 1.0, 4, -5.0, 7.0, 10.0) == pytest.approx(1.0)


# ============================================================================ tasks
def test_sample_task_is_reproducible_and_respects_distances(cluttered):
    a = cluttered.sample_task(np.random.default_rng(8), min_distance=3.0, max_distance=5.0)
    b = cluttered.sample_task(np.random.default_rng(8), min_distance=3.0, max_distance=5.0)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert a[2] == b[2]
    rng = np.random.default_rng(9)
    for _ in range(5):
        s, g, L = cluttered.sample_task(rng, min_distance=3.0, max_distance=5.0)
        assert 3.0 <= math.hypot(*(g[:2] - s[:2])) <= 5.0 <= 5.0 and L >= 3.0
        assert -math.pi < s[2] <= math.pi and -math.pi < g[2] <= math.pi


def test_infeasible_layouts_raise_after_max_tries():
    # The rod cannot fit in a 0.8 x 0.8 world at any heading.
    P = Planner(World(bounds=(0, 0, 0.8, 0.8), robot="rod"), resolution=0.05, n_theta=8)
    assert not P.free.any()
    with pytest.raises(InfeasibleError, match="in 7 tries"):
        P.sample_task(np.random.default_rng(0), min_distance=0.0, max_tries=7)
    # A closed wall splits the world; no two connected poses are 11.5 apart in a 4.8 x 10 half.
    wall = [(4.8, 0), (5.2, 0), (5.2, 10), (4.8, 10)]
    P = Planner(World([wall], robot="box"), resolution=0.2, n_theta=8)
    with pytest.raises(InfeasibleError, match="in 30 tries"):
        P.sample_task(np.random.default_rng(0), min_distance=11.5, max_tries=30)
    s, g, L = P.sample_task(np.random.default_rng(0), min_distance=2.0)  # feasible otherwise
    assert (s[0] < 5) == (g[0] < 5)


def test_sample_task_bad_arguments(cluttered):
    with pytest.raises(ValueError, match="min_distance"):
        cluttered.sample_task(0, min_distance=3.0, max_distance=2.0)
    with pytest.raises(ValueError, match="max_tries"):
        cluttered.sample_task(0, max_tries=0)


# ============================================================================ construction
@pytest.mark.parametrize(
    "kw, match",
    [({"resolution": 0.0}, "resolution"), ({"resolution": float("nan")}, "resolution"), ({"resolution": 20.0}, "resolution"),
     ({"resolution": 0.001}, "lattice nodes"), ({"n_theta": 3}, "n_theta"), ({"n_theta": 8.5}, "n_theta"),
     ({"margin": -1.0}, "margin"), ({"rotation_weight": float("inf")}, "rotation_weight")],
)
def test_planner_bad_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        Planner(World(), **kw)


def test_planner_accepts_layout_names_and_caches():
    P = get_planner("maze")
    assert P is get_planner(World.layout("maze")) and P is get_planner("maze", resolution=0.1, n_theta=16)
    assert get_planner("maze", n_theta=8) is not P
    assert Planner("empty", resolution=0.5, n_theta=4).world == World.layout("empty")


def test_nonconvex_obstacle_pocket():
    """A U-shaped obstacle: the box reaches its pocket only from the open side."""
    U = [(3, 3), (7, 3), (7, 7), (6, 7), (6, 4), (4, 4), (4, 7), (3, 7)]
    w = World([U], robot="box")
    P = Planner(w, resolution=0.1, n_theta=8)
    r = P.plan((5.0, 1.0, 0.0), (5.0, 5.5, math.pi / 2))
    assert r.success and r.length > 2 * 3.5  # around an arm, not through the bottom bar
    assert_path_collision_free(w, r.poses)


def test_densify_bounds_the_motion():
    Q = densify([(0, 0, 3.0), (1, 0, -3.0), (1, 2, -3.0)], 0.1, radius=0.5)
    d = np.hypot(np.diff(Q[:, 0]), np.diff(Q[:, 1])) + 0.5 * np.abs(np.angle(np.exp(1j * np.diff(Q[:, 2]))))
    assert np.all(d <= 0.1 + 1e-12)
    np.testing.assert_allclose(Q[-1], (1, 2, -3.0))
    # the heading turns along the shorter arc through pi, not back through 0
    assert np.all(np.abs(Q[:, 2]) >= 3.0 - 1e-12)
    with pytest.raises(ValueError, match="max_step"):
        densify(Q, 0.0)


# ============================================================================ properties
from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_coord = st.floats(-50, 50, allow_nan=False)
_angle = st.floats(-10, 10, allow_nan=False)


@given(st.lists(st.tuples(_coord, _coord, _angle), min_size=2, max_size=6), st.floats(0.01, 2.0), st.floats(0.0, 2.0))
def test_densify_property(waypoints, step, radius):
    Q = densify(waypoints, step, radius=radius)
    W = np.asarray(waypoints, dtype=float)
    np.testing.assert_allclose(Q[0, :2], W[0, :2])
    np.testing.assert_allclose(Q[-1, :2], W[-1, :2], atol=1e-9)
    dth = np.angle(np.exp(1j * np.diff(Q[:, 2])))
    assert np.all(np.hypot(np.diff(Q[:, 0]), np.diff(Q[:, 1])) + radius * np.abs(dth) <= step * (1 + 1e-9) + 1e-9)
    assert np.all((Q[:, 2] > -math.pi) & (Q[:, 2] <= math.pi))


def test_planner_pickles(cluttered):
    import pickle

    P2 = pickle.loads(pickle.dumps(cluttered))
    assert P2.world == cluttered.world
    np.testing.assert_array_equal(P2.edges, cluttered.edges)
    s, g = (1.0, 1.0, 0.0), (9.0, 9.0, 1.0)
    np.testing.assert_array_equal(P2.plan(s, g).poses, cluttered.plan(s, g).poses)


def test_cobstacles_slice_agrees_with_the_exact_test(cluttered):
    """(x, y) in the union of the slice at theta iff the robot at (x, y, theta) meets something."""
    rng = np.random.default_rng(10)
    theta = 0.7
    polys = cluttered.cobstacles(theta)
    assert len(polys) == (len(cluttered.world.robot.convex_parts()) * len(cluttered.world.packed.owner))
    for _ in range(300):
        x, y = rng.uniform(0.2, 9.8, 2)
        inside = any(naive.point_in_polygon((x, y), P.vertices) for P in polys)
        assert inside == naive.robot_collides(cluttered.world, (x, y, theta)) or abs(cluttered.clearance((x, y, theta))) < 1e-9


def test_search_reports_a_full_heap(cluttered):
    from polyworld.sim.planning import _search

    P = cluttered
    N = int(np.prod(P.shape))
    node = int(np.ravel_multi_index((50, 50, 0), P.shape))
    work = (np.empty(N), np.empty(N, dtype=np.int64), np.empty(2), np.empty(2, dtype=np.int64))
    out = _search(P._graph(), np.array([node]), np.zeros(1), np.full(N, np.inf), 0.0, 0.0, False, work)
    assert out[1] == -2
