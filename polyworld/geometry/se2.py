"""Poses in SE(2).

A pose is ``q = (x, y, theta)``.  ``R(q)`` rotates a shape's local vertices by
``theta`` about its local origin (the reference point) and then translates them by
``(x, y)``: ``R(q) v = Rot(theta) v + (x, y)`` with
``Rot(theta) = [[cos, -sin], [sin, cos]]``.  Rotations are carried as
``(cos theta, sin theta)`` so that a composed pose never re-evaluates trigonometry
on an accumulated angle.  Angles are wrapped to ``(-pi, pi]``.
"""

from __future__ import annotations

import math

import numpy as np

from polyworld._checks import as_pose
from polyworld._numba import kernel

__all__ = ["as_pose", "wrap_angle", "rotation", "transform_points", "inverse_transform_points"]


@kernel
def _wrap_angle(theta):
    """Wrap an angle to ``(-pi, pi]``."""
    t = theta + math.pi
    t = t - 2.0 * math.pi * math.floor(t / (2.0 * math.pi))  # in [0, 2 pi)
    if t <= 0.0:
        t += 2.0 * math.pi  # -pi maps to pi: the interval is (-pi, pi]
    return t - math.pi


def wrap_angle(theta):
    """Wrap an angle (or an array of angles) to ``(-pi, pi]``.

    Examples
    --------
    >>> round(wrap_angle(3 * math.pi / 2), 12) == round(-math.pi / 2, 12)
    True
    >>> wrap_angle(math.pi) == math.pi and wrap_angle(-math.pi) == math.pi
    True
    """
    a = np.asarray(theta, dtype=np.float64)
    t = a + np.pi
    t = t - 2.0 * np.pi * np.floor(t / (2.0 * np.pi))  # the same formula as _wrap_angle
    t = np.where(t <= 0.0, t + 2.0 * np.pi, t) - np.pi
    return float(t) if t.ndim == 0 else t


def rotation(theta: float) -> np.ndarray:
    """Return the 2 x 2 rotation matrix ``Rot(theta)``."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


@kernel(inline=True, allocates=False)
def _transform(V, x, y, c, s, out):
    """``out[i] = Rot V[i] + (x, y)`` with ``Rot = [[c, -s], [s, c]]``.

    The one placement of the package (motion, planning, GJK and batches all call it),
    so that every caller rounds a placed vertex the same way.
    """
    for i in range(V.shape[0]):
        vx = V[i, 0]
        vy = V[i, 1]
        out[i, 0] = c * vx - s * vy + x
        out[i, 1] = s * vx + c * vy + y


def transform_points(points, pose) -> np.ndarray:
    """Map local points to the world frame: ``R(q) p``.

    Examples
    --------
    >>> transform_points([[1.0, 0.0]], (1.0, 1.0, math.pi / 2)).round(12).tolist()
    [[1.0, 2.0]]
    """
    q = as_pose(pose)
    P = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return P @ rotation(q[2]).T + q[:2]


def inverse_transform_points(points, pose) -> np.ndarray:
    """Map world points to the local frame of pose ``q``: ``R(q)^-1 p``.

    Examples
    --------
    >>> inverse_transform_points([[1.0, 2.0]], (1.0, 1.0, math.pi / 2)).round(12).tolist()
    [[1.0, 0.0]]
    """
    q = as_pose(pose)
    P = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return (P - q[:2]) @ rotation(q[2])
