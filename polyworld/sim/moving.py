"""Moving obstacles: rigid polygons on scripted SE(2) trajectories, and their packed arrays.

A :class:`MovingObstacle` is a polygon (convex or not) given in world coordinates at
script time ``tau = 0`` and a trajectory, one of :data:`KINDS`:

* ``"bounce"``: constant velocity ``v = (v_x, v_y)`` (units/s), no rotation, reflected
  off the world's bounds: each coordinate of the reference point (the polygon's
  centroid at ``tau = 0``) folds into the interval where the polygon's bounding box
  stays inside the bounds (a billiard in the shrunk box);
* ``"patrol"``: constant ``speed`` (units/s) around the closed loop of ``waypoints``
  ``w_0, ..., w_{n-1}, w_0`` (two waypoints: back and forth), no rotation; the
  polygon's reference point is ``w_0`` at ``tau = 0`` (so the polygon is drawn where
  it starts);
* ``"rotate"``: constant ``rate`` (rad/s) about a fixed ``pivot`` (world frame); the
  polygon need not contain the pivot (then it orbits).

Every trajectory keeps the polygon inside the world's bounds at all times (checked
when the :class:`polyworld.sim.world.World` is built, or constructively for ``bounce``), so
moving obstacles never reach the walls; they ignore the static obstacles and each
other (they are scripts, not bodies), and only the robot stops them
(:mod:`polyworld.sim.sweep`: an obstacle that would push into the robot halts at contact,
its script clock paused).

Poses follow the script clock ``tau`` (seconds) of each obstacle, which advances with
the environment's time except while the obstacle is blocked.  The speed of any of its
points is at most :attr:`MovingObstacle.max_point_speed`: ``|v|``, ``speed``, or
``|rate| rho`` with ``rho`` the largest distance of a vertex from the pivot.

The kernels read the obstacles packed by :func:`pack_moving` (:class:`PackedMoving`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from polyworld._numba import kernel
from polyworld.geometry._shape import coerce
from polyworld.geometry.polygon import Polygon, pack_parts
from polyworld.geometry.se2 import _transform
from polyworld.sim.motion import BOUND_STRIDE, _part_bounds

__all__ = ["MovingObstacle", "PackedMoving", "KINDS", "pack_moving", "moving_from_dict"]

#: Trajectory kinds and their kernel codes.
KINDS = {"bounce": 0, "patrol": 1, "rotate": 2}
BOUNCE, PATROL, ROTATE = 0, 1, 2

#: Keys of each kind in the world file format (besides ``kind`` and ``vertices``).
_KIND_KEYS = {"bounce": ("velocity",), "patrol": ("waypoints", "speed"), "rotate": ("pivot", "rate")}


# MP[m] layout (float64 row per obstacle)
M_KIND = 0
M_A, M_B, M_C, M_D = 1, 2, 3, 4  # bounce: x0, y0, v_x, v_y; patrol: speed, loop length, first waypoint, count; rotate: p_x, p_y, rate, -
M_XLO, M_XHI, M_YLO, M_YHI = 5, 6, 7, 8  # bounce: the reference point's range
M_RHO = 9  # largest distance of a vertex from the reference point (rotate: from the pivot)
M_VMAX = 10  # max_point_speed
M_PART0, M_PART1 = 11, 12  # the obstacle's packed convex parts [PART0, PART1)
M_STRIDE = 13


def _vec2(value, name):
    try:
        v = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        v = None
    if v is None or v.shape != (2,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} (current value: {value!r}) must be two finite numbers (x, y)")
    return v


def _number(value, name, *, positive=False):
    ok = not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer, np.floating))
    v = float(value) if ok else math.nan
    if not math.isfinite(v) or (positive and not v > 0.0):
        what = "a positive finite number" if positive else "a finite number"
        raise ValueError(f"{name} (current value: {value!r}) must be {what}")
    return v


class MovingObstacle:
    """A polygon on a scripted SE(2) trajectory (module docstring).

    Build one with :meth:`bounce`, :meth:`patrol` or :meth:`rotate`; ``vertices`` are
    world coordinates at script time 0 (either orientation, convex or not).
    Immutable and hashable.

    Examples
    --------
    >>> m = MovingObstacle.patrol([(1, 1), (2, 1), (2, 2), (1, 2)], waypoints=[(1.5, 1.5), (4.5, 1.5)], speed=0.5)
    >>> m.kind, m.max_point_speed, m.pose_at(2.0).tolist()
    ('patrol', 0.5, [2.5, 1.5, 0.0])
    """

    __slots__ = ("kind", "polygon", "params", "_local", "_hash")

    def __init__(self, kind, polygon, params):
        if kind not in KINDS:
            raise ValueError(f"kind (current value: {kind!r}) must be one of {list(KINDS)}")
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "polygon", polygon)
        object.__setattr__(self, "params", params)
        object.__setattr__(self, "_hash", None)
        object.__setattr__(self, "_local", polygon.vertices - self.reference)

    def __setattr__(self, key, value):
        raise AttributeError(f"MovingObstacle is immutable: cannot set {key!r}")

    # ---------------------------------------------------------------- constructors
    @classmethod
    def bounce(cls, vertices, velocity) -> MovingObstacle:
        """Constant ``velocity`` (units/s) reflected off the world's bounds; no rotation."""
        P = _polygon(vertices)
        v = _vec2(velocity, "velocity")
        return cls("bounce", P, (("velocity", (float(v[0]), float(v[1]))),))

    @classmethod
    def patrol(cls, vertices, waypoints, speed) -> MovingObstacle:
        """Constant ``speed`` (units/s, > 0) around the closed loop of ``waypoints`` (>= 2, consecutive ones distinct)."""
        P = _polygon(vertices)
        try:
            W = np.asarray(waypoints, dtype=np.float64)
        except (TypeError, ValueError):
            W = None
        if W is None or W.ndim != 2 or W.shape[1] != 2 or W.shape[0] < 2 or not np.all(np.isfinite(W)):
            raise ValueError(f"waypoints (current value: {waypoints!r}) must be at least two finite points (x, y)")
        seg = np.hypot(*(np.roll(W, -1, axis=0) - W).T)
        if np.any(seg == 0.0):
            k = int(np.flatnonzero(seg == 0.0)[0])
            raise ValueError(
                f"waypoints (current value: {waypoints!r}) must differ from the next one (cyclically): "
                f"waypoint {k} equals waypoint {(k + 1) % len(W)}"
            )
        s = _number(speed, "speed", positive=True)
        return cls("patrol", P, (("waypoints", tuple(map(tuple, W.tolist()))), ("speed", s)))

    @classmethod
    def rotate(cls, vertices, pivot, rate) -> MovingObstacle:
        """Constant turn ``rate`` (rad/s, any sign) about the fixed ``pivot`` (world frame)."""
        P = _polygon(vertices)
        p = _vec2(pivot, "pivot")
        w = _number(rate, "rate")
        return cls("rotate", P, (("pivot", (float(p[0]), float(p[1]))), ("rate", w)))

    # ---------------------------------------------------------------- properties
    def param(self, key):
        return dict(self.params)[key]

    @property
    def reference(self) -> np.ndarray:
        """The reference point at script time 0 (world frame): centroid, first waypoint or pivot."""
        if self.kind == "bounce":
            return np.asarray(self.polygon.centroid, dtype=np.float64)
        if self.kind == "patrol":
            return np.asarray(self.param("waypoints")[0], dtype=np.float64)
        return np.asarray(self.param("pivot"), dtype=np.float64)

    @property
    def local(self) -> np.ndarray:
        """The vertices relative to the reference point (heading 0), a copy."""
        return self._local.copy()

    @property
    def rho(self) -> float:
        """Largest distance of a vertex from the reference point (units)."""
        return float(np.max(np.hypot(self._local[:, 0], self._local[:, 1])))

    @property
    def max_point_speed(self) -> float:
        """Largest speed of any point of the obstacle (units/s): the bound conservative advancement uses."""
        if self.kind == "bounce":
            return float(math.hypot(*self.param("velocity")))
        if self.kind == "patrol":
            return float(self.param("speed"))
        return abs(float(self.param("rate"))) * self.rho

    def pose_at(self, tau: float, bounds=(-math.inf, -math.inf, math.inf, math.inf)) -> np.ndarray:
        """Pose ``(x, y, theta)`` of the reference point at script time ``tau`` (bounce: within ``bounds``)."""
        pm = pack_moving([self], bounds)
        x, y, c, s = _mover_pose(pm.params, pm.waypoints, 0, float(tau))
        return np.array([x, y, math.atan2(s, c)])

    def polygon_at(self, tau: float, bounds=(-math.inf, -math.inf, math.inf, math.inf)) -> np.ndarray:
        """World-frame vertices ``(n, 2)`` at script time ``tau``."""
        q = self.pose_at(tau, bounds)
        c, s = math.cos(q[2]), math.sin(q[2])
        L = self._local
        return np.column_stack((c * L[:, 0] - s * L[:, 1] + q[0], s * L[:, 0] + c * L[:, 1] + q[1]))

    def check_bounds(self, bounds, where: str = "moving obstacle") -> None:
        """Raise ValueError unless the trajectory keeps the polygon inside ``bounds`` at all times."""
        b = bounds
        L = self._local
        if self.kind == "bounce":
            x0, y0 = self.reference
            lo_x, hi_x = b[0] - L[:, 0].min(), b[2] - L[:, 0].max()
            lo_y, hi_y = b[1] - L[:, 1].min(), b[3] - L[:, 1].max()
            if not (lo_x <= x0 <= hi_x and lo_y <= y0 <= hi_y):
                raise ValueError(f"{where} (vertices {self.polygon.vertices.tolist()!r}) must lie inside the bounds {tuple(b)!r}")
        elif self.kind == "patrol":
            for k, w in enumerate(self.param("waypoints")):
                V = L + np.asarray(w)
                if V[:, 0].min() < b[0] or V[:, 0].max() > b[2] or V[:, 1].min() < b[1] or V[:, 1].max() > b[3]:
                    raise ValueError(
                        f"{where}: waypoint {k} (current value: {tuple(w)!r}) puts the polygon outside the bounds {tuple(b)!r}"
                    )
        else:
            px, py = self.param("pivot")
            r = self.rho
            if px - r < b[0] or px + r > b[2] or py - r < b[1] or py + r > b[3]:
                raise ValueError(
                    f"{where}: the disc swept about pivot {(px, py)!r} (radius {r!r}) must lie inside the bounds {tuple(b)!r}"
                )

    # ---------------------------------------------------------------- files
    def to_dict(self) -> dict:
        d = {"kind": self.kind, "vertices": self.polygon.vertices.tolist()}
        for k, v in self.params:
            d[k] = [list(w) for w in v] if k == "waypoints" else (list(v) if isinstance(v, tuple) else v)
        return d

    def _key(self):
        return (self.kind, self.polygon, self.params)

    def __eq__(self, other):
        if not isinstance(other, MovingObstacle):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self):
        if self._hash is None:
            object.__setattr__(self, "_hash", hash(self._key()))
        return self._hash

    def __repr__(self):
        return f"MovingObstacle({self.kind!r}, {len(self.polygon.vertices)} vertices, {dict(self.params)!r})"

    def __reduce__(self):
        return (moving_from_dict, (self.to_dict(),))


def _polygon(vertices) -> Polygon:
    return coerce(Polygon, vertices, "vertices", what="a polygon", error=ValueError)


def moving_from_dict(data, where: str = "moving obstacle") -> MovingObstacle:
    """A :class:`MovingObstacle` from its file table: ``kind``, ``vertices`` and the kind's keys.

    Raises ValueError naming the key that is missing, unknown or wrong.

    >>> moving_from_dict({"kind": "rotate", "vertices": [[0, 0], [1, 0], [1, 0.1]], "pivot": [0, 0], "rate": 1.0}).kind
    'rotate'
    >>> moving_from_dict({"kind": "spin"})
    Traceback (most recent call last):
    ...
    ValueError: moving obstacle: key 'kind' (current value: 'spin') must be one of ['bounce', 'patrol', 'rotate']
    """
    if isinstance(data, MovingObstacle):
        return data
    if not isinstance(data, dict):
        raise ValueError(f"{where} (current value: {data!r}) must be a table with keys 'kind', 'vertices' and the kind's")
    kind = data.get("kind")
    if kind not in KINDS:
        raise ValueError(f"{where}: key 'kind' (current value: {kind!r}) must be one of {list(KINDS)}")
    allowed = ("kind", "vertices") + _KIND_KEYS[kind]
    extra = sorted(set(data) - set(allowed))
    missing = [k for k in allowed if k not in data]
    if extra or missing:
        raise ValueError(
            f"{where}: a {kind!r} obstacle takes exactly the keys {list(allowed)} "
            f"(unknown: {extra}, missing: {missing})"
        )
    try:
        if kind == "bounce":
            return MovingObstacle.bounce(data["vertices"], data["velocity"])
        if kind == "patrol":
            return MovingObstacle.patrol(data["vertices"], data["waypoints"], data["speed"])
        return MovingObstacle.rotate(data["vertices"], data["pivot"], data["rate"])
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


class PackedMoving(NamedTuple):
    """Moving obstacles packed for the kernels (:func:`pack_moving`)."""

    #: float64 (V, 2): every obstacle's convex parts, vertices relative to its reference point (heading 0)
    local: np.ndarray
    #: int64 (K + 1,): part offsets into ``local``
    offsets: np.ndarray
    #: int64 (K,): the obstacle of each part
    owner: np.ndarray
    #: float64 (M, M_STRIDE): each obstacle's trajectory (``M_*`` layout)
    params: np.ndarray
    #: float64 (n, 3): the patrols' waypoints ``(x, y, arc length at the waypoint)`` back to back
    waypoints: np.ndarray


def pack_moving(moving, bounds) -> PackedMoving:
    """Pack ``moving`` (MovingObstacles) of a world with ``bounds`` for the kernels."""
    movers = list(moving)
    polys, rows, wps = [], [], []
    for m in movers:
        polys.append(Polygon(m.local))
    if movers:
        L, off, own = pack_parts(polys, "moving")
    else:
        L, off, own = np.zeros((0, 2)), np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    b = bounds
    for k, m in enumerate(movers):
        r = np.zeros(M_STRIDE)
        r[M_KIND] = KINDS[m.kind]
        loc = m._local
        if m.kind == "bounce":
            r[M_A], r[M_B] = m.reference
            r[M_C], r[M_D] = m.param("velocity")
            r[M_XLO], r[M_XHI] = b[0] - loc[:, 0].min(), b[2] - loc[:, 0].max()
            r[M_YLO], r[M_YHI] = b[1] - loc[:, 1].min(), b[3] - loc[:, 1].max()
        elif m.kind == "patrol":
            W = np.asarray(m.param("waypoints"), dtype=np.float64)
            seg = np.hypot(*(np.roll(W, -1, axis=0) - W).T)
            cum = np.concatenate([[0.0], np.cumsum(seg)])
            r[M_A] = m.param("speed")
            r[M_B] = cum[-1]
            r[M_C] = sum(len(w) for w in wps)
            r[M_D] = len(W)
            wps.append(np.column_stack([W, cum[:-1]]))
        else:
            r[M_A], r[M_B] = m.param("pivot")
            r[M_C] = m.param("rate")
        r[M_RHO] = m.rho
        r[M_VMAX] = m.max_point_speed
        parts = np.flatnonzero(own == k)
        r[M_PART0], r[M_PART1] = parts[0], parts[-1] + 1
        rows.append(r)
    P = np.array(rows) if rows else np.zeros((0, M_STRIDE))
    WP = np.concatenate(wps) if wps else np.zeros((0, 3))
    out = PackedMoving(
        np.ascontiguousarray(L, dtype=np.float64), np.ascontiguousarray(off, dtype=np.int64),
        np.ascontiguousarray(own, dtype=np.int64), np.ascontiguousarray(P), np.ascontiguousarray(WP),
    )  # fmt: skip
    return out


# ---------------------------------------------------------------------------------
# kernels
# ---------------------------------------------------------------------------------
@kernel(numpy_errors=True, allocates=False)
def _fold(u, lo, hi):
    """``u`` reflected into ``[lo, hi]`` (a triangle wave) and the sign of its velocity there.

    With ``L = hi - lo`` and ``w = (u - lo) mod 2L``: ``lo + w`` while ``w <= L``
    (moving as ``u``), else ``lo + 2L - w`` (mirrored).  Also returns ``q = floor((u -
    lo) / L)``, which changes at each reflection; the sign of the velocity is +1 for
    even ``q`` and -1 for odd ``q``, so that at a reflection instant it is the sign of
    the motion that follows.
    """
    L = hi - lo
    if L == np.inf:  # unbounded (no walls on this axis): no reflection
        return u, 1.0, 0.0
    if not L > 0.0:  # the obstacle exactly fills the axis: it cannot move along it
        return lo, 0.0, 0.0
    q = math.floor((u - lo) / L)
    w = (u - lo) - 2.0 * L * math.floor((u - lo) / (2.0 * L))
    sign = 1.0 - 2.0 * (q - 2.0 * math.floor(0.5 * q))
    if w <= L:
        return lo + w, sign, q
    return lo + 2.0 * L - w, sign, q


@kernel(numpy_errors=True, allocates=False)
def _patrol_segment(MP, WP, m, tau):
    """Patrol ``m`` at script time ``tau``: ``(segment index k, arc length s along the loop)``."""
    speed = MP[m, M_A]
    Ltot = MP[m, M_B]
    w0 = int(MP[m, M_C])
    nw = int(MP[m, M_D])
    s = speed * tau
    s = s - Ltot * math.floor(s / Ltot)
    k = nw - 1
    for q in range(1, nw):
        if s < WP[w0 + q, 2]:
            k = q - 1
            break
    return k, s


@kernel(inline=True, numpy_errors=True, allocates=False)
def _patrol_edge(MP, WP, m, k):
    """Segment ``k`` of patrol ``m``'s loop: ``(a, ex, ey)``, its first waypoint's row ``a`` of ``WP`` and the
    vector ``e`` from that waypoint to the next one (the loop closes back to the first)."""
    w0 = int(MP[m, M_C])
    a = w0 + k
    b = w0 + (k + 1) % int(MP[m, M_D])
    return a, WP[b, 0] - WP[a, 0], WP[b, 1] - WP[a, 1]


@kernel(numpy_errors=True, allocates=False)
def _mover_pose(MP, WP, m, tau):
    """Pose of moving obstacle ``m``'s reference point at script time ``tau``: ``(x, y, cos theta, sin theta)``."""
    kind = int(MP[m, M_KIND])
    if kind == BOUNCE:
        x, _sx, _qx = _fold(MP[m, M_A] + MP[m, M_C] * tau, MP[m, M_XLO], MP[m, M_XHI])
        y, _sy, _qy = _fold(MP[m, M_B] + MP[m, M_D] * tau, MP[m, M_YLO], MP[m, M_YHI])
        return x, y, 1.0, 0.0
    if kind == PATROL:
        k, s = _patrol_segment(MP, WP, m, tau)
        a, ex, ey = _patrol_edge(MP, WP, m, k)
        f = (s - WP[a, 2]) / math.sqrt(ex * ex + ey * ey)
        return WP[a, 0] + f * ex, WP[a, 1] + f * ey, 1.0, 0.0
    th = MP[m, M_C] * tau
    return MP[m, M_A], MP[m, M_B], math.cos(th), math.sin(th)


@kernel(numpy_errors=True, allocates=False)
def _mover_velocity(MP, WP, m, tau, px, py):
    """World velocity (units/s) at script time ``tau`` of the material point of obstacle ``m`` now at ``(px, py)``."""
    kind = int(MP[m, M_KIND])
    if kind == BOUNCE:
        _x, sx, _qx = _fold(MP[m, M_A] + MP[m, M_C] * tau, MP[m, M_XLO], MP[m, M_XHI])
        _y, sy, _qy = _fold(MP[m, M_B] + MP[m, M_D] * tau, MP[m, M_YLO], MP[m, M_YHI])
        return sx * MP[m, M_C], sy * MP[m, M_D]
    if kind == PATROL:
        k, _s = _patrol_segment(MP, WP, m, tau)
        _a, ex, ey = _patrol_edge(MP, WP, m, k)
        f = MP[m, M_A] / math.sqrt(ex * ex + ey * ey)
        return f * ex, f * ey
    w = MP[m, M_C]  # w x (p - pivot)
    return -w * (py - MP[m, M_B]), w * (px - MP[m, M_A])


@kernel(numpy_errors=True, allocates=False)
def _mover_closing(MP, WP, m, ta, tb, nx, ny):
    """Bound (units/s) on how fast any point of obstacle ``m`` moves along ``-n`` over script times ``[ta, tb]``.

    ``max over tau in [ta, tb] and points b of -n . (db/dtau)``, with ``n = (n_x, n_y)`` a
    unit vector (the CA normal from the robot towards the obstacle, so this is the
    obstacle's share of the closing speed; Mirtich 1996 sec. 2.3, Tang et al. 2009
    eq. 6: ``mu = n . (v_A - v_B) + |w_A| r_A + |w_B| r_B``):

    * bounce: the velocity is ``(s_x v_x, s_y v_y)`` with reflection signs ``s``; per
      axis the sign at ``ta`` when no reflection happens before ``tb``, else either,
      so the bound is ``sum over axes of max over the signs seen of -n_i s_i v_i``;
    * patrol: ``max`` of ``-n . (speed u_k)`` over the loop's segments ``k`` visited
      in ``[ta, tb]`` (all of them when the interval covers the loop);
    * rotate: ``|rate| rho`` (a point at distance ``<= rho`` from the pivot moves at
      ``|rate| |b - pivot|``; no translation).
    """
    kind = int(MP[m, M_KIND])
    if kind == BOUNCE:
        tot = 0.0
        for ax in range(2):
            v = MP[m, M_C + ax]
            nn = nx if ax == 0 else ny
            lo = MP[m, M_XLO + 2 * ax]
            hi = MP[m, M_XHI + 2 * ax]
            _u, sa, qa = _fold(MP[m, M_A + ax] + v * ta, lo, hi)
            _u, _sb, qb = _fold(MP[m, M_A + ax] + v * tb, lo, hi)
            if qa == qb:
                tot += -nn * sa * v
            else:
                tot += abs(nn * v)
        return tot
    if kind == PATROL:
        speed = MP[m, M_A]
        Ltot = MP[m, M_B]
        w0 = int(MP[m, M_C])
        nw = int(MP[m, M_D])
        ka, sa = _patrol_segment(MP, WP, m, ta)
        travel = speed * (tb - ta)
        best = -np.inf
        for q in range(nw):
            k = (ka + q) % nw
            if q > 0 and travel < Ltot:
                # the segment's start along the loop, unwrapped past s_a: visited when reached within the interval
                start = WP[w0 + k, 2] + (Ltot if k <= ka else 0.0)
                if start > sa + travel:
                    break
            _a, ex, ey = _patrol_edge(MP, WP, m, k)
            v = -(nx * ex + ny * ey) * speed / math.sqrt(ex * ex + ey * ey)
            if v > best:
                best = v
        return best
    return abs(MP[m, M_C]) * MP[m, M_RHO]


@kernel(numpy_errors=True, allocates=False)
def _place_mover(ML, moff, MP, WP, m, tau, MW, mwb):
    """Place obstacle ``m``'s parts at script time ``tau`` into ``MW`` and refresh their bounds ``mwb``."""
    from_part = int(MP[m, M_PART0])
    to_part = int(MP[m, M_PART1])
    x, y, c, s = _mover_pose(MP, WP, m, tau)
    v0 = moff[from_part]
    v1 = moff[to_part]
    _transform(ML[v0:v1], x, y, c, s, MW[v0:v1])
    _part_bounds(MW, moff[from_part : to_part + 1], mwb[BOUND_STRIDE * from_part : BOUND_STRIDE * to_part])


@kernel(numpy_errors=True, allocates=False)
def _place_movers(ML, moff, MP, WP, clock, MW, mwb):
    """Place every moving obstacle ``m`` at its script time ``clock[m]``."""
    for m in range(MP.shape[0]):
        _place_mover(ML, moff, MP, WP, m, clock[m], MW, mwb)
