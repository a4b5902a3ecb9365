"""agents/multi_train.py end to end with a tiny budget (its main, in this process), and its VecEnv adapter's slots and ghosts."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "agents"))

import multi_train  # noqa: E402

import polyworld.multi  # noqa: E402


def test_multi_train_smoke(tmp_path, run_main):
    run_main("multi_train.py", "--total-timesteps", "1024", "--copies", "2", "--n-steps", "64", "--batch-size", "64",
             "--eval-episodes", "1", "--max-steps", "30", "--run-dir", tmp_path)  # fmt: skip
    for f in ("model.zip", "args.json", "command.txt", "results.json"):
        assert (tmp_path / f).is_file(), f
    res = json.loads((tmp_path / "results.json").read_text())
    for policy in ("ppo", "planner", "random"):
        assert 0.0 <= res[policy]["robot_success_rate"] <= 1.0 and res[policy]["robots"] == 4


def test_vecenv_slots_and_ghosts():
    def make():
        return polyworld.multi.parallel_env(num_robots=2, world="empty", max_steps=5)

    v = multi_train.ParallelVecEnv(make, copies=2, seed=0)
    obs = v.reset()
    assert obs.shape == (4, v.observation_space.shape[0])
    np.testing.assert_array_equal(obs[1], v.envs[0]._obs[1])
    np.testing.assert_array_equal(obs[2], v.envs[1]._obs[0])
    # robot 0 of copy 0 reaches its goal at once (a goal at its start): its slot ends, then is a ghost until the copy resets
    e = v.envs[0]
    q = e.poses
    e.reset(options={"starts": q, "goals": [q[0, :2], (q[0, 0] + 3.0 if q[0, 0] < 5 else q[0, 0] - 3.0, q[0, 1])]})
    v._ret[:] = 0.0
    obs, rew, done, infos = v.step(np.zeros((4, 3)))
    assert done[0] and "episode" in infos[0] and infos[0]["is_success"] and not done[1]
    obs, rew, done, infos = v.step(np.zeros((4, 3)))
    assert done[0] and rew[0] == 0.0 and "episode" not in infos[0] and not obs[0].any()
    for _ in range(3):  # the copy truncates at 5 steps and resets: the slot is real again
        obs, rew, done, infos = v.step(np.zeros((4, 3)))
    assert done[1] and infos[1]["TimeLimit.truncated"] and obs[0].any()
