"""Shared-parameter PPO on N multi-robot worlds of K robots (polyworld.multi.vector_env), against a per-robot planner and random actions.

Every robot of every environment is one slot of an SB3 ``VecEnv``
(:class:`polyworld.envs.multi_vector.SB3MultiVecEnv` over ``polyworld.multi.vector_env``:
N K slots, one kernel call per step for all robots): one policy drives all robots
(parameter sharing), each from its own observation.  A robot whose episode ended while
the others of its environment go on is parked and its slot masked
(``stepped`` False): :class:`polyworld.envs.multi_vector.MaskedPPO`, SB3's PPO with a
rollout buffer that leaves those steps out of the loss, trains on real transitions only
(no ghost episodes).  Training is a plain ``model.learn(total_timesteps, callback=...)``,
so any SB3 callback (a checkpoint, an evaluation) plugs in through :func:`train`.

Then it evaluates on the task (robot success rate: the fraction of robots that reach
their goal before the time limit) three policies on ``polyworld.multi.parallel_env``:
the trained one (deterministic), a planner per robot (:class:`polyworld.sim.planning.Planner`
in the static world, ignoring the other robots, its path followed at full speed) and
uniform random actions.  With drawn tasks (``--task None``) every evaluation task is
checked first: each robot's goal must be reachable by the planner from its start, else
the task is skipped and the next seed drawn (``results.json`` counts both).  The run
folder gets ``model.zip``, ``args.json``, ``command.txt``, ``results.json``.

Examples
--------
::

    python agents/multi_train.py                                # 4-robot swap, about 10 s of training
    python agents/multi_train.py --num-robots 8 --task None --world cluttered --total-timesteps 3000000
    python agents/multi_train.py --total-timesteps 4096 --num-envs 4 --eval-episodes 2   # smoke run
"""

from __future__ import annotations

import json
import math
import shlex
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import tyro

import polyworld.multi
from polyworld._io import atomic_path, atomic_write_text


@dataclass
class Args:
    """Train shared-parameter PPO on polyworld.multi.parallel_env and compare it with a planner and random actions."""

    num_robots: int = 4
    """K, robots per environment"""
    task: str | None = "swap"
    """the preset task (swap: robots on a circle, goals diametrically opposite), or None for drawn tasks"""
    world: str = "empty"
    """the world layout (the swap preset uses the empty world)"""
    num_envs: int = 128
    """N, environments of the vector env; the VecEnv has num_envs * num_robots slots"""
    total_timesteps: int = 300_000
    """slot-steps to train for (N K per step, parked slots included)"""
    max_steps: int = 200
    """steps per episode before truncation"""
    seed: int = 0
    """seed of PPO and of the environments (environment i is seeded seed + i)"""
    n_steps: int = 32
    """PPO rollout length per slot"""
    batch_size: int = 4096
    learning_rate: float = 1e-3
    n_epochs: int = 3
    gamma: float = 0.99
    ent_coef: float = 0.0
    eval_episodes: int = 20
    """episodes of each evaluated policy"""
    eval_jitter: float = 0.2
    """the swap preset is deterministic: it is also evaluated with its starts perturbed by up to this much in x and y
    (and 1.5 times it in heading, radians)"""
    run_dir: str | None = None
    """folder of this run (default: runs/multi_ppo_<task>_k<K>_s<seed>_<time>)"""
    torch_threads: int = 1
    """torch CPU threads (1: the machine is shared)"""
    frame_step: int = 35
    """save the frame (render_mode="rgb_array") of this step of one deterministic episode as frame_step<N>.png (0: none)"""
    checkpoint_freq: int | None = None
    """save a checkpoint (agents/checkpoint.py) every this many slot-steps (default: a tenth of total_timesteps; 0: none)"""
    resume: str | None = None
    """continue the killed run in this folder from its last checkpoint, with the arguments it was started with"""


#: Arguments that a resumed run may change: where it runs and what it prints, not what it trains.
RESUME_FREE = ("resume", "run_dir", "torch_threads")


def make_vec_env(args: Args):
    """The SB3 VecEnv of ``args``: :class:`polyworld.envs.multi_vector.SB3MultiVecEnv` over ``vector_env`` (N K slots)."""
    from polyworld.envs.multi_vector import SB3MultiVecEnv

    venv = polyworld.multi.vector_env(num_envs=args.num_envs, num_robots=args.num_robots, world=args.world, task=args.task,
                                      max_steps=args.max_steps)  # fmt: skip
    vec = SB3MultiVecEnv(venv)
    vec.seed(args.seed)
    return vec


def make_model(args: Args, vec):
    """MaskedPPO (SB3's PPO that trains on real transitions only) on ``vec`` with the arguments' hyperparameters."""
    from polyworld.envs.multi_vector import MaskedPPO

    return MaskedPPO("MlpPolicy", vec, n_steps=args.n_steps, batch_size=args.batch_size, learning_rate=args.learning_rate,
                     n_epochs=args.n_epochs, gamma=args.gamma, ent_coef=args.ent_coef, seed=args.seed, device="cpu",
                     verbose=0)  # fmt: skip


def checkpoint_freq(args: Args) -> int:
    """Slot-steps between checkpoints: ``args.checkpoint_freq``, by default a tenth of the run (0: none)."""
    if args.checkpoint_freq is None:
        return max(1, args.total_timesteps // 10)
    return args.checkpoint_freq


def train(args: Args, callback=None, run: Path | None = None):
    """Make the VecEnv and the model and train to ``args.total_timesteps`` (``model.learn`` with ``callback``).

    With ``run``, checkpoints go to ``run/checkpoints`` every :func:`checkpoint_freq` slot-steps,
    and ``args.resume`` continues from the last one there (the VecEnv reseeded with ``seed +
    steps``, so that it does not replay the first episodes).  Returns ``(model, wall seconds, CPU
    seconds of the process)`` of the training (the CPU time is the figure to compare on a
    shared machine).
    """
    import checkpoint

    from polyworld.envs.multi_vector import MaskedPPO

    vec = make_vec_env(args)
    ckpt = checkpoint.latest_checkpoint(run) if run is not None and args.resume else None
    if ckpt is not None:
        vec.seed(args.seed + ckpt.timesteps)
        model = checkpoint.load_checkpoint(ckpt, MaskedPPO, vec)
        print(f"resuming {run} from its checkpoint at {ckpt.timesteps} steps", flush=True)
    else:
        model = make_model(args, vec)
    callbacks = [] if callback is None else [callback]
    freq = checkpoint_freq(args)
    if run is not None and freq > 0:
        callbacks.append(checkpoint.CheckpointCallback(run, freq))
    t0, c0 = time.perf_counter(), time.process_time()
    checkpoint.continue_learning(model, args.total_timesteps, callback=callbacks)
    return model, time.perf_counter() - t0, time.process_time() - c0


# ------------------------------------------------------------------------ policies to evaluate
#: Goal headings the reachability check tries, after the start's own heading (the task's goals are points).
GOAL_HEADINGS = (0.0, 0.5 * math.pi, math.pi, -0.5 * math.pi)


def plan_robots(env, planner) -> list:
    """Each robot's planned path from its start to its goal in the static world (the others ignored), or None.

    The goal pose takes the start's heading, else the first of :data:`GOAL_HEADINGS` that
    the planner reaches: a robot's goal is reachable when one of these plans succeeds.
    """
    paths = []
    for k in range(env.num_robots):
        q, g = env.poses[k], env.goals[k]
        path = None
        for th in (q[2], *GOAL_HEADINGS):
            res = planner.plan(q, (g[0], g[1], th))
            if res.success:
                path = res.poses
                break
        paths.append(path)
    return paths


def planner_policy(env, planner):
    """A per-robot planner: each robot's certified path in the static world (ignoring the others), followed at full speed."""
    paths, nxt = {}, {}

    def begin(planned):
        paths.clear()
        nxt.clear()
        for k, a in enumerate(env.possible_agents):
            g = env.goals[k]
            P = planned[k]
            paths[a] = P if P is not None else np.array([[g[0], g[1], env.poses[k, 2]]])
            nxt[a] = 0

    def act(obs):
        out = {}
        for a in obs:
            k = env._index[a]
            q = env.poses[k]
            P = paths[a]
            while nxt[a] < len(P) - 1 and math.hypot(*(P[nxt[a], :2] - q[:2])) < 0.05:
                nxt[a] += 1
            w = P[nxt[a]]
            dx, dy = w[0] - q[0], w[1] - q[1]
            c, s = math.cos(q[2]), math.sin(q[2])
            v = np.array([c * dx + s * dy, -s * dx + c * dy]) / (env.max_speed * env.dt)
            v = v / max(1.0, float(np.abs(v).max()))
            dth = math.atan2(math.sin(w[2] - q[2]), math.cos(w[2] - q[2])) / (env.max_turn_rate * env.dt)
            out[a] = np.array([v[0], v[1], max(-1.0, min(1.0, dth))], dtype=np.float32)
        return out

    return begin, act


def evaluate(env, policy: str, episodes: int, seed: int, model=None, jitter: float = 0.0, planner=None,
             reachable: bool = False) -> dict:  # fmt: skip
    """Robot success rate, collision rate (robots that collided at least once) and mean return of ``policy``.

    ``jitter`` > 0 (the swap task): each episode's starts are the preset's plus uniform
    noise of up to ``jitter`` in x and y and ``1.5 jitter`` in heading (goals unchanged).
    ``reachable``: a task (reset with the next seed) is used only when every robot's goal
    is reachable by ``planner`` (:func:`plan_robots`); ``tasks_drawn`` counts all drawn.
    Episode ``e`` of every policy meets the same task (the same seeds are drawn in turn).
    """
    from polyworld.sim.planning import Planner

    if planner is None and (policy == "planner" or reachable):
        planner = Planner(env.world, resolution=0.2, n_theta=8)
    rng = np.random.default_rng(seed)
    jrng = np.random.default_rng(seed + 1)
    begin, plan_act = planner_policy(env, planner) if policy == "planner" else (None, None)
    succ = coll = n = 0
    ret = 0.0
    drawn = 0
    s = seed
    for _ in range(episodes):
        options = None
        if jitter > 0.0:
            starts, goals = env.swap_task()
            starts = starts + jrng.uniform(-1.0, 1.0, starts.shape) * np.array([jitter, jitter, 1.5 * jitter])
            options = {"starts": starts, "goals": goals}
        while True:
            obs, _ = env.reset(seed=s, options=options)
            s += 1
            drawn += 1
            planned = plan_robots(env, planner) if (reachable or begin) else None
            if not reachable or all(P is not None for P in planned):
                break
        if begin:
            begin(planned)
        done_ok = {a: False for a in env.possible_agents}
        hit = {a: False for a in env.possible_agents}
        while env.agents:
            if policy == "ppo":
                names = list(obs)
                A, _ = model.predict(np.stack([obs[a] for a in names]), deterministic=True)
                acts = dict(zip(names, A))
            elif policy == "planner":
                acts = plan_act(obs)
            else:
                acts = {a: rng.uniform(-1, 1, env.action_space(a).shape).astype(np.float32) for a in env.agents}
            obs, r, term, trunc, infos = env.step(acts)
            obs = {a: obs[a] for a in env.agents}  # the robots still running (ended ones report once)
            for a in r:
                ret += r[a]
                done_ok[a] |= bool(infos[a]["is_success"])
                hit[a] |= bool(infos[a]["collided"])
        succ += sum(done_ok.values())
        coll += sum(hit.values())
        n += len(done_ok)
    out = {"robot_success_rate": succ / n, "robot_collision_rate": coll / n, "mean_return_per_robot": ret / n,
           "robots": n, "episodes": episodes}  # fmt: skip
    if reachable:
        out["tasks_drawn"] = drawn
        out["tasks_unreachable"] = drawn - episodes
    return out


def save_frame(model, make, step: int, path) -> Path:
    """Run one deterministic episode of ``model`` (seed 0) and save its frame after ``step`` steps (or the last) as a PNG."""
    from polyworld.view.render import save_png

    env = make(render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    t = 0
    while env.agents and t < step:
        names = list(obs)
        A, _ = model.predict(np.stack([obs[a] for a in names]), deterministic=True)
        obs, *_ = env.step(dict(zip(names, A)))
        obs = {a: obs[a] for a in env.agents}
        t += 1
    return save_png(env.render(), path)


def main(args: Args, callback=None) -> dict:
    import checkpoint
    import torch

    from polyworld.sim.planning import Planner

    if args.checkpoint_freq is not None and (isinstance(args.checkpoint_freq, bool) or args.checkpoint_freq < 0):
        raise SystemExit(f"checkpoint_freq (current value: {args.checkpoint_freq!r}) must be an integer >= 0 (0: no checkpoints)")
    torch.set_num_threads(args.torch_threads)
    if args.resume:
        run = Path(args.resume)
        saved_file = run / "args.json"
        if not saved_file.is_file():
            raise SystemExit(f"resume (current value: {args.resume!r}) must be the folder of a multi_train run (no args.json there)")
        if checkpoint.latest_checkpoint(run) is None:
            raise SystemExit(f"resume (current value: {args.resume!r}): the run has no complete checkpoint to continue from")
        saved = {k: v for k, v in json.loads(saved_file.read_text()).items() if k not in RESUME_FREE}
        now = {k: v for k, v in asdict(args).items() if k not in RESUME_FREE}
        diff = checkpoint.differences(saved, now)
        if diff:
            raise SystemExit(f"resume: the run was started with other arguments ({'; '.join(diff)}); "
                             "resume with the same ones, or start a new run")
    else:
        name = f"multi_ppo_{args.task or args.world}_k{args.num_robots}_s{args.seed}_{time.strftime('%Y%m%d-%H%M%S')}"
        run = Path(args.run_dir or Path("runs") / name)
        run.mkdir(parents=True, exist_ok=True)
        atomic_write_text(run / "args.json", json.dumps(asdict(args), indent=2))
        atomic_write_text(run / "command.txt", shlex.join([sys.executable, *sys.argv]) + "\n")

    def make(**kw):
        return polyworld.multi.parallel_env(num_robots=args.num_robots, world=args.world, task=args.task,
                                            max_steps=args.max_steps, **kw)  # fmt: skip

    model, wall, cpu = train(args, callback=callback, run=run)
    with atomic_path(run / "model.zip") as tmp:
        model.save(tmp)
    env = make()
    planner = Planner(env.world, resolution=0.2, n_theta=8)
    reach = args.task is None  # drawn tasks: evaluate on those whose goals the planner reaches
    ev = dict(planner=planner, reachable=reach)
    results = {
        "task": args.task, "world": args.world, "num_robots": args.num_robots, "num_envs": args.num_envs,
        "total_timesteps": args.total_timesteps, "train_seconds": wall, "train_cpu_seconds": cpu,
        "train_robot_steps_per_second": args.total_timesteps / wall,
        "ppo": evaluate(env, "ppo", args.eval_episodes, 10_000, model, **ev),
        "planner": evaluate(env, "planner", args.eval_episodes, 10_000, **ev),
        "random": evaluate(env, "random", args.eval_episodes, 10_000, **ev),
    }  # fmt: skip
    if args.task == "swap" and args.eval_jitter > 0.0:
        j = args.eval_jitter
        results["eval_jitter"] = j
        results["ppo_jittered"] = evaluate(env, "ppo", args.eval_episodes, 20_000, model, jitter=j, planner=planner)
        results["planner_jittered"] = evaluate(env, "planner", args.eval_episodes, 20_000, jitter=j, planner=planner)
        results["random_jittered"] = evaluate(env, "random", args.eval_episodes, 20_000, jitter=j, planner=planner)
    atomic_write_text(run / "results.json", json.dumps(results, indent=2))
    if args.frame_step > 0:
        save_frame(model, make, args.frame_step, run / f"frame_step{args.frame_step}.png")
    print(json.dumps(results, indent=2))
    print(f"run folder: {run}")
    return results


if __name__ == "__main__":
    main(tyro.cli(Args))
