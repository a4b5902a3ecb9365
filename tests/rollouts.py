"""Rollout helpers shared by the vector-env tests: a native vector env against single envs, step by step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

import polyworld  # noqa: F401  (registers the IDs)
from polyworld.envs.vector import INFO_KEYS


def make_vec(env_id, n, **kw):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)


def same_obs(a, b):
    if isinstance(a, dict):
        return set(a) == set(b) and all(np.array_equal(a[k], b[k]) for k in a)
    return np.array_equal(a, b)


def same_infos(a, b):
    """Equal info dicts of a vector step (nested dicts, arrays of numbers or of objects, the final infos)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and set(a) == set(b) and all(same_infos(a[k], b[k]) for k in a)
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype == object:
        return a.shape == b.shape and all(same_infos(x, y) for x, y in zip(a.ravel(), b.ravel()))
    return np.array_equal(a, b, equal_nan=a.dtype.kind == "f")


def obs_row(obs, i):
    if isinstance(obs, dict):
        return {k: v[i] for k, v in obs.items()}
    return obs[i]


def check_same(t, i, vo, vr, vte, vtr, vinfo, o, r, te, tr, info):
    where = f"step {t}, env {i}"
    assert same_obs(obs_row(vo, i), o), where
    assert vr[i] == r, (where, vr[i], r)
    assert bool(vte[i]) == te and bool(vtr[i]) == tr, where
    for k in INFO_KEYS:
        if k not in info:  # shortest_path_length of a drawn task: not computed, masked out
            assert k == "shortest_path_length" and not vinfo["_" + k][i], (where, k)
            continue
        assert vinfo[k][i] == info[k], (where, k, vinfo[k][i], info[k])
        assert vinfo["_" + k][i]


def lockstep(a, b, seed, steps, action_seed):
    """Reset envs ``a`` and ``b`` (single or vector) with ``seed`` (their first observations equal), then step
    both with the same actions (``a``'s action space seeded ``action_seed``): yields ``(t, a's step, b's step)``."""
    oa, _ = a.reset(seed=seed)
    ob, _ = b.reset(seed=seed)
    assert same_obs(oa, ob)
    a.action_space.seed(action_seed)
    for t in range(steps):
        act = a.action_space.sample()
        yield t, a.step(act), b.step(act)


def run_equivalence(env_id, n=4, steps=1000, seed=3, mode=AutoresetMode.NEXT_STEP, check=None, **kw):
    """Step a vector env and n single envs side by side; return the counts of (terminations, truncations).

    ``check(t, i, venv, env, info)``, when given, runs after each comparison of env ``i`` at step ``t``.
    """
    venv = make_vec(env_id, n, autoreset_mode=mode, **kw)
    singles = [gym.make(env_id, **kw) for _ in range(n)]
    vo, vinfo = venv.reset(seed=seed)
    for i, e in enumerate(singles):
        o, info = e.reset(seed=seed + i)
        check_same(-1, i, vo, np.zeros(n), np.zeros(n, bool), np.zeros(n, bool), vinfo, o, 0.0, False, False, info)
    venv.action_space.seed(seed)
    done = [False] * n
    counts = [0, 0]
    for t in range(steps):
        actions = venv.action_space.sample()
        vo, vr, vte, vtr, vinfo = venv.step(actions)
        for i, e in enumerate(singles):
            if mode is AutoresetMode.NEXT_STEP and done[i]:
                o, info = e.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, info = e.step(actions[i])
                counts[0] += te
                counts[1] += tr and not te
                if mode is AutoresetMode.SAME_STEP and (te or tr):
                    assert vinfo["_final_obs"][i] and vinfo["_final_info"][i]
                    assert same_obs(obs_row(vinfo["final_obs"], i), o), (t, i)
                    for k in INFO_KEYS:
                        fi = vinfo["final_info"]
                        assert fi["_" + k][i] == (k in info), (t, i, k)
                        assert k not in info or fi[k][i] == info[k], (t, i, k)
                    o, info = e.reset()
                elif mode is AutoresetMode.SAME_STEP:
                    assert not vinfo["_final_obs"][i]
            check_same(t, i, vo, vr, vte, vtr, vinfo, o, r, te, tr, info)
            if check is not None:
                check(t, i, venv, e, info)
            done[i] = te or tr
    venv.close()
    return counts


# ----------------------------------------------------------------------------- equivalence
