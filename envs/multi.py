"""MultiNavigate: K polygon robots drive to their own goals among polygon obstacles (a PettingZoo ParallelEnv).

:func:`parallel_env` builds :class:`MultiNavigateEnv`; ``polyworld.multi.parallel_env`` is
the same function.  One step of all K robots is one numba call (:func:`_multi_step`):
dynamics, the joint continuous-collision sweep of :mod:`polyworld.sim.multisweep`, rewards
and every robot's observation.

The kernels take two named bundles, as :mod:`polyworld.envs._kernels` does (its docstring
says why Python hands them over as plain tuples): :class:`MultiScene`, what the robots of
one configuration share, and :class:`Robots`, one environment's arrays of its K robots.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

try:
    from pettingzoo import ParallelEnv
except ModuleNotFoundError as _e:  # the optional "multi" extra: the module still imports (the root conftest loads every env module)
    if _e.name != "pettingzoo":
        raise
    ParallelEnv = object
    _PETTINGZOO_MISSING = True
else:
    _PETTINGZOO_MISSING = False

from polyworld._numba import kernel
from polyworld.constants import CONTACT_SKIN
from polyworld.geometry.contact import _intersects_convex
from polyworld.geometry.gjk import _gjk2d_range
from polyworld.geometry.polygon import pack_parts
from polyworld.sim.motion import (  # fmt: skip
    ACTION_DIM,
    DYNAMICS,
    PairCache,
    _displacement,
    _pair_distances_near,
    _place,
    _velocity3,
    part_bounds,
    slots_for,
    world_grid,
)
from polyworld.sim.multisweep import Fleet, _move_robots, _robot_pairs
from polyworld.sim.world import World, resolve_world

from ._kernels import (  # fmt: skip
    N_OBS_GOAL,
    N_OBS_VEL,
    N_STATE,
    P_CUTOFF,
    P_DT,
    P_RADIUS,
    P_SENSOR_R,
    P_SUCCESS_R,
    P_VEL_SCALE,
    P_VMAX,
    P_W_PROGRESS,
    P_WMAX,
    S_GX,
    S_GY,
    S_PHI,
    S_VX,
    S_VY,
    S_W,
    SLOT,
    _next_nearest,
    _observe_goal,
    _observe_slot,
    _observe_unsensed,
    _observe_velocity,
    _reward,
    _robot_parts,
    _world_parts,
)
from ._scene import shared_params

__all__ = ["MultiNavigateEnv", "parallel_env", "TASKS"]

# Each robot's state and the settings are laid out as one Navigate environment's (polyworld.envs._kernels: S_*, the
# pose columns unused, the poses being in Robots.X; P_*, with P_VEL_SCALE and P_CUTOFF), and so is each observation.
#: Preset tasks (``task=``): "swap" puts the robots on a circle of radius 3.5 about the
#: centre of the empty 10 x 10 world, facing the centre, each with the diametrically
#: opposite point as its goal.
TASKS = ("swap",)
SWAP_RADIUS = 3.5
#: Rejection-sampling tries per drawn start or goal before reset gives up.
DRAW_TRIES = 1000


# ------------------------------------------------------------------------------ bundles
class MultiScene(NamedTuple):
    """What the robots of one configuration share; the kernels only read it."""

    #: float64 (N_Q,): the ``P_*`` settings (:mod:`polyworld.envs._kernels`)
    params: np.ndarray
    #: dynamics model (:data:`polyworld.sim.motion.DYNAMICS` code)
    dynamics: int
    #: the robot's convex parts (local frame) and their offsets
    R: np.ndarray
    roff: np.ndarray
    #: the world's convex parts, offsets, broad-phase bounds, part grid (as :class:`polyworld.envs._kernels.Scene`'s)
    W: np.ndarray
    woff: np.ndarray
    part_bounds: np.ndarray
    grid: np.ndarray
    grid_cells: np.ndarray
    #: each world part's obstacle, and the number of obstacles
    owner: np.ndarray
    nob: int
    #: obstacles and robots reported in each observation
    k_obs: int
    k_rob: int


class DrawRules(NamedTuple):
    """The numbers :func:`_draw_tasks` draws starts and goals by (Python passes a plain tuple)."""

    #: float64 (4,): the world's bounds ``(x0, y0, x1, y1)``
    bounds: np.ndarray
    #: the robot's radius; the clearance a start or goal keeps from obstacles and earlier starts
    radius: float
    gap: float
    #: least distance of a goal from its start, and between goals
    min_goal: float
    goal_sep: float


class DrawShapes(NamedTuple):
    """The robot and the world as :func:`_draw_tasks` tests a draw against them (Python passes a plain tuple)."""

    #: the robot's convex parts (local frame) and their offsets
    R: np.ndarray
    roff: np.ndarray
    #: the world's convex parts, their offsets, and their broad-phase bounds (7 per part)
    W: np.ndarray
    woff: np.ndarray
    wb: np.ndarray
    #: scratch: the robot's parts placed in the world frame
    RW: np.ndarray


class Robots(NamedTuple):
    """One environment's arrays of its K robots (the vector environment's: the same with a leading axis)."""

    #: float64 (K, 3): poses; (K, N_STATE): the ``S_*`` state; (K, 3): the step's displacements
    X: np.ndarray
    S: np.ndarray
    D: np.ndarray
    #: bool (K,): which robots are bodies
    alive: np.ndarray
    #: the sweep's arrays: placements, pair caches, fractions performed, collisions
    fleet: Fleet
    #: float32 (K, D): the observations
    obs: np.ndarray
    #: scratch of the observation: ``max(nob, K)`` distances and pair codes
    best: np.ndarray
    bestp: np.ndarray
    #: float64 (K,): clearances; rewards; bool (K,): successes
    clear: np.ndarray
    rew: np.ndarray
    succ: np.ndarray


# ------------------------------------------------------------------------------ kernels
@kernel(inline=True, numpy_errors=True, allocates=False)
def _named_robots(robots):
    """A :class:`Robots` bundle handed over as plain nested tuples, named (its :class:`~polyworld.sim.multisweep.Fleet` too)."""
    X, S, D, alive, fleet, obs, best, bestp, clear, rew, succ = robots
    return Robots(X, S, D, alive, Fleet(*fleet), obs, best, bestp, clear, rew, succ)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _robots_row(robots, i):
    """Environment ``i``'s :class:`Robots` of the vector environment's batched ones."""
    r = robots
    f = r.fleet
    fleet = Fleet(f.RWs[i], f.caches[i], f.nears[i], f.rr[i], f.near[i], f.tr[i], f.coll[i], f.X0[i])
    return Robots(
        X=r.X[i], S=r.S[i], D=r.D[i], alive=r.alive[i], fleet=fleet, obs=r.obs[i], best=r.best[i], bestp=r.bestp[i],
        clear=r.clear[i], rew=r.rew[i], succ=r.succ[i],
    )  # fmt: skip


@kernel(numpy_errors=True, allocates=False)
def _multi_observe(scene, env):
    """Every robot's observation into ``env.obs[k]`` (the Observation Space table) and its clearance into ``env.clear[k]``.

    ``env.caches[k]`` / ``env.nears[k]`` hold robot k's static pair rows in slots, ``env.rr`` /
    ``env.near`` the robot pairs (:func:`polyworld.sim.multisweep._robot_pairs`), all at the
    current poses ``env.X``.  ``env.best`` / ``env.bestp`` are scratch of ``max(nob, N)`` entries.
    """
    X, S, obs, best, bestp, clear = env.X, env.S, env.obs, env.best, env.bestp, env.clear
    caches, nears, rr, near = env.fleet.caches, env.fleet.nears, env.fleet.rr, env.fleet.near
    prm, owner, nob, k_obs, k_rob = scene.params, scene.owner, scene.nob, scene.k_obs, scene.k_rob
    N = X.shape[0]
    Ms = nears.shape[1] - 1
    nrr = rr.shape[2]
    sr = prm[P_SENSOR_R]
    vs = prm[P_VEL_SCALE]
    for k in range(N):
        o = obs[k]
        x = X[k, 0]
        y = X[k, 1]
        th = X[k, 2]
        c = math.cos(th)
        s = math.sin(th)
        _observe_goal(o, S[k], prm, x, y, c, s)
        _observe_velocity(o, N_OBS_GOAL, S[k], prm)
        vxw = c * S[k, S_VX] - s * S[k, S_VY]
        vyw = s * S[k, S_VX] + c * S[k, S_VY]
        w = S[k, S_W]
        cl = np.inf
        # ---- static obstacles: each one's nearest part pair
        cache = caches[k]
        for q in range(nob):
            best[q] = np.inf
            bestp[q] = -1
        ns = nears[k, 0]
        for p in range(cache.shape[0]):
            if p % Ms >= ns:
                continue  # a slot not in use (stale)
            d = cache[p, 0]
            cl = min(cl, d)
            q = owner[nears[k, 1 + p % Ms]]
            if d < best[q]:
                best[q] = d
                bestp[q] = p
        i = N_OBS_GOAL + N_OBS_VEL
        last_d = -np.inf
        last_q = -1
        for _m in range(k_obs):
            q_sel, d_sel = _next_nearest(best, nob, sr, last_d, last_q)
            if q_sel >= 0:
                last_d = d_sel
                last_q = q_sel
                row = cache[bestp[q_sel]]
                # a static point's velocity (0) minus the robot's witness point's v + w x (a - p)
                ux = -(vxw - w * (row[4] - y))
                uy = -(vyw + w * (row[3] - x))
                _observe_slot(o, i, row[0], row[1], row[2], ux, uy, c, s, sr, vs)
            else:
                _observe_unsensed(o, i)
            i += SLOT
        # ---- other robots: each one's nearest part pair (rows of a < b seen from either side)
        for b in range(N):
            best[b] = np.inf
            bestp[b] = -1
        for b in range(N):
            if b == k:
                continue
            a0 = min(k, b)
            b0 = max(k, b)
            if not near[a0, b0]:
                continue
            for q in range(nrr):
                d = rr[a0, b0, q, 0]
                if d < best[b]:
                    best[b] = d
                    bestp[b] = q
        for b in range(N):
            cl = min(cl, best[b])
        clear[k] = cl
        last_d = -np.inf
        last_q = -1
        for _m in range(k_rob):
            q_sel, d_sel = _next_nearest(best, N, sr, last_d, last_q)
            if q_sel >= 0:
                last_d = d_sel
                last_q = q_sel
                b = q_sel
                row = rr[min(k, b), max(k, b), bestp[b]]
                sg = 1.0 if k < b else -1.0
                nx = sg * row[1]
                ny = sg * row[2]
                if k < b:
                    mx, my, ox, oy = row[3], row[4], row[5], row[6]
                else:
                    mx, my, ox, oy = row[5], row[6], row[3], row[4]
                cb = math.cos(X[b, 2])
                sb = math.sin(X[b, 2])
                vbx = cb * S[b, S_VX] - sb * S[b, S_VY]
                vby = sb * S[b, S_VX] + cb * S[b, S_VY]
                wb = S[b, S_W]
                # the other's witness point velocity minus mine (each v + w x (point - reference))
                ux = (vbx - wb * (oy - X[b, 1])) - (vxw - w * (my - y))
                uy = (vby + wb * (ox - X[b, 0])) - (vyw + w * (mx - x))
                _observe_slot(o, i, row[0], nx, ny, ux, uy, c, s, sr, vs)
            else:
                _observe_unsensed(o, i)
            i += SLOT

@kernel(numpy_errors=True, allocates=False)
def _multi_step(A, active, scene, env):
    """One step of every robot: dynamics, the joint sweep, rewards (NavigateEnv's terms), observations.

    ``A[k]`` is robot k's action, already in [-1, 1]; a robot not ``active`` (its episode
    ended) stays where it is, a body at rest, with reward 0.  ``scene`` and ``env`` are
    :class:`MultiScene` and :class:`Robots` (named tuples, as the kernels pass them; Python
    calls :func:`_multi_step_plain`).
    """
    prm = scene.params
    X, S, D, alive, coll, clear, rew, succ = env.X, env.S, env.D, env.alive, env.fleet.coll, env.clear, env.rew, env.succ
    N = X.shape[0]
    dt = prm[P_DT]
    for k in range(N):
        D[k, 0] = 0.0
        D[k, 1] = 0.0
        D[k, 2] = 0.0
        if active[k]:
            vx, vy, w = _velocity3(A[k], scene.dynamics, prm[P_VMAX], prm[P_WMAX])
            S[k, S_VX] = vx
            S[k, S_VY] = vy
            S[k, S_W] = w
            dx, dy, dth = _displacement(X[k, 2], vx, vy, w, dt)
            D[k, 0] = dx
            D[k, 1] = dy
            D[k, 2] = dth
        else:
            S[k, S_VX] = 0.0
            S[k, S_VY] = 0.0
            S[k, S_W] = 0.0
    _move_robots(_robot_parts(scene), _world_parts(scene), prm[P_CUTOFF], X, D, alive, env.fleet)
    for k in range(N):
        if coll[k]:
            S[k, S_VX] = 0.0
            S[k, S_VY] = 0.0
            S[k, S_W] = 0.0
    _multi_observe(scene, env)
    for k in range(N):
        rew[k] = 0.0
        succ[k] = False
        if not active[k]:
            continue
        ex = S[k, S_GX] - X[k, 0]
        ey = S[k, S_GY] - X[k, 1]
        de = math.sqrt(ex * ex + ey * ey)
        success = de <= prm[P_SUCCESS_R]
        phi = 0.0 if success else -prm[P_W_PROGRESS] * de
        rew[k] = _reward(S[k], prm, phi, clear[k], coll[k], success)
        succ[k] = success


@kernel(numpy_errors=True, allocates=False)
def _multi_reset(scene, env):
    """Distances, potentials and observations of a new episode whose poses are in ``env.X`` and goals in ``env.S``.

    ``scene`` and ``env`` are :class:`MultiScene` and :class:`Robots` (named; Python calls
    :func:`_multi_reset_plain`).
    """
    prm = scene.params
    X, S, fleet = env.X, env.S, env.fleet
    RWs = fleet.RWs
    robot = _robot_parts(scene)
    world = _world_parts(scene)
    N = X.shape[0]
    for k in range(N):
        S[k, S_VX] = 0.0
        S[k, S_VY] = 0.0
        S[k, S_W] = 0.0
        S[k, S_PHI] = -prm[P_W_PROGRESS] * math.sqrt((S[k, S_GX] - X[k, 0]) ** 2 + (S[k, S_GY] - X[k, 1]) ** 2)
        _place(scene.R, X[k, 0], X[k, 1], X[k, 2], RWs[k])
        _pair_distances_near(robot, world, X[k, 0], X[k, 1], prm[P_CUTOFF], PairCache(fleet.caches[k], fleet.nears[k], RWs[k]))
    _robot_pairs(RWs, scene.roff, prm[P_RADIUS], X, env.alive, prm[P_CUTOFF], fleet.rr, fleet.near)
    _multi_observe(scene, env)


@kernel(numpy_errors=True, allocates=False)
def _multi_step_plain(A, active, scene, env):
    """:func:`_multi_step` called from Python, the bundles as plain tuples.

    The bundles are named here, so :func:`_multi_step` is compiled once, for the named
    bundles the vector environment's kernel passes too.
    """
    _multi_step(A, active, MultiScene(*scene), _named_robots(env))


@kernel(numpy_errors=True, allocates=False)
def _multi_reset_plain(scene, env):
    """:func:`_multi_reset` called from Python, the bundles as plain tuples (named here, as :func:`_multi_step_plain`)."""
    _multi_reset(MultiScene(*scene), _named_robots(env))


@kernel(numpy_errors=True, allocates=False)
def _start_conflicts(R, roff, radius, W, woff, X, RWs):
    """The first start that meets an obstacle (``(k, -1)``) or an earlier robot (``(k, j)``), else ``(-1, -1)``.

    The contact test of seed F.2 on every pair of convex parts (touching counts).
    """
    N = X.shape[0]
    nr = roff.shape[0] - 1
    K = woff.shape[0] - 1
    for k in range(N):
        _place(R, X[k, 0], X[k, 1], X[k, 2], RWs[k])
        for i in range(nr):
            for j in range(K):
                if _intersects_convex(RWs[k][roff[i] : roff[i + 1]], W[woff[j] : woff[j + 1]]):
                    return k, -1
        for b in range(k):
            ex = X[k, 0] - X[b, 0]
            ey = X[k, 1] - X[b, 1]
            if math.sqrt(ex * ex + ey * ey) > 2.0 * radius + CONTACT_SKIN:
                continue
            for i in range(nr):
                for j in range(nr):
                    if _intersects_convex(RWs[k][roff[i] : roff[i + 1]], RWs[b][roff[j] : roff[j + 1]]):
                        return k, b
    return -1, -1


@kernel(numpy_errors=True, allocates=False)
def _fits(R, roff, W, woff, wb, radius, x, y, th, gap, RW):
    """The robot at ``(x, y, th)`` is at least ``gap`` from every obstacle part (GJK, seed F.5); ``RW`` is scratch.

    A part whose bounding box is farther than ``radius + gap`` from ``(x, y)`` along an
    axis is farther than ``gap`` from the robot (it lies in the disc of ``radius``).
    """
    _place(R, x, y, th, RW)
    nr = roff.shape[0] - 1
    for j in range(woff.shape[0] - 1):
        b = 7 * j
        if x + radius + gap < wb[b + 3] or x - radius - gap > wb[b + 5] or y + radius + gap < wb[b + 4] or y - radius - gap > wb[b + 6]:
            continue
        for i in range(nr):
            d = _gjk2d_range(RW, roff[i], roff[i + 1], W, woff[j], woff[j + 1])[0]
            if d < gap:
                return False
    return True


@kernel(numpy_errors=True, allocates=False)
def _draw_tasks(u, draw_starts, draw_goals, rules, shapes, Q, G):
    """Rejection sampling of the starts ``Q`` (K, 3) and goals ``G`` (K, 2) from uniform doubles ``u`` in [0, 1).

    ``rules`` (:class:`DrawRules`) and ``shapes`` (:class:`DrawShapes`) come as plain
    tuples of those fields.

    The draws of :meth:`MultiNavigateEnv._tasks` (Starting State), each value
    ``lo + (hi - lo) u[j]``: exactly what ``Generator.uniform(lo, hi)`` gives for the
    double ``u[j]`` its stream yields next.  For each robot in turn, at most
    :data:`DRAW_TRIES` starts ``(x, y, theta)`` until one fits (:func:`_fits` with
    ``gap``) beyond the discs of the starts placed before by ``gap``; then for each
    robot at most :data:`DRAW_TRIES` goals ``(x, y)`` until one is at least
    ``min_goal`` from its start and ``goal_sep`` from the goals placed before, and fits
    at heading 0.  Without ``draw_starts`` (``draw_goals``) ``Q`` (``G``) is given and
    not drawn.  Returns the doubles used (>= 0), ``-1`` when ``u`` ran out first,
    ``-2 - k`` when robot k found no start, ``-2 - K - k`` when it found no goal.
    """
    bounds, radius, gap, min_goal, goal_sep = DrawRules(*rules)
    R, roff, W, woff, wb, RW = DrawShapes(*shapes)
    K = Q.shape[0]
    n = u.shape[0]
    x0 = bounds[0] + radius
    x1 = bounds[2] - radius
    y0 = bounds[1] + radius
    y1 = bounds[3] - radius
    j = 0
    for k in range(K if draw_starts else 0):
        found = False
        for _ in range(DRAW_TRIES):
            if j + 3 > n:
                return -1
            x = x0 + (x1 - x0) * u[j]
            y = y0 + (y1 - y0) * u[j + 1]
            th = -math.pi + (math.pi - -math.pi) * u[j + 2]
            j += 3
            ok = True
            for p in range(k):
                if math.hypot(x - Q[p, 0], y - Q[p, 1]) < 2.0 * radius + gap:
                    ok = False
                    break
            if ok and _fits(R, roff, W, woff, wb, radius, x, y, th, gap, RW):
                Q[k, 0] = x
                Q[k, 1] = y
                Q[k, 2] = th
                found = True
                break
        if not found:
            return -2 - k
    for k in range(K if draw_goals else 0):
        found = False
        for _ in range(DRAW_TRIES):
            if j + 2 > n:
                return -1
            x = x0 + (x1 - x0) * u[j]
            y = y0 + (y1 - y0) * u[j + 1]
            j += 2
            if math.hypot(x - Q[k, 0], y - Q[k, 1]) < min_goal:
                continue
            ok = True
            for p in range(k):
                if math.hypot(x - G[p, 0], y - G[p, 1]) < goal_sep:
                    ok = False
                    break
            if ok and _fits(R, roff, W, woff, wb, radius, x, y, 0.0, gap, RW):
                G[k, 0] = x
                G[k, 1] = y
                found = True
                break
        if not found:
            return -2 - K - k
    return j


def _finite_array(value, shape):
    """``value`` as a float64 array if it is one of ``shape`` with finite entries, else None."""
    try:
        A = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    return A if A.shape == shape and np.all(np.isfinite(A)) else None


def draw_tasks(rng, env, Q, G, draw_starts=True, draw_goals=True) -> None:
    """Draw ``env``'s random starts into ``Q`` (K, 3) and goals into ``G`` (K, 2) from ``rng`` (a numpy Generator, advanced).

    ``draw_starts=False`` (``draw_goals=False``): ``Q`` (``G``) holds given ones.
    :func:`_draw_tasks` on a block of the stream's next doubles; the stream is then set
    back and advanced by exactly the doubles the draw used, so that it stands where
    drawing them one by one with ``rng.uniform`` would have left it.  Raises
    ``RuntimeError`` when a robot finds no start or goal in :data:`DRAW_TRIES` draws.
    """
    bg = rng.bit_generator
    K = Q.shape[0]
    need = 40 * K
    gap = max(env.clearance_margin, 4.0 * CONTACT_SKIN)
    rules = tuple(DrawRules(env._bounds, env._radius, gap, env.min_goal_distance, 2.0 * (env._radius + env.success_radius)))
    shapes = tuple(DrawShapes(env._R, env._roff, env._W, env._woff, env._wb, env._RW1))
    while True:
        state = bg.state
        u = rng.random(need)
        used = _draw_tasks(u, draw_starts, draw_goals, rules, shapes, Q, G)
        bg.state = state
        if used >= 0:
            bg.advance(used)
            return
        if used == -1:
            need *= 4
            continue
        k = -2 - used
        what = "start" if k < K else "goal"
        raise RuntimeError(f"world {env.world.name!r}: found no clear {what} for robot {k % K} of {K} in {DRAW_TRIES} draws")


# ------------------------------------------------------------------------------ the environment
class MultiNavigateEnv(ParallelEnv):
    r"""K polygon robots, each driving to its own goal among polygon obstacles and each other.

    ## Description

    NavigateEnv's task (:class:`polyworld.envs.navigate.NavigateEnv`) for ``num_robots``
    robots of one shape (any polygon, convex or not) in one world, as a PettingZoo
    ``ParallelEnv``: agents ``"robot_0"`` ... ``"robot_{K-1}"`` act at once.  Every
    step sweeps all robots' motions jointly by conservative advancement on their
    relative motion (:mod:`polyworld.sim.multisweep`): no robot passes through an obstacle
    or another robot within a step, however fast; at contact the robots of the pair
    stop there (each reports a collision) and bodies never overlap.  A robot whose
    episode ended (success, or a collision with ``terminate_on_collision``) leaves
    ``agents`` and stays where it is, an obstacle at rest to the others, until reset.
    :meth:`robot_polygons` gives every robot's world-frame polygon.

    ## Action Space

    Per robot, NavigateEnv's continuous actions: ``Box(-1, 1, (3,))`` (holonomic:
    body-frame ``v_x, v_y, w`` over ``max_speed``, ``max_turn_rate``) or ``(2,)``
    (unicycle).

    ## Observation Space

    Per robot a float32 ``Box`` of ``8 + 5 k_obstacles + 5 k_robots`` entries:

    | Num | Observation | Min | Max |
    |-----|-------------|-----|-----|
    | 0, 1 | goal in the robot's frame / (world diagonal + 2 radius) | -1 | 1 |
    | 2, 3 | unit direction to the goal, robot frame | -1 | 1 |
    | 4 | goal distance / sensor_range, capped at 1 | 0 | 1 |
    | 5, 6, 7 | last step's body velocity ``v_x, v_y`` / max_speed, ``w`` / max_turn_rate (0 after a collision) | -1 | 1 |
    | 8 + 5 i | GJK distance to the i-th nearest static obstacle (walls too) within ``sensor_range``, / sensor_range (1: none) | 0 | 1 |
    | 9 + 5 i, 10 + 5 i | unit direction, robot frame, from the robot's closest point to the obstacle's (0, 0: none) | -1 | 1 |
    | 11 + 5 i, 12 + 5 i | velocity of the obstacle's closest point relative to the robot's (robot frame) / ``2 (sqrt(2) max_speed + radius max_turn_rate)`` | -1 | 1 |
    | 8 + 5 k_obstacles + 5 j ... | the same five entries for the j-th nearest other robot (its witness point moving with its last step's velocity) | | |

    ## Rewards

    Per robot, NavigateEnv's terms with the Euclidean goal distance: ``gamma phi' -
    phi`` (``phi = -progress_weight * distance``, 0 at success), the clearance penalty
    ``clearance_weight (margin - c) / margin`` when the clearance ``c`` to the nearest
    obstacle or robot is below ``clearance_margin``, ``-collision_penalty`` at a
    collision, ``+success_bonus`` at success, ``-time_penalty``.  0 once ended.

    ## Starting State

    Starts and goals drawn uniformly in the bounds (rejection sampling on the env's
    seeded generator): every start at least ``clearance_margin`` (GJK) from the obstacles
    and beyond the other robots' bounding discs (radius about the reference point) by as much, every goal a place where the robot fits (at heading 0),
    at least ``min_goal_distance`` from its start and ``2 (radius + success_radius)``
    from the other goals.  ``options={"starts": [(x, y, theta)] * K, "goals": [(x,
    y)] * K}`` sets them (validated; ``ValueError`` naming the value otherwise).
    ``task="swap"`` is the swap preset (:data:`TASKS`): in the empty world, the robots
    on a circle of radius 3.5 about the centre at even angles, facing the centre, each
    with the diametrically opposite point as its goal.

    ## Episode End

    A robot's episode terminates at success (its reference point within
    ``success_radius`` of its goal) and, with ``terminate_on_collision``, at a collision;
    every robot's is truncated after ``max_steps`` steps.

    ## Arguments

    ``num_robots`` (K), ``world`` (World, layout name or file; "empty" for the swap
    task), ``robot`` (shape or preset name), ``task`` (None or "swap"), ``dynamics``,
    ``k_obstacles``, ``k_robots``, and NavigateEnv's ``dt``, ``max_speed``,
    ``max_turn_rate``, ``success_radius``, ``min_goal_distance``, ``sensor_range``,
    ``gamma``, ``progress_weight``, ``clearance_weight``, ``clearance_margin``,
    ``collision_penalty``, ``success_bonus``, ``time_penalty``,
    ``terminate_on_collision``, ``max_steps``, ``render_mode`` ("rgb_array").

    ```python
    >>> import polyworld.multi
    >>> env = polyworld.multi.parallel_env(num_robots=4, task="swap")
    >>> obs, infos = env.reset(seed=0)
    >>> sorted(obs), obs["robot_0"].shape
    (['robot_0', 'robot_1', 'robot_2', 'robot_3'], (43,))

    ```

    ## Version History

    * v0: Initial version.
    """

    metadata = {"render_modes": ["rgb_array"], "name": "polyworld_multi_navigate_v0", "render_fps": 10, "is_parallelizable": True}

    def __init__(
        self,
        num_robots: int = 4,
        world="cluttered",
        robot=None,
        task: str | None = None,
        world_seed: int = 0,
        dynamics: str = "holonomic",
        k_obstacles: int = 4,
        k_robots: int = 3,
        dt: float = 0.1,
        max_speed: float = 1.0,
        max_turn_rate: float = 2.0,
        success_radius: float = 0.3,
        min_goal_distance: float = 2.0,
        sensor_range: float = 2.0,
        gamma: float = 0.99,
        progress_weight: float = 1.0,
        clearance_weight: float = 0.1,
        clearance_margin: float = 0.2,
        collision_penalty: float = 1.0,
        success_bonus: float = 10.0,
        time_penalty: float = 0.0,
        terminate_on_collision: bool = False,
        max_steps: int = 300,
        render_mode: str | None = None,
    ):
        if _PETTINGZOO_MISSING:
            from gymnasium.error import DependencyNotInstalled

            raise DependencyNotInstalled('pettingzoo is not installed: pip install "polyworld[multi]"')
        if not (isinstance(num_robots, (int, np.integer)) and not isinstance(num_robots, bool) and num_robots >= 1):
            raise ValueError(f"num_robots (current value: {num_robots!r}) must be an integer >= 1")
        if task is not None and task not in TASKS:
            raise ValueError(f"task (current value: {task!r}) must be None or one of {list(TASKS)}")
        if task == "swap" and world == "cluttered":
            world = "empty"
        if dynamics not in DYNAMICS:
            raise ValueError(f"dynamics (current value: {dynamics!r}) must be one of {list(DYNAMICS)}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode (current value: {render_mode!r}) must be None or 'rgb_array'")
        for name, v in (("k_obstacles", k_obstacles), ("k_robots", k_robots)):
            if not (isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= 0):
                raise ValueError(f"{name} (current value: {v!r}) must be an integer >= 0")
        for name, v in (("dt", dt), ("max_speed", max_speed), ("max_turn_rate", max_turn_rate),
                        ("success_radius", success_radius), ("sensor_range", sensor_range)):  # fmt: skip
            if not (isinstance(v, (int, float, np.integer, np.floating)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} (current value: {v!r}) must be a positive finite number")
        if not (isinstance(max_steps, (int, np.integer)) and max_steps >= 1):
            raise ValueError(f"max_steps (current value: {max_steps!r}) must be an integer >= 1")
        w = resolve_world(world, robot=robot, seed=world_seed)
        if w.moving:
            raise ValueError(f"world (current value: {w.name!r}) has moving obstacles: MultiNavigateEnv takes static worlds")
        self.world: World = w
        self.num_robots = int(num_robots)
        self.task = task
        self.dynamics = dynamics
        self.k_obstacles = int(k_obstacles)
        self.k_robots = int(k_robots)
        self.dt, self.max_speed, self.max_turn_rate = float(dt), float(max_speed), float(max_turn_rate)
        self.success_radius, self.min_goal_distance = float(success_radius), float(min_goal_distance)
        self.sensor_range = float(sensor_range)
        self.clearance_margin = float(clearance_margin)
        self.terminate_on_collision = bool(terminate_on_collision)
        self.max_steps = int(max_steps)
        self.render_mode = render_mode
        N = self.num_robots
        self.possible_agents = [f"robot_{k}" for k in range(N)]
        self.agents = []
        self._index = {a: k for k, a in enumerate(self.possible_agents)}
        # ---- packed geometry
        Rp = w.robot
        self._Rpoly = Rp
        self._R, self._roff, _ = pack_parts([Rp])
        self._radius = float(Rp.radius)
        self._W, self._woff, self._owner = pack_parts(list(w.all_obstacles))
        self._wb = part_bounds(self._W, self._woff)
        self._bounds = np.array(w.bounds, dtype=np.float64)
        self._RW1 = np.zeros_like(self._R)  # scratch of the task draw
        self._grid, self._gcells = world_grid(self._wb)
        self._nob = int(self._owner.max()) + 1 if self._owner.shape[0] else 0
        nr = self._roff.shape[0] - 1
        b = w.bounds
        reach = dt * (math.sqrt(2.0) * max_speed + self._radius * max_turn_rate)
        prm = shared_params(
            self._radius, b, dt=dt, max_speed=max_speed, max_turn_rate=max_turn_rate, success_radius=success_radius,
            progress_weight=progress_weight, clearance_weight=clearance_weight, clearance_margin=clearance_margin,
            collision_penalty=collision_penalty, success_bonus=success_bonus, gamma=gamma, time_penalty=time_penalty,
            sensor_range=sensor_range,
        )  # fmt: skip
        prm[P_VEL_SCALE] = 2.0 * (math.sqrt(2.0) * max_speed + self._radius * max_turn_rate)
        # exact distances within the sensor range, the clearance margin and any step's reach (both robots')
        prm[P_CUTOFF] = max(sensor_range, clearance_margin, 2.0 * reach + 4.0 * CONTACT_SKIN)
        self._prm = prm
        self._dyn = DYNAMICS[dynamics]
        self._X = np.zeros((N, 3))
        self._S = np.zeros((N, N_STATE))
        self._D = np.zeros((N, 3))
        self._X0 = np.zeros((N, 3))
        self._alive = np.ones(N, dtype=np.bool_)
        self._active = np.zeros(N, dtype=np.bool_)
        self._RWs = np.zeros((N,) + self._R.shape)
        Ms = slots_for(self._grid, self._gcells, self._radius, float(prm[P_CUTOFF]))
        self._caches = np.zeros((N, nr * Ms, 7))
        self._nears = np.zeros((N, Ms + 1), dtype=np.int64)
        self._rr = np.zeros((N, N, nr * nr, 7))
        self._near = np.zeros((N, N), dtype=np.bool_)
        self._tr = np.zeros(N)
        self._coll = np.zeros(N, dtype=np.bool_)
        n_obs = 8 + SLOT * (self.k_obstacles + self.k_robots)
        self._obs = np.zeros((N, n_obs), dtype=np.float32)
        self._best = np.zeros(max(self._nob, N))
        self._bestp = np.zeros(max(self._nob, N), dtype=np.int64)
        self._clear = np.zeros(N)
        self._rew = np.zeros(N)
        self._succ = np.zeros(N, dtype=np.bool_)
        self._A = np.zeros((N, ACTION_DIM[dynamics]))
        lo = np.full(n_obs, -1.0, dtype=np.float32)
        hi = np.ones(n_obs, dtype=np.float32)
        lo[4] = 0.0
        lo[8 :: SLOT] = 0.0
        self._obs_space = spaces.Box(lo, hi, dtype=np.float32)
        self._act_space = spaces.Box(-1.0, 1.0, (ACTION_DIM[dynamics],), dtype=np.float32)
        self.observation_spaces = {a: self._obs_space for a in self.possible_agents}
        self.action_spaces = {a: self._act_space for a in self.possible_agents}
        self._steps = 0
        self.np_random, _ = seeding.np_random(None)
        self._renderer = None

    # ------------------------------------------------------------------ PettingZoo API
    @functools.cache  # noqa: B019  (PettingZoo's idiom: one space object per agent)
    def observation_space(self, agent):
        return self._obs_space

    @functools.cache  # noqa: B019
    def action_space(self, agent):
        return self._act_space

    def _scene(self):
        """The :class:`MultiScene` bundle, a plain tuple (:mod:`polyworld.envs._kernels` says why)."""
        return (self._prm, self._dyn, self._R, self._roff, self._W, self._woff, self._wb, self._grid, self._gcells,
                self._owner, self._nob, self.k_obstacles, self.k_robots)  # fmt: skip

    def _robots(self):
        """The :class:`Robots` bundle of this environment's arrays, a plain tuple."""
        fleet = (self._RWs, self._caches, self._nears, self._rr, self._near, self._tr, self._coll, self._X0)
        return (self._X, self._S, self._D, self._alive, fleet, self._obs, self._best, self._bestp, self._clear, self._rew,
                self._succ)  # fmt: skip

    def reset(self, seed=None, options=None):
        """Start an episode of every robot: ``options={"starts": (K, 3), "goals": (K, 2)}`` or drawn ones (Starting State).

        Other option keys are ignored (PettingZoo's API test passes its own); NavigateEnv's
        singular ``"start"`` / ``"goal"`` raise.  Returns ``(observations, infos)`` per agent.
        """
        if seed is not None:
            self.np_random, _ = seeding.np_random(seed)
        options = {} if options is None else dict(options)
        for single in ("start", "goal"):  # NavigateEnv's keys: a likely slip (other keys are ignored, as Gymnasium's envs do)
            if single in options:
                raise ValueError(
                    f"options (current value: {options!r}): MultiNavigateEnv takes {single + 's'!r} (one per robot), not {single!r}"
                )
        starts, goals = self._tasks(options.get("starts"), options.get("goals"))
        self._X[:] = starts
        self._X[:, 2] = np.arctan2(np.sin(starts[:, 2]), np.cos(starts[:, 2]))
        self._S[:] = 0.0
        self._S[:, S_GX] = goals[:, 0]
        self._S[:, S_GY] = goals[:, 1]
        self._active[:] = True
        self._steps = 0
        _multi_reset_plain(self._scene(), self._robots())
        self.agents = list(self.possible_agents)
        obs = {a: self._obs[k].copy() for k, a in enumerate(self.possible_agents)}
        infos = {a: self._info(k, False) for k, a in enumerate(self.possible_agents)}
        return obs, infos

    def step(self, actions):
        """Step every running robot at once: ``actions`` maps agents to actions (a running agent left out stands still).

        Returns PettingZoo's ``(observations, rewards, terminations, truncations, infos)``
        for the agents that were running; those that ended leave :attr:`agents`.
        """
        for a, v in actions.items():
            if a not in self._index:
                raise ValueError(f"actions: agent (current value: {a!r}) is not one of {self.possible_agents}")
            if a not in self.agents:
                raise ValueError(f"actions: agent (current value: {a!r}) has ended its episode (agents: {self.agents})")
            arr = np.asarray(v, dtype=np.float64).reshape(-1)
            if arr.shape != (self._A.shape[1],) or not np.all(np.isfinite(arr)):
                raise ValueError(f"action of {a} (current value: {v!r}) must be {self._A.shape[1]} finite numbers")
            self._A[self._index[a]] = np.clip(arr, -1.0, 1.0)
        act = self._active.copy()
        for k, a in enumerate(self.possible_agents):
            if act[k] and a not in actions:
                self._A[k] = 0.0  # an agent without an action stands still
        _multi_step_plain(self._A, act, self._scene(), self._robots())
        self._steps += 1
        trunc_all = self._steps >= self.max_steps
        obs, rew, term, trunc, infos = {}, {}, {}, {}, {}
        for a in self.agents:
            k = self._index[a]
            obs[a] = self._obs[k].copy()
            rew[a] = float(self._rew[k])
            term[a] = bool(self._succ[k] or (self._coll[k] and self.terminate_on_collision))
            trunc[a] = bool(trunc_all and not term[a])
            infos[a] = self._info(k, bool(self._coll[k]))
            if term[a] or trunc[a]:
                self._active[k] = False
        self.agents = [a for a in self.agents if self._active[self._index[a]]]
        return obs, rew, term, trunc, infos

    def _info(self, k, collided):
        """Robot k's info: success, collision, goal distance, clearance, and ``t``: the fraction of its step performed."""
        g = self._S[k, S_GX : S_GY + 1]
        return {
            "is_success": bool(self._succ[k]) if self._steps else False,
            "collided": collided,
            "goal_distance": float(np.hypot(*(g - self._X[k, :2]))),
            "clearance": float(self._clear[k]),
            "t": float(self._tr[k]) if self._steps else 0.0,
        }

    # ------------------------------------------------------------------ tasks
    def _check_starts(self, starts):
        N = self.num_robots
        Q = _finite_array(starts, (N, 3))
        if Q is None:
            raise ValueError(f"starts (current value: {starts!r}) must be {N} finite poses (x, y, theta)")
        k, j = _start_conflicts(self._R, self._roff, self._radius, self._W, self._woff, Q, np.zeros_like(self._RWs))
        if k >= 0 and j < 0:
            raise ValueError(f"starts[{k}] (current value: {tuple(Q[k].tolist())}) puts robot {k} in contact with an obstacle or a wall")
        if k >= 0:
            raise ValueError(
                f"starts[{k}] (current value: {tuple(Q[k].tolist())}) puts robot {k} in contact with robot {j} "
                f"at {tuple(Q[j].tolist())}"
            )
        return Q

    def _check_goals(self, goals):
        N = self.num_robots
        G = _finite_array(goals, (N, 2))
        if G is None:
            raise ValueError(f"goals (current value: {goals!r}) must be {N} finite points (x, y)")
        b = self.world.bounds
        for k in range(N):
            if not (b[0] <= G[k, 0] <= b[2] and b[1] <= G[k, 1] <= b[3]):
                raise ValueError(f"goals[{k}] (current value: {tuple(G[k].tolist())}) lies outside the bounds {b}")
        return G

    def swap_task(self):
        """The swap preset's starts ``(K, 3)`` and goals ``(K, 2)`` in this world (:data:`TASKS`), whatever ``task`` is."""
        N = self.num_robots
        b = self.world.bounds
        cx, cy = 0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3])
        a = 2.0 * math.pi * np.arange(N) / N
        starts = np.stack([cx + SWAP_RADIUS * np.cos(a), cy + SWAP_RADIUS * np.sin(a), a + math.pi], axis=1)
        goals = np.stack([cx - SWAP_RADIUS * np.cos(a), cy - SWAP_RADIUS * np.sin(a)], axis=1)
        return starts, goals

    def _tasks(self, starts, goals):
        if self.task == "swap":
            s0, g0 = self.swap_task()
            starts = s0 if starts is None else starts
            goals = g0 if goals is None else goals
        Q = np.zeros((self.num_robots, 3)) if starts is None else self._check_starts(starts)
        G = np.zeros((self.num_robots, 2)) if goals is None else self._check_goals(goals)
        if starts is None or goals is None:
            draw_tasks(self.np_random, self, Q, G, draw_starts=starts is None, draw_goals=goals is None)
        if starts is None:
            Q = self._check_starts(Q)
        return Q, G

    # ------------------------------------------------------------------ accessors
    def robot_polygons(self) -> list:
        """Every robot's current world-frame polygon: a list of ``(n, 2)`` vertex arrays (copies), robot 0 first.

        A non-convex robot comes as its one polygon (not its convex parts).
        """
        return [self._Rpoly.transformed(tuple(self._X[k])).vertices.copy() for k in range(self.num_robots)]

    @property
    def poses(self) -> np.ndarray:
        """Every robot's pose ``(x, y, theta)`` (world frame), a ``(K, 3)`` copy."""
        return self._X.copy()

    @property
    def goals(self) -> np.ndarray:
        """Every robot's goal ``(x, y)``, a ``(K, 2)`` copy."""
        return self._S[:, S_GX : S_GY + 1].copy()

    def state(self) -> np.ndarray:
        """The global state: poses, goals and last velocities of all robots, flattened (float32)."""
        return np.concatenate([self._X, self._S[:, :5]], axis=1).astype(np.float32).reshape(-1)

    # ------------------------------------------------------------------ rendering
    #: robot colours, cycled (RGB)
    PALETTE = ((66, 133, 244), (219, 68, 55), (15, 157, 88), (244, 160, 0), (171, 71, 188), (0, 172, 193),
               (255, 112, 67), (124, 179, 66))  # fmt: skip

    def render(self):
        if self.render_mode is None:
            import gymnasium

            gymnasium.logger.warn("render() called without a render_mode (use render_mode='rgb_array')")
            return None
        from polyworld.view.render import COLORS, Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.world, render_mode="rgb_array")
        rd = self._renderer
        rd.draw(self._X[0].copy(), goal=self._S[0, S_GX : S_GY + 1].copy())
        surf = rd._canvas
        dot = max(2, int(round(min(rd.size) / 200)))
        rad = max(dot + 2, int(round(0.12 * rd.scale)))
        for k in range(self.num_robots):
            col = self.PALETTE[k % len(self.PALETTE)]
            rd._dot(surf, self._S[k, S_GX : S_GY + 1], rad, col, COLORS["goal_edge"])
        for k in range(self.num_robots):
            col = self.PALETTE[k % len(self.PALETTE)]
            rd._polygon(surf, self._Rpoly.transformed(tuple(self._X[k])).vertices, fill=col, edge=COLORS["robot_edge"])
            rd._heading(surf, self._X[k], COLORS["heading"], max(1, int(round(min(rd.size) / 300))))
        pg = rd._pygame
        return np.array(pg.surfarray.pixels3d(surf).transpose(1, 0, 2), dtype=np.uint8, copy=True)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def parallel_env(num_robots: int = 4, world="cluttered", robot=None, **kwargs) -> MultiNavigateEnv:
    """Make the multi-robot ParallelEnv (:class:`MultiNavigateEnv`; ``task="swap"`` for the swap preset)."""
    return MultiNavigateEnv(num_robots=num_robots, world=world, robot=robot, **kwargs)
