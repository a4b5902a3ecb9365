"""Registration of the polyworld environments with Gymnasium (string entry points: lazy).

Registering imports neither numba nor :mod:`polyworld.envs.navigate`: each ID maps to
the string ``"polyworld.envs.navigate:NavigateEnv"`` and a set of keyword arguments,
and Gymnasium imports the module only when ``gym.make`` is called.  ``import
polyworld`` calls :func:`register_all`, and ``gym.register_envs(polyworld)`` works
too (it only needs the import).
"""

from __future__ import annotations

__all__ = [
    "register_all", "ENV_IDS", "CONFIGS", "ENTRY_POINT", "NAMESPACE", "DYNAMIC_IDS", "DYNAMIC_CONFIGS", "LEVEL_IDS",
    "LEVEL_CONFIGS",
]  # fmt: skip

NAMESPACE = "polyworld"

#: The one environment class behind every ID.
ENTRY_POINT = "polyworld.envs.navigate:NavigateEnv"

#: Batched vector environment: every ID gets it as ``vector_entry_point``
#: (``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``); set
#: it to None to register without one.
VECTOR_ENTRY_POINT: str | None = "polyworld.envs.vector:NavigateVectorEnv"

#: ID -> (keyword arguments of NavigateEnv, max_episode_steps), in the README's order.
CONFIGS: dict[str, tuple[dict, int]] = {
    "polyworld/Navigate-v0": ({"world": "cluttered", "dynamics": "holonomic"}, 250),
    "polyworld/NavigateUnicycle-v0": ({"world": "cluttered", "dynamics": "unicycle"}, 300),
    "polyworld/NavigateDiscrete-v0": ({"world": "cluttered", "action_type": "discrete"}, 250),
    "polyworld/NavigateLidar-v0": ({"world": "cluttered", "lidar_rays": 32}, 250),
    "polyworld/NavigateGoal-v0": ({"world": "cluttered", "goal_conditioned": True}, 250),
    "polyworld/NavigateCorridor-v0": ({"world": "corridor"}, 400),
    "polyworld/NavigateMaze-v0": ({"world": "maze"}, 500),
    "polyworld/NavigatePiano-v0": ({"world": "piano", "robot": "rod"}, 400),
    # v1: the observation ends with the pose (x, y in the world's bounds, cos and sin of the heading), as the fixed
    # mazes of Gymnasium-Robotics observe it; v0 stays the harder benchmark, whose local observation needs memory
    "polyworld/NavigateCorridor-v1": ({"world": "corridor", "observe_pose": True}, 400),
    "polyworld/NavigateMaze-v1": ({"world": "maze", "observe_pose": True}, 500),
}

#: Every registered environment ID of the static worlds, in the order of the README's table.
ENV_IDS: list[str] = list(CONFIGS)

#: IDs with moving obstacles: ID -> (keyword arguments, max_episode_steps), served by their own classes.
DYNAMIC_CONFIGS: dict[str, tuple[dict, int]] = {
    "polyworld/NavigateDynamic-v0": ({"world": "dynamic", "dynamics": "holonomic"}, 300),
}
DYNAMIC_ENTRY_POINT = "polyworld.envs.dynamic:NavigateDynamicEnv"
DYNAMIC_VECTOR_ENTRY_POINT = "polyworld.envs.dynamic:NavigateDynamicVectorEnv"
#: The IDs of DYNAMIC_CONFIGS.
DYNAMIC_IDS: list[str] = list(DYNAMIC_CONFIGS)

#: Level families (polyworld.sim.families): a new certified world every episode, Procgen's num_levels / start_level.
LEVEL_CONFIGS: dict[str, tuple[dict, int]] = {
    "polyworld/NavigateLevels-v0": ({"family": "clutter"}, 250),
    "polyworld/NavigateMazes-v0": ({"family": "mazes"}, 500),
    "polyworld/NavigateRooms-v0": ({"family": "rooms"}, 400),
    # the egocentric image over a window twice the default's side (8 x 8 units: two maze cells or a room and its
    # doors on every side) beside the vector: what a memoryless policy needs to see the way round a wall
    "polyworld/NavigateMazesImage-v0": (
        {"family": "mazes", "observation_mode": "image+vector", "image_size": 64, "image_extent": 8.0}, 500,
    ),
    "polyworld/NavigateRoomsImage-v0": (
        {"family": "rooms", "observation_mode": "image+vector", "image_size": 64, "image_extent": 8.0}, 400,
    ),
}
LEVEL_ENTRY_POINT = "polyworld.envs.levels:NavigateLevelsEnv"
LEVEL_VECTOR_ENTRY_POINT = "polyworld.envs.levels:NavigateLevelsVectorEnv"
#: The IDs of LEVEL_CONFIGS.
LEVEL_IDS: list[str] = list(LEVEL_CONFIGS)


#: IDs whose v0 stays a benchmark of its own beside a v1 (v0 observes no pose, so it needs memory): Gymnasium's
#: "out of date, consider upgrading" warning on ``gym.make`` of their v0 is silenced.
KEPT_V0 = ("polyworld/NavigateCorridor-v0", "polyworld/NavigateMaze-v0")


def register_all() -> None:
    """Register every polyworld environment ID (idempotent)."""
    import re
    import warnings

    from gymnasium.envs.registration import register, registry

    for env_id in KEPT_V0:
        warnings.filterwarnings("ignore", message=f".*The environment {re.escape(env_id)} is out of date",
                                category=DeprecationWarning)  # fmt: skip

    families = (
        (CONFIGS, ENTRY_POINT, VECTOR_ENTRY_POINT),
        (DYNAMIC_CONFIGS, DYNAMIC_ENTRY_POINT, DYNAMIC_VECTOR_ENTRY_POINT),
        (LEVEL_CONFIGS, LEVEL_ENTRY_POINT, LEVEL_VECTOR_ENTRY_POINT),
    )
    for configs, entry_point, vector_entry_point in families:
        extra = {} if vector_entry_point is None else {"vector_entry_point": vector_entry_point}
        for env_id, (kwargs, steps) in configs.items():
            if env_id in registry:
                continue
            register(id=env_id, entry_point=entry_point, max_episode_steps=steps, kwargs=dict(kwargs), **extra)
