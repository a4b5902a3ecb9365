"""Where the demo's training time goes: PPO's collection (the env, the policy) against its update, per configuration.

The demo (``agents/demo.py``) trains stable-baselines3 PPO with the ``polyworld/Navigate-v0``
entry of ``agents/hyperparams.yml`` on polyworld's native vector env.  For that entry and
variants of it (``CONFIGS``: n_envs x n_steps, n_epochs, batch size) this trains
``ROLLOUTS`` rollouts after one warm-up rollout (kernels, buffers) and adds up the CPU time
(``time.process_time``: what the phase costs on a core of its own, whatever else loads the
machine) of

* ``collect``: ``collect_rollouts`` (the env's steps, the policy's forward passes, VecNormalize,
  the rollout buffer), and inside it ``env``: the bottom vector env's ``step_async`` +
  ``step_wait``;
* ``update``: ``train`` (n_epochs passes over the rollout in minibatches).

It prints, per configuration, microseconds of CPU per environment step for each, the
steps per CPU second, and the CPU seconds a run of the entry's ``n_timesteps`` takes at those
rates.  Rounds alternate the configurations (A B C ..., A B C ..., ``--rounds``), and the
figures are the median over rounds, so that a change in the machine's load falls on all alike.
torch runs on one thread, as in the demo.

    .venv/bin/python bench/demo_time.py                 # every configuration, 3 rounds
    .venv/bin/python bench/demo_time.py --rounds 1 --only demo

Measured on the project's machine (AMD EPYC, 2 cores shared with other jobs, load average
11), 23 December 2026, 3 rounds of 4 rollouts (32,768 steps) per configuration (the median):

| configuration | collect us/step | of it env | update us/step | steps per CPU s | CPU s for 900,000 steps |
|---|---:|---:|---:|---:|---:|
| demo (128 envs x 64 steps, 4 epochs, batch 2048) | 15.1 | 2.5 | 22.8 | 26,413 | 34.1 |
| 256 envs x 32 steps | 12.3 | 2.3 | 25.8 | 26,204 | 34.3 |
| 64 envs x 128 steps | 25.5 | 3.8 | 22.4 | 20,910 | 43.0 |
| n_epochs 3 | 17.2 | 3.1 | 17.1 | 29,177 | 30.8 |
| batch 4096 | 15.0 | 2.5 | 19.0 | 29,361 | 30.7 |

The update takes 60% of the demo's CPU time, the policy's forward passes and SB3's
collection most of the rest, the env 7%: the demo's 900,000 steps are about 34 s of CPU,
what they take on a quiet core.  A fresh clone's first ``make demo`` spent some 60 s more
compiling kernels, most of it inside ``learn`` (the vector env's step kernels compile at
SB3's first step); ``agents/demo.py`` now compiles them before it starts the training clock.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "agents"))

import common  # noqa: E402

import polyworld  # noqa: E402,F401  (registers the IDs)

ENV_ID = "polyworld/Navigate-v0"
#: Samples timed per configuration and round: this many rollouts of the demo's 8,192 steps.
ROLLOUTS = 4
#: name -> overrides of the demo's entry (the same samples per rollout in each, but the n_epochs one)
CONFIGS = {
    "demo": {},
    "256 envs x 32 steps": {"n_envs": 256, "n_steps": 32},
    "64 envs x 128 steps": {"n_envs": 64, "n_steps": 128},
    "n_epochs 3": {"n_epochs": 3},
    "batch 4096": {"batch_size": 4096},
}


def measure(overrides: dict, rollouts: int = ROLLOUTS) -> dict:
    """CPU microseconds per environment step of collection, of the env inside it, and of the update."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from polyworld.envs.vector import SB3VecEnv

    torch.set_num_threads(1)
    hp, _ = common.load_hyperparams("ppo", ENV_ID)
    hp = {**hp, **overrides}
    n = int(hp["n_envs"])
    env_kwargs = {**(hp.get("env_kwargs") or {}), **(hp.get("train_env_kwargs") or {})}
    import gymnasium as gym

    base = SB3VecEnv(gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **env_kwargs))
    base.seed(0)
    timer = common.step_timer(base, clock=time.process_time)
    venv = VecNormalize(VecMonitor(timer), **dict(hp["normalize"]))
    model = PPO("MlpPolicy", venv, seed=0, device="cpu", verbose=0, **common.algo_kwargs(hp, "ppo", venv))
    spent = {"collect": 0.0, "update": 0.0}
    for name, attr in (("collect", "collect_rollouts"), ("update", "train")):
        inner = getattr(model, attr)

        def timed(*a, _inner=inner, _name=name, **k):
            t = time.process_time()
            out = _inner(*a, **k)
            spent[_name] += time.process_time() - t
            return out

        setattr(model, attr, timed)
    rollout = n * int(hp["n_steps"])
    model.learn(total_timesteps=rollout)  # warm-up: kernels, buffers, the first update
    spent.update(collect=0.0, update=0.0)
    timer.seconds = 0.0
    steps0 = model.num_timesteps
    model.learn(total_timesteps=rollout * rollouts, reset_num_timesteps=False)
    steps = model.num_timesteps - steps0
    venv.close()
    return {"collect": spent["collect"] / steps * 1e6, "env": timer.seconds / steps * 1e6,
            "update": spent["update"] / steps * 1e6, "n_timesteps": int(hp["n_timesteps"])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="alternated rounds over the configurations (median reported)")
    ap.add_argument("--rollouts", type=int, default=ROLLOUTS, help="rollouts timed per configuration and round")
    ap.add_argument("--only", nargs="+", choices=list(CONFIGS), help="these configurations only")
    a = ap.parse_args(argv)
    if a.rounds < 1 or a.rollouts < 1:
        ap.error(f"--rounds and --rollouts (current values: {a.rounds}, {a.rollouts}) must be at least 1")
    names = a.only or list(CONFIGS)
    runs = {name: [] for name in names}
    for r in range(a.rounds):
        for name in names:
            runs[name].append(measure(CONFIGS[name], a.rollouts))
            m = runs[name][-1]
            print(f"round {r + 1} {name:22s} collect {m['collect']:6.1f} us/step (env {m['env']:5.1f}), "
                  f"update {m['update']:6.1f} us/step", flush=True)
    print(f"\nload average at the end: {os.getloadavg()[0]:.1f}")
    print("| configuration | collect us/step | of it env | update us/step | steps per CPU s | CPU s for n_timesteps |")
    print("|---|---:|---:|---:|---:|---:|")
    for name in names:
        med = {k: statistics.median(m[k] for m in runs[name]) for k in ("collect", "env", "update")}
        per = med["collect"] + med["update"]
        total = runs[name][0]["n_timesteps"]
        print(f"| {name} | {med['collect']:.1f} | {med['env']:.1f} | {med['update']:.1f} | {1e6 / per:,.0f} | "
              f"{total * per / 1e6:.1f} ({total:,}) |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
