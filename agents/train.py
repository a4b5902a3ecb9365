"""Train a stable-baselines3 agent (PPO, SAC, TD3, DQN or SAC+HER) on a Gymnasium ID.

Hyperparameters come from ``agents/hyperparams.yml`` (the environment ID's entry merged
over the algorithm's ``default:``), then from ``--hp key=value`` overrides. Each run gets
its own folder (``runs/<algo>_<env>_s<seed>_<time>/`` unless ``--run-dir`` is given)::

    model.zip           the trained model
    vecnormalize.pkl    VecNormalize statistics (when the entry normalizes)
    config.yml          the hyperparameters actually used (and where they came from)
    args.json           the parsed arguments
    command.txt         the command line that made the run
    progress.csv        one row per training episode: timesteps, return, length, success (with a
                        goal_curriculum: on the curriculum's tasks, not the env's own distribution)
    evaluations.npz     periodic deterministic evaluations (with --eval-freq; SB3's EvalCallback)
    learning_curve.png  return and success rate against environment steps
    train.json          wall time, steps per second, versions (and the goal curriculum's stages)

Examples
--------
::

    python agents/train.py --env-id polyworld/Navigate-v0 --algo ppo
    python agents/train.py --env-id Pendulum-v1 --algo sac --total-timesteps 20000
    python agents/train.py --env-id CartPole-v1 --algo dqn --hp learning_rate=1e-3
"""

from __future__ import annotations

import json
import platform
import shlex
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import common
import yaml


@dataclass
class Args:
    """Train a stable-baselines3 agent on a Gymnasium (or polyworld) environment ID."""

    env_id: str = "polyworld/Navigate-v0"
    """the Gymnasium environment ID (``polyworld/...`` IDs are registered by ``import polyworld``)"""
    algo: str = "ppo"
    """the algorithm: ppo, sac, td3, dqn (discrete actions) or her (SAC with HER, goal-conditioned IDs)"""
    seed: int = 0
    """seed of the algorithm and of the environments (env i is seeded seed + i)"""
    total_timesteps: int | None = None
    """environment steps to train for (default: n_timesteps of the hyperparameter entry)"""
    n_envs: int | None = None
    """number of parallel environments (default: n_envs of the hyperparameter entry)"""
    vec_env: str | None = None
    """vector environment: native (polyworld's batched env, one numba kernel), dummy (one process) or subproc (default: the entry's, else native for polyworld IDs, dummy for others)"""
    hyperparams: str = str(common.HYPERPARAMS)
    """the YAML file of hyperparameters keyed by algorithm, then environment ID (with a default)"""
    hp: list[str] = field(default_factory=list)
    """hyperparameter overrides as key=value (values parsed as YAML), e.g. --hp learning_rate=1e-3 n_steps=128"""
    env_kwargs: list[str] = field(default_factory=list)
    """keyword arguments of gym.make as key=value, merged over the entry's env_kwargs (the task: evaluate.py and record.py use them too)"""
    train_env_kwargs: list[str] = field(default_factory=list)
    """keyword arguments of gym.make for training only (reward shaping, termination), merged over the entry's train_env_kwargs"""
    eval_freq: int = 0
    """every this many environment steps, evaluate the deterministic policy on a separate env with the task's env_kwargs (0: never)"""
    eval_episodes: int = 20
    """episodes of each periodic evaluation (its success rate and return join the learning curve)"""
    run_dir: str | None = None
    """folder of this run (default: runs/<algo>_<env>_s<seed>_<time>)"""
    progress_bar: bool = True
    """show SB3's progress bar (tqdm + rich)"""
    torch_threads: int = 1
    """torch CPU threads (1 is fastest for small MLPs on a shared 2-core machine)"""
    device: str = "cpu"
    """torch device"""
    verbose: int = 0
    """SB3 verbosity (0 silent, 1 training logs)"""
    tensorboard_log: str | None = None
    """folder for TensorBoard logs (SB3's logger: losses, episode return, length and rollout/success_rate); view with tensorboard --logdir DIR"""


def train(args: Args, command: str | None = None) -> Path:
    """Train as ``args`` says and return the run folder (see the module docstring for its files)."""
    import torch
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    t0 = time.perf_counter()
    if args.algo not in common.ALGOS:
        raise ValueError(f"algo (current value: {args.algo!r}) must be one of {list(common.ALGOS)}")
    torch.set_num_threads(max(1, args.torch_threads))
    hp, source = common.load_hyperparams(args.algo, args.env_id, args.hyperparams)
    hp.update(common.parse_kv(args.hp, "--hp"))
    env_kwargs = dict(hp.get("env_kwargs") or {})
    env_kwargs.update(common.parse_kv(args.env_kwargs, "--env-kwargs"))
    train_only = dict(hp.get("train_env_kwargs") or {})
    train_only.update(common.parse_kv(args.train_env_kwargs, "--train-env-kwargs"))
    n_envs = int(args.n_envs or hp.get("n_envs", 1))
    total = int(args.total_timesteps or hp.get("n_timesteps", 100_000))
    vec_env = args.vec_env or hp.get("vec_env") or common.default_vec_env(args.env_id)
    if n_envs < 1:
        raise ValueError(f"n_envs (current value: {n_envs!r}) must be at least 1")
    if total < 1:
        raise ValueError(f"total_timesteps (current value: {total!r}) must be at least 1")
    curriculum = common.goal_curriculum(hp["goal_curriculum"]) if hp.get("goal_curriculum") is not None else None

    run_dir = Path(args.run_dir) if args.run_dir else common.RUNS_ROOT / (
        f"{args.algo}_{common.slug(args.env_id)}_s{args.seed}_{time.strftime('%Y%m%d-%H%M%S')}"
    )
    run_dir.mkdir(parents=True, exist_ok=True)
    argd = asdict(args)
    argd["env_kwargs_resolved"] = env_kwargs
    argd["train_env_kwargs_resolved"] = train_only
    (run_dir / common.ARGS_FILE).write_text(json.dumps(common.to_jsonable(argd), indent=2) + "\n")
    (run_dir / common.COMMAND_FILE).write_text((command or shlex.join([sys.executable, *sys.argv])) + "\n")
    config = {
        "algo": args.algo,
        "env_id": args.env_id,
        "hyperparams_source": f"{args.hyperparams} [{args.algo}][{source}]",
        "overrides": common.parse_kv(args.hp, "--hp"),
        "hyperparams": {**hp, "n_envs": n_envs, "n_timesteps": total, "vec_env": vec_env, "env_kwargs": env_kwargs,
                        "train_env_kwargs": train_only},
    }
    (run_dir / common.CONFIG_FILE).write_text(yaml.safe_dump(common.to_jsonable(config), sort_keys=False))

    set_random_seed(args.seed)
    env = common.make_vec(args.env_id, n_envs, args.seed, {**env_kwargs, **train_only}, vec_env)
    normalize = hp.get("normalize", False)
    images = _image_keys(env.observation_space)
    if normalize:
        nkw = dict(normalize) if isinstance(normalize, dict) else {}
        if images == [None]:  # an image observation (observation_mode="image"): pixels stay uint8
            nkw["norm_obs"] = False
        elif images:  # a Dict with images: normalize the other keys only
            nkw.setdefault("norm_obs_keys", [k for k in env.observation_space.spaces if k not in images])
        env = VecNormalize(env, **nkw)
    cls = common.algo_class(args.algo)
    kwargs = common.algo_kwargs(hp, args.algo, env)
    policy = hp.get("policy") or (
        "MultiInput" if _is_dict_space(env.observation_space) else "Cnn" if images else "Mlp"
    ) + ("LstmPolicy" if args.algo == "ppo_lstm" else "Policy")
    model = cls(policy, env, seed=args.seed, device=args.device, verbose=args.verbose,
                tensorboard_log=args.tensorboard_log, **kwargs)

    curve = common.make_curve_callback(run_dir / common.CURVE_CSV)
    callbacks = [curve]
    if curriculum is not None:
        schedule = common.make_curriculum_callback(curriculum, total, env)
        callbacks.append(schedule)
    if args.eval_freq > 0:
        from stable_baselines3.common.callbacks import EvalCallback

        # the training env's structure (EvalCallback copies VecNormalize statistics layer by layer)
        eval_env = common.make_vec(args.env_id, 1, args.seed + 10_000, env_kwargs, vec_env)
        if isinstance(env, VecNormalize):  # EvalCallback copies the training statistics into it
            eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
        callbacks.append(EvalCallback(eval_env, n_eval_episodes=args.eval_episodes, eval_freq=max(1, args.eval_freq // n_envs),
                                      log_path=str(run_dir), deterministic=True, verbose=0))
    t_learn = time.perf_counter()
    try:
        model.learn(total_timesteps=total, callback=callbacks, progress_bar=args.progress_bar,
                    tb_log_name=f"{args.algo}_{common.slug(args.env_id)}_s{args.seed}")
    finally:
        curve.flush()
    learn_s = time.perf_counter() - t_learn

    model.save(run_dir / common.MODEL_FILE)
    if isinstance(env, VecNormalize):
        env.save(str(run_dir / common.VECNORM_FILE))
    env.close()
    common.plot_curve(
        run_dir / common.CURVE_CSV, run_dir / common.CURVE_PNG, title=f"{args.algo.upper()} on {args.env_id} (seed {args.seed})",
        evaluations=run_dir / "evaluations.npz",
    )
    import stable_baselines3

    stats = {
        "wall_time_s": round(time.perf_counter() - t0, 2),
        "learn_time_s": round(learn_s, 2),
        "timesteps": int(model.num_timesteps),
        "steps_per_s": round(model.num_timesteps / max(learn_s, 1e-9), 1),
        "episodes": len(curve.rows),
        **({"goal_curriculum": [list(x) for x in schedule.stages]} if curriculum is not None else {}),
        "python": platform.python_version(),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
    }
    (run_dir / "train.json").write_text(json.dumps(stats, indent=2) + "\n")
    return run_dir


def _is_dict_space(space) -> bool:
    import gymnasium as gym

    return isinstance(space, gym.spaces.Dict)


def _image_keys(space) -> list:
    """The image keys of a Dict observation space, ``[None]`` for an image space, else ``[]`` (SB3's test)."""
    from stable_baselines3.common.preprocessing import is_image_space

    if _is_dict_space(space):
        return [k for k, s in space.spaces.items() if is_image_space(s)]
    return [None] if is_image_space(space) else []


def main(argv=None) -> Path:
    args = common.parse_args(Args, argv)
    run_dir = train(args)
    stats = json.loads((run_dir / "train.json").read_text())
    print(f"trained {args.algo} on {args.env_id}: {stats['timesteps']} steps in {stats['learn_time_s']} s "
          f"({stats['steps_per_s']} steps/s)")
    print(f"run folder: {run_dir}")
    return run_dir


if __name__ == "__main__":
    main()
