"""agents/rllib_train.py on one machine: the Dict-observation ID through FlattenObservations, and a restore.

Ray starts for the run (on 127.0.0.1); with ``--num-env-runners 0`` the driver's own
EnvRunner samples, so its vector env is the one reported in ``runners.json``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("ray")

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "agents" / "rllib_train.py"
SMALL = ["--hyperparams", "train_batch_size_per_learner=256", "minibatch_size=128", "num_epochs=1"]


def run(*args, timeout=300):
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    r = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, env=env, timeout=timeout,
                       cwd=REPO)  # fmt: skip
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return r


def test_goal_conditioned_dict_observations_are_flattened_then_restored(tmp_path):
    run_dir = tmp_path / "goal"
    r = run("--env-id", "polyworld/NavigateGoal-v0", "--num-env-runners", "0", "--num-envs-per-env-runner", "4",
            "--iterations", "1", "--eval-episodes", "2", "--run-dir", str(run_dir), "--num-cpus", "1", *SMALL)  # fmt: skip
    assert "iter   1/1" in r.stdout
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["env_id"] == "polyworld:polyworld/NavigateGoal-v0"  # the bare ID got its module prefix
    assert summary["dict_obs"] is True
    (runner,) = summary["runners"]
    assert runner["env_class"] == "polyworld.envs.vector.NavigateVectorEnv" and runner["num_envs"] == 4
    assert summary["eval"]["n_episodes"] == 2 and summary["eval"]["success_rate"] is not None
    # continue from the checkpoint (iteration 1) to 2 iterations in all
    run2 = tmp_path / "goal2"
    r2 = run("--env-id", "polyworld:polyworld/NavigateGoal-v0", "--num-env-runners", "0", "--num-envs-per-env-runner", "4",
             "--iterations", "2", "--eval-episodes", "0", "--run-dir", str(run2), "--num-cpus", "1",
             "--restore", str(run_dir), *SMALL)  # fmt: skip
    assert "iter   2/2" in r2.stdout and "iter   1/2" not in r2.stdout
    s2 = json.loads((run2 / "summary.json").read_text())
    assert s2["env_steps"] > summary["env_steps"]  # the restored counters go on
    assert s2["restored_from"]["iteration"] == 1
    rows = (run2 / "progress.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows] == ["iteration", "1", "2"]  # the first run's row, then the new one
    assert rows[1] == (run_dir / "progress.csv").read_text().splitlines()[1]


def test_a_killed_run_continues_from_its_last_checkpoint(tmp_path):
    """SIGKILL after iteration 3 (checkpoints every 2 iterations): --restore RUN_DIR goes on from
    iteration 2's checkpoint to the 4 iterations asked for, progress.csv without a gap or a duplicate."""
    import signal

    run_dir = tmp_path / "nav"
    args = ["--env-id", "polyworld/Navigate-v0", "--num-env-runners", "0", "--num-envs-per-env-runner", "4",
            "--iterations", "4", "--checkpoint-freq", "2", "--eval-episodes", "0", "--run-dir", str(run_dir),
            "--num-cpus", "1", *SMALL]  # fmt: skip
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    proc = subprocess.Popen([sys.executable, str(SCRIPT), *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=env, cwd=REPO, start_new_session=True)  # fmt: skip
    out = []
    try:
        for line in proc.stdout:
            out.append(line)
            if line.startswith("iter   3/4"):
                os.killpg(proc.pid, signal.SIGKILL)  # the driver and the Ray processes it started
                break
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, "".join(out)
    state = json.loads((run_dir / "checkpoint" / "polyworld_state.json").read_text())
    assert state["iteration"] == 2
    r = run(*args, "--restore", str(run_dir))
    assert "restored" in r.stdout and "iter   3/4" in r.stdout and "iter   2/4" not in r.stdout
    rows = (run_dir / "progress.csv").read_text().splitlines()
    assert [x.split(",")[0] for x in rows] == ["iteration", "1", "2", "3", "4"]
    steps = [int(x.split(",")[1]) for x in rows[1:]]
    assert steps == sorted(steps) and len(set(steps)) == 4
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["restored_from"]["iteration"] == 2 and summary["env_steps"] == steps[-1]
    assert json.loads((run_dir / "checkpoint" / "polyworld_state.json").read_text())["iteration"] == 4
