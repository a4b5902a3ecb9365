"""The agents/ scripts end to end (tiny budgets) and their helpers.

Every script runs from a checkout as ``python agents/<script>.py``: train.py, evaluate.py and
record.py run so here once each, in a subprocess as a user would run them (``run_script``),
and their files are checked; the other runs call the script's ``main(argv)`` in this process
(the ``run_main`` fixture of ``conftest.py``: the same command line and files without a new
interpreter's imports).  The polyworld-specific parts (the planner as a scripted expert, SPL,
the demo) are in ``test_polyworld_agents.py``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
AGENTS = ROOT / "agents"
sys.path.insert(0, str(AGENTS))

import common  # noqa: E402
import evaluate  # noqa: E402

RUN_FILES = ("model.zip", "config.yml", "args.json", "command.txt", "progress.csv", "learning_curve.png", "train.json")


def run_script(script: str, *args, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run ``agents/<script>`` with the test's interpreter, as a user would; fail with its output if it fails.

    Some 8 s of imports per run: tests that check what a script does use ``run_main``.
    """
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy", PYTHONHASHSEED="0")
    cmd = [sys.executable, str(AGENTS / script), *map(str, args)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env, cwd=ROOT)
    assert proc.returncode == 0, f"{cmd} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
    return proc


# ------------------------------------------------------------------------ end to end
@pytest.mark.parametrize(
    "algo, env_id, extra",
    [
        ("ppo", "CartPole-v1", ["--hp", "n_steps=32"]),
        ("sac", "Pendulum-v1", ["--hp", "learning_starts=100"]),
        ("td3", "Pendulum-v1", ["--hp", "learning_starts=100"]),
        ("dqn", "CartPole-v1", ["--hp", "learning_starts=100"]),
        ("ppo_lstm", "CartPole-v1", ["--hp", "n_steps=32"]),
    ],
)
def test_train_writes_a_run_folder(tmp_path, run_main, algo, env_id, extra):
    """PPO runs as a user runs it (``python agents/train.py``), the other algorithms in this process."""
    run = tmp_path / "run"
    args = ("--algo", algo, "--env-id", env_id, "--total-timesteps", 400, "--n-envs", 2, "--run-dir", run,
            "--no-progress-bar", "--seed", 3, *extra)
    proc = run_script("train.py", *args) if algo == "ppo" else run_main("train.py", *args)
    assert str(run) in proc.stdout
    for name in RUN_FILES:
        assert (run / name).stat().st_size > 0, name
    args = json.loads((run / "args.json").read_text())
    assert args["algo"] == algo and args["env_id"] == env_id and args["seed"] == 3
    import yaml

    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["hyperparams"]["n_timesteps"] == 400 and config["hyperparams"]["n_envs"] == 2
    assert config["overrides"] == common.parse_kv(extra[1:], "--hp")
    assert "train.py" in (run / "command.txt").read_text()
    stats = json.loads((run / "train.json").read_text())
    assert stats["timesteps"] >= 400
    curve = common.read_curve(run / "progress.csv")
    assert len(curve["timesteps"]) == stats["episodes"] and np.all(np.diff(curve["timesteps"]) >= 0)


def test_evaluate_and_record_a_model(tmp_path, run_main):
    """evaluate.py and record.py as a user runs them (``python agents/<script>.py``) on a model trained here."""
    run = tmp_path / "run"
    run_main("train.py", "--env-id", "CartPole-v1", "--total-timesteps", 256, "--run-dir", run, "--no-progress-bar")
    proc = run_script("evaluate.py", "--model", run, "--policies", "model", "random", "--n-episodes", 3)
    assert "| model |" in proc.stdout and "| random |" in proc.stdout
    result = json.loads((run / "eval.json").read_text())
    assert set(result["policies"]) == {"model", "random"}
    for s in result["policies"].values():
        assert s["n_episodes"] == 3
        assert {"success_rate", "mean_return", "collision_rate", "mean_collisions", "spl"} <= set(s)
    # CartPole reports neither success nor path lengths: those stay empty, not zero
    assert result["policies"]["model"]["success_rate"] is None and result["policies"]["model"]["spl"] is None
    assert [e["seed"] for e in result["episodes"]["random"]] == [10_000, 10_001, 10_002]

    out = tmp_path / "clip"
    run_script("record.py", "--model", run, "--output", out, "--size", 96, "--hold", 2, "--max-steps", 20)
    import imageio.v3 as iio

    gif = iio.imread(out.with_suffix(".gif"))  # (frames, H, W, C)
    assert 3 + 2 <= len(gif) <= 21 + 2 and max(gif.shape[1:3]) == 96
    assert out.with_suffix(".mp4").stat().st_size > 0
    assert (tmp_path / "clip_frame.png").exists()


def test_a_recurrent_model_starts_every_episode_afresh(tmp_path, run_main):
    """ppo_lstm (RecurrentPPO): evaluate.py's policy carries the LSTM state within an episode and
    clears it at the next (act.reset): a second episode acts as a fresh policy would, bit for bit."""
    run = tmp_path / "run"
    run_main("train.py", "--algo", "ppo_lstm", "--env-id", "Pendulum-v1", "--total-timesteps", 64, "--run-dir", run,
               "--no-progress-bar", "--hp", "n_steps=32")
    model, vecnorm, _ = common.load_model(run)
    env = common.make_env("Pendulum-v1")

    def actions(act, seed, n=20):
        obs, _ = env.reset(seed=seed)
        act.reset()
        out = []
        for _ in range(n):
            a = act(obs)
            out.append(np.array(a))
            obs, *_ = env.step(a)
        return np.array(out)

    act = evaluate.make_policy("model", env, model, vecnorm)
    actions(act, 1)
    second = actions(act, 2)
    np.testing.assert_array_equal(second, actions(evaluate.make_policy("model", env, model, vecnorm), 2))
    # the memory matters: the same episode without the reset acts otherwise
    stale = evaluate.make_policy("model", env, model, vecnorm)
    actions(stale, 1)
    stale.reset = lambda: None
    assert not np.array_equal(actions(stale, 2), second)
    proc = run_main("evaluate.py", "--model", run, "--policies", "model", "--n-episodes", 2)
    assert "| model |" in proc.stdout


def test_same_seed_same_training(tmp_path, run_main):
    """Seeded: two runs with the same seed learn the same curve (two trainings, one after the
    other in this process: each seeds every RNG it draws from, whatever ran before it)."""
    curves = []
    for k in range(2):
        run = tmp_path / f"r{k}"
        run_main("train.py", "--env-id", "CartPole-v1", "--total-timesteps", 512, "--run-dir", run, "--no-progress-bar",
                   "--seed", 7, "--hp", "n_steps=32")
        curves.append((run / "progress.csv").read_text())
    assert curves[0] == curves[1]


def test_bad_arguments_fail_with_a_clear_message(tmp_path):
    env = dict(os.environ, SDL_VIDEODRIVER="dummy")
    cmd = [sys.executable, str(AGENTS / "train.py"), "--algo", "a2c", "--env-id", "CartPole-v1", "--run-dir", str(tmp_path / "x")]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=env)
    assert proc.returncode != 0 and "algo (current value: 'a2c')" in proc.stderr
    assert not (tmp_path / "x").exists()  # nothing half-written


@pytest.mark.parametrize(
    "args, message",
    [
        (["--total-timesteps", 0], r"total_timesteps \(current value: 0\) must be an integer >= 1"),
        (["--n-envs", 0], r"n_envs \(current value: 0\) must be an integer >= 1"),
        (["--seed", -1], r"seed \(current value: -1\) must be an integer >= 0"),
        (["--eval-freq", -5], r"eval_freq \(current value: -5\) must be an integer >= 0"),
        (["--eval-freq", 100, "--eval-episodes", 0], r"eval_episodes \(current value: 0\) must be an integer >= 1"),
        (["--torch-threads", 0], r"torch_threads \(current value: 0\) must be an integer >= 1"),
        (["--verbose", 3], r"verbose \(current value: 3\) must be 0, 1 or 2"),
        (["--checkpoint-freq", -1], r"checkpoint_freq \(current value: -1\) must be an integer >= 0"),
        (["--checkpoint-keep", 0], r"checkpoint_keep \(current value: 0\) must be an integer >= 1"),
        (["--vec-env", "threads"], r"vec_env \(current value: 'threads'\) must be one of \['native', 'dummy', 'subproc'\]"),
        (["--hyperparams", "missing.yml"], r"hyperparams \(current value: 'missing.yml'\) must be a YAML file"),
        (["--env-id", "Nowhere-v9"], r"env_id \(current value: 'Nowhere-v9'\) must be a registered Gymnasium ID"),
        (["--device", "gpu9"], r"device \(current value: 'gpu9'\) must be a torch device"),
        (["--hp", "n_stepz=64"], r"hyperparameters \['n_stepz'\] are not arguments of PPO \(ppo\)"),
        (["--hp", "n_steps"], r"--hp \(current value: 'n_steps'\) must look like key=value"),
        (["--env-kwargs", "gravity=1"], r"env_kwargs and train_env_kwargs \(current value: \{'gravity': 1\}, \{\}\) "
                                        r"must be keyword arguments of CartPole-v1.*'gravity'"),
    ],
)
def test_train_refuses_bad_edge_values_naming_them(tmp_path, run_main, args, message):
    """Every argument's out-of-range value is refused before anything is written, naming the value and what is allowed."""
    run = tmp_path / "run"
    with pytest.raises(ValueError, match=message):
        run_main("train.py", "--env-id", "CartPole-v1", "--run-dir", run, "--no-progress-bar", *args)
    assert not run.exists()


def test_train_takes_its_edge_values(tmp_path, run_main):
    """One step, one environment (the native vector env too), a checkpoint at every rollout with one kept,
    no checkpoints, a periodic evaluation of one episode."""
    run = tmp_path / "one"
    run_main("train.py", "--env-id", "CartPole-v1", "--total-timesteps", 1, "--n-envs", 1, "--run-dir", run,
             "--no-progress-bar", "--hp", "n_steps=16", "batch_size=16", "--checkpoint-freq", 0, "--eval-freq", 1,
             "--eval-episodes", 1, "--seed", 0, "--torch-threads", 1, "--verbose", 0)
    stats = json.loads((run / "train.json").read_text())
    assert stats["timesteps"] == 16 and stats["checkpoints"]["saved"] == 0 and not (run / "checkpoints").exists()
    assert len(np.load(run / "evaluations.npz")["timesteps"]) == 16  # every step, one episode each
    run = tmp_path / "native"
    run_main("train.py", "--env-id", "polyworld/Navigate-v0", "--total-timesteps", 1, "--n-envs", 1, "--run-dir", run,
             "--no-progress-bar", "--hp", "n_steps=8", "batch_size=8", "--checkpoint-freq", 1, "--checkpoint-keep", 1)
    stats = json.loads((run / "train.json").read_text())
    assert stats["timesteps"] == 8 and stats["checkpoints"]["saved"] == 0  # one rollout: no rollout starts after it
    run = tmp_path / "every"
    ran = run_main("train.py", "--env-id", "CartPole-v1", "--total-timesteps", 64, "--n-envs", 1, "--run-dir", run,
                   "--no-progress-bar", "--hp", "n_steps=16", "batch_size=16", "--checkpoint-freq", 1,
                   "--checkpoint-keep", 1)
    assert ran.stdout.count("checkpoint: ") == 3  # at 16, 32 and 48 steps
    assert [p.name for p in (run / "checkpoints").iterdir()] == ["step_000000000048"]


# ---------------------------------------------------------------------------- helpers
def test_hyperparams_fall_back_to_default(tmp_path):
    f = tmp_path / "hp.yml"
    f.write_text("ppo:\n  default: {n_steps: 64, gamma: 0.9}\n  Foo-v0: {gamma: 0.5}\n")
    hp, src = common.load_hyperparams("ppo", "Foo-v0", f)
    assert hp == {"n_steps": 64, "gamma": 0.5} and src == "Foo-v0"
    hp, src = common.load_hyperparams("ppo", "Bar-v0", f)
    assert hp == {"n_steps": 64, "gamma": 0.9} and src == "default"
    with pytest.raises(ValueError, match="algo \\(current value: 'sac'\\)"):
        common.load_hyperparams("sac", "Foo-v0", f)


def test_shipped_hyperparams_cover_every_algorithm():
    for algo in common.ALGOS:
        hp, src = common.load_hyperparams(algo, "Some-Unknown-v0")
        assert src == "default" and "n_timesteps" in hp
    hp, src = common.load_hyperparams("ppo", "polyworld/Navigate-v0")
    assert src == "polyworld/Navigate-v0"


def test_parse_kv_parses_yaml_values():
    assert common.parse_kv(["lr=3e-4", "net=[64, 64]", "flag=true", "name=box"], "--hp") == {
        "lr": 3e-4, "net": [64, 64], "flag": True, "name": "box"}
    with pytest.raises(ValueError, match="must look like key=value"):
        common.parse_kv(["lr"], "--hp")


def test_schedules_and_activation():
    import torch.nn as nn

    kw = common.algo_kwargs({"learning_rate": "lin_1e-3", "n_envs": 4, "policy_kwargs": {"activation_fn": "relu"}}, "ppo", None)
    assert kw["learning_rate"](0.5) == pytest.approx(5e-4) and "n_envs" not in kw
    assert kw["policy_kwargs"]["activation_fn"] is nn.ReLU
    with pytest.raises(ValueError, match="activation_fn \\(current value: 'swish'\\)"):
        common.algo_kwargs({"policy_kwargs": {"activation_fn": "swish"}}, "ppo", None)


def test_args_parse_with_field_docstrings(capsys):
    import train

    a = common.parse_args(train.Args, ["--algo", "sac", "--hp", "a=1", "b=2", "--no-progress-bar", "--n-envs", "3"])
    assert a.algo == "sac" and a.hp == ["a=1", "b=2"] and a.progress_bar is False and a.n_envs == 3
    assert a.total_timesteps is None and a.env_kwargs == []
    with pytest.raises(SystemExit) as exc:
        common.parse_args(train.Args, ["--help"])
    assert exc.value.code == 0
    help_text = " ".join(capsys.readouterr().out.replace("│", " ").split())
    assert "--seed INT seed of the algorithm" in help_text and "--no-progress-bar" in help_text
    with pytest.raises(SystemExit) as exc:
        common.parse_args(train.Args, ["--n-envs", "three"])
    assert exc.value.code == 2


def test_rolling_mean_skips_nan():
    x = np.array([1.0, np.nan, 3.0, 5.0])
    np.testing.assert_allclose(common.rolling_mean(x, 2), [1.0, 1.0, 3.0, 4.0])


def _rec(success, ell, path):
    spl = None if ell is None else float(success) * ell / max(path, ell)
    return {"return": 0.0, "length": 1, "success": success, "collided": False, "collisions": 0, "spl": spl}


def test_spl_formula_by_hand():
    """SPL = mean of S_i l_i / max(p_i, l_i) (Anderson et al. 2018): worked by hand."""
    records = [_rec(True, 2.0, 2.0), _rec(True, 2.0, 4.0), _rec(False, 3.0, 1.0), _rec(True, 5.0, 4.0)]
    s = evaluate.summarize(records)
    assert s["spl"] == pytest.approx((1.0 + 0.5 + 0.0 + 1.0) / 4)
    assert s["success_rate"] == pytest.approx(0.75)
