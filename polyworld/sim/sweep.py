"""Continuous collision of a moving robot against static and moving obstacles: CA on relative motion.

Conservative advancement (Mirtich, "Impulse-based dynamic simulation of rigid body
systems", PhD thesis, Berkeley 1996, sec. 2.3.2; Tang, Kim & Manocha, "C2A: controlled
conservative advancement for continuous collision detection of polygonal models",
ICRA 2009, sec. III-B, eq. 6) generalised from :mod:`polyworld.sim.motion` (one moving body
against fixed ones) to two moving bodies.

The relative-motion bound
-------------------------
Let convex bodies ``A`` and ``B`` be at GJK distance ``d`` (seed F.5) with unit normal
``n`` from ``A``'s witness point towards ``B``'s, so that ``min_{b in B} n.b -
max_{a in A} n.a = d`` (the normal separates them).  Over a time ``s`` (step fractions)
every point ``a`` of ``A`` moves along ``n`` by at most ``s mu_A`` and every point ``b``
of ``B`` along ``-n`` by at most ``s mu_B``, so the separation along the fixed ``n``, a
lower bound on the distance, stays at least ``d - s (mu_A + mu_B)``:

    d(t + s) >= d(t) - s mu,    mu = mu_A + mu_B                      (relative CA bound)

with, per body and per unit of step fraction,

* a body moving along ``q(t) = q0 + t (dp, dtheta)`` (the robot; radius ``r`` about its
  reference point): ``mu_A = n.dp + r |dtheta|`` (:func:`polyworld.sim.motion._closing`; the rotation
  moves a point by at most ``r |dtheta|``, in any direction);
* a body on a script (:mod:`polyworld.sim.moving`), clock running at ``dtau`` seconds per
  step fraction: ``mu_B = dtau * _mover_closing(-n)``, the largest speed of its
  points along ``-n`` over the rest of the step (translation along ``-n`` plus
  ``|rate| rho``);
* a body at rest (static, or halted): 0.

This is C2A's ``mu = n.(v_A - v_B) + |w_A| r_A + |w_B| r_B`` with the translation term
taken as the maximum over the step.  It is what the multi-robot case needs too: two
robots are two bodies of the first kind, ``mu = n.dp_A + r_A |dth_A| - n.dp_B + r_B
|dth_B|`` (:func:`_advance_two`, :func:`time_of_contact`: two convex bodies, each on
its own SE(2) line over the step).

Advancing all bodies together by ``s = (d - skin) / mu`` over every pair (``skin =
CONTACT_SKIN``) keeps every pair at least ``skin`` apart; pairs with ``mu <= 0`` cannot
close in.  Why nothing tunnels: each advance is certified by the bound above for
every pair that could touch within the step (the others are farther than the sum of
their bodies' reaches at the start, by the broad phase), so no pair's distance ever
reaches 0 between two iterates, however thin or fast the bodies.

Contact and halting
-------------------
A pair closing in (``mu > 0``) within ``2 skin`` is a contact: both of its bodies halt
there for the rest of the step (the robot stops: a collision; a moving obstacle halts
too, its script clock paused, so an obstacle pushing into a robot that cannot move
away never overlaps it: it waits, and the step reports the collision).  A halted body
contributes 0 to every ``mu`` from then on, so the others go on advancing.  An
advance below ``ADVANCE_MIN_STEP`` halts the bodies of the pair that limits it;
``ADVANCE_MAX_ITERS`` advances halt everything.  Every halt reports a collision of
the robot, because every pair involves it.  The final configuration is verified by
the contact test (seed F.2); were it to fail (it cannot, by the bound, beyond
round-off), the caller puts every body back at the start of the step.

The kernels take the robot, the static world and its pair cache as the bundles of
:mod:`polyworld.sim.motion` (:class:`~polyworld.sim.motion.RobotParts`,
:class:`~polyworld.sim.motion.WorldParts`, :class:`~polyworld.sim.motion.PairCache`) and the
moving obstacles as two more: :class:`Movers` (shared, read only) and :class:`Motion`
(one environment's clocks, placements, pair cache and scratch).  Their fields ``first_id``,
``vel_scale``, ``horizon``, ``best`` and ``bestp`` serve the observation of
:mod:`polyworld.envs._dynamic`; the sweep reads the others.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from polyworld._numba import kernel
from polyworld.constants import ADVANCE_MAX_ITERS, ADVANCE_MIN_STEP, CONTACT_SKIN
from polyworld.geometry.contact import _intersects_convex
from polyworld.geometry.gjk import _gjk2d_range  # GJK distance of seed F.5
from polyworld.sim import motion as core  # the conservative-advancement core
from polyworld.sim.moving import M_VMAX, _mover_closing, _place_mover

__all__ = ["advance_moving", "MovingAdvanceResult", "time_of_contact"]


class Movers(NamedTuple):
    """The moving obstacles of a world (:func:`polyworld.sim.moving.pack_moving`); the kernels only read them."""

    #: the obstacles' convex parts in their local frames, part offsets, owning obstacle
    ML: np.ndarray
    moff: np.ndarray
    mowner: np.ndarray
    #: trajectories (``polyworld.sim.moving.M_*`` rows) and the patrols' waypoints
    MP: np.ndarray
    WP: np.ndarray
    #: obstacle index of moving obstacle 0 in an observation (static obstacles and walls come first)
    first_id: int
    #: relative speeds in an observation are divided by this (robot point speed plus the fastest obstacle's)
    vel_scale: float
    #: seconds of script per step (dt) and a start's clearance horizon in seconds
    dtau: float
    horizon: float


class Motion(NamedTuple):
    """One environment's moving-obstacle arrays (a vector environment's: a leading axis of environments)."""

    #: float64 (M,): each obstacle's script time
    clock: np.ndarray
    #: float64 like Movers.ML: the parts placed at ``clock``; their broad-phase bounds (7 per part)
    MW: np.ndarray
    mwb: np.ndarray
    #: float64 (robot parts x moving parts, 7): pair distances at the current configuration (inf beyond the cutoff)
    mcache: np.ndarray
    #: float64 (M,) scratch of the sweep: halt fractions, broad-phase limits
    halt: np.ndarray
    lim: np.ndarray
    #: scratch of an observation: each obstacle's nearest pair (float distance, int pair code)
    best: np.ndarray
    bestp: np.ndarray


@kernel(numpy_errors=True, allocates=False)
def _mover_pairs(RW, roff, radius, x, y, MW, moff, mowner, mwb, lim, mcache):
    """GJK distances of the (robot part, moving part) pairs the broad phase puts within ``lim[m]``; ``inf`` the others.

    ``mcache[i * KM + j]`` as :func:`polyworld.sim.motion._pair_distances` lays it out (KM
    moving parts); ``lim[m]`` per moving obstacle ``m``.
    """
    nr = roff.shape[0] - 1
    KM = moff.shape[0] - 1
    for j in range(KM):
        m = mowner[j]
        if core._far(mwb, j, x, y, radius, lim[m] + CONTACT_SKIN):
            for i in range(nr):
                mcache[i * KM + j, 0] = np.inf
        else:
            for i in range(nr):
                core._pair_gjk(RW, roff, MW, moff, i, j, i * KM + j, mcache)


@kernel(numpy_errors=True, allocates=False)
def _sweep(robot, world, pc, mv, mo, x, y, th, dx, dy, dth):
    """Advance the robot along ``q0 + t (dx, dy, dth)`` and the moving obstacles along their scripts, jointly.

    ``robot``, ``world``, ``pc``, ``mv`` and ``mo`` are the bundles of the module docstring
    (names below are their fields).  ``t`` in [0, 1] is the fraction of the step; moving
    obstacle ``m``'s script time is ``clock[m] + t dtau`` while it moves (``dtau = mv.dtau``).  On entry ``RW``
    holds the robot placed at ``q0``, ``cache`` / ``near`` the static pair distances there
    in slots, as :func:`polyworld.sim.motion._pair_distances_near` leaves them (exact for
    every pair within the robot's reach ``|dp| + radius |dth| + 2 CONTACT_SKIN``), ``MW`` /
    ``mwb`` the moving parts placed at ``clock`` and their bounds; ``mcache`` (robot parts
    x moving parts, 7), ``halt`` (M, float) and ``lim`` (M, float) are scratch.

    Returns ``(t_robot, collided, iterations)``; ``halt[m]`` is the fraction at which
    obstacle ``m`` stopped (1: it ran the whole step).  On return ``RW``, ``MW`` and
    ``mwb`` hold the final placements; ``cache`` / ``mcache`` the candidates'
    distances at the last iterate (others stale).  See the module docstring.
    """
    R, roff, radius = robot
    W, woff = world.W, world.woff
    cache, near, RW = pc
    ML, moff, mowner, MP, WP, dtau = mv.ML, mv.moff, mv.mowner, mv.MP, mv.WP, mv.dtau
    clock, MW, mwb, mcache, halt, lim = mo.clock, mo.MW, mo.mwb, mo.mcache, mo.halt, mo.lim
    M = MP.shape[0]
    nr = roff.shape[0] - 1
    Ms = near.shape[0] - 1  # static slots: pair (i, slot a) at i * Ms + a, slots a < near[0] in use
    ns = near[0]
    KM = moff.shape[0] - 1
    Lr = core._reach(dx, dy, dth, radius)
    reach = Lr + 2.0 * CONTACT_SKIN
    for m in range(M):
        halt[m] = 1.0
        lim[m] = Lr + dtau * MP[m, M_VMAX] + 2.0 * CONTACT_SKIN
    _mover_pairs(RW, roff, radius, x, y, MW, moff, mowner, mwb, lim, mcache)
    # candidates: static pairs within the robot's reach, moving pairs within lim (finite in mcache)
    robot_on = Lr > 0.0
    tr = 1.0
    ncand = 0
    if robot_on:
        for p in range(nr * Ms):
            if p % Ms < ns and cache[p, 0] <= reach:
                ncand += 1
    for p in range(nr * KM):
        if mcache[p, 0] < np.inf:
            ncand += 1
    # a robot at rest stays where it is; only moving obstacles can then come into contact
    moving = robot_on or M > 0
    if ncand == 0 or not moving:
        return 1.0, False, 0
    collided = False
    t = 0.0
    it = 0
    active = np.int64(0)
    for m in range(M):
        if halt[m] == 1.0:
            active += 1
    robot_moves = robot_on  # the robot's displacement still runs (else it rests at q(tr))
    rest = not robot_on  # at rest from the start: contacts still halt obstacles and report a collision
    while True:
        rem = 1.0 - t
        tau = rem
        lim_kind = -1
        lim_p = -1
        event = False
        if robot_moves:
            s, p = core._scan_static(cache, near, nr, reach, dx, dy, radius, dth, tau)
            if s < 0.0:  # a contact
                robot_moves = False
                tr = t
                collided = True
                continue
            if p >= 0:
                tau = s
                lim_kind = 0
                lim_p = p
        for p in range(nr * KM):
            d = mcache[p, 0]
            if not d < np.inf:
                continue
            m = mowner[p % KM]
            on_m = halt[m] == 1.0 and t < 1.0
            if not (robot_moves or on_m):
                continue
            nx = mcache[p, 1]
            ny = mcache[p, 2]
            mu = 0.0
            if robot_moves:
                mu += core._closing(nx, ny, dx, dy, radius, dth)
            if on_m:
                mu += dtau * _mover_closing(MP, WP, m, clock[m] + t * dtau, clock[m] + dtau, nx, ny)
            if d <= 0.0 or (mu > 0.0 and d <= 2.0 * CONTACT_SKIN):
                event = True
                if robot_moves:
                    robot_moves = False
                    tr = t
                if on_m:
                    halt[m] = t
                    active -= 1
                collided = True
                break
            if mu <= 0.0:
                continue
            s = (d - CONTACT_SKIN) / mu
            if s < tau:
                tau = s
                lim_kind = 1
                lim_p = p
        if event:
            continue
        if not robot_moves and active == 0:
            break
        t, outcome = core._advance_to(t, tau, rem, it)
        if outcome == core.CA_DONE:
            break
        if outcome == core.CA_STALL:
            collided = True
            if it >= ADVANCE_MAX_ITERS or lim_kind < 0:
                if robot_moves:
                    robot_moves = False
                    tr = t
                for m in range(M):
                    if halt[m] == 1.0:
                        halt[m] = t
                active = 0
                break
            if robot_moves:
                robot_moves = False
                tr = t
            if lim_kind == 1:
                m = mowner[lim_p % KM]
                if halt[m] == 1.0:
                    halt[m] = t
                    active -= 1
            continue
        it += 1
        if robot_moves:
            core._place(R, x + t * dx, y + t * dy, th + t * dth, RW)
        for m in range(M):
            if halt[m] == 1.0:
                _place_mover(ML, moff, MP, WP, m, clock[m] + t * dtau, MW, mwb)
        if robot_moves:
            core._update_static(RW, roff, W, woff, cache, near, reach)
        for p in range(nr * KM):
            if mcache[p, 0] < np.inf:
                m = mowner[p % KM]
                if robot_moves or halt[m] == 1.0:
                    core._pair_gjk(RW, roff, MW, moff, p // KM, p % KM, p, mcache)
    if robot_moves:
        tr = t
    if rest:
        tr = 1.0  # nothing of the robot's motion was asked: report it as done
    return tr, collided, it


@kernel(numpy_errors=True, allocates=False)
def _move_dynamic(robot, world, cutoff, state, dx, dy, dth, pc, mv, mo):
    """Step the robot at ``state[0:3]`` by ``(dx, dy, dth)`` and the moving obstacles by ``mv.dtau`` seconds of script.

    The bundles as :func:`_sweep` takes them, named or plain tuples.  :func:`_sweep`, then
    every body placed at its final configuration: the robot at ``q(t)`` (``state[0:3]``
    updated, angle wrapped), obstacle ``m`` at ``clock[m] + halt[m] dtau`` (``clock``
    updated).  ``cache`` must hold the static pair distances
    at the start pose in the slots of ``near`` (exact within the robot's reach; ``(grid,
    gcells)`` the world's part grid) and ``MW`` / ``mwb`` the moving parts at ``clock``;
    on return ``cache`` / ``near`` hold :func:`polyworld.sim.motion._pair_distances_near`
    at the final pose with cutoff ``max(cutoff, reach)`` and ``mcache`` the moving pairs
    within that cutoff (``inf`` beyond).  The final configuration is verified with the
    contact test (seed F.2); were it to fail, every body goes back to its start (verified by
    the previous step).  Returns ``(t, collided)``.
    """
    robot, world, pc = core.RobotParts(*robot), core.WorldParts(*world), core.PairCache(*pc)
    mv, mo = Movers(*mv), Motion(*mo)
    R, roff, radius = robot
    cache, near, RW = pc
    ML, moff, mowner, MP, WP, dtau = mv.ML, mv.moff, mv.mowner, mv.MP, mv.WP, mv.dtau
    clock, MW, mwb, mcache, halt, lim = mo.clock, mo.MW, mo.mwb, mo.mcache, mo.halt, mo.lim
    x = state[0]
    y = state[1]
    th = state[2]
    M = MP.shape[0]
    core._place(R, x, y, th, RW)
    tr, collided, _it = _sweep(robot, world, pc, mv, mo, x, y, th, dx, dy, dth)
    nx_, ny_, nth, reach, cut = core._place_at(robot, world, cutoff, x, y, th, dx, dy, dth, tr, pc)
    for m in range(M):
        _place_mover(ML, moff, MP, WP, m, clock[m] + halt[m] * dtau, MW, mwb)
        lim[m] = cut
    _mover_pairs(RW, roff, radius, nx_, ny_, MW, moff, mowner, mwb, lim, mcache)
    if _overlaps(RW, roff, world.W, world.woff, cache, near, reach, MW, moff, mcache):
        tr = 0.0
        collided = True
        nx_, ny_, nth = x, y, th
        core._place(R, x, y, th, RW)
        for m in range(M):
            halt[m] = 0.0
            _place_mover(ML, moff, MP, WP, m, clock[m], MW, mwb)
        core._pair_distances_near(robot, world, x, y, cut, pc)
        _mover_pairs(RW, roff, radius, x, y, MW, moff, mowner, mwb, lim, mcache)
    for m in range(M):
        clock[m] += halt[m] * dtau
    state[0] = nx_
    state[1] = ny_
    state[2] = core._wrap_angle(nth)
    return tr, collided


@kernel(numpy_errors=True, allocates=False)
def _advance_two(A, rA, qA, dqA, B, rB, qB, dqB, AW, BW):
    """Conservative advancement of two convex bodies, each on its own line in SE(2), to first contact.

    ``A`` and ``B`` are convex CCW vertex arrays in their local frames (radii ``rA``,
    ``rB`` about their reference points), placed at ``q_A(t) = q_A + t dq_A`` and
    ``q_B(t) = q_B + t dq_B``, ``t`` in [0, 1] (each of ``qA``, ``dqA``, ``qB``, ``dqB`` a
    tuple ``(x, y, theta)``); ``AW``, ``BW`` are scratch of their shapes.
    The relative CA bound of the module docstring with ``mu = _closing(n, A) +
    _closing(-n, B)`` (:func:`polyworld.sim.motion._closing`): the building block of robot-robot sweeps.  Returns ``(t,
    contact)``: the first ``t`` at which they come within ``2 CONTACT_SKIN`` closing in
    (``contact`` True), never closer than ``CONTACT_SKIN`` before; ``t = 1`` when they
    never meet in the step.  An advance below ``ADVANCE_MIN_STEP`` or
    ``ADVANCE_MAX_ITERS`` iterations count as contact (conservative).
    """
    xA, yA, thA = qA
    dxA, dyA, dthA = dqA
    xB, yB, thB = qB
    dxB, dyB, dthB = dqB
    t = 0.0
    it = 0
    while True:
        core._place(A, xA + t * dxA, yA + t * dyA, thA + t * dthA, AW)
        core._place(B, xB + t * dxB, yB + t * dyB, thB + t * dthB, BW)
        d, ax, ay, bx, by, _nx, _ny, _it, _st = _gjk2d_range(AW, 0, AW.shape[0], BW, 0, BW.shape[0])
        if d <= 0.0:
            return t, True
        nx = (bx - ax) / d
        ny = (by - ay) / d
        s = core._advance_bound(d, core._closing(nx, ny, dxA, dyA, rA, dthA) + core._closing(-nx, -ny, dxB, dyB, rB, dthB))
        if s < 0.0:  # a contact
            return t, True
        if s >= 1.0 - t:  # inf: the pair cannot close in
            return 1.0, False
        if s < ADVANCE_MIN_STEP or it >= ADVANCE_MAX_ITERS:
            return t, True
        t += s
        it += 1


def time_of_contact(A, B, pose_a, delta_a, pose_b, delta_b) -> tuple[float, bool]:
    """First contact of convex ``A`` and ``B`` moving along ``pose + t delta`` each, ``t`` in [0, 1].

    Returns ``(t, contact)`` of :func:`_advance_two`: they stay at least
    ``CONTACT_SKIN`` apart for every fraction below ``t``; ``contact`` when they come
    into contact at ``t`` (else ``t = 1``).  Both must be convex and apart at ``t = 0``.

    Examples
    --------
    Two unit boxes 3 apart (a gap of 2), each driving 2 towards the other, meet at t = 1/2:

    >>> from polyworld.geometry.polygon import Polygon
    >>> t, hit = time_of_contact(Polygon.box(1, 1), Polygon.box(1, 1), (0, 0, 0), (2, 0, 0), (3, 0, 0), (-2, 0, 0))
    >>> hit, round(t, 6)
    (True, 0.5)
    """
    from polyworld.errors import GeometryError
    from polyworld.geometry.polygon import as_polygon
    from polyworld.geometry.se2 import as_pose

    PA, PB = as_polygon(A, name="A"), as_polygon(B, name="B")
    for P, name in ((PA, "A"), (PB, "B")):
        if not P.is_convex:
            raise GeometryError(f"{name} (current value: {P!r}) must be convex (use its convex parts)")
    qa, qb = as_pose(pose_a), as_pose(pose_b)
    da = np.asarray(delta_a, dtype=np.float64)
    db = np.asarray(delta_b, dtype=np.float64)
    for d, name, raw in ((da, "delta_a", delta_a), (db, "delta_b", delta_b)):
        if d.shape != (3,) or not np.all(np.isfinite(d)):
            raise GeometryError(f"{name} (current value: {raw!r}) must be three finite numbers (dx, dy, dtheta)")
    VA, VB = np.ascontiguousarray(PA.vertices), np.ascontiguousarray(PB.vertices)
    AW, BW = np.empty_like(VA), np.empty_like(VB)
    t, hit = _advance_two(VA, PA.radius, tuple(qa.tolist()), tuple(da.tolist()), VB, PB.radius, tuple(qb.tolist()),
                          tuple(db.tolist()), AW, BW)  # fmt: skip
    if hit and t == 0.0:
        core._place(VA, qa[0], qa[1], qa[2], AW)
        core._place(VB, qb[0], qb[1], qb[2], BW)
        if _gjk2d_range(AW, 0, AW.shape[0], BW, 0, BW.shape[0])[0] <= 0.0:
            raise GeometryError(f"pose_a {tuple(qa.tolist())} and pose_b {tuple(qb.tolist())} put A and B in contact")
    return float(t), bool(hit)


@kernel(numpy_errors=True, allocates=False)
def _overlaps(RW, roff, W, woff, cache, near, reach, MW, moff, mcache):
    """Whether the placed robot ``RW`` meets a static part within ``reach`` (by ``cache``'s slots) or a moving part
    in ``mcache``'s candidates.

    The contact test of seed F.2 (:func:`polyworld.geometry.contact._intersects_convex`).
    """
    if core._meets_static(RW, roff, W, woff, cache, near, reach):
        return True
    nr = roff.shape[0] - 1
    KM = moff.shape[0] - 1
    for i in range(nr):
        for j in range(KM):
            if mcache[i * KM + j, 0] < np.inf:
                if _intersects_convex(RW[roff[i] : roff[i + 1]], MW[moff[j] : moff[j + 1]]):
                    return True
    return False


# ---------------------------------------------------------------------------------
# public wrapper
# ---------------------------------------------------------------------------------
class MovingAdvanceResult(NamedTuple):
    """Result of :func:`advance_moving`.

    Attributes
    ----------
    pose : ndarray, shape (3,)
        The robot's final pose (world frame, angle wrapped to ``(-pi, pi]``).
    t : float
        Fraction of the robot's requested motion performed, in ``[0, 1]``.
    collided : bool
        A contact stopped the robot or a moving obstacle (clearance about ``CONTACT_SKIN``).
    clocks : ndarray, shape (M,)
        Each moving obstacle's script time at the end (``clock + dtau`` unless it was halted).
    clearance : float
        GJK distance from the robot at ``pose`` to the nearest static or moving obstacle.
    """

    pose: np.ndarray
    t: float
    collided: bool
    clocks: np.ndarray
    clearance: float


def advance_moving(robot, obstacles, moving, pose, delta, dtau, clocks=None, bounds=None) -> MovingAdvanceResult:
    """Move ``robot`` by ``delta`` while the ``moving`` obstacles run ``dtau`` seconds of their scripts; stop at contact.

    The joint conservative advancement of the module docstring: the robot follows the
    straight line ``q(t) = pose + t delta`` and obstacle ``m`` its script from
    ``clocks[m]`` to ``clocks[m] + dtau``; whichever pair comes into contact halts
    both of its bodies there.

    Parameters
    ----------
    robot : Polygon or array_like (n, 2)
        The robot in its local frame.
    obstacles : sequence of Polygon or array_like
        Static obstacles, world frame.
    moving : sequence of MovingObstacle
    pose, delta : array_like (3,)
        Start pose (touching nothing) and requested displacement ``(dx, dy, dtheta)``.
    dtau : float
        Seconds of script time per step (> 0).
    clocks : array_like (M,), optional
        Script times at the start (default 0).
    bounds : (xmin, ymin, xmax, ymax), optional
        The bounds ``bounce`` obstacles reflect off (default: unbounded).

    Raises
    ------
    GeometryError
        For non-finite input or a start where the robot meets an obstacle.

    Examples
    --------
    A box driving at 2 units per step meets a 0.05-thick bar coming at 2 units per
    step: relative motion of 4 per step, yet they stop at contact, never crossing.

    >>> from polyworld.geometry.polygon import Polygon
    >>> from polyworld.sim.moving import MovingObstacle
    >>> bar = MovingObstacle.bounce(Polygon.box(0.05, 1.0, center=(4.0, 0.0)).vertices, (-20.0, 0.0))
    >>> r = advance_moving(Polygon.box(0.5, 0.5), [], [bar], (0, 0, 0), (2.0, 0, 0), 0.1)
    >>> r.collided, round(float(r.pose[0]), 4), round(float(4.0 - 20.0 * r.clocks[0]), 4)
    (True, 1.8625, 2.1375)
    """
    from polyworld.errors import GeometryError
    from polyworld.geometry.polygon import as_polygon, pack_parts
    from polyworld.geometry.se2 import as_pose
    from polyworld.sim.motion import _pair_distances, part_bounds, world_grid
    from polyworld.sim.moving import pack_moving

    R = as_polygon(robot, name="robot")
    q = as_pose(pose)
    dq = np.asarray(delta, dtype=np.float64)
    if dq.shape != (3,) or not np.all(np.isfinite(dq)):
        raise GeometryError(f"delta (current value: {delta!r}) must be three finite numbers (dx, dy, dtheta)")
    if not (isinstance(dtau, (int, float, np.integer, np.floating)) and math.isfinite(dtau) and dtau > 0):
        raise GeometryError(f"dtau (current value: {dtau!r}) must be a positive finite number (seconds)")
    b = (-math.inf, -math.inf, math.inf, math.inf) if bounds is None else tuple(float(v) for v in bounds)
    pm = pack_moving(moving, b)
    M = pm.params.shape[0]
    clk = np.zeros(M) if clocks is None else np.array(clocks, dtype=np.float64).reshape(-1)
    if clk.shape != (M,) or not np.all(np.isfinite(clk)):
        raise GeometryError(f"clocks (current value: {clocks!r}) must be {M} finite script times")
    Rv, roff, _ = pack_parts([R])
    obs = list(obstacles)
    if obs:
        W, woff, _ = pack_parts(obs)
    else:
        W, woff = np.zeros((0, 2)), np.zeros(1, dtype=np.int64)
    nr = roff.shape[0] - 1
    K = woff.shape[0] - 1
    KM = pm.offsets.shape[0] - 1
    cache = np.zeros((nr * K, 7))
    mcache = np.zeros((nr * KM, 7))
    RW = np.empty_like(Rv)
    MW = np.empty_like(pm.local)
    mwb = np.zeros(7 * KM)
    wb = part_bounds(W, woff)
    grid, gcells = world_grid(wb)
    near = np.arange(-1, K, dtype=np.int64)  # every part in a slot of its own: slot a = part a
    near[0] = K
    core._place(Rv, q[0], q[1], q[2], RW)
    _pair_distances(RW, roff, W, woff, np.ones(1, dtype=np.bool_), False, cache)
    from polyworld.sim.moving import _place_movers

    _place_movers(pm.local, pm.offsets, pm.params, pm.waypoints, clk, MW, mwb)
    lim = np.full(M, math.inf)
    _mover_pairs(RW, roff, R.radius, q[0], q[1], MW, pm.offsets, pm.owner, mwb, lim, mcache)
    if (cache.shape[0] and cache[:, 0].min() <= 0.0) or (mcache.shape[0] and mcache[:, 0].min() <= 0.0):
        raise GeometryError(f"pose (current value: {tuple(q.tolist())}) puts the robot in contact with an obstacle")
    state = q.copy()
    halt = np.zeros(M)
    t, collided = _move_dynamic(
        core.RobotParts(Rv, roff, R.radius), core.WorldParts(W, woff, wb, grid, gcells), math.inf, state, dq[0], dq[1], dq[2],
        core.PairCache(cache, near, RW), Movers(pm.local, pm.offsets, pm.owner, pm.params, pm.waypoints, 0, 1.0, float(dtau), 0.0),
        Motion(clk, MW, mwb, mcache, halt, lim, np.zeros(0), np.zeros(0, dtype=np.int64)),
    )  # fmt: skip
    d = min(cache[:, 0].min() if cache.shape[0] else math.inf, mcache[:, 0].min() if mcache.shape[0] else math.inf)
    return MovingAdvanceResult(state, float(t), bool(collided), clk, float(d))
