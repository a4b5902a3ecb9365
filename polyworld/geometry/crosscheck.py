"""Cross-check polyworld's 2D geometry against pymunk (Chipmunk2D).

pymunk computes collisions of convex polygons with algorithms and code of its own
(Chipmunk's GJK followed by EPA-style contact generation, in float64), so agreeing with
it is an independent check of polyworld's contact test (seed F.2,
:func:`polyworld.intersects`) and of GJK (seed F.5, :func:`polyworld.signed_distance`).
Shapes are built in pymunk from the same convex parts polyworld uses
(:meth:`Polygon.convex_parts`), placed by a pymunk body with the same pose
``q = (x, y, theta)``: pymunk maps a local vertex ``v`` to ``position + Rot(angle) v``,
which is ``R(q) v`` (DESIGN.md's convention).

Touching counts as intersecting in both libraries (closed shapes), but exactly at the
touching configuration each side decides with its own round-off.  A disagreement
counts only when polyworld's signed GJK distance is outside the band
``|d| <= TOUCH_BAND`` around touching (:data:`polyworld.constants.TOUCH_BAND`, whose
comment records what was measured here).

pymunk 7.4 pitfalls handled here:

* a shape holds only a *weak* reference to its body: :func:`to_pymunk` returns a list
  that also holds the body (:class:`PymunkParts`);
* a shape outside a :class:`pymunk.Space` must be told to ``cache_bb()`` after its body
  moves, or it collides with stale vertices (and a body-less shape segfaults there);
* ``Shape.shapes_collide`` raises ``AssertionError`` ("likely a bug in Pymunk") for
  shapes that do not touch: Chipmunk returns a contact set with zero points, which the
  Python wrapper asserts against.  No contact point means no contact (also when Python
  runs with ``-O`` and the assertion is skipped).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pymunk

from polyworld.constants import TOUCH_BAND
from polyworld.errors import GeometryError
from polyworld.geometry.polygon import Polygon, as_polygon
from polyworld.geometry.se2 import as_pose, transform_points

__all__ = [
    "PymunkParts",
    "to_pymunk",
    "pymunk_intersects",
    "pymunk_point_distance",
    "CrossCheck",
    "CrossCheckSummary",
    "compare",
    "check_many",
    "random_convex",
    "random_simple",
]


class PymunkParts(list):
    """A list of :class:`pymunk.Poly`, one per convex part, that keeps their body alive.

    Attributes
    ----------
    body : pymunk.Body
        The kinematic body all parts hang on, at the pose given to :func:`to_pymunk`
        (pymunk shapes reference their body only weakly).
    """

    def __init__(self, shapes, body: pymunk.Body):
        super().__init__(shapes)
        self.body = body

    def move(self, pose) -> None:
        """Place the body at ``pose = (x, y, theta)`` and refresh the parts' cached vertices."""
        q = as_pose(pose)
        self.body.position = (float(q[0]), float(q[1]))
        self.body.angle = float(q[2])
        for s in self:
            s.cache_bb()


def to_pymunk(polygon, pose=None) -> PymunkParts:
    """Build the convex parts of ``polygon`` as pymunk polygons at ``pose``.

    Parameters
    ----------
    polygon : Polygon or array_like, shape (n, 2)
        Convex or not; local frame when ``pose`` is given.
    pose : (x, y, theta), optional
        Where to place it; ``None`` is the identity.

    Returns
    -------
    PymunkParts
        A list of ``pymunk.Poly`` (radius 0, one per part of
        :meth:`Polygon.convex_parts`, vertices in the body's frame) with their
        bounding boxes cached; its ``body`` attribute holds the kinematic body.

    Examples
    --------
    >>> parts = to_pymunk(Polygon([(0, 0), (2, 0), (2, 2), (1, 1), (0, 2)]), pose=(1, 0, 0))
    >>> len(parts), parts.body.position
    (2, Vec2d(1.0, 0.0))
    >>> parts[0].bb.left >= 1.0
    True
    """
    P = as_polygon(polygon, "polygon")
    q = as_pose(pose)
    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    body.position = (float(q[0]), float(q[1]))
    body.angle = float(q[2])
    shapes = [pymunk.Poly(body, [tuple(map(float, v)) for v in part.vertices], radius=0.0) for part in P.convex_parts()]
    for s in shapes:
        s.cache_bb()
    return PymunkParts(shapes, body)


def _collide(a: pymunk.Shape, b: pymunk.Shape) -> bool:
    """pymunk's verdict for one pair of shapes (bounding boxes must be cached)."""
    if not a.bb.intersects(b.bb):
        return False
    try:
        cps = a.shapes_collide(b)
    except AssertionError:
        return False  # Chipmunk returned zero contact points: no contact
    return len(cps.points) > 0


def pymunk_intersects(A, B, pose=None) -> bool:
    """Whether pymunk finds closed polygons A (placed at ``pose``) and B colliding.

    Parameters
    ----------
    A, B : Polygon or array_like, shape (n, 2)
        Convex or not.  ``pose`` places A as in :func:`polyworld.intersects`; B is in
        the world frame.
    pose : (x, y, theta), optional

    Returns
    -------
    bool
        True when some pair of convex parts has a contact point in pymunk.

    Examples
    --------
    >>> sq = Polygon.box(1, 1)
    >>> pymunk_intersects(sq, sq, (0.5, 0, 0)), pymunk_intersects(sq, sq, (1.5, 0, 0))
    (True, False)
    """
    PA = to_pymunk(A, pose)
    PB = to_pymunk(B)
    return any(_collide(a, b) for a in PA for b in PB)


def pymunk_point_distance(P, point, pose=None) -> float:
    """pymunk's signed distance from ``point`` to polygon ``P``: positive outside, negative inside.

    Parameters
    ----------
    P : Polygon or array_like, shape (n, 2)
        Convex or not, placed at ``pose`` (identity by default).
    point : (x, y)
        World frame.
    pose : (x, y, theta), optional

    Returns
    -------
    float
        The minimum of ``shape.point_query(point).distance`` over the convex parts.
        Outside P this is the distance to P.  Inside, it is minus the depth of the
        point in the convex part where it is deepest: exact for convex P, a lower
        bound on the depth for non-convex P (parts meet along internal edges).

    Examples
    --------
    >>> sq = Polygon.box(2, 2)
    >>> pymunk_point_distance(sq, (3, 0)), pymunk_point_distance(sq, (0.5, 0))
    (2.0, -0.5)
    """
    p = np.asarray(point, dtype=np.float64)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise GeometryError(f"point (current value: {point!r}) must be two finite numbers (x, y)")
    parts = to_pymunk(P, pose)
    xy = (float(p[0]), float(p[1]))
    return float(min(s.point_query(xy).distance for s in parts))


@dataclass(frozen=True)
class CrossCheck:
    """polyworld's and pymunk's verdicts on one pair of shapes.

    Attributes
    ----------
    ours : bool
        :func:`polyworld.intersects` (the contact test, seed F.2).
    theirs : bool
        :func:`pymunk_intersects`.
    distance : float
        :func:`polyworld.signed_distance` (GJK, seed F.5): the distance when apart,
        minus the penetration depth when overlapping (deepest part pair), world units.
    within_band : bool
        ``|distance| <= band``: so close to touching that either verdict is right.
    agree : bool
        ``ours == theirs``.
    consistent : bool
        polyworld's contact test agrees with its own GJK outside the band
        (``distance > band`` implies not ``ours``; ``distance < -band`` implies
        ``ours``).
    """

    ours: bool
    theirs: bool
    distance: float
    within_band: bool
    agree: bool
    consistent: bool

    @property
    def ok(self) -> bool:
        """No disagreement outside the band, between the libraries or within polyworld."""
        return (self.agree or self.within_band) and self.consistent


def compare(A, B, pose=None, band: float = TOUCH_BAND) -> CrossCheck:
    """Compare polyworld and pymunk on whether A at ``pose`` meets B.

    Parameters
    ----------
    A, B : Polygon or array_like, shape (n, 2)
        Convex or not; ``pose`` places A (see :func:`polyworld.intersects`).
    pose : (x, y, theta), optional
    band : float
        Half-width of the band around touching, world units, where a disagreement
        does not count.  Pass :data:`~polyworld.constants.TOUCH_BAND` (the default) or
        a value from ``constants.py``.

    Returns
    -------
    CrossCheck

    Examples
    --------
    >>> sq = Polygon.box(1, 1)
    >>> c = compare(sq, sq, (1.25, 0, 0))
    >>> c.ours, c.theirs, round(c.distance, 12), c.ok
    (False, False, 0.25, True)
    >>> compare(sq, sq, (1.0, 0.0, 0.0)).within_band   # touching along an edge
    True
    """
    from polyworld.geometry.contact import intersects
    from polyworld.geometry.gjk import signed_distance

    if not (isinstance(band, (int, float, np.integer, np.floating)) and math.isfinite(band) and band >= 0):
        raise GeometryError(f"band (current value: {band!r}) must be a finite number >= 0")
    A = as_polygon(A, "A")
    B = as_polygon(B, "B")
    ours = bool(intersects(A, B, pose))
    theirs = pymunk_intersects(A, B, pose)
    d = float(signed_distance(A, B, pose).distance)
    within = abs(d) <= band
    consistent = within or (ours == (d < 0.0))
    return CrossCheck(ours, theirs, d, within, ours == theirs, consistent)


# ---------------------------------------------------------------------- random pairs
def _angles(rng: np.random.Generator, k: int) -> np.ndarray:
    """``k >= 3`` increasing angles from a random phase, with gaps proportional to
    uniform(0.6, 1.4) draws: every gap is at least 0.6 / (0.6 + 1.4 (k - 1)) of the
    turn (no near-repeated vertex) and, for ``k >= 4``, at most
    1.4 / (1.4 + 0.6 (k - 1)) < 1/2 of it (star-shaped about the origin)."""
    if k < 3:
        raise GeometryError(f"n (current value: {k!r}) must be at least 3")
    g = rng.uniform(0.6, 1.4, k)
    t = np.concatenate([[0.0], np.cumsum(g[:-1])]) * (2.0 * math.pi / g.sum())
    return t + rng.uniform(0.0, 2.0 * math.pi)


def random_convex(rng: np.random.Generator, n: int | None = None, scale: float = 1.0, pose=None) -> Polygon:
    """A random convex polygon: ``n`` points on a random ellipse (3 to 9 when ``n`` is None).

    Points on an ellipse are in convex position; the ellipse has semi-axes in
    ``[0.3, 1] * scale``, a random tilt, and its centre at the local origin, or at
    ``pose`` when given (the vertices are placed before the Polygon is built).
    """
    k = int(rng.integers(3, 10)) if n is None else int(n)
    t = _angles(rng, k)
    a, b = rng.uniform(0.3, 1.0, 2) * scale
    phi = rng.uniform(0.0, 2.0 * math.pi)
    P = np.column_stack([a * np.cos(t), b * np.sin(t)])
    c, s = math.cos(phi), math.sin(phi)
    P = P @ np.array([[c, s], [-s, c]])
    return Polygon(P if pose is None else transform_points(P, pose))


def random_simple(rng: np.random.Generator, n: int | None = None, scale: float = 1.0, pose=None) -> Polygon:
    """A random star-shaped (hence simple) polygon, usually non-convex (4 to 11 vertices).

    Angles sorted about the origin with every gap below pi (so the polygon is
    star-shaped about the origin), radii in ``[0.3, 1] * scale``; placed at ``pose``
    when given.
    """
    k = int(rng.integers(4, 12)) if n is None else int(n)
    t = _angles(rng, k)
    r = rng.uniform(0.3, 1.0, k) * scale
    P = np.column_stack([r * np.cos(t), r * np.sin(t)])
    return Polygon(P if pose is None else transform_points(P, pose))


@dataclass
class CrossCheckSummary:
    """Counts from :func:`check_many`.

    Attributes
    ----------
    n : int
        Pairs compared.
    agree : int
        Pairs where polyworld and pymunk give the same verdict.
    within_band : int
        Pairs with ``|signed distance| <= band``.
    disagree_in_band : int
        Pairs where the libraries disagree inside the band (allowed).
    max_disagreement_distance : float
        Largest ``|signed distance|`` among the disagreeing pairs (0 if none): how
        far from touching the libraries started to differ.
    intersecting : int
        Pairs polyworld finds intersecting.
    failures : list of tuple
        ``(A, B, pose, CrossCheck)`` for every pair that is not ``ok``; empty when
        everything agrees outside the band.
    """

    n: int = 0
    agree: int = 0
    within_band: int = 0
    disagree_in_band: int = 0
    max_disagreement_distance: float = 0.0
    intersecting: int = 0
    failures: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failures


def check_many(rng_or_seed, n: int, convex: bool = True, band: float = TOUCH_BAND) -> CrossCheckSummary:
    """Compare polyworld and pymunk on ``n`` random pairs, many of them near touching.

    Each pair is a random A (local frame) and B (world frame, near the origin);
    A's pose is random, then for three pairs in four it is shifted along the GJK
    normal to a target signed distance: 0 exactly (a quarter of the pairs), or
    ``+-10**u`` with ``u`` uniform in ``[-13, -2]`` (half of them).  Shifting A by
    ``(d - target)`` along the unit normal from A towards B gives distance ``target``
    exactly for ``target >= 0`` (distances change at most as fast as the translation,
    and the slab between the separating lines shrinks exactly that fast) and an
    overlap of about ``|target|`` otherwise; the recorded distance is recomputed.

    Parameters
    ----------
    rng_or_seed : numpy.random.Generator or int
    n : int
        Number of pairs.
    convex : bool
        Convex shapes (:func:`random_convex`) or star-shaped, usually non-convex ones
        (:func:`random_simple`, one in four pairs mixes in a convex shape).
    band : float
        See :func:`compare`.

    Returns
    -------
    CrossCheckSummary

    Examples
    --------
    >>> s = check_many(0, 20)
    >>> s.n, s.ok
    (20, True)
    """
    from polyworld.geometry.gjk import signed_distance

    rng = rng_or_seed if isinstance(rng_or_seed, np.random.Generator) else np.random.default_rng(rng_or_seed)
    if int(n) != n or n < 0:
        raise GeometryError(f"n (current value: {n!r}) must be an integer >= 0")
    out = CrossCheckSummary()
    for _ in range(int(n)):
        qb = (rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-math.pi, math.pi))
        if convex:
            A, B = random_convex(rng), random_convex(rng, pose=qb)
        else:
            A = random_simple(rng)
            B = random_simple(rng, pose=qb) if rng.random() < 0.75 else random_convex(rng, pose=qb)
        q = np.array([rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-math.pi, math.pi)])
        u = rng.random()
        if u < 0.75:
            target = 0.0 if u < 0.25 else float(rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-13, -2))
            r = signed_distance(A, B, q)
            if np.any(r.normal != 0.0):
                q[:2] += (r.distance - target) * r.normal
        c = compare(A, B, q, band)
        out.n += 1
        out.agree += c.agree
        out.within_band += c.within_band
        out.intersecting += c.ours
        if not c.agree:
            out.max_disagreement_distance = max(out.max_disagreement_distance, abs(c.distance))
            out.disagree_in_band += c.within_band
        if not c.ok:
            out.failures.append((A, B, tuple(q.tolist()), c))
    return out
