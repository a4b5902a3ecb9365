"""Root test configuration: doctests of ``envs/`` run in ``polyworld.envs``, never in a bare ``envs``.

``envs/`` is installed as ``polyworld.envs`` (pyproject's package-dir), but pytest's importlib
mode names a file by its path from the repository root, so the doctests of ``envs/*.py``
would import a second copy of each module as ``envs.<name>``.  A numba kernel first
compiled in that copy is cached under the module name ``envs...``, and every later process
that loads it from the cache fails (``ModuleNotFoundError: 'envs' is not a package``).
Registering the installed modules under those names first makes pytest reuse them.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys

import polyworld.envs

sys.modules.setdefault("envs", polyworld.envs)
for _m in pkgutil.iter_modules(polyworld.envs.__path__):
    sys.modules.setdefault(f"envs.{_m.name}", importlib.import_module(f"polyworld.envs.{_m.name}"))
