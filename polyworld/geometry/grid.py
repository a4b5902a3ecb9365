"""A uniform grid over the bounding boxes of convex parts: the broad phase of queries near a point.

The motion of a step (:mod:`polyworld.sim.motion`), the k-nearest observation of the
environments, the planner's clearance and contact queries (:mod:`polyworld.sim.planning`)
and the task draw (:mod:`polyworld.sim.tasks`) all ask the same question: which convex
parts of the world may lie within ``e`` of a point ``(x, y)``?  Testing every part
costs ``K`` per query, so a step would cost more the more obstacles a world has.  A
uniform grid (Ericson 2005, "Real-Time Collision Detection", sec. 7.1.1-7.1.3), built
once per world, answers it in time that depends on how many parts lie near the
point, not on ``K``:

- the grid covers the union of the parts' axis-aligned boxes with square cells of
  side ``h`` (about :data:`PARTS_PER_CELL` parts' worth of area per cell), cell
  ``(i, j)`` spanning ``[x0 + i h, x0 + (i + 1) h) x [y0 + j h, y0 + (j + 1) h)``;
- every part is listed in each cell its box meets: the cells ``i`` from
  ``floor((x_min - x0) / h)`` to ``floor((x_max - x0) / h)`` (clamped), and ``j``
  alike;
- a query visits the cells that the square ``[x - e', x + e'] x [y - e', y + e']``
  meets, ``e' = e + delta`` with ``delta = PART_GRID_PAD * s``
  (:mod:`polyworld.constants`), and reports each part listed there once: from the
  first cell of its own range that lies in the query's range, ``(max(i_0, a_0),
  max(j_0, b_0))`` (its own first cell ``(a_0, b_0)``, the query's ``(i_0, j_0)``), so
  no mark array is needed.

Exactness.  Callers apply to what the grid reports the very test that the brute
force applies to every part (a box gap, or :func:`polyworld.sim.motion._far`), so the
grid only has to report a superset of the parts that test keeps.  A part kept lies,
up to the round-off of that test (a few ulps), within ``e`` of ``(x, y)`` in both
axes, so its box meets the padded square; cell indices are ``floor((v - x0) / h)``,
monotone in ``v`` in floating point as in exact arithmetic, so its cell range meets
the query's, and it is reported.  The results are therefore those of the brute
force bit for bit, as long as the caller's result does not depend on the order the
parts come in (a minimum, an "any"), or the caller sorts them
(:func:`polyworld.sim.motion._pair_distances_near`).
"""

from __future__ import annotations

import math

import numpy as np

from polyworld._numba import kernel
from polyworld.constants import PART_GRID_PAD
from polyworld.errors import GeometryError

__all__ = ["part_grid", "grid_query", "grid_capacity", "grid_neighbourhoods", "PARTS_PER_CELL"]

#: Target number of parts per cell (a cost knob only: results do not depend on it).
#: About one: a query of the environments (half side ~2.3 units at the default
#: sensor range) then visits 3 x 3 cells of a default-density world.
PARTS_PER_CELL = 1.0
#: Largest number of cells along one axis (keeps the grid's arrays small for a
#: world of a few parts spread far apart).
MAX_CELLS_PER_AXIS = 1024

# Layout of the grid's float array ``G``.
G_X0, G_Y0, G_H, G_INV_H, G_NX, G_NY, G_PAD, G_K = range(8)
G_HEADER = 8
# The header entries of the neighbourhood lists (grid_neighbourhoods): their half side, their start in C,
# and their own lattice of cells (lower corner, side and its inverse, counts).
G_NB_E, G_NB_OFF, G_NB_X0, G_NB_Y0, G_NB_H, G_NB_INV_H, G_NB_NX, G_NB_NY = range(8, 16)
#: The neighbourhood lists' cells: about a quarter of the query's half side, no larger than the grid's cells and
#: no smaller than an eighth of them (at most 64 list cells per grid cell).
NB_CELL_PER_E, NB_MIN_CELL = 0.25, 0.125


def part_grid(boxes, cell=None) -> tuple[np.ndarray, np.ndarray]:
    """Build the uniform grid over parts' boxes ``(x_min, y_min, x_max, y_max)``, one row per part.

    ``cell`` is the cell side; None (default) picks about :data:`PARTS_PER_CELL` parts'
    worth of area per cell (at most :data:`MAX_CELLS_PER_AXIS` cells along an axis).
    It changes the cost only, never what the callers compute; ``cell=math.inf`` makes
    one cell that lists every part: the scan over all parts, as a reference.

    Returns
    -------
    G : ndarray float64, shape (8,)
        ``(x0, y0, h, 1 / h, nx, ny, delta, K)``: the lower corner, the cell side and
        its inverse, the cell counts, the query padding ``delta = PART_GRID_PAD * s``
        (``s`` = :func:`polyworld.constants.length_scale` of the boxes) and the number
        of parts.
    C : ndarray int64
        ``C[:nx ny + 1]``: cell starts (cell ``c = i + nx j``); then the part indices
        listed in the cells, cell by cell, ascending within a cell
        (``C[nx ny + 1 + C[c] : nx ny + 1 + C[c + 1]]``); then each part's first cell
        ``(a_0, b_0)`` at ``C[F + 2 k], C[F + 2 k + 1]`` with ``F = nx ny + 1 + C[nx ny]``.

    Raises
    ------
    GeometryError
        For boxes that are not an ``(K, 4)`` array of finite numbers with
        ``x_min <= x_max`` and ``y_min <= y_max``, or a ``cell`` that is not positive.

    Examples
    --------
    >>> G, C = part_grid([[0.0, 0.0, 1.0, 1.0], [3.0, 0.0, 4.0, 1.0]])
    >>> out = np.empty(2, dtype=np.int64)
    >>> n = grid_query(G, C, 0.5, 0.5, 0.1, out)
    >>> out[:n].tolist()
    [0]
    >>> sorted(out[: grid_query(G, C, 2.0, 0.5, 5.0, out)].tolist())
    [0, 1]
    """
    B = np.ascontiguousarray(boxes, dtype=np.float64)
    s = _box_scale(B) if B.ndim == 2 and B.shape[1] == 4 else -1.0
    if not s >= 1.0:
        raise GeometryError(
            f"boxes (shape {B.shape}) must be a (K, 4) array of finite (x_min, y_min, x_max, y_max) with min <= max"
        )
    if cell is not None and not (isinstance(cell, (int, float, np.integer, np.floating)) and cell > 0):
        raise GeometryError(f"cell (current value: {cell!r}) must be a positive number (or None)")
    K = B.shape[0]
    delta = PART_GRID_PAD * s
    if K == 0:
        return np.array([0.0, 0.0, 1.0, 1.0, 1.0, 1.0, delta, 0.0]), np.zeros(2, dtype=np.int64)
    return _part_grid(np.ascontiguousarray(B), delta, -1.0 if cell is None else float(cell))


@kernel(numpy_errors=True, allocates=False)
def _box_scale(B):
    """:func:`polyworld.constants.length_scale` of boxes ``B`` (K, 4), or -1 when one is not finite or has a min above its max."""
    s = 1.0
    for k in range(B.shape[0]):
        for q in range(4):
            v = B[k, q]
            if not math.isfinite(v):
                return -1.0
            s = max(s, abs(v))
        if B[k, 2] < B[k, 0] or B[k, 3] < B[k, 1]:
            return -1.0
    return s


@kernel(numpy_errors=True)
def _part_grid(B, delta, cell):
    """:func:`part_grid` of ``K >= 1`` valid boxes ``B`` (C-contiguous), query padding ``delta``, cell side ``cell``
    (``< 0``: None, the default side)."""
    K = B.shape[0]
    x0 = B[0, 0]
    y0 = B[0, 1]
    x1 = B[0, 2]
    y1 = B[0, 3]
    for k in range(1, K):
        x0 = min(x0, B[k, 0])
        y0 = min(y0, B[k, 1])
        x1 = max(x1, B[k, 2])
        y1 = max(y1, B[k, 3])
    width = max(x1 - x0, 1e-300)
    height = max(y1 - y0, 1e-300)
    if cell < 0.0:
        h = max(math.sqrt(width * height * PARTS_PER_CELL / K), width / MAX_CELLS_PER_AXIS, height / MAX_CELLS_PER_AXIS)
        if not h > 0.0:  # every box a single point, all at one place
            h = 1.0
    else:
        h = max(cell, width / MAX_CELLS_PER_AXIS, height / MAX_CELLS_PER_AXIS)
    nx = max(1, min(MAX_CELLS_PER_AXIS, int(math.ceil(width / h))))
    ny = max(1, min(MAX_CELLS_PER_AXIS, int(math.ceil(height / h))))
    inv_h = 1.0 / h
    G = np.empty(G_HEADER)
    G[G_X0] = x0
    G[G_Y0] = y0
    G[G_H] = h
    G[G_INV_H] = inv_h
    G[G_NX] = float(nx)
    G[G_NY] = float(ny)
    G[G_PAD] = delta
    G[G_K] = float(K)
    a0, a1, b0, b1 = _cell_ranges(x0, y0, inv_h, nx, ny, B, 0.0)
    nc = nx * ny
    n = 0
    for k in range(K):
        n += (a1[k] - a0[k] + 1) * (b1[k] - b0[k] + 1)
    C = np.zeros(nc + 1 + n + 2 * K, dtype=np.int64)
    _fill_cell_lists(a0, a1, b0, b1, nx, C[: nc + 1], C[nc + 1 : nc + 1 + n])
    F = nc + 1 + n
    for k in range(K):
        C[F + 2 * k] = a0[k]
        C[F + 2 * k + 1] = b0[k]
    return G, C


@kernel(inline=True, numpy_errors=True)
def _cell_ranges(x0, y0, inv_h, nx, ny, B, ep):
    """The cell index ranges ``(i0, i1, j0, j1)`` (inclusive, int64 arrays) of boxes ``B`` grown by ``ep`` on the
    lattice of lower corner ``(x0, y0)``, cell side ``1 / inv_h`` and ``nx x ny`` cells, by the grid's index rule
    ``floor((v - x0) / h)`` clamped to the lattice."""
    K = B.shape[0]
    i0 = np.empty(K, dtype=np.int64)
    i1 = np.empty(K, dtype=np.int64)
    j0 = np.empty(K, dtype=np.int64)
    j1 = np.empty(K, dtype=np.int64)
    for k in range(K):
        i0[k] = _clamped_cell(B[k, 0] - ep, x0, inv_h, nx)
        i1[k] = _clamped_cell(B[k, 2] + ep, x0, inv_h, nx)
        j0[k] = _clamped_cell(B[k, 1] - ep, y0, inv_h, ny)
        j1[k] = _clamped_cell(B[k, 3] + ep, y0, inv_h, ny)
    return i0, i1, j0, j1


@kernel(inline=True, numpy_errors=True, allocates=False)
def _clamped_cell(v, v0, inv_h, n):
    """``floor((v - v0) / h)`` clamped to ``[0, n - 1]``, for finite ``v`` (the boxes' rule)."""
    f = np.floor((v - v0) * inv_h)
    if f < 0.0:
        return 0
    if f > n - 1:
        return n - 1
    return int(f)


@kernel(allocates=False)
def _fill_cell_lists(a0, a1, b0, b1, nx, starts, listed):
    """Item ``k`` listed in each cell of its range ``[a0[k], a1[k]] x [b0[k], b1[k]]``: the cell starts
    (``starts``, ``nx ny + 1`` zeros on entry) and the items, cell by cell (``c = i + nx j``), ascending within a cell
    (``listed``), by a counting sort: count each cell's items, then place the items in ascending order (as a
    stable sort by cell gives)."""
    nc = starts.shape[0] - 1
    for k in range(a0.shape[0]):
        for j in range(b0[k], b1[k] + 1):
            for i in range(a0[k], a1[k] + 1):
                starts[i + nx * j + 1] += 1
    for c in range(nc):
        starts[c + 1] += starts[c]
    for k in range(a0.shape[0]):
        for j in range(b0[k], b1[k] + 1):
            for i in range(a0[k], a1[k] + 1):
                c = i + nx * j
                # starts[c] is the next free place of cell c while filling; restored below
                listed[starts[c]] = k
                starts[c] += 1
    for c in range(nc, 0, -1):
        starts[c] = starts[c - 1]
    starts[0] = 0


def grid_neighbourhoods(G, C, boxes, e: float) -> tuple[np.ndarray, np.ndarray]:
    """The grid ``(G, C)`` of :func:`part_grid` over ``boxes``, with lists of the parts near each point, for a half side ``e``.

    A query of :func:`_grid_near` then reads one list, already in ascending order, that
    holds every part a query of half side up to ``e`` about the point may have to
    report: no visit of several cells, no de-duplication, no sort.  The lists have a
    lattice of their own, of cells of side ``h' = max(min(h, e' / 4), h / 8)`` (``h``
    the grid's, ``e' = e + delta`` the query's padding of :func:`_grid_range`), from
    the grid's lower corner: the smaller the cells, the fewer parts a list holds
    beyond those the callers keep.  Part ``k`` is listed in the cells ``i`` from
    ``floor((x_min - e' - x0) / h')`` to ``floor((x_max + e' - x0) / h')`` (clamped)
    and ``j`` alike: the cells of the points whose padded square its box meets.  The
    index rule is monotone in floating point, so a part that a query from ``(x, y)``
    has to report (its box within ``e`` of the point in both axes, up to the
    round-off of the callers' test: the module docstring) is listed in the cell of
    ``(x, y)``, a point outside the lattice taking the clamped cell as the grid does.

    The returned arrays extend ``(G, C)``: ``G[G_NB_E:]`` is ``(e, O, x0, y0, h', 1 /
    h', nx', ny')`` with ``O`` the start of the section appended to ``C``
    (``C[O : O + nx' ny' + 1]`` cell starts, then the lists); everything else reads
    them as the plain grid.  At most 64 list cells per grid cell (about one per part),
    and each part is listed in about ``(2 e' / h' + 1)^2`` of them (some 80 at the
    environments' defaults): memory linear in the number of parts.  Built once per world
    and query radius (:meth:`polyworld.sim.world.World.part_grid_near`).

    Examples
    --------
    >>> boxes = [[0.0, 0.0, 1.0, 1.0], [3.0, 0.0, 4.0, 1.0]]
    >>> G, C = grid_neighbourhoods(*part_grid(boxes), boxes, 0.5)
    >>> q0, q1 = _grid_near(G, C, 1.2, 0.5, 0.5)
    >>> C[q0:q1].tolist()
    [0]
    >>> _grid_near(G, C, 1.2, 0.5, 0.6)  # a wider query than the lists serve: none
    (-1, -1)
    """
    G = np.asarray(G, dtype=np.float64)
    C = np.asarray(C, dtype=np.int64)
    B = np.asarray(boxes, dtype=np.float64)
    if G.shape != (G_HEADER,) or B.ndim != 2 or B.shape != (int(G[G_K]), 4):
        raise GeometryError(
            f"G (shape {G.shape}) must be a plain grid's header from part_grid, shape ({G_HEADER},), and boxes "
            f"(shape {B.shape}) the boxes it was built from, one row (x_min, y_min, x_max, y_max) per part"
        )
    if not (isinstance(e, (int, float, np.integer, np.floating)) and math.isfinite(e) and e >= 0):
        raise GeometryError(f"e (current value: {e!r}) must be a finite distance >= 0")
    ep = float(e) + G[G_PAD]  # as _grid_range pads a query
    h = G[G_H]
    hn = max(min(h, NB_CELL_PER_E * ep), NB_MIN_CELL * h)
    nx = max(1, int(math.ceil(G[G_NX] * h / hn)))
    ny = max(1, int(math.ceil(G[G_NY] * h / hn)))
    return _neighbourhoods(G, C, np.ascontiguousarray(B), float(e), ep, hn, nx, ny)


@kernel(numpy_errors=True)
def _neighbourhoods(G, C, B, e, ep, hn, nx, ny):
    """:func:`grid_neighbourhoods` on a lattice of ``nx x ny`` cells of side ``hn`` from the grid's corner, padding ``ep``."""
    inv = 1.0 / hn
    a0, a1, b0, b1 = _cell_ranges(G[G_X0], G[G_Y0], inv, nx, ny, B, ep)
    n = 0
    for k in range(B.shape[0]):
        n += (a1[k] - a0[k] + 1) * (b1[k] - b0[k] + 1)
    m = C.shape[0]
    C2 = np.zeros(m + nx * ny + 1 + n, dtype=np.int64)
    C2[:m] = C
    _fill_cell_lists(a0, a1, b0, b1, nx, C2[m : m + nx * ny + 1], C2[m + nx * ny + 1 :])
    G2 = np.empty(G_HEADER + 8)
    G2[:G_HEADER] = G
    G2[G_NB_E] = e
    G2[G_NB_OFF] = float(m)
    G2[G_NB_X0] = G[G_X0]
    G2[G_NB_Y0] = G[G_Y0]
    G2[G_NB_H] = hn
    G2[G_NB_INV_H] = inv
    G2[G_NB_NX] = float(nx)
    G2[G_NB_NY] = float(ny)
    return G2, C2


@kernel(inline=True, numpy_errors=True, allocates=False)
def _grid_index(v, v0, inv_h, n):
    """``floor((v - v0) / h)`` clamped to ``[0, n - 1]`` (``v`` may be infinite, ``inv_h = 1 / h`` zero).

    ``np.floor`` keeps the float (numba's ``math.floor`` returns an integer, undefined for ``inf``).
    """
    f = np.floor((v - v0) * inv_h)
    if not f > 0.0:  # below the grid, or NaN (an infinite v on a one-cell grid, inv_h = 0)
        return 0
    if f > n - 1:
        return n - 1
    return int(f)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _grid_range(G, x, y, e):
    """The cells ``(i0, i1, j0, j1)`` (inclusive) that the square of half side ``e + delta`` about ``(x, y)`` meets."""
    nx = int(G[G_NX])
    ny = int(G[G_NY])
    ep = e + G[G_PAD]
    inv = G[G_INV_H]
    i0 = _grid_index(x - ep, G[G_X0], inv, nx)
    i1 = _grid_index(x + ep, G[G_X0], inv, nx)
    j0 = _grid_index(y - ep, G[G_Y0], inv, ny)
    j1 = _grid_index(y + ep, G[G_Y0], inv, ny)
    return i0, i1, j0, j1


@kernel(numpy_errors=True, allocates=False)
def _grid_query(G, C, x, y, e, out, base, cap):
    """Write into ``out[base:]`` every part listed in the cells the padded square about ``(x, y)`` meets, once each.

    Returns the number written, or -1 if there are more than ``cap`` (``out`` has room
    for ``cap`` entries after ``base``; :func:`grid_capacity` bounds the count).  Order:
    by cell (``i`` fastest), ascending within a cell; not sorted overall.
    """
    nx = int(G[G_NX])
    nc = nx * int(G[G_NY])
    F = nc + 1 + C[nc]
    i0, i1, j0, j1 = _grid_range(G, x, y, e)
    n = 0
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            c = i + nx * j
            for q in range(nc + 1 + C[c], nc + 1 + C[c + 1]):
                k = C[q]
                if max(C[F + 2 * k], i0) == i and max(C[F + 2 * k + 1], j0) == j:
                    if n == cap:
                        return -1
                    out[base + n] = k
                    n += 1
    return n


@kernel(numpy_errors=True, allocates=False)
def _grid_near(G, C, x, y, e):
    """The range ``(q0, q1)`` of ``C`` that lists, ascending, a superset of the parts within ``e`` of ``(x, y)``.

    From the neighbourhood lists of :func:`grid_neighbourhoods`, when ``(G, C)`` has
    them for a half side ``>= e``; ``(-1, -1)`` otherwise (then :func:`_grid_query`).
    The list of the lattice cell of ``(x, y)`` holds every part that :func:`_grid_query`
    has to report for ``e`` (those whose box lies within ``e`` in both axes), usually
    fewer others than the cells that query visits.
    """
    if G.shape[0] <= G_NB_NY or not e <= G[G_NB_E]:
        return -1, -1
    nx = int(G[G_NB_NX])
    ny = int(G[G_NB_NY])
    i = _grid_index(x, G[G_NB_X0], G[G_NB_INV_H], nx)
    j = _grid_index(y, G[G_NB_Y0], G[G_NB_INV_H], ny)
    o = int(G[G_NB_OFF])
    lists = o + nx * ny + 1
    c = o + i + nx * j
    return lists + C[c], lists + C[c + 1]


def grid_query(G, C, x: float, y: float, e: float, out) -> int:
    """The parts of grid ``(G, C)`` (:func:`part_grid`) listed in cells near ``(x, y)``: a superset of those within ``e``.

    Writes each such part's index once into ``out`` (int64, room for ``K``) and returns
    how many; see the module docstring for the guarantee.
    """
    if not (math.isfinite(x) and math.isfinite(y)) or not e >= 0:
        raise GeometryError(f"(x, y, e) (current value: {(x, y, e)!r}) must be finite coordinates and a distance e >= 0")
    n = int(_grid_query(G, C, float(x), float(y), float(e), out, 0, out.shape[0]))
    if n < 0:
        raise GeometryError(f"out (length {out.shape[0]}) has no room for every part listed: give it grid_capacity(G, C, e) entries")
    return n


def grid_capacity(G, C, e: float) -> int:
    """An upper bound on the number of parts a query of half side ``e`` reports, wherever its centre.

    A query visits at most ``B = floor(2 (e + delta) / h) + 3`` cells along each axis
    (one more than the span needs, for the round-off of the cell indices), so it
    reports at most the largest number of listings in any ``B x B`` block of cells
    (a part listed in several of them is counted in each: an over-count); never
    more than ``K``.  Sizes the slots of the environments' caches.

    Examples
    --------
    >>> G, C = part_grid([[0.0, 0.0, 1.0, 1.0], [3.0, 0.0, 4.0, 1.0], [9.0, 9.0, 9.5, 9.5]])
    >>> grid_capacity(G, C, 0.0) <= 3, grid_capacity(G, C, 100.0)
    (True, 3)
    """
    K = int(G[G_K])
    if not e < math.inf:
        return K
    nx, ny = int(G[G_NX]), int(G[G_NY])
    B = min(int(math.floor(2.0 * (e + G[G_PAD]) * G[G_INV_H])) + 3, max(nx, ny))
    return int(min(K, _block_max(C, nx, ny, B)))


@kernel(numpy_errors=True)
def _block_max(C, nx, ny, B):
    """The largest number of listings in any ``min(B, nx) x min(B, ny)`` block of the grid's cells (summed areas)."""
    bx = min(B, nx)
    by = min(B, ny)
    S = np.zeros((ny + 1, nx + 1), dtype=np.int64)
    for j in range(ny):
        for i in range(nx):
            c = i + nx * j
            S[j + 1, i + 1] = C[c + 1] - C[c] + S[j, i + 1] + S[j + 1, i] - S[j, i]
    best = 0
    for j in range(ny - by + 1):
        for i in range(nx - bx + 1):
            best = max(best, S[j + by, i + bx] - S[j, i + bx] - S[j + by, i] + S[j, i])
    return best
