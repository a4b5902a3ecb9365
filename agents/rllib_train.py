"""Train PPO on a polyworld ID with Ray RLlib: on one machine or on a Ray cluster.

RLlib's new API stack runs the package's own vector environment inside every
EnvRunner: ``env_runners(gym_env_vectorize_mode=VECTOR_ENTRY_POINT)`` makes each runner
call ``gym.make_vec(id, num_envs=num_envs_per_env_runner)``, which for a polyworld ID
returns a :class:`polyworld.envs.vector.NavigateVectorEnv`, so one runner steps all its
environments in one numba kernel call.

- The ID travels with its module prefix (``polyworld:polyworld/Navigate-v0``): Gymnasium
  imports ``polyworld`` in every remote worker, a fresh process, before it looks the ID
  up, and that import registers the IDs. A bare ``polyworld/...`` ID gets the prefix.
- Seeds: RLlib seeds EnvRunner ``k`` with ``seed + k`` and the vector environment seeds
  its environment ``i`` with ``s + i``, so runners would share seeds. The env gets
  ``seed_stride = num_envs_per_env_runner``: environment ``i`` of runner ``k`` is seeded
  ``(seed + k) * num_envs_per_env_runner + i``, distinct over all runners.
- Dict observations (``NavigateGoal-v0``) go through RLlib's ``FlattenObservations``
  env-to-module connector (the same flattening is applied in the evaluation here).
- numba cache: the workers of one machine share polyworld's own cache (beside the
  package's sources when that is writable, else the user's cache directory:
  :mod:`polyworld._numba`), the one that this install's tests, trainings and warm-up
  have filled, so a worker loads the kernels instead of compiling them again (an edit
  never loads stale machine code: polyworld stamps cached kernels with a hash of its
  sources). ``--numba-cache-dir`` gives every worker and the driver
  ``POLYWORLD_CACHE_DIR`` (and ``NUMBA_CACHE_DIR``) instead.
- Output in ``--run-dir``: a checkpoint (``checkpoint/``, every ``--checkpoint-freq``
  iterations, 10 by default, and at the end), ``progress.csv`` (one
  row per iteration, also printed as one line), ``runners.json`` (where each EnvRunner
  ran and what it stepped), ``eval.json`` (the metrics of ``agents/evaluate.py``:
  success rate, SPL, collisions, on held-out tasks drawn by the planner), ``args.json``
  and ``command.txt``.  Every file is written atomically (a temporary file, then a rename);
  a new checkpoint is written beside the old one and swapped in when complete.
- A killed run continues with ``--restore RUN_DIR`` (or ``RUN_DIR/checkpoint``): from the
  checkpoint's iteration up to ``--iterations`` in all, its progress.csv rows up to that
  iteration kept and the following ones appended (the same arguments otherwise).

Hyperparameters per ID live in ``agents/hyperparams.yml`` under ``rllib_ppo:`` (a
``default:`` and per-ID entries, as for ``train.py``); command-line values win.

Connecting (``--address``): none (and no ``RAY_ADDRESS``) starts a Ray instance on this
machine for the run; ``auto`` joins the cluster that ``ray start`` started on this
machine; ``HOST:PORT`` joins the cluster whose head listens there (see the README's
"Ray RLlib" section for the ``ray start`` commands).

Examples
--------
::

    python agents/rllib_train.py --env-id polyworld:polyworld/Navigate-v0 --num-env-runners 1
    python agents/rllib_train.py --address auto --num-env-runners 4 --num-envs-per-env-runner 64
    python agents/rllib_train.py --env-id polyworld:polyworld/NavigateGoal-v0 --iterations 2
"""

from __future__ import annotations

import csv
import json
import os
import shlex
import socket
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import common
import evaluate
import numpy as np

#: The command that installs what this script needs.
INSTALL = 'pip install -c constraints-rllib.txt -e ".[rllib]"'
#: The hyperparameter section of this script in agents/hyperparams.yml.
HP_SECTION = "rllib_ppo"
#: Keys of an ``rllib_ppo`` entry that configure the script (the rest go to ``PPOConfig.training``).
SCRIPT_KEYS = ("iterations", "num_envs_per_env_runner", "env_kwargs", "train_env_kwargs", "model", "lr_end")
#: Seconds to wait for a cluster's head before giving up (``--address HOST:PORT``).
CONNECT_TIMEOUT_S = 10.0


class UsageError(Exception):
    """Bad input: the script prints the message as one line and exits with status 2."""


@dataclass
class Args:
    """Train PPO on a polyworld ID with Ray RLlib (the native vector env in every EnvRunner), then evaluate it."""

    env_id: str = "polyworld:polyworld/Navigate-v0"
    """the environment ID with its module prefix (module:ID), so that remote workers register it"""
    address: str | None = None
    """Ray cluster to join: auto (the cluster of this machine's `ray start`), HOST:PORT of a head node, or none (default: $RAY_ADDRESS, else a Ray instance started for this run)"""
    num_env_runners: int = 1
    """remote EnvRunners (0: sample in the driver process)"""
    num_envs_per_env_runner: int | None = None
    """environments of each runner's vector env, stepped in one kernel call (default: hyperparams.yml)"""
    num_cpus_per_env_runner: int = 1
    """CPUs reserved by each EnvRunner (and its numba threads)"""
    iterations: int | None = None
    """training iterations (default: hyperparams.yml)"""
    seed: int = 0
    """seed of RLlib and of the environments (runner k, environment i: (seed + k) * num_envs_per_env_runner + i)"""
    env_kwargs: list[str] = field(default_factory=list)
    """keyword arguments of the environment (training and evaluation) as key=value"""
    train_env_kwargs: list[str] = field(default_factory=list)
    """keyword arguments for training only as key=value (default: hyperparams.yml), e.g. time_penalty=0.01"""
    hyperparams: list[str] = field(default_factory=list)
    """PPOConfig.training overrides as key=value, e.g. lr=3e-4 train_batch_size_per_learner=8192"""
    run_dir: str | None = None
    """output folder (default: runs/rllib_<env>_<seed>)"""
    checkpoint_freq: int = 10
    """save a checkpoint every this many iterations (and at the end; 0: only at the end)"""
    restore: str | None = None
    """continue from this checkpoint folder (or the run folder holding checkpoint/): up to --iterations in all"""
    eval_episodes: int = 100
    """evaluation episodes after training (0: none)"""
    eval_seed: int = 10_000
    """evaluation episode i runs held-out task fresh_task(seed = eval_seed + i), as agents/evaluate.py --tasks fresh"""
    eval_tasks: str = "fresh"
    """fresh: held-out tasks drawn by the planner; env: the ID's own reset(seed) tasks (fresh tasks from its own distribution)"""
    numba_cache_dir: str | None = None
    """numba cache directory of the driver and the workers (default: polyworld's own cache, which the workers of a machine share)"""
    num_cpus: int | None = None
    """CPUs of the Ray instance started for the run (no --address; default: all)"""
    torch_threads: int = 1
    """torch CPU threads of the learner (the driver)"""


# --------------------------------------------------------------------------- input checks
def require_ray():
    """Import ray (and RLlib); a missing install is a :class:`UsageError` naming the pip command."""
    try:
        import ray  # noqa: F401
        import ray.rllib  # noqa: F401
        import torch  # noqa: F401
    except ImportError as exc:
        raise UsageError(f"Ray RLlib is not installed (current value: {exc}): run `{INSTALL}` in the repository") from None
    return ray


def resolve_env_id(env_id: str) -> tuple[str, str]:
    """Return ``(prefixed, plain)`` for ``env_id``: ``polyworld:polyworld/Navigate-v0`` and ``polyworld/Navigate-v0``.

    A bare ``polyworld/...`` ID gets the ``polyworld:`` prefix; an ID that its module
    does not register is a :class:`UsageError` listing the valid ones.
    """
    import importlib

    import gymnasium as gym

    common.ensure_repo_on_path()
    import polyworld  # noqa: F401  (registers the IDs)

    module, sep, plain = env_id.rpartition(":")
    if not sep and plain.startswith("polyworld/"):
        module = "polyworld"
    from polyworld._registration import ENV_IDS

    valid = [f"polyworld:{i}" for i in ENV_IDS]
    if module:
        try:
            importlib.import_module(module)
        except ImportError:
            raise UsageError(f"env_id (current value: {env_id!r}) names module {module!r}, which does not import; valid IDs: {', '.join(valid)}") from None
    if plain not in gym.registry:
        raise UsageError(f"env_id (current value: {env_id!r}) is not a registered ID; valid IDs: {', '.join(valid)}")
    return (f"{module}:{plain}" if module else plain), plain


def check_address(address: str | None) -> str | None:
    """The address to join (``--address``, else ``$RAY_ADDRESS``, else None), probed when it is HOST:PORT.

    An unreachable head is a :class:`UsageError` within :data:`CONNECT_TIMEOUT_S`
    seconds instead of Ray's long retries.
    """
    address = address or os.environ.get("RAY_ADDRESS") or None
    if address is None or address == "auto" or address.startswith("ray://"):
        return address
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit():
        raise UsageError(f"address (current value: {address!r}) must be auto or HOST:PORT of a Ray head node (ray start --head prints it)")
    try:
        socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise UsageError(
            f"address (current value: {address!r}) does not answer ({exc.strerror or exc}): start the head with "
            f"`ray start --head --port={port}` there, or pass the address it printed (or --address auto on a node of the cluster)"
        ) from None
    return address


def check_args(args: Args) -> None:
    for name in ("num_env_runners", "checkpoint_freq", "eval_episodes"):
        v = getattr(args, name)
        if v < 0:
            raise UsageError(f"{name} (current value: {v!r}) must be an integer >= 0")
    for name in ("num_envs_per_env_runner", "iterations"):
        v = getattr(args, name)
        if v is not None and v < (0 if name == "iterations" else 1):
            raise UsageError(f"{name} (current value: {v!r}) must be an integer >= {0 if name == 'iterations' else 1}")
    if args.num_cpus_per_env_runner < 1:
        raise UsageError(f"num_cpus_per_env_runner (current value: {args.num_cpus_per_env_runner!r}) must be an integer >= 1")
    if args.eval_tasks not in evaluate.TASKS:
        raise UsageError(f"eval_tasks (current value: {args.eval_tasks!r}) must be one of {list(evaluate.TASKS)}")


# --------------------------------------------------------------------------- numba cache
def numba_cache_dir(arg: str | None) -> str | None:
    """The numba cache directory asked for: ``arg`` resolved, else None (polyworld's own cache).

    polyworld stamps its cached kernels with a hash of all its sources
    (:mod:`polyworld._numba`), so one directory serves every version of the code.
    """
    return str(Path(arg).expanduser().resolve()) if arg else None


def cache_env_vars(cache_dir: str | None) -> dict[str, str]:
    """The variables that point polyworld's and numba's caches at ``cache_dir`` (none for None)."""
    return {} if cache_dir is None else {"NUMBA_CACHE_DIR": cache_dir, "POLYWORLD_CACHE_DIR": cache_dir}


def worker_env_vars(cache_dir: str | None, threads: int) -> dict[str, str]:
    """Environment variables of every Ray worker: numba's thread count, and the numba cache when one is asked for."""
    return {"NUMBA_NUM_THREADS": str(threads), **cache_env_vars(cache_dir)}


def kernel_cache_dir() -> str | None:
    """Where this process caches polyworld's kernels: the folder of its 2D GJK kernel's cache (None without the JIT)."""
    from polyworld.geometry import gjk

    stats = getattr(gjk._gjk2d_range, "stats", None)
    return None if stats is None else str(stats.cache_path)


def connect(address: str | None, env_vars: dict[str, str], num_cpus: int | None):
    """``ray.init`` with the workers' environment variables; a cluster that refuses is a :class:`UsageError`."""
    import ray

    runtime_env = {"env_vars": env_vars}
    try:
        if address is None:
            # a single-machine instance listens on the loopback interface only
            return ray.init(num_cpus=num_cpus, include_dashboard=False, runtime_env=runtime_env,
                            _node_ip_address="127.0.0.1")
        return ray.init(address=address, runtime_env=runtime_env)
    except ConnectionError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UsageError(
            f"address (current value: {address!r}) reaches no Ray cluster ({first}): start one with `ray start --head` "
            f"(then --address auto on that machine, or HOST:PORT from elsewhere)"
        ) from None


# --------------------------------------------------------------------------- config
def load_hyperparams(plain_id: str) -> dict:
    hp, _ = common.load_hyperparams(HP_SECTION, plain_id)
    return hp


#: Attribute of an EnvRunner counting the env steps it sampled (set by the callback below).
STEP_COUNTER = "polyworld_env_steps"


def _success_callback_class():
    from ray.rllib.callbacks.callbacks import RLlibCallback

    class EpisodeMetrics(RLlibCallback):
        """Log each finished training episode's success and collision (from its last infos); count each runner's steps."""

        def on_sample_end(self, *, env_runner=None, samples=(), **kwargs):
            if env_runner is not None:
                n = sum(len(e) for e in samples)
                setattr(env_runner, STEP_COUNTER, getattr(env_runner, STEP_COUNTER, 0) + n)

        def on_episode_end(self, *, episode, metrics_logger=None, **kwargs):
            infos = episode.get_infos(-1)
            if metrics_logger is None or not isinstance(infos, dict):
                return
            if "is_success" in infos:
                metrics_logger.log_value("success", float(bool(infos["is_success"])), reduce="mean", window=200)
            if "collided" in infos:
                metrics_logger.log_value("collided_at_end", float(bool(infos["collided"])), reduce="mean", window=200)

    return EpisodeMetrics


def _flatten_connector(env, spaces, device):
    from ray.rllib.connectors.env_to_module import FlattenObservations

    return FlattenObservations()


def build_config(args: Args, prefixed: str, plain: str, hp: dict):
    """The PPOConfig of the run."""
    import gymnasium as gym
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    from polyworld._registration import VECTOR_ENTRY_POINT

    if __name__ != "__main__":
        # imported (tests, bench/rllib.py): ship this module's functions to the workers by
        # value, since agents/ is no package that a worker could import
        import ray.cloudpickle

        ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    n = int(args.num_envs_per_env_runner or hp.get("num_envs_per_env_runner", 64))
    env_kwargs = {**(hp.get("env_kwargs") or {}), **common.parse_kv(args.env_kwargs, "--env-kwargs")}
    train_kwargs = {**(hp.get("train_env_kwargs") or {}), **common.parse_kv(args.train_env_kwargs, "--train-env-kwargs")}
    env_config = {**env_kwargs, **train_kwargs}
    if gym.spec(plain).vector_entry_point == VECTOR_ENTRY_POINT:
        env_config["seed_stride"] = n  # polyworld's vector env (other IDs' vector envs take no such argument)
    training = {k: v for k, v in hp.items() if k not in SCRIPT_KEYS}
    training.update(common.parse_kv(args.hyperparams, "--hyperparams"))
    iterations = int(args.iterations if args.iterations is not None else hp.get("iterations", 20))
    if "lr_end" in hp and "lr" in training and not isinstance(training["lr"], list):
        # a linear schedule over the run's steps, [[timestep, value], ...]
        total = iterations * int(training.get("train_batch_size_per_learner", 4000))
        training["lr"] = [[0, float(training["lr"])], [max(total, 1), float(hp["lr_end"])]]
    model = dict(hp.get("model") or {})

    single = gym.make(plain, **env_kwargs)
    is_dict = isinstance(single.observation_space, gym.spaces.Dict)
    single.close()
    runners = dict(
        num_env_runners=args.num_env_runners,
        num_envs_per_env_runner=n,
        num_cpus_per_env_runner=args.num_cpus_per_env_runner,
        gym_env_vectorize_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT,
        rollout_fragment_length="auto",
    )
    if is_dict:
        runners["env_to_module_connector"] = _flatten_connector
    config = (
        PPOConfig()
        .environment(prefixed, env_config=env_config)
        .env_runners(**runners)
        .learners(num_learners=0)
        .training(**training)
        .rl_module(model_config=DefaultModelConfig(**model))
        .callbacks(_success_callback_class())
        .debugging(seed=args.seed, log_level="ERROR")
        .reporting(metrics_num_episodes_for_smoothing=200)
    )
    return config, {"num_envs_per_env_runner": n, "iterations": iterations, "env_kwargs": env_kwargs,
                    "train_env_kwargs": train_kwargs, "training": training, "model": model, "dict_obs": is_dict}


# --------------------------------------------------------------------------- runners
def _runner_report(runner) -> dict:
    """What one EnvRunner runs (called inside it): node, process, vector env class and size, seed."""
    import ray

    env = getattr(runner, "env", None)
    base = getattr(env, "unwrapped", env)
    ctx = ray.get_runtime_context()
    return {
        "worker_index": runner.worker_index,
        "env_steps_sampled": int(getattr(runner, STEP_COUNTER, 0)),
        "node_id": ctx.get_node_id(),
        "node_ip": ray.util.get_node_ip_address(),
        "pid": os.getpid(),
        "env_class": None if base is None else f"{type(base).__module__}.{type(base).__qualname__}",
        "num_envs": None if base is None else int(base.num_envs),
        "seed_stride": getattr(base, "seed_stride", None),
        "runner_seed": getattr(runner, "_seed", None),
        "numba_cache_dir": kernel_cache_dir(),
        "numba_threads": __import__("numba").get_num_threads(),
    }


def runner_reports(algo, remote: bool) -> list[dict]:
    reports = algo.env_runner_group.foreach_env_runner(_runner_report, local_env_runner=not remote)
    return [r for r in reports if r["env_class"] is not None]


# --------------------------------------------------------------------------- evaluation
def make_act(module, observation_space):
    """``act(obs) -> action`` of the RLModule's deterministic action (the env-to-module flattening applied)."""
    import gymnasium as gym
    import torch
    from ray.rllib.core.columns import Columns
    from ray.rllib.utils.numpy import flatten_inputs_to_1d_tensor
    from ray.rllib.utils.spaces.space_utils import get_base_struct_from_space

    struct = get_base_struct_from_space(observation_space) if isinstance(observation_space, gym.spaces.Dict) else None
    dist_cls = module.get_inference_action_dist_cls()

    def act(obs):
        x = flatten_inputs_to_1d_tensor(obs, struct, batch_axis=False) if struct is not None else obs
        batch = {Columns.OBS: torch.as_tensor(np.asarray(x, dtype=np.float32)[None])}
        with torch.no_grad():
            out = module.forward_inference(batch)
            action = dist_cls.from_logits(out[Columns.ACTION_DIST_INPUTS]).to_deterministic().sample()
        a = action[0].numpy()
        return int(a) if a.ndim == 0 else a

    return act


def evaluate_module(module, plain: str, env_kwargs: dict, n_episodes: int, seed: int, tasks: str) -> dict:
    """The metrics of ``agents/evaluate.py`` for the module's deterministic policy (episode i: seed + i)."""
    env = common.make_env(plain, seed=seed, env_kwargs=env_kwargs)
    act = make_act(module, env.observation_space)
    t0 = time.perf_counter()
    records = []
    for i in range(n_episodes):
        options = evaluate.fresh_task(env, seed + i) if tasks == "fresh" else None
        records.append(evaluate.run_episode(env, act, seed + i, options))
    env.close()
    summary = evaluate.summarize(records)
    summary["wall_time_s"] = round(time.perf_counter() - t0, 2)
    return common.to_jsonable({"env_id": plain, "n_episodes": n_episodes, "seed": seed, "tasks": tasks,
                               "env_kwargs": env_kwargs, "policies": {"rllib_ppo": summary},
                               "episodes": {"rllib_ppo": records}})


# --------------------------------------------------------------------------- training
PROGRESS_COLUMNS = ("iteration", "env_steps", "episodes", "return_mean", "length_mean", "success", "steps_per_s", "time_s")


def _get(d, *keys, default=float("nan")):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return default
        d = d[k]
    return d


def progress_row(it: int, result: dict, t_iter: float, t_total: float, prev_steps: int) -> dict:
    er = result.get("env_runners", {})
    steps = int(_get(er, "num_env_steps_sampled_lifetime", default=0) or 0)
    return {
        "iteration": it,
        "env_steps": steps,
        "episodes": int(_get(er, "num_episodes_lifetime", default=0) or 0),
        "return_mean": float(_get(er, "episode_return_mean")),
        "length_mean": float(_get(er, "episode_len_mean")),
        "success": float(_get(er, "success")),
        "steps_per_s": (steps - prev_steps) / t_iter if t_iter > 0 else float("nan"),
        "time_s": t_total,
    }


CHECKPOINT_DIR = "checkpoint"
#: The script's own record in a checkpoint folder: the iteration and env steps it was saved at.
CHECKPOINT_STATE = "polyworld_state.json"


def save_checkpoint(algo, run_dir: Path, iteration: int, env_steps: int) -> Path:
    """Save ``algo`` as ``run_dir/checkpoint``, atomically: into a new folder beside it, then swapped in.

    A kill during the save leaves the previous checkpoint whole; one between the two renames
    of the swap leaves it as ``.checkpoint.old-*``, which :func:`find_checkpoint` takes back.
    """
    import secrets
    import shutil

    final = run_dir / CHECKPOINT_DIR
    token = secrets.token_hex(4)
    tmp, old = run_dir / f".{CHECKPOINT_DIR}.new-{token}", run_dir / f".{CHECKPOINT_DIR}.old-{token}"
    try:
        algo.save_to_path(str(tmp.resolve()))
        common.atomic_write_text(tmp / CHECKPOINT_STATE, json.dumps({"iteration": iteration, "env_steps": env_steps}) + "\n")
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if final.exists():
        os.replace(final, old)
    os.replace(tmp, final)
    shutil.rmtree(old, ignore_errors=True)
    for stale in run_dir.glob(f".{CHECKPOINT_DIR}.new-*"):  # saves that a kill interrupted
        shutil.rmtree(stale, ignore_errors=True)
    return final


def find_checkpoint(path: str | os.PathLike) -> Path:
    """The checkpoint folder that ``--restore PATH`` means: PATH itself, or PATH/checkpoint for a run
    folder (or the previous checkpoint that a kill during a swap left as ``.checkpoint.old-*``)."""
    p = Path(path)
    if (p / CHECKPOINT_DIR).is_dir():  # a run folder
        return p / CHECKPOINT_DIR
    run_dir = p.parent if p.name == CHECKPOINT_DIR else p
    olds = sorted(run_dir.glob(f".{CHECKPOINT_DIR}.old-*")) if run_dir.is_dir() else []
    if olds and not (run_dir / CHECKPOINT_DIR).exists():  # a kill between the two renames of a swap
        os.replace(olds[-1], run_dir / CHECKPOINT_DIR)
        return run_dir / CHECKPOINT_DIR
    if p.is_dir():  # a checkpoint folder itself
        return p
    raise UsageError(f"restore (current value: {str(path)!r}) must be a checkpoint folder or a run folder holding "
                     f"{CHECKPOINT_DIR}/: no such folder")


def previous_rows(ckpt: Path, iteration: int) -> list[dict]:
    """The progress.csv rows (iterations 1 .. ``iteration``) of the run that saved the checkpoint ``ckpt``."""
    f = ckpt.parent / "progress.csv"
    if not f.exists():
        return []
    with open(f, newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r.get("iteration", "").isdigit() and int(r["iteration"]) <= iteration]
    return rows


def write_progress(path: Path, rows: list[dict]) -> None:
    """Write the progress rows as a CSV, atomically (the whole file each iteration: a few hundred rows)."""
    import io

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=PROGRESS_COLUMNS)
    w.writeheader()
    w.writerows(rows)
    common.atomic_write_text(path, buf.getvalue())


def format_progress(row: dict, iterations: int) -> str:
    return (f"iter {row['iteration']:>3}/{iterations}  steps {row['env_steps']:>9,}  return {row['return_mean']:7.2f}  "
            f"length {row['length_mean']:6.1f}  success {row['success']:.2f}  {row['steps_per_s']:8,.0f} steps/s  "
            f"{row['time_s']:7.1f} s")


def train(args: Args, command: str | None = None) -> dict:
    """Train (and evaluate) as the command line asks; returns the run's summary (also ``summary.json``)."""
    check_args(args)
    cache_dir = numba_cache_dir(args.numba_cache_dir)
    if cache_dir is not None:  # before this process imports polyworld: its kernels find their cache at import
        Path(cache_dir).mkdir(parents=True, exist_ok=True)
        os.environ.update(cache_env_vars(cache_dir))
    prefixed, plain = resolve_env_id(args.env_id)
    address = check_address(args.address)
    require_ray()
    import ray
    import torch

    torch.set_num_threads(args.torch_threads)
    hp = load_hyperparams(plain)
    run_dir = Path(args.run_dir or common.RUNS_ROOT / f"rllib_{common.slug(plain)}_{args.seed}")
    run_dir.mkdir(parents=True, exist_ok=True)
    restore = find_checkpoint(args.restore) if args.restore else None
    common.atomic_write_text(run_dir / common.ARGS_FILE, json.dumps(asdict(args), indent=2) + "\n")
    common.atomic_write_text(run_dir / common.COMMAND_FILE, (command or shlex.join([sys.executable, *sys.argv])) + "\n")

    env_vars = worker_env_vars(cache_dir, args.num_cpus_per_env_runner)
    config, resolved = build_config(args, prefixed, plain, hp)
    iterations = resolved["iterations"]
    common.atomic_write_text(run_dir / "config.json", json.dumps(common.to_jsonable(resolved), indent=2) + "\n")

    t0 = time.perf_counter()
    connect(address, env_vars, args.num_cpus)
    summary: dict = {"env_id": prefixed, "address": address, "ray_version": ray.__version__, "numba_cache_dir": kernel_cache_dir(),
                     "nodes": len([n for n in ray.nodes() if n.get("Alive")]), **resolved}
    algo = None
    try:
        algo = config.build_algo()
        start, rows, prev, t_before = 0, [], 0, 0.0
        if restore is not None:
            algo.restore_from_path(str(restore.resolve()))
            state_file = restore / CHECKPOINT_STATE
            state = json.loads(state_file.read_text()) if state_file.exists() else {}
            start = int(state.get("iteration", algo.iteration))
            rows = previous_rows(restore, start)
            prev = int(rows[-1]["env_steps"]) if rows else int(state.get("env_steps", 0))
            t_before = float(rows[-1]["time_s"]) if rows else 0.0
            summary["restored_from"] = {"checkpoint": str(restore), "iteration": start, "env_steps": prev}
            print(f"restored {restore} at iteration {start} ({prev:,} env steps)", flush=True)
        summary["build_s"] = round(time.perf_counter() - t0, 2)
        steps0 = prev
        t_train = time.perf_counter()
        ckpt = run_dir / CHECKPOINT_DIR
        for it in range(start + 1, iterations + 1):
            ti = time.perf_counter()
            result = algo.train()
            row = progress_row(it, result, time.perf_counter() - ti, t_before + time.perf_counter() - t_train, prev)
            prev = row["env_steps"]
            rows.append(row)
            write_progress(run_dir / "progress.csv", rows)
            print(format_progress(row, iterations), flush=True)
            if args.checkpoint_freq and it % args.checkpoint_freq == 0 and it < iterations:
                save_checkpoint(algo, run_dir, it, prev)
        summary["train_s"] = round(time.perf_counter() - t_train, 2)
        summary["env_steps"] = prev
        summary["steps_per_s"] = round((prev - steps0) / summary["train_s"], 1) if summary["train_s"] > 0 else None
        # runners.json: after training, with the steps each runner sampled
        reports = runner_reports(algo, remote=args.num_env_runners > 0)
        common.atomic_write_text(run_dir / "runners.json", json.dumps(common.to_jsonable(reports), indent=2) + "\n")
        summary["runners"] = reports
        save_checkpoint(algo, run_dir, max(start, iterations), prev)
        summary["checkpoint"] = str(ckpt)
        print(f"checkpoint: {ckpt}", flush=True)
        if args.eval_episodes:
            result = evaluate_module(algo.get_module(), plain, resolved["env_kwargs"], args.eval_episodes, args.eval_seed,
                                     args.eval_tasks)
            common.atomic_write_text(run_dir / "eval.json", json.dumps(result, indent=2) + "\n")
            print(evaluate.format_table(result), flush=True)
            summary["eval"] = result["policies"]["rllib_ppo"]
    finally:
        if algo is not None:
            algo.stop()
        ray.shutdown()
    summary["wall_s"] = round(time.perf_counter() - t0, 2)
    common.atomic_write_text(run_dir / "summary.json", json.dumps(common.to_jsonable(summary), indent=2) + "\n")
    print(f"saved: {run_dir}", flush=True)
    return summary


def main(argv=None) -> dict:
    args = common.parse_args(Args, argv)
    try:
        return train(args)
    except UsageError as exc:
        print(f"rllib_train.py: {exc}", file=sys.stderr, flush=True)
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
