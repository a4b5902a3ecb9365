"""Tests of the task draws and goal-cell fields (polyworld/sim/tasks.py).

Every drawn start and goal is checked with tests/naive.py's edge-by-edge polygon test
(independent of the contact kernels that drew them) and linked to the env's own fine
planner lattice in one connected component; a sample is planned end to end.
"""

from __future__ import annotations

import math

import gymnasium as gym
import naive
import numpy as np
import pytest

import polyworld  # noqa: F401  (registers the IDs)
from polyworld._registration import ENV_IDS
from polyworld.errors import InfeasibleError
from polyworld.sim.planning import get_planner
from polyworld.sim.tasks import FIELD_UNREACHABLE, get_task_tables, stream_state
from polyworld.sim.world import resolve_world

LAYOUTS = [("empty", None), ("cluttered", None), ("corridor", None), ("maze", None), ("piano", "rod"), ("cluttered", "lshape")]


def _parts(V, off):
    return [V[off[i] : off[i + 1]] for i in range(len(off) - 1)]


class NaiveWorld:
    """The world's convex parts and the robot's, for tests/naive.py's polygon test."""

    def __init__(self, world):
        self.world = world
        self.robot = _parts(world.robot_packed.vertices, world.robot_packed.offsets)
        self.parts = _parts(world.packed.vertices, world.packed.offsets)
        self.boxes = np.array([[P[:, 0].min(), P[:, 1].min(), P[:, 0].max(), P[:, 1].max()] for P in self.parts])

    def free(self, pose) -> bool:
        """The robot at ``pose`` lies inside the bounds and meets no obstacle part (touching counts)."""
        b = self.world.bounds
        for R in self.robot:
            Rw = naive.transform(R, pose)
            if Rw[:, 0].min() < b[0] or Rw[:, 0].max() > b[2] or Rw[:, 1].min() < b[1] or Rw[:, 1].max() > b[3]:
                return False
            lo, hi = Rw.min(axis=0), Rw.max(axis=0)
            near = np.flatnonzero(
                (self.boxes[:, 0] <= hi[0]) & (self.boxes[:, 2] >= lo[0]) & (self.boxes[:, 1] <= hi[1]) & (self.boxes[:, 3] >= lo[1])
            )  # parts whose bounding box misses the robot's cannot meet it
            if any(naive.polygons_intersect(Rw, self.parts[j]) for j in near):
                return False
        return True


def _fine_labels(planner, pose):
    """Components of the fine planner's lattice that ``pose`` links to by certified motions."""
    q = np.asarray(pose, dtype=float)
    ids, _ = planner._attach(q, planner.clearance(q))
    return set(planner.labels[ids].tolist())


def check_drawn_tasks(world_name, robot, n):
    world = resolve_world(world_name, robot=robot)
    T = get_task_tables(world)
    ref = NaiveWorld(world)
    fine = get_planner(world)  # the environments' planner (h = 0.1, 16 headings)
    S = stream_state(12345)
    starts, goals = [], []
    for t in range(n):
        s, g, row = T.draw(S, 2.0)
        assert ref.free(s) and ref.free(g), (t, s, g)
        assert math.hypot(g[0] - s[0], g[1] - s[1]) >= 2.0
        assert row == T.row_of(g[0], g[1]) and row >= 0
        ls, lg = _fine_labels(fine, s), _fine_labels(fine, g)
        assert ls and lg and ls & lg, (t, s, g, ls, lg)
        starts.append(s)
        goals.append(g)
    starts, goals = np.array(starts), np.array(goals)
    # a continuous distribution over the whole free space: no repeats, every part of the world
    assert len({tuple(q) for q in np.round(starts, 9)}) == n
    b = world.bounds
    assert starts[:, 0].min() < b[0] + 0.25 * (b[2] - b[0]) and starts[:, 0].max() > b[2] - 0.25 * (b[2] - b[0])
    assert np.ptp(starts[:, 2]) > 5.0  # headings all around
    return starts, goals, fine


@pytest.mark.parametrize("world, robot", LAYOUTS)
def test_1000_drawn_tasks_are_free_and_connected(world, robot):
    starts, goals, fine = check_drawn_tasks(world, robot, 1000)
    for s, g in zip(starts[:5], goals[:5]):  # end to end: the planner finds a path
        assert fine.plan(s, g).success


@pytest.mark.slow
@pytest.mark.parametrize("world, robot", LAYOUTS)
def test_10000_drawn_tasks_are_free_and_connected(world, robot):
    starts, goals, fine = check_drawn_tasks(world, robot, 10_000)
    for s, g in zip(starts[:40], goals[:40]):
        assert fine.plan(s, g).success


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_300_seeded_resets_give_distinct_tasks_and_the_same_again(env_id):
    env = gym.make(env_id).unwrapped
    tasks = []
    for seed in range(300):
        env.reset(seed=seed)
        tasks.append(tuple(np.round(np.concatenate([env.pose, env._goal_pose]), 9)))
    assert len(set(tasks)) >= 295
    again = gym.make(env_id).unwrapped
    for seed in (0, 17, 299):
        again.reset(seed=seed)
        assert tuple(np.round(np.concatenate([again.pose, again._goal_pose]), 9)) == tasks[seed]
    # unseeded resets continue the stream: episode 2 after reset(seed=5) is the same in both
    env.reset(seed=5)
    again.reset(seed=5)
    env.reset()
    again.reset()
    assert np.array_equal(env.pose, again.pose) and np.array_equal(env.goal, again.goal)


def test_goal_distance_bounds_are_kept():
    env = gym.make("polyworld/Navigate-v0", min_goal_distance=3.0, max_goal_distance=4.0).unwrapped
    for seed in range(200):
        env.reset(seed=seed)
        d = float(np.hypot(*(env.goal - env.pose[:2])))
        assert 3.0 <= d <= 4.0


def test_no_task_raises_naming_the_bounds():
    with pytest.raises(InfeasibleError, match="min_distance=30.0"):
        gym.make_vec("polyworld/Navigate-v0", num_envs=2, min_goal_distance=30.0)
    env = gym.make("polyworld/Navigate-v0", min_goal_distance=30.0)
    with pytest.raises(InfeasibleError, match="min_distance=30.0"):
        env.reset(seed=0)


@pytest.mark.parametrize("world, robot", [("maze", None), ("piano", "rod")])
def test_cell_fields_are_the_dijkstra_of_their_cell(world, robot):
    T = get_task_tables(resolve_world(world, robot=robot))
    L = T.lattice
    nx, ny, nt = L.shape
    F = T.fields
    assert F.dtype == np.uint16 and F.shape == (T.cells.size, nx, ny, nt)
    rng = np.random.default_rng(0)
    for r in rng.choice(T.cells.size, 3, replace=False):
        cell = int(T.cells[r])
        src = np.array([cell * nt + k for k in range(nt) if L.free.reshape(-1)[cell * nt + k]], dtype=np.int64)
        _, _, dist, _ = L._run_search(src, np.zeros(src.size), np.full(nx * ny * nt, np.inf), 0.0, 0.0, False)
        got = F[r].reshape(-1)
        fin = np.isfinite(dist)
        assert np.array_equal(got == FIELD_UNREACHABLE, ~fin)
        assert np.all(np.abs(got[fin] * T.quantum - dist[fin]) <= 0.5 * T.quantum + 1e-9)
        assert np.all(got[src] == 0)
        i, j = divmod(cell, ny)
        assert T.row_of(L.origin[0] + i * L.resolution, L.origin[1] + j * L.resolution) == r
