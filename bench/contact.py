"""The contact test's two support searches, scan and walk, side by side in one run.

``polyworld.geometry.contact._intersects_convex`` finds each edge's applicable vertex by scanning
all vertex pairs when ``n * m <= _SCAN_MAX_PAIRS`` and by the O(n + m) monotone walk
otherwise.  This prints the time per pair of both searches for randomly turned regular
n-gons, 30-40 % of the pairs overlapping, so the switch point can be checked on any
machine (a performance switch, not a tolerance: both answer the same,
tests/geometry/test_contact.py).

Run: ``.venv/bin/python bench/contact.py``.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

from polyworld._numba import kernel
from polyworld.geometry.contact import _SCAN_MAX_PAIRS, _separated_scan, _separated_walk

PAIRS = 20_000
REPEATS = 5


@kernel
def _test_all(V, n, walk, hits):
    """``hits[p]``: whether the n-gons ``V[2p]`` and ``V[2p + 1]`` meet, by the walk or by the scan."""
    for p in range(hits.shape[0]):
        R = V[2 * p, :n]
        O = V[2 * p + 1, :n]
        if walk:
            hits[p] = not (_separated_walk(R, O, 0.0) or _separated_walk(O, R, 0.0))
        else:
            hits[p] = not (_separated_scan(R, O, 0.0) or _separated_scan(O, R, 0.0))


def _pairs(n: int, rng) -> np.ndarray:
    t = 2 * math.pi * np.arange(n) / n
    V = np.empty((2 * PAIRS, n, 2))
    for k in range(2 * PAIRS):
        a = rng.uniform(0, 2 * math.pi)
        c = rng.uniform(-2.6, 2.6, 2) if k % 2 else np.zeros(2)
        V[k] = np.c_[np.cos(t + a), np.sin(t + a)] + c
    return V


def _time(walk, V, n, hits) -> float:
    _test_all(V, n, walk, hits)  # compile and warm
    best = math.inf
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        _test_all(V, n, walk, hits)
        best = min(best, time.perf_counter() - t0)
    return 1e9 * best / hits.shape[0]


def main():
    rng = np.random.default_rng(0)
    print(f"_SCAN_MAX_PAIRS = {_SCAN_MAX_PAIRS} (scan when n * m <= it); load average {os.getloadavg()[0]:.1f}")
    print("| n-gons | n * m | scan (ns/pair) | walk (ns/pair) | scan / walk | overlapping |")
    print("|---:|---:|---:|---:|---:|---:|")
    for n in (4, 6, 8, 12, 16, 32):
        V = _pairs(n, rng)
        h1 = np.zeros(PAIRS, dtype=np.bool_)
        h2 = np.zeros(PAIRS, dtype=np.bool_)
        ts = _time(False, V, n, h1)
        tw = _time(True, V, n, h2)
        assert np.array_equal(h1, h2)
        print(f"| {n} | {n * n} | {ts:.0f} | {tw:.0f} | {ts / tw:.2f} | {h1.mean():.2f} |", flush=True)


if __name__ == "__main__":
    main()
