"""Result types of the distance queries (2D and 3D)."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

__all__ = ["Status", "DistanceResult"]


class Status(enum.Enum):
    """How an iterative distance query ended."""

    #: Converged: the duality gap fell below the tolerance of ``constants.py``.
    CONVERGED = "converged"
    #: The support point repeated (no progress possible): the answer is exact to round-off.
    REPEATED_SUPPORT = "repeated_support"
    #: The shapes overlap (the origin lies in the Minkowski difference).
    OVERLAP = "overlap"
    #: The iteration cap was reached; the result is the best bound found.
    MAX_ITERATIONS = "max_iterations"


@dataclass(frozen=True)
class DistanceResult:
    """Closest points between two shapes A and B, all in the world frame.

    Attributes
    ----------
    distance : float
        ``|point_b - point_a|``; 0 when the shapes meet.  For
        :func:`polyworld.signed_distance` it is negative when they overlap, and
        then ``-distance`` is the penetration depth.
    point_a, point_b : ndarray, shape (d,)
        Witness points, on A and on B (d = 2 or 3).  When the shapes overlap
        (signed distance), each lies on its own shape's boundary and
        ``point_a - point_b = depth * normal`` with ``depth = -distance``: moving B
        by ``depth * normal`` brings ``point_b`` onto ``point_a`` and leaves the
        shapes touching.
    normal : ndarray, shape (d,)
        Unit vector from A towards B: ``(point_b - point_a) / distance`` when
        separated.  When they overlap, translating B by ``-distance * normal``
        (i.e. by the depth along ``normal``) separates them.  Zero vector when the
        shapes touch and the direction is undefined.
    iterations : int
        Iterations of the solver.
    status : Status
        How the solver ended.
    """

    distance: float
    point_a: np.ndarray
    point_b: np.ndarray
    normal: np.ndarray
    iterations: int
    status: Status
