"""A digest of every registered ID's rollouts: one SHA-256 per (ID, env kind, autoreset mode).

Runs each registered ID (static worlds, moving obstacles, level families) for a fixed
number of steps with fixed seeds and fixed pseudo-random actions, as a single
environment (``gym.make``, reset on termination or truncation) and as the native vector
environment (``gym.make_vec``, 4 environments) in both autoreset modes, and the
multi-robot environments the same way (``polyworld.multi.parallel_env``, reset when
every robot has ended, and ``polyworld.multi.vector_env`` in both modes); it hashes the
bytes of every observation, reward, flag and info (nested dicts by sorted key).  Two
checkouts that print the same digests step their environments bit for bit alike: run
it before and after a refactor.

    python bench/digest.py                 # print the table
    python bench/digest.py --out a.json    # and save it; --check a.json compares with a saved one
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

import polyworld  # noqa: F401  (registers the IDs)
from polyworld._registration import DYNAMIC_IDS, ENV_IDS, LEVEL_IDS

#: extra configurations beside the registered ones: the image observation, whose arrays the scene build makes too,
#: and a level split small enough that episodes come back to cached levels
EXTRA = {
    "polyworld/Navigate-v0+image": ("polyworld/Navigate-v0", {"observation_mode": "image+vector", "image_size": 16}),
    "polyworld/NavigateMazes-v0+num_levels=3": ("polyworld/NavigateMazes-v0", {"num_levels": 3}),
}

#: multi-robot configurations: name -> keyword arguments of parallel_env and vector_env
MULTI = {
    "multi": {},
    "multi+unicycle": {"dynamics": "unicycle", "num_robots": 3},
    "multi+swap": {"task": "swap", "terminate_on_collision": True, "max_steps": 120},
}


def _feed(h, x) -> None:
    """Hash ``x``: arrays by dtype, shape and bytes; dicts by sorted key; scalars by repr of their array."""
    if isinstance(x, dict):
        for k in sorted(x):
            h.update(str(k).encode())
            _feed(h, x[k])
    elif isinstance(x, (list, tuple)):
        for v in x:
            _feed(h, v)
    else:
        a = np.asarray(x)
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(np.ascontiguousarray(a).tobytes())


def _actions(space, rng, n=None):
    if isinstance(space, gym.spaces.Discrete):
        return rng.integers(0, space.n, size=n) if n else int(rng.integers(0, space.n))
    shape = space.shape if n is None else (n,) + space.shape
    return rng.uniform(-1.0, 1.0, size=shape).astype(np.float32)


def single_digest(env_id, kwargs, steps, seed=0) -> str:
    env = gym.make(env_id, **kwargs)
    rng = np.random.default_rng(seed)
    h = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    _feed(h, (obs, info))
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(_actions(env.action_space, rng))
        _feed(h, (obs, r, term, trunc, info))
        if term or trunc:
            obs, info = env.reset()
            _feed(h, (obs, info))
    env.close()
    return h.hexdigest()


def vector_digest(env_id, kwargs, steps, mode, num_envs=4, seed=0) -> str:
    envs = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kwargs)
    rng = np.random.default_rng(seed)
    h = hashlib.sha256()
    obs, info = envs.reset(seed=seed)
    _feed(h, (obs, info))
    for _ in range(steps):
        out = envs.step(_actions(envs.single_action_space, rng, num_envs))
        _feed(h, out)
    envs.close()
    return h.hexdigest()


def multi_digest(kwargs, steps, seed=0) -> str:
    """The ParallelEnv's rollout: every running agent acts; a new episode once no agent runs."""
    import polyworld.multi

    env = polyworld.multi.parallel_env(**kwargs)
    rng = np.random.default_rng(seed)
    h = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    _feed(h, (obs, info, env.robot_polygons()))
    for _ in range(steps):
        out = env.step({a: _actions(env.action_space(a), rng) for a in env.agents})
        _feed(h, out + (env.robot_polygons(),))
        if not env.agents:
            _feed(h, env.reset())
    env.close()
    return h.hexdigest()


def multi_vector_digest(kwargs, steps, mode, num_envs=4, seed=0) -> str:
    import polyworld.multi

    envs = polyworld.multi.vector_env(num_envs=num_envs, autoreset_mode=mode, **kwargs)
    rng = np.random.default_rng(seed)
    h = hashlib.sha256()
    _feed(h, envs.reset(seed=seed))
    for _ in range(steps):
        _feed(h, envs.step(rng.uniform(-1.0, 1.0, size=envs.action_space.shape).astype(np.float32)))
        _feed(h, [envs.robot_polygons(i) for i in range(num_envs)])
    envs.close()
    return h.hexdigest()


def _row(table, name) -> None:
    print(f"{name:40s} {table[name + ' single'][:16]} {table[name + ' vector NEXT_STEP'][:16]} "
          f"{table[name + ' vector SAME_STEP'][:16]}", flush=True)  # fmt: skip


def digests(steps: int) -> dict:
    table = {}
    configs = {i: (i, {}) for i in ENV_IDS + DYNAMIC_IDS + LEVEL_IDS}
    configs.update(EXTRA)
    modes = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
    for name, (env_id, kwargs) in configs.items():
        table[f"{name} single"] = single_digest(env_id, kwargs, steps)
        for mode in modes:
            table[f"{name} vector {mode.name}"] = vector_digest(env_id, kwargs, steps, mode)
        _row(table, name)
    for name, kwargs in MULTI.items():
        table[f"{name} single"] = multi_digest(kwargs, steps)
        for mode in modes:
            table[f"{name} vector {mode.name}"] = multi_vector_digest(kwargs, steps, mode)
        _row(table, name)
    return table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=600, help="steps per rollout")
    ap.add_argument("--out", help="save the digests to this JSON file")
    ap.add_argument("--check", help="compare with the digests of this JSON file; exit 1 on any difference")
    a = ap.parse_args(argv)
    table = digests(a.steps)
    if a.out:
        with open(a.out, "w") as f:
            json.dump(table, f, indent=1, sort_keys=True)
    if a.check:
        with open(a.check) as f:
            ref = json.load(f)
        bad = sorted(k for k in set(ref) | set(table) if ref.get(k) != table.get(k))
        print(f"{len(table) - len(bad)} of {len(table)} digests equal" + (f"; differ: {bad}" if bad else ""))
        return 1 if bad else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
