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

from .constants import ADVANCE_MAX_ITERS, ADVANCE_MIN_STEP, CONTACT_SKIN
from .contact import _intersects_convex  # the contact test of seed F.2
from .errors import GeometryError
from .gjk import _gjk2d  # GJK distance of seed F.5
from .se2 import _wrap_angle, as_pose  # noqa: F401  (_wrap_angle: also used by polyworld.envs)

__all__ = ["DYNAMICS", "AdvanceResult", "advance", "integrate", "pack_parts"]

#: Dynamics model name -> kernel code.
DYNAMICS = {"holonomic": 0, "unicycle": 1}
HOLONOMIC = 0
UNICYCLE = 1

#: Action dimension of each dynamics model.
ACTION_DIM = {"holonomic": 3, "unicycle": 2}


# ---------------------------------------------------------------------------------
# kernels
# ---------------------------------------------------------------------------------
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
        return AdvanceResult(as_pose(_integrate_delta(q, dq)), 1.0, False, math.inf)
    _place(Rv, q[0], q[1], q[2], RW)
    _pair_distances(RW, roff, W, woff, np.ones(npairs, dtype=np.bool_), False, cache)
    if np.min(cache[:, 0]) <= 0.0:
        raise GeometryError(f"pose (current value: {tuple(q.tolist())}) puts the robot in contact with an obstacle")
    t, collided = _move(Rv, roff, R.radius, W, woff, state, dq[0], dq[1], dq[2], cache, RW)
    return AdvanceResult(state, float(t), bool(collided), float(np.min(cache[:, 0])))


def _integrate_delta(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """``q + dq`` with the angle wrapped (helper of :func:`advance`)."""
    return np.array([q[0] + dq[0], q[1] + dq[1], float(_wrap_angle(q[2] + dq[2]))])
