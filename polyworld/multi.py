"""The multi-robot environments' public names: ``polyworld.multi.parallel_env`` (a PettingZoo ``ParallelEnv``)
and ``polyworld.multi.vector_env`` (N of them in arrays, one kernel call per step).

The environments live in :mod:`polyworld.envs.multi` and :mod:`polyworld.envs.multi_vector`
(with the other environments); this module only re-exports them under their public
names, importing them (and pettingzoo) on first use.  It is the one module of ``polyworld`` that reaches
into ``polyworld.envs``; nothing else in ``polyworld`` imports it.
"""

from __future__ import annotations

__all__ = ["parallel_env", "vector_env", "MultiNavigateEnv", "MultiNavigateVectorEnv", "TASKS"]


def parallel_env(num_robots: int = 4, world="cluttered", robot=None, **kwargs):
    """Make the K-robot ParallelEnv: :func:`polyworld.envs.multi.parallel_env` (read its docstring)."""
    from polyworld.envs.multi import parallel_env as make  # raises DependencyNotInstalled without pettingzoo

    return make(num_robots=num_robots, world=world, robot=robot, **kwargs)


def vector_env(num_envs: int = 1, num_robots: int = 4, world="cluttered", robot=None, **kwargs):
    """Make N K-robot environments stepped by one kernel call: :func:`polyworld.envs.multi_vector.vector_env` (read
    :class:`~polyworld.envs.multi_vector.MultiNavigateVectorEnv`'s docstring); arrays of shape (N, K, ...)."""
    from polyworld.envs.multi_vector import vector_env as make  # raises DependencyNotInstalled without pettingzoo

    return make(num_envs=num_envs, num_robots=num_robots, world=world, robot=robot, **kwargs)


def __getattr__(name):
    if name in ("MultiNavigateEnv", "TASKS"):
        from polyworld.envs import multi

        return getattr(multi, name)
    if name == "MultiNavigateVectorEnv":
        from polyworld.envs import multi_vector

        return multi_vector.MultiNavigateVectorEnv
    raise AttributeError(f"module 'polyworld.multi' has no attribute {name!r}")
