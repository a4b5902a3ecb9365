"""agents/ on polyworld's environments: the planner as scripted expert, SPL, HER, DQN, the demo.

The scripts run with tiny budgets, their ``main(argv)`` in this process (``run_main``, see
``conftest.py``), but for the demo, which runs as ``make demo`` runs it, in a subprocess
(``test_agents.py`` runs train.py, evaluate.py and record.py so); the SPL checks also call
``evaluate.evaluate`` to look at the episode records.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parents[1]
sys.path.insert(0, str(ROOT / "agents"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import evaluate  # noqa: E402
from test_agents import RUN_FILES, run_script  # noqa: E402

import polyworld  # noqa: E402, F401  (registers the IDs)

NAV = "polyworld/Navigate-v0"
if NAV not in gym.registry:
    pytest.skip(f"{NAV} is not registered (yet)", allow_module_level=True)

START, GOAL = (2.0, 5.0, 0.0), (8.0, 5.0)


@pytest.fixture(scope="module")
def empty_world_file(tmp_path_factory):
    """An obstacle-free 10 x 10 world (walls only), saved as JSON for the command line."""
    from polyworld.sim.world import World

    path = tmp_path_factory.mktemp("world") / "empty.json"
    World(obstacles=[], bounds=(0.0, 0.0, 10.0, 10.0)).save(path)
    return path


def test_planner_spl_is_one_on_a_straight_line(empty_world_file):
    """Obstacle-free, start and goal on a lattice line: the expert drives the shortest path, SPL = 1."""
    from polyworld.sim.world import World

    world = World(obstacles=[], bounds=(0.0, 0.0, 10.0, 10.0))
    result = evaluate.evaluate(NAV, ["planner"], n_episodes=3, seed=0, env_kwargs={"world": world},
                               reset_options={"start": START, "goal": GOAL})
    s = result["policies"]["planner"]
    assert s["success_rate"] == 1.0 and s["collision_rate"] == 0.0
    assert s["spl"] == pytest.approx(1.0, abs=1e-9)
    for e in result["episodes"]["planner"]:
        # the straight line is the shortest path: l = 6; the robot stops within the success radius
        assert e["shortest_path_length"] == pytest.approx(6.0, abs=1e-6)
        assert 6.0 - 0.3 - 0.11 <= e["path_length"] <= 6.0


def test_spl_is_below_one_for_a_detour():
    """A policy that wanders (random) scores SPL 0 when it fails; SPL never exceeds success."""
    from polyworld.sim.world import World

    world = World(obstacles=[], bounds=(0.0, 0.0, 10.0, 10.0))
    result = evaluate.evaluate(NAV, ["random"], n_episodes=2, seed=0, env_kwargs={"world": world},
                               reset_options={"start": START, "goal": GOAL})
    s = result["policies"]["random"]
    assert s["spl"] <= s["success_rate"]


def test_evaluate_cli_planner_on_empty_world(tmp_path, run_main, empty_world_file):
    out = tmp_path / "eval.json"
    proc = run_main("evaluate.py", "--env-id", NAV, "--policies", "planner", "random", "--n-episodes", 2,
                      "--env-kwargs", f"world={empty_world_file}", "--reset-options", "start=[2.0, 5.0, 0.0]",
                      "goal=[8.0, 5.0]", "--output", out)
    assert "| planner |" in proc.stdout
    result = json.loads(out.read_text())
    assert result["policies"]["planner"]["spl"] == pytest.approx(1.0, abs=1e-9)
    assert set(result["policies"]) == {"planner", "random"}


def test_traces_follow_the_episode_and_the_plot_puts_failures_first(tmp_path, run_main):
    """evaluate(traces=...) keeps each episode's poses (the reset's, then one per step) and goal;
    plot_paths draws one panel per episode, failed ones first; the CLI's --plot writes the PNG."""
    traces = {}
    result = evaluate.evaluate(NAV, ["planner", "random"], n_episodes=3, seed=5, traces=traces)
    for name in ("planner", "random"):
        for e, t in zip(result["episodes"][name], traces[name]):
            assert t["poses"].shape == (e["length"] + 1, 3)
            assert e["path_length"] == pytest.approx(np.hypot(*np.diff(t["poses"][:, :2], axis=0).T).sum(), rel=1e-9)
            assert t["goal"].shape == (2,)
        for e, e2 in zip(result["episodes"][name], result["episodes"][name][1:]):
            assert e2["seed"] == e["seed"] + 1
    # the planner succeeds and random fails: mixed, the failures come first
    rec = [result["episodes"]["planner"][0], result["episodes"]["random"][0], result["episodes"]["planner"][1]]
    tr = [traces["planner"][0], traces["random"][0], traces["planner"][1]]
    assert [e["success"] for e in rec] == [True, False, True]
    fig = evaluate.plot_paths(NAV, None, rec, tr, tmp_path / "p.png", n_panels=2)
    titles = [ax.get_title() for ax in fig.axes]
    assert len(titles) == 2 and "success" not in titles[0] and "success" in titles[1]
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="n_panels"):
        evaluate.plot_paths(NAV, None, rec, tr, tmp_path / "q.png", n_panels=0)
    with pytest.raises(ValueError, match="same length"):
        evaluate.plot_paths(NAV, None, rec, tr[:2], tmp_path / "q.png")
    assert not (tmp_path / "q.png").exists()

    with pytest.raises(ValueError, match="traces .* 'CartPole-v1' has none"):
        evaluate.evaluate("CartPole-v1", ["random"], n_episodes=1, traces={})
    out = tmp_path / "cli.png"
    run_main("evaluate.py", "--env-id", NAV, "--policies", "random", "--n-episodes", 2, "--output",
               tmp_path / "e.json", "--plot", out, "--plot-episodes", 1)
    assert out.stat().st_size > 0


def test_fresh_tasks_are_distinct_and_seeded():
    """Held-out tasks: one per seed, reproducible, all different."""
    import common

    env = common.make_env(NAV)
    env.reset(seed=0)
    a = [evaluate.fresh_task(env, s) for s in range(5)]
    b = [evaluate.fresh_task(env, s) for s in range(5)]
    for x, y in zip(a, b):
        assert (x["start"] == y["start"]).all() and (x["goal"] == y["goal"]).all()
    assert len({tuple(t["start"].round(9)) for t in a}) == 5
    obs, info = env.reset(seed=0, options=a[0])
    assert env.unwrapped.pose[:2] == pytest.approx(a[0]["start"][:2])
    assert info["shortest_path_length"] >= env.unwrapped.min_goal_distance - 1e-9
    with pytest.raises(ValueError, match="tasks \\(current value: 'pool'\\)"):
        evaluate.evaluate(NAV, ["random"], 1, tasks="pool")


def test_fresh_tasks_of_moving_obstacles_start_clear():
    """NavigateDynamic-v0: the planner sees only the static world, so a held-out task's start
    must also clear the moving obstacles' first steps (reset refuses it otherwise)."""
    import common

    env = common.make_env("polyworld/NavigateDynamic-v0")
    env.reset(seed=0)
    base = env.unwrapped
    tasks = [evaluate.fresh_task(env, s) for s in range(30)]
    assert all(base.start_is_clear(t["start"]) for t in tasks)
    # the planner alone draws starts in the obstacles' way for some of these seeds: the check is live
    import numpy as np

    raw = [base.planner.sample_task(np.random.default_rng(s), min_distance=base.min_goal_distance)[0] for s in range(30)]
    assert not all(base.start_is_clear(q) for q in raw)
    for t in tasks[:5]:
        env.reset(seed=0, options=t)
    res = evaluate.evaluate("polyworld/NavigateDynamic-v0", ["planner", "random"], n_episodes=3, seed=7, tasks="fresh")
    assert set(res["policies"]) == {"planner", "random"}


def test_training_envs_are_the_native_vector_env():
    """polyworld IDs train on NavigateVectorEnv (SB3VecEnv + VecMonitor), env i seeded seed + i."""
    import common
    import numpy as np
    from stable_baselines3.common.vec_env import VecMonitor

    from polyworld.envs.vector import NavigateVectorEnv, SB3VecEnv

    assert common.default_vec_env(NAV) == "native" and common.default_vec_env("CartPole-v1") == "dummy"
    venv = common.make_vec(NAV, 2, seed=5)
    assert isinstance(venv, VecMonitor) and isinstance(venv.venv, SB3VecEnv)
    assert isinstance(venv.venv.venv, NavigateVectorEnv) and venv.venv.venv.max_episode_steps == 250
    obs = venv.reset()
    for i in range(2):
        single = common.make_env(NAV)
        o, _ = single.reset(seed=5 + i)
        assert np.array_equal(obs[i], o)
    assert not np.array_equal(obs[0], obs[1])
    dummy = common.make_vec(NAV, 2, seed=5, vec_env="dummy")  # single environments still work
    assert np.array_equal(dummy.reset(), obs)
    with pytest.raises(ValueError, match="needs a polyworld ID"):
        common.make_vec("CartPole-v1", 1, seed=0, vec_env="native")
    with pytest.raises(ValueError, match=r"vec_env \(current value: 'threads'\)"):
        common.make_vec(NAV, 1, seed=0, vec_env="threads")


def test_spl_of_drawn_tasks_is_planned_on_demand():
    result = evaluate.evaluate(NAV, ["random"], n_episodes=2, seed=0)
    for e in result["episodes"]["random"]:
        assert e["shortest_path_length"] is not None and e["shortest_path_length"] >= 2.0 - 1e-9
        assert e["spl"] is not None


def test_record_draws_witnesses_and_hud(tmp_path):
    """A recorded frame of the planner holds the witness segments' colour and the HUD's box."""
    import imageio.v3 as iio
    import numpy as np
    import record

    from polyworld.view.render import COLORS

    out = record.record(NAV, "planner", tmp_path / "clip", n_episodes=1, seed=3, formats=("gif",), size=200,
                        max_steps=6, hold=0)
    frame = iio.imread(out["files"]["png"])
    assert frame.shape == (200, 200, 3)
    assert np.all(frame == COLORS["witness"], axis=-1).sum() > 5
    # the HUD's text (top left) is drawn in its own colour, which nothing else uses
    assert np.all(frame[:60, :100] == COLORS["hud"], axis=-1).sum() > 10
    assert out["frames"] == 7 and out["episodes"][0]["length"] == 6


@pytest.mark.slow
def test_train_evaluate_record_on_navigate(tmp_path, run_main):
    run = tmp_path / "run"
    run_main("train.py", "--env-id", NAV, "--total-timesteps", 256, "--n-envs", 2, "--hp", "n_steps=64",
             "batch_size=64", "--run-dir", run, "--no-progress-bar")
    for name in (*RUN_FILES, "vecnormalize.pkl"):
        assert (run / name).exists(), name
    run_main("evaluate.py", "--model", run, "--n-episodes", 2)
    result = json.loads((run / "eval.json").read_text())
    assert set(result["policies"]) == {"model", "planner", "random"}
    for s in result["policies"].values():
        assert 0.0 <= s["success_rate"] <= 1.0 and 0.0 <= s["spl"] <= s["success_rate"] + 1e-12
    run_main("record.py", "--model", run, "--size", 160, "--max-steps", 15, "--hold", 1)
    import imageio.v3 as iio

    gif = iio.imread(run / "rollout.gif")
    assert gif.shape[1:3] == (160, 160) and 2 <= gif.shape[0] <= 17
    assert (run / "rollout.mp4").stat().st_size > 0


@pytest.mark.parametrize("mode, policy", [("image", "ActorCriticCnnPolicy"), ("image+vector", "MultiInputActorCriticPolicy")])
def test_train_and_evaluate_on_image_observations(tmp_path, run_main, mode, policy):
    """train.py picks SB3's image policy and leaves the pixels out of VecNormalize; evaluate.py scores it."""
    import pickle

    import yaml

    run = tmp_path / "run"
    run_main("train.py", "--env-id", NAV, "--env-kwargs", f"observation_mode={mode}", "--total-timesteps", 64,
             "--n-envs", 2, "--hp", "n_steps=32", "batch_size=32", "n_epochs=1", "--run-dir", run, "--no-progress-bar")
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["hyperparams"]["env_kwargs"] == {"observation_mode": mode}
    with open(run / "vecnormalize.pkl", "rb") as f:
        vecnorm = pickle.load(f)
    if mode == "image":
        assert vecnorm.norm_obs is False
    else:
        assert vecnorm.norm_obs and vecnorm.norm_obs_keys == ["vector"]
    from stable_baselines3 import PPO

    assert type(PPO.load(run / "model.zip").policy).__name__ == policy
    run_main("evaluate.py", "--model", run, "--policies", "model", "--n-episodes", 1)
    assert json.loads((run / "eval.json").read_text())["policies"]["model"]["n_episodes"] == 1


@pytest.mark.slow
@pytest.mark.parametrize("algo, env_id", [("her", "polyworld/NavigateGoal-v0"), ("dqn", "polyworld/NavigateDiscrete-v0"),
                                          ("sac", NAV), ("td3", NAV)])
def test_off_policy_variants(tmp_path, run_main, algo, env_id):
    if env_id not in gym.registry:
        pytest.skip(f"{env_id} is not registered")
    run = tmp_path / "run"
    # HER samples only from finished episodes: start learning after the first ones (250
    # steps in each of the entry's 4 environments)
    starts = 4 * 250 + 10 if algo == "her" else 100
    run_main("train.py", "--algo", algo, "--env-id", env_id, "--total-timesteps", starts + 100, "--hp", f"learning_starts={starts}",
             "--run-dir", run, "--no-progress-bar")
    assert (run / "model.zip").exists()
    run_main("evaluate.py", "--model", run, "--policies", "model", "--n-episodes", 1)
    assert json.loads((run / "eval.json").read_text())["policies"]["model"]["n_episodes"] == 1


@pytest.mark.slow
def test_demo_smoke(tmp_path):
    """The demo's whole pipeline on a tiny budget, as ``make demo`` runs it (``python agents/demo.py``,
    a subprocess: some 5-7 s of imports): the warm-up before training, every file, summary keys."""
    out = tmp_path / "demo"
    proc = run_script("demo.py", "--out", out, "--total-timesteps", 512, "--n-episodes", 2, "--record-episodes", 1,
                      "--no-progress-bar", timeout=600)
    assert "summary.json" in proc.stdout and "[0/3] compiling" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    for key in ("success_rate", "spl", "mean_return", "collision_rate", "wall_time_s", "planner", "random", "files",
                "env_tasks", "meets_target", "compile_s", "train_s"):
        assert key in summary, key
    assert summary["n_episodes"] == 2
    for path in summary["files"].values():
        assert Path(path).exists(), path


def test_tensorboard_log_has_the_success_rate(tmp_path, run_main):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run_main("train.py", "--env-id", NAV, "--algo", "ppo", "--total-timesteps", "2048", "--n-envs", "4",
             "--hp", "n_steps=256", "batch_size=256", "--train-env-kwargs", "max_episode_steps=16",
             "--run-dir", tmp_path / "run", "--tensorboard-log", tmp_path / "tb", "--no-progress-bar")
    (logdir,) = (tmp_path / "tb").iterdir()
    assert logdir.name.startswith("ppo_polyworld-Navigate-v0_s0")
    acc = EventAccumulator(str(logdir))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {"rollout/success_rate", "rollout/ep_rew_mean", "train/loss"} <= tags
    assert all(0.0 <= e.value <= 1.0 for e in acc.Scalars("rollout/success_rate"))


# ------------------------------------------------------------------------ goal curriculum
def test_curriculum_caps_by_hand():
    import common

    c = common.goal_curriculum({"start": 2.0, "stages": 4})
    assert c == {"start": 2.0, "end": None, "fraction": 0.5, "stages": 4}
    caps = [common.curriculum_cap(c, t, 1000, 10.0) for t in (0, 124, 125, 250, 499, 500, 1000)]
    assert caps == [2.0, 2.0, 4.0, 6.0, 8.0, None, None]  # 2 + 8 k / 4, then no cap
    c = common.goal_curriculum({"start": 1.0, "end": 3.0, "fraction": 1.0, "stages": 2})
    assert [common.curriculum_cap(c, t, 100, 50.0) for t in (0, 49, 50, 99, 100)] == [1.0, 1.0, 2.0, 2.0, 3.0]


@pytest.mark.parametrize(
    "spec, match",
    [
        ([3.0], "must be a mapping"),
        ({"start": 3.0, "speed": 1}, r"unknown keys \['speed'\]"),
        ({}, "start \\(current value: None\\)"),
        ({"start": 0.0}, "start .* positive"),
        ({"start": True}, "start .* positive"),
        ({"start": 3.0, "end": 2.0}, "end .* >= start"),
        ({"start": 3.0, "fraction": 0.0}, r"fraction .* \(0, 1\]"),
        ({"start": 3.0, "fraction": 1.5}, r"fraction .* \(0, 1\]"),
        ({"start": 3.0, "stages": 0}, "stages .* integer >= 1"),
        ({"start": 3.0, "stages": 2.5}, "stages .* integer >= 1"),
    ],
)
def test_bad_curricula_are_refused(spec, match):
    import common

    with pytest.raises(ValueError, match=match):
        common.goal_curriculum(spec)


@pytest.mark.parametrize("vec_env", ["native", "dummy"])
def test_curriculum_callback_caps_the_drawn_tasks(vec_env):
    """Every task drawn during training is within the cap in force, and the cap is lifted at the end."""
    import common
    from stable_baselines3 import PPO

    env_id = "polyworld/NavigateMaze-v0"
    c = common.goal_curriculum({"start": 2.5, "stages": 3, "fraction": 0.75})
    total = 1536
    venv = common.make_vec(env_id, 4, 0, {"max_episode_steps": 10} if vec_env == "native" else {}, vec_env)
    schedule = common.make_curriculum_callback(c, total, venv)
    BaseCallback = common._callback_base()
    drawn = []

    class Probe(BaseCallback):
        def _on_step(self):
            caps = venv.get_attr("max_goal_distance")
            assert len(set(caps)) == 1 and caps[0] == schedule.stages[-1][1]
            if vec_env == "native":
                d = venv.venv.venv._drawn
                drawn.append((np.hypot(*(d[:, 3:5] - d[:, :2]).T).max(), caps[0]))
            return True

    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0)
    model.learn(total, callback=[schedule, Probe()])
    diagonal = 10.0 * 2**0.5
    expected = [(t, common.curriculum_cap(c, t, total, diagonal)) for t in (0, 384, 768, 1152)]
    assert [cap for _, cap in schedule.stages] == [cap for _, cap in expected]
    assert all(abs(t - te) <= 4 * 1 for (t, _), (te, _) in zip(schedule.stages, expected))  # within a vector step
    assert venv.get_attr("max_goal_distance") == [None] * 4
    if vec_env == "native":
        assert all(cap is None or d <= cap for d, cap in drawn)
        assert any(cap is not None and d > 2.5 for d, cap in drawn)  # the cap grew past its start


def test_train_records_the_curriculum_and_refuses_a_bad_one(tmp_path, run_main):
    run = tmp_path / "run"
    run_main("train.py", "--algo", "ppo", "--env-id", "polyworld/NavigateMaze-v0", "--total-timesteps", 512,
             "--n-envs", 4, "--run-dir", run, "--no-progress-bar", "--hp", "n_steps=32", "batch_size=64",
             "goal_curriculum={start: 3.0, stages: 2}")  # fmt: skip
    stats = json.loads((run / "train.json").read_text())
    assert [cap for _, cap in stats["goal_curriculum"]] == [3.0, 3.0 + (10.0 * 2**0.5 - 3.0) / 2, None]
    # train.py stops with this error before it writes anything (that such an error ends `python
    # agents/train.py` with a non-zero status and its message on stderr: test_agents.py's
    # test_bad_arguments_fail_with_a_clear_message)
    bad = tmp_path / "bad"
    with pytest.raises(ValueError, match=re.escape("goal_curriculum start (current value: -1)")):
        run_main("train.py", "--env-id", "polyworld/NavigateMaze-v0", "--run-dir", bad, "--hp", "goal_curriculum={start: -1}")
    assert not bad.exists()


def test_curriculum_refuses_a_start_below_the_env_minimum_and_a_foreign_env():
    import common

    maze = common.make_vec("polyworld/NavigateMaze-v0", 2, 0)
    with pytest.raises(ValueError, match=r"start \(current value: 1.0\) must be at least the env's min_goal_distance \(2.0\)"):
        common.make_curriculum_callback(common.goal_curriculum({"start": 1.0}), 100, maze)
    assert maze.get_attr("max_goal_distance") == [None, None]  # unchanged
    with pytest.raises(ValueError, match="needs a polyworld environment"):
        common.make_curriculum_callback(common.goal_curriculum({"start": 3.0}), 100, common.make_vec("CartPole-v1", 1, 0))


def test_waypoint_policy_follows_the_doors():
    """evaluate's 'waypoint' policy drives at the observed next door: it solves unseen mazes (whose openings span the
    corridor) and is refused where there is no waypoint to follow."""
    kw = {"observe_waypoint": True, "num_levels": 0, "start_level": 10**6}
    res = evaluate.evaluate("polyworld/NavigateMazes-v0", ["waypoint"], n_episodes=20, seed=0, env_kwargs=kw)
    assert res["policies"]["waypoint"]["success_rate"] >= 0.9
    with pytest.raises(ValueError, match="policy 'waypoint' needs .*observe_waypoint=True"):
        evaluate.evaluate("polyworld/NavigateMazes-v0", ["waypoint"], n_episodes=1)
    with pytest.raises(ValueError, match="policy 'waypoint' needs"):
        evaluate.evaluate("polyworld/Navigate-v0", ["waypoint"], n_episodes=1)
