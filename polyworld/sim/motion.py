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
the step and are skipped; a broad phase (:func:`part_bounds`: a bounding circle and
box per world part, the disc of radius ``r`` about the reference point for the
robot) skips them without a GJK call when its lower bound on the distance already
exceeds that reach, and the end-of-step distances are computed only for the pairs
that may lie within the caller's cutoff (``inf`` marks the others).  The parts the
broad phase tests come from the world's part grid (:mod:`polyworld.geometry.grid`, built once
per world), a superset of those it keeps, so a step costs the same whatever the
number of obstacles, with the results of testing every part, bit for bit; the
kernels keep the pairs of those parts only, in slots (``near`` names the part of
each slot; :func:`_pair_distances_near`), so an environment's cache is small
however many parts the world has.  Iterating stops when the whole step is certified, or at
contact: a pair closing in (``mu > 0``) within ``2 skin``, an advance below
``ADVANCE_MIN_STEP``, or ``ADVANCE_MAX_ITERS`` iterations.  At contact the robot
stays at the last certified pose, so it never tunnels through a thin wall and never
ends a step overlapping an obstacle; the final pose is verified with the contact
test (seed F.2, :func:`polyworld.geometry.contact._intersects_convex`) as well.

A robot in contact can still move away (``mu <= 0`` for the touching pair), but
rotating in place against a wall counts as closing in (the ``r |dtheta|`` term):
back off first.

One core serves every sweep: :func:`_reach` (``L``), :func:`_closing` (``mu``),
:func:`_advance_bound` (the advance a pair allows, or a contact), :func:`_advance_to`
(the next iterate, or the step done, or stalled), :func:`_scan_static`
(that bound over a robot's static candidates), :func:`_update_static` (their distances
at the next iterate) and :func:`_meets_static` (the final contact test, before a roll
back).  :func:`_advance` is one robot among static parts; :mod:`polyworld.sim.sweep`
adds moving obstacles and :mod:`polyworld.sim.multisweep` K robots, each with the
relative bound ``mu = mu_A + mu_B`` for the pairs of two moving bodies, and both call
this core for their static pairs.

Bundles
-------
The kernels take the robot, the static world and a robot's pair cache as three named
bundles (``typing.NamedTuple``; numba reads their fields by name, at no cost in compiled
code): :class:`RobotParts`, :class:`WorldParts` and :class:`PairCache`.  The kernels that
Python calls rebuild them first (``RobotParts(*robot)``; a bundle that is already named
passes through unchanged), so Python may hand them plain tuples, which numba's dispatcher
types in its compiled fast path.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from polyworld._numba import kernel
from polyworld.constants import ADVANCE_MAX_ITERS, ADVANCE_MIN_STEP, CONTACT_SKIN
from polyworld.errors import GeometryError
from polyworld.geometry.contact import _intersects_convex  # the contact test of seed F.2
from polyworld.geometry.gjk import _gjk2d_witness  # GJK distance of seed F.5
from polyworld.geometry.grid import _grid_near, _grid_query, grid_capacity, part_grid
from polyworld.geometry.polygon import as_polygon, pack_parts
from polyworld.geometry.se2 import _transform, _wrap_angle, as_pose  # noqa: F401  (_wrap_angle: also used by polyworld.envs)

__all__ = ["DYNAMICS", "DISCRETE_ACTIONS", "AdvanceResult", "advance", "integrate", "part_bounds", "world_grid", "slots_for"]

#: Discrete actions: index -> normalized continuous action, per dynamics model.
DISCRETE_ACTIONS = {
    "holonomic": (
        ("stop", (0.0, 0.0, 0.0)),
        ("forward", (1.0, 0.0, 0.0)),
        ("backward", (-1.0, 0.0, 0.0)),
        ("strafe left", (0.0, 1.0, 0.0)),
        ("strafe right", (0.0, -1.0, 0.0)),
        ("rotate left", (0.0, 0.0, 1.0)),
        ("rotate right", (0.0, 0.0, -1.0)),
        ("forward + rotate left", (1.0, 0.0, 1.0)),
        ("forward + rotate right", (1.0, 0.0, -1.0)),
    ),
    "unicycle": (
        ("stop", (0.0, 0.0)),
        ("forward", (1.0, 0.0)),
        ("backward", (-1.0, 0.0)),
        ("rotate left", (0.0, 1.0)),
        ("rotate right", (0.0, -1.0)),
        ("forward + rotate left", (1.0, 1.0)),
        ("forward + rotate right", (1.0, -1.0)),
    ),
}


#: Dynamics model name -> kernel code.
DYNAMICS = {"holonomic": 0, "unicycle": 1}
HOLONOMIC = DYNAMICS["holonomic"]

#: Action dimension of each dynamics model.
ACTION_DIM = {"holonomic": 3, "unicycle": 2}


# ---------------------------------------------------------------------------------
# bundles
# ---------------------------------------------------------------------------------
class RobotParts(NamedTuple):
    """A robot's shape as the motion kernels read it."""

    #: float64 (n, 2): its convex parts' vertices in its local frame (:func:`polyworld.geometry.polygon.pack_parts`)
    R: np.ndarray
    #: int64 (parts + 1,): the parts' offsets into ``R``
    roff: np.ndarray
    #: its radius about its reference point
    radius: float


class WorldParts(NamedTuple):
    """The static world as the motion kernels read it."""

    #: float64 (m, 2): the obstacles' convex parts, world frame (:attr:`polyworld.sim.world.World.packed`), and offsets
    W: np.ndarray
    woff: np.ndarray
    #: float64: the parts' broad-phase bounds (:func:`part_bounds`)
    wb: np.ndarray
    #: the uniform grid over the parts (:func:`world_grid`): header and cell lists
    grid: np.ndarray
    gcells: np.ndarray


class PairCache(NamedTuple):
    """One robot's working arrays: its pair distances to the world's parts, in slots, and its placed vertices."""

    #: float64 (robot parts x M slots, 7): pair ``(i, slot a)`` at ``i * M + a`` (:func:`_pair_distances_near`)
    cache: np.ndarray
    #: int64 (M + 1,): how many slots are used, then the part of each slot, ascending
    near: np.ndarray
    #: scratch of ``RobotParts.R``'s shape: the robot's placed vertices
    RW: np.ndarray


# ---------------------------------------------------------------------------------
# kernels
# ---------------------------------------------------------------------------------
@kernel(numpy_errors=True, allocates=False)
def _displacement(theta, vx, vy, w, dt):
    """Step displacement ``(dx, dy, dtheta)`` with the midpoint heading (module doc)."""
    dth = w * dt
    hm = theta + 0.5 * dth
    c = math.cos(hm)
    s = math.sin(hm)
    return (c * vx - s * vy) * dt, (s * vx + c * vy) * dt, dth


@kernel(numpy_errors=True, allocates=False)
def _place(R, x, y, th, out):
    """``out = Rot(th) R + (x, y)`` (the robot's local vertices placed at a pose)."""
    _transform(R, x, y, math.cos(th), math.sin(th), out)


#: Entries per world part in a broad-phase bounds array (:func:`part_bounds`):
#: ``(c_x, c_y, rho, x_min, y_min, x_max, y_max)``.
BOUND_STRIDE = 7


@kernel(numpy_errors=True, allocates=False)
def _velocity3(action, dynamics, v_max, w_max):
    """Body-frame velocity ``(v_x, v_y, w)`` of an action already in ``[-1, 1]`` (allocation-free)."""
    if dynamics == HOLONOMIC:
        return action[0] * v_max, action[1] * v_max, action[2] * w_max
    return action[0] * v_max, 0.0, action[1] * w_max


@kernel(numpy_errors=True, allocates=False)
def _part_bounds(W, woff, out):
    """Broad-phase bounds of every packed convex part into ``out`` (flat, ``BOUND_STRIDE`` per part).

    Part ``j`` gets its axis-aligned box ``[x_min, x_max] x [y_min, y_max]`` and the
    circle about the box centre ``c`` through its farthest vertex (radius ``rho``).
    """
    K = woff.shape[0] - 1
    for j in range(K):
        x0 = np.inf
        y0 = np.inf
        x1 = -np.inf
        y1 = -np.inf
        for v in range(woff[j], woff[j + 1]):
            x0 = min(x0, W[v, 0])
            y0 = min(y0, W[v, 1])
            x1 = max(x1, W[v, 0])
            y1 = max(y1, W[v, 1])
        cx = 0.5 * (x0 + x1)
        cy = 0.5 * (y0 + y1)
        rho = 0.0
        for v in range(woff[j], woff[j + 1]):
            rho = max(rho, math.sqrt((W[v, 0] - cx) ** 2 + (W[v, 1] - cy) ** 2))
        o = BOUND_STRIDE * j
        out[o] = cx
        out[o + 1] = cy
        out[o + 2] = rho
        out[o + 3] = x0
        out[o + 4] = y0
        out[o + 5] = x1
        out[o + 6] = y1


@kernel(inline=True, numpy_errors=True, allocates=False)
def _far(wb, j, x, y, radius, lim):
    """Whether the broad phase shows world part ``j`` farther than ``lim`` (``>= 0``) from the robot.

    The robot lies in the disc of ``radius`` about its reference point ``(x, y)``
    (:attr:`Polygon.radius`) and part ``j`` in its bounding box and circle
    (``wb[BOUND_STRIDE j:]``, :func:`_part_bounds`), so their distance is at
    least the larger of the disc-to-box and disc-to-circle distances: a lower
    bound.  Tests whether that bound exceeds ``lim``, on squared lengths (no square
    root); callers add ``CONTACT_SKIN`` of slack to ``lim``, far above the round-off.
    """
    o = BOUND_STRIDE * j
    bx = max(max(wb[o + 3] - x, x - wb[o + 5]), 0.0)
    by = max(max(wb[o + 4] - y, y - wb[o + 6]), 0.0)
    e = lim + radius
    ex = x - wb[o]
    ey = y - wb[o + 1]
    ec = e + wb[o + 2]
    return (bx * bx + by * by > e * e) | (ex * ex + ey * ey > ec * ec)


@kernel(numpy_errors=True, allocates=False)
def _pair_gjk(RW, roff, W, woff, i, j, p, cache):
    """GJK distance of robot part ``i`` and world part ``j`` into ``cache[p]`` (see :func:`_pair_distances`)."""
    _pair_gjk_inline(RW, roff, W, woff, i, j, p, cache)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _pair_gjk_inline(RW, roff, W, woff, i, j, p, cache):
    """:func:`_pair_gjk` inlined into the caller: the step's pass over the slots
    (:func:`_pair_distances_near`), where a call passes five arrays, some forty words, per pair.

    GJK is inlined here without its normal (:func:`polyworld.geometry.gjk._gjk2d_witness`): the
    cache's normal is the witness points' difference over the distance.
    """
    r = _gjk2d_witness(RW, roff[i], roff[i + 1], W, woff[j], woff[j + 1])
    d, ax, ay, bx, by = r[0], r[1], r[2], r[3], r[4]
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


@kernel(numpy_errors=True, allocates=False)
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
        for j in range(K):
            p = i * K + j
            if use_mask and not mask[p]:
                continue
            _pair_gjk(RW, roff, W, woff, i, j, p, cache)


@kernel(numpy_errors=True, allocates=False)
def _pair_distances_near(robot, world, x, y, cutoff, pc):
    """:func:`_pair_distances` of the pairs that may be within ``cutoff``, in slots; the others are not computed.

    ``robot``, ``world`` and ``pc`` are :class:`RobotParts`, :class:`WorldParts` and
    :class:`PairCache` (named or plain tuples); the robot is at reference point ``(x, y)``
    (``pc.RW`` its placed vertices).  A world
    part shown (:func:`_far`) farther than ``cutoff + CONTACT_SKIN`` is farther than
    ``cutoff`` from every robot part: it gets no GJK call and no slot ("not computed,
    farther than cutoff").  Every pair at distance ``<= cutoff`` is computed exactly;
    so are some a little farther.

    The parts tested are those the world's part grid ``(grid, gcells)``
    (:func:`polyworld.geometry.grid.part_grid` over the parts' boxes) lists near ``(x, y)``, or,
    when the grid carries neighbourhood lists for the query's half side
    (:func:`polyworld.geometry.grid.grid_neighbourhoods`, the environments'), the one sorted list
    of the point's cell: a superset of those :func:`_far` keeps, so the pairs and their distances are the
    brute force's over all ``K`` parts bit for bit (:mod:`polyworld.geometry.grid`), at a cost
    that does not grow with ``K``.  The kept parts get the slots ``a = 0, 1, ...`` in
    ascending order: ``near[0]`` is their number and ``near[1 + a]`` the part of slot
    ``a``; the pair of robot part ``i`` and slot ``a`` is ``cache[i * M + a]``, ``M =
    near.shape[0] - 1`` slots (at least :func:`polyworld.geometry.grid.grid_capacity` for the
    query's half side ``cutoff + CONTACT_SKIN + radius``; the whole cache is rewritten,
    so nothing of an earlier call remains; ``RuntimeError`` if the grid lists more).
    GJK is inlined here (:func:`_pair_gjk_inline`), and this function is not inlined into
    its callers: the step's kernels would then hold several copies of GJK, which tripled
    their compile time.
    """
    _R, roff, radius = RobotParts(*robot)
    W, woff, wb, grid, gcells = WorldParts(*world)
    cache, near, RW = PairCache(*pc)
    nr = roff.shape[0] - 1
    M = near.shape[0] - 1
    lim = cutoff + CONTACT_SKIN
    n = 0
    q0, q1 = _grid_near(grid, gcells, x, y, lim + radius)
    if q0 >= 0:  # the cell's list (polyworld.geometry.grid.grid_neighbourhoods): ascending already
        for q in range(q0, q1):
            j = gcells[q]
            if not _far(wb, j, x, y, radius, lim):
                if n == M:
                    raise RuntimeError("more parts near the robot than the cache has slots")
                near[1 + n] = j
                n += 1
    else:
        m = _grid_query(grid, gcells, x, y, lim + radius, near, np.int64(1), M)  # not a literal 1: one signature
        if m < 0:
            raise RuntimeError("the part grid lists more parts near the robot than the cache has slots")
        # keep the parts the broad phase does not show far, in ascending order (insertion
        # sort in place: the kept ones fill near[1:1 + n] while the rest is read from behind)
        for a in range(m):
            j = near[1 + a]
            if not _far(wb, j, x, y, radius, lim):
                b = n
                while b > 0 and near[b] > j:
                    near[1 + b] = near[b]
                    b -= 1
                near[1 + b] = j
                n += 1
    near[0] = n
    for a in range(n):
        j = near[1 + a]
        for i in range(nr):
            _pair_gjk_inline(RW, roff, W, woff, i, j, i * M + a, cache)


# ---------------------------------------------------------------------------------
# the conservative-advancement core: one robot among static parts (here), against
# moving obstacles (polyworld.sim.sweep) and K robots (polyworld.sim.multisweep)
# ---------------------------------------------------------------------------------
@kernel(inline=True, numpy_errors=True, allocates=False)
def _reach(dx, dy, dth, radius):
    """``L = |dp| + r |dtheta|``: the farthest any point of a body of radius ``r`` on ``q0 + t (dp, dtheta)`` travels in the step."""
    return math.sqrt(dx * dx + dy * dy) + radius * abs(dth)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _closing(nx, ny, dx, dy, radius, dth):
    """``mu = n . dp + r |dtheta|``: how far (per step) a point of that body moves along the unit normal ``n`` (CA bound)."""
    return nx * dx + ny * dy + radius * abs(dth)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _advance_bound(d, mu):
    """The advance a pair at distance ``d`` closing at ``mu`` allows (CA bound): ``(d - skin) / mu``.

    ``-1`` at a contact: the pair touches (``d <= 0``) or closes in (``mu > 0``) within ``2
    skin``; ``inf`` when it cannot close in (``mu <= 0``).  ``skin = CONTACT_SKIN``.
    """
    if d <= 0.0 or (mu > 0.0 and d <= 2.0 * CONTACT_SKIN):
        return -1.0
    if mu <= 0.0:
        return np.inf
    return (d - CONTACT_SKIN) / mu


#: What the advance an iteration found means (:func:`_advance_to`): go on, the step is done, the advance stalled.
CA_GO, CA_DONE, CA_STALL = 0, 1, 2


@kernel(inline=True, numpy_errors=True, allocates=False)
def _advance_to(t, tau, rem, it):
    """The next iterate of an advance ``tau`` (no contact) from ``t``, ``rem = 1 - t`` of the step left, ``it`` advances made.

    Returns ``(t', outcome)``: ``(1, CA_DONE)`` when ``tau`` covers the rest of the step
    (certified to the end); ``(t, CA_STALL)`` when it is below ``ADVANCE_MIN_STEP`` or
    ``ADVANCE_MAX_ITERS`` advances were made (the caller halts bodies there, a contact,
    conservatively); ``(t + tau, CA_GO)`` otherwise: the bodies move there and it iterates.
    """
    if tau >= rem:
        return 1.0, CA_DONE
    if tau < ADVANCE_MIN_STEP or it >= ADVANCE_MAX_ITERS:
        return t, CA_STALL
    return t + tau, CA_GO


@kernel(inline=True, numpy_errors=True, allocates=False)
def _scan_static(cache, near, nr, reach, dx, dy, radius, dth, tau):
    """The CA bound over a robot's static candidates: the pairs in ``near``'s slots with ``cache`` distance ``<= reach``.

    Returns ``(tau', p)``: ``tau' = min(tau, bounds)`` and ``p`` the first pair that set it
    (``-1``: none did), or ``(-1, p)`` at the first contact (:func:`_advance_bound`).  The
    robot moves by ``(dx, dy, dth)`` per step; pair ``(i, a)`` is ``cache[i * M + a]``.
    """
    M = near.shape[0] - 1
    lim_p = -1
    for i in range(nr):
        for a in range(near[0]):
            p = i * M + a
            d = cache[p, 0]
            if not d <= reach:
                continue  # not a candidate (or dropped out)
            s = _advance_bound(d, _closing(cache[p, 1], cache[p, 2], dx, dy, radius, dth))
            if s < 0.0:
                return -1.0, p
            if s < tau:
                tau = s
                lim_p = p
    return tau, lim_p


@kernel(inline=True, numpy_errors=True, allocates=False)
def _update_static(RW, roff, W, woff, cache, near, reach):
    """GJK again, at the robot's new placement ``RW``, of its static candidates (``cache <= reach``)."""
    nr = roff.shape[0] - 1
    M = near.shape[0] - 1
    for i in range(nr):
        for a in range(near[0]):
            p = i * M + a
            if cache[p, 0] <= reach:
                _pair_gjk(RW, roff, W, woff, i, near[1 + a], p, cache)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _meets_static(RW, roff, W, woff, cache, near, reach):
    """Whether the placed robot ``RW`` meets a static part of its pairs within ``reach`` (contact test, seed F.2).

    The final check of a step: the CA bound rules it out beyond round-off, and a caller
    that finds a contact puts the bodies back at their start of the step.
    """
    nr = roff.shape[0] - 1
    M = near.shape[0] - 1
    for i in range(nr):
        for a in range(near[0]):
            if cache[i * M + a, 0] <= reach:
                j = near[1 + a]
                if _intersects_convex(RW[roff[i] : roff[i + 1]], W[woff[j] : woff[j + 1]]):
                    return True
    return False


@kernel(inline=True, numpy_errors=True, allocates=False)
def _advance(robot, world, cutoff, x, y, th, dx, dy, dth, pc):
    """Conservative advancement along ``q(t) = q0 + t (dx, dy, dth)``, ``t`` in [0, 1].

    ``robot``, ``world`` and ``pc`` are the bundles :class:`RobotParts`, :class:`WorldParts`
    and :class:`PairCache`.  ``pc.cache`` and ``pc.near`` hold the pair distances at ``q0`` in slots, as
    :func:`_pair_distances_near` with ``cutoff`` leaves them (a part without a slot
    was not computed: its lower bound exceeds ``cutoff + CONTACT_SKIN``); ``pc.RW`` is
    scratch.  Pairs that can be reached in the step (distance at most
    ``reach = |dp| + r |dtheta| + 2 CONTACT_SKIN``) are the candidates.  When ``reach
    > cutoff``, a part without a slot whose lower bound is within ``reach`` is
    computed first, into the next free slot (if none is free the robot does not
    move: ``(0, True, 0)``; never in the environments, whose cutoff exceeds any
    step's reach, :func:`polyworld.envs._kernels._sense_cutoff`); the others are
    farther than ``reach``.  Each iteration recomputes the candidates at the new pose;
    one found farther than ``reach`` there stays farther than ``CONTACT_SKIN`` over
    the rest of the step and drops out.  On return ``cache`` holds the candidates'
    distances at the last pose computed (the other slots are stale).  The results
    do not depend on the order the slots are visited in.

    Returns ``(t, collided, iterations)``: the robot ends at ``q(t)``; ``collided``
    when it stopped at contact before ``t = 1``.  The CA bound of the module
    docstring certifies every pair at least ``CONTACT_SKIN`` apart along the way.
    """
    R, roff, radius = robot
    W, woff, wb = world.W, world.woff, world.wb
    cache, near, RW = pc
    L = _reach(dx, dy, dth, radius)
    if L == 0.0:
        return 1.0, False, 0
    nr = roff.shape[0] - 1
    K = woff.shape[0] - 1
    M = near.shape[0] - 1
    reach = L + 2.0 * CONTACT_SKIN
    ncand = 0
    for a in range(near[0]):
        for i in range(nr):
            if cache[i * M + a, 0] <= reach:
                ncand += 1
    if reach > cutoff:  # pairs not computed may be within reach (never in the environments: _sense_cutoff)
        placed = False
        n0 = near[0]
        a = 0  # walks the slots' parts (ascending) beside j
        for j in range(K):
            while a < n0 and near[1 + a] < j:
                a += 1
            if nr == 0 or (a < n0 and near[1 + a] == j) or _far(wb, j, x, y, radius, reach + CONTACT_SKIN):
                continue  # computed already (in a slot), or out of reach
            if near[0] >= M:
                return 0.0, True, 0  # no free slot: do not move (never in the environments)
            if not placed:
                _place(R, x, y, th, RW)
                placed = True
            q = near[0]
            for i in range(nr):
                _pair_gjk(RW, roff, W, woff, i, j, i * M + q, cache)
                if cache[i * M + q, 0] <= reach:
                    ncand += 1
            near[1 + q] = j
            near[0] = q + 1
    if ncand == 0:
        return 1.0, False, 0
    t = 0.0
    it = 0
    collided = False
    while True:
        rem = 1.0 - t
        tau, _p = _scan_static(cache, near, nr, reach, dx, dy, radius, dth, rem)
        if tau < 0.0:  # a contact
            collided = True
            break
        t, outcome = _advance_to(t, tau, rem, it)
        if outcome != CA_GO:
            collided = outcome == CA_STALL
            break
        it += 1
        _place(R, x + t * dx, y + t * dy, th + t * dth, RW)
        _update_static(RW, roff, W, woff, cache, near, reach)
    return t, collided, it


@kernel(inline=True, numpy_errors=True, allocates=False)
def _place_at(robot, world, cutoff, x, y, th, dx, dy, dth, t, pc):
    """Place the robot at ``q(t) = q0 + t (dx, dy, dth)`` and compute its pair distances there (the end of a step).

    :func:`_pair_distances_near` with cutoff ``max(cutoff, reach)``, ``reach = |dp| + r
    |dtheta| + 2 CONTACT_SKIN``: every pair the step could have reached gets a slot, for
    the final contact test.  Returns ``(x', y', theta', reach, cut)``, the angle unwrapped.
    """
    reach = _reach(dx, dy, dth, robot.radius) + 2.0 * CONTACT_SKIN
    cut = max(cutoff, reach)
    nx_ = x + t * dx
    ny_ = y + t * dy
    nth = th + t * dth
    _place(robot.R, nx_, ny_, nth, pc.RW)
    _pair_distances_near(robot, world, nx_, ny_, cut, pc)
    return nx_, ny_, nth, reach, cut


@kernel(inline=True, numpy_errors=True, allocates=False)
def _move(robot, world, cutoff, state, dx, dy, dth, pc):
    """Move the robot at ``state[0:3]`` by ``(dx, dy, dth)`` with continuous collision.

    ``robot``, ``world`` and ``pc`` are :class:`RobotParts`, :class:`WorldParts` and
    :class:`PairCache`, named or plain tuples.  ``pc.cache`` and ``pc.near`` hold the pair
    distances at the start pose in slots, as :func:`_pair_distances_near` leaves them for
    ``cutoff`` (or all pairs, part ``j`` in slot ``j``); ``pc.RW`` is scratch.  Updates
    ``state[0:3]`` to the final pose and ``cache`` and ``near`` to the pair distances there by
    :func:`_pair_distances_near` with cutoff ``max(cutoff, reach)`` (``cutoff = inf``:
    every pair); ``RW`` holds the robot's placed vertices on return.  Returns
    ``(t, collided)``.  (The distances are recomputed even when the robot did not
    move: the cache was computed at the previous step's unwrapped heading, and
    reusing it would change results in the last bits.)
    The final pose is verified with the contact test; were it to intersect
    anything (it cannot, by the CA bound, beyond round-off), the robot is put back
    at its start pose, which was verified by the previous step.
    """
    robot = RobotParts(*robot)
    world = WorldParts(*world)
    pc = PairCache(*pc)
    R, roff, radius = robot
    cache, near, RW = pc
    x = state[0]
    y = state[1]
    th = state[2]
    t, collided, _it = _advance(robot, world, cutoff, x, y, th, dx, dy, dth, pc)
    nx_, ny_, nth, reach, cut = _place_at(robot, world, cutoff, x, y, th, dx, dy, dth, t, pc)
    # verify with the contact test (seed F.2) every pair the motion could reach (the
    # parts without a slot are farther than cut >= reach)
    if _meets_static(RW, roff, world.W, world.woff, cache, near, reach):
        t = 0.0
        collided = True
        nx_, ny_, nth = x, y, th
        _place(R, x, y, th, RW)
        _pair_distances_near(robot, world, x, y, cut, pc)
    state[0] = nx_
    state[1] = ny_
    state[2] = _wrap_angle(nth)
    return t, collided


# ---------------------------------------------------------------------------------
# public wrappers
# ---------------------------------------------------------------------------------
def part_bounds(W, woff) -> np.ndarray:
    """Broad-phase bounds of packed convex parts: ``BOUND_STRIDE`` floats per part, flat.

    Part ``j``'s entries ``[7 j : 7 j + 7]`` are ``(c_x, c_y, rho, x_min, y_min, x_max,
    y_max)``: its axis-aligned bounding box and the circle about the box centre
    through its farthest vertex.  The motion kernels skip GJK for pairs whose lower
    bound from these exceeds what the step needs (module docstring).

    Examples
    --------
    >>> from polyworld.geometry.polygon import Polygon
    >>> V, off, _ = pack_parts([Polygon.box(2, 1)])
    >>> part_bounds(V, off).round(4).tolist()
    [0.0, 0.0, 1.118, -1.0, -0.5, 1.0, 0.5]
    """
    W = np.ascontiguousarray(W, dtype=np.float64)
    woff = np.ascontiguousarray(woff, dtype=np.int64)
    out = np.zeros(BOUND_STRIDE * (woff.shape[0] - 1))
    _part_bounds(W, woff, out)
    return out


def slots_for(grid, gcells, radius, cutoff) -> int:
    """Slots an environment's cache needs: :func:`polyworld.geometry.grid.grid_capacity` for the broad phase's query.

    The query of :func:`_pair_distances_near` has half side ``cutoff + CONTACT_SKIN +
    radius``; at least one slot.
    """
    return max(1, grid_capacity(grid, gcells, cutoff + CONTACT_SKIN + radius))


def world_grid(wb) -> tuple[np.ndarray, np.ndarray]:
    """The part grid (:func:`polyworld.geometry.grid.part_grid`) over the boxes of broad-phase bounds ``wb`` (:func:`part_bounds`).

    The motion kernels' ``(grid, gcells)`` arguments; built once per world.
    """
    B = np.asarray(wb, dtype=np.float64).reshape(-1, BOUND_STRIDE)[:, 3:7]
    return part_grid(B)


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

    >>> from polyworld.geometry.polygon import Polygon
    >>> wall = Polygon.box(0.005, 4, center=(2.0, 0.0))
    >>> r = advance(Polygon.box(1, 1), [wall], (0, 0, 0), (3, 0, 0))
    >>> r.collided, round(float(r.pose[0]), 5), r.clearance < 1e-5
    (True, 1.4975, True)
    """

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
    wb = part_bounds(W, woff)
    grid, gcells = world_grid(wb)
    K = woff.shape[0] - 1
    near = np.concatenate([[K], np.arange(K)]).astype(np.int64)  # every pair computed above: part j in slot j
    robot, world, pc = RobotParts(Rv, roff, R.radius), WorldParts(W, woff, wb, grid, gcells), PairCache(cache, near, RW)
    t, collided = _move(robot, world, math.inf, state, dq[0], dq[1], dq[2], pc)
    return AdvanceResult(state, float(t), bool(collided), float(np.min(cache[:, 0])))


def _integrate_delta(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """``q + dq`` with the angle wrapped (helper of :func:`advance`)."""
    return np.array([q[0] + dq[0], q[1] + dq[1], float(_wrap_angle(q[2] + dq[2]))])
