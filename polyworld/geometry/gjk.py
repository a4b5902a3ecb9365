"""Distances between convex polygons by GJK (seed F.5), and 2D penetration depth.

GJK (Gilbert, Johnson and Keerthi 1988; seed F.5, Algorithm 23) finds the point
``x*`` of the Minkowski difference ``Z = A ⊖ B = {a - b}`` (seed eq. F.9) nearest the
origin; ``d(A, B) = |x*|`` (seed eq. F.10).  It never builds ``Z``: it needs only the
support value and support point of ``Z`` (seed eqs. F.11-F.14)::

    h_{A⊖B}(x) = h_A(x) + h_B(-x)          (F.13)
    s_{A⊖B}(x) = s_A(x) - s_B(-x)          (F.14)

Each iteration keeps a simplex ``V_k`` of at most three points of ``Z``, finds the
point ``x_k`` of ``hull(V_k)`` nearest the origin (Johnson's sub-algorithm in the
signed-volume / barycentric form of Ericson 2005, "Real-Time Collision Detection",
sec. 9.5.2, as in Catto's "Computing Distance using GJK", GDC 2010), drops the
vertices that do not support ``x_k`` (seed Algorithm 23, step 6), and adds the support
point ``z_k = s_Z(-x_k)`` (step 5).  The witness points on A and on B are the same
barycentric combination of the A- and B-vertices that made up the simplex points.

Termination (in this order, each an explicit branch of :func:`_gjk2d_range`):

- the simplex is a triangle containing the origin, or ``|x_k| <= REL_EPS * s``: the
  shapes meet (closed sets: touching counts), distance 0, status ``OVERLAP``;
- the duality gap ``|x_k|^2 - x_k . z_k <= GJK_REL_TOL |x_k|^2`` (seed Algorithm 23,
  step 4, ``|x_k| = -h_Z(-x_k) / |x_k|`` up to the relative tolerance): ``CONVERGED``;
- the support point repeats a vertex of the simplex (no progress is possible):
  ``REPEATED_SUPPORT``;
- ``GJK_MAX_ITERS`` support evaluations: ``MAX_ITERATIONS`` (best bound so far).

Kernels (numba, for other kernels to call): :func:`_gjk2d` ``(A, B)`` on two vertex
arrays, :func:`_gjk2d_normal` which also returns the normal, :func:`_gjk2d_range` on
index ranges of packed arrays (:mod:`polyworld.geometry.batch`), :func:`_support2d`, and
:func:`_penetration2d`.

Penetration depth (:func:`signed_distance` of overlapping shapes) is exact, not EPA:
for convex polygons the edge normals of ``Z = A ⊕ (-B)`` are those of A and of ``-B``
(the star algorithm, seed F.3), so the distance from an interior origin to the
boundary of ``Z`` is ``min_n h_Z(n)`` over those normals.  :func:`_penetration2d`
evaluates ``h_B(-n)`` for each edge normal ``n`` of A by walking B's vertices forward
(the support vertex advances monotonically as ``n`` turns), and symmetrically, in
``O(n + m)``.

Speed (bench/geometry.py, random 8-gons): the GJK kernels are compiled with
``error_model="numpy"`` and ``_nrt=False``, and :func:`_support_range` is inlined
(``inline="always"``).  None changes a result: every division is guarded by a
positive denominator, so numba's ZeroDivisionError checks (a branch per division
and an exception exit) never fire; the kernels allocate nothing, so numba's reference
counting (``_nrt``) only cost two atomic increments and decrements of the array
arguments per call, which numba's pruning pass fails to remove here; the support loop indexes with unsigned integers, which skips
numba's negative-index wraparound.  No fastmath: the floating-point operations are
those written.  The kernels that call these (batch, motion, planning) embed a copy;
polyworld's cache (:mod:`polyworld._numba`) recompiles them after any edit of this file.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from polyworld._numba import kernel
from polyworld.constants import GJK_MAX_ITERS, GJK_REL_TOL, REL_EPS
from polyworld.errors import GeometryError
from polyworld.geometry.polygon import as_polygon
from polyworld.geometry.se2 import _transform, as_pose
from polyworld.results import DistanceResult, Status

__all__ = ["distance", "closest_points", "signed_distance", "DistanceResult", "Status"]

# Status codes returned by the kernels (index into _STATUS).
_CONVERGED = 0
_REPEATED_SUPPORT = 1
_OVERLAP = 2
_MAX_ITERATIONS = 3
_STATUS = (Status.CONVERGED, Status.REPEATED_SUPPORT, Status.OVERLAP, Status.MAX_ITERATIONS)


# ============================================================================ kernels
@kernel(inline=True, numpy_errors=True)
def _support_range(V, i0, i1, dx, dy):
    """Index ``i`` in ``[i0, i1)`` of the row of ``V`` with the largest ``V[i] . (dx, dy)``.

    ``s_V(d)`` of seed eq. F.12 over the rows ``i0 <= i < i1`` (one part of a packed
    array, see :mod:`polyworld.geometry.batch`); ties go to the lowest index; ``i1 > i0``.
    Rows are indexed as ``np.uint64`` (``0 <= i0``), which spares numba's
    negative-index wraparound in the loop; inlined into the callers.
    """
    best = i0
    u = np.uint64(i0)
    bv = V[u, 0] * dx + V[u, 1] * dy
    for i in range(i0 + 1, i1):
        u = np.uint64(i)
        v = V[u, 0] * dx + V[u, 1] * dy
        if v > bv:
            bv = v
            best = i
    return best


@kernel(numpy_errors=True, allocates=False)
def _support2d(V, dx, dy):
    """Index of the vertex of ``V`` (k, 2) with the largest ``v . (dx, dy)``: ``s_V(d)``, seed eq. F.12.

    Ties go to the lowest index.  ``V`` must have at least one row.
    """
    return _support_range(V, 0, V.shape[0], dx, dy)


@kernel(numpy_errors=True, allocates=False)
def _gjk2d(A, B):
    """GJK distance between the convex hulls of point sets ``A`` (n, 2) and ``B`` (m, 2).

    Both are float64 arrays in the world frame with ``n, m >= 1`` finite rows (any
    point sets: only support functions are used, seed eqs. F.13-F.14).

    Returns
    -------
    (dist, ax, ay, bx, by, iters, status)
        ``dist >= 0`` (0 when the hulls meet); ``(ax, ay)`` on A and ``(bx, by)`` on B
        with ``|b - a| = dist`` (a common point when they meet); ``iters`` support
        evaluations; ``status`` 0 converged, 1 repeated support, 2 overlap, 3 cap.
        :func:`_gjk2d_normal` also returns the unit normal.
    """
    # np.int64(0), not the literal 0: numba would compile _gjk2d_range once more for a
    # Literal[int] argument besides the int64 offsets of its other callers
    z = np.int64(0)
    r = _gjk2d_range(A, z, A.shape[0], B, z, B.shape[0])
    return r[0], r[1], r[2], r[3], r[4], r[7], r[8]


@kernel(numpy_errors=True, allocates=False)
def _gjk2d_normal(A, B):
    """:func:`_gjk2d` that also returns the unit normal: see :func:`_gjk2d_range`."""
    z = np.int64(0)
    return _gjk2d_range(A, z, A.shape[0], B, z, B.shape[0])


@kernel(inline=True, numpy_errors=True, allocates=False)
def _gjk2d_witness(VA, ia0, ia1, VB, ib0, ib1):
    """:func:`_gjk2d_range` without the normal: ``(dist, ax, ay, bx, by, iters, status)`` and, for the
    normal, the final simplex ``(count, x, y, w1x, w1y, w2x, w2y)``.

    Inlined into :func:`_gjk2d_range` and into the callers that need no normal
    (:func:`polyworld.sim.motion._pair_gjk`), where the compiler drops what is not used:
    the same operations on the same values, so the same results bit for bit.
    """
    ox = VA[ia0, 0]
    oy = VA[ia0, 1]
    s = max(1.0, abs(ox), abs(oy))  # length scale of the overlap test (constants.py)
    # Simplex: up to three points w = (a - o) - (b - o) of Z (local coordinates).
    a1 = ia0
    b1 = ib0
    w1x = (VA[ia0, 0] - ox) - (VB[ib0, 0] - ox)
    w1y = (VA[ia0, 1] - oy) - (VB[ib0, 1] - oy)
    l1 = 1.0
    a2 = 0
    b2 = 0
    w2x = 0.0
    w2y = 0.0
    l2 = 0.0
    a3 = 0
    b3 = 0
    w3x = 0.0
    w3y = 0.0
    l3 = 0.0
    count = 1
    s = max(s, abs(w1x), abs(w1y))
    iters = 0
    status = _MAX_ITERATIONS
    xx = w1x
    xy = w1y
    while True:
        # ---- Step 3 of Algorithm 23: x_k = argmin over hull(V_k) of |x| (Johnson /
        # signed volumes, Ericson 2005 sec. 9.5.2).  Reduce the simplex to the
        # vertices whose convex hull contains x_k (step 6).
        if count == 2:
            # Segment w1 w2; unnormalized barycentrics u (of w1) and v (of w2) of the
            # origin's projection on the line: u = w2.(w2 - w1), v = -w1.(w2 - w1).
            ex = w2x - w1x
            ey = w2y - w1y
            v12 = -(w1x * ex + w1y * ey)
            u12 = w2x * ex + w2y * ey
            if v12 <= 0.0:
                # Region of w1 (also a repeated point: e = 0).
                l1 = 1.0
                count = 1
            elif u12 <= 0.0:
                # Region of w2.
                w1x = w2x
                w1y = w2y
                a1 = a2
                b1 = b2
                l1 = 1.0
                count = 1
            else:
                inv = 1.0 / (u12 + v12)
                l1 = u12 * inv
                l2 = v12 * inv
        elif count == 3:
            # Triangle w1 w2 w3 (w3 the newest).  Edge barycentrics as for segments,
            # triangle barycentrics from signed areas times the triangle's own signed
            # area n123, which makes them independent of orientation.
            e12x = w2x - w1x
            e12y = w2y - w1y
            u12 = w2x * e12x + w2y * e12y
            v12 = -(w1x * e12x + w1y * e12y)
            e13x = w3x - w1x
            e13y = w3y - w1y
            u13 = w3x * e13x + w3y * e13y
            v13 = -(w1x * e13x + w1y * e13y)
            e23x = w3x - w2x
            e23y = w3y - w2y
            u23 = w3x * e23x + w3y * e23y
            v23 = -(w2x * e23x + w2y * e23y)
            n123 = e12x * e13y - e12y * e13x
            u123 = n123 * (w2x * w3y - w2y * w3x)
            v123 = n123 * (w3x * w1y - w3y * w1x)
            t123 = n123 * (w1x * w2y - w1y * w2x)
            if v12 <= 0.0 and v13 <= 0.0:
                # Vertex region of w1.
                l1 = 1.0
                count = 1
            elif u12 > 0.0 and v12 > 0.0 and t123 <= 0.0:
                # Edge region w1 w2.
                inv = 1.0 / (u12 + v12)
                l1 = u12 * inv
                l2 = v12 * inv
                count = 2
            elif u13 > 0.0 and v13 > 0.0 and v123 <= 0.0:
                # Edge region w1 w3: w3 moves to slot 2.
                inv = 1.0 / (u13 + v13)
                l1 = u13 * inv
                l2 = v13 * inv
                w2x = w3x
                w2y = w3y
                a2 = a3
                b2 = b3
                count = 2
            elif u12 <= 0.0 and v23 <= 0.0:
                # Vertex region of w2.
                w1x = w2x
                w1y = w2y
                a1 = a2
                b1 = b2
                l1 = 1.0
                count = 1
            elif u13 <= 0.0 and u23 <= 0.0:
                # Vertex region of w3.
                w1x = w3x
                w1y = w3y
                a1 = a3
                b1 = b3
                l1 = 1.0
                count = 1
            elif u23 > 0.0 and v23 > 0.0 and u123 <= 0.0:
                # Edge region w2 w3: w3 moves to slot 1.
                inv = 1.0 / (u23 + v23)
                l1 = v23 * inv
                l2 = u23 * inv
                w1x = w3x
                w1y = w3y
                a1 = a3
                b1 = b3
                count = 2
            else:
                den = u123 + v123 + t123
                if den > 0.0:
                    # The origin is inside the triangle: the shapes overlap.
                    inv = 1.0 / den
                    l1 = u123 * inv
                    l2 = v123 * inv
                    l3 = t123 * inv
                else:
                    # Degenerate (flat) triangle that no region claimed under
                    # round-off: keep its newest vertex, never divide by zero.
                    w1x = w3x
                    w1y = w3y
                    a1 = a3
                    b1 = b3
                    l1 = 1.0
                    count = 1
        if count == 3:
            status = _OVERLAP
            break
        if count == 1:
            xx = w1x
            xy = w1y
        else:
            xx = l1 * w1x + l2 * w2x
            xy = l1 * w1y + l2 * w2y
        vv = xx * xx + xy * xy
        # Near-zero x_k: the origin is on the simplex, the shapes touch.
        eps = REL_EPS * s
        if vv <= eps * eps:
            status = _OVERLAP
            break
        if iters >= GJK_MAX_ITERS:
            status = _MAX_ITERATIONS
            break
        # ---- Step 5: z_k = s_Z(-x_k) = s_A(-x_k) - s_B(x_k)   (F.14).  On a segment
        # simplex, -x_k is perpendicular to it: take that perpendicular from the
        # segment itself, whose direction stays exact when |x_k| is tiny (Box2D's
        # b2ComputeSimplexSearchDirection does the same).
        if count == 2:
            ex = w2x - w1x
            ey = w2y - w1y
            if ey * w1x - ex * w1y > 0.0:  # cross(e, -w1) > 0: origin left of w1 -> w2
                dx = -ey
                dy = ex
            else:
                dx = ey
                dy = -ex
        else:
            dx = -xx
            dy = -xy
        ia = _support_range(VA, ia0, ia1, dx, dy)
        ib = _support_range(VB, ib0, ib1, -dx, -dy)
        iters += 1
        wx = (VA[ia, 0] - ox) - (VB[ib, 0] - ox)
        wy = (VA[ia, 1] - oy) - (VB[ib, 1] - oy)
        # ---- Step 4: duality gap.  x.z_k = -h_Z(-x_k) (F.13) is a lower bound of
        # |x_k| |x*|; stop when it is within GJK_REL_TOL of |x_k|^2.
        if vv - (xx * wx + xy * wy) <= GJK_REL_TOL * vv:
            status = _CONVERGED
            break
        # A repeated support point cannot make progress: x_k is optimal to round-off.
        if (ia == a1 and ib == b1) or (count == 2 and ia == a2 and ib == b2):
            status = _REPEATED_SUPPORT
            break
        s = max(s, abs(wx), abs(wy))
        if count == 1:
            w2x = wx
            w2y = wy
            a2 = ia
            b2 = ib
            count = 2
        else:
            w3x = wx
            w3y = wy
            a3 = ia
            b3 = ib
            count = 3
    # ---- Witness points: the barycentric combination of the A and B vertices.
    if count == 1:
        pax = VA[a1, 0]
        pay = VA[a1, 1]
        pbx = VB[b1, 0]
        pby = VB[b1, 1]
    elif count == 2:
        pax = ox + l1 * (VA[a1, 0] - ox) + l2 * (VA[a2, 0] - ox)
        pay = oy + l1 * (VA[a1, 1] - oy) + l2 * (VA[a2, 1] - oy)
        pbx = ox + l1 * (VB[b1, 0] - ox) + l2 * (VB[b2, 0] - ox)
        pby = oy + l1 * (VB[b1, 1] - oy) + l2 * (VB[b2, 1] - oy)
    else:
        pax = ox + l1 * (VA[a1, 0] - ox) + l2 * (VA[a2, 0] - ox) + l3 * (VA[a3, 0] - ox)
        pay = oy + l1 * (VA[a1, 1] - oy) + l2 * (VA[a2, 1] - oy) + l3 * (VA[a3, 1] - oy)
        pbx = ox + l1 * (VB[b1, 0] - ox) + l2 * (VB[b2, 0] - ox) + l3 * (VB[b3, 0] - ox)
        pby = oy + l1 * (VB[b1, 1] - oy) + l2 * (VB[b2, 1] - oy) + l3 * (VB[b3, 1] - oy)
    if status == _OVERLAP:
        dist = 0.0
        # One common point: the shapes meet there (up to round-off).
        pax = 0.5 * (pax + pbx)
        pay = 0.5 * (pay + pby)
        pbx = pax
        pby = pay
    else:
        dist = math.sqrt(xx * xx + xy * xy)
    return dist, pax, pay, pbx, pby, iters, status, count, xx, xy, w1x, w1y, w2x, w2y


@kernel(numpy_errors=True, allocates=False)
def _gjk2d_range(VA, ia0, ia1, VB, ib0, ib1):
    """GJK distance between the convex hulls of the point sets ``A = VA[ia0:ia1]`` and
    ``B = VB[ib0:ib1]`` (rows of (., 2) float64 arrays, world frame, finite, non-empty).

    Any point sets work: only support functions are used (seed eqs. F.13-F.14).
    Taking index ranges instead of array slices lets the batched kernels of
    :mod:`polyworld.geometry.batch` walk packed arrays without making array views (each view
    costs numba reference counting on every call).

    Returns
    -------
    (dist, ax, ay, bx, by, nx, ny, iters, status)
        ``dist >= 0`` (0 when the hulls meet); ``(ax, ay)`` on A and ``(bx, by)`` on B
        with ``|b - a| = dist`` (a common point when they meet); ``(nx, ny)`` the unit
        normal from A towards B, ``(b - a) / dist``, taken from the final simplex so
        that it stays accurate when ``dist`` is tiny (zero when they meet); ``iters``
        support evaluations; ``status`` 0 converged, 1 repeated support, 2 overlap,
        3 cap.

    Notes
    -----
    Coordinates are shifted to the local origin ``o = VA[ia0]`` before any difference is
    formed, so shapes far from the world origin keep their relative precision.  The
    simplex lives in scalars ``(w_i, a_i, b_i, l_i)``: point of Z, indices of the A
    and B vertices that made it, barycentric coordinate.  Allocation-free.

    The shapes count as meeting when ``|x_k| <= REL_EPS * s`` with
    ``s = max(1, |o|, max |w_i|)`` (the length-scale convention of
    :mod:`polyworld.constants`): at coordinates near 1e6, shapes closer than about
    1e-6 touch.
    """
    dist, pax, pay, pbx, pby, iters, status, count, xx, xy, w1x, w1y, w2x, w2y = _gjk2d_witness(
        VA, ia0, ia1, VB, ib0, ib1
    )
    nx = 0.0
    ny = 0.0
    if status != _OVERLAP:
        # Normal from A towards B: -x / |x|; on a segment simplex the segment's unit
        # perpendicular on the side of -x (exact direction even for tiny |x|).
        ex = w2x - w1x
        ey = w2y - w1y
        L = math.sqrt(ex * ex + ey * ey)
        if count == 2 and L > 0.0:
            nx = -ey / L
            ny = ex / L
            if nx * xx + ny * xy > 0.0:
                nx = -nx
                ny = -ny
        elif dist > 0.0:
            nx = -xx / dist
            ny = -xy / dist
    return dist, pax, pay, pbx, pby, nx, ny, iters, status


@kernel
def _edge_depth(P, Q, ox, oy):
    """Smallest ``c_i - min_q n_i . q`` over the edges ``i`` of convex CCW polygon ``P``.

    ``n_i`` is the unit outward normal of edge ``P_i -> P_{i+1}`` and ``c_i = n_i . P_i``
    (seed F.1); ``c_i - min_q n_i . q = h_P(n_i) + h_Q(-n_i) = h_{P⊖Q}(n_i)`` (seed
    eq. F.13).  The minimizing vertex of Q advances forward (CCW) as ``n_i`` turns, so
    each step walks on from the previous one: ``O(n + m)`` in all.  Coordinates are
    taken relative to ``(ox, oy)``.  Returns ``(depth, i, k)`` with ``k`` the vertex of
    Q deepest along ``-n_i``.
    """
    n = P.shape[0]
    m = Q.shape[0]
    best = np.inf
    bi = 0
    bk = 0
    k = -1
    for i in range(n):
        i1 = i + 1 if i + 1 < n else 0
        ex = P[i1, 0] - P[i, 0]
        ey = P[i1, 1] - P[i, 1]
        L = math.sqrt(ex * ex + ey * ey)
        if L == 0.0:
            continue  # repeated vertex: no edge, no normal
        nx = ey / L
        ny = -ex / L
        c = nx * (P[i, 0] - ox) + ny * (P[i, 1] - oy)
        if k < 0:
            # First edge: full scan for the vertex of Q lowest along n.
            k = 0
            cur = nx * (Q[0, 0] - ox) + ny * (Q[0, 1] - oy)
            for j in range(1, m):
                v = nx * (Q[j, 0] - ox) + ny * (Q[j, 1] - oy)
                if v < cur:
                    cur = v
                    k = j
        else:
            cur = nx * (Q[k, 0] - ox) + ny * (Q[k, 1] - oy)
            for _ in range(m):
                k1 = k + 1 if k + 1 < m else 0
                v = nx * (Q[k1, 0] - ox) + ny * (Q[k1, 1] - oy)
                if v < cur:
                    cur = v
                    k = k1
                else:
                    break
        d = c - cur
        if d < best:
            best = d
            bi = i
            bk = k
    return best, bi, bk


@kernel
def _penetration2d(A, B):
    """Penetration depth of overlapping convex CCW polygons ``A`` (n, 2), ``B`` (m, 2).

    ``depth = min_n h_{A⊖B}(n)`` over the edge normals ``n`` of ``A ⊖ B``, which are the
    normals of A and the negated normals of B (seed F.3, F.13): the distance from the
    origin (inside) to the boundary of the C-obstacle ``A ⊖ B``.  Translating B by
    ``depth * n`` makes the shapes touch.

    Returns
    -------
    (depth, nx, ny, ax, ay, bx, by)
        ``n`` unit, from A towards B (the direction to push B out); ``a`` on A's
        boundary and ``b`` on B's boundary with ``a - b = depth * n``.  World frame.
        If the polygons are in fact apart, ``depth`` is minus their largest
        separation along an edge normal (not their distance).
    """
    ox = A[0, 0]
    oy = A[0, 1]
    dA, iA, kB = _edge_depth(A, B, ox, oy)
    dB, jB, kA = _edge_depth(B, A, ox, oy)
    if dA <= dB:
        i1 = iA + 1 if iA + 1 < A.shape[0] else 0
        ex = A[i1, 0] - A[iA, 0]
        ey = A[i1, 1] - A[iA, 1]
        L = math.sqrt(ex * ex + ey * ey)
        nx = ey / L
        ny = -ex / L
        bx = B[kB, 0]
        by = B[kB, 1]
        return dA, nx, ny, bx + dA * nx, by + dA * ny, bx, by
    j1 = jB + 1 if jB + 1 < B.shape[0] else 0
    ex = B[j1, 0] - B[jB, 0]
    ey = B[j1, 1] - B[jB, 1]
    L = math.sqrt(ex * ex + ey * ey)
    nx = -ey / L
    ny = ex / L
    ax = A[kA, 0]
    ay = A[kA, 1]
    return dB, nx, ny, ax, ay, ax - dB * nx, ay - dB * ny


# ============================================================================ wrappers
def _polyhedron_type():
    """The Polyhedron class if its module is loaded (a Polyhedron exists only then)."""
    mod = sys.modules.get("polyworld.geometry.polyhedron")
    return None if mod is None else getattr(mod, "Polyhedron", None)


def _dispatch3d(A, B):
    """True when A and B are both Polyhedra; GeometryError when only one is."""
    P = _polyhedron_type()
    if P is None:
        return False
    a3, b3 = isinstance(A, P), isinstance(B, P)
    if a3 and b3:
        return True
    if a3 or b3:
        raise GeometryError(
            f"cannot measure between a {type(A).__name__} and a {type(B).__name__}: "
            "both shapes must be 2D Polygons or both 3D Polyhedra"
        )
    return False


def _placed_parts(shape, pose, name):
    """World-frame C-contiguous vertex arrays of the convex parts of ``shape`` at ``pose``."""
    P = as_polygon(shape, name)
    parts = [p.vertices for p in P.convex_parts()]
    if pose is None:
        return parts
    x, y, t = _pose3(pose)
    c, s = math.cos(t), math.sin(t)
    out = []
    for V in parts:
        W = np.empty_like(V)
        _transform(V, x, y, c, s, W)
        out.append(W)
    return out


_REAL = (int, float, np.integer, np.floating)


def _pose3(pose):
    """``(x, y, theta)`` as Python floats; tuples of finite numbers skip numpy (a fast path
    for one-call use), anything else goes through :func:`polyworld.geometry.se2.as_pose`."""
    if type(pose) is tuple and len(pose) == 3 and all(isinstance(v, _REAL) for v in pose):
        x, y, t = float(pose[0]), float(pose[1]), float(pose[2])
        if math.isfinite(x) and math.isfinite(y) and math.isfinite(t):
            return x, y, t
    q = as_pose(pose)
    return float(q[0]), float(q[1]), float(q[2])


def _gjk_parts(PA, PB):
    """Best ``_gjk2d_normal`` tuple over all part pairs (an overlapping pair ends the search)."""
    best = None
    for Va in PA:
        for Vb in PB:
            r = _gjk2d_normal(Va, Vb)
            if best is None or r[0] < best[0]:
                best = r
            if r[8] == _OVERLAP:
                return best
    return best


def _result(r) -> DistanceResult:
    d, ax, ay, bx, by, nx, ny, it, st = r
    return DistanceResult(
        float(d), np.array([ax, ay]), np.array([bx, by]), np.array([nx, ny]) + 0.0, int(it), _STATUS[int(st)]
    )


def distance(A, B, pose=None) -> float:
    """Return the Euclidean distance between shapes A and B (0 when they meet).

    Parameters
    ----------
    A, B : Polygon or array_like (n, 2), or both Polyhedron
        Closed shapes; arrays are coerced with :func:`polyworld.geometry.polygon.as_polygon`.
        Non-convex polygons are measured through their convex parts (the minimum over
        part pairs).  Two :class:`polyworld.Polyhedron` dispatch to
        :func:`polyworld.geometry.polyhedron.distance3d`.
    pose : (x, y, theta), optional
        Places the first shape A: ``R(q)`` applied to A's vertices (for 3D, a
        ``(R, t)`` pair passed through).  ``None`` leaves A where it is.

    Returns
    -------
    float
        ``min |a - b|`` over ``a`` in A, ``b`` in B (seed eq. F.8) by GJK (seed F.5).

    Raises
    ------
    GeometryError
        For non-finite or invalid shapes or pose, or a Polygon paired with a Polyhedron.

    See Also
    --------
    closest_points : the same with witness points and normal.
    signed_distance : negative (minus the penetration depth) when they overlap.

    Examples
    --------
    Two unit squares two apart (left edges at x = 0 and x = 2):

    >>> from polyworld import Polygon
    >>> sq = Polygon.box(1, 1, center=(0.5, 0.5))
    >>> distance(sq, sq.translated((2, 0)))
    1.0
    >>> distance(sq, sq, pose=(1.0, 0.0, 0.0))   # A moved to touch B along an edge
    0.0
    """
    if _dispatch3d(A, B):  # both Polyhedra: their module is loaded
        return sys.modules["polyworld.geometry.polyhedron"].distance3d(A, B, pose)
    PA = _placed_parts(A, pose, "A")
    PB = _placed_parts(B, None, "B")
    return float(_gjk_parts(PA, PB)[0])


def closest_points(A, B, pose=None) -> DistanceResult:
    """Return the distance between A and B with witness points and normal (GJK, seed F.5).

    Parameters are those of :func:`distance`.

    Returns
    -------
    DistanceResult
        ``distance`` (>= 0), ``point_a`` on A and ``point_b`` on B in the world frame
        with ``|point_b - point_a| = distance``; ``normal`` the unit vector from A
        towards B, ``(point_b - point_a) / distance`` (the zero vector when the shapes
        meet, and then ``point_a == point_b`` is a common point); ``iterations``
        (support evaluations) and ``status`` of the solver.  For non-convex shapes,
        the values of the closest pair of convex parts.

    Examples
    --------
    Two unit squares two apart: the distance is 1, along +x.

    >>> from polyworld import Polygon
    >>> sq = Polygon.box(1, 1, center=(0.5, 0.5))
    >>> r = closest_points(sq, sq.translated((2, 0)))
    >>> r.distance, r.normal.tolist()
    (1.0, [1.0, 0.0])
    >>> float(r.point_a[0]), float(r.point_b[0])
    (1.0, 2.0)

    The witness points lie on the facing edges x = 1 and x = 2 at the same height
    (any height in [0, 1] is a valid witness; GJK returns one of them).

    >>> bool(0.0 <= r.point_a[1] <= 1.0 and abs(r.point_a[1] - r.point_b[1]) < 1e-12)
    True
    """
    if _dispatch3d(A, B):  # both Polyhedra: their module is loaded
        return sys.modules["polyworld.geometry.polyhedron"].closest_points3d(A, B, pose)
    PA = _placed_parts(A, pose, "A")
    PB = _placed_parts(B, None, "B")
    return _result(_gjk_parts(PA, PB))


def signed_distance(A, B, pose=None) -> DistanceResult:
    """Return the signed distance of A and B: the distance, or minus the penetration depth.

    Parameters are those of :func:`distance`.

    Returns
    -------
    DistanceResult
        When the shapes are apart, that of :func:`closest_points`.  When they
        overlap, ``distance = -depth`` with ``depth`` the length of the shortest
        translation of B that leaves the shapes only touching: the distance from the
        origin to the boundary of ``A ⊖ B`` (the C-obstacle boundary, seed F.3).  It is
        computed exactly from the edge normals of A and of ``-B`` in ``O(n + m)``, not
        by EPA.  ``normal`` is the unit direction of that translation (from A towards
        B), ``point_b`` the deepest point of B inside A and ``point_a`` on A's
        boundary, with ``point_a - point_b = depth * normal``; status ``OVERLAP``.
        Touching shapes give ``distance = 0``.

    Notes
    -----
    For overlapping non-convex shapes the value is the deepest over the overlapping
    pairs of convex parts (the most negative part-pair signed distance).  Convex parts
    share internal edges, so this can exceed the depth of the shapes themselves; it
    is a conservative measure of how deep the overlap is, exact for convex shapes.

    Examples
    --------
    Unit squares overlapping by 0.25 along x: push B by 0.25 in +x.

    >>> from polyworld import Polygon
    >>> sq = Polygon.box(1, 1, center=(0.5, 0.5))
    >>> r = signed_distance(sq, sq.translated((0.75, 0)))
    >>> r.distance, r.normal.tolist(), r.status.value
    (-0.25, [1.0, 0.0], 'overlap')
    """
    if _dispatch3d(A, B):  # both Polyhedra: their module is loaded
        return sys.modules["polyworld.geometry.polyhedron"].signed_distance3d(A, B, pose)
    PA = _placed_parts(A, pose, "A")
    PB = _placed_parts(B, None, "B")
    best = None  # (signed distance, result)
    deepest = None
    for Va in PA:
        for Vb in PB:
            r = _gjk2d_normal(Va, Vb)
            if r[8] == _OVERLAP:
                depth, nx, ny, ax, ay, bx, by = _penetration2d(Va, Vb)
                depth = max(depth, 0.0)  # touching within tolerance: depth 0
                if deepest is None or depth > deepest[0]:
                    deepest = (depth, nx, ny, ax, ay, bx, by, r[7])
            elif deepest is None and (best is None or r[0] < best[0]):
                best = r
    if deepest is None:
        return _result(best)
    depth, nx, ny, ax, ay, bx, by, it = deepest
    return DistanceResult(
        -float(depth) + 0.0, np.array([ax, ay]), np.array([bx, by]), np.array([nx, ny]) + 0.0, int(it), Status.OVERLAP
    )
