"""Two source trees of polyworld alternated on the same vector-env steps: the ratio of their step times.

This host's speed drifts by a third from minute to minute, so two benchmark runs minutes
apart cannot show a change of 10 %.  Here two worker processes, one per tree (each with
``PYTHONPATH`` set to it), step ``polyworld/Navigate-v0`` vector environments of the same
size from the same reset and the same actions, so that bit-for-bit equal code steps the
same states; they take turns, ``STEPS`` steps each per round (the other one idle), for
``ROUNDS`` rounds, and the ratio of their times is taken per round.  Each round also
checks that both trees' observations sum to the same float (same trajectories).

Run: ``.venv/bin/python bench/ab.py TREE_A TREE_B [--rounds 24] [--steps 40] [--envs 4096]
[--threads 2] [--env-id ID] [--env-b NAME=VALUE ...]``, e.g. a ``git worktree`` of the commit before a change as
TREE_A and the checkout as TREE_B (a worktree needs ``polyworld/envs`` linked to its
``envs``, as the package layout maps it: ``ln -s ../envs TREE/polyworld/envs``).
``--env-b`` sets environment variables in B's worker only: the same tree twice with
``--env-b NUMBA_CPU_NAME=generic`` prices the portable kernels a wheel ships against
native ones.  Prints each round and the median and total ratios B/A (below 1: B is faster).
``--threads 1`` measures the calling thread's CPU time of a serial step; more threads,
wall time.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time


def worker(n_envs: int, threads: int, env_id: str) -> None:
    """Step on command: each input line is a number of steps; prints the time taken and the observations' sum."""
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    import gymnasium as gym
    import numpy as np

    import polyworld  # noqa: F401  (registers the IDs)

    envs = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", parallel=threads > 1,
                        num_threads=max(1, threads))  # fmt: skip
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-1, 1, size=envs.action_space.shape).astype(np.float32) for _ in range(64)]
    for k in range(3):
        envs.step(actions[k])
    clock = time.perf_counter if threads > 1 else time.thread_time
    k = 3
    print("ready", flush=True)
    for line in sys.stdin:
        t0 = clock()
        for _ in range(int(line)):
            obs = envs.step(actions[k % 64])[0]
            k += 1
        dt = clock() - t0
        print(f"{dt:.6f} {float(obs.astype(np.float64).sum())!r}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("tree_a")
    ap.add_argument("tree_b")
    ap.add_argument("--rounds", type=int, default=24)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--envs", type=int, default=4096)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--env-id", default="polyworld/Navigate-v0")
    ap.add_argument("--env-b", nargs="*", default=[], metavar="NAME=VALUE", help="environment variables of B's worker")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        worker(a.envs, a.threads, a.env_id)
        return
    args = ["--envs", str(a.envs), "--threads", str(a.threads), "--env-id", a.env_id, "--worker", "-", "-"]

    extra_b = dict(item.split("=", 1) for item in a.env_b)

    def start(tree, extra=None):
        env = dict(os.environ, PYTHONPATH=os.path.abspath(tree), **(extra or {}))
        p = subprocess.Popen([sys.executable, os.path.abspath(__file__), *args], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True, env=env)  # fmt: skip
        if p.stdout.readline().strip() != "ready":
            raise SystemExit(f"the worker of {tree} did not start")
        return p

    procs = {"A": start(a.tree_a), "B": start(a.tree_b, extra_b)}

    def run(p):
        p.stdin.write(f"{a.steps}\n")
        p.stdin.flush()
        t, s = p.stdout.readline().split()
        return float(t), s

    ratios, total = [], {"A": 0.0, "B": 0.0}
    for r in range(a.rounds):
        order = ("A", "B") if r % 2 == 0 else ("B", "A")  # who goes first alternates too
        res = {k: run(procs[k]) for k in order}
        for k in total:
            total[k] += res[k][0]
        ratios.append(res["B"][0] / res["A"][0])
        same = "same observations" if res["A"][1] == res["B"][1] else f"DIFFERENT observations {res['A'][1]} {res['B'][1]}"
        print(f"round {r}: A {res['A'][0] * 1e3:.0f} ms, B {res['B'][0] * 1e3:.0f} ms, B/A {ratios[-1]:.3f}, {same}", flush=True)
    per = 1e9 / (a.rounds * a.steps * a.envs)
    print(f"median B/A {statistics.median(ratios):.3f}, total B/A {total['B'] / total['A']:.3f}; "
          f"A {total['A'] * per:.0f} ns, B {total['B'] * per:.0f} ns per env-step ({a.threads} thread(s), N = {a.envs}, "
          f"load average {os.getloadavg()[0]:.1f})")  # fmt: skip
    for p in procs.values():
        p.stdin.close()
        p.wait()


if __name__ == "__main__":
    main()
