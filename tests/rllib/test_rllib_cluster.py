"""RLlib PPO on a two-node Ray cluster (127.0.0.1): an EnvRunner on each node, each stepping a NavigateVectorEnv.

The driver is ``agents/rllib_train.py`` in a subprocess that joins the cluster through
``RAY_ADDRESS`` (the ``ray_cluster`` fixture of ``conftest.py`` starts and tears down
the cluster, with an auth token of its own in its temporary folder); it trains 2
iterations and writes ``runners.json``, what each runner ran.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("ray")

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "agents" / "rllib_train.py"
N_ENVS = 8


def test_two_nodes_each_run_a_runner_stepping_the_native_vector_env(ray_cluster, tmp_path):
    run_dir = tmp_path / "run"
    env = dict(ray_cluster["env"], RAY_ADDRESS=ray_cluster["address"])
    cmd = [sys.executable, str(SCRIPT), "--env-id", "polyworld:polyworld/Navigate-v0", "--num-env-runners", "2",
           "--num-envs-per-env-runner", str(N_ENVS), "--iterations", "2", "--eval-episodes", "2", "--seed", "3",
           "--run-dir", str(run_dir),
           "--hyperparams", "train_batch_size_per_learner=512", "minibatch_size=128", "num_epochs=1"]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=420, cwd=REPO)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "iter   2/2" in r.stdout

    summary = json.loads((run_dir / "summary.json").read_text())
    cache = Path(summary["numba_cache_dir"])
    assert summary["nodes"] == 2 and summary["address"] == ray_cluster["address"]
    runners = json.loads((run_dir / "runners.json").read_text())
    assert len(runners) == 2
    assert len({x["node_id"] for x in runners}) == 2, runners  # one runner per node (1 CPU each)
    for x in runners:
        assert x["env_class"] == "polyworld.envs.vector.NavigateVectorEnv"
        assert x["num_envs"] == N_ENVS and x["seed_stride"] == N_ENVS
        assert x["env_steps_sampled"] > 0
        assert x["numba_cache_dir"] == str(cache)
    # RLlib seeds runner k with seed + k; with the stride no two environments share a seed
    seeds = [x["runner_seed"] * x["seed_stride"] + i for x in runners for i in range(x["num_envs"])]
    assert len(set(seeds)) == len(seeds) == 2 * N_ENVS
    # the workers of this machine share polyworld's own cache (here: beside the checkout's sources)
    assert cache.is_relative_to(REPO) and any(cache.glob("*.nbi"))

    # the cluster and its driver authenticated with the cluster's own token, in its temporary folder
    token = Path(ray_cluster["token_path"])
    assert token.parent != Path.home() / ".ray" and len(token.read_text().strip()) == 64
    assert not (Path(ray_cluster["home"]) / ".ray" / "auth_token").exists()  # no fallback on a home token

    rows = list(csv.DictReader(open(run_dir / "progress.csv")))
    assert [int(row["iteration"]) for row in rows] == [1, 2]
    assert int(rows[-1]["env_steps"]) >= 2 * 512
    assert (run_dir / "checkpoint").is_dir()
    ev = json.loads((run_dir / "eval.json").read_text())
    assert ev["tasks"] == "fresh" and ev["policies"]["rllib_ppo"]["n_episodes"] == 2
    for key in ("success_rate", "spl", "collision_rate", "mean_collisions"):
        assert key in ev["policies"]["rllib_ppo"]
