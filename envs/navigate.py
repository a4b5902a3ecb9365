"""The Navigate environments: a polygon robot drives to a goal among polygon obstacles.

One environment class, :class:`NavigateEnv`, configured by its arguments; the
registered IDs of :mod:`polyworld._registration` are presets of it.  A step is one
numba kernel call (:mod:`polyworld.envs._kernels`) over the environment's arrays,
so that the batched vector environment can call the very same kernel for each of
its environments.
"""

from __future__ import annotations

import inspect
import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from polyworld._checks import count, nonneg, positive
from polyworld._numba import bound, kernel
from polyworld.constants import CONTACT_SKIN, EXPERT_HEADING_TOL, EXPERT_POSITION_TOL, TOUCH_BAND
from polyworld.geometry.se2 import wrap_angle
from polyworld.sim.motion import ACTION_DIM, DISCRETE_ACTIONS, DYNAMICS, _displacement, _move, _pair_distances, _place, _wrap_angle
from polyworld.sim.tasks import TASK_SETS, _draw_index, stream_state

from ._kernels import (  # fmt: skip
    N_CHANNELS,
    N_OUT,
    N_POSE,
    N_STATE,
    N_WAYPOINT,
    O_CLEARANCE,
    O_COLLIDED,
    O_COST,
    O_GOAL_DIST,
    O_REWARD,
    O_SUCCESS,
    P_FH,
    P_FLANDMARKS,
    P_FQ,
    P_FX0,
    P_FY0,
    P_GOAL_SCALE,
    S_FROW,
    S_GX,
    S_GY,
    S_PATH,
    S_TH,
    S_X,
    S_Y,
    Buffers,
    _navigate_reset_plain,
    _navigate_step_checked,
    _observe_image,
    _sense_cutoff,
)
from ._scene import SceneSettings, build_scene

__all__ = [
    "NavigateEnv", "NavigateGoalEnv", "ArgumentError", "ARGUMENTS", "DISCRETE_ACTIONS", "SHAPING", "ACTION_TYPES",
    "OBSERVATION_MODES", "IMAGE_CHANNELS", "IMAGE_SIZE_RANGE",
]  # fmt: skip

#: Reward-shaping potentials: "auto" picks "geodesic" for layouts with walls in the way.
SHAPING = ("auto", "euclidean", "geodesic")
#: Layouts where "auto" shaping is geodesic (walls between start and goal).
_GEODESIC_LAYOUTS = ("corridor", "maze", "piano")
ACTION_TYPES = ("continuous", "discrete")
#: Observation modes: the vector Box, the egocentric image, or both in a Dict.
OBSERVATION_MODES = ("vector", "image", "image+vector")
#: The image's channels, in order (channels last).
IMAGE_CHANNELS = ("obstacles", "goal", "robot")
#: Least and largest image side in pixels (8: the smallest grid that still shows a
#: footprint; 512: 768 KiB a frame, beyond any CNN observation in use).
IMAGE_SIZE_RANGE = (8, 512)

@kernel(allocates=False)
def _load_action(raw, out):
    """``out[i] = raw[i]`` as float64: exact for every real dtype, as the step kernel's own ``float(raw[i])``."""
    for i in range(out.shape[0]):
        out[i] = raw[i]


def _planner_for(world, resolution, n_theta, dynamics="holonomic"):
    from polyworld.sim.planning import get_planner

    return get_planner(world, resolution=resolution, n_theta=n_theta, dynamics=dynamics)


class ArgumentError(TypeError, ValueError):
    """An argument NavigateEnv does not know (a TypeError like Python's, and a ValueError)."""


def _choice(name, value, choices):
    if value not in choices:
        raise ValueError(f"{name} (current value: {value!r}) must be one of {list(choices)}")
    return value


def _goal_distances(min_goal_distance, max_goal_distance) -> tuple:
    """``(min, max)`` straight-line start-goal distances of drawn tasks, checked (``max`` None: no cap)."""
    lo = nonneg(min_goal_distance, "min_goal_distance")
    if max_goal_distance is None:
        return lo, None
    hi = positive(max_goal_distance, "max_goal_distance")
    if hi < lo:
        raise ValueError(
            f"max_goal_distance (current value: {max_goal_distance!r}) must be at least min_goal_distance ({min_goal_distance!r})"
        )
    return lo, hi



def _check_reset_seed(seed) -> None:
    """A reset's ``seed``: None or an integer >= 0 (ValueError naming it otherwise)."""
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise ValueError(f"seed (current value: {seed!r}) must be an integer >= 0 or None")

class NavigateEnv(gym.Env, EzPickle):
    r"""A polygon robot drives to a goal among polygon obstacles.

    ## Description

    A robot polygon (convex or not) moves in SE(2), pose ``q = (x, y, theta)``, inside
    a walled world of polygon obstacles, about 10 x 10 units.  Each episode it must
    bring its reference point within ``success_radius`` of a goal position (the goal
    heading does not count).  Collisions are decided by polyworld's own geometry: the
    motion of every step is swept continuously by conservative advancement on GJK
    distances (:mod:`polyworld.sim.motion`), so the robot stops at first contact, never
    tunnels through a wall however thin, and never ends a step overlapping an
    obstacle; the final pose is verified with the contact test (seed F.2).
    Observations and the reward shaping come from GJK distances (seed F.5).

    ## Action Space

    ``action_type="continuous"``: a ``Box(-1, 1)`` of float32, scaled to a body-frame
    velocity held for ``dt``; values outside the box are clipped, NaN or infinite
    values raise ``ValueError``.

    | dynamics    | shape | entries                                                    |
    |-------------|-------|------------------------------------------------------------|
    | holonomic   | (3,)  | forward ``v_x / max_speed``, left ``v_y / max_speed``, turn ``w / max_turn_rate`` |
    | unicycle    | (2,)  | forward ``v / max_speed``, turn ``w / max_turn_rate``      |

    ``action_type="discrete"``: ``Discrete(9)`` (holonomic) or ``Discrete(7)``
    (unicycle), mapped to the continuous actions of :data:`DISCRETE_ACTIONS`: stop,
    forward, backward, [strafe left, strafe right,] rotate left, rotate right, forward +
    rotate left, forward + rotate right.

    ## Observation Space

    A float32 ``Box`` of ``5 + 3 + 3 k + n`` entries (``k = k_nearest``,
    ``n = lidar_rays``; 4 more with ``observe_pose=True``), all inside finite bounds:

    | Num           | Observation                                                     | Min | Max |
    |---------------|-----------------------------------------------------------------|-----|-----|
    | 0, 1          | goal position in the robot's frame, divided by ``D`` (the world's diagonal plus twice the robot radius) | -1 | 1 |
    | 2, 3          | heading error: (cos, sin) of the bearing of the goal in the robot's frame (1, 0 when facing it) | -1 | 1 |
    | 4             | distance to the goal divided by ``sensor_range``, capped at 1 (fine-grained near the goal) | 0 | 1 |
    | 5, 6, 7       | body-frame velocity of the last step ``v_x / max_speed``, ``v_y / max_speed``, ``w / max_turn_rate`` (0 after a collision; ``v_y = 0`` for the unicycle) | -1 | 1 |
    | 8 + 3 i       | GJK distance to the i-th nearest obstacle (walls count) within ``sensor_range``, divided by ``sensor_range`` (1 when fewer than k obstacles are within ``sensor_range``: "not sensed") | 0 | 1 |
    | 9 + 3 i, 10 + 3 i | unit direction, robot frame, from the robot's closest point to that obstacle's closest point (0, 0 when not sensed) | -1 | 1 |
    | 8 + 3 k + j   | exact lidar: range of ray j (angle ``2 pi j / n`` from the heading, from the reference point) divided by ``lidar_range``, capped at 1 | 0 | 1 |
    | 8 + 3 k + n, + 1 | ``observe_pose=True`` only: the reference point's ``x, y`` in the world's bounds ``(x_min, y_min, x_max, y_max)`` mapped onto [-1, 1], ``(x - (x_min + x_max) / 2) / ((x_max - x_min) / 2)`` and likewise ``y`` (clipped to [-1, 1]) | -1 | 1 |
    | 8 + 3 k + n + 2, + 3 | ``observe_pose=True`` only: ``cos theta, sin theta`` of the heading in the world frame | -1 | 1 |

    The pose (``observe_pose=True``, the ``-v1`` corridor and maze) is what the
    fixed-maze benchmarks observe (Gymnasium-Robotics' PointMaze and AntMaze): on a
    fixed world it tells a memoryless policy which way leads round a wall, which the
    local entries above cannot.  The heading comes as its cosine and sine, not as a
    normalized angle: an angle in [-1, 1] jumps from one end to the other as the robot
    turns through ``pi``, the pair is continuous in the pose.

    Obstacles farther than ``sensor_range`` (exact GJK distance) are not sensed: they
    fill the slots after the sensed ones as ``(1, 0, 0)``.  The sensed ones come
    first, nearest first (ties: lower obstacle index first), so the k entries are
    the k nearest obstacles whenever those are within ``sensor_range``.  Sensing
    only what is near lets the step skip the GJK calls of far obstacles (a
    bounding-circle and bounding-box broad phase, :func:`polyworld.sim.motion.part_bounds`,
    over the parts a uniform grid built once per world lists near the robot,
    :mod:`polyworld.geometry.grid`): a step costs about the same in a world of 12 obstacles
    or of 3,000 (``bench/scale.py``).

    ### Image observations

    ``observation_mode="image"`` makes the observation an egocentric top-down image
    instead: a uint8 ``Box(0, 255, (n, n, 3))``, channels last (stable-baselines3's
    ``VecTransposeImage`` makes it channels-first for ``CnnPolicy``), ``n =
    image_size`` (default 64), rasterized exactly from the world's polygons in numba
    (:mod:`polyworld.geometry.raster`) at every reset and step.  ``observation_mode="image+vector"``
    gives a ``Dict`` of both, ``{"image": ..., "vector": the Box above}``, for
    ``MultiInputPolicy``.  :meth:`observe_image` draws the image at any pose.

    | Channel | Content | Values |
    |---------|---------|--------|
    | 0 obstacles | the obstacles, and everything outside the world's bounds (the walls and beyond) | 0, 255 |
    | 1 goal | the disk of radius ``success_radius`` about the goal; when the goal's centre lies outside the window, also a disk of that radius (128) centred where the segment from the robot to the goal leaves the window: the goal's direction, on the border | 0, 128, 255 |
    | 2 robot | the robot's footprint | 0, 255 |

    | Frame and scale | |
    |---|---|
    | window | a square of side ``image_extent`` world units (default ``2 sensor_range`` = 4 units), centred on the robot's reference point and turned with it |
    | orientation | the heading points up: row 0 is farthest ahead, column 0 farthest to the robot's left (the image is the robot-frame view from above, x forward = up, y left = left) |
    | pixel | ``p = image_extent / n`` units; pixel ``(r, k)`` has its centre at ``u = h - (r + 1/2) p`` ahead and ``v = h - (k + 1/2) p`` to the left, ``h = image_extent / 2`` |
    | rule | a pixel is set when its centre lies in the closed shape (the boundary counts; within ``REL_EPS`` times the world's coordinate scale), tested against the exact convex parts: nothing is antialiased or approximated |

    A frame costs about 6 us single-threaded at 64 x 64 on ``Navigate-v0``'s world
    (``bench/envs.py``), drawn by a kernel of its own after the step's
    (:func:`polyworld.envs._kernels._observe_image`); the vector observation is
    computed as well (``info`` and the reward use its distances), so every trajectory
    equals the vector mode's.  Not served with ``goal_conditioned=True``.

    With ``goal_conditioned=True`` the observation is a ``Dict`` for hindsight
    experience replay: ``"observation"`` is the table above with entries 0-4 replaced
    by ``(cos theta, sin theta)`` (nothing goal-dependent; 2 + 3 + 3 k + n entries), ``"achieved_goal"`` the
    robot's position ``(x, y)`` and ``"desired_goal"`` the goal's, in world units,
    bounded by the world's bounds widened by the robot radius.

    ## Rewards

    With ``d`` the distance to the goal and ``c`` the GJK clearance to the nearest
    obstacle, each step earns

    ``gamma * Phi(s') - Phi(s)`` with ``Phi = -progress_weight * d`` (potential-based
    shaping, Ng, Harada & Russell 1999; ``Phi = 0`` on success),
    ``- clearance_weight * max(0, clearance_margin - c) / clearance_margin``,
    ``- collision_penalty`` when the robot hit something this step,
    ``+ success_bonus`` on success and ``- time_penalty``.

    ``d`` is the Euclidean distance to the goal, except with ``shaping="geodesic"``
    (the default of the corridor, maze and piano layouts): then ``d`` is the geodesic
    cost from the robot's pose to the goal's *cell* on the task lattice
    (:data:`polyworld.sim.tasks.TASK_RESOLUTION` = 0.25 units, 8 headings): the least
    ``(x, y)`` length plus 0.05 per radian turned of certified lattice motions to any
    free node of the ``0.25 x 0.25`` cell holding the goal, interpolated trilinearly
    between lattice nodes (:func:`polyworld.sim.tasks._field_lookup_q`) and stored to
    within 0.001 units.  The fields of every cell are computed once per world (30-40 MB
    of uint16; :class:`polyworld.sim.tasks.TaskTables`), so any goal has
    one and none is capped.  On a world too large for them (beyond
    :data:`polyworld.sim.tasks.FIELD_MAX_BYTES`, about 15 x 15 units) ``d`` is instead the
    landmarks' lower bound on that cost (16 fields, linear in the area:
    :func:`polyworld.sim.tasks._landmark_bound`).  It differs from the geodesic to the goal point by at most
    about the cell's size (0.25 units); inside cells the lattice counts blocked the
    last finite value stands in.  A goal in a cell with no free node (possible only
    for ``reset`` options or the task set) gets Euclidean shaping for that episode.

    Goal-conditioned variants use the sparse reward of hindsight experience replay
    (Andrychowicz et al. 2017), computed by the vectorized :meth:`compute_reward`:
    ``-1`` until the goal is reached, ``0`` on success, minus ``collision_penalty`` at a
    collision.

    ## Starting State

    Every reset draws a fresh task (:mod:`polyworld.sim.tasks`, in microseconds): the start
    pose is uniform over the free nodes of a coarse lattice of the configuration space
    (0.25 units, 8 headings, coarsened on worlds too large for it,
    :func:`polyworld.sim.planning.lattice_resolution`; free: clearance above the planner's margin) plus a
    continuous offset within the node's cell, and the goal pose is drawn the same way
    among the nodes of the start's connected component, at a straight-line distance in
    ``[min_goal_distance, max_goal_distance]`` (rejection sampling).  Both poses pass
    the exact contact test (seed F.2) and are joined to their nodes by certified
    motions, so every task is collision-free and feasible; the distribution is
    continuous over the free space, never a pool.  The draw uses the environment's
    MRG32k3a task stream, seeded by ``reset(seed=s)`` (``seed=None`` first time: from
    ``self.np_random``'s entropy).  The same seed gives the same tasks, here and in
    environment ``i`` of the vector environment reset with ``seed=s - i``.  The world
    itself is fixed per environment (``world_seed``).

    ``task_set="benchmark"`` draws instead from a fixed, named set for exact benchmark
    evaluation (:class:`polyworld.sim.tasks.TaskPool`: 1,024 tasks of
    :meth:`polyworld.sim.planning.Planner.sample_task` from a fixed seed, each with its
    planned shortest path length); the stream picks the index.

    ``reset(options={"start": (x, y, theta), "goal": (x, y) or (x, y, theta)})`` sets
    either or both (the other comes from a draw; the shortest path length is
    planned); a start pose touching an obstacle, or a goal outside the bounds, raises
    ``ValueError``.

    ## Episode End

    1. Termination: the reference point is within ``success_radius`` of the goal.
    2. Termination (only with ``terminate_on_collision=True``): a collision.  By
       default a collision leaves the robot at its last safe pose, at rest, and the
       episode goes on.
    3. Truncation: ``max_episode_steps`` of the registration (250 for
       ``polyworld/Navigate-v0``; see the table below).

    ``info`` holds ``is_success``, ``collided`` (this step), ``min_clearance`` (GJK
    distance to the nearest obstacle now, capped at ``max(sensor_range,
    clearance_margin)``: exact wherever the clearance penalty and the cost depend on
    it), ``cost`` (the safety cost
    ``max(0, clearance_margin - min_clearance)``), ``path_length`` (xy length driven
    so far), ``shortest_path_length`` (the ``(x, y)`` length of the planner's path from
    the start, planned for the dynamics: for the unicycle, a path of rotations in place
    and drives along the heading, whose length is that of the drives; the shortest path
    length of SPL in ``agents/evaluate.py``; only for tasks of ``reset`` options and of
    the task set: a drawn task gets it when :meth:`shortest_path_length` is called,
    which plans it, so that training never pays for it), and with
    ``info_witnesses=True`` also ``witnesses``, the GJK closest-point pairs to the k
    nearest obstacles.

    ## Arguments

    ```python
    >>> import gymnasium as gym
    >>> import polyworld
    >>> env = gym.make("polyworld/Navigate-v0")
    >>> env
    <TimeLimit<OrderEnforcing<PassiveEnvChecker<NavigateEnv<polyworld/Navigate-v0>>>>>
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, obs.dtype, sorted(info)
    ((32,), dtype('float32'), ['collided', 'cost', 'is_success', 'min_clearance', 'path_length'])
    >>> round(env.unwrapped.shortest_path_length(), 3) >= round(float(np.hypot(*(env.unwrapped.goal - env.unwrapped.pose[:2]))), 3)
    True

    ```

    | Parameter | Type | Default | Description |
    |---|---|---|---|
    | `world` | World, str or path | `"cluttered"` | a :class:`polyworld.sim.world.World`, a layout name (`empty`, `cluttered`, `corridor`, `maze`, `piano`) or a `.json`/`.toml` file |
    | `robot` | str or polygon | `None` | a preset (`box`, `triangle`, `lshape`, `rod`) or vertices in the robot's frame; `None` keeps the world's |
    | `world_seed` | int | `0` | seed of the random layouts (`cluttered`, `maze`) |
    | `dynamics` | str | `"holonomic"` | `holonomic` or `unicycle` |
    | `action_type` | str | `"continuous"` | `continuous` or `discrete` |
    | `k_nearest` | int | `8` | obstacles reported by GJK distance and direction |
    | `lidar_rays` | int | `0` | exact lidar rays (0: none) |
    | `goal_conditioned` | bool | `False` | Dict observation and `compute_reward` for HER |
    | `dt` | float | `0.1` | step duration (s) |
    | `max_speed` | float | `1.0` | speed at action 1 (units/s) |
    | `max_turn_rate` | float | `2.0` | turn rate at action 1 (rad/s) |
    | `success_radius` | float | `0.3` | goal tolerance (units) |
    | `min_goal_distance` | float | `2.0` | least straight-line start-goal distance of drawn tasks |
    | `max_goal_distance` | float | `None` | largest one (`None`: no cap) |
    | `sensor_range` | float | `2.0` | distance at which obstacle distances saturate |
    | `lidar_range` | float | `4.0` | lidar range |
    | `shaping` | str | `"auto"` | `auto`, `euclidean` or `geodesic` |
    | `gamma` | float | `0.99` | discount of the potential-based shaping (match the learner's) |
    | `progress_weight` | float | `1.0` | weight of the potential |
    | `clearance_weight` | float | `0.1` | weight of the clearance penalty |
    | `clearance_margin` | float | `0.2` | clearance below which the penalty and the safety cost start |
    | `collision_penalty` | float | `1.0` | penalty of a collision |
    | `success_bonus` | float | `10.0` | bonus on success |
    | `time_penalty` | float | `0.0` | penalty per step |
    | `terminate_on_collision` | bool | `False` | end the episode at a collision |
    | `planner_resolution` | float | `None` | lattice step of the planner (world units); `None`: 0.1, coarsened on large worlds to keep the lattice within 4,000,000 nodes (:func:`polyworld.sim.planning.lattice_resolution`) |
    | `planner_n_theta` | int | `16` | headings of the planner's lattice (a multiple of 8 for the unicycle) |
    | `render_mode` | str | `None` | `human` or `rgb_array` |
    | `render_cobstacles` | bool | `False` | draw the C-obstacles at the robot's heading |
    | `info_witnesses` | bool | `False` | put the GJK witness pairs in `info` |
    | `check_pymunk` | bool | `False` | mirror every step in pymunk and raise on any disagreement about collision outside `TOUCH_BAND` |
    | `task_set` | str | `None` | `None`: fresh tasks every reset; `"benchmark"`: the fixed set of 1,024 planned tasks |
    | `observation_mode` | str | `"vector"` | `vector` (the Box), `image` (the egocentric uint8 image) or `image+vector` (a Dict of both): see Observation Space |
    | `image_size` | int | `64` | side of the image in pixels, in [8, 512] |
    | `image_extent` | float | `None` | side of the image's square window in world units (`None`: `2 * sensor_range`) |
    | `observe_pose` | bool | `False` | end the observation vector with the pose: x, y normalized in the world's bounds, cos and sin of the heading |

    Unknown arguments, layouts, robots or choices raise an error naming the value and
    the choices.

    ## Registered Configurations

    See :data:`polyworld._registration.ENV_IDS` and the table in the README:

    | ID | world | robot | dynamics | actions | observation | max steps |
    |---|---|---|---|---|---|---|
    | `polyworld/Navigate-v0` | cluttered | box | holonomic | continuous | Box, k = 8 | 250 |
    | `polyworld/NavigateUnicycle-v0` | cluttered | box | unicycle | continuous | Box, k = 8 | 300 |
    | `polyworld/NavigateDiscrete-v0` | cluttered | box | holonomic | Discrete(9) | Box, k = 8 | 250 |
    | `polyworld/NavigateLidar-v0` | cluttered | box | holonomic | continuous | Box, k = 8 + 32 rays | 250 |
    | `polyworld/NavigateGoal-v0` | cluttered | box | holonomic | continuous | Dict (HER) | 250 |
    | `polyworld/NavigateCorridor-v0` | corridor | box | holonomic | continuous | Box, k = 8, geodesic shaping | 400 |
    | `polyworld/NavigateMaze-v0` | maze | box | holonomic | continuous | Box, k = 8, geodesic shaping | 500 |
    | `polyworld/NavigatePiano-v0` | piano | rod | holonomic | continuous | Box, k = 8, geodesic shaping | 400 |
    | `polyworld/NavigateCorridor-v1` | corridor | box | holonomic | continuous | Box, k = 8 + pose, geodesic shaping | 400 |
    | `polyworld/NavigateMaze-v1` | maze | box | holonomic | continuous | Box, k = 8 + pose, geodesic shaping | 500 |

    ## Version History

    * v1 (corridor and maze): the observation ends with the pose (``observe_pose=True``); v0 stays the harder
      benchmark, whose local observation needs memory to tell which way leads round a wall.
    * v0: Initial version.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}
    #: Whether the class steps moving obstacles (:class:`polyworld.envs.dynamic.NavigateDynamicEnv` does).
    _serves_moving = False
    #: the observation ends with the doors' next waypoint (level families with doors only:
    #: :class:`polyworld.envs.levels.NavigateLevelsEnv`'s ``observe_waypoint``)
    observe_waypoint = False

    def __new__(cls, *args, **kwargs):
        # goal_conditioned=True gives the subclass that has compute_reward: tools
        # (stable-baselines3's checker, HER) take any env with compute_reward for a
        # goal-conditioned one.
        gc = _SIGNATURE.bind(None, *args, **kwargs).arguments.get("goal_conditioned", False)
        if cls is NavigateEnv and gc:
            cls = NavigateGoalEnv
        return super().__new__(cls)

    def __init__(
        self,
        world="cluttered",
        robot=None,
        world_seed: int = 0,
        dynamics: str = "holonomic",
        action_type: str = "continuous",
        k_nearest: int = 8,
        lidar_rays: int = 0,
        goal_conditioned: bool = False,
        dt: float = 0.1,
        max_speed: float = 1.0,
        max_turn_rate: float = 2.0,
        success_radius: float = 0.3,
        min_goal_distance: float = 2.0,
        max_goal_distance: float | None = None,
        sensor_range: float = 2.0,
        lidar_range: float = 4.0,
        shaping: str = "auto",
        gamma: float = 0.99,
        progress_weight: float = 1.0,
        clearance_weight: float = 0.1,
        clearance_margin: float = 0.2,
        collision_penalty: float = 1.0,
        success_bonus: float = 10.0,
        time_penalty: float = 0.0,
        terminate_on_collision: bool = False,
        planner_resolution: float | None = None,
        planner_n_theta: int = 16,
        render_mode: str | None = None,
        render_cobstacles: bool = False,
        info_witnesses: bool = False,
        check_pymunk: bool = False,
        task_set: str | None = None,
        observation_mode: str = "vector",
        image_size: int = 64,
        image_extent: float | None = None,
        observe_pose: bool = False,
        **unknown,
    ):
        if unknown:
            names = sorted(unknown)
            raise ArgumentError(
                f"unknown argument{'s' if len(names) > 1 else ''} {', '.join(map(repr, names))} "
                f"(current value{'s' if len(names) > 1 else ''}: {', '.join(repr(unknown[n]) for n in names)}): "
                f"NavigateEnv accepts {list(ARGUMENTS)}"
            )
        given = locals()
        EzPickle.__init__(self, **{name: given[name] for name in ARGUMENTS})
        from polyworld.sim.world import resolve_world

        # ---- validate every argument before changing anything
        self.dynamics = _choice("dynamics", dynamics, tuple(DYNAMICS))
        self.action_type = _choice("action_type", action_type, ACTION_TYPES)
        self.shaping = _choice("shaping", shaping, SHAPING)
        if task_set is not None:
            _choice("task_set", task_set, TASK_SETS + (None,))
        self.task_set = task_set
        if render_mode is not None:
            _choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        self.render_mode = render_mode
        self.observation_mode = _choice("observation_mode", observation_mode, OBSERVATION_MODES)
        lo_n, hi_n = IMAGE_SIZE_RANGE
        if isinstance(image_size, bool) or not isinstance(image_size, (int, np.integer)) or not lo_n <= image_size <= hi_n:
            raise ValueError(f"image_size (current value: {image_size!r}) must be an integer in [{lo_n}, {hi_n}] (pixels)")
        self.image_size = int(image_size)
        if image_extent is not None:
            image_extent = positive(image_extent, "image_extent")
        if self.observation_mode != "vector" and goal_conditioned:
            raise ValueError(
                f"observation_mode (current value: {observation_mode!r}) must be 'vector' with goal_conditioned=True "
                "(the goal-conditioned Dict has no image)"
            )
        self.k_nearest = count(k_nearest, "k_nearest")
        self.lidar_rays = count(lidar_rays, "lidar_rays")
        if isinstance(world_seed, bool) or not isinstance(world_seed, (int, np.integer)):
            raise ValueError(f"world_seed (current value: {world_seed!r}) must be an integer")
        self.dt = positive(dt, "dt")
        self.max_speed = positive(max_speed, "max_speed")
        self.max_turn_rate = positive(max_turn_rate, "max_turn_rate")
        self.success_radius = positive(success_radius, "success_radius")
        self.min_goal_distance, self.max_goal_distance = _goal_distances(min_goal_distance, max_goal_distance)
        self.sensor_range = positive(sensor_range, "sensor_range")
        #: side of the image's square window (world units): twice the sensor range unless given
        self.image_extent = 2.0 * self.sensor_range if image_extent is None else image_extent
        self.lidar_range = positive(lidar_range, "lidar_range")
        self.gamma = positive(gamma, "gamma")
        if self.gamma > 1.0:
            raise ValueError(f"gamma (current value: {gamma!r}) must be in (0, 1]")
        weights = {}
        for name, v in (
            ("progress_weight", progress_weight), ("clearance_weight", clearance_weight),
            ("clearance_margin", clearance_margin), ("collision_penalty", collision_penalty),
            ("success_bonus", success_bonus), ("time_penalty", time_penalty),
        ):  # fmt: skip
            weights[name] = nonneg(v, name)
        self.planner_resolution = None if planner_resolution is None else positive(planner_resolution, "planner_resolution")
        if isinstance(planner_n_theta, bool) or not isinstance(planner_n_theta, (int, np.integer)) or planner_n_theta < 1:
            raise ValueError(f"planner_n_theta (current value: {planner_n_theta!r}) must be an integer >= 1")
        self.planner_n_theta = int(planner_n_theta)
        self.goal_conditioned = bool(goal_conditioned)
        if not isinstance(observe_pose, (bool, np.bool_)):
            raise ValueError(f"observe_pose (current value: {observe_pose!r}) must be True or False")
        self.observe_pose = bool(observe_pose)
        self.terminate_on_collision = bool(terminate_on_collision)
        self.render_cobstacles = bool(render_cobstacles)
        self.info_witnesses = bool(info_witnesses)
        self.check_pymunk = bool(check_pymunk)
        self.weights = weights
        self.world = resolve_world(world, robot=robot, seed=int(world_seed))
        if self.world.moving and not self._serves_moving:
            raise ValueError(
                f"world (current value: {self.world!r}) has {len(self.world.moving)} moving obstacles: "
                f"{type(self).__name__} steps static worlds only; use polyworld.envs.dynamic.NavigateDynamicEnv "
                f"(polyworld/NavigateDynamic-v0)"
            )
        if self.shaping == "auto":
            self._geodesic = self.world.name in _GEODESIC_LAYOUTS
        else:
            self._geodesic = self.shaping == "geodesic"

        # ---- the per-world arrays and the step's bundles (one build: polyworld.envs._scene)
        self._images = self.observation_mode != "vector"
        n_img = self.image_size if self._images else 0
        self._use_scene(self._build_scene())
        b = self.world.bounds

        # ---- spaces
        adim = ACTION_DIM[self.dynamics]
        if self.action_type == "continuous":
            self.action_space = spaces.Box(-1.0, 1.0, shape=(adim,), dtype=np.float32)
            self._table = None
        else:
            table = DISCRETE_ACTIONS[self.dynamics]
            self.action_space = spaces.Discrete(len(table))
            self._table = np.array([a for _, a in table], dtype=np.float64)
        head = 2 if self.goal_conditioned else 5
        n_sensed = head + 3 + 3 * self.k_nearest + self.lidar_rays
        n_obs = n_sensed + (N_POSE if self.observe_pose else 0) + (N_WAYPOINT if self.observe_waypoint else 0)
        lo = np.full(n_obs, -1.0, dtype=np.float32)
        hi = np.ones(n_obs, dtype=np.float32)
        i0 = head + 3
        if not self.goal_conditioned:
            lo[4] = 0.0
        lo[i0 : i0 + 3 * self.k_nearest : 3] = 0.0
        lo[i0 + 3 * self.k_nearest : n_sensed] = 0.0  # the pose entries, if any, keep [-1, 1]
        if self.observe_waypoint:
            lo[-1] = 0.0  # the waypoint's distance; its direction keeps [-1, 1]
        vec_space = spaces.Box(lo, hi, dtype=np.float32)
        image_space = spaces.Box(0, 255, shape=(self.image_size, self.image_size, N_CHANNELS), dtype=np.uint8)
        if self.observation_mode == "image":
            self.observation_space = image_space
        elif self.observation_mode == "image+vector":
            self.observation_space = spaces.Dict({"image": image_space, "vector": vec_space})
        elif self.goal_conditioned:
            r = self._radius
            glo = np.array([b[0] - r, b[1] - r], dtype=np.float32)
            ghi = np.array([b[2] + r, b[3] + r], dtype=np.float32)
            self.observation_space = spaces.Dict(
                {
                    "observation": vec_space,
                    "achieved_goal": spaces.Box(glo, ghi, dtype=np.float32),
                    "desired_goal": spaces.Box(glo, ghi, dtype=np.float32),
                }
            )
        else:
            self.observation_space = vec_space

        # ---- buffers and episode state
        self._state = np.zeros(N_STATE)
        self._obs = np.zeros(n_obs, dtype=np.float32)
        self._goal_out = np.zeros(4)
        self._out = np.zeros(N_OUT)
        self._image = np.zeros((n_img, n_img, N_CHANNELS), dtype=np.uint8)
        self._spans = np.zeros((n_img, 2), dtype=np.int64)
        self._bind_buffers()
        self._action = np.zeros(adim)
        self._raw = np.zeros(adim)  # the raw action, as float64 (_kernel_step)
        self._needs_reset = True
        self._shortest = math.nan
        self._path = None  # planner path for expert_action
        self._goal_pose = np.zeros(3)
        self._path_i = 0
        self._trail = []
        self._renderer = None
        self._pymunk = None
        self._planner = None
        self._tables = None
        self._pool = None
        self._stream = None  # MRG32k3a state of the task stream (polyworld.sim.tasks)
        self._start_pose = np.zeros(3)

    def _build_scene(self):
        """The scene build of ``self.world`` (:func:`polyworld.envs._scene.build_scene`) at construction."""
        return build_scene(self.world, self._scene_settings())

    def _scene_settings(self) -> SceneSettings:
        """The settings that the per-world arrays depend on (:func:`polyworld.envs._scene.build_scene`)."""
        w = self.weights
        return SceneSettings(
            dynamics=self.dynamics, k_nearest=self.k_nearest, lidar_rays=self.lidar_rays,
            goal_conditioned=self.goal_conditioned, geodesic=bool(self._geodesic), dt=self.dt, max_speed=self.max_speed,
            max_turn_rate=self.max_turn_rate, success_radius=self.success_radius, sensor_range=self.sensor_range,
            lidar_range=self.lidar_range, gamma=self.gamma, progress_weight=w["progress_weight"],
            clearance_weight=w["clearance_weight"], clearance_margin=w["clearance_margin"],
            collision_penalty=w["collision_penalty"], success_bonus=w["success_bonus"], time_penalty=w["time_penalty"],
            image_size=self.image_size, image_extent=self.image_extent, observe_pose=self.observe_pose,
        )  # fmt: skip

    def _use_scene(self, build):
        """Step on the world of ``build`` (:func:`polyworld.envs._scene.build_scene`): its arrays, bundles and a pair cache
        of its slots.  :meth:`_bind_buffers` must follow once the episode's buffers exist."""
        sc = build.scene
        self._R, self._roff, self._W, self._woff = sc.R, sc.roff, sc.W, sc.woff
        self._owner, self._wb, self._radius = sc.owner, sc.part_bounds, build.radius
        self._npairs = (self._roff.shape[0] - 1) * (self._woff.shape[0] - 1)  # all (robot part, world part) pairs
        self._RW = np.empty_like(self._R)
        self._grid, self._grid_cells = sc.grid, sc.grid_cells
        self._goal_scale = float(sc.params[P_GOAL_SCALE])
        self._params = sc.params
        # the step's pair cache: the pairs of the parts near the robot only, in slots, and the part of each
        # slot (near[0]: how many)
        self._cache = np.zeros(((self._roff.shape[0] - 1) * build.slots, 7))
        self._near = np.zeros(build.slots + 1, dtype=np.int64)
        self._set_scene(build.scene)
        self._imaging = build.imaging
        self._imaging_args = tuple(self._imaging)

    def _bind_buffers(self):
        """The step's :class:`polyworld.envs._kernels.Buffers` of the current arrays, as the kernels' plain tuple."""
        self._buffers = tuple(Buffers(
            state=self._state, cache=self._cache, RW=self._RW, near=self._near, obs=self._obs, goal_out=self._goal_out,
            out=self._out,
        ))  # fmt: skip
        self._step_call = self._reset_call = None

    # ------------------------------------------------------------------ properties
    @property
    def planner(self):
        """The planner of this world and dynamics (built on first use, shared per process).

        A unicycle's plans hold only its moves (rotations in place, drives along the
        heading): :class:`polyworld.sim.planning.Planner` with ``dynamics="unicycle"``.
        """
        if self._planner is None:
            self._planner = _planner_for(self.world, self.planner_resolution, self.planner_n_theta, self.dynamics)
        return self._planner

    @property
    def pose(self) -> np.ndarray:
        """Current pose ``(x, y, theta)`` (world frame), a copy."""
        return self._state[S_X : S_TH + 1].copy()

    @property
    def goal(self) -> np.ndarray:
        """Goal position ``(x, y)`` (world frame), a copy."""
        return self._state[S_GX : S_GY + 1].copy()

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed=None, options=None):
        """Start an episode: a freshly drawn task, one of the ``task_set``, or the start / goal of ``options``.

        ``seed`` (an int >= 0) seeds ``self.np_random`` and the episode's task stream
        (see Starting State); ``options`` is None or a dict with ``"start"`` (a pose)
        and / or ``"goal"`` (a position or pose).  Bad options raise ``ValueError``
        before anything changes.
        """
        start, goal = None, None
        if options is not None:
            if not isinstance(options, dict):
                raise ValueError(f"options (current value: {options!r}) must be a dict or None")
            extra = sorted(set(options) - {"start", "goal"})
            if extra:
                raise ValueError(f"reset options {extra} are unknown: the choices are ['goal', 'start']")
            start = options.get("start")
            goal = options.get("goal")
        start = None if start is None else self._check_start(start)
        goal = None if goal is None else self._check_goal(goal)
        _check_reset_seed(seed)
        if start is not None and self._touches(start):
            raise ValueError(
                f"start (current value: {tuple(float(v) for v in start)}) puts the robot in contact with an obstacle"
            )
        tables = self.task_tables
        if goal is not None and start is not None:
            goal = self._goal_heading(goal, start)
        self._seed_stream(seed)
        length = math.nan
        row = -1
        if start is None or goal is None:
            if self.task_set is not None:
                pool = self.task_pool
                task_start, task_goal, length = pool.task(int(_draw_index(self._stream, pool.size)))
                row = tables.row_of(task_goal[0], task_goal[1])
            else:
                task_start, task_goal, row = self._draw(tables)
            if start is None:
                start = task_start
            if goal is None:
                goal = task_goal
        if options:  # a task of the caller's (or half of one): plan it
            goal = self._goal_heading(goal, start)
            length = self._plan_length(start, goal)
            row = tables.row_of(goal[0], goal[1])
            if self._geodesic and row < 0:
                gym.logger.warn(
                    f"goal {tuple(float(v) for v in goal[:2])} lies in a cell of the task lattice with no free node: "
                    f"Euclidean shaping this episode"
                )
        return self._start_episode(start, goal, row, length)

    def _seed_stream(self, seed) -> None:
        """Gymnasium's reset of ``np_random``, and the task stream: seeded by ``seed``, else drawn from ``np_random`` once."""
        gym.Env.reset(self, seed=seed)
        if seed is not None:
            self._stream = stream_state(int(seed))
        elif self._stream is None:
            self._stream = stream_state(int(self.np_random.integers(0, 2**63, dtype=np.int64)))

    def _start_episode(self, start, goal, row: int, length: float):
        """Start the episode from pose ``start`` to ``goal`` (field row ``row``, shortest path ``length`` or NaN):
        the state, the reset kernel, the first observation and infos (:meth:`reset`'s return)."""
        self._goal_pose = np.array(goal, dtype=np.float64)
        self._start_pose = np.array(start, dtype=np.float64)
        st = self._state
        st[S_X], st[S_Y], st[S_TH] = start[0], start[1], _wrap_angle(start[2])
        st[S_GX], st[S_GY] = goal[0], goal[1]
        st[S_FROW] = float(row) if self._geodesic else -1.0
        self._kernel_reset()
        if self._images:
            _observe_image(self._state, self._image, self._spans, self._imaging_args)
        self._shortest = float(length)
        self._needs_reset = False
        self._path = None
        self._trail = [st[S_X : S_Y + 1].copy()] if self.render_mode is not None else []
        info = self._info()
        if self.check_pymunk:
            self._check_pymunk()
        if self.render_mode == "human":
            self.render()
        return self._observation(), info

    def set_goal_distances(self, min_goal_distance, max_goal_distance=None) -> None:
        """Draw the tasks of later resets at a straight-line start-goal distance in
        ``[min_goal_distance, max_goal_distance]`` (``None``: no cap), as the constructor's
        arguments of those names do: the knob of a distance curriculum
        (``agents/train.py``'s ``goal_curriculum``).  The episode under way is not changed.

        Raises
        ------
        ValueError
            For a value the constructor refuses, or on an environment with a ``task_set``
            (its tasks come from a fixed pool, not from draws).
        polyworld.errors.InfeasibleError
            When the world has no two connected free poses that far apart.

        Either error leaves the bounds as they were.

        Examples
        --------
        >>> import gymnasium as gym, polyworld
        >>> env = gym.make("polyworld/NavigateMaze-v0").unwrapped
        >>> env.set_goal_distances(2.0, 4.0)
        >>> _ = env.reset(seed=0)
        >>> 2.0 <= float(((env.pose[:2] - env.goal) ** 2).sum() ** 0.5) <= 4.0
        True
        """
        lo, hi = _goal_distances(min_goal_distance, max_goal_distance)
        if self.task_set is not None:
            raise ValueError(
                f"set_goal_distances: this environment's tasks come from task_set={self.task_set!r} (a fixed pool); "
                "goal distances bound drawn tasks only (task_set=None)"
            )
        self._fallback_for(lo, math.inf if hi is None else hi)  # raises InfeasibleError before anything changes
        self.min_goal_distance, self.max_goal_distance = lo, hi

    def _distance_bounds(self) -> tuple:
        """``(min_goal_distance, max_goal_distance)`` as the kernels read them: floats, no cap as ``inf``."""
        return float(self.min_goal_distance), math.inf if self.max_goal_distance is None else float(self.max_goal_distance)

    def _fallback_for(self, lo: float, hi: float):
        """The task a draw within ``[lo, hi]`` falls back on (:meth:`polyworld.sim.tasks.TaskTables.fallback`)."""
        return self.task_tables.fallback(lo, hi)

    # hooks of the step's kernels (NavigateDynamicEnv replaces them)
    def _draw(self, tables):
        """A drawn task ``(start, goal, field row)`` from the episode's stream."""
        return tables.draw(self._stream, self.min_goal_distance, self.max_goal_distance)

    def _kernel_reset(self):
        """Run the reset kernel on the state set by :meth:`reset`."""
        if self._reset_call is None:
            self._reset_call = bound(_navigate_reset_plain, (self._buffers, self._scene_args))
        self._reset_call()

    def _kernel_step(self, v) -> bool:
        """Run the step kernel on raw action ``v``: False (nothing changed) if it is not finite.

        ``v`` is copied into the float64 ``_raw`` first (:func:`_load_action`, exact for
        every real dtype), so that the step kernel is called through :func:`polyworld._numba.bound`
        on the environment's own arrays alone (no typing of its bundles per step).
        """
        _load_action(v, self._raw)
        if self._step_call is None:
            self._step_call = bound(_navigate_step_checked, (self._raw, self._action, self._buffers, self._scene_args))
        return self._step_call()

    def _draw_extras(self) -> dict:
        """Extra keyword arguments of :meth:`polyworld.view.render.Renderer.draw` (none here)."""
        return {}

    @property
    def task_tables(self):
        """The :class:`polyworld.sim.tasks.TaskTables` of this world (tasks and goal-cell fields; built on first use)."""
        if self._tables is None:
            from polyworld.sim.tasks import get_task_tables

            self._tables = get_task_tables(self.world)
            L = self._tables.lattice
            P = self._params
            P[P_FX0], P[P_FY0] = L.origin
            P[P_FH] = L.resolution
            changes = {"field_n_theta": int(L.n_theta)}
            if self._geodesic:
                changes["fields"] = self._tables.fields
                P[P_FQ] = self._tables.quantum
                P[P_FLANDMARKS] = float(self._tables.n_landmarks > 0)
            self._set_scene(self._scene._replace(**changes))
        return self._tables

    def _set_scene(self, scene):
        """Set the step's :class:`polyworld.envs._kernels.Scene`, and its plain tuple the kernels are called with."""
        self._scene = scene
        self._scene_args = tuple(scene)
        self._step_call = self._reset_call = None  # the kernels bound to the new scene on next use

    @property
    def task_pool(self):
        """The fixed :class:`polyworld.sim.tasks.TaskPool` of ``task_set`` (None without one; built on first use)."""
        if self.task_set is None:
            return None
        if self._pool is None:
            from polyworld.sim.tasks import get_task_pool

            self._pool = get_task_pool(self.planner, self.min_goal_distance, self.max_goal_distance)
        return self._pool

    def shortest_path_length(self) -> float:
        """The planner's shortest ``(x, y)`` path length of this episode's task, planned on first call.

        Drawn tasks carry none (planning one takes milliseconds: not on the training
        path), so ``info`` has no ``"shortest_path_length"`` key for them until this is
        called; then it holds the value for the rest of the episode.  ``inf`` when the
        planner finds no path.
        """
        if self._needs_reset:
            raise gym.error.ResetNeeded("shortest_path_length() called before reset(): call env.reset() first")
        if math.isnan(self._shortest):
            self._shortest = self._plan_length(self._start_pose, self._goal_pose)
        return self._shortest

    def _touches(self, pose) -> bool:
        """The robot at ``pose`` meets an obstacle (GJK distance 0; nothing of the episode changes)."""
        cache = np.empty((self._npairs, 7))
        RW = np.empty_like(self._RW)
        _place(self._R, float(pose[0]), float(pose[1]), float(pose[2]), RW)
        _pair_distances(RW, self._roff, self._W, self._woff, np.zeros(1, dtype=np.bool_), False, cache)
        return bool(cache.shape[0]) and float(cache[:, 0].min()) <= 0.0

    def step(self, action):
        if self._needs_reset:
            raise gym.error.ResetNeeded("step() called before reset(): call env.reset() first")
        if self._table is not None:
            if isinstance(action, np.ndarray) and action.shape in ((), (1,)):
                action = action.reshape(-1)[0]  # SB3's predict returns a 0-d array
            if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)) or not (
                0 <= action < self._table.shape[0]
            ):
                raise ValueError(
                    f"action (current value: {action!r}) must be an integer in [0, {self._table.shape[0] - 1}]"
                )
            v = self._table[int(action)]
        else:
            v = action if type(action) is np.ndarray else np.asarray(action, dtype=np.float64)
            if v.shape != self._action.shape:
                raise ValueError(f"action (current value: {action!r}) must have shape {self._action.shape}, got {v.shape}")
        if not self._kernel_step(v):
            raise ValueError(f"action (current value: {action!r}) must be finite (no NaN or infinity)")
        if self._images:
            _observe_image(self._state, self._image, self._spans, self._imaging_args)
        info = self._info()
        terminated = info["is_success"] or (info["collided"] and self.terminate_on_collision)
        if terminated:
            self._needs_reset = True
        if self.goal_conditioned:
            reward = float(self._compute_reward(self._goal_out[:2], self._goal_out[2:], info))
        else:
            reward = float(self._out[O_REWARD])
        if self.render_mode is not None:
            self._trail.append(self._state[S_X : S_Y + 1].copy())
            if self.render_mode == "human":
                self.render()
        if self.check_pymunk:
            self._check_pymunk()
        return self._observation(), reward, terminated, False, info

    def _observation(self):
        if self.observation_mode == "image":
            return self._image.copy()
        if self.observation_mode == "image+vector":
            return {"image": self._image.copy(), "vector": self._obs.copy()}
        if self.goal_conditioned:
            g = self._goal_out.astype(np.float32)
            return {"observation": self._obs.copy(), "achieved_goal": g[:2], "desired_goal": g[2:]}
        return self._obs.copy()

    def _info(self) -> dict:
        """The info dict of the last reset or step (see Episode End), from the kernel's outputs."""
        out = self._out.tolist()
        info = {
            "is_success": out[O_SUCCESS] != 0.0,
            "collided": out[O_COLLIDED] != 0.0,
            "min_clearance": out[O_CLEARANCE],
            "cost": out[O_COST],
            "path_length": float(self._state[S_PATH]),
        }
        if self._shortest == self._shortest:  # known (not NaN): see shortest_path_length()
            info["shortest_path_length"] = self._shortest
        if self.info_witnesses:
            info["witnesses"] = self.witnesses()
        return info

    def _compute_reward(self, achieved_goal, desired_goal, info):
        """Sparse goal-conditioned reward, vectorized over leading dimensions (HER).

        ``-1`` where ``|achieved_goal - desired_goal| > success_radius``, else ``0``,
        minus ``collision_penalty`` where ``info["collided"]`` (``info`` a dict, a
        sequence of dicts, or None).

        Examples
        --------
        >>> env = NavigateEnv(world="empty", goal_conditioned=True)
        >>> type(env).__name__
        'NavigateGoalEnv'
        >>> env.compute_reward(np.array([[0, 0], [1, 1]]), np.array([[0, 0.1], [3, 1]]), None).tolist()
        [0.0, -1.0]
        """
        ag = np.asarray(achieved_goal, dtype=np.float64)
        dg = np.asarray(desired_goal, dtype=np.float64)
        d = np.sqrt(np.sum((ag - dg) ** 2, axis=-1))
        r = np.where(d > self.success_radius, -1.0, 0.0)
        w = self.weights["collision_penalty"]
        if info is not None and w:
            if isinstance(info, dict):
                col = np.asarray(bool(info.get("collided", False)), dtype=np.float64)
            else:
                col = np.array([bool(i.get("collided", False)) for i in np.asarray(info).reshape(-1)], dtype=np.float64)
                col = col.reshape(r.shape) if col.size == r.size else col
            r = r - w * col
        return r

    # ------------------------------------------------------------------ tasks
    def _check_start(self, start):
        q = np.asarray(start, dtype=np.float64) if not isinstance(start, str) else np.array([np.nan])
        if q.shape != (3,) or not np.all(np.isfinite(q)):
            raise ValueError(f"start (current value: {start!r}) must be a finite pose (x, y, theta)")
        return q

    def _check_goal(self, goal):
        g = np.asarray(goal, dtype=np.float64) if not isinstance(goal, str) else np.array([np.nan])
        if g.shape not in ((2,), (3,)) or not np.all(np.isfinite(g)):
            raise ValueError(f"goal (current value: {goal!r}) must be a finite position (x, y) or pose (x, y, theta)")
        b = self.world.bounds
        if not (b[0] <= g[0] <= b[2] and b[1] <= g[1] <= b[3]):
            raise ValueError(f"goal (current value: {goal!r}) must lie inside the world's bounds {b}")
        return g if g.shape == (3,) else np.array([g[0], g[1], np.nan])

    def _goal_heading(self, goal, start):
        """Give a goal position a heading at which the robot fits (the start's first)."""
        if math.isfinite(goal[2]):
            return goal
        for k in range(self.planner_n_theta + 1):
            th = start[2] + (2.0 * math.pi * k / self.planner_n_theta if k else 0.0)
            q = np.array([goal[0], goal[1], _wrap_angle(th)])
            if self.planner.is_free(q):
                return q
        raise ValueError(f"goal (current value: {tuple(goal[:2].tolist())}) leaves the robot no free heading")

    def _plan_length(self, start, goal):
        res = self.planner.plan(start, goal)
        return float(res.length) if res.success else math.inf

    # ------------------------------------------------------------------ expert
    def expert_action(self):
        """An action that follows the planner's path from the current pose (the scripted expert).

        The path (:meth:`polyworld.sim.planning.Planner.plan` to the goal pose, certified
        collision-free) is planned on first use in an episode, and again when the
        robot strays from it, then resampled (:func:`polyworld.sim.planning.densify`) so
        that consecutive poses are one step of full speed or full turn apart.
        Holonomic robots move exactly onto the next pose, so they stay on the certified
        path; unicycles (continuous actions) track their plan of rotations in place and
        drives along the heading move by move (:meth:`_unicycle_expert`); discrete
        actions are the one whose free-space motion ends closest to a point ahead.
        Returns an action of :attr:`action_space`.
        """
        if self._needs_reset:
            raise gym.error.ResetNeeded("expert_action() called before reset(): call env.reset() first")
        q = self.pose
        if self.dynamics == "unicycle" and self._table is None:
            return self._unicycle_expert(q)
        vstep = self.max_speed * self.dt
        wstep = self.max_turn_rate * self.dt
        rho = self.max_speed / self.max_turn_rate  # length per radian: |dp| + rho |dth| <= vstep is one step
        if self._path is None or self._off_path(q):
            res = self.planner.plan(q, self._goal_pose)
            if res.success:
                P = res.densify(0.95 * vstep, rho)
            else:  # no plan from here: head straight for the goal
                P = np.array([q, [self._state[S_GX], self._state[S_GY], q[2]]])
            self._path = P
            self._path_i = 0
        P = self._path
        # the index of the path pose nearest the robot, searching a little ahead of the last one
        i0 = self._path_i
        win = P[i0 : i0 + 8]
        d = np.hypot(win[:, 0] - q[0], win[:, 1] - q[1]) + rho * np.abs(wrap_angle(win[:, 2] - q[2]))
        i = i0 + int(np.argmin(d))
        self._path_i = i
        if self._table is not None or self.dynamics == "unicycle":
            target = P[min(i + 3, len(P) - 1)]
        else:
            target = P[min(i + 1, len(P) - 1)]
        ex, ey = target[0] - q[0], target[1] - q[1]
        dth = float(wrap_angle(target[2] - q[2]))
        if self._table is not None:
            # try every action with the real (collision-checked) motion; prefer free ones
            best, bestd = 0, math.inf
            st = np.empty(N_STATE)
            cache = np.empty_like(self._cache)
            RW = np.empty_like(self._RW)
            near = np.empty_like(self._near)
            robot = (self._R, self._roff, self._radius)
            world = (self._W, self._woff, self._wb, self._grid, self._grid_cells)
            for k, a in enumerate(self._table):
                vel = (a[0] * self.max_speed, a[1] * self.max_speed if self.dynamics == "holonomic" else 0.0,
                       a[-1] * self.max_turn_rate)  # fmt: skip
                dx, dy, dd = _displacement(q[2], vel[0], vel[1], vel[2], self.dt)
                st[:] = self._state
                cache[:] = self._cache
                near[:] = self._near
                _t, hit = _move(robot, world, _sense_cutoff(self._params), st, dx, dy, dd, (cache, near, RW))
                e = math.hypot(target[0] - st[0], target[1] - st[1]) + rho * abs(wrap_angle(target[2] - st[2]))
                e += 10.0 * hit
                if e < bestd - 1e-12:
                    best, bestd = k, e
            return int(best)
        if self.dynamics == "holonomic":
            w = dth / wstep
            hm = q[2] + 0.5 * dth
            c, s = math.cos(hm), math.sin(hm)
            bx, by = (c * ex + s * ey) / vstep, (-s * ex + c * ey) / vstep
            scale = max(1.0, abs(w), math.hypot(bx, by))  # stay on the path: slow down, never deviate
            return np.array([bx / scale, by / scale, w / scale], dtype=np.float32)
        bearing = float(wrap_angle(math.atan2(ey, ex) - q[2]))
        dist = math.hypot(ex, ey)
        w = max(-1.0, min(1.0, bearing / wstep))
        v = max(0.0, math.cos(bearing)) ** 2 * min(1.0, dist / vstep)
        return np.array([v, w], dtype=np.float32)

    def _unicycle_expert(self, q):
        """The unicycle expert's action at pose ``q``: track the plan's moves one by one.

        The plan (:meth:`polyworld.sim.planning.Planner.plan` of the unicycle planner) is a
        chain of rotations in place and drives along the heading, each certified to keep
        clearance above the planner's margin.  On a rotation the expert turns in place
        (``v = 0``) towards the move's end heading; on a drive it first turns in place
        to the move's heading if it is more than :data:`polyworld.constants.EXPERT_HEADING_TOL` off, then
        drives along it, steering by the tiny angle that brings it back onto the
        segment's line one step ahead (float32 actions leave ~1e-8 of error per step).
        Speeds stop exactly at each move's end: ``|v| <= max_speed``, ``|w| <=
        max_turn_rate``.  The robot stays within ``margin / 2`` of the certified path;
        when it does not (a collision stopped it, or the caller moved it) or the plan
        is used up, it plans again from where it is; with no plan, it turns to the goal
        and drives.
        """
        vstep = self.max_speed * self.dt
        wstep = self.max_turn_rate * self.dt
        tol = 0.5 * self.planner.margin
        for attempt in range(2):
            if self._path is None or attempt:
                res = self.planner.plan(q, self._goal_pose)
                self._path = res.poses if res.success else None
                self._path_i = 0
                if self._path is None:
                    break
            P = self._path
            s = self._path_i
            while s < len(P) - 1:
                a, b = P[s], P[s + 1]
                if a[0] == b[0] and a[1] == b[1]:  # rotation in place
                    if math.hypot(q[0] - a[0], q[1] - a[1]) > tol:
                        break  # off the path
                    e = float(wrap_angle(b[2] - q[2]))
                    if abs(e) <= EXPERT_HEADING_TOL:
                        s += 1
                        continue
                    self._path_i = s
                    return np.array([0.0, max(-1.0, min(1.0, e / wstep))], dtype=np.float32)
                ux, uy = b[0] - a[0], b[1] - a[1]
                L = math.hypot(ux, uy)
                ux, uy = ux / L, uy / L
                rx, ry = q[0] - a[0], q[1] - a[1]
                along = rx * ux + ry * uy
                lateral = rx * uy - ry * ux  # > 0: right of the segment (seen along a -> b)
                if abs(lateral) > tol or along < -tol or along > L + tol:
                    break  # off the path
                e = float(wrap_angle(a[2] - q[2]))
                rem = L - along
                if rem <= EXPERT_POSITION_TOL:
                    s += 1
                    continue
                if abs(e) > EXPERT_HEADING_TOL:
                    self._path_i = s
                    return np.array([0.0, max(-1.0, min(1.0, e / wstep))], dtype=np.float32)
                sign = 1.0 if ux * math.cos(a[2]) + uy * math.sin(a[2]) > 0.0 else -1.0
                d = min(vstep, rem)
                # the turn that reaches the line after driving d (forward or back alike: turning
                # the heading by delta turns the motion by delta)
                e += math.atan2(lateral, d)
                w = max(-1.0, min(1.0, e / wstep))
                self._path_i = s
                return np.array([sign * d / vstep, w], dtype=np.float32)
            if s >= len(P) - 1:
                self._path_i = s
        # no plan from here: turn towards the goal and drive when facing it
        ex, ey = self._state[S_GX] - q[0], self._state[S_GY] - q[1]
        bearing = float(wrap_angle(math.atan2(ey, ex) - q[2]))
        w = max(-1.0, min(1.0, bearing / wstep))
        v = max(0.0, math.cos(bearing)) ** 2 * min(1.0, math.hypot(ex, ey) / vstep)
        return np.array([v, w], dtype=np.float32)

    def _off_path(self, q) -> bool:
        P = self._path
        d = np.hypot(P[:, 0] - q[0], P[:, 1] - q[1])
        return bool(d.min() > 0.3)

    # ------------------------------------------------------------------ geometry views
    def observe_image(self, pose=None, goal=None) -> np.ndarray:
        """The egocentric image (see Observation Space) of the robot at ``pose`` with the goal at ``goal``.

        ``pose`` ``(x, y, theta)`` and ``goal`` ``(x, y)`` default to the current
        ones; nothing of the episode changes.  Served in every ``observation_mode``
        (``image_size`` and ``image_extent`` give the grid): the same kernel as the
        image observation, so ``observe_image()`` equals the last image observation.
        Returns a new ``(image_size, image_size, 3)`` uint8 array.

        Examples
        --------
        >>> env = NavigateEnv(world="empty", image_size=16, image_extent=2.0)
        >>> img = env.observe_image(pose=(5.0, 5.0, 0.0), goal=(9.0, 5.0))
        >>> img.shape, int(img[..., 2].max()), int(img[..., 1].max())  # robot drawn; goal outside: the marker
        ((16, 16, 3), 255, 128)
        """
        st = self._state.copy()
        if pose is not None:
            q = np.asarray(pose, dtype=np.float64)
            if q.shape != (3,) or not np.all(np.isfinite(q)):
                raise ValueError(f"pose (current value: {pose!r}) must be a finite pose (x, y, theta)")
            st[S_X], st[S_Y], st[S_TH] = q[0], q[1], _wrap_angle(q[2])
        if goal is not None:
            g = np.asarray(goal, dtype=np.float64)
            if g.shape != (2,) or not np.all(np.isfinite(g)):
                raise ValueError(f"goal (current value: {goal!r}) must be a finite position (x, y)")
            st[S_GX], st[S_GY] = g
        n = self.image_size
        img = np.zeros((n, n, N_CHANNELS), dtype=np.uint8)
        _observe_image(st, img, np.zeros((n, 2), dtype=np.int64), self._imaging_args)
        return img

    def witnesses(self) -> list:
        """GJK closest-point pairs ``(on robot, on obstacle)`` (world frame) to the k nearest obstacles.

        Computed afresh for every pair (the step's cache holds only the pairs within
        the sensing cutoff), so the k nearest are reported however far they are.
        """
        C = np.empty((self._npairs, 7))
        if C.shape[0] == 0 or self.k_nearest == 0:
            return []
        RW = np.empty_like(self._RW)
        _place(self._R, float(self._state[S_X]), float(self._state[S_Y]), float(self._state[S_TH]), RW)
        _pair_distances(RW, self._roff, self._W, self._woff, np.zeros(1, dtype=np.bool_), False, C)
        K = self._owner.shape[0]
        owner = self._owner[np.arange(C.shape[0]) % K]
        order = np.lexsort((C[:, 0], owner))
        first = np.ones(order.shape[0], dtype=bool)
        first[1:] = owner[order][1:] != owner[order][:-1]
        best = order[first]
        best = best[np.argsort(C[best, 0], kind="stable")][: self.k_nearest]
        return [(C[p, 3:5].copy(), C[p, 5:7].copy()) for p in best]

    def cobstacles(self) -> list:
        """The C-obstacles ``CO(theta) = O (-) R(theta)`` at the robot's current heading (Polygons)."""
        from polyworld.geometry.cspace import cobstacle_parts

        th = float(self._state[S_TH])
        out = []
        for O in self.world.all_obstacles:
            out.extend(cobstacle_parts(self.world.robot, O, th))
        return out

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                'You can specify the render_mode at initialization, e.g. gym.make("polyworld/Navigate-v0", render_mode="rgb_array")'
            )
            return None
        if self._renderer is None:
            from polyworld.view.render import Renderer

            self._renderer = Renderer(self.world, render_mode=self.render_mode, fps=self.metadata["render_fps"])
        hud = {
            "clearance": float(self._out[O_CLEARANCE]),
            "goal distance": float(self._out[O_GOAL_DIST]),
            "path": float(self._state[S_PATH]),
        }
        return self._renderer.draw(
            self.pose,
            goal=self.goal,
            trail=np.array(self._trail) if len(self._trail) > 1 else None,
            witnesses=self.witnesses() or None,
            cobstacles=self.cobstacles() if self.render_cobstacles else None,
            hud=hud,
            **self._draw_extras(),
        )

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ pymunk check
    def _check_pymunk(self):
        """Raise if pymunk disagrees with polyworld about collision outside ``TOUCH_BAND``."""
        from polyworld.geometry.crosscheck import pymunk_intersects

        C = self._cache
        M = self._near.shape[0] - 1
        RWp = self._RW
        for p in range(C.shape[0]):
            i, a = divmod(p, M)
            if a >= self._near[0]:
                continue  # a free slot
            j = int(self._near[1 + a])
            d = float(C[p, 0])
            if d <= TOUCH_BAND or d > 4.0 * CONTACT_SKIN + self._radius:
                continue  # inside the band, or too far for pymunk to be in doubt
            A = RWp[self._roff[i] : self._roff[i + 1]]
            B = self._W[self._woff[j] : self._woff[j + 1]]
            if pymunk_intersects(A, B):
                raise AssertionError(
                    f"pymunk finds robot part {i} at pose {tuple(self.pose.tolist())} colliding with part {j} of "
                    f"obstacle {int(self._owner[j])}, polyworld's GJK distance is {d!r} (> TOUCH_BAND = {TOUCH_BAND})"
                )


#: NavigateEnv's signature: the one list of its arguments (the docstring's Arguments
#: table follows it, tests/envs/test_navigate.py checks).
_SIGNATURE = inspect.signature(NavigateEnv.__init__)
#: The argument names, in order.
ARGUMENTS = tuple(n for n in _SIGNATURE.parameters if n not in ("self", "unknown"))


class NavigateGoalEnv(NavigateEnv):
    """:class:`NavigateEnv` with ``goal_conditioned=True``: a Dict observation and
    :meth:`compute_reward` for hindsight experience replay (see NavigateEnv's docstring).

    ``NavigateEnv(goal_conditioned=True)`` returns one of these.
    """

    def __init__(self, *args, **kwargs):
        if len(args) <= 7:
            kwargs["goal_conditioned"] = True
        super().__init__(*args, **kwargs)
        if not self.goal_conditioned:
            raise ValueError("NavigateGoalEnv needs goal_conditioned=True (current value: False)")

    def compute_reward(self, achieved_goal, desired_goal, info):
        return self._compute_reward(achieved_goal, desired_goal, info)

    compute_reward.__doc__ = NavigateEnv._compute_reward.__doc__
