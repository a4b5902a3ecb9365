"""Navigate on level families: a new certified world every episode, with Procgen's level splits.

:class:`NavigateLevelsEnv` is :class:`polyworld.envs.navigate.NavigateEnv` on the
levels of a family of :mod:`polyworld.sim.families`; :class:`NavigateLevelsVectorEnv`
serves ``gym.make_vec`` for it and equals ``num_envs`` single environments seeded
``seed + i`` bit for bit, level switches included.  :class:`LevelCache` keeps built
levels.
"""

from __future__ import annotations

import math
from collections import OrderedDict, namedtuple
from typing import NamedTuple

import numpy as np
from gymnasium.utils import EzPickle
from gymnasium.vector import AutoresetMode

from polyworld._numba import kernel
from polyworld._team import _claim_run
from polyworld.sim.families import FAMILIES, MAX_DOORS, SiteTables, door_table, draw_level_index, draw_task
from polyworld.sim.families import family as make_family
from polyworld.sim.world import _as_robot

from ._kernels import (  # fmt: skip
    O_CLEARANCE,
    S_GX,
    S_GY,
    S_TH,
    S_X,
    Buffers,
    Imaging,
    Scene,
    _navigate_reset,
    _navigate_step,
    _observe_image,
    _prefetch_row,
    _row,
)
from ._scene import build_scene
from .navigate import ARGUMENTS as _NAVIGATE_ARGUMENTS
from .navigate import SHAPING, NavigateEnv, _check_reset_seed, _choice
from .vector import (  # fmt: skip
    CLAIM_CHUNK,
    Episodes,
    NavigateVectorEnv,
    Results,
    Rules,
    _end_step,
    _info_row,
    _no_step,
    _set_task,
    _vector_reward,
)

__all__ = ["NavigateLevelsEnv", "NavigateLevelsVectorEnv", "LevelCache", "LEVEL_ARGUMENTS", "DEFAULT_CACHE_LEVELS"]

#: The level environment's own arguments (beside NavigateEnv's, less ``world``, ``world_seed``, ``task_set``).
LEVEL_ARGUMENTS = ("family", "num_levels", "start_level", "family_params", "cache_levels", "observe_waypoint")
#: Levels a cache keeps unless told (``cache_levels=None``): all of a bounded ``num_levels`` up to this many,
#: else this many (the arrays of a built default level take 28-36 KiB, :meth:`LevelCache.nbytes`: about 36 MiB
#: for a full cache; bench/levels.py measures them).
DEFAULT_CACHE_LEVELS = 1024
#: NavigateEnv arguments the level environments refuse (the family makes the world; tasks are drawn on sites).
_REFUSED = ("world", "world_seed", "task_set")

#: A built level: the family's Level, its task-draw tables and its scene build.
LevelEntry = namedtuple("LevelEntry", ["level", "tables", "build"])


class LevelCache:
    """Built levels of one family, robot and settings, least recently used first out.

    ``get(k)`` returns level ``k``'s :data:`LevelEntry`: the world and sites
    (:meth:`polyworld.sim.families.Family.level`), the task-draw tables
    (:class:`polyworld.sim.families.SiteTables`) and the scene build
    (:func:`polyworld.envs._scene.build_scene`), building it on a miss.  With
    ``capacity`` at least ``num_levels`` a bounded split builds each level once per
    process; an unbounded one (``num_levels = 0``) rarely meets a level twice, and the
    cache only bounds the memory.
    """

    def __init__(self, fam, robot, settings, capacity: int):
        self.family = fam
        self.robot = robot
        self.settings = settings
        self.capacity = int(capacity)
        self._entries: OrderedDict = OrderedDict()
        self.builds = 0

    def build(self, k: int) -> LevelEntry:
        """Level ``k`` built afresh (not cached); with door shaping or the waypoint observation its door table too."""
        lvl = self.family.level(self.robot, k)
        return LevelEntry(lvl, SiteTables(lvl), _level_scene(lvl, self.settings))

    def get(self, k: int) -> LevelEntry:
        e = self._entries.get(k)
        if e is not None:
            self._entries.move_to_end(k)
            return e
        e = self.build(k)
        self.builds += 1
        if self.capacity > 0:
            self._entries[k] = e
            if len(self._entries) > self.capacity:
                self._entries.popitem(last=False)
        return e

    def __len__(self) -> int:
        return len(self._entries)

    def nbytes(self) -> int:
        """Bytes of the cached levels' arrays: scene builds, task tables, the worlds' packed parts and grids."""
        total = 0
        for e in self._entries.values():
            total += _entry_nbytes(e)
        return total


def _entry_nbytes(e: LevelEntry) -> int:
    """Bytes of one built level's arrays (each array once)."""
    seen, total = set(), 0
    t = e.tables
    w = e.level.world
    arrays = list(e.build.scene) + list(e.build.imaging) + [t.sites, t.cum, t.holes, t.wbox, t.grid, t.gcells, t.buf]
    arrays += list(w.packed) + [v for P in w.all_obstacles for v in (P.vertices,)]
    for a in arrays:
        if isinstance(a, np.ndarray) and id(a) not in seen:
            seen.add(id(a))
            total += a.nbytes
    return total


def _level_scene(level, settings):
    """:func:`polyworld.envs._scene.build_scene` of a level's world, with its door table when ``settings`` need one."""
    return build_scene(level.world, settings, door_table(level.cells) if settings.needs_doors else None)


def _check_doors(name: str, value, fam) -> None:
    """Raise ValueError unless ``fam``'s levels have a door table for argument ``name`` (``value``) to use."""
    doors = fam.max_doors()
    if doors is None:
        raise ValueError(
            f"{name} (current value: {value!r}) needs a level's cells and doors, and {fam.name} levels have "
            f"none: {name}={value!r} is for mazes and rooms"
        )
    if doors > MAX_DOORS:
        raise ValueError(
            f"{name} (current value: {value!r}) needs a door table per level, and these levels have up to "
            f"{doors} doors, over MAX_DOORS = {MAX_DOORS}: use fewer cells or rooms"
        )


def _check_levels(num_levels, start_level):
    if isinstance(num_levels, bool) or not isinstance(num_levels, (int, np.integer)) or num_levels < 0:
        raise ValueError(f"num_levels (current value: {num_levels!r}) must be an integer >= 0 (0: unbounded)")
    if isinstance(start_level, bool) or not isinstance(start_level, (int, np.integer)) or start_level < 0:
        raise ValueError(f"start_level (current value: {start_level!r}) must be an integer >= 0")
    return int(num_levels), int(start_level)


class NavigateLevelsEnv(NavigateEnv):
    r"""Navigate on the levels of a family: a new certified world every episode (Procgen's semantics).

    ## Description

    :class:`polyworld.envs.navigate.NavigateEnv` (same actions, observations, rewards,
    episode end) on the worlds of a family of :mod:`polyworld.sim.families`: ``clutter``,
    ``mazes`` or ``rooms``.  Every reset draws a level ``k`` uniformly from
    ``[start_level, start_level + num_levels)`` (``num_levels = 0``: from
    ``[start_level, start_level + 2**62)``, unbounded), builds or fetches it
    (:class:`LevelCache`) and draws a task on it.  ``reset(options={"level": k})`` plays
    level ``k``; ``info["level"]`` names the level (at reset and every step) and
    ``env.unwrapped.world`` is its :class:`polyworld.sim.world.World`.  Training on
    ``start_level=0, num_levels=N`` and testing on ``start_level=10**6`` keeps the two
    splits apart: their levels' seeds differ (:func:`polyworld.sim.families.level_entropy`).

    ## Action Space

    NavigateEnv's (continuous ``Box(-1, 1, (3,))`` holonomic / ``(2,)`` unicycle, or
    discrete).

    ## Observation Space

    NavigateEnv's vector ``Box`` (the k nearest obstacles by GJK distance and direction,
    lidar rays if any), or with ``observation_mode="image+vector"`` its ``Dict`` of the
    egocentric image and that vector: ``NavigateMazesImage-v0`` and ``NavigateRoomsImage-v0``
    draw a 64 x 64 image of an 8 x 8 unit window, wide enough to show the way round a wall.
    With ``observe_waypoint=True`` (mazes and rooms) the vector ends with 3 more entries:
    the unit direction, in the robot's frame, of the next corner of the doors' path to the
    goal (:func:`polyworld.sim.families.door_waypoint`: the door by which the shortest path
    through the doors leaves the robot's cell, the goal in the goal's cell), in [-1, 1],
    and its distance over ``sensor_range``, capped at 1, in [0, 1].  It tells the policy
    the route, as a global planner tells a local one.

    ## Starting State

    The level index, then the task, are drawn from the environment's MRG32k3a stream
    (:mod:`polyworld.sim.tasks`; ``reset(seed=s)`` seeds it), so the same seed gives the
    same levels and tasks, here and in environment ``i`` of the vector environment
    reset with ``seed=s - i``.  The task: start and goal uniform over the level's
    sites (area-weighted), headings uniform, at a straight-line distance in
    ``[min_goal_distance, max_goal_distance]`` (:func:`polyworld.sim.families.draw_task`):
    collision-free by the exact contact test and reachable by the family's
    construction (:mod:`polyworld.sim.families`).  ``shortest_path_length()`` and
    ``expert_action()`` plan on the level with the lattice planner on first call
    (tens of milliseconds a level; never on the training path).

    ## Rewards

    NavigateEnv's.  The shaping distance is Euclidean (``shaping="auto"`` or
    ``"euclidean"``), or on mazes and rooms with ``shaping="geodesic"`` the shortest path
    through the level's doors (:func:`polyworld.sim.families.door_distance`: the path of
    a point that passes each door at its midpoint, from the level's cells and doors,
    a table of about ``8 P**2`` bytes for ``P`` doors built with the level, 5.7 KiB on
    the default mazes).  NavigateEnv's geodesic, over the robot's C-space lattice, would
    cost 30-40 MB and tens of milliseconds a world; the doors' ignores the robot's shape
    and heading.

    ## Episode End

    NavigateEnv's: termination at the goal (or at a collision with
    ``terminate_on_collision=True``), truncation at the registration's
    ``max_episode_steps``; ``info`` adds ``level``.

    ## Arguments

    NavigateEnv's (``world``, ``world_seed`` and ``task_set`` excepted), and

    | Parameter | Default | Description |
    |---|---|---|
    | `family` | `"clutter"` | `clutter`, `mazes` or `rooms` |
    | `num_levels` | `0` | levels of the split (0: unbounded) |
    | `start_level` | `0` | first level of the split |
    | `family_params` | `None` | the family's parameters (:mod:`polyworld.sim.families`), a dict |
    | `cache_levels` | `None` | built levels kept (`None`: `min(num_levels, 1024)`, 1024 when unbounded; 0: none) |
    | `observe_waypoint` | `False` | end the vector with the doors' next waypoint (mazes and rooms) |
    | `shaping` | `"auto"` | `auto` or `euclidean`: the straight line; `geodesic` (mazes and rooms): the doors' path |

    ```python
    >>> import gymnasium as gym, polyworld
    >>> env = gym.make("polyworld/NavigateMazes-v0", num_levels=8, start_level=0)
    >>> obs, info = env.reset(seed=0)
    >>> 0 <= info["level"] < 8, env.unwrapped.world.name == f"mazes[{info['level']}]"
    (True, True)
    >>> _, info = env.reset(options={"level": 5})
    >>> info["level"]
    5

    ```

    ## Version History

    * v0: Initial version.
    """

    def __init__(self, family: str = "clutter", num_levels: int = 0, start_level: int = 0, family_params=None,
                 cache_levels=None, observe_waypoint: bool = False, **kwargs):  # fmt: skip
        for name in _REFUSED:
            if name in kwargs:
                raise ValueError(
                    f"{name} (current value: {kwargs[name]!r}) is not an argument of the level environments: "
                    f"the family makes each level's world"
                )
        if family not in FAMILIES:
            raise ValueError(f"family (current value: {family!r}) must be one of {list(FAMILIES)}")
        if family_params is not None and not isinstance(family_params, dict):
            raise ValueError(f"family_params (current value: {family_params!r}) must be a dict or None")
        self.num_levels, self.start_level = _check_levels(num_levels, start_level)
        shaping = _choice("shaping", kwargs.get("shaping", "auto"), SHAPING)
        robot = kwargs.pop("robot", None) or "box"
        fam = make_family(family, **(family_params or {}))
        R = _as_robot(robot)
        fam.check(R)  # the robot's size against the family's passages: ValueError naming the value
        if not isinstance(observe_waypoint, (bool, np.bool_)):
            raise ValueError(f"observe_waypoint (current value: {observe_waypoint!r}) must be True or False")
        if shaping == "geodesic":
            _check_doors("shaping", shaping, fam)
        if observe_waypoint:
            _check_doors("observe_waypoint", observe_waypoint, fam)
        self._door_shaping = shaping == "geodesic"
        self.observe_waypoint = bool(observe_waypoint)
        kwargs["shaping"] = "euclidean"  # NavigateEnv's lattice fields stay off: the door table replaces them
        if cache_levels is None:
            cap = min(self.num_levels, DEFAULT_CACHE_LEVELS) if self.num_levels else DEFAULT_CACHE_LEVELS
        elif isinstance(cache_levels, bool) or not isinstance(cache_levels, (int, np.integer)) or cache_levels < 0:
            raise ValueError(f"cache_levels (current value: {cache_levels!r}) must be an integer >= 0 or None")
        else:
            cap = int(cache_levels)
        self._first = fam.level(R, self.start_level)
        super().__init__(world=self._first.world, **kwargs)
        kwargs["shaping"] = self.shaping = "geodesic" if self._door_shaping else "euclidean"
        EzPickle.__init__(self, family=family, num_levels=num_levels, start_level=start_level,
                          family_params=family_params, cache_levels=cache_levels, observe_waypoint=observe_waypoint,
                          robot=robot, **kwargs)  # fmt: skip
        self.family = fam
        self._levels = LevelCache(fam, R, self._scene_settings(), cap)
        self.level = -1

    # ------------------------------------------------------------------ levels
    def _load_level(self, k: int):
        """Make level ``k`` the current world: its scene build and task tables (:class:`LevelCache`)."""
        e = self._levels.get(k)
        self._entry = e
        self.level = k
        if e.level.world is not self.world:
            self.world = e.level.world
            self._use_scene(e.build)
            self._bind_buffers()
            self._planner = None
            self._path = None
            if self._renderer is not None:
                self._renderer.close()
                self._renderer = None

    def _scene_settings(self):
        return super()._scene_settings()._replace(door_shaping=self._door_shaping, observe_waypoint=self.observe_waypoint)

    def _build_scene(self):
        return _level_scene(self._first, self._scene_settings())

    def _check_level_option(self, k):
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
            raise ValueError(f"level (current value: {k!r}) must be an integer >= 0")
        return int(k)

    @property
    def task_tables(self):
        raise AttributeError("level environments draw tasks on the level's sites: they have no task tables")

    def _fallback_for(self, lo, hi):
        return None  # every level draws at any distance when none fits (polyworld.sim.families.draw_task)

    def reset(self, *, seed=None, options=None):
        """Start an episode on a drawn level (or ``options["level"]``), on a drawn task (or ``"start"`` / ``"goal"``)."""
        start = goal = level = None
        if options is not None:
            if not isinstance(options, dict):
                raise ValueError(f"options (current value: {options!r}) must be a dict or None")
            extra = sorted(set(options) - {"start", "goal", "level"})
            if extra:
                raise ValueError(f"reset options {extra} are unknown: the choices are ['goal', 'level', 'start']")
            if options.get("level") is not None:
                level = self._check_level_option(options["level"])
            start = None if options.get("start") is None else self._check_start(options["start"])
            goal = None if options.get("goal") is None else self._check_goal(options["goal"])
        _check_reset_seed(seed)
        self._seed_stream(seed)
        if level is None:
            level = draw_level_index(self._stream, self.start_level, self.num_levels)
        self._load_level(level)
        lo, hi = self._distance_bounds()
        task = draw_task(self._entry.tables, self._stream, lo, hi)
        length = math.nan
        if start is not None or goal is not None:  # a task of the caller's (or half of one) on this level: plan it
            if start is not None and self._touches(start):
                raise ValueError(
                    f"start (current value: {tuple(float(v) for v in start)}) puts the robot in contact with an obstacle"
                )
            start = task[:3] if start is None else start
            goal = self._goal_heading(task[3:] if goal is None else goal, start)
            length = self._plan_length(start, goal)
        else:
            start, goal = task[:3], task[3:]
        return self._start_episode(start, goal, -1, length)  # Euclidean shaping: no field row

    def _info(self) -> dict:
        info = super()._info()
        info["level"] = self.level
        return info


#: The level environment's argument names: its own, then NavigateEnv's that it accepts.
ARGUMENTS = LEVEL_ARGUMENTS + tuple(n for n in _NAVIGATE_ARGUMENTS if n not in _REFUSED)


# ------------------------------------------------------------------------------ the vector environment
class LevelBase(NamedTuple):
    """What the environments of a level vector environment share (the robot, the settings' integers)."""

    dynamics: int
    k_nearest: int
    goal_conditioned: bool
    geodesic: bool
    field_n_theta: int
    R: np.ndarray
    roff: np.ndarray
    fields: np.ndarray
    lidar_angles: np.ndarray
    #: the robot's half-planes and bounds of the image (:class:`polyworld.envs._kernels.Imaging`)
    RH: np.ndarray
    rbounds: np.ndarray


class LevelBank(NamedTuple):
    """Each environment's world arrays, one row per environment at a common capacity (the rows' tails unused).

    Row ``i`` of a field holds environment ``i``'s :class:`polyworld.envs._kernels.Scene`
    (or :class:`Imaging`) array of that name, from its start; ``nwoff[i]`` is the length
    of its part offsets, the only array whose length the kernels read.
    """

    params: np.ndarray
    W: np.ndarray
    woff: np.ndarray
    nwoff: np.ndarray
    owner: np.ndarray
    part_bounds: np.ndarray
    grid: np.ndarray
    grid_cells: np.ndarray
    lidar_grid: np.ndarray
    lidar_cells: np.ndarray
    H: np.ndarray
    parts: np.ndarray
    doors: np.ndarray


#: The bank's fields and where a scene build keeps each: (field, bundle, name in it).
_BANK_SOURCES = (
    ("params", "scene", "params"), ("W", "scene", "W"), ("woff", "scene", "woff"), ("owner", "scene", "owner"),
    ("part_bounds", "scene", "part_bounds"), ("grid", "scene", "grid"), ("grid_cells", "scene", "grid_cells"),
    ("lidar_grid", "scene", "lidar_grid"), ("lidar_cells", "scene", "lidar_cells"), ("H", "imaging", "H"),
    ("doors", "scene", "doors"),
)  # fmt: skip


@kernel(inline=True, numpy_errors=True, allocates=False)
def _scene_of(base, bank, i):
    """Environment ``i``'s :class:`Scene`: views of its bank rows and the shared arrays (no copy)."""
    return Scene(
        params=bank.params[i], dynamics=base.dynamics, k_nearest=base.k_nearest, goal_conditioned=base.goal_conditioned,
        geodesic=base.geodesic, field_n_theta=base.field_n_theta, R=base.R, roff=base.roff, W=bank.W[i],
        woff=bank.woff[i, : bank.nwoff[i]], owner=bank.owner[i], part_bounds=bank.part_bounds[i], grid=bank.grid[i],
        grid_cells=bank.grid_cells[i], fields=base.fields, lidar_angles=base.lidar_angles,
        lidar_grid=bank.lidar_grid[i], lidar_cells=bank.lidar_cells[i], doors=bank.doors[i],
    )  # fmt: skip


@kernel(inline=True, numpy_errors=True, allocates=False)
def _levels_step_one(i, A, buffers, base, bank, episodes, rules, results):
    """Step environment ``i`` on its own world (:func:`polyworld.envs.vector._step_one` without the reset).

    ``pending[i]`` (NEXT_STEP: Python reset it on its new level before this call):
    reward 0, no flags, and it is no longer pending.  Otherwise the single environment's
    step kernel on the environment's scene (:func:`_scene_of`); an episode that ends is
    marked pending (SAME_STEP: its final rows kept, and Python resets it after the call).
    """
    bufs = Buffers(*buffers)
    ep = Episodes(*episodes)
    rl = Rules(*rules)
    res = Results(*results)
    _prefetch_row(bufs, i + 1)
    res.ended[i] = False
    if ep.pending[i]:
        ep.pending[i] = False
        _no_step(i, res)
        return
    env = _row(bufs, i)
    b = LevelBase(*base)
    scn = _scene_of(b, LevelBank(*bank), i)
    _navigate_step(A[i], env, scn)
    if _end_step(i, env, _vector_reward(env.out, scn), ep, rl, res):
        ep.pending[i] = True


@kernel(numpy_errors=True, allocates=False, nogil=True)
def _levels_step(counter, A, buffers, base, bank, episodes, rules, results):
    """Step every environment on its own world, in the runs this thread claims (:mod:`polyworld._team`)."""
    n = A.shape[0]
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_CHUNK)
        if lo >= hi:
            return
        for i in range(lo, hi):
            _levels_step_one(i, A, buffers, base, bank, episodes, rules, results)
            _info_row(i, buffers, episodes, results)


@kernel(numpy_errors=True, allocates=False)
def _levels_reset(idx, buffers, base, bank, episodes, results):
    """Start the episodes of environments ``idx`` on the tasks in ``drawn`` (their levels already in the bank).

    :func:`polyworld.envs.vector._reset_one` with the task drawn by Python
    (:func:`polyworld.sim.families.draw_task`), then their infos' rows.
    """
    bufs = Buffers(*buffers)
    ep = Episodes(*episodes)
    b = LevelBase(*base)
    bk = LevelBank(*bank)
    for q in range(idx.shape[0]):
        i = idx[q]
        env = _row(bufs, i)
        _set_task(env.state, ep.drawn[i], -1.0)  # Euclidean shaping: no field row
        _navigate_reset(env, _scene_of(b, bk, i))
        ep.steps[i] = 0
        _info_row(i, buffers, episodes, results)


@kernel(numpy_errors=True, allocates=False, nogil=True)
def _levels_images(counter, states, images, spans, base, bank, only):
    """The image of ``states[i]`` into ``images[i]`` for every environment (``only`` empty) or those where ``only[i]``,
    each on its own world (:func:`polyworld.envs._kernels._observe_image`)."""
    n = states.shape[0]
    b = LevelBase(*base)
    bk = LevelBank(*bank)
    while True:
        lo, hi = _claim_run(counter, n, CLAIM_CHUNK)
        if lo >= hi:
            return
        for i in range(lo, hi):
            if only.shape[0] > 0 and not only[i]:
                continue
            im = Imaging(params=bk.params[i], H=bk.H[i], woff=bk.woff[i, : bk.nwoff[i]], part_bounds=bk.part_bounds[i],
                         parts=bk.parts[i], RH=b.RH, roff=b.roff, rbounds=b.rbounds)  # fmt: skip
            _observe_image(states[i], images[i], spans[i], im)


class NavigateLevelsVectorEnv(NavigateVectorEnv):
    r"""``num_envs`` :class:`NavigateLevelsEnv` stepped together, each on its own level.

    ``gym.make_vec(id, num_envs=N, num_levels=..., start_level=..., ...)`` of a level
    family ID.  Each environment draws its own levels; an episode that ends switches
    its environment to a newly drawn level: Python fetches the level from the shared
    :class:`LevelCache` (building it on a miss), writes its arrays into the
    environment's row of the bank (:class:`LevelBank`, one row of every per-world
    array per environment; grown when a level needs more room) and draws the task; the
    step kernel then steps every environment on its own row, with the single
    environment's kernels.  Environment ``i`` of a reset with ``seed=s`` follows
    ``NavigateLevelsEnv`` reset with ``seed=s + i`` bit for bit, level switches
    included, in both autoreset modes.

    Infos are those of :class:`polyworld.envs.vector.NavigateVectorEnv` plus
    ``"level"`` (each environment's current level; in ``final_info`` the level that
    ended).  ``worlds`` lists the current worlds, ``levels`` their indices; ``world``
    is environment 0's.  The arguments are NavigateVectorEnv's and NavigateLevelsEnv's
    (``seed_stride`` included).
    """

    _template_class = NavigateLevelsEnv

    def _init_envs(self, tpl) -> None:
        """The level cache, the bank of level rows, buffers and kernel arguments (the template's task tables are not
        built: every level has its own)."""
        self._cache_levels = tpl._levels
        self._pool = None
        self._tables = None
        self._lengths = np.zeros(0)
        N = self.num_envs
        first = self._cache_levels.get(tpl.start_level)
        bld = first.build
        sc, im = bld.scene, bld.imaging
        self._base = tuple(LevelBase(
            dynamics=sc.dynamics, k_nearest=sc.k_nearest, goal_conditioned=sc.goal_conditioned, geodesic=sc.geodesic,
            field_n_theta=sc.field_n_theta, R=sc.R, roff=sc.roff, fields=sc.fields, lidar_angles=sc.lidar_angles,
            RH=im.RH, rbounds=im.rbounds,
        ))  # fmt: skip
        self._bank = {}
        for field, bundle, name in _BANK_SOURCES:
            a = getattr(bld.scene if bundle == "scene" else bld.imaging, name)
            self._bank[field] = np.zeros((N,) + a.shape, dtype=a.dtype)
        self._bank["nwoff"] = np.zeros(N, dtype=np.int64)
        self._bank["parts"] = np.zeros(N, dtype=np.int64)
        self._entries = [first] * N
        self._level_of = np.full(N, tpl.start_level, dtype=np.int64)
        self._final_level = np.zeros(N, dtype=np.int64)

        # ---- buffers (NavigateVectorEnv's, the pair cache at the largest slots of any level so far)
        self._episodes = self._init_buffers(tpl, task=-1)
        self._nr = tpl._roff.shape[0] - 1
        self._slots = bld.slots
        self._pair_cache = np.zeros((N, self._nr * self._slots, 7))
        self._near = np.zeros((N, self._slots + 1), dtype=np.int64)
        self._RWs = np.zeros((N,) + tpl._RW.shape)
        for i in range(N):
            self._write_row(i, first)
        self._kernel_args = (self._buffers_tuple(), self._bank_tuple(), self._episodes, None)
        self._none = np.zeros(0, dtype=np.bool_)

    # ------------------------------------------------------------------ the bank
    def _buffers_tuple(self):
        return tuple(Buffers(state=self._states, cache=self._pair_cache, RW=self._RWs, near=self._near, obs=self._obs,
                             goal_out=self._goal_out, out=self._outs))  # fmt: skip

    def _bank_tuple(self):
        return tuple(LevelBank(**self._bank))

    def _write_row(self, i: int, e: LevelEntry) -> bool:
        """Put level entry ``e``'s arrays into row ``i`` of the bank; True when a field or the pair cache grew."""
        grew = False
        b = e.build
        for field, bundle, name in _BANK_SOURCES:
            a = getattr(b.scene if bundle == "scene" else b.imaging, name)
            dst = self._bank[field]
            if a.shape[0] > dst.shape[1]:  # grow every row of this field (half again, or to fit)
                cap = max(a.shape[0], dst.shape[1] + dst.shape[1] // 2)
                new = np.zeros((dst.shape[0], cap) + dst.shape[2:], dtype=dst.dtype)
                new[:, : dst.shape[1]] = dst
                self._bank[field] = dst = new
                grew = True
            dst[i, : a.shape[0]] = a
        self._bank["nwoff"][i] = b.scene.woff.shape[0]
        self._bank["parts"][i] = b.imaging.parts
        if b.slots > self._slots:  # more slots: the same pairs at their slots in a larger cache
            N, M0, M1 = self.num_envs, self._slots, b.slots
            cache = np.zeros((N, self._nr * M1, 7))
            cache.reshape(N, self._nr, M1, 7)[:, :, :M0] = self._pair_cache.reshape(N, self._nr, M0, 7)
            near = np.zeros((N, M1 + 1), dtype=np.int64)
            near[:, : M0 + 1] = self._near
            self._pair_cache, self._near, self._slots = cache, near, M1
            grew = True
        self._entries[i] = e
        return grew

    def _switch(self, idx, levels=None) -> None:
        """Draw (or take from ``levels``) each environment of ``idx`` a level and a task: bank rows and ``drawn``."""
        tpl = self._template
        lo, hi = tpl._distance_bounds()
        grew = False
        for q, i in enumerate(idx.tolist()):
            S = self._rng[i]
            k = draw_level_index(S, tpl.start_level, tpl.num_levels) if levels is None else int(levels[q])
            e = self._cache_levels.get(k)
            if e is not self._entries[i] or self._level_of[i] != k:
                grew |= self._write_row(i, e)
            self._level_of[i] = k
            self._drawn[i] = draw_task(e.tables, S, lo, hi)
        if grew:
            self._kernel_args = (self._buffers_tuple(), self._bank_tuple(), self._episodes, None)

    def _reset_rows(self, idx) -> None:
        """Run the reset kernel on environments ``idx`` (their levels and tasks already set)."""
        b, bank, ep, _ = self._kernel_args
        _levels_reset(np.ascontiguousarray(idx, dtype=np.int64), b, self._base, bank, ep, self._results)

    # ------------------------------------------------------------------ properties
    @property
    def worlds(self) -> list:
        """Each environment's current :class:`polyworld.sim.world.World`."""
        return [e.level.world for e in self._entries]

    @property
    def world(self):
        """Environment 0's current world (:attr:`worlds` has them all)."""
        return self._entries[0].level.world

    @property
    def levels(self) -> np.ndarray:
        """Each environment's current level index, a copy."""
        return self._level_of.copy()

    @property
    def level_cache(self) -> LevelCache:
        """The :class:`LevelCache` the environments share."""
        return self._cache_levels

    @property
    def task_tables(self):
        raise AttributeError("level environments draw tasks on the level's sites: they have no task tables")

    def _set_task_bounds(self):
        pass  # the bounds are read from the template at every draw

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed=None, options=None):
        """Reset the environments: a drawn level and task each, first observations.

        ``seed`` as for NavigateVectorEnv; ``options``: None, or a dict with ``"reset_mask"``
        (bool array) and / or ``"level"`` (an int, or ``num_envs`` ints: the levels to play).
        """
        mask = self._reset_mask(options, ("reset_mask", "level"))
        levels = None
        if options is not None and options.get("level") is not None:
            lv = np.asarray(options["level"])
            if lv.shape not in ((), (self.num_envs,)) or not np.issubdtype(lv.dtype, np.integer) or (lv < 0).any():
                raise ValueError(f"level (current value: {options['level']!r}) must be an integer >= 0 or {self.num_envs} of them")
            levels = np.broadcast_to(lv, (self.num_envs,))[mask]
        self._seed_streams(seed, mask)
        self._renew_outputs(keep=not mask.all())
        idx = np.flatnonzero(mask)
        self._switch(idx, levels)
        self._reset_rows(idx)
        self._pending[idx] = False
        self._needs_reset = False
        self._ended[:] = False
        self._draw_images()
        return self._observations(self._obs, self._goal_out, self._image, copy=False), self._infos()

    def _run_step(self, rules):
        """Step every environment on its own world, switching the levels of the episodes that end."""
        same = self.autoreset_mode is AutoresetMode.SAME_STEP
        if not same:
            idx = np.flatnonzero(self._pending)
            if idx.size:  # NEXT_STEP: they ended at the previous step; the step kernel reports their reset
                self._switch(idx)
                self._reset_rows(idx)
        self._launch(_levels_step, self._A, self._kernel_args[0], self._base, self._kernel_args[1], self._episodes,
                     rules, self._results)  # fmt: skip
        if same:
            idx = np.flatnonzero(self._ended)
            if idx.size:
                self._final_level[idx] = self._level_of[idx]
                if self._images:  # the final frames on the worlds they ended in
                    self._launch(_levels_images, self._final_state, self._final_image, self._spans, self._base,
                                 self._kernel_args[1], self._ended)  # fmt: skip
                self._switch(idx)
                self._reset_rows(idx)
                self._pending[idx] = False
        else:
            self._final_level[:] = self._level_of

    def _draw_images(self):
        if self._images:
            self._launch(_levels_images, self._states, self._image, self._spans, self._base, self._kernel_args[1],
                         self._none)  # fmt: skip

    def _infos(self, stepped: bool = False) -> dict:
        infos = super()._infos(stepped)
        if self.full_info:
            infos["level"] = self._level_of.copy()
            infos["_level"] = self._all
        if self.autoreset_mode is AutoresetMode.SAME_STEP:
            infos["final_info"]["level"] = self._final_level.copy()
            infos["final_info"]["_level"] = infos["_final_obs"]
        return infos

    def _final_info_row(self, i: int, d: dict) -> dict:
        d = super()._final_info_row(i, d)
        d["level"] = int(self._final_level[i])
        return d

    def _frames(self) -> list:
        from polyworld.view.render import Renderer

        frames = []
        for i in range(min(self.render_envs, self.num_envs)):  # drawing only: a handful of environments
            st = self._states[i]
            r = Renderer(self._entries[i].level.world, size=(300, 300), render_mode="rgb_array")
            hud = {"env": i, "level": int(self._level_of[i]), "clearance": float(self._outs[i, O_CLEARANCE])}
            frames.append(r.draw(st[S_X : S_TH + 1].copy(), goal=st[S_GX : S_GY + 1].copy(), hud=hud))
            r.close()
        return frames
