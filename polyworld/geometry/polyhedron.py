"""Convex polyhedra in 3D; GJK distance and EPA penetration depth between them (seed F.5).

Distance (seed F.5, eqs. F.8-F.10)
----------------------------------
``d(A, B) = min |a - b|`` over ``a in A, b in B`` is the distance from the origin to
the Minkowski difference ``Z = A (-) B = {a - b}`` (eq. F.9; the seed's eq. F.10 prints
``A ∩ B`` where ``A (-) B`` is meant).  GJK never builds ``Z``: it only needs its
support function and support point (eqs. F.11-F.14)::

    h_Z(x) = max{z . x : z in Z} = h_A(x) + h_B(-x)          (F.13)
    s_Z(x) = s_A(x) - s_B(-x)                                (F.14)

Algorithm 23 of the seed, extended to 3D as the end of F.5 says (a working set of up
to four vertices of ``Z``; the nearest point ``x_k`` lies in a face of their hull):

1. ``V_0`` = one vertex of ``Z`` (the seed picks four arbitrary vertices; any subset of
   vertices is a valid start (Gilbert, Johnson & Keerthi 1988), and one vertex cannot
   be degenerate -- step 6 grows the set to four);
3. ``x_k`` = the point of ``hull(V_k)`` nearest the origin, by the signed-volume
   distance sub-algorithm (Montanari, Petrinic & Barbieri 2017, "Improving the GJK
   algorithm for faster and more reliable distance queries between convex objects",
   ACM TOG 36(3), algorithms S1D, S2D, S3D), a robust form of Johnson's
   sub-algorithm (Ericson 2005, "Real-Time Collision Detection", section 9.5.2).  It
   also gives the barycentric coordinates ``lambda_i`` of ``x_k`` and drops the
   vertices with ``lambda_i = 0`` (step 6: the face, edge or vertex holding ``x_k``);
4. stop when ``|x_k|^2 - x_k . z_k <= GJK_REL_TOL |x_k|^2`` with ``z_k = s_Z(-x_k)``:
   ``x_k . z_k = -h_Z(-x_k)`` is ``|x_k|`` times a lower bound of the distance, so this
   is the duality gap (the seed prints the test as ``|x_k| = h_Z(-x_k)``; the two
   sides agree only after this rescaling and sign);
5. ``V_{k+1} = V_k ∪ {z_k}``.

It also stops when ``z_k`` repeats a vertex of ``V_k`` (no progress is possible), when
``|x_k|`` fails to decrease (round-off; the previous, better ``x_k`` is kept), when
``x_k`` is zero within ``REL_EPS * s`` or ``V_k`` is a tetrahedron holding the origin
(the shapes meet), or after ``GJK_MAX_ITERS`` iterations.  The witness points are
``a = sum lambda_i a_i`` and ``b = sum lambda_i b_i`` over the pairs
``z_i = a_i - b_i`` of ``V_k``, so ``a - b = x_k`` exactly as combinations.

Penetration depth (EPA)
-----------------------
When they overlap, the depth is the distance from the origin to the boundary of ``Z``
(the shortest translation of B that separates them), found by the expanding polytope
algorithm (van den Bergen 2001, "Proximity queries and penetration depth computation
on 3D game objects", GDC; van den Bergen 2003, "Collision Detection in Interactive 3D
Environments", section 4.3.6): start from a polytope inside ``Z`` holding the origin
(GJK's final simplex together with the support points of ``Z`` along the 6 axis and 8
diagonal directions, which grows a degenerate simplex to a full polytope), then
repeatedly take its face nearest the origin, with outward unit normal ``n`` at plane
distance ``d``, and add ``w = s_Z(n)`` to the polytope, until
``n . w - d <= EPA_REL_TOL * s``.  The depth is ``d``; the nearest point of that face
``p = d n`` gives the witness pair by its barycentric coordinates, as in GJK.

Both kernels shift the vertices to a local origin (A's first vertex) before they
start, for round-off at large coordinates, and use ``s = max(1, max |coordinate|)``
(:func:`polyworld.constants.length_scale`) for their length tolerances.
"""

from __future__ import annotations

import math

import numpy as np

from polyworld._attrs import readonly
from polyworld._checks import as_points, as_vector3
from polyworld._numba import kernel
from polyworld.constants import (
    EPA_MAX_ITERS,
    EPA_REL_TOL,
    GJK_MAX_ITERS,
    GJK_REL_TOL,
    HULL_REL_EPS,
    REL_EPS,
    ROTATION_TOL,
    length_scale,
)
from polyworld.errors import GeometryError
from polyworld.geometry._shape import VertexShape, coerce
from polyworld.results import DistanceResult, Status

__all__ = ["Polyhedron", "as_polyhedron", "distance3d", "closest_points3d", "signed_distance3d"]

# Status codes returned by the kernels (index into _STATUS; same codes as polyworld.geometry.gjk).
_CONVERGED, _REPEATED, _OVERLAP, _MAXITER = 0, 1, 2, 3
_STATUS = (Status.CONVERGED, Status.REPEATED_SUPPORT, Status.OVERLAP, Status.MAX_ITERATIONS)

# Codes of the hull kernel.
_HULL_OK, _HULL_COINCIDENT, _HULL_COLLINEAR, _HULL_COPLANAR, _HULL_BROKEN = 0, 1, 2, 3, 4


# ============================================================================ hull kernels
@kernel
def _face_plane(P, i, j, k):
    """Plane ``(nx, ny, nz, c)`` of triangle ``P[i] P[j] P[k]``: unit normal by the right-hand rule, ``c = n . P[i]``.

    A degenerate (zero-area) triangle gets the zero normal and ``c = 0``: no point is
    ever beyond it, so it is never taken as visible.
    """
    ax, ay, az = P[i, 0], P[i, 1], P[i, 2]
    ux, uy, uz = P[j, 0] - ax, P[j, 1] - ay, P[j, 2] - az
    vx, vy, vz = P[k, 0] - ax, P[k, 1] - ay, P[k, 2] - az
    nx = uy * vz - uz * vy
    ny = uz * vx - ux * vz
    nz = ux * vy - uy * vx
    L = math.sqrt(nx * nx + ny * ny + nz * nz)
    if L == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    nx /= L
    ny /= L
    nz /= L
    return nx, ny, nz, nx * ax + ny * ay + nz * az


@kernel
def _initial_tetrahedron(P, m, tol):
    """Four points of ``P[:m]`` spanning a large tetrahedron, greedily, and a code.

    ``i0`` has the smallest x, ``i1`` is farthest from it, ``i2`` farthest from the
    line ``i0 i1`` and ``i3`` farthest from the plane ``i0 i1 i2``.  The code is
    ``_HULL_OK``, or says why there is no tetrahedron: every point within ``tol`` of
    ``P[i0]`` (coincident), of a line (collinear) or of a plane (coplanar).
    """
    i0 = 0
    for i in range(m):
        if P[i, 0] < P[i0, 0]:
            i0 = i
    i1 = i0
    best = -1.0
    for i in range(m):
        dx, dy, dz = P[i, 0] - P[i0, 0], P[i, 1] - P[i0, 1], P[i, 2] - P[i0, 2]
        d2 = dx * dx + dy * dy + dz * dz
        if d2 > best:
            best = d2
            i1 = i
    L = math.sqrt(best)
    if L <= tol:
        return i0, i1, -1, -1, _HULL_COINCIDENT
    ux, uy, uz = (P[i1, 0] - P[i0, 0]) / L, (P[i1, 1] - P[i0, 1]) / L, (P[i1, 2] - P[i0, 2]) / L
    i2 = i0
    best = -1.0
    for i in range(m):
        wx, wy, wz = P[i, 0] - P[i0, 0], P[i, 1] - P[i0, 1], P[i, 2] - P[i0, 2]
        cx, cy, cz = wy * uz - wz * uy, wz * ux - wx * uz, wx * uy - wy * ux  # |w x u| = distance from the line
        d2 = cx * cx + cy * cy + cz * cz
        if d2 > best:
            best = d2
            i2 = i
    if math.sqrt(best) <= tol:
        return i0, i1, i2, -1, _HULL_COLLINEAR
    nx, ny, nz, c = _face_plane(P, i0, i1, i2)
    i3 = i0
    best = -1.0
    for i in range(m):
        d = abs(nx * P[i, 0] + ny * P[i, 1] + nz * P[i, 2] - c)
        if d > best:
            best = d
            i3 = i
    if best <= tol:
        return i0, i1, i2, i3, _HULL_COPLANAR
    return i0, i1, i2, i3, _HULL_OK


@kernel
def _set_face(P, F, N, f, i, j, k):
    F[f, 0] = i
    F[f, 1] = j
    F[f, 2] = k
    nx, ny, nz, c = _face_plane(P, i, j, k)
    N[f, 0] = nx
    N[f, 1] = ny
    N[f, 2] = nz
    N[f, 3] = c


@kernel
def _hull_start(P, a, b, c, d, F, N):
    """Write the tetrahedron ``a b c d`` as four outward faces into ``F``, ``N``; return 4.

    The base ``a b c`` is ordered so that ``d`` lies behind it; then ``(a, d, b)``,
    ``(b, d, c)``, ``(c, d, a)`` traverse every shared edge in the opposite direction,
    so all four faces are counter-clockwise seen from outside.
    """
    nx, ny, nz, cc = _face_plane(P, a, b, c)
    if nx * P[d, 0] + ny * P[d, 1] + nz * P[d, 2] - cc > 0.0:
        b, c = c, b
    _set_face(P, F, N, 0, a, b, c)
    _set_face(P, F, N, 1, a, d, b)
    _set_face(P, F, N, 2, b, d, c)
    _set_face(P, F, N, 3, c, d, a)
    return 4


@kernel
def _hull_add(P, p, F, N, nf, tol, vis, hor):
    """Add point ``P[p]`` to the hull held in ``F[:nf]``, ``N[:nf]`` (incremental hull).

    The faces that ``P[p]`` lies beyond by more than ``tol`` (visible faces) are
    removed, and each horizon edge ``(u, v)`` -- an edge of a visible face whose
    reverse ``(v, u)`` belongs to no visible face -- gets the new face ``(u, v, p)``,
    which keeps the orientation of the face it replaces (Preparata & Shamos 1985,
    section 3.4.3; O'Rourke 1998, "Computational Geometry in C", section 4.3).

    Returns ``(nf, added)``: the new face count (``-1`` if the capacity of ``F`` would
    be exceeded) and whether the point was beyond any face.
    """
    px, py, pz = P[p, 0], P[p, 1], P[p, 2]
    nvis = 0
    for f in range(nf):
        v = N[f, 0] * px + N[f, 1] * py + N[f, 2] * pz - N[f, 3] > tol
        vis[f] = v
        if v:
            nvis += 1
    if nvis == 0:
        return nf, False
    nh = 0
    for f in range(nf):
        if not vis[f]:
            continue
        for e in range(3):
            u = F[f, e]
            v = F[f, (e + 1) % 3]
            shared = False
            for g in range(nf):
                if g == f or not vis[g]:
                    continue
                for e2 in range(3):
                    if F[g, e2] == v and F[g, (e2 + 1) % 3] == u:
                        shared = True
                        break
                if shared:
                    break
            if not shared:
                hor[nh, 0] = u
                hor[nh, 1] = v
                nh += 1
    k = 0
    for f in range(nf):
        if not vis[f]:
            for r in range(3):
                F[k, r] = F[f, r]
            for r in range(4):
                N[k, r] = N[f, r]
            k += 1
    if k + nh > F.shape[0]:
        return -1, True
    for h in range(nh):
        _set_face(P, F, N, k, hor[h, 0], hor[h, 1], p)
        k += 1
    return k, True


@kernel
def _hull3d(P, tol):
    """Convex hull of the points ``P`` (shape (m, 3)) as outward triangles ``(f, 3)`` and a code.

    Incremental construction: a first tetrahedron (:func:`_initial_tetrahedron`),
    then every other point in turn (:func:`_hull_add`).  A point within ``tol`` of the
    current hull is skipped, so coplanar and repeated points add no faces.
    """
    m = P.shape[0]
    cap = 2 * m + 8  # a closed triangulated sphere with V vertices has 2V - 4 faces
    F = np.empty((cap, 3), dtype=np.int64)
    N = np.empty((cap, 4), dtype=np.float64)
    i0, i1, i2, i3, code = _initial_tetrahedron(P, m, tol)
    if code != _HULL_OK:
        return F[:0].copy(), code
    nf = _hull_start(P, i0, i1, i2, i3, F, N)
    vis = np.zeros(cap, dtype=np.bool_)
    hor = np.empty((3 * cap, 2), dtype=np.int64)
    for p in range(m):
        if p == i0 or p == i1 or p == i2 or p == i3:
            continue
        nf, _ = _hull_add(P, p, F, N, nf, tol, vis, hor)
        if nf < 0:
            return F[:0].copy(), _HULL_BROKEN
    return F[:nf].copy(), _HULL_OK


# ============================================================ signed-volume sub-algorithm
# Points of Z travel as 3-tuples ``(x, y, z)``: numba keeps them in registers, so the
# GJK kernel below allocates nothing (no simplex arrays, no shifted copies).  S1D, S2D
# and S3D are kernels of their own, called, not inlined at numba's IR level: inlined
# (S3D -> 4 x S2D -> 3 x S1D, in every 3D entry point and for each array type) they took
# 5 minutes of a cold cache's compile (82 s for the first pw.distance, 112 s for the first
# batch, 121 s for the signed distance), against 17 s called, at the same time per pair
# (bench/geometry.py) and with the same results bit for bit.
@kernel(inline=True)
def _same_sign(a, b):
    """Montanari et al. 2017, ``compareSigns``: both strictly positive or both strictly negative."""
    return (a > 0.0 and b > 0.0) or (a < 0.0 and b < 0.0)


@kernel(numpy_errors=True, allocates=False)
def _s1d(a, b):
    """Nearest point to the origin on segment ``a b`` (3-tuples): ``(lambda_a, lambda_b, x, y, z)``.

    With ``t = b - a`` the origin projects on the line at ``a + mu t``,
    ``mu = -(a . t) / (t . t)`` (Ericson 2005, section 5.1.2); the barycentric
    coordinates are ``(1 - mu, mu)`` when ``0 < mu < 1``, else the nearer end is the
    answer (Montanari et al. 2017, S1D).  A zero-length segment is a point.
    """
    ax, ay, az = a
    tx, ty, tz = b[0] - ax, b[1] - ay, b[2] - az
    tt = tx * tx + ty * ty + tz * tz
    if tt == 0.0:
        return 1.0, 0.0, ax, ay, az
    mu = -(ax * tx + ay * ty + az * tz) / tt
    if mu <= 0.0:
        return 1.0, 0.0, ax, ay, az
    if mu >= 1.0:
        return 0.0, 1.0, b[0], b[1], b[2]
    la = 1.0 - mu
    return la, mu, la * ax + mu * b[0], la * ay + mu * b[1], la * az + mu * b[2]


@kernel(inline=True)
def _pick(t, U):
    """``t[U]`` of a 3-tuple for a run-time axis ``U`` in 0, 1, 2."""
    return t[0] if U == 0 else (t[1] if U == 1 else t[2])


@kernel(numpy_errors=True, allocates=False)
def _s2d(a, b, c):
    """Nearest point to the origin on triangle ``a b c`` (3-tuples): ``(l_a, l_b, l_c, x, y, z)``.

    Montanari et al. 2017, S2D: project the origin on the plane,
    ``p = (a . n / n . n) n`` with ``n = (b - a) x (c - a)``; drop the coordinate axis
    ``J`` of largest ``|n_J|`` and take the signed areas ``C_1 = [p, b, c]``,
    ``C_2 = [p, c, a]``, ``C_3 = [p, a, b]`` in the other two (cyclic) axes, which sum
    to ``mu_max = n_J``.  If every ``C_r`` has the sign of ``mu_max``, ``p`` is inside
    and ``lambda_r = C_r / mu_max``.  Otherwise the answer lies on an edge whose
    ``C_r`` has the wrong sign (all three for a degenerate triangle): the nearest of
    their :func:`_s1d` answers.
    """
    ax, ay, az = a
    ux, uy, uz = b[0] - ax, b[1] - ay, b[2] - az
    vx, vy, vz = c[0] - ax, c[1] - ay, c[2] - az
    n0 = uy * vz - uz * vy
    n1 = uz * vx - ux * vz
    n2 = ux * vy - uy * vx
    nn = n0 * n0 + n1 * n1 + n2 * n2
    c1 = c2 = c3 = 0.0
    mu_max = 0.0
    if nn > 0.0:
        f = (ax * n0 + ay * n1 + az * n2) / nn
        p = (f * n0, f * n1, f * n2)
        # axis J of largest |n_J|; (U, V) = (J + 1, J + 2) mod 3 keeps the orientation
        if abs(n0) >= abs(n1) and abs(n0) >= abs(n2):
            J = 0
            mu_max = n0
        elif abs(n1) >= abs(n2):
            J = 1
            mu_max = n1
        else:
            J = 2
            mu_max = n2
        U = (J + 1) % 3
        V = (J + 2) % 3
        pu = _pick(p, U)
        pv = _pick(p, V)
        au, av = _pick(a, U) - pu, _pick(a, V) - pv
        bu, bv = _pick(b, U) - pu, _pick(b, V) - pv
        cu, cv = _pick(c, U) - pu, _pick(c, V) - pv
        c1 = bu * cv - bv * cu
        c2 = cu * av - cv * au
        c3 = au * bv - av * bu
        if _same_sign(mu_max, c1) and _same_sign(mu_max, c2) and _same_sign(mu_max, c3):
            s = c1 + c2 + c3
            l1, l2, l3 = c1 / s, c2 / s, c3 / s
            return (
                l1,
                l2,
                l3,
                l1 * ax + l2 * b[0] + l3 * c[0],
                l1 * ay + l2 * b[1] + l3 * c[1],
                l1 * az + l2 * b[2] + l3 * c[2],
            )
    # Outside (or degenerate): the nearest of the candidate edges.
    best = np.inf
    r1 = r2 = r3 = 0.0
    x = y = z = 0.0
    if not _same_sign(mu_max, c1):  # edge b c, opposite a
        la, lb, px, py, pz = _s1d(b, c)
        d2 = px * px + py * py + pz * pz
        if d2 < best:
            best = d2
            r1, r2, r3, x, y, z = 0.0, la, lb, px, py, pz
    if not _same_sign(mu_max, c2):  # edge c a, opposite b
        la, lb, px, py, pz = _s1d(c, a)
        d2 = px * px + py * py + pz * pz
        if d2 < best:
            best = d2
            r1, r2, r3, x, y, z = lb, 0.0, la, px, py, pz
    if not _same_sign(mu_max, c3):  # edge a b, opposite c
        la, lb, px, py, pz = _s1d(a, b)
        d2 = px * px + py * py + pz * pz
        if d2 < best:
            best = d2
            r1, r2, r3, x, y, z = la, lb, 0.0, px, py, pz
    return r1, r2, r3, x, y, z


@kernel(inline=True)
def _det3(ax, ay, az, bx, by, bz, cx, cy, cz):
    """``a . (b x c)``."""
    return ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)


@kernel(numpy_errors=True, allocates=False)
def _s3d(w0, w1, w2, w3):
    """Nearest point to the origin in tetrahedron ``w0 w1 w2 w3`` (3-tuples): ``(l0, l1, l2, l3, x, y, z)``.

    Montanari et al. 2017, S3D: the barycentric coordinates of the origin are
    ``lambda_r = C_r / det M`` with ``M`` the 4 x 4 matrix of the vertices with a row of
    ones and ``C_r`` the cofactors of that row, i.e. the signed volumes of the
    tetrahedra with vertex ``r`` replaced by the origin, and ``det M = sum C_r``.  If
    every ``C_r`` has the sign of ``det M``, the origin is inside.  Otherwise the
    answer lies on a face opposite a vertex whose ``C_r`` has the wrong sign (all four
    for a flat tetrahedron): the nearest of their :func:`_s2d` answers.
    """
    a0, a1, a2 = w0
    b0, b1, b2 = w1[0] - a0, w1[1] - a1, w1[2] - a2
    c0, c1, c2 = w2[0] - a0, w2[1] - a1, w2[2] - a2
    d0, d1, d2 = w3[0] - a0, w3[1] - a1, w3[2] - a2
    # signed volumes relative to vertex 0 (shifted: better conditioned)
    C1 = _det3(-a0, -a1, -a2, c0, c1, c2, d0, d1, d2)
    C2 = _det3(b0, b1, b2, -a0, -a1, -a2, d0, d1, d2)
    C3 = _det3(b0, b1, b2, c0, c1, c2, -a0, -a1, -a2)
    D = _det3(b0, b1, b2, c0, c1, c2, d0, d1, d2)
    C0 = D - C1 - C2 - C3
    if _same_sign(D, C0) and _same_sign(D, C1) and _same_sign(D, C2) and _same_sign(D, C3):
        l0, l1, l2, l3 = C0 / D, C1 / D, C2 / D, C3 / D
        return (
            l0,
            l1,
            l2,
            l3,
            l0 * w0[0] + l1 * w1[0] + l2 * w2[0] + l3 * w3[0],
            l0 * w0[1] + l1 * w1[1] + l2 * w2[1] + l3 * w3[1],
            l0 * w0[2] + l1 * w1[2] + l2 * w2[2] + l3 * w3[2],
        )
    best = np.inf
    r0 = r1 = r2 = r3 = 0.0
    x = y = z = 0.0
    if not _same_sign(D, C0):
        la, lb, lc, px, py, pz = _s2d(w1, w2, w3)
        dd = px * px + py * py + pz * pz
        if dd < best:
            best = dd
            r0, r1, r2, r3, x, y, z = 0.0, la, lb, lc, px, py, pz
    if not _same_sign(D, C1):
        la, lb, lc, px, py, pz = _s2d(w0, w2, w3)
        dd = px * px + py * py + pz * pz
        if dd < best:
            best = dd
            r0, r1, r2, r3, x, y, z = la, 0.0, lb, lc, px, py, pz
    if not _same_sign(D, C2):
        la, lb, lc, px, py, pz = _s2d(w0, w1, w3)
        dd = px * px + py * py + pz * pz
        if dd < best:
            best = dd
            r0, r1, r2, r3, x, y, z = la, lb, 0.0, lc, px, py, pz
    if not _same_sign(D, C3):
        la, lb, lc, px, py, pz = _s2d(w0, w1, w2)
        dd = px * px + py * py + pz * pz
        if dd < best:
            best = dd
            r0, r1, r2, r3, x, y, z = la, lb, lc, 0.0, px, py, pz
    return r0, r1, r2, r3, x, y, z


# ================================================================================ GJK / EPA
@kernel(inline=True, numpy_errors=True)
def _support_range3d(V, i0, i1, dx, dy, dz):
    """Index ``i`` in ``[i0, i1)`` of the row of ``V`` with the largest ``V[i] . d``:
    the support point ``s_V(d)`` (seed eq. F.12) of one shape of a packed array.

    Ties go to the lowest index; ``i1 > i0 >= 0``.  Rows are indexed as ``np.uint64``,
    which spares numba's negative-index wraparound in the loop (as in
    :func:`polyworld.geometry.gjk._support_range`).
    """
    best = i0
    u = np.uint64(i0)
    hb = V[u, 0] * dx + V[u, 1] * dy + V[u, 2] * dz
    for i in range(i0 + 1, i1):
        u = np.uint64(i)
        h = V[u, 0] * dx + V[u, 1] * dy + V[u, 2] * dz
        if h > hb:
            hb = h
            best = i
    return best


@kernel
def _support(V, dx, dy, dz):
    """Index of a vertex of ``V`` maximising ``v . d``: the support point ``s_V(d)`` (seed eq. F.12)."""
    return _support_range3d(V, 0, V.shape[0], dx, dy, dz)


@kernel(inline=True, numpy_errors=True)
def _scale_range(V, i0, i1):
    """``max(1, max |coordinate|)`` of the rows ``i0 <= i < i1`` of ``V`` (constants.length_scale)."""
    s = 1.0
    for i in range(i0, i1):
        s = max(s, abs(V[i, 0]), abs(V[i, 1]), abs(V[i, 2]))
    return s


@kernel(numpy_errors=True, allocates=False)
def _scale(A, B):
    """``max(1, max |coordinate|)`` of both vertex arrays (constants.length_scale)."""
    return max(_scale_range(A, 0, A.shape[0]), _scale_range(B, 0, B.shape[0]))


@kernel(inline=True, numpy_errors=True)
def _z_point(VA, ia, VB, ib, o0, o1, o2):
    """The point ``(a - o) - (b - o)`` of ``Z`` from vertex ``ia`` of A and ``ib`` of B, local origin ``o``."""
    return (
        (VA[ia, 0] - o0) - (VB[ib, 0] - o0),
        (VA[ia, 1] - o1) - (VB[ib, 1] - o1),
        (VA[ia, 2] - o2) - (VB[ib, 2] - o2),
    )


@kernel(inline=True, numpy_errors=True)
def _gjk3d_simplex(VA, ia0, ia1, VB, ib0, ib1, s):
    """GJK (module docstring, seed Algorithm 23 in 3D) between the hulls of the rows
    ``A = VA[ia0:ia1]`` and ``B = VB[ib0:ib1]`` (world frame, finite, non-empty).

    ``s`` is the length scale ``max(1, max |coordinate|)`` of both shapes
    (:func:`_scale_range`).  Differences are taken about the local origin
    ``o = VA[ia0]``.  The simplex ``V_k`` lives in scalars: slot ``r`` holds the point
    ``w_r`` of ``Z``, the indices ``a_r``, ``b_r`` of the A and B vertices that made it,
    and its barycentric coordinate ``l_r``; the newest point is always the last slot.
    Allocation-free.

    Returns ``(n, |x|^2, iterations, status, a_1..a_4, b_1..b_4, l_1..l_4)`` for the
    final simplex of ``n`` slots.
    """
    o0, o1, o2 = VA[ia0, 0], VA[ia0, 1], VA[ia0, 2]
    eps2 = (REL_EPS * s) ** 2
    # step 1: V_0 = {a_0 - b_0}, a vertex of Z
    w1 = _z_point(VA, ia0, VB, ib0, o0, o1, o2)
    a1, b1, l1 = ia0, ib0, 1.0
    w2 = w3 = w4 = (0.0, 0.0, 0.0)
    a2 = a3 = a4 = b2 = b3 = b4 = 0
    l2 = l3 = l4 = 0.0
    n = 1
    x0, x1, x2 = w1
    xx = x0 * x0 + x1 * x1 + x2 * x2
    status = _MAXITER
    it = 0
    while it < GJK_MAX_ITERS:
        it += 1
        if xx <= eps2:  # x_k = 0 within tolerance: the origin is in Z, they meet
            status = _OVERLAP
            break
        # step 5: z_k = s_Z(-x_k) = s_A(-x_k) - s_B(x_k)  (F.14)
        ia = _support_range3d(VA, ia0, ia1, -x0, -x1, -x2)
        ib = _support_range3d(VB, ib0, ib1, x0, x1, x2)
        z = _z_point(VA, ia, VB, ib, o0, o1, o2)
        # step 4: stop on the duality gap |x|^2 - x.z, where x.z = -h_Z(-x) (F.13)
        if xx - (x0 * z[0] + x1 * z[1] + x2 * z[2]) <= GJK_REL_TOL * xx:
            status = _CONVERGED
            break
        if (
            (a1 == ia and b1 == ib)
            or (n >= 2 and a2 == ia and b2 == ib)
            or (n >= 3 and a3 == ia and b3 == ib)
        ):  # z_k already in V_k: no progress possible
            status = _REPEATED
            break
        # keep V_k (n <= 3 slots) in case round-off makes V_{k+1} no better
        pn = n
        pw1, pa1, pb1, pl1 = w1, a1, b1, l1
        pw2, pa2, pb2, pl2 = w2, a2, b2, l2
        pw3, pa3, pb3, pl3 = w3, a3, b3, l3
        # step 6: V_{k+1} = support set of hull(V_k + z_k), by signed volumes
        if n == 1:
            w2, a2, b2 = z, ia, ib
            l1, l2, y0, y1, y2 = _s1d(w1, w2)
        elif n == 2:
            w3, a3, b3 = z, ia, ib
            l1, l2, l3, y0, y1, y2 = _s2d(w1, w2, w3)
        else:
            w4, a4, b4 = z, ia, ib
            l1, l2, l3, l4, y0, y1, y2 = _s3d(w1, w2, w3, w4)
        n += 1
        # drop the slots with lambda_r = 0, from the last to the first (order kept)
        if n >= 4 and not l4 > 0.0:
            n -= 1
        if n >= 3 and not l3 > 0.0:
            w3, a3, b3, l3 = w4, a4, b4, l4
            n -= 1
        if n >= 2 and not l2 > 0.0:
            w2, a2, b2, l2 = w3, a3, b3, l3
            w3, a3, b3, l3 = w4, a4, b4, l4
            n -= 1
        if not l1 > 0.0:
            w1, a1, b1, l1 = w2, a2, b2, l2
            w2, a2, b2, l2 = w3, a3, b3, l3
            w3, a3, b3, l3 = w4, a4, b4, l4
            n -= 1
        yy = y0 * y0 + y1 * y1 + y2 * y2
        if n == 4:  # the tetrahedron holds the origin
            x0, x1, x2, xx = y0, y1, y2, yy
            status = _OVERLAP
            break
        if yy >= xx:  # no decrease (round-off): restore V_k and stop
            n = pn
            w1, a1, b1, l1 = pw1, pa1, pb1, pl1
            w2, a2, b2, l2 = pw2, pa2, pb2, pl2
            w3, a3, b3, l3 = pw3, pa3, pb3, pl3
            status = _REPEATED
            break
        x0, x1, x2, xx = y0, y1, y2, yy
    if status == _MAXITER and xx <= eps2:
        status = _OVERLAP
    return n, xx, it, status, a1, a2, a3, a4, b1, b2, b3, b4, l1, l2, l3, l4


@kernel(inline=True, numpy_errors=True)
def _witness_range(V, o0, o1, o2, n, i1, i2, i3, i4, l1, l2, l3, l4):
    """``o + sum_r l_r (V[i_r] - o)`` over the first ``n`` slots: a witness point in the world frame."""
    px = l1 * (V[i1, 0] - o0)
    py = l1 * (V[i1, 1] - o1)
    pz = l1 * (V[i1, 2] - o2)
    if n >= 2:
        px += l2 * (V[i2, 0] - o0)
        py += l2 * (V[i2, 1] - o1)
        pz += l2 * (V[i2, 2] - o2)
    if n >= 3:
        px += l3 * (V[i3, 0] - o0)
        py += l3 * (V[i3, 1] - o1)
        pz += l3 * (V[i3, 2] - o2)
    if n >= 4:
        px += l4 * (V[i4, 0] - o0)
        py += l4 * (V[i4, 1] - o1)
        pz += l4 * (V[i4, 2] - o2)
    return px + o0, py + o1, pz + o2


@kernel(numpy_errors=True, allocates=False)
def _gjk3d_range(VA, ia0, ia1, VB, ib0, ib1, s):
    """GJK distance between the hulls of the rows ``VA[ia0:ia1]`` and ``VB[ib0:ib1]``
    (world frame), with the length scale ``s`` of both (:func:`_gjk3d_simplex`).

    Returns ``(dist, ax, ay, az, bx, by, bz, iterations, status_code)`` with the
    witness points in the world frame; ``dist = 0`` exactly when the status is
    ``_OVERLAP`` (the shapes meet).  Allocation-free.
    """
    n, xx, it, status, a1, a2, a3, a4, b1, b2, b3, b4, l1, l2, l3, l4 = _gjk3d_simplex(VA, ia0, ia1, VB, ib0, ib1, s)
    o0, o1, o2 = VA[ia0, 0], VA[ia0, 1], VA[ia0, 2]
    ax, ay, az = _witness_range(VA, o0, o1, o2, n, a1, a2, a3, a4, l1, l2, l3, l4)
    bx, by, bz = _witness_range(VB, o0, o1, o2, n, b1, b2, b3, b4, l1, l2, l3, l4)
    d = 0.0 if status == _OVERLAP else math.sqrt(xx)
    return d, ax, ay, az, bx, by, bz, it, status


@kernel(numpy_errors=True, allocates=False)
def _gjk3d_distance_range(VA, ia0, ia1, VB, ib0, ib1, s):
    """:func:`_gjk3d_range` without the witness points: ``(dist, status_code)``, the
    same distance bit for bit.  The kernel the batched queries of :mod:`polyworld.geometry.batch`
    call per pair (the witness points are 8% of the time per pair)."""
    r = _gjk3d_simplex(VA, ia0, ia1, VB, ib0, ib1, s)
    return (0.0 if r[3] == _OVERLAP else math.sqrt(r[1])), r[3]


@kernel(numpy_errors=True, allocates=False)
def _gjk3d(A, B):
    """GJK distance between the convex hulls of world-frame vertex arrays ``A`` (n, 3) and ``B`` (m, 3).

    Returns ``(dist, ax, ay, az, bx, by, bz, iterations, status_code)`` with the
    witness points in the world frame; ``dist = 0`` when they meet.  Allocation-free.
    """
    return _gjk3d_range(A, 0, A.shape[0], B, 0, B.shape[0], _scale(A, B))


@kernel
def _witness(As, Bs, IA, IB, lam, n):
    """``a = sum lambda_i a_i``, ``b = sum lambda_i b_i`` (shifted frame)."""
    ax = ay = az = bx = by = bz = 0.0
    for i in range(n):
        l = lam[i]
        ax += l * As[IA[i], 0]
        ay += l * As[IA[i], 1]
        az += l * As[IA[i], 2]
        bx += l * Bs[IB[i], 0]
        by += l * Bs[IB[i], 1]
        bz += l * Bs[IB[i], 2]
    return ax, ay, az, bx, by, bz


@kernel
def _to_local(A, B):
    """Copies of ``A`` and ``B`` shifted so that ``A[0]`` is the origin (round-off at large
    coordinates), the shift ``(o0, o1, o2)`` and the length scale of both."""
    o0, o1, o2 = A[0, 0], A[0, 1], A[0, 2]
    s = _scale(A, B)
    As = A.copy()
    Bs = B.copy()
    for i in range(As.shape[0]):
        As[i, 0] -= o0
        As[i, 1] -= o1
        As[i, 2] -= o2
    for i in range(Bs.shape[0]):
        Bs[i, 0] -= o0
        Bs[i, 1] -= o1
        Bs[i, 2] -= o2
    return As, Bs, o0, o1, o2, s


@kernel(inline=True)
def _row(P, i):
    """Row ``i`` of an (m, 3) array as a 3-tuple."""
    return (P[i, 0], P[i, 1], P[i, 2])


@kernel
def _epa3d(As, Bs, s, W, IA, IB, lam, n):
    """Penetration depth of shifted ``As``, ``Bs`` from GJK's final simplex ``W[:n]`` (weights ``lam``) (EPA).

    See the module docstring (van den Bergen 2001, 2003).  Returns
    ``(depth, ax, ay, az, bx, by, bz, nx, ny, nz, iterations, status_code)`` in the
    shifted frame, with ``(nx, ny, nz)`` the unit normal of the nearest face of ``Z``:
    translating B by ``depth * n`` separates the shapes.  A flat ``Z`` (degenerate
    input) gives depth 0 and a zero normal.
    """
    tol = HULL_REL_EPS * s
    cap = n + 14 + EPA_MAX_ITERS + 1
    P = np.zeros((cap, 3))
    PA = np.zeros(cap, dtype=np.int64)
    PB = np.zeros(cap, dtype=np.int64)
    for i in range(n):
        for r in range(3):
            P[i, r] = W[i, r]
        PA[i] = IA[i]
        PB[i] = IB[i]
    m = n
    # Grow the simplex: support points of Z along the 6 axes and the 8 diagonals.
    for k in range(14):
        if k < 6:
            dx = dy = dz = 0.0
            sg = 1.0 if k % 2 == 0 else -1.0
            if k // 2 == 0:
                dx = sg
            elif k // 2 == 1:
                dy = sg
            else:
                dz = sg
        else:
            q = k - 6
            dx = 1.0 if q & 1 else -1.0
            dy = 1.0 if q & 2 else -1.0
            dz = 1.0 if q & 4 else -1.0
        ia = _support(As, dx, dy, dz)
        ib = _support(Bs, -dx, -dy, -dz)
        for r in range(3):
            P[m, r] = As[ia, r] - Bs[ib, r]
        PA[m] = ia
        PB[m] = ib
        m += 1
    fcap = 2 * cap + 8
    F = np.empty((fcap, 3), dtype=np.int64)
    N = np.empty((fcap, 4))
    vis = np.zeros(fcap, dtype=np.bool_)
    hor = np.empty((3 * fcap, 2), dtype=np.int64)
    i0, i1, i2, i3, code = _initial_tetrahedron(P, m, tol)
    if code != _HULL_OK:  # Z is flat (degenerate input arrays): the depth is zero, GJK's witnesses stand
        ax, ay, az, bx, by, bz = _witness(As, Bs, IA, IB, lam, n)
        return 0.0, ax, ay, az, bx, by, bz, 0.0, 0.0, 0.0, 0, _CONVERGED
    nf = _hull_start(P, i0, i1, i2, i3, F, N)
    for p in range(m):
        if p == i0 or p == i1 or p == i2 or p == i3:
            continue
        nf, _ = _hull_add(P, p, F, N, nf, tol, vis, hor)
    status = _MAXITER
    it = 0
    fb = 0
    while True:
        # the face nearest the origin (largest-magnitude normals only: skip slivers)
        fb = -1
        dbest = np.inf
        for f in range(nf):
            if N[f, 0] == 0.0 and N[f, 1] == 0.0 and N[f, 2] == 0.0:
                continue
            if N[f, 3] < dbest:
                dbest = N[f, 3]
                fb = f
        if it >= EPA_MAX_ITERS:
            status = _MAXITER
            break
        it += 1
        nx, ny, nz = N[fb, 0], N[fb, 1], N[fb, 2]
        ia = _support(As, nx, ny, nz)
        ib = _support(Bs, -nx, -ny, -nz)
        w0, w1, w2 = As[ia, 0] - Bs[ib, 0], As[ia, 1] - Bs[ib, 1], As[ia, 2] - Bs[ib, 2]
        if nx * w0 + ny * w1 + nz * w2 - dbest <= EPA_REL_TOL * s:
            status = _CONVERGED
            break
        repeated = False
        for i in range(m):
            if PA[i] == ia and PB[i] == ib:
                repeated = True
                break
        if repeated or m >= cap:
            status = _REPEATED
            break
        P[m, 0], P[m, 1], P[m, 2] = w0, w1, w2
        PA[m] = ia
        PB[m] = ib
        nf2, added = _hull_add(P, m, F, N, nf, tol, vis, hor)
        if not added:
            status = _REPEATED
            break
        if nf2 < 0:  # cannot happen for a valid polytope; keep the last answer
            status = _MAXITER
            break
        nf = nf2
        m += 1
    d = N[fb, 3]
    # The witness: the point of the polytope's boundary nearest the origin, ``p = d n``.
    # It lies in the nearest facet of Z, but that facet may be split into coplanar
    # triangles and ``p`` in a neighbour of ``fb``: take the triangle nearest the origin.
    la, lb, lc, px, py, pz = _s2d(_row(P, F[fb, 0]), _row(P, F[fb, 1]), _row(P, F[fb, 2]))
    dd = px * px + py * py + pz * pz
    for f in range(nf):
        if N[f, 3] > d + tol or (N[f, 0] == 0.0 and N[f, 1] == 0.0 and N[f, 2] == 0.0):
            continue
        qa, qb, qc, qx, qy, qz = _s2d(_row(P, F[f, 0]), _row(P, F[f, 1]), _row(P, F[f, 2]))
        q2 = qx * qx + qy * qy + qz * qz
        if q2 < dd:
            dd = q2
            fb = f
            la, lb, lc = qa, qb, qc
    ax = la * As[PA[F[fb, 0]], 0] + lb * As[PA[F[fb, 1]], 0] + lc * As[PA[F[fb, 2]], 0]
    ay = la * As[PA[F[fb, 0]], 1] + lb * As[PA[F[fb, 1]], 1] + lc * As[PA[F[fb, 2]], 1]
    az = la * As[PA[F[fb, 0]], 2] + lb * As[PA[F[fb, 1]], 2] + lc * As[PA[F[fb, 2]], 2]
    bx = la * Bs[PB[F[fb, 0]], 0] + lb * Bs[PB[F[fb, 1]], 0] + lc * Bs[PB[F[fb, 2]], 0]
    by = la * Bs[PB[F[fb, 0]], 1] + lb * Bs[PB[F[fb, 1]], 1] + lc * Bs[PB[F[fb, 2]], 1]
    bz = la * Bs[PB[F[fb, 0]], 2] + lb * Bs[PB[F[fb, 1]], 2] + lc * Bs[PB[F[fb, 2]], 2]
    return d, ax, ay, az, bx, by, bz, N[fb, 0], N[fb, 1], N[fb, 2], it, status


@kernel
def _signed3d(A, B):
    """Signed distance of world-frame vertex arrays: GJK, then EPA when they meet.

    Returns ``(sd, ax, ay, az, bx, by, bz, nx, ny, nz, iterations, status_code)`` in
    the world frame: ``sd > 0`` separated (normal ``(b - a) / sd``), ``sd <= 0`` overlap
    with depth ``-sd`` (normal of the nearest face of ``Z``, ``a - b = -sd n``).
    """
    As, Bs, o0, o1, o2, s = _to_local(A, B)
    # GJK on the shifted copies (their local origin As[0] is 0: the same points of Z)
    n, xx, it, status, a1, a2, a3, a4, b1, b2, b3, b4, l1, l2, l3, l4 = _gjk3d_simplex(
        As, 0, As.shape[0], Bs, 0, Bs.shape[0], s
    )
    IA = np.array([a1, a2, a3, a4], dtype=np.int64)
    IB = np.array([b1, b2, b3, b4], dtype=np.int64)
    lam = np.array([l1, l2, l3, l4])
    W = np.empty((4, 3))
    for i in range(4):
        for r in range(3):
            W[i, r] = As[IA[i], r] - Bs[IB[i], r]
    if status != _OVERLAP:
        ax, ay, az, bx, by, bz = _witness(As, Bs, IA, IB, lam, n)
        d = math.sqrt(xx)
        nx, ny, nz = (bx - ax) / d, (by - ay) / d, (bz - az) / d
        return d, ax + o0, ay + o1, az + o2, bx + o0, by + o1, bz + o2, nx, ny, nz, it, status
    depth, ax, ay, az, bx, by, bz, nx, ny, nz, it2, st2 = _epa3d(As, Bs, s, W, IA, IB, lam, n)
    sd = -depth if depth > 0.0 else 0.0
    st = _OVERLAP if st2 != _MAXITER else _MAXITER
    return sd, ax + o0, ay + o1, az + o2, bx + o0, by + o1, bz + o2, nx, ny, nz, it + it2, st


# ============================================================================= Polyhedron
def _as_points(points, name: str = "points") -> np.ndarray:
    P = as_points(points, name, ncols=(3,))
    if P.shape[0] < 4:
        raise GeometryError(
            f"{name} has {P.shape[0]} rows: a polyhedron needs at least 4 points that are not coplanar"
        )
    return P


def _hull(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hull vertices (rows of ``P``, extreme points only) and outward triangles indexing them."""
    s = length_scale(P)
    tol = HULL_REL_EPS * s
    o = 0.5 * (P.min(axis=0) + P.max(axis=0))
    Q = P - o
    idx = np.arange(P.shape[0])
    for _ in range(3):
        F, code = _hull3d(np.ascontiguousarray(Q[idx]), tol)
        if code == _HULL_COINCIDENT:
            raise GeometryError(f"all {P.shape[0]} points coincide (within {tol:.3g}): the polyhedron has zero volume")
        if code == _HULL_COLLINEAR:
            raise GeometryError(f"the {P.shape[0]} points are collinear (within {tol:.3g}): the polyhedron has zero volume")
        if code == _HULL_COPLANAR:
            raise GeometryError(f"the {P.shape[0]} points are coplanar (within {tol:.3g}): the polyhedron has zero volume")
        if code != _HULL_OK:  # pragma: no cover - the incremental hull cannot run out of room on valid input
            raise GeometryError("the convex hull construction failed (inconsistent visibility under round-off)")
        used = np.unique(F)
        # A used point whose triangles lie in fewer than three distinct face planes
        # sits inside a face or an edge (coplanar input, e.g. face centres of a
        # cube): it is no vertex.
        _, label = _merge_planes(Q[idx], F, tol)
        inc = np.unique(np.column_stack([F.ravel(), np.repeat(label, 3)]), axis=0)
        nplanes = np.bincount(inc[:, 0], minlength=idx.size)
        extreme = used[nplanes[used] >= 3]
        if extreme.size == used.size:
            remap = -np.ones(idx.size, dtype=np.int64)
            remap[used] = np.arange(used.size)
            return P[idx[used]], remap[F]
        idx = idx[extreme]
    raise GeometryError("the convex hull construction did not settle on its extreme points")  # pragma: no cover


def _twins(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each directed edge ``r`` (row ``e * f_count + f``: edge ``e`` of face ``f``), the face across it.

    Returns ``(face, across)`` arrays of length ``3 f``; in a closed outward-oriented
    mesh every directed edge ``(u, v)`` has exactly one twin ``(v, u)``.
    """
    nf = F.shape[0]
    U = np.concatenate([F[:, 0], F[:, 1], F[:, 2]])
    V = np.concatenate([F[:, 1], F[:, 2], F[:, 0]])
    face = np.tile(np.arange(nf), 3)
    m = int(max(U.max(), V.max())) + 1
    key = U * m + V
    order = np.argsort(key)
    pos = np.searchsorted(key[order], V * m + U)
    across = face[order[np.minimum(pos, key.size - 1)]]
    return face, across


def _merge_planes(V: np.ndarray, F: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Group coplanar triangles: rows ``(nx, ny, nz, c)`` of the distinct face planes and the plane of each triangle.

    Two triangles sharing an edge lie in one plane when each one's third vertex is
    within ``tol`` of the other's plane and their normals point the same way; the
    planes are the connected groups of such pairs (a facet of a convex polytope is a
    convex polygon, so its triangles are connected).  A plane's normal is the
    area-weighted mean of its triangles' normals and ``c`` the mean of ``n . v`` over
    their vertices.
    """
    T = V[F]
    Nn = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    area2 = np.linalg.norm(Nn, axis=1)
    Nu = Nn / np.where(area2 > 0, area2, 1.0)[:, None]
    cu = np.einsum("ij,ij->i", Nu, T[:, 0])
    face, across = _twins(F)
    f, g = face, across
    # the third vertex of g (opposite the shared edge) against f's plane, and back
    dist_g = np.abs(np.einsum("fkj,fj->fk", T[g], Nu[f]) - cu[f][:, None]).max(axis=1)
    dist_f = np.abs(np.einsum("fkj,fj->fk", T[f], Nu[g]) - cu[g][:, None]).max(axis=1)
    same = (dist_g <= tol) & (dist_f <= tol) & (np.einsum("ij,ij->i", Nu[f], Nu[g]) > 0) & (f < g)
    # union-find over the coplanar pairs
    parent = np.arange(F.shape[0])

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in zip(f[same].tolist(), g[same].tolist()):
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([root(i) for i in range(F.shape[0])], dtype=np.int64)
    _, label = np.unique(roots, return_inverse=True)
    k = int(label.max()) + 1
    Nm = np.zeros((k, 3))
    np.add.at(Nm, label, Nn)
    Nm /= np.linalg.norm(Nm, axis=1)[:, None]
    csum = np.zeros(k)
    np.add.at(csum, label, np.einsum("fkj,fj->f", T, Nm[label]) / 3.0)
    cnt = np.bincount(label, minlength=k)
    return np.column_stack([Nm, csum / cnt]), label.astype(np.int64)


class Polyhedron(VertexShape):
    """A convex polyhedron in 3D: the convex hull of the given points.

    Parameters
    ----------
    points : array_like, shape (k, 3)
        Any points, k >= 4, not all coplanar.  Repeated points and points inside the
        hull or on its faces and edges (within ``HULL_REL_EPS * s``, with ``s`` the
        coordinate scale of :func:`polyworld.constants.length_scale`) are dropped:
        ``vertices`` holds the extreme points only, in input order.

    Raises
    ------
    GeometryError
        For a wrong shape, fewer than 4 points, non-finite coordinates (naming the
        rows), or points that are coincident, collinear or coplanar (zero volume).

    Notes
    -----
    The hull is built incrementally (a first tetrahedron of extreme points, then each
    point in turn replaces the faces it sees by a cone to their horizon; O'Rourke
    1998, section 4.3).  Points that lie on the hull but are no vertex of it (a face
    centre, an edge midpoint) are found afterwards -- they lie on fewer than three
    distinct face planes -- and the hull is rebuilt without them.  The polyhedron is a
    closed set and immutable.

    Attributes are all in the frame of the points.  ``faces`` are triangles
    counter-clockwise seen from outside (outward normals by the right-hand rule);
    coplanar triangles are kept separate there and merged in ``halfspaces``.

    Examples
    --------
    A unit cube given with its face centres: only the 8 corners are vertices.

    >>> corners = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    >>> centres = [(0.5, 0.5, 0), (0.5, 0.5, 1), (0, 0.5, 0.5), (1, 0.5, 0.5)]
    >>> P = Polyhedron(centres + corners)
    >>> len(P.vertices), len(P.faces), len(P.halfspaces), len(P.edges)
    (8, 12, 6, 12)
    >>> round(P.volume, 12), P.centroid.round(12).tolist()
    (1.0, [0.5, 0.5, 0.5])
    >>> P.contains((1, 0.5, 0.5)), P.contains((1.1, 0.5, 0.5))
    (True, False)
    >>> Polyhedron([(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)])
    Traceback (most recent call last):
    ...
    polyworld.errors.GeometryError: the 4 points are coplanar (within 1e-10): the polyhedron has zero volume
    """

    __slots__ = ("_v", "_vk", "_f", "_fn", "_fc", "_h", "_e", "_volume", "_centroid", "__weakref__")

    def __init__(self, points):
        P = _as_points(points)
        V, F = _hull(P)
        self._init_clean(V, F)

    # ------------------------------------------------------------------ internals
    def _init_clean(self, V: np.ndarray, F: np.ndarray) -> None:
        V = np.ascontiguousarray(V, dtype=np.float64)
        F = np.ascontiguousarray(F, dtype=np.int64)
        o = 0.5 * (V.min(axis=0) + V.max(axis=0))
        Q = V - o
        tol = HULL_REL_EPS * length_scale(V)
        T = Q[F]
        Nn = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
        fn = Nn / np.linalg.norm(Nn, axis=1)[:, None]
        fc = np.einsum("ij,ij->i", fn, V[F[:, 0]])
        planes, label = _merge_planes(Q, F, tol)
        H = planes.copy()
        H[:, 3] += H[:, :3] @ o
        # Edges: boundaries between triangles of different planes (each undirected once).
        E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
        face, across = _twins(F)
        keep = (E[:, 0] < E[:, 1]) & (label[face] != label[across])
        Ea = E[keep]
        Ea = Ea[np.lexsort((Ea[:, 1], Ea[:, 0]))]
        vol6 = np.einsum("ij,ij->i", T[:, 0], np.cross(T[:, 1], T[:, 2]))
        volume = float(vol6.sum()) / 6.0
        centroid = (vol6[:, None] * T.sum(axis=1)).sum(axis=0) / (4.0 * vol6.sum()) + o
        for a in (V, F, fn, fc, H, centroid):
            a.setflags(write=False)
        Ea = np.ascontiguousarray(Ea, dtype=np.int64)
        Ea.setflags(write=False)
        self._v, self._f, self._fn, self._fc, self._h, self._e = V, F, fn, fc, H, Ea
        # A private writable copy for the kernels: numba types a read-only array
        # argument on a slow path, at every call; nothing ever writes to it.
        self._vk = np.array(V, dtype=np.float64, order="C")
        self._volume, self._centroid = volume, centroid

    @classmethod
    def _from_clean(cls, V: np.ndarray, F: np.ndarray) -> Polyhedron:
        """Wrap hull vertices and outward triangles that are already valid."""
        P = cls.__new__(cls)
        P._init_clean(V, F)
        return P

    def __getstate__(self):
        return {"vertices": np.array(self._v), "faces": np.array(self._f)}

    def __setstate__(self, state):
        self._init_clean(np.asarray(state["vertices"], dtype=np.float64), np.asarray(state["faces"], dtype=np.int64))

    # ------------------------------------------------------------------ properties
    vertices = readonly("_v", np.ndarray, "Hull vertices (extreme points only), shape (k, 3), read-only.")
    faces = readonly("_f", np.ndarray, "Triangles ``(i, j, k)`` into ``vertices``, shape (f, 3), counter-clockwise seen from outside.")
    face_normals = readonly(
        "_fn", np.ndarray, "Unit outward normal of each triangle of ``faces``, shape (f, 3): ``(v_j - v_i) x (v_k - v_i)`` normalised."
    )

    face_offsets = readonly(
        "_fc", np.ndarray, "``c_f = n_f . v_i`` of each triangle, shape (f,): its points satisfy ``n_f . x - c_f = 0``."
    )

    @property
    def halfspaces(self) -> np.ndarray:
        """Distinct face planes (coplanar triangles merged), rows ``(nx, ny, nz, c)``, shape (h, 4).

        ``(nx, ny, nz)`` is the unit outward normal; a point is inside when
        ``n . x - c <= 0`` for every row.
        """
        return self._h

    edges = readonly("_e", np.ndarray, "Edges ``(i, j)``, ``i < j``, between distinct face planes, shape (e, 2).")
    volume = readonly(
        "_volume", float, "Volume: ``sum det(v_i, v_j, v_k) / 6`` over the faces (divergence theorem), about a local origin."
    )

    centroid = readonly("_centroid", np.ndarray, "Centroid of the solid, shape (3,): volume-weighted centroids of the cone tetrahedra.")

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounding box ``(lower, upper)``, each shape (3,)."""
        return self._v.min(axis=0), self._v.max(axis=0)

    @property
    def radius(self) -> float:
        """Largest distance of a vertex from the local origin."""
        return float(np.max(np.linalg.norm(self._v, axis=1)))

    def __len__(self) -> int:
        return self._v.shape[0]

    # ------------------------------------------------------------------ constructors
    @classmethod
    def box(cls, sx: float, sy: float, sz: float, center=(0.0, 0.0, 0.0)) -> Polyhedron:
        """An axis-aligned box with side lengths ``sx``, ``sy``, ``sz`` centred at ``center``.

        Examples
        --------
        >>> B = Polyhedron.box(2, 1, 1)
        >>> B.volume, B.bounds[1].tolist()
        (2.0, [1.0, 0.5, 0.5])
        """
        for name, v in (("sx", sx), ("sy", sy), ("sz", sz)):
            if not (isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v) and v > 0):
                raise GeometryError(f"{name} (current value: {v!r}) must be positive and finite")
        c = _as_vector(center, "center")
        h = 0.5 * np.array([sx, sy, sz], dtype=np.float64)
        pts = np.array([(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64) * h + c
        return cls(pts)

    @classmethod
    def tetrahedron(cls, edge: float = 1.0, center=(0.0, 0.0, 0.0)) -> Polyhedron:
        """A regular tetrahedron with the given edge length and centroid ``center``.

        Its vertices are ``edge / (2 sqrt 2) * (1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)``.

        Examples
        --------
        >>> round(Polyhedron.tetrahedron(1.0).volume, 12) == round(1 / (6 * 2 ** 0.5), 12)
        True
        """
        if not (isinstance(edge, (int, float, np.floating, np.integer)) and math.isfinite(edge) and edge > 0):
            raise GeometryError(f"edge (current value: {edge!r}) must be positive and finite")
        c = _as_vector(center, "center")
        T = np.array([(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)], dtype=np.float64)
        return cls(T * (edge / (2.0 * math.sqrt(2.0))) + c)

    # ------------------------------------------------------------------ queries
    def contains(self, point) -> bool | np.ndarray:
        """Whether ``point`` lies in the closed polyhedron (boundary included).

        ``point`` is one point ``(x, y, z)`` (returns bool) or an array (k, 3)
        (returns a bool array).  A point within ``HULL_REL_EPS * s`` of the boundary
        counts as inside (the hull itself is only exact to that tolerance).
        """
        p = np.asarray(point, dtype=np.float64)
        single = p.ndim == 1
        if p.shape[-1:] != (3,) or p.ndim > 2:
            raise GeometryError(f"point must have shape (3,) or (k, 3), got shape {p.shape}")
        Pt = p.reshape(-1, 3)
        if not np.all(np.isfinite(Pt)):
            raise GeometryError(f"point (current value: {point!r}) must be finite")
        tol = HULL_REL_EPS * length_scale(self._v, Pt)
        o = self._v[0]
        H = self._h
        c = H[:, 3] - H[:, :3] @ o
        inside = np.all((Pt - o) @ H[:, :3].T - c <= tol, axis=1)
        return bool(inside[0]) if single else inside

    def transformed(self, rotation=None, translation=None) -> Polyhedron:
        """The polyhedron moved rigidly: ``R v + t`` for each vertex.

        Parameters
        ----------
        rotation : array_like (3, 3), optional
            A proper rotation matrix (orthonormal within ``ROTATION_TOL``, det +1);
            identity when None.
        translation : array_like (3,), optional
            Zero when None.

        Examples
        --------
        >>> Rz = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
        >>> Polyhedron.box(2, 1, 1).transformed(Rz, (0, 0, 5)).bounds[1].tolist()
        [0.5, 1.0, 5.5]
        """
        R = np.eye(3) if rotation is None else _as_rotation(rotation)
        t = np.zeros(3) if translation is None else _as_vector(translation, "translation")
        return Polyhedron._from_clean(self._v @ R.T + t, self._f)

    # ------------------------------------------------------------------ dunder
    def __repr__(self) -> str:
        return f"Polyhedron(<{len(self._v)} vertices, {len(self._h)} faces, volume {self._volume:.6g}>)"



def as_polyhedron(shape, name: str = "shape") -> Polyhedron:
    """Return ``shape`` as a :class:`Polyhedron` (a Polyhedron passes through; point arrays are hulled)."""
    return coerce(Polyhedron, shape, name)


def _as_vector(v, name: str) -> np.ndarray:
    return as_vector3(v, name, "be three numbers (x, y, z)", "be three numbers (x, y, z)")


def _as_rotation(R, name: str = "rotation") -> np.ndarray:
    try:
        M = np.array(R, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"{name} (current value: {R!r}) must be a 3 x 3 rotation matrix") from exc
    if M.shape != (3, 3):
        raise GeometryError(f"{name} must be a 3 x 3 rotation matrix, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise GeometryError(f"{name} (current value: {M.tolist()}) must be finite")
    err = float(np.max(np.abs(M.T @ M - np.eye(3))))
    if err > ROTATION_TOL:
        raise GeometryError(
            f"{name} (current value: {M.tolist()}) must be orthonormal: max |R^T R - I| is {err:.3g}, "
            f"allowed {ROTATION_TOL:g}"
        )
    det = float(np.linalg.det(M))
    if det < 0:
        raise GeometryError(f"{name} (current value: {M.tolist()}) has determinant {det:.6g}: a reflection, not a rotation")
    return M


def _as_pose3d(pose) -> tuple[np.ndarray, np.ndarray] | None:
    """Validate a 3D pose: None, or a pair ``(R, t)`` of a rotation matrix and a translation."""
    if pose is None:
        return None
    if not isinstance(pose, (tuple, list)) or len(pose) != 2:
        raise GeometryError(
            f"pose (current value: {pose!r}) must be None or a pair (R, t) of a 3 x 3 rotation matrix and a 3-vector"
        )
    return _as_rotation(pose[0], "pose rotation R"), _as_vector(pose[1], "pose translation t")


def _world_arrays(A, B, pose) -> tuple[np.ndarray, np.ndarray]:
    """World-frame vertex arrays of A (placed by ``pose``) and B for the kernels: the
    polyhedra's private writable arrays, so that a call without a pose copies nothing
    (the kernels are compiled for writable C arrays only)."""
    PA = A if type(A) is Polyhedron else as_polyhedron(A, "A")
    PB = B if type(B) is Polyhedron else as_polyhedron(B, "B")
    if pose is None:
        return PA._vk, PB._vk
    R, t = _as_pose3d(pose)
    return np.ascontiguousarray(PA._vk @ R.T + t), PB._vk


# ================================================================================ public
def distance3d(A, B, pose=None) -> float:
    """Euclidean distance between convex polyhedra A and B by GJK (seed F.5); 0 when they meet.

    Parameters
    ----------
    A, B : Polyhedron or array_like (k, 3)
        Point arrays are taken as the convex hull of their points.
    pose : None or (R, t)
        Places A: its vertices become ``R v + t`` (R a proper 3 x 3 rotation, t a
        3-vector).  B stays in the world frame.

    Returns
    -------
    float
        ``min |a - b|``, exact to round-off when GJK stops on a repeated support point
        and to about ``1e-6`` relative otherwise (``GJK_REL_TOL``).

    See Also
    --------
    closest_points3d : the witness points too.
    signed_distance3d : negative when they overlap (penetration depth).

    Examples
    --------
    Two unit cubes 2 apart along x (centre to centre) leave a gap of 1:

    >>> C = Polyhedron.box(1, 1, 1)
    >>> distance3d(C, C, pose=(np.eye(3), (2, 0, 0)))
    1.0

    A cube and a tetrahedron whose nearest vertex is 1.5 beyond the cube's face:

    >>> T = Polyhedron([(2, 0, 0), (3, 0, 0), (2, 1, 0), (2, 0, 1)])
    >>> round(distance3d(C, T), 12)
    1.5
    """
    VA, VB = _world_arrays(A, B, pose)
    return float(_gjk3d(VA, VB)[0])


def closest_points3d(A, B, pose=None) -> DistanceResult:
    """Closest points of convex polyhedra A and B by GJK (seed F.5), in the world frame.

    Parameters are those of :func:`distance3d`.

    Returns
    -------
    DistanceResult
        ``distance = |point_b - point_a|`` (0 when they meet, then both points are one
        common point); ``normal = (point_b - point_a) / distance`` is the unit vector
        from A towards B, the zero vector when they meet; ``status``
        ``Status.OVERLAP`` when they meet.

    Examples
    --------
    >>> C = Polyhedron.box(1, 1, 1)
    >>> r = closest_points3d(C, C.transformed(translation=(2, 0.5, 0)))
    >>> r.distance, float(r.point_a[0]), float(r.point_b[0]), r.normal.tolist()
    (1.0, 0.5, 1.5, [1.0, 0.0, 0.0])
    """
    VA, VB = _world_arrays(A, B, pose)
    d, ax, ay, az, bx, by, bz, it, st = _gjk3d(VA, VB)
    pa = np.array([ax, ay, az])
    pb = np.array([bx, by, bz])
    nrm = (pb - pa) / d if d > 0.0 else np.zeros(3)
    return DistanceResult(float(d), pa, pb, nrm + 0.0, int(it), _STATUS[int(st)])


def signed_distance3d(A, B, pose=None) -> DistanceResult:
    """Signed distance of convex polyhedra A and B: GJK when apart, EPA depth when they overlap.

    Parameters are those of :func:`distance3d`.

    Returns
    -------
    DistanceResult
        Separated: as :func:`closest_points3d`.  Overlapping (``status``
        ``Status.OVERLAP``, or ``Status.MAX_ITERATIONS`` if EPA hit its cap):
        ``distance = -depth <= 0`` with ``depth`` the length of the shortest
        translation of B that separates the shapes, ``normal`` its unit direction
        (from A towards B: translate B by ``depth * normal``), ``point_b`` the point of
        B's surface deepest in A and ``point_a`` on A's surface, with
        ``point_a - point_b = depth * normal``.  Touching shapes give 0 and the
        contact normal.

    Examples
    --------
    Unit cubes overlapping by 0.25 along x:

    >>> C = Polyhedron.box(1, 1, 1)
    >>> r = signed_distance3d(C, C, pose=(np.eye(3), (-0.75, 0, 0)))
    >>> round(r.distance, 12), r.normal.round(12).tolist(), r.status.name
    (-0.25, [1.0, 0.0, 0.0], 'OVERLAP')
    """
    VA, VB = _world_arrays(A, B, pose)
    sd, ax, ay, az, bx, by, bz, nx, ny, nz, it, st = _signed3d(VA, VB)
    return DistanceResult(
        float(sd) + 0.0, np.array([ax, ay, az]), np.array([bx, by, bz]), np.array([nx, ny, nz]) + 0.0, int(it), _STATUS[int(st)]
    )
