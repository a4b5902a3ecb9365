"""Drawing a polyworld world with pygame: frames for ``render_mode`` "rgb_array" and "human".

A :class:`Renderer` draws, in this order: the background and the free area inside the
world's bounds, the C-obstacles at the robot's current heading (translucent), the
obstacles (non-convex ones as one outline and fill; optionally their convex parts'
diagonals, faintly), the walls, the trail, the goal (a disc, a heading tick and the
robot's outline at the goal pose, faint), the witness segments of GJK distances, the
robot (fill, outline, a heading tick from its reference point and a dot at it), and a
HUD of small text lines.

Screen frame
------------
World coordinates map to pixels by a uniform scale ``s`` (aspect ratio kept) and a flip
of the y axis, so that world y points *up* on screen::

    col = ox + s (x - xmin)        row = oy - s (y - ymin)

where ``(xmin, ymin)`` is the lower-left corner of the drawn region (the bounds and the
walls) and ``(ox, oy)`` is its pixel position (lower-left, after a margin).  Pixels are
addressed ``frame[row, col]``; frames are HWC ``uint8`` arrays.

C-obstacles are drawn in configuration space, in the same xy plane as the world: the
C-obstacle ``CO(theta) = O (-) R(0, 0, theta) = {o - r}`` (DESIGN.md, seed F.3) is the
set of reference-point positions where the robot at heading ``theta`` would meet ``O``.
The robot's reference point lies outside every C-obstacle exactly when the robot is
collision-free, which the translucent fill makes visible.

pygame is imported only when a :class:`Renderer` is made (or :func:`save_png` is
called), so ``import polyworld.view.render`` is cheap and works without it.
"""

from __future__ import annotations

import collections
import math
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from polyworld._checks import as_points as _as_points
from polyworld.geometry.se2 import as_pose

__all__ = ["Renderer", "save_png", "observation_rgb", "RENDER_MODES", "RENDER_FPS", "COLORS", "COBSTACLE_ALPHA"]

#: Render modes a :class:`Renderer` accepts (Gymnasium's names).
RENDER_MODES = ("human", "rgb_array")

#: Default frames per second (Gymnasium's ``metadata["render_fps"]``).
RENDER_FPS = 30
#: Window events (keys) kept for :meth:`Renderer.take_events` between two calls.
EVENT_QUEUE = 256

#: Colours (R, G, B) of everything drawn.  Tests look pixels up by these.
COLORS = {
    "background": (222, 224, 228),  # outside the walls
    "free": (250, 250, 246),  # inside the bounds
    "wall": (64, 68, 82),
    "obstacle": (128, 140, 162),
    "obstacle_edge": (52, 58, 74),
    "obstacle_part": (165, 176, 196),  # faint diagonals of convex parts
    "moving": (150, 92, 196),  # moving obstacles (polyworld.sim.moving)
    "moving_edge": (72, 34, 110),
    "robot": (226, 88, 40),
    "robot_edge": (120, 40, 16),
    "heading": (30, 18, 10),
    "goal": (40, 168, 84),
    "goal_edge": (18, 96, 44),
    "goal_ghost": (140, 206, 160),  # the robot's outline at the goal pose
    "trail": (58, 116, 216),
    "witness": (196, 40, 160),
    "cobstacle": (250, 178, 40),
    "cobstacle_edge": (214, 138, 20),
    "hud": (20, 20, 24),
    "hud_box": (255, 255, 255),
}

#: Opacity (0-255) of the C-obstacle fill: low enough to see what lies beneath.
COBSTACLE_ALPHA = 110

# The walls are drawn at most this fraction of the bounds' larger side thick.
_WALL_VIEW = 0.03
# Opacity of the HUD's backing box.
_HUD_ALPHA = 190
# The pixel margin around the drawn region, as a fraction of the smaller side.
_MARGIN_FRACTION = 0.03
# Screen coordinates are kept inside +-_CLIP_PX (pygame.gfxdraw takes 16-bit ints): shapes
# are clipped to a rectangle _CLIP_PAD pixels larger than the canvas on each side, which
# leaves what is visible unchanged.
_CLIP_PAD = 64
# Colour key of the translucent layer (never a colour of COLORS).
_KEY = (255, 0, 255)


def _import_pygame():
    """Import pygame and pygame.gfxdraw, or raise DependencyNotInstalled with the fix."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
        import pygame.gfxdraw  # noqa: F401
    except ImportError as exc:
        from gymnasium.error import DependencyNotInstalled

        raise DependencyNotInstalled('pygame is not installed: run `pip install "pygame>=2.5"` to render polyworld') from exc
    return pygame


# ---------------------------------------------------------------------- validation
def _as_witnesses(witnesses) -> np.ndarray:
    """Witness pairs as a (k, 2, 2) array: [i, 0] on the robot, [i, 1] on the obstacle."""
    if witnesses is None:
        return np.zeros((0, 2, 2))
    rows = []
    for i, w in enumerate(witnesses):
        if hasattr(w, "point_a") and hasattr(w, "point_b"):  # a DistanceResult
            w = (w.point_a, w.point_b)
        try:
            p = np.asarray(w, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"witnesses[{i}] (current value: {w!r}) must be a pair (point_on_robot, point_on_obstacle) of 2D points"
            ) from exc
        if p.shape != (2, 2):
            raise ValueError(
                f"witnesses[{i}] must be a pair (point_on_robot, point_on_obstacle) of 2D points, got shape {p.shape}"
            )
        if not np.all(np.isfinite(p)):
            raise ValueError(f"witnesses[{i}] (current value: {p.tolist()}) must be finite")
        rows.append(p)
    return np.array(rows).reshape(-1, 2, 2)


def _as_polygons(polygons, name: str) -> list[np.ndarray]:
    """A sequence of polygons (Polygon objects or (n, 2) vertex arrays) as arrays."""
    if polygons is None:
        return []
    if hasattr(polygons, "vertices"):  # one Polygon given alone
        polygons = [polygons]
    out = []
    for i, P in enumerate(polygons):
        V = P.vertices if hasattr(P, "vertices") else P
        out.append(_as_points(V, f"{name}[{i}]", min_rows=3))
    return out


def _format_value(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.4g}"
    return str(v)


# ---------------------------------------------------------------------- clipping
def _clip_polygon(P: np.ndarray, lo: float, hi_x: float, hi_y: float) -> np.ndarray:
    """Clip a polygon (screen coordinates) to the box [lo, hi_x] x [lo, hi_y].

    Sutherland-Hodgman against the box's four sides (Foley et al., "Computer Graphics:
    Principles and Practice", 2nd ed., 1990, section 3.14.1).  Exact inside the box; for a
    non-convex polygon it may add zero-width edges along the box's sides, which lie
    outside the canvas (the box is larger than it) and so never show.
    """
    for axis, bound, keep_below in ((0, lo, False), (0, hi_x, True), (1, lo, False), (1, hi_y, True)):
        if len(P) == 0:
            break
        d = (P[:, axis] - bound) if keep_below else (bound - P[:, axis])  # <= 0 inside
        Q = np.roll(P, -1, axis=0)
        dq = np.roll(d, -1)
        out = []
        for p, q, dp, dn in zip(P, Q, d, dq):
            if dp <= 0.0:
                out.append(p)
            if (dp <= 0.0) != (dn <= 0.0):
                t = dp / (dp - dn)
                out.append(p + t * (q - p))
        P = np.array(out).reshape(-1, 2)
    return P


def _clip_segment(a: np.ndarray, b: np.ndarray, lo: float, hi_x: float, hi_y: float):
    """Clip segment ab to the box (Liang-Barsky, Foley et al. 1990 section 3.12.4); None if outside."""
    t0, t1 = 0.0, 1.0
    d = b - a
    for p, q in ((-d[0], a[0] - lo), (d[0], hi_x - a[0]), (-d[1], a[1] - lo), (d[1], hi_y - a[1])):
        if p == 0.0:
            if q < 0.0:
                return None
            continue
        r = q / p
        if p < 0.0:
            t0 = max(t0, r)
        else:
            t1 = min(t1, r)
        if t0 > t1:
            return None
    return a + t0 * d, a + t1 * d


class Renderer:
    """Draw a world, a robot pose and its annotations with pygame.

    Parameters
    ----------
    world : World
        Anything with ``bounds`` (xmin, ymin, xmax, ymax), ``obstacles`` (Polygons in
        world coordinates, non-convex allowed) and ``robot`` (a Polygon in its local
        frame, reference point at the local origin); ``walls`` (Polygons just outside
        the bounds) and ``name`` are used when present.  The world is read once, here.
    size : (int, int), default (600, 600)
        Frame width and height in pixels.  The world keeps its aspect ratio and is
        centred; a small margin surrounds it.
    render_mode : {"rgb_array", "human"}
        "rgb_array": :meth:`draw` returns an HWC uint8 frame drawn offscreen.
        "human": :meth:`draw` shows the frame in a window, waits to keep ``fps`` frames
        per second and returns None; closing the window stops further drawing.
    fps : float, default 30
        Frames per second of "human" mode (Gymnasium's ``metadata["render_fps"]``).
    show_parts : bool, default False
        Also draw the diagonals of the convex parts of non-convex obstacles, faintly.

    Raises
    ------
    ValueError
        For a bad ``size``, ``render_mode``, ``fps`` or world.
    gymnasium.error.DependencyNotInstalled
        If pygame is missing.

    Notes
    -----
    See the module docstring for the world-to-screen map (y up) and for what the
    C-obstacles drawn mean.  Colours are in :data:`COLORS`.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from polyworld import Polygon
    >>> world = SimpleNamespace(bounds=(0.0, 0.0, 4.0, 4.0), robot=Polygon.box(1.0, 0.5),
    ...                         obstacles=(Polygon.box(1.0, 1.0, center=(3.0, 3.0)),))
    >>> r = Renderer(world, size=(200, 100))
    >>> frame = r.draw((1.0, 1.0, 0.0), goal=(3.0, 1.0, math.pi / 2))
    >>> frame.shape, frame.dtype.name
    ((100, 200, 3), 'uint8')
    >>> row, col = r.to_screen([(0.8, 1.1)])[0].round().astype(int)[::-1]
    >>> tuple(frame[row, col].tolist()) == COLORS["robot"]
    True
    >>> r.close()
    """

    def __init__(self, world, size=(600, 600), render_mode: str = "rgb_array", fps: float = RENDER_FPS, *, show_parts=False):
        if render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode (current value: {render_mode!r}) must be one of {list(RENDER_MODES)}")
        try:
            w, h = (int(v) for v in size)
            ok = all(float(v) == int(v) for v in size) and w > 0 and h > 0
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"size (current value: {size!r}) must be two positive integers (width, height) in pixels")
        try:
            fps_ok = math.isfinite(float(fps)) and float(fps) > 0.0
        except (TypeError, ValueError):
            fps_ok = False
        if not fps_ok:
            raise ValueError(f"fps (current value: {fps!r}) must be a positive finite number")
        self.render_mode = render_mode
        self.size = (w, h)
        self.fps = float(fps)
        self.world = world
        self.show_parts = bool(show_parts)
        self._read_world(world)
        self._pygame = _import_pygame()
        self._canvas = None
        self._layer = None
        self._window = None
        self._clock = None
        self._font = None
        self._font_tried = False
        self.window_closed = False  # set when the user closes the human-mode window
        # other window events (keys, ...) since the last take_events(), oldest first
        self._events = collections.deque(maxlen=EVENT_QUEUE)

    # ------------------------------------------------------------------ world
    def _read_world(self, world) -> None:
        try:
            b = np.asarray(world.bounds, dtype=np.float64)
        except AttributeError:
            raise ValueError(f"world (current value: {world!r}) must have bounds, obstacles and robot") from None
        except (TypeError, ValueError) as exc:
            raise ValueError(f"world.bounds (current value: {world.bounds!r}) must be (xmin, ymin, xmax, ymax)") from exc
        if b.shape != (4,) or not np.all(np.isfinite(b)) or not (b[2] > b[0] and b[3] > b[1]):
            raise ValueError(
                f"world.bounds (current value: {world.bounds!r}) must be finite (xmin, ymin, xmax, ymax)"
                " with xmax > xmin and ymax > ymin"
            )
        if not hasattr(world, "robot") or not hasattr(world, "obstacles"):
            raise ValueError(f"world (current value: {world!r}) must have bounds, obstacles and robot")
        self._bounds = b
        self._obstacles = _as_polygons(world.obstacles, "world.obstacles")
        walls = getattr(world, "walls", None)
        self._walls = _as_polygons(walls, "world.walls") if walls is not None else []
        robot = world.robot.vertices if hasattr(world.robot, "vertices") else world.robot
        self._robot = _as_points(robot, "world.robot", min_rows=3)
        self._robot_radius = float(np.max(np.hypot(self._robot[:, 0], self._robot[:, 1])))
        self._robot_width = float(np.min(np.ptp(self._robot, axis=0)))  # the local box's smaller side
        self._parts = []
        if self.show_parts:
            for P in world.obstacles:
                if hasattr(P, "is_convex") and not P.is_convex:
                    self._parts.append([np.asarray(Q.vertices) for Q in P.convex_parts()])
        # The drawn region: the bounds and a band of the walls, at most _WALL_VIEW of the
        # bounds' larger side thick (walls may be much thicker than is worth the pixels).
        lo, hi = b[:2].copy(), b[2:].copy()
        if self._walls:
            band = _WALL_VIEW * float(max(b[2] - b[0], b[3] - b[1]))
            for W in self._walls:
                lo = np.minimum(lo, np.maximum(W.min(axis=0), b[:2] - band))
                hi = np.maximum(hi, np.minimum(W.max(axis=0), b[2:] + band))
        w, h = self.size
        margin = _MARGIN_FRACTION * min(w, h)
        ext = hi - lo
        s = min((w - 2.0 * margin) / ext[0], (h - 2.0 * margin) / ext[1])
        if not s > 0.0:
            s = min(w / ext[0], h / ext[1])
        self.scale = float(s)
        self._lo, self._hi = lo, hi
        # Centre the region: lower-left pixel corner (ox, oy).
        self._ox = 0.5 * (w - s * ext[0])
        self._oy = h - 0.5 * (h - s * ext[1])

    def to_screen(self, points) -> np.ndarray:
        """World points (n, 2) to pixel coordinates (n, 2) as (col, row) floats, y up.

        ``col = ox + s (x - xmin)``, ``row = oy - s (y - ymin)``: a larger world y is a
        smaller row, i.e. higher on screen.  A pixel ``(col, row)`` is
        ``frame[round(row), round(col)]``.
        """
        P = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out = np.empty_like(P)
        out[:, 0] = self._ox + self.scale * (P[:, 0] - self._lo[0])
        out[:, 1] = self._oy - self.scale * (P[:, 1] - self._lo[1])
        return out

    # ------------------------------------------------------------------ pygame state
    def _ensure(self) -> None:
        pg = self._pygame
        if self._canvas is None:
            self._canvas = pg.Surface(self.size)
            self._layer = pg.Surface(self.size)
            self._layer.set_colorkey(_KEY)
            self._layer.set_alpha(COBSTACLE_ALPHA)
        if self.render_mode == "human" and self._window is None and not self.window_closed:
            pg.display.init()
            self._window = pg.display.set_mode(self.size)
            name = getattr(self.world, "name", None)
            pg.display.set_caption(f"polyworld: {name}" if name else "polyworld")
            self._clock = pg.time.Clock()

    def _get_font(self):
        """pygame's default font, or None where pygame.font is unavailable (no text then)."""
        if not self._font_tried:
            self._font_tried = True
            try:
                import pygame.font

                if not pygame.font.get_init():
                    pygame.font.init()
                self._font = pygame.font.Font(None, max(12, min(self.size) // 30))
            except Exception:  # pygame built without SDL_ttf, or no default font file
                self._font = None
        return self._font

    # ------------------------------------------------------------------ primitives
    def _box(self):
        w, h = self.size
        return -_CLIP_PAD, w + _CLIP_PAD, h + _CLIP_PAD

    def _screen_polygon(self, V: np.ndarray):
        """World vertices -> integer screen vertices, clipped; None when nothing is left."""
        S = self.to_screen(V)
        lo, hx, hy = self._box()
        if np.any(S < lo) or np.any(S[:, 0] > hx) or np.any(S[:, 1] > hy):
            S = _clip_polygon(S, lo, hx, hy)
            if len(S) < 3:
                return None
        return [(int(round(c)), int(round(r))) for c, r in S]

    def _polygon(self, surf, V, fill=None, edge=None) -> None:
        gfx = self._pygame.gfxdraw
        pts = self._screen_polygon(V)
        if pts is None:
            return
        if fill is not None:
            gfx.filled_polygon(surf, pts, fill)
        if edge is not None:
            gfx.aapolygon(surf, pts, edge)

    def _segment(self, surf, a, b, color, width: int = 1) -> None:
        S = self.to_screen(np.array([a, b]))
        seg = _clip_segment(S[0], S[1], *self._box())
        if seg is None:
            return
        p, q = seg
        if width <= 1:
            self._pygame.draw.aaline(surf, color, p, q)
        else:
            self._pygame.draw.line(surf, color, p, q, width)

    def _dot(self, surf, p, radius_px: int, color, edge=None) -> None:
        c, r = self.to_screen([p])[0]
        lo, hx, hy = self._box()
        if not (lo <= c <= hx and lo <= r <= hy):
            return
        c, r = int(round(c)), int(round(r))
        gfx = self._pygame.gfxdraw
        gfx.filled_circle(surf, c, r, radius_px, color)
        gfx.aacircle(surf, c, r, radius_px, edge if edge is not None else color)

    def _heading(self, surf, q, color, width: int) -> None:
        """A tick from the reference point along the heading, as long as the robot's radius."""
        L = max(self._robot_radius, 8.0 / self.scale)
        tip = (q[0] + L * math.cos(q[2]), q[1] + L * math.sin(q[2]))
        self._segment(surf, q[:2], tip, color, width)

    def _place_robot(self, q) -> np.ndarray:
        c, s = math.cos(q[2]), math.sin(q[2])
        V = self._robot
        return np.column_stack((c * V[:, 0] - s * V[:, 1] + q[0], s * V[:, 0] + c * V[:, 1] + q[1]))

    # ------------------------------------------------------------------ frame
    def draw(self, pose, goal=None, trail=None, witnesses=None, cobstacles=None, hud=None, moving=None):
        """Draw one frame of the robot at ``pose`` with its annotations.

        Parameters
        ----------
        pose : (x, y, theta)
            The robot's pose (world frame).
        goal : (x, y) or (x, y, theta), optional
            The goal: a disc; with theta also a heading tick and the robot's outline at
            the goal pose.
        trail : array_like, shape (k, 2) or (k, 3), optional
            Past positions (or poses) of the reference point, oldest first; drawn as a
            polyline.  Fewer than two points draw nothing.
        witnesses : sequence of pairs, optional
            ``(point_on_robot, point_on_obstacle)`` world-frame pairs (or objects with
            ``point_a`` and ``point_b``, such as a DistanceResult); each is drawn as a
            thin segment with a dot at both ends.
        cobstacles : sequence of Polygon or (n, 2) arrays, optional
            C-obstacles at the robot's current heading, in world coordinates (the
            reference-point positions where the robot would collide), drawn translucent.
        moving : sequence of (n, 2) arrays, optional
            The moving obstacles' current world-frame polygons (drawn over the static
            obstacles, in their own colour).
        hud : mapping, optional
            ``label -> value`` pairs drawn as small text lines in a box in a corner of
            the bounds: top left, or the first of top right, bottom left and bottom
            right where the box hides neither the robot nor the goal (top left when
            none is clear).  Nothing is drawn where pygame.font is unavailable.

        Returns
        -------
        numpy.ndarray or None
            "rgb_array": the frame, shape (H, W, 3), uint8.  "human": None.

        Raises
        ------
        ValueError
            For input of the wrong shape or non-finite numbers (checked before drawing).
        """
        # Validate everything first: a bad argument draws nothing.
        q = as_pose(pose)
        g = None
        if goal is not None:
            try:
                g = None if isinstance(goal, str) else np.asarray(goal, dtype=np.float64)
            except (TypeError, ValueError):
                g = None
            if g is None or g.shape not in ((2,), (3,)) or not np.all(np.isfinite(g)):
                raise ValueError(f"goal (current value: {goal!r}) must be finite (x, y) or (x, y, theta)")
        T = _as_points(trail, "trail", ncols=(2, 3)) if trail is not None else np.zeros((0, 2))
        Wt = _as_witnesses(witnesses)
        C = _as_polygons(cobstacles, "cobstacles")
        Mv = _as_polygons(moving, "moving")
        if hud is not None and not isinstance(hud, Mapping):
            raise ValueError(f"hud (current value: {hud!r}) must be a mapping label -> value")

        if self.render_mode == "human":
            self._pump_events()
            if self.window_closed:
                return None
        self._ensure()
        pg = self._pygame
        surf = self._canvas
        lw = max(1, int(round(min(self.size) / 300)))  # line width of trail and ticks
        dot = max(2, int(round(min(self.size) / 200)))

        surf.fill(COLORS["background"])
        b = self._bounds
        self._polygon(surf, np.array([[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]]), fill=COLORS["free"])

        if C:
            self._draw_cobstacles(surf, C)

        for V in self._obstacles:
            self._polygon(surf, V, fill=COLORS["obstacle"])
        for parts in self._parts:
            for V in parts:
                self._polygon(surf, V, edge=COLORS["obstacle_part"])
        for V in self._obstacles:
            self._polygon(surf, V, edge=COLORS["obstacle_edge"])
        if self._walls:
            surf.set_clip(self._view_rect())
            for V in self._walls:
                self._polygon(surf, V, fill=COLORS["wall"], edge=COLORS["wall"])
            surf.set_clip(None)
        else:  # no wall polygons: outline the bounds
            pg.draw.rect(surf, COLORS["wall"], self._bounds_rect().inflate(2 * lw, 2 * lw), lw)

        for V in Mv:
            self._polygon(surf, V, fill=COLORS["moving"], edge=COLORS["moving_edge"])

        if len(T) >= 2:
            P = T[:, :2]
            for i in range(len(P) - 1):
                if P[i, 0] != P[i + 1, 0] or P[i, 1] != P[i + 1, 1]:
                    self._segment(surf, P[i], P[i + 1], COLORS["trail"], lw)

        if g is not None:
            if g.shape == (3,):
                self._polygon(surf, self._place_robot(g), edge=COLORS["goal_ghost"])
            rad = max(dot + 2, int(round(0.12 * self.scale)))
            self._dot(surf, g[:2], rad, COLORS["goal"], COLORS["goal_edge"])
            if g.shape == (3,):
                self._heading(surf, g, COLORS["goal_edge"], lw)

        for a, o in Wt:
            self._segment(surf, a, o, COLORS["witness"], 1)

        robot = self._place_robot(q)
        self._polygon(surf, robot, fill=COLORS["robot"], edge=COLORS["robot_edge"])
        # A thin robot keeps its colour: its tick is then a 1-pixel antialiased line.
        thin = self._robot_width * self.scale < 6 * lw
        self._heading(surf, q, COLORS["heading"], 1 if thin else lw)
        self._dot(surf, q[:2], dot, COLORS["heading"])

        for a, o in Wt:  # dots last: on top of the robot's edge
            self._dot(surf, a, dot, COLORS["witness"])
            self._dot(surf, o, dot, COLORS["witness"])

        if hud:
            keep = [self._rect((*robot.min(axis=0), *robot.max(axis=0))).inflate(2 * dot, 2 * dot)]
            if g is not None:
                r = 0.12 + 2.0 / self.scale  # the goal disc and its edge, in world units
                keep.append(self._rect((g[0] - r, g[1] - r, g[0] + r, g[1] + r)))
            self._draw_hud(surf, hud, keep)

        if self.render_mode == "human":
            self._window.blit(surf, (0, 0))
            pg.display.flip()
            self._clock.tick(self.fps)
            return None
        return np.array(pg.surfarray.pixels3d(surf).transpose(1, 0, 2), dtype=np.uint8, copy=True)

    def _view_rect(self):
        """The pixel rectangle of the drawn region (the bounds and a band of the walls)."""
        return self._rect(np.concatenate((self._lo, self._hi)))

    def _bounds_rect(self):
        """The pixel rectangle of the world's bounds."""
        return self._rect(self._bounds)

    def _rect(self, b):
        B = self.to_screen(np.array([[b[0], b[1]], [b[2], b[3]]]))
        c0, r0 = int(math.floor(B[0, 0])), int(math.floor(B[1, 1]))
        c1, r1 = int(math.ceil(B[1, 0])), int(math.ceil(B[0, 1]))
        return self._pygame.Rect(c0, r0, c1 - c0, r1 - r0).clip(self._canvas.get_rect())

    def _draw_cobstacles(self, surf, C) -> None:
        """Fill the union of the C-obstacles translucent, inside the bounds, and outline it.

        All fills go to one colour-keyed layer blitted with a uniform alpha, so that
        overlapping C-obstacles (the parts of a non-convex one, or neighbours) do not
        darken each other; the outline is the boundary of the union (pixels of the
        union with a 4-neighbour outside it), so parts show no inner seams.
        """
        pg = self._pygame
        layer = self._layer
        rect = self._bounds_rect()
        layer.fill(_KEY)
        layer.set_clip(rect)
        for V in C:
            self._polygon(layer, V, fill=COLORS["cobstacle"])
        layer.set_clip(None)
        if rect.width == 0 or rect.height == 0:
            return
        cols, rows = slice(rect.left, rect.right), slice(rect.top, rect.bottom)
        px = pg.surfarray.pixels3d(layer)[cols, rows]  # (w, h, 3) view; locks the layer
        inside = (px[:, :, 0] != _KEY[0]) | (px[:, :, 1] != _KEY[1]) | (px[:, :, 2] != _KEY[2])
        del px
        # Outside the bounds counts as inside, so the cut along the bounds is no edge.
        pad = np.ones((inside.shape[0] + 2, inside.shape[1] + 2), dtype=bool)
        pad[1:-1, 1:-1] = inside
        core = pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:]
        edge = inside & ~core
        surf.blit(layer, rect.topleft, area=rect)
        if edge.any():
            out = pg.surfarray.pixels3d(surf)
            out[cols, rows][edge] = COLORS["cobstacle_edge"]
            del out

    def _draw_hud(self, surf, hud: Mapping, keep=()) -> None:
        """Draw the HUD box in the first corner of the bounds where it covers no rect of ``keep``."""
        font = self._get_font()
        if font is None:
            return
        lines = [f"{k}: {_format_value(v)}" for k, v in hud.items()]
        images = [font.render(t, True, COLORS["hud"]) for t in lines]
        pad = 4
        wmax = max(im.get_width() for im in images)
        htot = sum(im.get_height() for im in images)
        size = (wmax + 2 * pad, htot + 2 * pad)
        B = self._bounds_rect()
        corners = [(B.left + pad, B.top + pad), (B.right - pad - size[0], B.top + pad),
                   (B.left + pad, B.bottom - pad - size[1]), (B.right - pad - size[0], B.bottom - pad - size[1])]
        x0, y0 = next((c for c in corners if self._pygame.Rect(c, size).collidelist(keep) < 0), corners[0])
        box = self._pygame.Surface(size)
        box.fill(COLORS["hud_box"])
        box.set_alpha(_HUD_ALPHA)
        surf.blit(box, (x0, y0))
        y = y0 + pad
        for im in images:
            surf.blit(im, (x0 + pad, y))
            y += im.get_height()

    def _pump_events(self) -> None:
        """Handle window events in human mode: closing the window stops drawing; other
        events (keys) wait in a queue for :meth:`take_events`."""
        if self._window is None:
            return
        pg = self._pygame
        for event in pg.event.get():
            if event.type == pg.QUIT:
                self._close_window()
                self.window_closed = True
                return
            self._events.append(event)

    def take_events(self) -> list:
        """The window's events other than closing it (key presses, ...) since the last
        call, oldest first (human mode; at most ``EVENT_QUEUE`` are kept)."""
        self._pump_events()
        out = list(self._events)
        self._events.clear()
        return out

    def _close_window(self) -> None:
        if self._window is not None:
            self._pygame.display.quit()
            self._window = None
            self._clock = None

    def close(self) -> None:
        """Close the window (human mode) and free the surfaces; calling it again does nothing.

        A later :meth:`draw` starts afresh (a new window in human mode).
        """
        self._close_window()
        self._canvas = None
        self._layer = None
        self.window_closed = False

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: pygame may be gone already
            pass


def observation_rgb(image, scale: int = 1) -> np.ndarray:
    """An image observation of NavigateEnv (``observation_mode="image"``) as an RGB frame to look at.

    ``image`` is ``(n, n, 3)`` uint8 with the channels obstacles, goal, robot; the frame
    paints, on the ``free`` colour, obstacles in the ``obstacle`` colour, the goal disk
    in ``goal``, the goal's direction marker (value 128) in ``goal_ghost`` and the
    robot's footprint in ``robot`` (later channels on top), every pixel repeated
    ``scale`` times in both directions.  Row 0 is ahead of the robot, as in the
    observation.

    Examples
    --------
    >>> img = np.zeros((2, 2, 3), dtype=np.uint8); img[0, 0, 0] = 255; img[1, 1, 2] = 255
    >>> f = observation_rgb(img, scale=2)
    >>> f.shape, tuple(f[0, 0].tolist()) == COLORS["obstacle"], tuple(f[3, 3].tolist()) == COLORS["robot"]
    ((4, 4, 3), True, True)
    """
    a = np.asarray(image)
    if a.ndim != 3 or a.shape[2] != 3 or a.dtype != np.uint8:
        raise ValueError(f"image must be an (n, n, 3) uint8 image observation, got shape {a.shape} and dtype {a.dtype}")
    if isinstance(scale, bool) or not isinstance(scale, (int, np.integer)) or scale < 1:
        raise ValueError(f"scale (current value: {scale!r}) must be an integer >= 1")
    out = np.empty(a.shape[:2] + (3,), dtype=np.uint8)
    out[:] = COLORS["free"]
    out[a[..., 0] > 0] = COLORS["obstacle"]
    out[a[..., 1] == 128] = COLORS["goal_ghost"]
    out[a[..., 1] == 255] = COLORS["goal"]
    out[a[..., 2] > 0] = COLORS["robot"]
    return np.repeat(np.repeat(out, int(scale), axis=0), int(scale), axis=1)


def save_png(frame, path) -> Path:
    """Save an HWC uint8 RGB frame as a PNG file (parent folders are created).

    Parameters
    ----------
    frame : numpy.ndarray, shape (H, W, 3), uint8
        A frame as :meth:`Renderer.draw` returns it.
    path : str or os.PathLike
        Where to write; the name should end in ``.png``.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    a = np.asarray(frame)
    if a.ndim != 3 or a.shape[2] != 3 or a.shape[0] == 0 or a.shape[1] == 0 or a.dtype != np.uint8:
        raise ValueError(f"frame must be an (H, W, 3) uint8 array, got shape {a.shape} and dtype {a.dtype}")
    p = Path(path)
    if p.suffix.lower() != ".png":
        raise ValueError(f"path (current value: {str(path)!r}) must end in .png")
    pg = _import_pygame()
    p.parent.mkdir(parents=True, exist_ok=True)
    surf = pg.surfarray.make_surface(np.ascontiguousarray(a.transpose(1, 0, 2)))
    pg.image.save(surf, str(p))
    return p
