"""Shared-parameter PPO on the multi-robot ParallelEnv (polyworld.multi), with a per-robot planner and a random baseline.

Every robot of every copy of the environment is one slot of an SB3 ``VecEnv``
(:class:`ParallelVecEnv`): one policy drives all robots (parameter sharing), each from
its own observation.  A robot whose episode ended (success, or a truncation) while the
others go on is a *ghost* slot until its copy resets: it reports the episode's end
once (with ``terminal_observation`` and SB3's ``info["episode"]``), then the zero
observation, reward 0 and ``done`` at every step, so that no transition links the ghost
to a real episode (each ghost step is a one-step episode of value 0) and the episode
statistics count real episodes only.

Then it evaluates on the task (robot success rate: the fraction of robots that reach
their goal before the time limit) three policies: the trained one (deterministic), a
planner per robot (:class:`polyworld.sim.planning.Planner` in the static world, ignoring
the other robots, its path followed at full speed) and uniform random actions.  The
run folder gets ``model.zip``, ``args.json``, ``command.txt``, ``results.json``.

Examples
--------
::

    python agents/multi_train.py                                # 4-robot swap, a few minutes
    python agents/multi_train.py --total-timesteps 2000 --eval-episodes 2   # smoke run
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
from stable_baselines3.common.vec_env import VecEnv

import polyworld.multi


@dataclass
class Args:
    """Train shared-parameter PPO on polyworld.multi.parallel_env and compare it with a planner and random actions."""

    num_robots: int = 4
    """K, robots per environment"""
    task: str | None = "swap"
    """the preset task (swap: robots on a circle, goals diametrically opposite), or None for drawn tasks"""
    world: str = "empty"
    """the world layout (the swap preset uses the empty world)"""
    copies: int = 4
    """environment copies; the VecEnv has copies * num_robots slots"""
    total_timesteps: int = 200_000
    """robot-steps to train for (over all slots)"""
    max_steps: int = 200
    """steps per episode before truncation"""
    seed: int = 0
    """seed of PPO and of the environments (copy i is seeded seed + i)"""
    n_steps: int = 128
    """PPO rollout length per slot"""
    batch_size: int = 256
    learning_rate: float = 3e-4
    n_epochs: int = 10
    gamma: float = 0.99
    ent_coef: float = 0.0
    eval_episodes: int = 20
    """episodes of each evaluated policy"""
    eval_jitter: float = 0.2
    """the swap preset is deterministic: it is also evaluated with its starts perturbed by up to this much in x and y (and 1.5 times it in heading, radians)"""
    run_dir: str | None = None
    """folder of this run (default: runs/multi_ppo_<task>_k<K>_s<seed>_<time>)"""
    torch_threads: int = 1
    """torch CPU threads (1: the machine is shared)"""
    frame_step: int = 35
    """save the frame (render_mode="rgb_array") of this step of one deterministic episode as frame_step<N>.png (0: none)"""


class ParallelVecEnv(VecEnv):
    """An SB3 VecEnv over ``copies`` ParallelEnvs: slot ``c * K + k`` is robot k of copy c (module docstring)."""

    def __init__(self, make, copies: int, seed: int):
        self.envs = [make() for _ in range(copies)]
        e0 = self.envs[0]
        self.K = e0.num_robots
        self.names = list(e0.possible_agents)
        super().__init__(copies * self.K, e0.observation_space(self.names[0]), e0.action_space(self.names[0]))
        self._seed = seed
        self._actions = None
        self._obs = np.zeros((self.num_envs,) + self.observation_space.shape, dtype=np.float32)
        self._ret = np.zeros(self.num_envs)
        self._len = np.zeros(self.num_envs, dtype=np.int64)
        self._ghost = np.zeros(self.num_envs, dtype=bool)

    def _reset_copy(self, c, seed=None):
        obs, _ = self.envs[c].reset(seed=seed)
        for k, a in enumerate(self.names):
            i = c * self.K + k
            self._obs[i] = obs[a]
            self._ret[i] = 0.0
            self._len[i] = 0
            self._ghost[i] = False

    def reset(self):
        for c in range(len(self.envs)):
            self._reset_copy(c, seed=self._seed + c)
        self._seed += len(self.envs)  # the next reset() draws new seeds
        return self._obs.copy()

    def step_async(self, actions):
        self._actions = np.asarray(actions)

    def step_wait(self):
        n = self.num_envs
        rew = np.zeros(n, dtype=np.float32)
        done = np.zeros(n, dtype=bool)
        infos = [{} for _ in range(n)]
        for c, env in enumerate(self.envs):
            base = c * self.K
            acts = {a: self._actions[base + k] for k, a in enumerate(self.names) if a in env.agents}
            obs, r, term, trunc, inf = env.step(acts)
            for k, a in enumerate(self.names):
                i = base + k
                if a in obs:
                    self._ret[i] += r[a]
                    self._len[i] += 1
                    rew[i] = r[a]
                    self._obs[i] = obs[a]
                    if term[a] or trunc[a]:
                        done[i] = True
                        infos[i] = dict(inf[a], terminal_observation=obs[a].copy(), episode={"r": self._ret[i], "l": int(self._len[i])})
                        infos[i]["TimeLimit.truncated"] = bool(trunc[a] and not term[a])
                        self._ghost[i] = True
                        self._obs[i] = 0.0
                else:  # a ghost: one-step episodes of reward 0 on the zero observation
                    done[i] = True
                    infos[i] = {"terminal_observation": np.zeros_like(self._obs[i]), "TimeLimit.truncated": False}
            if not env.agents:
                self._reset_copy(c)
        return self._obs.copy(), rew, done, infos

    def close(self):
        for e in self.envs:
            e.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.envs[i // self.K], attr_name) for i in self._idx(indices)]

    def set_attr(self, attr_name, value, indices=None):
        for i in self._idx(indices):
            setattr(self.envs[i // self.K], attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        return [getattr(self.envs[i // self.K], method_name)(*args, **kwargs) for i in self._idx(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._idx(indices)]

    def _idx(self, indices):
        if indices is None:
            return range(self.num_envs)
        return [indices] if isinstance(indices, int) else list(indices)


# ------------------------------------------------------------------------ policies to evaluate
def planner_policy(env):
    """A per-robot planner: each robot's certified path in the static world (ignoring the others), followed at full speed."""
    from polyworld.sim.planning import Planner

    planner = Planner(env.world, resolution=0.2, n_theta=8)
    paths, nxt = {}, {}

    def begin():
        paths.clear()
        nxt.clear()
        for k, a in enumerate(env.possible_agents):
            q = env.poses[k]
            g = env.goals[k]
            res = planner.plan(q, (g[0], g[1], q[2]))
            paths[a] = res.poses if res.success else np.array([[g[0], g[1], q[2]]])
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


def evaluate(env, policy: str, episodes: int, seed: int, model=None, jitter: float = 0.0) -> dict:
    """Robot success rate, collision rate (robots that collided at least once) and mean return of ``policy``.

    ``jitter`` > 0 (the swap task): each episode's starts are the preset's plus uniform
    noise of up to ``jitter`` in x and y and ``1.5 jitter`` in heading (goals unchanged).
    """
    rng = np.random.default_rng(seed)
    jrng = np.random.default_rng(seed + 1)
    begin, plan_act = planner_policy(env) if policy == "planner" else (None, None)
    succ = coll = n = 0
    ret = 0.0
    for e in range(episodes):
        options = None
        if jitter > 0.0:
            starts, goals = env.swap_task()
            starts = starts + jrng.uniform(-1.0, 1.0, starts.shape) * np.array([jitter, jitter, 1.5 * jitter])
            options = {"starts": starts, "goals": goals}
        obs, _ = env.reset(seed=seed + e, options=options)
        if begin:
            begin()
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
    return {"robot_success_rate": succ / n, "robot_collision_rate": coll / n, "mean_return_per_robot": ret / n,
            "robots": n, "episodes": episodes}  # fmt: skip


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


def main(args: Args) -> dict:
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(args.torch_threads)
    name = f"multi_ppo_{args.task or args.world}_k{args.num_robots}_s{args.seed}_{time.strftime('%Y%m%d-%H%M%S')}"
    run = Path(args.run_dir or Path("runs") / name)
    run.mkdir(parents=True, exist_ok=True)
    (run / "args.json").write_text(json.dumps(asdict(args), indent=2))
    (run / "command.txt").write_text(shlex.join([sys.executable, *sys.argv]) + "\n")

    def make(**kw):
        return polyworld.multi.parallel_env(num_robots=args.num_robots, world=args.world, task=args.task,
                                            max_steps=args.max_steps, **kw)  # fmt: skip

    venv = ParallelVecEnv(make, args.copies, args.seed)  # it writes info['episode'] itself (no VecMonitor: ghosts)
    model = PPO("MlpPolicy", venv, n_steps=args.n_steps, batch_size=args.batch_size, learning_rate=args.learning_rate,
                n_epochs=args.n_epochs, gamma=args.gamma, ent_coef=args.ent_coef, seed=args.seed, device="cpu",
                verbose=0)  # fmt: skip
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.total_timesteps)
    wall = time.perf_counter() - t0
    model.save(run / "model.zip")
    env = make()
    results = {
        "task": args.task, "num_robots": args.num_robots, "total_timesteps": args.total_timesteps, "train_seconds": wall,
        "ppo": evaluate(env, "ppo", args.eval_episodes, 10_000, model),
        "planner": evaluate(env, "planner", args.eval_episodes, 10_000),
        "random": evaluate(env, "random", args.eval_episodes, 10_000),
    }  # fmt: skip
    if args.task == "swap" and args.eval_jitter > 0.0:
        j = args.eval_jitter
        results["eval_jitter"] = j
        results["ppo_jittered"] = evaluate(env, "ppo", args.eval_episodes, 20_000, model, jitter=j)
        results["planner_jittered"] = evaluate(env, "planner", args.eval_episodes, 20_000, jitter=j)
        results["random_jittered"] = evaluate(env, "random", args.eval_episodes, 20_000, jitter=j)
    (run / "results.json").write_text(json.dumps(results, indent=2))
    if args.frame_step > 0:
        save_frame(model, make, args.frame_step, run / f"frame_step{args.frame_step}.png")
    print(json.dumps(results, indent=2))
    print(f"run folder: {run}")
    return results


if __name__ == "__main__":
    main(tyro.cli(Args))
