"""polyworld: exact polygon geometry in SE(2) and Gymnasium environments built on it.

The geometry follows the seed appendix "Polyhedral Robots in Polyhedral Worlds"
(sections F.1-F.5): polygons as half-planes (:class:`Polygon`), the contact-based
intersection test (:func:`intersects`, :func:`contacts`), configuration-space obstacles
by the star algorithm (:func:`cobstacle`, :func:`cobstacle_slices`) and GJK distances in
2D and 3D (:func:`distance`, :func:`closest_points`, :func:`signed_distance`).

Two layers, dependencies pointing one way:

* **geometry** — ``errors``, ``constants``, ``results``, ``se2``, ``polygon``,
  ``decompose``, ``contact``, ``cspace``, ``gjk``, ``polyhedron``, ``batch``,
  ``grid`` (a uniform grid over convex parts' boxes, the broad phase of queries near
  a point), ``crosscheck``, ``plot`` (and the private ``_checks``, ``_numba``): shapes and
  queries, no notion of a world, a robot's motion or an environment;
* **simulation** — ``world``, ``families`` (seeded level generators), ``motion``, ``moving``, ``sweep``, ``multisweep``, ``planning``, ``tasks``, ``lidar``,
  ``raster``, ``render`` and the Gymnasium environments of ``polyworld.envs`` (with
  ``multi``, the public name of the multi-robot ParallelEnv of ``polyworld.envs.multi``), built on the
  geometry.  Geometry modules never import them (``tests/geometry/test_layers.py``).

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
    "Polygon": "polyworld.polygon",
    "wrap_angle": "polyworld.se2",
    "transform_points": "polyworld.se2",
    "intersects": "polyworld.contact",
    "contacts": "polyworld.contact",
    "Contact": "polyworld.contact",
    "cobstacle": "polyworld.cspace",
    "cobstacle_slices": "polyworld.cspace",
    "cobstacle_parts": "polyworld.cspace",
    "distance": "polyworld.gjk",
    "closest_points": "polyworld.gjk",
    "signed_distance": "polyworld.gjk",
    "DistanceResult": "polyworld.gjk",
    "Polyhedron": "polyworld.polyhedron",
    "PolygonSet": "polyworld.batch",
    "PolyhedronSet": "polyworld.batch",
    "batch_distance": "polyworld.batch",
    "batch_intersects": "polyworld.batch",
    "distances_to_set": "polyworld.batch",
    "World": "polyworld.world",
    "advance": "polyworld.motion",
    "MovingObstacle": "polyworld.moving",
    "advance_moving": "polyworld.sweep",
    "cast_rays": "polyworld.lidar",
    "InfeasibleError": "polyworld.errors",
    "Planner": "polyworld.planning",
    "TaskPool": "polyworld.tasks",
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
