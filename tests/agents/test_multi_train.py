"""agents/multi_train.py end to end with a tiny budget (its main, in this process); its VecEnv's slots, parked
robots' masks, and MaskedPPO training on real transitions only."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "agents"))

import checkpoint  # noqa: E402
import multi_train  # noqa: E402
from processes import kill_after_checkpoints  # noqa: E402  (tests/ is on sys.path: tests/conftest.py)

import polyworld.multi  # noqa: E402
from polyworld.envs.multi_vector import MaskedPPO, MaskedRolloutBuffer, SB3MultiVecEnv  # noqa: E402


def test_multi_train_smoke(tmp_path, run_main):
    run_main("multi_train.py", "--total-timesteps", "2048", "--num-envs", "4", "--n-steps", "64", "--batch-size", "256",
             "--eval-episodes", "1", "--max-steps", "30", "--frame-step", "5", "--run-dir", tmp_path)  # fmt: skip
    for f in ("model.zip", "args.json", "command.txt", "results.json", "frame_step5.png"):
        assert (tmp_path / f).is_file(), f
    res = json.loads((tmp_path / "results.json").read_text())
    for policy in ("ppo", "planner", "random", "ppo_jittered"):
        assert 0.0 <= res[policy]["robot_success_rate"] <= 1.0 and res[policy]["robots"] == 4
    assert res["num_envs"] == 4 and res["train_seconds"] > 0


def test_drawn_tasks_are_checked_reachable(tmp_path, run_main):
    run_main("multi_train.py", "--task", "None", "--world", "cluttered", "--num-robots", "3", "--total-timesteps", "1536",
             "--num-envs", "2", "--n-steps", "64", "--batch-size", "128", "--eval-episodes", "2", "--max-steps", "20",
             "--frame-step", "0", "--run-dir", tmp_path)  # fmt: skip
    res = json.loads((tmp_path / "results.json").read_text())
    for policy in ("ppo", "planner", "random"):
        r = res[policy]
        assert r["robots"] == 6 and r["tasks_drawn"] == 2 + r["tasks_unreachable"]
    assert res["ppo"]["tasks_drawn"] == res["planner"]["tasks_drawn"]  # the same tasks for every policy


def test_plan_robots_reports_an_unreachable_goal():
    from polyworld.sim.planning import Planner

    env = polyworld.multi.parallel_env(num_robots=2, world="cluttered")
    env.reset(seed=0)
    planner = Planner(env.world, resolution=0.2, n_theta=8)
    paths = multi_train.plan_robots(env, planner)
    assert all(P is not None for P in paths)
    for k, P in enumerate(paths):
        np.testing.assert_allclose(P[0], env.poses[k], atol=1e-9)
        np.testing.assert_allclose(P[-1, :2], env.goals[k], atol=1e-9)
    # a goal inside an obstacle's footprint (the robot cannot be there at any heading): None
    O = env.world.obstacles[0]
    env.reset(options={"starts": env.poses, "goals": [env.goals[0], O.centroid]})
    paths = multi_train.plan_robots(env, planner)
    assert paths[0] is not None and paths[1] is None


def _parked_vec():
    """2 environments of 2 robots; in env 0 robot 0's goal is its start: it ends at once and is parked."""
    venv = polyworld.multi.vector_env(num_envs=2, num_robots=2, world="empty", max_steps=5)
    vec = SB3MultiVecEnv(venv)
    vec.reset()
    starts = np.array([[(2.0, 2.0, 0.0), (6.0, 6.0, 0.0)], [(2.0, 8.0, 0.0), (8.0, 2.0, 0.0)]])
    goals = np.array([[(2.1, 2.0), (8.0, 8.0)], [(8.0, 8.0), (2.0, 2.0)]])
    venv.reset(seed=0, options={"starts": starts, "goals": goals})
    return venv, vec


def test_vecenv_slots_parked_robots_and_autoreset():
    venv, vec = _parked_vec()
    assert vec.num_envs == 4 and vec.observation_space == venv.single_observation_space
    A = np.full((4, 3), 0.5, dtype=np.float32)
    obs, rew, done, infos = vec.step(A)
    np.testing.assert_array_equal(obs.reshape(2, 2, -1), venv._obs)
    assert done.tolist() == [True, False, False, False] and vec.stepped.all()
    assert infos[0]["is_success"] and infos[0]["episode"]["l"] == 1 and not infos[0]["TimeLimit.truncated"]
    np.testing.assert_array_equal(infos[0]["terminal_observation"], obs[0])
    for _ in range(3):  # slot 0 is parked: done (no GAE link), reward 0, no infos, masked
        obs, rew, done, infos = vec.step(A)
        assert vec.stepped.tolist() == [False, True, True, True]
        assert done.tolist() == [True, False, False, False] and rew[0] == 0.0 and infos[0] == {}
    obs, rew, done, infos = vec.step(A)  # step 5: every running robot truncated; both environments reset (SAME_STEP)
    assert done.all() and vec.stepped.tolist() == [False, True, True, True] and infos[0] == {}
    for j in (1, 2, 3):
        assert infos[j]["TimeLimit.truncated"] and infos[j]["episode"]["l"] == 5
        assert not np.array_equal(infos[j]["terminal_observation"], obs[j])  # obs: the new episode's first
    obs, rew, done, infos = vec.step(A)
    assert vec.stepped.all() and not done.any()


def test_masked_ppo_trains_on_real_transitions_only():
    from stable_baselines3.common.callbacks import BaseCallback

    # success within 3 units: robots whose drawn goal is that near end at once and are parked for the rest
    venv = polyworld.multi.vector_env(num_envs=4, num_robots=2, world="empty", max_steps=5, success_radius=3.0)
    vec = SB3MultiVecEnv(venv)
    seen = []

    class Record(BaseCallback):  # the mask of every step, as the VecEnv reported it
        def _on_step(self):
            seen.append(self.training_env.stepped.copy())
            return True

    model = MaskedPPO("MlpPolicy", vec, n_steps=16, batch_size=8, n_epochs=1, seed=0, device="cpu")
    assert isinstance(model.rollout_buffer, MaskedRolloutBuffer)
    model.learn(total_timesteps=2 * 16 * 8, callback=Record())
    valid = model.rollout_buffer.valid
    assert valid.shape == (16, 8) and np.array_equal(valid, np.stack(seen[-16:]))
    assert 0 < valid.sum() < valid.size  # parked slots were there, and were left out
    n = sum(len(b.actions) for b in model.rollout_buffer.get(batch_size=5))
    assert n == int(valid.sum())


def test_masked_buffer_leaves_out_parked_steps():
    import torch as th
    from gymnasium import spaces

    buf = MaskedRolloutBuffer(3, spaces.Box(-1, 1, (2,)), spaces.Box(-1, 1, (1,)), device="cpu", n_envs=2)

    class Source:
        stepped = None

    buf.mask_source = Source
    for t, mask in enumerate([[True, False], [True, True], [False, True]]):
        Source.stepped = np.array(mask)
        obs = np.array([[t, 0.0], [t, 1.0]], dtype=np.float32)  # (step, env)
        buf.add(obs, np.zeros((2, 1)), np.zeros(2), np.zeros(2), th.zeros(2), th.zeros(2))
    buf.compute_returns_and_advantage(th.zeros(2), np.zeros(2))
    got = sorted(tuple(o.tolist()) for b in buf.get(batch_size=2) for o in b.observations.numpy())
    assert got == [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (2.0, 1.0)]


def test_vecenv_bad_actions_raise_naming_the_value():
    venv, vec = _parked_vec()
    P = venv.poses
    with pytest.raises(ValueError, match=r"actions \(current value: .*\) must have one row per slot: shape \(4, A\)"):
        vec.step(np.zeros((2, 3)))
    bad = np.zeros((4, 3))
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"must be finite .*environment 1, robot 1"):
        vec.step(bad)
    assert np.array_equal(venv.poses, P)


#: 4 environments x 2 robots = 8 slots, rollouts of 16 steps: 128 slot-steps a rollout, a checkpoint every 256
KILL_ARGS = ["--num-envs", "4", "--num-robots", "2", "--total-timesteps", "2048", "--n-steps", "16", "--batch-size", "64",
             "--checkpoint-freq", "256", "--eval-episodes", "1", "--max-steps", "30", "--frame-step", "0",
             "--eval-jitter", "0"]


@pytest.mark.slow
def test_a_killed_multi_train_resumes_from_its_checkpoint(tmp_path):
    """SIGKILLed after its second checkpoint, ``--resume`` continues from the last one to total_timesteps."""
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy")
    script = str(ROOT / "agents" / "multi_train.py")
    run = tmp_path / "run"
    kill_after_checkpoints([sys.executable, script, *KILL_ARGS, "--run-dir", str(run)], env)
    assert not (run / "results.json").exists()
    last = checkpoint.latest_checkpoint(run)
    assert last is not None and last.timesteps == 512
    bad = subprocess.run([sys.executable, script, *KILL_ARGS, "--seed", "3", "--resume", str(run)], env=env, cwd=ROOT,
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert bad.returncode != 0 and "seed: 0 -> 3" in bad.stderr
    ran = subprocess.run([sys.executable, script, *KILL_ARGS, "--resume", str(run)], env=env, cwd=ROOT,
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert ran.returncode == 0, ran.stdout[-2000:] + ran.stderr[-2000:]
    assert f"from its checkpoint at {last.timesteps} steps" in ran.stdout
    with zipfile.ZipFile(run / "model.zip") as z:
        assert json.loads(z.read("data"))["num_timesteps"] == 2048
    assert json.loads((run / "results.json").read_text())["total_timesteps"] == 2048


def test_resume_of_a_folder_without_a_run_is_refused(tmp_path):
    with pytest.raises(SystemExit, match="must be the folder of a multi_train run"):
        multi_train.main(multi_train.Args(resume=str(tmp_path)))
    with pytest.raises(SystemExit, match=r"checkpoint_freq \(current value: -1\)"):
        multi_train.main(multi_train.Args(checkpoint_freq=-1, run_dir=str(tmp_path / "x")))
