"""A digest of every registered ID's rollouts: equal digests mean bit-for-bit equal trajectories.

For a change that must not alter what users see (a refactor, a speed-up), run it before
and after and compare the printed hashes.  Each ID is rolled out

* as a single env (``gym.make``), reset with seed 0, on seeded random actions, with a
  reset whenever an episode ends, and
* as the native vector env (``gym.make_vec(..., vectorization_mode="vector_entry_point")``)
  in each autoreset mode (``NEXT_STEP``, ``SAME_STEP``),

and every observation, reward, termination, truncation and numeric info entry (the final
observations and infos of ``SAME_STEP`` too) is fed to one SHA-256 per rollout, as raw bytes.

Run: ``.venv/bin/python bench/digest.py [--steps 600] [--envs 64] [--ids ID ...]``; prints a
line per rollout and a last line with the hash of them all.
"""

from __future__ import annotations

import argparse
import hashlib
import os

import numpy as np

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def _feed(h, value) -> None:
    """Feed a value's bytes to a hash: arrays by dtype, shape and bytes, dicts by sorted key."""
    if isinstance(value, dict):
        for key in sorted(value):
            h.update(str(key).encode())
            _feed(h, value[key])
    elif isinstance(value, (list, tuple)):
        for v in value:
            _feed(h, v)
    elif value is None:
        h.update(b"None")
    else:
        a = np.asarray(value)
        if a.dtype == object:
            for v in a.ravel():
                _feed(h, v)
            return
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(np.ascontiguousarray(a).tobytes())


def single(env_id: str, steps: int) -> str:
    import gymnasium as gym

    env = gym.make(env_id)
    h = hashlib.sha256()
    obs, info = env.reset(seed=0)
    env.action_space.seed(0)
    _feed(h, (obs, info))
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        _feed(h, (obs, r, term, trunc, info))
        if term or trunc:
            _feed(h, env.reset())
    env.close()
    return h.hexdigest()


def vector(env_id: str, steps: int, n_envs: int, mode) -> str:
    import gymnasium as gym

    envs = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", autoreset_mode=mode)
    h = hashlib.sha256()
    _feed(h, envs.reset(seed=0))
    envs.action_space.seed(0)
    for _ in range(steps):
        _feed(h, envs.step(envs.action_space.sample()))
    envs.close()
    return h.hexdigest()


def main() -> None:
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    import polyworld  # noqa: F401  (registers the IDs)

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--ids", nargs="*", default=None)
    args = ap.parse_args()
    ids = args.ids or sorted(k for k in gym.registry if k.startswith("polyworld/"))
    total = hashlib.sha256()
    for env_id in ids:
        rows = [("single", single(env_id, args.steps))]
        for mode in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            rows.append((f"vector {mode.name}", vector(env_id, args.steps, args.envs, mode)))
        for kind, digest in rows:
            print(f"{env_id:34s} {kind:20s} {digest}", flush=True)
            total.update(digest.encode())
    print(f"all {total.hexdigest()}")


if __name__ == "__main__":
    main()
