"""Draw 16 levels of each level family with their tasks: docs/img/levels_<family>.png.

Levels 0-15 of ``polyworld/NavigateLevels-v0`` (clutter), ``NavigateMazes-v0`` and
``NavigateRooms-v0`` (default parameters; ``--robot`` picks the preset, the rod by
default for rooms so that the narrow doors need a turn), each reset with ``seed=k``
on level ``k``: the obstacles (grey), the sites where the robot may stand at any
heading (light green, minus the clutter's holes), the start (blue) and goal (red)
poses of the drawn task and the lattice planner's path between them (black).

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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default=None, help="robot preset (default: box; rod for rooms)")
    a = ap.parse_args(argv)
    img = ROOT / "docs" / "img"
    img.mkdir(parents=True, exist_ok=True)
    for name in IDS:
        draw(name, a.robot or ("rod" if name == "rooms" else "box"), img / f"levels_{name}.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
