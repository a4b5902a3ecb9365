"""Tests of polyworld.view.render: frames, the y-up screen map, every layer, human mode, errors."""

from __future__ import annotations

import math
import sys
from types import SimpleNamespace

import naive
import numpy as np
import pytest

import polyworld.view.render as render
from polyworld import Polygon
from polyworld.view.render import COBSTACLE_ALPHA, COLORS, Renderer, save_png

SIZE = (600, 600)


def make_world(obstacles=None, walls=True, robot=None, bounds=(0.0, 0.0, 10.0, 10.0), t=0.3):
    """A world as the Renderer reads it (polyworld.sim.world.World has these attributes)."""
    if obstacles is None:
        obstacles = (
            Polygon.box(1.0, 2.0, center=(3.0, 3.0)),
            Polygon([(6, 6), (9, 6), (9, 7), (7, 7), (7, 9), (6, 9)]),  # an L: non-convex
        )
    x0, y0, x1, y1 = bounds
    W = ()
    if walls:
        W = (
            Polygon([(x0 - t, y0 - t), (x1 + t, y0 - t), (x1 + t, y0), (x0 - t, y0)]),
            Polygon([(x0 - t, y1), (x1 + t, y1), (x1 + t, y1 + t), (x0 - t, y1 + t)]),
            Polygon([(x0 - t, y0), (x0, y0), (x0, y1), (x0 - t, y1)]),
            Polygon([(x1, y0), (x1 + t, y0), (x1 + t, y1), (x1, y1)]),
        )
    robot = Polygon.box(1.0, 0.5) if robot is None else robot
    return SimpleNamespace(bounds=bounds, obstacles=tuple(obstacles), walls=W, robot=robot, name="test")


@pytest.fixture
def renderer():
    r = Renderer(make_world(), size=SIZE)
    yield r
    r.close()


def pixel(frame, renderer, point):
    c, r = renderer.to_screen([point])[0]
    return tuple(frame[int(round(r)), int(round(c))].tolist())


def mask_of(frame, color):
    return np.all(frame == np.array(color, dtype=np.uint8), axis=2)


def place(V, pose):
    return naive.transform(np.asarray(V, dtype=float), pose)


# ---------------------------------------------------------------------- frames
def test_frame_shape_dtype_and_content():
    r = Renderer(make_world(), size=(320, 240))
    frame = r.draw((5.0, 5.0, 0.3), goal=(8.0, 2.0, 0.0))
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert frame.flags.c_contiguous
    present = {name for name, c in COLORS.items() if mask_of(frame, c).any()}
    assert {"background", "free", "wall", "obstacle", "robot", "goal"} <= present
    r.close()


def test_to_screen_hand_worked():
    # 600 px, margin 0.03 * 600 = 18 px, no walls: s = (600 - 36) / 10 = 56.4 px per unit,
    # lower-left (0, 0) at (col 18, row 582); (2.5, 7.5) -> (18 + 141, 582 - 423).
    r = Renderer(make_world(walls=False), size=SIZE)
    assert r.scale == pytest.approx(56.4)
    S = r.to_screen([(0.0, 0.0), (2.5, 7.5), (10.0, 10.0)])
    np.testing.assert_allclose(S, [(18.0, 582.0), (159.0, 159.0), (582.0, 18.0)], atol=1e-9)
    r.close()


def test_aspect_ratio_kept_and_centred():
    r = Renderer(make_world(walls=False, bounds=(0.0, 0.0, 20.0, 10.0)), size=(400, 400))
    S = r.to_screen([(0.0, 0.0), (20.0, 10.0)])
    w, h = S[1, 0] - S[0, 0], S[0, 1] - S[1, 1]
    assert w == pytest.approx(2.0 * h)  # 20 x 10 stays 2:1
    assert S[0, 0] == pytest.approx(400 - S[1, 0])  # centred horizontally
    assert S[1, 1] == pytest.approx(400 - S[0, 1])  # and vertically
    r.close()


@pytest.mark.parametrize("theta", [0.0, 0.7, math.pi / 2, -2.5, math.pi])
def test_robot_pixels_where_the_robot_is(renderer, theta):
    pose = (4.5, 6.0, theta)
    frame = renderer.draw(pose)
    # points inside the 1 x 0.5 box, away from the heading tick (local +x axis) and its dot
    local = [(-0.3, 0.15), (-0.3, -0.15), (0.3, 0.15), (0.3, -0.15), (-0.4, 0.0)]
    for p in place(local, pose):
        assert pixel(frame, renderer, p) == COLORS["robot"], (theta, p)
    # and not outside it
    for p in place([(0.9, 0.0), (-0.9, 0.0), (0.0, 0.6), (0.0, -0.6)], pose):
        assert pixel(frame, renderer, p) != COLORS["robot"]


def test_nonconvex_robot_drawn_as_its_outline():
    L = Polygon([(-0.5, -0.5), (0.5, -0.5), (0.5, -0.2), (-0.2, -0.2), (-0.2, 0.5), (-0.5, 0.5)])
    r = Renderer(make_world(robot=L), size=SIZE)
    pose = (5.0, 5.0, 0.4)
    frame = r.draw(pose)
    for p in place([(0.35, -0.35), (-0.35, 0.35), (-0.35, -0.35)], pose):  # the two arms and the corner
        assert pixel(frame, r, p) == COLORS["robot"]
    (notch,) = place([(0.2, 0.2)], pose)  # inside the hull, outside the L
    assert pixel(frame, r, notch) == COLORS["free"]
    r.close()


def test_y_axis_points_up_and_x_right(renderer):
    H, W = SIZE[1], SIZE[0]
    rows_top = np.nonzero(mask_of(renderer.draw((5.0, 9.0, 0.0)), COLORS["robot"]))[0]
    rows_bottom = np.nonzero(mask_of(renderer.draw((5.0, 1.0, 0.0)), COLORS["robot"]))[0]
    assert rows_top.size and rows_bottom.size
    assert rows_top.max() < H / 3 and rows_bottom.min() > 2 * H / 3
    cols_left = np.nonzero(mask_of(renderer.draw((1.0, 5.0, 0.0)), COLORS["robot"]))[1]
    assert cols_left.size and cols_left.max() < W / 3


@pytest.mark.parametrize("theta, direction", [(0.0, (1, 0)), (math.pi / 2, (0, 1)), (math.pi, (-1, 0)), (-math.pi / 2, (0, -1))])
def test_heading_tick_points_along_theta(renderer, theta, direction):
    frame = renderer.draw((5.0, 5.0, theta))
    rows, cols = np.nonzero(mask_of(frame, COLORS["heading"]))
    c0, r0 = renderer.to_screen([(5.0, 5.0)])[0]
    # mean offset of the tick's pixels from the reference point, world axes (y up)
    d = np.array([cols.mean() - c0, r0 - rows.mean()])
    u = np.array(direction, dtype=float)
    assert d @ u > 0.1 * renderer.scale  # the tick is 0.56 long (the robot's radius)
    assert abs(d @ np.array([-u[1], u[0]])) < 0.03 * renderer.scale


def test_rotated_robot_is_rotated():
    r = Renderer(make_world(robot=Polygon.box(2.0, 0.4)), size=SIZE)
    rows, cols = np.nonzero(mask_of(r.draw((5.0, 5.0, math.pi / 2)), COLORS["robot"]))
    assert np.ptp(rows) > 3 * np.ptp(cols)  # a long box standing up
    rows, cols = np.nonzero(mask_of(r.draw((5.0, 5.0, 0.0)), COLORS["robot"]))
    assert np.ptp(cols) > 3 * np.ptp(rows)
    r.close()


def test_obstacles_and_walls_and_nonconvex_fill(renderer):
    frame = renderer.draw((1.5, 8.5, 0.0))
    assert pixel(frame, renderer, (3.0, 3.0)) == COLORS["obstacle"]
    assert pixel(frame, renderer, (8.5, 6.5)) == COLORS["obstacle"]  # arm of the L
    assert pixel(frame, renderer, (6.5, 8.5)) == COLORS["obstacle"]  # other arm
    assert pixel(frame, renderer, (8.0, 8.0)) == COLORS["free"]  # the L's notch
    assert pixel(frame, renderer, (5.0, -0.15)) == COLORS["wall"]
    assert pixel(frame, renderer, (-0.15, 5.0)) == COLORS["wall"]
    assert tuple(frame[1, 1].tolist()) == COLORS["background"]


def test_no_walls_outlines_the_bounds():
    r = Renderer(make_world(walls=False), size=SIZE)
    frame = r.draw((5.0, 5.0, 0.0))
    assert mask_of(frame, COLORS["wall"]).any()
    assert pixel(frame, r, (5.0, 5.0 + 1.0)) == COLORS["free"]
    r.close()


def test_show_parts_draws_part_diagonals():
    world = make_world()
    plain = Renderer(world, size=SIZE).draw((1.5, 8.5, 0.0))
    r = Renderer(world, size=SIZE, show_parts=True)
    parts = r.draw((1.5, 8.5, 0.0))
    changed = np.any(parts != plain, axis=2)
    assert changed.any()
    # every changed pixel lies inside the L (its part diagonals), none elsewhere
    rows, cols = np.nonzero(changed)
    lo = r.to_screen([(6.0, 9.0)])[0]
    hi = r.to_screen([(9.0, 6.0)])[0]
    assert cols.min() >= lo[0] - 1 and cols.max() <= hi[0] + 1
    assert rows.min() >= lo[1] - 1 and rows.max() <= hi[1] + 1
    r.close()


def test_same_input_same_frame_and_frames_are_copies(renderer):
    a = renderer.draw((5.0, 5.0, 1.0), goal=(2.0, 8.0, 0.0))
    b = renderer.draw((5.0, 5.0, 1.0), goal=(2.0, 8.0, 0.0))
    assert a is not b and np.array_equal(a, b)
    a[:] = 0
    c = renderer.draw((5.0, 5.0, 1.0), goal=(2.0, 8.0, 0.0))
    assert np.array_equal(b, c)


# ---------------------------------------------------------------------- goal
def test_goal_disc_tick_and_ghost(renderer):
    pose = (2.0, 8.0, 0.0)
    base = renderer.draw(pose)
    with_pose = renderer.draw(pose, goal=(7.0, 2.0, math.pi / 2))
    c, r = renderer.to_screen([(7.0, 2.0)])[0]
    # the disc, left of the centre (the tick points up from the centre)
    assert tuple(with_pose[int(round(r)), int(round(c)) - 3].tolist()) == COLORS["goal"]
    assert mask_of(with_pose, COLORS["goal_ghost"]).any()
    # the goal's tick goes up: goal_edge pixels well above the centre exist
    rows, cols = np.nonzero(mask_of(with_pose, COLORS["goal_edge"]))
    assert np.any((rows < r - 0.3 * renderer.scale) & (np.abs(cols - c) <= 2))
    # a goal without a heading: disc, no ghost
    xy_only = renderer.draw(pose, goal=(7.0, 2.0))
    assert not mask_of(xy_only, COLORS["goal_ghost"]).any()
    assert mask_of(xy_only, COLORS["goal"]).sum() > 20
    assert not mask_of(base, COLORS["goal"]).any()


# ---------------------------------------------------------------------- trail, witnesses
def changed_pixels(a, b):
    rows, cols = np.nonzero(np.any(a != b, axis=2))
    return np.column_stack((cols, rows)).astype(float)


def max_distance_to_polyline(pixels, S):
    return max(min(naive.point_segment_distance(p, S[i], S[i + 1]) for i in range(len(S) - 1)) for p in pixels)


EMPTY_OVERLAYS = [("trail", e) for e in (None, [], np.zeros((0, 2)), np.zeros((0, 3)), [(3.0, 4.0)])]
EMPTY_OVERLAYS += [("witnesses", e) for e in (None, [], ())]


@pytest.mark.parametrize("key, empty", EMPTY_OVERLAYS)
def test_empty_overlays_draw_nothing(renderer, key, empty):
    base = renderer.draw((5.0, 5.0, 0.0))
    assert np.array_equal(renderer.draw((5.0, 5.0, 0.0), **{key: empty}), base)


def test_trail_is_drawn_along_the_points(renderer):
    pose = (8.0, 2.0, 0.0)
    base = renderer.draw(pose)
    trail = np.array([(1.0, 1.0, 0.0), (2.0, 5.0, 0.3), (2.0, 5.0, 0.6), (5.0, 5.0, 0.0), (4.5, 0.8, 1.0)])
    frame = renderer.draw(pose, trail=trail)
    px = changed_pixels(frame, base)
    assert len(px) > 200
    assert mask_of(frame, COLORS["trail"]).sum() > 100
    assert max_distance_to_polyline(px[:: max(1, len(px) // 300)], renderer.to_screen(trail[:, :2])) <= 2.5
    # poses (k, 3) and positions (k, 2) draw the same
    assert np.array_equal(renderer.draw(pose, trail=trail[:, :2]), frame)


def test_witness_segments_and_dots(renderer):
    pose = (5.0, 5.0, 0.0)
    base = renderer.draw(pose)
    pairs = [((5.5, 5.0), (7.5, 6.0)), ((5.0, 4.75), (3.5, 3.8))]
    frame = renderer.draw(pose, witnesses=pairs)
    assert mask_of(frame, COLORS["witness"]).sum() > 20
    for a, b in pairs:  # dots at both ends
        assert pixel(frame, renderer, b) == COLORS["witness"]
        assert pixel(frame, renderer, a) == COLORS["witness"]
        px = changed_pixels(frame, base)
    S = [renderer.to_screen(np.array(p)) for p in pairs]
    worst = max(min(naive.point_segment_distance(p, s[0], s[1]) for s in S) for p in px)
    assert worst <= 1.0 + 2 + max(2, round(600 / 200))  # line width + dot radius
    # DistanceResult-like objects (point_a on the robot, point_b on the obstacle) work too
    results = [SimpleNamespace(point_a=np.array(a), point_b=np.array(b), distance=1.0) for a, b in pairs]
    assert np.array_equal(renderer.draw(pose, witnesses=results), frame)
    # a (k, 2, 2) array too
    assert np.array_equal(renderer.draw(pose, witnesses=np.array(pairs)), frame)


# ---------------------------------------------------------------------- C-obstacles
def blended(color, alpha=COBSTACLE_ALPHA, under=COLORS["free"]):
    a = alpha / 255.0
    return np.array(under) * (1 - a) + np.array(color) * a


def test_cobstacles_translucent_union_inside_bounds(renderer):
    pose = (1.5, 8.5, 0.0)
    base = renderer.draw(pose)
    C1 = Polygon.box(3.0, 3.0, center=(5.0, 5.0))
    C2 = Polygon.box(3.0, 3.0, center=(6.0, 6.0))  # overlaps C1 around (6, 6)
    big = Polygon.box(4.0, 4.0, center=(0.0, 0.0))  # crosses the bounds' corner
    frame = renderer.draw(pose, cobstacles=[C1, C2, big])
    want = blended(COLORS["cobstacle"])
    for p in [(4.0, 4.0), (5.5, 5.5), (7.3, 7.3), (1.0, 1.0)]:  # one C-obstacle, the overlap, the other, big
        np.testing.assert_allclose(pixel(frame, renderer, p), want, atol=3)
    # obstacles are drawn over the C-obstacles (which contain them when 0 is in the robot)
    assert pixel(frame, renderer, (6.5, 6.5)) == COLORS["obstacle"]
    # only inside the bounds: the walls and the margin are untouched
    assert pixel(frame, renderer, (-0.15, 1.0)) == COLORS["wall"]
    assert tuple(frame[2, 2].tolist()) == tuple(base[2, 2].tolist())
    # outside the C-obstacles nothing changes; the robot is drawn on top
    assert pixel(frame, renderer, (8.0, 2.0)) == COLORS["free"]
    assert pixel(frame, renderer, (1.2, 8.6)) == COLORS["robot"]
    # the union has an outline, but no seam inside the overlap
    assert mask_of(frame, COLORS["cobstacle_edge"]).sum() > 100
    c, r = renderer.to_screen([(5.0, 5.0)])[0]
    patch = frame[int(r) - 30 : int(r) + 30, int(c) - 30 : int(c) + 30]
    assert not mask_of(patch, COLORS["cobstacle_edge"]).any()


def test_cobstacle_accepts_vertex_arrays_and_one_polygon(renderer):
    P = Polygon([(4, 4), (6, 4), (5, 6)])
    a = renderer.draw((1.5, 8.5, 0.0), cobstacles=[P])
    assert np.array_equal(renderer.draw((1.5, 8.5, 0.0), cobstacles=[P.vertices.tolist()]), a)
    assert np.array_equal(renderer.draw((1.5, 8.5, 0.0), cobstacles=P), a)
    assert np.array_equal(renderer.draw((1.5, 8.5, 0.0), cobstacles=[]), renderer.draw((1.5, 8.5, 0.0)))


def test_minkowski_cobstacle_contains_colliding_reference_points(renderer):
    """The drawn C-obstacle O (-) R(theta) (naive hull) covers a colliding pose's reference point."""
    world = make_world()
    theta = 0.6
    Rl = place(world.robot.vertices, (0.0, 0.0, theta))
    O = world.obstacles[0]  # the box at (3, 3)
    C = naive.minkowski_difference(O.vertices, Rl)
    collide = (3.0 + 0.5 + 0.45, 3.0, theta)  # robot overlaps the box's right side
    free = (3.0 + 0.5 + 0.75, 3.0, theta)
    assert naive.polygons_intersect(place(world.robot.vertices, collide), O.vertices)
    assert not naive.polygons_intersect(place(world.robot.vertices, free), O.vertices)
    frame = renderer.draw((8.0, 2.0, theta), cobstacles=[C])  # the robot elsewhere, not on top
    np.testing.assert_allclose(pixel(frame, renderer, collide[:2]), blended(COLORS["cobstacle"]), atol=3)
    assert pixel(frame, renderer, free[:2]) == COLORS["free"]
    assert naive.point_in_polygon(collide[:2], C) and not naive.point_in_polygon(free[:2], C)


# ---------------------------------------------------------------------- HUD
def test_hud_text_top_left(renderer):
    pose = (8.0, 2.0, 0.0)
    base = renderer.draw(pose)
    frame = renderer.draw(pose, hud={"step": 12, "reward": -0.0123, "collided": False, "clearance": np.float32(0.5)})
    px = changed_pixels(frame, base)
    assert len(px) > 50
    assert px[:, 0].max() < SIZE[0] / 2 and px[:, 1].max() < SIZE[1] / 4
    assert mask_of(frame, COLORS["hud"]).any()
    assert np.array_equal(renderer.draw(pose, hud={}), base)


def test_hud_without_font_draws_no_text(monkeypatch):
    import pygame.font

    def broken(*args, **kwargs):
        raise RuntimeError("no SDL_ttf in this build")

    monkeypatch.setattr(pygame.font, "Font", broken)
    r = Renderer(make_world(), size=SIZE)
    base = r.draw((8.0, 2.0, 0.0))
    assert np.array_equal(r.draw((8.0, 2.0, 0.0), hud={"step": 3}), base)
    r.close()


def test_format_value():
    assert render._format_value(3) == "3"
    assert render._format_value(np.int64(3)) == "3"
    assert render._format_value(0.123456) == "0.1235"
    assert render._format_value(np.True_) == "True"
    assert render._format_value("maze") == "maze"


# ---------------------------------------------------------------------- far away and degenerate input
def test_far_away_shapes_are_clipped(renderer):
    base = renderer.draw((1e6, -1e6, 0.3))
    assert not mask_of(base, COLORS["robot"]).any()
    # a line from far left to far right at y = 5 crosses the whole view
    frame = renderer.draw((1e6, -1e6, 0.3), trail=[(-1e7, 5.0), (1e7, 5.0)])
    row = int(round(renderer.to_screen([(0.0, 5.0)])[0, 1]))
    cols = np.nonzero(mask_of(frame, COLORS["trail"]).any(axis=0))[0]
    assert cols.min() <= renderer.to_screen([(0.5, 5.0)])[0, 0] and cols.max() >= renderer.to_screen([(9.5, 5.0)])[0, 0]
    assert np.all(np.abs(np.nonzero(mask_of(frame, COLORS["trail"]))[0] - row) <= 2)
    # a huge C-obstacle tints the whole free area
    huge = Polygon.box(1e7, 1e7, center=(3e6, -2e6))
    frame = renderer.draw((1e6, -1e6, 0.3), cobstacles=[huge])
    np.testing.assert_allclose(pixel(frame, renderer, (5.0, 5.0)), blended(COLORS["cobstacle"]), atol=3)
    # a witness and a goal far away do not crash
    renderer.draw((5.0, 5.0, 0.0), goal=(1e8, 1e8, 0.0), witnesses=[((5.0, 5.0), (1e9, -1e9))])


def test_clip_polygon_exact_inside():
    P = np.array([(-100.0, 50.0), (300.0, 50.0), (300.0, 60.0), (-100.0, 60.0)])
    Q = render._clip_polygon(P, 0.0, 200.0, 200.0)
    assert naive.polygon_area(Q) == pytest.approx(200.0 * 10.0)
    assert render._clip_polygon(P + 1000.0, 0.0, 200.0, 200.0).shape == (0, 2)
    seg = render._clip_segment(np.array([-10.0, 5.0]), np.array([10.0, 5.0]), 0.0, 4.0, 4.0)
    assert seg is None
    a, b = render._clip_segment(np.array([-10.0, 2.0]), np.array([10.0, 2.0]), 0.0, 4.0, 4.0)
    np.testing.assert_allclose([a, b], [(0.0, 2.0), (4.0, 2.0)])


def test_tiny_and_non_square_frames():
    r = Renderer(make_world(), size=(17, 9))
    f = r.draw((5.0, 5.0, 0.0), goal=(2, 2, 0), trail=[(1, 1), (2, 2)], hud={"a": 1}, cobstacles=[Polygon.box(1, 1)])
    assert f.shape == (9, 17, 3)
    r.close()


def test_empty_world_no_obstacles():
    r = Renderer(make_world(obstacles=()), size=(100, 100))
    f = r.draw((5.0, 5.0, 0.0))
    assert not mask_of(f, COLORS["obstacle"]).any() and mask_of(f, COLORS["robot"]).any()
    r.close()


# ---------------------------------------------------------------------- human mode, close
def test_human_mode_shows_the_frame_and_handles_quit():
    import pygame

    world = make_world()
    args = dict(goal=(8.0, 8.0, 0.0), trail=[(1, 1), (5, 5)], hud={"step": 1})
    want = Renderer(world, size=SIZE).draw((5.0, 5.0, 0.5), **args)
    r = Renderer(world, size=SIZE, render_mode="human", fps=1000)
    assert r.draw((5.0, 5.0, 0.5), **args) is None
    shown = pygame.surfarray.array3d(pygame.display.get_surface()).transpose(1, 0, 2)
    assert np.array_equal(shown, want)
    assert pygame.display.get_caption()[0] == "polyworld: test"
    # the user closes the window: drawing stops quietly
    pygame.event.post(pygame.event.Event(pygame.QUIT))
    assert r.draw((5.0, 5.0, 0.5)) is None
    assert r.window_closed and not pygame.display.get_init()
    assert r.draw((5.0, 5.0, 0.5)) is None
    r.close()
    r.close()
    # after close() a new window opens on the next draw
    assert r.draw((5.0, 5.0, 0.5)) is None and pygame.display.get_init()
    r.close()
    assert not pygame.display.get_init()


def test_close_is_idempotent_and_draw_after_close_works(renderer):
    a = renderer.draw((5.0, 5.0, 0.0))
    renderer.close()
    renderer.close()
    assert np.array_equal(renderer.draw((5.0, 5.0, 0.0)), a)
    renderer.close()
    Renderer(make_world()).close()  # closing a renderer that never drew


# ---------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(render_mode="rgb"), r"render_mode \(current value: 'rgb'\) must be one of \['human', 'rgb_array'\]"),
        (dict(render_mode=None), r"render_mode \(current value: None\)"),
        (dict(size=(0, 10)), r"size \(current value: \(0, 10\)\) must be two positive integers"),
        (dict(size=(10.5, 10)), r"size \(current value: \(10.5, 10\)\)"),
        (dict(size=600), r"size \(current value: 600\)"),
        (dict(size=(1, 2, 3)), r"size \(current value: \(1, 2, 3\)\)"),
        (dict(fps=0), r"fps \(current value: 0\) must be a positive finite number"),
        (dict(fps=float("nan")), r"fps \(current value: nan\)"),
        (dict(fps="fast"), r"fps \(current value: 'fast'\)"),
    ],
)
def test_bad_constructor_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Renderer(make_world(), **kwargs)


def test_bad_world():
    with pytest.raises(ValueError, match="must have bounds, obstacles and robot"):
        Renderer(object())
    w = make_world()
    w.bounds = (0.0, 0.0, -1.0, 10.0)
    with pytest.raises(ValueError, match=r"world.bounds \(current value: \(0.0, 0.0, -1.0, 10.0\)\)"):
        Renderer(w)
    w = make_world()
    del w.robot
    with pytest.raises(ValueError, match="must have bounds, obstacles and robot"):
        Renderer(w)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(pose=(1.0, float("nan"), 0.0)), r"pose \(current value: \(1.0, nan, 0.0\)\) must be finite"),
        (dict(pose=(1.0, 2.0)), r"pose .* must have exactly three entries"),
        (dict(goal=(1.0, 2.0, 3.0, 4.0)), r"goal \(current value: \(1.0, 2.0, 3.0, 4.0\)\) must be finite \(x, y\) or \(x, y, theta\)"),
        (dict(goal=(1.0, float("inf"))), r"goal \(current value: \(1.0, inf\)\)"),
        (dict(goal="home"), r"goal \(current value: 'home'\)"),
        (dict(goal=("a", "b")), r"goal \(current value: \('a', 'b'\)\)"),
        (dict(trail=np.zeros((3, 4))), r"trail must have shape \(n, 2\) or \(n, 3\), got shape \(3, 4\)"),
        (dict(trail=[(0.0, 0.0), (1.0, float("nan"))]), r"trail rows \[1\] are not finite \(current values: \[\[1.0, nan\]\]\)"),
        (dict(witnesses=[((0, 0), (1, 1), (2, 2))]), r"witnesses\[0\] must be a pair .* got shape \(3, 2\)"),
        (dict(witnesses=[((0, 0), (1, 1)), ((0, 0), (1, float("nan")))]), r"witnesses\[1\] \(current value: .*nan.*\) must be finite"),
        (dict(witnesses=[("a", "b")]), r"witnesses\[0\] \(current value: \('a', 'b'\)\)"),
        (dict(cobstacles=[[(0, 0), (1, 0)]]), r"cobstacles\[0\] must have at least 3 rows, got 2"),
        (dict(cobstacles=[np.zeros((3, 3))]), r"cobstacles\[0\] must have shape \(n, 2\)"),
        (dict(hud=["step", 1]), r"hud \(current value: \['step', 1\]\) must be a mapping label -> value"),
    ],
)
def test_bad_draw_arguments_draw_nothing(kwargs, match):
    import pygame

    r = Renderer(make_world(), size=SIZE, render_mode="human", fps=1000)
    pose = kwargs.pop("pose", (5.0, 5.0, 0.0))
    with pytest.raises(ValueError, match=match):
        r.draw(pose, **kwargs)
    assert not pygame.display.get_init()  # validated before any drawing: no window opened
    r.close()


def test_missing_pygame_raises_dependency_not_installed(monkeypatch):
    from gymnasium.error import DependencyNotInstalled

    monkeypatch.setitem(sys.modules, "pygame", None)
    monkeypatch.setitem(sys.modules, "pygame.gfxdraw", None)
    with pytest.raises(DependencyNotInstalled, match="pip install"):
        Renderer(make_world())
    with pytest.raises(DependencyNotInstalled, match="pip install"):
        save_png(np.zeros((4, 4, 3), np.uint8), "/nonexistent/x.png")


# ---------------------------------------------------------------------- save_png
def test_save_png_round_trip(tmp_path, renderer):
    import pygame

    frame = renderer.draw((5.0, 5.0, 0.5), goal=(8.0, 2.0, 0.0), cobstacles=[Polygon.box(2, 2, center=(5, 5))])
    path = save_png(frame, tmp_path / "sub" / "frame.png")
    assert path.exists()
    back = pygame.surfarray.array3d(pygame.image.load(str(path))).transpose(1, 0, 2)
    assert np.array_equal(back, frame)


@pytest.mark.parametrize(
    "frame, name, match",
    [
        (np.zeros((4, 4, 3)), "a.png", "uint8 array, got shape \\(4, 4, 3\\) and dtype float64"),
        (np.zeros((4, 4), np.uint8), "a.png", "got shape \\(4, 4\\)"),
        (np.zeros((0, 4, 3), np.uint8), "a.png", "got shape \\(0, 4, 3\\)"),
        (np.zeros((4, 4, 3), np.uint8), "a.jpg", "must end in .png"),
    ],
)
def test_save_png_bad_input(tmp_path, frame, name, match):
    with pytest.raises(ValueError, match=match):
        save_png(frame, tmp_path / name)
    assert not (tmp_path / name).exists()


# ---------------------------------------------------------------------- the real layouts
def test_every_layout_renders():
    world_mod = pytest.importorskip("polyworld.sim.world")
    for name in world_mod.LAYOUTS:
        world = world_mod.World.layout(name, seed=0)
        r = Renderer(world, size=(240, 240))
        frame = r.draw(np.array([*np.mean(np.reshape(world.bounds, (2, 2)), axis=0), 0.0]))
        assert frame.shape == (240, 240, 3)
        assert mask_of(frame, COLORS["wall"]).any(), name
        if world.obstacles:
            assert mask_of(frame, COLORS["obstacle"]).any(), name
        r.close()


def test_thick_walls_show_as_a_band():
    # walls 2 units thick: only a band 0.03 * 10 = 0.3 wide is drawn, the margin stays background
    r = Renderer(make_world(t=2.0, walls=True), size=SIZE)
    assert r.scale == pytest.approx((600 - 36) / 10.6)
    frame = r.draw((5.0, 5.0, 0.0))
    assert tuple(frame[2, 2].tolist()) == COLORS["background"]
    assert tuple(frame[300, 2].tolist()) == COLORS["background"]
    assert pixel(frame, r, (-0.15, 5.0)) == COLORS["wall"]
    r.close()


def test_drawn_cobstacles_match_collisions_in_a_layout():
    """Real World, star-algorithm C-obstacles (cspace) and contact test: tinted iff colliding."""
    import polyworld as pw
    from polyworld.geometry.cspace import cobstacle_parts
    from polyworld.sim.world import World

    world = World.layout("cluttered", seed=0, robot="lshape")  # asymmetric, non-convex: O - R differs from O + R
    theta = 0.7
    C = [P for O in world.all_obstacles for P in cobstacle_parts(world.robot, O, theta)]
    r = Renderer(world, size=(400, 400))
    frame = r.draw((1e3, 1e3, theta), cobstacles=C)  # the robot off screen
    d = 3.0 / r.scale  # three pixels in world units
    rng = np.random.default_rng(7)
    n_free = n_hit = 0
    for x, y in rng.uniform(0.2, 9.8, size=(300, 2)):
        q = (x, y, theta)
        if min(pw.distance(world.robot, O, q) for O in world.all_obstacles) > d:
            assert pixel(frame, r, (x, y)) == COLORS["free"], q
            n_free += 1
        elif all(
            any(pw.intersects(world.robot, O, (x + dx, y + dy, theta)) for O in world.all_obstacles)
            for dx, dy in ((0, 0), (d, 0), (-d, 0), (0, d), (0, -d))
        ):
            assert pixel(frame, r, (x, y)) != COLORS["free"], q
            n_hit += 1
    assert n_free > 30 and n_hit > 10
    r.close()


def test_hud_moves_off_the_robot_and_the_goal(renderer):
    """The HUD box takes the first corner (top left, top right, bottom left, bottom right)
    that hides neither the robot nor the goal."""
    def hud_corner(frame, base):
        px = changed_pixels(frame, base)  # (column, row) pairs
        return (px[:, 0].mean() > SIZE[0] / 2, px[:, 1].mean() > SIZE[1] / 2)  # (right?, bottom?)

    hud = {"step": 12, "clearance": 0.5}
    for pose, goal, corner in [
        ((8.0, 2.0, 0.0), None, (False, False)),
        ((0.8, 9.4, 0.0), None, (True, False)),
        ((0.8, 9.4, 0.0), (9.4, 9.4), (False, True)),
        ((0.8, 9.4, 0.0), (8.8, 1.0, 0.0), (True, False)),
    ]:
        base = renderer.draw(pose, goal=goal)
        frame = renderer.draw(pose, goal=goal, hud=hud)
        assert hud_corner(frame, base) == corner, (pose, goal)
        robot = mask_of(base, COLORS["robot"])
        assert np.array_equal(mask_of(frame, COLORS["robot"]), robot)  # nothing of the robot hidden
