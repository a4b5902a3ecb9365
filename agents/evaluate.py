"""Evaluate a trained model, the planner as a scripted expert, and a random policy.

Over ``--n-episodes`` episodes (episode ``i`` is reset with seed ``seed + i``, the same
tasks for every policy) it measures:

- ``success_rate``: fraction of episodes ending with ``info["is_success"]``;
- ``mean_return`` (and its standard deviation) and ``mean_length`` in steps;
- ``collision_rate``: fraction of episodes with at least one step where
  ``info["collided"]``; ``mean_collisions``: collided steps per episode;
- ``spl``: success weighted by path length (Anderson et al., "On Evaluation of Embodied
  Navigation Agents", 2018, arXiv:1807.06757),
  ``SPL = (1/N) sum_i S_i * l_i / max(p_i, l_i)``, with ``S_i`` the success, ``l_i`` the
  planner's shortest path length (``info["shortest_path_length"]`` at reset, or, for
  polyworld's drawn tasks, which carry none, ``env.unwrapped.shortest_path_length()``,
  which plans it; planned for the ID's dynamics, so on the unicycle IDs the length of a
  plan of rotations in place and drives along the heading) and ``p_i`` the xy path length
  the agent drove (``info["path_length"]`` at the episode's end, or summed from
  ``env.unwrapped.pose`` if the env gives none).

The policies: ``model`` (a run folder of ``train.py``, with its VecNormalize statistics;
deterministic actions unless ``--no-deterministic``), ``planner`` (polyworld's planner
followed by ``env.unwrapped.expert_action()``), ``random`` (``action_space.sample()``) and
``waypoint`` (on maze and rooms levels with ``observe_waypoint=True``, holonomic and
continuous: full speed toward the observed next door, no turning; the route followed
blindly, a baseline for what the policy must add).
Tasks: ``--tasks env`` (default) resets episode ``i`` with ``seed + i``; polyworld's
environments then draw a fresh task from their own distribution (:mod:`polyworld.sim.tasks`;
``--env-kwargs task_set=benchmark`` gives the fixed benchmark set instead). ``--tasks
fresh`` passes a held-out task drawn by the planner from ``default_rng(seed + i)`` as the
reset options (:func:`fresh_task`): another generator than the env's (uniform continuous
poses, :meth:`polyworld.sim.planning.Planner.sample_task`), so a model that fitted the env's
draws would show it. A model is evaluated with its run's task ``env_kwargs`` (not its
``train_env_kwargs``). It prints a table and writes JSON (default: ``<run>/eval.json``).
``--plot FILE`` also draws the first policy's paths over the world as a PNG grid
(:func:`plot_paths`: up to ``--plot-episodes`` panels, failures first), to see where a
policy fails.

Examples
--------
::

    python agents/evaluate.py --model runs/demo --n-episodes 100 --tasks fresh
    python agents/evaluate.py --env-id polyworld/Navigate-v0 --policies planner random
    python agents/evaluate.py --model runs/demo --tasks fresh --plot runs/demo/paths.png
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import common
import numpy as np

POLICIES = ("model", "planner", "random", "waypoint")


@dataclass
class Args:
    """Evaluate a trained model, the planner (scripted expert) and a random policy over seeded episodes."""

    model: str | None = None
    """a run folder of train.py (or its model.zip); needed for the 'model' policy"""
    env_id: str | None = None
    """the environment ID (default: the model's, else polyworld/Navigate-v0)"""
    policies: list[str] = field(default_factory=list)
    """policies to evaluate among model, planner, random (default: model (when --model is given), planner, random)"""
    n_episodes: int = 100
    """episodes per policy"""
    seed: int = 10_000
    """episode i is reset with seed + i (far from training seeds, the same tasks for every policy)"""
    deterministic: bool = True
    """use the model's deterministic (mean / greedy) action"""
    algo: str | None = None
    """the model's algorithm (default: read from the run's args.json)"""
    env_kwargs: list[str] = field(default_factory=list)
    """keyword arguments of gym.make as key=value (default: the model's), e.g. world=my_world.json"""
    reset_options: list[str] = field(default_factory=list)
    """options of env.reset as key=value, e.g. 'start=[1, 5, 0]' 'goal=[9, 5, 0]'"""
    tasks: str = "env"
    """env: the tasks reset(seed) draws (polyworld: a fresh task from the env's own distribution); fresh: held-out
    tasks drawn by the planner (planner.sample_task with seed + i) and passed as reset options"""
    output: str | None = None
    """JSON file to write (default: <run>/eval.json, else runs/eval_<env>.json)"""
    plot: str | None = None
    """PNG file to draw the first policy's paths in (failures first); none by default"""
    plot_episodes: int = 8
    """panels of --plot"""


def make_policy(name: str, env, model=None, vecnorm=None, deterministic: bool = True):
    """Return ``act(obs) -> action`` of the policy ``name`` acting in ``env``.

    Call ``act.reset()``, where it exists (a recurrent model's), at every episode's start.
    """
    if name == "model":
        if model is None:
            raise ValueError("policy 'model' needs --model (a run folder of train.py)")

        import gymnasium as gym

        discrete = isinstance(env.action_space, gym.spaces.Discrete)
        # a recurrent policy (ppo_lstm) carries its LSTM state through the episode: act.reset() clears it
        recurrent = hasattr(model.policy, "lstm_actor")
        memory = {"state": None, "start": np.ones(1, dtype=bool)}

        def act(obs):
            o = vecnorm.normalize_obs(obs) if vecnorm is not None else obs
            if recurrent:
                action, memory["state"] = model.predict(o, state=memory["state"], episode_start=memory["start"],
                                                        deterministic=deterministic)  # fmt: skip
                memory["start"][:] = False
            else:
                action, _ = model.predict(o, deterministic=deterministic)
            return int(action) if discrete else action  # predict gives a 0-d array for Discrete

        def reset():
            memory["state"] = None
            memory["start"][:] = True

        act.reset = reset

    elif name == "planner":
        if not hasattr(env.unwrapped, "expert_action"):
            raise ValueError(f"policy 'planner' needs an environment with expert_action(); {env.spec.id if env.spec else env!r} has none")

        def act(obs):
            return env.unwrapped.expert_action()

    elif name == "random":

        def act(obs):
            return env.action_space.sample()

    elif name == "waypoint":
        u = env.unwrapped
        if not getattr(u, "observe_waypoint", False) or getattr(u, "dynamics", None) != "holonomic" or getattr(
            u, "action_type", None
        ) != "continuous":
            raise ValueError(
                f"policy 'waypoint' needs a level environment with observe_waypoint=True, holonomic dynamics and "
                f"continuous actions; {env.spec.id if env.spec else env!r} has observe_waypoint="
                f"{getattr(u, 'observe_waypoint', False)!r}, dynamics={getattr(u, 'dynamics', None)!r}"
            )

        def act(obs):
            v = obs["vector"] if isinstance(obs, dict) else obs
            return np.array([v[-3], v[-2], 0.0], dtype=np.float32)  # the waypoint's unit direction, robot frame

    else:
        raise ValueError(f"policy (current value: {name!r}) must be one of {list(POLICIES)}")
    return act


def _xy(env):
    pose = getattr(env.unwrapped, "pose", None)
    return None if pose is None else np.asarray(pose, dtype=float)[:2].copy()


TASKS = ("env", "fresh")


def fresh_task(env, seed: int) -> dict:
    """A held-out task for episode ``seed``: ``{"start", "goal"}`` drawn by the environment's planner.

    polyworld's environments draw ``reset(seed)`` tasks with their own in-kernel
    sampler (:mod:`polyworld.sim.tasks`), the distribution training sees. This draws tasks
    with another generator, :meth:`polyworld.sim.planning.Planner.sample_task`
    (collision-free, connected, as far apart as the environment asks), from
    ``default_rng(seed)``.  An environment with moving obstacles takes the first task whose
    start is clear of them (its ``start_is_clear``).
    """
    base = env.unwrapped
    if not hasattr(base, "planner"):
        raise ValueError(f"tasks='fresh' needs an environment with a planner; {env.spec.id if env.spec else env!r} has none")
    rng = np.random.default_rng(seed)
    kw = {"min_distance": base.min_goal_distance}
    if getattr(base, "max_goal_distance", None) is not None:
        kw["max_distance"] = base.max_goal_distance
    start, goal, _ = base.planner.sample_task(rng, **kw)
    clear = getattr(base, "start_is_clear", None)  # moving obstacles (NavigateDynamic-v0): the planner sees none
    tries = 1
    while clear is not None and not clear(start):
        if tries == 1000:
            raise ValueError(f"no start clear of the moving obstacles in {tries} planner tasks (seed {seed})")
        start, goal, _ = base.planner.sample_task(rng, **kw)
        tries += 1
    return {"start": np.asarray(start, dtype=float), "goal": np.asarray(goal, dtype=float)}


def run_episode(env, act, seed: int, options: dict | None = None, trace: dict | None = None) -> dict:
    """Run one episode and return its record (return, length, success, collisions, SPL terms).

    ``trace``, a dict, receives the episode's ``"goal"``, its ``"world"`` (``env.unwrapped.world``
    at the reset: a level environment's changes every episode) and its ``"poses"``, an array
    of the robot's pose (``env.unwrapped.pose``) at the reset and after every step.
    """
    obs, info = env.reset(seed=seed, options=options or None)
    if hasattr(act, "reset"):
        act.reset()
    poses = None
    if trace is not None:
        trace["goal"] = np.asarray(env.unwrapped.goal, dtype=float).copy()
        trace["world"] = env.unwrapped.world
        poses = [np.asarray(env.unwrapped.pose, dtype=float).copy()]
    ell = info.get("shortest_path_length")
    if ell is None and hasattr(env.unwrapped, "shortest_path_length"):
        ell = env.unwrapped.shortest_path_length()  # polyworld's drawn tasks: planned on demand
    xy = _xy(env)
    driven = 0.0
    ret, steps, collisions = 0.0, 0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(act(obs))
        if poses is not None:
            poses.append(np.asarray(env.unwrapped.pose, dtype=float).copy())
        ret += float(reward)
        steps += 1
        collisions += int(bool(info.get("collided", False)))
        nxt = _xy(env)
        if xy is not None and nxt is not None:
            driven += float(np.hypot(*(nxt - xy)))
            xy = nxt
        if terminated or truncated:
            break
    if poses is not None:
        trace["poses"] = np.array(poses)
    success = None if info.get("is_success") is None else bool(info["is_success"])  # None: the env gives none
    path = float(info["path_length"]) if "path_length" in info else (driven if xy is not None else None)
    spl = None
    if ell is not None and path is not None and math.isfinite(float(ell)):
        ell = float(ell)
        spl = float(bool(success)) * ell / max(path, ell) if max(path, ell) > 0 else float(bool(success))
    return {
        "seed": seed,
        "return": ret,
        "length": steps,
        "success": success,
        "collisions": collisions,
        "collided": collisions > 0,
        "path_length": path,
        "shortest_path_length": None if ell is None else float(ell),
        "spl": spl,
        "min_clearance": None if info.get("min_clearance") is None else float(info["min_clearance"]),
    }


def summarize(records: list[dict]) -> dict:
    """Aggregate episode records into the table's metrics."""
    r = np.array([e["return"] for e in records], dtype=float)
    spl = [e["spl"] for e in records if e["spl"] is not None]
    succ = [e["success"] for e in records if e["success"] is not None]
    return {
        "n_episodes": len(records),
        "success_rate": float(np.mean(succ)) if len(succ) == len(records) else None,
        "mean_return": float(r.mean()),
        "std_return": float(r.std()),
        "mean_length": float(np.mean([e["length"] for e in records])),
        "collision_rate": float(np.mean([e["collided"] for e in records])),
        "mean_collisions": float(np.mean([e["collisions"] for e in records])),
        "spl": float(np.mean(spl)) if len(spl) == len(records) else None,
    }


def evaluate(
    env_id: str,
    policies,
    n_episodes: int = 100,
    seed: int = 10_000,
    model_path=None,
    algo: str | None = None,
    env_kwargs: dict | None = None,
    reset_options: dict | None = None,
    deterministic: bool = True,
    tasks: str = "env",
    traces: dict | None = None,
) -> dict:
    """Evaluate each policy on the same ``n_episodes`` seeded tasks; return the JSON-ready result.

    ``tasks="env"`` resets with ``seed + i`` (and ``reset_options``); ``tasks="fresh"``
    also passes a held-out task of :func:`fresh_task` as the reset options.  ``traces``,
    a dict, receives per policy the list of the episodes' traces (:func:`run_episode`).
    """
    if tasks not in TASKS:
        raise ValueError(f"tasks (current value: {tasks!r}) must be one of {list(TASKS)}")
    if n_episodes < 1:
        raise ValueError(f"n_episodes (current value: {n_episodes!r}) must be at least 1")
    if seed < 0:
        raise ValueError(f"seed (current value: {seed!r}) must be at least 0 (episode i is reset with seed + i)")
    if not policies:
        raise ValueError(f"policies (current value: {list(policies)!r}) must name at least one of {list(POLICIES)}")
    for p in policies:
        if p not in POLICIES:
            raise ValueError(f"policy (current value: {p!r}) must be one of {list(POLICIES)}")
    model = vecnorm = None
    if "model" in policies:
        model, vecnorm, _ = common.load_model(model_path, env_id, algo)
    out = {"env_id": env_id, "n_episodes": n_episodes, "seed": seed, "model": None if model_path is None else str(model_path),
           "env_kwargs": env_kwargs or {}, "reset_options": reset_options or {}, "tasks": tasks,
           "policies": {}, "episodes": {}}
    for name in policies:
        env = common.make_env(env_id, seed=seed, env_kwargs=env_kwargs)
        if traces is not None and not all(hasattr(env.unwrapped, a) for a in ("pose", "goal", "world")):
            env.close()
            raise ValueError(f"traces (--plot) need an environment with a pose, a goal and a world (polyworld's); {env_id!r} has none")
        act = make_policy(name, env, model, vecnorm, deterministic)
        t0 = time.perf_counter()
        if tasks == "fresh":
            options = [{**(reset_options or {}), **fresh_task(env, seed + i)} for i in range(n_episodes)]
        else:
            options = [reset_options] * n_episodes
        paths = [{} for _ in range(n_episodes)] if traces is not None else [None] * n_episodes
        records = [run_episode(env, act, seed + i, options[i], paths[i]) for i in range(n_episodes)]
        if traces is not None:
            traces[name] = paths
        env.close()
        summary = summarize(records)
        summary["wall_time_s"] = round(time.perf_counter() - t0, 2)
        out["policies"][name] = summary
        out["episodes"][name] = records
    return common.to_jsonable(out)


def plot_paths(env_id: str, env_kwargs: dict | None, records: list[dict], traces: list[dict], path, n_panels: int = 8,
               title: str = ""):  # fmt: skip
    """Draw episodes' paths (their ``traces`` of :func:`run_episode`) over the world, one panel each, failures first.

    Saves a PNG at ``path`` and returns the figure.

    A panel shows the episode's world (its trace's ``"world"``; else the environment's), the
    path of the robot's reference point (red when the episode failed, blue when it
    succeeded), the robot's footprint at the start (green) and at the end (the path's
    colour) and the goal position (a star).
    """
    if n_panels < 1:
        raise ValueError(f"n_panels (current value: {n_panels!r}) must be at least 1")
    if len(records) != len(traces):
        raise ValueError(f"records ({len(records)}) and traces ({len(traces)}) must have the same length")
    from polyworld.view.plot import _draw_polygon_2d, _new_figure

    env = common.make_env(env_id, env_kwargs=env_kwargs)
    default = env.unwrapped.world
    env.close()
    order = sorted(range(len(records)), key=lambda i: (bool(records[i]["success"]), i))[:n_panels]
    cols = min(4, len(order))
    rows = -(-len(order) // cols)
    x0, y0, x1, y1 = default.bounds
    fig = _new_figure((3.2 * cols, 3.2 * rows * (y1 - y0) / max(x1 - x0, 1e-9) + 0.4))
    for n, i in enumerate(order):
        ax = fig.add_subplot(rows, cols, n + 1)
        world = traces[i].get("world", default)
        robot = world.robot
        x0, y0, x1, y1 = world.bounds
        for P in world.all_obstacles:
            _draw_polygon_2d(ax, P, facecolor="0.55", edgecolor="0.3", lw=0.5)
        e, q, goal = records[i], traces[i]["poses"], traces[i]["goal"]
        col = "tab:blue" if e["success"] else "tab:red"
        _draw_polygon_2d(ax, robot.transformed(q[0]), facecolor="tab:green", edgecolor="k", lw=0.5, alpha=0.8)
        _draw_polygon_2d(ax, robot.transformed(q[-1]), facecolor=col, edgecolor="k", lw=0.5, alpha=0.8)
        ax.plot(goal[0], goal[1], "*", color="k", ms=9)
        ax.plot(q[:, 0], q[:, 1], "-", color=col, lw=0.8)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        outcome = "success" if e["success"] else ("collided" if e["collided"] else "failed")
        ax.set_title(f"seed {e['seed']}: {outcome}, {e['length']} steps", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with common.atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    return fig


def format_table(result: dict) -> str:
    """The result as a Markdown table, one row per policy."""
    cols = [("success_rate", "success", "{:.2f}"), ("mean_return", "return", "{:.2f}"), ("std_return", "± std", "{:.2f}"),
            ("mean_length", "steps", "{:.1f}"), ("collision_rate", "collided", "{:.2f}"), ("spl", "SPL", "{:.3f}"),
            ("wall_time_s", "time (s)", "{:.1f}")]
    lines = [f"{result['env_id']}: {result['n_episodes']} episodes, seeds {result['seed']}..{result['seed'] + result['n_episodes'] - 1}"
             + (", held-out tasks" if result.get("tasks") == "fresh" else ""),
             "| policy | " + " | ".join(c[1] for c in cols) + " |",
             "|---" * (len(cols) + 1) + "|"]
    for name, s in result["policies"].items():
        cells = ["n/a" if s.get(k) is None else fmt.format(s[k]) for k, _, fmt in cols]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> dict:
    args = common.parse_args(Args, argv)
    # checked before a model loads or an env is made
    for name, low in (("n_episodes", 1), ("seed", 0), ("plot_episodes", 1)):
        if getattr(args, name) < low:
            raise ValueError(f"{name} (current value: {getattr(args, name)!r}) must be at least {low}")
    if args.tasks not in TASKS:
        raise ValueError(f"tasks (current value: {args.tasks!r}) must be one of {list(TASKS)}")
    run_args = {}
    if args.model is not None:
        _, run_args = common.resolve_run(args.model)
    env_id = args.env_id or run_args.get("env_id") or "polyworld/Navigate-v0"
    env_kwargs = dict(run_args.get("env_kwargs_resolved") or {})
    env_kwargs.update(common.parse_kv(args.env_kwargs, "--env-kwargs"))
    policies = args.policies or ((["model"] if args.model else []) + ["planner", "random"])
    traces = {} if args.plot else None
    result = evaluate(env_id, policies, args.n_episodes, args.seed, args.model, args.algo, env_kwargs,
                      common.parse_kv(args.reset_options, "--reset-options"), args.deterministic, args.tasks, traces)
    if args.output:
        path = Path(args.output)
    elif args.model:
        path = common.resolve_run(args.model)[0] / "eval.json"
    else:
        path = common.RUNS_ROOT / f"eval_{common.slug(env_id)}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    common.atomic_write_text(path, json.dumps(result, indent=2) + "\n")
    print(format_table(result))
    print(f"saved: {path}")
    if args.plot:
        name = policies[0]
        plot_paths(env_id, env_kwargs, result["episodes"][name], traces[name], args.plot, args.plot_episodes,
                   title=f"{env_id}, {name}" + (f" ({args.model})" if name == "model" else ""))  # fmt: skip
        print(f"saved: {args.plot}")
    return result


if __name__ == "__main__":
    main()
