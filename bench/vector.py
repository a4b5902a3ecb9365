"""Env-steps per second of polyworld's native vector environment beside its peers, in one run.

For N = 1, 64, 1024 and 4096 environments of ``polyworld/Navigate-v0``:

* ``gym.make_vec(..., vectorization_mode="vector_entry_point")``: NavigateVectorEnv,
  one numba kernel call per step (over numba's threads from
  ``polyworld.envs.vector.PARALLEL_MIN_ENVS`` environments on, the serial build below);
* ``gym.vector.SyncVectorEnv`` of the single environment (N = 1 and 64 only: it is a
  Python loop over environments);
* CartPole's native vector environment (``gym.make_vec("CartPole-v1", ...,
  vectorization_mode="vector_entry_point")``), NumPy vectorized: the cheapest
  physics there is, a ceiling for the per-step Python overhead.

Actions are random and drawn before timing; each measurement runs for about
``SECONDS`` seconds after a warm-up (numba compilation excluded).  Prints env-steps
per second and the ratios (and the time per env-step and thread, with the load
average: another process on the machine shows there first); the run takes about a minute.  Numba uses
``numba.get_num_threads()`` threads (set ``NUMBA_NUM_THREADS`` to change it).

Run: ``.venv/bin/python bench/vector.py``.  ``--threading-layers workqueue omp`` instead
measures N = 64 and 4096 on numba's threads (``parallel=True``) under each threading
layer, one fresh process per layer (the layer is process-wide and fixed at the first
parallel launch): the figure behind the vector environment's default layer,
``workqueue`` (polyworld.envs.vector.THREADING_LAYER).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import gymnasium as gym  # noqa: E402
import numba  # noqa: E402
import numpy as np  # noqa: E402

import polyworld  # noqa: E402,F401  (registers the IDs)

ENV_ID = "polyworld/Navigate-v0"
SIZES = (1, 64, 1024, 4096)
SYNC_SIZES = (1, 64)
SECONDS = 2.0
N_ACTIONS = 64  # distinct random action batches, cycled


def _rate(envs, n_envs, seconds=SECONDS, seed=0):
    """Env-steps per second of ``envs.step`` with random actions (after a warm-up)."""
    envs.reset(seed=seed)
    space = envs.action_space
    space.seed(seed)
    actions = [space.sample() for _ in range(N_ACTIONS)]
    for a in actions[:3]:
        envs.step(a)
    steps = 0
    t0 = time.perf_counter()
    t = t0
    while t - t0 < seconds or steps < 5:
        envs.step(actions[steps % N_ACTIONS])
        steps += 1
        if steps % 8 == 0:
            t = time.perf_counter()
    t = time.perf_counter()
    return n_envs * steps / (t - t0)


def main():
    t = time.perf_counter()
    for parallel in (False, True):  # both builds of the kernels
        warm = gym.make_vec(ENV_ID, num_envs=64, vectorization_mode="vector_entry_point", parallel=parallel)
        warm.reset(seed=0)
        warm.step(warm.action_space.sample())
    print(f"first make_vec + reset + step (planner, task pool, compilation): {time.perf_counter() - t:.1f} s")
    print(
        f"numba threads: {numba.get_num_threads()}, threading layer: {numba.threading_layer()}, "
        f"cpu count: {os.cpu_count()}, load average: {os.getloadavg()[0]:.1f}"
    )
    rows = []
    for n in SIZES:
        pw_full = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point")
        r_vec = _rate(pw_full, n)
        pw_min = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", full_info=False)
        r_min = _rate(pw_min, n)
        cp = gym.make_vec("CartPole-v1", num_envs=n, vectorization_mode="vector_entry_point")
        r_cp = _rate(cp, n)
        r_sync = float("nan")
        if n in SYNC_SIZES:
            sync = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="sync")
            r_sync = _rate(sync, n)
            sync.close()
        rows.append((n, r_vec, r_min, r_sync, r_cp))
        print(
            f"N={n:5d}  polyworld vector {r_vec:12,.0f}/s  (no infos {r_min:12,.0f}/s)  "
            f"SyncVectorEnv {r_sync:10,.0f}/s  CartPole vector {r_cp:12,.0f}/s  "
            f"({1e9 * numba.get_num_threads() / r_vec:,.0f} ns per env-step and thread; "
            f"load average {os.getloadavg()[0]:.1f})",
            flush=True,
        )
    print()
    print("| N | polyworld vector (env-steps/s) | no infos | SyncVectorEnv of NavigateEnv | vector / sync | CartPole vector | polyworld / CartPole |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for n, r_vec, r_min, r_sync, r_cp in rows:
        ratio_sync = f"{r_vec / r_sync:.1f}x" if np.isfinite(r_sync) else "-"
        sync = f"{r_sync:,.0f}" if np.isfinite(r_sync) else "-"
        print(f"| {n} | {r_vec:,.0f} | {r_min:,.0f} | {sync} | {ratio_sync} | {r_cp:,.0f} | {r_vec / r_cp:.3f} |")
    best = max(r for _, r, _, _, _ in rows)
    print(f"\nbest polyworld rate: {best:,.0f} env-steps/s (goal: 2,000,000 at N = 4096 on 2 cores)")


def _layer_rates(layer: str) -> dict:
    """Env-steps/s at N = 64 and 4096 with numba's threads on ``layer`` (this process)."""
    out = {}
    for n in (64, 4096):
        envs = gym.make_vec(
            ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", threading_layer=layer, parallel=True
        )
        out[n] = _rate(envs, n)
    out["running"] = numba.threading_layer()
    return out


def compare_layers(layers):
    print(f"threading layers, one process each (cpu count {os.cpu_count()}):")
    print("| layer | N = 64 (env-steps/s) | N = 4096 | load average |")
    print("|---|---:|---:|---:|")
    for layer in layers:
        res = subprocess.run([sys.executable, __file__, "--one-layer", layer], capture_output=True, text=True)
        if res.returncode != 0:
            print(f"| {layer} | unavailable: {res.stderr.strip().splitlines()[-1] if res.stderr.strip() else res.returncode} | | |")
            continue
        r = json.loads(res.stdout.strip().splitlines()[-1])
        print(f"| {r['running']} | {r['64']:,.0f} | {r['4096']:,.0f} | {os.getloadavg()[0]:.1f} |", flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--threading-layers", nargs="+", help="compare numba threading layers instead")
    ap.add_argument("--one-layer", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one_layer:
        print(json.dumps({str(k): v for k, v in _layer_rates(a.one_layer).items()}))
    elif a.threading_layers:
        compare_layers(a.threading_layers)
    else:
        main()
