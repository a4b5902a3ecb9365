"""The step of one NavigateDynamic environment: the Navigate kernels' layouts plus moving obstacles.

:class:`polyworld.envs.dynamic.NavigateDynamicEnv` and
:class:`polyworld.envs.dynamic.NavigateDynamicVectorEnv` run these very kernels, one
environment per call (the vector environment in one loop over them), so both give the
same results bit for bit.  They reuse the layouts of :mod:`polyworld.envs._kernels`
(``S_*``, ``P_*``, ``O_*``, :class:`~polyworld.envs._kernels.Scene`,
:class:`~polyworld.envs._kernels.Buffers`) and add the two bundles of
:mod:`polyworld.sim.sweep`:

* :class:`~polyworld.sim.sweep.Movers`: the moving obstacles, shared and read only
  (:class:`polyworld.sim.moving.PackedMoving`);
* :class:`~polyworld.sim.sweep.Motion`: one environment's moving-obstacle arrays: script
  clocks, placed parts and their bounds, the (robot part, moving part) pair cache, scratch.

The robot's motion is swept jointly with the obstacles' by
:func:`polyworld.sim.sweep._move_dynamic` (conservative advancement on relative motion).
"""

from __future__ import annotations

import math

import numpy as np

from polyworld._numba import kernel
from polyworld.constants import CONTACT_SKIN
from polyworld.sim.motion import _pair_gjk, _place
from polyworld.sim.moving import M_VMAX, _mover_velocity, _place_movers
from polyworld.sim.sweep import Motion, Movers, _move_dynamic, _mover_pairs
from polyworld.sim.tasks import _draw_task

from ._kernels import (  # fmt: skip
    O_GOAL_DIST,
    P_RADIUS,
    P_SENSOR_R,
    S_VX,
    S_VY,
    S_W,
    S_X,
    S_Y,
    SLOT,
    Buffers,
    Scene,
    _achieved,
    _clearance_cap,
    _commanded,
    _goal_euclid,
    _next_nearest,
    _observe_end,
    _observe_head,
    _observe_slot,
    _observe_unsensed,
    _pair_cache,
    _robot_parts,
    _score,
    _sense_cutoff,
    _start_episode,
    _world_parts,
)
from .vector import TaskSource, _task_shapes

#: Steps over which a reset's start pose is certified clear of every moving obstacle's
#: swept volume (the robot at rest there: the obstacle's points move at most
#: ``START_CLEAR_STEPS dt max_point_speed``).  10 steps (1 s at the default dt) give
#: a policy time to react to the nearest obstacle before it can arrive.
START_CLEAR_STEPS = 10
#: Task draws a reset tries for a start clear of the moving obstacles before it takes the
#: fallback task (checked clear when the environment is built).
DRAW_TRIES = 64


@kernel(numpy_errors=True, allocates=False)
def _motion_row(motion, i):
    """Environment ``i``'s :class:`Motion` of the vector environment's batched ones."""
    return Motion(
        clock=motion.clock[i], MW=motion.MW[i], mwb=motion.mwb[i], mcache=motion.mcache[i], halt=motion.halt[i],
        lim=motion.lim[i], best=motion.best[i], bestp=motion.bestp[i],
    )  # fmt: skip


@kernel(numpy_errors=True, allocates=False)
def _observe_dynamic(env, mo, scene, mv):
    """Write the observation of ``env.state`` into ``env.obs`` (NavigateDynamicEnv's Observation Space).

    Entries 0-7 as Navigate's; then ``k`` slots of :data:`~polyworld.envs._kernels.SLOT` entries for the ``k``
    nearest obstacles within ``sensor_range`` (static, walls and moving alike; ties:
    lower obstacle index first): GJK distance / sensor_range, unit direction robot ->
    obstacle (robot frame), and the velocity of the obstacle's witness point relative
    to the robot's witness point (robot frame) / ``vel_scale``.  Also the clearance and
    cost into ``env.out`` and the goal pair, as :func:`polyworld.envs._kernels._observe`.
    """
    state = env.state
    cache = env.cache
    mcache = mo.mcache
    obs = env.obs
    params = scene.params
    owner = scene.owner
    x, y, _th, c, s, i = _observe_head(env, scene)  # goal_conditioned is refused: the goal, then the velocity
    sr = params[P_SENSOR_R]
    best = mo.best
    bestp = mo.bestp
    nob = best.shape[0]
    for o in range(nob):
        best[o] = np.inf
        bestp[o] = -1
    # each obstacle's nearest pair (code p >= 0: static pair p; code -1 - p: moving pair p), and the clearance
    clear = np.inf
    near = env.near
    Ms = near.shape[0] - 1  # static pairs in slots (polyworld.sim.motion._pair_distances_near): slot a < near[0] in use
    for p in range(cache.shape[0]):
        if p % Ms >= near[0]:
            continue
        d = cache[p, 0]
        if d < clear:
            clear = d
        o = owner[near[1 + p % Ms]]
        if d < best[o]:
            best[o] = d
            bestp[o] = p
    KM = mv.mowner.shape[0]
    for p in range(mcache.shape[0]):
        d = mcache[p, 0]
        if d < clear:
            clear = d
        o = mv.first_id + mv.mowner[p % KM]
        if d < best[o]:
            best[o] = d
            bestp[o] = -1 - p
    # robot velocity (world frame) of the last step: v_ref and w
    vxw = c * state[S_VX] - s * state[S_VY]
    vyw = s * state[S_VX] + c * state[S_VY]
    w = state[S_W]
    k = scene.k_nearest
    last_d = -np.inf
    last_o = -1
    for _m in range(k):
        o_sel, d_sel = _next_nearest(best, nob, sr, last_d, last_o)
        if o_sel < 0:
            _observe_unsensed(obs, i)
            i += SLOT
            continue
        last_d = d_sel
        last_o = o_sel
        p = bestp[o_sel]
        if p >= 0:
            row = cache[p]
            ux = 0.0
            uy = 0.0
        else:
            row = mcache[-1 - p]
            mm = mv.mowner[(-1 - p) % KM]
            ux, uy = _mover_velocity(mv.MP, mv.WP, mm, mo.clock[mm], row[5], row[6])
        # minus the robot's witness point velocity v_ref + w x (a - p)
        ux -= vxw - w * (row[4] - y)
        uy -= vyw + w * (row[3] - x)
        _observe_slot(obs, i, row[0], row[1], row[2], ux, uy, c, s, sr, mv.vel_scale)
        i += SLOT
    clear = min(clear, _clearance_cap(params))
    _observe_end(env, params, clear)


@kernel(numpy_errors=True, allocates=False)
def _dynamic_reset(env, mo, scene, mv):
    """Initialize an episode whose pose and goal are in ``env.state``: clocks at 0, distances, potential, observation."""
    state = env.state
    params = scene.params
    _start_episode(env, scene)
    cut = _sense_cutoff(params)
    for m in range(mo.clock.shape[0]):
        mo.clock[m] = 0.0
        mo.lim[m] = cut
    _place_movers(mv.ML, mv.moff, mv.MP, mv.WP, mo.clock, mo.MW, mo.mwb)
    _mover_pairs(env.RW, scene.roff, params[P_RADIUS], state[S_X], state[S_Y], mo.MW, mv.moff, mv.mowner, mo.mwb, mo.lim,
                 mo.mcache)  # fmt: skip
    _observe_dynamic(env, mo, scene, mv)
    env.out[O_GOAL_DIST] = _goal_euclid(state)


@kernel(numpy_errors=True, allocates=False)
def _dynamic_step(action, env, mo, scene, mv):
    """One step: dynamics, the joint sweep of robot and moving obstacles, reward, observation.

    The reward is :func:`polyworld.envs._kernels._navigate_step`'s (:func:`polyworld.envs._kernels._score`).
    """
    state = env.state
    x0 = state[S_X]
    y0 = state[S_Y]
    vx, vy, w, dx, dy, dth = _commanded(action, state, scene)
    t, collided = _move_dynamic(
        _robot_parts(scene), _world_parts(scene), _sense_cutoff(scene.params), state, dx, dy, dth, _pair_cache(env), mv, mo,
    )  # fmt: skip
    _achieved(state, collided, vx, vy, w, x0, y0)
    _observe_dynamic(env, mo, scene, mv)
    _score(env, scene, collided, t)


@kernel(numpy_errors=True, allocates=False)
def _dynamic_reset_plain(env, mo, scene, mv):
    """:func:`_dynamic_reset` called from Python with plain tuples."""
    _dynamic_reset(Buffers(*env), Motion(*mo), Scene(*scene), Movers(*mv))


@kernel(numpy_errors=True, allocates=False)
def _dynamic_step_checked(raw, action, env, mo, scene, mv):
    """:func:`_dynamic_step` for a raw action: False (and nothing changed) if it is not finite."""
    for i in range(raw.shape[0]):
        if not math.isfinite(raw[i]):
            return False
    for i in range(raw.shape[0]):
        action[i] = min(1.0, max(-1.0, float(raw[i])))
    _dynamic_step(action, Buffers(*env), Motion(*mo), Scene(*scene), Movers(*mv))
    return True


@kernel(numpy_errors=True, allocates=False)
def _start_clear(R, roff, x, y, th, RW, mo, mv):
    """Whether the robot at ``(x, y, th)``, at rest, is clear of every moving obstacle's swept volume over ``mv.horizon`` s.

    Obstacle ``m`` starts at script time 0; its points move at most ``horizon
    max_point_speed`` (:attr:`polyworld.sim.moving.MovingObstacle.max_point_speed`), so a
    GJK distance (seed F.5) above that plus ``2 CONTACT_SKIN`` certifies the robot
    untouched for the horizon.  Uses ``RW``, ``mo.MW``, ``mo.mwb``, ``mo.mcache``, ``mo.clock`` as scratch.
    """
    _place(R, x, y, th, RW)
    for m in range(mo.clock.shape[0]):
        mo.clock[m] = 0.0
    _place_movers(mv.ML, mv.moff, mv.MP, mv.WP, mo.clock, mo.MW, mo.mwb)
    nr = roff.shape[0] - 1
    KM = mv.moff.shape[0] - 1
    for i in range(nr):
        for j in range(KM):
            p = i * KM + j
            _pair_gjk(RW, roff, mo.MW, mv.moff, i, j, p, mo.mcache)
            need = mv.horizon * mv.MP[mv.mowner[j], M_VMAX] + 2.0 * CONTACT_SKIN
            if not mo.mcache[p, 0] > need:
                return False
    return True


@kernel(numpy_errors=True, allocates=False)
def _draw_dynamic_task(S, tasks, scene, mo, mv, out, RW):
    """Draw a task from stream ``S`` whose start is clear of the moving obstacles (:func:`_start_clear`).

    :func:`polyworld.sim.tasks._draw_task` on ``tasks`` (a :class:`polyworld.envs.vector.TaskSource`)
    up to :data:`DRAW_TRIES` times; a draw that gives up, or no clear start in that many,
    takes the ``fallback`` task (start, goal, row: checked clear when the environment was
    built).  Returns the goal's field row; ``out`` gets start and goal.
    """
    ts = TaskSource(*tasks)
    scene = Scene(*scene)
    mo = Motion(*mo)
    mv = Movers(*mv)
    shapes = _task_shapes(scene, ts)
    for _ in range(DRAW_TRIES):
        row = _draw_task(S, ts.lo, ts.hi, ts.lattice, shapes, ts.bounds, out, RW)
        if row == -2:
            break
        if _start_clear(scene.R, scene.roff, out[0], out[1], out[2], RW, mo, mv):
            return row
    for q in range(6):
        out[q] = ts.fallback[q]
    return int(ts.fallback[6])
