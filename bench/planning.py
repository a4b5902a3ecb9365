"""Planner build and plan times, and path lengths, for a unicycle beside the holonomic peer.

For each robot on the cluttered layout, both planners (``dynamics="holonomic"`` and
``"unicycle"``, default lattice 0.1 x 16 headings) are built once to compile and once
more timed; then the same tasks (drawn by the holonomic planner, kept when the
unicycle plans them too) are planned by both.  Figures are ratios to the holonomic
planner measured in the same run, which is what to compare across machines.

Run: ``.venv/bin/python bench/planning.py [--tasks N]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from polyworld.sim.planning import Planner
from polyworld.sim.world import World


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", type=int, default=50, help="tasks per robot")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    Planner(World.layout("empty"), resolution=0.5, n_theta=8, dynamics="unicycle").plan((1, 1, 0), (4, 4, 1))  # compile
    print("| robot | build H (s) | build U / H | plan H (ms) | plan U / H | length U / H (mean, max) | unplanned by U |")
    print("|---|---|---|---|---|---|---|")
    for robot in ("box", "lshape", "rod"):
        world = World.layout("cluttered", robot=robot)
        H = Planner(world)
        U = Planner(world, dynamics="unicycle")
        rng = np.random.default_rng(args.seed)
        th, tu, ratio, missed = [], [], [], 0
        for _ in range(args.tasks):
            s, g, _ = H.sample_task(rng, min_distance=2.0)
            t = time.perf_counter()
            rh = H.plan(s, g)
            th.append(time.perf_counter() - t)
            t = time.perf_counter()
            ru = U.plan(s, g)
            tu.append(time.perf_counter() - t)
            if ru.success:
                ratio.append(ru.length / rh.length)
            else:
                missed += 1
        ratio = np.array(ratio)
        print(f"| {robot} | {H.build_seconds:.2f} | {U.build_seconds / H.build_seconds:.2f} | {1e3 * np.median(th):.1f} | "
              f"{np.median(tu) / np.median(th):.2f} | {ratio.mean():.3f}, {ratio.max():.3f} | {missed} / {args.tasks} |")


if __name__ == "__main__":
    main()
