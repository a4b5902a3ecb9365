"""Plans and the expert for a unicycle: rotations in place and drives along the heading only.

Moves are checked by their definition (equal positions, or equal headings and a
displacement parallel to the heading), collisions by tests/naive.py's
polygons_intersect on the robot's convex parts, never by the planner's own kernels.
"""

from __future__ import annotations

import math

import gymnasium as gym
import naive
import numpy as np
import pytest

import polyworld  # noqa: F401  (registers the IDs)
from polyworld.sim.planning import DYNAMICS, Planner, _unicycle_edge_mask, densify, get_planner
from polyworld.sim.world import World

#: Round-off allowed in a drive's direction (sine of its angle to the heading): plan
#: waypoints are sums and products of a few floats of order 10.
SIN_TOL = 1e-9


# ============================================================================ helpers
def moves(poses):
    """Classify each step of a path: ``("turn", dtheta)`` or ``("drive", signed length)``.

    Raises AssertionError for a step that is neither a rotation in place nor a
    translation along the heading.
    """
    out = []
    for a, b in zip(poses[:-1], poses[1:]):
        if a[0] == b[0] and a[1] == b[1]:
            dt = math.remainder(b[2] - a[2], 2 * math.pi)
            assert 0 < abs(dt) <= math.pi / 2 + 1e-12, f"turn {a.tolist()} -> {b.tolist()}"
            out.append(("turn", dt))
            continue
        assert a[2] == b[2], f"{a.tolist()} -> {b.tolist()} translates while turning"
        d = b[:2] - a[:2]
        L = math.hypot(*d)
        c, s = math.cos(a[2]), math.sin(a[2])
        assert abs(d[0] * s - d[1] * c) <= SIN_TOL * L, f"{a.tolist()} -> {b.tolist()} is not along the heading"
        out.append(("drive", L if d[0] * c + d[1] * s > 0 else -L))
    return out


def assert_collision_free(world, poses, step=0.02):
    for q in densify(poses, step, radius=world.robot.radius):
        assert not naive.robot_collides(world, q), f"the robot at {q.tolist()} meets an obstacle"


@pytest.fixture(scope="module")
def cluttered():
    return get_planner(World.layout("cluttered"), dynamics="unicycle")


# ============================================================================ planner
def test_unicycle_edges_are_the_admissible_holonomic_edges(cluttered):
    U = cluttered
    H = get_planner(World.layout("cluttered"))
    assert U.dynamics == "unicycle" and H.dynamics == "holonomic"
    np.testing.assert_array_equal(U.free, H.free)
    assert np.all(U.edges & ~H.edges == 0), "a unicycle edge the holonomic lattice has not certified"
    planar = (U.edges & 0xFF).astype(np.int64)
    DI = np.array([1, -1, 0, 0, 1, -1, 1, -1])
    DJ = np.array([0, 0, 1, -1, 1, -1, -1, 1])
    for k in range(U.n_theta):
        bits = {b for b in range(8) if np.any(planar[:, :, k] >> b & 1)}
        th = 2 * math.pi * k / U.n_theta
        if (8 * k) % U.n_theta:
            assert not bits, f"heading {k} ({math.degrees(th)} degrees) drives along {bits}"
            continue
        for b in bits:  # along the heading, forward or back
            assert abs(DI[b] * math.sin(th) - DJ[b] * math.cos(th)) < 1e-12
        assert len(bits) == 2
    # rotations are kept as they are
    np.testing.assert_array_equal(U.edges & 0x300, H.edges & 0x300)
    assert _unicycle_edge_mask(16)[0] == (1 << 8) | (1 << 9) | 0b11


@pytest.mark.parametrize("robot", ["box", "lshape", "rod"])
def test_unicycle_plans_hold_only_admissible_collision_free_moves(robot):
    P = get_planner(World.layout("cluttered", robot=robot), dynamics="unicycle")
    rng = np.random.default_rng(3)
    for _ in range(4):
        s, g, L = P.sample_task(rng, min_distance=3.0)
        for shortcut in (True, False):
            r = P.plan(s, g, shortcut=shortcut)
            assert r.success and r.dynamics == "unicycle"
            np.testing.assert_allclose(r.poses[0], s)
            np.testing.assert_allclose(r.poses[-1], g)
            m = moves(r.poses)
            assert r.length == pytest.approx(sum(abs(v) for kind, v in m if kind == "drive"))
            assert r.length >= math.hypot(*(g[:2] - s[:2])) - 1e-12
            assert_collision_free(P.world, r.poses, step=0.03)
        assert L == pytest.approx(P.plan(s, g).length)


def test_sideways_goal_the_holonomic_plan_strafes_and_the_unicycle_turns():
    """Goal one unit to the robot's left, same heading: a strafe for a holonomic robot."""
    world = World.layout("empty")
    s, g = (5.0, 5.0, 0.0), (5.0, 6.0, 0.0)
    H = get_planner(world).plan(s, g)
    assert H.success and H.poses.shape[0] == 2 and H.length == pytest.approx(1.0)
    with pytest.raises(AssertionError, match="not along the heading"):
        moves(H.poses)
    U = get_planner(world, dynamics="unicycle").plan(s, g)
    assert U.success and U.length == pytest.approx(1.0)
    m = moves(U.poses)
    assert [kind for kind, _ in m] == ["turn", "drive", "turn"]
    assert abs(m[0][1]) == pytest.approx(math.pi / 2) and m[2][1] == pytest.approx(-m[0][1])


def test_unicycle_plan_in_a_slot_turns_where_there_is_room():
    """A rod in a slot too low to turn in (height 0.6, rod length 1) drives out before turning.

    The slot ends at x = 6: the rod must drive along its heading until it has
    room, and turn only there.
    """
    from polyworld.geometry.polygon import Polygon

    floor = Polygon([(0.0, 0.0), (6.0, 0.0), (6.0, 4.7), (0.0, 4.7)])
    roof = Polygon([(0.0, 5.3), (6.0, 5.3), (6.0, 10.0), (0.0, 10.0)])
    world = World(obstacles=[floor, roof], robot="rod")
    s, g = (2.0, 5.0, 0.0), (8.0, 8.0, 0.0)
    U = get_planner(world, resolution=0.1, dynamics="unicycle")
    r = U.plan(s, g)
    assert r.success, r.status
    m = moves(r.poses)
    # inside the slot the rod stays (nearly) horizontal, forward or back: it turns out of it
    for q in r.poses:
        if q[0] < 6.0 - 0.5:
            assert abs(math.sin(q[2])) < 0.2, f"turned inside the slot at {q.tolist()}"
    # and, out of it, turns by more than 45 degrees to drive up to the goal
    assert any(kind == "drive" and a[0] > 6.0 and abs(math.sin(a[2])) > 0.7 for (kind, _), a in zip(m, r.poses[:-1]))
    assert_collision_free(world, r.poses)


def test_unicycle_plans_from_poses_near_walls(cluttered):
    """A pose too close to a wall to turn in place still links (drive first, then turn)."""
    P = cluttered
    xmin, ymin, xmax, ymax = P.world.bounds
    rng = np.random.default_rng(5)
    ok = 0
    for _ in range(20):
        q = np.array([rng.uniform(xmin + 0.3, xmax - 0.3), ymax - P.world.robot.radius - 0.02, rng.uniform(-0.3, 0.3)])
        if not P.is_free(q) or P.clearance(q) <= 0:
            continue
        r = P.plan(q, (5.0, 5.0, 0.0))
        if r.success:
            ok += 1
            moves(r.poses)
            assert_collision_free(P.world, r.poses, step=0.03)
    assert ok >= 5


def test_unicycle_distance_field_and_tasks(cluttered):
    P = cluttered
    rng = np.random.default_rng(8)
    s, g, L = P.sample_task(rng, min_distance=2.0)
    f = P.distance_field(g)
    assert f.value(g) == pytest.approx(0.0)
    assert f.value(s) >= math.hypot(*(g[:2] - s[:2])) - 1e-9


@pytest.mark.parametrize("kw, match", [
    (dict(dynamics="ackermann"), r"dynamics \(current value: 'ackermann'\).*\['holonomic', 'unicycle'\]"),
    (dict(dynamics="unicycle", n_theta=12), r"n_theta \(current value: 12\) must be a multiple of 8"),
])  # fmt: skip
def test_unicycle_planner_bad_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        Planner(World.layout("empty"), resolution=0.5, **kw)
    assert DYNAMICS == ("holonomic", "unicycle")


# ============================================================================ expert
def _run_expert(env, options=None, seed=0):
    u = env.unwrapped
    env.reset(seed=seed, options=options)
    poses = [u.pose]
    actions = []
    info = {}
    for _ in range(env.spec.max_episode_steps):
        a = u.expert_action()
        actions.append(np.asarray(a, dtype=np.float64))
        _, _, te, tr, info = env.step(a)
        poses.append(u.pose)
        assert not info["collided"], f"collision at {u.pose.tolist()}"
        if te or tr:
            break
    return np.array(poses), np.array(actions), info


@pytest.mark.parametrize("robot", ["box", "lshape", "rod"])
def test_unicycle_expert_trajectories_are_collision_free_and_reach_the_goal(robot):
    env = gym.make("polyworld/NavigateUnicycle-v0", robot=robot)
    u = env.unwrapped
    assert u.planner.dynamics == "unicycle"
    rng = np.random.default_rng(11)
    wins = 0
    for ep in range(3):
        s, g, L = u.planner.sample_task(rng, min_distance=u.min_goal_distance)
        poses, actions, info = _run_expert(env, {"start": s, "goal": g}, seed=ep)
        wins += info["is_success"]
        # shortest_path_length is the unicycle plan's length
        assert info["shortest_path_length"] == pytest.approx(L)
        # every step either turns in place or drives with (almost) no turning
        assert np.all(np.abs(actions) <= 1.0)
        drive = np.abs(actions[:, 0]) > 0
        assert np.all(np.abs(actions[drive, 1]) * u.max_turn_rate * u.dt < 1e-4)
        # the executed trajectory, checked at every step and between steps
        for a, b in zip(poses[:-1], poses[1:]):
            for t in (0.0, 0.5, 1.0):
                q = a + t * np.array([b[0] - a[0], b[1] - a[1], math.remainder(b[2] - a[2], 2 * math.pi)])
                assert not naive.robot_collides(u.world, q), f"the robot at {q.tolist()} meets an obstacle"
    assert wins == 3


def test_unicycle_expert_turns_in_place_instead_of_strafing():
    env = gym.make("polyworld/NavigateUnicycle-v0", world="empty")
    u = env.unwrapped
    poses, actions, info = _run_expert(env, {"start": (5.0, 3.0, 0.0), "goal": (5.0, 7.0, 0.0)})
    assert info["is_success"]
    assert np.all(actions[:3, 0] == 0.0) and np.all(actions[:3, 1] != 0.0)  # first it turns
    assert info["path_length"] == pytest.approx(4.0 - u.success_radius, abs=u.max_speed * u.dt)
    assert np.all(np.abs(poses[:, 0] - 5.0) < 1e-6)  # then drives straight up


def test_unicycle_expert_replans_after_being_moved():
    env = gym.make("polyworld/NavigateUnicycle-v0", world="empty")
    u = env.unwrapped
    env.reset(seed=0, options={"start": (2.0, 2.0, 0.0), "goal": (8.0, 8.0, 0.0)})
    for _ in range(8):  # turn by 45 degrees (4 steps), then drive
        env.step(u.expert_action())
    old = u._path
    assert u.pose[0] > 2.1 and u.pose[2] == pytest.approx(math.pi / 4)
    env.step(np.array([0.0, 1.0], dtype=np.float32))  # a turn the plan did not ask for
    _, _, _, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))  # and a drive off the path
    assert not info["collided"]
    u.expert_action()
    assert u._path is not old
    info = {}
    for _ in range(env.spec.max_episode_steps):
        _, _, te, tr, info = env.step(u.expert_action())
        assert not info["collided"]
        if te or tr:
            break
    assert info["is_success"]


@pytest.mark.slow
def test_unicycle_expert_on_100_held_out_tasks():
    """The scripted expert of NavigateUnicycle-v0 on 100 held-out tasks (as
    ``agents/evaluate.py --tasks fresh`` draws them): it succeeds in at least 98, with no
    collision, and drives no longer than the plan SPL measures it by."""
    env = gym.make("polyworld/NavigateUnicycle-v0")
    u = env.unwrapped
    wins = 0
    for i in range(100):
        s, g, L = u.planner.sample_task(np.random.default_rng(10_000 + i), min_distance=u.min_goal_distance)
        env.reset(seed=10_000 + i, options={"start": s, "goal": g})
        for _ in range(env.spec.max_episode_steps):
            _, _, te, tr, info = env.step(u.expert_action())
            assert not info["collided"], f"task {i}: collision at {u.pose.tolist()}"
            if te or tr:
                break
        wins += info["is_success"]
        if info["is_success"]:
            assert info["path_length"] <= info["shortest_path_length"] + 1e-6
    assert wins >= 98
