"""Compile the kernels of everyday use into polyworld's on-disk cache: ``python -m polyworld._warmup``.

A cold start (an empty cache, e.g. a fresh clone) compiles about 120 numba functions
before the first ``gym.make_vec`` steps.  The Makefile runs this once right after
installing, so that the install pays for it and the first ``gym.make_vec`` (and ``make
demo``'s training, evaluation and planner calls) load machine code from the cache.
It runs in the foreground and ends: nothing compiles in the background later.

Compiled: the vector environment's serial kernels (``parallel=False``, what
``agents/train.py`` uses, and every ``gym.make_vec`` under ``PARALLEL_MIN_ENVS``
environments), the single environment's reset and step (float32 actions, as SB3 and
``action_space.sample()`` give), the image observation's kernels (single and serial
vector env), the task tables and the planner's plan.  The threaded
build of the vector kernels compiles on first use (``num_envs >= PARALLEL_MIN_ENVS``
without ``parallel=False``).  The cache is stamped with a hash of every source file, so
an edit anywhere makes the next use compile again, this script or not.
"""

from __future__ import annotations

import time


def main() -> float:
    """Compile (or load) the kernels above; returns the seconds it took."""
    import gymnasium as gym

    import polyworld  # noqa: F401  (registers the IDs)

    t0 = time.perf_counter()
    envs = gym.make_vec("polyworld/Navigate-v0", num_envs=2, parallel=False)
    envs.reset(seed=0)
    envs.step(envs.action_space.sample())
    env = gym.make("polyworld/Navigate-v0")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.unwrapped.expert_action()
    env.unwrapped.shortest_path_length()
    # the image observation's kernels (observation_mode="image"): single and serial vector env
    env = gym.make("polyworld/Navigate-v0", observation_mode="image")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    envs = gym.make_vec("polyworld/Navigate-v0", num_envs=2, parallel=False, observation_mode="image")
    envs.reset(seed=0)
    envs.step(envs.action_space.sample())
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"polyworld kernels compiled or loaded in {main():.1f} s")
