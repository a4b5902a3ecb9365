"""N multi-robot worlds of K robots each, stepped by one kernel call: the arrays form of :mod:`polyworld.envs.multi`.

:func:`vector_env` builds :class:`MultiNavigateVectorEnv` (``polyworld.multi.vector_env`` is
the same function).  A step runs :func:`polyworld.envs.multi._multi_step`, the
ParallelEnv's own step kernel (dynamics, the joint continuous-collision sweep of
:mod:`polyworld.sim.multisweep`, rewards, observations), on every environment in one batched
call (:func:`_vector_multi_step`), on polyworld's thread team (:mod:`polyworld._team`) from
:data:`PARALLEL_MIN_ROBOTS` robots on.  :class:`SB3MultiVecEnv` and :class:`MaskedPPO`
(made on first access: they import stable-baselines3 and torch) serve shared-parameter
PPO over the N K robot slots without ghost transitions.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv

from polyworld._numba import kernel
from polyworld._team import _claim_run, default_threads, launch
from polyworld.envs._kernels import N_STATE, S_GX, S_GY
from polyworld.envs.multi import (
    MultiNavigateEnv,
    MultiScene,
    _multi_reset,
    _multi_step,
    _named_robots,
    _robots_row,
    parallel_env,
)
from polyworld.envs.vector import AUTORESET_MODES, _as_mode, _brief, _clip_actions, _OneBatchVecEnv, _seed_list
from polyworld.sim.motion import ACTION_DIM

__all__ = ["MultiNavigateVectorEnv", "vector_env", "AUTORESET_MODES", "INFO_KEYS"]

#: The per-robot info arrays of every step, each of shape (N, K) (the class docstring's Infos).
INFO_KEYS = ("stepped", "is_success", "collided", "goal_distance", "clearance", "t")
#: Environments per run that a thread of the batched kernels claims (:func:`polyworld._team._claim_run`).
#: A run of 16 environments of 4 robots costs ~60 us (a step of N = 1024, K = 4 takes ~3-4 ms).
CLAIM_CHUNK = 16
#: Batches of fewer robots (N K) than this run on the calling thread alone: below it,
#: waking the team's workers costs more than it saves (bench/multi.py prints both).
PARALLEL_MIN_ROBOTS = 512


# ------------------------------------------------------------------------------ kernels
@kernel(numpy_errors=True, allocates=False, nogil=True)
def _vector_multi_step(counter, skip, A, run, toc, max_steps, steps, scene, robots, ends):
    """Step every environment ``i`` not in ``skip``, in the runs this thread claims (:mod:`polyworld._team`).

    ``scene`` and ``robots`` are the :class:`polyworld.envs.multi.MultiScene` and the
    batched :class:`polyworld.envs.multi.Robots` (leading axis: the environment), plain
    tuples; ``ends`` is ``(term, trunc, stepped, gdist, ended)``: bool (N, K) terminated,
    truncated and ran in this step, float64 (N, K) the goal distance, bool (N,) no robot of
    the environment runs any more.  Environment ``i`` is
    :func:`polyworld.envs.multi._multi_step` on its rows (``A[i]``
    its robots' actions, already clipped; ``run[i]`` which of them still run); then, as
    :meth:`polyworld.envs.multi.MultiNavigateEnv.step` decides it: a running robot
    terminates at success (or at a collision with ``toc``), is truncated when the episode
    reaches ``max_steps`` steps, and stops running either way.  ``stepped[i, k]``: robot
    k ran in this step; ``coll`` and ``succ`` are False where it did not (a parked robot
    that another one hits reports nothing; the other does).  ``ended[i]``: no robot of
    environment i runs any more.  An environment in ``skip`` (it is reset after the call)
    gets reward 0 and every flag False.  Environments are independent: the results do not
    depend on which thread steps which run of :data:`CLAIM_CHUNK`.
    """
    scene = MultiScene(*scene)
    robots = _named_robots(robots)
    term, trunc, stepped, gdist, ended = ends
    X, S, rew, succ, coll = robots.X, robots.S, robots.rew, robots.succ, robots.fleet.coll
    n = A.shape[0]
    K = A.shape[1]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_CHUNK)
        if lo >= hi:
            return
        for i in range(lo, hi):
            ended[i] = False
            if skip[i]:
                for k in range(K):
                    rew[i, k] = 0.0
                    term[i, k] = False
                    trunc[i, k] = False
                    stepped[i, k] = False
                    succ[i, k] = False
                    coll[i, k] = False
                continue
            _multi_step(A[i], run[i], scene, _robots_row(robots, i))
            steps[i] += 1
            any_run = False
            for k in range(K):
                r = run[i, k]
                stepped[i, k] = r
                t = r and (succ[i, k] or (toc and coll[i, k]))
                u = r and not t and steps[i] >= max_steps
                term[i, k] = t
                trunc[i, k] = u
                coll[i, k] = r and coll[i, k]
                if t or u:
                    run[i, k] = False
                any_run = any_run or run[i, k]
                gdist[i, k] = math.hypot(S[i, k, S_GX] - X[i, k, 0], S[i, k, S_GY] - X[i, k, 1])
            ended[i] = not any_run


@kernel(numpy_errors=True, allocates=False, nogil=True)
def _vector_multi_reset(counter, mask, scene, robots, gdist):
    """Start the episodes of every environment ``i`` with ``mask[i]`` (poses in ``X[i]``, goals in ``S[i]``): the
    ParallelEnv's :func:`polyworld.envs.multi._multi_reset` on its rows, in the runs this thread claims.

    The bundles as :func:`_vector_multi_step` takes them; ``gdist`` gets the goal distances."""
    scene = MultiScene(*scene)
    robots = _named_robots(robots)
    X, S, tr = robots.X, robots.S, robots.fleet.tr
    n = mask.shape[0]
    K = X.shape[1]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_CHUNK)
        if lo >= hi:
            return
        for i in range(lo, hi):
            if not mask[i]:
                continue
            _multi_reset(scene, _robots_row(robots, i))
            for k in range(K):
                tr[i, k] = 0.0
                gdist[i, k] = math.hypot(S[i, k, S_GX] - X[i, k, 0], S[i, k, S_GY] - X[i, k, 1])


# ------------------------------------------------------------------------------ the vector env
def _count(name, v, lo=1):
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
        raise ValueError(f"{name} (current value: {v!r}) must be an integer >= {lo}")
    return int(v)


class MultiNavigateVectorEnv(VectorEnv):
    r"""``num_envs`` MultiNavigate worlds of ``num_robots`` robots each, stepped together by one kernel call.

    ## Description

    The arrays form of :class:`polyworld.envs.multi.MultiNavigateEnv` (the PettingZoo
    ``ParallelEnv``) for the same arguments: N independent environments, each with K
    robots of one shape (convex or not) in the shared static ``world``.  A step is one
    numba call over all N K robots (:func:`_vector_multi_step`): for each environment
    the ParallelEnv's own step kernel, so the robots of an environment sweep jointly by
    conservative advancement (no robot passes through an obstacle or another robot,
    however fast) and robots of different environments never meet.  From
    :data:`PARALLEL_MIN_ROBOTS` robots on (or with ``parallel=True``) ``num_threads``
    threads make that call at once and share the environments out
    (:mod:`polyworld._team`).  Each step returns new arrays (nothing returned earlier is
    written again).

    ## Equivalence with the ParallelEnv

    Environment ``i`` of a vector reset with ``seed=s`` follows exactly the trajectory of
    ``parallel_env(num_robots=K, ...)`` reset with ``seed=s + i`` given the same actions:
    observations, rewards, terminations, truncations, infos and poses are equal bit for
    bit, because both run the same kernels on the same data and draw their tasks with
    the same code from the same numpy stream (:func:`polyworld.envs.multi.draw_tasks`).
    That holds while all its robots run; after a robot ends, the ParallelEnv drops it
    from its dicts while this environment keeps reporting it, masked (below).
    ``reset(seed=[s_0, ..., s_{N-1}])`` seeds each environment.

    ## Spaces

    ``single_observation_space`` and ``single_action_space`` are one robot's (the
    ParallelEnv's per-agent spaces, read its Observation Space table); the batched
    spaces have shape ``(N, K, D)`` and ``(N, K, A)``.  ``step(actions)`` takes a float
    array of shape ``(N, K, A)`` and returns observations ``(N, K, D)`` (float32),
    rewards ``(N, K)`` (float64), terminations and truncations ``(N, K)`` (bool), infos.

    ## Finished robots: parked and masked

    A robot whose episode ended (success, a collision with ``terminate_on_collision``,
    truncation at ``max_steps``) reports its end once, in the step that ended it, with
    its final observation.  Until its environment resets it stays parked where it is,
    a body at rest that the others must avoid, as in the ParallelEnv; its actions are
    ignored; it reports reward 0 and both flags False; its observation row is what it
    senses where it stands.  ``infos["stepped"]`` (N, K) is the mask: True exactly where
    the robot ran in this step, so that ``(obs[t], actions[t], rewards[t+1],
    terminations[t+1], truncations[t+1], obs[t+1])`` is a transition of its episode.  A
    learner keeps the rows where ``stepped`` is True and drops the others: there are no
    ghost transitions (no zero-reward one-step episodes of a finished robot).
    :attr:`running` (N, K) says which robots will act in the next step.

    ## Autoreset

    An environment resets when **all** its robots have ended (its episode is over; at
    ``max_steps`` every running robot is truncated at once, so an environment lasts at
    most ``max_steps`` steps).  ``metadata["autoreset_mode"]``:

    * ``AutoresetMode.NEXT_STEP`` (default): the step after the one in which its last
      robot ended resets it: it returns the new episode's first observations, rewards 0,
      both flags and ``stepped`` False for all its robots; its actions are ignored.
    * ``AutoresetMode.SAME_STEP``: the step in which its last robot ended resets it too:
      the observations are the new episode's, ``infos["final_obs"]`` (N, K, D) holds the
      ended episode's last ones (rows valid where ``infos["_final_obs"]`` (N,) is True),
      and the step's rewards, flags and other infos are those of the final step.

    Every reset draws a new task per environment (the ParallelEnv's Starting State from
    that environment's numpy stream), or with ``task="swap"`` the preset task.

    ## Infos

    A dict of arrays of shape (N, K), every step (:data:`INFO_KEYS`): ``stepped`` (the
    mask), ``is_success``, ``collided`` (both False where not stepped),
    ``goal_distance``, ``clearance``, ``t`` (the fraction of its step the robot
    performed); after ``reset`` ``stepped`` is all False.  SAME_STEP adds ``final_obs``
    and ``_final_obs``.

    ## Arguments

    ```python
    >>> import polyworld.multi
    >>> venv = polyworld.multi.vector_env(num_envs=8, num_robots=4, task="swap")
    >>> obs, infos = venv.reset(seed=0)
    >>> obs.shape, infos["stepped"].shape, venv.single_action_space.shape
    ((8, 4, 43), (8, 4), (3,))
    >>> obs, rew, term, trunc, infos = venv.step(venv.action_space.sample())
    >>> rew.shape, bool(infos["stepped"].all())
    ((8, 4), True)

    ```

    | Parameter | Default | Description |
    |---|---|---|
    | `num_envs` | `1` | N, environments |
    | `num_robots` | `4` | K, robots per environment |
    | `world`, `robot` | `"cluttered"`, `None` | the shared world and the robot's shape (the ParallelEnv's) |
    | `autoreset_mode` | `NEXT_STEP` | `AutoresetMode.NEXT_STEP` or `SAME_STEP` (or their names) |
    | `parallel` | `None` | run the kernels on `num_threads` threads (`None`: when `N K >= PARALLEL_MIN_ROBOTS`) |
    | `num_threads` | `None` | threads of a parallel step, the calling one included (`None`: `$NUMBA_NUM_THREADS`, else the CPUs) |
    | any other | | the ParallelEnv's arguments (`task`, `dynamics`, `max_steps`, `max_speed`, ...), validated by it |

    Errors name the value: ``num_envs`` not a positive integer, actions of the wrong
    shape, NaN or infinite (raised before anything is stepped), bad reset options.

    ## Version History

    * v0: Initial version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, num_robots: int = 4, world="cluttered", robot=None, *,
                 autoreset_mode=AutoresetMode.NEXT_STEP, parallel=None, num_threads=None, **kwargs):  # fmt: skip
        N = _count("num_envs", num_envs)
        mode = _as_mode(autoreset_mode)
        if parallel is not None and not isinstance(parallel, (bool, np.bool_)):
            raise ValueError(f"parallel (current value: {parallel!r}) must be True, False or None")
        if num_threads is not None:
            _count("num_threads", num_threads)
        # the template validates every other argument and holds the packed world
        tpl = parallel_env(num_robots=num_robots, world=world, robot=robot, **kwargs)
        self._template: MultiNavigateEnv = tpl
        K = tpl.num_robots
        self.num_envs = N
        self.num_robots = K
        self.metadata = dict(self.metadata, autoreset_mode=mode)
        self.render_mode = tpl.render_mode
        self.world = tpl.world
        self.worlds = (tpl.world,) * N
        self.max_steps = tpl.max_steps
        self.single_observation_space = tpl._obs_space
        self.single_action_space = tpl._act_space
        D = tpl._obs_space.shape[0]
        Ad = ACTION_DIM[tpl.dynamics]
        self.observation_space = spaces.Box(
            np.broadcast_to(tpl._obs_space.low, (N, K, D)), np.broadcast_to(tpl._obs_space.high, (N, K, D)), dtype=np.float32
        )
        self.action_space = spaces.Box(-1.0, 1.0, (N, K, Ad), dtype=np.float32)
        self.parallel = (N * K >= PARALLEL_MIN_ROBOTS) if parallel is None else bool(parallel)
        self.num_threads = (default_threads() if num_threads is None else int(num_threads)) if self.parallel else 1
        # ---- per-environment state: the ParallelEnv's arrays with a leading axis of N
        nr = tpl._roff.shape[0] - 1
        Ms = tpl._nears.shape[1] - 1
        nb = tpl._best.shape[0]
        self._X = np.zeros((N, K, 3))
        self._S = np.zeros((N, K, N_STATE))
        self._D = np.zeros((N, K, 3))
        self._X0 = np.zeros((N, K, 3))
        self._alive = np.ones((N, K), dtype=np.bool_)
        self._run = np.zeros((N, K), dtype=np.bool_)
        self._RWs = np.zeros((N, K) + tpl._R.shape)
        self._caches = np.zeros((N, K, nr * Ms, 7))
        self._nears = np.zeros((N, K, Ms + 1), dtype=np.int64)
        self._rr = np.zeros((N, K, K, nr * nr, 7))
        self._near = np.zeros((N, K, K), dtype=np.bool_)
        self._best = np.zeros((N, nb))
        self._bestp = np.zeros((N, nb), dtype=np.int64)
        self._steps = np.zeros(N, dtype=np.int64)
        self._A = np.zeros((N, K, Ad))
        self._pending = np.zeros(N, dtype=np.bool_)  # NEXT_STEP: reset in the next step
        self._no_skip = np.zeros(N, dtype=np.bool_)
        self._all = np.ones(N, dtype=np.bool_)
        self._rngs = [seeding.np_random(None)[0] for _ in range(N)]
        self._swap = None
        if tpl.task == "swap":  # the preset's (validated) starts and goals, the same for every environment
            Q, G = tpl._tasks(None, None)
            self._swap = (Q, np.arctan2(np.sin(Q[:, 2]), np.cos(Q[:, 2])), G)
        self._renew_outputs()
        self._final_obs = self._no_final = np.zeros((N, K, D), dtype=np.float32)  # never written
        self._needs_reset = True

    # ------------------------------------------------------------------ accessors
    @property
    def autoreset_mode(self) -> AutoresetMode:
        return self.metadata["autoreset_mode"]

    @property
    def running(self) -> np.ndarray:
        """Which robots act in the next step, ``(N, K)`` bool (a copy): not yet ended, in an environment not about to reset."""
        return self._run & ~self._pending[:, None]

    @property
    def poses(self) -> np.ndarray:
        """Every robot's pose ``(x, y, theta)`` (world frame), an ``(N, K, 3)`` copy."""
        return self._X.copy()

    @property
    def goals(self) -> np.ndarray:
        """Every robot's goal ``(x, y)``, an ``(N, K, 2)`` copy."""
        return self._S[:, :, S_GX : S_GY + 1].copy()

    @property
    def episode_steps(self) -> np.ndarray:
        """Steps of each environment's current episode, ``(N,)`` (a copy)."""
        return self._steps.copy()

    def robot_polygons(self, i: int) -> list:
        """Environment ``i``'s robots in the world frame: a list of K ``(n, 2)`` vertex arrays (copies), robot 0 first."""
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < self.num_envs:
            raise ValueError(f"i (current value: {i!r}) must be an environment index in [0, {self.num_envs - 1}]")
        P = self._template._Rpoly
        return [P.transformed(tuple(self._X[i, k])).vertices.copy() for k in range(self.num_robots)]

    def env_parallel(self, i: int) -> MultiNavigateEnv:
        """Environment ``i`` as it stands, copied into the template ParallelEnv (for drawing, planning): its poses and goals."""
        tpl = self._template
        tpl._X[:] = self._X[i]
        tpl._S[:] = self._S[i]
        tpl._active[:] = self._run[i]
        tpl.agents = [a for k, a in enumerate(tpl.possible_agents) if self._run[i, k]]
        return tpl

    # ------------------------------------------------------------------ internals
    def _robots(self):
        """The batched :class:`polyworld.envs.multi.Robots` bundle of the current arrays, a plain tuple."""
        fleet = (self._RWs, self._caches, self._nears, self._rr, self._near, self._tr, self._coll, self._X0)
        return (self._X, self._S, self._D, self._alive, fleet, self._obs, self._best, self._bestp, self._clear, self._rew,
                self._succ)  # fmt: skip

    def _renew_outputs(self):
        N, K = self.num_envs, self.num_robots
        D = self.single_observation_space.shape[0]
        self._obs = np.empty((N, K, D), dtype=np.float32)
        self._rew = np.empty((N, K))
        self._term = np.empty((N, K), dtype=np.bool_)
        self._trunc = np.empty((N, K), dtype=np.bool_)
        self._stepped = np.empty((N, K), dtype=np.bool_)
        self._succ = np.empty((N, K), dtype=np.bool_)
        self._coll = np.empty((N, K), dtype=np.bool_)
        self._clear = np.empty((N, K))
        self._tr = np.empty((N, K))
        self._gdist = np.empty((N, K))
        self._ended = np.empty(N, dtype=np.bool_)

    def _launch(self, kern, *args):
        launch(kern, self.num_threads, *args)

    def _start(self, mask, options=None):
        """Draw or set the tasks of the environments of ``mask`` and run the reset kernel on them.

        ``clear``, ``tr``, ``gdist`` are written into the current output arrays.
        """
        tpl = self._template
        idx = np.flatnonzero(mask)
        starts = goals = None
        if options is not None:
            starts, goals = options.get("starts"), options.get("goals")
        if self._swap is not None and starts is None and goals is None:
            Q, th, G = self._swap
            self._X[idx] = Q
            self._X[idx, :, 2] = th
            self._S[idx] = 0.0
            self._S[idx, :, S_GX : S_GY + 1] = G
        else:
            saved = tpl.np_random
            try:
                for i in idx.tolist():
                    tpl.np_random = self._rngs[i]
                    Q, G = tpl._tasks(None if starts is None else starts[i], None if goals is None else goals[i])
                    self._X[i] = Q
                    self._X[i, :, 2] = np.arctan2(np.sin(Q[:, 2]), np.cos(Q[:, 2]))
                    self._S[i] = 0.0
                    self._S[i, :, S_GX] = G[:, 0]
                    self._S[i, :, S_GY] = G[:, 1]
            finally:
                tpl.np_random = saved
        self._run[idx] = True
        self._steps[idx] = 0
        self._launch(_vector_multi_reset, mask, tpl._scene(), self._robots(), self._gdist)

    def _check_seed(self, seed):
        return _seed_list(seed, self.num_envs)

    def _check_options(self, options):
        if options is None:
            return self._all, None
        if not isinstance(options, dict):
            raise ValueError(f"options (current value: {options!r}) must be a dict or None")
        extra = sorted(set(options) - {"reset_mask", "starts", "goals"})
        if extra:
            raise ValueError(f"reset options {extra} are unknown: the vector environment accepts ['reset_mask', 'starts', 'goals']")
        N, K = self.num_envs, self.num_robots
        mask = self._all
        if "reset_mask" in options:
            m = np.asarray(options["reset_mask"])
            if m.shape != (N,) or m.dtype != np.bool_:
                raise ValueError(f"reset_mask (current value: {options['reset_mask']!r}) must be a bool array of shape ({N},)")
            if self._needs_reset and not m.all():
                raise ValueError("reset_mask must select every environment at the first reset")
            mask = m
        for key, d in (("starts", 3), ("goals", 2)):
            if key in options and options[key] is not None:
                try:
                    a = np.asarray(options[key], dtype=np.float64)
                except (TypeError, ValueError):
                    a = None
                if a is None or a.shape != (N, K, d):
                    raise ValueError(
                        f"{key} (current value: {_brief(options[key])}) must be an array of shape ({N}, {K}, {d}): "
                        f"{'poses (x, y, theta)' if d == 3 else 'points (x, y)'} of every robot of every environment"
                    )
        return mask, options

    def _convert_actions(self, actions):
        """``self._A = clip(actions, -1, 1)``; raises ValueError naming a bad value (nothing is stepped then)."""
        N, K, Ad = self._A.shape
        if type(actions) is np.ndarray and actions.shape == (N, K, Ad) and actions.dtype in (np.float32, np.float64):
            a = actions if actions.flags.c_contiguous else np.ascontiguousarray(actions)
            if _clip_actions(a.reshape(N * K, Ad), self._A.reshape(N * K, Ad)):
                return
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"actions (current value: {_brief(actions)}) must be an array of shape ({N}, {K}, {Ad})") from None
        if a.shape != (N, K, Ad):
            raise ValueError(f"actions (current value: {_brief(actions)}) must have shape ({N}, {K}, {Ad}), got {a.shape}")
        fin = np.isfinite(a)
        if not fin.all():
            i, k = (int(v) for v in np.argwhere(~fin.all(axis=2))[0])
            raise ValueError(
                f"actions (current value: {_brief(actions)}) must be finite (no NaN or infinity): "
                f"environment {i}, robot {k} has {' '.join(repr(a[i, k]).split())}"
            )
        np.clip(a, -1.0, 1.0, out=self._A)

    def _infos(self) -> dict:
        return {"stepped": self._stepped, "is_success": self._succ, "collided": self._coll, "goal_distance": self._gdist,
                "clearance": self._clear, "t": self._tr}  # fmt: skip

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed=None, options=None):
        """Reset the environments: new tasks (or the preset's), first observations ``(N, K, D)`` and infos.

        ``seed``: an int ``s`` (environment ``i`` gets ``s + i``), a list of N ints, or None
        (the streams go on; fresh entropy before the first seed).  ``options``: None or a
        dict of ``"reset_mask"`` (bool (N,): reset only those), ``"starts"`` (N, K, 3) and
        ``"goals"`` (N, K, 2) (validated per environment as the ParallelEnv does; rows of
        environments not reset are ignored).
        """
        mask, opts = self._check_options(options)
        seeds = self._check_seed(seed)
        if seeds is not None:
            for i in np.flatnonzero(mask).tolist():
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        if self._needs_reset:
            self._renew_outputs()
        else:  # the rows of the environments not reset stay as the last step left them
            self._obs, self._clear, self._tr, self._gdist = (a.copy() for a in (self._obs, self._clear, self._tr, self._gdist))
        self._start(mask, opts)
        self._pending[mask] = False
        self._stepped = np.zeros((self.num_envs, self.num_robots), dtype=np.bool_)
        self._succ = np.zeros_like(self._stepped)
        self._coll = np.zeros_like(self._stepped)
        self._needs_reset = False
        return self._obs, self._infos()

    def step_buffers(self, actions) -> None:
        """Validate ``actions`` and step (autoresetting as the mode says): the results stay in the output arrays."""
        if self._needs_reset:
            raise gym.error.ResetNeeded("step() called before reset(): call reset() first")
        self._convert_actions(actions)
        self._renew_outputs()
        t = self._template
        skip = self._pending if self._pending.any() else self._no_skip
        ends = (self._term, self._trunc, self._stepped, self._gdist, self._ended)
        self._launch(_vector_multi_step, skip, self._A, self._run, t.terminate_on_collision, t.max_steps, self._steps,
                     t._scene(), self._robots(), ends)  # fmt: skip
        if self.autoreset_mode is AutoresetMode.NEXT_STEP:
            if skip is self._pending:
                self._start(self._pending)
            self._pending = self._ended.copy()
        elif self._ended.any():
            ended = self._ended
            self._final_obs = np.zeros_like(self._obs)
            self._final_obs[ended] = self._obs[ended]
            keep = (self._clear, self._tr, self._gdist)  # the final step's infos stay; the reset writes scratch
            self._clear, self._tr, self._gdist = (np.empty_like(a) for a in keep)
            self._start(ended)
            self._clear, self._tr, self._gdist = keep

    def step(self, actions):
        """Step every running robot of every environment at once (class docstring): ``(obs, rewards, terminations,
        truncations, infos)``, arrays of ``(N, K, D)`` and ``(N, K)``."""
        self.step_buffers(actions)
        infos = self._infos()
        if self.autoreset_mode is AutoresetMode.SAME_STEP:
            infos["final_obs"] = self._final_obs if self._ended.any() else self._no_final
            infos["_final_obs"] = self._ended
        return self._obs, self._rew, self._term, self._trunc, infos

    # ------------------------------------------------------------------ rendering
    def render(self):
        """Environment 0 drawn as the ParallelEnv draws it (``render_mode="rgb_array"``), an ``(H, W, 3)`` uint8 frame."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode (use render_mode='rgb_array')")
            return None
        if self._needs_reset:
            raise gym.error.ResetNeeded("render() called before reset(): call reset() first")
        return self.env_parallel(0).render()

    def close_extras(self, **kwargs):
        if getattr(self, "_template", None) is not None:  # getattr: __del__ of an instance whose __init__ raised
            self._template.close()


def vector_env(num_envs: int = 1, num_robots: int = 4, world="cluttered", robot=None, **kwargs) -> MultiNavigateVectorEnv:
    """Make N multi-robot environments stepped by one kernel call (:class:`MultiNavigateVectorEnv`)."""
    return MultiNavigateVectorEnv(num_envs=num_envs, num_robots=num_robots, world=world, robot=robot, **kwargs)


# ------------------------------------------------------------------------------ SB3: slots, masks, PPO
def _sb3_classes():
    """Make :class:`SB3MultiVecEnv`, :class:`MaskedRolloutBuffer` and :class:`MaskedPPO` (importing stable-baselines3)."""
    global _SB3
    if _SB3 is not None:
        return _SB3
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.buffers import RolloutBuffer
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise gym.error.DependencyNotInstalled('stable-baselines3 is not installed: run `pip install "polyworld[train]"`') from exc

    class SB3MultiVecEnv(_OneBatchVecEnv, VecEnv):
        """Adapt a :class:`MultiNavigateVectorEnv` to stable-baselines3's ``VecEnv``: one slot per robot, N K slots.

        Slot ``i K + k`` is robot k of environment i; one policy drives them all
        (shared parameters), each from its own observation.  The adapter switches the
        vector env to ``AutoresetMode.SAME_STEP`` (SB3's convention; a reset must follow).

        A learner sees, per slot and step: while the robot runs, its observation,
        reward (float32) and ``done`` at its episode's end, with ``terminal_observation``,
        ``TimeLimit.truncated``, the final step's infos (``is_success``, ``collided``,
        ...) and ``episode`` (return and length: this adapter is its own Monitor, so do
        not wrap it in ``VecMonitor``).  While the robot is parked (it ended, the others of
        its environment go on), the slot returns its parked observation, reward 0 and
        ``done`` True with empty infos, so that GAE never links those steps to a real
        episode, and :attr:`stepped` (``(N K,)`` bool, after each step) is False for
        it.  :class:`MaskedRolloutBuffer` (:class:`MaskedPPO`'s buffer) reads that mask
        and leaves those steps out of every loss and minibatch: PPO trains on real
        transitions only, with no ghost episodes.
        """

        _index_name = "slots"

        def __init__(self, vector_env):
            venv = self._adopt(vector_env, MultiNavigateVectorEnv, "polyworld.multi.vector_env")
            self.K = venv.num_robots
            n = venv.num_envs * venv.num_robots
            super().__init__(n, venv.single_observation_space, venv.single_action_space)
            self._actions = None
            self._ret = np.zeros(n)
            self._len = np.zeros(n, dtype=np.int64)
            #: the slots whose robot ran in the last step (their transitions are real)
            self.stepped = np.zeros(n, dtype=np.bool_)
            self._next_seed = None

        def reset(self):
            seeds = self._seeds
            if any(s is not None for s in seeds):
                seed = int(seeds[0]) if seeds[0] is not None else 0
            else:
                seed = None
            obs, _ = self.venv.reset(seed=seed)
            self._reset_seeds()
            self._reset_options()
            self._ret[:] = 0.0
            self._len[:] = 0
            self.stepped[:] = False
            return obs.reshape(self.num_envs, -1)

        def step_async(self, actions):
            self._actions = actions

        def step_wait(self):
            v = self.venv
            n = self.num_envs
            a = np.asarray(self._actions)
            if a.ndim != 2 or a.shape[0] != n:
                raise ValueError(f"actions (current value: {_brief(self._actions)}) must have one row per slot: shape ({n}, A)")
            v.step_buffers(a.reshape(v.num_envs, self.K, a.shape[1]))
            stepped = v._stepped.reshape(n)
            term, trunc = v._term.reshape(n), v._trunc.reshape(n)
            rew = v._rew.reshape(n).astype(np.float32)
            ended = term | trunc
            self._ret += rew
            self._len += stepped
            dones = ended | ~stepped
            infos = [{} for _ in range(n)]
            idx = ended.nonzero()[0]
            if idx.size:
                reset_env = v._ended
                fin = v._final_obs.reshape(n, -1)
                obs_now = v._obs.reshape(n, -1)
                succ, coll = v._succ.reshape(n), v._coll.reshape(n)
                gd, cl = v._gdist.reshape(n), v._clear.reshape(n)
                for j in idx.tolist():
                    term_obs = fin[j] if reset_env[j // self.K] else obs_now[j]
                    infos[j] = {
                        "terminal_observation": term_obs.copy(), "TimeLimit.truncated": bool(trunc[j] and not term[j]),
                        "is_success": bool(succ[j]), "collided": bool(coll[j]), "goal_distance": float(gd[j]),
                        "clearance": float(cl[j]), "episode": {"r": float(self._ret[j]), "l": int(self._len[j])},
                    }  # fmt: skip
                    self._ret[j] = 0.0
                    self._len[j] = 0
            self.stepped = stepped.copy()
            return v._obs.reshape(n, -1), rew, dones, infos

        def get_images(self):
            return [None] * self.num_envs

    class MaskedRolloutBuffer(RolloutBuffer):
        """SB3's ``RolloutBuffer`` that keeps, beside each step, whether it is a real transition, and samples only those.

        ``mask_source`` (set by :class:`MaskedPPO` before each rollout) is the VecEnv
        being collected; after each step its ``stepped`` array (:class:`SB3MultiVecEnv`)
        says which slots ran.  Returns and advantages are computed on every slot as SB3
        does (a parked slot is ``done`` at every step, so nothing flows between it and a
        real episode); :meth:`get` then shuffles and batches the real transitions only.
        A VecEnv without ``stepped`` counts every step as real.
        """

        mask_source = None

        def reset(self) -> None:
            super().reset()
            self.valid = np.ones((self.buffer_size, self.n_envs), dtype=np.bool_)

        def add(self, *args, **kwargs) -> None:
            src = self.mask_source
            stepped = getattr(src, "stepped", None) if src is not None else None
            self.valid[self.pos] = True if stepped is None else stepped
            super().add(*args, **kwargs)

        def get(self, batch_size=None):
            assert self.full, ""
            valid = np.flatnonzero(self.valid.swapaxes(0, 1).reshape(-1))  # swap_and_flatten's order
            assert valid.size, "a rollout without a single real transition"
            indices = valid[np.random.permutation(valid.size)]
            if not self.generator_ready:
                for name in ("observations", "actions", "values", "log_probs", "advantages", "returns"):
                    self.__dict__[name] = self.swap_and_flatten(self.__dict__[name])
                self.generator_ready = True
            if batch_size is None:
                batch_size = valid.size
            for start in range(0, valid.size, batch_size):
                yield self._get_samples(indices[start : start + batch_size])

    class MaskedPPO(PPO):
        """stable-baselines3's PPO with :class:`MaskedRolloutBuffer`: parked robots' slots stay out of the loss.

        Everything else is SB3's PPO (``learn(total_timesteps, callback=...)``, ``save``,
        ``load``); ``total_timesteps`` counts slot-steps (N K per step), real or parked.
        """

        def __init__(self, *args, **kwargs):
            kwargs.setdefault("rollout_buffer_class", MaskedRolloutBuffer)
            super().__init__(*args, **kwargs)

        def collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps):
            rollout_buffer.mask_source = env
            try:
                return super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)
            finally:
                rollout_buffer.mask_source = None

    for c in (SB3MultiVecEnv, MaskedRolloutBuffer, MaskedPPO):
        c.__module__ = __name__
        c.__qualname__ = c.__name__
    _SB3 = {"SB3MultiVecEnv": SB3MultiVecEnv, "MaskedRolloutBuffer": MaskedRolloutBuffer, "MaskedPPO": MaskedPPO}
    return _SB3


_SB3 = None


def __getattr__(name):
    if name in ("SB3MultiVecEnv", "MaskedRolloutBuffer", "MaskedPPO"):
        return _sb3_classes()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
