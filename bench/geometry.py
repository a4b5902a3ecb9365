"""Geometry benchmark: batched GJK distance and contact test against pymunk, same run.

Run from a checkout: ``.venv/bin/python bench/geometry.py [--pairs N] [--repeats R]``.

Workload: N pairs of random convex 8-gons (8 points on an ellipse of radius 0.5-1.5,
random orientation), centres uniform in a 6 x 6 square, so about a sixth of the
pairs overlap.  Timings are the best of R repeats after a warm-up (numba compiles on
first call; the cache makes later runs start fast).  Figures are per pair, with
ratios to two peers measured on the same pairs in
this process: the same GJK ported line by line to C and compiled with ``cc -O2``
(skipped without a compiler), and pymunk's ``Shape.shapes_collide`` (called from
Python, one pair per call, as a user would).  Contenders are timed round-robin, so
the load of a shared machine hits them alike and the ratios stay meaningful.

3D: ``--pairs3d`` random pairs drawn from ``--pool3d`` random convex polyhedra, each
the hull of 8 points on a random ellipsoid (semi-axes 0.5-1.5, randomly rotated; all
8 points are hull vertices), centres uniform in a 4 x 4 x 4 cube.  The batched 3D kernels are timed
beside coal's ``coal.distance`` (called from Python, one pair per call, default
request, its DistanceResult cleared per query), the peer of polyworld's 3D GJK, on
the same pairs.  coal is an optional
benchmark dependency (``pip install -e ".[bench]"``); without it the 3D rows are
printed without their peer.  Accuracy lines compare the distances with coal's (run
with a tight GJK tolerance) and with the brute-force reference of ``tests/naive.py``.

Threads: the ``N threads`` rows beside the ``1 thread`` rows are what ``parallel=True``
gives in polyworld.geometry.batch (the calling thread and its team's workers claim runs of
pairs, :mod:`polyworld._team`).  Earlier, with numba's ``prange`` on the shared 2-core
machine under load (random 8-gons), the threaded kernels ran 1.2x faster than one
thread at 100,000 pairs but 6-50x slower at 1,000-16,000 pairs, where the busy second
core stalled the work-sharing barrier.  Per-pair costs of the kernel presets
(polyworld.geometry.gjk's docstring): numba's reference counting cost about 15 ns of the
~160 ns of a 2D pair before ``_nrt=False``.  When every polygon is one convex part,
``batch_distance`` runs a flat loop with one call site of the GJK
(``polyworld.geometry.batch._batch_distance_convex``): it measured 1.08x the C port's
time per pair, against 1.8x for the general part-pair loop on the same pairs.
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
from polyworld._team import default_threads  # noqa: E402
from polyworld.geometry.batch import (  # noqa: E402
    PolygonSet,
    PolyhedronSet,
    _batch_distance,
    _batch_distance3d,
    _batch_distance_convex,
    _batch_intersects,
    _batch_intersects3d,
    _batch_intersects_convex,
    _distances_to_set,
    _run,
)
from polyworld.geometry.polygon import Polygon  # noqa: E402
from polyworld.geometry.polyhedron import Polyhedron  # noqa: E402

#: Threads of the threaded rows (``pw.batch_distance(..., parallel=True)``: polyworld._team).
THREADS = default_threads()


def _print_table(rows, ratios) -> None:
    """Print ``rows`` of (query, seconds per pair) in ns per pair, then one column per ratio
    ``(title, reference seconds, decimals)``: the time over the reference, ``-`` without one."""
    w = max(len(r[0]) for r in rows) + 2
    print(f"{'query':<{w}}{'ns / pair':>11}" + "".join(f"{title:>10}" for title, _, _ in ratios))
    print("-" * (w + 11 + 10 * len(ratios)))
    for name, t in rows:
        cells = "".join(f"{t / ref:>10.{k}f}" if ref else f"{'-':>10}" for _, ref, k in ratios)
        print(f"{name:<{w}}{t * 1e9:>11.1f}{cells}")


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


def random_hulls8(rng, n):
    """n random convex polyhedra, (n, 8, 3): 8 points on a randomly rotated ellipsoid."""
    d = rng.normal(size=(n, 8, 3))
    d /= np.linalg.norm(d, axis=2, keepdims=True)
    P = d * rng.uniform(0.5, 1.5, (n, 1, 3))
    Q, R = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    P = np.einsum("nij,nkj->nki", Q, P)
    return P + rng.uniform(-2.0, 2.0, (n, 1, 3))


def coal_peer():
    """The coal module, or None when it is not installed."""
    try:
        import coal
    except ImportError:
        return None
    return coal


def coal_convex(coal, V):
    """A coal convex hull of the points V (k, 3)."""
    pts = coal.StdVec_Vec3s()
    for p in V:
        pts.append(np.array(p, dtype=np.float64))
    return coal.Convex.convexHull(pts, False, "")


def bench3d(args):
    """The 3D rows: batched kernels and one-call distances beside coal, same pairs."""
    rng = np.random.default_rng(args.seed + 1)
    N = args.pairs3d
    # A pool of placed hulls (the hull construction is Python-heavy), paired at random.
    pool = random_hulls8(rng, args.pool3d)
    shapes = [Polyhedron(V) for V in pool]
    ia = rng.integers(0, len(shapes), N)
    ib = (ia + rng.integers(1, len(shapes), N)) % len(shapes)  # never a shape with itself
    A = np.array([shapes[i].vertices for i in ia[: args.calls]])
    B = np.array([shapes[i].vertices for i in ib[: args.calls]])
    SA = PolyhedronSet([shapes[i] for i in ia])
    SB = PolyhedronSet([shapes[i] for i in ib])
    nverts = (np.diff(SA.offsets).mean() + np.diff(SB.offsets).mean()) / 2
    dist = np.empty(N)
    hit = np.empty(N, dtype=np.bool_)
    kk = (SA.vertices, SA.offsets, SA.scales, SB.vertices, SB.offsets, SB.scales, 1, 1)
    batched = {
        "3D batch_distance kernel, 1 thread": lambda: _run(_batch_distance3d, False, *kk, dist),
        f"3D batch_distance kernel, {THREADS} threads": lambda: _run(_batch_distance3d, True, *kk, dist),
        "pw.batch_distance(PolyhedronSet, PolyhedronSet)": lambda: pw.batch_distance(SA, SB),
        "3D batch_intersects kernel, 1 thread": lambda: _run(_batch_intersects3d, False, *kk, hit),
    }
    t_batched = {k: v / N for k, v in interleaved_best(batched, args.repeats).items()}
    _run(_batch_distance3d, False, *kk, dist)

    k = min(N, args.calls)
    PA, PB = SA.polyhedra[:k], SB.polyhedra[:k]

    def pw_run():
        for a, b in zip(PA, PB):
            pw.distance(a, b)

    calls = {"pw.distance(A, B) 3D, one call": pw_run}
    coal = coal_peer()
    if coal is not None:
        CA = [coal_convex(coal, V) for V in A[:k]]
        CB = [coal_convex(coal, V) for V in B[:k]]
        T = coal.Transform3s()
        req = coal.DistanceRequest()
        res = coal.DistanceResult()

        def coal_run():
            for a, b in zip(CA, CB):
                res.clear()  # a DistanceResult keeps the least distance seen: clear it per query
                coal.distance(a, T, b, T, req, res)

        calls["coal.distance (default request), one call"] = coal_run
    t_calls = {name: v / k for name, v in interleaved_best(calls, max(1, args.repeats // 2)).items()}
    t_coal = t_calls.get("coal.distance (default request), one call")

    print()
    print(f"3D: {N:,} random pairs of {len(shapes):,} random convex polyhedra, {nverts:.2f} hull vertices on "
          f"average ({np.mean(dist == 0):.0%} overlap)")
    print()
    _print_table(list(t_batched.items()) + list(t_calls.items()), [("x coal", t_coal, 3)])
    print()
    if t_coal:
        t_b = t_batched["3D batch_distance kernel, 1 thread"]
        print(f"batched 3D distance, 1 thread, is {t_coal / t_b:.1f}x faster than coal.distance per call")
        # Accuracy against coal, with a GJK tolerance tight enough to compare at 1e-9.
        tight = coal.DistanceRequest()
        tight.gjk_tolerance = 1e-12
        dc = np.array([max(0.0, coal.distance(a, T, b, T, tight, coal.DistanceResult())) for a, b in zip(CA, CB)])
        dd = np.array([max(0.0, coal.distance(a, T, b, T, req, coal.DistanceResult())) for a, b in zip(CA, CB)])
        sep = dist[:k] > 0
        print(f"|polyworld - coal| on {k:,} pairs: max {np.max(np.abs(dist[:k] - dc)):.1e} with coal's "
              f"gjk_tolerance 1e-12, max {np.max(np.abs(dist[:k] - dd)):.1e} with its default "
              f"{req.gjk_tolerance:g}; (distance == 0) agrees with coal on {np.mean(dc[~sep] <= 0):.2%} of "
              f"overlaps, {np.mean(dc[sep] > 0):.2%} of separated pairs")
    else:
        print("coal is not installed (pip install coal, or pip install -e \".[bench]\"): "
              "the 3D rows have no peer")
    try:
        sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
        import naive
    except ImportError:  # pragma: no cover - bench run outside a checkout
        return
    m = min(N, args.naive_pairs, len(A))
    sep_idx = np.nonzero(dist[:m] > 0)[0]
    ref = np.array([naive.hull_distance_3d(A[i], B[i]) for i in sep_idx])
    print(f"|polyworld - brute force (tests/naive.py)| on the {len(sep_idx):,} separated pairs of the first "
          f"{m:,}: max {np.max(np.abs(dist[sep_idx] - ref)):.1e}")


C_SOURCE = r"""
/* The GJK of polyworld/geometry/gjk.py (_gjk2d_range) ported line by line to C, for timing
   only: same simplex solver, termination tests, witness points and normal. */
#include <math.h>
#include <stdint.h>

#define REL_EPS 1e-12
#define GJK_MAX_ITERS 64
#define GJK_REL_TOL 1e-12

static int support(const double *V, int64_t n, double dx, double dy) {
    int best = 0;
    double bv = V[0] * dx + V[1] * dy;
    for (int64_t i = 1; i < n; i++) {
        double v = V[2 * i] * dx + V[2 * i + 1] * dy;
        if (v > bv) { bv = v; best = (int)i; }
    }
    return best;
}

static double gjk2d(const double *A, int64_t n, const double *B, int64_t m, double *out7) {
    double ox = A[0], oy = A[1];
    double s = fmax(1.0, fmax(fabs(ox), fabs(oy)));
    int a1 = 0, b1 = 0, a2 = 0, b2 = 0, a3 = 0, b3 = 0;
    double w1x = (A[0] - ox) - (B[0] - ox), w1y = (A[1] - oy) - (B[1] - oy);
    double w2x = 0, w2y = 0, w3x = 0, w3y = 0, l1 = 1, l2 = 0, l3 = 0;
    int count = 1, iters = 0, status = 3;
    double xx = w1x, xy = w1y;
    s = fmax(s, fmax(fabs(w1x), fabs(w1y)));
    for (;;) {
        if (count == 2) {
            double ex = w2x - w1x, ey = w2y - w1y;
            double v12 = -(w1x * ex + w1y * ey), u12 = w2x * ex + w2y * ey;
            if (v12 <= 0) { l1 = 1; count = 1; }
            else if (u12 <= 0) { w1x = w2x; w1y = w2y; a1 = a2; b1 = b2; l1 = 1; count = 1; }
            else { double inv = 1.0 / (u12 + v12); l1 = u12 * inv; l2 = v12 * inv; }
        } else if (count == 3) {
            double e12x = w2x - w1x, e12y = w2y - w1y;
            double u12 = w2x * e12x + w2y * e12y, v12 = -(w1x * e12x + w1y * e12y);
            double e13x = w3x - w1x, e13y = w3y - w1y;
            double u13 = w3x * e13x + w3y * e13y, v13 = -(w1x * e13x + w1y * e13y);
            double e23x = w3x - w2x, e23y = w3y - w2y;
            double u23 = w3x * e23x + w3y * e23y, v23 = -(w2x * e23x + w2y * e23y);
            double n123 = e12x * e13y - e12y * e13x;
            double u123 = n123 * (w2x * w3y - w2y * w3x);
            double v123 = n123 * (w3x * w1y - w3y * w1x);
            double t123 = n123 * (w1x * w2y - w1y * w2x);
            if (v12 <= 0 && v13 <= 0) { l1 = 1; count = 1; }
            else if (u12 > 0 && v12 > 0 && t123 <= 0) { double inv = 1.0 / (u12 + v12); l1 = u12 * inv; l2 = v12 * inv; count = 2; }
            else if (u13 > 0 && v13 > 0 && v123 <= 0) {
                double inv = 1.0 / (u13 + v13); l1 = u13 * inv; l2 = v13 * inv;
                w2x = w3x; w2y = w3y; a2 = a3; b2 = b3; count = 2;
            }
            else if (u12 <= 0 && v23 <= 0) { w1x = w2x; w1y = w2y; a1 = a2; b1 = b2; l1 = 1; count = 1; }
            else if (u13 <= 0 && u23 <= 0) { w1x = w3x; w1y = w3y; a1 = a3; b1 = b3; l1 = 1; count = 1; }
            else if (u23 > 0 && v23 > 0 && u123 <= 0) {
                double inv = 1.0 / (u23 + v23); l1 = v23 * inv; l2 = u23 * inv;
                w1x = w3x; w1y = w3y; a1 = a3; b1 = b3; count = 2;
            }
            else {
                double den = u123 + v123 + t123;
                if (den > 0) { double inv = 1.0 / den; l1 = u123 * inv; l2 = v123 * inv; l3 = t123 * inv; }
                else { w1x = w3x; w1y = w3y; a1 = a3; b1 = b3; l1 = 1; count = 1; }
            }
        }
        if (count == 3) { status = 2; break; }
        if (count == 1) { xx = w1x; xy = w1y; }
        else { xx = l1 * w1x + l2 * w2x; xy = l1 * w1y + l2 * w2y; }
        double vv = xx * xx + xy * xy, eps = REL_EPS * s;
        if (vv <= eps * eps) { status = 2; break; }
        if (iters >= GJK_MAX_ITERS) { status = 3; break; }
        double dx, dy;
        if (count == 2) {
            double ex = w2x - w1x, ey = w2y - w1y;
            if (ey * w1x - ex * w1y > 0) { dx = -ey; dy = ex; } else { dx = ey; dy = -ex; }
        } else { dx = -xx; dy = -xy; }
        int ia = support(A, n, dx, dy), ib = support(B, m, -dx, -dy);
        iters++;
        double wx = (A[2 * ia] - ox) - (B[2 * ib] - ox), wy = (A[2 * ia + 1] - oy) - (B[2 * ib + 1] - oy);
        if (vv - (xx * wx + xy * wy) <= GJK_REL_TOL * vv) { status = 0; break; }
        if ((ia == a1 && ib == b1) || (count == 2 && ia == a2 && ib == b2)) { status = 1; break; }
        s = fmax(s, fmax(fabs(wx), fabs(wy)));
        if (count == 1) { w2x = wx; w2y = wy; a2 = ia; b2 = ib; count = 2; }
        else { w3x = wx; w3y = wy; a3 = ia; b3 = ib; count = 3; }
    }
    /* Witness points and normal, as the numba kernel computes them. */
    const double *A1 = A + 2 * a1, *A2 = A + 2 * a2, *A3 = A + 2 * a3;
    const double *B1 = B + 2 * b1, *B2 = B + 2 * b2, *B3 = B + 2 * b3;
    double pax, pay, pbx, pby;
    if (count == 1) { pax = A1[0]; pay = A1[1]; pbx = B1[0]; pby = B1[1]; }
    else if (count == 2) {
        pax = ox + l1 * (A1[0] - ox) + l2 * (A2[0] - ox); pay = oy + l1 * (A1[1] - oy) + l2 * (A2[1] - oy);
        pbx = ox + l1 * (B1[0] - ox) + l2 * (B2[0] - ox); pby = oy + l1 * (B1[1] - oy) + l2 * (B2[1] - oy);
    } else {
        pax = ox + l1 * (A1[0] - ox) + l2 * (A2[0] - ox) + l3 * (A3[0] - ox);
        pay = oy + l1 * (A1[1] - oy) + l2 * (A2[1] - oy) + l3 * (A3[1] - oy);
        pbx = ox + l1 * (B1[0] - ox) + l2 * (B2[0] - ox) + l3 * (B3[0] - ox);
        pby = oy + l1 * (B1[1] - oy) + l2 * (B2[1] - oy) + l3 * (B3[1] - oy);
    }
    double dist, nx = 0, ny = 0;
    if (status == 2) { dist = 0; pax = 0.5 * (pax + pbx); pay = 0.5 * (pay + pby); pbx = pax; pby = pay; }
    else {
        dist = sqrt(xx * xx + xy * xy);
        double ex = w2x - w1x, ey = w2y - w1y, L = sqrt(ex * ex + ey * ey);
        if (count == 2 && L > 0) { nx = -ey / L; ny = ex / L; if (nx * xx + ny * xy > 0) { nx = -nx; ny = -ny; } }
        else if (dist > 0) { nx = -xx / dist; ny = -xy / dist; }
    }
    out7[0] = pax; out7[1] = pay; out7[2] = pbx; out7[3] = pby; out7[4] = nx; out7[5] = ny; out7[6] = iters;
    return dist;
}

/* out[p] = distance of polygon p of A to polygon p of B (convex, one part each). */
volatile double gjk2d_sink; /* keeps the witness computation alive */

void batch_gjk2d(const double *VA, const int64_t *offA, const double *VB, const int64_t *offB, int64_t N, double *out) {
    double w[7], acc = 0;
    for (int64_t p = 0; p < N; p++) {
        out[p] = gjk2d(VA + 2 * offA[p], offA[p + 1] - offA[p], VB + 2 * offB[p], offB[p + 1] - offB[p], w);
        acc += w[0] + w[5];
    }
    gjk2d_sink = acc;
}
"""


def build_c_peer():
    """Compile the C port of _gjk2d with ``cc -O2``; None when no compiler is found."""
    import ctypes
    import shutil
    import subprocess
    import tempfile

    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        return None
    d = tempfile.mkdtemp(prefix="polyworld-bench-")
    src, lib = os.path.join(d, "gjk2d.c"), os.path.join(d, "libgjk2d.so")
    with open(src, "w") as f:
        f.write(C_SOURCE)
    try:
        subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", lib, src, "-lm"], check=True, capture_output=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return ctypes.CDLL(lib)


def interleaved_best(fns, repeats):
    """Best wall time of each callable, timed round-robin so load drift hits all alike."""
    for f in fns.values():
        f()  # warm-up (compile or load from the cache)
    best = {k: math.inf for k in fns}
    for _ in range(repeats):
        for k, f in fns.items():
            t0 = time.perf_counter()
            f()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pairs", type=int, default=100_000)
    ap.add_argument("--pymunk-pairs", type=int, default=20_000)
    ap.add_argument("--calls", type=int, default=5_000, help="pairs for the one-call-from-Python rows")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pairs3d", type=int, default=100_000, help="pairs of 8-vertex polyhedra (0: skip 3D)")
    ap.add_argument("--pool3d", type=int, default=2_000, help="distinct polyhedra the 3D pairs are drawn from")
    ap.add_argument("--naive-pairs", type=int, default=1_000, help="3D pairs checked against brute force")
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
    dist_c = np.empty(N)
    hit = np.empty(N, dtype=np.bool_)
    d_k = np.empty(N)
    pa = np.empty((N, 2))
    pb = np.empty((N, 2))
    R0 = np.ascontiguousarray(A[0])

    cc = (SA.vertices, SA.offsets, SB.vertices, SB.offsets, 1, 1)
    batched = {
        "batch_distance convex kernel, 1 thread": lambda: _run(_batch_distance_convex, False, *cc, dist),
        f"batch_distance convex kernel, {THREADS} threads": lambda: _run(_batch_distance_convex, True, *cc, dist),
        "batch_distance part-pair kernel, 1 thread": lambda: _run(_batch_distance, False, *aa, dist),
        "pw.batch_distance(PolygonSet, PolygonSet)": lambda: pw.batch_distance(SA, SB),
        "batch_intersects convex kernel, 1 thread": lambda: _run(_batch_intersects_convex, False, *cc, hit),
        f"batch_intersects convex kernel, {THREADS} threads": lambda: _run(_batch_intersects_convex, True, *cc, hit),
        "batch_intersects part-pair kernel, 1 thread": lambda: _run(_batch_intersects, False, *aa, hit),
        "_distances_to_set, 1 robot to N obstacles": lambda: _distances_to_set(
            R0, SB.vertices, SB.offsets, SB.part_offsets, d_k, pa, pb
        ),
    }
    lib = build_c_peer()
    if lib is not None:
        import ctypes

        P = ctypes.c_void_p
        c_args = (
            P(SA.vertices.ctypes.data),
            P(SA.offsets.ctypes.data),
            P(SB.vertices.ctypes.data),
            P(SB.offsets.ctypes.data),
            ctypes.c_int64(N),
            P(dist_c.ctypes.data),
        )
        batched["same GJK in C (cc -O2), 1 thread"] = lambda: lib.batch_gjk2d(*c_args)
    t_batched = {k: v / N for k, v in interleaved_best(batched, args.repeats).items()}

    # One call from Python: the public wrappers on Polygons.
    k = min(N, args.calls)
    PA, PB = SA.polygons[:k], SB.polygons[:k]

    def one_by_one(f):
        def run():
            for a, b in zip(PA, PB):
                f(a, b)

        return run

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
        for sa, sb in shapes[:k]:
            try:
                sa.shapes_collide(sb)
            except AssertionError:  # pymunk 7.4 raises for shapes that do not touch
                pass

    calls = {
        "pw.distance(A, B), one call": one_by_one(pw.distance),
        "pw.closest_points(A, B), one call": one_by_one(pw.closest_points),
        "pw.intersects(A, B), one call": one_by_one(pw.intersects),
        "pymunk Shape.shapes_collide, one call": pymunk_run,
    }
    t_calls = {name: v / k for name, v in interleaved_best(calls, max(1, args.repeats // 2)).items()}
    t_pm = t_calls["pymunk Shape.shapes_collide, one call"]
    t_c = t_batched.get("same GJK in C (cc -O2), 1 thread")

    # Consistency of what was timed (a sanity line, not a test).
    ref = pw.batch_intersects(SA[:kp], SB[:kp])
    pm_hit = np.zeros(kp, dtype=bool)
    for i, (sa, sb) in enumerate(shapes):
        try:
            pm_hit[i] = len(sa.shapes_collide(sb).points) > 0
        except AssertionError:
            pm_hit[i] = False
    _run(_batch_distance_convex, False, *cc, dist)

    print(f"polyworld geometry benchmark: {N:,} pairs of random convex 8-gons ({np.mean(dist == 0):.0%} overlap)")
    print(f"best of {args.repeats} interleaved repeats; threads of the threaded rows: {THREADS}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cpus")
    print()
    _print_table(list(t_batched.items()) + list(t_calls.items()), [("x C GJK", t_c, 2), ("x pymunk", t_pm, 4)])
    print()
    t_over = t_calls["pw.distance(A, B), one call"] - t_batched["batch_distance convex kernel, 1 thread"]
    print(f"one-call overhead of pw.distance over the batched kernel: {t_over * 1e9:.0f} ns per call")
    if t_c:
        print(f"C port agrees with the numba kernel: max |difference| {np.max(np.abs(dist_c - dist)):.1e}")
    print(
        f"agreement on {kp:,} pairs: contact test vs pymunk {np.mean(pm_hit == ref):.4%}, "
        f"(GJK distance == 0) vs contact test {np.mean((dist[:kp] == 0.0) == ref):.4%}"
    )
    if args.pairs3d > 0:
        bench3d(args)


if __name__ == "__main__":
    main()
