"""rl-baselines3-zoo reads polyworld's hyperparameters (agents/zoo/*.yml, made by agents/zoo.py)."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parents[1]
sys.path.insert(0, str(ROOT / "agents"))

import zoo  # noqa: E402


def test_committed_zoo_files_are_generated_from_hyperparams_yml():
    for algo, entries in zoo.generate().items():
        path = zoo.OUT / f"{algo}.yml"
        assert path.read_text() == zoo.render(algo, entries), f"{path} is stale: run python agents/zoo.py"


def test_zoo_entries_speak_the_zoos_language():
    files = zoo.generate()
    src = yaml.safe_load((ROOT / "agents" / "hyperparams.yml").read_text())
    nav = files["ppo"]["polyworld/Navigate-v0"]
    merged = {**src["ppo"]["default"], **src["ppo"]["polyworld/Navigate-v0"]}
    assert nav["policy"] == "MlpPolicy" and nav["n_timesteps"] == merged["n_timesteps"]
    assert nav["policy_kwargs"].startswith("dict(") and "nn." in nav["policy_kwargs"]
    assert not set(nav) & set(zoo.DROPPED) and "train_env_kwargs" not in nav
    assert nav.get("env_kwargs", {}) == {**(merged.get("env_kwargs") or {}), **(merged.get("train_env_kwargs") or {})}
    assert "goal_curriculum" not in files["ppo"]["polyworld/NavigatePiano-v0"]  # train.py's, not a PPO argument
    goal = files["sac"]["polyworld/NavigateGoal-v0"]
    assert goal["policy"] == "MultiInputPolicy" and goal["replay_buffer_class"] == "HerReplayBuffer"
    for entries in files.values():  # every string the zoo evaluates is valid Python
        for e in entries.values():
            for key in ("policy_kwargs", "replay_buffer_kwargs", "normalize"):
                if isinstance(e.get(key), str):
                    import torch.nn as nn

                    assert isinstance(eval(e[key], {"nn": nn}), dict)


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("rl_zoo3") is None, reason="rl_zoo3 is not installed (the zoo extra)")
def test_zoo_trains_a_polyworld_id(tmp_path):
    # the zoo runs in a subprocess: importing rl_zoo3 here would patch gymnasium's TimeLimit
    # for every later test of this process
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy")
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "polyworld/Navigate-v0",
           "--gym-packages", "polyworld", "--conf-file", str(zoo.OUT / "ppo.yml"), "-n", "4096",
           "--log-folder", str(tmp_path), "--eval-freq", "-1", "--seed", "0"]
    res = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert "success_rate" in res.stdout
    (model,) = tmp_path.glob("ppo/polyworld-Navigate-v0_*/polyworld-Navigate-v0.zip")
    assert model.stat().st_size > 10_000
