"""Level families: microseconds per new level, and the vector env's rate with a new world every episode.

Per family (default parameters, the box robot, one thread): the time of a new level
split into generation (:meth:`polyworld.sim.families.Family.level`: the world and its
sites), certification (:class:`polyworld.sim.families.SiteTables`: the arrays of the
exact contact test; reachability is by construction), the scene build
(:func:`polyworld.envs._scene.build_scene`) and the first task
(:func:`polyworld.sim.families.draw_task`, contact test included); the memory of a built
level (:meth:`polyworld.envs.levels.LevelCache.nbytes`); then env-steps/s of the vector
environment (``gym.make_vec``, N = 64, random actions, the registered episode length)
with a new world every episode (``num_levels=0``) beside one fixed world
(``num_levels=1``) and the fixed-world native ``NavigateVectorEnv`` of
``polyworld/Navigate-v0``, in the same run, alternated; the image observation at a
wider window (64 x 64 pixels over 8 x 8 units) beside the vector one; and on mazes and
rooms the cost of ``shaping="geodesic"``: the door table per level
(:func:`polyworld.sim.families.door_table`) and the vector rate beside Euclidean shaping.

    python bench/levels.py [--levels 500] [--seconds 3] [--num-envs 64]

Measured on the 2-core development host (2026-12-23, load average about 10: CPU time of the
process, the commit before the level fast path and after it alternated, 400 new levels each;
the vector rates at N = 64, one level vs a new level every episode, CPU time):

========= ============== ============= ======================= ======================
family    µs/level before µs/level after new / one level before new / one level after
========= ============== ============= ======================= ======================
clutter   1,310          655           0.22                    0.31
mazes     998            606           —                       0.57
rooms     1,356          680           —                       0.45
========= ============== ============= ======================= ======================
"""

from __future__ import annotations

import argparse
import math
import time

import gymnasium as gym
import numpy as np

import polyworld  # noqa: F401
from polyworld.sim.families import FAMILIES, SiteTables, draw_task, family
from polyworld.sim.tasks import stream_state

IDS = {"clutter": "polyworld/NavigateLevels-v0", "mazes": "polyworld/NavigateMazes-v0", "rooms": "polyworld/NavigateRooms-v0"}


def level_split(name: str, n: int) -> dict:
    """Mean microseconds of each stage of a new level, over levels 10**6 .. 10**6 + n - 1 (unseen by any cache)."""
    from polyworld.envs._scene import build_scene
    from polyworld.envs.levels import LevelEntry, _entry_nbytes

    env = gym.make(IDS[name]).unwrapped
    settings = env._scene_settings()
    fam = family(name)
    S = stream_state(0)
    fam.level("box", 0)  # compile and warm
    t = dict.fromkeys(("generation", "certification", "scene", "first task"), 0.0)
    nbytes = 0
    clock = time.thread_time  # this thread's CPU time: the machine's other jobs do not count
    w0 = time.perf_counter()
    for k in range(10**6, 10**6 + n):
        t0 = clock()
        lvl = fam.level("box", k)
        t1 = clock()
        tab = SiteTables(lvl)
        t2 = clock()
        bld = build_scene(lvl.world, settings)
        t3 = clock()
        draw_task(tab, S, 2.0, math.inf)
        t4 = clock()
        t["generation"] += t1 - t0
        t["certification"] += t2 - t1
        t["scene"] += t3 - t2
        t["first task"] += t4 - t3
        nbytes += _entry_nbytes(LevelEntry(lvl, tab, bld))
    wall = time.perf_counter() - w0
    out = {k: v / n * 1e6 for k, v in t.items()}
    out["total"] = sum(out.values())
    out["wall"] = wall / n * 1e6
    out["KiB per level"] = nbytes / n / 1024
    return out


def rate(make, seconds: float, seed: int = 0) -> tuple:
    """env-steps/s of random actions, and episodes ended per second."""
    envs = make()
    envs.reset(seed=seed)
    envs.action_space.seed(seed)
    n = envs.num_envs
    A = [envs.action_space.sample() for _ in range(64)]
    for a in A[:20]:
        envs.step(a)
    steps = ends = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for a in A:
            _, _, term, trunc, _ = envs.step(a)
            ends += int(np.count_nonzero(term | trunc))
        steps += len(A) * n
    dt = time.perf_counter() - t0
    envs.close()
    return steps / dt, ends / dt


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=int, default=500)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--families", nargs="*", default=list(FAMILIES))
    a = ap.parse_args(argv)
    print(f"new level, us of thread CPU time (mean of {a.levels}, box robot, one thread; wall: the same loop's wall time):")
    print(f"{'family':8s} {'generation':>10s} {'certif.':>8s} {'scene':>7s} {'task':>6s} {'total':>7s} {'wall':>7s} {'KiB/level':>9s}")
    for name in a.families:
        s = level_split(name, a.levels)
        print(f"{name:8s} {s['generation']:10.0f} {s['certification']:8.0f} {s['scene']:7.0f} {s['first task']:6.0f} "
              f"{s['total']:7.0f} {s['wall']:7.0f} {s['KiB per level']:9.1f}", flush=True)  # fmt: skip
    N = a.num_envs
    print(f"\nvector env, N = {N}, random actions, env-steps/s (episodes ended per s), alternated twice:")
    base = lambda: gym.make_vec("polyworld/Navigate-v0", num_envs=N, vectorization_mode="vector_entry_point")  # noqa: E731
    for name in a.families:
        fixed = lambda name=name: gym.make_vec(IDS[name], num_envs=N, num_levels=1, vectorization_mode="vector_entry_point")  # noqa: E731
        new = lambda name=name: gym.make_vec(IDS[name], num_envs=N, num_levels=0, cache_levels=0,  # noqa: E731
                                   vectorization_mode="vector_entry_point")  # fmt: skip
        r = {"native": [], "fixed": [], "new": []}
        for _ in range(2):
            for key, mk in (("native", base), ("fixed", fixed), ("new", new)):
                r[key].append(rate(mk, a.seconds))
        med = {k: (np.mean([x[0] for x in v]), np.mean([x[1] for x in v])) for k, v in r.items()}
        print(f"{name:8s} native Navigate-v0 {med['native'][0]:10,.0f}   one level {med['fixed'][0]:10,.0f}   "
              f"new level every episode {med['new'][0]:10,.0f} ({med['new'][1]:.0f} new levels/s)   "
              f"new / one level = {med['new'][0] / med['fixed'][0]:.2f}", flush=True)  # fmt: skip
    print(f"\nobservations, N = {N}, new level every episode, env-steps/s:")
    for name in ("mazes", "rooms"):
        if name not in a.families:
            continue
        vec = lambda name=name: gym.make_vec(IDS[name], num_envs=N, vectorization_mode="vector_entry_point")  # noqa: E731
        img = lambda name=name: gym.make_vec(IDS[name], num_envs=N, observation_mode="image+vector", image_size=64,  # noqa: E731
                                   image_extent=8.0, vectorization_mode="vector_entry_point")  # fmt: skip
        rv, ri = rate(vec, a.seconds)[0], rate(img, a.seconds)[0]
        print(f"{name:8s} vector {rv:10,.0f}   image+vector 64 x 64 over 8 x 8 units {ri:10,.0f} ({ri / rv:.2f})", flush=True)
    print(f"\nshaping, N = {N}, new level every episode, env-steps/s, alternated twice; the door table's us per level:")
    for name in ("mazes", "rooms"):
        if name not in a.families:
            continue
        us = door_table_us(name, a.levels)
        mk = {sh: lambda name=name, sh=sh: gym.make_vec(IDS[name], num_envs=N, shaping=sh,  # noqa: E731
                                                        vectorization_mode="vector_entry_point")  # fmt: skip
              for sh in ("euclidean", "geodesic")}
        r = {sh: [] for sh in mk}
        for _ in range(2):
            for sh, m in mk.items():
                r[sh].append(rate(m, a.seconds)[0])
        e, g = np.mean(r["euclidean"]), np.mean(r["geodesic"])
        print(f"{name:8s} door table {us:6.1f} us   euclidean {e:10,.0f}   geodesic (doors) {g:10,.0f} ({g / e:.2f})", flush=True)
    return 0


def door_table_us(name: str, n: int) -> float:
    """Mean microseconds of thread CPU time of :func:`polyworld.sim.families.door_table` over ``n`` unseen levels."""
    from polyworld.sim.families import door_table

    fam = family(name)
    cells = [fam.level("box", k).cells for k in range(10**6, 10**6 + n)]
    door_table(cells[0])  # compile and warm
    t0 = time.thread_time()
    for c in cells:
        door_table(c)
    return (time.thread_time() - t0) / n * 1e6


if __name__ == "__main__":
    raise SystemExit(main())
