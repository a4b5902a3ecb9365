"""Level families: seeded generators of certified worlds, one world per level index.

A family is a pure function of (its parameters, the robot, a level index ``k >= 0``)
to a :class:`Level`: a :class:`polyworld.sim.world.World` and its *sites*, the regions
where the robot's reference point may stand at any heading.  The numpy Generator of
level ``k`` is seeded by ``numpy.random.SeedSequence`` from integers only: the
family's code, ``k`` and the parameters' IEEE-754 bit patterns (:func:`level_entropy`),
so a level is the same world bit for bit in every process and, with the same
versions of numpy and polyworld, on every machine.  Nothing depends on ``hash()`` or
on set order.  The robot sizes what must fit it (passages, doors) but not the draws:
level ``k`` of a family has one layout for every robot.

========== =================================================================================
``clutter`` convex and non-convex obstacles (:meth:`World.generate`'s shapes) at an area
            density, every passage at least ``min_gap`` wide
``mazes``   a random perfect maze (a uniform spanning tree of the cells) of ``cells`` x ``cells``
            cells, corridors ``corridor`` wide between walls ``wall`` thick
``rooms``   a grid of ``rooms`` x ``rooms`` rooms joined by doors along a random spanning
            tree (and extra doors with probability ``loops``); a door is narrow with
            probability ``narrow``: narrower than the robot's length and wider than its
            width, so that the robot passes only turned across it (the piano's gap)
========== =================================================================================

Certification by construction
-----------------------------
Every level comes with its sites: axis-aligned rectangles ``sites`` (rows ``x0, y0,
x1, y1``) minus closed disks ``holes`` (rows ``cx, cy, rho``), such that the closed
disk of radius ``r + LEVEL_CLEARANCE`` about any site point (``r`` the robot's radius
about its reference point, :attr:`Polygon.radius`) touches no obstacle and no wall.
The robot lies inside the disk of radius ``r`` about its reference point at every
heading, so at a site point it is collision-free at every heading and may turn in
place.  Each family's docstring proves that its sites are *connected for the robot*:
between any two site points there is a collision-free motion.  A task whose start and
goal both lie on sites (:func:`draw_task`, which also runs the exact contact test of
seed F.2 on both poses, :func:`polyworld.sim.planning._pose_free`) is therefore feasible:
turn in place at the start, follow the connecting motion, turn at the goal.  The
lattice planner (:class:`polyworld.sim.planning.Planner`) finds such paths too; the tests
plan a sample of the levels with it.

Examples
--------
>>> fam = family("mazes", cells=5)
>>> lvl = fam.level("box", 3)
>>> lvl.world == family("mazes", cells=5).level("box", 3).world
True
>>> lvl.sites.shape
(25, 4)
"""

from __future__ import annotations

import math
import struct
from abc import ABC, abstractmethod
from collections import namedtuple

import numpy as np

from polyworld._numba import kernel
from polyworld.constants import LEVEL_CLEARANCE
from polyworld.geometry.polygon import Polygon
from polyworld.sim.planning import _pose_free
from polyworld.sim.tasks import GOAL_TRIES, START_TRIES, _draw_index, _draw_uniform
from polyworld.sim.world import World, _extent, _maze_bars, _shape
from polyworld.sim.world import _as_robot as _as_robot_polygon

__all__ = ["FAMILIES", "Level", "CellGraph", "Family", "Clutter", "Mazes", "Rooms", "family", "level_entropy", "robot_strip",
           "draw_task", "draw_level_index", "door_table", "door_distance", "door_waypoint", "SITE_TRIES", "MAX_DOORS"]  # fmt: skip

#: The family names of :func:`family`.
FAMILIES = ("clutter", "mazes", "rooms")
#: The first word of every level's seed entropy, per family (never reorder: it would change every level).
_FAMILY_CODES = {"clutter": 1, "mazes": 2, "rooms": 3}
#: Point draws per site point before a task draw starts over (rejection from the holes).
SITE_TRIES = 64
#: Levels per draw of an unbounded level range (``num_levels = 0``): 2**62, two 31-bit draws of the stream.
UNBOUNDED_LEVELS = 2**62

#: A level: its world, its sites (rectangles, minus holes; see the module docstring), its index and family, and
#: its :class:`CellGraph` (mazes and rooms; None for clutter).
Level = namedtuple("Level", ["world", "sites", "holes", "index", "family", "cells"], defaults=(None,))
#: The cells of a maze or rooms level and the doors that join them: ``n`` x ``n`` square cells of side ``pitch``
#: from ``(x0, y0)``, cell ``(i, j)`` (``i`` along x) flat ``i * n + j``; ``doors`` (P, 2) the midpoints of the
#: openings, on the wall's centre line, and ``joins`` (P, 2) the two cells each joins (:func:`door_table`).
CellGraph = namedtuple("CellGraph", ["x0", "y0", "pitch", "n", "doors", "joins"])


# ------------------------------------------------------------------------------ seeds
def _float_word(x: float) -> int:
    """The IEEE-754 bit pattern of ``x`` as an unsigned 64-bit integer (exact, machine independent)."""
    return struct.unpack("<Q", struct.pack("<d", float(x)))[0]


def level_entropy(name: str, words, level: int) -> list:
    """The integers that seed level ``level`` of family ``name`` with parameter words ``words``.

    ``[family code, level, *words]``: floats as their IEEE-754 bit patterns, integers
    as themselves (:meth:`Family.words`).  ``numpy.random.SeedSequence`` of this list
    seeds the level's Generator; it is arithmetic on integers, so the same in every process.
    """
    return [_FAMILY_CODES[name], int(level)] + [int(w) for w in words]


def _int_param(name, value, lo, hi=None) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo or (hi is not None and value > hi):
        allowed = f"an integer >= {lo}" if hi is None else f"an integer in [{lo}, {hi}]"
        raise ValueError(f"{name} (current value: {value!r}) must be {allowed}")
    return int(value)


def _float_param(name, value, lo, hi, lo_open=False, hi_open=False) -> float:
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    v = float(value) if ok else math.nan
    if not (math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)):
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"{name} (current value: {value!r}) must be a number in {lb}{lo}, {hi}{rb}")
    return v


def robot_strip(robot) -> tuple:
    """``(length, width, nx, ny, s0)`` of a robot polygon (local frame).

    ``length`` is its diameter and ``width`` its smallest width (:func:`polyworld.sim.world._extent`);
    the robot lies in the strip ``|n . p - s0| <= width / 2`` of unit normal ``n = (nx,
    ny)`` (an edge normal of its convex hull: rotating calipers, Toussaint 1983) and
    offset ``s0`` from its reference point.
    """
    R = _as_robot(robot)
    key = R.vertices.tobytes()
    got = _STRIPS.get(key)
    if got is not None:
        return got
    length, width = _extent(R)
    V = R.vertices
    best = (math.inf, 0.0, 0.0, 0.0)
    n = V.shape[0]
    for i in range(n):
        e = V[(i + 1) % n] - V[i]
        L = math.hypot(e[0], e[1])
        nx, ny = e[1] / L, -e[0] / L
        proj = V[:, 0] * nx + V[:, 1] * ny  # elementwise, not a matrix product: BLAS kernels differ by CPU
        w = float(proj.max() - proj.min())
        if w < best[0]:
            best = (w, nx, ny, 0.5 * float(proj.max() + proj.min()))
    got = _STRIPS[key] = (length, width, best[1], best[2], best[3])
    return got


#: :func:`robot_strip` by robot vertices (bytes), computed once per process.
_STRIPS: dict = {}


# ------------------------------------------------------------------------------ families
class Family(ABC):
    """A level family: validated parameters and :meth:`level` (subclasses: :class:`Clutter`, :class:`Mazes`, :class:`Rooms`)."""

    name = ""
    #: the parameter names, in the order of :meth:`words`
    params: tuple = ()

    def words(self) -> list:
        """The parameters as integers (floats by bit pattern) for :func:`level_entropy`."""
        out = []
        for p in self.params:
            v = getattr(self, p)
            out.append(_float_word(v) if isinstance(v, float) else int(v))
        return out

    def rng(self, level: int) -> np.random.Generator:
        """The numpy Generator of level ``level`` (see :func:`level_entropy`)."""
        return np.random.default_rng(np.random.SeedSequence(level_entropy(self.name, self.words(), level)))

    def check(self, robot) -> None:  # noqa: B027  (a hook: families whose certificate needs no more accept any robot)
        """Raise ValueError when the robot cannot be certified on this family's levels (its size)."""

    @abstractmethod
    def level(self, robot, level: int) -> Level:
        """Level ``level`` (an integer >= 0) of this family for ``robot`` (a preset name or polygon)."""

    def _checked(self, robot, level) -> tuple[int, Polygon]:
        """``(level, robot)`` validated: the level an integer >= 0, the robot a polygon that :meth:`check` accepts."""
        k = _check_level(level)
        R = _as_robot(robot)
        self.check(R)
        return k, R

    def max_doors(self) -> int | None:
        """The most doors of a level's :class:`CellGraph` (None: the family's levels have no cells)."""
        return None

    def world(self, robot, level: int) -> World:
        """The world of :meth:`level`."""
        return self.level(robot, level).world

    def __repr__(self) -> str:
        args = ", ".join(f"{p}={getattr(self, p)!r}" for p in self.params)
        return f"{type(self).__name__}({args})"

    def __eq__(self, other):
        return type(self) is type(other) and self.words() == other.words()

    def __hash__(self):
        return hash((self.name, tuple(self.words())))


#: Robot presets by name, built once per process (a preset is an immutable Polygon).
_PRESETS: dict = {}


def _as_robot(robot) -> Polygon:
    """:func:`polyworld.sim.world._as_robot`, with the presets built once."""
    if isinstance(robot, str):
        got = _PRESETS.get(robot)
        if got is None:
            got = _PRESETS[robot] = _as_robot_polygon(robot)
        return got
    return _as_robot_polygon(robot)


def _check_level(level) -> int:
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)) or level < 0:
        raise ValueError(f"level (current value: {level!r}) must be an integer >= 0")
    return int(level)


def _check_passage(name: str, value: float, robot, why: str) -> None:
    """Raise ValueError unless the parameter ``name`` (``value``) exceeds the robot's diameter plus clearance."""
    rho = _as_robot(robot).radius + LEVEL_CLEARANCE
    if not value > 2.0 * rho:
        raise ValueError(
            f"{name} (current value: {value!r}) must exceed the robot's diameter plus clearance "
            f"2 (radius + LEVEL_CLEARANCE) = {2.0 * rho!r}, so that {why}"
        )


def _bar(x0, y0, x1, y1) -> Polygon:
    return Polygon._from_clean(np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], dtype=np.float64))


def _perfect_tree(rng, nx: int, ny: int):
    """A uniformly random spanning tree of the ``nx`` x ``ny`` grid graph (Wilson 1996).

    Returns ``(right, up)``: ``right[i, j]`` True where cells ``(i, j)`` and ``(i + 1, j)``
    are NOT joined, ``up[i, j]`` likewise for ``(i, j)`` and ``(i, j + 1)``.  A tree:
    every cell is reached from every other along exactly one path (a perfect maze).
    Uniform over all spanning trees (557,568,000 for 5 x 5 cells), unlike a randomized
    depth-first search, whose mazes repeat: of 10,000 DFS mazes of 5 x 5 cells only
    8,055 were distinct.  The walks' neighbour choices take one uniform each, drawn in
    blocks of ``64 nx ny`` (a longer prefix of the same draws when a block runs out).
    """
    right = np.ones((nx - 1, ny), dtype=bool)
    up = np.ones((nx, ny - 1), dtype=bool)
    u = rng.random(64 * nx * ny)
    while not _wilson(u, right, up):
        u = np.concatenate([u, rng.random(64 * nx * ny)])
        right[:] = True
        up[:] = True
    return right, up


@kernel
def _wilson(u, right, up):
    """Wilson's algorithm (loop-erased random walks, Wilson 1996) on the uniforms ``u``; False if they ran out.

    The tree starts as cell 0; from each cell not yet in it, in order, a random walk
    runs until it meets the tree, remembering the last exit from every cell (the loop
    erasure); the walk's loop-erased path then joins the tree.
    """
    nx = up.shape[0]
    ny = right.shape[1]
    n = nx * ny
    intree = np.zeros(n, dtype=np.bool_)
    nxt = np.zeros(n, dtype=np.int64)
    intree[0] = True
    q = 0
    nb = np.empty(4, dtype=np.int64)
    for start in range(n):
        c = start
        while not intree[c]:
            i = c // ny
            j = c % ny
            m = 0
            if i + 1 < nx:
                nb[m] = c + ny
                m += 1
            if i > 0:
                nb[m] = c - ny
                m += 1
            if j + 1 < ny:
                nb[m] = c + 1
                m += 1
            if j > 0:
                nb[m] = c - 1
                m += 1
            if q >= u.shape[0]:
                return False
            nxt[c] = nb[min(m - 1, int(u[q] * m))]
            q += 1
            c = nxt[c]
        c = start
        while not intree[c]:
            d = nxt[c]
            i, j = c // ny, c % ny
            a, b = d // ny, d % ny
            if a != i:
                right[min(a, i), j] = False
            else:
                up[i, min(b, j)] = False
            intree[c] = True
            c = d
    return True


class Mazes(Family):
    """Random perfect mazes: ``cells`` x ``cells`` square cells, corridors ``corridor`` wide, walls ``wall`` thick.

    The cell pitch is ``p = corridor + wall`` and the world ``cells * p`` square (the
    defaults: 5 cells of 2 units, a 10 x 10 world); the walls are bars ``wall`` thick
    centred on the inner grid lines ``x = i p``, ``y = j p``, covering the junction
    squares, and the cells' tree is a uniform spanning tree (:func:`_perfect_tree`).

    Certification: cell ``(i, j)``'s free square is ``[i p + w/2, i p + w/2 +
    corridor]`` in x (likewise y; the outer cells have ``w/2`` more up to the bounds).
    Its site is that square shrunk by ``rho = r + LEVEL_CLEARANCE``, non-empty because
    ``corridor > 2 rho`` (checked).  Two joined cells share an opening the full
    corridor wide, so the disk of radius ``rho`` moving on the straight segment between
    their centres stays inside the union of the two free squares and the opening (the
    segment runs at distance ``corridor / 2 > rho`` from the walls on both sides): the
    robot, inside that disk at every heading, moves from any site point to its cell's
    centre (a convex site), along the tree's cell path, and to any other site point,
    touching nothing.  The tree joins all cells, so all sites are connected.
    """

    name = "mazes"
    params = ("cells", "corridor", "wall")

    def __init__(self, cells: int = 5, corridor: float = 1.8, wall: float = 0.2):
        self.cells = _int_param("cells", cells, 2, 64)
        self.corridor = _float_param("corridor", corridor, 0.0, 100.0, lo_open=True)
        self.wall = _float_param("wall", wall, 0.0, 100.0, lo_open=True)

    def check(self, robot):
        _check_passage("corridor", self.corridor, robot, "it can turn in every cell")

    def level(self, robot, level):
        k, R = self._checked(robot, level)
        n, c, t = self.cells, self.corridor, self.wall
        p = c + t
        h = 0.5 * t
        size = n * p
        right, up = _perfect_tree(self.rng(k), n, n)
        bars = _maze_bars(right, up, p, h, size, _bar)
        rho = R.radius + LEVEL_CLEARANCE
        lo = np.arange(n) * p + h + rho
        hi = np.arange(n) * p + h + c - rho
        ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        sites = np.column_stack([lo[ii.ravel()], lo[jj.ravel()], hi[ii.ravel()], hi[jj.ravel()]])
        world = World._trusted(tuple(bars), (0.0, 0.0, float(size), float(size)), R, f"mazes[{k}]")
        doors = np.empty((n * n - 1, 2))
        joins = np.empty((n * n - 1, 2), dtype=np.int64)
        _maze_doors(right, up, p, h, float(size), doors, joins)
        return Level(world, sites, np.zeros((0, 3)), k, self, CellGraph(0.0, 0.0, p, n, doors, joins))

    def max_doors(self) -> int:
        """The doors of every level: a spanning tree of the cells has ``cells**2 - 1`` edges."""
        return self.cells * self.cells - 1


@kernel
def _maze_doors(right, up, p, h, size, doors, joins):
    """The openings of a perfect maze (:func:`_perfect_tree`'s ``right``, ``up``; pitch ``p``, walls ``2 h`` thick)
    into ``doors`` (their midpoints: on the wall's line, halfway along the free side of the cells they join) and
    ``joins`` (the two cells, flat ``i * n + j``), the openings across x first."""
    n = up.shape[0]
    q = 0
    for i in range(n - 1):
        for j in range(n):
            if not right[i, j]:
                doors[q, 0] = (i + 1) * p
                doors[q, 1] = _side_mid(j, n, p, h, size)
                joins[q, 0] = i * n + j
                joins[q, 1] = (i + 1) * n + j
                q += 1
    for i in range(n):
        for j in range(n - 1):
            if not up[i, j]:
                doors[q, 0] = _side_mid(i, n, p, h, size)
                doors[q, 1] = (j + 1) * p
                joins[q, 0] = i * n + j
                joins[q, 1] = i * n + j + 1
                q += 1


@kernel(inline=True)
def _side_mid(j, n, p, h, size):
    """The middle of cell ``j``'s free side along one axis: ``[j p + h, (j + 1) p - h]``, the outer cells to the bounds."""
    lo = 0.0 if j == 0 else j * p + h
    hi = size if j == n - 1 else (j + 1) * p - h
    return 0.5 * (lo + hi)


class Rooms(Family):
    """``rooms`` x ``rooms`` rooms joined by doors, some narrow: passing one needs a turn.

    The world is ``rooms * pitch`` square (the defaults: 3 rooms of 10/3 units, a 10 x 10
    world); walls ``wall`` thick are centred on the inner grid lines.  The doors join
    the rooms along a random spanning tree (:func:`_perfect_tree`) plus, on every other
    inner wall, one more door with probability ``loops``.  A door is narrow with
    probability ``narrow``: ``width + narrow_gap (length - width)`` wide, with the
    robot's length (diameter) and smallest width of :func:`robot_strip`: a robot
    turned along the wall cannot pass it; else ``door`` wide.

    Certification: room ``(i, j)``'s site is its free square shrunk by ``rho = r +
    LEVEL_CLEARANCE``.  Take a door in the wall between rooms A and B (say at ``x =
    x_w``, crossed along x; the other case swaps the axes), its centre ``y_c``.  The
    robot lies in the strip ``|n . p - s0| <= width / 2`` (:func:`robot_strip`); turned
    so that ``n`` points along +y, its reference point on the line ``y = y_c - s0``
    puts the whole robot within ``width / 2`` of ``y = y_c``, inside the door (the door
    is wider than ``width + 2 LEVEL_CLEARANCE``, checked).  The door centre is drawn so
    that this line crosses both sites (``y_c - s0`` at least ``rho`` from both rooms'
    y-walls).  The motion: from a site point of A translate inside A's site (convex)
    to the line, turn there, translate along the line into B's site.  While the
    reference point lies on a site the disk of radius ``rho`` is free; between the
    sites the robot lies within ``rho`` of the line in y, so it misses the y-walls
    bounding A and B (``rho`` away), and within the strip, so it misses the door's wall
    pieces; its x-extent stays ``rho`` inside the far walls of A and B.  Rooms joined
    along the tree are all joined, so all sites are connected.
    """

    name = "rooms"
    params = ("rooms", "size", "wall", "door", "narrow", "narrow_gap", "loops")

    def __init__(self, rooms: int = 3, size: float = 10.0, wall: float = 0.2, door: float = 1.2, narrow: float = 0.5,
                 narrow_gap: float = 0.5, loops: float = 0.25):  # fmt: skip
        self.rooms = _int_param("rooms", rooms, 2, 32)
        self.size = _float_param("size", size, 0.0, 1000.0, lo_open=True)
        self.wall = _float_param("wall", wall, 0.0, 100.0, lo_open=True)
        self.door = _float_param("door", door, 0.0, 100.0, lo_open=True)
        self.narrow = _float_param("narrow", narrow, 0.0, 1.0)
        self.narrow_gap = _float_param("narrow_gap", narrow_gap, 0.0, 1.0, lo_open=True, hi_open=True)
        self.loops = _float_param("loops", loops, 0.0, 1.0)
        if self.size / self.rooms <= self.wall:
            raise ValueError(
                f"wall (current value: {wall!r}) must be thinner than the room pitch size / rooms = {self.size / self.rooms!r}"
            )

    def _doors(self, R):
        """``(narrow door width, wide door width, rho, |s0|)`` for robot ``R``; raises when a door cannot be passed."""
        length, width, _nx, _ny, s0 = robot_strip(R)
        rho = R.radius + LEVEL_CLEARANCE
        dn = width + self.narrow_gap * (length - width)
        if not dn > width + 2.0 * LEVEL_CLEARANCE:
            raise ValueError(
                f"narrow_gap (current value: {self.narrow_gap!r}) makes narrow doors {dn!r} wide: no wider than the robot's "
                f"width {width!r} plus 2 LEVEL_CLEARANCE, so no robot pose can pass them; use a larger narrow_gap"
            )
        if not self.door > width + 2.0 * LEVEL_CLEARANCE:
            raise ValueError(
                f"door (current value: {self.door!r}) must exceed the robot's width plus 2 LEVEL_CLEARANCE = "
                f"{width + 2.0 * LEVEL_CLEARANCE!r}: no robot pose could pass the door"
            )
        inner = self.size / self.rooms - self.wall
        for name, dw in (("door", self.door), ("narrow door", dn)):
            need = 2.0 * max(rho + abs(s0), 0.5 * dw)
            if not inner > need:
                raise ValueError(
                    f"rooms (current value: {self.rooms!r}) leaves rooms {inner!r} wide inside, no wider than the "
                    f"{need!r} that a {name} {dw!r} wide and the robot (radius + LEVEL_CLEARANCE = {rho!r}) need: "
                    f"fewer rooms or a larger size"
                )
        return dn, self.door, rho, abs(s0)

    def check(self, robot):
        self._doors(_as_robot(robot))

    def level(self, robot, level):
        k = _check_level(level)
        R = _as_robot(robot)
        dn, dw, rho, s0 = self._doors(R)
        n, t = self.rooms, self.wall
        p = self.size / n
        h = 0.5 * t
        rng = self.rng(k)
        right, up = _perfect_tree(rng, n, n)
        # doors: the tree's walls (False in right/up), and the others with probability loops
        extra_r = rng.uniform(size=right.shape) < self.loops
        extra_u = rng.uniform(size=up.shape) < self.loops
        u_narrow_r = rng.uniform(size=right.shape)
        u_narrow_u = rng.uniform(size=up.shape)
        u_pos_r = rng.uniform(size=right.shape)
        u_pos_u = rng.uniform(size=up.shape)
        bars = []
        doors, joins = [], []

        def wall_with_door(lo, hi, has_door, narrow_u, pos_u):
            """The bar pieces (along the wall's own axis) of the inner wall over [lo, hi], minus its door, and the
            door's centre along that axis (None without a door)."""
            if not has_door:
                return [(lo, hi)], None
            width = dn if narrow_u < self.narrow else dw
            # the door centre: the crossing line y_c - s0 at least rho from both rooms' walls, the door inside the wall
            a = lo + h + max(rho + s0, 0.5 * width)
            b = hi - h - max(rho + s0, 0.5 * width)
            c = a + pos_u * (b - a)
            return [(lo, c - 0.5 * width), (c + 0.5 * width, hi)], c

        for i in range(n - 1):  # vertical walls x = (i + 1) p, one per room row j
            x = (i + 1) * p
            for j in range(n):
                has = (not right[i, j]) or bool(extra_r[i, j])
                pieces, c = wall_with_door(j * p, (j + 1) * p, has, u_narrow_r[i, j], u_pos_r[i, j])
                if c is not None:
                    doors.append((x, c))
                    joins.append((i * n + j, (i + 1) * n + j))
                for y0, y1 in pieces:
                    bars.append(_bar(x - h, max(0.0, y0 - h) if y0 == j * p else y0, x + h,
                                     min(self.size, y1 + h) if y1 == (j + 1) * p else y1))  # fmt: skip
        for j in range(n - 1):  # horizontal walls y = (j + 1) p, one per room column i
            y = (j + 1) * p
            for i in range(n):
                has = (not up[i, j]) or bool(extra_u[i, j])
                pieces, c = wall_with_door(i * p, (i + 1) * p, has, u_narrow_u[i, j], u_pos_u[i, j])
                if c is not None:
                    doors.append((c, y))
                    joins.append((i * n + j, i * n + j + 1))
                for x0, x1 in pieces:
                    bars.append(_bar(max(0.0, x0 - h) if x0 == i * p else x0, y - h,
                                     min(self.size, x1 + h) if x1 == (i + 1) * p else x1, y + h))  # fmt: skip
        lo = np.arange(n) * p + h + rho
        hi = np.arange(1, n + 1) * p - h - rho
        lo[0] = rho  # the outer rooms reach the bounds
        hi[-1] = self.size - rho
        ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        sites = np.column_stack([lo[ii.ravel()], lo[jj.ravel()], hi[ii.ravel()], hi[jj.ravel()]])
        world = World._trusted(tuple(bars), (0.0, 0.0, self.size, self.size), R, f"rooms[{k}]")
        cells = CellGraph(0.0, 0.0, p, n, np.array(doors, dtype=np.float64), np.array(joins, dtype=np.int64))
        return Level(world, sites, np.zeros((0, 3)), k, self, cells)

    def max_doors(self) -> int:
        """The most doors a level can have: the tree's ``rooms**2 - 1``, or with ``loops > 0`` every inner wall's."""
        n = self.rooms
        return 2 * n * (n - 1) if self.loops > 0.0 else n * n - 1


class Clutter(Family):
    """Convex and non-convex obstacles at an area ``density``, every passage at least ``min_gap`` wide.

    :meth:`World.generate` generalized: ``n = round(density * area / (pi E[r^2]))``
    obstacle circles (``2 r`` uniform in ``[size_min, size_max]``, so ``E[r^2] = (hi^3 - lo^3) /
    (12 (hi - lo))``, ``lo^2 / 4`` when ``lo = hi``) are placed in turn by rejection at
    least ``min_gap`` apart and from the bounds (:func:`_place_kernel`, the rule of
    :func:`polyworld.sim.world._place_circles`, ``max_tries`` candidates each; a circle that
    finds no place is left out, so ``density`` is a target: at the defaults 9.4 of the
    12 obstacles asked for are placed on average, an area density of the circles of
    0.074, over 500 levels; passages of ``min_gap`` leave room for about 12 obstacles of
    the default sizes in 10 x 10, so densities above 0.15 place about as many).  Each circle holds a random convex polygon
    (the hull of 5-8 points spread round it) or, with probability ``nonconvex``, an L, T
    or V shape (:func:`polyworld.sim.world._shape`; its convex parts are the template's,
    placed), rotated at random.  In a world of side ``size``.

    Certification: the site is the bounds shrunk by ``rho = r + LEVEL_CLEARANCE`` minus
    the holes, the circles grown by ``rho``.  ``min_gap > 2 rho`` (checked), so the holes
    are pairwise disjoint (centres ``r_a + r_b + min_gap`` apart) and strictly inside
    the site's rectangle (``min_gap - rho > rho`` from it).  A rectangle minus finitely
    many pairwise disjoint closed disks strictly inside it is path-connected (go
    straight and go round each disk in the way along a circle slightly larger than
    it), and the disk of radius ``rho`` about every point of that region misses every
    obstacle: all site points are connected for the robot at any heading.
    """

    name = "clutter"
    params = ("density", "size_min", "size_max", "min_gap", "nonconvex", "size", "max_tries")

    def __init__(self, density: float = 0.1, size_min: float = 0.5, size_max: float = 1.5, min_gap: float = 1.1,
                 nonconvex: float = 1 / 3, size: float = 10.0, max_tries: int = 64):  # fmt: skip
        self.density = _float_param("density", density, 0.0, 0.5)
        self.size_min = _float_param("size_min", size_min, 0.0, 100.0, lo_open=True)
        self.size_max = _float_param("size_max", size_max, self.size_min, 100.0)
        self.min_gap = _float_param("min_gap", min_gap, 0.0, 100.0)
        self.nonconvex = _float_param("nonconvex", nonconvex, 0.0, 1.0)
        self.size = _float_param("size", size, 0.0, 1000.0, lo_open=True)
        self.max_tries = _int_param("max_tries", max_tries, 1, 100_000)
        if self.size <= 2.0 * self.min_gap + self.size_max:
            raise ValueError(
                f"size (current value: {size!r}) must exceed 2 min_gap + size_max = {2.0 * self.min_gap + self.size_max!r}"
            )

    @property
    def n_obstacles(self) -> int:
        """The obstacles asked for: ``round(density * size^2 / (pi E[r^2]))``."""
        lo, hi = self.size_min, self.size_max
        er2 = lo * lo / 4.0 if hi == lo else (hi**3 - lo**3) / (12.0 * (hi - lo))
        return int(round(self.density * self.size * self.size / (math.pi * er2)))

    def check(self, robot):
        _check_passage("min_gap", self.min_gap, robot, "every passage lets it through at any heading")

    def level(self, robot, level):
        k, R = self._checked(robot, level)
        rng = self.rng(k)
        n, T = self.n_obstacles, self.max_tries
        b = np.array([0.0, 0.0, self.size, self.size])
        # every draw up front, in a fixed order: radii, centre candidates, shape kinds, turns, convex polygons
        radii = 0.5 * rng.uniform(self.size_min, self.size_max, n)
        U = rng.random((n, T, 2))
        nonconvex = rng.random(n) < self.nonconvex
        kinds = rng.integers(0, 3, n)
        turns = rng.uniform(-math.pi, math.pi, n)
        nverts = rng.integers(5, 9, n)
        jitter = rng.uniform(-0.3, 0.3, (n, 8))
        spread = rng.uniform(0.75, 1.0, (n, 8))
        centres = np.zeros((n, 3))
        which = np.zeros(n, dtype=np.int64)
        placed = _place_kernel(radii, U, b, self.min_gap, centres, which)
        centres = centres[:placed]
        polys = []
        hull = np.empty((8, 2))
        out = np.empty((placed, 8, 2))
        nc, kd, tn, nv = nonconvex.tolist(), kinds.tolist(), turns.tolist(), nverts.tolist()
        for p_, (q, (cx, cy, r)) in enumerate(zip(which[:placed].tolist(), centres.tolist())):
            c, s_ = math.cos(tn[q]), math.sin(tn[q])
            if nc[q]:
                # the outline and its parts turned and moved in one go (row by row the same as each on its own);
                # elementwise, not a matrix product: BLAS kernels differ by CPU (FMA or not) in the last bits
                V, cuts, parts = _template(kd[q])
                x, y = V[:, 0] * r, V[:, 1] * r
                X = np.column_stack([x * c - y * s_ + cx, x * s_ + y * c + cy])
                polys.append(Polygon._from_clean_parts(X[: cuts[0]], [X[a:b] for a, b in zip(cuts[:-1], cuts[1:])]))
            else:
                h = _convex_obstacle(r, nv[q], jitter[q], spread[q], c, s_, cx, cy, hull, out[p_])
                polys.append(Polygon._from_clean(out[p_, :h]))
        rho = R.radius + LEVEL_CLEARANCE
        sites = np.array([[rho, rho, self.size - rho, self.size - rho]])
        holes = np.column_stack([centres[:, 0], centres[:, 1], centres[:, 2] + rho])
        world = World._trusted(tuple(polys), (0.0, 0.0, self.size, self.size), R, f"clutter[{k}]")
        return Level(world, sites, holes, k, self)


#: The L, T and V shapes of :func:`polyworld.sim.world._shape` at unit radius and their convex parts (built on first use).
_TEMPLATES: dict = {}


def _template(kind: int):
    """Shape ``("L", "T", "V")[kind]`` at radius 1: its vertices then its convex parts' (CCW, :meth:`Polygon.convex_parts`)
    stacked, the row ends of each (the outline's first), and the parts' vertex arrays."""
    got = _TEMPLATES.get(kind)
    if got is None:
        P = Polygon(_shape(("L", "T", "V")[kind], 1.0))
        parts = [Q.vertices for Q in P.convex_parts()]
        cuts = np.cumsum([P.n] + [Q.shape[0] for Q in parts]).tolist()
        got = _TEMPLATES[kind] = (np.vstack([P.vertices] + parts), cuts, parts)
    return got


@kernel
def _place_kernel(radii, U, b, gap, out, which):
    """Place circles of ``radii`` in order, each at its first candidate ``U[k, t]`` (uniforms, mapped into the bounds
    ``b`` shrunk by ``r + gap``) at least ``gap`` from every circle placed before; a circle with no such candidate
    is left out and the next one tried.

    :func:`polyworld.sim.world._place_circles`'s rule on pre-drawn uniforms.  Writes the placed circles' ``(cx, cy,
    r)`` rows into ``out`` and their indices into ``which``; returns how many.
    """
    n = radii.shape[0]
    placed = 0
    for k in range(n):
        r = radii[k]
        m = r + gap
        if b[2] - b[0] < 2.0 * m or b[3] - b[1] < 2.0 * m:
            continue
        for t in range(U.shape[1]):
            cx = b[0] + m + U[k, t, 0] * (b[2] - b[0] - 2.0 * m)
            cy = b[1] + m + U[k, t, 1] * (b[3] - b[1] - 2.0 * m)
            ok = True
            for j in range(placed):
                if math.hypot(cx - out[j, 0], cy - out[j, 1]) < r + out[j, 2] + gap:
                    ok = False
                    break
            if ok:
                out[placed, 0] = cx
                out[placed, 1] = cy
                out[placed, 2] = r
                which[placed] = k
                placed += 1
                break
    return placed


@kernel
def _convex_obstacle(r, m, jitter, spread, c, s, cx, cy, hull, out):
    """A random convex obstacle in the circle of radius ``r`` about ``(cx, cy)`` into ``out``; returns its size.

    ``m`` points at angles ``(j + jitter[j]) 2 pi / m`` (jitter in ``(-0.3, 0.3)``: in
    angular order) and radii ``r spread[j]`` (``spread`` in ``[0.75, 1]``), their convex
    hull (:func:`_star_hull`; :func:`polyworld.sim.world._random_convex`'s shape), turned by
    the angle of cosine ``c`` and sine ``s`` and moved to ``(cx, cy)``.
    """
    for j in range(m):  # the points, in out (the hull goes to hull, then back to out, placed)
        t = (j + jitter[j]) * (2.0 * math.pi / m)
        out[j, 0] = r * spread[j] * math.cos(t)
        out[j, 1] = r * spread[j] * math.sin(t)
    h = _star_hull(out[:m], hull)
    for j in range(h):
        x = hull[j, 0]
        y = hull[j, 1]
        out[j, 0] = x * c - y * s + cx
        out[j, 1] = x * s + y * c + cy
    return h


@kernel
def _star_hull(P, out):
    """The convex hull (CCW, collinear points dropped) of points ``P`` sorted by angle about an interior point.

    Graham's scan (Graham 1972) from the point farthest from the origin, which is a hull
    vertex; writes the hull into ``out`` and returns its size.
    """
    n = P.shape[0]
    s = 0
    best = -1.0
    for i in range(n):
        d = P[i, 0] * P[i, 0] + P[i, 1] * P[i, 1]
        if d > best:
            best = d
            s = i
    m = 0
    for q in range(n + 1):
        x = P[(s + q) % n, 0]
        y = P[(s + q) % n, 1]
        while m >= 2 and (out[m - 1, 0] - out[m - 2, 0]) * (y - out[m - 2, 1]) - (out[m - 1, 1] - out[m - 2, 1]) * (
            x - out[m - 2, 0]
        ) <= 0.0:
            m -= 1
        if q < n:
            out[m, 0] = x
            out[m, 1] = y
            m += 1
    return m


_CLASSES = {"clutter": Clutter, "mazes": Mazes, "rooms": Rooms}


def family(name: str, **params) -> Family:
    """The family ``name`` of :data:`FAMILIES` with ``params`` (its constructor's; unknown ones raise ValueError)."""
    if name not in _CLASSES:
        raise ValueError(f"family (current value: {name!r}) must be one of {list(FAMILIES)}")
    cls = _CLASSES[name]
    extra = sorted(set(params) - set(cls.params))
    if extra:
        raise ValueError(f"family parameters {extra} (current values: {[params[e] for e in extra]!r}) are unknown to "
                         f"{name!r}: the choices are {list(cls.params)}")  # fmt: skip
    return cls(**params)


# ------------------------------------------------------------------------------ tasks
@kernel(numpy_errors=True)
def _draw_site_point(S, sites, cum, holes, out):
    """A point of the sites (area-weighted rectangle, uniform in it) outside every hole into ``out[0:2]``.

    ``cum`` holds the rectangles' cumulative areas.  False after :data:`SITE_TRIES` draws in holes.
    """
    m = sites.shape[0]
    for _ in range(SITE_TRIES):
        u = _draw_uniform(S) * cum[m - 1]
        k = 0
        while k < m - 1 and cum[k] < u:
            k += 1
        x = sites[k, 0] + _draw_uniform(S) * (sites[k, 2] - sites[k, 0])
        y = sites[k, 1] + _draw_uniform(S) * (sites[k, 3] - sites[k, 1])
        free = True
        for q in range(holes.shape[0]):
            dx = x - holes[q, 0]
            dy = y - holes[q, 1]
            if dx * dx + dy * dy <= holes[q, 2] * holes[q, 2]:
                free = False
                break
        if free:
            out[0] = x
            out[1] = y
            return True
    return False


@kernel(numpy_errors=True)
def _draw_level_task(S, lo, hi, sites, cum, holes, shapes, bounds, out, buf):
    """Draw a task on a level's sites from stream ``S``: start ``out[0:3]``, goal ``out[3:6]``.

    Start and goal are site points (:func:`_draw_site_point`) with headings uniform in
    ``(-pi, pi)``, ``lo <= |goal - start| <= hi``, and both pass the exact contact test
    (:func:`polyworld.sim.planning._pose_free` on ``shapes``, a :class:`polyworld.sim.planning.Shapes`).
    Returns 0, or -2 when :data:`polyworld.sim.tasks.START_TRIES` starts found no goal.
    Returns -1 if a site pose failed the contact test (a broken certificate: never, the tests check).
    """
    for _ in range(START_TRIES):
        if not _draw_site_point(S, sites, cum, holes, out[0:2]):
            continue
        out[2] = (2.0 * _draw_uniform(S) - 1.0) * math.pi
        if not _pose_free(shapes, bounds, out[0], out[1], out[2], buf):
            return -1
        for _g in range(GOAL_TRIES):
            if not _draw_site_point(S, sites, cum, holes, out[3:5]):
                continue
            d = math.sqrt((out[3] - out[0]) ** 2 + (out[4] - out[1]) ** 2)
            if d < lo or d > hi:
                continue
            out[5] = (2.0 * _draw_uniform(S) - 1.0) * math.pi
            if not _pose_free(shapes, bounds, out[3], out[4], out[5], buf):
                return -1
            return 0
    return -2


class SiteTables:
    """A level's arrays for :func:`draw_task`: sites, cumulative areas, holes, and the world's contact-test arrays."""

    __slots__ = ("sites", "cum", "holes", "R", "roff", "rrad", "W", "woff", "wbox", "grid", "gcells", "shapes", "bounds", "buf")

    def __init__(self, level: Level):
        w = level.world
        self.sites = np.ascontiguousarray(level.sites, dtype=np.float64)
        areas = (self.sites[:, 2] - self.sites[:, 0]) * (self.sites[:, 3] - self.sites[:, 1])
        if self.sites.shape[0] == 0 or not (areas > 0.0).all():
            raise AssertionError(f"level {level.index} of {level.family!r} has an empty site")
        self.cum = np.cumsum(areas)
        self.holes = np.ascontiguousarray(level.holes, dtype=np.float64).reshape(-1, 3)
        Rp = w.robot_packed
        Wp = w.packed
        self.R = np.ascontiguousarray(Rp.vertices)
        self.roff = np.ascontiguousarray(Rp.offsets)
        self.rrad = float(w.robot.radius)
        self.W = np.ascontiguousarray(Wp.vertices)
        self.woff = np.ascontiguousarray(Wp.offsets)
        self.wbox = np.ascontiguousarray(w.part_boxes)
        self.grid, self.gcells = w.part_grid
        self.shapes = (self.R, self.roff, self.rrad, self.W, self.woff, self.wbox, self.grid, self.gcells)  # planning.Shapes
        self.bounds = np.asarray(w.bounds, dtype=np.float64)
        self.buf = np.empty_like(self.R)


def draw_task(tables: SiteTables, stream, lo: float, hi: float) -> np.ndarray:
    """A certified task ``(start pose, goal pose)`` (6 floats) on a level from MRG32k3a ``stream`` (advanced).

    Within ``[lo, hi]`` straight-line distance when :data:`polyworld.sim.tasks.START_TRIES`
    starts find one; otherwise a second draw at any distance (deterministic: the same
    stream).  Raises AssertionError on a broken certificate (a site pose in contact).
    """
    t = tables
    out = np.empty(6)
    for a, b in ((lo, hi), (0.0, math.inf)):
        code = _draw_level_task(stream, a, b, t.sites, t.cum, t.holes, t.shapes, t.bounds, out, t.buf)
        if code == 0:
            return out
        if code == -1:
            raise AssertionError(f"a site pose {out.tolist()} touches an obstacle: the level's certificate is broken")
    raise AssertionError("no task on the level's sites")


def draw_level_index(stream, start_level: int, num_levels: int) -> int:
    """Level ``start_level + u``, ``u`` uniform in ``[0, num_levels)`` from ``stream`` (``0``: in ``[0, 2**62)``)."""
    if num_levels > 0:
        return int(start_level) + int(_draw_index(stream, num_levels))
    a = int(_draw_index(stream, 2**31))
    b = int(_draw_index(stream, 2**31))
    return int(start_level) + (a << 31 | b)


# ------------------------------------------------------------------------------ the doors' geodesic
#: The most doors a level's :func:`door_table` holds: its door-to-door table takes ``8 P**2`` bytes (512 KiB here).
MAX_DOORS = 256
#: Where :func:`door_table`'s parts start: the header ``(x0, y0, pitch, n, P)``, then each cell's four door slots.
_T_HEAD = 5


def door_table(cells: CellGraph) -> np.ndarray:
    """The array :func:`door_distance` reads: a level's cells, doors, and the shortest door-to-door paths.

    One float64 vector: ``(x0, y0, pitch, n, P)``; for each cell (flat ``i * n + j``) the
    indices of its doors, four slots, ``-1`` for none (a cell of a square grid has at
    most four neighbours, and a wall holds at most one door); the doors' ``(x, y)``; and
    ``D``, P x P row-major: the length of the shortest polyline from door ``a`` to door
    ``b`` whose corners are doors and whose every segment joins two doors of one cell
    (Floyd-Warshall, Floyd 1962, on the graph of those segments).  A cell's free square
    is convex, so each segment is free for a point.  Raises ValueError with more than
    :data:`MAX_DOORS` doors.
    """
    n = int(cells.n)
    P = int(cells.doors.shape[0])
    if P > MAX_DOORS:
        raise ValueError(
            f"a level of {P} doors is over MAX_DOORS = {MAX_DOORS} (its door table would take {8 * P * P} bytes): "
            f"use fewer cells or rooms, or Euclidean shaping"
        )
    C = n * n
    table = np.empty(_T_HEAD + 4 * C + 2 * P + P * P)
    table[:_T_HEAD] = (cells.x0, cells.y0, cells.pitch, n, P)
    _fill_door_table(np.ascontiguousarray(cells.doors, dtype=np.float64), np.ascontiguousarray(cells.joins, dtype=np.int64),
                     C, table)  # fmt: skip
    table.setflags(write=False)
    return table


@kernel
def _fill_door_table(doors, joins, C, table):
    """:func:`door_table`'s cell slots, door positions and door-to-door lengths into ``table`` (its header set)."""
    P = doors.shape[0]
    slots = table[_T_HEAD : _T_HEAD + 4 * C]
    slots[:] = -1.0
    for a in range(P):
        for e in range(2):
            c = joins[a, e]
            for q in range(4):
                if slots[4 * c + q] < 0.0:
                    slots[4 * c + q] = a
                    break
    xy = table[_T_HEAD + 4 * C : _T_HEAD + 4 * C + 2 * P]
    for a in range(P):
        xy[2 * a] = doors[a, 0]
        xy[2 * a + 1] = doors[a, 1]
    D = table[_T_HEAD + 4 * C + 2 * P :].reshape(P, P)
    D[:, :] = math.inf
    for a in range(P):
        D[a, a] = 0.0
    for c in range(C):
        for q in range(4):
            a = int(slots[4 * c + q])
            if a < 0:
                break
            for r in range(q + 1, 4):
                b = int(slots[4 * c + r])
                if b < 0:
                    break
                d = math.hypot(xy[2 * a] - xy[2 * b], xy[2 * a + 1] - xy[2 * b + 1])
                if d < D[a, b]:
                    D[a, b] = d
                    D[b, a] = d
    for m in range(P):
        for a in range(P):
            dam = D[a, m]
            if dam == math.inf:
                continue
            for b in range(P):
                d = dam + D[m, b]
                if d < D[a, b]:
                    D[a, b] = d


@kernel(inline=True, numpy_errors=True, allocates=False)
def _door_cell(table, x, y):
    """The flat cell of :func:`door_table` ``table`` that holds ``(x, y)`` (clamped to the grid)."""
    n = int(table[3])
    h = table[2]
    i = min(n - 1, max(0, int(math.floor((x - table[0]) / h))))
    j = min(n - 1, max(0, int(math.floor((y - table[1]) / h))))
    return i * n + j


@kernel(inline=True, numpy_errors=True, allocates=False)
def _door_route(table, x, y, gx, gy):
    """``(length, corner x, corner y)`` of :func:`door_distance`'s path: its length and its first corner (the door
    it leaves the point's cell by; the goal itself when they share a cell, or no door joins the cells)."""
    ci = _door_cell(table, x, y)
    cg = _door_cell(table, gx, gy)
    if ci == cg:
        return math.hypot(gx - x, gy - y), gx, gy
    n = int(table[3])
    P = int(table[4])
    base_xy = _T_HEAD + 4 * n * n
    base_d = base_xy + 2 * P
    best = math.inf
    wx = gx
    wy = gy
    for q in range(4):
        a = int(table[_T_HEAD + 4 * ci + q])
        if a < 0:
            break
        ax = table[base_xy + 2 * a]
        ay = table[base_xy + 2 * a + 1]
        da = math.hypot(ax - x, ay - y)
        for r in range(4):
            b = int(table[_T_HEAD + 4 * cg + r])
            if b < 0:
                break
            d = da + table[base_d + a * P + b] + math.hypot(gx - table[base_xy + 2 * b], gy - table[base_xy + 2 * b + 1])
            if d < best:
                best = d
                wx = ax
                wy = ay
    if best == math.inf:  # no door joins the cells (not a level of a family): the straight line
        return math.hypot(gx - x, gy - y), gx, gy
    return best, wx, wy


@kernel(numpy_errors=True, allocates=False)
def door_distance(table, x, y, gx, gy):
    """The length of the shortest path from ``(x, y)`` to ``(gx, gy)`` through the doors of :func:`door_table` ``table``.

    In one cell the straight line (the cell is convex); otherwise the least ``|p - a| +
    D[a, b] + |b - g|`` over the doors ``a`` of the point's cell and ``b`` of the goal's:
    the shortest polyline whose corners are doors, each segment in one cell (the
    geodesic of a point that must pass each door at its midpoint).  It is at least the
    straight-line distance, and it is continuous across a door's midpoint.  A point
    off the cells' grid counts in the nearest cell.
    """
    return _door_route(table, x, y, gx, gy)[0]


@kernel(numpy_errors=True, allocates=False)
def door_waypoint(table, x, y, gx, gy):
    """``(x, y)`` of the first corner of :func:`door_distance`'s path: the door by which the shortest path leaves the
    point's cell (the goal when they share a cell)."""
    _, wx, wy = _door_route(table, x, y, gx, gy)
    return wx, wy
