"""Configuration-space obstacles: the star algorithm (seed F.3) and SE(2) slices (seed F.4).

For a convex robot ``R`` (local frame) and a convex obstacle ``O`` (world frame), the
configuration-space obstacle at heading ``theta`` is the Minkowski difference (seed
eq. F.7)

    ``CO(theta) = O ⊖ R(0, 0, theta) = {o - r : o in O, r in Rot(theta) R}``,

and the robot at ``(x, y, theta)`` meets the obstacle exactly when ``(x, y)`` lies in
``CO(theta)``.  ``CO(theta)`` is convex and its boundary is made of the contact
half-spaces of seed F.2 (:func:`polyworld.contacts`): one edge with outward normal
``-n_i^R(theta)`` per type A contact and one with normal ``n_j^W`` per type B contact.

The star algorithm (seed F.3): negate the robot's edge normals, merge them with the
obstacle's edge normals by angle and scan; between two consecutive normals of the
merged list sits one vertex ``o_j - r_i(0, 0, theta)`` of ``CO(theta)``, with ``o_j`` the
obstacle vertex and ``r_i`` the robot vertex whose normal cones contain that gap.
Both lists are already sorted cyclically (the edges of a convex CCW polygon turn
left), so the merge is linear, like merging two sorted lists; no sort is needed.

A stack of slices ``CO(theta_k)`` over headings ``theta_k`` pictures the obstacle in
``Q = SE(2)`` (seed F.4, figure F.8): :func:`cobstacle_slices`, and
:func:`polyworld.view.plot.plot_cobstacle_slices` to draw it.
"""

from __future__ import annotations

import math  # noqa: F401  (used by the doctests)

import numpy as np

from polyworld._checks import convex, finite
from polyworld._numba import kernel
from polyworld.constants import ANGLE_EPS, REL_EPS
from polyworld.errors import GeometryError
from polyworld.geometry.polygon import Polygon, as_polygon

__all__ = ["cobstacle", "cobstacle_parts", "cobstacle_slices"]


# ---------------------------------------------------------------------- kernels
# The merge, written with edge vectors instead of normals.  The outward normal of a
# CCW edge is the edge vector turned clockwise by 90 degrees, so ordering normals by
# angle is ordering edge vectors by angle.  The edges of -Rot(theta) R are
# q_{i+1} - q_i = -(r_{i+1} - r_i) with q_i = -r_i: their normals are the negated robot
# normals of seed F.3, and -R is again convex and CCW (a point reflection is a
# rotation by pi).  CO = O + (-R) (Minkowski sum), whose edges are the edges of O and
# of -R sorted by angle (de Berg et al., "Computational Geometry", 3rd ed., 2008,
# section 13.3, algorithm MINKOWSKISUM).
#
# Start at the lowest vertex (leftmost among the lowest) of each polygon: o_j0 and
# q_i0 = -r_i0, with r_i0 the highest (rightmost among the highest) robot vertex.  Their
# sum is the lowest-leftmost vertex of CO, and from there each polygon's edge angles
# increase through [0, 2 pi).  At each step compare the current edges e^O and e^Q by
# the sign of the cross product e^O x e^Q: positive means e^Q turns left of e^O, so
# e^O comes first.  Within ANGLE_EPS of parallel, the two edges are one edge of CO:
# advance both, so that no collinear vertex is emitted (seed F.2: "F.3 is satisfied
# with equality when an edge of the obstacle is coincident with an edge of the
# robot").  After advancing a steps along O and b along R, the current vertex is
# o_{j0 + a} - r_{i0 + b}; it is emitted directly from the input vertices (seed F.3:
# the vertices are o_j - r_i and o_j - r_{i+1}, or o_j - r_i and o_{j+1} - r_i), never
# accumulated from edge vectors, so no round-off drifts.  The edge vectors are
# vertex differences, small for far-away shapes: the shift to a local origin.


@kernel
def _star(Rv, Ov, out):
    """Star algorithm (seed F.3): write the vertices of ``Ov ⊖ Rv`` into ``out``; return k.

    Parameters
    ----------
    Rv : (n, 2) float64
        Convex CCW robot vertices already rotated by theta, ``r_i(0, 0, theta)``.
    Ov : (m, 2) float64
        Convex CCW obstacle vertices, world frame.
    out : (>= n + m, 2) float64
        Receives the ``k <= n + m`` vertices of ``CO = {o - r}``, CCW, starting at
        the lowest (then leftmost) one, without repeated or collinear vertices
        (a vertex within ``REL_EPS * s`` of its neighbours' chord is dropped, as
        :class:`Polygon` would drop it; if that was the lowest vertex, the cycle
        starts at the next one).
    """
    n = Rv.shape[0]
    m = Ov.shape[0]
    # o_j0: lowest, then leftmost obstacle vertex.  r_i0: highest, then rightmost
    # robot vertex (the lowest-leftmost vertex of -R).
    j0 = 0
    for j in range(1, m):
        if Ov[j, 1] < Ov[j0, 1] or (Ov[j, 1] == Ov[j0, 1] and Ov[j, 0] < Ov[j0, 0]):
            j0 = j
    i0 = 0
    for i in range(1, n):
        if Rv[i, 1] > Rv[i0, 1] or (Rv[i, 1] == Rv[i0, 1] and Rv[i, 0] > Rv[i0, 0]):
            i0 = i
    eps2 = ANGLE_EPS * ANGLE_EPS
    a = 0  # steps taken along O
    b = 0  # steps taken along -R
    j = j0
    i = i0
    k = 0
    while a < m or b < n:
        out[k, 0] = Ov[j, 0] - Rv[i, 0]  # o_j - r_i(0, 0, theta)
        out[k, 1] = Ov[j, 1] - Rv[i, 1]
        k += 1
        j1 = j + 1 if j + 1 < m else 0
        i1 = i + 1 if i + 1 < n else 0
        if a == m:
            take_o = False
            take_r = True
        elif b == n:
            take_o = True
            take_r = False
        else:
            ux = Ov[j1, 0] - Ov[j, 0]  # e^O: edge j of the obstacle
            uy = Ov[j1, 1] - Ov[j, 1]
            vx = Rv[i, 0] - Rv[i1, 0]  # e^Q = -(r_{i+1} - r_i): edge i of -R
            vy = Rv[i, 1] - Rv[i1, 1]
            cr = ux * vy - uy * vx
            # |cr| <= ANGLE_EPS |e^O| |e^Q|, squared to spare a square root.
            parallel = cr * cr <= eps2 * (ux * ux + uy * uy) * (vx * vx + vy * vy)
            take_o = parallel or cr > 0.0  # obstacle normal n_j^W first: type B edge of CO
            take_r = parallel or cr < 0.0  # negated robot normal -n_i^R first: type A edge of CO
        if take_o:
            a += 1
            j = j1
        if take_r:
            b += 1
            i = i1
    # The last and first edges of CO may also be parallel within ANGLE_EPS (the start
    # is chosen by exact comparisons): then the start vertex is collinear; drop it.
    # [v_{k-1}, v_1, ..., v_{k-2}] is the cycle v_1 .. v_{k-1} read from v_{k-1}.
    if k >= 4:
        px = out[0, 0] - out[k - 1, 0]
        py = out[0, 1] - out[k - 1, 1]
        qx = out[1, 0] - out[0, 0]
        qy = out[1, 1] - out[0, 1]
        cr = px * qy - py * qx
        if cr * cr <= eps2 * (px * px + py * py) * (qx * qx + qy * qy) and px * qx + py * qy > 0.0:
            out[0, 0] = out[k - 1, 0]
            out[0, 1] = out[k - 1, 1]
            k -= 1
    # Far from the origin the emitted vertices carry round-off of about one ulp of
    # their coordinates (1e-10 at 1e6): a vertex between two edges that differ by
    # slightly more than ANGLE_EPS may then turn the wrong way.  Drop any vertex
    # within REL_EPS * s of the chord of its neighbours, the rule Polygon applies to
    # collinear vertices, so that the result is strictly convex in floating point.
    sc = 1.0
    for v in range(k):
        sc = max(sc, max(abs(out[v, 0]), abs(out[v, 1])))
    tol = REL_EPS * sc
    tol2 = tol * tol
    v = 0
    while v < k and k > 3:
        u = v - 1 if v > 0 else k - 1
        w = v + 1 if v + 1 < k else 0
        ax = out[v, 0] - out[u, 0]
        ay = out[v, 1] - out[u, 1]
        bx = out[w, 0] - out[v, 0]
        by = out[w, 1] - out[v, 1]
        cx = out[w, 0] - out[u, 0]
        cy = out[w, 1] - out[u, 1]
        cr = ax * by - ay * bx  # left turn at v; its distance from the chord u-w is cr / |w - u|
        if cr <= 0.0 or cr * cr <= tol2 * (cx * cx + cy * cy):
            for z in range(v, k - 1):
                out[z, 0] = out[z + 1, 0]
                out[z, 1] = out[z + 1, 1]
            k -= 1
            v = max(v - 1, 0)  # the previous vertex has a new neighbour: look again
        else:
            v += 1
    return k


@kernel
def _star_slices(Rlocal, Ov, cos_t, sin_t, out, counts):
    """:func:`_star` for each heading: ``out[t, :counts[t]]`` is ``CO(theta_t)``.

    ``Rlocal`` (n, 2) is the robot in its local frame, rotated here by
    ``[[cos_t[t], -sin_t[t]], [sin_t[t], cos_t[t]]]``; ``out`` has shape
    ``(T, n + m, 2)`` and ``counts`` shape ``(T,)``.
    """
    n = Rlocal.shape[0]
    work = np.empty((n, 2))
    for t in range(cos_t.shape[0]):
        c = cos_t[t]
        s = sin_t[t]
        for i in range(n):
            work[i, 0] = c * Rlocal[i, 0] - s * Rlocal[i, 1]
            work[i, 1] = s * Rlocal[i, 0] + c * Rlocal[i, 1]
        counts[t] = _star(work, Ov, out[t])


# ---------------------------------------------------------------------- wrappers
def _star_at(Rlocal: np.ndarray, Ov: np.ndarray, theta: float) -> Polygon:
    """One slice through the kernel: ``CO(theta)`` of convex CCW vertex arrays."""
    out = np.empty((1, Rlocal.shape[0] + Ov.shape[0], 2))
    counts = np.empty(1, dtype=np.int64)
    _star_slices(Rlocal, Ov, np.array([np.cos(theta)]), np.array([np.sin(theta)]), out, counts)
    return Polygon._from_clean(out[0, : counts[0]].copy())


def _convex_pair(robot, obstacle):
    hint = "the star algorithm needs convex shapes; use cobstacle_parts(robot, obstacle, theta) for non-convex ones"
    return (convex(as_polygon(robot, "robot"), "robot", hint), convex(as_polygon(obstacle, "obstacle"), "obstacle", hint))


def cobstacle(robot, obstacle, theta=0.0) -> Polygon:
    """Return the configuration-space obstacle ``CO(theta) = O ⊖ R(0, 0, theta)`` (seed F.3).

    Parameters
    ----------
    robot : Polygon or array_like, shape (n, 2)
        Convex robot, vertices in its local frame (about its reference point).
    obstacle : Polygon or array_like, shape (m, 2)
        Convex obstacle, world frame.
    theta : float, default 0.0
        Robot heading in radians.

    Returns
    -------
    Polygon
        ``{o - Rot(theta) r}``, world frame, CCW, starting at its lowest (then
        leftmost) vertex.  Its vertices are differences ``o_j - r_i(0, 0, theta)``
        of input vertices; it has at most ``n + m`` of them, fewer when edges are
        parallel (within ``ANGLE_EPS``), which then give one edge, or when a vertex
        lies within ``REL_EPS * s`` of the chord of its neighbours (collinear, the
        rule of :class:`Polygon`; ``s`` is the coordinate scale).  The robot at
        ``(x, y, theta)`` meets the obstacle iff ``(x, y)`` lies in it (closed).

    Raises
    ------
    GeometryError
        If a shape is invalid or not convex (use :func:`cobstacle_parts`), or if
        ``theta`` is not finite.

    See Also
    --------
    cobstacle_parts : non-convex shapes, one convex C-obstacle per pair of parts.
    polyworld.contacts : the same polygon as an intersection of contact half-spaces.

    Examples
    --------
    A unit square robot (centred) against a 2 x 1 box: the C-obstacle is the box
    grown by half a unit on each side, a 3 x 2 box, with no collinear vertex:

    >>> robot = Polygon.box(1, 1)
    >>> obstacle = Polygon.box(2, 1, center=(3, 0))
    >>> cobstacle(robot, obstacle).vertices.tolist()
    [[1.5, -1.0], [4.5, -1.0], [4.5, 1.0], [1.5, 1.0]]

    A triangle against a square: up to 3 + 4 vertices.

    >>> tri = Polygon([(0, 0), (1, 0), (0, 1)])
    >>> CO = cobstacle(tri, Polygon.box(2, 2), theta=0.3)
    >>> len(CO), round(CO.area, 6)
    (7, 8.912386)
    """
    R, O = _convex_pair(robot, obstacle)
    return _star_at(R.vertices, O.vertices, finite(theta, "theta"))


def cobstacle_parts(robot, obstacle, theta=0.0) -> list[Polygon]:
    """Return convex C-obstacles whose union is ``CO(theta)``, for any simple polygons.

    The robot and the obstacle are split into convex parts ``R_l`` and ``O_k``
    (:meth:`Polygon.convex_parts`); since ``R = ∪ R_l`` and ``O = ∪ O_k``,
    ``O ⊖ R = ∪_{k, l} O_k ⊖ R_l`` (seed F.2, last paragraph).  The robot's parts are
    taken in its local frame, so they turn with it.

    Returns
    -------
    list of Polygon
        ``cobstacle(R_l, O_k, theta)`` for every pair, robot parts outer, obstacle
        parts inner.  For convex inputs, a list of one polygon.  The pieces overlap
        in general; their union is the C-obstacle.

    Examples
    --------
    An L-shaped obstacle (two convex parts) and a square robot:

    >>> L = Polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    >>> parts = cobstacle_parts(Polygon.box(1, 1), L)
    >>> len(parts), all(P.is_convex for P in parts)
    (2, True)
    """
    R = as_polygon(robot, "robot")
    O = as_polygon(obstacle, "obstacle")
    t = finite(theta, "theta")
    Oparts = O.convex_parts()
    return [_star_at(Rp.vertices, Op.vertices, t) for Rp in R.convex_parts() for Op in Oparts]


def cobstacle_slices(robot, obstacle, thetas) -> list:
    """Return the stack of C-obstacle slices ``CO(theta_k)`` for each heading (seed F.4).

    Parameters
    ----------
    robot, obstacle : Polygon or array_like
        The robot (local frame) and the obstacle (world frame), convex or not.
    thetas : array_like of float, shape (T,)
        Headings in radians, finite.

    Returns
    -------
    list
        One entry per heading: a :class:`Polygon` when both shapes are convex (the
        whole stack is built by one kernel call), otherwise the list of convex parts
        of :func:`cobstacle_parts`.

    Raises
    ------
    GeometryError
        For an invalid shape, or ``thetas`` not a 1-D array of finite numbers.

    Examples
    --------
    A square robot turning next to a square obstacle: the slice grows from a
    2 x 2 square (area 4) at theta = 0 to an octagon at 45 degrees (area 2 + 2 sqrt 2):

    >>> S = cobstacle_slices(Polygon.box(1, 1), Polygon.box(1, 1), [0.0, math.pi / 4])
    >>> [(len(P), round(P.area, 6)) for P in S]
    [(4, 4.0), (8, 4.828427)]
    """
    R = as_polygon(robot, "robot")
    O = as_polygon(obstacle, "obstacle")
    try:
        T = np.array(thetas, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"thetas (current value: {thetas!r}) must be a 1-D array of numbers") from exc
    if T.ndim == 0:
        T = T.reshape(1)
    if T.ndim != 1:
        raise GeometryError(f"thetas must be a 1-D array of headings, got shape {T.shape}")
    bad = np.nonzero(~np.isfinite(T))[0]
    if bad.size:
        raise GeometryError(f"thetas {bad.tolist()} (values {T[bad].tolist()}) must be finite")
    if not (R.is_convex and O.is_convex):
        return [cobstacle_parts(R, O, t) for t in T.tolist()]
    out = np.empty((T.shape[0], R.n + O.n, 2))
    counts = np.empty(T.shape[0], dtype=np.int64)
    _star_slices(np.ascontiguousarray(R.vertices), O.vertices, np.cos(T), np.sin(T), out, counts)
    return [Polygon._from_clean(out[t, : counts[t]].copy()) for t in range(T.shape[0])]
