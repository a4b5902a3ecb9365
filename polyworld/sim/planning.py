"""A planner over theta-slices of the configuration-space obstacles (seed F.4).

The configuration space of a polygon robot is ``Q = SE(2)``; seed F.4 pictures its
obstacles as a stack of slices ``CO(theta_k)``, one per heading, each the union over
pairs of convex parts ``(R_l, O_j)`` of the Minkowski differences
``O_j ⊖ R_l(0, 0, theta_k)`` built by the star algorithm (seed F.3, eq. F.7;
:func:`polyworld.geometry.cspace._star`).  The robot at ``(x, y, theta_k)`` meets an obstacle
exactly when ``(x, y)`` lies in the slice.

The planner is a lattice over ``(x, y, theta)``: ``nx * ny`` cell centres ``h`` apart
times ``n_theta`` headings ``theta_k = 2 pi k / n_theta``.

Nodes.  Node ``(i, j, k)`` gets the clearance ``c = d((x_i, y_j), CO(theta_k))``: the
distance of its cell centre from the slice, which is the distance between the robot
at that pose and the obstacles (seed eq. F.10: ``d(A, B) = min |z|, z in A ⊖ B``).
It is computed exactly per convex C-obstacle (0 inside or on the boundary; otherwise
the least distance to an edge, Ericson 2005, "Real-Time Collision Detection",
sec. 5.1.2) and capped above the longest lattice motion.  A node is free when
``c > PLAN_MARGIN``.

Edges.  Neighbours (8 in ``(x, y)``, ``theta_k ± 1`` with wrap-around) are joined when
the straight motion between them is certified collision-free.  Along the motion
``q(t) = q_a + t (q_b - q_a)`` (heading along the shorter arc) no robot point moves
farther than ``D = |Δp| + r |Δθ|`` (``r`` = :attr:`Polygon.radius`, the largest
distance of a robot point from its reference point), so the clearance at ``q(t)`` is at
least ``max(c_a - t D, c_b - (1 - t) D)``: the motion keeps clearance above the margin
``m`` when ``(c_a - m) + (c_b - m) > D``.  Otherwise it is split at its midpoint, whose
clearance GJK computes (seed F.5, :func:`polyworld.geometry.gjk._gjk2d`), and each half is
certified the same way, up to ``PLAN_MAX_EVALS`` evaluations: conservative
advancement (Mirtich 1996) used as a certificate.  Every motion of a plan is certified
this way, including the links from the continuous start and goal poses to the
lattice and the shortcuts that smooth the path, so a plan is collision-free for the
continuous robot, not just at its waypoints.

Dynamics.  A holonomic robot may take every certified motion above.  A unicycle
(``dynamics="unicycle"``) moves only along its heading (forward or back) or turns in
place, so its planner keeps the same certified lattice and masks its edges: at a
heading ``theta_k`` that is a multiple of 45 degrees it may translate to the
8-neighbour along ``(cos theta_k, sin theta_k)`` or the opposite one; at every heading
it may rotate to ``theta_k ± 1``.  ``n_theta`` must be a multiple of 8 so that all eight
neighbour directions have a heading; headings in between are passed only while
turning.  (A translation along a heading such as 22.5 degrees never ends on a lattice
node, as ``tan(pi / 8)`` is irrational; moves like ``(2, 1)`` would need their own
off-lattice headings and a second certification of every edge, while the masked
lattice reuses the holonomic edges as they are, and the shortcuts below recover
any-angle segments.)  A continuous pose is linked to a lattice node by
rotate-drive-rotate: turn in place (by at most pi / 2, driving backwards when that
turns less) to face the node's cell, drive straight to it, turn to the node's heading;
each of the three motions is certified.  Shortcuts are rotate-drive-rotate motions
between waypoints of the path, certified the same way; consecutive rotations in place
merge when the merged rotation is certified, and collinear translations merge.  Every
step of a unicycle plan is therefore a pure rotation in place or a pure translation
along the heading.

Search.  Edge cost ``|Δp| + rotation_weight |Δθ|``: A* (heuristic: the straight-line
distance to the goal, admissible and consistent) for :meth:`Planner.plan`, Dijkstra
from the goal for :meth:`Planner.distance_field`.  Kernels are numba, built once per
world (:func:`get_planner` caches planners per world).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from polyworld._numba import kernel
from polyworld.constants import PLAN_MARGIN, PLAN_MAX_EVALS
from polyworld.geometry.contact import _intersects_convex_pose
from polyworld.geometry.cspace import _star
from polyworld.geometry.gjk import _gjk2d
from polyworld.geometry.grid import G_NX, G_NY, _grid_range
from polyworld.geometry.polygon import Polygon
from polyworld.geometry.se2 import _transform, _wrap_angle, as_pose, wrap_angle
from polyworld.sim.world import InfeasibleError, World, resolve_world

__all__ = [
    "Planner", "PlanResult", "DistanceField", "InfeasibleError", "get_planner", "densify", "lattice_resolution", "DYNAMICS",
    "DEFAULT_RESOLUTION", "MAX_NODES",
]  # fmt: skip

# Lattice directions (di, dj, dk); bit b of a node's edge mask means "edge along
# direction b"; the opposite direction of b is b ^ 1.
_DI = np.array([1, -1, 0, 0, 1, -1, 1, -1, 0, 0], dtype=np.int64)
_DJ = np.array([0, 0, 1, -1, 1, -1, -1, 1, 0, 0], dtype=np.int64)
_DK = np.array([0, 0, 0, 0, 0, 0, 0, 0, 1, -1], dtype=np.int64)
_NDIR = 10
#: Lattice direction along heading ``m * 45`` degrees, m = 0..7: (1, 0), (1, 1), (0, 1), (-1, 1), ...
_HEADING_DIRECTION = (0, 4, 2, 7, 1, 5, 3, 6)

#: Radius, in lattice steps, of the neighbourhood searched when a continuous pose is
#: linked to lattice nodes (two nearest headings).
_ATTACH_STEPS = 2

#: Largest heading change of one shortcut motion (radians): keeps "the shorter arc"
#: unambiguous for followers that interpolate between waypoints.
_SHORTCUT_MAX_DTHETA = 0.5 * math.pi

#: Motion models a planner plans for (see the module docstring, Dynamics).
DYNAMICS = ("holonomic", "unicycle")

#: Largest lattice the planner builds (nodes).  A node costs about 19 bytes of grids
#: (clearance float64, edges uint16, free flag, component label int64) and a search
#: about 64 more (distances, parents and the lazy heap of :meth:`Planner._run_search`):
#: about 330 MB at this size.
MAX_NODES = 4_000_000
_MAX_NODES = MAX_NODES

#: Lattice step (world units) of a planner built with default arguments on a world
#: small enough (:func:`lattice_resolution`): 100 x 100 cells on the default 10 x 10
#: world, fine enough for the layouts' narrowest passages (the piano's gap).
DEFAULT_RESOLUTION = 0.1

#: Default cost of turning, world units per radian (see :class:`Planner`).
_ROTATION_WEIGHT = 0.05


# ============================================================================ bundles
class Shapes(NamedTuple):
    """The robot and the obstacles as the planning kernels read them (:class:`Planner` packs them once).

    Python hands the kernels a plain tuple of these fields (numba's dispatcher types it in
    its compiled fast path); the kernels that Python calls rebuild the bundle first.
    """

    #: float64 (n, 2): the robot's convex parts in its local frame, and their offsets
    R: np.ndarray
    roff: np.ndarray
    #: the robot's radius about its reference point
    radius: float
    #: float64 (m, 2): the obstacles' convex parts, world frame, and their offsets
    W: np.ndarray
    woff: np.ndarray
    #: float64 (parts, 4): each part's bounding box ``(x0, y0, x1, y1)``
    wbox: np.ndarray
    #: the uniform grid over the parts (:mod:`polyworld.geometry.grid`): header and cell lists
    grid: np.ndarray
    gcells: np.ndarray


class Graph(NamedTuple):
    """The certified lattice as the search kernels read it."""

    #: uint16 (nx, ny, T): each node's edge mask (bit ``b``: an edge along direction ``b``)
    edges: np.ndarray
    #: float64 (10,): the cost of a move along each direction
    step_cost: np.ndarray
    #: int64 (10,) each: the directions' steps in i, j and heading
    DI: np.ndarray
    DJ: np.ndarray
    DK: np.ndarray
    #: the centre of cell (0, 0) and the lattice step
    x0: float
    y0: float
    h: float


class SearchWork(NamedTuple):
    """The arrays a search writes: distances and parents per node, and the lazy heap's keys and values."""

    dist: np.ndarray
    parent: np.ndarray
    hk: np.ndarray
    hv: np.ndarray


# ============================================================================ kernels
@kernel
def _point_convex_distance(V, s, e, px, py):
    """Distance from ``(px, py)`` to the closed convex CCW polygon ``V[s:e]``; 0 inside.

    Inside (boundary included) when the point is on the inner side of every edge line
    (seed F.1: the intersection of the negative half-planes); otherwise the least
    point-segment distance over the edges (Ericson 2005, sec. 5.1.2).
    """
    inside = True
    best = np.inf
    n = e - s
    for a in range(n):
        i = s + a
        j = s + (a + 1 if a + 1 < n else 0)
        ex = V[j, 0] - V[i, 0]
        ey = V[j, 1] - V[i, 1]
        wx = px - V[i, 0]
        wy = py - V[i, 1]
        if ex * wy - ey * wx < 0.0:  # right of a CCW edge: outside its half-plane
            inside = False
        ee = ex * ex + ey * ey
        t = (wx * ex + wy * ey) / ee if ee > 0.0 else 0.0
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
        dx = wx - t * ex
        dy = wy - t * ey
        d = math.sqrt(dx * dx + dy * dy)
        if d < best:
            best = d
    return 0.0 if inside else best


@kernel
def _build_cobstacles(Rloc, roff, W, woff, cos_t, sin_t, CV, coff, cbox):
    """Star-algorithm C-obstacles of every (heading, robot part, obstacle part).

    Polygon ``c = (k * P + p) * K + o`` is ``W_o ⊖ R_p(0, 0, theta_k)`` (seed F.3/F.4)
    with vertices ``CV[coff[c]:coff[c + 1]]`` and bounding box ``cbox[c]``.
    """
    P = roff.shape[0] - 1
    K = woff.shape[0] - 1
    T = cos_t.shape[0]
    work = np.empty((Rloc.shape[0], 2))
    pos = 0
    c = 0
    coff[0] = 0
    for k in range(T):
        ck = cos_t[k]
        sk = sin_t[k]
        for p in range(P):
            rs = roff[p]
            re = roff[p + 1]
            n = re - rs
            for i in range(n):
                work[i, 0] = ck * Rloc[rs + i, 0] - sk * Rloc[rs + i, 1]
                work[i, 1] = sk * Rloc[rs + i, 0] + ck * Rloc[rs + i, 1]
            for o in range(K):
                cnt = _star(work[:n], W[woff[o]:woff[o + 1]], CV[pos:])
                x0 = np.inf
                y0 = np.inf
                x1 = -np.inf
                y1 = -np.inf
                for q in range(pos, pos + cnt):
                    x0 = min(x0, CV[q, 0])
                    y0 = min(y0, CV[q, 1])
                    x1 = max(x1, CV[q, 0])
                    y1 = max(y1, CV[q, 1])
                cbox[c, 0] = x0
                cbox[c, 1] = y0
                cbox[c, 2] = x1
                cbox[c, 3] = y1
                pos += cnt
                c += 1
                coff[c] = pos
    return pos


@kernel
def _rasterize_clearance(CV, coff, cbox, per_slice, x0, y0, h, cap, clear):
    """``clear[i, j, k] = min(cap, d((x_i, y_j), CO(theta_k)))`` over the slice's convex pieces."""
    nx, ny, T = clear.shape
    clear[:, :, :] = cap
    for k in range(T):
        for c in range(k * per_slice, (k + 1) * per_slice):
            i0 = max(0, int(math.ceil((cbox[c, 0] - cap - x0) / h)))
            i1 = min(nx - 1, int(math.floor((cbox[c, 2] + cap - x0) / h)))
            j0 = max(0, int(math.ceil((cbox[c, 1] - cap - y0) / h)))
            j1 = min(ny - 1, int(math.floor((cbox[c, 3] + cap - y0) / h)))
            s = coff[c]
            e = coff[c + 1]
            for i in range(i0, i1 + 1):
                px = x0 + i * h
                for j in range(j0, j1 + 1):
                    if clear[i, j, k] == 0.0:
                        continue
                    d = _point_convex_distance(CV, s, e, px, y0 + j * h)
                    if d < clear[i, j, k]:
                        clear[i, j, k] = d


@kernel
def _bbox_gap(box, x, y):
    """Distance from ``(x, y)`` to the box ``(x0, y0, x1, y1)`` (0 inside)."""
    dx = max(box[0] - x, 0.0, x - box[2])
    dy = max(box[1] - y, 0.0, y - box[3])
    return math.sqrt(dx * dx + dy * dy)


@kernel
def _pose_clearance(shapes, x, y, th, cap, buf):
    """``min(cap, distance between the robot at (x, y, th) and the obstacles)`` by GJK (seed F.5).

    Obstacle parts whose bounding box is farther than ``rrad + best`` from ``(x, y)``
    are skipped: the robot lies in the disc of radius ``rrad`` about ``(x, y)``.  The
    parts tested are those the part grid ``(grid, gcells)`` (:mod:`polyworld.geometry.grid`)
    lists within ``rrad + cap`` of ``(x, y)``, a superset of those the box test keeps;
    the result, a minimum, does not depend on their order: it is the scan over all
    parts' bit for bit.
    """
    Rloc, roff, rrad, W, woff, wbox, grid, gcells = Shapes(*shapes)
    c = math.cos(th)
    s = math.sin(th)
    _transform(Rloc, x, y, c, s, buf)
    best = cap
    P = roff.shape[0] - 1
    nx = int(grid[G_NX])
    nc = nx * int(grid[G_NY])
    F = nc + 1 + gcells[nc]
    i0, i1, j0, j1 = _grid_range(grid, x, y, rrad + cap)
    for cj in range(j0, j1 + 1):
        for ci in range(i0, i1 + 1):
            cell = ci + nx * cj
            for q in range(nc + 1 + gcells[cell], nc + 1 + gcells[cell + 1]):
                o = gcells[q]
                if max(gcells[F + 2 * o], i0) != ci or max(gcells[F + 2 * o + 1], j0) != cj:
                    continue  # reported from another cell
                if _bbox_gap(wbox[o], x, y) - rrad >= best:
                    continue
                for p in range(P):
                    d = _gjk2d(buf[roff[p]:roff[p + 1]], W[woff[o]:woff[o + 1]])[0]
                    if d < best:
                        best = d
                        if best <= 0.0:
                            return 0.0
    return best


@kernel
def _pose_free(shapes, bounds, x, y, th, buf):
    """Exact test (seed F.2 contacts, :func:`polyworld.geometry.contact._intersects_convex_pose`):
    the robot at ``(x, y, th)`` lies inside the bounds and touches no obstacle part.

    The parts tested are those the part grid ``(grid, gcells)`` lists within ``rrad``
    of ``(x, y)`` whose box lies within ``rrad`` (the robot's disc); an "any" over them,
    the scan over all parts' result exactly (:mod:`polyworld.geometry.grid`).
    """
    Rloc, roff, rrad, W, woff, wbox, grid, gcells = Shapes(*shapes)
    c = math.cos(th)
    s = math.sin(th)
    _transform(Rloc, x, y, c, s, buf)
    for i in range(buf.shape[0]):
        if buf[i, 0] < bounds[0] or buf[i, 0] > bounds[2] or buf[i, 1] < bounds[1] or buf[i, 1] > bounds[3]:
            return False
    nx = int(grid[G_NX])
    nc = nx * int(grid[G_NY])
    F = nc + 1 + gcells[nc]
    i0, i1, j0, j1 = _grid_range(grid, x, y, rrad)
    for cj in range(j0, j1 + 1):
        for ci in range(i0, i1 + 1):
            cell = ci + nx * cj
            for q in range(nc + 1 + gcells[cell], nc + 1 + gcells[cell + 1]):
                o = gcells[q]
                if max(gcells[F + 2 * o], i0) != ci or max(gcells[F + 2 * o + 1], j0) != cj:
                    continue  # reported from another cell
                if _bbox_gap(wbox[o], x, y) > rrad:
                    continue
                for p in range(roff.shape[0] - 1):
                    if _intersects_convex_pose(Rloc[roff[p]:roff[p + 1]], W[woff[o]:woff[o + 1]], x, y, c, s):
                        return False
    return True


@kernel
def _certify(shapes, ax, ay, ath, dx, dy, dth, ca, cb, margin, budget, buf):
    """Whether the straight motion ``q(t) = (ax + t dx, ay + t dy, ath + t dth)``, t in [0, 1],
    keeps clearance above ``margin``, given clearances (or lower bounds) ``ca``, ``cb`` at its ends.

    Bisection on ``(c_0 - m) + (c_1 - m) > D (t_1 - t_0)`` with ``D = |(dx, dy)| + rrad |dth|``
    (module docstring); midpoint clearances by GJK, at most ``budget`` of them.
    """
    shapes = Shapes(*shapes)
    if ca <= margin or cb <= margin:
        return False
    D = math.sqrt(dx * dx + dy * dy) + shapes.radius * abs(dth)
    st0 = np.empty(64)
    st1 = np.empty(64)
    sc0 = np.empty(64)
    sc1 = np.empty(64)
    top = 0
    st0[0] = 0.0
    st1[0] = 1.0
    sc0[0] = ca
    sc1[0] = cb
    top = 1
    evals = 0
    while top > 0:
        top -= 1
        t0 = st0[top]
        t1 = st1[top]
        c0 = sc0[top]
        c1 = sc1[top]
        if (c0 - margin) + (c1 - margin) > D * (t1 - t0):
            continue
        if evals >= budget or top + 2 > 64:
            return False
        tm = 0.5 * (t0 + t1)
        # Capped at margin + the piece's bound: a midpoint that clear certifies both
        # halves at once ((cm - m) > D (t1 - t0) / 2), and the cap lets the distance
        # query skip every obstacle part farther away than that.
        cm = _pose_clearance(shapes, ax + tm * dx, ay + tm * dy, ath + tm * dth, margin + D * (t1 - t0), buf)
        evals += 1
        if cm <= margin:
            return False
        st0[top] = tm
        st1[top] = t1
        sc0[top] = cm
        sc1[top] = c1
        st0[top + 1] = t0
        st1[top + 1] = tm
        sc0[top + 1] = c0
        sc1[top + 1] = cm
        top += 2
    return True


@kernel
def _build_edges(clear, h, dth, margin, shapes, x0, y0, budget, DI, DJ, DK, edges):
    """Certify every lattice edge (forward directions 0, 2, 4, 6, 8 and their mirrors).

    Returns the number of edges that needed GJK bisection.
    """
    shapes = Shapes(*shapes)
    rrad = shapes.radius
    nx, ny, T = clear.shape
    buf = np.empty((shapes.R.shape[0], 2))
    edges[:, :, :] = 0
    hard = 0
    for i in range(nx):
        for j in range(ny):
            for k in range(T):
                ca = clear[i, j, k]
                if ca <= margin:
                    continue
                for b in range(0, 10, 2):
                    i2 = i + DI[b]
                    j2 = j + DJ[b]
                    if i2 < 0 or i2 >= nx or j2 < 0 or j2 >= ny:
                        continue
                    k2 = (k + DK[b]) % T
                    cb = clear[i2, j2, k2]
                    if cb <= margin:
                        continue
                    ddx = DI[b] * h
                    ddy = DJ[b] * h
                    ddt = DK[b] * dth
                    D = math.sqrt(ddx * ddx + ddy * ddy) + rrad * abs(ddt)
                    ok = (ca - margin) + (cb - margin) > D
                    if not ok:
                        hard += 1
                        ok = _certify(shapes, x0 + i * h, y0 + j * h, k * dth, ddx, ddy, ddt, ca, cb, margin, budget, buf)
                    if ok:
                        edges[i, j, k] |= np.uint16(1 << b)
                        edges[i2, j2, k2] |= np.uint16(1 << (b ^ 1))
    return hard


@kernel(inline=True)
def _heap_swap(hk, hv, a, b):
    """Swap entries ``a`` and ``b`` of the binary heap of keys ``hk`` and values ``hv``."""
    tk = hk[a]
    hk[a] = hk[b]
    hk[b] = tk
    tv = hv[a]
    hv[a] = hv[b]
    hv[b] = tv


@kernel
def _heap_push(hk, hv, n, key, val):
    i = n
    hk[i] = key
    hv[i] = val
    while i > 0:
        p = (i - 1) >> 1
        if hk[p] <= hk[i]:
            break
        _heap_swap(hk, hv, p, i)
        i = p
    return n + 1


@kernel
def _heap_pop(hk, hv, n):
    key = hk[0]
    val = hv[0]
    n -= 1
    if n > 0:
        hk[0] = hk[n]
        hv[0] = hv[n]
        i = 0
        while True:
            l = 2 * i + 1
            if l >= n:
                break
            r = l + 1
            c = r if r < n and hk[r] < hk[l] else l
            if hk[i] <= hk[c]:
                break
            _heap_swap(hk, hv, c, i)
            i = c
    return key, val, n


@kernel
def _search(graph, src, src_cost, tgt_cost, gx, gy, use_heuristic, work):
    """Dijkstra (``use_heuristic`` False) or A* over the certified lattice.

    Multi-source: ``dist[src[q]] = src_cost[q]``.  With A* the heuristic is the
    straight-line distance from a node to ``(gx, gy)``; the search stops when the
    smallest ``f`` left reaches the best ``dist[u] + tgt_cost[u]`` found.  Returns
    ``(best_total, best_node, settled)``; ``work.parent`` holds the search tree.  Heap
    entries (arrays ``work.hk``, ``work.hv``) are lazy: an entry whose key exceeds the node's
    current ``f`` is stale.  ``best_node`` is -2 when the heap arrays are too small.
    """
    edges, step_cost, DI, DJ, DK, x0, y0, h = Graph(*graph)
    dist, parent, hk, hv = SearchWork(*work)
    nx, ny, T = edges.shape
    N = nx * ny * T
    flat = edges.reshape(N)
    # Flat index step of each lattice direction (headings wrap: see below).
    step = np.empty(_NDIR, dtype=np.int64)
    for b in range(_NDIR):
        step[b] = (DI[b] * ny + DJ[b]) * T + DK[b]
    dist[:] = np.inf
    parent[:] = -1
    cap = hk.shape[0]
    n = np.int64(0)  # not a literal 0: numba would compile _heap_push and _heap_pop once more for it
    for q in range(src.shape[0]):
        u = src[q]
        if src_cost[q] < dist[u]:
            dist[u] = src_cost[q]
            hu = 0.0
            if use_heuristic:
                hu = math.hypot(x0 + (u // (ny * T)) * h - gx, y0 + ((u // T) % ny) * h - gy)
            n = _heap_push(hk, hv, n, src_cost[q] + hu, u)
    best = np.inf
    best_node = -1
    settled = 0
    while n > 0:
        f, u, n = _heap_pop(hk, hv, n)
        du = dist[u]
        hu = 0.0
        if use_heuristic:
            if f >= best:
                break
            hu = math.hypot(x0 + (u // (ny * T)) * h - gx, y0 + ((u // T) % ny) * h - gy)
        if f > du + hu:
            continue  # stale entry
        settled += 1
        if tgt_cost[u] < np.inf and du + tgt_cost[u] < best:
            best = du + tgt_cost[u]
            best_node = u
        m = flat[u]
        if m == 0:
            continue
        k = u % T
        for b in range(_NDIR):
            if not (m >> b) & 1:
                continue
            v = u + step[b]
            if b == 8 and k == T - 1:
                v -= T  # heading T - 1 -> 0
            elif b == 9 and k == 0:
                v += T  # heading 0 -> T - 1
            nd = du + step_cost[b]
            if nd < dist[v]:
                dist[v] = nd
                parent[v] = u
                hv_ = 0.0
                if use_heuristic:
                    hv_ = math.hypot(x0 + (v // (ny * T)) * h - gx, y0 + ((v // T) % ny) * h - gy)
                if n == cap:
                    return np.inf, -2, settled  # heap full: the caller retries with more room
                n = _heap_push(hk, hv, n, nd + hv_, v)
    return best, best_node, settled


@kernel
def _components(edges, DI, DJ, DK, free, labels):
    """Connected components of the certified lattice (labels -1 for blocked nodes)."""
    nx, ny, T = edges.shape
    N = nx * ny * T
    flat = edges.reshape(N)
    fr = free.reshape(N)
    labels[:] = -1
    stack = np.empty(N, dtype=np.int64)
    nlab = 0
    for s in range(N):
        if labels[s] >= 0 or not fr[s]:
            continue
        labels[s] = nlab
        top = 1
        stack[0] = s
        while top > 0:
            top -= 1
            u = stack[top]
            m = flat[u]
            i = u // (ny * T)
            j = (u // T) % ny
            k = u % T
            for b in range(_NDIR):
                if (m >> b) & 1:
                    v = ((i + DI[b]) * ny + (j + DJ[b])) * T + (k + DK[b]) % T
                    if labels[v] < 0:
                        labels[v] = nlab
                        stack[top] = v
                        top += 1
        nlab += 1
    return nlab


@kernel
def _attach(lattice, shapes, steps, margin, link_margin, wrot, budget, q, cp, out_ids, out_cost):
    """Link the continuous pose ``q = (px, py, pth)`` (clearance ``cp``) to nearby free nodes.

    ``lattice`` is ``(clear, x0, y0, h, dth)``: the node clearances, the centre of cell
    (0, 0), the step and the heading step.  Candidates: the two lattice headings around
    ``pth`` and the cells within ``steps`` lattice steps whose clearance exceeds
    ``margin``; each straight motion is certified (:func:`_certify`) to keep clearance
    above ``link_margin``.  Writes node ids and motion costs; returns their number.
    """
    shapes = Shapes(*shapes)
    clear, x0, y0, h, dth = lattice
    px, py, pth = q[0], q[1], q[2]
    nx, ny, T = clear.shape
    buf = np.empty((shapes.R.shape[0], 2))
    u = _wrap_angle(pth) / dth
    if u < 0.0:
        u += T
    k0 = int(math.floor(u)) % T
    ic = int(round((px - x0) / h))
    jc = int(round((py - y0) / h))
    cnt = 0
    for kk in range(2):
        k = (k0 + kk) % T
        dt = _wrap_angle(k * dth - pth)
        for i in range(max(0, ic - steps), min(nx, ic + steps + 1)):
            for j in range(max(0, jc - steps), min(ny, jc + steps + 1)):
                cb = clear[i, j, k]
                if cb <= margin:
                    continue
                dx = x0 + i * h - px
                dy = y0 + j * h - py
                if _certify(shapes, px, py, pth, dx, dy, dt, cp, cb, link_margin, budget, buf):
                    out_ids[cnt] = (i * ny + j) * T + k
                    out_cost[cnt] = math.sqrt(dx * dx + dy * dy) + wrot * abs(dt)
                    cnt += 1
    return cnt


@kernel
def _shortcut(Q, C, margin, shapes, budget, max_dth, unicycle, keep, phis):
    """Greedy shortcutting: from waypoint ``a``, jump to the farthest ``b`` whose direct
    motion is certified, scanning forward until the first failure.  ``Q`` (K, 3) are the
    waypoints with headings unwrapped along the path, ``C`` their clearances.

    The direct motion is the straight one (:func:`_certify`; a heading change above
    ``max_dth`` ends the scan), or with ``unicycle`` rotate-drive-rotate
    (:func:`_rdr_link`; a jump to ``a + 1`` keeps the path's own move).  Writes the kept
    indices into ``keep`` and, for a unicycle, each jump's drive heading into ``phis``
    (NaN for the path's own moves; holonomic: NaN throughout); returns the number of
    kept indices.
    """
    shapes = Shapes(*shapes)
    K = Q.shape[0]
    buf = np.empty((shapes.R.shape[0], 2))
    n = 0
    keep[n] = 0
    n += 1
    a = 0
    while a < K - 1:
        best = a + 1
        best_phi = np.nan
        for b in range(a + 2, K):
            phi = np.nan
            if unicycle:
                ok, phi, _turn = _rdr_link(shapes, Q[a, 0], Q[a, 1], Q[a, 2], C[a], Q[b, 0], Q[b, 1], Q[b, 2], C[b], margin, budget,
                                           buf)  # fmt: skip
            else:
                dt = Q[b, 2] - Q[a, 2]
                if abs(dt) > max_dth:
                    break
                ok = _certify(shapes, Q[a, 0], Q[a, 1], Q[a, 2], Q[b, 0] - Q[a, 0], Q[b, 1] - Q[a, 1], dt, C[a], C[b], margin, budget,
                              buf)  # fmt: skip
            if not ok:
                break
            best = b
            best_phi = phi
        phis[n - 1] = best_phi
        keep[n] = best
        n += 1
        a = best
    return n


@kernel
def _rdr_link(shapes, ax, ay, ath, ca, bx, by, bth, cb, margin, budget, buf):
    """Certify the unicycle motion rotate-drive-rotate from pose ``a`` to pose ``b``.

    Turn in place at ``(ax, ay)`` from ``ath`` to the heading ``phi`` of the segment
    ``a -> b`` (or its opposite, driving backwards, whichever turn is shorter: at most
    pi / 2), drive straight to ``(bx, by)`` at heading ``phi``, turn in place from
    ``phi`` to ``bth`` along the shorter arc.  Each motion is certified by
    :func:`_certify` to keep clearance above ``margin`` (``ca``, ``cb``: clearances or
    lower bounds at ``a`` and ``b``; the two intermediate poses get theirs by GJK).
    When ``a`` and ``b`` share their position, only the turn ``ath -> bth``.

    Returns ``(ok, phi, cost_turn)``: ``phi`` unwrapped near ``ath`` and the total
    turning in radians (``|phi - ath| + |bth - phi|``).
    """
    shapes = Shapes(*shapes)
    dx = bx - ax
    dy = by - ay
    d = math.sqrt(dx * dx + dy * dy)
    if d == 0.0:
        r = _wrap_angle(bth - ath)
        ok = _certify(shapes, ax, ay, ath, 0.0, 0.0, r, ca, cb, margin, budget, buf)
        return ok, ath, abs(r)
    r1 = _wrap_angle(math.atan2(dy, dx) - ath)
    if r1 > 0.5 * math.pi:
        r1 -= math.pi  # drive backwards
    elif r1 < -0.5 * math.pi:
        r1 += math.pi
    phi = ath + r1
    r2 = _wrap_angle(bth - phi)
    cap = margin + d + shapes.radius * (abs(r1) + abs(r2))
    c1 = ca
    if r1 != 0.0:
        c1 = _pose_clearance(shapes, ax, ay, phi, cap, buf)
        if not _certify(shapes, ax, ay, ath, 0.0, 0.0, r1, ca, c1, margin, budget, buf):
            return False, phi, 0.0
    c2 = cb
    if r2 != 0.0:
        c2 = _pose_clearance(shapes, bx, by, phi, cap, buf)
    if not _certify(shapes, ax, ay, phi, dx, dy, 0.0, c1, c2, margin, budget, buf):
        return False, phi, 0.0
    if r2 != 0.0 and not _certify(shapes, bx, by, phi, 0.0, 0.0, r2, c2, cb, margin, budget, buf):
        return False, phi, 0.0
    return True, phi, abs(r1) + abs(r2)


@kernel
def _attach_unicycle(lattice, shapes, steps, margin, link_margin, wrot, budget, q, cp, out_ids, out_cost, out_phi):
    """:func:`_attach` for a unicycle: link ``q = (px, py, pth)`` to nearby free nodes by
    rotate-drive-rotate motions (:func:`_rdr_link`).

    Candidates: the cells within ``steps`` lattice steps, each at the two lattice
    headings around the heading ``phi`` the robot drives there with (around ``pth``
    for the cell the pose sits on exactly).  Writes node ids, motion costs (distance
    plus ``wrot`` times the turning) and ``phi``; returns their number.
    """
    shapes = Shapes(*shapes)
    clear, x0, y0, h, dth = lattice
    px, py, pth = q[0], q[1], q[2]
    nx, ny, T = clear.shape
    buf = np.empty((shapes.R.shape[0], 2))
    ic = int(round((px - x0) / h))
    jc = int(round((py - y0) / h))
    cnt = 0
    for i in range(max(0, ic - steps), min(nx, ic + steps + 1)):
        for j in range(max(0, jc - steps), min(ny, jc + steps + 1)):
            dx = x0 + i * h - px
            dy = y0 + j * h - py
            d = math.sqrt(dx * dx + dy * dy)
            face = pth
            if d > 0.0:
                r1 = _wrap_angle(math.atan2(dy, dx) - pth)
                if r1 > 0.5 * math.pi:
                    r1 -= math.pi
                elif r1 < -0.5 * math.pi:
                    r1 += math.pi
                face = pth + r1
            u = _wrap_angle(face) / dth
            if u < 0.0:
                u += T
            k0 = int(math.floor(u)) % T
            for kk in range(2):
                k = (k0 + kk) % T
                cb = clear[i, j, k]
                if cb <= margin:
                    continue
                ok, phi, turn = _rdr_link(shapes, px, py, pth, cp, x0 + i * h, y0 + j * h, k * dth, cb, link_margin, budget, buf)
                if ok:
                    out_ids[cnt] = (i * ny + j) * T + k
                    out_cost[cnt] = d + wrot * turn
                    out_phi[cnt] = phi
                    cnt += 1
    return cnt


@kernel(inline=True)
def _field_cube(nx, ny, x0, y0, h, ntheta, x, y, theta):
    """The lattice cube about a continuous pose: ``(i0, j0, k0, fu, fv, fw)``, its lowest node
    and the pose's fractions along its edges, clamped to the ``nx x ny`` lattice
    (:func:`_field_interp`)."""
    dth = 2.0 * math.pi / ntheta
    u = (x - x0) / h
    v = (y - y0) / h
    w = _wrap_angle(theta) / dth
    if w < 0.0:
        w += ntheta
    i0 = int(math.floor(u))
    j0 = int(math.floor(v))
    k0 = int(math.floor(w)) % ntheta
    fu = u - i0
    fv = v - j0
    fw = w - math.floor(w)
    if i0 < 0:
        i0 = 0
        fu = 0.0
    if i0 > nx - 2:
        i0 = max(0, nx - 2)
        fu = 1.0 if nx > 1 else 0.0
    if j0 < 0:
        j0 = 0
        fv = 0.0
    if j0 > ny - 2:
        j0 = max(0, ny - 2)
        fv = 1.0 if ny > 1 else 0.0
    fu = min(1.0, max(0.0, fu))
    fv = min(1.0, max(0.0, fv))
    return i0, j0, k0, fu, fv, fw


@kernel(inline=True)
def _cube_node(n, cube, nx, ny, ntheta, x0, y0, h, x, y):
    """Node ``n`` (0-7, ``n = 4 a + 2 b + c``: x, y and heading offsets) of the cube of
    :func:`_field_cube` (``cube``): ``(i, j, k, trilinear weight, |(x, y) - node|)``."""
    i0, j0, k0, fu, fv, fw = cube
    a = n >> 2
    b = (n >> 1) & 1
    c = n & 1
    ii = min(i0 + a, nx - 1)
    wa = fu if a == 1 else 1.0 - fu
    jj = min(j0 + b, ny - 1)
    wb = fv if b == 1 else 1.0 - fv
    kk = (k0 + c) % ntheta
    wc = fw if c == 1 else 1.0 - fw
    return ii, jj, kk, wa * wb * wc, math.hypot(x - (x0 + ii * h), y - (y0 + jj * h))


@kernel(inline=True)
def _blend_start():
    """The state ``(acc, best, allfin)`` of :func:`_field_interp`'s blend before its first node: no term, all known."""
    return 0.0, np.inf, True


@kernel(inline=True)
def _blend(state, known, g, wt, dxy):
    """One node's term of :func:`_field_interp`: state ``(acc, best, allfin)`` becomes ``(acc + wt g, min(best, g +
    dxy), allfin)`` when its value ``g`` is ``known``, else ``(acc, best, False)``."""
    acc, best, allfin = state
    if known:
        acc += wt * g
        if g + dxy < best:
            best = g + dxy
    else:
        allfin = False
    return acc, best, allfin


@kernel(inline=True)
def _blend_value(state):
    """The blend's value after the 8 nodes: the trilinear sum ``acc`` when every node was known, else ``best``."""
    acc, best, allfin = state
    return acc if allfin else best


@kernel(inline=True)
def _field_interp(grid, x0, y0, h, ntheta, x, y, theta, scale, unreachable):
    """Geodesic cost-to-goal at a continuous pose from the lattice field ``grid`` (nx, ny, ntheta).

    ``(x0, y0)`` is the centre of cell (0, 0), ``h`` the step, heading ``k`` is
    ``2 pi k / ntheta``.  Trilinear interpolation over the 8 surrounding nodes when all
    are finite; otherwise ``min(grid[node] + |(x, y) - node|)`` over the finite ones (an
    upper estimate that never reads across a C-obstacle thicker than ``h``); ``inf``
    when none is finite.  Poses off the lattice are clamped to its border cells.

    The grid's values are ``scale * grid[node]``, ``unreachable`` marking nodes with no
    finite value (``1.0, inf`` for a float grid; the uint16 goal-cell fields of
    :mod:`polyworld.sim.tasks` pass their quantum and 65535).
    """
    nx = grid.shape[0]
    ny = grid.shape[1]
    cube = _field_cube(nx, ny, x0, y0, h, ntheta, x, y, theta)
    state = _blend_start()
    for n in range(8):
        ii, jj, kk, wt, dxy = _cube_node(n, cube, nx, ny, ntheta, x0, y0, h, x, y)
        raw = grid[ii, jj, kk]
        state = _blend(state, raw != unreachable, scale * raw, wt, dxy)
    return _blend_value(state)


@kernel
def _field_lookup(grid, x0, y0, h, ntheta, x, y, theta):
    """:func:`_field_interp` of a float grid (``inf`` where unreachable)."""
    return _field_interp(grid, x0, y0, h, ntheta, x, y, theta, 1.0, np.inf)


def _unicycle_edge_mask(T: int) -> np.ndarray:
    """Admissible lattice directions of a unicycle at each of ``T`` headings (bit masks, uint16).

    Rotations (directions 8, 9) everywhere; at heading ``k`` a multiple of 45 degrees
    (``8 k / T`` an integer) also the planar direction along it and its opposite.
    """
    mask = np.full(T, (1 << 8) | (1 << 9), dtype=np.uint16)
    for k in range(T):
        if (8 * k) % T == 0:
            b = _HEADING_DIRECTION[8 * k // T]
            mask[k] |= np.uint16((1 << b) | (1 << (b ^ 1)))
    return mask


def _unwrap_moves(Q) -> np.ndarray:
    """Waypoints without null moves, headings unwrapped so that each step turns along the shorter arc."""
    Q = np.array(Q, dtype=np.float64).reshape(-1, 3)
    steps = wrap_angle(np.diff(Q[:, 2]))
    Q[1:, 2] = Q[0, 2] + np.cumsum(steps)
    keep = np.ones(Q.shape[0], dtype=bool)
    keep[1:] = (np.diff(Q[:, 0]) != 0.0) | (np.diff(Q[:, 1]) != 0.0) | (steps != 0.0)
    return Q[keep]


def _is_turn(a, b) -> bool:
    """Consecutive waypoints ``a -> b`` are a rotation in place."""
    return a[0] == b[0] and a[1] == b[1]


# ============================================================================ results
@dataclass(frozen=True)
class PlanResult:
    """A plan from a start pose to a goal pose.

    Attributes
    ----------
    success : bool
        Whether a certified path was found.
    poses : ndarray, shape (K, 3)
        Waypoints ``(x, y, theta)``, world frame, from the start to the goal (empty
        when ``success`` is False).  Between consecutive waypoints the robot moves in
        a straight line in ``(x, y)`` while its heading turns along the shorter arc
        (``wrap_angle(theta_{k+1} - theta_k)``, never more than pi / 2): every such
        motion is certified to keep clearance above the margin (module docstring).
        Headings are wrapped to ``(-pi, pi]``.
    length : float
        Length of the path in ``(x, y)``, world units (``inf`` on failure).
    cost : float
        Length plus ``rotation_weight`` times the total turning (``inf`` on failure).
    status : str
        ``"ok"``, or why there is no plan.
    dynamics : str
        ``"holonomic"``, or ``"unicycle"`` for a unicycle planner's plan: then every
        step between consecutive waypoints is either a rotation in place (equal
        ``(x, y)``, at most pi / 2 along the shorter arc) or a translation along the
        heading, forward or back (equal headings, displacement parallel to
        ``(cos theta, sin theta)``), and ``length`` is the length of the translations.
    """

    success: bool
    poses: np.ndarray
    length: float
    cost: float
    status: str
    dynamics: str = "holonomic"

    def densify(self, max_step: float, radius: float = 1.0) -> np.ndarray:
        """The path resampled by :func:`densify` (poses ``|Δp| + radius |Δθ| <= max_step`` apart)."""
        return densify(self.poses, max_step, radius)


def densify(poses, max_step: float, radius: float = 1.0) -> np.ndarray:
    """Resample a path of waypoints: consecutive poses differ by ``|Δp| + radius |Δθ| <= max_step``.

    Headings are interpolated along the shorter arc and wrapped to ``(-pi, pi]``.

    Examples
    --------
    >>> densify([(0, 0, 0), (1, 0, 0)], 0.5).tolist()
    [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]]
    """
    Q = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    if not (math.isfinite(max_step) and max_step > 0):
        raise ValueError(f"max_step (current value: {max_step!r}) must be positive and finite")
    if Q.shape[0] < 2:
        return Q.copy()
    out = [np.array([Q[0, 0], Q[0, 1], wrap_angle(Q[0, 2])])]
    for a, b in zip(Q[:-1], Q[1:]):
        dt = wrap_angle(b[2] - a[2])
        D = math.hypot(b[0] - a[0], b[1] - a[1]) + radius * abs(dt)
        n = max(1, int(math.ceil(D / max_step)))
        t = np.arange(1, n + 1) / n
        seg = np.column_stack([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), wrap_angle(a[2] + t * dt)])
        out.extend(seg)
    return np.array(out).reshape(-1, 3)


class DistanceField:
    """Cost-to-goal over the planner's lattice (Dijkstra from the goal).

    Attributes
    ----------
    grid : ndarray, shape (nx, ny, n_theta)
        ``grid[i, j, k]``: least cost from node ``(x0 + i h, y0 + j h, 2 pi k / n_theta)``
        to the goal over certified motions (``inf`` where the goal is unreachable).
        The cost is the ``(x, y)`` path length plus ``rotation_weight`` per radian
        turned: a geodesic distance in world units.
    origin : (float, float)
        ``(x0, y0)``: centre of cell (0, 0).
    resolution : float
        ``h``.
    n_theta : int
    goal : ndarray, shape (3,)

    Notes
    -----
    numba code looks values up with
    ``_field_lookup(grid, x0, y0, h, n_theta, x, y, theta)``.
    """

    def __init__(self, planner: Planner, goal, grid):
        self._planner = planner
        self.goal = goal
        self.grid = grid
        self.origin = planner.origin
        self.resolution = planner.resolution
        self.n_theta = planner.n_theta

    def value(self, pose) -> float:
        """Cost-to-goal at a continuous pose (world units; 0 at the goal, ``inf`` if unreachable).

        The interpolated lattice value of :func:`_field_lookup`, or, when the pose lies
        within two lattice steps of the goal and the direct motion to it is certified
        (straight, or rotate-drive-rotate for a unicycle), that motion's cost if smaller.
        """
        q = as_pose(pose)
        x0, y0 = self.origin
        v = float(_field_lookup(self.grid, x0, y0, self.resolution, self.n_theta, q[0], q[1], q[2]))
        g = self.goal
        d = math.hypot(q[0] - g[0], q[1] - g[1])
        if d <= _ATTACH_STEPS * self.resolution:
            dt = float(wrap_angle(g[2] - q[2]))
            if d + self._planner.rotation_weight * abs(dt) < v:  # a lower bound of any direct motion's cost
                v = min(v, self._planner._direct_cost(q, g))
        return v


# ============================================================================ planner
def lattice_resolution(bounds, n_theta: int, resolution=None, default: float = DEFAULT_RESOLUTION,
                       max_nodes: int = MAX_NODES) -> float:  # fmt: skip
    """The lattice step of a planner over ``bounds`` with ``n_theta`` headings.

    A given ``resolution`` is returned as it is (:class:`Planner` checks it).  With
    ``resolution=None``: ``default``, or, on a world too large for it, the finest step
    that keeps the lattice within ``max_nodes`` nodes.  A ``W x H`` world has
    ``floor(W / h) floor(H / h) T <= W H T / h^2`` nodes, so ``h* = sqrt(W H T /
    max_nodes)`` fits; it is rounded up to three significant digits.  The lattice then
    grows no finer than the budget however large the world, and every guarantee of
    the planner (certified edges, links and shortcuts) holds at any step.

    Examples
    --------
    >>> lattice_resolution((0, 0, 10, 10), 16)
    0.1
    >>> lattice_resolution((0, 0, 100, 100), 16)
    0.2
    >>> lattice_resolution((0, 0, 100, 100), 16, resolution=0.05)
    0.05
    """
    if resolution is not None:
        return resolution
    xmin, ymin, xmax, ymax = bounds
    area = (xmax - xmin) * (ymax - ymin)
    h = float(default)
    if area * n_theta / (h * h) > max_nodes:
        hs = math.sqrt(area * n_theta / max_nodes)
        e = 10.0 ** (math.floor(math.log10(hs)) - 2)
        h = math.ceil(hs / e - 1e-9) * e
        h = float(f"{h:.3g}")
        while math.floor((xmax - xmin) / h) * math.floor((ymax - ymin) / h) * n_theta > max_nodes:
            h = float(f"{h * 1.01:.3g}")  # round-off of the rounding: one notch up
    return h


class Planner:
    """A certified lattice planner for the world's robot among its obstacles (module docstring).

    Parameters
    ----------
    world : World or anything :func:`polyworld.sim.world.resolve_world` accepts
    resolution : float, optional
        Lattice step ``h`` in ``(x, y)``, world units.  Default (None):
        :data:`DEFAULT_RESOLUTION` = 0.1, coarsened on large worlds to keep the lattice
        within :data:`MAX_NODES` nodes (:func:`lattice_resolution`).
    n_theta : int
        Number of headings (``>= 4``).
    margin : float, optional
        Clearance every plan keeps; default ``constants.PLAN_MARGIN``.
    rotation_weight : float, optional
        Cost of turning in world units per radian (default 0.05): makes plans prefer
        not to turn without need.
    dynamics : str, optional
        ``"holonomic"`` (default: every certified motion) or ``"unicycle"`` (only
        translations along the heading and rotations in place; ``n_theta`` a multiple
        of 8; module docstring, Dynamics).

    Attributes
    ----------
    origin, resolution, n_theta, shape
        The lattice: node ``(i, j, k)`` is ``(x0 + i h, y0 + j h, 2 pi k / n_theta)``.
    clearance_grid : ndarray (nx, ny, n_theta)
        Clearance of each node (capped just above the longest lattice motion).
    free : ndarray of bool (nx, ny, n_theta)
    edges : ndarray of uint16 (nx, ny, n_theta)
        Bit ``b`` set when the motion along lattice direction ``b`` is certified (and,
        for a unicycle, admissible at the node's heading).
    dynamics : str
    build_seconds : float

    Examples
    --------
    >>> from polyworld.sim.world import World
    >>> P = Planner(World(robot="box"), resolution=0.25, n_theta=8)
    >>> r = P.plan((1, 1, 0), (9, 9, 1.0))
    >>> r.success, round(r.length, 6) == round(math.hypot(8, 8), 6)
    (True, True)

    A unicycle reaches a goal beside it by turning, driving and turning back:

    >>> U = Planner(World(robot="box"), resolution=0.25, n_theta=8, dynamics="unicycle")
    >>> r = U.plan((5, 5, 0), (5, 6, 0))
    >>> ["turn" if (a[:2] == b[:2]).all() else "drive" for a, b in zip(r.poses[:-1], r.poses[1:])]
    ['turn', 'drive', 'turn']
    >>> round(r.length, 6)
    1.0
    """

    def __init__(self, world, resolution=None, n_theta: int = 16, margin=None, rotation_weight=None,
                 dynamics: str = "holonomic"):
        import time

        t_start = time.perf_counter()
        if not isinstance(world, World):
            world = resolve_world(world)
        if isinstance(n_theta, bool) or not isinstance(n_theta, (int, np.integer)) or n_theta < 4:
            raise ValueError(f"n_theta (current value: {n_theta!r}) must be an integer >= 4")
        resolution = lattice_resolution(world.bounds, int(n_theta), resolution)
        if isinstance(resolution, bool) or not isinstance(resolution, (int, float, np.floating)) or not (
            math.isfinite(resolution) and resolution > 0
        ):
            raise ValueError(f"resolution (current value: {resolution!r}) must be a positive finite number or None")
        if not isinstance(dynamics, str) or dynamics not in DYNAMICS:
            raise ValueError(f"dynamics (current value: {dynamics!r}) must be one of {list(DYNAMICS)}")
        if dynamics == "unicycle" and n_theta % 8:
            raise ValueError(
                f"n_theta (current value: {n_theta!r}) must be a multiple of 8 for a unicycle, so that each of the 8 "
                f"lattice directions is a heading it can drive along"
            )
        m = PLAN_MARGIN if margin is None else margin
        if not (isinstance(m, (int, float, np.floating)) and math.isfinite(m) and m >= 0):
            raise ValueError(f"margin (current value: {margin!r}) must be a finite number >= 0")
        wr = _ROTATION_WEIGHT if rotation_weight is None else rotation_weight
        if not (isinstance(wr, (int, float, np.floating)) and math.isfinite(wr) and wr >= 0):
            raise ValueError(f"rotation_weight (current value: {rotation_weight!r}) must be a finite number >= 0")
        h = float(resolution)
        xmin, ymin, xmax, ymax = world.bounds
        nx = int(math.floor((xmax - xmin) / h))
        ny = int(math.floor((ymax - ymin) / h))
        T = int(n_theta)
        if nx < 2 or ny < 2:
            raise ValueError(f"resolution (current value: {resolution!r}) must leave at least 2 cells across the bounds {world.bounds!r}")
        if nx * ny * T > _MAX_NODES:
            raise ValueError(
                f"resolution {resolution!r} and n_theta {n_theta!r} give {nx * ny * T} lattice nodes, more than {_MAX_NODES}: "
                f"use a coarser lattice, or resolution=None for the finest that fits "
                f"({lattice_resolution(world.bounds, T)!r} here)"
            )
        self.world = world
        self.resolution = h
        self.n_theta = T
        self.margin = float(m)
        self.rotation_weight = float(wr)
        self.dynamics = dynamics
        self.shape = (nx, ny, T)
        x0 = xmin + 0.5 * ((xmax - xmin) - (nx - 1) * h)
        y0 = ymin + 0.5 * ((ymax - ymin) - (ny - 1) * h)
        self.origin = (x0, y0)
        self.dtheta = 2.0 * math.pi / T
        # Packed robot (local) and obstacles (world).
        rp = world.robot_packed
        self._Rloc, self._roff = rp.vertices, rp.offsets
        self._rrad = world.robot.radius
        pk = world.packed
        self._W, self._woff = pk.vertices, pk.offsets
        K = self._woff.shape[0] - 1
        self._wbox = np.empty((K, 4))
        for o in range(K):
            V = self._W[self._woff[o]:self._woff[o + 1]]
            self._wbox[o] = (V[:, 0].min(), V[:, 1].min(), V[:, 0].max(), V[:, 1].max())
        self._bounds = np.array(world.bounds, dtype=np.float64)
        self._grid, self._gcells = world.part_grid  # broad phase of the clearance and contact queries
        self._shapes = tuple(Shapes(self._Rloc, self._roff, self._rrad, self._W, self._woff, self._wbox, self._grid, self._gcells))
        # theta-slices of the C-obstacles (seed F.4), star algorithm per part pair (F.3).
        P = self._roff.shape[0] - 1
        ks = np.arange(T) * self.dtheta
        n_pairs = T * P * K
        max_v = T * (K * self._Rloc.shape[0] + P * self._W.shape[0])
        CV = np.empty((max_v, 2))
        coff = np.empty(n_pairs + 1, dtype=np.int64)
        cbox = np.empty((n_pairs, 4))
        # math.cos and math.sin per heading, not numpy's, whose SIMD code is chosen by CPU (SVML on AVX-512)
        cos = np.array([math.cos(t) for t in ks.tolist()])
        sin = np.array([math.sin(t) for t in ks.tolist()])
        used = _build_cobstacles(self._Rloc, self._roff, self._W, self._woff, cos, sin, CV, coff, cbox)
        self._CV, self._coff, self._cbox, self._per_slice = CV[:used], coff, cbox, P * K
        # Node clearances, capped just above the longest lattice motion (+ 2 margins).
        self._cap = max(math.sqrt(2.0) * h, self._rrad * self.dtheta) + 2.0 * self.margin + h
        clear = np.empty((nx, ny, T))
        _rasterize_clearance(self._CV, self._coff, self._cbox, self._per_slice, x0, y0, h, self._cap, clear)
        self.clearance_grid = clear
        self.free = clear > self.margin
        edges = np.empty((nx, ny, T), dtype=np.uint16)
        self.hard_edges = int(
            _build_edges(clear, h, self.dtheta, self.margin, self._shapes, x0, y0, PLAN_MAX_EVALS, _DI, _DJ, _DK, edges)
        )
        if dynamics == "unicycle":
            edges &= _unicycle_edge_mask(T)[None, None, :]
        self.edges = edges
        self._step_cost = np.hypot(_DI, _DJ) * h + self.rotation_weight * self.dtheta * np.abs(_DK)
        self._labels = None
        self._buf = np.empty((self._Rloc.shape[0], 2))
        self.build_seconds = time.perf_counter() - t_start

    # ------------------------------------------------------------------ geometry
    def _lattice(self) -> tuple:
        """The lattice as :func:`_attach` reads it: node clearances, the centre of cell (0, 0), step, heading step."""
        x0, y0 = self.origin
        return (self.clearance_grid, x0, y0, self.resolution, self.dtheta)

    def _graph(self) -> tuple:
        """The certified lattice as :func:`_search` reads it (a :class:`Graph`, as a plain tuple)."""
        x0, y0 = self.origin
        return (self.edges, self._step_cost, _DI, _DJ, _DK, x0, y0, self.resolution)

    def node_pose(self, i: int, j: int, k: int) -> np.ndarray:
        """The pose of lattice node ``(i, j, k)`` (heading wrapped to ``(-pi, pi]``)."""
        x0, y0 = self.origin
        return np.array([x0 + i * self.resolution, y0 + j * self.resolution, wrap_angle(k * self.dtheta)])

    def _node_poses(self, ids) -> np.ndarray:
        nx, ny, T = self.shape
        ids = np.asarray(ids, dtype=np.int64)
        i, j, k = ids // (ny * T), (ids // T) % ny, ids % T
        x0, y0 = self.origin
        return np.column_stack([x0 + i * self.resolution, y0 + j * self.resolution, k * self.dtheta])

    def is_free(self, pose) -> bool:
        """Whether the robot at ``pose`` lies inside the bounds and touches no obstacle.

        Exact: the contact test of seed F.2 on every pair of convex parts
        (touching counts as collision).
        """
        q = as_pose(pose)
        return bool(_pose_free(self._shapes, self._bounds, q[0], q[1], q[2], self._buf))

    def clearance(self, pose) -> float:
        """Distance between the robot at ``pose`` and the nearest obstacle or wall (GJK, seed F.5)."""
        q = as_pose(pose)
        return float(_pose_clearance(self._shapes, q[0], q[1], q[2], np.inf, self._buf))

    def cobstacles(self, theta) -> list:
        """The C-obstacle slice at heading ``theta`` (seed F.4): convex Polygons, world frame.

        One polygon ``O_j ⊖ R_l(0, 0, theta)`` per pair of convex parts (robot part
        ``l``, obstacle or wall part ``j``), by the star algorithm (seed F.3); the
        robot at ``(x, y, theta)`` meets an obstacle iff ``(x, y)`` lies in their union.
        For drawing (``Renderer.draw(cobstacles=...)``) and for tests.
        """
        t = float(as_pose((0.0, 0.0, theta), "theta")[2])
        c, s_ = math.cos(t), math.sin(t)
        out = []
        W, woff = self._W, self._woff
        for p in range(self._roff.shape[0] - 1):
            Rp = self._Rloc[self._roff[p]:self._roff[p + 1]]
            Rv = np.ascontiguousarray(np.column_stack([c * Rp[:, 0] - s_ * Rp[:, 1], s_ * Rp[:, 0] + c * Rp[:, 1]]))
            for o in range(woff.shape[0] - 1):
                Ov = W[woff[o]:woff[o + 1]]
                buf = np.empty((Rv.shape[0] + Ov.shape[0], 2))
                k = _star(Rv, Ov, buf)
                out.append(Polygon._from_clean(buf[:k].copy()))
        return out

    def _motion_free(self, qa, qb) -> bool:
        dt = float(wrap_angle(qb[2] - qa[2]))
        ca = self.clearance(qa)
        cb = self.clearance(qb)
        return bool(
            _certify(self._shapes, qa[0], qa[1], qa[2], qb[0] - qa[0], qb[1] - qa[1], dt, ca, cb, self.margin, PLAN_MAX_EVALS, self._buf)
        )

    def motion_free(self, qa, qb) -> bool:
        """Whether the straight motion from ``qa`` to ``qb`` (heading along the shorter arc)
        is certified to keep clearance above the margin (module docstring)."""
        return self._motion_free(as_pose(qa, "qa"), as_pose(qb, "qb"))

    def _link_margin(self, c: float) -> float:
        """Margin of the motions that link an endpoint of clearance ``c`` to the lattice.

        An endpoint closer to an obstacle than the margin (a robot that stopped
        ``CONTACT_SKIN`` short of a wall, say) is still linked, by motions certified
        to keep half its clearance: collision-free, only with less room.
        """
        return min(self.margin, 0.5 * c)

    def _attach(self, q, cq):
        """Lattice nodes linked to pose ``q`` (clearance ``cq``) and the links' costs."""
        if self.dynamics == "unicycle":
            ids, cost, _ = self._attach_unicycle(q, cq)
            return ids, cost
        n = 2 * (2 * _ATTACH_STEPS + 1) ** 2
        ids = np.empty(n, dtype=np.int64)
        cost = np.empty(n)
        cnt = _attach(self._lattice(), self._shapes, _ATTACH_STEPS, self.margin, self._link_margin(cq), self.rotation_weight,
                      PLAN_MAX_EVALS, np.asarray(q, dtype=np.float64), cq, ids, cost)  # fmt: skip
        return ids[:cnt], cost[:cnt]

    def _attach_unicycle(self, q, cq, pre: bool = False):
        """:func:`_attach_unicycle`: node ids, link costs and the links' drive headings.

        When no node can be linked from ``q`` itself (a robot against a wall may have
        no room to turn), the links start after a straight drive along the heading,
        forward or back, by up to ``_ATTACH_STEPS`` lattice steps (certified too).
        With ``pre`` also returns the pose that drive ends at (``q`` when none).
        """
        n = 2 * (2 * _ATTACH_STEPS + 1) ** 2
        ids = np.empty(n, dtype=np.int64)
        cost = np.empty(n)
        phi = np.empty(n)
        lm = self._link_margin(cq)
        h = self.resolution
        c, s_ = math.cos(q[2]), math.sin(q[2])
        start, extra = q, 0.0
        for drive in (0.0, 0.5 * h, -0.5 * h, h, -h, 1.5 * h, -1.5 * h, 2.0 * h, -2.0 * h):
            start = q if drive == 0.0 else np.array([q[0] + drive * c, q[1] + drive * s_, q[2]])
            cs = cq
            if drive != 0.0:
                if not self.is_free(start):
                    continue
                cs = self.clearance(start)
                if not _certify(self._shapes, q[0], q[1], q[2], start[0] - q[0], start[1] - q[1], 0.0, cq, cs, lm,
                                PLAN_MAX_EVALS, self._buf):  # fmt: skip
                    continue
            cnt = _attach_unicycle(
                self._lattice(), self._shapes, _ATTACH_STEPS, self.margin, min(lm, self._link_margin(cs)), self.rotation_weight,
                PLAN_MAX_EVALS, np.asarray(start, dtype=np.float64), cs, ids, cost, phi,
            )
            if cnt:
                extra = abs(drive)
                break
        out = (ids[:cnt], cost[:cnt] + extra, phi[:cnt])
        return out + (start,) if pre else out

    def _direct_cost(self, qa, qb) -> float:
        """Cost of the certified direct motion ``qa -> qb`` of this planner's dynamics (``inf`` if none).

        Holonomic: the straight motion (:meth:`motion_free`); unicycle: rotate-drive-rotate
        (:func:`_rdr_link`).
        """
        if self.dynamics == "unicycle":
            ok, _phi, turn = _rdr_link(
                self._shapes, qa[0], qa[1], qa[2], self.clearance(qa), qb[0], qb[1], qb[2], self.clearance(qb),
                self.margin, PLAN_MAX_EVALS, self._buf,
            )
            return math.hypot(qb[0] - qa[0], qb[1] - qa[1]) + self.rotation_weight * turn if ok else math.inf
        if not self._motion_free(qa, qb):
            return math.inf
        return math.hypot(qb[0] - qa[0], qb[1] - qa[1]) + self.rotation_weight * abs(float(wrap_angle(qb[2] - qa[2])))

    def _check_endpoint(self, q, name):
        """(clearance, status or None) for a start or goal pose: it must be collision-free."""
        if not self.is_free(q):
            return 0.0, f"{name} {tuple(np.round(q, 6).tolist())} is in collision (or outside the bounds)"
        c = self.clearance(q)
        if c <= 0.0:
            return c, f"{name} {tuple(np.round(q, 6).tolist())} touches an obstacle (clearance {c!r})"
        return c, None

    def _run_search(self, src, src_cost, tgt, gx, gy, use_heuristic):
        """:func:`_search` with heap arrays that grow (x4) if they prove too small.

        The lazy heap holds one entry per improvement: at most ``10 N`` plus the
        sources, in practice about ``2 N``.
        """
        N = int(np.prod(self.shape))
        dist = np.empty(N)
        parent = np.empty(N, dtype=np.int64)
        cap = 3 * N + src.shape[0] + 16
        while True:
            hk = np.empty(cap)
            hv = np.empty(cap, dtype=np.int64)
            best, node, settled = _search(self._graph(), src, src_cost, tgt, gx, gy, use_heuristic, (dist, parent, hk, hv))
            if node != -2:
                return best, int(node), dist, parent
            cap *= 4

    # ------------------------------------------------------------------ planning
    def plan(self, start, goal, shortcut: bool = True) -> PlanResult:
        """A certified path from ``start`` to ``goal`` (poses ``(x, y, theta)``, world frame).

        A* over the lattice between the nodes linked to the start and to the goal,
        then greedy shortcutting of the waypoints (each shortcut certified); for a
        unicycle planner, with its admissible moves only (module docstring, Dynamics;
        :class:`PlanResult`).  Never
        raises for unreachable goals: ``success`` is False and ``status`` says why.
        Endpoints must be collision-free; one closer to an obstacle than the margin
        is linked by motions that keep half its clearance (:meth:`_link_margin`).

        Raises
        ------
        GeometryError
            When a pose is not three finite numbers.
        """
        qs = as_pose(start, "start")
        qg = as_pose(goal, "goal")
        qs[2] = wrap_angle(qs[2])
        qg[2] = wrap_angle(qg[2])
        fail = lambda status: PlanResult(False, np.zeros((0, 3)), math.inf, math.inf, status, self.dynamics)  # noqa: E731
        cs, st = self._check_endpoint(qs, "start")
        if st:
            return fail(st)
        cg, st = self._check_endpoint(qg, "goal")
        if st:
            return fail(st)
        if self.dynamics == "unicycle":
            return self._plan_unicycle(qs, qg, cs, cg, shortcut, fail)
        dt = float(wrap_angle(qg[2] - qs[2]))
        d = math.hypot(qg[0] - qs[0], qg[1] - qs[1])
        if abs(dt) <= _SHORTCUT_MAX_DTHETA and _certify(
            self._shapes, qs[0], qs[1], qs[2], qg[0] - qs[0], qg[1] - qs[1], dt, cs, cg,
            min(self._link_margin(cs), self._link_margin(cg)), PLAN_MAX_EVALS, self._buf,
        ):
            return PlanResult(True, np.array([qs, qg]), d, d + self.rotation_weight * abs(dt), "ok")
        s_ids, s_cost = self._attach(qs, cs)
        if s_ids.size == 0:
            return fail(f"start {tuple(np.round(qs, 6).tolist())} cannot be linked to the lattice by a certified motion")
        g_ids, g_cost = self._attach(qg, cg)
        if g_ids.size == 0:
            return fail(f"goal {tuple(np.round(qg, 6).tolist())} cannot be linked to the lattice by a certified motion")
        chain = self._search_chain(s_ids, s_cost, g_ids, g_cost, qg)
        if not chain:
            return fail("no certified path: the goal is not connected to the start in the free configuration space")
        nodes = self._node_poses(chain)
        Q = np.vstack([qs, nodes, qg])
        # Unwrap headings along the path: each step turns along the shorter arc.
        steps = wrap_angle(np.diff(Q[:, 2]))
        Q[1:, 2] = Q[0, 2] + np.cumsum(steps)
        if shortcut and Q.shape[0] > 2:
            C = self._clearances(Q)
            keep = np.empty(Q.shape[0], dtype=np.int64)
            n = _shortcut(Q, C, self.margin, self._shapes, PLAN_MAX_EVALS, _SHORTCUT_MAX_DTHETA, False, keep, np.empty(Q.shape[0]))
            Q = Q[keep[:n]]
        length = float(np.sum(np.hypot(np.diff(Q[:, 0]), np.diff(Q[:, 1]))))
        cost = length + self.rotation_weight * float(np.sum(np.abs(np.diff(Q[:, 2]))))
        Q[:, 2] = wrap_angle(Q[:, 2])
        return PlanResult(True, Q, length, cost, "ok")

    def _search_chain(self, s_ids, s_cost, g_ids, g_cost, qg) -> list[int]:
        """The least-cost chain of lattice nodes from the start's links (``s_ids`` at
        ``s_cost``) to the goal's (``g_ids``, ``g_cost``), first node first; empty when
        none connects them."""
        tgt = np.full(int(np.prod(self.shape)), np.inf)
        np.minimum.at(tgt, g_ids, g_cost)
        _, node, _, parent = self._run_search(s_ids, s_cost, tgt, qg[0], qg[1], True)
        if node < 0:
            return []
        chain = [int(node)]
        while parent[chain[-1]] >= 0:
            chain.append(int(parent[chain[-1]]))
        chain.reverse()
        return chain

    def _clearances(self, Q) -> np.ndarray:
        """Exact clearance of the robot at each pose of ``Q`` (the shortcut passes' input)."""
        return np.array([_pose_clearance(self._shapes, q[0], q[1], q[2], np.inf, self._buf) for q in Q])

    def _plan_unicycle(self, qs, qg, cs, cg, shortcut, fail) -> PlanResult:
        """:meth:`plan` for a unicycle: admissible moves only (module docstring, Dynamics)."""
        lm = min(self._link_margin(cs), self._link_margin(cg))
        ok, phi, _turn = _rdr_link(self._shapes, qs[0], qs[1], qs[2], cs, qg[0], qg[1], qg[2], cg, lm, PLAN_MAX_EVALS, self._buf)
        if ok:
            return self._unicycle_result(np.array([qs, [qs[0], qs[1], phi], [qg[0], qg[1], phi], qg]))
        s_ids, s_cost, s_phi, s_pre = self._attach_unicycle(qs, cs, pre=True)
        if s_ids.size == 0:
            return fail(f"start {tuple(np.round(qs, 6).tolist())} cannot be linked to the lattice by a certified motion")
        g_ids, g_cost, g_phi, g_pre = self._attach_unicycle(qg, cg, pre=True)
        if g_ids.size == 0:
            return fail(f"goal {tuple(np.round(qg, 6).tolist())} cannot be linked to the lattice by a certified motion")
        chain = self._search_chain(s_ids, s_cost, g_ids, g_cost, qg)
        if not chain:
            return fail("no certified path: the goal is not connected to the start by the unicycle's moves")
        a = np.flatnonzero(s_ids == chain[0])
        a = a[np.argmin(s_cost[a])]
        b = np.flatnonzero(g_ids == chain[-1])
        b = b[np.argmin(g_cost[b])]
        nodes = self._node_poses(chain)
        n0, n1 = nodes[0], nodes[-1]
        Q = np.vstack([
            qs, s_pre, [s_pre[0], s_pre[1], s_phi[a]], [n0[0], n0[1], s_phi[a]], nodes,
            [n1[0], n1[1], g_phi[b]], [g_pre[0], g_pre[1], g_phi[b]], g_pre, qg,
        ])  # fmt: skip
        Q = _unwrap_moves(Q)
        if shortcut and Q.shape[0] > 2:
            C = self._clearances(Q)
            keep = np.empty(Q.shape[0], dtype=np.int64)
            phis = np.empty(Q.shape[0])
            n = _shortcut(Q, C, self.margin, self._shapes, PLAN_MAX_EVALS, _SHORTCUT_MAX_DTHETA, True, keep, phis)
            rows = [Q[0]]
            for t in range(n - 1):
                i, j = keep[t], keep[t + 1]
                if j > i + 1:  # rotate-drive-rotate
                    rows.append([Q[i, 0], Q[i, 1], phis[t]])
                    rows.append([Q[j, 0], Q[j, 1], phis[t]])
                rows.append(Q[j])
            Q = _unwrap_moves(np.array(rows))
        return self._unicycle_result(Q)

    def _unicycle_result(self, Q) -> PlanResult:
        """The :class:`PlanResult` of a path of certified unicycle moves ``Q`` (any heading unwrapping).

        Drops null moves, merges consecutive rotations in place (the merged turn sweeps
        only headings the two turns swept, so it stays certified; the shorter arc
        instead when that is certified too) and splits turns of more than pi / 2.
        """
        Q = _unwrap_moves(Q)
        rows = [Q[0].copy()]
        shift = 0.0  # 2 pi k: the headings after a turn merged along its shorter arc move with it
        for p in Q[1:]:
            p = p + (0.0, 0.0, shift)
            if len(rows) >= 2 and _is_turn(rows[-2], rows[-1]) and _is_turn(rows[-1], p):
                rows[-1] = p.copy()
                h0 = rows[-2][2]
                short = float(wrap_angle(p[2] - h0))
                if abs(short) < abs(p[2] - h0) and self._motion_free(rows[-2], np.array([p[0], p[1], h0 + short])):
                    rows[-1][2] = h0 + short
                    shift += h0 + short - p[2]
                if rows[-1][2] == h0:  # the turns cancel
                    rows.pop()
            else:
                rows.append(p.copy())
        Q = np.array(rows)  # headings stay as unwrapped here: a merged turn may exceed pi
        out = [Q[0]]
        for a, b in zip(Q[:-1], Q[1:]):
            dt = b[2] - a[2]
            m = max(1, int(math.ceil(abs(dt) / _SHORTCUT_MAX_DTHETA)))
            for t in range(1, m):
                out.append(np.array([a[0], a[1], a[2] + dt * t / m]))
            out.append(b)
        Q = np.array(out)
        length = float(np.sum(np.hypot(np.diff(Q[:, 0]), np.diff(Q[:, 1]))))
        cost = length + self.rotation_weight * float(np.sum(np.abs(np.diff(Q[:, 2]))))
        Q[:, 2] = wrap_angle(Q[:, 2])
        return PlanResult(True, Q, length, cost, "ok", "unicycle")

    def distance_field(self, goal) -> DistanceField:
        """Dijkstra from ``goal`` over the certified lattice: a :class:`DistanceField`.

        Raises
        ------
        InfeasibleError
            When the goal is in collision or cannot be linked to the lattice.
        """
        qg = as_pose(goal, "goal")
        qg[2] = wrap_angle(qg[2])
        cg, st = self._check_endpoint(qg, "goal")
        if st:
            raise InfeasibleError(st)
        g_ids, g_cost = self._attach(qg, cg)
        if g_ids.size == 0:
            raise InfeasibleError(f"goal {tuple(np.round(qg, 6).tolist())} cannot be linked to the lattice by a certified motion")
        N = int(np.prod(self.shape))
        _, _, dist, _ = self._run_search(g_ids, g_cost, np.full(N, np.inf), qg[0], qg[1], False)
        return DistanceField(self, qg, dist.reshape(self.shape))

    # ------------------------------------------------------------------ tasks
    @property
    def labels(self) -> np.ndarray:
        """Connected-component label of each lattice node (-1 where blocked), computed once."""
        if self._labels is None:
            lab = np.empty(int(np.prod(self.shape)), dtype=np.int64)
            _components(self.edges, _DI, _DJ, _DK, self.free, lab)
            self._labels = lab
        return self._labels

    def _sample_free(self, rng, tries):
        xmin, ymin, xmax, ymax = self.world.bounds
        for _ in range(tries):
            q = np.array([rng.uniform(xmin, xmax), rng.uniform(ymin, ymax), rng.uniform(-math.pi, math.pi)])
            if not self.is_free(q):
                continue
            c = self.clearance(q)
            if c <= self.margin:
                continue
            ids, _ = self._attach(q, c)
            if ids.size:
                return q, set(self.labels[ids].tolist())
        return None, None

    def sample_task(self, rng=None, min_distance: float = 1.0, max_distance=None, max_tries: int = 100):
        """Draw a feasible task: a start and a goal, collision-free and connected in free space.

        Poses are drawn uniformly over the bounds and headings; a start is kept when it
        is collision-free (exact test) and linked to the lattice; a goal when it also
        lies ``min_distance <= |goal - start| <= max_distance`` (in ``(x, y)``) from the
        start, in the same connected component; then :meth:`plan` must succeed.

        Parameters
        ----------
        rng : numpy.random.Generator or int or None
        min_distance, max_distance : float
            Bounds on the straight-line ``(x, y)`` distance (``max_distance`` None: no cap).
        max_tries : int
            Start poses tried (each with up to ``max_tries`` goal draws).

        Returns
        -------
        (start, goal, path_length)
            Two float64 arrays ``(x, y, theta)`` and the plan's ``(x, y)`` length.

        Raises
        ------
        InfeasibleError
            After ``max_tries`` attempts without a feasible task (the count is in the message).
        """
        if not isinstance(rng, np.random.Generator):
            rng = np.random.default_rng(rng)
        lo = float(min_distance)
        hi = math.inf if max_distance is None else float(max_distance)
        if not (math.isfinite(lo) and lo >= 0 and hi >= lo):
            raise ValueError(f"min_distance {min_distance!r} and max_distance {max_distance!r} must satisfy 0 <= min <= max")
        if isinstance(max_tries, bool) or not isinstance(max_tries, (int, np.integer)) or max_tries < 1:
            raise ValueError(f"max_tries (current value: {max_tries!r}) must be an integer >= 1")
        xmin, ymin, xmax, ymax = self.world.bounds
        for _ in range(int(max_tries)):
            qs, labs = self._sample_free(rng, 1)
            if qs is None:
                continue
            for _g in range(int(max_tries)):
                gx, gy = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
                d = math.hypot(gx - qs[0], gy - qs[1])
                if d < lo or d > hi:
                    continue
                qg = np.array([gx, gy, rng.uniform(-math.pi, math.pi)])
                if not self.is_free(qg):
                    continue
                c = self.clearance(qg)
                if c <= self.margin:
                    continue
                ids, _ = self._attach(qg, c)
                if not ids.size or not labs.intersection(self.labels[ids].tolist()):
                    continue
                r = self.plan(qs, qg)
                if r.success:
                    return qs, qg, r.length
                break
        raise InfeasibleError(
            f"no feasible task in {max_tries} tries for world {self.world.name!r} (robot radius {self._rrad:.3g}, "
            f"min_distance={min_distance!r}, max_distance={max_distance!r}): the free configuration space is empty or "
            f"has no two connected poses that far apart"
        )


# ============================================================================ cache
_CACHE: OrderedDict[tuple, Planner] = OrderedDict()
_CACHE_SIZE = 8


def get_planner(world, resolution=None, n_theta: int = 16, margin=None, dynamics: str = "holonomic") -> Planner:
    """The :class:`Planner` of ``world``, built on first use and cached (per world content, lattice, dynamics).

    Worlds are immutable and hashable, so two equal worlds share a planner.  Keeps
    the 8 most recently used planners.  ``resolution=None`` is the step
    :func:`lattice_resolution` picks (0.1 on worlds that fit): the same planner as
    that step given explicitly.
    """
    if not isinstance(world, World):
        world = resolve_world(world)
    if isinstance(n_theta, (int, np.integer)) and not isinstance(n_theta, bool) and n_theta >= 1:
        resolution = lattice_resolution(world.bounds, int(n_theta), resolution)
    if isinstance(resolution, bool) or not isinstance(resolution, (int, float, np.floating)):
        raise ValueError(f"resolution (current value: {resolution!r}) must be a positive finite number or None")
    key = (world, float(resolution), int(n_theta), margin, dynamics)
    return _lru_get(_CACHE, key, _CACHE_SIZE,
                   lambda: Planner(world, resolution=resolution, n_theta=n_theta, margin=margin, dynamics=dynamics))


def _lru_get(cache: OrderedDict, key, size: int, build):
    """``cache[key]``, made by ``build()`` on a miss; ``cache`` keeps its ``size`` most recently used entries."""
    got = cache.get(key)
    if got is None:
        got = cache[key] = build()
        while len(cache) > size:
            cache.popitem(last=False)
    else:
        cache.move_to_end(key)
    return got
