"""The step of one Navigate environment: numba kernels over plain arrays, and their layouts.

:class:`polyworld.envs.navigate.NavigateEnv` and
:class:`polyworld.envs.vector.NavigateVectorEnv` run these very kernels, one
environment per call (the vector environment in a loop over them), so that both give
the same results bit for bit.

Arguments come in two named bundles (``typing.NamedTuple``; numba types them as
named tuples and reads their fields by name, at no cost in compiled code):

* :class:`Scene`: what every environment of one configuration shares and the
  kernels only read: ``params`` (the float settings, ``P_*`` layout), the integer
  and boolean settings as such, the robot's and the world's convex parts, the world
  parts' broad-phase bounds, the goal-cell field table and the lidar's tables;
* :class:`Buffers`: one environment's working arrays: ``state`` (``S_*`` layout),
  the pair-distance cache, scratch, the observation, the goal pair and the step's
  outputs (``O_*`` layout).  The vector environment holds the same bundle with a
  leading axis of environments; :func:`_row` gives environment ``i``'s.

The image observation (``observation_mode="image"``) has a kernel and a bundle of its
own, :func:`_observe_image` and :class:`Imaging`, called after the step kernels: the
step kernels do not change, nor their compile time, when no image is asked for.

Python builds the bundles by keyword and the kernels read them by name, so no two
arrays can trade places unnoticed.  Python hands them to a kernel as plain tuples
(``tuple(bundle)``, made once): numba's dispatcher types a plain tuple of arrays in
its compiled fast path but a named tuple through a Python fallback on every call;
the kernels called from Python rebuild the named bundle first (``Scene(*scene)``,
free in compiled code; a bundle that is already named passes through unchanged).
The kernels allocate nothing and are compiled without reference counting
(``allocates=False``, :mod:`polyworld._numba`): otherwise every call between them
would count references to each array of the bundles it passes.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from polyworld._numba import _prefetch, kernel
from polyworld.constants import CONTACT_SKIN
from polyworld.geometry.lidar import _cast_rays_grid_scaled
from polyworld.geometry.raster import _fill_convex, _fill_disk, _fill_parts
from polyworld.sim.families import door_distance, door_waypoint
from polyworld.sim.motion import (
    PairCache,
    RobotParts,
    WorldParts,
    _displacement,
    _move,
    _pair_distances_near,
    _place,
    _velocity3,
)
from polyworld.sim.tasks import _field_lookup_q, _landmark_bound

# ------------------------------------------------------------------------------ layout
# state[] of one environment (float64)
S_X, S_Y, S_TH = 0, 1, 2  # pose
S_VX, S_VY, S_W = 3, 4, 5  # body-frame velocity achieved by the last step
S_PATH = 6  # xy length driven this episode
S_PHI = 7  # shaping potential Phi(s) of the current state
S_GX, S_GY = 8, 9  # goal position
S_FIELD_LAST = 10  # last finite geodesic distance (fallback inside blocked lattice cells)
S_FROW = 11  # row of the goal-cell field table shaping this episode (-1: Euclidean shaping)
N_STATE = 12

# params[] shared by the environments of one configuration (float64; the integer and
# boolean settings are fields of Scene)
P_DT, P_VMAX, P_WMAX = 0, 1, 2
P_RADIUS = 3  # robot radius about its reference point
P_SUCCESS_R = 4
P_W_PROGRESS, P_W_CLEAR, P_MARGIN, P_W_COLLIDE, P_BONUS, P_GAMMA, P_W_TIME = 5, 6, 7, 8, 9, 10, 11
P_SENSOR_R, P_LIDAR_R, P_GOAL_SCALE = 12, 13, 14
P_FX0, P_FY0, P_FH, P_FQ = 15, 16, 17, 18  # the task lattice of the fields: origin, spacing, quantum
P_IMG_HALF, P_IMG_PIX, P_IMG_TOL = 19, 20, 21  # image window: half side, pixel size, containment tolerance
P_FLANDMARKS = 22  # 1: the field table holds landmark fields, S_FROW the goal's cell (polyworld.sim.tasks, "Landmarks")
P_POSE = 23  # 1: the observation ends with the pose (observe_pose=True, _observe_pose)
P_POSE_CX, P_POSE_CY, P_POSE_HX, P_POSE_HY = 24, 25, 26, 27  # the world bounds' centre and half sides
P_VEL_SCALE = 28  # MultiNavigate: relative speeds in the observation are divided by this
P_CUTOFF = 29  # MultiNavigate: distance within which the robots' pair distances are exact
P_DOORS = 30  # 1: shaping by the level's doors (Scene.doors, polyworld.sim.families.door_distance)
P_WAYPOINT = 31  # 1: the observation ends with the doors' next waypoint (observe_waypoint=True, _observe_waypoint)
N_PARAMS = 32
#: entries of the pose observation (observe_pose=True): x, y normalized in the world bounds, cos and sin of the heading
N_POSE = 4
#: entries of the waypoint observation (observe_waypoint=True): its unit direction in the robot's frame, its distance
N_WAYPOINT = 3

# image channels (uint8, channels last) and their values
C_OBSTACLES, C_GOAL, C_ROBOT = 0, 1, 2
N_CHANNELS = 3
#: value of a set pixel; the goal channel's direction marker (goal outside the window) is GOAL_MARKER
PIXEL_ON = 255
GOAL_MARKER = 128

# the observation vector, as every environment lays it out: the goal (N_OBS_GOAL entries, _observe_goal), the
# velocity (N_OBS_VEL entries, _observe_velocity), then the k nearest obstacles (Navigate: distance and direction,
# 3 entries each; NavigateDynamic and MultiNavigate also the relative velocity, SLOT entries each, _observe_slot)
N_OBS_GOAL = 5
N_OBS_VEL = 3
SLOT = 5

# out[] of a step (float64)
O_REWARD, O_COLLIDED, O_SUCCESS, O_CLEARANCE, O_COST, O_GOAL_DIST, O_T = 0, 1, 2, 3, 4, 5, 6
N_OUT = 7


# ------------------------------------------------------------------------------ bundles
class Scene(NamedTuple):
    """What the environments of one configuration share; the kernels only read it."""

    #: float64 (N_PARAMS,): the ``P_*`` settings
    params: np.ndarray
    #: dynamics model (:data:`polyworld.sim.motion.DYNAMICS` code)
    dynamics: int
    #: obstacles reported in the observation
    k_nearest: int
    #: Dict observation (no goal-dependent entries in the vector part)
    goal_conditioned: bool
    #: geodesic shaping (rows of ``fields``), else Euclidean
    geodesic: bool
    #: n_theta of the task lattice of ``fields``
    field_n_theta: int
    #: the robot's convex parts (local frame) and their offsets
    R: np.ndarray
    roff: np.ndarray
    #: the world's convex parts (:attr:`polyworld.sim.world.World.packed`), offsets, owning obstacle
    W: np.ndarray
    woff: np.ndarray
    owner: np.ndarray
    #: broad-phase bounds of the world's parts (:func:`polyworld.sim.motion.part_bounds`)
    part_bounds: np.ndarray
    #: the uniform grid over the world's parts (:func:`polyworld.sim.motion.world_grid`): header and cell lists
    grid: np.ndarray
    grid_cells: np.ndarray
    #: goal-cell field table (:attr:`polyworld.sim.tasks.TaskTables.fields`; a placeholder for Euclidean shaping)
    fields: np.ndarray
    #: the lidar (:func:`polyworld.geometry.lidar.lidar_arrays`): ray angles, culling grid, cell lists
    lidar_angles: np.ndarray
    lidar_grid: np.ndarray
    lidar_cells: np.ndarray
    #: a level's door table (:func:`polyworld.sim.families.door_table`) when ``params[P_DOORS]`` or
    #: ``params[P_WAYPOINT]``; else a placeholder
    doors: np.ndarray


class Buffers(NamedTuple):
    """One environment's working arrays (the vector environment's: the same with a leading axis)."""

    #: float64 (N_STATE,): the ``S_*`` state, updated in place
    state: np.ndarray
    #: float64 (robot parts x M slots, 7): the pair distances at the current pose of the parts within
    #: :func:`_sense_cutoff` (and some a little farther), pair ``(i, slot a)`` at ``i * M + a``; the parts without a
    #: slot are farther (:func:`polyworld.sim.motion._pair_distances_near`)
    cache: np.ndarray
    #: scratch of ``Scene.R``'s shape (the robot's placed vertices)
    RW: np.ndarray
    #: int64 (M + 1,): how many slots are used, then the part of each slot, ascending
    #: (:func:`polyworld.sim.motion._pair_distances_near`; ``M`` = :func:`polyworld.sim.motion.slots_for`)
    near: np.ndarray
    #: float32: the observation vector
    obs: np.ndarray
    #: float64 (4,): ``(x, y, g_x, g_y)``, the achieved and desired goals
    goal_out: np.ndarray
    #: float64 (N_OUT,): the ``O_*`` outputs of the last step or reset
    out: np.ndarray


class Imaging(NamedTuple):
    """What the image observation reads (:func:`_observe_image`): the world's and the robot's parts as half-planes."""

    #: float64 (N_PARAMS,): the ``P_*`` settings (``P_IMG_*``, ``P_SUCCESS_R``)
    params: np.ndarray
    #: half-plane rows (a, b, c) of the world's parts (rows as ``Scene.W``, :func:`polyworld.geometry.raster.part_halfplanes`),
    #: then four rows: the closed half-planes outside the bounds, x <= x_min, x >= x_max, y <= y_min, y >= y_max
    H: np.ndarray
    #: the world's part offsets and broad-phase bounds (``Scene.woff``, ``Scene.part_bounds``)
    woff: np.ndarray
    part_bounds: np.ndarray
    #: the number of leading world parts drawn: the obstacles' (the walls are drawn as the outside of the bounds)
    parts: int
    #: the robot's parts: half-plane rows (local frame, rows as ``Scene.R``), offsets and broad-phase bounds
    RH: np.ndarray
    roff: np.ndarray
    rbounds: np.ndarray


# ------------------------------------------------------------------------------ kernels
@kernel(inline=True, numpy_errors=True, allocates=False)
def _row(buffers, i):
    """Environment ``i``'s :class:`Buffers` of the vector environment's batched ones."""
    return Buffers(
        state=buffers.state[i], cache=buffers.cache[i], RW=buffers.RW[i], near=buffers.near[i], obs=buffers.obs[i],
        goal_out=buffers.goal_out[i], out=buffers.out[i],
    )  # fmt: skip


@kernel(inline=True, numpy_errors=True, allocates=False)
def _robot_parts(scene):
    """The robot of a :class:`Scene` as the motion kernels take it (:class:`polyworld.sim.motion.RobotParts`)."""
    return RobotParts(scene.R, scene.roff, scene.params[P_RADIUS])


@kernel(inline=True, numpy_errors=True, allocates=False)
def _world_parts(scene):
    """The static world of a :class:`Scene` as the motion kernels take it (:class:`polyworld.sim.motion.WorldParts`)."""
    return WorldParts(scene.W, scene.woff, scene.part_bounds, scene.grid, scene.grid_cells)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _pair_cache(env):
    """The pair cache of a :class:`Buffers` as the motion kernels take it (:class:`polyworld.sim.motion.PairCache`)."""
    return PairCache(env.cache, env.near, env.RW)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _prefetch_row(buffers, i):
    """Prefetch environment ``i``'s used pair-cache rows (:func:`polyworld._numba._prefetch`; no effect on results).

    The batched step calls it for the next environment while it steps this one: each
    environment's cache starts a kilobyte or so after the previous one's, a stride the
    hardware prefetcher does not follow, and the step's first read of it (the
    conservative advancement's) otherwise waits for memory.  Rows ``r M`` to ``r M +
    near[0]`` of each robot part ``r`` (``M`` slots), one element per cache line.
    Inlined: a call would pass the whole bundle, some seventy words, for a few prefetches.
    """
    if i >= buffers.cache.shape[0]:
        return
    cache = buffers.cache[i]
    near = buffers.near[i]
    M = near.shape[0] - 1
    w = cache.shape[1]
    n = near[0]
    if n <= 0:
        return
    for r0 in range(0, cache.shape[0], M):
        q1 = (r0 + n) * w
        for q in range(r0 * w, q1, 8):  # 8 float64 = one 64-byte line
            _prefetch(cache, q)
        _prefetch(cache, q1 - 1)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _pose_trig(state):
    """``(x, y, th, cos th, sin th)`` of the pose in ``state`` (``S_*`` layout): what every observation starts from."""
    th = state[S_TH]
    return state[S_X], state[S_Y], th, math.cos(th), math.sin(th)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _goal_euclid(state):
    """The Euclidean distance from the reference point to the goal (``S_*`` layout)."""
    ex = state[S_GX] - state[S_X]
    ey = state[S_GY] - state[S_Y]
    return math.sqrt(ex * ex + ey * ey)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _goal_distance(state, scene):
    """Distance to the goal used by the shaping potential: geodesic or Euclidean.

    With ``params[P_DOORS]`` the path through the level's doors
    (:func:`polyworld.sim.families.door_distance` on ``scene.doors``).  With
    ``state[S_FROW] >= 0`` the geodesic cost to the goal's cell, read from row
    ``S_FROW`` of the goal-cell field table ``scene.fields`` of :class:`polyworld.sim.tasks.TaskTables`
    (:func:`polyworld.sim.tasks._field_lookup_q`), or on a world too large for those, the
    landmarks' lower bound on it (:func:`polyworld.sim.tasks._landmark_bound`, ``S_FROW`` the
    goal's cell); where the lattice has no finite value
    about the robot (cells it counts blocked although the exact robot is free), the
    last finite value stands in.  Otherwise the Euclidean distance to the goal.
    """
    p = scene.params
    if p[P_DOORS] > 0.0:
        return door_distance(scene.doors, state[S_X], state[S_Y], state[S_GX], state[S_GY])
    if state[S_FROW] < 0.0:
        return _goal_euclid(state)
    if p[P_FLANDMARKS] > 0.0:  # a large world: the landmarks' lower bound
        g = _landmark_bound(
            scene.fields, int(state[S_FROW]), p[P_FX0], p[P_FY0], p[P_FH], scene.field_n_theta, p[P_FQ],
            state[S_X], state[S_Y], state[S_TH],
        )  # fmt: skip
    else:
        g = _field_lookup_q(
            scene.fields, int(state[S_FROW]), p[P_FX0], p[P_FY0], p[P_FH], scene.field_n_theta, p[P_FQ],
            state[S_X], state[S_Y], state[S_TH],
        )  # fmt: skip
    if math.isfinite(g):
        state[S_FIELD_LAST] = g
        return g
    return state[S_FIELD_LAST]


@kernel(numpy_errors=True, allocates=False)
def _clearance_cap(params):
    """``max(sensor_range, clearance_margin)``: the reported clearance is exact below it and capped at it."""
    return max(params[P_SENSOR_R], params[P_MARGIN])


@kernel(numpy_errors=True, allocates=False)
def _sense_cutoff(params):
    """Distance within which a step computes exact pair distances (the other parts get no slot in the cache).

    At least :func:`_clearance_cap` (obstacles beyond ``sensor_range`` are "not
    sensed"; the clearance penalty and the safety cost need the exact clearance
    below ``clearance_margin``) and at least the reach of any one step,
    ``dt (sqrt(2) max_speed + radius max_turn_rate)`` plus slack: then the next
    step's conservative advancement finds every pair it can reach already computed
    at the pose the previous step placed the robot at (computing one later, at the
    wrapped heading, would change results in the last bits).
    """
    reach = params[P_DT] * (math.sqrt(2.0) * params[P_VMAX] + params[P_RADIUS] * params[P_WMAX])
    return max(_clearance_cap(params), reach + 4.0 * CONTACT_SKIN)


@kernel(numpy_errors=True, allocates=False)
def _observe_velocity(obs, i, state, params):
    """Observation entries ``i`` to ``i + 2``: the body-frame velocity of the last step over ``max_speed`` and ``max_turn_rate``."""
    obs[i] = state[S_VX] / params[P_VMAX]
    obs[i + 1] = state[S_VY] / params[P_VMAX]
    obs[i + 2] = state[S_W] / params[P_WMAX]


@kernel(numpy_errors=True, allocates=False)
def _next_nearest(best, n, sr, last_d, last_o):
    """The nearest body of ``best[0:n]`` (distances) after ``(last_d, last_o)`` in (distance, index) order, within ``sr``.

    Returns ``(o, d)``, ``o = -1`` when there is none.  Called ``k`` times, from
    ``(-inf, -1)`` and then from the last one returned, it gives the ``k`` nearest within
    ``sr``, nearest first, ties to the lower index.
    """
    o_sel = -1
    d_sel = np.inf
    for o in range(n):
        d = best[o]
        if not d <= sr or d < last_d or (d == last_d and o <= last_o):
            continue
        if d < d_sel:
            d_sel = d
            o_sel = o
    return o_sel, d_sel


@kernel(numpy_errors=True, allocates=False)
def _observe_slot(obs, i, d, nx, ny, ux, uy, c, s, sr, vs):
    """A sensed body's :data:`SLOT` entries at ``i``: distance ``d`` over ``sr``, then the unit direction ``(nx, ny)``
    and the relative velocity ``(ux, uy)`` over ``vs`` (clipped to [-1, 1]), both from the world frame into the robot's
    (heading cosine and sine ``(c, s)``)."""
    obs[i] = d / sr
    obs[i + 1] = c * nx + s * ny
    obs[i + 2] = -s * nx + c * ny
    obs[i + 3] = min(1.0, max(-1.0, (c * ux + s * uy) / vs))
    obs[i + 4] = min(1.0, max(-1.0, (-s * ux + c * uy) / vs))


@kernel(numpy_errors=True, allocates=False)
def _observe_unsensed(obs, i):
    """The :data:`SLOT` entries at ``i`` of a body not sensed (fewer than ``k`` within ``sensor_range``): 1, then zeros."""
    obs[i] = 1.0
    for q in range(1, SLOT):
        obs[i + q] = 0.0


@kernel(numpy_errors=True, allocates=False)
def _reward(state, params, phi, clear, collided, success):
    """The reward of a step (:func:`_navigate_step`'s docstring) that ends at potential ``phi``; ``state[S_PHI]`` becomes it.

    Shaping ``gamma phi - state[S_PHI]``, the clearance penalty for clearance ``clear``,
    the collision penalty, the success bonus and the time charge.  Every environment's
    step (Navigate's, NavigateDynamic's, MultiNavigate's robots') scores with it.
    """
    r = params[P_GAMMA] * phi - state[S_PHI]
    margin = params[P_MARGIN]
    if margin > 0.0 and clear < margin:
        r -= params[P_W_CLEAR] * (margin - clear) / margin
    if collided:
        r -= params[P_W_COLLIDE]
    if success:
        r += params[P_BONUS]
    r -= params[P_W_TIME]
    state[S_PHI] = phi
    return r


@kernel(numpy_errors=True, allocates=False)
def _observe_goal(obs, state, params, x, y, c, s):
    """Observation entries 0-4: the goal in the robot's frame (``(c, s)`` its heading's cosine and sine)
    over the goal scale, its unit direction, and its distance over ``sensor_range`` capped at 1."""
    ex = state[S_GX] - x
    ey = state[S_GY] - y
    lx = c * ex + s * ey
    ly = -s * ex + c * ey
    obs[0] = lx / params[P_GOAL_SCALE]
    obs[1] = ly / params[P_GOAL_SCALE]
    dg = math.sqrt(lx * lx + ly * ly)
    if dg > 0.0:
        obs[2] = lx / dg
        obs[3] = ly / dg
    else:
        obs[2] = 1.0
        obs[3] = 0.0
    # goal distance at sensor resolution: fine-grained where the goal is near
    obs[4] = min(dg, params[P_SENSOR_R]) / params[P_SENSOR_R]


@kernel(inline=True, numpy_errors=True, allocates=False)
def _observe_head(env, scene):
    """The entries every observation vector starts with, into ``env.obs``: the goal (:data:`N_OBS_GOAL` entries,
    :func:`_observe_goal`), or when ``scene.goal_conditioned`` the heading's cosine and sine (the goal is in the Dict
    observation's other keys), then the velocity (:data:`N_OBS_VEL` entries, :func:`_observe_velocity`).

    Returns the pose and its heading's cosine and sine, ``(x, y, th, c, s)`` (:func:`_pose_trig`), and the index of
    the next entry.
    """
    state = env.state
    obs = env.obs
    params = scene.params
    x, y, th, c, s = _pose_trig(state)
    if not scene.goal_conditioned:
        _observe_goal(obs, state, params, x, y, c, s)
        i = N_OBS_GOAL
    else:
        obs[0] = c
        obs[1] = s
        i = 2
    _observe_velocity(obs, i, state, params)
    return x, y, th, c, s, i + N_OBS_VEL


@kernel(numpy_errors=True, allocates=False)
def _observe_pose(obs, i, params, x, y, c, s):
    """Observation entries ``i`` to ``i + 3`` (``observe_pose=True``): the reference point's ``x, y`` mapped from the
    world's bounds onto [-1, 1] (clipped there: only a reference point outside its robot's footprint can leave the
    bounds), then the heading's cosine and sine ``(c, s)``."""
    u = (x - params[P_POSE_CX]) / params[P_POSE_HX]
    v = (y - params[P_POSE_CY]) / params[P_POSE_HY]
    obs[i] = min(1.0, max(-1.0, u))
    obs[i + 1] = min(1.0, max(-1.0, v))
    obs[i + 2] = c
    obs[i + 3] = s


@kernel(numpy_errors=True, allocates=False)
def _observe_waypoint(obs, i, state, scene, x, y, c, s):
    """Observation entries ``i`` to ``i + 2`` (``observe_waypoint=True``): the unit direction, in the robot's frame
    (``(c, s)`` its heading's cosine and sine), of the next corner of the doors' path to the goal
    (:func:`polyworld.sim.families.door_waypoint` on ``scene.doors``), then its distance over ``sensor_range``
    capped at 1.  In the goal's cell the corner is the goal."""
    wx, wy = door_waypoint(scene.doors, x, y, state[S_GX], state[S_GY])
    ex = wx - x
    ey = wy - y
    lx = c * ex + s * ey
    ly = -s * ex + c * ey
    d = math.sqrt(lx * lx + ly * ly)
    if d > 0.0:
        obs[i] = lx / d
        obs[i + 1] = ly / d
    else:
        obs[i] = 1.0
        obs[i + 1] = 0.0
    sr = scene.params[P_SENSOR_R]
    obs[i + 2] = min(d, sr) / sr


@kernel(numpy_errors=True, allocates=False)
def _observe_end(env, params, clear):
    """The outputs every observation ends with: the clearance ``clear`` (capped already) and the safety cost into
    ``env.out``, and ``(x, y, g_x, g_y)`` of ``env.state`` into ``env.goal_out``."""
    state = env.state
    out = env.out
    out[O_CLEARANCE] = clear
    out[O_COST] = max(0.0, params[P_MARGIN] - clear)
    goal_out = env.goal_out
    goal_out[0] = state[S_X]
    goal_out[1] = state[S_Y]
    goal_out[2] = state[S_GX]
    goal_out[3] = state[S_GY]


@kernel(numpy_errors=True, allocates=False)
def _start_state(state):
    """The state entries an episode starts with, its pose and goal given: at rest, nothing driven, the Euclidean goal
    distance as the last finite geodesic one."""
    state[S_VX] = 0.0
    state[S_VY] = 0.0
    state[S_W] = 0.0
    state[S_PATH] = 0.0
    state[S_FIELD_LAST] = math.sqrt((state[S_GX] - state[S_X]) ** 2 + (state[S_GY] - state[S_Y]) ** 2)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _observe(env, scene):
    """Write the observation of ``env.state`` into ``env.obs``.

    ``env.cache`` holds the pair distances at the current pose, exact up to
    :func:`_sense_cutoff` (the parts without a slot are farther than it); also
    writes the minimum clearance (capped at :func:`_clearance_cap`) and the safety cost into
    ``env.out`` and ``(x, y, g_x, g_y)`` into ``env.goal_out``.
    """
    cache = env.cache
    obs = env.obs
    params = scene.params
    owner = scene.owner
    x, y, th, c, s, i = _observe_head(env, scene)
    k = scene.k_nearest
    nr = scene.roff.shape[0] - 1
    near = env.near
    M = near.shape[0] - 1
    # The k nearest obstacles within sensor_range, by exact GJK distance (min over the
    # obstacle's parts and the robot's parts; the cache holds the pairs within the
    # sensing cutoff), in one scan over the pairs.  The slots being filled hold,
    # meanwhile, each sensed obstacle's nearest pair so far and its index (integers,
    # exact in float32), kept sorted by (distance, obstacle index); the first pair of
    # an obstacle to reach its minimum distance is the one reported.  Only the pairs
    # of the parts in env.near's slots are computed; they are visited in the order of
    # the pair index i K + j (the slots' parts ascend), as a scan of all pairs would.
    sr = params[P_SENSOR_R]
    clear = np.inf
    cnt = 0
    nn = near[0]
    for ir in range(nr):
        for jn in range(nn):
            p = ir * M + jn
            d = cache[p, 0]
            if d < clear:
                clear = d
            if not d <= sr or k == 0:
                continue
            o = owner[near[1 + jn]]
            for m in range(cnt):  # already in a slot: keep the nearer pair
                if int(obs[i + 3 * m + 1]) == o:
                    if not d < cache[int(obs[i + 3 * m]), 0]:
                        o = -1
                        break
                    for m2 in range(m, cnt - 1):
                        obs[i + 3 * m2] = obs[i + 3 * m2 + 3]
                        obs[i + 3 * m2 + 1] = obs[i + 3 * m2 + 4]
                    cnt -= 1
                    break
            if o < 0:
                continue
            if cnt == k:
                dl = cache[int(obs[i + 3 * (k - 1)]), 0]
                if not (d < dl or (d == dl and o < int(obs[i + 3 * (k - 1) + 1]))):
                    continue  # not nearer than the k-th sensed so far
                m = k - 1
            else:
                m = cnt
                cnt += 1
            while m > 0:
                ds = cache[int(obs[i + 3 * (m - 1)]), 0]
                if ds > d or (ds == d and int(obs[i + 3 * (m - 1) + 1]) > o):
                    obs[i + 3 * m] = obs[i + 3 * (m - 1)]
                    obs[i + 3 * m + 1] = obs[i + 3 * (m - 1) + 1]
                    m -= 1
                else:
                    break
            obs[i + 3 * m] = p
            obs[i + 3 * m + 1] = o
    for m in range(k):
        if m < cnt:
            q = int(obs[i])
            obs[i] = cache[q, 0] / sr
            # unit direction robot -> obstacle, rotated into the robot's frame
            onx = cache[q, 1]
            ony = cache[q, 2]
            obs[i + 1] = c * onx + s * ony
            obs[i + 2] = -s * onx + c * ony
        else:  # fewer than k obstacles within sensor_range: "not sensed"
            obs[i] = 1.0
            obs[i + 1] = 0.0
            obs[i + 2] = 0.0
        i += 3
    # clearance: exact below max(sensor_range, clearance_margin), capped there
    clear = min(clear, _clearance_cap(params))
    # the lidar: each ray's range over lidar_range, all the rays in one call (none: no call)
    if scene.lidar_angles.shape[0] > 0:
        _cast_rays_grid_scaled(
            scene.lidar_grid, scene.lidar_cells, x, y, th, scene.lidar_angles, params[P_LIDAR_R], params[P_LIDAR_R],
            obs, i,
        )  # fmt: skip
    i += scene.lidar_angles.shape[0]
    if params[P_POSE] > 0.0:
        _observe_pose(obs, i, params, x, y, c, s)
        i += N_POSE
    if params[P_WAYPOINT] > 0.0:
        _observe_waypoint(obs, i, env.state, scene, x, y, c, s)
    _observe_end(env, params, clear)


@kernel(numpy_errors=True, allocates=False)
def _observe_image(state, image, spans, imaging):
    """Rasterize the egocentric image of ``state`` (``S_*`` layout) into ``image`` (:mod:`polyworld.geometry.raster`).

    ``image`` is uint8 ``(n, n, N_CHANNELS)``, ``spans`` int64 ``(n, 2)`` scratch and
    ``imaging`` the :class:`Imaging` bundle (named or a plain tuple).  Channels
    (NavigateEnv's Observation Space): ``C_OBSTACLES``: the obstacles' convex parts and
    everything outside the world's bounds (the walls and beyond: the four closed
    half-planes ``x <= x_min``, ``x >= x_max``, ``y <= y_min``, ``y >= y_max``);
    ``C_GOAL``: the disk of radius ``success_radius`` about the goal, and when the goal
    lies outside the window a ``GOAL_MARKER`` disk of that radius where the segment from
    the robot to the goal leaves the window, drawn first; ``C_ROBOT``: the robot's
    footprint (its parts in the local frame, which is the image's frame).

    A kernel of its own, called after the step kernels (not inside them): the vector
    observation's kernels stay as they are, and compile as fast, when no image is asked for.
    """
    im = Imaging(*imaging)
    n = image.shape[0]
    for r in range(n):
        for k in range(n):
            for q in range(image.shape[2]):
                image[r, k, q] = 0
    p = im.params
    x, y, _th, c, s = _pose_trig(state)
    h = p[P_IMG_HALF]
    pix = p[P_IMG_PIX]
    tol = p[P_IMG_TOL]
    _fill_parts(image, C_OBSTACLES, PIXEL_ON, im.H, im.woff, im.part_bounds, 0, im.parts, x, y, c, s, h, pix, tol, spans)
    # outside the bounds (the walls and beyond): four half-planes, the last rows of H
    m0 = im.woff[im.woff.shape[0] - 1]
    for j in range(m0, m0 + 4):
        _fill_convex(image, C_OBSTACLES, PIXEL_ON, im.H, j, j + 1, 0, n - 1, x, y, c, s, h, pix, tol, spans)
    ex = state[S_GX] - x
    ey = state[S_GY] - y
    gu = c * ex + s * ey
    gv = -s * ex + c * ey
    rg = p[P_SUCCESS_R]
    m = max(abs(gu), abs(gv))
    if m > h:  # outside the window: a marker where the way to the goal leaves it
        f = h / m
        _fill_disk(image, C_GOAL, GOAL_MARKER, f * gu, f * gv, rg, h, pix, spans)
    _fill_disk(image, C_GOAL, PIXEL_ON, gu, gv, rg, h, pix, spans)
    _fill_parts(
        image, C_ROBOT, PIXEL_ON, im.RH, im.roff, im.rbounds, 0, im.roff.shape[0] - 1, 0.0, 0.0, 1.0, 0.0,
        h, pix, tol, spans,
    )  # fmt: skip


@kernel(inline=True, numpy_errors=True, allocates=False)
def _start_episode(env, scene):
    """What every reset does before it observes, the pose and goal in ``env.state``: the state at rest, the robot
    placed, the static pair distances (:func:`_sense_cutoff`), the potential, and ``env.out`` zeroed.

    NavigateDynamic's reset adds its moving obstacles after it (they read none of what follows the pair distances).
    """
    state = env.state
    params = scene.params
    _start_state(state)
    _place(scene.R, state[S_X], state[S_Y], state[S_TH], env.RW)
    _pair_distances_near(_robot_parts(scene), _world_parts(scene), state[S_X], state[S_Y], _sense_cutoff(params), _pair_cache(env))
    state[S_PHI] = -params[P_W_PROGRESS] * _goal_distance(state, scene)
    out = env.out
    for q in range(out.shape[0]):
        out[q] = 0.0


@kernel(numpy_errors=True, allocates=False)
def _navigate_reset(env, scene):
    """Initialize an episode whose pose and goal are already in ``env.state``: distances, potential, observation.

    ``env`` and ``scene`` are :class:`Buffers` and :class:`Scene` (named tuples, as the
    kernels pass them; Python calls :func:`_navigate_reset_plain`).
    """
    _start_episode(env, scene)
    _observe(env, scene)
    env.out[O_GOAL_DIST] = _goal_euclid(env.state)


@kernel(numpy_errors=True, allocates=False)
def _navigate_reset_plain(env, scene):
    """:func:`_navigate_reset` called from Python, ``env`` and ``scene`` as plain tuples.

    The bundles are named here, so :func:`_navigate_reset` is compiled once, for the
    named bundles the vector environment's kernels pass too.
    """
    _navigate_reset(Buffers(*env), Scene(*scene))


@kernel(inline=True, numpy_errors=True, allocates=False)
def _score(env, scene, collided, t):
    """The step's reward and outputs, once the observation (and its clearance) is in ``env``.

    The reward of :func:`_navigate_step`'s docstring: shaping ``gamma Phi(s') - Phi(s)``,
    the clearance penalty, the collision penalty, the success bonus and the time charge;
    ``env.out`` gets reward, collided, success, goal distance and ``t``, ``state[S_PHI]``
    the new potential.  Shared by every step kernel (NavigateDynamic-v0's too).
    """
    state = env.state
    params = scene.params
    de = _goal_euclid(state)
    success = de <= params[P_SUCCESS_R]
    if success:
        phi = 0.0
    else:
        phi = -params[P_W_PROGRESS] * _goal_distance(state, scene)
    out = env.out
    out[O_REWARD] = _reward(state, params, phi, out[O_CLEARANCE], collided, success)
    out[O_COLLIDED] = 1.0 if collided else 0.0
    out[O_SUCCESS] = 1.0 if success else 0.0
    out[O_GOAL_DIST] = de
    out[O_T] = t


@kernel(inline=True, numpy_errors=True, allocates=False)
def _commanded(action, state, scene):
    """The body-frame velocity ``(vx, vy, w)`` that ``action`` (clipped already) commands under ``scene.dynamics``, and
    the displacement ``(dx, dy, dth)`` it asks of the pose in ``state`` over ``dt``: what every step's sweep moves."""
    params = scene.params
    vx, vy, w = _velocity3(action, scene.dynamics, params[P_VMAX], params[P_WMAX])
    dx, dy, dth = _displacement(state[S_TH], vx, vy, w, params[P_DT])
    return vx, vy, w, dx, dy, dth


@kernel(inline=True, numpy_errors=True, allocates=False)
def _achieved(state, collided, vx, vy, w, x0, y0):
    """After a step's sweep from ``(x0, y0)``: the velocity achieved (the commanded one, zero after a collision)
    and the path driven, into ``state``."""
    if collided:
        state[S_VX] = 0.0
        state[S_VY] = 0.0
        state[S_W] = 0.0
    else:
        state[S_VX] = vx
        state[S_VY] = vy
        state[S_W] = w
    state[S_PATH] += math.sqrt((state[S_X] - x0) ** 2 + (state[S_Y] - y0) ** 2)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _navigate_step(action, env, scene):
    """One step of one Navigate environment: dynamics, continuous collision, reward, observation.

    ``action`` is already clipped to ``[-1, 1]``; ``env`` (:class:`Buffers`) is
    updated in place: state, cache, observation, goal pair and outputs; ``scene`` is
    the :class:`Scene` (named tuples, as the kernels pass them).

    Reward (weights in ``params``): potential-based shaping ``gamma Phi(s') - Phi(s)``
    with ``Phi = -w_progress d_goal`` (Ng, Harada & Russell 1999; ``Phi = 0`` at a
    success, which ends the episode), minus ``w_clearance max(0, margin - d) / margin``
    for the GJK clearance ``d``, minus ``w_collision`` at a collision, plus the success
    bonus, minus ``w_time``.
    """
    state = env.state
    x0 = state[S_X]
    y0 = state[S_Y]
    vx, vy, w, dx, dy, dth = _commanded(action, state, scene)
    t, collided = _move(_robot_parts(scene), _world_parts(scene), _sense_cutoff(scene.params), state, dx, dy, dth, _pair_cache(env))
    _achieved(state, collided, vx, vy, w, x0, y0)
    _observe(env, scene)
    _score(env, scene, collided, t)


@kernel(numpy_errors=True, allocates=False)
def _navigate_step_checked(raw, action, env, scene):
    """:func:`_navigate_step` for a raw action: False (and nothing changed) if it is not finite.

    ``raw`` (any float dtype) is clipped to ``[-1, 1]`` into ``action`` first; ``env``
    and ``scene`` are :class:`Buffers` and :class:`Scene`, named or plain tuples.
    """
    for i in range(raw.shape[0]):
        if not math.isfinite(raw[i]):
            return False
    for i in range(raw.shape[0]):
        action[i] = min(1.0, max(-1.0, float(raw[i])))
    _navigate_step(action, Buffers(*env), Scene(*scene))
    return True
