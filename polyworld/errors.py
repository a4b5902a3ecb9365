"""Exceptions raised by polyworld.

The hierarchy is small on purpose::

    PolyworldError
    ├── GeometryError (also a ValueError)   bad shapes, poses, half-planes
    └── InfeasibleError (also a RuntimeError)   a world admits no feasible task

Iterative solvers (GJK, EPA, conservative advancement) do not raise at their
iteration caps: they return their best bound and say so in their result's ``status``
(:class:`polyworld.results.Status`).

Messages name the offending value and say what is allowed, for example
``"vertex 3 is (nan, 1.0): coordinates must be finite"``.
"""

from __future__ import annotations

__all__ = ["PolyworldError", "GeometryError", "InfeasibleError"]


class PolyworldError(Exception):
    """Base class of every exception polyworld raises on purpose."""


class GeometryError(PolyworldError, ValueError):
    """A shape, pose or half-plane set that the geometry cannot accept."""


class InfeasibleError(PolyworldError, RuntimeError):
    """A world or layout admits no feasible task (or no placement) within the tries allowed."""
