"""Steps per second of polyworld/Navigate-v0 through gym.make, beside CartPole-v1.

Both environments are made with ``gym.make`` (so both carry the same wrappers:
TimeLimit, OrderEnforcing, PassiveEnvChecker) and stepped with random actions sampled
up front, resetting at episode ends; CartPole-v1 runs in the same process, its
repeats interleaved with the others' (best of each), so the ratio is what to compare
across machines.  Navigate-v0 is the cluttered layout
(12 obstacles + 4 walls) with k = 8 nearest obstacles; NavigateLidar-v0 adds 32
exact lidar rays.

Run: ``.venv/bin/python bench/envs.py [--steps N] [--repeats R]``.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym

import polyworld  # noqa: F401  (registers the IDs)


def make_runner(env_id: str, n_steps: int, seed: int = 0, **kwargs):
    """A callable that runs ``n_steps`` random steps (resets included) and returns steps/s."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(n_steps)]
    for a in actions[:200]:  # warm-up: compile, fill caches
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()

    def run() -> float:
        env.reset(seed=seed)
        t0 = time.perf_counter()
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        return n_steps / (time.perf_counter() - t0)

    return run


def interleaved_best(runners: dict, repeats: int) -> dict:
    """Best steps/s of each runner over ``repeats`` rounds, run round-robin so that the
    load of a shared machine hits all of them alike."""
    best = {k: 0.0 for k in runners}
    for _ in range(repeats):
        for k, run in runners.items():
            best[k] = max(best[k], run())
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    ids = ("CartPole-v1", "polyworld/Navigate-v0", "polyworld/NavigateLidar-v0")
    best = interleaved_best({i: make_runner(i, args.steps) for i in ids}, args.repeats)
    cart = best["CartPole-v1"]
    rows = [(i, best[i], best[i] / cart) for i in ids]
    print(f"{'environment':32s} {'steps/s':>10s} {'us/step':>9s} {'x CartPole':>11s}")
    for name, sps, ratio in rows:
        print(f"{name:32s} {sps:10.0f} {1e6 / sps:9.2f} {ratio:11.2f}")
    nav = rows[1][2]
    lidar = rows[2][2]
    print(f"\nNavigate-v0 runs at {nav:.2f} x CartPole-v1's rate (goal: >= 0.5).")
    print(f"NavigateLidar-v0 (32 rays, culled through a uniform grid over the world's edges) runs at "
          f"{lidar:.2f} x CartPole-v1's rate (goal: >= 1.0).")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cpus (absolute rates are noisy under load; "
          "compare the ratios)")


if __name__ == "__main__":
    main()
