"""Robot motion between steps: dynamics and continuous collision by conservative advancement.

Dynamics
--------
Actions are normalized to ``[-1, 1]``.  Two models map them to a body-frame velocity
held constant over one step of length ``dt``:

* holonomic: ``a = (a_x, a_y, a_w) -> (v_x, v_y, w) = (a_x v_max, a_y v_max, a_w w_max)``;
* unicycle:  ``a = (a_v, a_w)      -> (v_x, v_y, w) = (a_v v_max, 0, a_w w_max)``.

The step's displacement uses the midpoint heading (a second-order rule):
``dtheta = w dt`` and ``dp = Rot(theta + dtheta / 2) (v_x, v_y) dt``.  Between the
two end poses the robot follows the straight line in ``(x, y, theta)``,
``q(t) = q0 + t (dp, dtheta)`` for ``t`` in ``[0, 1]``, and that path is what is
checked for collision.

Conservative advancement
------------------------
Mirtich, "Impulse-based dynamic simulation of rigid body systems", PhD thesis,
Berkeley 1996, ch. 2; Tang, Kim & Manocha, "C2A: controlled conservative advancement
for continuous collision detection of polygonal models", ICRA 2009.

Let ``A(t)`` be a convex part of the robot at ``q(t)`` and ``B`` a convex part of an
obstacle, at GJK distance ``d`` (seed F.5, eq. F.10) with unit normal ``n`` from the
robot's witness point towards the obstacle's.  ``n`` separates them:
``min_{b in B} n.b - max_{a in A(t)} n.a = d``.  Over the rest of the step a point
``a = p + Rot(theta) l`` of the robot (``|l| <= r``, ``r`` the robot's radius about its
reference point) moves by ``s dp`` plus a rotation displacement of length at most
``r |s dtheta|``, so its projection on the fixed ``n`` grows by at most
``s mu`` with ``mu = n.dp + r |dtheta|``, and

    d(t + s) >= d - s mu.                                            (CA bound)

The robot can therefore advance by ``s = (d - skin) / mu`` (``CONTACT_SKIN``) without
any pair coming closer than ``skin``; pairs with ``mu <= 0`` cannot close in at all.
Pairs farther than ``|dp| + r |dtheta| + 2 skin`` at the start cannot be reached in
the step and are skipped.  Iterating stops when the whole step is certified, or at
contact: a pair closing in (``mu > 0``) within ``2 skin``, an advance below
``ADVANCE_MIN_STEP``, or ``ADVANCE_MAX_ITERS`` iterations.  At contact the robot
stays at the last certified pose, so it never tunnels through a thin wall and never
ends a step overlapping an obstacle; the final pose is verified with the contact
test (seed F.2, :func:`polyworld.contact._intersects_convex`) as well.

A robot in contact can still move away (``mu <= 0`` for the touching pair), but
rotating in place against a wall counts as closing in (the ``r |dtheta|`` term):
back off first.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .constants import (
    ADVANCE_MAX_ITERS,
    ADVANCE_MIN_STEP,
    CONTACT_SKIN,
    GJK_MAX_ITERS,
    GJK_REL_TOL,
    REL_EPS,
)
from .errors import GeometryError
from .se2 import as_pose

__all__ = ["DYNAMICS", "AdvanceResult", "advance", "integrate", "pack_parts"]

#: Dynamics model name -> kernel code.
DYNAMICS = {"holonomic": 0, "unicycle": 1}
HOLONOMIC = 0
UNICYCLE = 1

#: Action dimension of each dynamics model.
ACTION_DIM = {"holonomic": 3, "unicycle": 2}


# ---------------------------------------------------------------------------------
# Geometry kernels: the project's GJK (polyworld.gjk) and contact test
# (polyworld.contact) when present; a minimal private version otherwise, so that this
# module can be developed and tested before those modules land.
# ---------------------------------------------------------------------------------
@njit(cache=True)
def _support_index(V, dx, dy):
    """Index of the vertex of ``V`` maximizing ``v . (dx, dy)``: ``s_V`` of seed eq. F.12."""
    best = 0
    hb = V[0, 0] * dx + V[0, 1] * dy
    for i in range(1, V.shape[0]):
        h = V[i, 0] * dx + V[i, 1] * dy
        if h > hb:
            hb = h
            best = i
    return best


@njit(cache=True)
def _gjk2d_private(A, B):
    """GJK distance of convex vertex sets ``A`` and ``B`` (seed F.5, Algorithm 23).

    Returns ``(dist, ax, ay, bx, by, iters, status)`` with status 0 converged,
    1 repeated support, 2 overlap, 3 iteration cap.  The support function of
    ``Z = A ⊖ B`` is ``s_Z(x) = s_A(x) - s_B(-x)`` (eq. F.14); the sub-simplex
    nearest the origin follows Ericson 2005, sections 5.1.2 and 5.1.5.
    """
    wa = np.empty((3, 2))
    wb = np.empty((3, 2))
    lam = np.zeros(3)
    # length scale for the overlap test
    s = 1.0
    for i in range(A.shape[0]):
        s = max(s, abs(A[i, 0]), abs(A[i, 1]))
    for i in range(B.shape[0]):
        s = max(s, abs(B[i, 0]), abs(B[i, 1]))
    tiny = (REL_EPS * s) ** 2
    wa[0, 0] = A[0, 0]
    wa[0, 1] = A[0, 1]
    wb[0, 0] = B[0, 0]
    wb[0, 1] = B[0, 1]
    n = 1
    lam[0] = 1.0
    vx = A[0, 0] - B[0, 0]
    vy = A[0, 1] - B[0, 1]
    status = 3
    it = 0
    while it < GJK_MAX_ITERS:
        it += 1
        vv = vx * vx + vy * vy
        if vv <= tiny:
            status = 2
            break
        ia = _support_index(A, -vx, -vy)
        ib = _support_index(B, vx, vy)
        wx = A[ia, 0] - B[ib, 0]
        wy = A[ia, 1] - B[ib, 1]
        # seed F.5 step 4 with a relative duality gap (Ericson 2005, 9.5.2)
        if vv - (vx * wx + vy * wy) <= GJK_REL_TOL * vv:
            status = 0
            break
        rep = False
        for k in range(n):
            if wa[k, 0] - wb[k, 0] == wx and wa[k, 1] - wb[k, 1] == wy:
                rep = True
        if rep:
            status = 1
            break
        wa[n, 0] = A[ia, 0]
        wa[n, 1] = A[ia, 1]
        wb[n, 0] = B[ib, 0]
        wb[n, 1] = B[ib, 1]
        n += 1
        if n == 2:
            # segment w0 w1: t = -w0.(w1 - w0) / |w1 - w0|^2 clamped
            p0x = wa[0, 0] - wb[0, 0]
            p0y = wa[0, 1] - wb[0, 1]
            ex = (wa[1, 0] - wb[1, 0]) - p0x
            ey = (wa[1, 1] - wb[1, 1]) - p0y
            ee = ex * ex + ey * ey
            t = 0.0 if ee == 0.0 else -(p0x * ex + p0y * ey) / ee
            if t <= 0.0:
                n = 1
                lam[0] = 1.0
            elif t >= 1.0:
                wa[0] = wa[1]
                wb[0] = wb[1]
                n = 1
                lam[0] = 1.0
            else:
                lam[0] = 1.0 - t
                lam[1] = t
        else:
            # triangle a=w0, b=w1, c=w2, point p = origin (Ericson 5.1.5)
            ax_ = wa[0, 0] - wb[0, 0]
            ay_ = wa[0, 1] - wb[0, 1]
            bx_ = wa[1, 0] - wb[1, 0]
            by_ = wa[1, 1] - wb[1, 1]
            cx_ = wa[2, 0] - wb[2, 0]
            cy_ = wa[2, 1] - wb[2, 1]
            abx, aby = bx_ - ax_, by_ - ay_
            acx, acy = cx_ - ax_, cy_ - ay_
            apx, apy = -ax_, -ay_
            d1 = abx * apx + aby * apy
            d2 = acx * apx + acy * apy
            bpx, bpy = -bx_, -by_
            d3 = abx * bpx + aby * bpy
            d4 = acx * bpx + acy * bpy
            cpx, cpy = -cx_, -cy_
            d5 = abx * cpx + aby * cpy
            d6 = acx * cpx + acy * cpy
            va = d3 * d6 - d5 * d4
            vb = d5 * d2 - d1 * d6
            vc = d1 * d4 - d3 * d2
            if d1 <= 0.0 and d2 <= 0.0:
                n = 1
                lam[0] = 1.0
            elif d3 >= 0.0 and d4 <= d3:
                wa[0] = wa[1]
                wb[0] = wb[1]
                n = 1
                lam[0] = 1.0
            elif d6 >= 0.0 and d5 <= d6:
                wa[0] = wa[2]
                wb[0] = wb[2]
                n = 1
                lam[0] = 1.0
            elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
                t = d1 / (d1 - d3)
                n = 2
                lam[0] = 1.0 - t
                lam[1] = t
            elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
                t = d2 / (d2 - d6)
                wa[1] = wa[2]
                wb[1] = wb[2]
                n = 2
                lam[0] = 1.0 - t
                lam[1] = t
            elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
                t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
                wa[0] = wa[1]
                wb[0] = wb[1]
                wa[1] = wa[2]
                wb[1] = wb[2]
                n = 2
                lam[0] = 1.0 - t
                lam[1] = t
            else:
                # origin inside the triangle: the shapes overlap
                den = va + vb + vc
                lam[0] = va / den
                lam[1] = vb / den
                lam[2] = vc / den
                n = 3
                status = 2
                break
        vx = 0.0
        vy = 0.0
        for k in range(n):
            vx += lam[k] * (wa[k, 0] - wb[k, 0])
            vy += lam[k] * (wa[k, 1] - wb[k, 1])
    ax = 0.0
    ay = 0.0
    bx = 0.0
    by = 0.0
    for k in range(n):
        ax += lam[k] * wa[k, 0]
        ay += lam[k] * wa[k, 1]
        bx += lam[k] * wb[k, 0]
        by += lam[k] * wb[k, 1]
    if status == 2:
        return 0.0, ax, ay, ax, ay, it, status
    dist = math.sqrt((bx - ax) ** 2 + (by - ay) ** 2)
    return dist, ax, ay, bx, by, it, status


@njit(cache=True)
def _intersects_convex_private(R, O):
    """Closed convex CCW polygons meet (separating-axis test over both edge sets)."""
    s = 1.0
    for i in range(R.shape[0]):
        s = max(s, abs(R[i, 0]), abs(R[i, 1]))
    for i in range(O.shape[0]):
        s = max(s, abs(O[i, 0]), abs(O[i, 1]))
    tol = REL_EPS * s
    for P, Q in ((R, O), (O, R)):
        m = P.shape[0]
        for i in range(m):
            j = i + 1 if i + 1 < m else 0
            ex = P[j, 0] - P[i, 0]
            ey = P[j, 1] - P[i, 1]
            L = math.sqrt(ex * ex + ey * ey)
            nx = ey / L
            ny = -ex / L
            lo = np.inf
            for k in range(Q.shape[0]):
                h = nx * (Q[k, 0] - P[i, 0]) + ny * (Q[k, 1] - P[i, 1])
                if h < lo:
                    lo = h
            if lo > tol:
                return False
    return True


try:  # the project's kernels (engineers of polyworld.gjk and polyworld.contact)
    from .gjk import _gjk2d
except ImportError:  # pragma: no cover - only before polyworld.gjk exists
    _gjk2d = _gjk2d_private
try:
    from .contact import _intersects_convex
except ImportError:  # pragma: no cover - only before polyworld.contact exists
    _intersects_convex = _intersects_convex_private


# ---------------------------------------------------------------------------------
# kernels
# ---------------------------------------------------------------------------------
@njit(cache=True)
def _wrap_angle(theta):
    """Wrap an angle to ``(-pi, pi]``: ``theta - 2 pi ceil((theta - pi) / (2 pi))``.

    (A private copy: :func:`polyworld.se2._wrap_angle` uses ``math.fmod``, which
    numba 0.68 does not compile.)
    """
    t = theta - 2.0 * math.pi * math.ceil((theta - math.pi) / (2.0 * math.pi))
    if t <= -math.pi:
        t += 2.0 * math.pi
    return t


#: placeholder mask for :func:`_pair_distances` calls that compute every pair
_NO_MASK = np.zeros(1, dtype=np.bool_)

@njit(cache=True)
def _velocity(action, dynamics, v_max, w_max, out):
    """Body-frame velocity ``out = (v_x, v_y, w)`` of an action already in ``[-1, 1]``."""
    if dynamics == HOLONOMIC:
        out[0] = action[0] * v_max
        out[1] = action[1] * v_max
        out[2] = action[2] * w_max
    else:
        out[0] = action[0] * v_max
        out[1] = 0.0
        out[2] = action[1] * w_max


@njit(cache=True)
def _displacement(theta, vx, vy, w, dt):
    """Step displacement ``(dx, dy, dtheta)`` with the midpoint heading (module doc)."""
    dth = w * dt
    hm = theta + 0.5 * dth
    c = math.cos(hm)
    s = math.sin(hm)
    return (c * vx - s * vy) * dt, (s * vx + c * vy) * dt, dth


@njit(cache=True)
def _place(R, x, y, th, out):
    """``out = Rot(th) R + (x, y)`` (the robot's local vertices placed at a pose)."""
    c = math.cos(th)
    s = math.sin(th)
    for i in range(R.shape[0]):
        out[i, 0] = c * R[i, 0] - s * R[i, 1] + x
        out[i, 1] = s * R[i, 0] + c * R[i, 1] + y


@njit(cache=True)
def _pair_distances(RW, roff, W, woff, mask, use_mask, cache):
    """GJK distances of every (robot part, world part) pair into ``cache``.

    ``cache[p] = (d, n_x, n_y, a_x, a_y, b_x, b_y)`` for pair ``p = i * K + j``
    (robot part ``i``, world part ``j``, ``K`` world parts): distance, unit normal
    from the robot's witness point ``a`` to the obstacle's ``b``, all world frame.
    With ``use_mask`` only pairs with ``mask[p]`` are computed.
    """
    nr = roff.shape[0] - 1
    K = woff.shape[0] - 1
    for i in range(nr):
        A = RW[roff[i] : roff[i + 1]]
        for j in range(K):
            p = i * K + j
            if use_mask and not mask[p]:
                continue
            B = W[woff[j] : woff[j + 1]]
            d, ax, ay, bx, by, _it, _st = _gjk2d(A, B)
            cache[p, 0] = d
            if d > 0.0:
                cache[p, 1] = (bx - ax) / d
                cache[p, 2] = (by - ay) / d
            else:
                cache[p, 1] = 0.0
                cache[p, 2] = 0.0
            cache[p, 3] = ax
            cache[p, 4] = ay
            cache[p, 5] = bx
            cache[p, 6] = by


@njit(cache=True)
def _advance(R, roff, radius, W, woff, x, y, th, dx, dy, dth, cache, RW):
    """Conservative advancement along ``q(t) = q0 + t (dx, dy, dth)``, ``t`` in [0, 1].

    ``cache`` holds the pair distances at ``q0`` (from :func:`_pair_distances`) and
    is left holding them at the returned pose for the pairs that can be reached in
    the step (the others are unchanged and stale).  ``RW`` is scratch of R's shape.

    Returns ``(t, collided, iterations)``: the robot ends at ``q(t)``; ``collided``
    when it stopped at contact before ``t = 1``.  The CA bound of the module
    docstring certifies every pair at least ``CONTACT_SKIN`` apart along the way.
    """
    L = math.sqrt(dx * dx + dy * dy) + radius * abs(dth)
    if L == 0.0:
        return 1.0, False, 0
    npairs = cache.shape[0]
    reach = L + 2.0 * CONTACT_SKIN
    mask = np.zeros(npairs, dtype=np.bool_)
    ncand = 0
    for p in range(npairs):
        if cache[p, 0] <= reach:
            mask[p] = True
            ncand += 1
    if ncand == 0:
        return 1.0, False, 0
    rot = radius * abs(dth)
    t = 0.0
    it = 0
    collided = False
    while True:
        rem = 1.0 - t
        tau = rem
        contact = False
        for p in range(npairs):
            if not mask[p]:
                continue
            d = cache[p, 0]
            if d <= 0.0:
                contact = True
                break
            mu = cache[p, 1] * dx + cache[p, 2] * dy + rot
            if mu <= 0.0:
                continue  # this pair cannot close in over the rest of the step
            if d <= 2.0 * CONTACT_SKIN:
                contact = True
                break
            s = (d - CONTACT_SKIN) / mu
            if s < tau:
                tau = s
        if contact:
            collided = True
            break
        if tau >= rem:
            t = 1.0
            break
        if tau < ADVANCE_MIN_STEP or it >= ADVANCE_MAX_ITERS:
            collided = True
            break
        t += tau
        it += 1
        _place(R, x + t * dx, y + t * dy, th + t * dth, RW)
        _pair_distances(RW, roff, W, woff, mask, True, cache)
    return t, collided, it


@njit(cache=True)
def _move(R, roff, radius, W, woff, state, dx, dy, dth, cache, RW):
    """Move the robot at ``state[0:3]`` by ``(dx, dy, dth)`` with continuous collision.

    Updates ``state[0:3]`` to the final pose and ``cache`` to every pair distance
    there (``RW`` holds the robot's placed vertices on return).  Returns
    ``(t, collided)``.  The final pose is verified with the contact test; were it to
    intersect anything (it cannot, by the CA bound, beyond round-off), the robot is
    put back at its start pose, which was verified by the previous step.
    """
    x = state[0]
    y = state[1]
    th = state[2]
    t, collided, _it = _advance(R, roff, radius, W, woff, x, y, th, dx, dy, dth, cache, RW)
    nx_ = x + t * dx
    ny_ = y + t * dy
    nth = th + t * dth
    _place(R, nx_, ny_, nth, RW)
    _pair_distances(RW, roff, W, woff, _NO_MASK, False, cache)
    # verify with the contact test (seed F.2) every pair the motion could reach
    L = math.sqrt(dx * dx + dy * dy) + radius * abs(dth)
    reach = L + 2.0 * CONTACT_SKIN
    nr = roff.shape[0] - 1
    K = woff.shape[0] - 1
    bad = False
    for i in range(nr):
        for j in range(K):
            p = i * K + j
            if cache[p, 0] <= reach:
                if _intersects_convex(RW[roff[i] : roff[i + 1]], W[woff[j] : woff[j + 1]]):
                    bad = True
    if bad:
        t = 0.0
        collided = True
        nx_, ny_, nth = x, y, th
        _place(R, x, y, th, RW)
        _pair_distances(RW, roff, W, woff, _NO_MASK, False, cache)
    state[0] = nx_
    state[1] = ny_
    state[2] = _wrap_angle(nth)
    return t, collided


# ---------------------------------------------------------------------------------
# public wrappers
# ---------------------------------------------------------------------------------
def pack_parts(polygons) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pack the convex parts of ``polygons`` into ``(vertices (M, 2), offsets (K+1,), owner (K,))``.

    Part ``j`` has vertices ``vertices[offsets[j]:offsets[j+1]]`` (CCW) and belongs
    to ``polygons[owner[j]]``.

    Examples
    --------
    >>> from polyworld.polygon import Polygon
    >>> V, off, own = pack_parts([Polygon.box(1, 1), Polygon.regular(3)])
    >>> V.shape, off.tolist(), own.tolist()
    ((7, 2), [0, 4, 7], [0, 1])
    """
    from .polygon import as_polygon

    verts, offsets, owner = [], [0], []
    for k, P in enumerate(polygons):
        P = as_polygon(P, name=f"polygon {k}")
        for part in P.convex_parts():
            verts.append(part.vertices)
            offsets.append(offsets[-1] + part.vertices.shape[0])
            owner.append(k)
    V = np.ascontiguousarray(np.concatenate(verts, axis=0) if verts else np.zeros((0, 2)), dtype=np.float64)
    return V, np.asarray(offsets, dtype=np.int64), np.asarray(owner, dtype=np.int64)


def integrate(pose, velocity, dt: float) -> np.ndarray:
    """Pose reached from ``pose`` with body-frame ``velocity = (v_x, v_y, w)`` held for ``dt``.

    No collision checking: the free-space motion of the module docstring
    (midpoint heading), angle wrapped to ``(-pi, pi]``.

    Examples
    --------
    >>> integrate((0, 0, 0), (1.0, 0.0, 0.0), 0.5).tolist()
    [0.5, 0.0, 0.0]
    >>> integrate((0, 0, 0), (0.0, 0.0, 1.0), 0.5).round(12).tolist()
    [0.0, 0.0, 0.5]
    """
    q = as_pose(pose)
    v = np.asarray(velocity, dtype=np.float64)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise GeometryError(f"velocity (current value: {velocity!r}) must be three finite numbers (v_x, v_y, w)")
    if not (math.isfinite(dt) and dt > 0):
        raise GeometryError(f"dt (current value: {dt!r}) must be positive and finite")
    dx, dy, dth = _displacement(q[2], v[0], v[1], v[2], float(dt))
    return np.array([q[0] + dx, q[1] + dy, _wrap_angle(q[2] + dth)])


class AdvanceResult(NamedTuple):
    """Result of :func:`advance`.

    Attributes
    ----------
    pose : ndarray, shape (3,)
        Final pose ``q(t)`` (world frame, angle wrapped to ``(-pi, pi]``).
    t : float
        Fraction of the requested motion performed, in ``[0, 1]``.
    collided : bool
        The robot stopped at contact (clearance about ``CONTACT_SKIN``) before ``t = 1``.
    clearance : float
        GJK distance from the robot at ``pose`` to the nearest obstacle.
    """

    pose: np.ndarray
    t: float
    collided: bool
    clearance: float


def advance(robot, obstacles, pose, delta) -> AdvanceResult:
    """Move ``robot`` from ``pose`` by ``delta = (dx, dy, dtheta)`` and stop at first contact.

    The motion is the straight line in ``(x, y, theta)``; it is swept continuously by
    conservative advancement on GJK distances (module docstring), so the robot never
    passes through an obstacle, however thin, and never ends overlapping one.

    Parameters
    ----------
    robot : Polygon or array_like (n, 2)
        The robot in its local frame (convex or not).
    obstacles : sequence of Polygon or array_like
        Obstacles in world coordinates (convex or not).
    pose : array_like (3,)
        Start pose; the robot must not touch any obstacle there.
    delta : array_like (3,)
        Requested displacement ``(dx, dy, dtheta)``.

    Raises
    ------
    GeometryError
        For non-finite input, or a start pose where the robot meets an obstacle.

    Examples
    --------
    A unit box driven 3 units towards a wall 0.005 thick at x = 2 stops at it:

    >>> from polyworld.polygon import Polygon
    >>> wall = Polygon.box(0.005, 4, center=(2.0, 0.0))
    >>> r = advance(Polygon.box(1, 1), [wall], (0, 0, 0), (3, 0, 0))
    >>> r.collided, round(float(r.pose[0]), 5), r.clearance < 1e-5
    (True, 1.4975, True)
    """
    from .polygon import as_polygon

    R = as_polygon(robot, name="robot")
    q = as_pose(pose)
    dq = np.asarray(delta, dtype=np.float64)
    if dq.shape != (3,) or not np.all(np.isfinite(dq)):
        raise GeometryError(f"delta (current value: {delta!r}) must be three finite numbers (dx, dy, dtheta)")
    Rv, roff, _ = pack_parts([R])
    W, woff, _ = pack_parts(list(obstacles))
    state = q.copy()
    npairs = (roff.shape[0] - 1) * (woff.shape[0] - 1)
    cache = np.zeros((npairs, 7))
    RW = np.empty_like(Rv)
    if npairs == 0:
        return AdvanceResult(as_pose(integrate_delta(q, dq)), 1.0, False, math.inf)
    _place(Rv, q[0], q[1], q[2], RW)
    _pair_distances(RW, roff, W, woff, np.ones(npairs, dtype=np.bool_), False, cache)
    if np.min(cache[:, 0]) <= 0.0:
        raise GeometryError(f"pose (current value: {tuple(q.tolist())}) puts the robot in contact with an obstacle")
    t, collided = _move(Rv, roff, R.radius, W, woff, state, dq[0], dq[1], dq[2], cache, RW)
    return AdvanceResult(state, float(t), bool(collided), float(np.min(cache[:, 0])))


def integrate_delta(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """``q + dq`` with the angle wrapped (helper of :func:`advance`)."""
    return np.array([q[0] + dq[0], q[1] + dq[1], float(_wrap_angle(q[2] + dq[2]))])
