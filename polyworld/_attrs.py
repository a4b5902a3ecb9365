"""Read-only attributes over private slots: one line each in the class body, each with its own docstring.

``vertices = readonly("_v", np.ndarray, "Vertices, shape (n, 2).")`` stands for the
four-line ``@property`` that returns ``self._v``: the same attribute for users (read-only,
``help()`` and autodoc show its docstring and return type).  This module imports nothing,
so any module may use it.
"""

from __future__ import annotations

from operator import attrgetter

__all__ = ["readonly"]


def readonly(slot: str, returns, doc: str) -> property:
    """A read-only property returning ``self.<slot>``, documented by ``doc``, its return type ``returns``.

    ``returns`` is the type itself (not a string): it is shown as the property's type
    and resolved nowhere else.
    """
    get = attrgetter(slot)

    def fget(self):
        return get(self)

    fget.__doc__ = doc
    fget.__annotations__ = {"return": returns}
    return property(fget, doc=doc)
