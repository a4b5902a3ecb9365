"""How the cost of ``polyworld/Navigate-v0`` grows with the number of obstacles, in one run.

Worlds of ``pw.World.generate`` at constant density, 12 obstacles per 10 x 10 (the
``cluttered`` layout's): 12, 48, 192, 768 and 3,072 obstacles in squares of side
10, 20, 40, 80 and 160, and the goal world, 1,000 obstacles in 100 x 100.
Each world is measured in a fresh process (so that its peak memory is its own), with
the kernels compiled and cached beforehand (compilation excluded):

* ``make``: ``gym.make(..., world=w)`` and the first ``reset`` (which builds the
  task lattice and its components: the per-world tables);
* ``reset``: a reset once the tables exist (mean over many);
* ``step``: steps per second of the single environment (``gym.make``'s wrappers
  included) with random actions, *including* the resets of the episodes that end;
* ``vec build``: ``gym.make_vec(..., num_envs=1024)`` and its first ``reset``, the
  process's second one (``first``: its first one, which also loads the vector
  kernels' machine code from numba's cache, a cost per process and not per world);
* ``vec step``: env-steps per second of that vector environment, random actions;
* ``peak MB``: the process's peak resident memory (``ru_maxrss``), Python, numba and
  the compiled kernels included (the ``baseline`` line: the same process before any world).

Prints the table with the load average (the machine may be shared: ratios between
rows of one run are the figures to trust) and the growth of each column from 12 to
3,072 obstacles, and draws ``docs/img/scale.png`` (log-log).  Run:
``.venv/bin/python bench/scale.py`` (a few minutes); ``--quick`` for fewer samples.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

#: (obstacles, world side): constant density, 12 per 10 x 10; then the goal world.
WORLDS = ((12, 10.0), (48, 20.0), (192, 40.0), (768, 80.0), (3072, 160.0), (1000, 100.0))
ENV_ID = "polyworld/Navigate-v0"
VEC_ENVS = 1024
#: The goals for the 1,000-obstacle world: make + first reset (s), memory (MB),
#: single env-steps/s including resets, make_vec(1024) build (s, the process's first:
#: the strict reading), vector env-steps/s.
GOALS = {"make": 3.0, "peak_mb": 1024.0, "steps_per_s": 100_000.0, "vec_build_first": 5.0, "vec_steps_per_s": 500_000.0}


def _world(n, side):
    import polyworld as pw

    return pw.World.generate(int(n), bounds=(0.0, 0.0, float(side), float(side)), seed=0)


def _measure(n, side, quick):
    """One world's figures (run in a child process)."""
    import resource

    import gymnasium as gym
    import numpy as np

    import polyworld  # noqa: F401  (registers the IDs)

    rss = lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # noqa: E731  (KiB on Linux)
    out = {"obstacles": n, "side": side, "baseline_mb": rss()}
    t = time.perf_counter()
    w = _world(n, side)
    out["generate"] = time.perf_counter() - t
    t = time.perf_counter()
    env = gym.make(ENV_ID, world=w)
    env.reset(seed=0)
    out["make"] = time.perf_counter() - t
    u = env.unwrapped
    reps = 500 if quick else 3000
    t = time.perf_counter()
    for _ in range(reps):
        u.reset()
    out["reset"] = (time.perf_counter() - t) / reps
    rng = np.random.default_rng(0)
    A = rng.uniform(-1.0, 1.0, (256, 3)).astype(np.float32)
    steps = 20_000 if quick else 100_000
    env.reset(seed=1)
    episodes = 0
    t = time.perf_counter()
    for i in range(steps):
        _obs, _r, term, trunc, _info = env.step(A[i & 255])
        if term or trunc:
            env.reset()
            episodes += 1
    out["steps_per_s"] = steps / (time.perf_counter() - t)
    out["episodes"] = episodes
    # the first make_vec of a process also loads the vector kernels' machine code from
    # numba's cache (a cost per process, not per world); the second one is the world's
    t = time.perf_counter()
    v = gym.make_vec(ENV_ID, num_envs=VEC_ENVS, world=w)
    v.reset(seed=0)
    out["vec_build_first"] = time.perf_counter() - t
    v.close()
    del v
    t = time.perf_counter()
    v = gym.make_vec(ENV_ID, num_envs=VEC_ENVS, world=w)
    v.reset(seed=0)
    out["vec_build"] = time.perf_counter() - t
    B = rng.uniform(-1.0, 1.0, (16, VEC_ENVS, 3)).astype(np.float32)
    for i in range(10):
        v.step(B[i & 15])
    vsteps = 100 if quick else 400
    t = time.perf_counter()
    for i in range(vsteps):
        v.step(B[i & 15])
    out["vec_steps_per_s"] = vsteps * VEC_ENVS / (time.perf_counter() - t)
    out["peak_mb"] = rss()
    out["load"] = os.getloadavg()[0]
    return out


def _warm():
    """Compile (or load) every kernel the measurements use, on the smallest world, once."""
    import gymnasium as gym
    import numpy as np

    import polyworld  # noqa: F401

    w = _world(12, 10.0)
    env = gym.make(ENV_ID, world=w)
    env.reset(seed=0)
    env.step(np.zeros(3, dtype=np.float32))
    # the kernels that make_vec(VEC_ENVS) runs: the serial ones, below PARALLEL_MIN_ENVS
    v = gym.make_vec(ENV_ID, num_envs=VEC_ENVS, world=w)
    v.reset(seed=0)
    v.step(np.zeros((VEC_ENVS, 3), dtype=np.float32))


def _fmt_rate(x):
    return f"{x / 1e3:,.0f}k"


def _plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in rows if r["obstacles"] != 1000 or r["side"] != 100.0]
    n = [r["obstacles"] for r in rows]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    series = (
        ("make", lambda r: r["make"], "make + first reset"),
        ("vec_build", lambda r: r["vec_build"], f"make_vec({VEC_ENVS}) + reset"),
        ("reset", lambda r: r["reset"], "reset"),
        ("step", lambda r: 1.0 / r["steps_per_s"], "single step (incl. resets)"),
        ("vec", lambda r: 1.0 / r["vec_steps_per_s"], f"vector env-step (N = {VEC_ENVS})"),
    )
    for _key, f, label in series:
        ax.loglog(n, [f(r) for r in rows], "o-", label=label)
    # reference slopes: cost proportional to n (linear) and constant
    ref = rows[0]["make"]
    ax.loglog(n, [ref * k / n[0] for k in n], "k:", lw=1, label="∝ obstacles")
    ax.set_xlabel("obstacles (constant density, 12 per 10 x 10)")
    ax.set_ylabel("seconds per operation")
    ax.set_title("Time")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7.5, loc="center right", bbox_to_anchor=(1.0, 0.40))
    bx.loglog(n, [r["peak_mb"] for r in rows], "o-", color="C5", label="peak RSS")
    bx.loglog(n, [r["baseline_mb"] for r in rows], "--", color="gray",
              label="Python, numpy, gymnasium imported (before numba and the world)")  # fmt: skip
    bx.set_xlabel("obstacles (constant density, 12 per 10 x 10)")
    bx.set_ylabel("MB")
    bx.set_title(f"Peak memory (single env + {VEC_ENVS}-env vector)")
    bx.grid(True, which="both", alpha=0.3)
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer samples (about a minute)")
    ap.add_argument("--child", nargs=2, type=float, metavar=("N", "SIDE"), help=argparse.SUPPRESS)
    ap.add_argument("--warm", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--plot", default=os.path.join(os.path.dirname(__file__), "..", "docs", "img", "scale.png"))
    ap.add_argument("--json", default=None, help="also write the rows to this file")
    args = ap.parse_args()
    if args.child:
        print(json.dumps(_measure(int(args.child[0]), args.child[1], args.quick)))
        return
    if args.warm:
        _warm()
        return
    subprocess.run([sys.executable, os.path.abspath(__file__), "--warm"], check=True)
    rows = []
    for n, side in WORLDS:
        cmd = [sys.executable, os.path.abspath(__file__), "--child", str(n), str(side)] + (["--quick"] if args.quick else [])
        res = subprocess.run(cmd, check=True, capture_output=True, text=True)
        rows.append(json.loads(res.stdout.strip().splitlines()[-1]))
        r = rows[-1]
        print(f"  measured {n} obstacles ({side:g} x {side:g}) at load {r['load']:.2f}", file=sys.stderr, flush=True)
    print(f"polyworld/Navigate-v0 at constant density; {os.cpu_count()} cores; load average {os.getloadavg()}")
    head = (f"{'obstacles':>10} {'world':>9} {'make+reset':>11} {'reset':>9} {'steps/s':>9} "
            f"{'vec build (first)':>18} {'vec steps/s':>12} {'peak MB':>8} {'load':>5}")  # fmt: skip
    print(head)
    for r in rows:
        print(f"{r['obstacles']:>10,} {r['side']:>4g}x{r['side']:<4g} {r['make']:>10.2f}s {r['reset'] * 1e6:>7.1f}us "
              f"{_fmt_rate(r['steps_per_s']):>9} {r['vec_build']:>8.2f}s ({r['vec_build_first']:.2f}s) "
              f"{_fmt_rate(r['vec_steps_per_s']):>12} "
              f"{r['peak_mb']:>8.0f} {r['load']:>5.2f}")  # fmt: skip
    print(f"baseline (process before any world): {rows[0]['baseline_mb']:.0f} MB")
    a = rows[0]
    b = next(r for r in rows if r["obstacles"] == 3072)
    k = b["obstacles"] / a["obstacles"]
    print(f"growth from {a['obstacles']} to {b['obstacles']} obstacles ({k:.0f}x the obstacles and the area):")
    print(f"  make + first reset x{b['make'] / a['make']:.1f}, reset x{b['reset'] / a['reset']:.2f}, "
          f"step time x{a['steps_per_s'] / b['steps_per_s']:.2f}, vector build x{b['vec_build'] / a['vec_build']:.1f}, "
          f"vector step time x{a['vec_steps_per_s'] / b['vec_steps_per_s']:.2f}, "
          f"peak memory above baseline x{(b['peak_mb'] - b['baseline_mb']) / max(a['peak_mb'] - a['baseline_mb'], 1.0):.1f}")  # fmt: skip
    g = next(r for r in rows if r["obstacles"] == 1000)
    print("goals, 1,000 obstacles in 100 x 100:")
    for key, goal in GOALS.items():
        val = g[key]
        ok = val >= goal if key.endswith("per_s") else val <= goal
        unit = "/s" if key.endswith("per_s") else ("MB" if key == "peak_mb" else "s")
        print(f"  {key:>16}: {val:,.2f} {unit} (goal {'>=' if key.endswith('per_s') else '<='} {goal:,.0f}) {'met' if ok else 'NOT met'}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    path = os.path.abspath(args.plot)
    _plot(rows, path)
    print(f"plot: {path}")


if __name__ == "__main__":
    main()
