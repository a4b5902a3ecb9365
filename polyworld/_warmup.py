"""Compile the kernels of everyday use into polyworld's on-disk cache: ``python -m polyworld._warmup``.

A cold start (an empty cache, e.g. a fresh clone) compiles about 120 numba functions
before the first ``gym.make_vec`` steps.  The Makefile runs this once during the install,
as soon as the package and its own dependencies are in (on one core, while pip installs
the ``demo`` extra on the other), so that the install pays for it and the first
``gym.make_vec`` (and ``make demo``'s training, evaluation and planner calls) load
machine code from the cache.  The install waits for it to end: nothing compiles in the
background later.  It imports only what the first step installs: numpy, numba, gymnasium
and their dependencies (cffi, which numba imports when it is there, comes with pymunk),
and pyyaml, which numba imports when it is there too and which the Makefile therefore
installs in that first step.

Compiled: the vector environment's kernels (one build serves the calling thread alone
and the threads of :mod:`polyworld._team` alike), the single environment's reset and
step (float32 actions, as SB3 and ``action_space.sample()`` give), the task tables, the
planner's plan and a reset on a task of the caller's (``reset(options={"start": ...,
"goal": ...})``, as ``make demo``'s evaluation on held-out tasks does).  The image
observation's kernels (``observation_mode="image"``, a few seconds) compile on first use.
The cache is stamped with a hash of every source file, so
an edit anywhere makes the next use compile again, this script or not.
"""

from __future__ import annotations

import time


def main() -> float:
    """Compile (or load) the kernels above; returns the seconds it took."""
    import gymnasium as gym
    import numpy as np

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
    # a task of the caller's, as agents/evaluate.py passes its held-out tasks (reset options)
    base = env.unwrapped
    start, goal, _ = base.planner.sample_task(np.random.default_rng(0), min_distance=base.min_goal_distance)
    env.reset(seed=1, options={"start": start, "goal": goal})
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"polyworld kernels compiled or loaded in {main():.1f} s")
