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

Culling: a uniform grid over the edges
--------------------------------------
Testing every ray against every edge costs ``rays x edges``.  :func:`lidar_grid`
builds, once per world, a uniform grid of square cells over the edges' bounding box
(a few cells per edge) and lists in each cell the edges whose bounding box,
padded by ``delta = LIDAR_GRID_PAD * s`` (:mod:`polyworld.constants`), meets it.
:func:`_cast_ray_grid` walks the cells the ray crosses in order of ``t`` (the
incremental traversal of Amanatides & Woo 1987, "A fast voxel traversal algorithm
for ray tracing", Eurographics), tests the listed edges with the formula above, and
stops once the next cell starts beyond ``best + delta``; :func:`_cast_rays_grid_scaled`
casts all the rays of a lidar in one call.  The result equals the brute force
:func:`_cast_ray` bit for bit:

- each edge's ``t`` and ``s`` are computed from the same floats by the same
  operations, and the answer, ``min(max_range, min t)`` over the edges that pass the
  tests, does not depend on the order the edges are visited in or on repeats;
- every edge that passes is visited: its computed hit lies within round-off of the
  true point ``o + t u`` of the edge, so within ``delta`` of the edge's box, hence in
  every cell near that point, and the traversal (whose own round-off is far below
  ``delta``) visits one of those cells before the next cell's start exceeds
  ``t + delta``.
"""

from __future__ import annotations

import math

import numpy as np

from polyworld._numba import kernel
from polyworld.constants import LIDAR_GRID_PAD, length_scale
from polyworld.errors import GeometryError
from polyworld.geometry.polygon import pack_parts

__all__ = ["cast_rays", "ray_angles", "lidar_grid", "lidar_arrays"]

# Layout of the grid's float array ``G`` (see lidar_grid): a header, then the edges.
G_X0, G_Y0, G_H, G_INV_H, G_NX, G_NY, G_PAD, G_NE = range(8)
G_HEADER = 8


@kernel(inline=True)
def _ray_edge(px, py, ex, ey, ox, oy, ux, uy, best):
    """``best`` lowered to ``t`` where the ray ``o + t u`` (``t >= 0``) meets the edge
    ``p + s e`` (``0 <= s <= 1``) before ``best``; a ray parallel to the edge meets none.

    Branch-free: ``t`` and ``s`` are always computed and one select keeps or drops
    ``t``; for a parallel edge (``den = 0``) they are divided by 1 instead, and the
    ``den != 0`` term drops them.  The test is the same as the branching one it
    replaced, for every input: ``den != 0``, then ``not (t < 0 or t >= best)`` (a NaN
    ``t`` passes, as before), then ``0 <= s <= 1``.  Without branches a cell's edges
    cost no mispredicted jumps: which of them a ray meets is data, not a pattern a
    branch predictor learns.
    """
    den = ux * ey - uy * ex
    d = den if den != 0.0 else 1.0  # parallel: any nonzero divisor, the result is dropped
    wx = px - ox
    wy = py - oy
    t = (wx * ey - wy * ex) / d
    s = (wx * uy - wy * ux) / d
    keep = (den != 0.0) & (not ((t < 0.0) | (t >= best))) & (s >= 0.0) & (s <= 1.0)
    return t if keep else best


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
            best = _ray_edge(px, py, ex, ey, ox, oy, ux, uy, best)
    return best


@kernel
def _cast_rays(W, woff, ox, oy, theta, angles, max_range, out):
    """``out[r]`` = range of the ray at angle ``theta + angles[r]`` from ``(ox, oy)``."""
    for r in range(angles.shape[0]):
        a = theta + angles[r]
        out[r] = _cast_ray(W, woff, ox, oy, math.cos(a), math.sin(a), max_range)


def lidar_grid(W, woff, cells_per_edge: float = 4.0) -> tuple[np.ndarray, np.ndarray]:
    """A uniform grid over the edges of packed convex parts, for :func:`_cast_rays_grid`.

    Parameters
    ----------
    W, woff : ndarray (M, 2), (K + 1,)
        Packed convex parts (:func:`polyworld.geometry.polygon.pack_parts`,
        :attr:`polyworld.sim.world.World.packed`); edge ``i`` of part ``j`` runs from
        ``W[i]`` to the next vertex of the part.
    cells_per_edge : float
        Cells per edge of the grid (positive): a cost knob only, the ranges are those
        of the brute force whatever it is.  Finer grids test fewer edges per ray and
        walk more cells.

    Returns
    -------
    G : ndarray float64
        ``G[:G_HEADER]`` = ``(x0, y0, h, 1 / h, nx, ny, delta, E)``: the grid's lower
        corner, cell side, cell counts, the padding ``delta = LIDAR_GRID_PAD * s``
        and the number of edges; then edge ``e`` as ``(p_x, p_y, e_x, e_y)`` at
        ``G[G_HEADER + 4 e :]`` (start point and ``end - start``, the same floats
        :func:`_cast_ray` forms).
    C : ndarray int64
        ``C[:nx ny + 1]`` cell starts (cell ``c = ix + nx iy``), then the edge
        indices of cell ``c`` at ``C[nx ny + 1 + C[c] : nx ny + 1 + C[c + 1]]``.

    Examples
    --------
    >>> from polyworld.geometry.polygon import pack_parts
    >>> from polyworld.geometry.polygon import Polygon
    >>> W, woff, _ = pack_parts([Polygon.box(1, 1, center=(2.0, 0.0))])
    >>> G, C = lidar_grid(W, woff)
    >>> n_cells = int(G[G_NX] * G[G_NY])
    >>> int(G[G_NE]), bool(C[n_cells] == len(C) - n_cells - 1)  # 4 edges; the last start ends the lists
    (4, True)
    """
    if not (isinstance(cells_per_edge, (int, float, np.integer, np.floating)) and 0 < cells_per_edge < math.inf):
        raise GeometryError(f"cells_per_edge (current value: {cells_per_edge!r}) must be positive and finite")
    W = np.ascontiguousarray(W, dtype=np.float64)
    woff = np.ascontiguousarray(woff, dtype=np.int64)
    if W.ndim != 2 or W.shape[1] != 2 or woff.ndim != 1 or woff.shape[0] < 1 or woff[-1] != W.shape[0]:
        raise GeometryError(
            f"W, woff (shapes {W.shape}, {woff.shape}) must be packed convex parts: (M, 2) vertices and "
            "(K + 1,) offsets ending at M"
        )
    i = np.arange(W.shape[0], dtype=np.int64)
    part = np.searchsorted(woff, i, side="right") - 1
    k = np.where(i + 1 < woff[part + 1], i + 1, woff[part])
    P = W[i]
    Ed = W[k] - P  # the end minus the start, as _cast_ray computes it
    E = P.shape[0]
    delta = LIDAR_GRID_PAD * length_scale(W)
    if E == 0:
        G = np.array([0.0, 0.0, 1.0, 1.0, 1.0, 1.0, delta, 0.0])
        return G, np.zeros(2, dtype=np.int64)
    lo = np.minimum(P, W[k]) - delta
    hi = np.maximum(P, W[k]) + delta
    x0, y0 = lo.min(axis=0) - delta
    x1, y1 = hi.max(axis=0) + delta
    width, height = x1 - x0, y1 - y0
    h0 = max(math.sqrt(width * height / (E * cells_per_edge)), width / 256, height / 256)
    nx = max(1, int(round(width / h0)))
    ny = max(1, int(round(height / h0)))
    h = max(width / nx, height / ny)  # square cells covering the box
    inv_h = 1.0 / h
    ix0 = np.clip(np.floor((lo[:, 0] - x0) * inv_h).astype(np.int64), 0, nx - 1)
    ix1 = np.clip(np.floor((hi[:, 0] - x0) * inv_h).astype(np.int64), 0, nx - 1)
    iy0 = np.clip(np.floor((lo[:, 1] - y0) * inv_h).astype(np.int64), 0, ny - 1)
    iy1 = np.clip(np.floor((hi[:, 1] - y0) * inv_h).astype(np.int64), 0, ny - 1)
    cells, edges = [], []
    for e in range(E):
        for iy in range(iy0[e], iy1[e] + 1):
            for ix in range(ix0[e], ix1[e] + 1):
                cells.append(ix + nx * iy)
                edges.append(e)
    cells = np.asarray(cells, dtype=np.int64)
    edges = np.asarray(edges, dtype=np.int64)
    order = np.argsort(cells, kind="stable")
    starts = np.zeros(nx * ny + 1, dtype=np.int64)
    np.cumsum(np.bincount(cells, minlength=nx * ny), out=starts[1:])
    C = np.concatenate([starts, edges[order]])
    G = np.empty(G_HEADER + 4 * E)
    G[:G_HEADER] = (x0, y0, h, inv_h, nx, ny, delta, E)
    G[G_HEADER:] = np.column_stack([P, Ed]).reshape(-1)
    return G, C


@kernel(inline=True, numpy_errors=True)
def _hit_edges(G, C, base, c, ox, oy, ux, uy, best):
    """``best`` lowered to the ray's ``t`` at each edge of cell ``c`` it meets
    (:func:`_ray_edge`); the cell's edge list starts at ``C[base + C[c]]``."""
    for q in range(base + C[c], base + C[c + 1]):
        g = G_HEADER + 4 * C[q]
        px = G[g]
        py = G[g + 1]
        ex = G[g + 2]
        ey = G[g + 3]
        best = _ray_edge(px, py, ex, ey, ox, oy, ux, uy, best)
    return best


@kernel(inline=True, numpy_errors=True)
def _clip_slab(o, u, r, lo, hi, t0, t1):
    """``[t0, t1]`` cut to the ``t`` at which the ray ``o + t u`` (one coordinate, ``r = 1 / u``) lies in
    ``[lo, hi]``, and whether it ever does: False for a ray parallel to the slab outside it."""
    if u != 0.0:
        ta = (lo - o) * r
        tb = (hi - o) * r
        if ta > tb:
            ta, tb = tb, ta
        return max(t0, ta), min(t1, tb), True
    return t0, t1, not (o < lo or o > hi)


@kernel(inline=True, numpy_errors=True)
def _axis_step(o, u, r, i, n, lo, h):
    """Amanatides & Woo's quantities along one axis for a ray ``o + t u`` (``r = 1 / u``) in cell ``i`` of
    ``n`` cells of side ``h`` from ``lo``: the step of the cell index (+-1, 0 along the other axis), the
    boundary crossings left, the ``t`` of the next boundary and the ``t`` between two boundaries."""
    if u > 0.0:
        return 1, n - 1 - i, (lo + (i + 1) * h - o) * r, h * r
    if u < 0.0:
        return -1, i, (lo + i * h - o) * r, -h * r
    return 0, 0, np.inf, 0.0


@kernel(inline=True, numpy_errors=True)
def _cast_ray_grid(G, C, ox, oy, ux, uy, max_range):
    """:func:`_cast_ray` through the grid of :func:`lidar_grid`: the same result, bit for bit
    (module docstring), visiting only the cells the ray crosses before its first hit."""
    best = max_range
    if G[G_NE] == 0.0:
        return best
    x0 = G[G_X0]
    y0 = G[G_Y0]
    h = G[G_H]
    inv_h = G[G_INV_H]
    nx = int(G[G_NX])
    ny = int(G[G_NY])
    pad = G[G_PAD]
    base = nx * ny + 1
    x1 = x0 + nx * h
    y1 = y0 + ny * h
    # Traversal quantities need no exactness (the padding covers their round-off):
    # reciprocals instead of divisions.
    rx = 1.0 / ux if ux != 0.0 else np.inf
    ry = 1.0 / uy if uy != 0.0 else np.inf
    t0 = 0.0
    t1 = max_range + pad
    if not (x0 <= ox <= x1 and y0 <= oy <= y1):
        # From outside: clip the ray to the grid's box (no edge lies outside it, by
        # more than the padding), and start at the cell where it enters.
        t0, t1, crosses = _clip_slab(ox, ux, rx, x0, x1, t0, t1)
        if not crosses:
            return best
        t0, t1, crosses = _clip_slab(oy, uy, ry, y0, y1, t0, t1)
        if not crosses or t0 > t1:
            return best
    # The cell of the entry point, then Amanatides & Woo's traversal: tx, ty are the t
    # at which the ray crosses the next vertical and the next horizontal cell boundary,
    # dtx, dty the t between two of them; the cell index c = ix + nx iy moves by
    # sx = +-1 across a vertical boundary and by sy = +-nx across a horizontal one, and
    # mx, my count the crossings left in x and in y before the ray leaves the grid.
    ix = min(max(int(math.floor((ox + t0 * ux - x0) * inv_h)), 0), nx - 1)
    iy = min(max(int(math.floor((oy + t0 * uy - y0) * inv_h)), 0), ny - 1)
    sx, mx, tx, dtx = _axis_step(ox, ux, rx, ix, nx, x0, h)
    sy, my, ty, dty = _axis_step(oy, uy, ry, iy, ny, y0, h)
    sy *= nx
    c = ix + nx * iy
    while True:
        best = _hit_edges(G, C, base, c, ox, oy, ux, uy, best)
        # the next cell starts at min(tx, ty): stop when no hit can lie beyond that
        across_x = tx < ty
        t_next = tx if across_x else ty
        if t_next > best + pad or t_next > t1:
            break
        if across_x:
            c += sx
            tx += dtx
            mx -= 1
            if mx < 0:
                break
        else:
            c += sy
            ty += dty
            my -= 1
            if my < 0:
                break
    return best


@kernel(numpy_errors=True, allocates=False)
def _cast_rays_grid_scaled(G, C, ox, oy, theta, angles, max_range, scale, out, i0):
    """``out[i0 + r]`` = range of the ray at angle ``theta + angles[r]`` from ``(ox, oy)``, through the grid,
    divided by ``scale``: all the rays of a lidar in one call (an observation writes ``range / max_range``
    into its float32 entries; :func:`_cast_rays_grid` is ``scale = 1``, which changes no bit)."""
    for r in range(angles.shape[0]):
        a = theta + angles[r]
        out[i0 + r] = _cast_ray_grid(G, C, ox, oy, math.cos(a), math.sin(a), max_range) / scale


@kernel(numpy_errors=True, allocates=False)
def _cast_rays_grid(G, C, ox, oy, theta, angles, max_range, out):
    """``out[r]`` = range of the ray at angle ``theta + angles[r]`` from ``(ox, oy)``, through the grid
    (equal to :func:`_cast_rays` on the world the grid was built from)."""
    _cast_rays_grid_scaled(G, C, ox, oy, theta, angles, max_range, 1.0, out, 0)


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


def lidar_arrays(n_rays: int, W, woff) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The lidar of an environment as kernel arguments: ``(angles, G, C)``.

    ``angles`` are :func:`ray_angles` ``(n_rays)`` (empty for ``n_rays = 0``) and
    ``G, C`` the culling grid of :func:`lidar_grid` over the packed world ``W, woff``
    (built once per world; an empty grid when there are no rays).

    Examples
    --------
    >>> from polyworld.geometry.polygon import pack_parts
    >>> from polyworld.geometry.polygon import Polygon
    >>> W, woff, _ = pack_parts([Polygon.box(1, 1, center=(2.0, 0.0))])
    >>> angles, G, C = lidar_arrays(4, W, woff)
    >>> out = np.empty(4)
    >>> _cast_rays_grid(G, C, 0.0, 0.0, 0.0, angles, 5.0, out)
    >>> out.round(12).tolist()
    [1.5, 5.0, 5.0, 5.0]
    """
    if n_rays == 0:
        return np.zeros(0), *lidar_grid(np.zeros((0, 2)), np.zeros(1, dtype=np.int64))
    return ray_angles(n_rays), *lidar_grid(W, woff)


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

    >>> from polyworld.geometry.polygon import Polygon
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
    G, C = lidar_grid(W, woff)
    _cast_rays_grid(G, C, float(o[0]), float(o[1]), theta, A, float(max_range), out)
    return out
