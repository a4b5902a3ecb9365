"""Exact lidar: rays cast against polygon edges.

A ray from ``o`` in direction ``u`` (unit) meets the edge ``p + s e`` (``s`` in
``[0, 1]``) where ``o + t u = p + s e``.  With the 2D cross product
``a x b = a_x b_y - a_y b_x`` and ``w = p - o`` (Ericson 2005, section 5.1.9.1, for
segments; here one side is a ray):

    t = (w x e) / (u x e),     s = (w x u) / (u x e).

The hit is the smallest ``t >= 0`` with ``0 <= s <= 1`` over all edges (closed
edges: grazing a vertex counts).  An edge parallel to the ray (``u x e = 0``) is met,
if at all, at its end vertices, which its neighbouring edges report.  Edges of convex
parts are used: a ray from outside an obstacle reaches its boundary before any
interior diagonal of its decomposition, so the first hit is the same.
"""

from __future__ import annotations

import math

import numpy as np
from ._numba import kernel

from .errors import GeometryError
from .polygon import pack_parts

__all__ = ["cast_rays", "ray_angles"]


@kernel
def _cast_ray(W, woff, ox, oy, ux, uy, max_range):
    """Distance along the ray ``o + t u`` to the first edge of any part, capped at ``max_range``."""
    best = max_range
    K = woff.shape[0] - 1
    for j in range(K):
        a = woff[j]
        b = woff[j + 1]
        for i in range(a, b):
            k = i + 1 if i + 1 < b else a
            px = W[i, 0]
            py = W[i, 1]
            ex = W[k, 0] - px
            ey = W[k, 1] - py
            den = ux * ey - uy * ex
            if den == 0.0:
                continue
            wx = px - ox
            wy = py - oy
            t = (wx * ey - wy * ex) / den
            if t < 0.0 or t >= best:
                continue
            s = (wx * uy - wy * ux) / den
            if s >= 0.0 and s <= 1.0:
                best = t
    return best


@kernel
def _cast_rays(W, woff, ox, oy, theta, angles, max_range, out):
    """``out[r]`` = range of the ray at angle ``theta + angles[r]`` from ``(ox, oy)``."""
    for r in range(angles.shape[0]):
        a = theta + angles[r]
        out[r] = _cast_ray(W, woff, ox, oy, math.cos(a), math.sin(a), max_range)


def ray_angles(n: int) -> np.ndarray:
    """``n`` ray angles evenly spaced over a full turn, the first straight ahead (0).

    Examples
    --------
    >>> (ray_angles(4) / np.pi).tolist()
    [0.0, 0.5, 1.0, 1.5]
    """
    if int(n) != n or n < 1:
        raise GeometryError(f"n (current value: {n!r}) must be an integer >= 1")
    return 2.0 * np.pi * np.arange(int(n)) / int(n)


def cast_rays(obstacles, origin, angles, max_range: float) -> np.ndarray:
    """Range of each ray from ``origin`` to the first obstacle edge, capped at ``max_range``.

    Parameters
    ----------
    obstacles : sequence of Polygon or array_like (n, 2)
        Obstacles in world coordinates (convex or not).
    origin : array_like
        ``(x, y)`` or a pose ``(x, y, theta)``; with a pose, ``angles`` are relative to
        ``theta`` (the robot's frame).
    angles : array_like (r,)
        Ray directions in radians.
    max_range : float
        Positive; rays that hit nothing within it report ``max_range``.

    Returns
    -------
    ndarray (r,)
        Distances in world units; 0 for a ray starting on an edge.

    Examples
    --------
    A unit square to the right of the origin, rays along +x, +y and -x:

    >>> from polyworld.polygon import Polygon
    >>> sq = Polygon.box(1, 1, center=(2.0, 0.0))
    >>> cast_rays([sq], (0.0, 0.0), [0.0, np.pi / 2, np.pi], 5.0).round(12).tolist()
    [1.5, 5.0, 5.0]
    """
    o = np.asarray(origin, dtype=np.float64)
    if o.shape not in ((2,), (3,)) or not np.all(np.isfinite(o)):
        raise GeometryError(f"origin (current value: {origin!r}) must be a finite point (x, y) or pose (x, y, theta)")
    A = np.asarray(angles, dtype=np.float64).reshape(-1)
    if not np.all(np.isfinite(A)):
        raise GeometryError(f"angles (current value: {angles!r}) must be finite")
    if not (isinstance(max_range, (int, float, np.floating, np.integer)) and math.isfinite(max_range) and max_range > 0):
        raise GeometryError(f"max_range (current value: {max_range!r}) must be positive and finite")
    W, woff, _ = pack_parts(list(obstacles))
    out = np.empty(A.shape[0])
    theta = float(o[2]) if o.shape == (3,) else 0.0
    _cast_rays(W, woff, float(o[0]), float(o[1]), theta, A, float(max_range), out)
    return out
