"""Record rendered rollouts of a trained model, of the planner or of a random policy (GIF and MP4).

Each frame shows the world, the robot and its trail, the goal, the GJK witness segments
(closest-point pairs between the robot and its nearest obstacles, from
``info["witnesses"]`` or ``env.unwrapped.witnesses()``, or computed here with
:func:`polyworld.closest_points` when the environment gives neither) and a HUD: episode, step, reward and return, clearance (the GJK
distance to the nearest obstacle, ``info["min_clearance"]``) and success.

polyworld environments are drawn with :class:`polyworld.view.render.Renderer` directly, so the
HUD holds exactly these fields; other Gymnasium IDs are drawn with ``env.render()``
(``render_mode="rgb_array"``) and get the HUD as text drawn with Pillow.

Files (imageio): ``<output>.gif`` (Pillow) and ``<output>.mp4`` (imageio-ffmpeg, H.264).

Examples
--------
::

    python agents/record.py --model runs/demo --n-episodes 2
    python agents/record.py --policy planner --env-id polyworld/Navigate-v0 --output runs/planner
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import common
import evaluate
import numpy as np


@dataclass
class Args:
    """Record rendered rollouts (GIF and MP4) of a model, the planner or a random policy."""

    model: str | None = None
    """a run folder of train.py (or its model.zip); when given, the policy is 'model'"""
    policy: str | None = None
    """model, planner or random (default: model when --model is given, else planner)"""
    env_id: str | None = None
    """the environment ID (default: the model's, else polyworld/Navigate-v0)"""
    n_episodes: int = 1
    """episodes to record, one after the other in the same files"""
    seed: int = 10_000
    """episode i is reset with seed + i (evaluate.py's seeds: the same tasks)"""
    deterministic: bool = True
    """use the model's deterministic action"""
    env_kwargs: list[str] = field(default_factory=list)
    """keyword arguments of gym.make as key=value (default: the model's)"""
    reset_options: list[str] = field(default_factory=list)
    """options of env.reset as key=value, e.g. 'start=[1, 5, 0]'"""
    output: str | None = None
    """path of the files without extension (default: <run>/rollout, else runs/rollout_<policy>)"""
    formats: list[str] = field(default_factory=lambda: ["gif", "mp4"])
    """file formats to write: gif, mp4"""
    size: int = 400
    """frame width and height in pixels (a multiple of 16 keeps H.264 happy)"""
    fps: int = 20
    """frames per second of the files"""
    frame_skip: int = 1
    """keep every k-th step (the first and last frames are always kept)"""
    hold: int = 10
    """extra copies of each episode's last frame (a pause before the next episode)"""
    n_witnesses: int = 3
    """witness segments to draw (the nearest obstacles)"""
    tasks: str = "env"
    """env: the tasks reset(seed) draws; fresh: held-out planner tasks (as evaluate.py --tasks fresh)"""
    max_steps: int | None = None
    """stop an episode after this many steps (default: the environment's time limit)"""


def _placed_parts(world):
    """Convex parts of every obstacle and wall as vertex arrays (world frame), for the witness fallback."""
    parts = []
    for P in getattr(world, "all_obstacles", world.obstacles):
        for Q in P.convex_parts() if not P.is_convex else [P]:
            parts.append(Q)
    return parts


def witness_pairs(world, pose, k: int, parts=None) -> list[tuple[np.ndarray, np.ndarray]]:
    """The ``k`` nearest (point_on_robot, point_on_obstacle) GJK pairs of the robot at ``pose`` (world frame)."""
    import polyworld as pw

    parts = _placed_parts(world) if parts is None else parts
    robot_parts = world.robot.convex_parts() if not world.robot.is_convex else [world.robot]
    found = []
    for Q in parts:
        best = None
        for Rp in robot_parts:
            res = pw.closest_points(Rp, Q, pose)
            if best is None or res.distance < best.distance:
                best = res
        found.append((best.distance, np.asarray(best.point_a), np.asarray(best.point_b)))
    found.sort(key=lambda t: t[0])
    return [(a, b) for _, a, b in found[:k]]


def _hud_overlay(frame: np.ndarray, hud: dict) -> np.ndarray:
    """Draw ``hud`` as text lines in the top-left corner of an RGB frame (Pillow)."""
    from PIL import Image, ImageDraw

    img = Image.fromarray(frame)
    d = ImageDraw.Draw(img)
    text = "\n".join(f"{k}: {v}" for k, v in hud.items())
    box = d.multiline_textbbox((6, 6), text)
    d.rectangle((box[0] - 3, box[1] - 3, box[2] + 3, box[3] + 3), fill=(255, 255, 255))
    d.multiline_text((6, 6), text, fill=(20, 20, 24))
    return np.asarray(img)


def _fit(frame: np.ndarray, size: int) -> np.ndarray:
    """Scale an RGB frame so that its larger side is ``size`` pixels (Pillow)."""
    from PIL import Image

    h, w = frame.shape[:2]
    k = size / max(h, w)
    if k == 1.0:
        return frame
    return np.asarray(Image.fromarray(frame).resize((max(1, round(w * k)), max(1, round(h * k))), Image.BILINEAR))


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.3f}"
    return str(v)


def record(
    env_id: str,
    policy: str,
    output: str | Path,
    model_path=None,
    n_episodes: int = 1,
    seed: int = 10_000,
    env_kwargs: dict | None = None,
    reset_options: dict | None = None,
    formats=("gif", "mp4"),
    size: int = 400,
    fps: int = 20,
    frame_skip: int = 1,
    hold: int = 10,
    n_witnesses: int = 3,
    deterministic: bool = True,
    max_steps: int | None = None,
    tasks: str = "env",
) -> dict:
    """Roll out ``policy`` for ``n_episodes`` and write ``output.<fmt>`` files; return a summary dict."""
    import imageio.v2 as imageio

    if tasks not in evaluate.TASKS:
        raise ValueError(f"tasks (current value: {tasks!r}) must be one of {list(evaluate.TASKS)}")
    for f in formats:
        if f not in ("gif", "mp4"):
            raise ValueError(f"format (current value: {f!r}) must be 'gif' or 'mp4'")
    if frame_skip < 1:
        raise ValueError(f"frame_skip (current value: {frame_skip!r}) must be at least 1")
    model = vecnorm = None
    if policy == "model":
        model, vecnorm, _ = common.load_model(model_path, env_id)
    env = common.make_env(env_id, seed=seed, env_kwargs=env_kwargs, render_mode="rgb_array")
    act = evaluate.make_policy(policy, env, model, vecnorm, deterministic)
    base = env.unwrapped
    world = getattr(base, "world", None)
    renderer = parts = None
    if world is not None:
        from polyworld.view.render import Renderer

        renderer = Renderer(world, size=(size, size), render_mode="rgb_array")

    frames, episodes = [], []
    for ep in range(n_episodes):
        options = dict(reset_options or {})
        if tasks == "fresh":
            options.update(evaluate.fresh_task(env, seed + ep))
        obs, info = env.reset(seed=seed + ep, options=options or None)
        if hasattr(act, "reset"):
            act.reset()
        trail = [np.asarray(base.pose, float)[:2].copy()] if world is not None else []
        ret, step, reward, done = 0.0, 0, 0.0, False
        while True:
            if step % frame_skip == 0 or done:
                hud = {"episode": ep, "step": step, "reward": _fmt(reward), "return": _fmt(ret),
                       "clearance": _fmt(info.get("min_clearance")), "success": _fmt(info.get("is_success"))}
                if renderer is not None:
                    pose = np.asarray(base.pose, float)
                    if info.get("witnesses") is not None:
                        wit = list(info["witnesses"])[:n_witnesses]
                    elif hasattr(base, "witnesses"):  # NavigateEnv: the pairs of its last GJK queries
                        wit = list(base.witnesses())[:n_witnesses]
                    else:
                        parts = _placed_parts(world) if parts is None else parts
                        wit = witness_pairs(world, pose, n_witnesses, parts)
                    frame = renderer.draw(pose, goal=np.asarray(base.goal, float), trail=np.array(trail),
                                          witnesses=wit, hud=hud)
                else:
                    frame = _hud_overlay(_fit(np.asarray(env.render()), size), hud)
                frames.append(np.asarray(frame, dtype=np.uint8))
            if done:
                frames.extend([frames[-1]] * hold)
                break
            obs, reward, terminated, truncated, info = env.step(act(obs))
            ret += float(reward)
            step += 1
            done = terminated or truncated or (max_steps is not None and step >= max_steps)
            if world is not None:
                trail.append(np.asarray(base.pose, float)[:2].copy())
        episodes.append({"seed": seed + ep, "return": ret, "length": step,
                         "success": None if info.get("is_success") is None else bool(info["is_success"])})
    env.close()
    if renderer is not None:
        renderer.close()

    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    files = {}
    for f in formats:
        path = output.with_suffix("." + f)
        with common.atomic_path(path) as tmp:  # the temporary name keeps the suffix that picks the format
            if f == "gif":
                imageio.mimsave(tmp, frames, duration=1000.0 / fps, loop=0)
            else:  # H.264 wants sides divisible by 16: pad with the edge colour
                h, w = frames[0].shape[:2]
                pad = ((0, -h % 16), (0, -w % 16), (0, 0))
                video = [np.pad(f_, pad, mode="edge") for f_ in frames] if any(p[1] for p in pad) else frames
                imageio.mimsave(tmp, video, fps=fps, codec="libx264", quality=7, macro_block_size=16)
        files[f] = str(path)
    first = output.parent / (output.name + "_frame.png")
    with common.atomic_path(first) as tmp:
        imageio.imwrite(tmp, frames[len(frames) // 2])
    files["png"] = str(first)
    return {"env_id": env_id, "policy": policy, "frames": len(frames), "episodes": episodes, "files": files}


def main(argv=None) -> dict:
    args = common.parse_args(Args, argv)
    run_args = {}
    if args.model is not None:
        run_dir, run_args = common.resolve_run(args.model)
    policy = args.policy or ("model" if args.model else "planner")
    if policy not in evaluate.POLICIES:
        raise ValueError(f"policy (current value: {policy!r}) must be one of {list(evaluate.POLICIES)}")
    env_id = args.env_id or run_args.get("env_id") or "polyworld/Navigate-v0"
    env_kwargs = dict(run_args.get("env_kwargs_resolved") or {})
    env_kwargs.update(common.parse_kv(args.env_kwargs, "--env-kwargs"))
    if args.output:
        output = Path(args.output)
    elif args.model:
        output = run_dir / "rollout"
    else:
        output = common.RUNS_ROOT / f"rollout_{policy}_{common.slug(env_id)}"
    out = record(env_id, policy, output, args.model, args.n_episodes, args.seed, env_kwargs,
                 common.parse_kv(args.reset_options, "--reset-options"), args.formats, args.size, args.fps,
                 args.frame_skip, args.hold, args.n_witnesses, args.deterministic, args.max_steps, args.tasks)
    print(json.dumps(common.to_jsonable(out["episodes"])))
    for f, p in out["files"].items():
        print(f"saved {f}: {p}")
    return out


if __name__ == "__main__":
    main()
