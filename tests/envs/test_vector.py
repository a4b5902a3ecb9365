"""Tests of the native vector environment (envs/vector.py) and the task pools (polyworld/sim/tasks.py).

The main check is equivalence: environment ``i`` of ``gym.make_vec(id, num_envs=N)``
reset with ``seed=s`` and N single environments reset with ``seed=s + i``, given the
same random actions, agree bit for bit over 1,000 steps, autoresets included.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numba
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from rollouts import make_vec, obs_row, run_equivalence, same_infos, same_obs  # tests/ is on sys.path (tests/conftest.py)

import polyworld  # noqa: F401  (registers the IDs)
from polyworld._registration import ENV_IDS
from polyworld.envs.vector import CLAIM_CHUNK, INFO_KEYS, PARALLEL_MIN_ENVS, NavigateVectorEnv
from polyworld.sim.tasks import _M1, _draw_index, _mrg_next, get_task_pool, stream_state

FAST_IDS = [
    "polyworld/Navigate-v0",
    "polyworld/NavigateDiscrete-v0",
    "polyworld/NavigateGoal-v0",
    "polyworld/NavigateUnicycle-v0",
    "polyworld/NavigateLidar-v0",
]  # all on the cluttered world: one planner and one task pool
GEODESIC_IDS = ["polyworld/NavigateCorridor-v0", "polyworld/NavigateMaze-v0", "polyworld/NavigatePiano-v0"]


@pytest.mark.parametrize("env_id", FAST_IDS)
def test_equivalence_with_single_envs_1000_steps(env_id):
    """Truncations at 250 (300) steps: at least 3 autoresets per environment."""
    term, trunc = run_equivalence(env_id)
    assert trunc >= 4 * 3


@pytest.mark.parametrize("env_id", ["polyworld/Navigate-v0", "polyworld/NavigateDiscrete-v0", "polyworld/NavigateGoal-v0"])
def test_equivalence_with_terminations(env_id):
    """A wide success radius and collisions that end episodes: many terminations, autoreset after each."""
    term, trunc = run_equivalence(env_id, steps=1000, success_radius=2.2, terminate_on_collision=True)
    assert term >= 20


@pytest.mark.parametrize("env_id", ["polyworld/Navigate-v0", "polyworld/NavigateGoal-v0"])
def test_equivalence_same_step_mode(env_id):
    term, trunc = run_equivalence(
        env_id, steps=1000, mode=AutoresetMode.SAME_STEP, success_radius=2.2, terminate_on_collision=True
    )
    assert term >= 20 and trunc >= 4


@pytest.mark.slow
@pytest.mark.parametrize("env_id", GEODESIC_IDS)
def test_equivalence_geodesic_ids(env_id):
    """Geodesic shaping reads each task's float32 distance field from the pool, in both."""
    term, trunc = run_equivalence(env_id, n=3, steps=1000, success_radius=1.5)
    assert term + trunc >= 3


def test_seed_list_and_reset_mask():
    venv = make_vec("polyworld/Navigate-v0", 3)
    single = gym.make("polyworld/Navigate-v0")
    obs, _ = venv.reset(seed=[11, 5, 7])
    o, _ = single.reset(seed=5)
    assert np.array_equal(obs[1], o)
    # reset env 2 only: envs 0 and 1 keep their state, env 2 starts its next episode
    before = venv.unwrapped.poses
    obs1 = venv.step(venv.action_space.sample())[0]
    kept = obs1.copy()
    mid = venv.unwrapped.poses
    obs2, _ = venv.reset(options={"reset_mask": np.array([False, False, True])})
    after = venv.unwrapped.poses
    assert np.array_equal(after[:2], mid[:2])
    # the environments not reset keep their observations; the step's array is not written again
    assert np.array_equal(obs2[:2], kept[:2]) and np.array_equal(obs1, kept) and obs2 is not obs1
    single7 = gym.make("polyworld/Navigate-v0")
    single7.reset(seed=7)
    o7, _ = single7.reset()  # its second episode
    assert np.array_equal(obs2[2], o7)
    assert not np.array_equal(before[:2], mid[:2])  # the step moved them (the test is not vacuous)
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": [True]})
    with pytest.raises(ValueError, match=r"\['reset_mask'\]"):
        venv.reset(options={"start": (1, 1, 0)})


# ----------------------------------------------------------------------------- API and shapes
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_id_has_the_vector_entry_point(env_id):
    spec = gym.spec(env_id)
    assert spec.vector_entry_point == "polyworld.envs.vector:NavigateVectorEnv"


@pytest.mark.parametrize("env_id", FAST_IDS)
def test_shapes_spaces_and_infos(env_id):
    n = 5
    venv = make_vec(env_id, n)
    assert isinstance(venv.unwrapped, NavigateVectorEnv)
    assert venv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert venv.unwrapped.max_episode_steps == gym.spec(env_id).max_episode_steps
    single = gym.make(env_id)
    assert venv.single_observation_space == single.observation_space
    assert venv.single_action_space == single.action_space
    obs, infos = venv.reset(seed=0)
    assert venv.observation_space.contains(obs)
    for _ in range(30):
        obs, rew, term, trunc, infos = venv.step(venv.action_space.sample())
        assert venv.observation_space.contains(obs)
    assert rew.shape == (n,) and rew.dtype == np.float64
    assert term.shape == trunc.shape == (n,) and term.dtype == trunc.dtype == np.bool_
    assert sorted(k for k in infos if not k.startswith("_")) == sorted(INFO_KEYS)
    for k in INFO_KEYS:  # drawn tasks carry no shortest path length (masked out)
        assert infos[k].shape == (n,) and (infos["_" + k].all() if k != "shortest_path_length" else not infos["_" + k].any())
    assert infos["is_success"].dtype == np.bool_ and infos["min_clearance"].dtype == np.float64
    assert (infos["min_clearance"] > 0).all()
    # returned arrays are the caller's: stepping (and resetting) again does not change them
    keep = (obs.copy() if not isinstance(obs, dict) else {k: v.copy() for k, v in obs.items()}), rew.copy()
    flags = term.copy(), trunc.copy()
    venv.step(venv.action_space.sample())
    venv.reset()
    assert same_obs(obs, keep[0]) and np.array_equal(rew, keep[1])
    assert np.array_equal(term, flags[0]) and np.array_equal(trunc, flags[1])


def test_minimal_infos_and_same_step_infos():
    venv = make_vec("polyworld/Navigate-v0", 2, full_info=False)
    _, infos = venv.reset(seed=0)
    assert infos == {}
    _, _, _, _, infos = venv.step(venv.action_space.sample())
    assert infos == {}
    venv = make_vec("polyworld/Navigate-v0", 2, autoreset_mode="SAME_STEP", full_info=False)
    venv.reset(seed=0)
    _, _, _, _, infos = venv.step(venv.action_space.sample())
    assert set(infos) == {"final_obs", "_final_obs", "final_info", "_final_info"}
    assert infos["final_obs"].shape == venv.observation_space.shape and not infos["_final_obs"].any()


def test_truncation_inside_the_vector_env():
    venv = make_vec("polyworld/Navigate-v0", 3, max_episode_steps=7)
    venv.reset(seed=0)
    zero = np.zeros((3, 3), dtype=np.float32)
    for _ in range(7):
        _, r, te, tr, _ = venv.step(zero)
    assert tr.all() and not te.any()
    obs, r, te, tr, info = venv.step(zero)  # NEXT_STEP: the autoreset step
    assert not tr.any() and not te.any() and (r == 0).all() and (info["path_length"] == 0).all()


def test_render_tiles_the_first_envs():
    venv = make_vec("polyworld/Navigate-v0", 6, render_mode="rgb_array")
    venv.reset(seed=0)
    frame = venv.render()
    assert frame.dtype == np.uint8 and frame.shape == (600, 600, 3)
    assert frame.reshape(-1, 3).std(axis=0).max() > 0  # not blank
    two = make_vec("polyworld/Navigate-v0", 2, render_mode="rgb_array", render_envs=2)
    two.reset(seed=0)
    assert two.render().shape == (300, 600, 3)
    quiet = make_vec("polyworld/Navigate-v0", 2)
    quiet.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert quiet.render() is None


def test_goal_conditioned_compute_reward():
    venv = make_vec("polyworld/NavigateGoal-v0", 3)
    obs, _ = venv.reset(seed=0)
    r = venv.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], None)
    assert r.shape == (3,) and set(r.tolist()) <= {0.0, -1.0}
    with pytest.raises(AttributeError, match="goal-conditioned"):
        make_vec("polyworld/Navigate-v0", 1).unwrapped.compute_reward(0, 0, None)


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("bad", [0, -2, 1.5, True, "4", None])
def test_bad_num_envs_names_the_value(bad):
    with pytest.raises(ValueError, match=rf"num_envs \(current value: {bad!r}\)".replace("'", ".")):
        NavigateVectorEnv(num_envs=bad)


def test_bad_arguments():
    with pytest.raises(ValueError, match="autoreset_mode"):
        NavigateVectorEnv(num_envs=2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="max_episode_steps"):
        NavigateVectorEnv(num_envs=2, max_episode_steps=0)
    with pytest.raises(ValueError, match="render_mode"):
        NavigateVectorEnv(num_envs=2, render_mode="human")
    with pytest.raises(ValueError, match="check_pymunk"):
        NavigateVectorEnv(num_envs=2, check_pymunk=True)
    with pytest.raises(ValueError, match="'wobble'"):
        NavigateVectorEnv(num_envs=2, wobble=3)
    with pytest.raises(ValueError, match="dynamics"):
        NavigateVectorEnv(num_envs=2, dynamics="hover")
    with pytest.raises(ValueError, match=r"parallel \(current value: 'yes'\)"):
        NavigateVectorEnv(num_envs=2, parallel="yes")
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError, match=rf"num_threads \(current value: {bad!r}\) must be an integer >= 1 or None"):
            NavigateVectorEnv(num_envs=2, parallel=True, num_threads=bad)


def test_default_parallel_from_parallel_min_envs():
    """Without ``parallel``, batches of PARALLEL_MIN_ENVS environments and more run on the team's threads, smaller ones
    on the calling thread alone; ``num_threads`` defaults to numba's NUMBA_NUM_THREADS."""
    assert NavigateVectorEnv(num_envs=PARALLEL_MIN_ENVS - 1).num_threads == 1
    assert NavigateVectorEnv(num_envs=PARALLEL_MIN_ENVS).num_threads == numba.config.NUMBA_NUM_THREADS
    assert NavigateVectorEnv(num_envs=2, parallel=True, num_threads=3).num_threads == 3
    assert NavigateVectorEnv(num_envs=PARALLEL_MIN_ENVS, parallel=False, num_threads=3).num_threads == 1


@pytest.mark.parametrize("mode", ["NEXT_STEP", "SAME_STEP"])
def test_threaded_and_serial_steps_agree_bit_for_bit(mode):
    """Three threads sharing out runs of CLAIM_CHUNK environments (N not a multiple of it) step them to the serial
    results, autoresets included; so do two threads on two vector environments stepped from two Python threads at
    once (one of them finds the team busy and steps alone)."""
    import threading

    n = 2 * CLAIM_CHUNK + 11
    kw = dict(max_episode_steps=30, autoreset_mode=mode)
    a = make_vec("polyworld/Navigate-v0", n, parallel=True, num_threads=3, **kw)
    b = make_vec("polyworld/Navigate-v0", n, parallel=False, **kw)
    c = make_vec("polyworld/Navigate-v0", n, parallel=True, num_threads=2, **kw)
    assert (a.unwrapped.num_threads, b.unwrapped.num_threads) == (3, 1)
    outs = [e.reset(seed=9)[0] for e in (a, b, c)]
    assert np.array_equal(outs[0], outs[1]) and np.array_equal(outs[2], outs[1])
    a.action_space.seed(0)
    for _ in range(70):  # two autoresets each
        act = a.action_space.sample()
        res = {}
        t = threading.Thread(target=lambda res=res, act=act: res.setdefault("c", c.step(act)))
        t.start()
        ra, rb = a.step(act), b.step(act)
        t.join()
        for r in (ra, res["c"]):
            assert all(np.array_equal(x, y) for x, y in zip(r[:4], rb[:4]))
            assert same_infos(r[4], rb[4])


def test_bad_actions_name_the_value_and_change_nothing():
    venv = make_vec("polyworld/Navigate-v0", 3)
    with pytest.raises(gym.error.ResetNeeded):
        venv.step(np.zeros((3, 3)))
    venv.reset(seed=0)
    before = venv.unwrapped.poses
    a = np.zeros((3, 3))
    a[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"actions \(current value: .*must be finite.*environment 1"):
        venv.step(a)
    a[1, 2] = np.inf
    with pytest.raises(ValueError, match="finite"):
        venv.step(a)
    with pytest.raises(ValueError, match=r"finite.*environment 2"):
        venv.step(np.array([[0, 0, 0], [0, 0, 0], [0, np.nan, 0]], dtype=np.float32))
    with pytest.raises(ValueError, match=r"shape \(3, 3\)"):
        venv.step(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="shape"):
        venv.step("fast")
    assert np.array_equal(venv.unwrapped.poses, before)
    # values outside [-1, 1] are clipped, as in the single environment
    big = np.full((3, 3), 5.0)
    one = np.ones((3, 3))
    v2 = make_vec("polyworld/Navigate-v0", 3)
    v2.reset(seed=0)
    o1 = venv.step(big)[0]
    o2 = v2.step(one)[0]
    assert np.array_equal(o1, o2)


def test_bad_discrete_actions():
    venv = make_vec("polyworld/NavigateDiscrete-v0", 2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"environment 1 has 9"):
        venv.step(np.array([0, 9]))
    with pytest.raises(ValueError, match=r"integers in \[0, 8\]"):
        venv.step(np.array([0.5, 1.0]))
    venv.step(np.array([[1], [2]]))  # (N, 1) is accepted


def test_bad_seed():
    venv = make_vec("polyworld/Navigate-v0", 2)
    with pytest.raises(ValueError, match="seed"):
        venv.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="seed"):
        venv.reset(seed=-1)


# ----------------------------------------------------------------------------- stable-baselines3
def test_sb3_adapter_infos():
    from polyworld.envs.vector import SB3VecEnv

    venv = SB3VecEnv(make_vec("polyworld/Navigate-v0", 4, max_episode_steps=5))
    obs = venv.reset()
    n_obs = venv.observation_space.shape[0]
    assert obs.shape == (4, n_obs)
    zero = np.zeros((4, 3), dtype=np.float32)
    for _ in range(5):
        obs, rew, dones, infos = venv.step(zero)
        assert rew.dtype == np.float32 and len(infos) == 4
    assert dones.all()
    for info in infos:
        assert info["TimeLimit.truncated"] is True
        assert info["terminal_observation"].shape == (n_obs,)
        assert info["is_success"] is False
    # the returned obs are the next episodes' first observations, not the terminal ones
    assert not np.array_equal(obs[0], infos[0]["terminal_observation"])
    obs, rew, dones, infos = venv.step(zero)
    assert not dones.any() and all(i == {} for i in infos)
    with pytest.raises(ValueError, match="NavigateVectorEnv"):
        SB3VecEnv(gym.vector.SyncVectorEnv([lambda: gym.make("CartPole-v1")]))


@pytest.mark.parametrize("env_id,kw", [
    ("polyworld/Navigate-v0", {}),
    ("polyworld/Navigate-v0", {"task_set": "benchmark", "success_radius": 2.2, "terminate_on_collision": True}),
    ("polyworld/NavigateGoal-v0", {}),
])
def test_sb3_adapter_equals_the_vector_env_in_same_step_mode(env_id, kw):
    """SB3VecEnv's outputs, infos of the environments that ended included, are the SAME_STEP vector
    env's: observations, float32 rewards, dones, and per ended environment its final observation,
    TimeLimit.truncated and the final_info row (a key left out where its mask is False)."""
    from polyworld.envs.vector import SB3VecEnv

    n = 6
    venv = SB3VecEnv(make_vec(env_id, n, max_episode_steps=7, **kw))
    ref = make_vec(env_id, n, max_episode_steps=7, autoreset_mode=AutoresetMode.SAME_STEP, **kw)
    venv.seed(3)
    assert same_obs(venv.reset(), ref.reset(seed=3)[0])
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(30):
        a = rng.uniform(-1.5, 1.5, size=(n, 3)).astype(np.float32)
        obs, rew, dones, infos = venv.step(a)
        robs, rrew, rterm, rtrunc, rinfos = ref.step(a)
        assert same_obs(obs, robs) and rew.dtype == np.float32 and np.array_equal(rew, rrew.astype(np.float32))
        assert np.array_equal(dones, rterm | rtrunc) and len(infos) == n
        fi = rinfos["final_info"]
        for i in range(n):
            if not dones[i]:
                assert infos[i] == {}
                continue
            ended += 1
            want = {k: fi[k][i].item() for k in INFO_KEYS if fi["_" + k][i]}
            got = {k: v for k, v in infos[i].items() if k not in ("terminal_observation", "TimeLimit.truncated")}
            assert got == want and all(type(got[k]) is type(want[k]) for k in want)
            assert infos[i]["TimeLimit.truncated"] is bool(rtrunc[i] and not rterm[i])
            assert same_obs(infos[i]["terminal_observation"], obs_row(rinfos["final_obs"], i))
    assert ended >= n


def test_sb3_adapter_dict_observations_and_her_methods():
    from polyworld.envs.vector import SB3VecEnv

    venv = SB3VecEnv(make_vec("polyworld/NavigateGoal-v0", 2, max_episode_steps=3))
    obs = venv.reset()
    assert set(obs) == {"observation", "achieved_goal", "desired_goal"}
    for _ in range(3):
        obs, rew, dones, infos = venv.step(np.zeros((2, 3), dtype=np.float32))
    assert set(infos[0]["terminal_observation"]) == set(obs)
    r = venv.env_method("compute_reward", obs["achieved_goal"], obs["desired_goal"], None, indices=[0])
    assert len(r) == 1 and r[0].shape == (2,)
    assert venv.get_attr("render_mode") == [None, None] and venv.env_is_wrapped(gym.Wrapper) == [False, False]


def test_sb3_adapter_attributes_and_methods_are_shared_by_all_environments():
    from polyworld.envs.vector import SB3VecEnv

    venv = SB3VecEnv(make_vec("polyworld/Navigate-v0", 3))
    calls = []
    venv.venv.probe = lambda x: calls.append(x) or 2 * x
    assert venv.env_method("probe", 5) == [10, 10, 10] and calls == [5]  # once, not once per environment
    assert venv.env_method("probe", 1, indices=[2]) == [2] and calls == [5, 1]
    venv.set_attr("marker", 7)
    venv.set_attr("marker", 8, indices=[2, 0, 1])
    assert venv.get_attr("marker", indices=[1]) == [8]
    with pytest.raises(ValueError, match=r"indices \(current value: \[0, 2\]\) must be None or cover all 3 environments"):
        venv.set_attr("marker", 9, indices=[0, 2])
    assert venv.venv.marker == 8  # nothing changed


def test_sb3_ppo_trains_2048_steps_on_the_adapter():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from polyworld.envs.vector import SB3VecEnv

    venv = VecMonitor(SB3VecEnv(make_vec("polyworld/Navigate-v0", 8, max_episode_steps=64)))
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=256, n_epochs=2, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=2048)
    assert model.num_timesteps >= 2048
    assert len(model.ep_info_buffer) >= 8  # episodes of 64 steps ended and were logged
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (8, 3)


# ----------------------------------------------------------------------------- task pools and streams
def test_mrg32k3a_known_outputs():
    """The recurrence of L'Ecuyer (1999) against published values.

    Rosetta Code's task "Pseudo-random numbers/Combined recursive generator MRG32k3a"
    (after NAG's g05 chapter) seeds ``x_{n-1} = y_{n-1} = 1234567``, the older words 0,
    and returns ``((x_n - y_n) mod m1) + 1``: 1459213977, 2827710106, 4245671317,
    3877608661, 2595287583.  ``_mrg_next`` returns ``z`` in ``[1, m1]``, equal to
    ``(x_n - y_n) mod m1`` except ``m1`` for 0, so ``z mod m1 + 1`` must match.
    """
    S = np.array([0, 0, 1234567, 0, 0, 1234567], dtype=np.int64)
    got = [int(_mrg_next(S)) % _M1 + 1 for _ in range(5)]
    assert got == [1459213977, 2827710106, 4245671317, 3877608661, 2595287583]


def test_streams_are_reproducible_and_distinct():
    a = stream_state(5)
    b = stream_state(5)
    assert np.array_equal(a, b)
    xs = [int(_draw_index(a, 1000)) for _ in range(200)]
    ys = [int(_draw_index(b, 1000)) for _ in range(200)]
    assert xs == ys
    c = stream_state(6)
    zs = [int(_draw_index(c, 1000)) for _ in range(200)]
    assert xs != zs
    assert min(xs) >= 0 and max(xs) < 1000 and len(set(xs)) > 150
    with pytest.raises(ValueError, match=r"seed \(current value: -1\)"):
        stream_state(-1)


def test_task_set_is_certified_and_the_same_in_vector_and_single():
    env = gym.make("polyworld/Navigate-v0", task_set="benchmark").unwrapped
    pool = env.task_pool
    assert pool is not None and pool.size == 1024
    for k in range(16):
        s, g, length = pool.task(k)
        assert env.planner.is_free(s) and env.planner.is_free(g)
        assert math.hypot(*(g[:2] - s[:2])) >= env.min_goal_distance
        assert length >= math.hypot(*(g[:2] - s[:2])) - 1e-9
    _, info = env.reset(seed=4)
    assert info["shortest_path_length"] in {pool.task(k)[2] for k in range(pool.size)}
    with pytest.raises(ValueError, match="size"):
        get_task_pool(env.planner, 2.0, size=0)
    with pytest.raises(ValueError, match=r"task_set \(current value: 'fixed'\)"):
        gym.make("polyworld/Navigate-v0", task_set="fixed")


@pytest.mark.slow
def test_equivalence_with_the_task_set():
    term, trunc = run_equivalence(
        "polyworld/Navigate-v0", n=4, steps=1000, task_set="benchmark", success_radius=2.2, terminate_on_collision=True
    )
    assert term >= 10
