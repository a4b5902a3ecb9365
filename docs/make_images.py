"""Regenerate the README's environment pictures in docs/img/.

For every layout of ``polyworld.sim.world.LAYOUTS`` this draws one frame with
:class:`polyworld.view.render.Renderer`: the robot at a collision-free start pose, the goal
pose, the planner's path from start to goal as the trail, and the GJK witness segments
(``polyworld.closest_points``) from the robot to its three nearest obstacles.  The
piano layout shows a fixed task instead (rod along the wall on both sides) with the
robot drawn in the gap, turned across the wall, and the plan up to there.  It saves
``docs/img/layout_<name>.png``, and ``docs/img/cobstacles_<name>.png`` for the layouts
in ``--cspace`` with the C-obstacles at the robot's heading drawn translucent (the
reference-point positions where the robot, at that heading, would collide), and
``docs/img/cobstacles_cluttered_lshape.png`` for the non-convex L-shaped robot.

``docs/img/image_observation.png`` shows the image observation of
``polyworld/Navigate-v0`` (``observation_mode="image"``, 64 x 64): on the left the
world with the robot part way along the scripted expert's path and the image's
window (a square of the sensor range about the robot, turned with it) outlined, on
the right the observation itself, heading up, each pixel drawn 7 x 7
(:func:`polyworld.view.render.observation_rgb`).  ``--image-only`` draws only this one.

Run from a checkout::

    .venv/bin/python docs/make_images.py            # all layouts, 480 x 480
    .venv/bin/python docs/make_images.py --size 640 --seed 3

Every step is deterministic for a given ``--seed``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import polyworld as pw  # noqa: E402
from polyworld.view.render import Renderer, observation_rgb, save_png  # noqa: E402


def sample_task(world, rng):
    """A collision-free start and goal and the planned path between them (none without a planner)."""
    try:
        from polyworld.sim.planning import Planner
    except ImportError:  # no planner yet: two collision-free poses, far apart, and no path
        return *free_poses(world, rng), None
    planner = Planner(world)
    start, goal, _ = planner.sample_task(rng)
    plan = planner.plan(start, goal)
    path = np.asarray(plan.poses, float) if plan.success else None
    return np.asarray(start, float), np.asarray(goal, float), path


def piano_task(world):
    """The piano mover's task: from left of the wall to right of it, the rod along the wall.

    The rod must turn across the wall to pass the gap; the frame shows it in the gap, at
    the planned pose closest to the wall's line x = 5 (the trail is the plan so far).
    """
    from polyworld.sim.planning import Planner

    start, goal = np.array([2.5, 3.0, math.pi / 2]), np.array([7.5, 7.0, math.pi / 2])
    plan = Planner(world).plan(start, goal)
    if not plan.success:
        raise RuntimeError(f"no plan through the piano's gap: {plan.status}")
    # Densify the plan as it moves (straight in x, y; heading along the shorter arc).
    P = np.asarray(plan.poses, float)
    t = np.linspace(0.0, 1.0, 50)[:, None]
    dense = [P[0]]
    for a, b in zip(P[:-1], P[1:]):
        d = b - a
        d[2] = pw.wrap_angle(d[2])
        dense.extend(a + t[1:] * d)
    dense = np.array(dense)
    i = int(np.argmin(np.abs(dense[:, 0] - 5.0)))
    pose = dense[i].copy()
    pose[2] = pw.wrap_angle(pose[2])
    return pose, goal, dense[: i + 1]


def free_poses(world, rng, tries=2000):
    """Two collision-free poses (contact test, seed F.2) at least half the world apart."""
    x0, y0, x1, y1 = world.bounds
    free = []
    for _ in range(tries):
        q = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi)])
        if not any(pw.intersects(world.robot, O, q) for O in world.all_obstacles):
            free.append(q)
            far = [p for p in free[:-1] if np.hypot(*(p[:2] - q[:2])) > 0.5 * (x1 - x0)]
            if far:
                return far[0], q
    raise RuntimeError(f"no two free poses found in {tries} tries in layout {world.name!r}")


def nearest_witnesses(world, pose, k=3):
    """GJK witness pairs (point on robot, point on obstacle) to the k nearest obstacles."""
    results = [pw.closest_points(world.robot, O, pose) for O in world.all_obstacles]
    results.sort(key=lambda r: r.distance)
    return [(r.point_a, r.point_b) for r in results[:k]], results[0].distance


def cobstacles(world, theta):
    """The C-obstacles at heading theta (seed F.3; one per convex part pair, F.2), world frame."""
    from polyworld.geometry.cspace import cobstacle_parts

    return [C for O in world.all_obstacles for C in cobstacle_parts(world.robot, O, theta)]


def render_layout(name, size, seed, show_cspace, robot=None):
    world = pw.World.layout(name, seed=seed, robot=robot)
    rng = np.random.default_rng(seed)
    start, goal, path = piano_task(world) if name == "piano" else sample_task(world, rng)
    if any(pw.intersects(world.robot, O, start) for O in world.all_obstacles):
        raise RuntimeError(f"layout {name!r}: the pose drawn, {start.tolist()}, collides (contact test)")
    witnesses, clearance = nearest_witnesses(world, start)
    hud = {"layout": name, "robot": robot or ("rod" if name == "piano" else "box"), "clearance": clearance}
    renderer = Renderer(world, size=(size, size), show_parts=True)
    frames = {"layout": renderer.draw(start, goal=goal, trail=path, witnesses=witnesses, hud=hud)}
    if show_cspace:
        C = cobstacles(world, start[2])
        hud = {"layout": name, "robot": hud["robot"], "C-obstacles at theta": f"{math.degrees(start[2]):.0f} deg"}
        frames["cobstacles"] = renderer.draw(start, goal=goal, witnesses=witnesses, cobstacles=C, hud=hud)
    renderer.close()
    return frames


def _outline(frame, renderer, corners, color, width=2):
    """Draw the closed polyline through world points ``corners`` onto ``frame`` (dense dots)."""
    P = renderer.to_screen(np.vstack([corners, corners[:1]]))
    for a, b in zip(P[:-1], P[1:]):
        for t in np.linspace(0.0, 1.0, int(np.hypot(*(b - a))) * 2 + 2):
            c, r = a + t * (b - a)
            r0, c0 = int(round(r)) - width // 2, int(round(c)) - width // 2
            frame[max(r0, 0) : max(r0 + width, 0), max(c0, 0) : max(c0 + width, 0)] = color


def render_image_observation(size, seed):
    """The world with the image window outlined, beside the 64 x 64 image observation (see the module docstring)."""
    import gymnasium as gym

    env = gym.make("polyworld/Navigate-v0", observation_mode="image")
    u = env.unwrapped
    obs, _ = env.reset(seed=seed)
    trail = [u.pose[:2]]
    h = 0.5 * u.image_extent
    for _ in range(200):  # follow the expert until the goal is well inside the window
        e = u.goal - u.pose[:2]
        c, s = math.cos(u.pose[2]), math.sin(u.pose[2])
        if max(abs(c * e[0] + s * e[1]), abs(-s * e[0] + c * e[1])) < 0.6 * h:
            break
        obs, _, term, _, _ = env.step(u.expert_action())
        trail.append(u.pose[:2])
        if term:
            break
    q = u.pose
    c, s = math.cos(q[2]), math.sin(q[2])
    corners = np.array([[q[0] + c * a - s * b, q[1] + s * a + c * b] for a, b in ((h, h), (-h, h), (-h, -h), (h, -h))])
    renderer = Renderer(u.world, size=(size, size))
    left = renderer.draw(q, goal=u.goal, trail=np.array(trail), hud={"observation": "image, 64 x 64"})
    renderer.close()
    _outline(left, renderer, corners, (30, 18, 10))
    scale = max(1, (size - 32) // obs.shape[0])
    img = observation_rgb(obs, scale)
    right = np.full((size, img.shape[1] + 32, 3), 255, dtype=np.uint8)
    top = (size - img.shape[0]) // 2
    right[top - 2 : top + img.shape[0] + 2, 14 : 18 + img.shape[1]] = (30, 18, 10)  # frame of the image
    right[top : top + img.shape[0], 16 : 16 + img.shape[1]] = img
    return np.concatenate([left, right], axis=1)


def main(argv=None):
    from polyworld.sim.world import LAYOUTS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img", help="output folder")
    ap.add_argument("--size", type=int, default=480, help="image width and height in pixels")
    ap.add_argument("--seed", type=int, default=0, help="layout and task seed")
    ap.add_argument("--cspace", nargs="*", default=["cluttered", "piano"], help="layouts also drawn with C-obstacles")
    ap.add_argument("--image-only", action="store_true", help="draw only docs/img/image_observation.png")
    args = ap.parse_args(argv)
    print(save_png(render_image_observation(args.size, args.seed), args.out / "image_observation.png"))
    if args.image_only:
        return
    for name in LAYOUTS:
        frames = render_layout(name, args.size, args.seed, name in args.cspace)
        for kind, frame in frames.items():
            print(save_png(frame, args.out / f"{kind}_{name}.png"))
    # A non-convex robot: its C-obstacles are not the obstacles grown evenly.
    frames = render_layout("cluttered", args.size, args.seed, True, robot="lshape")
    print(save_png(frames["cobstacles"], args.out / "cobstacles_cluttered_lshape.png"))


if __name__ == "__main__":
    main()
