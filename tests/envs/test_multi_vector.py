"""polyworld.multi.vector_env: bit-for-bit equal to parallel_env, exact sweeps judged by tests/naive.py, autoreset
and masking, input errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

pytest.importorskip("pettingzoo")

import polyworld.multi  # noqa: E402
from tests.envs.test_multi import _densely, _gap_world, _overlaps  # noqa: E402

MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP]


def _infos_of(infos, i, k):
    return {key: infos[key][i, k].item() for key in ("is_success", "collided", "goal_distance", "clearance", "t")}


@pytest.mark.parametrize(
    "kwargs, parallel",
    [
        (dict(num_robots=4, world="cluttered", max_speed=2.0, max_steps=60), False),
        (dict(num_robots=3, world="cluttered", robot="lshape", dynamics="unicycle", max_steps=60), True),
        (dict(num_robots=4, task="swap", max_steps=60), True),
    ],
)
def test_each_env_equals_parallel_env_bit_for_bit_until_its_first_robot_ends(kwargs, parallel):
    N, seed = 5, 11
    venv = polyworld.multi.vector_env(num_envs=N, parallel=parallel, num_threads=2, **kwargs)
    obs, infos = venv.reset(seed=seed)
    penvs = [polyworld.multi.parallel_env(**kwargs) for _ in range(N)]
    live = list(range(N))
    for i, pe in enumerate(penvs):
        po, pinf = pe.reset(seed=seed + i)
        names = pe.possible_agents
        assert np.array_equal(np.stack([po[a] for a in names]), obs[i]), f"env {i}: reset observations differ"
        assert np.array_equal(pe.poses, venv.poses[i]) and np.array_equal(pe.goals, venv.goals[i])
        for k, a in enumerate(names):
            assert pinf[a]["goal_distance"] == infos["goal_distance"][i, k] and pinf[a]["clearance"] == infos["clearance"][i, k]
    if "task" not in kwargs:  # drawn tasks: every environment has its own
        assert len({venv.poses[i].tobytes() for i in range(N)}) == N
    rng = np.random.default_rng(0)
    steps = 0
    while live:
        A = rng.uniform(-1.2, 1.2, venv.action_space.shape)
        obs, rew, term, trunc, infos = venv.step(A)
        steps += 1
        for i in list(live):
            pe = penvs[i]
            names = pe.possible_agents
            po, pr, pt, pu, pinf = pe.step({a: A[i, k] for k, a in enumerate(names)})
            assert np.array_equal(pe.poses, venv.poses[i]), f"env {i}, step {steps}: poses differ"
            for k, a in enumerate(names):
                assert np.array_equal(po[a], obs[i, k]), f"env {i}, step {steps}, {a}: observations differ"
                assert (pr[a], pt[a], pu[a]) == (rew[i, k], term[i, k], trunc[i, k]), f"env {i}, step {steps}, {a}"
                assert pinf[a] == _infos_of(infos, i, k), f"env {i}, step {steps}, {a}: infos differ"
                assert infos["stepped"][i, k]
            if len(pe.agents) < pe.num_robots:
                live.remove(i)  # its first robot ended: from here on the two report differently (masked rows)
        assert steps <= 61
    assert steps > 1


def test_2000_random_steps_no_overlap_judged_by_naive():
    venv = polyworld.multi.vector_env(num_envs=2, num_robots=6, world="cluttered", max_speed=3.0, max_turn_rate=4.0,
                                      max_steps=100, parallel=True, num_threads=2)  # fmt: skip
    rng = np.random.default_rng(0)
    venv.reset(seed=3)
    world = venv.world
    collisions = close_calls = resets = 0
    for step in range(2000):
        A = np.sign(rng.uniform(-1, 1, venv.action_space.shape)) * rng.uniform(0.5, 1.0, venv.action_space.shape)
        _, _, _, _, infos = venv.step(A)
        collisions += int(infos["collided"].sum())
        resets += int((~infos["stepped"]).all(axis=1).sum())
        P = venv.poses
        for i in range(venv.num_envs):
            bad = _overlaps(world, None, list(P[i]))
            assert bad is None, f"step {step}, env {i}: {bad}"
            for a in range(6):
                for b in range(a + 1, 6):
                    if math.hypot(*(P[i, a, :2] - P[i, b, :2])) < 2 * world.robot.radius + 0.01:
                        close_calls += 1
    assert collisions > 50 and close_calls > 0
    assert resets >= 2 * 19  # every 100 steps each environment starts again (NEXT_STEP: a step of its own)


@pytest.mark.parametrize("spin, wobble", [(0.0, 0.0), (1.0, 0.05)])
def test_head_on_at_full_speed_through_a_gap_never_overlaps(spin, wobble):
    # 2 units per step (4 robot lengths): without the joint sweep they pass through each other or the wall
    world = _gap_world(0.5)
    N = 3
    venv = polyworld.multi.vector_env(num_envs=N, num_robots=2, world=world, max_speed=20.0, max_turn_rate=10.0,
                                      k_obstacles=2, k_robots=1, max_steps=40)  # fmt: skip
    starts = np.array([[(2.0, 2.0, 0.0), (8.0, 2.0, 0.0)], [(2.0, 2.1, 0.0), (8.0, 1.9, math.pi)], [(3.0, 2.0, 0.0), (7.0, 2.0, 0.0)]])
    goals = np.array([[(8.0, 2.0), (2.0, 2.0)]] * N)
    venv.reset(seed=0, options={"starts": starts, "goals": goals})
    rng = np.random.default_rng(1)
    hits = 0
    for step in range(30):
        X0 = venv.poses
        G = venv.goals
        d = G - X0[:, :, :2]
        c, s = np.cos(X0[:, :, 2]), np.sin(X0[:, :, 2])
        v = np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)
        v = v / np.maximum(1e-9, np.abs(v).max(axis=-1, keepdims=True))  # full speed towards the goal
        A = np.concatenate([v, spin * rng.choice([-1.0, 1.0], (N, 2, 1))], axis=-1)
        A[..., 1] += rng.uniform(-wobble, wobble, (N, 2))
        _, _, _, _, infos = venv.step(A)
        hits += int(infos["collided"].sum())
        if not infos["stepped"].any():
            break
        for i in range(N):
            bad = _densely(world, X0[i], venv.poses[i], infos["t"][i].copy(), 60)
            assert bad is None, f"step {step}, env {i}: {bad}"
    assert hits >= N  # contacts did stop them: the test exercised the sweep


def _parked_setup(mode):
    """Env 0: robot 0 succeeds at once (its goal at its start), robot 1 drives on; env 1: both drive on."""
    venv = polyworld.multi.vector_env(num_envs=2, num_robots=2, world="empty", max_steps=6, autoreset_mode=mode)
    starts = np.array([[(2.0, 2.0, 0.0), (6.0, 6.0, 0.0)], [(2.0, 8.0, 0.0), (8.0, 2.0, 0.0)]])
    goals = np.array([[(2.1, 2.0), (8.0, 8.0)], [(8.0, 8.0), (2.0, 2.0)]])
    obs0, _ = venv.reset(seed=0, options={"starts": starts, "goals": goals})
    return venv, obs0.copy()


@pytest.mark.parametrize("mode", MODES)
def test_parked_robot_is_masked_and_env_autoresets_when_all_ended(mode):
    venv, obs0 = _parked_setup(mode)
    A = np.full(venv.action_space.shape, 0.5)
    obs, rew, term, trunc, infos = venv.step(A)
    assert term[0, 0] and infos["is_success"][0, 0] and infos["stepped"].all() and rew[0, 0] > 9.0
    assert not term[0, 1] and not term[1].any()
    assert venv.running.tolist() == [[False, True], [True, True]]
    parked = venv.poses[0, 0].copy()
    for step in range(2, 7):  # robot 0 of env 0 is parked: masked, at rest, reward 0, no flags, its action ignored
        obs, rew, term, trunc, infos = venv.step(A)
        assert not infos["stepped"][0, 0] and rew[0, 0] == 0.0 and not term[0, 0] and not trunc[0, 0]
        assert not infos["is_success"][0, 0] and not infos["collided"][0, 0]
        assert infos["stepped"][0, 1] and infos["stepped"][1].all()
        if step < 6 or mode is AutoresetMode.NEXT_STEP:  # SAME_STEP resets at step 6
            assert np.array_equal(venv.poses[0, 0], parked)
    # step 6 = max_steps: every running robot is truncated, both environments are over
    assert trunc.tolist() == [[False, True], [True, True]] and not term.any()
    if mode is AutoresetMode.NEXT_STEP:
        assert not np.array_equal(obs, obs0) and venv.episode_steps.tolist() == [6, 6]
        assert not venv.running.any()  # both reset in the next step
        obs, rew, term, trunc, infos = venv.step(A)
        assert not infos["stepped"].any() and not rew.any() and not term.any() and not trunc.any()
        assert venv.running.all() and venv.episode_steps.tolist() == [0, 0]
        _, _, _, _, infos = venv.step(A)
        assert infos["stepped"].all() and venv.episode_steps.tolist() == [1, 1]
    else:
        assert infos["_final_obs"].tolist() == [True, True]
        assert venv.running.all() and venv.episode_steps.tolist() == [0, 0]
        # final_obs is what NEXT_STEP returns in the final step; obs is the new episode's
        twin, _ = _parked_setup(AutoresetMode.NEXT_STEP)
        for _ in range(6):
            last, *_ = twin.step(A)
        assert np.array_equal(infos["final_obs"], last) and not np.array_equal(obs, last)
        obs, rew, term, trunc, infos = venv.step(A)
        assert infos["stepped"].all() and not infos["_final_obs"].any()


@pytest.mark.parametrize("mode", MODES)
def test_autoreset_draws_from_each_envs_stream_like_parallel_env_reset(mode):
    # env i after its autoreset starts the episode that parallel_env (seed + i) starts on reset() without a seed
    kw = dict(num_robots=3, world="cluttered", max_steps=4)
    venv = polyworld.multi.vector_env(num_envs=3, autoreset_mode=mode, **kw)
    venv.reset(seed=20)
    A = np.zeros(venv.action_space.shape)
    for _ in range(4):
        obs, *_, infos = venv.step(A)
    if mode is AutoresetMode.NEXT_STEP:
        obs, *_, infos = venv.step(A)
    for i in range(3):
        pe = polyworld.multi.parallel_env(**kw)
        pe.reset(seed=20 + i)
        po, _ = pe.reset()
        assert np.array_equal(np.stack([po[a] for a in pe.possible_agents]), obs[i])
        assert np.array_equal(pe.poses, venv.poses[i])


def test_partial_reset_mask_and_returned_arrays_not_rewritten():
    venv = polyworld.multi.vector_env(num_envs=3, num_robots=2, world="cluttered")
    obs, _ = venv.reset(seed=1)
    first = obs.copy()
    o1, r1, *_ = venv.step(np.full(venv.action_space.shape, 0.5))
    keep = (o1.copy(), r1.copy())
    P = venv.poses
    obs, infos = venv.reset(options={"reset_mask": np.array([False, True, False])})
    assert np.array_equal(venv.poses[0], P[0]) and np.array_equal(venv.poses[2], P[2]) and not np.array_equal(venv.poses[1], P[1])
    assert np.array_equal(obs[0], o1[0]) and not infos["stepped"].any()
    venv.step(np.zeros(venv.action_space.shape))
    assert np.array_equal(o1, keep[0]) and np.array_equal(r1, keep[1]) and not np.array_equal(first, o1)


def test_spaces_accessors_and_robot_polygons():
    venv = polyworld.multi.vector_env(num_envs=4, num_robots=3, world="cluttered", robot="lshape")
    pe = polyworld.multi.parallel_env(num_robots=3, world="cluttered", robot="lshape")
    assert venv.single_observation_space == pe.observation_space("robot_0")
    assert venv.single_action_space == pe.action_space("robot_0")
    assert venv.observation_space.shape == (4, 3, pe.observation_space("robot_0").shape[0])
    assert venv.action_space.shape == (4, 3, 3)
    assert venv.world is venv.worlds[2] and venv.world.name == pe.world.name
    obs, _ = venv.reset(seed=0)
    assert venv.observation_space.contains(obs)
    pe.reset(seed=2)
    P = venv.robot_polygons(2)
    assert len(P) == 3 and all(np.array_equal(a, b) for a, b in zip(P, pe.robot_polygons()))
    with pytest.raises(ValueError, match=r"i \(current value: 4\)"):
        venv.robot_polygons(4)


def test_bad_actions_raise_and_step_nothing():
    venv = polyworld.multi.vector_env(num_envs=2, num_robots=3, world="cluttered")
    venv.reset(seed=0)
    P, steps = venv.poses, venv.episode_steps
    good = np.zeros(venv.action_space.shape, dtype=np.float32)
    for bad, match in [
        (np.zeros((2, 3, 2)), r"must have shape \(2, 3, 3\), got \(2, 3, 2\)"),
        (np.zeros((6, 3)), r"must have shape \(2, 3, 3\), got \(6, 3\)"),
        ("left", r"actions \(current value: 'left'\) must be an array of shape \(2, 3, 3\)"),
    ]:
        with pytest.raises(ValueError, match=match):
            venv.step(bad)
    for v, shown in [(np.nan, "nan"), (np.inf, "inf"), (-np.inf, "-inf")]:
        for dtype in (np.float32, np.float64):
            a = good.astype(dtype)
            a[1, 2, 0] = v
            with pytest.raises(ValueError, match=rf"must be finite .*environment 1, robot 2 has array\(\[ *{shown}"):
                venv.step(a)
        with pytest.raises(ValueError, match=r"current value: \[\[\["):
            venv.step(np.where(np.arange(18).reshape(2, 3, 3) == 4, v, 0.0).tolist())
    assert np.array_equal(venv.poses, P) and np.array_equal(venv.episode_steps, steps)
    venv.step(good)
    assert venv.episode_steps.tolist() == [1, 1]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(num_envs=0), r"num_envs \(current value: 0\)"),
        (dict(num_envs=2.0), r"num_envs \(current value: 2.0\)"),
        (dict(autoreset_mode="later"), r"autoreset_mode \(current value: 'later'\)"),
        (dict(num_threads=0), r"num_threads \(current value: 0\)"),
        (dict(num_robots=0), r"num_robots \(current value: 0\)"),
        (dict(max_speed=-1.0), r"max_speed \(current value: -1.0\)"),
    ],
)
def test_bad_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        polyworld.multi.vector_env(**kwargs)


def test_bad_reset_options_raise():
    venv = polyworld.multi.vector_env(num_envs=2, num_robots=2, world="empty")
    with pytest.raises(ValueError, match=r"starts \(current value: .*\) must be an array of shape \(2, 2, 3\)"):
        venv.reset(options={"starts": np.zeros((2, 3))})
    with pytest.raises(ValueError, match=r"reset options \['start'\] are unknown"):
        venv.reset(options={"start": (1.0, 1.0, 0.0)})
    with pytest.raises(ValueError, match=r"starts\[1\] .* in contact with robot 0"):
        venv.reset(options={"starts": np.array([[(2.0, 2.0, 0.0), (8.0, 8.0, 0.0)], [(2.0, 2.0, 0.0), (2.1, 2.0, 0.0)]]),
                            "goals": np.full((2, 2, 2), 5.0)})  # fmt: skip
    with pytest.raises(ValueError, match=r"seed \(current value: -1\)"):
        venv.reset(seed=-1)
    import gymnasium as gym

    with pytest.raises(gym.error.ResetNeeded):
        polyworld.multi.vector_env(num_envs=1, num_robots=2).step(np.zeros((1, 2, 3)))
