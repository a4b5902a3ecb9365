"""The seed's algorithms (sections F.1-F.5) and what only they need.

Shapes and queries with no notion of a world, a robot's motion or an environment:
``se2`` (poses), ``polygon`` (F.1: vertices and half-planes), ``decompose`` (convex
parts of a simple polygon), ``contact`` (F.2: the contact-based intersection test),
``cspace`` (F.3-F.4: the star algorithm and its theta-slices), ``gjk`` (F.5 in 2D),
``polyhedron`` (F.5 in 3D), ``batch`` (packed sets, many pairs per call), ``grid`` (the
broad phase near a point), ``lidar`` (rays against edges), ``raster`` (convex parts as
pixels) and ``crosscheck`` (pymunk as an independent judge).  Modules here import only
each other and the base modules of :mod:`polyworld` (``tests/test_layers.py``).
The public names are :mod:`polyworld`'s (``pw.Polygon``, ``pw.distance``, ...).
"""
