"""Certified navigation tasks drawn inside kernels, goal-cell distance fields, and the fixed task set.

A *task* is a start pose and a goal pose of the robot, both collision-free and
connected through certified free space.  Every ``reset`` of the environments draws a
new one, in microseconds, from tables built once per world (:class:`TaskTables`):

**The task lattice.**  :func:`polyworld.sim.planning.get_planner` at
:data:`TASK_RESOLUTION` and :data:`TASK_N_THETA` (a coarse lattice, built in
milliseconds; on worlds too large for it, coarsened to fit
:data:`polyworld.sim.planning.MAX_NODES` by :func:`polyworld.sim.planning.lattice_resolution`):
its free nodes (clearance above the planner's margin), grouped by the connected
component of the certified lattice graph (:attr:`Planner.labels`).

**The draw** (:func:`_draw_task`, a numba kernel, so that the batched environment draws
inside its parallel loop exactly as the single one does):

1. the start node is uniform over all free nodes; the start pose is that node's pose
   plus a uniform offset within its cell, ``|dx|, |dy| <= h / 2``, ``|dtheta| <=
   pi / n_theta``, shrunk (all three by one factor) until the straight motion from the
   node is certified, ``D = |(dx, dy)| + r |dtheta| < c - margin`` with ``c`` the
   node's clearance and ``r`` the robot's radius (the conservative bound of
   :mod:`polyworld.sim.planning`; an offset that breaks it is scaled to ``D = (c -
   margin) / 2``), and kept when the exact contact test (seed F.2,
   :func:`polyworld.sim.planning._pose_free`) finds the pose free; after
   :data:`JITTER_TRIES` offsets the node's own pose is used;
2. the goal node is uniform over the free nodes *of the start node's component*, its
   pose jittered the same way, kept when the straight-line ``(x, y)`` distance to the
   start lies in ``[min_distance, max_distance]``; after :data:`GOAL_TRIES` goal
   draws a new start is drawn (rejection sampling).

So the start and the goal are linked by certified motions to two nodes of one
component, and the lattice path between them is certified too: every task is
feasible.  The distribution is continuous (the offsets) over the whole free space:
effectively unbounded, never a pool.  If :data:`START_TRIES` starts find no goal (a
world whose free space is nearly empty) the draw returns the table's fallback task,
which :class:`TaskTables` draws when it is built and raises
:class:`~polyworld.errors.InfeasibleError` for when there is none.

**Goal-cell distance fields** (:attr:`TaskTables.fields`, for geodesic shaping).  For
every ``(x, y)`` cell of the task lattice that holds a free node, Dijkstra over the
certified lattice from all the cell's free nodes (every heading, cost 0) gives the
geodesic cost-to-cell of every node: ``(x, y)`` path length plus
``rotation_weight`` per radian turned, world units.  Stored as uint16 multiples of
:attr:`TaskTables.quantum` (65535: unreachable), all cells at once, built once per
world.  A goal's field is its cell's (:attr:`TaskTables.cell_row`), so
there are as many distinct fields as cells, and goals are not capped at all.

**Landmarks** (worlds whose fields of every cell would pass :data:`FIELD_MAX_BYTES`).
Storing a field per cell is quadratic in the area; instead :data:`FIELD_LANDMARKS`
landmark cells get a field each (the same Dijkstra), chosen by farthest-point selection
(each the free node farthest from the landmarks so far; a component no landmark reaches
comes first), and the shaping distance is the ALT lower bound (Goldberg & Harrelson,
"Computing the shortest path: A* search meets graph theory", SODA 2005): the lattice is
symmetric, so for a landmark cell ``L``, ``d(p, goal) >= |d(p, L) - d(goal, L)|`` by the
triangle inequality, and the bound is the largest over the landmarks
(:func:`_landmark_bound`).  Memory and build time are linear in the area (a Dijkstra per
landmark, beside the one per component that every field table runs).
The bound is exact where the goal lies on a shortest path from ``p`` to a landmark and is
otherwise lower; it is a potential like any other for the shaping.  A goal's row is then
its flat cell index (:attr:`TaskTables.cell_row`).

**Streams.**  Which task an episode gets is decided by a small generator kept per
environment, MRG32k3a (L'Ecuyer, "Good parameters and implementations for combined
multiple recursive random number generators", Operations Research 47(1), 1999),
written in numba.  Its arithmetic is exact in int64 (every product is below
``2**53``), so it gives the same numbers compiled and as plain Python.  A stream is
seeded from an integer through :class:`numpy.random.SeedSequence`; the single
environment seeded ``s + i`` and the ``i``-th environment of a vector seeded ``s``
hold the same stream, and so draw the same tasks.

**The fixed task set** (:class:`TaskPool`, ``task_set="benchmark"`` of the
environments): 1,024 tasks of :meth:`polyworld.sim.planning.Planner.sample_task` from a
fixed seed, each with the planner's shortest path length, for exact benchmark
evaluation.  It is an option, not the training distribution.

Examples
--------
>>> S = stream_state(7)
>>> a = [int(_draw_index(S, 10)) for _ in range(5)]
>>> b = [int(_draw_index(stream_state(7), 10))]
>>> a[0] == b[0], all(0 <= k < 10 for k in a)
(True, True)
>>> T = get_task_tables("empty")
>>> start, goal, row = T.draw(stream_state(0), 2.0)
>>> bool(np.hypot(*(goal[:2] - start[:2])) >= 2.0), row >= 0
(True, True)
"""

from __future__ import annotations

import math
from collections import OrderedDict
from typing import NamedTuple

import numpy as np

from polyworld._numba import kernel
from polyworld.geometry.se2 import _wrap_angle as _wrap
from polyworld.sim.planning import (
    Shapes,
    _blend,
    _blend_start,
    _blend_value,
    _cube_node,
    _field_cube,
    _field_interp,
    _lru_get,
    _pose_free,
    _search,
)

__all__ = [
    "TaskTables", "get_task_tables", "TaskPool", "get_task_pool", "stream_state", "stream_states",
    "TASK_SETS", "TASK_POOL_SIZE", "TASK_POOL_SEED", "TASK_RESOLUTION", "TASK_N_THETA",
]  # fmt: skip

#: Lattice step (world units) of the task lattice: starts, goals and goal-cell fields.
#: Coarse enough that the fields of all cells fit in tens of MB and build at a world's
#: first reset without a long wait; fine enough that narrow passages of the layouts (the piano's gap) stay open.
TASK_RESOLUTION = 0.25
#: Headings of the task lattice.
TASK_N_THETA = 8
#: Offsets tried per drawn node before the node's own pose is used.
JITTER_TRIES = 4
#: Goal draws per start before a new start is drawn.
GOAL_TRIES = 64
#: Starts drawn before the draw gives up and returns the fallback task.
START_TRIES = 256
#: Field value meaning "unreachable from this node".
FIELD_UNREACHABLE = 65535
#: Largest goal-cell field table built (bytes): the fields of every cell cost
#: ``2 cells N`` bytes, quadratic in the world's area (a 10 x 10 layout: about 40 MB;
#: a 20 x 20 world already 16 times that).  Worlds beyond it (larger than about 15 x 15
#: units) get the landmark bound instead (:data:`FIELD_LANDMARKS` fields, linear in the area).
FIELD_MAX_BYTES = 256 * 2**20
#: Landmarks of the geodesic lower bound of worlds too large for the fields of every cell.
FIELD_LANDMARKS = 16

#: Named fixed task sets (``task_set=`` of the environments).
TASK_SETS = ("benchmark",)
#: Tasks of the "benchmark" set.
TASK_POOL_SIZE = 1024
#: Seed of the generator that draws the benchmark set (the same in every process).
TASK_POOL_SEED = 20_261_213
#: Pools kept per process (least recently used out).
_POOL_CACHE_SIZE = 8

# MRG32k3a constants (L'Ecuyer 1999, Table II: the recommended 32-bit generator).
_M1 = 4294967087
_M2 = 4294944443
_A12 = 1403580
_A13N = 810728
_A21 = 527612
_A23N = 1370589
#: Words of one stream's state: (x_{n-3}, x_{n-2}, x_{n-1}, y_{n-3}, y_{n-2}, y_{n-1}).
STREAM_WORDS = 6

# Task-lattice numbers passed to the kernels (a float64 array).
T_X0, T_Y0, T_H, T_NT, T_MARGIN, T_RRAD, T_NX, T_NY = 0, 1, 2, 3, 4, 5, 6, 7
N_TPARAMS = 8


class TaskLattice(NamedTuple):
    """The task lattice as the draw kernels read it (:class:`TaskTables` packs it once: ``task_lattice``).

    Python hands the kernels a plain tuple of these fields; :func:`_draw_task` rebuilds the bundle.
    """

    #: float64 (N_TPARAMS,): the lattice numbers (``T_*`` indices)
    tparams: np.ndarray
    #: int64: the free nodes grouped by component, each node's component, the components' offsets into ``nodes``
    nodes: np.ndarray
    labels: np.ndarray
    comp_off: np.ndarray
    #: float64 (nx, ny, n_theta): node clearances
    clear: np.ndarray
    #: int64 (nx * ny,): each cell's field row
    cell_row: np.ndarray


# ------------------------------------------------------------------------------ streams
@kernel
def _mrg_next(S):
    """Advance MRG32k3a state ``S`` (int64, 6 words) one step and return ``z`` in ``[1, m1]``.

    ``x_n = (a12 x_{n-2} - a13n x_{n-3}) mod m1``, ``y_n = (a21 y_{n-1} - a23n y_{n-3})
    mod m2``, ``z_n = (x_n - y_n) mod m1`` mapped to ``[1, m1]`` (L'Ecuyer 1999, eqs. 2
    and 5).  The products are below ``1.4e6 * 4.3e9 < 2**53``: exact in int64.
    """
    p1 = (_A12 * S[1] - _A13N * S[0]) % _M1
    S[0] = S[1]
    S[1] = S[2]
    S[2] = p1
    p2 = (_A21 * S[5] - _A23N * S[3]) % _M2
    S[3] = S[4]
    S[4] = S[5]
    S[5] = p2
    if p1 > p2:
        return p1 - p2
    return p1 - p2 + _M1


@kernel
def _draw_index(S, n):
    """Draw an index in ``[0, n)`` from stream ``S`` (advances it; bias below ``n / 2**32``)."""
    return (_mrg_next(S) - 1) % n


@kernel
def _draw_uniform(S):
    """Draw a float in ``(0, 1)`` from stream ``S``: ``(z - 1/2) / m1`` (L'Ecuyer 1999, eq. 5)."""
    return (_mrg_next(S) - 0.5) / _M1


def stream_state(seed) -> np.ndarray:
    """The MRG32k3a state (int64, 6 words) of the task stream seeded ``seed``.

    ``seed`` is an integer ``>= 0`` (any size); the words come from
    ``numpy.random.SeedSequence(seed)``, reduced into each component's range (a
    component that comes out all zero, probability about ``2**-96``, gets a 1).
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or int(seed) < 0:
        raise ValueError(f"seed (current value: {seed!r}) must be an integer >= 0")
    w = np.random.SeedSequence(int(seed)).generate_state(STREAM_WORDS, dtype=np.uint32).astype(np.int64)
    S = np.empty(STREAM_WORDS, dtype=np.int64)
    S[:3] = w[:3] % _M1
    S[3:] = w[3:] % _M2
    if not S[:3].any():
        S[2] = 1
    if not S[3:].any():
        S[5] = 1
    return S


def stream_states(seeds) -> np.ndarray:
    """Stream states ``(n, 6)`` for a sequence of integer seeds (see :func:`stream_state`)."""
    seeds = list(seeds)
    out = np.empty((len(seeds), STREAM_WORDS), dtype=np.int64)
    for i, s in enumerate(seeds):
        out[i] = stream_state(s)
    return out


# ------------------------------------------------------------------------------ drawing kernels
@kernel(numpy_errors=True)
def _node_pose(S, u, tp, clear, shapes, bounds, out, buf):
    """Write a pose near free lattice node ``u`` into ``out[0:3]`` (step 1 of the module docstring).

    ``shapes`` is the :class:`polyworld.sim.planning.Shapes` bundle.  Returns False when
    not even the node's own pose passes the exact contact test (the node's rasterized
    clearance and the contact test disagree: a draw of another node follows).
    """
    T = int(tp[T_NT])
    ny = int(tp[T_NY])
    h = tp[T_H]
    dth = 2.0 * math.pi / T
    i = u // (ny * T)
    j = (u // T) % ny
    k = u % T
    c = clear[i, j, k] - tp[T_MARGIN]
    xn = tp[T_X0] + i * h
    yn = tp[T_Y0] + j * h
    tn = k * dth
    for _ in range(JITTER_TRIES):
        dx = (_draw_uniform(S) - 0.5) * h
        dy = (_draw_uniform(S) - 0.5) * h
        dt = (_draw_uniform(S) - 0.5) * dth
        D = math.sqrt(dx * dx + dy * dy) + tp[T_RRAD] * abs(dt)
        if D >= c:  # shrink the offset into the certified ball: D becomes c / 2
            f = 0.5 * c / D
            dx *= f
            dy *= f
            dt *= f
        th = _wrap(tn + dt)
        if _pose_free(shapes, bounds, xn + dx, yn + dy, th, buf):
            out[0] = xn + dx
            out[1] = yn + dy
            out[2] = th
            return True
    th = _wrap(tn)
    out[0] = xn
    out[1] = yn
    out[2] = th
    return _pose_free(shapes, bounds, xn, yn, th, buf)


@kernel(numpy_errors=True)
def _draw_task(S, lo, hi, lattice, shapes, bounds, out, buf):
    """Draw a certified task from stream ``S`` (the module docstring): start ``out[0:3]``, goal ``out[3:6]``.

    ``lo <= |goal - start| <= hi`` in ``(x, y)``.  ``lattice`` is the :class:`TaskLattice`
    bundle and ``shapes`` the :class:`polyworld.sim.planning.Shapes` bundle (its radius the
    lattice's ``tparams[T_RRAD]``).  Returns the goal cell's field row (``cell_row``;
    ``>= 0``), or -2 when :data:`START_TRIES` starts found no goal (``out`` then holds
    nothing of use: the caller takes the fallback task).
    """
    tp, nodes, labels, comp_off, clear, cell_row = TaskLattice(*lattice)
    n = nodes.shape[0]
    T = int(tp[T_NT])
    ny = int(tp[T_NY])
    h = tp[T_H]
    slack = h * math.sqrt(2.0)  # how far the offsets move the two poses apart, at most
    for _ in range(START_TRIES):
        u = nodes[_draw_index(S, n)]
        if not _node_pose(S, u, tp, clear, shapes, bounds, out[0:3], buf):
            continue
        lab = labels[u]
        a = comp_off[lab]
        m = comp_off[lab + 1] - a
        su = u // (ny * T)
        sv = (u // T) % ny
        for _g in range(GOAL_TRIES):
            v = nodes[a + _draw_index(S, m)]
            gi = v // (ny * T)
            gj = (v // T) % ny
            dn = h * math.sqrt(float((gi - su) ** 2 + (gj - sv) ** 2))
            if dn < lo - slack or dn > hi + slack:
                continue
            if not _node_pose(S, v, tp, clear, shapes, bounds, out[3:6], buf):
                continue
            d = math.sqrt((out[3] - out[0]) ** 2 + (out[4] - out[1]) ** 2)
            if d < lo or d > hi:
                continue
            return cell_row[gi * ny + gj]
    return -2


@kernel(numpy_errors=True)
def _cell_of(tp, x, y):
    """Flat ``(x, y)`` cell index ``i * ny + j`` of the task-lattice node nearest ``(x, y)`` (clamped)."""
    nx = int(tp[T_NX])
    ny = int(tp[T_NY])
    i = int(math.floor((x - tp[T_X0]) / tp[T_H] + 0.5))
    j = int(math.floor((y - tp[T_Y0]) / tp[T_H] + 0.5))
    i = min(nx - 1, max(0, i))
    j = min(ny - 1, max(0, j))
    return i * ny + j


@kernel(numpy_errors=True)
def _field_lookup_q(fields, row, x0, y0, h, ntheta, q, x, y, theta):
    """Geodesic cost-to-cell at a continuous pose from row ``row`` of a uint16 field table.

    The interpolation of :func:`polyworld.sim.planning._field_lookup` on the values
    ``q * fields[row, i, j, k]`` (65535: unreachable): trilinear over the 8 surrounding
    nodes when all are reachable; otherwise ``min(value + |(x, y) - node|)`` over the
    reachable ones; ``inf`` when none is.  Poses off the lattice are clamped to it.
    """
    return _field_interp(fields[row], x0, y0, h, ntheta, x, y, theta, q, FIELD_UNREACHABLE)


@kernel(numpy_errors=True)
def _landmark_bound(fields, cell, x0, y0, h, ntheta, q, x, y, theta):
    """The ALT lower bound (module docstring, "Landmarks") on the geodesic cost from a pose to goal cell ``cell``.

    ``fields[i, j, k, l]`` is landmark ``l``'s uint16 field at node ``(i, j, k)`` (``q``
    per unit, 65535: unreachable; landmark-minor, so a node's values share a cache line)
    and ``cell`` the goal cell's flat index ``i * ny + j``.  The goal cell's value for a
    landmark spans ``[lo, hi]`` over its free headings (``fields[i, j, ntheta, l]`` and
    ``fields[i, j, ntheta + 1, l]``, 65535 when none); at a lattice node of value ``f``
    the landmark bounds the node's cost to the cell by the distance from ``f`` to
    ``[lo, hi]``, and the node's bound is the largest over the landmarks that reach it
    and the cell.  The pose's value interpolates the bounds of the 8 nodes about it as
    :func:`polyworld.sim.planning._field_interp` interpolates a field's values (trilinear, or
    ``min(bound + |(x, y) - node|)`` when one is missing), so it stays below the exact
    goal-cell field's value wherever the fields of every cell would give one; ``inf``
    when no node has a bound.
    """
    nx = fields.shape[0]
    ny = fields.shape[1]
    gi = cell // ny
    gj = cell - gi * ny
    cube = _field_cube(nx, ny, x0, y0, h, ntheta, x, y, theta)
    state = _blend_start()
    for n in range(8):
        ii, jj, kk, wt, dxy = _cube_node(n, cube, nx, ny, ntheta, x0, y0, h, x, y)
        node = np.int64(-1)  # the node's bound, in quanta (-1: no landmark reaches both)
        for m in range(fields.shape[3]):
            f = np.int64(fields[ii, jj, kk, m])  # signed: the differences below may be negative
            if f == FIELD_UNREACHABLE:
                continue
            lo = np.int64(fields[gi, gj, ntheta, m])
            if lo != FIELD_UNREACHABLE:
                node = max(node, lo - f, f - np.int64(fields[gi, gj, ntheta + 1, m]), 0)
        state = _blend(state, node >= 0, q * node, wt, dxy)
    return _blend_value(state)


@kernel
def _build_cell_fields(graph, free, cells, quantum, out):
    """Dijkstra from every cell of ``cells`` (flat ``i * ny + j``): ``out[r, node]`` = cost / quantum.

    Sources: the cell's free nodes, every heading, cost 0.  Values are rounded to the
    nearest multiple of ``quantum``, capped at 65534; 65535 where unreachable.
    ``graph`` is the lattice's :class:`polyworld.sim.planning.Graph`.  Returns the largest
    finite cost seen (before rounding).
    """
    nx, ny, T = graph[0].shape
    N = nx * ny * T
    dist = np.empty(N)
    parent = np.empty(N, dtype=np.int64)
    cap = 11 * N + T + 16  # one heap entry per relaxation (10 per node) plus the sources
    hk = np.empty(cap)
    hv = np.empty(cap, dtype=np.int64)
    src = np.empty(T, dtype=np.int64)
    src_cost = np.zeros(T)
    tgt = np.full(N, np.inf)
    fr = free.reshape(N)
    top = 0.0
    for r in range(cells.shape[0]):
        cell = cells[r]
        ns = 0
        for k in range(T):
            q = cell * T + k
            if fr[q]:
                src[ns] = q
                ns += 1
        _search(graph, src[:ns], src_cost[:ns], tgt, 0.0, 0.0, False, (dist, parent, hk, hv))
        for q in range(N):
            d = dist[q]
            if d < np.inf:
                if d > top:
                    top = d
                out[r, q] = min(65534, int(d / quantum + 0.5))
            else:
                out[r, q] = FIELD_UNREACHABLE
    return top


# ------------------------------------------------------------------------------ tables
class TaskTables:
    """Per-world tables from which kernels draw certified tasks (module docstring).

    Parameters
    ----------
    world : World or anything :func:`polyworld.sim.world.resolve_world` accepts

    Attributes
    ----------
    lattice : polyworld.sim.planning.Planner
        The task lattice (:data:`TASK_RESOLUTION`, :data:`TASK_N_THETA`).
    nodes : ndarray of int64
        Flat ids of the free lattice nodes, grouped by component.
    labels : ndarray of int64
        Component label of every node (-1 where blocked).
    comp_off : ndarray of int64
        ``nodes[comp_off[l]:comp_off[l + 1]]`` are the nodes of component ``l``.
    clear : ndarray (nx, ny, n_theta)
        Node clearances (the lattice's :attr:`Planner.clearance_grid`).
    cell_row : ndarray of int64, shape (nx * ny,)
        Row of :attr:`fields` of each ``(x, y)`` cell (-1: the cell has no free node).
    tparams : ndarray of float64
        Lattice numbers of the kernels (``T_*`` indices).
    task_lattice : tuple
        :class:`TaskLattice` of these arrays, as a plain tuple (what :func:`_draw_task` reads).
    shapes : tuple
        :class:`polyworld.sim.planning.Shapes` of the lattice's robot and obstacles, as a plain tuple.
    wbox, grid, gcells, bounds
        Obstacle-part bounding boxes, their part grid (:attr:`polyworld.sim.world.World.part_grid`,
        the broad phase) and the world's bounds, for the exact contact test.
    fallback : ndarray, shape (7,)
        A task drawn when the tables are built (start, goal, field row), returned by
        the kernels in the rare case a draw gives up.
    """

    def __init__(self, world):
        from polyworld.errors import InfeasibleError
        from polyworld.sim.planning import get_planner, lattice_resolution
        from polyworld.sim.world import World, resolve_world

        if not isinstance(world, World):
            world = resolve_world(world)
        # TASK_RESOLUTION, coarsened on worlds too large for it (planning.MAX_NODES)
        h = lattice_resolution(world.bounds, TASK_N_THETA, default=TASK_RESOLUTION)
        L = get_planner(world, resolution=h, n_theta=TASK_N_THETA)
        self.lattice = L
        self.world = L.world
        labels = np.ascontiguousarray(L.labels, dtype=np.int64)
        free = np.flatnonzero(labels >= 0)
        if free.size == 0:
            raise InfeasibleError(
                f"world {self.world.name!r} leaves the robot no free lattice node (robot radius {L._rrad:.3g}): no task can be drawn"
            )
        order = np.argsort(labels[free], kind="stable")
        self.nodes = np.ascontiguousarray(free[order], dtype=np.int64)
        self.labels = labels
        counts = np.bincount(labels[free], minlength=int(labels.max()) + 1)
        self.comp_off = np.zeros(counts.size + 1, dtype=np.int64)
        self.comp_off[1:] = np.cumsum(counts)
        self.clear = np.ascontiguousarray(L.clearance_grid, dtype=np.float64)
        nx, ny, T = L.shape
        has = L.free.any(axis=2).reshape(nx * ny)
        self.cells = np.ascontiguousarray(np.flatnonzero(has), dtype=np.int64)
        #: landmarks of the geodesic bound: 0 when the fields of every cell fit (module docstring)
        self.n_landmarks = 0 if 2 * self.cells.size * nx * ny * T <= FIELD_MAX_BYTES else min(FIELD_LANDMARKS, self.cells.size)
        self.cell_row = np.full(nx * ny, -1, dtype=np.int64)
        # a goal's row: its cell's field, or with landmarks its flat cell index
        self.cell_row[self.cells] = self.cells if self.n_landmarks else np.arange(self.cells.size)
        tp = np.zeros(N_TPARAMS)
        tp[T_X0], tp[T_Y0] = L.origin
        tp[T_H] = L.resolution
        tp[T_NT] = T
        tp[T_MARGIN] = L.margin
        tp[T_RRAD] = L._rrad
        tp[T_NX], tp[T_NY] = nx, ny
        self.tparams = tp
        self.Rloc, self.roff = L._Rloc, L._roff
        self.W, self.woff = L._W, L._woff
        self.wbox = np.ascontiguousarray(L._wbox)
        self.grid, self.gcells = L._grid, L._gcells
        self.bounds = np.ascontiguousarray(L._bounds)
        self.task_lattice = tuple(TaskLattice(tp, self.nodes, self.labels, self.comp_off, self.clear, self.cell_row))
        self.shapes = tuple(Shapes(self.Rloc, self.roff, tp[T_RRAD], self.W, self.woff, self.wbox, self.grid, self.gcells))
        self._fields = None
        #: the landmark cells (flat indices; built with the fields), None without landmarks
        self.landmarks = None
        self.quantum = 1.0
        self._fallbacks = {}

    # ------------------------------------------------------------------ drawing
    def fallback(self, min_distance: float, max_distance=None) -> np.ndarray:
        """The fallback task for these bounds: ``(start (3), goal (3), row)``, drawn once from a fixed stream.

        Raises
        ------
        InfeasibleError
            When not even that draw finds a task (no two connected free poses that far apart).
        """
        from polyworld.errors import InfeasibleError

        lo = float(min_distance)
        hi = math.inf if max_distance is None else float(max_distance)
        key = (lo, hi)
        fb = self._fallbacks.get(key)
        if fb is None:
            out = np.zeros(6)
            row = self._draw(stream_state(TASK_POOL_SEED), lo, hi, out)
            if row == -2:
                raise InfeasibleError(
                    f"no task in world {self.world.name!r} with min_distance={min_distance!r}, max_distance={max_distance!r} "
                    f"after {START_TRIES} starts of {GOAL_TRIES} goals each: the free space has no two connected poses that far apart"
                )
            fb = np.concatenate([out, [float(row)]])
            self._fallbacks[key] = fb
        return fb

    def _draw(self, S, lo, hi, out):
        buf = np.empty_like(self.Rloc)
        return int(_draw_task(S, lo, hi, self.task_lattice, self.shapes, self.bounds, out, buf))

    def draw(self, S, min_distance: float, max_distance=None):
        """Draw one task from stream ``S`` (advanced): ``(start, goal, field row)``.

        The kernels' draw (:func:`_draw_task`), falling back to :meth:`fallback`.
        """
        lo = float(min_distance)
        hi = math.inf if max_distance is None else float(max_distance)
        out = np.zeros(6)
        row = self._draw(S, lo, hi, out)
        if row == -2:
            fb = self.fallback(lo, hi)
            out[:] = fb[:6]
            row = int(fb[6])
        return out[:3].copy(), out[3:].copy(), row

    def row_of(self, x: float, y: float) -> int:
        """The field row of the cell nearest ``(x, y)`` (-1 when that cell has no free node)."""
        return int(self.cell_row[int(_cell_of(self.tparams, float(x), float(y)))])

    # ------------------------------------------------------------------ fields
    @property
    def fields(self) -> np.ndarray:
        """Goal-cell distance fields, uint16, shape ``(cells, nx, ny, n_theta)`` (built on first use).

        ``quantum * fields[r, i, j, k]``: the geodesic cost from node ``(i, j, k)`` to
        cell ``cells[r]`` (module docstring); 65535 where unreachable.  With landmarks
        (:attr:`n_landmarks` > 0) the landmark cells' fields instead (:attr:`landmarks`),
        landmark-minor, each cell's least and largest value over its headings after the
        headings: shape ``(nx, ny, n_theta + 2, n_landmarks)`` (:func:`_landmark_bound`).
        """
        if self._fields is None:
            self._build_fields()
        return self._fields

    def _build_fields(self):
        L = self.lattice
        nx, ny, T = L.shape
        N = nx * ny * T
        rows = self.n_landmarks or self.cells.size
        size = 2 * rows * (nx * ny * (T + 2) if self.n_landmarks else N)  # landmarks: + each cell's span
        if size > FIELD_MAX_BYTES:
            raise ValueError(
                f"geodesic shaping on world {self.world.name!r} needs {rows} {'landmark' if self.n_landmarks else 'goal-cell'} "
                f"fields of {N} lattice nodes "
                f"({size / 2**20:.0f} MiB), more than FIELD_MAX_BYTES ({FIELD_MAX_BYTES / 2**20:.0f} MiB): "
                f"use shaping='euclidean' on a world this large"
            )
        # The graph is symmetric, so within a component every cost is at most twice the
        # eccentricity of any one node: one Dijkstra per component bounds them all.
        ecc = 0.0
        first = None  # the costs from the first free node (the first landmark is the farthest of them)
        for u in self.nodes[self.comp_off[:-1]]:
            _, _, dist, _ = L._run_search(np.array([u], dtype=np.int64), np.zeros(1), np.full(N, np.inf), 0.0, 0.0, False)
            first = dist if first is None else first
            fin = dist[np.isfinite(dist)]
            ecc = max(ecc, float(fin.max()) if fin.size else 0.0)
        self.quantum = max(2.0 * ecc / 65000.0, 1e-6)
        args = (L._graph(), L.free)
        if not self.n_landmarks:
            out = np.empty((self.cells.size, N), dtype=np.uint16)
            _build_cell_fields(*args, self.cells, self.quantum, out)
            self._fields = out.reshape(self.cells.size, nx, ny, T)
            return
        # farthest-point landmarks: the first farthest from the first free node (its
        # eccentricity search above), each next the free node farthest from those so far
        # (65535, unreached, is the largest value)
        out = np.empty((self.n_landmarks, N), dtype=np.uint16)
        cost = np.where(np.isfinite(first[self.nodes]), first[self.nodes], -1.0)
        v = int(self.nodes[np.argmax(cost)])
        near = np.full(self.nodes.size, FIELD_UNREACHABLE, dtype=np.uint16)
        cells = []
        for m in range(self.n_landmarks):
            cells.append(v // T)
            _build_cell_fields(*args, np.array([v // T]), self.quantum, out[m:m + 1])
            np.minimum(near, out[m, self.nodes], out=near)
            far = int(np.argmax(near))
            if near[far] == 0:  # every free node lies in a landmark cell
                out = out[:m + 1]
                break
            v = int(self.nodes[far])
        self.n_landmarks = out.shape[0]
        self.landmarks = np.array(cells, dtype=np.int64)
        F = np.empty((nx, ny, T + 2, self.n_landmarks), dtype=np.uint16)
        F[:, :, :T] = out.reshape(self.n_landmarks, nx, ny, T).transpose(1, 2, 3, 0)
        reach = F[:, :, :T] != FIELD_UNREACHABLE  # each cell's span over its reached headings
        F[:, :, T] = np.where(reach, F[:, :, :T], FIELD_UNREACHABLE).min(axis=2)
        F[:, :, T + 1] = np.where(reach.any(axis=2), np.where(reach, F[:, :, :T], 0).max(axis=2), FIELD_UNREACHABLE)
        self._fields = F

    def field_value(self, row: int, pose) -> float:
        """The shaping distance of goal row ``row`` at ``pose`` (world units): :func:`_field_lookup_q`,
        or with landmarks :func:`_landmark_bound`."""
        L = self.lattice
        q = np.asarray(pose, dtype=np.float64)
        lookup = _landmark_bound if self.n_landmarks else _field_lookup_q
        return float(lookup(self.fields, int(row), L.origin[0], L.origin[1], L.resolution, L.n_theta,
                            self.quantum, q[0], q[1], q[2]))  # fmt: skip

    def __repr__(self) -> str:
        return (f"TaskTables(world={self.world.name!r}, nodes={self.nodes.size}, components={self.comp_off.size - 1}, "
                f"cells={self.cells.size}, fields={'built' if self._fields is not None else 'not built'}"
                + (f", landmarks={self.n_landmarks}" if self.n_landmarks else "") + ")")


_TABLES: OrderedDict[object, TaskTables] = OrderedDict()
_TABLES_CACHE_SIZE = 8


def get_task_tables(world) -> TaskTables:
    """The :class:`TaskTables` of ``world``, built on first use and cached per world content."""
    from polyworld.sim.world import World, resolve_world

    if not isinstance(world, World):
        world = resolve_world(world)
    return _lru_get(_TABLES, world, _TABLES_CACHE_SIZE, lambda: TaskTables(world))


# ------------------------------------------------------------------------------ the fixed task set
class TaskPool:
    """A fixed set of certified tasks of one world and planner configuration, built lazily.

    Task ``k`` is a pure function of the pool's configuration, its ``seed`` and ``k``:
    ``planner.sample_task(numpy.random.default_rng([seed, k]), ...)``, a certified plan
    whose length it keeps.  So a task is built the first time it is needed
    (:meth:`task`), in any order, and every process builds the same pool.  Reading
    :attr:`starts`, :attr:`goals` or :attr:`lengths` builds all the tasks first
    (:meth:`build_all`; a planner query each).

    Attributes
    ----------
    starts, goals : ndarray, shape (size, 3)
        Start and goal poses ``(x, y, theta)``, world frame, float64 (read-only).
    lengths : ndarray, shape (size,)
        The planner's ``(x, y)`` path length of each task (world units).
    size, seed : int
    """

    def __init__(self, planner, min_distance, max_distance, size, seed):
        self._planner = planner
        self._bounds = (min_distance, max_distance)
        self.seed = int(seed)
        self.size = int(size)
        self._starts = np.zeros((size, 3))
        self._goals = np.zeros((size, 3))
        self._lengths = np.zeros(size)
        self._ready = np.zeros(size, dtype=bool)

    def task(self, k: int) -> tuple[np.ndarray, np.ndarray, float]:
        """Task ``k``: ``(start, goal, shortest path length)``, built on first use."""
        k = int(k)
        if not 0 <= k < self.size:
            raise IndexError(f"task index (current value: {k}) must be in [0, {self.size - 1}]")
        if not self._ready[k]:
            rng = np.random.default_rng([self.seed, k])
            lo, hi = self._bounds
            s, g, length = self._planner.sample_task(rng, min_distance=lo, max_distance=hi)
            self._starts[k] = s
            self._goals[k] = g
            self._lengths[k] = length
            self._ready[k] = True
        return self._starts[k].copy(), self._goals[k].copy(), float(self._lengths[k])

    def build_all(self) -> TaskPool:
        """Build every task not built yet (a planner query each)."""
        for k in np.flatnonzero(~self._ready):
            self.task(int(k))
        return self

    @property
    def n_built(self) -> int:
        """How many tasks are built."""
        return int(self._ready.sum())

    def _ro(self, a):
        self.build_all()
        v = a.view()
        v.setflags(write=False)
        return v

    starts = property(lambda self: self._ro(self._starts), doc="Start poses, shape (size, 3).")
    goals = property(lambda self: self._ro(self._goals), doc="Goal poses, shape (size, 3).")
    lengths = property(lambda self: self._ro(self._lengths), doc="Shortest path lengths, shape (size,).")

    def __repr__(self) -> str:
        return f"TaskPool(size={self.size}, built={self.n_built})"


_POOLS: OrderedDict[tuple, TaskPool] = OrderedDict()


def get_task_pool(planner, min_distance: float, max_distance=None, size: int = TASK_POOL_SIZE,
                  seed: int = TASK_POOL_SEED) -> TaskPool:  # fmt: skip
    """The :class:`TaskPool` of ``planner``'s world for these task bounds, built once per process.

    Pools are cached per (world, lattice, dynamics, bounds, size, seed).

    Parameters
    ----------
    planner : polyworld.sim.planning.Planner
    min_distance : float
    max_distance : float or None
    size : int
        Number of tasks (``>= 1``).
    seed : int

    Examples
    --------
    >>> from polyworld.sim.planning import get_planner
    >>> P = get_planner("empty", resolution=0.5, n_theta=8)
    >>> pool = get_task_pool(P, 2.0, size=4, seed=1)
    >>> pool.size, bool((pool.lengths >= 2.0).all())
    (4, True)
    >>> get_task_pool(P, 2.0, size=4, seed=1) is pool
    True
    """
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1:
        raise ValueError(f"size (current value: {size!r}) must be an integer >= 1")
    lo = float(min_distance)
    hi = None if max_distance is None else float(max_distance)
    key = (planner.world, planner.resolution, planner.n_theta, planner.margin, planner.dynamics, lo, hi, int(size), int(seed))
    return _lru_get(_POOLS, key, _POOL_CACHE_SIZE, lambda: TaskPool(planner, lo, hi, int(size), int(seed)))
