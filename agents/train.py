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
    train.json          wall time (of a resumed run: its own process's plus the training time up to its
                        checkpoint), the process's CPU seconds, steps per second, the checkpoints' count and
                        time, versions (and the goal curriculum's stages); written last: a folder with
                        train.json is a finished run
    checkpoints/        with --checkpoint-freq: the last --checkpoint-keep checkpoints (agents/checkpoint.py),
                        each all that --resume needs to continue the run

Every file is written atomically (a temporary file beside it, then a rename), so a kill
leaves no half-written file.  A killed run continues from its last checkpoint with
``--resume RUN_DIR`` (its hyperparameters from the folder; flags that would change them
are refused, naming them): the step count, the learning-rate schedule, the goal
curriculum, VecNormalize's statistics, the replay buffer and ``progress.csv`` go on from
the checkpoint, and the run ends at the same ``total_timesteps``.

Examples
--------
::

    python agents/train.py --env-id polyworld/Navigate-v0 --algo ppo
    python agents/train.py --env-id Pendulum-v1 --algo sac --total-timesteps 20000
    python agents/train.py --env-id CartPole-v1 --algo dqn --hp learning_rate=1e-3
    python agents/train.py --env-id polyworld/Navigate-v0 --run-dir runs/nav --checkpoint-freq 50000
    python agents/train.py --resume runs/nav          # after a kill: on from the last checkpoint
"""

from __future__ import annotations

import json
import platform
import shlex
import shutil
import sys
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import common
import numpy as np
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
    """vector environment: native (polyworld's batched env, one numba kernel), dummy (one process) or subproc
    (default: the entry's, else native for polyworld IDs, dummy for others)"""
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
    """folder for TensorBoard logs (SB3's logger: losses, episode return, length and rollout/success_rate); view with
    tensorboard --logdir DIR"""
    checkpoint_freq: int | None = None
    """save a checkpoint every this many environment steps (default: a tenth of total_timesteps, at least 10000; 0: none)"""
    checkpoint_keep: int = 2
    """keep this many newest checkpoints (at least 1)"""
    checkpoint_replay_buffer: bool = True
    """off-policy: put the replay buffer into each checkpoint (its size is printed; without it a resumed run starts empty)"""
    resume: str | None = None
    """continue the killed run in this folder from its last checkpoint, with the hyperparameters it was started with"""


#: The default checkpoint frequency is a tenth of the run, and never more often than this (steps).
MIN_CHECKPOINT_FREQ = 10_000
#: Fields of Args that do not change what a run trains: a resumed run may give them anew.
RUN_ONLY_FIELDS = ("run_dir", "resume", "progress_bar", "torch_threads", "device", "verbose", "tensorboard_log",
                   "checkpoint_freq", "checkpoint_keep", "checkpoint_replay_buffer")
#: The file whose presence marks a finished run.
STATS_FILE = "train.json"


def given_fields(argv: list[str]) -> set[str]:
    """The Args fields that a command line sets (``--n-envs 3``, ``--no-progress-bar``, ``--hp=a=1``)."""
    names = {f.name for f in fields(Args)}
    out = set()
    for tok in argv:
        if not tok.startswith("--"):
            continue
        name = tok[2:].split("=", 1)[0].replace("-", "_")
        if name not in names and name.startswith("no_") and name[3:] in names:
            name = name[3:]
        if name in names:
            out.add(name)
    return out


def resume_args(args: Args, given: set[str] | None = None) -> Args:
    """The Args of the run in ``args.resume``: its own, with the run-only fields (:data:`RUN_ONLY_FIELDS`)
    that ``args`` gives anew (``given``: the fields the command line set; None: those that differ
    from the defaults).

    Raises :class:`checkpoint.ResumeError` when a given field would change the run, naming it.
    """
    from checkpoint import ResumeError

    run_dir = Path(args.resume)
    f = run_dir / common.ARGS_FILE
    if not f.is_file():
        raise ResumeError(f"resume (current value: {args.resume!r}) must be the folder of a run of agents/train.py "
                          f"(it holds {common.ARGS_FILE}); {'no such folder' if not run_dir.is_dir() else 'it has none'}")
    if args.run_dir is not None and Path(args.run_dir).resolve() != run_dir.resolve():
        raise ResumeError(f"run_dir (current value: {args.run_dir!r}) must be left out or equal to resume ({args.resume!r})")
    names = [x.name for x in fields(Args)]
    saved = {k: v for k, v in json.loads(f.read_text()).items() if k in names}
    if given is None:
        default = Args()
        given = {k for k in names if getattr(args, k) != getattr(default, k)}
    now = asdict(args)
    changed = [f"{k}: {saved.get(k)!r} in the run, {now[k]!r} now" for k in names
               if k in given and k not in RUN_ONLY_FIELDS and common.to_jsonable(now[k]) != saved.get(k)]
    if changed:
        raise ResumeError(f"resume ({args.resume!r}) continues the run with its own settings; these flags would change "
                          f"them: {'; '.join(changed)}. Leave them out, or train a new run")
    merged = {**saved, **{k: now[k] for k in RUN_ONLY_FIELDS if k in given or k not in saved}, "run_dir": str(run_dir),
              "resume": args.resume}
    return Args(**merged)


def check_args(args: Args) -> None:
    """Refuse argument values no run can use, naming the value and what is allowed (before any file is written)."""
    def integer(name, lo, what, none_ok=False):
        v = getattr(args, name)
        if v is None and none_ok:
            return
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise ValueError(f"{name} (current value: {v!r}) must be {what}")

    if args.algo not in common.ALGOS:
        raise ValueError(f"algo (current value: {args.algo!r}) must be one of {list(common.ALGOS)}")
    integer("seed", 0, "an integer >= 0")
    integer("total_timesteps", 1, "an integer >= 1 (environment steps), or left out for the entry's n_timesteps",
            none_ok=True)
    integer("n_envs", 1, "an integer >= 1, or left out for the entry's n_envs", none_ok=True)
    if args.vec_env is not None and args.vec_env not in common.VEC_ENVS:
        raise ValueError(f"vec_env (current value: {args.vec_env!r}) must be one of {list(common.VEC_ENVS)}")
    if not Path(args.hyperparams).is_file():
        raise ValueError(f"hyperparams (current value: {args.hyperparams!r}) must be a YAML file of hyperparameters, "
                         f"e.g. {str(common.HYPERPARAMS)!r}")
    integer("eval_freq", 0, "an integer >= 0 (environment steps; 0: no periodic evaluation)")
    integer("eval_episodes", 1, "an integer >= 1 (episodes of each periodic evaluation)")
    integer("torch_threads", 1, "an integer >= 1")
    if args.verbose not in (0, 1, 2):
        raise ValueError(f"verbose (current value: {args.verbose!r}) must be 0, 1 or 2")
    integer("checkpoint_freq", 0, "an integer >= 0 (environment steps; 0: no checkpoints), or left out for "
            "a tenth of total_timesteps", none_ok=True)
    integer("checkpoint_keep", 1, "an integer >= 1 (the newest checkpoints kept)")
    import torch

    try:
        torch.device(args.device)
    except (RuntimeError, ValueError) as exc:
        raise ValueError(f"device (current value: {args.device!r}) must be a torch device, e.g. 'cpu' or 'cuda': {exc}") from None
    if ":" in args.env_id:  # module:ID: gym.make imports the module that registers the ID
        return
    common.import_env_module(args.env_id)
    import gymnasium as gym

    try:
        gym.spec(args.env_id)
    except gym.error.Error:
        raise ValueError(f"env_id (current value: {args.env_id!r}) must be a registered Gymnasium ID, e.g. "
                         f"'polyworld/Navigate-v0' or 'CartPole-v1'") from None


def _check_hyperparams(cls, hp: dict, algo: str) -> None:
    """Refuse keys of the entry that the algorithm's constructor does not take, naming them and the allowed ones."""
    import inspect

    params = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env"}
    unknown = sorted(set(hp) - set(common.SCRIPT_KEYS) - params)
    if unknown:
        raise ValueError(f"hyperparameters {unknown} are not arguments of {cls.__name__} ({algo}); it takes "
                         f"{sorted(params)} and the script keys {list(common.SCRIPT_KEYS)}")


def train(args: Args, command: str | None = None, given: set[str] | None = None) -> Path:
    """Train as ``args`` says and return the run folder (see the module docstring for its files).

    With ``args.resume``, continue that run from its last checkpoint (``given``: the fields the
    command line set, see :func:`resume_args`); a finished run is returned as it is.
    """
    import checkpoint
    import torch
    from checkpoint import ResumeError
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    t0, cpu0 = time.perf_counter(), time.process_time()
    resuming = args.resume is not None
    if resuming:
        args = resume_args(args, given)
    check_args(args)
    hp, source = common.load_hyperparams(args.algo, args.env_id, args.hyperparams)
    hp.update(common.parse_kv(args.hp, "--hp"))
    env_kwargs = dict(hp.get("env_kwargs") or {})
    env_kwargs.update(common.parse_kv(args.env_kwargs, "--env-kwargs"))
    train_only = dict(hp.get("train_env_kwargs") or {})
    train_only.update(common.parse_kv(args.train_env_kwargs, "--train-env-kwargs"))
    n_envs = args.n_envs if args.n_envs is not None else hp.get("n_envs", 1)
    total = args.total_timesteps if args.total_timesteps is not None else hp.get("n_timesteps", 100_000)
    for name, v, key in (("n_envs", n_envs, "n_envs"), ("total_timesteps", total, "n_timesteps")):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v != int(v) or v < 1:
            raise ValueError(f"{name} (current value: {v!r}, from {key} of {args.hyperparams} [{args.algo}][{source}]) "
                             f"must be an integer >= 1")
    n_envs, total = int(n_envs), int(total)
    vec_env = args.vec_env or hp.get("vec_env") or common.default_vec_env(args.env_id)
    if vec_env not in common.VEC_ENVS:
        raise ValueError(f"vec_env (current value: {vec_env!r}, from {args.hyperparams}) must be one of {list(common.VEC_ENVS)}")
    curriculum = common.goal_curriculum(hp["goal_curriculum"]) if hp.get("goal_curriculum") is not None else None
    _check_hyperparams(common.algo_class(args.algo), hp, args.algo)
    freq = args.checkpoint_freq if args.checkpoint_freq is not None else max(MIN_CHECKPOINT_FREQ, -(-total // 10))
    torch.set_num_threads(args.torch_threads)

    run_dir = Path(args.run_dir) if args.run_dir else common.RUNS_ROOT / (
        f"{args.algo}_{common.slug(args.env_id)}_s{args.seed}_{time.strftime('%Y%m%d-%H%M%S')}"
    )
    config = {
        "algo": args.algo,
        "env_id": args.env_id,
        "hyperparams_source": f"{args.hyperparams} [{args.algo}][{source}]",
        "overrides": common.parse_kv(args.hp, "--hp"),
        "hyperparams": {**hp, "n_envs": n_envs, "n_timesteps": total, "vec_env": vec_env, "env_kwargs": env_kwargs,
                        "train_env_kwargs": train_only},
    }
    config = common.to_jsonable(config)
    command = (command or shlex.join([sys.executable, *sys.argv])) + "\n"
    ckpt = None
    if resuming:
        if (run_dir / STATS_FILE).exists():
            print(f"run {run_dir} is finished ({STATS_FILE}): nothing to resume")
            return run_dir
        saved = yaml.safe_load((run_dir / common.CONFIG_FILE).read_text())
        diff = checkpoint.differences(saved, config)
        if diff:
            raise ResumeError(f"resume ({str(run_dir)!r}): the hyperparameters differ from those the run was started with "
                              f"(run -> now): {'; '.join(diff)}. Restore them (e.g. {args.hyperparams}), or train a new run")
        ckpt = checkpoint.latest_checkpoint(run_dir)
        checkpoint.remove_partial(run_dir)
        common.atomic_write_text(run_dir / common.COMMAND_FILE,
                                 (run_dir / common.COMMAND_FILE).read_text() + command if (run_dir / common.COMMAND_FILE).exists()
                                 else command)
        print(f"resuming {run_dir} from " + (f"its checkpoint at {ckpt.timesteps} steps" if ckpt else
                                             "the start (no checkpoint was saved)"), flush=True)

    set_random_seed(args.seed)
    start = ckpt.timesteps if ckpt else 0
    # a resumed run's environments start afresh: seeded past the first ones, so they do not replay the run's first tasks
    try:
        env = common.make_vec(args.env_id, n_envs, args.seed + start, {**env_kwargs, **train_only}, vec_env)
    except TypeError as exc:  # an unknown keyword argument of the environment
        raise ValueError(f"env_kwargs and train_env_kwargs (current value: {env_kwargs}, {train_only}) must be keyword "
                         f"arguments of {args.env_id} (see its docstring's Arguments): {exc}") from None
    if not resuming:  # the env is made (its keyword arguments are good): the run's files
        run_dir.mkdir(parents=True, exist_ok=True)
        if (run_dir / checkpoint.CHECKPOINTS_DIR).exists():  # a new run in an old run's folder: the old one's go
            shutil.rmtree(run_dir / checkpoint.CHECKPOINTS_DIR)
        for name in (STATS_FILE, "evaluations.npz"):
            (run_dir / name).unlink(missing_ok=True)
        argd = asdict(args)
        argd["env_kwargs_resolved"] = env_kwargs
        argd["train_env_kwargs_resolved"] = train_only
        # args.json last: a folder that holds it holds the config a resume compares with
        common.atomic_write_text(run_dir / common.CONFIG_FILE, yaml.safe_dump(config, sort_keys=False))
        common.atomic_write_text(run_dir / common.COMMAND_FILE, command)
        common.atomic_write_text(run_dir / common.ARGS_FILE, json.dumps(common.to_jsonable(argd), indent=2) + "\n")
    images = _image_keys(env.observation_space)
    normalize = hp.get("normalize", False)
    if ckpt is not None:
        env = checkpoint.load_vecnormalize(ckpt, env)
    elif normalize:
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
    extra = ckpt.extra if ckpt else {}
    if ckpt is not None:
        model = checkpoint.load_checkpoint(ckpt, cls, env, device=args.device, tensorboard_log=args.tensorboard_log)
        model.verbose = args.verbose
        if ckpt.state.get("replay_buffer") is None and hasattr(model, "replay_buffer"):
            print("the checkpoint holds no replay buffer (--no-checkpoint-replay-buffer): the resumed run starts "
                  "with an empty one", flush=True)
    else:
        model = cls(policy, env, seed=args.seed, device=args.device, verbose=args.verbose,
                    tensorboard_log=args.tensorboard_log, **kwargs)

    rows = common.read_curve_rows(ckpt.path / common.CURVE_CSV) if ckpt and ckpt.file(common.CURVE_CSV) else []
    curve = common.make_curve_callback(run_dir / common.CURVE_CSV, rows=rows)
    callbacks = [curve]
    schedule = None
    if curriculum is not None:
        schedule = common.make_curriculum_callback(curriculum, total, env, timesteps=start,
                                                   stages=extra.get("curriculum_stages"))
        callbacks.append(schedule)
    eval_cb = None
    if args.eval_freq > 0:
        from stable_baselines3.common.callbacks import EvalCallback

        # the training env's structure (EvalCallback copies VecNormalize statistics layer by layer)
        eval_env = common.make_vec(args.env_id, 1, args.seed + 10_000, env_kwargs, vec_env)
        if isinstance(env, VecNormalize):  # EvalCallback copies the training statistics into it
            eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
        eval_cb = EvalCallback(eval_env, n_eval_episodes=args.eval_episodes, eval_freq=max(1, args.eval_freq // n_envs),
                               log_path=str(run_dir), deterministic=True, verbose=0)
        evals = ckpt.file("evaluations.npz") if ckpt else None
        if evals is not None:  # the evaluations before the checkpoint, and the step grid they were on
            z = np.load(evals)
            eval_cb.evaluations_timesteps = list(z["timesteps"])
            eval_cb.evaluations_results = [list(r) for r in z["results"]]
            eval_cb.evaluations_length = [list(r) for r in z["ep_lengths"]]
            if "successes" in z:
                eval_cb.evaluations_successes = [list(r) for r in z["successes"]]
        eval_cb.n_calls = start // n_envs
        callbacks.append(eval_cb)
    resumes = [*extra.get("resumed_from", []), start] if resuming else []
    learned_before = float(ckpt.state.get("learn_time_s", 0.0)) if ckpt else 0.0

    def state() -> dict:
        return {"resumed_from": resumes, **({"curriculum_stages": [list(x) for x in schedule.stages]} if schedule else {})}

    def write_curve(path: Path) -> None:  # the checkpoint's copy, and the run's own progress.csv up to date
        text = curve.text()
        path.write_text(text)  # inside the checkpoint's folder, which is flushed and renamed as a whole
        curve.write(curve.csv_path, text, durable=False)  # a view of the run so far (the checkpoint's is the copy that counts)

    def files() -> dict:
        out = {common.CURVE_CSV: write_curve}
        if (run_dir / "evaluations.npz").exists():
            out["evaluations.npz"] = lambda p: shutil.copyfile(run_dir / "evaluations.npz", p)
        return out

    saver = None
    if freq > 0:
        saver = checkpoint.CheckpointCallback(run_dir, freq, keep=args.checkpoint_keep,
                                              replay_buffer=args.checkpoint_replay_buffer, extra=state, files=files,
                                              learn_time_s=learned_before, verbose=1)
        # after the curve's rows of the last step are in, before the next collection
        callbacks.append(saver)
    t_learn = time.perf_counter()
    try:
        checkpoint.continue_learning(model, total, callback=callbacks, progress_bar=args.progress_bar,
                                     tb_log_name=f"{args.algo}_{common.slug(args.env_id)}_s{args.seed}")
    finally:
        curve.flush()
    learn_s = time.perf_counter() - t_learn

    with common.atomic_path(run_dir / common.MODEL_FILE) as tmp:
        model.save(tmp)
    if isinstance(env, VecNormalize):
        with common.atomic_path(run_dir / common.VECNORM_FILE) as tmp:
            env.save(str(tmp))
    env.close()
    common.plot_curve(
        run_dir / common.CURVE_CSV, run_dir / common.CURVE_PNG, title=f"{args.algo.upper()} on {args.env_id} (seed {args.seed})",
        evaluations=run_dir / "evaluations.npz",
    )
    import stable_baselines3

    wall = time.perf_counter() - t0
    stats = {
        "wall_time_s": round(wall + (learned_before if ckpt else 0.0), 2),
        "learn_time_s": round(learn_s + learned_before, 2),
        # this process's CPU seconds (a resumed run's: since the resume), about its wall time on a core of its own
        "cpu_time_s": round(time.process_time() - cpu0, 2),
        "timesteps": int(model.num_timesteps),
        "steps_per_s": round((model.num_timesteps - start) / max(learn_s, 1e-9), 1),
        "episodes": len(curve.rows),
        **({"goal_curriculum": [list(x) for x in schedule.stages]} if schedule is not None else {}),
        "checkpoints": {"freq": freq, "keep": args.checkpoint_keep, "saved": len(saver.saves) if saver else 0,
                        "seconds": round(saver.seconds, 3) if saver else 0.0},
        **({"resumed_from": resumes} if resumes else {}),
        "python": platform.python_version(),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
    }
    common.atomic_write_text(run_dir / STATS_FILE, json.dumps(stats, indent=2) + "\n")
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
    argv = list(sys.argv[1:] if argv is None else argv)
    args = common.parse_args(Args, argv)
    run_dir = train(args, given=given_fields(argv))
    stats = json.loads((run_dir / STATS_FILE).read_text())
    ran = json.loads((run_dir / common.ARGS_FILE).read_text())  # a resumed run's own algo and ID, not the defaults
    print(f"trained {ran['algo']} on {ran['env_id']}: {stats['timesteps']} steps in {stats['learn_time_s']} s "
          f"({stats['steps_per_s']} steps/s)")
    print(f"run folder: {run_dir}")
    return run_dir


if __name__ == "__main__":
    main()
