"""A native batched vector environment of Navigate: every environment stepped in one numba call.

:class:`NavigateVectorEnv` serves ``gym.make_vec(id, num_envs=N)`` for every registered
ID (``vector_entry_point``), and :class:`SB3VecEnv` adapts it to stable-baselines3.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from polyworld._numba import kernel
from polyworld._team import _claim_run, default_threads, launch
from polyworld.sim.motion import _wrap_angle
from polyworld.sim.tasks import STREAM_WORDS, T_RRAD, TaskLattice, _draw_index, _draw_task, stream_state

from ._kernels import (  # fmt: skip
    N_OUT,
    N_STATE,
    O_CLEARANCE,
    O_COLLIDED,
    O_COST,
    O_GOAL_DIST,
    O_REWARD,
    O_SUCCESS,
    P_W_COLLIDE,
    S_FROW,
    S_GX,
    S_GY,
    S_PATH,
    S_TH,
    S_X,
    S_Y,
    Buffers,
    Scene,
    _navigate_reset,
    _navigate_step,
    _observe_image,
    _prefetch_row,
    _row,
)
from .navigate import NavigateEnv

__all__ = ["NavigateVectorEnv", "SB3VecEnv", "AUTORESET_MODES"]

#: Autoreset modes served (Gymnasium's names): NEXT_STEP is the default.
AUTORESET_MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
#: Environments drawn by :meth:`NavigateVectorEnv.render` unless told otherwise.
RENDER_ENVS = 4
#: Pixel size of one environment's tile in :meth:`NavigateVectorEnv.render`.
RENDER_TILE = 300
#: Keys of the info dict (same as the single environment's, witnesses excepted).
INFO_KEYS = ("is_success", "collided", "min_clearance", "cost", "shortest_path_length", "path_length")
#: the fields of Results that the step kernel writes each key of INFO_KEYS into (:func:`_info_row`)
INFO_COLUMNS = ("info_success", "info_collided", "info_clearance", "info_cost", "info_shortest", "info_path")


# ------------------------------------------------------------------------------ bundles
# The batched kernels take the single environment's bundles (polyworld.envs._kernels:
# Buffers with a leading axis of environments, and the Scene) and these, built by
# keyword in Python and read by name in the kernels; Python passes them as plain
# tuples (see polyworld.envs._kernels) and the per-environment kernels name them again.
class Episodes(NamedTuple):
    """Each environment's episode bookkeeping (a leading axis of environments)."""

    #: int64: steps taken in the current episode
    steps: np.ndarray
    #: bool: ended at the last step, to be reset at the next (NEXT_STEP mode)
    pending: np.ndarray
    #: int64 (N, STREAM_WORDS): the MRG32k3a task streams (polyworld.sim.tasks)
    rng: np.ndarray
    #: int64: index of the episode's task in the task set (-1: a drawn task)
    task: np.ndarray
    #: float64 (N, 6): the episode's start and goal poses
    drawn: np.ndarray


class TaskSource(NamedTuple):
    """Where the tasks come from: the fixed task set (empty without one), else the task tables."""

    #: the task set's start poses, goal poses and goal-cell field rows ((0, 3), (0, 3), (0,) without one)
    pool_starts: np.ndarray
    pool_goals: np.ndarray
    pool_rows: np.ndarray
    #: least and largest start-goal distance of drawn tasks
    lo: float
    hi: float
    #: what polyworld.sim.tasks._draw_task reads of polyworld.sim.tasks.TaskTables: the TaskLattice bundle,
    #: the obstacle parts' boxes and the world's bounds
    lattice: tuple
    wbox: np.ndarray
    bounds: np.ndarray
    #: the task taken when a draw gives up (start, goal, field row: TaskTables.fallback)
    fallback: np.ndarray


class Rules(NamedTuple):
    """How episodes end and restart."""

    #: truncation length (<= 0: never)
    max_steps: int
    terminate_on_collision: bool
    #: SAME_STEP autoreset (else NEXT_STEP)
    same_step: bool


class Results(NamedTuple):
    """The step's outputs beyond the buffers: rewards, flags and the final rows of SAME_STEP mode."""

    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    #: ended and reset in this step (SAME_STEP): the final_* rows are valid
    ended: np.ndarray
    final_obs: np.ndarray
    final_goal: np.ndarray
    final_out: np.ndarray
    final_path: np.ndarray
    final_task: np.ndarray
    #: float64 (N, N_STATE): the final states (the image observation's final frames are drawn from them)
    final_state: np.ndarray
    #: the infos' columns of the step (:func:`_info_row`; empty arrays when ``full_info=False``): success,
    #: collided, min clearance, cost, path length, shortest path length (NaN unless known) and known
    info_success: np.ndarray
    info_collided: np.ndarray
    info_clearance: np.ndarray
    info_cost: np.ndarray
    info_path: np.ndarray
    info_shortest: np.ndarray
    info_known: np.ndarray
    #: read only: the task set's shortest path lengths (empty without a task set)
    pool_lengths: np.ndarray


# the positions in the plain tuples of the fields that NavigateVectorEnv._bind_outputs renews
_BUFFERS_OBS = Buffers._fields.index("obs")
_RESULTS_REWARDS, _RESULTS_TERMINATED, _RESULTS_TRUNCATED = (Results._fields.index(k) for k in ("rewards", "terminated", "truncated"))
_RESULTS_INFOS = tuple(Results._fields.index(k) for k in INFO_COLUMNS + ("info_known",))


# ------------------------------------------------------------------------------ kernels
@kernel(inline=True, numpy_errors=True, allocates=False)
def _set_task(st, d, frow):
    """The task ``d`` (start ``x, y, th``, goal ``x, y``, as the task draws write it) into the state ``st``, the heading
    wrapped, and the goal's field row ``frow`` (-1: Euclidean shaping).  Every batched reset's."""
    st[S_X] = d[0]
    st[S_Y] = d[1]
    st[S_TH] = _wrap_angle(d[2])
    st[S_GX] = d[3]
    st[S_GY] = d[4]
    st[S_FROW] = frow


@kernel(inline=True, numpy_errors=True, allocates=False)
def _no_step(i, res):
    """Environment ``i``'s results of a step it spends on its reset (NEXT_STEP's autoreset): reward 0, no flags."""
    res.rewards[i] = 0.0
    res.terminated[i] = False
    res.truncated[i] = False


@kernel(inline=True, numpy_errors=True, allocates=False)
def _vector_reward(out, scene):
    """The reward a step with outputs ``out`` reports: ``out[O_REWARD]``, or when ``scene.goal_conditioned`` the
    sparse reward (0 at a success, else -1) less the collision penalty, as NavigateGoalEnv's ``compute_reward``."""
    if scene.goal_conditioned:
        r = 0.0 if out[O_SUCCESS] != 0.0 else -1.0
        return r - scene.params[P_W_COLLIDE] * out[O_COLLIDED]
    return out[O_REWARD]


@kernel(inline=True, numpy_errors=True, allocates=False)
def _task_shapes(scene, ts):
    """The :class:`polyworld.sim.planning.Shapes` that :func:`polyworld.sim.tasks._draw_task` reads: the scene's
    robot, parts and part grid, ``ts``'s part boxes (a :class:`TaskSource`) and its lattice's robot radius.

    A plain tuple, as :class:`polyworld.sim.tasks.TaskTables` passes it from Python: one compiled signature of
    ``_draw_task`` (and of the planning kernels it calls) serves both."""
    return (scene.R, scene.roff, TaskLattice(*ts.lattice).tparams[T_RRAD], scene.W, scene.woff, ts.wbox,
            scene.grid, scene.grid_cells)  # fmt: skip


@kernel(numpy_errors=True, allocates=False)
def _reset_one(i, buffers, scene, episodes, tasks):
    """Start a new episode of environment ``i`` on a task its stream draws.

    Mirrors :meth:`NavigateEnv.reset` without options: with a task set
    (``tasks.pool_starts`` not empty) the pool index is ``_draw_index(rng[i], pool
    size)``; otherwise :func:`polyworld.sim.tasks._draw_task` draws a fresh task into
    ``drawn[i]`` (the fallback task if it gives up).  :func:`_navigate_reset` then
    computes distances, potential and observation.  The bundles are named or plain tuples.
    """
    buffers = Buffers(*buffers)
    scene = Scene(*scene)
    ep = Episodes(*episodes)
    ts = TaskSource(*tasks)
    env = _row(buffers, i)
    st = env.state
    d = ep.drawn[i]
    if ts.pool_starts.shape[0] > 0:
        k = _draw_index(ep.rng[i], ts.pool_starts.shape[0])
        ep.task[i] = k
        for q in range(3):
            d[q] = ts.pool_starts[k, q]
            d[3 + q] = ts.pool_goals[k, q]
        row = ts.pool_rows[k]
    else:
        ep.task[i] = -1
        row = _draw_task(ep.rng[i], ts.lo, ts.hi, ts.lattice, _task_shapes(scene, ts), ts.bounds, d, env.RW)
        if row == -2:
            for q in range(6):
                d[q] = ts.fallback[q]
            row = int(ts.fallback[6])
    _set_task(st, d, float(row) if scene.geodesic else -1.0)
    _navigate_reset(env, scene)
    ep.steps[i] = 0
    ep.pending[i] = False


@kernel(numpy_errors=True, allocates=False)
def _save_final(i, env, ep, res):
    """Keep environment ``i``'s last step (observation, state, goal pair, outputs, path, task) in ``res.final_*``.

    SAME_STEP autoreset: the step's results before the environment resets in the same call.
    """
    res.ended[i] = True
    for q in range(env.obs.shape[0]):
        res.final_obs[i, q] = env.obs[q]
    for q in range(N_STATE):
        res.final_state[i, q] = env.state[q]
    for q in range(4):
        res.final_goal[i, q] = env.goal_out[q]
    for q in range(env.out.shape[0]):
        res.final_out[i, q] = env.out[q]
    res.final_path[i] = env.state[S_PATH]
    res.final_task[i] = ep.task[i]


@kernel(inline=True, numpy_errors=True, allocates=False)
def _end_step(i, env, r, ep, rules, res):
    """Environment ``i``'s step results after its kernel ran: reward ``r``, terminated (success, or a
    collision under ``terminate_on_collision``), truncated (``max_steps``).  An episode that ended is
    kept by :func:`_save_final` and True returned under SAME_STEP (the caller resets it now); under
    NEXT_STEP it is marked pending.  Shared by every vector env's step."""
    out = env.out
    term = out[O_SUCCESS] != 0.0 or (out[O_COLLIDED] != 0.0 and rules.terminate_on_collision)
    ep.steps[i] += 1
    trunc = rules.max_steps > 0 and ep.steps[i] >= rules.max_steps
    res.rewards[i] = r
    res.terminated[i] = term
    res.truncated[i] = trunc
    if term or trunc:
        if rules.same_step:
            _save_final(i, env, ep, res)
            return True
        ep.pending[i] = True
    return False


@kernel(inline=True, numpy_errors=True, allocates=False)
def _step_one(i, A, buffers, scene, episodes, tasks, rules, results):
    """Step (or autoreset) environment ``i``: see :func:`_vector_step`."""
    # the bundles stay plain tuples for _reset_one, as _vector_reset passes them: one compiled signature
    bufs = Buffers(*buffers)
    scn = Scene(*scene)
    ep = Episodes(*episodes)
    rules = Rules(*rules)
    res = Results(*results)
    _prefetch_row(bufs, i + 1)  # the next environment's (the loop's next iteration on this thread)
    res.ended[i] = False
    if ep.pending[i]:
        _reset_one(i, buffers, scene, episodes, tasks)
        _no_step(i, res)
        return
    env = _row(bufs, i)
    _navigate_step(A[i], env, scn)
    if _end_step(i, env, _vector_reward(env.out, scn), ep, rules, res):
        _reset_one(i, buffers, scene, episodes, tasks)


@kernel(inline=True, numpy_errors=True, allocates=False)
def _info_row(i, buffers, episodes, results):
    """Environment ``i``'s row of the infos' columns in ``results`` (nothing when they are empty), from its
    outputs, path length and task after its step or reset: what :meth:`NavigateVectorEnv._info_arrays`
    computes from the buffers after the call, written while the row is in cache."""
    res = Results(*results)
    if res.info_success.shape[0] == 0:
        return
    b = Buffers(*buffers)
    ep = Episodes(*episodes)
    res.info_success[i] = b.out[i, O_SUCCESS] != 0.0
    res.info_collided[i] = b.out[i, O_COLLIDED] != 0.0
    res.info_clearance[i] = b.out[i, O_CLEARANCE]
    res.info_cost[i] = b.out[i, O_COST]
    res.info_path[i] = b.state[i, S_PATH]
    k = ep.task[i]
    res.info_known[i] = k >= 0
    res.info_shortest[i] = res.pool_lengths[k] if k >= 0 and res.pool_lengths.shape[0] > 0 else np.nan


@kernel(numpy_errors=True, allocates=False)
def _info_columns(out, path, success, collided, clearance, cost, path_length):
    """The infos' columns of the ``(N, N_OUT)`` outputs ``out`` and the path lengths ``path`` (a strided
    column of the states), copied into contiguous arrays in one pass (numpy's strided copies, one per
    key, cost about twice as much at N = 4096)."""
    for i in range(out.shape[0]):
        success[i] = out[i, O_SUCCESS] != 0.0
        collided[i] = out[i, O_COLLIDED] != 0.0
        clearance[i] = out[i, O_CLEARANCE]
        cost[i] = out[i, O_COST]
        path_length[i] = path[i]


@kernel(numpy_errors=True, allocates=False)
def _clip_actions(actions, A):
    """``A = clip(actions, -1, 1)`` (float64), and whether every entry is finite (if not, ``A`` holds
    garbage where they are not: the caller raises).  One pass, for float32 or float64 ``(N, d)`` actions;
    clipping then widening gives what widening then clipping gives, as NavigateEnv's step does."""
    finite = True
    for i in range(actions.shape[0]):
        for j in range(actions.shape[1]):  # no early exit: the loop vectorizes
            v = float(actions[i, j])
            finite &= math.isfinite(v)
            A[i, j] = min(1.0, max(-1.0, v))
    return finite


#: Environments per run that a thread of the batched kernels claims (:func:`polyworld._team._claim_run`).
#: Neighbouring runs may go to different threads: in runs of 64 they share few cache lines of the
#: per-environment arrays (16 bools are a quarter of a line), and a run is a small part of a step.
CLAIM_CHUNK = 64


@kernel(numpy_errors=True, allocates=False)
def _step_range(lo, hi, A, buffers, scene, episodes, tasks, rules, results):
    """Step (or autoreset) environments ``lo`` to ``hi - 1`` (:func:`_step_one`, inlined here), and their infos."""
    for i in range(lo, hi):
        _step_one(i, A, buffers, scene, episodes, tasks, rules, results)
        _info_row(i, buffers, episodes, results)


@kernel(numpy_errors=True, allocates=False, nogil=True)
def _vector_reset(counter, mask, buffers, scene, episodes, tasks):
    """Reset every environment ``i`` with ``mask[i]``, in the runs this thread claims (:mod:`polyworld._team`)."""
    n = mask.shape[0]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_CHUNK)
        if lo >= hi:
            return
        for i in range(lo, hi):
            if mask[i]:
                _reset_one(i, buffers, scene, episodes, tasks)


@kernel(numpy_errors=True, allocates=False, nogil=True)
def _vector_step(counter, A, buffers, scene, episodes, tasks, rules, results):
    """Step (or autoreset) every environment, in the runs this thread claims (:mod:`polyworld._team`).

    For each environment ``i`` (``A[i]`` its action, already clipped to ``[-1, 1]``
    and mapped from the discrete table where there is one):

    * NEXT_STEP mode, ``pending[i]`` (it ended at the previous step): reset it
      (:func:`_reset_one`), reward 0, not terminated, not truncated; ``A[i]`` unused.
    * otherwise :func:`_navigate_step`, the single environment's kernel; the reward is
      its shaped reward, or for goal-conditioned environments ``compute_reward``'s
      sparse one, ``(0 if success else -1) - collision_penalty * collided``;
      terminated on success (or collision with ``rules.terminate_on_collision``); truncated when
      the episode reaches ``rules.max_steps`` steps (``<= 0``: never), as
      Gymnasium's TimeLimit does.  An environment that ended is marked ``pending``
      (NEXT_STEP) or, in SAME_STEP mode, has its final observation, goal, outputs, path
      length and task copied to the ``final_*`` rows of ``results`` and is reset at once.

    ``counter``: int64 (1,), zero when the call starts, shared by the threads that make
    the call (:meth:`polyworld._team.Team.run`; one thread alone steps them all).
    ``buffers``, ``scene``, ``episodes``, ``tasks``, ``rules``, ``results``:
    :class:`Buffers` (batched), :class:`Scene`, :class:`Episodes`, :class:`TaskSource`,
    :class:`Rules`, :class:`Results`, as plain tuples.  Environments are independent, so
    the results do not depend on which thread steps which run of :data:`CLAIM_CHUNK`.
    """
    n = A.shape[0]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_CHUNK)
        if lo >= hi:
            return
        _step_range(lo, hi, A, buffers, scene, episodes, tasks, rules, results)


@kernel(numpy_errors=True, allocates=False, nogil=True)
def _vector_images(counter, states, images, spans, imaging, ended, final_states, final_images):
    """Draw the image observations of the runs of environments this thread claims, after a step or reset.

    Environment ``i``'s image is :func:`polyworld.envs._kernels._observe_image` of
    ``states[i]``, exactly the single environment's; where ``ended[i]`` (SAME_STEP mode:
    it ended and was reset in this step) also the final frame, from ``final_states[i]``.
    """
    n = states.shape[0]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_CHUNK)
        if lo >= hi:
            return
        for i in range(lo, hi):
            _observe_image(states[i], images[i], spans[i], imaging)
            if ended[i]:
                _observe_image(final_states[i], final_images[i], spans[i], imaging)


#: Batches smaller than this run on the calling thread alone: below it, waking the team's
#: workers (:mod:`polyworld._team`) costs more than it saves (the crossover: bench/vector.py).
PARALLEL_MIN_ENVS = 512


# ------------------------------------------------------------------------------ vector env
def _brief(x) -> str:
    """A short repr of an action batch for error messages (large arrays by shape and dtype)."""
    a = x if isinstance(x, np.ndarray) else None
    if a is not None and a.size > 12:
        return f"array of shape {a.shape}, dtype {a.dtype}"
    return " ".join(repr(x).split())


def _as_mode(value):
    if isinstance(value, AutoresetMode) and value in AUTORESET_MODES:
        return value
    for m in AUTORESET_MODES:
        if value == m.value or value == m.name:
            return m
    raise ValueError(
        f"autoreset_mode (current value: {value!r}) must be one of {[m.name for m in AUTORESET_MODES]} "
        f"(gymnasium.vector.AutoresetMode)"
    )


def _check_vector_args(metadata, num_envs, max_episode_steps, seed_stride, autoreset_mode, render_mode, parallel, num_threads,
                       render_envs, kwargs) -> AutoresetMode:
    """The vector environments' own arguments, each refused with its value and what is allowed
    (NavigateVectorEnv and the level families' vector env share them); returns the autoreset mode."""
    if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
        raise ValueError(f"num_envs (current value: {num_envs!r}) must be an integer >= 1")
    if max_episode_steps is not None and (
        isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, (int, np.integer)) or max_episode_steps < 1
    ):
        raise ValueError(f"max_episode_steps (current value: {max_episode_steps!r}) must be an integer >= 1 or None")
    if seed_stride is not None and (
        isinstance(seed_stride, bool) or not isinstance(seed_stride, (int, np.integer)) or seed_stride < num_envs
    ):
        raise ValueError(f"seed_stride (current value: {seed_stride!r}) must be None or an integer >= num_envs ({num_envs})")
    mode = _as_mode(autoreset_mode)
    if render_mode is not None and render_mode not in metadata["render_modes"]:
        raise ValueError(f"render_mode (current value: {render_mode!r}) must be one of {metadata['render_modes']} or None")
    if parallel is not None and not isinstance(parallel, (bool, np.bool_)):
        raise ValueError(f"parallel (current value: {parallel!r}) must be True, False or None")
    if num_threads is not None and (
        isinstance(num_threads, bool) or not isinstance(num_threads, (int, np.integer)) or num_threads < 1
    ):
        raise ValueError(f"num_threads (current value: {num_threads!r}) must be an integer >= 1 or None")
    if isinstance(render_envs, bool) or not isinstance(render_envs, (int, np.integer)) or render_envs < 1:
        raise ValueError(f"render_envs (current value: {render_envs!r}) must be an integer >= 1")
    for name in ("info_witnesses", "check_pymunk", "render_cobstacles"):
        if kwargs.get(name):
            raise ValueError(f"{name} (current value: {kwargs[name]!r}) is only served by the single environment NavigateEnv")
    return mode


def _seed_list(seed, N: int, stride=None):
    """The per-environment seeds of a vector reset's ``seed`` (None stays None): an int ``s`` gives ``s + i`` (``s *
    stride + i`` with a ``stride``), a list of ``N`` ints itself; raises naming a bad one."""
    if seed is None:
        return None
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        if seed < 0:
            raise ValueError(f"seed (current value: {seed!r}) must be an integer >= 0")
        base = int(seed) if stride is None else int(seed) * stride
        return [base + i for i in range(N)]
    try:
        seeds = list(seed)
    except TypeError:
        seeds = None
    if seeds is None or len(seeds) != N or not all(
        isinstance(s, (int, np.integer)) and not isinstance(s, bool) and s >= 0 for s in seeds
    ):
        raise ValueError(f"seed (current value: {seed!r}) must be an int >= 0, None or a list of {N} ints >= 0")
    return [int(s) for s in seeds]


class NavigateVectorEnv(VectorEnv):
    r"""``num_envs`` Navigate environments stepped together in compiled code.

    ## Description

    The batched form of :class:`polyworld.envs.navigate.NavigateEnv`, for the same
    arguments and registered IDs: ``gym.make_vec("polyworld/Navigate-v0", num_envs=N)``
    returns one (``vector_entry_point``).  A step is one numba kernel call, a loop
    over the environments that for each either autoresets it or calls the single
    environment's own step kernel (``_navigate_step`` of :mod:`polyworld.envs._kernels`)
    — dynamics, continuous collision by conservative advancement, GJK observations and
    rewards — so no Python loop runs over environments or obstacles.  The working
    buffers are allocated once; each step writes its observations, rewards, flags and
    infos into new arrays, which ``step`` returns as they are (nothing returned earlier
    is written again).  From :data:`PARALLEL_MIN_ENVS`
    environments on (or with ``parallel=True``) ``num_threads`` threads make that call
    at once, the calling thread among them, and share the environments out in runs
    (:mod:`polyworld._team`); smaller batches run on the calling thread alone.

    ## Equivalence with single environments

    Environment ``i`` of a vector reset with ``seed=s`` follows exactly the trajectory
    of ``NavigateEnv`` reset with ``seed=s + i`` given the same actions, autoresets
    included (the single environment reset with no seed where the vector resets it):
    observations, rewards, terminations, truncations and infos are equal **bit for
    bit**, because both run the same per-environment kernels on the same data, the
    per-environment sums are evaluated in the same order, and both draw their tasks
    the same way (below).  ``reset(seed=[s_0, ..., s_{N-1}])`` seeds each one.

    ## Starting State: fresh certified tasks inside the kernel

    Every reset, autoresets included, draws a fresh task inside the kernel, exactly as
    the single environment does (:func:`polyworld.sim.tasks._draw_task` on the world's
    :class:`polyworld.sim.tasks.TaskTables`, built once per process and shared with the
    single environment; see NavigateEnv's Starting State): microseconds, no planner
    call, no pool.  Each environment keeps an MRG32k3a stream (seeded from its integer
    seed through ``numpy.random.SeedSequence``) that the draw consumes.  With
    ``task_set="benchmark"`` the stream picks an index of that fixed set instead (the
    set, a planner query per task, is built when the vector environment is made).  Infos report
    ``shortest_path_length`` only for tasks of the task set (``_shortest_path_length``
    masks the others out).

    ## Autoreset

    ``metadata["autoreset_mode"]`` is ``AutoresetMode.NEXT_STEP`` (default): the step
    after an environment terminates or is truncated resets it, returning its first
    observation with reward 0 and both flags False (its action is ignored).
    ``autoreset_mode=AutoresetMode.SAME_STEP`` resets it in the step that ended it and
    returns the final observation in ``infos["final_obs"]`` and the final infos in
    ``infos["final_info"]`` (dense arrays, rows valid where ``infos["_final_obs"]``).
    Truncation at ``max_episode_steps`` (given by ``gym.make_vec`` from the
    registration) happens inside the kernel: it replaces Gymnasium's TimeLimit.

    ## Spaces, infos, rendering

    ``single_observation_space`` and ``single_action_space`` are the single
    environment's; the batched spaces have ``num_envs`` rows (a Dict of batched Boxes
    for goal-conditioned IDs; with ``observation_mode="image"`` a uint8 Box of shape
    ``(num_envs, n, n, 3)``, every environment's image drawn by one kernel call right
    after the step's (``_vector_images``: the single environment's ``_observe_image``
    of each state, autoresets and SAME_STEP's ``final_obs`` included); a Dict of both
    for ``"image+vector"``).  Rewards are float64, flags bool.  With
    ``full_info=True`` (default) ``infos`` is a dict of arrays of :data:`INFO_KEYS`
    (Gymnasium's vector convention; the ``_key`` masks are True where an environment
    reports the key: all of them every step, except ``shortest_path_length``, reported
    only for tasks of the task set); ``full_info=False`` returns ``{}`` for speed.
    ``render()`` (``render_mode="rgb_array"``) draws the first ``render_envs``
    environments with :class:`polyworld.view.render.Renderer` and tiles them into one
    ``(H, W, 3)`` uint8 frame.

    ## Arguments

    ```python
    >>> import gymnasium as gym
    >>> import polyworld
    >>> envs = gym.make_vec("polyworld/Navigate-v0", num_envs=4)
    >>> envs.metadata["autoreset_mode"]
    <AutoresetMode.NEXT_STEP: 'NextStep'>
    >>> obs, infos = envs.reset(seed=0)
    >>> obs.shape == (4,) + envs.single_observation_space.shape, infos["is_success"].shape
    (True, (4,))

    ```

    | Parameter | Default | Description |
    |---|---|---|
    | `num_envs` | `1` | number of environments |
    | `max_episode_steps` | `None` | truncation length (`None`: none; `gym.make_vec` passes the registered one) |
    | `autoreset_mode` | `NEXT_STEP` | `AutoresetMode.NEXT_STEP` or `SAME_STEP` (or their names) |
    | `full_info` | `True` | infos as arrays of every key (else `{}`) |
    | `render_mode` | `None` | `"rgb_array"` or `None` |
    | `render_envs` | `4` | environments drawn by `render()` |
    | `parallel` | `None` | run the kernels on `num_threads` threads (`None`: when `num_envs >= PARALLEL_MIN_ENVS`) |
    | `num_threads` | `None` | threads of a parallel step, the calling one included (an integer >= 1; `None`: `$NUMBA_NUM_THREADS`, else the number of CPUs) |
    | `seed_stride` | `None` | `reset(seed=s)` seeds environment `i` with `s * seed_stride + i` instead of `s + i` (an integer >= `num_envs`): vector environments reset with seeds `s`, `s + 1`, ... (RLlib's env runners) then share no seed |
    | any other | | the arguments of NavigateEnv (`world`, `dynamics`, `action_type`, `observe_pose`, ...), validated by it; `info_witnesses`, `check_pymunk`, `render_cobstacles` are single-environment only |

    Errors name the value: ``num_envs`` not a positive integer, actions of the wrong
    shape, NaN or infinite, discrete actions out of range.

    Every registered ID is served, continuous, discrete, lidar and goal-conditioned
    alike.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": AutoresetMode.NEXT_STEP}
    #: The single environment class that validates the arguments (NavigateDynamicVectorEnv's differs).
    _template_class = NavigateEnv

    def __init__(self, num_envs: int = 1, max_episode_steps=None, *, autoreset_mode=AutoresetMode.NEXT_STEP,
                 full_info: bool = True, render_mode=None, render_envs: int = RENDER_ENVS, seed_stride=None,
                 parallel=None, num_threads=None, **kwargs):  # fmt: skip
        tpl = self._init_template(num_envs, max_episode_steps, autoreset_mode, full_info, render_mode, render_envs,
                                  seed_stride, parallel, num_threads, kwargs)  # fmt: skip
        self._init_envs(tpl)
        self._init_team(parallel, num_threads)

    def _init_envs(self, tpl) -> None:
        """The world, tasks, scene, buffers and kernel arguments of the environments, from the template ``tpl``
        (:meth:`_init_template`'s, arguments checked); the level vector environment has its own."""
        self.world = tpl.world

        # ---- where tasks come from (tables built once per process, shared with NavigateEnv)
        tables = tpl.task_tables  # also sets the field lattice in tpl._params
        self._tables = tables
        lo, hi = tpl._distance_bounds()
        self._fallback = tpl._fallback_for(lo, hi)  # raises InfeasibleError now if no task exists
        if tpl.task_set is not None:
            pool = tpl.task_pool.build_all()  # the kernel reads every task: build them before it runs
            self._pool = pool
            pool_starts, pool_goals = pool.starts, pool.goals
            pool_rows = np.array([tables.row_of(g[0], g[1]) for g in pool_goals], dtype=np.int64)
            self._lengths = pool.lengths
        else:
            self._pool = None
            pool_starts = pool_goals = np.zeros((0, 3))
            pool_rows = np.zeros(0, dtype=np.int64)
            self._lengths = np.zeros(0)
        tasks = TaskSource(
            pool_starts=pool_starts, pool_goals=pool_goals, pool_rows=pool_rows, lo=lo, hi=hi,
            lattice=tables.task_lattice, wbox=tables.wbox, bounds=tables.bounds,
            fallback=self._fallback,
        )  # fmt: skip
        self._params = tpl._params.copy()
        scene = tpl._scene._replace(params=self._params)  # tpl.task_tables set the field table and lattice

        # ---- buffers
        N = self.num_envs
        episodes = self._init_buffers(tpl, task=0)
        self._imaging_args = tuple(tpl._imaging._replace(params=self._params))
        buffers = Buffers(
            state=self._states, cache=np.zeros((N,) + tpl._cache.shape), RW=np.zeros((N,) + tpl._RW.shape),
            near=np.zeros((N,) + tpl._near.shape, dtype=np.int64),
            obs=self._obs, goal_out=self._goal_out, out=self._outs,
        )  # fmt: skip
        # the kernels' arguments after the first: plain tuples (see polyworld.envs._kernels)
        self._kernel_args = (tuple(buffers), tuple(scene), episodes, tuple(tasks))

    def _init_template(self, num_envs, max_episode_steps, autoreset_mode, full_info, render_mode, render_envs, seed_stride,
                       parallel, num_threads, kwargs):  # fmt: skip
        """Check the vector environment's own arguments, make the template single environment (which validates the
        others) and set the attributes and spaces of both; returns the template."""
        mode = _check_vector_args(self.metadata, num_envs, max_episode_steps, seed_stride, autoreset_mode, render_mode,
                                  parallel, num_threads, render_envs, kwargs)  # fmt: skip
        tpl = self._template_class(**kwargs)
        self._template = tpl
        self.num_envs = int(num_envs)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.render_mode = render_mode
        self.render_envs = int(render_envs)
        self.full_info = bool(full_info)
        self.seed_stride = None if seed_stride is None else int(seed_stride)
        self.metadata = dict(self.metadata, autoreset_mode=mode)
        self.goal_conditioned = tpl.goal_conditioned
        self.observe_pose = tpl.observe_pose
        self.single_observation_space = tpl.observation_space
        self.single_action_space = tpl.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        return tpl

    def _init_buffers(self, tpl, task: int) -> tuple:
        """The per-environment arrays of every batched Navigate environment, shaped after the template ``tpl``: state,
        observation, goal pair, outputs, image, actions, episode counters and streams, the task indices at ``task``,
        and the step's :class:`Results` (:meth:`_init_results`, which reads ``_lengths``: set it first).  Returns the
        :class:`Episodes` bundle as a plain tuple.  The pair cache is the subclass's (its slots differ)."""
        N = self.num_envs
        self._table = tpl._table
        self._adim = tpl._action.shape[0]
        self._states = np.zeros((N, N_STATE))
        self._obs = np.zeros((N, tpl._obs.shape[0]), dtype=np.float32)
        self._goal_out = np.zeros((N, 4))
        self._outs = np.zeros((N, N_OUT))
        self.observation_mode = tpl.observation_mode
        self._images = tpl._images
        self._image = np.zeros((N,) + tpl._image.shape, dtype=np.uint8)
        self._spans = np.zeros((N,) + tpl._spans.shape, dtype=np.int64)
        self._A = np.zeros((N, self._adim))
        self._steps = np.zeros(N, dtype=np.int64)
        self._rng = np.zeros((N, STREAM_WORDS), dtype=np.int64)
        self._task = np.full(N, task, dtype=np.int64)
        self._drawn = np.zeros((N, 6))
        self._pending = np.zeros(N, dtype=np.bool_)
        self._init_results(task=task)
        return tuple(Episodes(steps=self._steps, pending=self._pending, rng=self._rng, task=self._task,
                              drawn=self._drawn))  # fmt: skip

    def _init_results(self, task: int) -> None:
        """The step's outputs and the final rows of SAME_STEP (:class:`Results`), the final tasks at ``task``,
        for buffers ``_obs``, ``_image``, ``_states``, ``_goal_out``, ``_outs`` and the task set's ``_lengths``."""
        N = self.num_envs
        self._rewards = np.zeros(N)
        self._terminated = np.zeros(N, dtype=np.bool_)
        self._truncated = np.zeros(N, dtype=np.bool_)
        self._ended = np.zeros(N, dtype=np.bool_)
        self._final_obs = np.zeros_like(self._obs)
        self._final_image = np.zeros_like(self._image)
        self._final_state = np.zeros_like(self._states)
        self._final_goal = np.zeros_like(self._goal_out)
        self._final_out = np.zeros_like(self._outs)
        self._final_path = np.zeros(N)
        self._final_task = np.full(N, task, dtype=np.int64)
        n_info = N if self.full_info else 0  # the kernels write no infos into empty columns
        self._results = tuple(Results(
            rewards=self._rewards, terminated=self._terminated, truncated=self._truncated, ended=self._ended,
            final_obs=self._final_obs, final_goal=self._final_goal, final_out=self._final_out,
            final_path=self._final_path, final_task=self._final_task, final_state=self._final_state,
            info_success=np.zeros(n_info, dtype=np.bool_), info_collided=np.zeros(n_info, dtype=np.bool_),
            info_clearance=np.zeros(n_info), info_cost=np.zeros(n_info), info_path=np.zeros(n_info),
            info_shortest=np.zeros(n_info), info_known=np.zeros(n_info, dtype=np.bool_),
            pool_lengths=np.ascontiguousarray(self._lengths, dtype=np.float64),
        ))  # fmt: skip

    def _init_team(self, parallel, num_threads) -> None:
        """The thread team's size, and the state before the first reset."""
        self._all = np.ones(self.num_envs, dtype=np.bool_)
        self._all.setflags(write=False)
        self._parallel = self.num_envs >= PARALLEL_MIN_ENVS if parallel is None else bool(parallel)
        #: threads that make each kernel call (1: the calling thread alone)
        self.num_threads = (default_threads() if num_threads is None else int(num_threads)) if self._parallel else 1
        self._seeded = False
        self._needs_reset = True
        self._renderer = None
        self.closed = False

    # ------------------------------------------------------------------ helpers
    @property
    def autoreset_mode(self) -> AutoresetMode:
        return self.metadata["autoreset_mode"]

    @property
    def task_pool(self):
        """The fixed :class:`polyworld.sim.tasks.TaskPool` of ``task_set`` (None without one)."""
        return self._pool

    @property
    def task_tables(self):
        """The :class:`polyworld.sim.tasks.TaskTables` fresh tasks are drawn from."""
        return self._tables

    @property
    def goal_poses(self) -> np.ndarray:
        """Goal poses ``(N, 3)`` of the current episodes (world frame; the heading is the drawn one), a copy."""
        return self._drawn[:, 3:].copy()

    @property
    def poses(self) -> np.ndarray:
        """Current poses ``(N, 3)`` (world frame), a copy."""
        return self._states[:, S_X : S_TH + 1].copy()

    @property
    def goals(self) -> np.ndarray:
        """Goal positions ``(N, 2)`` (world frame), a copy."""
        return self._states[:, S_GX : S_GY + 1].copy()

    @property
    def min_goal_distance(self) -> float:
        """Least straight-line start-goal distance of drawn tasks (:meth:`set_goal_distances`)."""
        return self._template.min_goal_distance

    @property
    def max_goal_distance(self):
        """Largest straight-line start-goal distance of drawn tasks (None: no cap)."""
        return self._template.max_goal_distance

    def set_goal_distances(self, min_goal_distance, max_goal_distance=None) -> None:
        """Draw every environment's later tasks at a straight-line start-goal distance in
        ``[min_goal_distance, max_goal_distance]`` (``None``: no cap): the single
        environment's :meth:`polyworld.envs.navigate.NavigateEnv.set_goal_distances`, for
        all environments at once (the knob of a distance curriculum).  Episodes under way
        are not changed; each environment's next reset draws within the new bounds.  The
        same errors, and an error leaves the bounds as they were.

        Examples
        --------
        >>> import gymnasium as gym, polyworld
        >>> envs = gym.make_vec("polyworld/NavigateMaze-v0", num_envs=4)
        >>> envs.set_goal_distances(2.0, 3.0)
        >>> _ = envs.reset(seed=0)
        >>> d = ((envs.poses[:, :2] - envs.goals) ** 2).sum(axis=1) ** 0.5
        >>> bool(((d >= 2.0) & (d <= 3.0)).all())
        True
        """
        self._template.set_goal_distances(min_goal_distance, max_goal_distance)
        self._set_task_bounds()

    def _set_task_bounds(self):
        """Hand the template's goal distances (and their fallback task) to the reset kernel."""
        lo, hi = self._template._distance_bounds()
        self._fallback = self._template._fallback_for(lo, hi)
        buffers, scene, episodes, tasks = self._kernel_args
        tasks = TaskSource(*tasks)._replace(lo=lo, hi=hi, fallback=self._fallback)
        self._kernel_args = (buffers, scene, episodes, tuple(tasks))

    def _observations(self, obs, goal, image, copy=True):
        """The observations of the buffers ``obs``, ``goal`` and ``image``, in the observation space's form: copies,
        but ``obs`` itself with ``copy=False`` (the arrays of :meth:`_renew_outputs`)."""
        vec = obs.copy() if copy else obs
        if self.observation_mode == "image":
            return image.copy()
        if self.observation_mode == "image+vector":
            return {"image": image.copy(), "vector": vec}
        if self.goal_conditioned:
            g = goal.astype(np.float32)
            return {"observation": vec, "achieved_goal": g[:, :2].copy(), "desired_goal": g[:, 2:].copy()}
        return vec

    def _renew_outputs(self, keep: bool):
        """Point the kernels at new arrays for the observations, rewards, terminated and truncated flags.

        step() and reset() hand these very arrays out, not copies, so that no array handed
        out before is written again (the copies cost 2-3 % of a step at N = 4096).  A
        step writes every row; ``keep`` copies the current rows first, for a reset of some
        environments only.
        """
        new = np.copy if keep else np.empty_like
        self._obs = new(self._obs)
        self._rewards = new(self._rewards)
        self._terminated = new(self._terminated)
        self._truncated = new(self._truncated)
        self._bind_outputs()

    def _bind_outputs(self):
        """Put the arrays of :meth:`_renew_outputs` into the kernels' bundles, with new info columns
        (by position in the plain tuples: a step does this, and named tuples' ``_replace`` cost ~10 us)."""
        buffers = list(self._kernel_args[0])
        buffers[_BUFFERS_OBS] = self._obs
        self._kernel_args = (tuple(buffers),) + self._kernel_args[1:]
        res = list(self._results)
        res[_RESULTS_REWARDS], res[_RESULTS_TERMINATED], res[_RESULTS_TRUNCATED] = (
            self._rewards, self._terminated, self._truncated,
        )  # fmt: skip
        if self.full_info:  # the step kernel writes every row of them (_info_row)
            for q in _RESULTS_INFOS:
                res[q] = np.empty_like(res[q])
        self._results = tuple(res)

    def _info_arrays(self, out, path, task) -> dict:
        """Info arrays, and ``_key`` masks where an environment may lack the key (else None)."""
        known = task >= 0  # shortest_path_length: only tasks of the task set carry one
        n = out.shape[0]
        success, collided = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
        clearance, cost, path_length = np.empty(n), np.empty(n), np.empty(n)
        _info_columns(out, path, success, collided, clearance, cost, path_length)  # the strided columns, one pass
        lengths = np.where(known, self._lengths[np.maximum(task, 0)], np.nan) if self._lengths.size else np.full(n, np.nan)
        return {
            "is_success": (success, None),
            "collided": (collided, None),
            "min_clearance": (clearance, None),
            "cost": (cost, None),
            "shortest_path_length": (lengths, known),
            "path_length": (path_length, None),
        }

    def _final_info_row(self, i: int, d: dict) -> dict:
        """Environment ``i``'s row of the final infos (``infos["final_info"]`` of SAME_STEP mode) into
        ``d`` as Python scalars: the keys and values of :meth:`_info_arrays` on the ``final_*`` rows,
        a key left out where its mask is False.  For :class:`SB3VecEnv`, which needs the rows of the
        few environments that ended only."""
        o = self._final_out[i].tolist()
        d["is_success"] = o[O_SUCCESS] != 0.0
        d["collided"] = o[O_COLLIDED] != 0.0
        d["min_clearance"] = o[O_CLEARANCE]
        d["cost"] = o[O_COST]
        k = int(self._final_task[i])
        if k >= 0:  # shortest_path_length: only tasks of the task set carry one
            d["shortest_path_length"] = self._lengths[k].item()
        d["path_length"] = self._final_path[i].item()
        return d

    def _infos(self, stepped: bool = False) -> dict:
        """The infos after a reset, or after a step (``stepped``: from the columns the step kernel wrote)."""
        infos = {}
        if self.full_info:
            if stepped:
                res = Results(*self._results)
                arrays = {key: (getattr(res, col), res.info_known if key == "shortest_path_length" else None)
                          for key, col in zip(INFO_KEYS, INFO_COLUMNS)}  # fmt: skip
            else:
                arrays = self._info_arrays(self._outs, self._states[:, S_PATH], self._task)
            for k, (v, m) in arrays.items():
                infos[k] = v
                infos["_" + k] = self._all if m is None else m
        if self.autoreset_mode is AutoresetMode.SAME_STEP:
            ended = self._ended.copy()
            infos["final_obs"] = self._observations(self._final_obs, self._final_goal, self._final_image)
            infos["_final_obs"] = ended
            fi = {}
            for k, (v, m) in self._info_arrays(self._final_out, self._final_path, self._final_task).items():
                fi[k] = v
                fi["_" + k] = ended if m is None else ended & m
            infos["final_info"] = fi
            infos["_final_info"] = ended
        return infos

    def _check_seed(self, seed):
        """The list of per-environment seeds of ``seed`` (None stays None); raises naming a bad one."""
        return _seed_list(seed, self.num_envs, self.seed_stride)

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed=None, options=None):
        """Reset the environments: new tasks from the pool, first observations.

        ``seed``: an int ``s`` (environment ``i`` gets ``s + i``, or ``s * seed_stride + i``
        with a ``seed_stride``), a list of
        ``num_envs`` ints, or None (streams continue; on the first reset they are
        seeded from fresh entropy).  ``options``: None or ``{"reset_mask": bool array
        (num_envs,)}`` to reset only some environments.
        """
        mask = self._reset_mask(options, ("reset_mask",))
        self._seed_streams(seed, mask)
        self._renew_outputs(keep=not mask.all())
        self._run_reset(mask)
        self._needs_reset = False
        self._ended[:] = False
        self._draw_images()
        return self._observations(self._obs, self._goal_out, self._image, copy=False), self._infos()

    def _reset_mask(self, options, keys: tuple) -> np.ndarray:
        """The environments a reset's ``options`` select (``"reset_mask"``; all without one), the option names
        ``keys`` (sorted in the message) allowed; raises naming a bad one."""
        mask = self._all
        if options is not None:
            if not isinstance(options, dict):
                raise ValueError(f"options (current value: {options!r}) must be a dict or None")
            extra = sorted(set(options) - set(keys))
            if extra:
                raise ValueError(f"reset options {extra} are unknown: the vector environment accepts {sorted(keys)}")
            if "reset_mask" in options:
                m = np.asarray(options["reset_mask"])
                if m.shape != (self.num_envs,) or m.dtype != np.bool_:
                    raise ValueError(
                        f"reset_mask (current value: {options['reset_mask']!r}) must be a bool array of shape ({self.num_envs},)"
                    )
                if self._needs_reset and not m.all():
                    raise ValueError("reset_mask must select every environment at the first reset")
                mask = m
        return mask

    def _seed_streams(self, seed, mask) -> None:
        """Seed the task streams of the environments of ``mask`` from ``seed`` (:meth:`_check_seed`); without one,
        from ``np_random`` at the first reset (the streams go on after it)."""
        seeds = self._check_seed(seed)
        if seeds is not None or not self._seeded:
            VectorEnv.reset(self, seed=int(seed) if isinstance(seed, (int, np.integer)) else None)
        if seeds is None and not self._seeded:
            seeds = [int(s) for s in self.np_random.integers(0, 2**63, size=self.num_envs, dtype=np.int64)]
        if seeds is not None:
            for i in np.flatnonzero(mask):
                self._rng[i] = stream_state(seeds[i])
            self._seeded = True

    def _convert_actions(self, actions):
        N = self.num_envs
        if self._table is None and type(actions) is np.ndarray and actions.shape == (N, self._adim) and (
            actions.dtype == np.float32 or actions.dtype == np.float64
        ):
            # the fast path of float arrays (SB3's, action_space.sample()'s): no float64 copy first
            if _clip_actions(actions, self._A):
                return
        if self._table is not None:
            a = np.asarray(actions)
            if a.shape == (N, 1):
                a = a[:, 0]
            if a.shape != (N,) or not (np.issubdtype(a.dtype, np.integer) or (
                np.issubdtype(a.dtype, np.floating) and np.all(np.isfinite(a)) and np.all(a == np.round(a))
            )):  # fmt: skip
                raise ValueError(
                    f"actions (current value: {_brief(actions)}) must be {N} integers in [0, {self._table.shape[0] - 1}]"
                )
            ai = a.astype(np.int64)
            bad = (ai < 0) | (ai >= self._table.shape[0])
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise ValueError(
                    f"actions (current value: {_brief(actions)}) must be integers in [0, {self._table.shape[0] - 1}]: "
                    f"environment {i} has {a[i].item()!r}"
                )
            np.take(self._table, ai, axis=0, out=self._A)
        else:
            try:
                a = np.asarray(actions, dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(
                    f"actions (current value: {_brief(actions)}) must be an array of shape ({N}, {self._adim})"
                ) from None
            if a.shape != (N, self._adim):
                raise ValueError(
                    f"actions (current value: {_brief(actions)}) must have shape ({N}, {self._adim}), got {a.shape}"
                )
            fin = np.isfinite(a)
            if not fin.all():
                i = int(np.flatnonzero(~fin.all(axis=1))[0])
                raise ValueError(
                    f"actions (current value: {_brief(actions)}) must be finite (no NaN or infinity): "
                    f"environment {i} has {' '.join(repr(a[i]).split())}"
                )
            np.clip(a, -1.0, 1.0, out=self._A)

    def _step_buffers(self, actions):
        """Validate ``actions`` and run the step kernel: results stay in the buffers (no copies, no infos)."""
        if self._needs_reset:
            raise gym.error.ResetNeeded("step() called before reset(): call envs.reset() first")
        self._convert_actions(actions)
        self._renew_outputs(keep=False)
        rules = Rules(
            max_steps=-1 if self.max_episode_steps is None else self.max_episode_steps,
            terminate_on_collision=self._template.terminate_on_collision,
            same_step=self.autoreset_mode is AutoresetMode.SAME_STEP,
        )
        self._run_step(tuple(rules))
        self._draw_images()

    # hooks of the batched kernels (NavigateDynamicVectorEnv replaces them)
    def _launch(self, kernel, *args):
        """Run a batched kernel (:mod:`polyworld._team`: its first argument the counter) on ``num_threads`` threads."""
        launch(kernel, self.num_threads, *args)

    def _run_reset(self, mask):
        """Run the batched reset kernel on the environments of ``mask``."""
        self._launch(_vector_reset, mask, *self._kernel_args)

    def _run_step(self, rules):
        """Run the batched step kernel on the converted actions ``self._A``."""
        self._launch(_vector_step, self._A, *self._kernel_args, rules, self._results)

    def _draw_images(self):
        """The image observations of every environment (and the final ones of SAME_STEP), when asked for."""
        if self._images:
            self._launch(
                _vector_images, self._states, self._image, self._spans, self._imaging_args, self._ended, self._final_state,
                self._final_image,
            )  # fmt: skip

    def step(self, actions):
        """Step every environment (autoresetting those that ended: see the class docstring)."""
        self._step_buffers(actions)
        return (
            self._observations(self._obs, self._goal_out, self._image, copy=False),
            self._rewards,
            self._terminated,
            self._truncated,
            self._infos(stepped=True),
        )

    def compute_reward(self, achieved_goal, desired_goal, info):
        """The goal-conditioned sparse reward (:meth:`NavigateEnv.compute_reward`), vectorized."""
        if not self.goal_conditioned:
            raise AttributeError("compute_reward is only defined for goal-conditioned environments (goal_conditioned=True)")
        return self._template._compute_reward(achieved_goal, desired_goal, info)

    # ------------------------------------------------------------------ rendering
    def _frames(self) -> list:
        from polyworld.view.render import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.world, size=(RENDER_TILE, RENDER_TILE), render_mode="rgb_array")
        n = min(self.render_envs, self.num_envs)
        frames = []
        for i in range(n):  # drawing only: a handful of environments
            st = self._states[i]
            hud = {"env": i, "clearance": float(self._outs[i, O_CLEARANCE]), "goal distance": float(self._outs[i, O_GOAL_DIST])}
            frames.append(self._renderer.draw(st[S_X : S_TH + 1].copy(), goal=st[S_GX : S_GY + 1].copy(), hud=hud))
        return frames

    def render(self):
        """The first ``render_envs`` environments tiled into one ``(H, W, 3)`` uint8 frame (``rgb_array``)."""
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. You can specify the render_mode "
                'at initialization, e.g. gym.make_vec("polyworld/Navigate-v0", num_envs=4, render_mode="rgb_array")'
            )
            return None
        if self._needs_reset:
            raise gym.error.ResetNeeded("render() called before reset(): call envs.reset() first")
        frames = self._frames()
        n = len(frames)
        cols = int(math.ceil(math.sqrt(n)))
        rows = int(math.ceil(n / cols))
        h, w = frames[0].shape[:2]
        tile = np.full((rows * h, cols * w, 3), 255, dtype=np.uint8)
        for k, f in enumerate(frames):
            r, c = divmod(k, cols)
            tile[r * h : (r + 1) * h, c * w : (c + 1) * w] = f
        return tile

    def close_extras(self, **kwargs):
        # getattr: gymnasium's __del__ closes an instance whose __init__ raised (bad arguments)
        if getattr(self, "_renderer", None) is not None:
            self._renderer.close()
            self._renderer = None
        if getattr(self, "_template", None) is not None:
            self._template.close()


# ------------------------------------------------------------------------------ SB3 adapter
def _sb3_base():
    try:
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise gym.error.DependencyNotInstalled(
            'stable-baselines3 is not installed: run `pip install "polyworld[train]"`'
        ) from exc
    return VecEnv


class _OneBatchVecEnv:
    """The attribute and method access of an SB3 ``VecEnv`` adapter whose one batched environment ``self.venv`` serves
    every index (``SB3VecEnv`` here, ``SB3MultiVecEnv`` of :mod:`polyworld.envs.multi_vector`; listed before ``VecEnv``
    among the bases).

    The batched environment holds one copy of each attribute and method for all its
    indices: reads give that value for every index, a write must cover every index, and
    a method runs once (its result given for each index).
    """

    #: what one index of the adapter is, in errors
    _index_name = "environments"

    def _adopt(self, vector_env, cls, made_by):
        """The batched environment of ``vector_env`` (itself or its ``unwrapped``), checked to be a ``cls`` (``made_by``
        says how one is made, in the error), as ``self.venv``: switched to SAME_STEP autoreset (SB3's convention),
        a reset to follow.  Returns it."""
        venv = getattr(vector_env, "unwrapped", vector_env)
        if not isinstance(venv, cls):
            raise ValueError(f"vector_env (current value: {vector_env!r}) must be a {cls.__name__} ({made_by})")
        self.venv = venv
        venv.metadata = dict(venv.metadata, autoreset_mode=AutoresetMode.SAME_STEP)
        venv._needs_reset = True
        return venv

    def close(self):
        self.venv.close()

    def _indices(self, indices):
        return list(self._get_indices(indices))

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name, value, indices=None):
        chosen = sorted(set(self._indices(indices)))
        if chosen != list(range(self.num_envs)):
            raise ValueError(
                f"indices (current value: {indices!r}) must be None or cover all {self.num_envs} {self._index_name}: "
                f"the batched environment has one {attr_name!r} for all of them"
            )
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        chosen = self._indices(indices)
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result] * len(chosen)

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._indices(indices))


_SB3_CLASS = None


def _sb3_class():
    global _SB3_CLASS
    if _SB3_CLASS is not None:
        return _SB3_CLASS
    VecEnv = _sb3_base()

    class SB3VecEnv(_OneBatchVecEnv, VecEnv):
        """Adapt a :class:`NavigateVectorEnv` to stable-baselines3's ``VecEnv`` interface.

        SB3 resets an environment in the step that ends it, so the adapter switches the
        vector environment to ``AutoresetMode.SAME_STEP`` (a reset must follow).
        ``step_wait`` returns ``(obs, rewards float32, dones, infos)``: ``infos`` a list
        of ``num_envs`` dicts, empty except for environments that ended, which hold
        ``terminal_observation``, ``TimeLimit.truncated`` (truncated and not
        terminated) and their final step's infos (``is_success``, ...).  The class is
        made on first access of ``polyworld.envs.vector.SB3VecEnv`` (a module
        ``__getattr__``), so stable-baselines3 and torch are imported then, never by
        ``import polyworld.envs`` or ``gym.make_vec``.

        Examples
        --------
        >>> import gymnasium as gym, polyworld
        >>> from polyworld.envs.vector import SB3VecEnv
        >>> venv = SB3VecEnv(gym.make_vec("polyworld/Navigate-v0", num_envs=2))
        >>> venv.reset().shape[0]
        2
        """

        def __init__(self, vector_env):
            venv = self._adopt(vector_env, NavigateVectorEnv, "gym.make_vec of a polyworld ID")
            self._actions = None
            super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

        def reset(self):
            seeds = self._seeds
            seed = None if all(s is None for s in seeds) else [0 if s is None else int(s) for s in seeds]
            obs, _ = self.venv.reset(seed=seed)
            self._reset_seeds()
            self._reset_options()
            return obs

        def step_async(self, actions):
            self._actions = actions

        def step_wait(self):
            v = self.venv
            v._step_buffers(self._actions)  # the kernel only: the outputs below are built from its buffers
            obs = v._observations(v._obs, v._goal_out, v._image, copy=False)
            term, trunc = v._terminated, v._truncated
            rew = v._rewards.astype(np.float32)
            dones = term | trunc
            out = [{} for _ in range(self.num_envs)]
            idx = dones.nonzero()[0]
            if idx.size:
                fo = v._observations(v._final_obs, v._final_goal, v._final_image)
                for i in idx.tolist():  # only the environments that ended (about num_envs / episode length)
                    d = out[i]
                    d["terminal_observation"] = {k: a[i] for k, a in fo.items()} if isinstance(fo, dict) else fo[i]
                    d["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                    v._final_info_row(i, d)
            return obs, rew, dones, out

        def get_images(self):
            if self.venv.render_mode != "rgb_array":
                return [None] * self.num_envs
            return self.venv._frames()

    SB3VecEnv.__module__ = __name__
    SB3VecEnv.__qualname__ = "SB3VecEnv"
    _SB3_CLASS = SB3VecEnv
    return _SB3_CLASS


def __getattr__(name):
    if name == "SB3VecEnv":
        return _sb3_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
