"""Gymnasium environments of polyworld (imported as ``polyworld.envs``).

``import polyworld`` registers the IDs of :data:`polyworld._registration.ENV_IDS`; this
package holds the one environment class behind them, :class:`NavigateEnv`, loaded
lazily so that importing the package compiles nothing.
"""

from __future__ import annotations

from polyworld._registration import ENV_IDS

__all__ = ["NavigateEnv", "ENV_IDS"]


def __getattr__(name):
    if name == "NavigateEnv":
        from .navigate import NavigateEnv

        return NavigateEnv
    raise AttributeError(f"module 'polyworld.envs' has no attribute {name!r}")
