"""Batched queries over many polygons: packed sets, elementwise distances and intersections.

A :class:`PolygonSet` packs polygons once into flat arrays, the layout every batched
kernel of polyworld reads (DESIGN.md, "Speed")::

    vertices      (M, 2) float64   vertices of all convex parts, part after part (CCW)
    offsets       (K + 1,) int64   part k is vertices[offsets[k]:offsets[k + 1]]
    owner         (K,) int64       index of the input polygon part k belongs to
    part_offsets  (N + 1,) int64   polygon i is parts part_offsets[i]:part_offsets[i + 1]

Non-convex polygons are packed as their convex parts (:meth:`Polygon.convex_parts`),
so a query on a pair of polygons is a query on pairs of convex parts: the distance is
the minimum over part pairs (GJK, seed F.5) and the shapes intersect when some part
pair does (seed F.2, last paragraph).  Each public function is one numba kernel call
over all pairs; there is no Python loop over polygons.

A :class:`PolyhedronSet` does the same for convex polyhedra in 3D::

    vertices      (M, 3) float64   hull vertices of all polyhedra, one after another
    offsets       (N + 1,) int64   polyhedron i is vertices[offsets[i]:offsets[i + 1]]
    scales        (N,) float64     max(1, max |coordinate|) of polyhedron i

and :func:`batch_distance` / :func:`batch_intersects` accept either kind of set (both
sides of one kind).  The 3D kernel runs the allocation-free GJK of
:func:`polyworld.geometry.polyhedron._gjk3d_distance_range` on each pair (no witness points),
with the length scale of the pair ``max(scales[i], scales[j])`` read from the set
instead of recomputed, which is the scale :func:`polyworld.geometry.polyhedron.distance3d`
computes, so a batched distance equals the single-pair one bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from polyworld._attrs import readonly
from polyworld._numba import kernel
from polyworld._team import _claim_run, default_threads, launch
from polyworld.errors import GeometryError
from polyworld.geometry.contact import _intersects_convex
from polyworld.geometry.gjk import _gjk2d_range
from polyworld.geometry.polygon import Polygon, as_polygon, pack_parts
from polyworld.geometry.polyhedron import _OVERLAP, Polyhedron, _gjk3d_distance_range, as_polyhedron
from polyworld.geometry.se2 import _transform, as_pose

__all__ = ["PolygonSet", "PolyhedronSet", "batch_distance", "batch_intersects", "distances_to_set"]

# Threads (``parallel=True``) are opt-in: they pay only for large batches.  The batched
# kernels claim runs of CLAIM_PAIRS pairs (polyworld._team), so one build serves one
# thread and several alike, with the same results (bench/geometry.py times both).
#: Pairs per run that a thread of the batched kernels claims.
CLAIM_PAIRS = 1024


def _run(kernel, parallel, *args) -> None:
    """Run a batched kernel (its first argument the run counter) on this thread, or with ``parallel`` on the team's."""
    launch(kernel, default_threads() if parallel else 1, *args)


def _shapes(items, name, set_cls, shape_cls, coerce, plural, one, arrays) -> list:
    """The shapes of a set's constructor argument ``items`` (a set, one shape, or a
    non-empty sequence of shapes or vertex arrays), each validated; errors name ``name[i]``."""
    if isinstance(items, set_cls):
        seq = getattr(items, name)  # PolygonSet.polygons, PolyhedronSet.polyhedra
    elif isinstance(items, shape_cls):
        seq = (items,)
    else:
        try:
            seq = tuple(items)
        except TypeError:
            raise GeometryError(f"{name} (current value: {items!r}) must be a sequence of {plural}") from None
    if len(seq) == 0:
        raise GeometryError(f"{name} (current value: empty sequence) must hold at least one {one.split()[-1]}")
    out = []
    for i, p in enumerate(seq):
        if isinstance(p, shape_cls):
            out.append(p)
            continue
        if isinstance(p, (str, bytes)) or p is None or np.ndim(p) == 0:
            raise GeometryError(f"{name}[{i}] (current value: {p!r}) is not {one}: items must be {plural} or {arrays}")
        out.append(coerce(p, f"{name}[{i}]"))
    return out


class _PackedSet:
    """What PolygonSet and PolyhedronSet share: a tuple of shapes packed into flat arrays,
    indexed, iterated and pickled as that tuple (``_KEY`` names it in the pickled state)."""

    __slots__ = ("_shapes", "_vertices", "_offsets")
    _KEY = ""

    vertices = readonly("_vertices", np.ndarray, "The packed vertices, one item (convex part or polyhedron) after another, read-only.")
    offsets = readonly("_offsets", np.ndarray, "Item ``k`` is ``vertices[offsets[k]:offsets[k + 1]]``, read-only.")

    def __len__(self) -> int:
        return len(self._shapes)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return type(self)(self._shapes[i])
        return self._shapes[i]

    def __iter__(self):
        return iter(self._shapes)

    def __getstate__(self):
        return {self._KEY: self._shapes}

    def __setstate__(self, state):
        self.__init__(state[self._KEY])


class PolygonSet(_PackedSet):
    """Polygons packed into flat arrays of convex parts for batched kernels.

    Parameters
    ----------
    polygons : sequence of Polygon or array_like (n, 2)
        At least one polygon.  Arrays are coerced with :class:`Polygon` (which
        reorients them CCW and cleans repeated and collinear vertices).

    Attributes
    ----------
    polygons : tuple of Polygon
        The input polygons, in order.
    vertices : ndarray (M, 2) float64, read-only
        Vertices of all convex parts, part after part, each part CCW.
    offsets : ndarray (K + 1,) int64, read-only
        Part ``k`` is ``vertices[offsets[k]:offsets[k + 1]]``.
    owner : ndarray (K,) int64, read-only
        The polygon (index into ``polygons``) that part ``k`` belongs to.
    part_offsets : ndarray (N + 1,) int64, read-only
        Polygon ``i`` is made of parts ``part_offsets[i]:part_offsets[i + 1]``.

    Raises
    ------
    GeometryError
        For an empty sequence or an item that is not a valid polygon (the message
        names its index).

    Examples
    --------
    A square and an L-shaped hexagon (two convex parts):

    >>> from polyworld import Polygon
    >>> L = Polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> S = PolygonSet([Polygon.box(1, 1), L])
    >>> S
    PolygonSet(2 polygons, 3 convex parts, 12 vertices)
    >>> len(S), S.part_offsets.tolist(), S.owner.tolist()
    (2, [0, 1, 3], [0, 1, 1])
    >>> S[1] is L
    True
    """

    __slots__ = ("_owner", "_part_offsets")
    _KEY = "polygons"

    def __init__(self, polygons):
        polys = _shapes(polygons, "polygons", PolygonSet, Polygon, as_polygon, "Polygons", "a polygon",
                        "(n, 2) vertex arrays")
        self._shapes = tuple(polys)
        self._vertices, self._offsets, self._owner = pack_parts(polys)
        part_offsets = np.zeros(len(polys) + 1, dtype=np.int64)
        np.cumsum(np.bincount(self._owner, minlength=len(polys)), out=part_offsets[1:])
        part_offsets.setflags(write=False)
        self._part_offsets = part_offsets

    polygons = readonly("_shapes", tuple, "The packed polygons, in input order.")
    owner = readonly("_owner", np.ndarray, "Owning polygon of each part, shape (K,), read-only.")
    part_offsets = readonly("_part_offsets", np.ndarray, "Part ranges of each polygon, shape (N + 1,), read-only.")

    @property
    def n_parts(self) -> int:
        """Number of convex parts K."""
        return self._owner.shape[0]

    def __repr__(self) -> str:
        n = len(self._shapes)
        k = self.n_parts
        m = self._vertices.shape[0]
        return (
            f"PolygonSet({n} polygon{'s' if n != 1 else ''}, {k} convex part{'s' if k != 1 else ''}, "
            f"{m} vertices)"
        )


class PolyhedronSet(_PackedSet):
    """Convex polyhedra packed into flat arrays for the batched 3D kernels.

    Parameters
    ----------
    polyhedra : sequence of Polyhedron or array_like (k, 3)
        At least one polyhedron.  Point arrays are taken as the convex hull of their
        points (:class:`polyworld.Polyhedron`, which drops interior, repeated and
        coplanar points).

    Attributes
    ----------
    polyhedra : tuple of Polyhedron
        The input polyhedra, in order.
    vertices : ndarray (M, 3) float64, read-only
        Hull vertices of all polyhedra, one polyhedron after another.
    offsets : ndarray (N + 1,) int64, read-only
        Polyhedron ``i`` is ``vertices[offsets[i]:offsets[i + 1]]``.
    scales : ndarray (N,) float64, read-only
        ``max(1, max |coordinate|)`` of each polyhedron
        (:func:`polyworld.constants.length_scale`), the length scale of GJK's
        tolerances, packed once.

    Raises
    ------
    GeometryError
        For an empty sequence or an item that is not a valid polyhedron (the message
        names its index).

    Examples
    --------
    >>> from polyworld import Polyhedron
    >>> C = Polyhedron.box(1, 1, 1)
    >>> S = PolyhedronSet([C, Polyhedron.tetrahedron(1.0, center=(3, 0, 0))])
    >>> S
    PolyhedronSet(2 polyhedra, 12 vertices)
    >>> S.offsets.tolist(), S.scales.tolist()
    ([0, 8, 12], [1.0, 3.353553390593274])
    >>> batch_distance(C, S.polyhedra[1:]).round(12).tolist()
    [2.146446609407]
    """

    __slots__ = ("_scales",)
    _KEY = "polyhedra"

    def __init__(self, polyhedra):
        polys = _shapes(polyhedra, "polyhedra", PolyhedronSet, Polyhedron, as_polyhedron, "Polyhedra", "a polyhedron",
                        "(k, 3) point arrays")
        sizes = np.array([len(p) for p in polys], dtype=np.int64)
        offsets = np.zeros(len(polys) + 1, dtype=np.int64)
        np.cumsum(sizes, out=offsets[1:])
        V = np.ascontiguousarray(np.concatenate([p.vertices for p in polys], axis=0), dtype=np.float64)
        # max(1, max |coordinate|) per polyhedron: the same value the single-pair kernel computes
        scales = np.maximum(1.0, np.maximum.reduceat(np.abs(V).max(axis=1), offsets[:-1]))
        self._shapes = tuple(polys)
        self._vertices = V
        self._offsets = offsets
        self._scales = np.ascontiguousarray(scales, dtype=np.float64)
        for a in (self._vertices, self._offsets, self._scales):
            a.setflags(write=False)

    polyhedra = readonly("_shapes", tuple, "The packed polyhedra, in input order.")
    scales = readonly("_scales", np.ndarray, "``max(1, max |coordinate|)`` of each polyhedron, shape (N,), read-only.")

    def __repr__(self) -> str:
        n = len(self._shapes)
        return f"PolyhedronSet({n} polyhedr{'a' if n != 1 else 'on'}, {self._vertices.shape[0]} vertices)"


def _kind(x) -> str | None:
    """"2D" or "3D" for a set, a shape or a sequence whose first item is one; None if unknown."""
    if isinstance(x, (PolyhedronSet, Polyhedron)):
        return "3D"
    if isinstance(x, (PolygonSet, Polygon)):
        return "2D"
    if isinstance(x, np.ndarray) and x.ndim == 2:
        return "3D" if x.shape[1] == 3 else "2D"
    if isinstance(x, (list, tuple)) and len(x) > 0:
        first = x[0]
        if isinstance(first, (Polyhedron, PolyhedronSet)):
            return "3D"
        if isinstance(first, (Polygon, PolygonSet)):
            return "2D"
        if isinstance(first, np.ndarray) and first.ndim == 2:
            return "3D" if first.shape[1] == 3 else "2D"
    return None


_KIND_NAMES = {"2D": "2D polygons (PolygonSet)", "3D": "3D polyhedra (PolyhedronSet)"}


def _as_sets(As, Bs):
    """Both sides packed as sets of one kind: two PolygonSets or two PolyhedronSets."""
    ka, kb = _kind(As), _kind(Bs)
    if ka is not None and kb is not None and ka != kb:
        raise GeometryError(
            f"As holds {_KIND_NAMES[ka]} and Bs holds {_KIND_NAMES[kb]}: "
            "both sides must be 2D polygons or both 3D polyhedra"
        )
    if "3D" in (ka, kb):
        kinds = (PolyhedronSet, Polyhedron, as_polyhedron)
    else:
        kinds = (PolygonSet, Polygon, as_polygon)
    return _as_set(As, "As", *kinds), _as_set(Bs, "Bs", *kinds)


def _as_set(x, name: str, set_cls, shape_cls, as_shape):
    """``x`` as a ``set_cls``: a set passes through, one shape (or one vertex array) is a set of one."""
    if isinstance(x, set_cls):
        return x
    if isinstance(x, shape_cls):
        return set_cls((x,))
    if isinstance(x, np.ndarray) and x.ndim == 2:
        return set_cls((as_shape(x, name),))
    try:
        return set_cls(x)
    except GeometryError as exc:
        raise GeometryError(f"{name}: {exc}") from None


def _broadcast(SA, SB) -> int:
    na, nb = len(SA), len(SB)
    if na == nb or nb == 1:
        return na
    if na == 1:
        return nb
    what = "polyhedra" if isinstance(SA, PolyhedronSet) else "polygons"
    raise GeometryError(
        f"As has {na} {what} and Bs has {nb}: the lengths must be equal, or one of them 1 (broadcast)"
    )


# ============================================================================ kernels
@kernel(inline=True)
def _pair_distance(VA, offA, poA, i, VB, offB, poB, j):
    """Least GJK distance over the part pairs of polygon ``i`` of A and ``j`` of B."""
    best = np.inf
    for ka in range(poA[i], poA[i + 1]):
        for kb in range(poB[j], poB[j + 1]):
            d = _gjk2d_range(VA, offA[ka], offA[ka + 1], VB, offB[kb], offB[kb + 1])[0]
            if d < best:
                best = d
                if best == 0.0:
                    return 0.0
    return best


@kernel(nogil=True)
def _batch_distance_convex(counter, VA, offA, VB, offB, sa, sb, out):
    """:func:`_batch_distance` when every polygon is one convex part (part = polygon).

    ``sa`` (``sb``) is 1, or 0 to broadcast polygon 0 of A (B).  A flat loop with one
    call site of the GJK, which compiles to faster code than the part-pair loop of
    :func:`_batch_distance` (bench/geometry.py compares both with a C port).
    """
    n = out.shape[0]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_PAIRS)
        if lo >= hi:
            return
        for p in range(lo, hi):
            i = p * sa
            j = p * sb
            out[p] = _gjk2d_range(VA, offA[i], offA[i + 1], VB, offB[j], offB[j + 1])[0]


@kernel(nogil=True)
def _batch_distance(counter, VA, offA, poA, VB, offB, poB, out):
    """``out[p] = d(A_i, B_j)`` with ``i = p`` (or 0 if A has one polygon), same for ``j``, for the runs of
    pairs this thread claims (``counter``: zero when the batch starts, :mod:`polyworld._team`)."""
    sa = 1 if poA.shape[0] > 2 else 0
    sb = 1 if poB.shape[0] > 2 else 0
    n = out.shape[0]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_PAIRS)
        if lo >= hi:
            return
        for p in range(lo, hi):
            out[p] = _pair_distance(VA, offA, poA, p * sa, VB, offB, poB, p * sb)


@kernel(inline=True)
def _pair_intersects(VA, offA, poA, i, VB, offB, poB, j):
    """Whether some part pair of polygon ``i`` of A and ``j`` of B meets (contact test, seed F.2)."""
    for ka in range(poA[i], poA[i + 1]):
        Pa = VA[offA[ka] : offA[ka + 1]]
        for kb in range(poB[j], poB[j + 1]):
            if _intersects_convex(Pa, VB[offB[kb] : offB[kb + 1]]):
                return True
    return False


@kernel(nogil=True)
def _batch_intersects_convex(counter, VA, offA, VB, offB, sa, sb, out):
    """:func:`_batch_intersects` when every polygon is one convex part (see
    :func:`_batch_distance_convex`)."""
    n = out.shape[0]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_PAIRS)
        if lo >= hi:
            return
        for p in range(lo, hi):
            i = p * sa
            j = p * sb
            out[p] = _intersects_convex(VA[offA[i] : offA[i + 1]], VB[offB[j] : offB[j + 1]])


@kernel(nogil=True)
def _batch_intersects(counter, VA, offA, poA, VB, offB, poB, out):
    """``out[p] = A_i meets B_j`` (closed sets), broadcasting as :func:`_batch_distance`."""
    sa = 1 if poA.shape[0] > 2 else 0
    sb = 1 if poB.shape[0] > 2 else 0
    n = out.shape[0]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_PAIRS)
        if lo >= hi:
            return
        for p in range(lo, hi):
            out[p] = _pair_intersects(VA, offA, poA, p * sa, VB, offB, poB, p * sb)


@kernel(numpy_errors=True, allocates=False, nogil=True)
def _batch_distance3d(counter, VA, offA, scA, VB, offB, scB, sa, sb, out):
    """``out[p] = d(A_i, B_j)`` for convex polyhedra, ``i = p * sa``, ``j = p * sb``
    (``sa``, ``sb`` 1, or 0 to broadcast polyhedron 0): GJK (seed F.5) per pair,
    allocation-free (:func:`polyworld.geometry.polyhedron._gjk3d_distance_range`)."""
    n = out.shape[0]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_PAIRS)
        if lo >= hi:
            return
        for p in range(lo, hi):
            i = p * sa
            j = p * sb
            out[p] = _gjk3d_distance_range(VA, offA[i], offA[i + 1], VB, offB[j], offB[j + 1], max(scA[i], scB[j]))[0]


@kernel(numpy_errors=True, allocates=False, nogil=True)
def _batch_intersects3d(counter, VA, offA, scA, VB, offB, scB, sa, sb, out):
    """``out[p] = A_i meets B_j`` for convex polyhedra (closed sets): GJK ends with
    status overlap, i.e. ``|x_k| <= REL_EPS * s`` or a tetrahedron of ``Z`` holds the
    origin, exactly when :func:`_batch_distance3d` gives 0."""
    n = out.shape[0]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_PAIRS)
        if lo >= hi:
            return
        for p in range(lo, hi):
            i = p * sa
            j = p * sb
            r = _gjk3d_distance_range(VA, offA[i], offA[i + 1], VB, offB[j], offB[j + 1], max(scA[i], scB[j]))
            out[p] = r[1] == _OVERLAP


@kernel
def _distances_to_set(Rv, verts, offsets, part_offsets, out_dist, out_pa, out_pb):
    """Distance from one convex polygon ``Rv`` (n, 2) to each polygon of a packed set.

    ``out_dist[i]`` is the least GJK distance (seed F.5) from ``Rv`` to the convex
    parts ``part_offsets[i]:part_offsets[i + 1]`` of the set; ``out_pa[i]`` (on
    ``Rv``) and ``out_pb[i]`` (on the polygon) are the witness points of the closest
    part, all in the frame of the inputs (world).  Overwrites the outputs.
    """
    n = part_offsets.shape[0] - 1
    if offsets.shape[0] - 1 == n:
        # Every polygon is one convex part: a flat loop (one GJK call site, faster).
        for i in range(n):
            r = _gjk2d_range(Rv, 0, Rv.shape[0], verts, offsets[i], offsets[i + 1])
            out_dist[i] = r[0]
            out_pa[i, 0] = r[1]
            out_pa[i, 1] = r[2]
            out_pb[i, 0] = r[3]
            out_pb[i, 1] = r[4]
        return
    for i in range(n):
        best = np.inf
        for k in range(part_offsets[i], part_offsets[i + 1]):
            r = _gjk2d_range(Rv, 0, Rv.shape[0], verts, offsets[k], offsets[k + 1])
            if r[0] < best:
                best = r[0]
                out_pa[i, 0] = r[1]
                out_pa[i, 1] = r[2]
                out_pb[i, 0] = r[3]
                out_pb[i, 1] = r[4]
                if best == 0.0:
                    break
        out_dist[i] = best


# ============================================================================ wrappers
def _batched(As, Bs, parallel, dtype, polyhedra_kernel, convex_kernel, parts_kernel) -> np.ndarray:
    """``out[i]`` of one of the three batched kernels of a query over broadcast pairs: polyhedra,
    polygons that are all one convex part (the flat kernel), or polygons of several parts."""
    SA, SB = _as_sets(As, Bs)
    out = np.empty(_broadcast(SA, SB), dtype=dtype)
    par = bool(parallel)
    if isinstance(SA, PolyhedronSet):
        _run(polyhedra_kernel, par, SA.vertices, SA.offsets, SA.scales, SB.vertices, SB.offsets, SB.scales,
             int(len(SA) > 1), int(len(SB) > 1), out)
    elif SA.n_parts == len(SA) and SB.n_parts == len(SB):
        _run(convex_kernel, par, SA.vertices, SA.offsets, SB.vertices, SB.offsets, int(len(SA) > 1), int(len(SB) > 1), out)
    else:
        _run(parts_kernel, par, SA.vertices, SA.offsets, SA.part_offsets, SB.vertices, SB.offsets, SB.part_offsets, out)
    return out


def batch_distance(As, Bs, parallel: bool = False) -> np.ndarray:
    """Return the distances ``d(As[i], Bs[i])`` elementwise (GJK, seed F.5).

    Parameters
    ----------
    As, Bs : PolygonSet, sequence of Polygon, or Polygon; or PolyhedronSet, sequence of Polyhedron, or Polyhedron
        The pairs, both sides 2D or both 3D.  Lengths must be equal, or one of them
        1: that shape is paired with every shape of the other side (broadcasting, as
        in shapely's vectorized functions).  Sequences are packed on the fly; pack
        once with :class:`PolygonSet` or :class:`PolyhedronSet` to query the same
        shapes repeatedly.
    parallel : bool
        Share the pairs out among ``numba.config.NUMBA_NUM_THREADS`` threads, this one
        among them (:mod:`polyworld._team`; the same results).  Off by default: it pays
        only for large batches (bench/geometry.py).

    Returns
    -------
    ndarray (N,) float64
        Distances, 0 for pairs that meet.  Non-convex polygons: the least distance over
        pairs of convex parts.  Polyhedra: the 3D GJK of
        :func:`polyworld.geometry.polyhedron.distance3d`, bit for bit.

    Raises
    ------
    GeometryError
        For invalid shapes, mismatched lengths, or 2D shapes on one side and 3D on
        the other.

    See Also
    --------
    polyworld.distance : one pair; ``batch_distance([A], [B])[0] == distance(A, B)``.

    Examples
    --------
    >>> from polyworld import Polygon, Polyhedron
    >>> sq = Polygon.box(1, 1)
    >>> batch_distance(sq, [sq.translated((2, 0)), sq.translated((0, 3)), sq]).tolist()
    [1.0, 2.0, 0.0]
    >>> C = Polyhedron.box(1, 1, 1)
    >>> batch_distance(C, [C.transformed(translation=(2, 0, 0)), C]).tolist()
    [1.0, 0.0]
    """
    return _batched(As, Bs, parallel, np.float64, _batch_distance3d, _batch_distance_convex, _batch_distance)


def batch_intersects(As, Bs, parallel: bool = False) -> np.ndarray:
    """Return whether ``As[i]`` and ``Bs[i]`` meet, elementwise (contact test, seed F.2; GJK in 3D).

    Each pair of convex parts is tested with the contact-based test of seed F.2
    (:func:`polyworld.geometry.contact._intersects_convex`: type A and B contacts, F.3-F.6);
    a pair of polygons meets when some pair of their parts does.  Polyhedra meet when
    their GJK distance is 0 (seed F.5): ``|x_k| <= REL_EPS * s`` or a tetrahedron of
    the Minkowski difference holds the origin (:mod:`polyworld.constants`), so
    ``batch_intersects(As, Bs) == (batch_distance(As, Bs) == 0)`` for polyhedra.
    Shapes are closed: touching counts.  Parameters and broadcasting are those of
    :func:`batch_distance`.

    Returns
    -------
    ndarray (N,) bool

    See Also
    --------
    polyworld.intersects : one pair; ``batch_intersects([A], [B])[0] == intersects(A, B)``.

    Examples
    --------
    >>> from polyworld import Polygon
    >>> sq = Polygon.box(1, 1)
    >>> batch_intersects(sq, [sq.translated((2, 0)), sq.translated((1, 1)), sq]).tolist()
    [False, True, True]
    >>> from polyworld import Polyhedron
    >>> C = Polyhedron.box(1, 1, 1)
    >>> batch_intersects(C, [C.transformed(translation=(1, 0, 0)), C.transformed(translation=(1.5, 0, 0))]).tolist()
    [True, False]
    """
    return _batched(As, Bs, parallel, np.bool_, _batch_intersects3d, _batch_intersects_convex, _batch_intersects)


def distances_to_set(polygon, polyset, pose=None, return_points: bool = False):
    """Return the distance from one polygon to each polygon of a set (GJK, seed F.5).

    Parameters
    ----------
    polygon : Polygon or array_like (n, 2)
        The moving shape, e.g. the robot in its local frame.  Non-convex: the least
        distance over its convex parts.
    polyset : PolygonSet or sequence of Polygon
        The obstacles (world frame).
    pose : (x, y, theta), optional
        Places ``polygon`` (``R(q)`` of its vertices); ``None`` leaves it as given.
    return_points : bool
        Also return the witness points.

    Returns
    -------
    dist : ndarray (N,)
        ``dist[i] = d(R(q) polygon, polyset[i])``, 0 where they meet.
    point_a, point_b : ndarray (N, 2)
        Only with ``return_points``: witness points on the polygon and on
        ``polyset[i]``, world frame.

    Examples
    --------
    >>> from polyworld import Polygon
    >>> obstacles = PolygonSet([Polygon.box(1, 1, center=(3, 0)), Polygon.box(1, 1, center=(0, -4))])
    >>> distances_to_set(Polygon.box(1, 1), obstacles, pose=(0.5, 0, 0)).tolist()
    [1.5, 3.0]
    """
    P = as_polygon(polygon, "polygon")
    S = _as_set(polyset, "polyset", PolygonSet, Polygon, as_polygon)
    n = len(S)
    q = None if pose is None else as_pose(pose)
    dist = np.full(n, np.inf)
    pa = np.zeros((n, 2))
    pb = np.zeros((n, 2))
    d_k = np.empty(n)
    pa_k = np.empty((n, 2))
    pb_k = np.empty((n, 2))
    for part in P.convex_parts():  # a handful of robot parts, not a loop over obstacles
        V = part.vertices
        if q is not None:
            W = np.empty_like(V)
            _transform(V, q[0], q[1], math.cos(q[2]), math.sin(q[2]), W)
            V = W
        _distances_to_set(V, S.vertices, S.offsets, S.part_offsets, d_k, pa_k, pb_k)
        better = d_k < dist
        dist[better] = d_k[better]
        pa[better] = pa_k[better]
        pb[better] = pb_k[better]
    if return_points:
        return dist, pa, pb
    return dist
