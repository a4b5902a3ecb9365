"""Every tolerance polyworld uses, in one place.

All lengths are in world units (a default world is about 10 x 10 units).  Where a
tolerance must follow the size of the numbers involved it is *relative*: it is
multiplied by a length scale ``s = max(1, max |coordinate|, extent)`` of the shapes
at hand, because float64 round-off grows with the magnitude of the coordinates
(one ulp at 1e6 is about 1.2e-10).  No other module defines an epsilon of its own,
and no epsilon hides in a default argument.

Warning: loosening these makes nearly touching shapes count as touching; tightening
them below a few hundred ulps makes touching shapes flicker between touching and not
under round-off.
"""

from __future__ import annotations

import math

__all__ = [
    "REL_EPS",
    "ANGLE_EPS",
    "GJK_MAX_ITERS",
    "GJK_REL_TOL",
    "EPA_MAX_ITERS",
    "EPA_REL_TOL",
    "HULL_REL_EPS",
    "LIDAR_GRID_PAD",
    "PART_GRID_PAD",
    "ROTATION_TOL",
    "TOUCH_BAND",
    "ADVANCE_MIN_STEP",
    "ADVANCE_MAX_ITERS",
    "CONTACT_SKIN",
    "PLAN_MARGIN",
    "LEVEL_CLEARANCE",
    "PLAN_MAX_EVALS",
    "EXPERT_HEADING_TOL",
    "EXPERT_POSITION_TOL",
    "length_scale",
]

#: Relative tolerance for lengths (dimensionless).  A length below
#: ``REL_EPS * s`` counts as zero: two vertices closer than that are the same vertex,
#: a vertex that far from the line of its neighbours is collinear with them, a point
#: that far outside a closed shape is on it.  1e-12 is about 4,500 ulps of float64:
#: far above round-off of the few operations in a predicate, far below any length a
#: user means (an edge 1e-3 long at coordinates 1e6 is still 1e9 times larger).
REL_EPS = 1e-12

#: Angle tolerance in radians for comparing edge-normal directions (star algorithm,
#: parallel-edge tests).  Normals closer than this count as parallel; 1e-12 rad over
#: a 10-unit edge moves its end by 1e-11 units, below ``REL_EPS`` scale effects.
ANGLE_EPS = 1e-12

#: GJK iteration cap.  GJK on polygons with n + m vertices converges in at most
#: n * m iterations in exact arithmetic and in practice in < 10; 64 is a cap against
#: cycling under round-off, never a normal way to stop.
GJK_MAX_ITERS = 64

#: GJK duality-gap tolerance (relative).  GJK stops when
#: ``|x_k|^2 - x_k . s(-x_k) <= GJK_REL_TOL * |x_k|^2`` (seed F.5, step 4, with a
#: relative gap, Ericson 2005 section 9.5.2).  1e-12 gives distances exact to about
#: 1e-6 relative in the worst case and to round-off for polygons (the support point
#: repeats first).
GJK_REL_TOL = 1e-12

#: EPA iteration cap (penetration depth, 2D and 3D).
EPA_MAX_ITERS = 128

#: EPA relative tolerance on the gap between the support value and the face
#: distance.
EPA_REL_TOL = 1e-10

#: Relative tolerance for 3D convex hulls: a point within ``HULL_REL_EPS * s`` of a
#: face plane lies on it (coplanar points do not create sliver faces).
HULL_REL_EPS = 1e-10

#: Padding of the lidar's culling grid (relative; polyworld.geometry.lidar.lidar_grid): each
#: edge is listed in every cell that its bounding box, grown by ``LIDAR_GRID_PAD * s``
#: world units, meets, and a ray stops walking cells once the next one starts that far
#: beyond its nearest hit.  It must exceed the round-off of a computed hit point and of
#: the cell traversal (a few ulps of the coordinates, ~1e-15 relative), so that culling
#: never drops an edge the brute force would hit; 1e-9 is a million times that, and
#: so small that it adds no measurable work.  Loosening it costs only speed.
LIDAR_GRID_PAD = 1e-9

#: Padding of the part grid (relative; polyworld.geometry.grid): a query for the box of half
#: side ``e`` about a point visits the cells that the box grown by ``PART_GRID_PAD * s``
#: world units meets, so that a part its caller's exact test keeps (a box gap or a
#: disc-to-box distance within ``e``, computed with a few ulps of round-off, ~1e-15
#: relative) is never left out.  As LIDAR_GRID_PAD: a million times the round-off,
#: no measurable work; loosening it costs only speed.
PART_GRID_PAD = 1e-9

#: Tolerance (dimensionless) for accepting a 3 x 3 matrix as a rotation: every entry
#: of ``R^T R - I`` must be within it (and ``det R > 0``).  A rotation built from
#: angles or quaternions in float64 is orthonormal to ~1e-15; 1e-9 accepts those and
#: matrices printed with 10 digits, and rejects scalings or shears a user did not mean.
ROTATION_TOL = 1e-9

#: Width in world units of the band around touching in which polyworld and pymunk
#: may disagree about collision.  pymunk computes in float64 too but through
#: different formulas (SAT with its own slop); within 1e-7 of touching either answer
#: is defensible.  Used by :mod:`polyworld.geometry.crosscheck` and its tests.
#: Measured (pymunk 7.4, 12,000 random pairs, most placed within 1e-13..1e-2 of
#: touching): every disagreement had ``|signed GJK distance| <= 3.5e-12`` at
#: coordinates below 5, ``<= 6.9e-12`` at 1e5, always polyworld "touching" (it counts
#: ``REL_EPS * s`` as touching) against pymunk "apart" (Chipmunk misses some exact
#: and round-off touching contacts; shapes_collide has no slop).  1e-7 keeps a wide
#: margin for coordinates up to ~1e4.
TOUCH_BAND = 1e-7

#: Conservative advancement: the smallest fraction of a step the robot advances
#: before it is declared in contact (dimensionless).  Stops Zeno behaviour when the
#: robot slides towards a wall.
ADVANCE_MIN_STEP = 1e-9

#: Conservative advancement iteration cap per step.
ADVANCE_MAX_ITERS = 64

#: Distance in world units at which conservative advancement stops short of an
#: obstacle: the robot halts at clearance CONTACT_SKIN, so that the contact test,
#: which counts touching as intersecting, reports no collision for a robot that
#: merely reached a wall.  1e-6 is 1e-7 of a default world and far above round-off
#: at its coordinates.
CONTACT_SKIN = 1e-6

#: Planner safety margin in world units (polyworld.sim.planning): every lattice node and
#: every certified motion of a plan keeps a clearance above PLAN_MARGIN from every
#: obstacle, so a follower that deviates from the plan by less than that (round-off,
#: the env's conservative advancement stopping CONTACT_SKIN short) never touches.
#: 0.01 is 1e-3 of a default world and a tenth of the default lattice step; passages
#: narrower than the robot plus 2 * PLAN_MARGIN are treated as closed.
PLAN_MARGIN = 0.01

#: Clearance in world units that the level families' certificates keep
#: (polyworld.sim.families): a site point's disk of radius ``robot radius +
#: LEVEL_CLEARANCE`` touches nothing, and a door is wider than the robot's width plus
#: twice it.  Twice PLAN_MARGIN, so that the lattice planner, which treats passages
#: narrower than the robot plus 2 * PLAN_MARGIN as closed, finds every certified
#: passage open too.
LEVEL_CLEARANCE = 0.02

#: Budget of clearance evaluations (GJK, seed F.5) for certifying one straight motion
#: of the planner by bisection (conservative advancement).  A motion still uncertified
#: when the budget runs out is rejected: conservative, never unsafe.
PLAN_MAX_EVALS = 256

#: Heading error (radians) under which the unicycle expert of the Navigate
#: environments drives along a planned segment instead of turning in place first.
#: float32 actions reach a heading to ~1e-8 rad; 1e-6 rad over a 10-unit drive drifts
#: 1e-5 units, a thousandth of PLAN_MARGIN, and the expert steers that back anyway.
EXPERT_HEADING_TOL = 1e-6

#: Distance (world units) to the end of a planned drive under which the unicycle
#: expert takes the drive as done: float32 speeds stop a drive ~1e-8 units short or
#: long, far below PLAN_MARGIN.
EXPERT_POSITION_TOL = 1e-6


def length_scale(*arrays) -> float:
    """Return ``max(1, max |coordinate|)`` over the given coordinate arrays.

    Multiply a relative tolerance by this scale to get a length tolerance fit for
    the magnitude of the coordinates.

    Examples
    --------
    >>> length_scale([[0.0, 2.0], [-3.0, 1.0]])
    3.0
    >>> length_scale([[0.1, 0.2]])
    1.0
    """
    import numpy as np

    s = 1.0
    for a in arrays:
        a = np.asarray(a, dtype=np.float64)
        if a.size:
            m = float(np.max(np.abs(a)))
            if math.isfinite(m) and m > s:
                s = m
    return s
