"""Robot-steps per second of polyworld.multi.vector_env beside parallel_env and the single-robot vector env, one run.

Rows, all with uniform random actions sampled up front, resetting as each environment
says, interleaved round-robin (best of ``--repeats``) so that the load of the shared
machine hits them alike:

* ``vector_env N=1024 K=4`` (the default of ``--envs`` and ``--robots``): the
  cluttered layout (12 obstacles + 4 walls), random tasks, k = 4 obstacles and 3 robots
  sensed; robot-steps/s counts the robots that ran in each step (``infos["stepped"]``),
  so parked robots and NEXT_STEP's reset steps count nothing.  On the thread team
  (``parallel=True``) and on the calling thread alone (``serial``); the swap task
  (empty world) too.
* ``parallel_env K=4``: the PettingZoo ParallelEnv on the same layout and arguments,
  the robots still running each step.
* ``Navigate-v0 vector N=4096``: the single-robot vector env (``gym.make_vec``), its
  env-steps/s (one robot each): the rate per robot of the batched single-robot path.

Ratios are printed against ``parallel_env`` and the single-robot vector env measured
in the same run; the goal line is ``vector_env`` at N = 1024, K = 4 >= 1,000,000
robot-steps/s on this project's 2 cores.

Run: ``.venv/bin/python bench/multi.py [--envs N] [--robots K] [--steps S] [--repeats R]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import polyworld  # noqa: F401  (registers the IDs)
import polyworld.multi

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "agents"))
from common import interleaved_best  # noqa: E402  (agents/common.py: the round-robin best of the runners)


def make_vector_runner(num_envs: int, num_robots: int, n_steps: int, seed: int = 0, **kwargs):
    """A callable that runs ``n_steps`` random steps of ``vector_env`` and returns robot-steps/s (robots that ran)."""
    venv = polyworld.multi.vector_env(num_envs=num_envs, num_robots=num_robots, **kwargs)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, (8,) + venv.action_space.shape).astype(np.float32)
    venv.reset(seed=seed)
    for t in range(20):  # warm-up: compile, fill caches, wake the team
        venv.step(actions[t % 8])

    def run() -> float:
        venv.reset(seed=seed)
        robot_steps = 0
        t0 = time.perf_counter()
        for t in range(n_steps):
            _, _, _, _, infos = venv.step(actions[t % 8])
            robot_steps += int(np.count_nonzero(infos["stepped"]))
        return robot_steps / (time.perf_counter() - t0)

    return run


def make_parallel_runner(num_robots: int, n_steps: int, seed: int = 0, warmup: int = 50, **kwargs):
    """A callable that runs ``n_steps`` random steps of ``parallel_env`` and returns robot-steps/s (robots running),
    after ``warmup`` steps (compile, fill caches)."""
    env = polyworld.multi.parallel_env(num_robots=num_robots, **kwargs)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, (n_steps, num_robots, 3)).astype(np.float32)
    names = env.possible_agents
    env.reset(seed=seed)
    for A in actions[:warmup]:
        if not env.agents:
            env.reset()
        env.step({a: A[k] for k, a in enumerate(names) if a in env.agents})

    def run() -> float:
        env.reset(seed=seed)
        robot_steps = 0
        t0 = time.perf_counter()
        for A in actions:
            if not env.agents:
                env.reset()
            robot_steps += len(env.agents)
            env.step({a: A[k] for k, a in enumerate(names) if a in env.agents})
        return robot_steps / (time.perf_counter() - t0)

    return run


def make_single_vector_runner(num_envs: int, n_steps: int, seed: int = 0):
    """A callable that runs ``n_steps`` random steps of the single-robot vector env and returns env-steps/s."""
    envs = gym.make_vec("polyworld/Navigate-v0", num_envs=num_envs)
    envs.action_space.seed(seed)
    actions = [envs.action_space.sample() for _ in range(8)]
    envs.reset(seed=seed)
    for t in range(20):
        envs.step(actions[t % 8])

    def run() -> float:
        envs.reset(seed=seed)
        t0 = time.perf_counter()
        for t in range(n_steps):
            envs.step(actions[t % 8])
        return num_envs * n_steps / (time.perf_counter() - t0)

    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=1024, help="N of vector_env")
    ap.add_argument("--robots", type=int, default=4, help="K of vector_env and parallel_env")
    ap.add_argument("--steps", type=int, default=300, help="steps of vector_env per repeat (parallel_env: 20 x as many)")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    N, K = args.envs, args.robots
    kw = dict(world="cluttered")
    vec = f"vector_env N={N} K={K}"
    runners = {
        vec: make_vector_runner(N, K, args.steps, parallel=True, **kw),
        f"{vec} serial": make_vector_runner(N, K, args.steps, parallel=False, **kw),
        f"{vec} swap": make_vector_runner(N, K, args.steps, task="swap", max_steps=200),
        f"parallel_env K={K}": make_parallel_runner(K, 20 * args.steps, **kw),
        "Navigate-v0 vector N=4096": make_single_vector_runner(4096, max(1, args.steps // 2)),
    }
    best = interleaved_best(runners, args.repeats)
    par = best[f"parallel_env K={K}"]
    single = best["Navigate-v0 vector N=4096"]
    print(f"{'environment':34s} {'robot-steps/s':>14s} {'x parallel_env':>15s} {'x 1-robot vector':>17s}")
    for name, r in best.items():
        print(f"{name:34s} {r:14.0f} {r / par:15.2f} {r / single:17.2f}")
    r = best[vec]
    print(f"\nvector_env at N = {N}, K = {K}: {r:,.0f} robot-steps/s (goal: >= 1,000,000), {r / par:.1f} x parallel_env's, "
          f"{r / single:.2f} x the single-robot vector env's env-steps/s; thread team {r / best[f'{vec} serial']:.2f} x serial.")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cpus (absolute rates are noisy under load; "
          "compare the ratios)")


if __name__ == "__main__":
    main()
