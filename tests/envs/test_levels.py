"""Level families (polyworld.sim.families) and their environments (polyworld.envs.levels).

The 10,000-level sweeps use cheap exact checks: each level's certificate (the sites'
distance to every obstacle, the clutter holes' containment and separation) in numpy,
and each drawn task's two poses against tests/naive.py's closed-polygon intersection
on the obstacles whose boxes come within the robot's radius (the others cannot meet
it).  The lattice planner plans a sample of the levels (every robot preset on every
family); the families' construction (their docstrings) covers the rest.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import platform
import subprocess
import sys

import gymnasium as gym
import naive
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import polyworld  # noqa: F401
from polyworld._registration import LEVEL_IDS
from polyworld.constants import LEVEL_CLEARANCE
from polyworld.sim.families import FAMILIES, SiteTables, draw_task, family
from polyworld.sim.tasks import stream_state
from polyworld.sim.world import ROBOT_PRESETS

LEVELS = 10_000
TEST_START = 10**6
IDS = {"clutter": "polyworld/NavigateLevels-v0", "mazes": "polyworld/NavigateMazes-v0", "rooms": "polyworld/NavigateRooms-v0"}
#: world hashes of the training split (start 0, LEVELS levels), per family, filled by test_every_level_valid
_TRAIN_HASHES: dict = {}


def world_hash(world) -> str:
    """SHA-256 of a world's geometry: bounds and every obstacle's vertices (not its name)."""
    h = hashlib.sha256(np.asarray(world.bounds, dtype=np.float64).tobytes())
    for P in world.obstacles:
        h.update(np.int64(P.n).tobytes())
        h.update(P.vertices.tobytes())
    return h.hexdigest()


def _check_certificate(lvl, rho):
    """The sites' certificate, exactly: the disk of radius rho about every site point misses every obstacle."""
    w = lvl.world
    b = w.bounds
    S = lvl.sites
    assert S.shape[0] >= 1 and np.all(S[:, 2] > S[:, 0]) and np.all(S[:, 3] > S[:, 1])
    assert np.all(S[:, 0] >= b[0] + rho - 1e-12) and np.all(S[:, 2] <= b[2] - rho + 1e-12)
    assert np.all(S[:, 1] >= b[1] + rho - 1e-12) and np.all(S[:, 3] <= b[3] - rho + 1e-12)
    if lvl.holes.shape[0] == 0:
        # axis-aligned bars: the distance from each site rectangle to each bar's box is exact
        B = _obstacle_boxes(w)
        assert all(P.n == 4 and P.is_convex for P in w.obstacles)  # bars: their boxes
        gx = np.maximum(0.0, np.maximum(B[None, :, 0] - S[:, None, 2], S[:, None, 0] - B[None, :, 2]))
        gy = np.maximum(0.0, np.maximum(B[None, :, 1] - S[:, None, 3], S[:, None, 1] - B[None, :, 3]))
        assert np.hypot(gx, gy).min(initial=np.inf) >= rho - 1e-12
    else:
        H = lvl.holes
        assert len(w.obstacles) == H.shape[0]
        for P, (cx, cy, hr) in zip(w.obstacles, H):
            assert np.hypot(P.vertices[:, 0] - cx, P.vertices[:, 1] - cy).max() <= hr - rho + 1e-9
        D = np.hypot(H[:, None, 0] - H[None, :, 0], H[:, None, 1] - H[None, :, 1])
        np.fill_diagonal(D, np.inf)
        assert np.all(D > H[:, None, 2] + H[None, :, 2])  # holes pairwise disjoint: the site is connected
        r = S[0]
        assert np.all(H[:, 0] - H[:, 2] > r[0]) and np.all(H[:, 0] + H[:, 2] < r[2])
        assert np.all(H[:, 1] - H[:, 2] > r[1]) and np.all(H[:, 1] + H[:, 2] < r[3])


def _naive_free(world, pose, boxes=None) -> bool:
    """tests/naive.py: the robot at ``pose`` inside the bounds and meeting no obstacle (closed sets).

    Only the obstacles whose boxes (``boxes``, one row per obstacle) meet the robot's box
    are tested: the others cannot meet it.
    """
    RW = naive.transform(world.robot.vertices, pose)
    b = world.bounds
    x0, y0 = RW.min(axis=0)
    x1, y1 = RW.max(axis=0)
    if x0 < b[0] or x1 > b[2] or y0 < b[1] or y1 > b[3]:
        return False
    if boxes is None:
        boxes = np.array([P.bounds for P in world.obstacles]).reshape(-1, 4)
    near = np.flatnonzero((boxes[:, 0] <= x1) & (boxes[:, 2] >= x0) & (boxes[:, 1] <= y1) & (boxes[:, 3] >= y0))
    return not any(naive.polygons_intersect(RW, world.obstacles[q].vertices) for q in near)


def _obstacle_boxes(world) -> np.ndarray:
    """Each obstacle's box (x_min, y_min, x_max, y_max), from the world's packed parts."""
    B = world.part_boxes
    own = world.packed.owner
    n = len(world.obstacles)
    out = np.empty((n, 4))
    for c, f in ((0, np.minimum), (1, np.minimum), (2, np.maximum), (3, np.maximum)):
        out[:, c] = np.inf if f is np.minimum else -np.inf
        f.at(out[:, c], own[own < n], B[own < n, c])
    return out


@pytest.mark.parametrize("name", FAMILIES)
def test_every_level_valid_and_every_task_free(name):
    fam = family(name)
    R = "box"
    hashes = []
    for k in range(LEVELS):
        lvl = fam.level(R, k)
        w = lvl.world
        rho = w.robot.radius + LEVEL_CLEARANCE
        _check_certificate(lvl, rho)
        task = draw_task(SiteTables(lvl), stream_state(k), 2.0, math.inf)
        assert math.hypot(task[3] - task[0], task[4] - task[1]) >= 2.0
        boxes = _obstacle_boxes(w)
        assert _naive_free(w, task[:3], boxes) and _naive_free(w, task[3:], boxes), (name, k, task)
        hashes.append(world_hash(w))
    assert len(set(hashes)) == LEVELS  # 10,000 different worlds
    _TRAIN_HASHES[name] = set(hashes)


@pytest.mark.parametrize("name", FAMILIES)
def test_train_and_test_splits_share_no_world(name):
    train = _TRAIN_HASHES.get(name)
    if train is None:  # run alone: hash the training split here
        fam = family(name)
        train = {world_hash(fam.world("box", k)) for k in range(LEVELS)}
    fam = family(name)
    test = {world_hash(fam.world("box", TEST_START + k)) for k in range(2000)}
    assert len(test) == 2000 and not (train & test)


_CHILD = """
import hashlib, json, numpy as np
from polyworld.sim.families import family
out = {}
for name in ("clutter", "mazes", "rooms"):
    f = family(name)
    hs = []
    for k in list(range(20)) + [10**6, 2**40]:
        w = f.world("lshape", k)
        h = hashlib.sha256(np.asarray(w.bounds, dtype=np.float64).tobytes())
        for P in w.obstacles:
            h.update(np.int64(P.n).tobytes()); h.update(P.vertices.tobytes())
        hs.append(h.hexdigest())
    out[name] = hs
print(json.dumps(out))
"""


def test_same_world_in_a_second_process():
    got = json.loads(subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True, check=True).stdout)
    for name in FAMILIES:
        f = family(name)
        mine = [world_hash(f.world("lshape", k)) for k in list(range(20)) + [10**6, 2**40]]
        assert got[name] == mine


def test_clutter_nonconvex_obstacles_equal_python_floats_bit_for_bit():
    """The non-convex obstacles of 300 clutter levels, outline and convex parts, equal their placement recomputed in
    Python floats (math.cos, *, -, +) from the level's draws, bit for bit: no matrix product (BLAS kernels differ by
    CPU: FMA or not) places them."""
    from polyworld.sim.families import _place_kernel, _template

    fam = family("clutter")
    n, T = fam.n_obstacles, fam.max_tries
    checked = 0
    for k in range(300):
        rng = fam.rng(k)  # Clutter.level's draws, in its order (the convex polygons' come after)
        radii = 0.5 * rng.uniform(fam.size_min, fam.size_max, n)
        U = rng.random((n, T, 2))
        nonconvex = (rng.random(n) < fam.nonconvex).tolist()
        kinds = rng.integers(0, 3, n).tolist()
        turns = rng.uniform(-math.pi, math.pi, n).tolist()
        centres = np.zeros((n, 3))
        which = np.zeros(n, dtype=np.int64)
        placed = _place_kernel(radii, U, np.array([0.0, 0.0, fam.size, fam.size]), fam.min_gap, centres, which)
        lvl = fam.level("box", k)
        assert len(lvl.world.obstacles) == placed
        assert lvl.holes[:, :2].tobytes() == centres[:placed, :2].tobytes()
        for P, q, (cx, cy, r) in zip(lvl.world.obstacles, which[:placed].tolist(), centres[:placed].tolist()):
            if not nonconvex[q]:
                continue
            V, cuts, _ = _template(kinds[q])
            c, s = math.cos(turns[q]), math.sin(turns[q])
            X = np.array([((x * r) * c - (y * r) * s + cx, (x * r) * s + (y * r) * c + cy) for x, y in V.tolist()])
            assert P.vertices.tobytes() == X[: cuts[0]].tobytes(), (k, q)
            parts = [Q.vertices.tobytes() for Q in P.convex_parts()]
            assert parts == [X[a:b].tobytes() for a, b in zip(cuts[:-1], cuts[1:])], (k, q)
            checked += 1
    assert checked > 500


def test_robot_strip_equals_python_floats_bit_for_bit():
    """robot_strip (the rooms' door widths) projects elementwise, not by a matrix product (BLAS kernels differ by CPU)."""
    from polyworld.geometry.polygon import Polygon
    from polyworld.sim.families import robot_strip
    from polyworld.sim.world import robot_preset

    robots = [robot_preset(name) for name in ROBOT_PRESETS] + [Polygon.regular(7, 0.4, phase=0.5), Polygon.regular(5, 0.4, phase=0.1)]
    for R in robots:
        V = R.vertices.tolist()
        best = (math.inf, 0.0, 0.0, 0.0)
        for i in range(len(V)):
            (ax, ay), (bx, by) = V[i], V[(i + 1) % len(V)]
            L = math.hypot(bx - ax, by - ay)
            nx, ny = (by - ay) / L, -(bx - ax) / L
            proj = [x * nx + y * ny for x, y in V]
            w = max(proj) - min(proj)
            if w < best[0]:
                best = (w, nx, ny, 0.5 * (max(proj) + min(proj)))
        assert robot_strip(R)[1:] == best, V


_KERNELS_CHILD = """
import hashlib, json, numpy as np
from polyworld.sim.families import family
from polyworld.sim.world import World, dynamic_layout
def h(w):
    d = hashlib.sha256()
    for P in w.obstacles:
        d.update(P.vertices.tobytes())
        for Q in P.convex_parts():
            d.update(Q.vertices.tobytes())
    return d.hexdigest()
out = [h(family(name).world(robot, k)) for name in ("clutter", "mazes", "rooms") for robot in ("box", "triangle") for k in range(20)]
out += [h(World.generate(12, size=(0.5, 1.5), seed=s, min_gap=1.0)) for s in range(20)]
out += [h(World.layout("cluttered")), h(dynamic_layout())]
print(json.dumps(out))
"""


@pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"), reason="x86-64 kernel names")
def test_same_worlds_with_other_cpu_kernels():
    """The levels and World.generate's worlds do not depend on which CPU kernels numpy runs: a process that runs
    OpenBLAS's kernels for a CPU without FMA (OPENBLAS_CORETYPE) and none of numpy's dispatched SIMD code
    (NPY_DISABLE_CPU_FEATURES; SVML on AVX-512) builds the same worlds bit for bit."""
    try:
        from numpy._core import _multiarray_umath as mu
    except ImportError:  # numpy < 2
        from numpy.core import _multiarray_umath as mu
    simd = [f for f in getattr(mu, "__cpu_dispatch__", []) if getattr(mu, "__cpu_features__", {}).get(f)]
    env = dict(os.environ, OPENBLAS_CORETYPE="Sandybridge", NPY_DISABLE_CPU_FEATURES=" ".join(simd))
    runs = [subprocess.run([sys.executable, "-c", _KERNELS_CHILD], capture_output=True, text=True, check=True, env=e).stdout
            for e in (None, env)]  # fmt: skip
    assert json.loads(runs[0]) == json.loads(runs[1])


@pytest.mark.parametrize("name", FAMILIES)
@pytest.mark.parametrize("robot", ROBOT_PRESETS)
def test_every_robot_on_every_family_plans(name, robot):
    """Tasks of a few levels per robot: planned by the lattice planner (finite shortest path), expert works."""
    env = gym.make(IDS[name], robot=robot, num_levels=3, start_level=7).unwrapped
    for k in range(7, 10):
        _, info = env.reset(seed=k, options={"level": k})
        assert info["level"] == k and env.world.name == f"{name}[{k}]"
        assert _naive_free(env.world, env.pose)
        L = env.shortest_path_length()
        assert math.isfinite(L) and L >= math.hypot(*(env.goal - env.pose[:2])) - 0.3
    a = env.expert_action()
    assert env.action_space.contains(a)


@pytest.mark.parametrize("name", FAMILIES)
def test_expert_reaches_the_goal(name):
    env = gym.make(IDS[name], num_levels=0, start_level=123)
    u = env.unwrapped
    wins = 0
    for ep in range(3):
        env.reset(seed=ep)
        for _ in range(500):
            _, _, term, trunc, info = env.step(u.expert_action())
            if term or trunc:
                break
        wins += info["is_success"]
    assert wins == 3


def test_num_levels_uses_exactly_those_levels():
    env = gym.make("polyworld/NavigateMazes-v0", num_levels=8, start_level=500)
    seen, worlds = set(), set()
    env.reset(seed=3)
    for _ in range(300):
        _, info = env.reset()
        seen.add(info["level"])
        worlds.add(world_hash(env.unwrapped.world))
    assert seen == set(range(500, 508)) and len(worlds) == 8
    assert len(env.unwrapped._levels) == 8 and env.unwrapped._levels.builds == 8  # each built once


@pytest.mark.parametrize(
    "name, params, match",
    [
        ("mazes", {"cells": 1}, "cells"),
        ("mazes", {"corridor": 0.5}, "corridor"),  # no turn for the box (diameter 0.58 + clearance)
        ("mazes", {"wall": -0.1}, "wall"),
        ("clutter", {"density": -0.1}, "density"),
        ("clutter", {"density": 0.9}, "density"),
        ("clutter", {"min_gap": 0.3}, "min_gap"),
        ("clutter", {"size_min": 2.0, "size_max": 1.0}, "size_max"),
        ("rooms", {"rooms": 1}, "rooms"),
        ("rooms", {"narrow_gap": 0.0}, "narrow_gap"),
        ("rooms", {"narrow_gap": 0.01}, "narrow_gap"),  # narrow doors no wider than the robot: no pose passes
        ("rooms", {"door": 0.2}, "door"),
        ("rooms", {"rooms": 14}, "rooms"),
        ("rooms", {"colour": 1}, "colour"),
    ],
)
def test_bad_parameters_raise(name, params, match):
    with pytest.raises(ValueError, match=match):
        f = family(name, **params)
        f.level("box", 0)
    with pytest.raises(ValueError, match=match):
        gym.make(IDS[name], family_params=params).reset(seed=0)


@pytest.mark.parametrize("bad", [{"num_levels": -1}, {"start_level": -2}, {"family": "caves"}, {"world": "maze"},
                                 {"shaping": "geodesic"}])  # fmt: skip
def test_bad_env_arguments_raise(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        gym.make("polyworld/NavigateLevels-v0", **bad)


@pytest.mark.parametrize("name", ["mazes", "rooms"])
def test_geodesic_shaping_is_the_doors_potential(name):
    """shaping="geodesic" changes only the shaping term: gamma Phi(s') - Phi(s) with Phi = -w d, d the doors' path
    (tests/sim/test_doors.py's Dijkstra), 0 at a success; the same motion as Euclidean shaping."""
    kw = dict(num_levels=20, max_episode_steps=60)
    geo, euc = gym.make(IDS[name], shaping="geodesic", **kw), gym.make(IDS[name], shaping="euclidean", **kw)
    u = geo.unwrapped
    assert u.shaping == "geodesic" and euc.unwrapped.shaping == "euclidean"
    w, gamma = u.weights["progress_weight"], u.gamma
    rng = np.random.default_rng(3)
    checked = 0
    for ep in range(6):
        _, ig = geo.reset(seed=ep)
        _, ie = euc.reset(seed=ep)
        assert ig["level"] == ie["level"]
        cells = u._entry.level.cells
        g = u.goal

        def phis(pose, success, cells=cells, g=g):
            if success:
                return 0.0, 0.0
            return -w * naive.door_distance(cells, pose[:2], g), -w * math.dist(pose[:2], g)

        before = phis(u.pose, False)
        for _ in range(60):
            a = rng.uniform(-1, 1, geo.action_space.shape).astype(np.float32)
            _, rg, tg, trg, info = geo.step(a)
            _, re, te, tre, _ = euc.step(a)
            assert (tg, trg) == (te, tre) and np.array_equal(u.pose, euc.unwrapped.pose)
            after = phis(u.pose, info["is_success"])
            expect = (gamma * after[0] - before[0]) - (gamma * after[1] - before[1])
            assert rg - re == pytest.approx(expect, abs=1e-9)
            checked += 1
            before = after
            if tg or trg:
                break
    assert checked >= 100


@pytest.mark.parametrize("name", ["mazes", "rooms"])
def test_waypoint_observation_is_on_a_shortest_door_path(name):
    """observe_waypoint=True: the last 3 entries are the unit direction (robot frame) and the capped distance of a
    corner w with |p - w| + d(w, g) = d(p, g) (tests/naive.py's Dijkstra), w a door of p's cell or the goal."""
    env = gym.make(IDS[name], observe_waypoint=True, num_levels=20, max_episode_steps=40)
    u = env.unwrapped
    assert env.observation_space.shape == (gym.make(IDS[name]).observation_space.shape[0] + 3,)
    assert u.shaping == "euclidean"  # the observation alone does not change the shaping
    rng = np.random.default_rng(4)
    checked = 0
    for ep in range(8):
        obs, _ = env.reset(seed=ep)
        cells = u._entry.level.cells
        g = u.goal
        for _ in range(40):
            assert env.observation_space.contains(obs)
            x, y, th = u.pose
            ux, uy, dist = (float(v) for v in obs[-3:])
            c, s_ = math.cos(th), math.sin(th)
            corners = [tuple(g)] + [tuple(d) for d, j in zip(cells.doors, cells.joins) if naive._door_cell(cells, x, y) in j]
            total = naive.door_distance(cells, (x, y), g)
            fits = []
            for w in corners:
                ex, ey = w[0] - x, w[1] - y
                lx, ly = c * ex + s_ * ey, -s_ * ex + c * ey
                d = math.hypot(lx, ly)
                on_path = d + naive.door_distance(cells, w, g) == pytest.approx(total, rel=1e-9, abs=1e-9)
                if on_path and d > 1e-9 and abs(ux - lx / d) < 1e-5 and abs(uy - ly / d) < 1e-5:
                    fits.append(abs(dist - min(d, u.sensor_range) / u.sensor_range) < 1e-5)
            assert fits and all(fits), (ep, x, y)
            checked += 1
            obs, _, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
            if term or trunc:
                break
    assert checked >= 150


def test_geodesic_shaping_refused_without_doors():
    with pytest.raises(ValueError, match="shaping .*cells and doors"):
        gym.make("polyworld/NavigateLevels-v0", shaping="geodesic")
    with pytest.raises(ValueError, match="shaping .*MAX_DOORS"):
        gym.make("polyworld/NavigateMazes-v0", shaping="geodesic", family_params={"cells": 17})
    with pytest.raises(ValueError, match="shaping .*'auto', 'euclidean', 'geodesic'"):
        gym.make("polyworld/NavigateRooms-v0", shaping="doors")
    with pytest.raises(ValueError, match="observe_waypoint .*cells and doors"):
        gym.make("polyworld/NavigateLevels-v0", observe_waypoint=True)
    with pytest.raises(ValueError, match="observe_waypoint .*True or False"):
        gym.make("polyworld/NavigateMazes-v0", observe_waypoint="yes")
    with pytest.raises(ValueError, match="observe_waypoint .*MAX_DOORS"):
        gym.make_vec("polyworld/NavigateMazes-v0", num_envs=2, observe_waypoint=True, family_params={"cells": 17})


def test_rod_rejected_where_it_cannot_turn():
    with pytest.raises(ValueError, match="corridor"):
        family("mazes", corridor=1.0).level("rod", 0)


def _single_rollout(env_id, kwargs, seed, actions, mode, env=None):
    """Observations, rewards, flags and infos of one single environment driven like a vector env's row
    (``env``: that environment, reset with ``seed``; else a new one of ``env_id`` and ``kwargs``)."""
    env = gym.make(env_id, **kwargs) if env is None else env
    obs, info = env.reset(seed=seed)
    rows = [("reset", obs, info)]
    done = False
    for a in actions:
        if done and mode is AutoresetMode.NEXT_STEP:
            obs, info = env.reset()
            rows.append(("step", obs, 0.0, False, False, info))
            done = False
            continue
        obs, r, term, trunc, info = env.step(a)
        done = term or trunc
        if done and mode is AutoresetMode.SAME_STEP:
            final = (obs, info)
            obs, info = env.reset()
            rows.append(("step", obs, r, term, trunc, info, final))
            done = False
        else:
            rows.append(("step", obs, r, term, trunc, info))
    return rows


def _eq(a, b):
    if isinstance(a, dict):
        return all(_eq(a[k], b[k]) for k in a)
    return np.array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("name, extra", [("clutter", {}), ("mazes", {"observation_mode": "image+vector", "image_size": 16,
                                                                      "image_extent": 6.0}), ("rooms", {"lidar_rays": 8}),
                                         ("rooms", {"shaping": "geodesic", "observe_waypoint": True})])  # fmt: skip
def test_vector_equals_single_envs_with_level_switches(name, extra, mode):
    N, T, seed = 3, 70, 11
    kwargs = dict(num_levels=5, start_level=40, max_episode_steps=9, **extra)
    envs = gym.make_vec(IDS[name], num_envs=N, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kwargs)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, size=(T, N) + envs.single_action_space.shape).astype(np.float32)
    vobs, vinfo = envs.reset(seed=seed)
    steps = [envs.step(acts[t]) for t in range(T)]
    levels = set()
    for i in range(N):
        rows = _single_rollout(IDS[name], kwargs, seed + i, acts[:, i], mode)
        pick = (lambda o, i=i: {k: v[i] for k, v in o.items()}) if isinstance(vobs, dict) else (lambda o, i=i: o[i])
        assert _eq(rows[0][1], pick(vobs)) and rows[0][2]["level"] == vinfo["level"][i]
        for t, (obs, r, term, trunc, info) in enumerate(steps):
            row = rows[t + 1]
            assert _eq(row[1], pick(obs)), (i, t)
            assert (row[2], row[3], row[4]) == (r[i], term[i], trunc[i]), (i, t)
            for k, v in row[5].items():
                assert _eq(v, info[k][i]), (i, t, k)
            levels.add(row[5]["level"])
            if len(row) == 7:  # SAME_STEP: the final observation and infos
                assert info["_final_obs"][i]
                fo = info["final_obs"]
                assert _eq(row[6][0], {k: v[i] for k, v in fo.items()} if isinstance(fo, dict) else fo[i])
                for k, v in row[6][1].items():
                    assert _eq(v, info["final_info"][k][i]), (i, t, k)
    assert len(levels) >= 3  # the rollouts switched levels
    envs.close()


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_threaded_vector_equals_single_envs_with_level_switches(mode):
    """Above PARALLEL_MIN_ENVS the thread team steps the environments: still N single environments seeded seed + i."""
    from polyworld.envs.vector import PARALLEL_MIN_ENVS

    N, T, seed = PARALLEL_MIN_ENVS, 16, 5
    kwargs = dict(num_levels=32, start_level=3, max_episode_steps=5)
    envs = gym.make_vec(IDS["clutter"], num_envs=N, vectorization_mode="vector_entry_point", autoreset_mode=mode,
                        num_threads=4, **kwargs)  # fmt: skip
    assert envs.unwrapped.num_threads == 4
    rng = np.random.default_rng(1)
    acts = rng.uniform(-1, 1, size=(T, N) + envs.single_action_space.shape).astype(np.float32)
    vobs, vinfo = envs.reset(seed=seed)
    steps = [envs.step(acts[t]) for t in range(T)]
    envs.close()
    single = gym.make(IDS["clutter"], **kwargs)  # one environment, reset with each seed in turn
    levels = set()
    for i in range(N):
        rows = _single_rollout(None, None, seed + i, acts[:, i], mode, env=single)
        assert np.array_equal(rows[0][1], vobs[i]) and rows[0][2]["level"] == vinfo["level"][i]
        for t, (obs, r, term, trunc, info) in enumerate(steps):
            row = rows[t + 1]
            assert np.array_equal(row[1], obs[i]) and (row[2], row[3], row[4]) == (r[i], term[i], trunc[i]), (i, t)
            for k, v in row[5].items():
                assert _eq(v, info[k][i]), (i, t, k)
            levels.add(row[5]["level"])
            if len(row) == 7:
                assert info["_final_obs"][i] and np.array_equal(row[6][0], info["final_obs"][i]), (i, t)
                for k, v in row[6][1].items():
                    assert _eq(v, info["final_info"][k][i]), (i, t, k)
    assert len(levels) == 32  # every level of the split played, switches included


@pytest.mark.parametrize("env_id", LEVEL_IDS)
def test_check_env_pickle_and_same_seed(env_id):
    """Every level ID: gymnasium's env checker without warnings, a pickle round trip, same-seed rollouts equal."""
    import pickle
    import warnings

    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id, num_levels=10)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    rows = []
    for e in (env.unwrapped, clone, gym.make(env_id, num_levels=10).unwrapped):
        e.action_space.seed(5)
        obs, info = e.reset(seed=5)
        out = [obs, info["level"]]
        for _ in range(30):
            o, r, term, trunc, inf = e.step(e.action_space.sample())
            out += [o, r, term, inf["level"]]
        rows.append(out)
    assert all(_eq(a, b) for a, b in zip(rows[0], rows[1])) and all(_eq(a, b) for a, b in zip(rows[0], rows[2]))


def test_vector_levels_and_worlds():
    envs = gym.make_vec("polyworld/NavigateRooms-v0", num_envs=4, num_levels=0, start_level=TEST_START)
    _, info = envs.reset(seed=0)
    u = envs.unwrapped
    assert [w.name for w in u.worlds] == [f"rooms[{k}]" for k in info["level"]]
    assert np.all(info["level"] >= TEST_START)
    _, info = envs.reset(options={"level": [3, 4, 5, 6]})
    assert info["level"].tolist() == [3, 4, 5, 6] and u.world.name == "rooms[3]"
    for bad in ([1, 2], -1, 2.5):
        with pytest.raises(ValueError, match="level"):
            envs.reset(options={"level": bad})
    env = gym.make("polyworld/NavigateRooms-v0")
    for bad in (-1, 2.5, "3"):
        with pytest.raises(ValueError, match="level"):
            env.reset(options={"level": bad})
