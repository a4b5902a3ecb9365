"""The contact-based intersection test for polygons (seed F.2, eqs. F.2-F.6).

A convex robot ``R`` at pose ``q = (x, y, theta)`` and a convex obstacle ``W`` touch
without overlapping (seed eq. F.2) only through two kinds of contact:

* **type A**: an edge ``E_i^R`` of the robot contains a vertex ``o_j`` of the obstacle.
  It can happen only when the applicability condition (seed eq. F.3)

  ``(o_{j-1} - o_j) . n_i^R(theta) >= 0  and  (o_{j+1} - o_j) . n_i^R(theta) >= 0``

  holds, and the contact bounds the configuration-space obstacle by the half-space
  (seed eq. F.4) ``f = n_i^R(theta) . (o_j - r_i(x, y, theta)) <= 0``;
* **type B**: an edge ``E_j^W`` of the obstacle contains a vertex ``r_i`` of the robot,
  applicable when (seed eq. F.5)

  ``(r_{i-1}(theta) - r_i(theta)) . n_j^W >= 0  and  (r_{i+1}(theta) - r_i(theta)) . n_j^W >= 0``

  with the half-space (seed eq. F.6) ``f = n_j^W . (r_i(x, y, theta) - o_j) <= 0``.

The configuration collides exactly when it lies in every applicable half-space (seed
F.2: "determining collision amounts to determining which i, j satisfy (F.3) or (F.5),
and then verifying (F.4) or (F.6)").  Non-convex shapes are split into convex parts and
collide when some pair of parts does (seed F.2, last paragraph).

Index conventions
-----------------
The seed counts from 1; polyworld counts from 0.  Vertices are those of the cleaned,
counter-clockwise :class:`~polyworld.geometry.polygon.Polygon` (``polygon.vertices``).  Edge ``i``
runs from vertex ``i`` to vertex ``i + 1`` (mod n), so the seed's ``E_k^R`` is robot
edge ``k - 1`` and its ``o_k`` is obstacle vertex ``k - 1``.  The normal of edge ``i``
is its unit outward normal (:attr:`Polygon.normals`).  The robot is given in its local
frame (vertices about its reference point) and ``r_i(x, y, theta) = Rot(theta) r_i +
(x, y)``; the obstacle is given in the world frame.

Frames and directions: every normal and half-space in this module is in the world frame
(the configuration plane ``(x, y)`` at a fixed ``theta`` for the half-spaces).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from polyworld._checks import convex, finite
from polyworld._numba import kernel
from polyworld.constants import REL_EPS, length_scale
from polyworld.errors import GeometryError
from polyworld.geometry.polygon import Polygon, as_polygon  # noqa: F401  (Polygon: used by the doctests)
from polyworld.geometry.se2 import as_pose, rotation

__all__ = ["Contact", "contacts", "intersects"]


# ---------------------------------------------------------------------- Contact
@dataclass(frozen=True, eq=False)
class Contact:
    """One applicable contact between a convex robot and a convex obstacle at ``theta``.

    Attributes
    ----------
    kind : str
        ``"A"``: robot edge ``E_i^R`` contains obstacle vertex ``o_j`` (seed F.3/F.4);
        ``"B"``: obstacle edge ``E_j^W`` contains robot vertex ``r_i`` (seed F.5/F.6).
    robot_index : int
        ``i``, 0-based: the robot *edge* (from vertex ``i`` to ``i + 1``) for kind A, the
        robot *vertex* for kind B.  The seed's 1-based index is ``robot_index + 1``.
    obstacle_index : int
        ``j``, 0-based: the obstacle *vertex* for kind A, the obstacle *edge* (from
        vertex ``j`` to ``j + 1``) for kind B.
    theta : float
        The robot heading at which the contact was found applicable.
    normal : ndarray, shape (2,)
        The normal in the half-space formula, world frame, unit, outward of its
        polygon: ``n_i^R(theta)`` (the robot's, rotated by ``theta``) for kind A,
        ``n_j^W`` (the obstacle's) for kind B.
    halfspace : ndarray, shape (3,)
        Row ``(a, b, c)`` of the contact's half-space in the configuration plane at
        ``theta``: ``f(x, y, theta) = a x + b y - c``, and the configuration lies in
        the half-space when ``a x + b y - c <= 0``.  ``(a, b)`` is the unit outward
        normal of the C-obstacle's edge: ``-n_i^R(theta)`` for kind A,
        ``n_j^W`` for kind B.
    robot_vertex : ndarray, shape (2,)
        ``r_i`` in the robot's local frame (the vertex in eqs. F.4 / F.6).
    obstacle_vertex : ndarray, shape (2,)
        ``o_j`` in the world frame.

    Notes
    -----
    For kind A, ``f = n_i^R(theta) . (o_j - Rot(theta) r_i - (x, y))`` (eq. F.4), so
    ``(a, b) = -n_i^R(theta)`` and ``c = n_i^R(theta) . (Rot(theta) r_i - o_j)``.
    For kind B, ``f = n_j^W . (Rot(theta) r_i + (x, y) - o_j)`` (eq. F.6), so
    ``(a, b) = n_j^W`` and ``c = n_j^W . (o_j - Rot(theta) r_i)``.  In both cases
    ``f`` is the signed distance (world units) by which the two features overlap
    along the normal, negative when they overlap.
    """

    kind: str
    robot_index: int
    obstacle_index: int
    theta: float
    normal: np.ndarray
    halfspace: np.ndarray
    robot_vertex: np.ndarray
    obstacle_vertex: np.ndarray

    def f(self, pose) -> float:
        """Evaluate the seed's ``f_ij`` (eq. F.4 for kind A, F.6 for kind B) at ``pose``.

        ``pose`` is ``(x, y)`` (at this contact's ``theta``) or ``(x, y, theta)``.  At
        another heading the same pair ``(i, j)`` is evaluated with the robot normal and
        vertex rotated to that heading; whether the contact is still *applicable*
        there is a separate question (ask :func:`contacts` at that heading).
        The configuration lies in the contact's half-space when ``f <= 0``.
        """
        p = np.asarray(pose, dtype=np.float64)
        if p.shape == (2,):
            if not np.all(np.isfinite(p)):
                raise GeometryError(f"pose (current value: {pose!r}) must be finite")
            x, y, theta = float(p[0]), float(p[1]), self.theta
        else:
            q = as_pose(pose)
            x, y, theta = float(q[0]), float(q[1]), float(q[2])
        Rot = rotation(theta)
        r = Rot @ self.robot_vertex + (x, y)
        o = self.obstacle_vertex
        if self.kind == "A":
            n = rotation(theta - self.theta) @ self.normal
            return float(n @ (o - r))
        return float(self.normal @ (r - o))

    def __repr__(self) -> str:
        a, b, c = (round(float(v), 6) + 0.0 for v in self.halfspace)
        if self.kind == "A":
            what = f"robot edge {self.robot_index} ∋ obstacle vertex {self.obstacle_index}"
        else:
            what = f"obstacle edge {self.obstacle_index} ∋ robot vertex {self.robot_index}"
        return f"Contact({self.kind}: {what}; {a!r} x + {b!r} y - {c!r} <= 0)"


def _readonly(a) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


def contacts(robot, obstacle, theta) -> list[Contact]:
    """List every applicable type A and type B contact at heading ``theta`` (seed F.2).

    Parameters
    ----------
    robot : Polygon or array_like, shape (n, 2)
        Convex robot, vertices in its local frame (about its reference point).
    obstacle : Polygon or array_like, shape (m, 2)
        Convex obstacle, world frame.
    theta : float
        Robot heading in radians.

    Returns
    -------
    list of Contact
        Type A contacts first (by robot edge ``i``), then type B (by obstacle edge
        ``j``), like the seed's tables.  The applicability conditions F.3 and F.5 are
        tested with equality included, up to ``REL_EPS * s`` world units (``s`` from
        :func:`polyworld.constants.length_scale`): when a robot edge is parallel to an
        obstacle edge, F.3 holds with equality at both ends of the obstacle edge (the
        seed: "F.3 is satisfied with equality when an edge of the obstacle is
        coincident with an edge of the robot"), and both contacts are listed; their
        half-spaces coincide.  Without parallel edges there are exactly ``n`` type A
        and ``m`` type B contacts, one per edge of the C-obstacle
        (:func:`polyworld.cobstacle`).

    Raises
    ------
    GeometryError
        If a shape is invalid or not convex (use the shapes' ``convex_parts()`` and
        take the contacts of each pair), or ``theta`` is not finite.

    See Also
    --------
    intersects : ``intersects(R, O, (x, y, theta))`` is true exactly when
        ``c.f((x, y)) <= 0`` (up to the tolerance) for every ``c`` in
        ``contacts(R, O, theta)``.
    polyworld.cobstacle : ``Polygon.from_halfplanes([c.halfspace for c in contacts(R, O, theta)])``
        equals ``cobstacle(R, O, theta)``.

    Examples
    --------
    The seed's figures F.6 and F.7: a triangle robot and a four-sided obstacle.
    With 0-based indices, the seed's pair ``E_1^R, o_4`` reads ``A 0 3``:

    >>> robot = Polygon([(0.0, -1.0), (1.0, -0.4), (-1.0, 1.0)])
    >>> obstacle = Polygon([(0.0, 0.0), (3.0, 0.5), (2.5, 2.5), (0.5, 2.0)])
    >>> C = contacts(robot, obstacle, 0.0)
    >>> [(c.kind, c.robot_index + 1, c.obstacle_index + 1) for c in C]  # the seed's table, 1-based
    [('A', 1, 4), ('A', 2, 1), ('A', 3, 3), ('B', 3, 1), ('B', 3, 2), ('B', 1, 3), ('B', 2, 4)]

    Figure F.7(a), the robot overlapping the obstacle: every half-space holds.

    >>> [c.f((1.5, 1.0)) <= 0 for c in C]
    [True, True, True, True, True, True, True]
    >>> intersects(robot, obstacle, (1.5, 1.0, 0.0))
    True

    Figure F.7(b), the robot beyond its first edge: only ``E_1^R, o_4`` fails.

    >>> [c.f((0.0, 2.8)) <= 0 for c in C]
    [False, True, True, True, True, True, True]
    >>> intersects(robot, obstacle, (0.0, 2.8, 0.0))
    False
    """
    R = convex(as_polygon(robot, "robot"), "robot", "use robot.convex_parts() and test each convex part")
    O = convex(as_polygon(obstacle, "obstacle"), "obstacle", "use obstacle.convex_parts() and test each convex part")
    t = finite(theta, "theta")
    Rot = rotation(t)
    Rw = R.vertices @ Rot.T  # r_i(0, 0, theta)
    NR = R.normals @ Rot.T  # n_i^R(theta)
    Ov = O.vertices
    NW = O.normals
    tol = REL_EPS * length_scale(Rw, Ov)
    n, m = Rw.shape[0], Ov.shape[0]
    out: list[Contact] = []
    # Type A, eq. F.3: o_j minimizes n_i^R . o over the obstacle (both neighbours no lower).
    dO_prev = np.roll(Ov, 1, axis=0) - Ov  # o_{j-1} - o_j
    dO_next = np.roll(Ov, -1, axis=0) - Ov  # o_{j+1} - o_j
    for i in range(n):
        ni = NR[i]
        ok = (dO_prev @ ni >= -tol) & (dO_next @ ni >= -tol)
        for j in np.nonzero(ok)[0].tolist():
            c = float(ni @ (Rw[i] - Ov[j]))  # eq. F.4: a x + b y - c with (a, b) = -n
            out.append(
                Contact("A", i, j, t, _readonly(ni + 0.0), _readonly([-ni[0] + 0.0, -ni[1] + 0.0, c]),
                        _readonly(R.vertices[i]), _readonly(Ov[j]))
            )
    # Type B, eq. F.5: r_i(theta) minimizes n_j^W . r over the robot.
    dR_prev = np.roll(Rw, 1, axis=0) - Rw
    dR_next = np.roll(Rw, -1, axis=0) - Rw
    for j in range(m):
        nj = NW[j]
        ok = (dR_prev @ nj >= -tol) & (dR_next @ nj >= -tol)
        for i in np.nonzero(ok)[0].tolist():
            c = float(nj @ (Ov[j] - Rw[i]))  # eq. F.6
            out.append(
                Contact("B", i, j, t, _readonly(nj), _readonly([nj[0], nj[1], c]),
                        _readonly(R.vertices[i]), _readonly(Ov[j]))
            )
    return out


# ---------------------------------------------------------------------- kernels
# Why a support query finds the applicable contact.  Eq. F.3 says that o_j is no
# higher than its two neighbours along n = n_i^R(theta):  n . o_{j-1} >= n . o_j and
# n . o_{j+1} >= n . o_j.  On a convex polygon the sequence j -> n . o_j is unimodal
# (it falls, then rises, around the boundary), so a vertex no higher than both its
# neighbours is a global minimum: o_j is the obstacle's support point in direction
# -n, s_W(-n) in the notation of seed eq. F.12.  Ties (two applicable o_j) happen only
# when an obstacle edge is perpendicular to n, i.e. parallel to E_i^R, and give the
# same value of f.  Hence the applicable type A contacts of edge i all give
#     f_i = n . (o_j - r_i) = min_j n . (o_j - r_i)          (eq. F.4),
# and likewise for type B:  f_j = min_i n_j^W . (r_i - o_j)  (eq. F.6).
# The configuration collides iff every f <= 0, i.e. iff no edge normal of either
# polygon separates them: the separating-axis theorem restricted to edge normals,
# which is exact for convex polygons (Ericson 2005, section 5.2.1).
#
# With n the un-normalized normal (e_y, -e_x) of edge e, f / |e| is the signed
# distance in world units, and the contact half-space counts as holding when
# f / |e| <= REL_EPS * s, tested without a square root as f <= 0 or
# f^2 <= (REL_EPS s)^2 |e|^2.  The scale s = max(1, |p_i|, |p_{i+1}|, |q_j|) (max-norm)
# is the magnitude of the coordinates that enter this f, hence of its round-off; it
# is computed only when f > 0 (most overlapping pairs never need it), and in a world
# of about 10 x 10 units it is within a factor 10 of length_scale() of the two shapes.
#
# Round-off: every dot product is taken with coordinate *differences* (o_j - r_i,
# edge vectors), which are small even when the shapes sit at 1e6: that is the shift to
# a local origin.  Cost: a scan of all vertex pairs is n * m + m * n multiply-adds
# with early exit, about as fast as the O(n + m) walk of the supports for the
# few-sided polygons of the environments; the walk wins clearly from about 10-gons
# on (_SCAN_MAX_PAIRS below, bench/contact.py).


#: Largest ``n * m`` for which :func:`_intersects_convex` scans all vertex pairs;
#: above it, the supports are found by the O(n + m) walk.  A performance switch, not
#: a tolerance: both give the same answer (tests/geometry/test_contact.py);
#: ``bench/contact.py`` times the two searches for n-gons of 4 to 32 vertices.
_SCAN_MAX_PAIRS = 64


@kernel(inline=True)
def _beyond(f, ex, ey, a, b):
    """Whether ``f = n . (q - p) > 0`` (``n`` of length ``|e|``) exceeds ``REL_EPS * s * |e|``.

    ``s = max(1, a, b)``, with ``a`` and ``b`` the magnitudes (max-norm) of the
    edge's and the vertex's coordinates.
    """
    if f <= 0.0:
        return False
    tol = REL_EPS * max(1.0, max(a, b))
    return f * f > tol * tol * (ex * ex + ey * ey)


@kernel(inline=True)
def _edge(P, i):
    """Edge ``i`` of the polygon ``P`` (n, 2): ``(i1, ex, ey)``, the index of its end vertex (0 after the last)
    and its vector ``e = p_{i1} - p_i``; its outward normal, CCW, is ``(e_y, -e_x)``, of length ``|e|``."""
    i1 = i + 1 if i + 1 < P.shape[0] else 0
    return i1, P[i1, 0] - P[i, 0], P[i1, 1] - P[i, 1]


@kernel(inline=True)
def _least(Q, nx, ny, px, py):
    """``(min_j n . (q_j - p), the first j that attains it)`` over the rows ``q_j`` of ``Q``.

    The applicable vertex of an edge of normal ``n`` through ``p`` and its ``f``
    (eqs. F.4, F.6), by a scan of all of ``Q``.
    """
    f = nx * (Q[0, 0] - px) + ny * (Q[0, 1] - py)
    jm = 0
    for j in range(1, Q.shape[0]):
        g = nx * (Q[j, 0] - px) + ny * (Q[j, 1] - py)
        if g < f:
            f = g
            jm = j
    return f, jm


@kernel(inline=True)
def _separated_scan(P, Q, pm):
    """Whether an edge normal of ``P`` separates ``Q``: ``min_j n_i . (q_j - p_i) > tol``.

    Eq. F.4 (P the robot) or F.6 (P the obstacle) at the applicable vertex, found
    by scanning all of ``Q``: n * m multiply-adds, early exit on the first
    separating edge.  ``pm`` is added to every coordinate magnitude of the scale
    (0 in the world frame; ``max(|x|, |y|)`` in a robot frame placed at ``(x, y)``).
    """
    n = P.shape[0]
    for i in range(n):
        i1, ex, ey = _edge(P, i)
        nx = ey  # outward normal of a CCW edge, length |e|
        ny = -ex
        px = P[i, 0]
        py = P[i, 1]
        f, jm = _least(Q, nx, ny, px, py)
        if f > 0.0:
            ma = pm + max(max(abs(px), abs(py)), max(abs(P[i1, 0]), abs(P[i1, 1])))
            mb = pm + max(abs(Q[jm, 0]), abs(Q[jm, 1]))
            if _beyond(f, ex, ey, ma, mb):
                return True
    return False


@kernel(inline=True)
def _separated_walk(P, Q, pm):
    """:func:`_separated_scan` with the applicable vertices found by a monotone walk.

    The support ``s_Q(-n_i)`` of the first edge is found by a scan; as ``i`` runs
    CCW, ``-n_i`` turns CCW by less than pi and its support moves CCW along ``Q``.
    Derivation: an edge of ``Q`` with outward normal at angle psi between the
    angles alpha of ``-n_i`` and beta of ``-n_{i+1}`` has direction at psi + pi/2,
    and ``n_{i+1} . e = -|e| sin(beta - psi) <= 0``: ``n_{i+1} . q`` falls along the
    way and the walk advances while it strictly falls, stopping at the first of two
    tied vertices (a parallel edge, same value of f).  The pointer goes once round
    ``Q``: O(n + m) in all; ``2 m`` steps cap it against round-off.
    """
    n = P.shape[0]
    m = Q.shape[0]
    nx = P[1, 1] - P[0, 1]
    ny = -(P[1, 0] - P[0, 0])
    j = _least(Q, nx, ny, 0.0, 0.0)[1]
    steps = 0
    for i in range(n):
        i1, ex, ey = _edge(P, i)
        nx = ey
        ny = -ex
        while steps < 2 * m:
            j1 = j + 1 if j + 1 < m else 0
            if nx * (Q[j1, 0] - Q[j, 0]) + ny * (Q[j1, 1] - Q[j, 1]) < 0.0:
                j = j1
                steps += 1
            else:
                break
        f = nx * (Q[j, 0] - P[i, 0]) + ny * (Q[j, 1] - P[i, 1])
        if f > 0.0:
            ma = pm + max(max(abs(P[i, 0]), abs(P[i, 1])), max(abs(P[i1, 0]), abs(P[i1, 1])))
            mb = pm + max(abs(Q[j, 0]), abs(Q[j, 1]))
            if _beyond(f, ex, ey, ma, mb):
                return True
    return False


@kernel
def _intersects_convex(R, O):
    """Whether convex CCW polygons ``R`` (n, 2) and ``O`` (m, 2), world frame, meet.

    The contact test of seed F.2: every robot edge ``i`` with its applicable obstacle
    vertex (eqs. F.3, F.4) and every obstacle edge ``j`` with its applicable robot
    vertex (eqs. F.5, F.6) must satisfy ``f <= REL_EPS * s * |e|`` (closed shapes:
    touching counts; ``s`` the magnitude of the coordinates involved, see above).
    Allocation-free.  Scans all vertex pairs when ``n * m <= _SCAN_MAX_PAIRS``,
    walks the supports otherwise.  The result does not depend on the order of the
    arguments.
    """
    if R.shape[0] * O.shape[0] <= _SCAN_MAX_PAIRS:
        # Type A (robot edges, F.3/F.4), then type B (obstacle edges, F.5/F.6).
        return not (_separated_scan(R, O, 0.0) or _separated_scan(O, R, 0.0))
    return not (_separated_walk(R, O, 0.0) or _separated_walk(O, R, 0.0))


@kernel
def _intersects_convex_pose(Rlocal, O, x, y, c, s):
    """:func:`_intersects_convex` for the robot ``Rlocal`` (local frame) placed at a pose.

    The robot's world vertices are ``r_i = Rot r_i^loc + p`` with ``Rot = [[c, -s],
    [s, c]]`` and ``p = (x, y)``.  Eq. F.4 becomes
    ``f = n_i(theta) . (o_j - p) - n_i^loc . r_i^loc`` and eq. F.6 becomes
    ``f = (Rot^T n_j^W) . r_i^loc + n_j^W . (p - o_j)``: one rotation per edge, and
    the differences ``o_j - p`` stay small for far-away shapes.  The tolerance is
    that of the world frame: a robot vertex counts with magnitude
    ``max(|x|, |y|) + |r_i^loc|_1``, a bound on its world coordinates.

    Up to ``n * m <= _SCAN_MAX_PAIRS`` all vertex pairs are scanned and nothing is
    allocated.  Larger pairs take the O(n + m) walk in the robot's frame: the
    obstacle is mapped there, ``o_j' = Rot^T (o_j - p)`` (one (m, 2) array; a rigid
    motion changes no f), with ``max(|x|, |y|)`` added to the magnitudes.
    """
    n = Rlocal.shape[0]
    m = O.shape[0]
    pm = max(abs(x), abs(y))
    if n * m > _SCAN_MAX_PAIRS:
        Ol = np.empty((m, 2))
        for j in range(m):
            dx = O[j, 0] - x
            dy = O[j, 1] - y
            Ol[j, 0] = c * dx + s * dy
            Ol[j, 1] = -s * dx + c * dy
        return not (_separated_walk(Rlocal, Ol, pm) or _separated_walk(Ol, Rlocal, pm))
    # Type A (F.3, F.4).
    for i in range(n):
        i1, lx, ly = _edge(Rlocal, i)
        kx = ly  # local outward normal, length |e|
        ky = -lx
        k = kx * Rlocal[i, 0] + ky * Rlocal[i, 1]  # n_i^loc . r_i^loc
        nx = c * kx - s * ky  # n_i(theta) = Rot n_i^loc
        ny = s * kx + c * ky
        f, jm = _least(O, nx, ny, x, y)
        f -= k
        if f > 0.0:
            ma = pm + max(abs(Rlocal[i, 0]) + abs(Rlocal[i, 1]), abs(Rlocal[i1, 0]) + abs(Rlocal[i1, 1]))
            if _beyond(f, lx, ly, ma, max(abs(O[jm, 0]), abs(O[jm, 1]))):
                return False
    # Type B (F.5, F.6).
    for j in range(m):
        j1, ex, ey = _edge(O, j)
        nx = ey
        ny = -ex
        mx = c * nx + s * ny  # Rot^T n_j^W
        my = -s * nx + c * ny
        f, im = _least(Rlocal, mx, my, 0.0, 0.0)
        f += nx * (x - O[j, 0]) + ny * (y - O[j, 1])
        if f > 0.0:
            ma = max(max(abs(O[j, 0]), abs(O[j, 1])), max(abs(O[j1, 0]), abs(O[j1, 1])))
            if _beyond(f, ex, ey, ma, pm + abs(Rlocal[im, 0]) + abs(Rlocal[im, 1])):
                return False
    return True


# ---------------------------------------------------------------------- public test
def intersects(robot, obstacle, pose=None) -> bool:
    """Whether two closed polygons meet, by the contact test of seed F.2.

    Parameters
    ----------
    robot : Polygon or array_like, shape (n, 2)
        The first shape, in its local frame; convex or not.
    obstacle : Polygon or array_like, shape (m, 2)
        The second shape, in the world frame; convex or not.
    pose : array_like (x, y, theta), optional
        Places the first shape: its vertices ``v`` go to ``Rot(theta) v + (x, y)``.
        ``None`` (the default) is the identity: both shapes are then in the world
        frame and the test is symmetric.

    Returns
    -------
    bool
        True when the shapes share a point; touching (at a vertex, along an edge)
        counts, up to ``REL_EPS * s`` world units with ``s`` the coordinate scale.
        For convex shapes this is: the configuration lies in every applicable
        contact half-space (eqs. F.3-F.6).  Non-convex shapes are split into convex
        parts (:meth:`Polygon.convex_parts`) and meet when some pair of parts does.

    Raises
    ------
    GeometryError
        For an invalid shape or a non-finite pose.

    See Also
    --------
    contacts : the applicable contacts and their half-spaces.
    polyworld.cobstacle : ``intersects(R, O, (x, y, t))`` equals
        ``cobstacle(R, O, t).contains((x, y))`` for convex shapes.

    Examples
    --------
    Two unit squares touching along an edge, then at a corner, then apart:

    >>> sq = Polygon.box(1, 1)
    >>> intersects(sq, sq, (1, 0, 0)), intersects(sq, sq, (1, 1, 0)), intersects(sq, sq, (1.001, 0, 0))
    (True, True, False)

    Rotated by 45 degrees the square reaches sqrt(1/2) from its centre:

    >>> intersects(sq, sq, (0.5 + math.sqrt(0.5) - 1e-9, 0, math.pi / 4))
    True
    """
    R = as_polygon(robot, "robot")
    O = as_polygon(obstacle, "obstacle")
    q = as_pose(pose)
    x, y, t = float(q[0]), float(q[1]), float(q[2])
    c, s = math.cos(t), math.sin(t)
    for Rp in R.convex_parts():
        Rv = Rp.vertices
        for Op in O.convex_parts():
            if _intersects_convex_pose(Rv, Op.vertices, x, y, c, s):
                return True
    return False
