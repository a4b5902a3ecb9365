"""Draw 16 levels of each level family with their tasks: docs/img/levels_<family>.png; and the doors' geodesic.

Levels 0-15 of ``polyworld/NavigateLevels-v0`` (clutter), ``NavigateMazes-v0`` and
``NavigateRooms-v0`` (default parameters; ``--robot`` picks the preset, the rod by
default for rooms so that the narrow doors need a turn), each reset with ``seed=k``
on level ``k``: the obstacles (grey), the sites where the robot may stand at any
heading (light green, minus the clutter's holes), the start (blue) and goal (red)
poses of the drawn task and the lattice planner's path between them (black).

docs/img/levels_doors.png draws, on a maze and a rooms level, the doors' geodesic to the
task's goal (:func:`polyworld.sim.families.door_distance`: ``shaping="geodesic"``'s
distance) in colour with its contours, the doors (red dots) and the corners that
``observe_waypoint=True`` reports along a path from the start.

    .venv/bin/python docs/make_levels_image.py [--robot box]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import gymnasium as gym  # noqa: E402

import polyworld  # noqa: E402, F401
from polyworld.geometry.se2 import transform_points  # noqa: E402

IDS = {"clutter": "polyworld/NavigateLevels-v0", "mazes": "polyworld/NavigateMazes-v0", "rooms": "polyworld/NavigateRooms-v0"}


def draw(name: str, robot: str, out: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Rectangle
    from matplotlib.patches import Polygon as Patch

    env = gym.make(IDS[name], robot=robot).unwrapped
    fig = Figure(figsize=(12, 12.6), layout="constrained")
    FigureCanvasAgg(fig)
    fig.suptitle(f"{name}: levels 0-15, robot {robot!r} (start blue, goal red, planned path black; sites green)")
    for k in range(16):
        ax = fig.add_subplot(4, 4, k + 1)
        env.reset(seed=k, options={"level": k})
        w = env.world
        lvl = env._entry.level
        for x0, y0, x1, y1 in lvl.sites:
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="#cfeccf", lw=0))
        for cx, cy, r in lvl.holes:
            ax.add_patch(Circle((cx, cy), r, color="white", lw=0))
        for P in w.obstacles:
            ax.add_patch(Patch(P.vertices, closed=True, facecolor="#888888", edgecolor="#333333", lw=0.5))
        plan = env.planner.plan(env._start_pose, env._goal_pose)
        if plan.success:
            p = np.asarray(plan.poses)
            ax.plot(p[:, 0], p[:, 1], color="black", lw=0.8)
        for q, c in ((env._start_pose, "tab:blue"), (env._goal_pose, "tab:red")):
            ax.add_patch(Patch(transform_points(w.robot.vertices, q), closed=True, facecolor=c, edgecolor="k", lw=0.5))
        b = w.bounds
        ax.add_patch(Rectangle((b[0], b[1]), b[2] - b[0], b[3] - b[1], fill=False, lw=1.5))
        ax.set_xlim(b[0] - 0.1, b[2] + 0.1)
        ax.set_ylim(b[1] - 0.1, b[3] + 0.1)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        length = plan.length if plan.success else float("inf")
        ax.set_title(f"level {k}: path {length:.1f}", fontsize=9)
    fig.savefig(out, dpi=80)
    print(out)


def draw_doors(out: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon as Patch

    from polyworld.sim.families import door_distance, door_table, door_waypoint

    fig = Figure(figsize=(11, 5.6), layout="constrained")
    FigureCanvasAgg(fig)
    fig.suptitle("the doors' geodesic to the goal (shaping='geodesic'), the doors (red) and the waypoints from the start")
    for n, name in enumerate(("mazes", "rooms")):
        ax = fig.add_subplot(1, 2, n + 1)
        env = gym.make(IDS[name]).unwrapped

        def route_length(k, env=env):
            env.reset(seed=k, options={"level": k})
            s, g = env._start_pose, env._goal_pose
            return door_distance(door_table(env._entry.level.cells), s[0], s[1], g[0], g[1])

        k = max(range(16), key=route_length)  # the longest route through the doors among levels 0-15
        env.reset(seed=k, options={"level": k})
        lvl = env._entry.level
        t = door_table(lvl.cells)
        g = env._goal_pose[:2]
        b = env.world.bounds
        xs = np.linspace(b[0], b[2], 240)
        ys = np.linspace(b[1], b[3], 240)
        Z = np.array([[door_distance(t, x, y, g[0], g[1]) for x in xs] for y in ys])
        im = ax.imshow(Z, origin="lower", extent=(b[0], b[2], b[1], b[3]), cmap="viridis")
        ax.contour(xs, ys, Z, levels=np.arange(0.0, Z.max(), 1.0), colors="white", linewidths=0.4)
        fig.colorbar(im, ax=ax, shrink=0.8, label="distance through the doors")
        for P in env.world.obstacles:
            ax.add_patch(Patch(P.vertices, closed=True, facecolor="#333333", edgecolor="#111111", lw=0.5))
        ax.plot(lvl.cells.doors[:, 0], lvl.cells.doors[:, 1], "o", color="tab:red", ms=4)
        p = np.asarray(env._start_pose[:2], dtype=float)
        route = [p.copy()]
        for _ in range(64):  # hop from waypoint to waypoint: the corners the observation reports along the way
            w = np.array(door_waypoint(t, p[0], p[1], g[0], g[1]))
            route.append(w)
            if np.allclose(w, g):
                break
            p = w + 1e-6 * (w - p) / max(np.linalg.norm(w - p), 1e-12)  # just past the door, into the next cell
        r = np.array(route)
        ax.plot(r[:, 0], r[:, 1], "-", color="white", lw=1.6)
        ax.plot(*env._start_pose[:2], "o", color="tab:blue", ms=8)
        ax.plot(*g, "*", color="tab:red", ms=14)
        ax.set_xlim(b[0], b[2])
        ax.set_ylim(b[1], b[3])
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"{name}, level {k}: start blue, goal red", fontsize=10)
    fig.savefig(out, dpi=80)
    print(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default=None, help="robot preset (default: box; rod for rooms)")
    a = ap.parse_args(argv)
    img = ROOT / "docs" / "img"
    img.mkdir(parents=True, exist_ok=True)
    for name in IDS:
        draw(name, a.robot or ("rod" if name == "rooms" else "box"), img / f"levels_{name}.png")
    draw_doors(img / "levels_doors.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
