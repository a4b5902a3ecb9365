"""The multi-robot ParallelEnv (polyworld.multi): exact sweeps judged by tests/naive.py, the PettingZoo API, seeding, input errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

import naive  # noqa: E402

import polyworld.multi  # noqa: E402
from polyworld.geometry.polygon import Polygon  # noqa: E402
from polyworld.sim.world import World  # noqa: E402


def _gap_world(gap: float) -> World:
    """A 10 x 4 room split by a wall at x = 5 with one opening of width ``gap`` centred at y = 2."""
    lo, hi = 2.0 - 0.5 * gap, 2.0 + 0.5 * gap
    wall = [Polygon.box(0.1, lo, center=(5.0, 0.5 * lo)), Polygon.box(0.1, 4.0 - hi, center=(5.0, 0.5 * (hi + 4.0)))]
    return World(wall, bounds=(0.0, 0.0, 10.0, 4.0), robot="box", name="gap")


def _overlaps(world, polys_local, poses) -> str | None:
    """The naive judge: which robot meets an obstacle, a wall or another robot at ``poses`` (None: nothing)."""
    for k, q in enumerate(poses):
        if naive.robot_collides(world, q):
            return f"robot {k} at {tuple(q)} meets an obstacle"
    parts = [p.vertices for p in world.robot.convex_parts()]
    for a in range(len(poses)):
        for b in range(a + 1, len(poses)):
            if math.hypot(poses[a][0] - poses[b][0], poses[a][1] - poses[b][1]) > 2 * world.robot.radius:
                continue
            for Pa in parts:
                for Pb in parts:
                    if naive.polygons_intersect(naive.transform(Pa, poses[a]), naive.transform(Pb, poses[b])):
                        return f"robots {a} and {b} overlap at {tuple(poses[a])}, {tuple(poses[b])}"
    return None


def _densely(world, X0, X1, ts, samples):
    """Judge one step's motion: robot k at ``X0 + min(s, t_k) / t_k (X1 - X0)`` for ``samples`` fractions s."""
    dq = X1 - X0
    dq[:, 2] = np.arctan2(np.sin(dq[:, 2]), np.cos(dq[:, 2]))
    for s in np.linspace(0.0, 1.0, samples):
        poses = []
        for k in range(len(X0)):
            f = 0.0 if ts[k] == 0.0 else min(s, ts[k]) / ts[k]
            poses.append(X0[k] + f * dq[k])
        bad = _overlaps(world, None, poses)
        if bad:
            return f"at s = {s}: {bad}"
    return None


@pytest.mark.parametrize("spin, wobble", [(0.0, 0.0), (0.0, 0.02), (1.0, 0.05)])
def test_swap_through_narrow_gap_at_full_speed_never_overlaps(spin, wobble):
    # 2 units per step (8 robot lengths of 0.5): without the robot-robot sweep they pass through each other
    world = _gap_world(0.5)
    env = polyworld.multi.parallel_env(num_robots=2, world=world, max_speed=20.0, max_turn_rate=10.0, k_obstacles=2, k_robots=1)
    starts = [(2.0, 2.0, 0.0), (8.0, 2.0, 0.0)]
    goals = [(8.0, 2.0), (2.0, 2.0)]
    env.reset(seed=0, options={"starts": starts, "goals": goals})
    rng = np.random.default_rng(1)
    hits = 0
    for step in range(40):
        X0 = env.poses
        acts = {}
        for a in env.agents:
            k = int(a.split("_")[1])
            gx, gy = env.goals[k]
            dx, dy = gx - X0[k, 0], gy - X0[k, 1]
            c, s = math.cos(X0[k, 2]), math.sin(X0[k, 2])
            v = np.array([c * dx + s * dy, -s * dx + c * dy])
            v = v / max(1e-9, np.abs(v).max())
            acts[a] = np.array([v[0], v[1] + rng.uniform(-wobble, wobble), spin * rng.choice([-1.0, 1.0])])
        if not acts:
            break
        _, _, _, _, infos = env.step(acts)
        ts = np.array([infos.get(f"robot_{k}", {"t": 0.0})["t"] for k in range(2)])
        hits += sum(int(i["collided"]) for i in infos.values())
        bad = _densely(world, X0, env.poses, ts, 60)
        assert bad is None, f"step {step}: {bad}"
    assert hits > 0  # the robots (or the wall) did stop them: the test exercised contacts


def test_4000_random_steps_no_overlap():
    env = polyworld.multi.parallel_env(num_robots=6, world="cluttered", max_speed=3.0, max_turn_rate=4.0, max_steps=100)
    rng = np.random.default_rng(0)
    env.reset(seed=3)
    world = env.world
    steps = collisions = close_calls = 0
    while steps < 4000:
        if not env.agents:
            env.reset()
        acts = {a: np.sign(rng.uniform(-1, 1, 3)) * rng.uniform(0.5, 1.0, 3) for a in env.agents}
        _, _, _, _, infos = env.step(acts)
        steps += 1
        collisions += sum(int(i["collided"]) for i in infos.values())
        P = env.poses
        bad = _overlaps(world, None, list(P))
        assert bad is None, f"step {steps}: {bad}"
        for a in range(len(P)):
            for b in range(a + 1, len(P)):
                if math.hypot(*(P[a, :2] - P[b, :2])) < 2 * world.robot.radius + 0.01:
                    close_calls += 1  # bounding discs within 0.01: robot pairs were tested up close
    assert collisions > 50
    assert close_calls > 0


@pytest.mark.filterwarnings("ignore:The old environment creation API:DeprecationWarning")
def test_parallel_api():
    from pettingzoo.test import parallel_api_test

    parallel_api_test(polyworld.multi.parallel_env(num_robots=3, max_steps=50), num_cycles=200)
    parallel_api_test(polyworld.multi.parallel_env(num_robots=4, task="swap", max_steps=50), num_cycles=200)


@pytest.mark.filterwarnings("ignore:The old environment creation API:DeprecationWarning")
def test_pettingzoo_parallel_seed_test():
    from pettingzoo.test import parallel_seed_test

    parallel_seed_test(lambda: polyworld.multi.parallel_env(num_robots=3, max_steps=50), num_cycles=100)


def _rollout(seed):
    env = polyworld.multi.parallel_env(num_robots=4, max_steps=40)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(7)
    out = [np.stack([obs[a] for a in sorted(obs)])]
    while env.agents:
        acts = {a: rng.uniform(-1, 1, 3) for a in sorted(env.agents)}
        obs, rew, _, _, _ = env.step(acts)
        out.append(np.array([rew[a] for a in sorted(rew)]))
        out.append(np.stack([obs[a] for a in sorted(obs)]))
    return out, env.poses


def test_seeding_reproducible():
    a, pa = _rollout(5)
    b, pb = _rollout(5)
    c, _ = _rollout(6)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))
    assert np.array_equal(pa, pb)
    assert not np.array_equal(a[0], c[0])


def test_swap_preset_and_robot_polygons():
    env = polyworld.multi.parallel_env(num_robots=4, task="swap")
    env.reset(seed=0)
    P = env.robot_polygons()
    assert len(P) == 4 and all(V.shape == (4, 2) for V in P)
    np.testing.assert_allclose(env.goals, [[1.5, 5.0], [5.0, 1.5], [8.5, 5.0], [5.0, 8.5]], atol=1e-12)
    np.testing.assert_allclose(P[0].mean(0), [8.5, 5.0], atol=1e-12)
    # the swap's goals are diametrically opposite its starts
    np.testing.assert_allclose(env.poses[:, :2] + env.goals, np.full((4, 2), 10.0), atol=1e-12)


def test_nonconvex_robots_judged_densely():
    env = polyworld.multi.parallel_env(num_robots=4, robot="lshape", world="empty", max_speed=5.0, max_turn_rate=8.0)
    env.reset(seed=1)
    rng = np.random.default_rng(2)
    hits = 0
    for step in range(150):
        if not env.agents:
            env.reset()
        X0 = env.poses
        # every robot drives at the centroid of the others at full speed, spinning
        acts = {}
        for a in env.agents:
            k = int(a.split("_")[1])
            d = np.delete(X0[:, :2], k, axis=0).mean(0) - X0[k, :2]
            c, s = math.cos(X0[k, 2]), math.sin(X0[k, 2])
            v = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
            acts[a] = np.array([*(v / max(1e-9, np.abs(v).max())), rng.uniform(-1, 1)])
        _, _, _, _, infos = env.step(acts)
        ts = np.array([infos[f"robot_{k}"]["t"] if f"robot_{k}" in infos else 0.0 for k in range(4)])
        hits += sum(int(i["collided"]) for i in infos.values())
        bad = _densely(env.world, X0, env.poses, ts, 25)
        assert bad is None, f"step {step}: {bad}"
    assert hits > 0


def test_spinning_rods_never_sweep_through_each_other():
    # rods of length 1 side by side, 0.3 apart, spinning at 3 rad a step: only the r |dtheta| term of mu stops them
    env = polyworld.multi.parallel_env(num_robots=2, robot="rod", world="empty", max_turn_rate=30.0)
    env.reset(seed=0, options={"starts": [(5.0, 5.0, 0.0), (5.0, 5.3, 0.0)], "goals": [(1.0, 1.0), (9.0, 9.0)]})
    hits = 0
    for step in range(20):
        X0 = env.poses
        _, _, _, _, infos = env.step({"robot_0": np.array([0.0, 0.0, 1.0]), "robot_1": np.array([0.0, 0.0, -1.0])})
        ts = np.array([infos[f"robot_{k}"]["t"] for k in range(2)])
        hits += sum(int(i["collided"]) for i in infos.values())
        bad = _densely(env.world, X0, env.poses, ts, 200)
        assert bad is None, f"step {step}: {bad}"
    assert hits > 0


@pytest.mark.parametrize(
    "options, match",
    [
        ({"starts": [(5.0, 5.0, 0.0), (5.2, 5.0, 0.0)], "goals": [(1, 1), (9, 9)]}, r"starts\[1\] \(current value: \(5.2, 5.0, 0.0\)\).*robot 0"),
        ({"starts": [(0.1, 5.0, 0.0), (5.0, 5.0, 0.0)], "goals": [(1, 1), (9, 9)]}, r"starts\[0\] \(current value: \(0.1, 5.0, 0.0\)\).*obstacle"),
        ({"starts": [(2.0, 5.0, 0.0)], "goals": [(1, 1), (9, 9)]}, r"starts \(current value: \[\(2.0, 5.0, 0.0\)\]\) must be 2"),
        ({"starts": [(2.0, 5.0, 0.0), (7.0, 5.0, float("nan"))]}, r"starts \(current value"),
        ({"starts": [(2.0, 5.0, 0.0), (7.0, 5.0, 0.0)], "goals": [(1, 1), (19, 9)]}, r"goals\[1\] \(current value: \(19.0, 9.0\)\)"),
        ({"goals": [(1, 1)]}, r"goals \(current value: \[\(1, 1\)\]\) must be 2"),
        ({"start": (1, 1, 0)}, r"takes 'starts' \(one per robot\), not 'start'"),
    ],
)
def test_bad_reset_options_raise(options, match):
    env = polyworld.multi.parallel_env(num_robots=2, world="empty")
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"num_robots": 0}, r"num_robots \(current value: 0\)"),
        ({"task": "circle"}, r"task \(current value: 'circle'\)"),
        ({"dynamics": "car"}, r"dynamics \(current value: 'car'\)"),
        ({"max_speed": -1.0}, r"max_speed \(current value: -1.0\)"),
        ({"k_robots": -2}, r"k_robots \(current value: -2\)"),
    ],
)
def test_bad_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        polyworld.multi.parallel_env(**kwargs)


def test_bad_action_raises():
    env = polyworld.multi.parallel_env(num_robots=2, world="empty")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action of robot_1 \(current value: \[nan"):
        env.step({"robot_0": np.zeros(3), "robot_1": [float("nan"), 0.0, 0.0]})
    with pytest.raises(ValueError, match=r"agent \(current value: 'robot_9'\)"):
        env.step({"robot_9": np.zeros(3)})


def test_success_terminates_and_parks():
    env = polyworld.multi.parallel_env(num_robots=2, world="empty")
    env.reset(seed=0, options={"starts": [(2.0, 2.0, 0.0), (8.0, 8.0, 0.0)], "goals": [(2.2, 2.0), (2.0, 8.0)]})
    _, rew, term, trunc, infos = env.step({"robot_0": np.zeros(3), "robot_1": np.zeros(3)})
    assert term["robot_0"] and infos["robot_0"]["is_success"] and rew["robot_0"] > 9.0
    assert env.agents == ["robot_1"]
    # the parked robot is still a body: robot 1 driving into it stops at contact
    env.reset(options={"starts": [(2.0, 2.0, 0.0), (4.0, 2.0, 0.0)], "goals": [(2.2, 2.0), (1.0, 8.0)]})
    env.step({"robot_0": np.zeros(3), "robot_1": np.zeros(3)})
    for _ in range(30):
        _, _, _, _, infos = env.step({"robot_1": np.array([-1.0, 0.0, 0.0])})
    assert infos["robot_1"]["collided"]
    assert _overlaps(env.world, None, list(env.poses)) is None
    assert env.poses[1, 0] - env.poses[0, 0] == pytest.approx(0.5, abs=1e-5)


def test_render_draws_every_robot(tmp_path):
    from polyworld.view.render import save_png

    env = polyworld.multi.parallel_env(num_robots=4, task="swap", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.dtype == np.uint8
    colours = {tuple(c) for c in frame.reshape(-1, 3).tolist()}
    for k in range(4):
        assert tuple(env.PALETTE[k]) in colours
    save_png(frame, tmp_path / "swap.png")
    assert (tmp_path / "swap.png").stat().st_size > 0


def test_observation_slots_match_gjk():
    import polyworld as pw

    env = polyworld.multi.parallel_env(num_robots=2, world="empty", k_obstacles=2, k_robots=1)
    qa, qb = (1.0, 5.0, 0.0), (2.2, 5.1, 0.3)
    obs, _ = env.reset(seed=0, options={"starts": [qa, qb], "goals": [(8, 8), (8, 2)]})
    sr, R = env.sensor_range, env.world.robot
    o = obs["robot_0"]
    # the left wall, 0.75 away, straight behind-left: direction (-1, 0) in robot 0's frame (heading 0)
    assert o[8] * sr == pytest.approx(0.75, abs=1e-9)
    np.testing.assert_allclose(o[9:11], [-1.0, 0.0], atol=1e-6)
    np.testing.assert_array_equal(o[13:18], [1, 0, 0, 0, 0])  # no second obstacle within the sensor range
    r = pw.closest_points(Polygon(naive.transform(R.vertices, qa)), Polygon(naive.transform(R.vertices, qb)))
    d = r.distance
    assert o[18] * sr == pytest.approx(d, rel=1e-6)
    np.testing.assert_allclose(o[19:21], (np.asarray(r.point_b) - r.point_a) / d, atol=1e-6)
    # seen from robot 1: the same distance, the reversed direction, in its own frame
    o1 = obs["robot_1"]
    n = -(np.asarray(r.point_b) - r.point_a) / d
    c, s = math.cos(0.3), math.sin(0.3)
    np.testing.assert_allclose(o1[19:21], [c * n[0] + s * n[1], -s * n[0] + c * n[1]], atol=1e-6)
    # robot 1 slides sideways (body v_y = max_speed, no turn): robot 0 sees it move at its world velocity
    obs, *_ = env.step({"robot_0": np.zeros(3), "robot_1": np.array([0.0, 1.0, 0.0])})
    vs = 2.0 * (math.sqrt(2.0) * env.max_speed + R.radius * env.max_turn_rate)
    np.testing.assert_allclose(obs["robot_0"][21:23], np.array([-s, c]) * env.max_speed / vs, atol=1e-6)


def test_pickle_round_trip():
    import pickle

    env = polyworld.multi.parallel_env(num_robots=3, max_steps=20)
    env.reset(seed=4)
    env.step({a: np.full(3, 0.5) for a in env.agents})
    twin = pickle.loads(pickle.dumps(env))
    acts = {a: np.array([0.3, -0.2, 0.1]) for a in env.agents}
    o1, r1, *_ = env.step(acts)
    o2, r2, *_ = twin.step(acts)
    assert r1 == r2 and all(np.array_equal(o1[a], o2[a]) for a in o1)


def test_terminate_on_collision_ends_both_robots_of_the_pair():
    env = polyworld.multi.parallel_env(num_robots=3, world="empty", terminate_on_collision=True)
    starts = [(3.0, 5.0, 0.0), (4.0, 5.0, 0.0), (8.0, 8.0, 0.0)]
    env.reset(seed=0, options={"starts": starts, "goals": [(9.0, 5.0), (1.0, 5.0), (8.0, 2.0)]})
    for _ in range(10):
        _, rew, term, trunc, infos = env.step({a: np.array([1.0, 0.0, 0.0]) if a == "robot_0" else np.array([-1.0, 0.0, 0.0])
                                                if a == "robot_1" else np.zeros(3) for a in env.agents})
        if term.get("robot_0"):
            break
    assert term["robot_0"] and term["robot_1"] and not term["robot_2"]
    assert infos["robot_0"]["collided"] and infos["robot_1"]["collided"] and not infos["robot_0"]["is_success"]
    assert rew["robot_0"] < 0.0 and env.agents == ["robot_2"]
    assert env.poses[1, 0] - env.poses[0, 0] == pytest.approx(0.5, abs=1e-5)
