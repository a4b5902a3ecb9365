"""RLlib PPO learns polyworld/Navigate-v0: held-out success of at least 0.9 (slow).

Budget: ``agents/rllib_train.py`` with its tuned entry of ``agents/hyperparams.yml``
(``rllib_ppo: polyworld/Navigate-v0``): one EnvRunner stepping a NavigateVectorEnv of
64 environments, 40 iterations of 8,192 steps (327,680 env-steps, about 60 s of
training at about 5,000 env-steps/s on this project's 2-core machine, about 95 s for the
whole run: Ray start, runner and task pool, training, 100 evaluation episodes). The
subprocess is given 600 s.

Evaluation is ``agents/evaluate.py``'s, on 100 held-out tasks that the planner draws
(``fresh_task(seed = 10_000 + i)``), not on the environment's task pool that training
resets draw from. Measured: 0.95 success, SPL 0.74, 1 episode of 100 with a collision.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("ray")

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "agents" / "rllib_train.py"
TARGET_SUCCESS = 0.9
BUDGET_S = 600


@pytest.mark.slow
def test_ppo_reaches_the_target_on_held_out_tasks(tmp_path):
    run_dir = tmp_path / "run"
    env = {k: v for k, v in __import__("os").environ.items() if k != "RAY_ADDRESS"}
    cmd = [sys.executable, str(SCRIPT), "--env-id", "polyworld:polyworld/Navigate-v0", "--num-env-runners", "1",
           "--eval-episodes", "100", "--eval-tasks", "fresh", "--seed", "0", "--run-dir", str(run_dir)]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=BUDGET_S, cwd=REPO)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    summary = json.loads((run_dir / "summary.json").read_text())
    ev = summary["eval"]
    print(f"held-out success {ev['success_rate']:.2f}, SPL {ev['spl']:.3f}, collision rate {ev['collision_rate']:.2f}, "
          f"{summary['env_steps']} env-steps in {summary['train_s']} s (wall {summary['wall_s']} s)")  # fmt: skip
    # 40 iterations of a train batch of 8,192: RLlib's sampled count per iteration varies
    # about the batch (on one host: 320,807 and 329,031 in all for this code, 320,807 for
    # the code of a session before), so the floor leaves it 10%
    assert summary["iterations"] == 40 and summary["env_steps"] >= 0.9 * 40 * 8192
    assert ev["n_episodes"] == 100
    assert ev["success_rate"] >= TARGET_SUCCESS, ev
