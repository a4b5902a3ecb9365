"""Training that survives a kill: checkpoints, ``train.py --resume`` and the benchmark's resume.

The fault injection runs the training as a user does (``python agents/train.py`` in a
subprocess), SIGKILLs it right after its second checkpoint, and resumes it in this
process (``run_main``).  The resumed run must end at the step an uninterrupted run ends at,
and its ``progress.csv`` must hold the checkpoint's rows as they were, then only rows of
later steps: none lost, none doubled.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
AGENTS = ROOT / "agents"
sys.path.insert(0, str(AGENTS))

import checkpoint  # noqa: E402
import common  # noqa: E402
from processes import kill_after_checkpoints  # noqa: E402  (tests/ is on sys.path: tests/conftest.py)

NAV = "polyworld/Navigate-v0"
ENV = dict(os.environ, SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy", PYTHONHASHSEED="0")
# PPO on Navigate-v0, tiny: 4 envs x 32 steps = 128 steps per rollout, a checkpoint every 256 steps
PPO_ARGS = ["--env-id", NAV, "--algo", "ppo", "--seed", "5", "--n-envs", "4", "--total-timesteps", "2560",
            "--checkpoint-freq", "256", "--no-progress-bar", "--hp", "n_steps=32", "batch_size=64", "n_epochs=2",
            "--eval-freq", "512", "--eval-episodes", "1"]
# SAC: 2 envs, a gradient step per vector step, a small replay buffer
SAC_ARGS = ["--env-id", NAV, "--algo", "sac", "--seed", "2", "--n-envs", "2", "--total-timesteps", "640",
            "--checkpoint-freq", "64", "--no-progress-bar", "--hp", "learning_starts=32", "batch_size=32",
            "buffer_size=4000", "policy_kwargs={net_arch: [32, 32]}"]


def check_continued(run: Path, ckpt_rows: list[tuple], ckpt_steps: int, total: int, ran) -> dict:
    """The resumed run ended at ``total``, from ``ckpt_steps``, and its curve neither lost nor doubled a row."""
    stats = json.loads((run / "train.json").read_text())
    assert f"from its checkpoint at {ckpt_steps} steps" in ran.stdout
    assert stats["timesteps"] == total and stats["resumed_from"] == [ckpt_steps]
    rows = common.read_curve_rows(run / "progress.csv")
    k = len(ckpt_rows)
    assert k > 0 and rows[:k] == ckpt_rows  # the rows up to the checkpoint, as they were
    assert all(r[0] <= ckpt_steps for r in ckpt_rows) and all(ckpt_steps < r[0] <= total for r in rows[k:])
    assert len(rows) > k and stats["episodes"] == len(rows)
    assert all(a[0] <= b[0] for a, b in zip(rows, rows[1:]))
    return stats


@pytest.mark.slow
def test_ppo_killed_after_its_second_checkpoint_resumes_to_the_end(tmp_path, run_main):
    run = tmp_path / "ppo"
    killed = kill_after_checkpoints([sys.executable, str(AGENTS / "train.py"), *PPO_ARGS, "--run-dir", str(run)], ENV)
    assert "checkpoint: 256 steps" in killed.stdout and "checkpoint: 512 steps" in killed.stdout
    assert not (run / "train.json").exists() and not (run / "model.zip").exists()  # killed indeed
    cks = checkpoint.list_checkpoints(run)
    assert 2 <= len(cks) and len(cks) <= 2  # keep=2 by default
    last = cks[-1]
    assert last.timesteps >= 512 and last.timesteps % 128 == 0  # a rollout boundary
    assert {"model.zip", "vecnormalize.pkl", "rng.pkl", "progress.csv", "state.json", "evaluations.npz"} <= {
        p.name for p in last.path.iterdir()}
    ckpt_rows = common.read_curve_rows(last.path / "progress.csv")

    ran = run_main("train.py", "--resume", run, "--no-progress-bar")
    stats = check_continued(run, ckpt_rows, last.timesteps, 2560, ran)
    assert stats["checkpoints"]["saved"] >= 1 and stats["checkpoints"]["keep"] == 2
    # the periodic evaluations before the checkpoint are kept, and the later ones keep to their step grid
    assert list(np.load(run / "evaluations.npz")["timesteps"]) == [512, 1024, 1536, 2048, 2560]
    # the schedules' horizon is the run's total, not what the resumed part trained
    model, _, _ = common.load_model(run)
    assert model._total_timesteps == 2560 and model.num_timesteps == 2560
    assert len(checkpoint.list_checkpoints(run)) == 2
    # resuming a finished run trains nothing
    again = run_main("train.py", "--resume", run)
    assert "is finished" in again.stdout and json.loads((run / "train.json").read_text()) == stats


@pytest.mark.slow
def test_sac_resumes_with_its_replay_buffer(tmp_path, run_main):
    run = tmp_path / "sac"
    killed = kill_after_checkpoints([sys.executable, str(AGENTS / "train.py"), *SAC_ARGS, "--run-dir", str(run)], ENV)
    assert "replay buffer 64 of 4,000 transitions" in killed.stdout  # the size, at each save
    last = checkpoint.latest_checkpoint(run)
    rb = last.state["replay_buffer"]
    assert rb["transitions"] == last.timesteps and rb["capacity"] == 4000 and rb["file_bytes"] > 0
    ckpt_rows = common.read_curve_rows(last.path / "progress.csv")

    ran = run_main("train.py", "--resume", run, "--no-progress-bar")
    check_continued(run, ckpt_rows, last.timesteps, 640, ran)
    assert f"trained sac on {NAV}: 640 steps" in ran.stdout  # the run's algo, not the command line's default
    # the buffer went on from the checkpoint's: the newest checkpoint holds every transition of the run
    newest = checkpoint.latest_checkpoint(run)
    assert newest.timesteps > last.timesteps
    assert newest.state["replay_buffer"]["transitions"] == newest.timesteps


@pytest.mark.slow
def test_a_killed_benchmark_row_resumes_from_its_checkpoint(tmp_path, run_main):
    out, md, png = tmp_path / "bench", tmp_path / "benchmark.md", tmp_path / "curves.png"
    # the ID's own entry: 64 envs x 128 steps = 8,192 steps per rollout, a checkpoint at each of the first four
    argv = ["--env-ids", NAV, "--algos", "ppo", "--seeds", "0", "--total-timesteps", "40960", "--n-episodes", "3",
            "--checkpoint-freq", "8192", "--out", str(out), "--table", str(md), "--curves", str(png)]
    run = out / "runs" / "polyworld_Navigate-v0" / "ppo_s0"
    proc = subprocess.Popen([sys.executable, str(AGENTS / "benchmark.py"), *argv], stdout=subprocess.DEVNULL,
                            stderr=subprocess.STDOUT, env=ENV, cwd=ROOT, start_new_session=True)
    try:
        t0 = time.monotonic()
        while len(checkpoint.list_checkpoints(run)) < 2:  # the benchmark's train.py has saved twice
            assert proc.poll() is None and time.monotonic() - t0 < 240, "the benchmark ended before its second checkpoint"
            time.sleep(0.02)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # the benchmark and its train.py
        except ProcessLookupError:
            pass
        proc.wait(timeout=60)
    assert not (run / "result.json").exists() and not (run / "train.json").exists()
    last = checkpoint.latest_checkpoint(run)
    ckpt_rows = common.read_curve_rows(last.path / "progress.csv")

    run_main("benchmark.py", *argv)
    assert not (run.parent / "ppo_s0.log").exists()  # a finished row drops its output (kept where a run failed)
    result = json.loads((run / "result.json").read_text())
    train = json.loads((run / "train.json").read_text())
    assert result["timesteps"] == train["timesteps"] == 40960 and train["resumed_from"] == [last.timesteps]
    rows = common.read_curve_rows(run / "progress.csv")
    assert rows[: len(ckpt_rows)] == ckpt_rows and all(r[0] > last.timesteps for r in rows[len(ckpt_rows):])
    assert not (run / "checkpoints").exists()  # a finished row keeps only what the table needs
    assert {p.name for p in run.iterdir()} <= set(__import__("benchmark").KEEP)


def test_a_half_written_result_is_not_a_finished_run(tmp_path):
    import benchmark

    good = {k: 0 for k in benchmark.RESULT_KEYS}
    f = tmp_path / "result.json"
    text = json.dumps(good)
    f.write_text(text)
    assert benchmark.read_result(f) == good
    f.write_text(text[: len(text) // 2])  # what a kill during a plain write leaves
    assert benchmark.read_result(f) is None
    f.write_text(json.dumps({k: 0 for k in benchmark.RESULT_KEYS[:-1]}))  # a field missing
    assert benchmark.read_result(f) is None
    assert benchmark.read_result(tmp_path / "missing.json") is None


def test_resume_refuses_other_hyperparameters_naming_them(tmp_path, run_main):
    run = tmp_path / "run"
    base = ["--env-id", "CartPole-v1", "--total-timesteps", "256", "--n-envs", "2", "--hp", "n_steps=32", "batch_size=64",
            "--checkpoint-freq", "64", "--run-dir", run, "--no-progress-bar"]
    run_main("train.py", *base)
    (run / "train.json").unlink()  # as if killed after its last checkpoint
    with pytest.raises(checkpoint.ResumeError, match=r"seed: 0 in the run, 3 now; n_envs: 2 in the run, 4 now"):
        run_main("train.py", "--resume", run, "--n-envs", "4", "--seed", "3")
    with pytest.raises(checkpoint.ResumeError, match=r"hp: \['n_steps=32', 'batch_size=64'\] in the run, \['n_steps=64'\] now"):
        run_main("train.py", "--resume", run, "--hp", "n_steps=64")
    # an edited hyperparameter file: the resolved value that changed is named
    hp = tmp_path / "hp.yml"
    hp.write_text(Path(common.HYPERPARAMS).read_text())
    args = json.loads((run / "args.json").read_text())
    args["hyperparams"] = str(hp)
    (run / "args.json").write_text(json.dumps(args))
    config = (run / "config.yml").read_text().replace(str(common.HYPERPARAMS), str(hp))
    (run / "config.yml").write_text(config)
    hp.write_text(hp.read_text().replace("    gae_lambda: 0.8\n", "    gae_lambda: 0.7\n", 1))
    with pytest.raises(checkpoint.ResumeError, match=r"hyperparams.gae_lambda: 0.8 -> 0.7"):
        run_main("train.py", "--resume", run)
    with pytest.raises(checkpoint.ResumeError, match="resume .* must be the folder of a run"):
        run_main("train.py", "--resume", tmp_path / "nowhere")
    with pytest.raises(checkpoint.ResumeError, match="run_dir .* must be left out or equal to resume"):
        run_main("train.py", "--resume", run, "--run-dir", tmp_path / "other")
    # flags that do not change what is trained may be given anew
    hp.write_text(hp.read_text().replace("    gae_lambda: 0.7\n", "    gae_lambda: 0.8\n", 1))
    ran = run_main("train.py", "--resume", run, "--torch-threads", "1", "--checkpoint-keep", "1", "--no-progress-bar")
    assert "from its checkpoint at 192 steps" in ran.stdout
    stats = json.loads((run / "train.json").read_text())
    assert stats["timesteps"] == 256 and stats["checkpoints"]["keep"] == 1


def test_checkpoint_round_trip_keeps_the_optimizer_and_prunes(tmp_path):
    """save_checkpoint / load_checkpoint by hand: weights, Adam's moments, the step count, VecNormalize
    statistics and the RNG states come back; only the newest ``keep`` folders stay; a half-written
    folder is never a checkpoint."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    env = VecNormalize(make_vec_env("CartPole-v1", n_envs=2, seed=0))
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(128)
    for _ in range(3):
        model.num_timesteps += 64
        saved = checkpoint.save_checkpoint(tmp_path, model, keep=2, extra={"stage": 3})
    assert [c.timesteps for c in checkpoint.list_checkpoints(tmp_path)] == [256, 320]
    (tmp_path / "checkpoints" / "step_000000000999").mkdir()  # no state.json: not a checkpoint
    (tmp_path / "checkpoints" / ".step_000000001000.tmp-0123abcd").mkdir()  # a save that a kill interrupted
    ck = checkpoint.latest_checkpoint(tmp_path)
    assert ck.path == saved.path and ck.extra == {"stage": 3} and ck.state["vecnormalize"]
    rng = torch.random.get_rng_state()
    torch.rand(5)
    env2 = checkpoint.load_vecnormalize(ck, make_vec_env("CartPole-v1", n_envs=2, seed=1))
    np.testing.assert_array_equal(env2.obs_rms.mean, env.obs_rms.mean)
    back = checkpoint.load_checkpoint(ck, PPO, env2)
    assert torch.equal(torch.random.get_rng_state(), rng)
    assert back.num_timesteps == 320
    a, b = model.policy.optimizer.state_dict()["state"], back.policy.optimizer.state_dict()["state"]
    assert a and a.keys() == b.keys()
    for k in a:
        assert torch.equal(a[k]["exp_avg"], b[k]["exp_avg"]) and torch.equal(a[k]["exp_avg_sq"], b[k]["exp_avg_sq"])
    checkpoint.remove_partial(tmp_path)
    assert not list((tmp_path / "checkpoints").glob(".step_*"))
    with pytest.raises(ValueError, match=r"keep \(current value: 0\) must be an integer >= 1"):
        checkpoint.save_checkpoint(tmp_path, model, keep=0)
    with pytest.raises(ValueError, match=r"freq \(current value: 0\) must be an integer >= 1"):
        checkpoint.CheckpointCallback(tmp_path, 0)
    assert checkpoint.differences({"a": 1, "b": {"c": 2}}, {"a": 1, "b": {"c": 3}, "d": 0}) == [
        "b.c: 2 -> 3", "d: '<unset>' -> 0"]


def test_a_replay_buffer_is_saved_cut_to_its_filled_slots(tmp_path):
    """A buffer filled to a tenth pickles about a tenth of its capacity, and loads back slot for slot."""
    from stable_baselines3 import SAC

    model = SAC("MlpPolicy", "Pendulum-v1", buffer_size=2000, learning_starts=10_000, seed=0, device="cpu",
                policy_kwargs={"net_arch": [16]})  # no gradient step: only the buffer matters here
    model.learn(200)
    buf = model.replay_buffer
    ck = checkpoint.save_checkpoint(tmp_path, model, replay_buffer=True, durable=False)
    rb = ck.state["replay_buffer"]
    assert rb["transitions"] == 200 and rb["capacity"] == 2000
    assert rb["file_bytes"] < 0.2 * rb["bytes"]  # 200 of 2,000 slots (and the pickle's header)
    back = checkpoint.load_checkpoint(ck, SAC, model.get_env())
    got = back.replay_buffer
    assert got.pos == buf.pos == 200 and not got.full and got.buffer_size == 2000
    for name in ("observations", "next_observations", "actions", "rewards", "dones", "timeouts"):
        a, b = getattr(buf, name), getattr(got, name)
        assert a.shape == b.shape and np.array_equal(a, b), name
    model.learn(2000, reset_num_timesteps=False)  # full: pickled whole
    ck = checkpoint.save_checkpoint(tmp_path, model, replay_buffer=True, durable=False)
    assert model.replay_buffer.full and ck.state["replay_buffer"]["file_bytes"] >= ck.state["replay_buffer"]["bytes"]
    back = checkpoint.load_checkpoint(ck, SAC, model.get_env())
    assert np.array_equal(back.replay_buffer.observations, model.replay_buffer.observations)


def test_the_goal_curriculum_goes_on_from_its_stage(tmp_path, run_main):
    """Resumed from a checkpoint in the middle of the curriculum, the run changes the cap at the same
    steps to the same values as the uninterrupted run, and ends with the same list of stages."""
    run = tmp_path / "run"
    run_main("train.py", "--env-id", "polyworld/NavigateMaze-v0", "--total-timesteps", 1024, "--n-envs", 4,
             "--run-dir", run, "--no-progress-bar", "--hp", "n_steps=32", "batch_size=64",
             "goal_curriculum={start: 3.0, stages: 4}", "--checkpoint-freq", 128, "--checkpoint-keep", 10)
    full = json.loads((run / "train.json").read_text())["goal_curriculum"]
    assert len(full) == 5 and full[-1][1] is None  # four growing caps over the first 512 steps, then none
    for ck in checkpoint.list_checkpoints(run):  # as if killed right after the checkpoint at 256 steps
        if ck.timesteps > 256:
            import shutil

            shutil.rmtree(ck.path)
    (run / "train.json").unlink()
    ck = checkpoint.latest_checkpoint(run)
    assert ck.timesteps == 256 and ck.extra["curriculum_stages"] == [s for s in full if s[0] <= 256]
    run_main("train.py", "--resume", run, "--no-progress-bar")
    stats = json.loads((run / "train.json").read_text())
    assert stats["goal_curriculum"] == full and stats["resumed_from"] == [256]
