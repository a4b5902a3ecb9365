"""What :class:`~polyworld.geometry.polygon.Polygon` and :class:`~polyworld.geometry.polyhedron.Polyhedron` share.

Both hold their vertices as a read-only float64 array ``_v``; equality, hashing and
array conversion go by it, and both coerce user input the same way.
"""

from __future__ import annotations

import numpy as np

from polyworld.errors import GeometryError


class VertexShape:
    """Equality, hash and ``numpy.asarray`` by the vertex array ``_v``: equal shapes have equal vertices, in order."""

    __slots__ = ()

    def __eq__(self, other) -> bool:
        if not isinstance(other, type(self)):
            return NotImplemented
        return self._v.shape == other._v.shape and bool(np.array_equal(self._v, other._v))

    def __hash__(self) -> int:
        return hash(self._v.tobytes())

    def __array__(self, dtype=None, copy=None):
        return np.asarray(self._v, dtype=dtype)


def coerce(cls, shape, name: str, what: str | None = None, error: type[Exception] = GeometryError):
    """``shape`` as an instance of ``cls`` (an instance passes through; anything else is ``cls(shape)``).

    A ``GeometryError`` of the constructor is raised again as ``error`` with ``name`` in front,
    or with ``name (current value: shape) is not what`` when ``what`` is given.
    """
    if isinstance(shape, cls):
        return shape
    try:
        return cls(shape)
    except GeometryError as exc:
        where = name if what is None else f"{name} (current value: {shape!r}) is not {what}"
        raise error(f"{where}: {exc}") from None
