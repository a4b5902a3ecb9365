"""The one world-to-scene build: every per-world array the Navigate kernels read, from (world, settings).

:func:`build_scene` derives, from a :class:`polyworld.sim.world.World` (its robot
included) and the environment's :class:`SceneSettings`, the packed parts, their
broad-phase bounds, the part grid with its neighbourhood lists, the lidar's tables,
the image's half-planes and the two bundles of :mod:`polyworld.envs._kernels`
(:class:`Scene`, :class:`Imaging`).  :class:`polyworld.envs.navigate.NavigateEnv`
builds its world with it, and the level environments (:mod:`polyworld.envs.levels`)
build each new level with it, single and vector alike, and keep the builds in their
level cache.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from polyworld.constants import CONTACT_SKIN, REL_EPS, length_scale
from polyworld.geometry.lidar import lidar_arrays
from polyworld.geometry.raster import part_halfplanes
from polyworld.sim.motion import DYNAMICS, part_bounds, slots_for

from ._kernels import (  # fmt: skip
    N_PARAMS,
    P_BONUS,
    P_DOORS,
    P_DT,
    P_GAMMA,
    P_GOAL_SCALE,
    P_IMG_HALF,
    P_IMG_PIX,
    P_IMG_TOL,
    P_LIDAR_R,
    P_MARGIN,
    P_POSE,
    P_POSE_CX,
    P_POSE_CY,
    P_POSE_HX,
    P_POSE_HY,
    P_RADIUS,
    P_SENSOR_R,
    P_SUCCESS_R,
    P_VMAX,
    P_W_CLEAR,
    P_W_COLLIDE,
    P_W_PROGRESS,
    P_W_TIME,
    P_WAYPOINT,
    P_WMAX,
    Imaging,
    Scene,
    _sense_cutoff,
)

__all__ = ["SceneSettings", "SceneBuild", "build_scene", "shared_params"]

#: The settings every environment's ``P_*`` array holds, by keyword (:func:`shared_params`), and their entries.
SHARED_PARAMS = {
    "dt": P_DT, "max_speed": P_VMAX, "max_turn_rate": P_WMAX, "success_radius": P_SUCCESS_R,
    "progress_weight": P_W_PROGRESS, "clearance_weight": P_W_CLEAR, "clearance_margin": P_MARGIN,
    "collision_penalty": P_W_COLLIDE, "success_bonus": P_BONUS, "gamma": P_GAMMA, "time_penalty": P_W_TIME,
    "sensor_range": P_SENSOR_R,
}  # fmt: skip


def shared_params(radius: float, bounds, **settings) -> np.ndarray:
    """A ``P_*`` array (:mod:`polyworld.envs._kernels`) with the entries every environment sets, the others 0.

    ``settings`` are the values of :data:`SHARED_PARAMS` by name (all of them); then the
    robot's ``radius`` and the goal scale: the diagonal of ``bounds`` plus the robot's diameter.
    """
    if set(settings) != set(SHARED_PARAMS):
        raise ValueError(f"settings (current value: {sorted(settings)}) must be exactly {sorted(SHARED_PARAMS)}")
    P = np.zeros(N_PARAMS)
    for name, j in SHARED_PARAMS.items():
        P[j] = settings[name]
    P[P_RADIUS] = radius
    P[P_GOAL_SCALE] = goal_scale(bounds, radius)
    return P


def goal_scale(bounds, radius: float) -> float:
    """The scale of the goal observation: the diagonal of ``bounds`` plus the robot's diameter."""
    return math.hypot(bounds[2] - bounds[0], bounds[3] - bounds[1]) + 2.0 * radius


class SceneSettings(NamedTuple):
    """The environment's settings that the per-world arrays depend on (validated by NavigateEnv)."""

    dynamics: str
    k_nearest: int
    lidar_rays: int
    goal_conditioned: bool
    geodesic: bool
    dt: float
    max_speed: float
    max_turn_rate: float
    success_radius: float
    sensor_range: float
    lidar_range: float
    gamma: float
    #: the six reward weights by name: progress, clearance, margin, collision, bonus, time
    progress_weight: float
    clearance_weight: float
    clearance_margin: float
    collision_penalty: float
    success_bonus: float
    time_penalty: float
    image_size: int
    image_extent: float
    #: the observation ends with the pose (NavigateEnv's ``observe_pose``)
    observe_pose: bool = False
    #: shaping by a level's doors (:class:`polyworld.envs.levels.NavigateLevelsEnv`, ``shaping="geodesic"``)
    door_shaping: bool = False
    #: the observation ends with the doors' next waypoint (NavigateLevelsEnv's ``observe_waypoint``)
    observe_waypoint: bool = False

    @property
    def needs_doors(self) -> bool:
        """Whether a scene build under these settings takes a level's door table."""
        return self.door_shaping or self.observe_waypoint


class SceneBuild(NamedTuple):
    """What :func:`build_scene` derives from one world (arrays are the kernels' own, C-contiguous).

    The robot's and the world's arrays and the ``P_*`` settings are ``scene``'s fields (the
    settings' field-lattice entries stay zero until the task tables set them).
    """

    #: the robot's radius about its reference point
    radius: float
    #: pair-cache slots per robot part (:func:`polyworld.sim.motion.slots_for`)
    slots: int
    #: the step's bundles
    scene: Scene
    imaging: Imaging

    def nbytes(self) -> int:
        """Bytes of the arrays of this build (those it shares with the world's caches included)."""
        seen, total = set(), 0
        for a in tuple(self.scene) + tuple(self.imaging):
            if isinstance(a, np.ndarray) and id(a) not in seen:
                seen.add(id(a))
                total += a.nbytes
        return total


#: :func:`polyworld.geometry.lidar.lidar_arrays` of no rays (the same arrays for every world: an empty grid), made once.
_NO_LIDAR: list = []
#: The robot's image arrays (half-planes, part bounds) by its packed parts' bytes, made once per robot.
_ROBOTS: dict = {}


#: The door table of a scene that neither shapes nor observes by the doors (never read: ``P_DOORS`` and ``P_WAYPOINT`` are 0).
_NO_DOORS = np.zeros(1)
_NO_DOORS.setflags(write=False)
#: The ``P_*`` entries of settings (those that do not depend on the world), by settings, made once each.
_PARAMS: dict = {}


def _settings_params(s: SceneSettings) -> np.ndarray:
    got = _PARAMS.get(s)
    if got is None:
        if len(_PARAMS) >= 64:
            _PARAMS.clear()
        got = shared_params(0.0, (0.0, 0.0, 0.0, 0.0), **{name: getattr(s, name) for name in SHARED_PARAMS})
        got[P_LIDAR_R] = s.lidar_range
        got[P_IMG_HALF] = 0.5 * s.image_extent
        got[P_IMG_PIX] = s.image_extent / s.image_size
        got[P_POSE] = float(bool(s.observe_pose))
        got[P_DOORS] = float(bool(s.door_shaping))
        got[P_WAYPOINT] = float(bool(s.observe_waypoint))
        got.setflags(write=False)
        _PARAMS[s] = got
    return got


def _robot_scale(R) -> float:
    key = R.tobytes()
    got = _SCALES.get(key)
    if got is None:
        got = _SCALES[key] = length_scale(R)
    return got


#: :func:`polyworld.constants.length_scale` of the robots' packed parts, by their bytes.
_SCALES: dict = {}


def _lidar(n_rays, W, woff):
    if n_rays:
        return lidar_arrays(n_rays, W, woff)
    if not _NO_LIDAR:
        arrays = lidar_arrays(0, W, woff)
        for a in arrays:
            a.setflags(write=False)
        _NO_LIDAR.append(arrays)
    return _NO_LIDAR[0]


def _robot_arrays(R, roff):
    key = (R.tobytes(), roff.tobytes())
    got = _ROBOTS.get(key)
    if got is None:
        got = _ROBOTS[key] = (part_halfplanes(R, roff), part_bounds(R, roff))
    return got


def build_scene(world, settings: SceneSettings, doors=None) -> SceneBuild:
    """Every per-world array of the Navigate kernels, for ``world`` (and its robot) under ``settings``.

    The field table of geodesic shaping is a placeholder here (a ``(1, 1, 1, 1)``
    uint16 table, ``field_n_theta = 0``): it comes from the task tables on first
    reset (:attr:`NavigateEnv.task_tables`).  ``doors``: the level's door table
    (:func:`polyworld.sim.families.door_table`), given exactly when ``settings`` shape or
    observe by the doors.
    """
    s = settings
    if s.needs_doors != (doors is not None):
        raise ValueError(
            f"door_shaping = {s.door_shaping!r} and observe_waypoint = {s.observe_waypoint!r} take a door table "
            f"exactly when either is True (doors given: {doors is not None})"
        )
    W_ = world.packed
    Rp = world.robot_packed
    R = np.ascontiguousarray(Rp.vertices)
    roff = np.ascontiguousarray(Rp.offsets)
    W = np.ascontiguousarray(W_.vertices)
    woff = np.ascontiguousarray(W_.offsets)
    owner = np.ascontiguousarray(W_.owner)
    # the kernels rely on each obstacle's parts being consecutive (World.packed makes them so)
    assert (owner[1:] >= owner[:-1]).all(), "packed world parts must be grouped by obstacle"
    wb = part_bounds(W, woff)
    radius = float(world.robot.radius)
    # the uniform grid over the world's parts (built once per world, shared through the world's cache)
    grid, grid_cells = world.part_grid
    angles, lgrid, lcells = _lidar(s.lidar_rays, W, woff)  # ray angles and the culling grid
    b = world.bounds
    P = _settings_params(s).copy()
    P[P_RADIUS] = radius
    P[P_GOAL_SCALE] = goal_scale(b, radius)
    P[P_POSE_CX], P[P_POSE_CY] = 0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3])
    P[P_POSE_HX], P[P_POSE_HY] = 0.5 * (b[2] - b[0]), 0.5 * (b[3] - b[1])
    # length_scale(W, R, bounds): the largest |coordinate| of the world's parts is that of their boxes
    boxes = world.part_boxes
    P[P_IMG_TOL] = REL_EPS * max(length_scale(boxes), _robot_scale(R), length_scale(b))
    # the step's pair cache: the pairs of the parts near the robot only, in slots (as many as the grid
    # can list near any point, polyworld.sim.motion.slots_for)
    M = slots_for(grid, grid_cells, radius, float(_sense_cutoff(P)))
    # and with each cell's list of the parts near it for the step's queries (polyworld.geometry.grid.grid_neighbourhoods)
    grid, grid_cells = world.part_grid_near(float(_sense_cutoff(P)) + CONTACT_SKIN + radius)
    # the image's half-planes: the world's parts, then the outside of the bounds (x <= x_min, x >= x_max,
    # y <= y_min, y >= y_max: the walls and beyond); the obstacles' parts come before the walls'
    outside = np.array([[1.0, 0.0, b[0]], [-1.0, 0.0, -b[2]], [0.0, 1.0, b[1]], [0.0, -1.0, -b[3]]])
    image_H = np.ascontiguousarray(np.vstack([part_halfplanes(W, woff), outside]))
    image_parts = int(np.searchsorted(owner, len(world.obstacles)))
    scene = Scene(
        params=P, dynamics=int(DYNAMICS[s.dynamics]), k_nearest=int(s.k_nearest),
        goal_conditioned=bool(s.goal_conditioned), geodesic=bool(s.geodesic), field_n_theta=0,
        R=R, roff=roff, W=W, woff=woff, owner=owner, part_bounds=wb,
        grid=grid, grid_cells=grid_cells,
        fields=np.full((1, 1, 1, 1), 65535, dtype=np.uint16),
        lidar_angles=angles, lidar_grid=lgrid, lidar_cells=lcells, doors=_NO_DOORS if doors is None else doors,
    )  # fmt: skip
    RH, rbounds = _robot_arrays(R, roff)
    imaging = Imaging(
        params=P, H=image_H, woff=woff, part_bounds=wb, parts=image_parts, RH=RH, roff=roff, rbounds=rbounds,
    )  # fmt: skip
    return SceneBuild(radius=radius, slots=M, scene=scene, imaging=imaging)
