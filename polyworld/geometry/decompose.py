"""Convex decomposition of a simple polygon: ear clipping, then Hertel-Mehlhorn merging.

The seed handles non-convex robots and obstacles by partitioning them into convex
polygons ``{R_l}`` and ``{W_k}`` and testing every pair (seed F.2, last paragraph).
This module produces that partition in two steps.

1. **Ear clipping** (Meisters' two-ears theorem, 1975; O'Rourke, "Computational Geometry in
   C", 2nd ed. 1998, section 1.6).  A vertex ``b`` with neighbours ``a`` and ``c`` is
   an *ear* when it is strictly convex and the closed triangle ``a b c`` contains no
   other vertex of the remaining polygon; then ``a c`` is an interior diagonal, and
   cutting the triangle off leaves a simple polygon with one vertex fewer.  The test
   is closed with a tolerance: a vertex within ``REL_EPS * s`` of the triangle counts
   as inside, so a diagonal never grazes the boundary.  Among the ears the one with
   the smallest interior angle is cut first, which keeps slivers away.
2. **Hertel-Mehlhorn merging** (Hertel & Mehlhorn 1983; O'Rourke 1998, section 2.5).
   Each diagonal of the triangulation is removed when both its endpoints stay convex
   in the merged piece.  A diagonal that stays is *essential* at one of its endpoints,
   which must be reflex, and a reflex vertex has at most two essential diagonals, so
   at most ``2 r`` diagonals and ``2 r + 1`` convex pieces remain for ``r`` reflex
   vertices (and at most four times the optimum, O'Rourke's Theorem 2.5.1).

A merged piece can end with a vertex at exactly 180 degrees (the two sides of the
removed diagonal line up); such vertices are dropped, so every piece satisfies the
:class:`~polyworld.geometry.polygon.Polygon` invariants exactly: counter-clockwise, no repeated
vertex, no collinear vertex (with Polygon's own test and a tolerance at least as
strict), strictly convex.

The turn test used throughout is the one of :mod:`polyworld.geometry.polygon`: with
``ac = c - a``, the vertex ``b`` turns left (convex, CCW) by
``turn = (b - a) x (c - a)``; ``|turn| / |ac|`` is the distance of ``b`` from the line
``a c``, and ``b`` is collinear when that distance is at most ``tol = REL_EPS * s``.
"""

from __future__ import annotations

import math

import numpy as np

from polyworld._numba import kernel
from polyworld.constants import REL_EPS, length_scale
from polyworld.errors import GeometryError

__all__ = ["convex_decomposition", "triangulate"]


# ---------------------------------------------------------------------- kernels
@kernel
def _turn(X, a, b, c):
    """``(b - a) x (c - a)`` (positive when ``a b c`` turns left) and ``|c - a|``."""
    acx = X[c, 0] - X[a, 0]
    acy = X[c, 1] - X[a, 1]
    return (X[b, 0] - X[a, 0]) * acy - (X[b, 1] - X[a, 1]) * acx, math.hypot(acx, acy)


@kernel
def _is_ear(X, prv, nxt, b, tol, s):
    """Whether vertex ``b`` of the remaining polygon is an ear.

    ``b`` must turn left by more than ``tol`` (distance from the line of its
    neighbours), and no other remaining vertex ``p`` may lie in the triangle
    ``a b c``.  With ``s = tol`` (the closed test) a vertex counts as inside when its
    signed distance to every side is at least ``-tol`` (within ``tol`` outside still
    counts); with ``s = -tol`` only when it is strictly inside by more than ``tol``
    (the fallback for nearly degenerate input, used only when no ear passes the closed
    test).  ``s`` is a float rather than a flag so that the callers' constants do not
    compile one specialization each (numba types a constant argument as a literal).
    """
    a = prv[b]
    c = nxt[b]
    turn, lac = _turn(X, a, b, c)
    if not turn > tol * lac:
        return False
    ax, ay = X[a, 0], X[a, 1]
    bx, by = X[b, 0], X[b, 1]
    cx, cy = X[c, 0], X[c, 1]
    # Sides of the CCW triangle: a->b, b->c, c->a; p is left of side u->w when
    # (w - u) x (p - u) >= 0, and that cross product is |w - u| times the distance.
    lab = math.hypot(bx - ax, by - ay)
    lbc = math.hypot(cx - bx, cy - by)
    p = nxt[c]
    while p != a:
        px, py = X[p, 0], X[p, 1]
        if (
            (bx - ax) * (py - ay) - (by - ay) * (px - ax) >= -s * lab
            and (cx - bx) * (py - by) - (cy - by) * (px - bx) >= -s * lbc
            and (ax - cx) * (py - cy) - (ay - cy) * (px - cx) >= -s * lac
        ):
            return False
        p = nxt[p]
    return True


@kernel
def _angle(X, prv, nxt, b):
    """Interior angle at ``b`` in ``[0, pi]`` for a left turn (the ear's sharpness)."""
    a = prv[b]
    c = nxt[b]
    ux, uy = X[a, 0] - X[b, 0], X[a, 1] - X[b, 1]
    wx, wy = X[c, 0] - X[b, 0], X[c, 1] - X[b, 1]
    return math.atan2(abs(ux * wy - uy * wx), ux * wx + uy * wy)


@kernel
def _ear_clip(X, tol):
    """Triangulate the simple CCW polygon ``X`` by ear clipping (O'Rourke 1998, 1.6).

    Returns an int64 array of shape (k, 3), each row the vertex indices of a CCW
    triangle, ``k <= n - 2`` (a vertex that is collinear with its neighbours in the
    remaining polygon, and is never an ear, may be cut without a triangle when no ear
    is left; it lies within ``tol`` of the new edge).

    Cutting ear ``b`` changes the ear status of its neighbours only (O'Rourke 1998,
    1.6.4); if no ear is flagged, every status is recomputed before the fallbacks:
    (1) cut a collinear vertex, (2) the open triangle test, (3) cut the vertex that
    turns left the most.  The fallbacks serve round-off on nearly degenerate input;
    exact arithmetic never needs them (two-ears theorem).
    """
    n = X.shape[0]
    prv = np.empty(n, np.int64)
    nxt = np.empty(n, np.int64)
    for i in range(n):
        prv[i] = (i - 1 + n) % n
        nxt[i] = (i + 1) % n
    ear = np.zeros(n, np.bool_)
    score = np.zeros(n)
    for i in range(n):
        ear[i] = _is_ear(X, prv, nxt, i, tol, tol)
        score[i] = _angle(X, prv, nxt, i)
    tris = np.empty((max(n - 2, 0), 3), np.int64)
    k = 0
    m = n
    # np.int64, not a literal 0: numba would compile _turn, _is_ear and _angle once more
    # for a literal vertex index (the loop variable is typed 0 before it is typed int64)
    start = np.int64(0)
    while m > 3:
        best = -1
        for attempt in range(2):
            bs = np.inf
            j = start
            for _ in range(m):
                if ear[j] and score[j] < bs:
                    best = j
                    bs = score[j]
                j = nxt[j]
            if best >= 0 or attempt == 1:
                break
            j = start
            for _ in range(m):
                ear[j] = _is_ear(X, prv, nxt, j, tol, tol)
                score[j] = _angle(X, prv, nxt, j)
                j = nxt[j]
        emit = True
        if best < 0:
            # Fallback 1: a vertex collinear with its neighbours (|turn| <= tol |ac|).
            j = start
            for _ in range(m):
                turn, lac = _turn(X, prv[j], j, nxt[j])
                if abs(turn) <= tol * lac:
                    best = j
                    emit = False
                    break
                j = nxt[j]
        if best < 0:
            # Fallback 2: the open triangle test.
            j = start
            for _ in range(m):
                if _is_ear(X, prv, nxt, j, tol, -tol):
                    best = j
                    break
                j = nxt[j]
        if best < 0:
            # Fallback 3: the vertex that turns left the most.
            bt = 0.0
            j = start
            for _ in range(m):
                turn, lac = _turn(X, prv[j], j, nxt[j])
                if turn > bt * lac:
                    best = j
                    bt = turn / lac
                j = nxt[j]
        if best < 0:
            break  # nothing turns left: no area left to cover
        a = prv[best]
        c = nxt[best]
        if emit:
            tris[k, 0] = a
            tris[k, 1] = best
            tris[k, 2] = c
            k += 1
        nxt[a] = c
        prv[c] = a
        ear[best] = False
        m -= 1
        for v in (a, c):
            ear[v] = _is_ear(X, prv, nxt, v, tol, tol)
            score[v] = _angle(X, prv, nxt, v)
        start = c
    if m == 3:
        a = prv[start]
        c = nxt[start]
        turn, lac = _turn(X, a, start, c)
        if turn > tol * lac:
            tris[k, 0] = a
            tris[k, 1] = start
            tris[k, 2] = c
            k += 1
    return tris[:k]


# ---------------------------------------------------------------------- helpers
def _validate(V) -> np.ndarray:
    """``V`` (an array or a Polygon, through its ``__array__``) as CCW float64 vertices."""
    try:
        X = np.array(V, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"V must be an (n, 2) array of numbers, got {V!r}") from exc
    if X.ndim != 2 or X.shape[1] != 2 or X.shape[0] < 3:
        raise GeometryError(f"V must have shape (n, 2) with n >= 3, got shape {X.shape}")
    bad = np.nonzero(~np.all(np.isfinite(X), axis=1))[0]
    if bad.size:
        raise GeometryError(f"vertices {bad.tolist()} of V are not finite: coordinates must be finite numbers")
    x, y = X[:, 0] - X[0, 0], X[:, 1] - X[0, 1]
    a2 = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    if not a2 > 0.0:
        raise GeometryError(
            f"V must be counter-clockwise with positive area (twice its signed area is {a2!r}); "
            "build a Polygon first, which reorients and cleans"
        )
    return X


def _collinear(X, a: int, b: int, c: int, tol: float) -> bool:
    """Polygon's own collinearity test (polyworld.geometry.polygon._clean), on raw coordinates."""
    ac0 = X[c, 0] - X[a, 0]
    ac1 = X[c, 1] - X[a, 1]
    lac = math.hypot(ac0, ac1)
    cross = ac0 * (X[b, 1] - X[a, 1]) - ac1 * (X[b, 0] - X[a, 0])
    return lac == 0.0 or abs(cross) <= tol * lac


def _left_or_straight(X, a: int, b: int, c: int, tol: float) -> bool:
    """``a b c`` turns left, or is straight within ``tol`` (distance of b from line ac)."""
    turn, lac = _turn(X, a, b, c)
    return turn >= -tol * lac


def _strictly_left(X, a: int, b: int, c: int) -> bool:
    """Polygon's own convexity test at ``b``: ``(b - a) x (c - b) > 0``, raw coordinates."""
    ex0 = X[b, 0] - X[a, 0]
    ey0 = X[b, 1] - X[a, 1]
    ex1 = X[c, 0] - X[b, 0]
    ey1 = X[c, 1] - X[b, 1]
    return ex0 * ey1 - ey0 * ex1 > 0.0


def _clean_piece(X, piece: list[int], tol: float) -> list[int]:
    """Drop vertices until every one is strictly convex and not collinear (Polygon's tests).

    The merge accepted only angles that turn left or are straight within ``tol``
    (evaluated about a local origin); here, on the raw coordinates Polygon will see,
    the straight ones are dropped, and so is any vertex that round-off between the
    two evaluations left turning right by less than ``tol``.
    """
    changed = True
    while changed and len(piece) >= 3:
        changed = False
        k = len(piece)
        for i in range(k):
            a, b, c = piece[i - 1], piece[i], piece[(i + 1) % k]
            if _collinear(X, a, b, c, tol) or not _strictly_left(X, a, b, c):
                del piece[i]
                changed = True
                break
    return piece


def _merge(tris: np.ndarray, X: np.ndarray, tol: float) -> list[list[int]]:
    """Hertel-Mehlhorn: remove every diagonal whose endpoints stay convex.

    Diagonals are tried longest first (a cheap greedy order; any order gives the
    ``2 r + 1`` bound).  One pass suffices: merging only grows pieces, so the angle
    a later removal would create at an endpoint only grows too, and a diagonal
    rejected once (an endpoint would turn reflex) stays rejected.
    """
    k = tris.shape[0]
    owner: dict[tuple[int, int], int] = {}
    for t in range(k):
        a, b, c = (int(v) for v in tris[t])
        owner[(a, b)] = t
        owner[(b, c)] = t
        owner[(c, a)] = t
    diagonals = [(u, v) for (u, v) in owner if u < v and (v, u) in owner]
    diagonals.sort(key=lambda e: -math.hypot(*(X[e[1]] - X[e[0]])))

    pieces: dict[int, list[int]] = {t: [int(v) for v in tris[t]] for t in range(k)}
    parent = list(range(k))

    def find(t: int) -> int:
        while parent[t] != t:
            parent[t] = parent[parent[t]]
            t = parent[t]
        return t

    for u, v in diagonals:
        p = find(owner[(u, v)])  # in piece p the boundary runs u -> v
        q = find(owner[(v, u)])  # in piece q it runs v -> u
        if p == q:
            continue
        P, Q = pieces[p], pieces[q]
        iv = P.index(v)
        Pr = P[iv:] + P[:iv]  # v ... u
        iu = Q.index(u)
        Qr = Q[iu:] + Q[:iu]  # u ... v
        if not (_left_or_straight(X, Pr[-2], u, Qr[1], tol) and _left_or_straight(X, Qr[-2], v, Pr[1], tol)):
            continue
        pieces[p] = Pr + Qr[1:-1]
        del pieces[q]
        parent[q] = p
    return list(pieces.values())


# ---------------------------------------------------------------------- public
def triangulate(V) -> np.ndarray:
    """Triangulate a simple polygon by ear clipping.

    Parameters
    ----------
    V : array_like, shape (n, 2), or Polygon
        A simple polygon, counter-clockwise.

    Returns
    -------
    ndarray of int64, shape (k, 3)
        Vertex indices of CCW triangles with disjoint interiors covering the polygon;
        ``k = n - 2`` unless ``V`` has collinear vertices.

    Examples
    --------
    >>> triangulate([(0, 0), (2, 0), (2, 2), (1, 1), (0, 2)]).tolist()
    [[1, 2, 3], [3, 4, 0], [3, 0, 1]]
    """
    X = _validate(V)
    tol = REL_EPS * length_scale(X)
    return _ear_clip(np.ascontiguousarray(X - X[0]), tol)


def convex_decomposition(V) -> list[np.ndarray]:
    """Split a simple polygon into convex pieces (ear clipping + Hertel-Mehlhorn).

    Parameters
    ----------
    V : array_like, shape (n, 2), or Polygon
        A simple polygon, counter-clockwise, already cleaned (no repeated or
        collinear vertices), as :attr:`Polygon.vertices` is.  Collinear vertices are
        tolerated: they are dropped from the pieces.

    Returns
    -------
    list of ndarray, each shape (k, 2), float64
        Strictly convex CCW pieces with disjoint interiors whose union is the
        polygon, each satisfying the :class:`~polyworld.geometry.polygon.Polygon` invariants
        exactly (``Polygon(piece).vertices`` equals ``piece``).  A convex polygon
        returns one piece, a copy of ``V``.  At most ``2 r + 1`` pieces for ``r``
        reflex vertices (Hertel & Mehlhorn 1983).  Coordinates are those of ``V``
        (pieces share vertices exactly).

    Raises
    ------
    GeometryError
        When ``V`` is not an (n, 2) array of finite numbers with n >= 3, or is not
        counter-clockwise with positive area.

    See Also
    --------
    polyworld.Polygon.convex_parts : the same, as cached Polygons.

    Notes
    -----
    Cost: O(n^2) for the ear clipping (a numba kernel), O(n) merges.

    Examples
    --------
    An L shape (one reflex vertex, at (1, 1)) splits into two quadrilaterals along
    the diagonal from (0, 0) to (1, 1):

    >>> L = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
    >>> for piece in convex_decomposition(L):
    ...     print(piece.tolist())
    [[2.0, 1.0], [1.0, 1.0], [0.0, 0.0], [2.0, 0.0]]
    [[0.0, 2.0], [0.0, 0.0], [1.0, 1.0], [1.0, 2.0]]

    A plus sign: merging lines up edges at its inner corners; those 180-degree
    vertices are dropped, so the pieces are strictly convex:

    >>> plus = [(1, 0), (2, 0), (2, 1), (3, 1), (3, 2), (2, 2), (2, 3), (1, 3), (1, 2), (0, 2), (0, 1), (1, 1)]
    >>> pieces = convex_decomposition(plus)
    >>> len(pieces), sorted(len(p) for p in pieces)
    (3, [4, 4, 4])
    """
    X = _validate(V)
    n = X.shape[0]
    tol = REL_EPS * length_scale(X)
    # Polygon's collinearity test uses the same tolerance on each piece's own scale,
    # which is never larger: a vertex kept here is kept by Polygon too.
    convex = all(_left_or_straight(X, (i - 1) % n, i, (i + 1) % n, -tol) for i in range(n))
    if convex and not any(_collinear(X, (i - 1) % n, i, (i + 1) % n, tol) for i in range(n)):
        return [np.array(X)]
    Xl = np.ascontiguousarray(X - X[0])  # local origin for round-off (kernel only)
    tris = _ear_clip(Xl, tol)
    out = []
    for piece in _merge(tris, Xl, tol):
        piece = _clean_piece(X, piece, tol)
        if len(piece) < 3:
            continue  # a sliver of zero area (only from round-off fallbacks)
        out.append(np.array(X[piece]))
    return out
