"""Worlds of any size: the part grid, the adaptive lattice, large worlds with default arguments.

The grid is checked against the brute force it replaces (every part tested), on random
worlds and random queries, including queries on cell boundaries, of radius 0 and
infinity and outside the grid; the environments with the grid against the same
environments with a one-cell grid (which lists every part: the scan over all parts),
bit for bit; plans on a 1,000-obstacle world against tests/naive.py at dense samples.
"""

from __future__ import annotations

import math

import gymnasium as gym
import naive
import numpy as np
import pytest
from rollouts import lockstep, run_equivalence

import polyworld as pw
import polyworld.sim.world as world_module
from polyworld.envs._kernels import N_STATE, Buffers
from polyworld.geometry.grid import G_H, G_NX, G_NY, G_X0, G_Y0, _grid_near, grid_neighbourhoods, grid_query, part_grid
from polyworld.sim.motion import BOUND_STRIDE, _far, _pair_distances_near, _pair_gjk, _place, part_bounds, slots_for, world_grid
from polyworld.sim.planning import DEFAULT_RESOLUTION, MAX_NODES, Planner, densify, get_planner, lattice_resolution
from polyworld.sim.tasks import FIELD_MAX_BYTES, TASK_RESOLUTION, get_task_tables


def _box_gap(box, x, y):
    """Distance from (x, y) to an axis-aligned box (plain Python)."""
    dx = max(box[0] - x, 0.0, x - box[2])
    dy = max(box[1] - y, 0.0, y - box[3])
    return math.hypot(dx, dy)


def _worlds():
    yield pw.World.generate(48, bounds=(0, 0, 20, 20), seed=4)
    yield pw.World.generate(150, bounds=(0, 0, 40, 40), seed=5, robot="lshape")
    yield pw.World.generate(30, size=(0.2, 3.0), bounds=(-7, 3, 30, 17), seed=6, min_gap=0.3)
    yield pw.World.layout("maze")


# ============================================================================ the grid
@pytest.mark.parametrize("world", list(_worlds()), ids=lambda w: f"{len(w.obstacles)} obstacles")
def test_grid_reports_every_part_near_a_point_once(world):
    """grid_query returns each part once, and a superset of the parts whose box lies within e (brute force)."""
    boxes = world.part_boxes
    G, C = world.part_grid
    K = boxes.shape[0]
    rng = np.random.default_rng(0)
    xmin, ymin, xmax, ymax = world.bounds
    x0, y0, h = G[G_X0], G[G_Y0], G[G_H]
    out = np.empty(K, dtype=np.int64)
    queries = [(rng.uniform(xmin - 3, xmax + 3), rng.uniform(ymin - 3, ymax + 3), e)
               for e in (0.0, 0.3, 2.3, 7.0) for _ in range(150)]  # fmt: skip
    # points on cell boundaries and radii that end exactly on them
    queries += [(x0 + i * h, y0 + j * h, e) for i in range(0, int(G[G_NX]) + 1, 3) for j in range(0, int(G[G_NY]) + 1, 3)
                for e in (0.0, h, 0.5 * h)]  # fmt: skip
    queries += [(0.5 * (xmin + xmax), 0.5 * (ymin + ymax), math.inf), (xmin - 100.0, ymax + 100.0, 1.0)]
    for x, y, e in queries:
        n = grid_query(G, C, x, y, e, out)
        got = out[:n].tolist()
        assert len(got) == len(set(got)), (x, y, e)
        want = {k for k in range(K) if _box_gap(boxes[k], x, y) <= e}
        assert want <= set(got), (x, y, e, sorted(want - set(got)))
    assert grid_query(G, C, 0.0, 0.0, math.inf, out) == K  # everything, once


@pytest.mark.parametrize("world", list(_worlds()), ids=lambda w: f"{len(w.obstacles)} obstacles")
def test_neighbourhood_lists_hold_every_part_near_each_point(world):
    """A cell's list (grid_neighbourhoods) is ascending, each part once, and a superset of the parts whose box
    lies within e of any query point that maps to the cell, for queries up to the lists' half side; wider
    queries and plain grids get (-1, -1)."""
    boxes = world.part_boxes
    K = boxes.shape[0]
    rng = np.random.default_rng(3)
    xmin, ymin, xmax, ymax = world.bounds
    for e_lists in (0.0, 0.7, 2.3):
        G, C = world.part_grid_near(e_lists)
        assert world.part_grid_near(e_lists) is world.part_grid_near(e_lists)  # cached per half side
        x0, y0, h = G[G_X0], G[G_Y0], G[G_H]
        points = [(rng.uniform(xmin - 4, xmax + 4), rng.uniform(ymin - 4, ymax + 4)) for _ in range(300)]
        points += [(x0 + i * h, y0 + j * h) for i in range(0, int(G[G_NX]) + 1, 2) for j in range(0, int(G[G_NY]) + 1, 2)]
        points += [(np.nextafter(x0 + h, -np.inf), np.nextafter(y0 + h, np.inf)), (xmin - 1e6, ymax + 1e6)]
        for x, y in points:
            for e in (0.0, 0.5 * e_lists, e_lists):
                q0, q1 = _grid_near(G, C, x, y, e)
                got = C[q0:q1].tolist()
                assert q0 >= 0 and got == sorted(set(got)), (x, y, e)
                want = [k for k in range(K) if _box_gap(boxes[k], x, y) <= e]
                assert set(want) <= set(got), (x, y, e, sorted(set(want) - set(got)))
            assert _grid_near(G, C, x, y, e_lists + 1e-9) == (-1, -1)
            assert _grid_near(*world.part_grid, x, y, 0.0) == (-1, -1)
        # the plain grid is unchanged inside the extended one
        G0, C0 = world.part_grid
        assert np.array_equal(G[: G0.shape[0]], G0) and np.array_equal(C[: C0.shape[0]], C0)


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf, "2"])
def test_grid_neighbourhoods_bad_half_side(bad):
    boxes = [[0.0, 0.0, 1.0, 1.0]]
    with pytest.raises(pw.GeometryError, match=r"e \(current value"):
        grid_neighbourhoods(*part_grid(boxes), boxes, bad)


def test_grid_neighbourhoods_needs_the_plain_grid_and_its_boxes():
    boxes = [[0.0, 0.0, 1.0, 1.0], [3.0, 0.0, 4.0, 1.0]]
    G, C = part_grid(boxes)
    with pytest.raises(pw.GeometryError, match="boxes"):
        grid_neighbourhoods(G, C, boxes[:1], 1.0)
    with pytest.raises(pw.GeometryError, match="plain grid"):
        grid_neighbourhoods(*grid_neighbourhoods(G, C, boxes, 1.0), boxes, 1.0)


def test_grid_boxes_are_the_parts_boxes():
    w = pw.World.generate(40, bounds=(0, 0, 20, 20), seed=2)
    wb = part_bounds(w.packed.vertices, w.packed.offsets).reshape(-1, BOUND_STRIDE)
    assert np.array_equal(w.part_boxes, wb[:, 3:7])
    G, C = w.part_grid
    G2, C2 = world_grid(wb.reshape(-1))
    assert np.array_equal(G, G2) and np.array_equal(C, C2)
    assert w.part_grid is w.part_grid  # built once per world


@pytest.mark.parametrize("lists", [False, True], ids=["cells", "lists"])
@pytest.mark.parametrize("world", list(_worlds())[:3], ids=lambda w: f"{len(w.obstacles)} obstacles")
def test_pair_distances_near_equals_the_scan_over_all_parts(world, lists):
    """The step's broad phase through the grid gives the brute force's pairs and distances, bit for bit: by
    the cells near the point, or with the neighbourhood lists for cutoff 2 (which serve cutoffs 0, 0.4 and 2;
    cutoff 6 falls back to the cells)."""
    W, woff, _ = world.packed
    Rp = world.robot_packed
    R, roff = Rp.vertices, Rp.offsets
    wb = part_bounds(W, woff)
    G, C = world.part_grid_near(2.0 + pw.constants.CONTACT_SKIN + world.robot.radius) if lists else world.part_grid
    K, nr = woff.shape[0] - 1, roff.shape[0] - 1
    radius = world.robot.radius
    rng = np.random.default_rng(1)
    xmin, ymin, xmax, ymax = world.bounds
    M = slots_for(G, C, radius, 6.0)
    assert M <= K
    cache = np.zeros((nr * M, 7))
    ref = np.zeros((nr * K, 7))
    near = np.zeros(M + 1, dtype=np.int64)
    RW = np.empty_like(R)
    for t in range(300):
        x, y, th = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax), rng.uniform(-math.pi, math.pi)
        cutoff = (0.0, 0.4, 2.0, 6.0)[t % 4]
        _place(R, x, y, th, RW)
        _pair_distances_near((R, roff, radius), (W, woff, wb, G, C), x, y, cutoff, (cache, near, RW))
        keep = [j for j in range(K) if not _far(wb, j, x, y, radius, cutoff + pw.constants.CONTACT_SKIN)]
        assert near[1 : 1 + near[0]].tolist() == keep, (x, y, cutoff)  # the same parts, ascending, one slot each
        for a, j in enumerate(keep):
            for i in range(nr):
                _pair_gjk(RW, roff, W, woff, i, j, i * K + j, ref)
                assert np.array_equal(cache[i * M + a], ref[i * K + j])


def test_slots_bound_the_parts_any_query_lists():
    """grid_capacity bounds what a query reports anywhere (brute force over many centres), and is K for e = inf."""
    from polyworld.geometry.grid import grid_capacity

    for world in _worlds():
        G, C = world.part_grid
        K = world.part_boxes.shape[0]
        out = np.empty(K, dtype=np.int64)
        rng = np.random.default_rng(2)
        xmin, ymin, xmax, ymax = world.bounds
        assert grid_capacity(G, C, math.inf) == K
        for e in (0.0, 0.5, 2.3, 9.0):
            cap = grid_capacity(G, C, e)
            most = max(grid_query(G, C, rng.uniform(xmin - 2, xmax + 2), rng.uniform(ymin - 2, ymax + 2), e, out)
                       for _ in range(400))  # fmt: skip
            assert most <= cap <= K, (e, most, cap)


@pytest.mark.parametrize("env_id", ["polyworld/Navigate-v0", "polyworld/NavigateLidar-v0", "polyworld/NavigateDiscrete-v0"])
def test_env_with_the_grid_equals_the_env_scanning_every_part(env_id):
    """A one-cell grid lists every part (the scan over all of them): the trajectories are the same bit for bit."""
    world = pw.World.generate(192, bounds=(0, 0, 40, 40), seed=0, robot="lshape")
    a = gym.make(env_id, world=world)
    b = gym.make(env_id, world=world)
    ub = b.unwrapped
    G1, C1 = part_grid(world.part_boxes, cell=math.inf)
    assert G1[G_NX] == G1[G_NY] == 1
    ub._grid, ub._grid_cells = G1, C1
    ub._set_scene(ub._scene._replace(grid=G1, grid_cells=C1))
    K, nr = ub._woff.shape[0] - 1, ub._roff.shape[0] - 1  # a slot for every part
    ub._cache, ub._near = np.zeros((nr * K, 7)), np.zeros(K + 1, dtype=np.int64)
    ub._buffers = tuple(Buffers(*ub._buffers)._replace(cache=ub._cache, near=ub._near))
    for t, ra, rb in lockstep(a, b, seed=7, steps=1500, action_seed=0):
        assert np.array_equal(ra[0], rb[0]) and ra[1:4] == rb[1:4] and ra[4] == rb[4], t
        assert np.array_equal(a.unwrapped._state[:N_STATE], ub._state[:N_STATE])
        if ra[2] or ra[3]:
            assert np.array_equal(a.reset()[0], b.reset()[0])


def test_vector_env_equals_single_envs_on_a_large_world():
    """The vector env and the single envs give the same steps on a 192-obstacle world (the grid in both)."""
    world = pw.World.generate(192, bounds=(0, 0, 40, 40), seed=3)
    run_equivalence("polyworld/Navigate-v0", n=3, steps=600, world=world)


@pytest.mark.parametrize("bad", [[[0, 0, 1]], [[0, 0, -1, 1]], [[0, 0, np.nan, 1]]])
def test_part_grid_bad_boxes(bad):
    with pytest.raises(pw.GeometryError, match="boxes"):
        part_grid(bad)
    with pytest.raises(pw.GeometryError, match="cell"):
        part_grid([[0, 0, 1, 1]], cell=0.0)


# ============================================================================ the lattice
def test_lattice_resolution_fits_the_node_budget():
    assert lattice_resolution((0, 0, 10, 10), 16) == DEFAULT_RESOLUTION == 0.1
    assert lattice_resolution((0, 0, 10, 10), 8, default=TASK_RESOLUTION) == TASK_RESOLUTION
    assert lattice_resolution((0, 0, 100, 100), 16, resolution=0.3) == 0.3  # given: as it is
    for side in (20.0, 49.0, 50.0, 51.0, 100.0, 160.0, 333.3, 1000.0):
        for T in (8, 16):
            h = lattice_resolution((0, 0, side, 0.7 * side), T)
            nodes = math.floor(side / h) * math.floor(0.7 * side / h) * T
            assert h >= DEFAULT_RESOLUTION and nodes <= MAX_NODES, (side, T, h, nodes)
            if h > DEFAULT_RESOLUTION:  # coarsened: within 2 % of the finest step that fits
                assert h <= 1.02 * math.sqrt(side * 0.7 * side * T / MAX_NODES), (side, T, h)


def test_planner_default_is_the_same_planner_as_the_explicit_step():
    assert get_planner("maze") is get_planner("maze", resolution=None) is get_planner("maze", resolution=0.1)


def test_too_fine_a_lattice_names_the_value_and_the_fix():
    w = pw.World(bounds=(0, 0, 100, 100))
    with pytest.raises(ValueError, match=r"resolution 0\.1 .* more than 4000000.*resolution=None .*0\.2"):
        Planner(w, resolution=0.1)


def _landmark_tables(monkeypatch, world):
    """TaskTables of ``world`` forced to landmarks: the fields of every cell made not to fit."""
    import polyworld.sim.tasks as tasks

    nx, ny, nt = get_task_tables(world).lattice.shape
    monkeypatch.setattr(tasks, "FIELD_MAX_BYTES", 2 * tasks.FIELD_LANDMARKS * nx * ny * (nt + 2))  # the landmarks' table
    T = tasks.TaskTables(world)
    assert T.n_landmarks == tasks.FIELD_LANDMARKS and T.fields.shape == (*T.lattice.shape[:2], T.lattice.shape[2] + 2, T.n_landmarks)
    return T


def test_landmark_bound_is_below_the_geodesic_and_exact_at_a_landmark(monkeypatch):
    """The ALT bound of a large world never passes the exact goal-cell field (the fields of every
    cell, which fit for the maze) by more than the uint16 rounding, at lattice nodes and at poses
    between free nodes; with the goal in a landmark's cell it is that exact field; on average it
    is close to it."""
    exact = get_task_tables("maze")
    assert exact.fields.shape[0] == exact.cells.size  # built before FIELD_MAX_BYTES is lowered
    L = exact.lattice
    T = _landmark_tables(monkeypatch, "maze")
    assert T.quantum == exact.quantum
    nx, ny, nt = L.shape
    tol = 2.0 * T.quantum
    rng = np.random.default_rng(0)
    ratios = []
    goals = list(rng.choice(exact.cells, 12, replace=False)) + list(T.landmarks[:3])
    for cell in goals:
        for _ in range(40):
            q = int(rng.choice(exact.nodes))
            i, j, k = q // (ny * nt), (q // nt) % ny, q % nt
            pose = [L.origin[0] + i * L.resolution + rng.uniform(0, L.resolution) * (rng.random() < 0.5),
                    L.origin[1] + j * L.resolution, 2 * np.pi * k / nt]
            cube = [(min(i + a, nx - 1), min(j + b, ny - 1), (k + c) % nt) for a in (0, 1) for b in (0, 1) for c in (0, 1)]
            if not all(L.free[c] for c in cube):
                pose[0] = L.origin[0] + i * L.resolution  # at the node itself
            e = exact.field_value(int(exact.cell_row[cell]), pose)
            b = T.field_value(int(T.cell_row[cell]), pose)
            if not np.isfinite(e):
                continue
            assert b <= e + tol, (cell, pose)
            if cell in T.landmarks:
                assert b == pytest.approx(e, abs=tol)
            elif e > 1.0:
                ratios.append(b / e)
    assert np.mean(ratios) > 0.9, np.mean(ratios)  # about 0.985 (3,876 node poses, 40 goals)


def test_geodesic_shaping_on_a_world_too_large_for_the_fields_of_every_cell():
    """A 40 x 40 world with geodesic shaping: 16 landmark fields instead of the fields of every cell
    (which would take 16 times FIELD_MAX_BYTES); the vector env equals the single envs on it."""

    world = pw.World.generate(48, bounds=(0, 0, 40, 40), seed=1)
    T = get_task_tables(world)
    assert T.n_landmarks == 16 and 2 * T.cells.size * np.prod(T.lattice.shape) > 16 * FIELD_MAX_BYTES
    env = gym.make("polyworld/Navigate-v0", world=world, shaping="geodesic")
    env.reset(seed=0)
    nx, ny, nt = T.lattice.shape
    assert env.unwrapped.task_tables.fields.shape == (nx, ny, nt + 2, 16)
    for _ in range(50):
        _, r, term, trunc, _ = env.step(env.action_space.sample())
        assert np.isfinite(r)
        if term or trunc:
            env.reset()
    run_equivalence("polyworld/Navigate-v0", n=2, steps=300, world=world, shaping="geodesic")
    assert FIELD_MAX_BYTES >= 2 * get_task_tables("maze").fields.size  # the layouts keep the fields of every cell


@pytest.mark.parametrize("n, side, seed, gap", [(300, 60, 11, 1.0), (120, 25, 3, 0.4), (40, 20, 8, 1.5)])
def test_generate_draws_the_worlds_testing_every_circle_draws(monkeypatch, n, side, seed, gap):
    """World.generate tests only the circles in nearby cells: the same worlds, bit for bit, as testing all of them."""
    fast = pw.World.generate(n, bounds=(0, 0, side, side), seed=seed, min_gap=gap)
    monkeypatch.setattr(world_module, "_place_circles", naive.place_circles)
    slow = pw.World.generate(n, bounds=(0, 0, side, side), seed=seed, min_gap=gap)
    assert len(fast.obstacles) == n
    assert fast.to_dict() == slow.to_dict()


# ============================================================================ a 1,000-obstacle world
@pytest.fixture(scope="module")
def big():
    return pw.World.generate(1000, bounds=(0, 0, 100, 100), seed=0)


def test_thousand_obstacle_world_makes_with_default_arguments(big):
    env = gym.make("polyworld/Navigate-v0", world=big)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    u = env.unwrapped
    assert u.task_tables.lattice.resolution == TASK_RESOLUTION
    slots, parts = u._near.shape[0] - 1, u._woff.shape[0] - 1
    assert parts > 1000 and slots < parts / 10  # the step's cache holds the pairs of nearby parts only
    for _ in range(50):
        obs, r, te, tr, info = env.step(env.action_space.sample())
        assert math.isfinite(r)
    assert u.planner.resolution == lattice_resolution(big.bounds, 16) == 0.2
    assert math.prod(u.planner.shape) <= MAX_NODES
    L = u.shortest_path_length()
    assert math.isfinite(L) and L >= math.hypot(*(u.goal - u._start_pose[:2])) - 1e-9


@pytest.mark.slow
def test_planner_certified_on_a_large_world(big):
    """Plans on the 1,000-obstacle world are collision-free for tests/naive.py at dense samples."""
    P = get_planner(big)
    rng = np.random.default_rng(5)
    for _ in range(3):
        s, g, length = P.sample_task(rng, min_distance=15.0, max_distance=30.0)
        res = P.plan(s, g)
        assert res.success and abs(res.length - length) < 1e-9
        D = densify(res.poses, 0.02, radius=big.robot.radius)
        assert len(D) > 500
        for q in D:
            assert not naive.robot_collides(big, q), f"the robot at {q.tolist()} meets an obstacle"
