"""A newcomer's first step: seconds from a fresh process to the first ``step``, polyworld beside its peers.

Each case runs in a fresh Python process: ``import gymnasium, <package>``, ``gym.make`` (or
``gym.make_vec(..., num_envs=8)``), ``reset(seed=0)``, ``step(action_space.sample())``, the
README's lines.  It prints the wall seconds of each phase and the process's CPU seconds
(user + sys, ``getrusage``, the child's own and those of any process it started): on a
shared machine the wall time grows with the load, the CPU time much less, so both are
shown, with the load average.

polyworld's cases run on an empty kernel cache (``POLYWORLD_CACHE_DIR``, a fresh folder
per case), in three ways:

* ``compile``: the shipped kernels ignored (``POLYWORLD_SHIPPED_CACHE=0``): every kernel
  compiles, as in a checkout before ``python -m polyworld.warmup``;
* ``shipped``: the kernels a wheel ships (``polyworld/_cache``, compiled for numba's
  generic CPU; see ``polyworld._numba``), the user's cache still empty: a fresh
  ``pip install`` of the wheel.  Skipped where the interpreter's polyworld has no
  ``_cache`` (a checkout: ``python -m polyworld.warmup --portable polyworld/_cache``
  makes one in place, or pass ``--polyworld-python`` of a venv with the wheel);
* ``warm``: the second run of ``compile``'s cache.

The peers, in the same run: PointMaze_UMaze-v3 (gymnasium-robotics, on mujoco),
MiniGrid-FourRooms-v0 (minigrid) and CartPole-v1 (gymnasium), from the ``bench`` extra.

Run: ``.venv/bin/python bench/coldstart.py [--rounds 2] [--polyworld-python PY] [--cases ...]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, os, resource, sys, time
t0 = time.perf_counter()
marks = {}
import gymnasium as gym
exec(sys.argv[1])  # the package's import
marks["import"] = time.perf_counter()
if sys.argv[3] == "vec":
    env = gym.make_vec(sys.argv[2], num_envs=8)
else:
    env = gym.make(sys.argv[2])
marks["make"] = time.perf_counter()
env.reset(seed=0)
marks["reset"] = time.perf_counter()
env.step(env.action_space.sample())
marks["step"] = time.perf_counter()
prev, phases = t0, {}
for k, t in marks.items():
    phases[k] = t - prev
    prev = t
print(json.dumps({"phases": phases, "total": prev - t0}))
"""

#: name -> (import statement, env ID, "single" or "vec", polyworld cache mode or None)
CASES = {
    "polyworld compile": ("import polyworld", "polyworld/Navigate-v0", "single", "compile"),
    "polyworld compile make_vec": ("import polyworld", "polyworld/Navigate-v0", "vec", "compile"),
    "polyworld shipped": ("import polyworld", "polyworld/Navigate-v0", "single", "shipped"),
    "polyworld shipped make_vec": ("import polyworld", "polyworld/Navigate-v0", "vec", "shipped"),
    "polyworld warm": ("import polyworld", "polyworld/Navigate-v0", "single", "warm"),
    "polyworld warm make_vec": ("import polyworld", "polyworld/Navigate-v0", "vec", "warm"),
    "PointMaze_UMaze-v3": ("import gymnasium_robotics; gym.register_envs(gymnasium_robotics)", "PointMaze_UMaze-v3",
                           "single", None),  # fmt: skip
    "MiniGrid-FourRooms-v0": ("import minigrid", "MiniGrid-FourRooms-v0", "single", None),
    "CartPole-v1": ("pass", "CartPole-v1", "single", None),
}


#: the children run outside the checkout, so that ``python -c`` imports the interpreter's polyworld, not ./polyworld
OUTSIDE = tempfile.gettempdir()


def _has_shipped(python: str) -> bool:
    code = "from polyworld import _numba; print(any(_numba.shipped_dir().rglob('*.nbi')))"
    out = subprocess.run([python, "-c", code], capture_output=True, text=True, cwd=OUTSIDE)
    return out.returncode == 0 and out.stdout.strip() == "True"


def run_case(name: str, python: str, caches: dict) -> dict:
    stmt, env_id, kind, mode = CASES[name]
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "POLYWORLD_", "_POLYWORLD"))}
    env.setdefault("SDL_VIDEODRIVER", "dummy")
    env.setdefault("MUJOCO_GL", "egl")
    if mode is not None:
        if mode == "warm":
            cache = caches[("compile", kind)]  # the cache the compile case of this kind filled
        else:
            cache = tempfile.mkdtemp(prefix=f"coldstart-{mode}-")
            caches[(mode, kind)] = cache
        env["POLYWORLD_CACHE_DIR"] = cache
        if mode in ("compile", "warm"):
            env["POLYWORLD_SHIPPED_CACHE"] = "0"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run([python, "-c", CHILD, stmt, env_id, kind], env=env, capture_output=True, text=True, cwd=OUTSIDE)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        return {"error": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else f"exit {out.returncode}"}
    res = json.loads(out.stdout.strip().splitlines()[-1])
    res["cpu"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    res["process_wall"] = wall
    res["load"] = os.getloadavg()[0]
    res["notice"] = "polyworld: compiling numba kernels" in out.stderr
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=1, help="runs of every case (alternated), each a fresh process")
    ap.add_argument("--polyworld-python", default=sys.executable, help="interpreter of polyworld's cases")
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES), metavar="CASE")
    ap.add_argument("--json", help="write every run's figures to this file")
    a = ap.parse_args()
    shipped = _has_shipped(a.polyworld_python)
    names = [n for n in a.cases if shipped or CASES[n][3] != "shipped"]
    if not shipped:
        print("no shipped kernels in this polyworld (a checkout): the 'shipped' cases are skipped", file=sys.stderr)
    # a warm case needs its compile case first, in the same round
    names.sort(key=lambda n: list(CASES).index(n))
    runs: dict = {n: [] for n in names}
    for r in range(a.rounds):
        caches: dict = {}
        for name in names:
            if CASES[name][3] == "warm" and ("compile", CASES[name][2]) not in caches:
                continue
            python = a.polyworld_python if CASES[name][3] else sys.executable
            res = run_case(name, python, caches)
            runs[name].append(res)
            if "error" in res:
                print(f"round {r} {name}: failed: {res['error']}", flush=True)
                continue
            ph = ", ".join(f"{k} {v:.2f}" for k, v in res["phases"].items())
            print(f"round {r} {name:28s} first step {res['total']:6.2f} s wall, {res['cpu']:6.2f} s CPU "
                  f"({ph}; load {res['load']:.1f}{'; notice shown' if res['notice'] else ''})", flush=True)  # fmt: skip
    print("\nmedian over rounds: first step, wall s / CPU s, ratio of wall to CartPole's")
    base = [x["total"] for x in runs.get("CartPole-v1", []) if "error" not in x]
    cart = statistics.median(base) if base else None
    for name, rs in runs.items():
        ok = [x for x in rs if "error" not in x]
        if not ok:
            continue
        wall, cpu = statistics.median(x["total"] for x in ok), statistics.median(x["cpu"] for x in ok)
        ratio = f"{wall / cart:7.1f}x" if cart else ""
        print(f"  {name:28s} {wall:7.2f} / {cpu:6.2f}  {ratio}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(runs, f, indent=1)


if __name__ == "__main__":
    main()
