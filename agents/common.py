"""Shared helpers of the agents/ scripts: arguments, hyperparameters, environments, curves.

The scripts (``train.py``, ``evaluate.py``, ``record.py``, ``demo.py``) follow CleanRL
(one readable script per job, a ``@dataclass Args`` whose fields carry docstrings) and
rl-baselines3-zoo (hyperparameters in YAML keyed by environment ID with a ``default:``
fallback; every run saves its config, arguments and command beside the model). This
module holds what they share, so each script reads top to bottom as its job.

Run the scripts from a checkout: ``python agents/train.py --help``. Importing
``polyworld`` registers every ``polyworld/...`` environment ID; other Gymnasium IDs
(``CartPole-v1``, ``Pendulum-v1``) work too.
"""

from __future__ import annotations

import inspect
import json
import math
import os
import re
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

#: The repository root (agents/ sits just below it).
REPO_ROOT = Path(__file__).resolve().parent.parent
#: Default folder of the runs (each run gets its own sub-folder).
RUNS_ROOT = REPO_ROOT / "runs"
#: The hyperparameter file beside the scripts.
HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams.yml"

# Files of a run folder (train.py writes them; evaluate.py and record.py read them).
MODEL_FILE = "model.zip"
VECNORM_FILE = "vecnormalize.pkl"
CONFIG_FILE = "config.yml"
ARGS_FILE = "args.json"
COMMAND_FILE = "command.txt"
CURVE_CSV = "progress.csv"
CURVE_PNG = "learning_curve.png"

#: Keys of a hyperparameter entry that configure the script, not the algorithm.
SCRIPT_KEYS = ("n_timesteps", "n_envs", "normalize", "env_kwargs", "vec_env", "noise_type", "noise_std", "policy",
               "train_env_kwargs", "goal_curriculum")


def ensure_repo_on_path() -> None:
    """Make ``import polyworld`` resolve to this checkout even without an install."""
    root = str(REPO_ROOT)
    if root not in sys.path:
        sys.path.insert(1, root)


ensure_repo_on_path()
from polyworld._io import atomic_path, atomic_write_text  # noqa: E402  (every result is written atomically)


# --------------------------------------------------------------------------- arguments
def parse_args(cls, argv=None, description: str | None = None):
    """Parse command-line arguments into the dataclass ``cls`` with tyro (as CleanRL does).

    Fields become ``--kebab-case`` flags, their docstrings the help texts; ``bool``
    fields are ``--flag/--no-flag``, ``X | None`` fields default to None and
    ``list[str]`` fields take zero or more values (``--hp a=1 b=2``).
    """
    import tyro

    return tyro.cli(cls, args=argv, description=description or (inspect.getdoc(cls) or "").split("\n\n")[0])


def parse_kv(pairs: list[str] | None, what: str) -> dict[str, Any]:
    """Turn ``["key=value", ...]`` into a dict, each value parsed as YAML (``3e-4``, ``[64, 64]``, ``true``)."""
    out: dict[str, Any] = {}
    for item in pairs or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"{what} (current value: {item!r}) must look like key=value, e.g. learning_rate=3e-4")
        out[key.strip()] = _numbers(yaml.safe_load(value))
    return out


def _numbers(x):
    """Turn strings that are floats in Python's syntax into floats (YAML 1.1 reads ``3e-4`` as a string)."""
    if isinstance(x, dict):
        return {k: _numbers(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_numbers(v) for v in x]
    if isinstance(x, str):
        try:
            return float(x)
        except ValueError:
            return x
    return x


# ------------------------------------------------------------------- hyperparameters
def load_hyperparams(algo: str, env_id: str, path: str | os.PathLike = HYPERPARAMS) -> tuple[dict, str]:
    """Return the hyperparameters of ``algo`` on ``env_id`` and the key they came from.

    The YAML file maps an algorithm name to entries keyed by environment ID, with a
    ``default:`` entry for every ID not listed (rl-baselines3-zoo's layout, one file)::

        ppo:
          default: {n_timesteps: 100000, ...}
          polyworld/Navigate-v0: {n_timesteps: 400000, ...}

    An ID's entry is merged over ``default`` (the ID's keys win).
    """
    with open(path) as fh:
        table = yaml.safe_load(fh) or {}
    if algo not in table:
        raise ValueError(f"algo (current value: {algo!r}) has no section in {path}; sections: {sorted(table)}")
    section = _numbers(table[algo] or {})
    hp = dict(section.get("default") or {})
    source = "default"
    if env_id in section:
        hp.update(section[env_id] or {})
        source = env_id
    return hp, source


def _schedule(value):
    """``"lin_3e-4"`` -> a linear schedule from 3e-4 to 0 (rl-zoo's notation); numbers pass through."""
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])

        def linear(progress_remaining: float) -> float:
            return progress_remaining * start

        return linear
    if isinstance(value, str):
        return float(value)
    return value


_ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU"}


def algo_kwargs(hp: dict, algo: str, env) -> dict:
    """Convert the algorithm's part of a hyperparameter entry into keyword arguments for SB3.

    Strings become objects here: ``lin_<x>`` schedules, ``activation_fn: tanh``, the HER
    replay buffer of ``algo == "her"``, and TD3/SAC action noise from ``noise_type`` and
    ``noise_std`` (``env`` gives the action dimension).
    """
    import torch.nn as nn
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    kw = {k: v for k, v in hp.items() if k not in SCRIPT_KEYS}
    for key in ("learning_rate", "clip_range"):
        if key in kw:
            kw[key] = _schedule(kw[key])
    pk = dict(kw.get("policy_kwargs") or {})
    if isinstance(pk.get("activation_fn"), str):
        name = pk["activation_fn"]
        if name not in _ACTIVATIONS:
            raise ValueError(f"activation_fn (current value: {name!r}) must be one of {sorted(_ACTIVATIONS)}")
        pk["activation_fn"] = getattr(nn, _ACTIVATIONS[name])
    if pk:
        kw["policy_kwargs"] = pk
    if algo == "her":
        from stable_baselines3 import HerReplayBuffer

        kw["replay_buffer_class"] = HerReplayBuffer
        kw.setdefault("replay_buffer_kwargs", {"n_sampled_goal": 4, "goal_selection_strategy": "future"})
    noise = hp.get("noise_type")
    if noise:
        n = int(np.prod(env.action_space.shape))
        sigma = float(hp.get("noise_std", 0.1)) * np.ones(n)
        if noise == "normal":
            kw["action_noise"] = NormalActionNoise(np.zeros(n), sigma)
        elif noise == "ornstein-uhlenbeck":
            kw["action_noise"] = OrnsteinUhlenbeckActionNoise(np.zeros(n), sigma)
        else:
            raise ValueError(f"noise_type (current value: {noise!r}) must be 'normal' or 'ornstein-uhlenbeck'")
    return kw


def algo_class(algo: str):
    """Return the SB3 class of ``algo`` (``her`` is SAC with a HER replay buffer; ``ppo_lstm``
    is sb3-contrib's RecurrentPPO, PPO with an LSTM policy, rl-baselines3-zoo's name for it)."""
    from stable_baselines3 import DQN, PPO, SAC, TD3

    if algo == "ppo_lstm":
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    classes = {"ppo": PPO, "sac": SAC, "td3": TD3, "dqn": DQN, "her": SAC}
    if algo not in classes:
        raise ValueError(f"algo (current value: {algo!r}) must be one of {list(ALGOS)}")
    return classes[algo]


ALGOS = ("ppo", "sac", "td3", "dqn", "her", "ppo_lstm")


# ---------------------------------------------------------------------- environments
def import_env_module(env_id: str) -> None:
    """Import what registers ``env_id``: polyworld for ``polyworld/...``, else ``module:ID``."""
    if env_id.startswith("polyworld/"):
        ensure_repo_on_path()
        import polyworld  # noqa: F401  (registers the IDs)


def make_env(env_id: str, seed: int | None = None, env_kwargs: dict | None = None, render_mode: str | None = None):
    """Make one Gymnasium environment (``gym.make``) for evaluation or recording."""
    import gymnasium as gym

    import_env_module(env_id)
    kwargs = dict(env_kwargs or {})
    if render_mode is not None:
        kwargs["render_mode"] = render_mode
    env = gym.make(env_id, **kwargs)
    if seed is not None:
        env.action_space.seed(seed)
    return env


#: Vector environment classes of make_vec: "native" is polyworld's batched
#: NavigateVectorEnv (one numba kernel steps them all) behind SB3VecEnv; "dummy" and
#: "subproc" are SB3's DummyVecEnv and SubprocVecEnv of single environments.
VEC_ENVS = ("native", "dummy", "subproc")


def default_vec_env(env_id: str) -> str:
    """The vector environment class used unless told otherwise: native for polyworld IDs, else dummy."""
    return "native" if env_id.startswith("polyworld/") else "dummy"


def make_vec(env_id: str, n_envs: int, seed: int, env_kwargs: dict | None = None, vec_env: str | None = None):
    """Make a monitored SB3 vector environment of ``n_envs`` environments, seeded ``seed, seed+1, ...``.

    ``vec_env`` (default :func:`default_vec_env`): ``native`` wraps
    ``gym.make_vec(env_id, num_envs=n_envs, parallel=False)`` (polyworld's
    NavigateVectorEnv, its registered ``max_episode_steps`` inside the kernel, serial
    kernels unless ``env_kwargs`` says otherwise) in
    :class:`polyworld.envs.vector.SB3VecEnv` and SB3's ``VecMonitor``; ``dummy`` and
    ``subproc`` build SB3's DummyVecEnv or SubprocVecEnv of ``gym.make`` copies, each
    with a Monitor (any Gymnasium ID).
    """
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    import_env_module(env_id)
    vec_env = vec_env or default_vec_env(env_id)
    if vec_env not in VEC_ENVS:
        raise ValueError(f"vec_env (current value: {vec_env!r}) must be one of {list(VEC_ENVS)}")
    if vec_env == "native":
        import gymnasium as gym

        vep = gym.spec(env_id).vector_entry_point
        if not (isinstance(vep, str) and vep.startswith("polyworld.")):
            raise ValueError(
                f"vec_env (current value: 'native') needs a polyworld ID (its vector entry point is NavigateVectorEnv); "
                f"{env_id!r} has vector entry point {vep!r}: use 'dummy' or 'subproc'"
            )
        from polyworld.envs.vector import SB3VecEnv

        # Serial kernels: the learner waits for every step anyway, and on a busy 2-core machine
        # waking the step's threads between torch updates costs more than it saves (bench/train.py).
        kw = {"parallel": False, **dict(env_kwargs or {})}
        venv = SB3VecEnv(gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **kw))
        venv.seed(seed)  # the first reset seeds environment i with seed + i
        return VecMonitor(venv)
    classes = {"dummy": DummyVecEnv, "subproc": SubprocVecEnv}
    kwargs = {}
    if vec_env == "subproc":
        kwargs["vec_env_kwargs"] = {"start_method": "fork" if sys.platform.startswith("linux") else "spawn"}
    return make_vec_env(
        env_id, n_envs=n_envs, seed=seed, env_kwargs=dict(env_kwargs or {}), vec_env_cls=classes[vec_env], **kwargs
    )


def slug(env_id: str) -> str:
    """A file-name-safe form of an environment ID: ``polyworld/Navigate-v0`` -> ``polyworld-Navigate-v0``."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", env_id).strip("-")


def resolve_run(path: str | os.PathLike) -> tuple[Path, dict]:
    """Return ``(run_dir, args)`` of a run folder or of the ``model.zip`` inside one."""
    p = Path(path)
    run_dir = p if p.is_dir() else p.parent
    model = run_dir / MODEL_FILE if p.is_dir() else p
    if not model.exists():
        raise FileNotFoundError(f"model (current value: {str(path)!r}) must be a run folder holding {MODEL_FILE} or a .zip file")
    args = {}
    if (run_dir / ARGS_FILE).exists():
        args = json.loads((run_dir / ARGS_FILE).read_text())
    return run_dir, args


def load_model(path: str | os.PathLike, env_id: str | None = None, algo: str | None = None, device: str = "cpu"):
    """Load a trained model and its VecNormalize statistics (or ``None``) from a run.

    A slim ``model.zip`` (``agents/slim.py``: no optimizer state, no critics) loads too.
    Returns ``(model, obs_rms_normalizer, args)`` where the normalizer is a
    :class:`~stable_baselines3.common.vec_env.VecNormalize` in evaluation mode (its
    ``normalize_obs`` is applied to single observations), or ``None``.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    run_dir, args = resolve_run(path)
    algo = algo or args.get("algo")
    if algo is None:
        raise ValueError(f"algo unknown for model {str(path)!r}: pass --algo (one of {list(ALGOS)})")
    env_id = env_id or args.get("env_id")
    model_file = Path(path) if Path(path).suffix == ".zip" else run_dir / MODEL_FILE
    env_kwargs = args.get("env_kwargs_resolved") or {}
    vecnorm = None
    env = None
    if (run_dir / VECNORM_FILE).exists() or algo == "her":
        env = DummyVecEnv([lambda: make_env(env_id, env_kwargs=env_kwargs)])
    if (run_dir / VECNORM_FILE).exists():
        vecnorm = VecNormalize.load(str(run_dir / VECNORM_FILE), env)
        vecnorm.training = False
        vecnorm.norm_reward = False
    import slim  # agents/slim.py: models without optimizer state or training-only networks

    cls = algo_class(algo)
    load = (lambda path, **kw: slim.load(cls, path, **kw)) if slim.is_slim(model_file) else cls.load
    model = load(str(model_file), env=env if algo == "her" else None, device=device)
    return model, vecnorm, args


# ---------------------------------------------------------------------- learning curve
def _callback_base():
    from stable_baselines3.common.callbacks import BaseCallback

    return BaseCallback


CURVE_HEADER = "timesteps,return,length,success"


def make_curve_callback(csv_path: str | os.PathLike, rows: list[tuple] | None = None):
    """Return an SB3 callback that logs ``(timesteps, return, length, success)`` per finished episode.

    It reads the ``episode`` entry that :class:`~stable_baselines3.common.monitor.Monitor`
    puts into the info of an episode's last step, and ``is_success`` of that info when the
    environment reports one (else the success column stays empty). The CSV is written
    (atomically) when training ends and on every ``flush``; ``write(path)`` writes it elsewhere
    (a checkpoint's copy).  ``rows`` are the rows of an earlier part of the run
    (:func:`read_curve_rows` of a checkpoint's copy): a resumed run's curve goes on from them.
    """
    BaseCallback = _callback_base()

    class CurveCallback(BaseCallback):
        def __init__(self):
            super().__init__(verbose=0)
            self.rows: list[tuple] = list(rows or [])
            self.csv_path = Path(csv_path)
            self._lines: list[str] = []  # the CSV lines of rows[:len(_lines)]

        def _on_step(self) -> bool:
            for info in self.locals.get("infos", ()):
                ep = info.get("episode")
                if ep is not None:
                    s = info.get("is_success")
                    self.rows.append(
                        (self.num_timesteps, float(ep["r"]), int(ep["l"]), "" if s is None else float(bool(s)))
                    )
            return True

        def text(self) -> str:
            # each row formatted once (a checkpoint writes the whole curve: thousands of rows)
            for r in self.rows[len(self._lines):]:
                self._lines.append(",".join(str(x) for x in r) + "\n")
            return CURVE_HEADER + "\n" + "".join(self._lines)

        def write(self, path: str | os.PathLike, text: str | None = None, durable: bool = True) -> None:
            atomic_write_text(path, self.text() if text is None else text, durable=durable)

        def flush(self) -> None:
            self.write(self.csv_path)

        def _on_training_end(self) -> None:
            self.flush()

    return CurveCallback()


#: Keys of a ``goal_curriculum`` entry and their defaults (``start`` has none).
CURRICULUM_DEFAULTS = {"start": None, "end": None, "fraction": 0.5, "stages": 10}


def goal_curriculum(spec) -> dict:
    """Check a hyperparameter entry's ``goal_curriculum`` and fill in its defaults.

    ``{start, end, fraction, stages}``: the cap on the drawn tasks' straight-line start-goal
    distance (``max_goal_distance`` of the training environments) starts at ``start``
    (world units) and grows in ``stages`` equal steps over the first ``fraction`` of the
    training steps to ``end``; ``end: null`` (the default) grows it to the world's diagonal
    and then lifts the cap: the environment's own distribution for the rest of training.
    """
    if not isinstance(spec, dict):
        raise ValueError(f"goal_curriculum (current value: {spec!r}) must be a mapping with keys {list(CURRICULUM_DEFAULTS)}")
    unknown = sorted(set(spec) - set(CURRICULUM_DEFAULTS))
    if unknown:
        raise ValueError(f"goal_curriculum has unknown keys {unknown}: the keys are {list(CURRICULUM_DEFAULTS)}")
    c = {**CURRICULUM_DEFAULTS, **spec}

    def number(key, ok, what):
        v = c[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not ok(v):
            raise ValueError(f"goal_curriculum {key} (current value: {v!r}) must be {what}")
        return float(v)

    c["start"] = number("start", lambda v: v > 0, "a positive number (world units)")
    if c["end"] is not None:
        c["end"] = number("end", lambda v: v >= c["start"], f"null or a number >= start ({c['start']})")
    c["fraction"] = number("fraction", lambda v: 0 < v <= 1, "a number in (0, 1]")
    if isinstance(c["stages"], bool) or not isinstance(c["stages"], int) or c["stages"] < 1:
        raise ValueError(f"goal_curriculum stages (current value: {c['stages']!r}) must be an integer >= 1")
    return c


def curriculum_cap(c: dict, timesteps: int, total: int, diagonal: float):
    """The distance cap of curriculum ``c`` (from :func:`goal_curriculum`) after ``timesteps`` of ``total``
    (``None``: no cap); ``diagonal`` is the world's, the growth's end when ``c["end"]`` is None."""
    stage = min(c["stages"], int(c["stages"] * timesteps / (c["fraction"] * total)))
    if stage == c["stages"]:
        return c["end"]
    end = diagonal if c["end"] is None else c["end"]
    return c["start"] + (max(end, c["start"]) - c["start"]) * stage / c["stages"]


def make_curriculum_callback(c: dict, total: int, env, timesteps: int = 0, stages: list | None = None):
    """Return an SB3 callback that applies curriculum ``c`` (:func:`goal_curriculum`) to the SB3
    vector environment ``env`` (polyworld environments, single or vector, through ``env_method``):
    ``set_goal_distances`` now, with the cap at ``timesteps`` (before the first reset draws any
    task), and whenever the cap of :func:`curriculum_cap` changes.  Its ``stages`` list holds
    ``(timesteps, cap)`` per change; a resumed run passes its step count and the ``stages`` it had."""
    BaseCallback = _callback_base()
    try:
        lo = float(env.get_attr("min_goal_distance")[0])
        (x0, y0), (x1, y1) = np.asarray(env.get_attr("world")[0].bounds, dtype=float).reshape(2, 2)
    except AttributeError as exc:
        raise ValueError("goal_curriculum needs a polyworld environment (min_goal_distance and world)") from exc
    if c["start"] < lo:
        raise ValueError(f"goal_curriculum start (current value: {c['start']!r}) must be at least the env's min_goal_distance ({lo})")
    diagonal = math.hypot(x1 - x0, y1 - y0)

    class CurriculumCallback(BaseCallback):
        def __init__(self):
            super().__init__(verbose=0)
            self.stages: list[tuple] = [tuple(s) for s in stages or []]
            self._apply(timesteps, force=True)

        def _apply(self, timesteps: int, force: bool = False) -> None:
            cap = curriculum_cap(c, timesteps, total, diagonal)
            same = bool(self.stages) and cap == self.stages[-1][1]
            if same and not force:
                return
            env.env_method("set_goal_distances", lo, cap)
            if not same:
                self.stages.append((int(timesteps), cap))

        def _on_step(self) -> bool:
            self._apply(self.num_timesteps)
            return True

    return CurriculumCallback()


def read_curve_rows(csv_path: str | os.PathLike) -> list[tuple]:
    """Read a ``progress.csv`` back into the rows of :func:`make_curve_callback`, exactly as written
    (``(timesteps, return, length, success)``, success ``""`` where the env gave none)."""
    lines = Path(csv_path).read_text().splitlines()
    if not lines or lines[0] != CURVE_HEADER:
        raise ValueError(f"{str(csv_path)!r} is not a learning curve: its first line must be {CURVE_HEADER!r}")
    out = []
    for line in lines[1:]:
        t, r, n, s = line.split(",")
        out.append((int(t), float(r), int(n), "" if s == "" else float(s)))
    return out


def read_curve(csv_path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a ``progress.csv`` into arrays (``success`` is NaN where the env gave none)."""
    rows = Path(csv_path).read_text().strip().splitlines()[1:]
    cols = list(zip(*(r.split(",") for r in rows))) if rows else [(), (), (), ()]
    tofl = lambda c: np.array([float(x) if x != "" else np.nan for x in c], dtype=float)  # noqa: E731
    return {"timesteps": tofl(cols[0]), "return": tofl(cols[1]), "length": tofl(cols[2]), "success": tofl(cols[3])}


def rolling_mean(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over the last ``window`` values (fewer at the start); NaNs are skipped."""
    out = np.full(len(x), np.nan)
    for i in range(len(x)):
        w = x[max(0, i - window + 1) : i + 1]
        w = w[~np.isnan(w)]
        if len(w):
            out[i] = w.mean()
    return out


def plot_curve(csv_path: str | os.PathLike, png_path: str | os.PathLike, title: str = "", window: int = 50,
               evaluations: str | os.PathLike | None = None) -> None:
    """Plot episode return and success rate against environment steps (trailing mean over ``window`` episodes).

    Training episodes are those of the exploring policy; when ``evaluations`` (SB3's
    ``evaluations.npz``) exists, the periodic deterministic evaluations are drawn too.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = read_curve(csv_path)
    ev = None
    if evaluations is not None and Path(evaluations).exists():
        z = np.load(evaluations)
        ev = {"timesteps": z["timesteps"], "return": z["results"].mean(axis=1),
              "success": z["successes"].mean(axis=1) if "successes" in z and z["successes"].size else None}
    has_success = bool(np.any(~np.isnan(c["success"])))
    fig, axes = plt.subplots(1, 2 if has_success else 1, figsize=(10 if has_success else 5.5, 3.8), squeeze=False)
    ax = axes[0, 0]
    if len(c["timesteps"]):
        ax.plot(c["timesteps"], c["return"], ".", ms=2, alpha=0.25, color="tab:blue", label="episode")
        ax.plot(c["timesteps"], rolling_mean(c["return"], window), color="tab:blue", label=f"mean of last {window}")
    if ev is not None:
        ax.plot(ev["timesteps"], ev["return"], "o-", ms=4, color="tab:red", label="deterministic evaluation")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode return")
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="lower right", fontsize=8)
    if has_success:
        ax = axes[0, 1]
        ax.plot(c["timesteps"], rolling_mean(c["success"], window), color="tab:green", label="training episodes")
        if ev is not None and ev["success"] is not None:
            ax.plot(ev["timesteps"], ev["success"], "o-", ms=4, color="tab:red", label="deterministic evaluation")
        ax.legend(loc="lower right", fontsize=8)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("environment steps")
        ax.set_ylabel(f"success rate (last {window} episodes)")
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    with atomic_path(png_path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)


def to_jsonable(x):
    """Make ``x`` JSON-serialisable (numpy scalars and arrays, tuples, paths)."""
    if isinstance(x, dict):
        return {str(k): to_jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, Path):
        return str(x)
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def step_timer(venv, clock=time.perf_counter):
    """``venv`` behind a pass-through wrapper whose ``seconds`` add up ``clock``'s time in ``step_async`` + ``step_wait``."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class StepTimer(VecEnvWrapper):
        def __init__(self, venv):
            super().__init__(venv)
            self.seconds = 0.0

        def reset(self):
            return self.venv.reset()

        def step_async(self, actions):
            t = clock()
            self.venv.step_async(actions)
            self.seconds += clock() - t

        def step_wait(self):
            t = clock()
            out = self.venv.step_wait()
            self.seconds += clock() - t
            return out

    return StepTimer(venv)


def interleaved_best(runners: dict, repeats: int) -> dict:
    """Best rate of each runner (a callable that returns a rate, higher is better) over ``repeats`` rounds, run
    round-robin so that the load of a shared machine hits all of them alike (``bench/envs.py``, ``bench/multi.py``)."""
    best = {k: 0.0 for k in runners}
    for _ in range(repeats):
        for k, run in runners.items():
            best[k] = max(best[k], run())
    return best
