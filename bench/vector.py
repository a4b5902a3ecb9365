"""Env-steps per second of polyworld's native vector environment beside its peers, in one run.

For N = 1, 64, 1024 and 4096 environments of ``polyworld/Navigate-v0``:

* ``gym.make_vec(..., vectorization_mode="vector_entry_point")``: NavigateVectorEnv,
  one numba kernel call per step (from ``polyworld.envs.vector.PARALLEL_MIN_ENVS``
  environments on, made by ``num_threads`` threads at once, :mod:`polyworld._team`;
  below, by the calling thread alone), with and without infos, and on one thread
  (``parallel=False``) where the default is threaded;
* ``gym.vector.SyncVectorEnv`` of the single environment (N = 1 and 64 only: it is a
  Python loop over environments);
* CartPole's native vector environment (``gym.make_vec("CartPole-v1", ...,
  vectorization_mode="vector_entry_point")``), NumPy vectorized: the cheapest
  physics there is, a ceiling for the per-step Python overhead.

Actions are random and drawn before timing; each measurement runs for about
``SECONDS`` seconds after a warm-up (numba compilation excluded), in ``REPEATS``
rounds over all the environments of one N, and each figure is the median of its
rounds (this host's speed drifts by a third from minute to minute).  Prints env-steps
per second and the ratios (and the time per env-step and thread, with the load
average: another process on the machine shows there first); the run takes about
three minutes.  The threads are ``numba.config.NUMBA_NUM_THREADS`` (set ``NUMBA_NUM_THREADS``
to change it).

Run: ``.venv/bin/python bench/vector.py``.  ``--threading-layers workqueue omp`` instead
compares, at N = 64 and 4096 with ``parallel=True``, the vector environment's threads
with numba's ``prange`` over the same per-environment kernel under each numba
threading layer, one fresh process per layer (the layer is process-wide): the figure
behind polyworld's own threads.  On the 2-core machine numba's threads gave 1.0-1.6x the
serial kernel, omp's spinning threads stalled whenever another process held a core, and
workqueue's pool (two workers woken per launch while the calling thread sleeps) left
about a third of the two cores idle.

``PARALLEL_MIN_ENVS`` (512) is the crossover of serial against two threads, measured
with ``step()`` of Navigate-v0 on random actions, alternated, at load 0.4-0.8 (env-steps/s,
serial against threaded, two rounds each): 764k/478k against 531k/486k at N = 128,
728k/822k against 845k/747k at 256, 847k/867k against 980k/988k at 512, 756k/894k against
1.02M/1.24M at 1024, 858k/902k against 1.31M/1.32M at 2048.  ``CLAIM_CHUNK`` (64): a run
of 64 environments costs ~80 us of a ~3 ms step at N = 4096; runs of 16 took 1.024x the
time, runs of 256 0.99-1.00x.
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
REPEATS = 3  # rounds of measurements per N, alternated; each figure is the median of its rounds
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
    warm = gym.make_vec(ENV_ID, num_envs=64, vectorization_mode="vector_entry_point", parallel=True)
    warm.reset(seed=0)
    warm.step(warm.action_space.sample())
    print(f"first make_vec + reset + step (planner, task pool, compilation): {time.perf_counter() - t:.1f} s")
    print(
        f"threads: {numba.config.NUMBA_NUM_THREADS}, cpu count: {os.cpu_count()}, load average: {os.getloadavg()[0]:.1f}"
    )
    rows = []
    for n in SIZES:
        envs = {
            "vec": gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point"),
            "min": gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", full_info=False),
        }
        threads = envs["vec"].unwrapped.num_threads
        if threads > 1:
            envs["one"] = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", parallel=False)
        envs["cp"] = gym.make_vec("CartPole-v1", num_envs=n, vectorization_mode="vector_entry_point")
        if n in SYNC_SIZES:
            envs["sync"] = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="sync")
        # REPEATS rounds over all of them, the median of each: the host's speed drifts from minute to minute
        rates = {k: [] for k in envs}
        for _ in range(REPEATS):
            for k, e in envs.items():
                rates[k].append(_rate(e, n))
        med = {k: float(np.median(v)) for k, v in rates.items()}
        r_vec, r_min, r_cp = med["vec"], med["min"], med["cp"]
        r_one, r_sync = med.get("one", float("nan")), med.get("sync", float("nan"))
        for e in envs.values():
            e.close()
        rows.append((n, threads, r_vec, r_min, r_one, r_sync, r_cp))
        print(
            f"N={n:5d}  polyworld vector {r_vec:12,.0f}/s on {threads} thread(s)  (no infos {r_min:12,.0f}/s, "
            f"one thread {r_one:12,.0f}/s)  SyncVectorEnv {r_sync:10,.0f}/s  CartPole vector {r_cp:12,.0f}/s  "
            f"({1e9 * threads / r_vec:,.0f} ns per env-step and thread; load average {os.getloadavg()[0]:.1f})",
            flush=True,
        )
    print()
    print("| N | threads | polyworld vector (env-steps/s) | no infos | one thread | SyncVectorEnv of NavigateEnv | vector / sync "
          "| CartPole vector | polyworld / CartPole |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")

    def num(x):
        return f"{x:,.0f}" if np.isfinite(x) else "-"

    for n, threads, r_vec, r_min, r_one, r_sync, r_cp in rows:
        ratio_sync = f"{r_vec / r_sync:.1f}x" if np.isfinite(r_sync) else "-"
        print(f"| {n} | {threads} | {r_vec:,.0f} | {r_min:,.0f} | {num(r_one)} | {num(r_sync)} | {ratio_sync} | "
              f"{r_cp:,.0f} | {r_vec / r_cp:.3f} |")
    best = max(row[2] for row in rows)
    print(f"\nbest polyworld rate: {best:,.0f} env-steps/s (goal: 2,000,000 at N = 4096 on 2 cores)")


def _prange_step():
    """numba's ``prange`` over the environments, as the vector environment stepped before polyworld._team: runs of
    16 environments (the same :func:`polyworld.envs.vector._step_range`), split by numba's threading layer."""
    from polyworld.envs.vector import _step_range

    def step(A, buffers, scene, episodes, tasks, rules, results):
        n = A.shape[0]
        for c in numba.prange((n + 15) // 16):
            _step_range(c * 16, min(n, (c + 1) * 16), A, buffers, scene, episodes, tasks, rules, results)

    return numba.njit(parallel=True, error_model="numpy", _nrt=False)(step)


def _layer_rates(layer: str) -> dict:
    """Env-steps/s at N = 64 and 4096 of the vector environment's threads (polyworld._team) and of numba's
    ``prange`` on ``layer`` (this process), alternated."""
    numba.config.THREADING_LAYER = layer
    prange_step = _prange_step()
    out = {}
    for n in (64, 4096):
        team = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", parallel=True)
        pr = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", parallel=True)
        u = pr.unwrapped
        u._run_step = lambda rules, u=u: prange_step(u._A, *u._kernel_args, rules, u._results)
        rates = {"team": [], "prange": []}
        for _ in range(2):
            rates["team"].append(_rate(team, n))
            rates["prange"].append(_rate(pr, n))
        out[n] = {k: max(v) for k, v in rates.items()}
    out["running"] = numba.threading_layer()
    return out


def compare_layers(layers):
    print(f"polyworld's threads against numba's prange on each threading layer, one process per layer, the better of "
          f"two alternated runs (cpu count {os.cpu_count()}, {numba.config.NUMBA_NUM_THREADS} threads):")
    print("| numba layer | N = 64: polyworld threads | prange | N = 4096: polyworld threads | prange | load average |")
    print("|---|---:|---:|---:|---:|---:|")
    for layer in layers:
        res = subprocess.run([sys.executable, __file__, "--one-layer", layer], capture_output=True, text=True)
        if res.returncode != 0:
            print(f"| {layer} | unavailable: {res.stderr.strip().splitlines()[-1] if res.stderr.strip() else res.returncode} | | | | |")
            continue
        r = json.loads(res.stdout.strip().splitlines()[-1])
        a, b = r["64"], r["4096"]
        print(f"| {r['running']} | {a['team']:,.0f} | {a['prange']:,.0f} | {b['team']:,.0f} | {b['prange']:,.0f} | "
              f"{os.getloadavg()[0]:.1f} |", flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--threading-layers", nargs="+", help="compare polyworld's threads with numba's prange on these layers instead")
    ap.add_argument("--one-layer", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one_layer:
        print(json.dumps({str(k): v for k, v in _layer_rates(a.one_layer).items()}))
    elif a.threading_layers:
        compare_layers(a.threading_layers)
    else:
        main()
