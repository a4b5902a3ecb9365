"""Continuous collision of K robots among static obstacles and each other: joint CA on relative motion.

Conservative advancement (Mirtich 1996, sec. 2.3.2; Tang, Kim & Manocha, ICRA 2009,
sec. III-B, eq. 6) as :mod:`polyworld.sim.sweep` applies it to one robot and scripted
obstacles, here for K robots, each on its own straight line in SE(2) over the step,
``q_k(t) = q_k + t dq_k`` (``t`` in [0, 1], the step fraction; seed F.5 gives the
distances).

Bounds
------
For a (robot part, static part) pair at GJK distance ``d`` with unit normal ``n``
from the robot's witness point towards the obstacle's, the robot's points move along
``n`` by at most ``s mu`` over a time ``s``, ``mu = n.dp_k + r |dtheta_k|``
(:func:`polyworld.sim.motion._closing`), so ``d(t + s) >= d(t) - s mu``.

For a (part of robot a, part of robot b) pair with normal ``n`` from a's witness point
towards b's, every point of a moves along ``n`` by at most ``s mu_a`` and every point
of b along ``-n`` by at most ``s mu_b``, so the separation along the fixed ``n`` (a
lower bound on the distance) stays at least ``d - s (mu_a + mu_b)``:

    mu = n.dp_a + r |dth_a| - n.dp_b + r |dth_b|                (relative CA bound)

(C2A's ``mu`` for two moving bodies, the bound of :func:`polyworld.sim.sweep._advance_two`).
A halted robot contributes 0.

The joint advance
-----------------
All robots that still move advance together by ``s = min over pairs (d - skin) / mu``
(``skin = CONTACT_SKIN``; pairs with ``mu <= 0`` cannot close in), so every pair stays
at least ``skin`` apart at every iterate and, by the bounds, in between.  A pair
closing in (``mu > 0``) within ``2 skin`` is a contact: its moving robots halt there
for the rest of the step (each of them reports a collision) and the others go on.  An
advance below ``ADVANCE_MIN_STEP`` halts the robots of the pair that limits it;
``ADVANCE_MAX_ITERS`` advances halt every robot.  Candidates: a static pair within the
robot's reach ``L_k + 2 skin`` (``L_k = |dp_k| + r |dth_k|``, the farthest any of its
points travels; one found farther than that on the path drops out, as in
:func:`polyworld.sim.motion._advance`); a robot pair whose bounding discs (radius ``r``
about the reference points) are within ``L_a + L_b + 3 skin``.  Any other pair is
farther apart at the start than its two bodies can travel towards each other, so it
cannot meet within the step.

Why nothing tunnels: no pair's distance can reach 0 between two certified iterates,
however thin or fast the bodies, since each advance is bounded by every pair that can
meet.  The final configuration is verified with the contact test (seed F.2); were it
to fail (it cannot, by the bounds, beyond round-off), every robot goes back to its
start of the step.

The kernels take the robots' shape and the static world as the bundles of
:mod:`polyworld.sim.motion` (:class:`~polyworld.sim.motion.RobotParts`,
:class:`~polyworld.sim.motion.WorldParts`) and the K robots' working arrays as one more,
:class:`Fleet`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from polyworld._numba import kernel
from polyworld.constants import ADVANCE_MAX_ITERS, CONTACT_SKIN
from polyworld.geometry.contact import _intersects_convex  # contact test of seed F.2
from polyworld.geometry.gjk import _gjk2d_range  # GJK distance of seed F.5
from polyworld.sim import motion as core  # the conservative-advancement core

__all__ = []


class Fleet(NamedTuple):
    """The K robots' working arrays (leading axis: the robot)."""

    #: float64 (K, n, 2): each robot's placed vertices
    RWs: np.ndarray
    #: each robot's static pair distances in slots (:class:`polyworld.sim.motion.PairCache`'s ``cache`` and ``near``)
    caches: np.ndarray
    nears: np.ndarray
    #: float64 (K, K, parts^2, 7) and bool (K, K): the robot pairs (:func:`_robot_pairs`)
    rr: np.ndarray
    near: np.ndarray
    #: float64 (K,), bool (K,): the fraction each robot performed, whether it stopped at a contact
    tr: np.ndarray
    coll: np.ndarray
    #: float64 (K, 3): the start poses of the step (scratch of the roll back)
    X0: np.ndarray


@kernel(numpy_errors=True, allocates=False)
def _robot_pair_gjk(RWa, RWb, roff, i, j, row):
    """GJK distance of part ``i`` of placed robot ``RWa`` and part ``j`` of ``RWb`` into ``row`` (the cache layout)."""
    d, ax, ay, bx, by, _nx, _ny, _it, _st = _gjk2d_range(RWa, roff[i], roff[i + 1], RWb, roff[j], roff[j + 1])
    row[0] = d
    if d > 0.0:
        row[1] = (bx - ax) / d
        row[2] = (by - ay) / d
    else:
        row[1] = 0.0
        row[2] = 0.0
    row[3] = ax
    row[4] = ay
    row[5] = bx
    row[6] = by


@kernel(numpy_errors=True, allocates=False)
def _robot_pairs(RWs, roff, radius, X, alive, cutoff, rr, near):
    """GJK rows of every part pair of every robot pair ``a < b`` whose discs come within ``cutoff``.

    ``rr[a, b, i * nr + j]`` (robot a's part i, robot b's part j; normal from a towards
    b); ``near[a, b]`` says whether it was computed (else the pair is farther than
    ``cutoff``: the discs of radius ``radius`` about the reference points are).
    """
    N = X.shape[0]
    nr = roff.shape[0] - 1
    for a in range(N):
        for b in range(N):
            near[a, b] = False
    for a in range(N):
        if not alive[a]:
            continue
        for b in range(a + 1, N):
            if not alive[b]:
                continue
            ex = X[a, 0] - X[b, 0]
            ey = X[a, 1] - X[b, 1]
            if math.sqrt(ex * ex + ey * ey) - 2.0 * radius > cutoff:
                continue
            near[a, b] = True
            for i in range(nr):
                for j in range(nr):
                    _robot_pair_gjk(RWs[a], RWs[b], roff, i, j, rr[a, b, i * nr + j])


@kernel(numpy_errors=True, allocates=False)
def _sweep_robots(robot, world, X, D, alive, fleet):
    """Advance every alive robot ``k`` along ``X[k] + t D[k]`` jointly, to the first contacts (module docstring).

    ``robot``, ``world`` and ``fleet`` are the bundles of the module docstring (names below
    are :class:`Fleet`'s fields).  On entry ``RWs[k]`` holds robot k placed at ``X[k]``, ``caches[k]`` / ``nears[k]`` its
    static pair distances there in slots, as :func:`polyworld.sim.motion._pair_distances_near`
    leaves them (exact within its reach; pair (part i, slot a) at ``i * Ms + a``).
    ``rr`` / ``near`` are scratch (:func:`_robot_pairs`).  On return ``tr[k]`` is the fraction robot k performed,
    ``coll[k]`` whether it stopped at a contact; ``RWs`` holds the robots at their last
    placement.  Returns the number of advances.  A robot not ``alive`` is not a body.
    """
    R, roff, radius = robot
    W, woff = world.W, world.woff
    RWs, caches, nears, rr, near, tr, coll, _X0 = fleet
    N = X.shape[0]
    nr = roff.shape[0] - 1
    npp = nr * nr
    # L_k = |dp_k| + r |dth_k|: the farthest any point of robot k travels in the step; Lmax over the robots
    Lmax = 0.0
    for k in range(N):
        tr[k] = 1.0
        coll[k] = False
    for k in range(N):
        if alive[k]:
            Lmax = max(Lmax, core._reach(D[k, 0], D[k, 1], D[k, 2], radius))
    if Lmax == 0.0:
        return 0
    # candidates of the robot pairs: discs within L_a + L_b + 3 skin (the static ones: cache <= reach)
    _robot_pairs(RWs, roff, radius, X, alive, 2.0 * Lmax + 3.0 * CONTACT_SKIN, rr, near)
    for a in range(N):
        for b in range(a + 1, N):
            if near[a, b]:
                La = core._reach(D[a, 0], D[a, 1], D[a, 2], radius)
                Lb = core._reach(D[b, 0], D[b, 1], D[b, 2], radius)
                ex = X[a, 0] - X[b, 0]
                ey = X[a, 1] - X[b, 1]
                if math.sqrt(ex * ex + ey * ey) - 2.0 * radius > La + Lb + 3.0 * CONTACT_SKIN:
                    near[a, b] = False
    # tr[k] < 0 encodes "still moving" during the loop (set to the fraction when it halts)
    for k in range(N):
        if alive[k] and core._reach(D[k, 0], D[k, 1], D[k, 2], radius) > 0.0:
            tr[k] = -1.0
    t = 0.0
    it = 0
    while True:
        rem = 1.0 - t
        tau = rem
        lim_a = -1
        lim_b = -1
        event = False
        nmov = 0
        for k in range(N):
            if tr[k] >= 0.0:
                continue
            nmov += 1
            reach = core._reach(D[k, 0], D[k, 1], D[k, 2], radius) + 2.0 * CONTACT_SKIN
            s, p = core._scan_static(caches[k], nears[k], nr, reach, D[k, 0], D[k, 1], radius, D[k, 2], tau)
            if s < 0.0:  # a contact
                event = True
                tr[k] = t
                coll[k] = True
                break
            if p >= 0:
                tau = s
                lim_a = k
                lim_b = -1
        if nmov == 0:
            break
        if event:
            continue
        for a in range(N):
            if event:
                break
            for b in range(a + 1, N):
                if not near[a, b]:
                    continue
                ma = tr[a] < 0.0
                mb = tr[b] < 0.0
                if not (ma or mb):
                    continue
                for q in range(npp):
                    row = rr[a, b, q]
                    d = row[0]
                    mu = 0.0
                    if ma:
                        mu += core._closing(row[1], row[2], D[a, 0], D[a, 1], radius, D[a, 2])
                    if mb:
                        mu += core._closing(-row[1], -row[2], D[b, 0], D[b, 1], radius, D[b, 2])
                    s = core._advance_bound(d, mu)
                    if s < 0.0:  # a contact
                        event = True
                        break
                    if s < tau:
                        tau = s
                        lim_a = a
                        lim_b = b
                if event:
                    # both bodies of the pair stop there; a robot already at rest was hit: it collided too
                    if ma:
                        tr[a] = t
                    if mb:
                        tr[b] = t
                    coll[a] = True
                    coll[b] = True
                    break
        if event:
            continue
        t, outcome = core._advance_to(t, tau, rem, it)
        if outcome == core.CA_DONE:
            break
        if outcome == core.CA_STALL:
            if it >= ADVANCE_MAX_ITERS or lim_a < 0:
                for k in range(N):
                    if tr[k] < 0.0:
                        tr[k] = t
                        coll[k] = True
                break
            if tr[lim_a] < 0.0:
                tr[lim_a] = t
            coll[lim_a] = True
            if lim_b >= 0:
                if tr[lim_b] < 0.0:
                    tr[lim_b] = t
                coll[lim_b] = True
            continue
        it += 1
        for k in range(N):
            if tr[k] < 0.0:
                core._place(R, X[k, 0] + t * D[k, 0], X[k, 1] + t * D[k, 1], X[k, 2] + t * D[k, 2], RWs[k])
        for k in range(N):
            if tr[k] < 0.0:
                reach = core._reach(D[k, 0], D[k, 1], D[k, 2], radius) + 2.0 * CONTACT_SKIN
                core._update_static(RWs[k], roff, W, woff, caches[k], nears[k], reach)
        for a in range(N):
            for b in range(a + 1, N):
                if near[a, b] and (tr[a] < 0.0 or tr[b] < 0.0):
                    for i in range(nr):
                        for j in range(nr):
                            _robot_pair_gjk(RWs[a], RWs[b], roff, i, j, rr[a, b, i * nr + j])
    for k in range(N):
        if tr[k] < 0.0:
            tr[k] = t
    return it


@kernel(numpy_errors=True, allocates=False)
def _move_robots(robot, world, cutoff, X, D, alive, fleet):
    """Move every alive robot ``X[k]`` by ``D[k]`` with joint continuous collision (:func:`_sweep_robots`).

    ``robot``, ``world`` and ``fleet`` as :func:`_sweep_robots` takes them (named or plain tuples).
    ``caches[k]`` / ``nears[k]`` must hold robot k's static pair distances at ``X[k]`` as
    :func:`polyworld.sim.motion._pair_distances_near` leaves them with ``cutoff`` (at least
    every robot's reach) and the world's part grid ``(grid, gcells)``.  On return ``X``
    holds the final poses (angles wrapped), ``RWs`` / ``caches`` / ``nears`` the
    placements and static distances there (same cutoff), and
    ``rr`` / ``near`` the robot pairs within ``cutoff`` (:func:`_robot_pairs`).  The
    final configuration is verified with the contact test (seed F.2); were any pair to
    meet, every robot goes back to ``X0`` (its start, copied here) with a collision.
    """
    robot, world, fleet = core.RobotParts(*robot), core.WorldParts(*world), Fleet(*fleet)
    R, roff, radius = robot
    W, woff = world.W, world.woff
    RWs, caches, nears, rr, near, tr, coll, X0 = fleet
    N = X.shape[0]
    nr = roff.shape[0] - 1
    for k in range(N):
        for c in range(3):
            X0[k, c] = X[k, c]
        if alive[k]:
            core._place(R, X[k, 0], X[k, 1], X[k, 2], RWs[k])
    _sweep_robots(robot, world, X, D, alive, fleet)
    for k in range(N):
        if alive[k]:
            for c in range(3):
                X[k, c] = X0[k, c] + tr[k] * D[k, c]
            core._place(R, X[k, 0], X[k, 1], X[k, 2], RWs[k])
            core._pair_distances_near(robot, world, X[k, 0], X[k, 1], cutoff, core.PairCache(caches[k], nears[k], RWs[k]))
    _robot_pairs(RWs, roff, radius, X, alive, cutoff, rr, near)
    bad = False
    for k in range(N):
        if alive[k] and core._meets_static(RWs[k], roff, W, woff, caches[k], nears[k], cutoff):
            bad = True
    for a in range(N):
        for b in range(a + 1, N):
            if near[a, b]:
                for i in range(nr):
                    for j in range(nr):
                        if _intersects_convex(RWs[a][roff[i] : roff[i + 1]], RWs[b][roff[j] : roff[j + 1]]):
                            bad = True
    if bad:
        for k in range(N):
            if alive[k]:
                if tr[k] > 0.0:
                    coll[k] = True
                tr[k] = 0.0
                for c in range(3):
                    X[k, c] = X0[k, c]
                core._place(R, X[k, 0], X[k, 1], X[k, 2], RWs[k])
                core._pair_distances_near(robot, world, X[k, 0], X[k, 1], cutoff, core.PairCache(caches[k], nears[k], RWs[k]))
        _robot_pairs(RWs, roff, radius, X, alive, cutoff, rr, near)
    for k in range(N):
        X[k, 2] = core._wrap_angle(X[k, 2])
    return bad
