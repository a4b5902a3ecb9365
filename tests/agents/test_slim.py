"""agents/slim.py: slim model files act as the full ones, load through common.load_model, refuse what does not fit."""

from __future__ import annotations

import io
import json
import shutil
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "agents"))

import common  # noqa: E402
import evaluate  # noqa: E402
import slim  # noqa: E402

NAV = "polyworld/Navigate-v0"


def _train(run_main, tmp_path, algo, env_id, *extra):
    run = tmp_path / f"{algo}_full"
    run_main("train.py", "--algo", algo, "--env-id", env_id, "--run-dir", run, "--no-progress-bar", "--seed", 1, *extra)
    return run


def _policy_keys(path) -> set[str]:
    import torch

    with zipfile.ZipFile(path) as z:
        return set(torch.load(io.BytesIO(z.read("policy.pth")), weights_only=True))


@pytest.mark.parametrize("algo, env_id, extra, dropped", [
    ("ppo", NAV, ["--total-timesteps", 256, "--n-envs", 2, "--hp", "n_steps=64", "batch_size=64"],
     ("value_net.", "mlp_extractor.value_net.")),
    ("sac", "Pendulum-v1", ["--total-timesteps", 200, "--hp", "learning_starts=100"], ("critic.", "critic_target.")),
    ("td3", "Pendulum-v1", ["--total-timesteps", 200, "--hp", "learning_starts=100"],
     ("critic.", "critic_target.", "actor_target.")),
    ("dqn", "CartPole-v1", ["--total-timesteps", 200, "--hp", "learning_starts=100"], ("q_net_target.",)),
])  # fmt: skip
def test_a_slim_model_acts_as_the_full_one(tmp_path, run_main, algo, env_id, extra, dropped):
    full = _train(run_main, tmp_path, algo, env_id, *extra)
    lean = tmp_path / f"{algo}_slim"
    shutil.copytree(full, lean)
    info = slim.slim_model(lean / "model.zip")
    assert info["bytes_after"] < info["bytes_before"] / 2
    assert slim.is_slim(lean / "model.zip") and not slim.is_slim(full / "model.zip")
    with zipfile.ZipFile(lean / "model.zip") as z:
        names = z.namelist()
        marker = json.loads(z.read(slim.MARKER))
    assert not [n for n in names if "optimizer" in n] and info["dropped_entries"]
    assert sorted(marker["dropped_prefixes"]) == sorted(dropped)
    kept, before = _policy_keys(lean / "model.zip"), _policy_keys(full / "model.zip")
    assert kept == {k for k in before if not k.startswith(dropped)} and kept < before

    a, norm_a, _ = common.load_model(full)
    b, norm_b, _ = common.load_model(lean)
    rng = np.random.default_rng(0)
    obs = np.stack([a.observation_space.sample() for _ in range(64)]).astype(a.observation_space.dtype)
    if norm_a is not None:
        obs_a, obs_b = norm_a.normalize_obs(obs), norm_b.normalize_obs(obs)
        np.testing.assert_array_equal(obs_a, obs_b)
        obs = obs_a
    rng.shuffle(obs)
    np.testing.assert_array_equal(a.predict(obs, deterministic=True)[0], b.predict(obs, deterministic=True)[0])

    # slimming again changes nothing
    again = slim.slim_model(lean / "model.zip")
    assert again["bytes_after"] == again["bytes_before"] == info["bytes_after"] and not again["dropped_keys"]


@pytest.mark.slow
def test_evaluate_scores_a_slim_model_as_the_full_one(tmp_path, run_main):
    full = _train(run_main, tmp_path, "ppo", NAV, "--total-timesteps", 256, "--n-envs", 2, "--hp", "n_steps=64",
                  "batch_size=64")  # fmt: skip
    lean = tmp_path / "lean"
    shutil.copytree(full, lean)
    run_main("slim.py", "--folders", lean)
    a = evaluate.evaluate(NAV, ["model"], 3, 100_000, model_path=full, tasks="fresh")
    b = evaluate.evaluate(NAV, ["model"], 3, 100_000, model_path=lean, tasks="fresh")
    assert a["episodes"]["model"] == b["episodes"]["model"]


def test_a_slim_file_that_lacks_an_acting_weight_is_refused(tmp_path, run_main):
    import torch
    from stable_baselines3 import DQN

    full = _train(run_main, tmp_path, "dqn", "CartPole-v1", "--total-timesteps", 200, "--hp", "learning_starts=100")
    path = full / "model.zip"
    slim.slim_model(path)
    with zipfile.ZipFile(path) as z:
        entries = {n: z.read(n) for n in z.namelist()}
    state = torch.load(io.BytesIO(entries["policy.pth"]), weights_only=True)
    gone = next(k for k in state if k.startswith("q_net."))
    del state[gone]
    buf = io.BytesIO()
    torch.save(state, buf)
    entries["policy.pth"] = buf.getvalue()
    with zipfile.ZipFile(path, "w") as z:
        for n, data in entries.items():
            z.writestr(n, data)
    with pytest.raises(ValueError, match=rf"does not fit DQN's policy: missing \['{gone}'\]"):
        slim.load(DQN, path)


def test_the_command_line_refuses_a_missing_folder(tmp_path, run_main):
    with pytest.raises(SystemExit, match="must be an existing folder"):
        run_main("slim.py", "--folders", tmp_path / "nope")
    with pytest.raises(SystemExit, match=r"folders \(current value: \[\]\)"):
        run_main("slim.py")


def test_a_file_that_is_no_model_is_refused(tmp_path):
    path = tmp_path / "model.zip"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("readme.txt", "not a model")
    with pytest.raises(ValueError, match="is not a stable-baselines3 model.zip"):
        slim.slim_model(path)
