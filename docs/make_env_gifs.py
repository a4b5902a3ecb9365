"""Record the animated GIF of every registered environment ID for its page of the docs: docs/img/envs/.

Each GIF is one episode of the scripted expert (``env.unwrapped.expert_action()``: it follows
the lattice planner's certified path to the goal), drawn by the environment's own
``render()`` (``render_mode="rgb_array"``: the world, the robot and its trail, the goal, the GJK
witness segments and the HUD): the first of the reset seeds ``--seed``, ``--seed`` + 1, ...
whose episode reaches the goal in at least ``--min-steps`` steps (a short one shows little of
the world).  Frames are scaled to ``--size`` pixels,
every ``--every``-th step is kept (more are skipped beyond ``--max-frames``), and one shared
palette keeps a file small (50-300 KB).

The IDs come from the registry (:mod:`polyworld._registration`), so a new ID gets its GIF by
running this again; ``make docs`` does not run it (it needs a minute or two per ID), and
the docs build fails with the command to run when an ID has no GIF.  Run from a checkout::

    .venv/bin/python docs/make_env_gifs.py                 # every ID
    .venv/bin/python docs/make_env_gifs.py --missing       # only the IDs without a GIF
    .venv/bin/python docs/make_env_gifs.py --ids polyworld/NavigateMaze-v0 --seed 3

Every frame is deterministic for a given ``--seed``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402
from polyworld_envs import describe_spaces, gif_path, load_meta, meta_path, registered_ids  # noqa: E402


def record(env_id: str, seed: int, max_steps: int) -> tuple[list[np.ndarray], dict]:
    """The rendered frames of one expert episode of ``env_id`` and its last ``info``."""
    env = gym.make(env_id, render_mode="rgb_array")
    try:
        env.reset(seed=seed)
        frames = [env.render()]
        info: dict = {}
        for _ in range(max_steps):
            _, _, terminated, truncated, info = env.step(env.unwrapped.expert_action())
            frames.append(env.render())
            if terminated or truncated:
                break
    finally:
        env.close()
    return frames, info


def pick_episode(env_id: str, seed: int, tries: int, min_steps: int, max_steps: int) -> tuple[int, list[np.ndarray], dict]:
    """The first of seeds ``seed, seed + 1, ...`` whose expert episode reaches the goal in at least ``min_steps`` steps
    (a task that shows the world); after ``tries`` seeds, the longest successful one, else the first."""
    episodes = []
    for s in range(seed, seed + tries):
        frames, info = record(env_id, s, max_steps)
        if info.get("is_success") and len(frames) - 1 >= min_steps:
            return s, frames, info
        episodes.append((bool(info.get("is_success")), len(frames) if info.get("is_success") else -s, s, frames, info))
    _, _, s, frames, info = max(episodes, key=lambda e: e[:3])
    return s, frames, info


def save_gif(frames: list[np.ndarray], path: Path, size: int, every: int, fps: float, hold: int, max_frames: int) -> int:
    """Write the frames as a looping GIF of one palette, at most about ``max_frames`` of them (a long episode keeps
    every n-th step for a larger n, shown at the same speed); returns the file's size in bytes."""
    every = max(every, math.ceil((len(frames) - 1) / max_frames))
    kept = frames[::every]
    if len(frames) > 1 and (len(frames) - 1) % every:
        kept.append(frames[-1])
    images = [Image.fromarray(np.ascontiguousarray(f)).resize((size, size), Image.LANCZOS) for f in kept]
    # one palette for all frames, from a mosaic of a few of them (the world is the same in every frame)
    sample = images[:: max(1, len(images) // 8)]
    mosaic = Image.new("RGB", (size, size * len(sample)))
    for i, im in enumerate(sample):
        mosaic.paste(im, (0, size * i))
    palette = mosaic.quantize(colors=64, method=Image.Quantize.MEDIANCUT)
    quantized = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    durations = [round(1000 * every / fps)] * len(quantized)
    durations[-1] = round(1000 * every / fps) * hold  # rest on the last frame before looping
    path.parent.mkdir(parents=True, exist_ok=True)
    quantized[0].save(path, save_all=True, append_images=quantized[1:], duration=durations, loop=0, optimize=True, disposal=1)
    return path.stat().st_size


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ids", nargs="+", help="IDs to record (default: every registered ID)")
    p.add_argument("--missing", action="store_true", help="only the IDs that have no GIF yet")
    p.add_argument("--seed", type=int, default=1, help="first reset seed tried (default 1)")
    p.add_argument("--tries", type=int, default=8, help="seeds tried for a successful episode of --min-steps, 1-50 (default 8)")
    p.add_argument("--min-steps", type=int, default=60, help="least steps of the episode shown (default 60)")
    p.add_argument("--size", type=int, default=320, help="side of a frame in pixels, 64-1024 (default 320)")
    p.add_argument("--every", type=int, default=2, help="keep every n-th step, 1-10 (default 2)")
    p.add_argument("--fps", type=float, default=20.0, help="steps shown per second (default 20)")
    p.add_argument("--max-frames", type=int, default=80, help="most frames of a GIF, 10-500 (default 80)")
    p.add_argument("--spaces-only", action="store_true", help="only update the spaces in index.json (no GIF)")
    p.add_argument("--max-steps", type=int, default=500, help="longest episode recorded (default 500)")
    a = p.parse_args(argv)
    if not 64 <= a.size <= 1024:
        p.error(f"--size (current value: {a.size}) must be in [64, 1024]")
    if not 1 <= a.every <= 10:
        p.error(f"--every (current value: {a.every}) must be in [1, 10]")
    if not 1 <= a.tries <= 50:
        p.error(f"--tries (current value: {a.tries}) must be in [1, 50]")
    if not 10 <= a.max_frames <= 500:
        p.error(f"--max-frames (current value: {a.max_frames}) must be in [10, 500]")
    if not a.fps > 0:
        p.error(f"--fps (current value: {a.fps}) must be positive")
    ids = registered_ids()
    unknown = sorted(set(a.ids or ()) - set(ids))
    if unknown:
        p.error(f"--ids: {unknown} are not registered; registered IDs: {ids}")
    docs = ROOT / "docs"
    meta = load_meta(docs)
    todo = [i for i in (a.ids or ids) if not (a.missing and gif_path(docs, i).exists() and i in meta)]
    for env_id in todo:
        t0 = time.perf_counter()
        entry = dict(meta.get(env_id, {}), **describe_spaces(env_id))
        if not a.spaces_only:
            seed, frames, info = pick_episode(env_id, a.seed, a.tries, a.min_steps, a.max_steps)
            path = gif_path(docs, env_id)
            n = save_gif(frames, path, a.size, a.every, a.fps, hold=10, max_frames=a.max_frames)
            entry.update(seed=seed, steps=len(frames) - 1, success=bool(info.get("is_success")))
            print(f"{path.relative_to(ROOT)}: {entry['steps']} steps, success {entry['success']}, {n / 1000:.0f} KB, "
                  f"{time.perf_counter() - t0:.0f} s", flush=True)  # fmt: skip
        meta[env_id] = entry
        # every ID's entry in registration order, written after each so that an interrupted run keeps what it made
        ordered = {i: meta[i] for i in ids if i in meta}
        meta_path(docs).write_text(json.dumps(ordered, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
