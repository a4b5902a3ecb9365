"""Steps per second of polyworld/Navigate-v0 through gym.make, beside CartPole-v1, and image frames per second.

Both environments are made with ``gym.make`` (so both carry the same wrappers:
TimeLimit, OrderEnforcing, PassiveEnvChecker) and stepped with random actions sampled
up front, resetting at episode ends; CartPole-v1 runs in the same process, its
repeats interleaved with the others' (best of each), so the ratio is what to compare
across machines.  Navigate-v0 is the cluttered layout
(12 obstacles + 4 walls) with k = 8 nearest obstacles; NavigateLidar-v0 adds 32
exact lidar rays.  NavigateDynamic-v0 is the ``dynamic`` layout (6 static obstacles + 4
walls + 4 moving obstacles swept jointly with the robot, :mod:`polyworld.sim.sweep`), k = 8
with relative velocities.

Image observations (``observation_mode="image"``, 64 x 64 x 3, the default window of
4 x 4 units): ``Navigate-v0 image`` is the same environment stepped through gym.make
with the image as its observation (the vector observation is still computed: each
step costs the vector step plus one frame), and ``rasterizer only`` the frames per
second of the image kernel alone (``_observe_image``, single-threaded), called in a
compiled loop over the poses and goals of a recorded random rollout (no Python per
frame).  All in the same run, interleaved, so the ratios compare.

Navigation peers, in the same run when they are installed (``make bench`` installs the
``bench`` extra): PointMaze_UMaze-v3 (gymnasium-robotics, a point mass on mujoco) and
MiniGrid-FourRooms-v0 (a grid world), through ``gym.make`` with the same random-action
loop.

Multi-robot rows (``polyworld.multi.parallel_env``, the cluttered layout, k = 4 obstacles
and 3 robots sensed): robot-steps per second (K robots each stepped once per env step,
the whole joint sweep in one kernel call), K = 4 and 16, random actions sampled up
front, resetting when every robot's episode has ended.  ``--multi-only`` runs these
beside CartPole-v1 alone.

Run: ``.venv/bin/python bench/envs.py [--steps N] [--repeats R] [--multi-only]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np

import polyworld  # noqa: F401  (registers the IDs)
from polyworld.envs._kernels import _observe_image

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "agents"))
from common import interleaved_best  # noqa: E402  (agents/common.py: the round-robin best of the runners)

IMAGE_KW = {"observation_mode": "image", "image_size": 64}
#: Navigation peers: ID -> the module whose import registers it.
PEERS = {"PointMaze_UMaze-v3": "gymnasium_robotics", "MiniGrid-FourRooms-v0": "minigrid"}


def available_peers() -> list[str]:
    """The peers of PEERS whose package is installed, registered with Gymnasium."""
    import importlib

    found = []
    for env_id, module in PEERS.items():
        try:
            gym.register_envs(importlib.import_module(module))
        except ImportError:
            print(f"{env_id}: {module} is not installed (the bench extra), its row is left out")
            continue
        found.append(env_id)
    return found


@numba.njit(cache=False)
def _raster_frames(states, image, spans, imaging):
    """Rasterize the image of every row of ``states`` (S_* layout) in turn into ``image``."""
    for i in range(states.shape[0]):
        _observe_image(states[i], image, spans, imaging)
    return image[0, 0, 0]


def make_raster_runner(n_frames: int, seed: int = 0):
    """A callable that rasterizes ``n_frames`` images of a recorded rollout and returns frames/s."""
    env = gym.make("polyworld/Navigate-v0", **IMAGE_KW)
    u = env.unwrapped
    env.reset(seed=seed)
    env.action_space.seed(seed)
    states = []
    for _ in range(n_frames):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        states.append(u._state.copy())
        if term or trunc:
            env.reset()
    states = np.array(states)
    last = states[-1].copy()
    image = np.zeros_like(u._image)
    args = (image, np.zeros_like(u._spans), u._imaging_args)
    _raster_frames(states[:10], *args)  # compile
    u._state[:] = last
    check = u.observe_image()
    _raster_frames(states, *args)
    assert np.array_equal(image, check), "the benchmark's frames differ from observe_image()"

    def run() -> float:
        t0 = time.perf_counter()
        _raster_frames(states, *args)
        return n_frames / (time.perf_counter() - t0)

    return run


def make_runner(env_id: str, n_steps: int, seed: int = 0, **kwargs):
    """A callable that runs ``n_steps`` random steps (resets included) and returns steps/s."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(n_steps)]
    for a in actions[:200]:  # warm-up: compile, fill caches
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()

    def run() -> float:
        env.reset(seed=seed)
        t0 = time.perf_counter()
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        return n_steps / (time.perf_counter() - t0)

    return run


def make_multi_runner(num_robots: int, n_steps: int, seed: int = 0):
    """A callable that runs ``n_steps`` random steps of the K-robot ParallelEnv and returns robot-steps/s
    (``bench/multi.py``'s ``make_parallel_runner`` on the cluttered layout)."""
    from multi import make_parallel_runner  # bench/multi.py, beside this script

    return make_parallel_runner(num_robots, n_steps, seed, warmup=200, world="cluttered")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--multi-only", action="store_true", help="only CartPole-v1 and the multi-robot rows")
    args = ap.parse_args()
    ids = ("CartPole-v1",) if args.multi_only else (
        "CartPole-v1", "polyworld/Navigate-v0", "polyworld/NavigateLidar-v0", "polyworld/NavigateDynamic-v0")
    peers = [] if args.multi_only else available_peers()
    runners = {i: make_runner(i, args.steps) for i in (*ids, *peers)}
    if not args.multi_only:
        runners["Navigate-v0 image"] = make_runner("polyworld/Navigate-v0", args.steps, **IMAGE_KW)
        runners["rasterizer only"] = make_raster_runner(args.steps)
    multi_steps = max(1, args.steps // 4)
    for K in (4, 16):
        runners[f"multi K={K} (robot-steps/s)"] = make_multi_runner(K, multi_steps)
    best = interleaved_best(runners, args.repeats)
    cart = best["CartPole-v1"]
    rows = [(i, best[i], best[i] / cart) for i in runners]
    print(f"{'environment':32s} {'steps/s':>10s} {'us/step':>9s} {'x CartPole':>11s}")
    for name, sps, ratio in rows:
        print(f"{name:32s} {sps:10.0f} {1e6 / sps:9.2f} {ratio:11.2f}")
    for K in (4, 16):
        r = best[f"multi K={K} (robot-steps/s)"]
        print(f"multi-robot K={K}: {r:.0f} robot-steps/s, {r / cart:.2f} x CartPole-v1's steps/s "
              f"({r / K:.0f} env steps/s of all {K} robots)")
    if args.multi_only:
        print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cpus (absolute rates are noisy under load; "
              "compare the ratios)")
        return
    nav = rows[1][2]
    lidar = rows[2][2]
    dyn = rows[3][2]
    vec, img, ras = best["polyworld/Navigate-v0"], best["Navigate-v0 image"], best["rasterizer only"]
    print(f"\nNavigate-v0 runs at {nav:.2f} x CartPole-v1's rate (goal: >= 0.5).")
    print(f"NavigateLidar-v0 (32 rays, culled through a uniform grid over the world's edges) runs at "
          f"{lidar:.2f} x CartPole-v1's rate (goal: >= 1.0).")
    print(f"NavigateDynamic-v0 (4 moving obstacles) runs at {dyn:.2f} x CartPole-v1's rate (goal: >= 0.5), "
          f"{dyn / nav:.2f} x Navigate-v0's.")
    for p in peers:
        print(f"Navigate-v0 runs at {vec / best[p]:.1f} x {p}'s rate.")
    print(f"Image observations (64 x 64 x 3): Navigate-v0 steps at {img / vec:.2f} x its rate with the vector "
          f"observation ({img:.0f} vs {vec:.0f} steps/s); the rasterizer alone makes {ras:.0f} frames/s "
          f"({1e6 / ras:.1f} us a frame, goal: >= 20,000 frames/s single-threaded).")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cpus (absolute rates are noisy under load; "
          "compare the ratios)")


if __name__ == "__main__":
    main()
