"""polyworld: exact polygon geometry in SE(2) and Gymnasium environments built on it.

The geometry follows the seed appendix "Polyhedral Robots in Polyhedral Worlds"
(sections F.1-F.5): polygons as half-planes (:class:`Polygon`), the contact-based
intersection test (:func:`intersects`, :func:`contacts`), configuration-space obstacles
by the star algorithm (:func:`cobstacle`, :func:`cobstacle_slices`) and GJK distances in
2D and 3D (:func:`distance`, :func:`closest_points`, :func:`signed_distance`).

Layers as subpackages, dependencies pointing one way (checked on the AST of every
import by ``tests/test_layers.py``):

* :mod:`polyworld.geometry` — the seed's algorithms: shapes and queries, no notion of a
  world, a robot's motion or an environment;
* :mod:`polyworld.sim` — the world model built on them: worlds, seeded level families,
  moving obstacles, conservative motion, the planner and tasks;
* :mod:`polyworld.view` — drawing: renderer, plots and the keyboard player;
* base modules here — ``constants``, ``errors``, ``results`` and the private ``_checks``,
  ``_numba``, ``_team``, ``_registration``: imported by every layer, importing none;
* the Gymnasium environments live in :mod:`polyworld.envs` (``envs/`` in a checkout),
  above all of these; :mod:`polyworld.multi` is the public alias of its multi-robot
  ParallelEnv.

Public names are loaded lazily, so ``import polyworld`` is cheap: it registers the
environments (string entry points) and compiles nothing until a name is used.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS = {
    "GeometryError": "polyworld.errors",
    "PolyworldError": "polyworld.errors",
    "Polygon": "polyworld.geometry.polygon",
    "wrap_angle": "polyworld.geometry.se2",
    "transform_points": "polyworld.geometry.se2",
    "intersects": "polyworld.geometry.contact",
    "contacts": "polyworld.geometry.contact",
    "Contact": "polyworld.geometry.contact",
    "cobstacle": "polyworld.geometry.cspace",
    "cobstacle_slices": "polyworld.geometry.cspace",
    "cobstacle_parts": "polyworld.geometry.cspace",
    "distance": "polyworld.geometry.gjk",
    "closest_points": "polyworld.geometry.gjk",
    "signed_distance": "polyworld.geometry.gjk",
    "DistanceResult": "polyworld.geometry.gjk",
    "Polyhedron": "polyworld.geometry.polyhedron",
    "PolygonSet": "polyworld.geometry.batch",
    "PolyhedronSet": "polyworld.geometry.batch",
    "batch_distance": "polyworld.geometry.batch",
    "batch_intersects": "polyworld.geometry.batch",
    "distances_to_set": "polyworld.geometry.batch",
    "World": "polyworld.sim.world",
    "advance": "polyworld.sim.motion",
    "MovingObstacle": "polyworld.sim.moving",
    "advance_moving": "polyworld.sim.sweep",
    "cast_rays": "polyworld.geometry.lidar",
    "InfeasibleError": "polyworld.errors",
    "Planner": "polyworld.sim.planning",
    "TaskPool": "polyworld.sim.tasks",
    "clear_cache": "polyworld._numba",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name):
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'polyworld' has no attribute {name!r}")
    value = getattr(importlib.import_module(mod), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))


def _register():
    from . import _registration

    _registration.register_all()


_register()
