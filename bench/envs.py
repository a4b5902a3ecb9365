"""Steps per second of polyworld/Navigate-v0 through gym.make, beside CartPole-v1.

Both environments are made with ``gym.make`` (so both carry the same wrappers:
TimeLimit, OrderEnforcing, PassiveEnvChecker) and stepped with random actions sampled
up front, resetting at episode ends; CartPole-v1 runs in the same process, so the
ratio is what to compare across machines.  Navigate-v0 is the cluttered layout
(12 obstacles + 4 walls) with k = 8 nearest obstacles.

Run: ``.venv/bin/python bench/envs.py [--steps N] [--repeats R]``.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import polyworld  # noqa: F401  (registers the IDs)


def steps_per_second(env_id: str, n_steps: int, repeats: int, seed: int = 0, **kwargs) -> tuple[float, dict]:
    """Best of ``repeats`` runs of ``n_steps`` random steps (resets included)."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(n_steps)]
    for a in actions[:200]:  # warm-up: compile, fill caches
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    best = 0.0
    episodes = 0
    for _ in range(repeats):
        env.reset(seed=seed)
        t0 = time.perf_counter()
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
                episodes += 1
        dt = time.perf_counter() - t0
        best = max(best, n_steps / dt)
    env.close()
    return best, {"episodes": episodes}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    rows = []
    cart, _ = steps_per_second("CartPole-v1", args.steps, args.repeats)
    rows.append(("CartPole-v1", cart, 1.0))
    for env_id in ("polyworld/Navigate-v0", "polyworld/NavigateLidar-v0"):
        sps, _ = steps_per_second(env_id, args.steps, args.repeats)
        rows.append((env_id, sps, sps / cart))
    # step time without resets, Navigate-v0 only (resets sample tasks through the planner)
    print(f"{'environment':32s} {'steps/s':>10s} {'us/step':>9s} {'x CartPole':>11s}")
    for name, sps, ratio in rows:
        print(f"{name:32s} {sps:10.0f} {1e6 / sps:9.2f} {ratio:11.2f}")
    nav = rows[1][2]
    print(f"\nNavigate-v0 runs at {nav:.2f} x CartPole-v1's rate (goal: >= 0.5).")


if __name__ == "__main__":
    main()
