"""Pools of certified navigation tasks, and the per-environment task streams that draw from them.

A *task* is a start pose, a goal pose and the planner's shortest path length between
them, certified feasible by :meth:`polyworld.planning.Planner.sample_task` (both poses
collision-free, linked to the lattice, and a certified plan between them).  Drawing
one takes milliseconds (a geodesic distance field for the goal as many again), far too
slow for the ~16 autoresets per step of 4,096 batched environments.  So each
configuration draws its tasks from a :class:`TaskPool`: ``size`` tasks built once per
process from a fixed seed (with the goal's distance field, stored as float32, when the
shaping is geodesic) and cached.

Which task an episode gets is decided by a small generator kept per environment,
MRG32k3a (L'Ecuyer, "Good parameters and implementations for combined multiple
recursive random number generators", Operations Research 47(1), 1999), written in numba so that a batched kernel draws inside its parallel loop.  Its
arithmetic is exact in int64 (every product is below ``2**53``), so it gives the same
numbers compiled and as plain Python.  A stream is seeded from an integer through
:class:`numpy.random.SeedSequence`; the single environment seeded ``s + i`` and
the ``i``-th environment of a vector seeded ``s`` hold the same stream, and so draw the
same tasks.

Examples
--------
>>> S = stream_state(7)
>>> a = [int(_draw_index(S, 10)) for _ in range(5)]
>>> b = [int(_draw_index(stream_state(7), 10))]
>>> a[0] == b[0], all(0 <= k < 10 for k in a)
(True, True)
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np
from ._numba import kernel

__all__ = ["TaskPool", "get_task_pool", "stream_state", "stream_states", "TASK_POOL_SIZE", "GEODESIC_TASK_POOL_SIZE", "TASK_POOL_SEED"]

#: Tasks per pool with Euclidean shaping: enough that a policy cannot fit the pool
#: itself (PPO trained on a pool of 64 reached 0.97 on it and 0.85 on fresh tasks).
#: Building one takes about 4 ms (a certified plan), so a pool costs ~4 s per process.
TASK_POOL_SIZE = 1024
#: Tasks per pool with geodesic shaping.  Each holds a float32 distance field
#: (nx * ny * n_theta * 4 bytes: 640 kB on the default 100 x 100 x 16 lattice) that
#: takes ~70 ms to compute, so these pools are smaller.
GEODESIC_TASK_POOL_SIZE = 64
#: Seed of the generator that draws a pool's tasks (the pool is the same in every process).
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
    """Draw a task index in ``[0, n)`` from stream ``S`` (advances it; bias below ``n / 2**32``)."""
    return (_mrg_next(S) - 1) % n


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


# ------------------------------------------------------------------------------ pools
class TaskPool:
    """A fixed set of certified tasks of one world and planner configuration, built lazily.

    Task ``k`` is a pure function of the pool's configuration, its ``seed`` and ``k``:
    it is drawn by ``planner.sample_task(numpy.random.default_rng([seed, k]), ...)``
    (with the goal's distance field when the pool is geodesic; a task whose goal has
    none is redrawn from the same generator).  So a task is built the first time it is
    needed (:meth:`task`), in any order, and every process builds the same pool.
    Reading :attr:`starts`, :attr:`goals`, :attr:`lengths`, :attr:`field_index` or
    :attr:`fields` builds all the tasks first (:meth:`build_all`): the vector
    environment does that once, before its kernel reads them.

    Attributes
    ----------
    starts, goals : ndarray, shape (size, 3)
        Start and goal poses ``(x, y, theta)``, world frame, float64 (read-only).
    lengths : ndarray, shape (size,)
        The planner's ``(x, y)`` path length of each task (world units).
    field_index : ndarray of int64, shape (size,)
        Row of :attr:`fields` holding the task's goal distance field (0 for all when
        the pool has no fields).
    fields : ndarray of float32, shape (n_fields, nx, ny, n_theta)
        Geodesic cost-to-goal grids (:class:`polyworld.planning.DistanceField`) of the
        goals, float32 (the lattice costs are sums of steps of at least 0.005 units;
        float32 keeps them to about 1e-6 relative).  Without geodesic shaping, one
        ``(1, 1, 1, 1)`` grid of ``inf``.
    origin, resolution, n_theta
        The lattice of the fields (``_field_lookup`` arguments).
    geodesic : bool
    size : int
    """

    def __init__(self, planner, min_distance, max_distance, geodesic, size, seed):
        self._planner = planner
        self._bounds = (min_distance, max_distance)
        self.seed = int(seed)
        self.geodesic = bool(geodesic)
        self.size = int(size)
        self.origin = (float(planner.origin[0]), float(planner.origin[1]))
        self.resolution = float(planner.resolution)
        self.n_theta = int(planner.n_theta)
        self._starts = np.zeros((size, 3))
        self._goals = np.zeros((size, 3))
        self._lengths = np.zeros(size)
        self._ready = np.zeros(size, dtype=bool)
        if self.geodesic:
            self._fields = None  # allocated at the first field (its lattice shape)
            self._field_index = np.arange(size, dtype=np.int64)
        else:
            self._fields = np.full((1, 1, 1, 1), np.inf, dtype=np.float32)
            self._field_index = np.zeros(size, dtype=np.int64)

    def task(self, k: int) -> tuple[np.ndarray, np.ndarray, float]:
        """Task ``k``: ``(start, goal, shortest path length)``, built on first use."""
        k = int(k)
        if not 0 <= k < self.size:
            raise IndexError(f"task index (current value: {k}) must be in [0, {self.size - 1}]")
        if not self._ready[k]:
            self._build(k)
        return self._starts[k].copy(), self._goals[k].copy(), float(self._lengths[k])

    def _build(self, k: int) -> None:
        from polyworld.errors import InfeasibleError

        rng = np.random.default_rng([self.seed, k])
        lo, hi = self._bounds
        for _ in range(100):
            s, g, length = self._planner.sample_task(rng, min_distance=lo, max_distance=hi)
            if self.geodesic:
                try:
                    f = self._planner.distance_field(g)
                except InfeasibleError:  # goal not linkable to the lattice: draw another task
                    continue
                grid = np.asarray(f.grid, dtype=np.float32)
                if self._fields is None:
                    self._fields = np.empty((self.size,) + grid.shape, dtype=np.float32)
                self._fields[k] = grid
            break
        else:
            raise InfeasibleError(f"task {k} of the pool: no goal with a distance field in 100 draws")
        self._starts[k] = s
        self._goals[k] = g
        self._lengths[k] = length
        self._ready[k] = True

    def build_all(self) -> "TaskPool":
        """Build every task not built yet (about 4 ms each; 70 ms more with a field)."""
        for k in np.flatnonzero(~self._ready):
            self._build(int(k))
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
    field_index = property(lambda self: self._ro(self._field_index), doc="Field row of each task.")
    fields = property(lambda self: self._ro(self._fields), doc="Distance field grids (float32).")

    def field(self, k: int) -> np.ndarray:
        """The distance field grid of task ``k`` (a read-only float32 view; built on first use)."""
        self.task(k)
        v = self._fields[self._field_index[int(k)]].view()
        v.setflags(write=False)
        return v

    def __repr__(self) -> str:
        return f"TaskPool(size={self.size}, geodesic={self.geodesic}, built={self.n_built})"


def _build_pool(planner, min_distance, max_distance, geodesic, size, seed) -> TaskPool:
    return TaskPool(planner, min_distance, max_distance, geodesic, size, seed)


_POOLS: "OrderedDict[tuple, TaskPool]" = OrderedDict()


def get_task_pool(planner, min_distance: float, max_distance=None, geodesic: bool = False,
                  size: int | None = None, seed: int = TASK_POOL_SEED) -> TaskPool:  # fmt: skip
    """The :class:`TaskPool` of ``planner``'s world for these task bounds, built once per process.

    Tasks are drawn by ``planner.sample_task(rng, min_distance, max_distance)`` with
    ``rng = numpy.random.default_rng(seed)``, so every process builds the same pool;
    with ``geodesic`` each goal also gets its distance field (tasks whose goal has
    none are redrawn).  Pools are cached per (world, lattice, dynamics, bounds, geodesic, size,
    seed).

    Parameters
    ----------
    planner : polyworld.planning.Planner
    min_distance : float
    max_distance : float or None
    geodesic : bool
    size : int or None
        Number of tasks (``>= 1``); None: :data:`TASK_POOL_SIZE`, or
        :data:`GEODESIC_TASK_POOL_SIZE` with ``geodesic``.
    seed : int

    Examples
    --------
    >>> from polyworld.planning import get_planner
    >>> P = get_planner("empty", resolution=0.5, n_theta=8)
    >>> pool = get_task_pool(P, 2.0, size=4, seed=1)
    >>> pool.size, bool((pool.lengths >= 2.0).all())
    (4, True)
    >>> get_task_pool(P, 2.0, size=4, seed=1) is pool
    True
    """
    if size is None:
        size = GEODESIC_TASK_POOL_SIZE if geodesic else TASK_POOL_SIZE
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1:
        raise ValueError(f"size (current value: {size!r}) must be an integer >= 1")
    lo = float(min_distance)
    hi = None if max_distance is None else float(max_distance)
    key = (planner.world, planner.resolution, planner.n_theta, planner.margin, planner.dynamics, lo, hi, bool(geodesic), int(size), int(seed))
    pool = _POOLS.get(key)
    if pool is None:
        pool = _build_pool(planner, lo, hi, bool(geodesic), int(size), int(seed))
        _POOLS[key] = pool
        while len(_POOLS) > _POOL_CACHE_SIZE:
            _POOLS.popitem(last=False)
    else:
        _POOLS.move_to_end(key)
    return pool
