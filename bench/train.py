"""PPO training speed on polyworld/Navigate-v0: the native vector env beside SB3's, in one run; reset costs.

Part 1, PPO steps per second.  stable-baselines3 PPO with the demo's network and
update (``agents/hyperparams.yml``, entry ``polyworld/Navigate-v0``: net, epochs,
batch size, VecNormalize, the training env kwargs) on

* ``native``: ``gym.make_vec(..., vectorization_mode="vector_entry_point",
  parallel=False)`` behind ``SB3VecEnv`` (what ``agents/train.py`` uses), N = 8, 16
  and 64; ``native-parallel``: the same at N = 64 with the kernels on polyworld's threads (polyworld._team);
* ``subproc``: SB3's ``SubprocVecEnv`` of N = 8 single environments (fork);
* ``dummy``: SB3's ``DummyVecEnv`` of N = 8 single environments.

Every configuration collects rollouts of the same size (``ROLLOUT`` samples: ``n_steps =
ROLLOUT / N``), so each runs the same gradient work per sample and the rates compare the
collection paths.  After one warm-up rollout (compilation, buffers) it trains
``ROLLOUTS`` rollouts and reports PPO steps per second (env steps over wall time, updates
included) and the share of the wall time spent inside the bottom vector env's
``step_async`` + ``step_wait`` (timed by a pass-through wrapper right above it; VecMonitor
and VecNormalize count as learner time).

Part 2, reset cost per ID.  For every registered ID: the mean cost of one reset inside the
vector env's kernel (serial build; ``reset(options={"reset_mask": all})`` of N = 256
environments, divided by N: fresh certified task, distances, potential, observation) and of the single
environment's ``reset()`` from Python (wrappers and all).

Absolute figures depend on the machine's load (printed): the ratios within one run are
what to compare.  Takes two to four minutes.  Run: ``.venv/bin/python bench/train.py``.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "agents"))

import common  # noqa: E402

import polyworld  # noqa: E402,F401  (registers the IDs)
from polyworld._registration import ENV_IDS  # noqa: E402

ENV_ID = "polyworld/Navigate-v0"
#: Samples per PPO rollout in every configuration.
ROLLOUT = 4096
#: Rollouts timed per configuration (after one warm-up rollout).
ROLLOUTS = 10
CONFIGS = (("native", 8), ("native", 16), ("native", 64), ("native-parallel", 64), ("subproc", 8), ("dummy", 8))
RESET_ENVS = 256
RESET_REPEATS = 20


def _make(kind, n, env_kwargs, seed=0):
    """The bottom vector env of ``kind`` with the timer above it, VecMonitor, and the timer itself."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    from polyworld.envs.vector import SB3VecEnv

    if kind.startswith("native"):
        par = kind == "native-parallel"
        base = SB3VecEnv(gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", parallel=par, **env_kwargs))
        base.seed(seed)
    else:
        # no Monitor per env: the VecMonitor above the timer logs episodes for every kind alike
        fns = [lambda: gym.make(ENV_ID, **env_kwargs) for _ in range(n)]
        base = SubprocVecEnv(fns, start_method="fork") if kind == "subproc" else DummyVecEnv(fns)
        base.seed(seed)
    timer = common.step_timer(base)
    return VecMonitor(timer), timer


def ppo_rate(kind, n, hp):
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    env_kwargs = {**(hp.get("env_kwargs") or {}), **(hp.get("train_env_kwargs") or {})}
    venv, timer = _make(kind, n, env_kwargs)
    norm = hp.get("normalize")
    venv = VecNormalize(venv, **(dict(norm) if isinstance(norm, dict) else {}))
    kwargs = common.algo_kwargs(hp, "ppo", venv)
    kwargs["n_steps"] = ROLLOUT // n
    kwargs["batch_size"] = min(int(kwargs.get("batch_size", 64)), ROLLOUT)
    model = PPO("MlpPolicy", venv, seed=0, device="cpu", verbose=0, **kwargs)
    model.learn(total_timesteps=ROLLOUT)  # warm-up: compilation, first rollout and update
    timer.seconds = 0.0
    steps0 = model.num_timesteps
    t0 = time.perf_counter()
    model.learn(total_timesteps=ROLLOUT * ROLLOUTS, reset_num_timesteps=False)
    wall = time.perf_counter() - t0
    steps = model.num_timesteps - steps0
    venv.close()
    return steps / wall, timer.seconds / wall


def reset_costs(env_id):
    venv = gym.make_vec(env_id, num_envs=RESET_ENVS, vectorization_mode="vector_entry_point", parallel=False)
    venv.reset(seed=0)
    mask = np.ones(RESET_ENVS, dtype=bool)
    opts = {"reset_mask": mask}
    venv.reset(options=opts)
    t = time.perf_counter()
    for _ in range(RESET_REPEATS):
        venv.reset(options=opts)
    vec_us = (time.perf_counter() - t) / (RESET_REPEATS * RESET_ENVS) * 1e6
    env = gym.make(env_id)
    env.reset(seed=0)
    n = 300
    t = time.perf_counter()
    for _ in range(n):
        env.reset()
    single_us = (time.perf_counter() - t) / n * 1e6
    return vec_us, single_us


def main():
    hp, _ = common.load_hyperparams("ppo", ENV_ID)
    print(f"load average at start: {os.getloadavg()[0]:.2f} (2 cores: above 2 means others compete)")
    print(f"PPO on {ENV_ID}: net {hp['policy_kwargs']['net_arch']}, {hp['n_epochs']} epochs, batch {hp['batch_size']}, "
          f"rollouts of {ROLLOUT} samples, {ROLLOUTS} timed")
    print("| vec env | N | PPO steps/s | x dummy N=8 | env share of wall time |")
    print("|---|---|---|---|---|")
    rows = []
    for kind, n in CONFIGS:
        rate, share = ppo_rate(kind, n, hp)
        rows.append((kind, n, rate, share))
    ref = next(r for k, n, r, _ in rows if k == "dummy")
    for kind, n, rate, share in rows:
        print(f"| {kind} | {n} | {rate:,.0f} | {rate / ref:.2f} | {100 * share:.1f}% |", flush=True)
    print(f"load average after part 1: {os.getloadavg()[0]:.2f}")
    print()
    print(f"mean reset cost per ID (vector kernel: N = {RESET_ENVS} reset at once; single: env.reset() from Python)")
    print("| ID | vector, us per env | single, us |")
    print("|---|---|---|")
    for env_id in ENV_IDS:
        v, s = reset_costs(env_id)
        print(f"| {env_id} | {v:.1f} | {s:.0f} |", flush=True)
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
