"""The multi-robot environment's public name: ``polyworld.multi.parallel_env`` (a PettingZoo ``ParallelEnv``).

The environment lives in :mod:`polyworld.envs.multi` (with the other environments);
this module only re-exports it under its public name, importing it (and pettingzoo)
on first use.  It is the one module of ``polyworld`` that reaches
into ``polyworld.envs``; nothing else in ``polyworld`` imports it.
"""

from __future__ import annotations

__all__ = ["parallel_env", "MultiNavigateEnv", "TASKS"]


def parallel_env(num_robots: int = 4, world="cluttered", robot=None, **kwargs):
    """Make the K-robot ParallelEnv: :func:`polyworld.envs.multi.parallel_env` (read its docstring)."""
    from polyworld.envs.multi import parallel_env as make  # raises DependencyNotInstalled without pettingzoo

    return make(num_robots=num_robots, world=world, robot=robot, **kwargs)


def __getattr__(name):
    if name in ("MultiNavigateEnv", "TASKS"):
        from polyworld.envs import multi

        return getattr(multi, name)
    raise AttributeError(f"module 'polyworld.multi' has no attribute {name!r}")
