"""Geometry benchmark: batched GJK distance and contact test against pymunk, same run.

Run from a checkout: ``.venv/bin/python bench/geometry.py [--pairs N] [--repeats R]``.

Workload: N pairs of random convex 8-gons (8 points on an ellipse of radius 0.5-1.5,
random orientation), centres uniform in a 6 x 6 square, so about a third of the pairs
overlap.  Timings are the best of R repeats after a warm-up (numba compiles on first
call; the cache makes later runs start fast).  Figures are per pair, and the last
column is the ratio to pymunk's ``Shape.shapes_collide`` on the same pairs measured in
this process (pymunk is called from Python, one pair per call, as a user would).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import polyworld as pw  # noqa: E402
from polyworld.batch import (  # noqa: E402
    PolygonSet,
    _batch_distance,
    _batch_distance_par,
    _batch_intersects,
    _batch_intersects_par,
    _distances_to_set,
)
from polyworld.polygon import Polygon  # noqa: E402


def random_octagons(rng, n):
    """n random convex 8-gons, (n, 8, 2): 8 sorted angles on a rotated ellipse."""
    t = np.sort(rng.uniform(0.0, 2 * math.pi, (n, 8)), axis=1)
    ax = rng.uniform(0.5, 1.5, (n, 1))
    ay = ax * rng.uniform(0.5, 1.0, (n, 1))
    phi = rng.uniform(0, 2 * math.pi, (n, 1))
    x, y = ax * np.cos(t), ay * np.sin(t)
    c, s = np.cos(phi), np.sin(phi)
    P = np.stack([c * x - s * y, s * x + c * y], axis=-1)
    return P + rng.uniform(-3.0, 3.0, (n, 1, 2))


def best_time(f, repeats):
    f()  # warm-up (compile or load from cache)
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pairs", type=int, default=100_000)
    ap.add_argument("--pymunk-pairs", type=int, default=20_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    N = args.pairs
    A = random_octagons(rng, N)
    B = random_octagons(rng, N)
    # The vertices are valid CCW 8-gons by construction: skip Polygon's checks.
    SA = PolygonSet([Polygon._from_clean(V) for V in A])
    SB = PolygonSet([Polygon._from_clean(V) for V in B])
    aa = (SA.vertices, SA.offsets, SA.part_offsets, SB.vertices, SB.offsets, SB.part_offsets)
    dist = np.empty(N)
    hit = np.empty(N, dtype=np.bool_)

    rows = []  # (name, seconds per pair)
    rows.append(("batch_distance kernel, 1 thread", best_time(lambda: _batch_distance(*aa, dist), args.repeats) / N))
    rows.append(("batch_distance kernel, prange", best_time(lambda: _batch_distance_par(*aa, dist), args.repeats) / N))
    rows.append(("pw.batch_distance(PolygonSet, PolygonSet)", best_time(lambda: pw.batch_distance(SA, SB), args.repeats) / N))
    rows.append(("batch_intersects kernel, 1 thread", best_time(lambda: _batch_intersects(*aa, hit), args.repeats) / N))
    rows.append(("batch_intersects kernel, prange", best_time(lambda: _batch_intersects_par(*aa, hit), args.repeats) / N))
    # distances_to_set: one robot to all N obstacles (the environment's query).
    d_k = np.empty(N)
    pa = np.empty((N, 2))
    pb = np.empty((N, 2))
    R0 = np.ascontiguousarray(A[0])
    rows.append(
        (
            "_distances_to_set (1 robot, N obstacles)",
            best_time(lambda: _distances_to_set(R0, SB.vertices, SB.offsets, SB.part_offsets, d_k, pa, pb), args.repeats) / N,
        )
    )
    # One call from Python: the public wrappers on Polygons.
    k = min(N, 5_000)
    PA, PB = SA.polygons[:k], SB.polygons[:k]

    def one_by_one(f):
        def run():
            for a, b in zip(PA, PB):
                f(a, b)

        return run

    rows.append(("pw.distance(A, B), one call", best_time(one_by_one(pw.distance), args.repeats) / k))
    rows.append(("pw.closest_points(A, B), one call", best_time(one_by_one(pw.closest_points), args.repeats) / k))
    rows.append(("pw.intersects(A, B), one call", best_time(one_by_one(pw.intersects), args.repeats) / k))

    # pymunk: Shape.shapes_collide on the same pairs (a static body holds the shapes).
    import pymunk

    body = pymunk.Body(body_type=pymunk.Body.STATIC)
    kp = min(N, args.pymunk_pairs)
    shapes = []
    for i in range(kp):
        sa = pymunk.Poly(body, A[i].tolist())
        sb = pymunk.Poly(body, B[i].tolist())
        sa.cache_bb()
        sb.cache_bb()
        shapes.append((sa, sb))

    def pymunk_run():
        for sa, sb in shapes:
            try:
                sa.shapes_collide(sb)
            except AssertionError:  # pymunk 7.4 raises for shapes that do not touch
                pass

    t_pm = best_time(pymunk_run, max(1, args.repeats // 2)) / kp

    # Consistency of what was timed (not a test: a sanity line).
    ref = pw.batch_intersects(SA[:kp], SB[:kp])
    pm_hit = np.zeros(kp, dtype=bool)
    for i, (sa, sb) in enumerate(shapes):
        try:
            pm_hit[i] = len(sa.shapes_collide(sb).points) > 0
        except AssertionError:
            pm_hit[i] = False
    _batch_distance(*aa, dist)
    agree = float(np.mean(pm_hit == ref))
    agree_d = float(np.mean((dist[:kp] == 0.0) == ref))

    print(f"polyworld geometry benchmark: {N:,} pairs of random convex 8-gons, best of {args.repeats}")
    print(f"numba threads: {os.environ.get('NUMBA_NUM_THREADS', 'default')}, overlapping pairs: {np.mean(dist == 0):.1%}")
    print()
    w = max(len(r[0]) for r in rows) + 2
    print(f"{'query':<{w}}{'ns / pair':>12}{'x pymunk':>12}")
    print("-" * (w + 24))
    for name, t in rows:
        print(f"{name:<{w}}{t * 1e9:>12.1f}{t / t_pm:>12.4f}")
    print(f"{'pymunk Shape.shapes_collide, one call':<{w}}{t_pm * 1e9:>12.1f}{1.0:>12.4f}")
    print()
    t_call = rows[6][1] - rows[0][1]
    print(f"one-call overhead of pw.distance over the batched kernel: {t_call * 1e9:.0f} ns")
    print(f"agreement on {kp:,} pairs: contact test vs pymunk {agree:.4%}, GJK distance == 0 vs contact test {agree_d:.4%}")


if __name__ == "__main__":
    main()
