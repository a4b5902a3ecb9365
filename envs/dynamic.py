"""NavigateDynamic: the Navigate task among obstacles that move on scripted SE(2) trajectories.

:class:`NavigateDynamicEnv` (one environment) and :class:`NavigateDynamicVectorEnv` (the
native batched one, ``gym.make_vec``) step the kernels of :mod:`polyworld.envs._dynamic`.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from polyworld._numba import kernel
from polyworld._team import _claim_run
from polyworld.sim.moving import pack_moving

from ._dynamic import (  # fmt: skip
    SLOT,
    START_CLEAR_STEPS,
    Motion,
    Movers,
    _draw_dynamic_task,
    _dynamic_reset,
    _dynamic_reset_plain,
    _dynamic_step,
    _dynamic_step_checked,
    _motion_row,
    _start_clear,
)
from ._kernels import (  # fmt: skip
    O_REWARD,
    S_GX,
    S_GY,
    S_TH,
    S_X,
    Buffers,
    Scene,
    _prefetch_row,
    _row,
)
from .navigate import NavigateEnv
from .vector import CLAIM_CHUNK, Episodes, NavigateVectorEnv, Results, Rules, TaskSource, _end_step, _info_row, _no_step, _set_task

__all__ = ["NavigateDynamicEnv", "NavigateDynamicVectorEnv"]


class NavigateDynamicEnv(NavigateEnv):
    r"""A polygon robot drives to a goal among static and moving polygon obstacles.

    ## Description

    :class:`polyworld.envs.navigate.NavigateEnv`'s task (same arguments, actions,
    rewards and episode ends; read its docstring) in a world that also holds moving
    obstacles (:attr:`polyworld.sim.world.World.moving`, :mod:`polyworld.sim.moving`): rigid
    polygons on scripted SE(2) trajectories, constant velocity with bounces off the
    walls (``bounce``), patrols around a loop of waypoints (``patrol``) and rotation
    about a point (``rotate``), defined in the World and its JSON/TOML files.
    ``env.unwrapped.moving_obstacles()`` gives their current world-frame polygons.

    Every step sweeps the robot's motion and the obstacles' jointly by conservative
    advancement on their relative motion (:mod:`polyworld.sim.sweep`): neither a fast
    robot nor a fast or spinning obstacle passes through the other within a step.
    At contact the robot stops (a collision), and so does the obstacle: its script
    clock pauses while the robot blocks it.  An obstacle pushing into a robot that does
    not move away therefore waits against it, and every such step reports the
    collision; the two never overlap.  Moving obstacles ignore the static ones and
    each other (they are scripts), and their trajectories stay inside the bounds.

    ## Action Space

    NavigateEnv's (continuous ``Box(-1, 1, (3,))`` holonomic / ``(2,)`` unicycle, or
    discrete).

    ## Observation Space

    A float32 ``Box`` of ``8 + 5 k`` entries (``k = k_nearest``):

    | Num | Observation | Min | Max |
    |-----|-------------|-----|-----|
    | 0-7 | as NavigateEnv's entries 0-7 (goal in the robot's frame, heading error, goal distance, last velocity) | | |
    | 8 + 5 i | GJK distance to the i-th nearest obstacle within ``sensor_range`` (static, walls and moving alike), divided by ``sensor_range`` (1: not sensed) | 0 | 1 |
    | 9 + 5 i, 10 + 5 i | unit direction, robot frame, from the robot's closest point to that obstacle's (0, 0: not sensed) | -1 | 1 |
    | 11 + 5 i, 12 + 5 i | velocity of the obstacle's closest point relative to the robot's closest point (robot frame; the robot's velocity is that of the last step, an obstacle's that of its script now), divided by ``sqrt(2) max_speed + radius max_turn_rate + v_obs`` (``v_obs`` the fastest obstacle point speed); 0, 0 when not sensed | -1 | 1 |

    ``lidar_rays`` must be 0, ``observation_mode`` ``"vector"``, ``goal_conditioned``
    False and ``task_set`` None (the lidar, the image and the task set do not see moving
    obstacles).

    ## Rewards

    NavigateEnv's; ``min_clearance`` and the cost count the moving obstacles too.

    ## Starting State

    NavigateEnv's drawn tasks, redrawn (same stream) until the start pose is clear of
    every moving obstacle's swept volume over the first ``START_CLEAR_STEPS`` = 10
    steps (:func:`polyworld.envs._dynamic._start_clear`: the GJK distance to each
    obstacle exceeds the distance its points can travel meanwhile), at most
    ``DRAW_TRIES`` = 64 draws, then a fixed fallback task checked clear when the
    environment is made.  Every obstacle's script clock starts at 0.  A ``start``
    option must pass the same check (else ``ValueError``).  The planner
    (:attr:`planner`, :meth:`shortest_path_length`, :meth:`expert_action`) plans in
    the static world only: its plans are certified against the static obstacles, and
    at the episode's start against the moving ones.

    ## Episode End

    NavigateEnv's.

    ## Arguments

    NavigateEnv's, with ``world`` a World with moving obstacles, a file, or the layout
    ``"dynamic"`` (:func:`polyworld.sim.world.dynamic_layout`).

    ```python
    >>> import gymnasium as gym
    >>> import polyworld
    >>> env = gym.make("polyworld/NavigateDynamic-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, len(env.unwrapped.moving_obstacles())
    ((48,), 4)

    ```

    ## Registered Configurations

    | ID | world | robot | dynamics | actions | observation | max steps |
    |---|---|---|---|---|---|---|
    | `polyworld/NavigateDynamic-v0` | dynamic (6 static, 2 bouncing boxes, a patrol, a spinning rod) | box | holonomic | continuous | Box, k = 8 with relative velocities | 300 |

    ## Version History

    * v0: Initial version.
    """

    _serves_moving = True

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        for name, value, ok in (
            ("lidar_rays", self.lidar_rays, self.lidar_rays == 0),
            ("observation_mode", self.observation_mode, self.observation_mode == "vector"),
            ("goal_conditioned", self.goal_conditioned, not self.goal_conditioned),
            ("task_set", self.task_set, self.task_set is None),
        ):
            if not ok:
                allowed = {"lidar_rays": 0, "observation_mode": "vector", "goal_conditioned": False, "task_set": None}[name]
                raise ValueError(
                    f"{name} (current value: {value!r}) must be {allowed!r} in NavigateDynamicEnv "
                    f"(it does not see the moving obstacles)"
                )
        if self.observe_pose:
            raise ValueError("observe_pose (current value: True) must be False in NavigateDynamicEnv (its observation "
                             "kernel writes no pose)")
        w = self.world
        pm = pack_moving(w.moving, w.bounds)
        self._packed_moving = pm
        M = pm.params.shape[0]
        n_static = int(self._owner.max()) + 1 if self._owner.shape[0] else 0
        vmax_obs = float(pm.params[:, 10].max()) if M else 0.0
        vel_scale = math.sqrt(2.0) * self.max_speed + self._radius * self.max_turn_rate + vmax_obs
        self._movers = Movers(
            ML=pm.local, moff=pm.offsets, mowner=pm.owner, MP=pm.params, WP=pm.waypoints, first_id=n_static,
            vel_scale=float(vel_scale), dtau=float(self.dt), horizon=float(START_CLEAR_STEPS * self.dt),
        )  # fmt: skip
        self._movers_args = tuple(self._movers)
        nr = self._roff.shape[0] - 1
        KM = pm.offsets.shape[0] - 1
        self._motion = Motion(
            clock=np.zeros(M), MW=np.zeros_like(pm.local), mwb=np.zeros(7 * KM), mcache=np.zeros((nr * KM, 7)),
            halt=np.zeros(M), lim=np.zeros(M), best=np.zeros(n_static + M), bestp=np.zeros(n_static + M, dtype=np.int64),
        )  # fmt: skip
        self._motion_args = tuple(self._motion)
        # ---- the observation: 8 + SLOT k entries
        k = self.k_nearest
        n_obs = 8 + SLOT * k
        lo = np.full(n_obs, -1.0, dtype=np.float32)
        hi = np.ones(n_obs, dtype=np.float32)
        lo[4] = 0.0
        lo[8 : 8 + SLOT * k : SLOT] = 0.0
        self.observation_space = spaces.Box(lo, hi, dtype=np.float32)
        self._obs = np.zeros(n_obs, dtype=np.float32)
        self._buffers = tuple(Buffers(
            state=self._state, cache=self._cache, RW=self._RW, near=self._near, obs=self._obs, goal_out=self._goal_out,
            out=self._out,
        ))  # fmt: skip
        self._fallback_task = None  # ((lo, hi), the fallback task) of the last bounds asked for

    # ------------------------------------------------------------------ moving obstacles
    def moving_obstacles(self) -> list:
        """The moving obstacles' current world-frame polygons: a list of ``(n, 2)`` vertex arrays (copies).

        A non-convex obstacle comes as the one polygon it was given (not its convex parts).
        """
        out = []
        for m, mo in enumerate(self.world.moving):
            out.append(mo.polygon_at(float(self._motion.clock[m]), self.world.bounds))
        return out

    def witnesses(self) -> list:
        """GJK closest-point pairs ``(on robot, on obstacle)`` (world frame) to the k nearest obstacles, moving ones included.

        :meth:`NavigateEnv.witnesses` of the static obstacles merged with
        :func:`polyworld.geometry.gjk.closest_points` to each moving obstacle, nearest first.
        """
        from polyworld.geometry.gjk import closest_points
        from polyworld.geometry.polygon import Polygon

        pairs = [(float(np.hypot(*(b - a))), a, b) for a, b in super().witnesses()]
        if self.k_nearest == 0:
            return []
        q = self.pose
        for V in self.moving_obstacles():
            r = closest_points(self.world.robot, Polygon(V), pose=q)
            pairs.append((float(r.distance), np.asarray(r.point_a, dtype=np.float64), np.asarray(r.point_b, dtype=np.float64)))
        pairs.sort(key=lambda p: p[0])
        return [(a, b) for _, a, b in pairs[: self.k_nearest]]

    @property
    def clocks(self) -> np.ndarray:
        """Each moving obstacle's script time (s), a copy: it pauses while the robot blocks the obstacle."""
        return self._motion.clock.copy()

    # ------------------------------------------------------------------ hooks
    def _fallback_for(self, lo: float, hi: float):
        """The static world's fallback task for ``[lo, hi]``, whose start must also be clear of the moving obstacles."""
        if self._fallback_task is not None and self._fallback_task[0] == (lo, hi):
            return self._fallback_task[1]
        fb = self.task_tables.fallback(lo, hi)
        if not self.start_is_clear(fb[:3]):
            raise ValueError(
                f"world {self.world.name!r}: the fallback task's start {tuple(fb[:3].tolist())} is not clear of the "
                f"moving obstacles over the first {START_CLEAR_STEPS} steps: move them or their starts"
            )
        self._fallback_task = ((lo, hi), fb)
        return fb

    def _task_source(self):
        tables = self.task_tables
        lo, hi = self._distance_bounds()
        return TaskSource(
            pool_starts=np.zeros((0, 3)), pool_goals=np.zeros((0, 3)), pool_rows=np.zeros(0, dtype=np.int64), lo=lo, hi=hi,
            lattice=tables.task_lattice, wbox=tables.wbox, bounds=tables.bounds,
            fallback=self._fallback_for(lo, hi),
        )  # fmt: skip

    def _scratch_motion(self):
        return tuple(np.copy(a) if isinstance(a, np.ndarray) else a for a in self._motion)

    def start_is_clear(self, pose) -> bool:
        """Whether the robot at rest at ``pose`` = ``(x, y, theta)`` is clear of every moving obstacle's
        swept volume over the first ``START_CLEAR_STEPS`` steps (the test a start of ``reset`` must pass;
        the static obstacles are the planner's business)."""
        RW = np.empty_like(self._RW)
        return bool(_start_clear(self._R, self._roff, float(pose[0]), float(pose[1]), float(pose[2]), RW,
                                 Motion(*self._scratch_motion()), self._movers))  # fmt: skip

    def _check_start(self, start):
        q = super()._check_start(start)
        if not self.start_is_clear(q):
            raise ValueError(
                f"start (current value: {tuple(float(v) for v in q)}) is not clear of the moving obstacles' swept volume "
                f"over the first {START_CLEAR_STEPS} steps"
            )
        return q

    def _draw(self, tables):
        ts = self._task_source()
        out = np.zeros(6)
        row = _draw_dynamic_task(self._stream, ts, self._scene_args, self._scratch_motion(), self._movers_args, out,
                                 np.empty_like(self._RW))  # fmt: skip
        return out[:3].copy(), out[3:].copy(), int(row)

    def _kernel_reset(self):
        _dynamic_reset_plain(self._buffers, self._motion_args, self._scene_args, self._movers_args)

    def _kernel_step(self, v) -> bool:
        return _dynamic_step_checked(v, self._action, self._buffers, self._motion_args, self._scene_args, self._movers_args)

    def _draw_extras(self) -> dict:
        return {"moving": self.moving_obstacles()}


# ------------------------------------------------------------------------------ batched kernels
@kernel(numpy_errors=True, allocates=False)
def _dyn_reset_one(i, buffers, motion, scene, movers, episodes, tasks):
    """Start a new episode of environment ``i``: :func:`_draw_dynamic_task` from its stream, then :func:`_dynamic_reset`."""
    bufs = Buffers(*buffers)
    mot = Motion(*motion)
    scn = Scene(*scene)
    mv = Movers(*movers)
    ep = Episodes(*episodes)
    ts = TaskSource(*tasks)
    env = _row(bufs, i)
    mo = _motion_row(mot, i)
    st = env.state
    d = ep.drawn[i]
    ep.task[i] = -1
    row = _draw_dynamic_task(ep.rng[i], ts, scn, mo, mv, d, env.RW)
    _set_task(st, d, float(row) if scn.geodesic else -1.0)
    _dynamic_reset(env, mo, scn, mv)
    ep.steps[i] = 0
    ep.pending[i] = False


@kernel(inline=True, numpy_errors=True, allocates=False)
def _dyn_step_one(i, A, buffers, motion, scene, movers, episodes, tasks, rules, results):
    """Step (or autoreset) environment ``i``: :func:`polyworld.envs.vector._step_one` with the dynamic kernels."""
    bufs = Buffers(*buffers)
    mot = Motion(*motion)
    scn = Scene(*scene)
    mv = Movers(*movers)
    ep = Episodes(*episodes)
    rules = Rules(*rules)
    res = Results(*results)
    _prefetch_row(bufs, i + 1)  # the next environment's (polyworld.envs.vector._step_one)
    res.ended[i] = False
    if ep.pending[i]:
        _dyn_reset_one(i, buffers, motion, scene, movers, episodes, tasks)
        _no_step(i, res)
        return
    env = _row(bufs, i)
    out = env.out
    _dynamic_step(A[i], env, _motion_row(mot, i), scn, mv)
    if _end_step(i, env, out[O_REWARD], ep, rules, res):
        _dyn_reset_one(i, buffers, motion, scene, movers, episodes, tasks)


@kernel(numpy_errors=True, allocates=False, nogil=True)
def _dyn_vector_reset(counter, mask, buffers, motion, scene, movers, episodes, tasks):
    """Reset every environment ``i`` with ``mask[i]``, in the runs this thread claims
    (:func:`polyworld.envs.vector._vector_reset`)."""
    n = mask.shape[0]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_CHUNK)
        if lo >= hi:
            return
        for i in range(lo, hi):
            if mask[i]:
                _dyn_reset_one(i, buffers, motion, scene, movers, episodes, tasks)


@kernel(numpy_errors=True, allocates=False)
def _dyn_step_range(lo, hi, A, buffers, motion, scene, movers, episodes, tasks, rules, results):
    """Step (or autoreset) environments ``lo`` to ``hi - 1`` (:func:`_dyn_step_one`, inlined here)."""
    for i in range(lo, hi):
        _dyn_step_one(i, A, buffers, motion, scene, movers, episodes, tasks, rules, results)
        _info_row(i, buffers, episodes, results)


@kernel(numpy_errors=True, allocates=False, nogil=True)
def _dyn_vector_step(counter, A, buffers, motion, scene, movers, episodes, tasks, rules, results):
    """Step (or autoreset) every environment, in the runs this thread claims
    (:func:`polyworld.envs.vector._vector_step`)."""
    n = A.shape[0]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_CHUNK)
        if lo >= hi:
            return
        _dyn_step_range(lo, hi, A, buffers, motion, scene, movers, episodes, tasks, rules, results)


class NavigateDynamicVectorEnv(NavigateVectorEnv):
    """``num_envs`` NavigateDynamic environments stepped together in one numba call.

    :class:`polyworld.envs.vector.NavigateVectorEnv` (its arguments, autoreset modes,
    infos and seeding: environment ``i`` of a vector reset with ``seed=s`` equals
    :class:`NavigateDynamicEnv` reset with ``seed=s + i``, bit for bit) running the
    kernels of :mod:`polyworld.envs._dynamic`: one kernel call per step, a loop over
    the environments (on several threads, as NavigateVectorEnv's), each environment
    with its own moving-obstacle clocks.
    """

    _template_class = NavigateDynamicEnv

    def __init__(self, num_envs: int = 1, max_episode_steps=None, **kwargs):
        super().__init__(num_envs, max_episode_steps, **kwargs)
        tpl = self._template
        N = self.num_envs
        m = tpl._motion
        self._motions = Motion(*(np.zeros((N,) + a.shape, dtype=a.dtype) for a in m))
        buffers, scene, episodes, _tasks = self._kernel_args
        tasks = tpl._task_source()
        self._dyn_args = (buffers, tuple(self._motions), scene, tpl._movers_args, episodes, tuple(tasks))

    def _set_task_bounds(self):
        super()._set_task_bounds()
        self._dyn_args = self._dyn_args[:-1] + (tuple(self._template._task_source()),)

    def _bind_outputs(self):
        super()._bind_outputs()
        self._dyn_args = self._kernel_args[:1] + self._dyn_args[1:]

    def _run_reset(self, mask):
        self._launch(_dyn_vector_reset, mask, *self._dyn_args)

    def _run_step(self, rules):
        self._launch(_dyn_vector_step, self._A, *self._dyn_args, rules, self._results)

    def moving_obstacles(self, i: int = 0) -> list:
        """Environment ``i``'s moving obstacles, world frame: a list of ``(n, 2)`` vertex arrays."""
        w = self.world
        return [mo.polygon_at(float(self._motions.clock[i, m]), w.bounds) for m, mo in enumerate(w.moving)]

    def _frames(self) -> list:
        from polyworld.view.render import Renderer

        from .vector import RENDER_TILE

        if self._renderer is None:
            self._renderer = Renderer(self.world, size=(RENDER_TILE, RENDER_TILE), render_mode="rgb_array")
        frames = []
        for i in range(min(self.render_envs, self.num_envs)):
            st = self._states[i]
            frames.append(self._renderer.draw(st[S_X : S_TH + 1].copy(), goal=st[S_GX : S_GY + 1].copy(),
                                              moving=self.moving_obstacles(i)))  # fmt: skip
        return frames
