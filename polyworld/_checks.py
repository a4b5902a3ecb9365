"""Input checks shared by the public functions: one wording for each kind of bad value.

Each check takes the value first and the name the caller knows it by second, returns
the value converted, and raises :class:`polyworld.errors.GeometryError` (a
``ValueError``) naming the value and what is allowed.  This module imports nothing of
polyworld but its errors, so any module may use it.
"""

from __future__ import annotations

import math

import numpy as np

from polyworld.errors import GeometryError

__all__ = ["finite", "positive", "nonneg", "count", "as_pose", "as_vector3", "as_points", "convex"]


def _float(value) -> float:
    if isinstance(value, bool):
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def finite(value, name: str) -> float:
    """``value`` as a finite float.

    >>> finite(2, "theta")
    2.0
    >>> finite("a", "theta")
    Traceback (most recent call last):
    ...
    polyworld.errors.GeometryError: theta (current value: 'a') must be a finite number
    """
    v = _float(value)
    if not math.isfinite(v):
        raise GeometryError(f"{name} (current value: {value!r}) must be a finite number")
    return v


def positive(value, name: str) -> float:
    """``value`` as a positive finite float (booleans refused)."""
    v = _float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise GeometryError(f"{name} (current value: {value!r}) must be a positive finite number")
    return v


def nonneg(value, name: str) -> float:
    """``value`` as a finite float ``>= 0`` (booleans refused)."""
    v = _float(value)
    if not (math.isfinite(v) and v >= 0.0):
        raise GeometryError(f"{name} (current value: {value!r}) must be a finite number >= 0")
    return v


def count(value, name: str) -> int:
    """``value`` as an int ``>= 0`` (an integer type: no floats, no booleans)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise GeometryError(f"{name} (current value: {value!r}) must be an integer >= 0")
    return int(value)


def as_pose(pose, name: str = "pose") -> np.ndarray:
    """Validate ``pose`` and return it as a float64 array ``(x, y, theta)``.

    ``None`` means the identity pose.

    Examples
    --------
    >>> as_pose((1, 2, 0.5)).tolist()
    [1.0, 2.0, 0.5]
    >>> as_pose(None).tolist()
    [0.0, 0.0, 0.0]
    """
    if pose is None:
        return np.zeros(3)
    return as_vector3(pose, name, "be a sequence (x, y, theta) of numbers", "have exactly three entries (x, y, theta)")


def as_vector3(value, name: str, must: str, must_shape: str) -> np.ndarray:
    """``value`` as a finite float64 array of shape (3,); an error says that ``name`` must ``must``
    (not numbers), must ``must_shape`` (another shape) or must be finite.

    >>> as_vector3([1, 2, 3], "center", "be three numbers (x, y, z)", "be three numbers (x, y, z)").tolist()
    [1.0, 2.0, 3.0]
    >>> as_vector3([1, 2], "center", "be three numbers (x, y, z)", "be three numbers (x, y, z)")
    Traceback (most recent call last):
    ...
    polyworld.errors.GeometryError: center (current value: [1, 2]) must be three numbers (x, y, z), got shape (2,)
    """
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"{name} (current value: {value!r}) must {must}") from exc
    if a.shape != (3,):
        raise GeometryError(f"{name} (current value: {value!r}) must {must_shape}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise GeometryError(f"{name} (current value: {tuple(a.tolist())}) must be finite")
    return a


def as_points(value, name: str, ncols=(2,), min_rows: int = 0) -> np.ndarray:
    """``value`` as a finite float64 ``(n, k)`` array with ``k`` in ``ncols`` and
    ``n >= min_rows``; an empty input is a ``(0, ncols[0])`` array when ``min_rows`` is 0.

    >>> as_points([[0, 1], [2, 3]], "trail").shape
    (2, 2)
    >>> as_points([[0, 1, 2]], "trail")
    Traceback (most recent call last):
    ...
    polyworld.errors.GeometryError: trail must have shape (n, 2), got shape (1, 3)
    """
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"{name} (current value: {value!r}) must be an array of numbers") from exc
    if a.size == 0 and min_rows == 0:
        return np.zeros((0, ncols[0]))
    if a.ndim != 2 or a.shape[1] not in ncols:
        shapes = " or ".join(f"(n, {k})" for k in ncols)
        raise GeometryError(f"{name} must have shape {shapes}, got shape {a.shape}")
    if a.shape[0] < min_rows:
        raise GeometryError(f"{name} must have at least {min_rows} rows, got {a.shape[0]}")
    bad = np.nonzero(~np.all(np.isfinite(a), axis=1))[0]
    if bad.size:
        raise GeometryError(
            f"{name} rows {bad.tolist()} are not finite (current values: {a[bad].tolist()}): coordinates must be finite"
        )
    return a


def convex(P, name: str, hint: str):
    """``P`` (a :class:`polyworld.geometry.polygon.Polygon`) if it is convex; otherwise an error
    listing its reflex vertices and ``hint``, what to do instead."""
    if not P.is_convex:
        raise GeometryError(f"{name} is not convex (reflex vertices {P.reflex_vertices().tolist()}): {hint}")
    return P
