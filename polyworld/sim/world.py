"""Worlds: polygon obstacles inside walled bounds, a robot shape, named layouts and files.

A :class:`World` is immutable and hashable.  It holds

- ``obstacles``: polygons in world coordinates (convex or not, they may overlap);
- ``bounds = (xmin, ymin, xmax, ymax)``: the region the robot lives in, closed by four
  wall boxes just outside it (``walls``, each ``WALL_THICKNESS`` thick), so that the
  bounds act as obstacles like any other;
- ``robot``: a polygon in its LOCAL frame, whose origin is the reference point of the
  pose ``q = (x, y, theta)`` (``R(q)`` rotates about it, then translates; see
  :mod:`polyworld.geometry.se2`).  Presets put the origin at the centroid.

The fast kernels see a world through :attr:`World.packed`: the convex parts of
``all_obstacles`` (obstacles then walls) in one flat vertex array with offsets, the
layout :mod:`polyworld.geometry.batch` and :mod:`polyworld.sim.motion` use.

Named layouts (:data:`LAYOUTS`) and the procedural generator (:meth:`World.generate`)
build default worlds of about 10 x 10 units; :func:`resolve_world` accepts a World, a
layout name or a ``.json`` / ``.toml`` file, which is what ``gym.make(...,
world=...)`` passes through.

File format (JSON; TOML with the same keys)::

    {
      "name": "two boxes",
      "bounds": [0.0, 0.0, 10.0, 10.0],
      "robot": "box",                      # a preset name, or [[x, y], ...] local frame
      "obstacles": [                       # each a vertex list (either orientation) ...
        [[2, 2], [3, 2], [3, 3], [2, 3]],
        {"vertices": [[6, 6], [8, 6], [7, 8]]}   # ... or a table with "vertices"
      ]
    }
"""

from __future__ import annotations

import json
import math
import os
from collections import namedtuple
from pathlib import Path

import numpy as np

from polyworld._attrs import readonly
from polyworld.errors import GeometryError, InfeasibleError
from polyworld.geometry.polygon import Polygon, pack_parts
from polyworld.sim.moving import MovingObstacle, moving_from_dict

__all__ = [
    "World",
    "PackedWorld",
    "InfeasibleError",
    "LAYOUTS",
    "DYNAMIC_LAYOUTS",
    "ROBOT_PRESETS",
    "WALL_THICKNESS",
    "robot_preset",
    "resolve_world",
    "dynamic_layout",
]

#: Thickness in world units of the four wall boxes just outside the bounds.  Not a
#: tolerance: any positive value works, it only has to be thick enough that a robot
#: stepping outside is caught by the continuous collision check (1 unit is twice the
#: longest motion of one environment step at the default speeds).
WALL_THICKNESS = 1.0

#: Named layouts accepted by :meth:`World.layout` and :func:`resolve_world`.
LAYOUTS = ("empty", "cluttered", "corridor", "maze", "piano")

#: Layout names served with moving obstacles (:func:`dynamic_layout`, :func:`resolve_world`).
DYNAMIC_LAYOUTS = ("dynamic",)

#: Robot presets accepted by :func:`robot_preset` (local frame, origin at the centroid).
ROBOT_PRESETS = ("box", "triangle", "lshape", "rod")

#: Obstacle diameters of the ``cluttered`` layout (world units).
_CLUTTERED_SIZE = (0.5, 1.5)

#: Keys of a world file (see the module docstring).
_FILE_KEYS = ("name", "bounds", "robot", "obstacles", "moving")


#: The convex parts of a world's obstacles packed for numba kernels: part ``k`` has
#: vertices ``vertices[offsets[k]:offsets[k + 1]]`` (CCW, world frame) and belongs to
#: ``all_obstacles[owner[k]]``.
PackedWorld = namedtuple("PackedWorld", ["vertices", "offsets", "owner"])


# ============================================================================ robots
def _centred(V) -> Polygon:
    P = Polygon(V)
    return Polygon._from_clean(P.vertices - P.centroid)


def robot_preset(name: str) -> Polygon:
    """Return the robot preset ``name`` as a Polygon in its local frame (origin at the centroid).

    ============  =====================================================================
    ``box``       0.5 x 0.3 rectangle, long side along the local x axis
    ``triangle``  isosceles triangle 0.5 long (apex along +x), 0.4 wide at the base
    ``lshape``    L of two 0.6-long arms, 0.18 thick (non-convex)
    ``rod``       1.0 x 0.12 rectangle: the piano-mover's rod
    ============  =====================================================================

    Raises
    ------
    ValueError
        For an unknown name; the message lists the choices.

    Examples
    --------
    >>> robot_preset("box").vertices.tolist()
    [[-0.25, -0.15], [0.25, -0.15], [0.25, 0.15], [-0.25, 0.15]]
    >>> robot_preset("lshape").is_convex
    False
    """
    if name == "box":
        return Polygon.box(0.5, 0.3)
    if name == "triangle":
        return _centred([(0.5, 0.0), (0.0, 0.2), (0.0, -0.2)])
    if name == "lshape":
        a, t = 0.6, 0.18
        return _centred([(0, 0), (a, 0), (a, t), (t, t), (t, a), (0, a)])
    if name == "rod":
        return Polygon.box(1.0, 0.12)
    raise ValueError(f"robot (current value: {name!r}) must be a Polygon, a vertex list or one of the presets {list(ROBOT_PRESETS)}")


def _as_robot(robot) -> Polygon:
    if isinstance(robot, Polygon):
        return robot
    if isinstance(robot, str):
        return robot_preset(robot)
    try:
        return Polygon(robot)
    except GeometryError as exc:
        raise GeometryError(
            f"robot (current value: {robot!r}) must be a Polygon, a vertex list or one of the presets "
            f"{list(ROBOT_PRESETS)}: {exc}"
        ) from None


def _robot_name(robot: Polygon):
    for name in ROBOT_PRESETS:
        if robot == robot_preset(name):
            return name
    return None


def _extent(P: Polygon) -> tuple[float, float]:
    """(length, width) of a polygon: its diameter and its smallest width over all directions.

    The smallest width of a convex hull is attained across one of its edge normals
    (rotating calipers, Toussaint 1983), and the diameter between two vertices.
    """
    V = P.vertices
    D = V[:, None, :] - V[None, :, :]
    length = float(np.max(np.hypot(D[..., 0], D[..., 1])))
    width = math.inf
    n = V.shape[0]
    for i in range(n):
        e = V[(i + 1) % n] - V[i]
        nrm = np.array([e[1], -e[0]]) / math.hypot(e[0], e[1])
        proj = V[:, 0] * nrm[0] + V[:, 1] * nrm[1]  # elementwise, not a matrix product: BLAS kernels differ by CPU
        width = min(width, float(proj.max() - proj.min()))
    return length, width


# ============================================================================ the world
def _as_bounds(bounds) -> tuple[float, float, float, float]:
    try:
        b = tuple(float(v) for v in bounds)
    except (TypeError, ValueError):
        raise ValueError(f"bounds (current value: {bounds!r}) must be four numbers (xmin, ymin, xmax, ymax)") from None
    if len(b) != 4:
        raise ValueError(f"bounds (current value: {bounds!r}) must be four numbers (xmin, ymin, xmax, ymax)")
    if not all(math.isfinite(v) for v in b):
        raise ValueError(f"bounds (current value: {bounds!r}) must be finite")
    if not (b[0] < b[2] and b[1] < b[3]):
        raise ValueError(f"bounds (current value: {bounds!r}) must have xmin < xmax and ymin < ymax")
    return b


def _as_obstacle(P, i: int) -> Polygon:
    if isinstance(P, Polygon):
        return P
    if isinstance(P, (str, bytes)) or P is None:
        raise GeometryError(f"obstacles[{i}] (current value: {P!r}) is not a polygon: give a Polygon or an (n, 2) vertex list")
    try:
        return Polygon(P)
    except GeometryError as exc:
        raise GeometryError(f"obstacles[{i}] (current value: {P!r}) is not a polygon: {exc}") from None


class World:
    """Polygon obstacles in walled bounds, and the robot that moves among them.

    Parameters
    ----------
    obstacles : sequence of Polygon or (n, 2) vertex lists
        Obstacles in world coordinates, convex or not; they may overlap each other.
        An obstacle must reach inside the bounds.
    bounds : (xmin, ymin, xmax, ymax)
        The walled region.  ``xmin < xmax`` and ``ymin < ymax``.
    robot : str, Polygon or (n, 2) vertex list
        A preset name of :data:`ROBOT_PRESETS` or a polygon in the robot's local frame
        (its origin is the reference point that the pose places).
    name : str
        A label (layout name, file name...).

    Raises
    ------
    GeometryError
        When an obstacle is not a polygon (the message names its index) or lies
        entirely outside the bounds, or when the robot is not a polygon.
    ValueError
        For bad bounds or an unknown robot preset.

    Notes
    -----
    A World is immutable and hashable (by content), so planners can be cached per
    world (:func:`polyworld.sim.planning.get_planner`).

    Examples
    --------
    >>> w = World([[(2, 2), (3, 2), (3, 3), (2, 3)]], bounds=(0, 0, 5, 5), robot="box")
    >>> len(w.obstacles), len(w.walls), len(w.all_obstacles)
    (1, 4, 5)
    >>> w.packed.offsets.tolist(), w.packed.owner.tolist()
    ([0, 4, 8, 12, 16, 20], [0, 1, 2, 3, 4])
    >>> World.from_dict(w.to_dict()) == w
    True
    """

    __slots__ = ("_obstacles", "_bounds", "_robot", "_name", "_walls", "_packed", "_robot_packed", "_part_grid", "_part_grid_near",
                 "_hash", "_moving", "_part_boxes")

    def __init__(self, obstacles=(), bounds=(0.0, 0.0, 10.0, 10.0), robot="box", name: str = "custom", moving=()):
        if isinstance(obstacles, (Polygon, str, bytes)):
            raise GeometryError(f"obstacles (current value: {obstacles!r}) must be a sequence of polygons")
        try:
            items = list(obstacles)
        except TypeError:
            raise GeometryError(f"obstacles (current value: {obstacles!r}) must be a sequence of polygons") from None
        b = _as_bounds(bounds)
        obs = tuple(_as_obstacle(P, i) for i, P in enumerate(items))
        for i, P in enumerate(obs):
            x0, y0, x1, y1 = P.bounds
            if x1 < b[0] or x0 > b[2] or y1 < b[1] or y0 > b[3]:
                raise GeometryError(
                    f"obstacles[{i}] (bounding box {(x0, y0, x1, y1)!r}) lies entirely outside the bounds {b!r}"
                )
        R = _as_robot(robot)
        if not isinstance(name, str):
            raise ValueError(f"name (current value: {name!r}) must be a string")
        walls = _walls(b)
        object.__setattr__(self, "_obstacles", obs)
        object.__setattr__(self, "_bounds", b)
        object.__setattr__(self, "_robot", R)
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_walls", walls)
        object.__setattr__(self, "_packed", None)
        object.__setattr__(self, "_robot_packed", None)
        object.__setattr__(self, "_part_grid", None)
        object.__setattr__(self, "_part_boxes", None)
        object.__setattr__(self, "_part_grid_near", {})
        object.__setattr__(self, "_hash", None)
        object.__setattr__(self, "_moving", _as_moving(moving, b))

    @classmethod
    def _trusted(cls, obstacles: tuple, bounds: tuple, robot: Polygon, name: str) -> World:
        """A World of already valid parts, none re-checked: a tuple of Polygons that reach inside ``bounds`` (a tuple
        of 4 floats, ``xmin < xmax``, ``ymin < ymax``), a robot Polygon and a name (the level families' worlds).

        The walls of the bounds and the robot's packed parts are shared with the worlds made before with the
        same ones (both immutable)."""
        w = cls.__new__(cls)
        walls = _WALLS.get(bounds)
        if walls is None:
            if len(_WALLS) >= 64:
                _WALLS.clear()
            walls = _WALLS[bounds] = _walls(bounds)
        rp = _ROBOT_PACKED.get(id(robot))
        if rp is None or rp[0] is not robot:
            if len(_ROBOT_PACKED) >= 64:
                _ROBOT_PACKED.clear()
            rp = _ROBOT_PACKED[id(robot)] = (robot, _pack((robot,)))
        # pack_parts(obstacles + walls), without its checks: each polygon's convex parts, in order
        parts = [Q._v for P in obstacles + walls for Q in ((P,) if P._convex else P._parts)]
        counts = [1 if P._convex else len(P._parts) for P in obstacles + walls]
        V = np.concatenate(parts, axis=0)
        off = np.zeros(len(parts) + 1, dtype=np.int64)
        np.cumsum([v.shape[0] for v in parts], out=off[1:])
        owner = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
        for a in (V, off, owner):
            a.setflags(write=False)
        for key, value in (("_obstacles", obstacles), ("_bounds", bounds), ("_robot", robot), ("_name", name),
                           ("_walls", walls), ("_packed", PackedWorld(V, off, owner)), ("_robot_packed", rp[1]), ("_part_grid", None),
                           ("_part_boxes", None), ("_part_grid_near", {}), ("_hash", None), ("_moving", ())):  # fmt: skip
            object.__setattr__(w, key, value)
        return w

    def __setattr__(self, key, value):
        raise AttributeError(f"World is immutable: cannot set {key!r} (use with_robot or build a new World)")

    # ------------------------------------------------------------------ properties
    obstacles = readonly("_obstacles", tuple[Polygon, ...], "The obstacles, world frame, as given (convex or not).")
    bounds = readonly("_bounds", tuple[float, float, float, float], "``(xmin, ymin, xmax, ymax)``.")
    robot = readonly("_robot", Polygon, "The robot in its local frame (origin = the reference point of the pose).")

    @property
    def name(self) -> str:
        return self._name

    walls = readonly(
        "_walls", tuple[Polygon, ...], "Four boxes just outside the bounds (bottom, right, top, left), ``WALL_THICKNESS`` thick."
    )

    @property
    def all_obstacles(self) -> tuple[Polygon, ...]:
        """``obstacles + walls``: everything the robot must not touch."""
        return self._obstacles + self._walls

    moving = readonly(
        "_moving", tuple, "The moving obstacles (:class:`polyworld.sim.moving.MovingObstacle`; empty for a static world)."
    )

    @property
    def robot_parts(self) -> list[Polygon]:
        """Convex parts of the robot (local frame)."""
        return self._robot.convex_parts()

    @property
    def packed(self) -> PackedWorld:
        """Convex parts of :attr:`all_obstacles` packed flat (cached): see :data:`PackedWorld`."""
        if self._packed is None:
            object.__setattr__(self, "_packed", _pack(self.all_obstacles))
        return self._packed

    @property
    def part_boxes(self) -> np.ndarray:
        """Axis-aligned boxes ``(x_min, y_min, x_max, y_max)`` of the parts of :attr:`packed`, shape ``(K, 4)`` (cached, read-only)."""
        if self._part_boxes is None:
            B = self._boxes()
            B.setflags(write=False)
            object.__setattr__(self, "_part_boxes", B)
        return self._part_boxes

    def _boxes(self) -> np.ndarray:
        W, off, _ = self.packed
        if off.shape[0] < 2:
            return np.zeros((0, 4))
        return np.column_stack([
            np.minimum.reduceat(W[:, 0], off[:-1]), np.minimum.reduceat(W[:, 1], off[:-1]),
            np.maximum.reduceat(W[:, 0], off[:-1]), np.maximum.reduceat(W[:, 1], off[:-1]),
        ])  # fmt: skip

    @property
    def part_grid(self) -> tuple[np.ndarray, np.ndarray]:
        """The uniform grid over :attr:`part_boxes` (cached): :func:`polyworld.geometry.grid.part_grid`'s ``(G, C)``.

        Built once per world and shared by the environments' motion and observation
        kernels, the planner and the task draw: the broad phase of every query near a point.
        """
        if self._part_grid is None:
            from polyworld.geometry.grid import part_grid

            object.__setattr__(self, "_part_grid", part_grid(self.part_boxes))
        return self._part_grid

    def part_grid_near(self, e: float) -> tuple[np.ndarray, np.ndarray]:
        """:attr:`part_grid` with each cell's list of the parts within reach of queries of half side ``e``
        (:func:`polyworld.geometry.grid.grid_neighbourhoods`; cached per ``e``).

        The environments' step queries (the parts near the robot) read one sorted list
        from it instead of visiting several cells; the parts found are the same.
        """
        key = float(e)
        got = self._part_grid_near.get(key)
        if got is None:
            from polyworld.geometry.grid import grid_neighbourhoods

            got = grid_neighbourhoods(*self.part_grid, self.part_boxes, key)
            self._part_grid_near[key] = got
        return got

    @property
    def robot_packed(self) -> PackedWorld:
        """Convex parts of the robot packed like :attr:`packed` (local frame, ``owner`` all 0)."""
        if self._robot_packed is None:
            object.__setattr__(self, "_robot_packed", _pack((self._robot,)))
        return self._robot_packed

    @property
    def size(self) -> tuple[float, float]:
        """``(xmax - xmin, ymax - ymin)``."""
        b = self._bounds
        return (b[2] - b[0], b[3] - b[1])

    # ------------------------------------------------------------------ derived worlds
    def with_robot(self, robot) -> World:
        """The same obstacles and bounds with another robot (preset name or polygon)."""
        return World(self._obstacles, self._bounds, robot, self._name, moving=self._moving)

    # ------------------------------------------------------------------ dunder
    def _key(self):
        k = (self._bounds, self._name, self._robot, self._obstacles)
        return k + (self._moving,) if self._moving else k

    def __eq__(self, other) -> bool:
        if not isinstance(other, World):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        if self._hash is None:
            object.__setattr__(self, "_hash", hash(self._key()))
        return self._hash

    def __repr__(self) -> str:
        rn = _robot_name(self._robot)
        robot = repr(rn) if rn else repr(self._robot)
        return f"World(name={self._name!r}, bounds={self._bounds!r}, robot={robot}, {len(self._obstacles)} obstacles)"

    def __reduce__(self):
        return (World.from_dict, (self.to_dict(),))

    # ------------------------------------------------------------------ files
    def to_dict(self) -> dict:
        """A plain dict (lists and floats) of the world: the file format of the module docstring.

        A preset robot is written by name; any other robot as its local vertex list.
        """
        rn = _robot_name(self._robot)
        d = {
            "name": self._name,
            "bounds": list(self._bounds),
            "robot": rn if rn else self._robot.vertices.tolist(),
            "obstacles": [P.vertices.tolist() for P in self._obstacles],
        }
        if self._moving:
            d["moving"] = [m.to_dict() for m in self._moving]
        return d

    @classmethod
    def from_dict(cls, data) -> World:
        """Build a World from the dict of :meth:`to_dict` (or of a JSON / TOML file).

        Raises
        ------
        ValueError
            Naming the key that is missing, unknown or wrong (``obstacles[2]``...).
        """
        if not isinstance(data, dict):
            raise ValueError(f"a world must be a mapping with keys {list(_FILE_KEYS)}, got {type(data).__name__}")
        unknown = sorted(set(data) - set(_FILE_KEYS))
        if unknown:
            raise ValueError(f"unknown key(s) {unknown} in the world; allowed keys are {list(_FILE_KEYS)}")
        name = data.get("name", "custom")
        if not isinstance(name, str):
            raise ValueError(f"key 'name' (current value: {name!r}) must be a string")
        if "bounds" not in data:
            raise ValueError("key 'bounds' is missing: give [xmin, ymin, xmax, ymax]")
        try:
            bounds = _as_bounds(data["bounds"])
        except ValueError as exc:
            raise ValueError(f"key 'bounds': {exc}") from None
        obstacles = data.get("obstacles", [])
        if not isinstance(obstacles, (list, tuple)):
            raise ValueError(f"key 'obstacles' (current value: {obstacles!r}) must be a list of vertex lists")
        polys = []
        for i, item in enumerate(obstacles):
            if isinstance(item, dict):
                extra = sorted(set(item) - {"vertices"})
                if extra or "vertices" not in item:
                    raise ValueError(
                        f"key 'obstacles[{i}]' (current value: {item!r}) must be a vertex list or a table with the one key 'vertices'"
                    )
                item = item["vertices"]
            try:
                polys.append(_as_obstacle(item, i))
            except GeometryError as exc:
                raise ValueError(f"key 'obstacles[{i}]': {exc}") from None
        robot = data.get("robot", "box")
        try:
            R = _as_robot(robot)
        except ValueError as exc:
            raise ValueError(f"key 'robot': {exc}") from None
        moving = data.get("moving", [])
        if not isinstance(moving, (list, tuple)):
            raise ValueError(f"key 'moving' (current value: {moving!r}) must be a list of moving-obstacle tables")
        try:
            moving = _as_moving(moving, bounds, key="moving")
        except ValueError as exc:
            raise ValueError(f"key {exc}") from None
        try:
            return cls(polys, bounds, R, name, moving=moving)
        except ValueError as exc:
            raise ValueError(f"key 'obstacles': {exc}") from None

    def save(self, path) -> Path:
        """Write the world to ``path``: JSON for ``.json``, TOML for ``.toml``.  Returns the path.

        Floats are written with ``repr``, so :meth:`load` gives back an equal World.  The write
        is atomic (a temporary file beside ``path``, then a rename): a kill midway leaves the
        previous file whole.
        """
        from polyworld._io import atomic_write_text

        p = Path(path)
        suffix = p.suffix.lower()
        d = self.to_dict()
        if suffix == ".json":
            atomic_write_text(p, json.dumps(d, indent=2) + "\n")
        elif suffix == ".toml":
            atomic_write_text(p, _to_toml(d))
        else:
            raise ValueError(f"path (current value: {str(path)!r}) must end in '.json' or '.toml'")
        return p

    @classmethod
    def load(cls, path) -> World:
        """Read a world written by :meth:`save` or by hand (JSON or TOML, by suffix).

        Raises
        ------
        FileNotFoundError
            When the file does not exist.
        ValueError
            For a bad suffix, a file that is not UTF-8 text, unparsable content, or a
            wrong key (named in the message).
        """
        p = Path(path)
        suffix = p.suffix.lower()
        if suffix not in (".json", ".toml"):
            raise ValueError(f"path (current value: {str(path)!r}) must end in '.json' or '.toml'")
        try:
            text = p.read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise ValueError(
                f"{str(path)!r} is not a UTF-8 text file (byte {exc.start}: {exc.object[exc.start:exc.start + 1]!r}): "
                f"a world file is JSON or TOML text, as World.save writes"
            ) from None
        try:
            if suffix == ".json":
                data = json.loads(text)
            else:
                import tomllib

                data = tomllib.loads(text)
        except ValueError as exc:  # json.JSONDecodeError and tomllib.TOMLDecodeError
            raise ValueError(f"{str(path)!r} is not valid {suffix[1:].upper()}: {exc}") from None
        try:
            return cls.from_dict(data)
        except ValueError as exc:
            raise ValueError(f"{str(path)!r}: {exc}") from None

    # ------------------------------------------------------------------ layouts
    @classmethod
    def layout(cls, name: str, seed=None, robot=None) -> World:
        """The named layout ``name`` of :data:`LAYOUTS` in a 10 x 10 world.

        ==============  ==================================================================
        ``empty``       no obstacles
        ``cluttered``   :meth:`generate`: 12 convex and non-convex obstacles 0.5 to
                        1.5 across, passages at least 1 unit wide (seed 0 unless given)
        ``corridor``    a serpentine corridor about 2.2 wide between three baffles
        ``maze``        a 5 x 5 perfect maze of 2-unit cells (randomized depth-first
                        search, seed 0 unless given), walls 0.2 thick
        ``piano``       a wall across the world with one gap narrower than the robot's
                        length and wider than its width: the robot passes only turned
                        across the wall (default robot: the ``rod``)
        ==============  ==================================================================

        Parameters
        ----------
        name : str
        seed : int, optional
            For the random layouts (``cluttered``, ``maze``); ignored by the others.
        robot : str or Polygon, optional
            Default ``"rod"`` for ``piano``, ``"box"`` otherwise.  The piano's gap is
            sized from the robot: ``width + (length - width) / 2`` (see :func:`_extent`).

        Examples
        --------
        >>> w = World.layout("piano")
        >>> gap = w.piano_gap()
        >>> round(gap, 2), gap < 1.0
        (0.56, True)
        """
        if name not in LAYOUTS:
            raise ValueError(f"layout (current value: {name!r}) must be one of {list(LAYOUTS)}")
        if robot is None:
            robot = "rod" if name == "piano" else "box"
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
            raise ValueError(f"seed (current value: {seed!r}) must be an integer or None")
        s = 0 if seed is None else int(seed)
        if name == "empty":
            return cls((), robot=robot, name="empty")
        if name == "cluttered":
            w = cls.generate(12, size=_CLUTTERED_SIZE, seed=s, robot=robot, min_gap=1.0)
            return World(w.obstacles, w.bounds, w.robot, "cluttered")
        if name == "corridor":
            return cls(_corridor(), robot=robot, name="corridor")
        if name == "maze":
            return cls(_maze(s), robot=robot, name="maze")
        R = _as_robot(robot)
        return cls(_piano(R), robot=R, name="piano")

    def piano_gap(self) -> float:
        """Width of the piano layout's gap for this world's robot (see :meth:`layout`)."""
        length, width = _extent(self._robot)
        return width + 0.5 * (length - width)

    @classmethod
    def generate(
        cls,
        n_obstacles: int = 12,
        size=(0.4, 1.2),
        seed=0,
        bounds=(0.0, 0.0, 10.0, 10.0),
        robot="box",
        convex_only: bool = False,
        min_gap: float = 1.0,
        max_tries: int = 200,
    ) -> World:
        """A random field of obstacles that keeps clear passages between them.

        Each obstacle gets a diameter ``D`` uniform in ``size`` and is drawn inside
        the circle of radius ``D / 2`` about its centre: a random convex polygon, or
        (one time in three unless ``convex_only``) an L, T or V shape, rotated at
        random.  Centres are drawn uniformly and rejected unless the circle keeps
        ``min_gap`` from every other circle and from the bounds, so every passage is
        at least ``min_gap`` wide and the free space is connected for any robot
        narrower than ``min_gap``.

        Parameters
        ----------
        n_obstacles : int
        size : (float, float)
            Smallest and largest obstacle diameter, world units.
        seed : int
            Seed of ``numpy.random.default_rng``.
        bounds, robot
            As for :class:`World`.
        convex_only : bool
            Only convex obstacles.
        min_gap : float
            Smallest passage width, world units.
        max_tries : int
            Centre draws per obstacle before giving up.

        Raises
        ------
        InfeasibleError
            When an obstacle finds no place after ``max_tries`` draws (the message
            says how many were placed): fewer, smaller obstacles or a smaller gap.
        ValueError
            For bad arguments.

        Examples
        --------
        >>> w = World.generate(n_obstacles=5, seed=1)
        >>> len(w.obstacles), w == World.generate(n_obstacles=5, seed=1)
        (5, True)
        """
        if isinstance(n_obstacles, bool) or not isinstance(n_obstacles, (int, np.integer)) or n_obstacles < 0:
            raise ValueError(f"n_obstacles (current value: {n_obstacles!r}) must be an integer >= 0")
        try:
            lo, hi = (float(v) for v in size)
        except (TypeError, ValueError):
            raise ValueError(f"size (current value: {size!r}) must be two numbers (min, max)") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
            raise ValueError(f"size (current value: {size!r}) must satisfy 0 < min <= max, finite")
        if not (isinstance(min_gap, (int, float)) and math.isfinite(min_gap) and min_gap >= 0):
            raise ValueError(f"min_gap (current value: {min_gap!r}) must be a finite number >= 0")
        if isinstance(max_tries, bool) or not isinstance(max_tries, (int, np.integer)) or max_tries < 1:
            raise ValueError(f"max_tries (current value: {max_tries!r}) must be an integer >= 1")
        b = _as_bounds(bounds)
        rng = np.random.default_rng(seed)
        if 2 * (0.5 * lo + min_gap) > min(b[2] - b[0], b[3] - b[1]):
            raise InfeasibleError(f"an obstacle of diameter {lo!r} with min_gap {min_gap!r} does not fit in the bounds {b!r}")
        best = 0
        for _restart in range(_GENERATE_RESTARTS):
            centres = _place_circles(rng, int(n_obstacles), lo, hi, min_gap, b, int(max_tries))
            if len(centres) == n_obstacles:
                break
            best = max(best, len(centres))
        else:
            raise InfeasibleError(
                f"placed at most {best} of {n_obstacles} obstacles in {_GENERATE_RESTARTS} attempts of {max_tries} "
                f"draws per obstacle (min_gap={min_gap!r}, size={size!r}): ask for fewer or smaller obstacles or a smaller gap"
            )
        polys = []
        for cx, cy, r in centres:
            if not convex_only and rng.uniform() < 1 / 3:
                V = _shape(("L", "T", "V")[int(rng.integers(0, 3))], r)
            else:
                V = _random_convex(rng, r)
            t = rng.uniform(-math.pi, math.pi)
            c, s = math.cos(t), math.sin(t)
            # turned by t and moved, elementwise, not a matrix product: BLAS kernels differ by CPU (FMA or not)
            x, y = V[:, 0], V[:, 1]
            polys.append(Polygon(np.column_stack([x * c - y * s + cx, x * s + y * c + cy])))
        return cls(polys, b, robot, name=f"generated(seed={seed!r})")


#: Whole-layout attempts of :meth:`World.generate` before it gives up.
_GENERATE_RESTARTS = 50


def _walls(b) -> tuple:
    """The four wall boxes of bounds ``b`` (bottom, right, top, left), ``WALL_THICKNESS`` thick."""
    W = WALL_THICKNESS
    xmin, ymin, xmax, ymax = b
    # four boxes, CCW from their lower left corner, of positive area (xmin < xmax, ymin < ymax): valid as
    # they are (what Polygon's checks would return, without their cost on every world of a level family)
    return tuple(Polygon._from_clean(np.array(V, dtype=np.float64)) for V in (
        [(xmin - W, ymin - W), (xmax + W, ymin - W), (xmax + W, ymin), (xmin - W, ymin)],  # bottom
        [(xmax, ymin), (xmax + W, ymin), (xmax + W, ymax), (xmax, ymax)],  # right
        [(xmin - W, ymax), (xmax + W, ymax), (xmax + W, ymax + W), (xmin - W, ymax + W)],  # top
        [(xmin - W, ymin), (xmin, ymin), (xmin, ymax), (xmin - W, ymax)],  # left
    ))  # fmt: skip


#: The walls of :meth:`World._trusted` by bounds, and the robots' packed parts by robot (each a few entries).
_WALLS: dict = {}
_ROBOT_PACKED: dict = {}


def _place_circles(rng, n, lo, hi, gap, b, tries):
    """Up to ``n`` circles ``(cx, cy, r)``, ``2 r`` uniform in ``[lo, hi]``, ``gap`` apart and from the bounds.

    Stops early (returns fewer) when a circle finds no place in ``tries`` draws.
    """
    out = []
    # A hash of the placed circles by cell of side s = hi + gap: a circle that could be
    # too close (|c - c'| < r + q + gap <= s) lies in one of the 3 x 3 cells about the
    # new centre, so only those are tested; every other one passes the test anyway, so
    # the draws and the result are those of testing all of them.
    s = hi + gap
    cells: dict = {}
    for _k in range(n):
        r = 0.5 * rng.uniform(lo, hi)
        m = r + gap
        if b[2] - b[0] < 2 * m or b[3] - b[1] < 2 * m:
            return out
        for _ in range(tries):
            cx = rng.uniform(b[0] + m, b[2] - m)
            cy = rng.uniform(b[1] + m, b[3] - m)
            i, j = int(math.floor((cx - b[0]) / s)), int(math.floor((cy - b[1]) / s))
            near = [c for di in (-1, 0, 1) for dj in (-1, 0, 1) for c in cells.get((i + di, j + dj), ())]
            if all(math.hypot(cx - x, cy - y) >= r + q + gap for x, y, q in near):
                out.append((cx, cy, r))
                cells.setdefault((i, j), []).append((cx, cy, r))
                break
        else:
            return out
    return out


# ============================================================================ packing
def _pack(polygons) -> PackedWorld:
    return PackedWorld(*pack_parts(polygons))


# ============================================================================ layouts
def _random_convex(rng, r: float) -> np.ndarray:
    """A convex polygon inscribed in the circle of radius ``r`` about the origin (5-8 vertices)."""
    k = int(rng.integers(5, 9))
    # Angles spread around the circle (jittered), so the polygon is fat, not a sliver;
    # the convex hull of the points (some may fall inside it) makes it convex.
    t = (np.arange(k) + rng.uniform(-0.3, 0.3, k)) * (2 * math.pi / k)
    rad = r * rng.uniform(0.75, 1.0, k)
    # math.cos and math.sin per angle, not numpy's: numpy may evaluate them with SIMD code chosen by CPU
    # (SVML on AVX-512), which is not correctly rounded and differs in the last bits from other CPUs
    ts = t.tolist()
    cos = np.array([math.cos(v) for v in ts])
    sin = np.array([math.sin(v) for v in ts])
    return _hull(np.column_stack([rad * cos, rad * sin]))


def _hull(P: np.ndarray) -> np.ndarray:
    """Convex hull, CCW, by Andrew's monotone chain (Andrew 1979); collinear points dropped."""
    pts = sorted(map(tuple, P.tolist()))

    def turn(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and turn(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and turn(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _shape(kind: str, r: float) -> np.ndarray:
    """An L, T or V polygon scaled to fit the circle of radius ``r`` about the origin."""
    t = 0.35  # arm thickness relative to the arm length 1
    if kind == "L":
        V = np.array([(0, 0), (1, 0), (1, t), (t, t), (t, 1), (0, 1)], dtype=float)
    elif kind == "T":
        h = 0.5 * t
        V = np.array([(-0.5, 1 - t), (-h, 1 - t), (-h, 0), (h, 0), (h, 1 - t), (0.5, 1 - t), (0.5, 1), (-0.5, 1)], dtype=float)
    else:  # V: a chevron
        V = np.array([(0, 0), (1, 0.5), (1, 0.5 + t), (0, t + 0.1), (-1, 0.5 + t), (-1, 0.5)], dtype=float)
    V = V - V.mean(axis=0)
    return V * (r / float(np.max(np.hypot(V[:, 0], V[:, 1]))))


def _bar(x0, y0, x1, y1) -> Polygon:
    return Polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])


def _corridor() -> list[Polygon]:
    """Three baffles 0.3 thick leaving a serpentine corridor about 2.2 wide, plus two pillars."""
    t = 0.3
    return [
        _bar(0.0, 2.35, 7.6, 2.35 + t),  # from the left wall
        _bar(2.4, 4.85, 10.0, 4.85 + t),  # from the right wall
        _bar(0.0, 7.35, 7.6, 7.35 + t),  # from the left wall
        _bar(4.0, 1.0, 4.4, 1.4),  # pillars in the bends make it less trivial
        _bar(5.8, 8.6, 6.2, 9.0),
    ]


def _maze(seed: int, n: int = 5, cell: float = 2.0, t: float = 0.2) -> list[Polygon]:
    """A perfect ``n`` x ``n`` maze by randomized depth-first search; inner walls as bars.

    Every cell is reachable from every other through exactly one route; the
    passages are ``cell - t`` wide.  Runs of wall segments on one grid line are merged
    into one bar (bars overlap at the junctions, which is allowed).
    """
    rng = np.random.default_rng(seed)
    # right[i, j]: wall between cell (i, j) and (i + 1, j); up[i, j]: between (i, j) and (i, j + 1)
    right = np.ones((n - 1, n), dtype=bool)
    up = np.ones((n, n - 1), dtype=bool)
    seen = np.zeros((n, n), dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    while stack:
        i, j = stack[-1]
        nbrs = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= i + di < n and 0 <= j + dj < n and not seen[i + di, j + dj]]
        if not nbrs:
            stack.pop()
            continue
        a, b = nbrs[int(rng.integers(len(nbrs)))]
        if a != i:
            right[min(a, i), j] = False
        else:
            up[i, min(b, j)] = False
        seen[a, b] = True
        stack.append((a, b))
    return _maze_bars(right, up, cell, 0.5 * t, n * cell, _bar)


def _runs(walls) -> list[tuple[int, int]]:
    """The runs of True in the 1-D boolean sequence ``walls``: ``(first, last)`` index pairs, in order."""
    runs = []
    n = len(walls)
    j = 0
    while j < n:
        if walls[j]:
            k = j
            while k + 1 < n and walls[k + 1]:
                k += 1
            runs.append((j, k))
            j = k + 1
        else:
            j += 1
    return runs


def _maze_bars(right, up, pitch: float, h: float, size: float, bar) -> list:
    """The walls of a grid maze of cells ``pitch`` wide as bars ``2 h`` thick, made by ``bar(x0, y0, x1, y1)``.

    ``right[i, j]`` is the wall between cells ``(i, j)`` and ``(i + 1, j)``, ``up[i, j]``
    the one between ``(i, j)`` and ``(i, j + 1)``.  Each run of walls on one grid line
    is one bar (bars overlap at the junctions, which is allowed), clipped to
    ``[0, size]``: the vertical lines first, then the horizontal ones.
    """
    bars = []
    for i in range(right.shape[0]):  # vertical lines x = (i + 1) pitch
        x = (i + 1) * pitch
        for j, k in _runs(right[i]):
            bars.append(bar(x - h, max(0.0, j * pitch - h), x + h, min(size, (k + 1) * pitch + h)))
    for j in range(up.shape[1]):  # horizontal lines y = (j + 1) pitch
        y = (j + 1) * pitch
        for i, k in _runs(up[:, j]):
            bars.append(bar(max(0.0, i * pitch - h), y - h, min(size, (k + 1) * pitch + h), y + h))
    return bars


def _piano(robot: Polygon) -> list[Polygon]:
    """A wall 0.3 thick along x = 5 with one gap about y = 5, sized from the robot.

    The gap is ``width + (length - width) / 2`` wide: narrower than the robot's length
    (its diameter), so a robot turned along the wall cannot pass, and wider than its
    smallest width, so a robot turned across the wall can.
    """
    length, width = _extent(robot)
    gap = width + 0.5 * (length - width)
    t = 0.3
    x0, x1 = 5.0 - 0.5 * t, 5.0 + 0.5 * t
    return [_bar(x0, 0.0, x1, 5.0 - 0.5 * gap), _bar(x0, 5.0 + 0.5 * gap, x1, 10.0)]


# ============================================================================ TOML
def _toml_value(v) -> str:
    if isinstance(v, str):
        return json.dumps(v)  # a JSON string is a valid TOML basic string
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf") if not math.isnan(v) else "nan"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def _to_toml(d: dict) -> str:
    lines = [f"name = {_toml_value(d['name'])}", f"bounds = {_toml_value([float(x) for x in d['bounds']])}"]
    r = d["robot"]
    lines.append(f"robot = {_toml_value(r if isinstance(r, str) else [[float(a), float(b)] for a, b in r])}")
    for V in d["obstacles"]:
        lines += ["", "[[obstacles]]", f"vertices = {_toml_value([[float(a), float(b)] for a, b in V])}"]
    for m in d.get("moving", ()):
        lines += ["", "[[moving]]"] + [f"{k} = {_toml_value(_floats(v))}" for k, v in m.items()]
    return "\n".join(lines) + "\n"


def _floats(v):
    """Numbers of a moving-obstacle table as floats (TOML keeps 1 and 1.0 apart), strings as they are."""
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple)):
        return [_floats(x) for x in v]
    return float(v)


def _as_moving(moving, bounds, key: str = "moving") -> tuple:
    """``moving`` as a tuple of MovingObstacles whose trajectories stay inside ``bounds`` (ValueError naming the item)."""
    if not moving:
        return ()
    if isinstance(moving, (dict, str, bytes)):
        raise ValueError(f"{key} (current value: {moving!r}) must be a sequence of moving obstacles")
    out = []
    for i, item in enumerate(moving):
        m = moving_from_dict(item, where=f"'{key}[{i}]'")
        m.check_bounds(bounds, where=f"'{key}[{i}]'")
        out.append(m)
    return tuple(out)


# ============================================================================ resolving
def resolve_world(world, robot=None, seed=None) -> World:
    """Turn what ``gym.make(..., world=..., robot=...)`` receives into a :class:`World`.

    Parameters
    ----------
    world : World, str, os.PathLike or dict
        A World; a layout name of :data:`LAYOUTS`; a path to a ``.json`` / ``.toml``
        file; or a dict in the file format.
    robot : str, Polygon or vertex list, optional
        Replaces the world's robot (a preset name of :data:`ROBOT_PRESETS` or a polygon).
    seed : int, optional
        Seed of a random layout (``cluttered``, ``maze``).

    Raises
    ------
    ValueError
        For an unknown layout name (listing the choices) or a bad file.
    FileNotFoundError
        For a path that does not exist.

    Examples
    --------
    >>> resolve_world("corridor", robot="triangle").name
    'corridor'
    >>> resolve_world("nowhere")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: world (current value: 'nowhere') must be a World, a layout name of [...] or a path to a .json or .toml file
    """
    if isinstance(world, str) and world in DYNAMIC_LAYOUTS:
        return dynamic_layout(world, seed=seed, robot=robot)
    if isinstance(world, World):
        w = world
    elif isinstance(world, dict):
        w = World.from_dict(world)
    elif isinstance(world, (str, os.PathLike)):
        s = os.fspath(world)
        if isinstance(world, str) and s in LAYOUTS:
            return World.layout(s, seed=seed, robot=robot)
        if Path(s).suffix.lower() in (".json", ".toml"):
            w = World.load(s)
        else:
            raise ValueError(
                f"world (current value: {world!r}) must be a World, a layout name of {list(LAYOUTS)} "
                f"or a path to a .json or .toml file"
            )
    else:
        raise ValueError(
            f"world (current value: {world!r}) must be a World, a layout name of {list(LAYOUTS)} "
            f"or a path to a .json or .toml file"
        )
    return w if robot is None else w.with_robot(robot)


# ---------------------------------------------------------------------------------
# the layout with moving obstacles
# ---------------------------------------------------------------------------------
def dynamic_layout(name: str = "dynamic", seed=None, robot=None):
    """The named layout with moving obstacles (:data:`DYNAMIC_LAYOUTS`): a World.

    ``dynamic``: six static convex and non-convex obstacles (:meth:`World.generate`,
    seed 0 unless given, passages at least 1.2 wide) and four moving ones: two boxes
    bouncing at 0.8 and 1.0 units/s, a bar patrolling a rectangle at 0.7 units/s and
    a 1.6-unit rod spinning at 1.5 rad/s about its centre (its tips at 1.2 units/s).
    The robot's default ``max_speed`` is 1.0.
    """
    if name not in DYNAMIC_LAYOUTS:
        raise ValueError(f"layout (current value: {name!r}) must be one of {list(DYNAMIC_LAYOUTS)}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
        raise ValueError(f"seed (current value: {seed!r}) must be an integer or None")
    s = 0 if seed is None else int(seed)
    base = World.generate(6, size=(0.5, 1.2), seed=s, robot="box" if robot is None else robot, min_gap=1.2)
    box = Polygon.box(0.6, 0.6)
    moving = (
        MovingObstacle.bounce(box.vertices + (2.0, 7.5), (0.8 * 0.6, 0.8 * 0.8)),
        MovingObstacle.bounce(box.vertices + (7.5, 2.5), (-1.0 * 0.8, 1.0 * 0.6)),
        MovingObstacle.patrol(
            Polygon.box(0.8, 0.3).vertices + (1.5, 1.5), [(1.5, 1.5), (8.5, 1.5), (8.5, 8.5), (1.5, 8.5)], 0.7
        ),
        MovingObstacle.rotate(Polygon.box(1.6, 0.12).vertices + (5.0, 5.0), (5.0, 5.0), 1.5),
    )
    return World(base.obstacles, base.bounds, base.robot, "dynamic", moving=moving)
