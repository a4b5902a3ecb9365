"""Exact rasterization of convex polygons and disks into an egocentric pixel grid.

The grid is a square window of ``n x n`` pixels, side ``2 h`` world units, in the
frame of a pose ``q = (x, y, theta)`` (the robot frame): ``u`` forward (along the
heading), ``v`` to the left.  Row ``r`` and column ``k`` have their pixel centre at

    ``u_r = h - (r + 1/2) p``,  ``v_k = h - (k + 1/2) p``,  ``p = 2 h / n``

so row 0 is the far end ahead (the heading points up the image), column 0 the left
edge, and the pose sits at the centre of the window.  In world coordinates the centre
is ``(x + u cos(theta) - v sin(theta), y + u sin(theta) + v cos(theta))``.

A pixel is set when its centre lies in the shape, a closed set: a convex polygon is
the intersection of its half-planes ``a x + b y - c <= 0`` (seed F.1), and a centre
counts as inside when every row gives at most ``tol`` (``REL_EPS * s``, see
:mod:`polyworld.constants`: a point that close outside a closed shape is on it).

Scanline (:func:`_fill_convex`): each world half-plane is moved into the robot frame
once, ``A u + B v - C <= tol`` with ``A = a cos + b sin``, ``B = b cos - a sin``,
``C = c - (a x + b y)`` (the shift to the pose is done on ``c`` before any pixel is
touched, so round-off follows the window, not the world's coordinates).  On row
``r`` it holds on a half-line of columns: ``k >= L`` when ``B > 0``, ``k <= R`` when
``B < 0``, all or none when ``B == 0``.  The end is estimated by solving for ``v``
and then corrected by evaluating the very predicate at the neighbouring columns:
``v_k`` is non-increasing in ``k`` in floating point (each operation rounds
monotonically), so the predicate is monotone along the row and the corrected end is
exactly where the per-pixel test changes.  The row's span is the intersection of
the half-lines: the result equals testing every pixel centre, at a cost of
O(rows x edges) instead of O(pixels x edges).  Parts are culled by their bounding
circles (:func:`polyworld.sim.motion.part_bounds`), and only the rows within a circle's
reach (plus one pixel) are scanned: a half-plane test with ``tol`` can accept a
point beyond a vertex by ``tol / sin(alpha / 2)`` for a vertex angle ``alpha``, which
stays far below a pixel for every polygon that :class:`polyworld.geometry.polygon.Polygon`
accepts.

Disks (:func:`_fill_disk`): ``(u - g_u)^2 + (v - g_v)^2 <= rho^2``, the same way (the
predicate is unimodal along a row, so its set of columns is an interval whose ends
are corrected alike).

The kernels allocate nothing: the caller gives the image and a scratch of row spans.
"""

from __future__ import annotations

import math

import numpy as np

from polyworld._numba import kernel

__all__ = ["part_halfplanes", "pixel_centres"]


def part_halfplanes(V, off) -> np.ndarray:
    """Half-plane rows ``(a, b, c)`` of packed convex parts (CCW), one per vertex, shape (M, 3).

    Row ``j`` of part ``i`` (``off[i] <= j < off[i + 1]``) belongs to the edge from
    vertex ``j`` to the next vertex of the part: ``(a, b)`` its unit outward normal,
    inside when ``a x + b y - c <= 0`` (the rows of :attr:`polyworld.geometry.polygon.Polygon.halfplanes`).

    Examples
    --------
    >>> V = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> part_halfplanes(V, np.array([0, 4])).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [-1.0, 0.0, 0.0]]
    """
    V = np.ascontiguousarray(V, dtype=np.float64)
    off = np.ascontiguousarray(off, dtype=np.int64)
    H = np.zeros((V.shape[0], 3))
    _part_halfplanes(V, off, H)
    return H


@kernel(numpy_errors=True, allocates=False)
def _part_halfplanes(V, off, H):
    """:func:`part_halfplanes` into ``H``: edge ``j`` runs from vertex ``j`` to its successor within its part (the
    last one's is the part's first); its normal ``(e_y, -e_x) / hypot`` (``+ 0.0`` turns -0.0 into 0.0)."""
    for i in range(off.shape[0] - 1):
        for j in range(off[i], off[i + 1]):
            k = j + 1 if j + 1 < off[i + 1] else off[i]
            ex = V[k, 0] - V[j, 0]
            ey = V[k, 1] - V[j, 1]
            d = np.hypot(ey, -ex)
            a = ey / d + 0.0
            b = -ex / d + 0.0
            H[j, 0] = a
            H[j, 1] = b
            H[j, 2] = a * V[j, 0] + b * V[j, 1]


def pixel_centres(pose, n: int, extent: float) -> np.ndarray:
    """World coordinates of the pixel centres of the egocentric window, shape (n, n, 2).

    Entry ``[r, k]`` is the centre of row ``r``, column ``k`` (module docstring), for
    a window of ``n x n`` pixels and side ``extent`` about ``pose``.  Computed with the
    same expressions as the kernels (robot frame first, then rotated and shifted).

    Examples
    --------
    >>> pixel_centres((0.0, 0.0, 0.0), 2, 2.0).tolist()
    [[[0.5, 0.5], [0.5, -0.5]], [[-0.5, 0.5], [-0.5, -0.5]]]
    """
    x, y, th = (float(v) for v in pose)
    h = 0.5 * float(extent)
    p = float(extent) / n
    c, s = math.cos(th), math.sin(th)
    out = np.zeros((n, n, 2))
    for r in range(n):
        u = _centre(r, h, p)
        for k in range(n):
            v = _centre(k, h, p)
            out[r, k, 0] = x + (c * u - s * v)
            out[r, k, 1] = y + (s * u + c * v)
    return out


# ------------------------------------------------------------------------------ kernels
@kernel(inline=True, numpy_errors=True, allocates=False)
def _centre(i, h, p):
    """Coordinate of the centre of row (or column) ``i``: ``h - (i + 1/2) p`` (one expression everywhere)."""
    return h - (i + 0.5) * p


@kernel(inline=True, numpy_errors=True, allocates=False)
def _index_estimate(t, n):
    """``t`` (a fractional pixel index) clamped to ``[-1, n]`` (NaN to -1), for the span estimates."""
    if not t > -1.0:
        return -1.0
    if t > n:
        return float(n)
    return t


@kernel(numpy_errors=True, allocates=False)
def _fill_convex(img, ch, value, H, k0, k1, r0, r1, x, y, c, s, h, p, tol, spans):
    """Set ``img[r, k, ch] = value`` where pixel centre ``(r, k)`` lies in ``{H[k0:k1] rows <= tol}``.

    ``H`` holds world-frame half-plane rows ``(a, b, c)``; the window is that of the
    pose ``(x, y)`` with ``(c, s) = (cos theta, sin theta)``, half side ``h``, pixel
    ``p`` (module docstring).  Only rows ``r0 .. r1`` are scanned (the caller's
    culling); ``spans`` is scratch of shape ``(n, 2)``.  An empty ``H`` range is the
    whole plane.
    """
    n = img.shape[1]
    if r0 < 0:
        r0 = 0
    if r1 > img.shape[0] - 1:
        r1 = img.shape[0] - 1
    if r0 > r1:
        return
    for r in range(r0, r1 + 1):
        spans[r, 0] = 0
        spans[r, 1] = n - 1
    for j in range(k0, k1):
        a = H[j, 0]
        b = H[j, 1]
        A = a * c + b * s
        B = b * c - a * s
        C = H[j, 2] - (a * x + b * y)
        for r in range(r0, r1 + 1):
            L = spans[r, 0]
            R = spans[r, 1]
            if L > R:
                continue
            u = _centre(r, h, p)
            Au = A * u
            if B == 0.0:  # the row is all in or all out: B v == 0 exactly
                if not Au + B * _centre(0, h, p) - C <= tol:
                    spans[r, 0] = n
                    spans[r, 1] = -1
                continue
            # A u + B v - C <= tol  <=>  v <= vb (B > 0) or v >= vb (B < 0); v_k = h - (k + 1/2) p
            vb = (C + tol - Au) / B
            t = _index_estimate((h - vb) / p - 0.5, n)
            if B > 0.0:  # holds for k >= Lk
                Lk = int(math.ceil(t))
                if Lk < 0:
                    Lk = 0
                while Lk > 0 and Au + B * _centre(Lk - 1, h, p) - C <= tol:
                    Lk -= 1
                while Lk < n and not Au + B * _centre(Lk, h, p) - C <= tol:
                    Lk += 1
                if Lk > L:
                    spans[r, 0] = Lk
            else:  # holds for k <= Rk
                Rk = int(math.floor(t))
                if Rk > n - 1:
                    Rk = n - 1
                while Rk < n - 1 and Au + B * _centre(Rk + 1, h, p) - C <= tol:
                    Rk += 1
                while Rk >= 0 and not Au + B * _centre(Rk, h, p) - C <= tol:
                    Rk -= 1
                if Rk < R:
                    spans[r, 1] = Rk
    for r in range(r0, r1 + 1):
        for k in range(spans[r, 0], spans[r, 1] + 1):
            img[r, k, ch] = value


@kernel(numpy_errors=True, allocates=False)
def _row_range(cu, reach, h, p, n):
    """Rows ``(r0, r1)`` whose centre ``u_r`` is within ``reach + p`` of ``cu`` (clamped to the image)."""
    r0 = int(math.floor(_index_estimate((h - (cu + reach + p)) / p - 0.5, n)))
    r1 = int(math.ceil(_index_estimate((h - (cu - reach - p)) / p - 0.5, n)))
    return max(r0, 0), min(r1, n - 1)


@kernel(numpy_errors=True, allocates=False)
def _fill_parts(img, ch, value, H, off, bounds, p0, p1, x, y, c, s, h, p, tol, spans):
    """:func:`_fill_convex` for parts ``p0 .. p1 - 1`` of packed parts (``off``; rows of ``H``).

    ``bounds`` are the parts' :func:`polyworld.sim.motion.part_bounds` (7 floats per
    part: circle centre, radius, box): a part whose circle misses the window (grown
    by a pixel) is skipped, and only the rows its circle reaches are scanned.
    """
    n = img.shape[0]
    reach_w = h + p
    for q in range(p0, p1):
        ex = bounds[7 * q] - x
        ey = bounds[7 * q + 1] - y
        rho = bounds[7 * q + 2]
        cu = c * ex + s * ey
        cv = -s * ex + c * ey
        if abs(cu) > reach_w + rho or abs(cv) > reach_w + rho:
            continue
        r0, r1 = _row_range(cu, rho, h, p, n)
        _fill_convex(img, ch, value, H, off[q], off[q + 1], r0, r1, x, y, c, s, h, p, tol, spans)


@kernel(numpy_errors=True, allocates=False)
def _fill_disk(img, ch, value, gu, gv, rho, h, p, spans):
    """Set ``img[r, k, ch] = value`` where ``(u_r - g_u)^2 + (v_k - g_v)^2 <= rho^2`` (robot frame)."""
    n = img.shape[1]
    rr = rho * rho
    if abs(gu) > h + p + rho or abs(gv) > h + p + rho:
        return
    r0, r1 = _row_range(gu, rho, h, p, img.shape[0])
    for r in range(r0, r1 + 1):
        du = _centre(r, h, p) - gu
        d2 = du * du
        if not d2 <= rr:  # du^2 + dv^2 >= du^2 for every column
            continue
        w = math.sqrt(rr - d2)
        L = int(math.ceil(_index_estimate((h - (gv + w)) / p - 0.5, n)))
        R = int(math.floor(_index_estimate((h - (gv - w)) / p - 0.5, n)))
        L = max(L, 0)
        R = min(R, n - 1)
        # the predicate is unimodal along the row: correct both ends of the estimate
        while L > 0 and d2 + (_centre(L - 1, h, p) - gv) ** 2 <= rr:
            L -= 1
        while L <= R and not d2 + (_centre(L, h, p) - gv) ** 2 <= rr:
            L += 1
        while R < n - 1 and d2 + (_centre(R + 1, h, p) - gv) ** 2 <= rr:
            R += 1
        while R >= L and not d2 + (_centre(R, h, p) - gv) ** 2 <= rr:
            R -= 1
        for k in range(L, R + 1):
            img[r, k, ch] = value
