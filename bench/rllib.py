"""Sampled env-steps per second of RLlib's PPO EnvRunners on the native vector env, beside SB3 PPO, in one run.

RLlib (new API stack, ``agents/rllib_train.py``'s configuration of
``polyworld:polyworld/Navigate-v0``): 1 and 2 remote EnvRunners, each with a
``NavigateVectorEnv`` of 1 and 64 environments (``gym_env_vectorize_mode=
VECTOR_ENTRY_POINT``), one CPU and one numba thread per runner. Sampling is timed as
``EnvRunner.sample(num_timesteps=...)`` called on every runner at once (the policy's
forward pass, RLlib's episode bookkeeping and connectors included), after a warm-up
sample (compilation, the task tables, the first reset).

stable-baselines3: PPO's ``collect_rollouts`` (the same MLP policy size, forward pass
included) on ``SB3VecEnv(gym.make_vec(..., num_envs=N))`` for N = 1, 2, 64 and 128, in this
process. One PPO iteration (sampling and update, 8,192 steps of 64 environments) is timed
for both as well.

The machine's cores are shared by everything above: with 2 cores, two runners and the
driver compete. Prints a table; takes about three minutes. Run:
``.venv-rllib/bin/python bench/rllib.py`` (``make bench-rllib``).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "agents"))

import gymnasium as gym  # noqa: E402

import polyworld  # noqa: E402,F401  (registers the IDs)

ENV_ID = "polyworld:polyworld/Navigate-v0"
RUNNERS = (1, 2)
ENVS = (1, 64)
SB3_ENVS = (1, 2, 64, 128)
#: env-steps each runner samples per timed call, by its number of environments
STEPS = {1: 2_048, 64: 32_768}
REPEATS = 2
BATCH = 8192


def _rllib_config(runners: int, n: int):
    import rllib_train

    args = rllib_train.Args(env_id=ENV_ID, num_env_runners=runners, num_envs_per_env_runner=n, iterations=1)
    prefixed, plain = rllib_train.resolve_env_id(args.env_id)
    hp = rllib_train.load_hyperparams(plain)
    hp["train_batch_size_per_learner"] = BATCH
    config, _ = rllib_train.build_config(args, prefixed, plain, hp)
    return config


def rllib_sampling(runners: int, n: int) -> tuple[float, float | None]:
    """(sampled env-steps/s over all runners, PPO train() env-steps/s or None)."""
    config = _rllib_config(runners, n)
    algo = config.build_algo()
    try:
        group = algo.env_runner_group
        group.foreach_env_runner(lambda r: len(r.sample(num_timesteps=min(STEPS[n], 1024))), local_env_runner=False)
        best = 0.0
        for _ in range(REPEATS):
            t0 = time.perf_counter()
            counts = group.foreach_env_runner(
                lambda r: sum(len(e) for e in r.sample(num_timesteps=STEPS[n])), local_env_runner=False
            )
            best = max(best, sum(counts) / (time.perf_counter() - t0))
        train = None
        if n == 64:
            algo.train()  # warm-up of the learner
            t0 = time.perf_counter()
            r = algo.train()
            train = r["env_runners"]["num_env_steps_sampled"] / (time.perf_counter() - t0)
        return best, train
    finally:
        algo.stop()


def sb3_sampling(n: int) -> tuple[float, float | None]:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    from polyworld.envs.vector import SB3VecEnv

    venv = SB3VecEnv(gym.make_vec("polyworld/Navigate-v0", num_envs=n, vectorization_mode="vector_entry_point"))
    n_steps = max(8, STEPS[1 if n < 64 else 64] // n)
    model = PPO("MlpPolicy", venv, n_steps=n_steps, batch_size=512 if n * n_steps >= 512 else n * n_steps, n_epochs=10,
                policy_kwargs={"net_arch": [64, 64], "activation_fn": torch.nn.Tanh}, device="cpu", seed=0, verbose=0)  # fmt: skip

    class Nothing(BaseCallback):
        def _on_step(self):
            return True

    _, cb = model._setup_learn(10**9, Nothing())
    cb.on_training_start(locals(), globals())
    model.collect_rollouts(model.env, cb, model.rollout_buffer, n_rollout_steps=min(n_steps, 64))  # warm-up
    best = 0.0
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        model.collect_rollouts(model.env, cb, model.rollout_buffer, n_rollout_steps=n_steps)
        best = max(best, n * n_steps / (time.perf_counter() - t0))
    train = None
    if n == 64:
        m = PPO("MlpPolicy", venv, n_steps=BATCH // n, batch_size=512, n_epochs=10,
                policy_kwargs={"net_arch": [64, 64], "activation_fn": torch.nn.Tanh}, device="cpu", seed=0, verbose=0)  # fmt: skip
        m.learn(BATCH)  # warm-up
        t0 = time.perf_counter()
        m.learn(BATCH, reset_num_timesteps=False)
        train = BATCH / (time.perf_counter() - t0)
    venv.close()
    return best, train


def main():
    import ray
    import rllib_train
    import torch

    torch.set_num_threads(1)
    cache = rllib_train.kernel_cache_dir()
    t_all = time.perf_counter()
    print(f"ray {ray.__version__}, gymnasium {gym.__version__}, torch {torch.__version__}, cpu count {os.cpu_count()}, "
          f"numba cache {cache}", flush=True)  # fmt: skip
    rows = []
    for n in SB3_ENVS:
        s, t = sb3_sampling(n)
        rows.append(("SB3 PPO, SB3VecEnv in the process", 0, n, s, t))
        print(f"SB3  N={n:4d}: sampling {s:10,.0f} env-steps/s" + (f", PPO iteration {t:8,.0f}" if t else ""), flush=True)
    rllib_train.connect(None, rllib_train.worker_env_vars(None, 1), num_cpus=max(RUNNERS))
    try:
        for runners in RUNNERS:
            for n in ENVS:
                s, t = rllib_sampling(runners, n)
                rows.append(("RLlib PPO, NavigateVectorEnv per runner", runners, n, s, t))
                print(f"RLlib runners={runners} N={n:3d}: sampling {s:10,.0f} env-steps/s"
                      + (f", PPO iteration {t:8,.0f}" if t else ""), flush=True)  # fmt: skip
    finally:
        ray.shutdown()
    sb3 = {n: s for name, _, n, s, _ in rows if name.startswith("SB3")}
    print()
    print("| engine | env runners | envs per runner | sampled env-steps/s | / SB3 with as many envs | PPO iteration env-steps/s |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, runners, n, s, t in rows:
        total = n * max(runners, 1)
        ratio = f"{s / sb3[total]:.2f}x" if name.startswith("RLlib") and total in sb3 else "-"
        print(f"| {name} | {runners or '-'} | {n} | {s:,.0f} | {ratio} | {f'{t:,.0f}' if t else '-'} |")
    print(f"\n(total {time.perf_counter() - t_all:.0f} s; load average {os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
