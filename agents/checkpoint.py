"""Checkpoints of a stable-baselines3 training run, and the continuation of a killed one.

A checkpoint is a folder ``<run_dir>/checkpoints/step_<timesteps>/`` holding what a
continuation needs, each part through SB3's own mechanism:

* ``model.zip``: ``model.save``, the weights, the optimizers' states and ``num_timesteps`` (so
  the learning-rate and clip-range schedules go on where they stopped);
* ``vecnormalize.pkl``: ``VecNormalize.save``, the running statistics (when the env normalizes);
* ``replay_buffer.pkl``: SB3's pickled replay buffer (off-policy algorithms, when asked), cut to
  its filled slots (a buffer filled to a fifth pickles a fifth of its capacity); its size is
  in ``state.json`` and printed at each save;
* ``rng.pkl``: the states of Python's, numpy's and torch's global generators;
* ``state.json``: the step count, the time trained so far and the caller's ``extra``
  (train.py: the goal curriculum's stages), written last;
* the caller's ``files`` (train.py: ``progress.csv``, ``evaluations.npz``).

The folder is written as ``checkpoints/.step_<timesteps>.tmp-<random>/`` and renamed into
place when complete, so a kill during a save leaves the previous checkpoints as they were
and :func:`latest_checkpoint` never returns half of one.  After each save all but the last
``keep`` checkpoints are removed.

API
---
:class:`CheckpointCallback`
    an SB3 callback: ``CheckpointCallback(run_dir, freq, keep=2, replay_buffer=False,
    extra=lambda: {...}, files=lambda: {name: writer})`` saves at the first rollout start
    at or after every multiple of ``freq`` environment steps (after the previous update,
    before the next collection: nothing collected is lost); ``saves`` lists
    ``(timesteps, seconds)`` per save.
:func:`save_checkpoint`
    the same save, called by hand.
:func:`latest_checkpoint`, :func:`list_checkpoints`
    the complete checkpoints of a run, as :class:`Checkpoint` records.
:func:`load_checkpoint`
    the model back (``env`` attached, replay buffer and RNG states restored), ready for
    :func:`continue_learning`.
:func:`load_vecnormalize`
    a new vector environment wrapped in the checkpoint's VecNormalize statistics.
:func:`continue_learning`
    ``model.learn`` up to ``total_timesteps`` in all, counting on from the checkpoint
    (SB3's ``reset_num_timesteps=False``).
:func:`save_replay_buffer`, :func:`load_replay_buffer`
    SB3's pickled replay buffer, cut to its filled slots and made whole again.
:func:`differences`, :class:`ResumeError`
    which settings of a resumed run differ from those it was started with.

A resume, in full (what ``agents/train.py --resume`` does)::

    ckpt = checkpoint.latest_checkpoint(run_dir)
    env = checkpoint.load_vecnormalize(ckpt, make_vec(...))   # or the plain env
    model = checkpoint.load_checkpoint(ckpt, PPO, env)
    cb = checkpoint.CheckpointCallback(run_dir, freq)
    checkpoint.continue_learning(model, total_timesteps, callback=[cb, ...])
"""

from __future__ import annotations

import json
import os
import pickle
import random
import re
import secrets
import shutil
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import common
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

#: The folder of a run's checkpoints.
CHECKPOINTS_DIR = "checkpoints"
MODEL_FILE = "model.zip"
VECNORM_FILE = "vecnormalize.pkl"
REPLAY_FILE = "replay_buffer.pkl"
RNG_FILE = "rng.pkl"
STATE_FILE = "state.json"
#: Checkpoints kept by default (the newest ones).
DEFAULT_KEEP = 2
#: Version of the checkpoint layout (state.json's ``format``).
FORMAT = 1

_NAME = re.compile(r"^step_(\d+)$")


class ResumeError(ValueError):
    """A run cannot be resumed as asked: the message names what differs or what is missing."""


@dataclass
class Checkpoint:
    """One complete checkpoint folder."""

    path: Path
    """the folder, ``<run_dir>/checkpoints/step_<timesteps>``"""
    timesteps: int
    """environment steps trained when it was saved"""
    state: dict = field(default_factory=dict)
    """the contents of ``state.json`` (``extra`` holds the caller's)"""

    def file(self, name: str) -> Path | None:
        """The path of ``name`` in the checkpoint, or None when it holds no such file."""
        p = self.path / name
        return p if p.exists() else None

    @property
    def extra(self) -> dict:
        return self.state.get("extra", {})


# --------------------------------------------------------------------------- saving
def _rng_states() -> dict:
    import torch

    return {"random": random.getstate(), "numpy": np.random.get_state(), "torch": torch.random.get_rng_state()}


def replay_buffer_size(model) -> dict:
    """``{"transitions", "capacity", "bytes"}`` of an off-policy model's replay buffer (bytes: its arrays at full capacity)."""
    buf = model.replay_buffer
    n_envs = getattr(buf, "n_envs", 1)
    nbytes = sum(a.nbytes for _, a in _buffer_arrays(buf))
    return {"transitions": int(buf.size()) * n_envs, "capacity": int(buf.buffer_size) * n_envs, "bytes": int(nbytes)}


def _buffer_arrays(buf):
    """``(path, array)`` of the replay buffer's per-slot arrays, those of shape ``(buffer_size, n_envs, ...)``;
    ``path`` is ``(attribute,)`` or ``(attribute, key)`` for a Dict observation's arrays."""
    for name, v in vars(buf).items():
        if isinstance(v, np.ndarray) and v.ndim >= 2 and v.shape[0] == buf.buffer_size:
            yield (name,), v
        elif isinstance(v, dict):
            for k, a in v.items():
                if isinstance(a, np.ndarray) and a.ndim >= 2 and a.shape[0] == buf.buffer_size:
                    yield (name, k), a


def _set(buf, path: tuple, value) -> None:
    if len(path) == 1:
        setattr(buf, path[0], value)
    else:
        getattr(buf, path[0])[path[1]] = value


#: The attribute that marks a replay buffer pickled cut to its filled slots (the capacity and the cut arrays).
_CUT = "_checkpoint_cut"


def save_replay_buffer(model, path: Path) -> None:
    """Pickle the model's replay buffer as SB3's ``save_replay_buffer`` does, but only its filled slots.

    A buffer that is not full holds its data in slots ``0 .. pos - 1``: the pickled copy holds
    those, and :func:`load_replay_buffer` makes the empty rest again.  A full one is pickled whole.
    """
    import copy

    from stable_baselines3.common.save_util import save_to_pkl

    buf = model.replay_buffer
    if buf.full:
        save_to_pkl(path, buf, 0)
        return
    clone = copy.copy(buf)
    for k, v in vars(buf).items():
        if isinstance(v, dict):  # the Dict observations' arrays: a dict of the clone's own
            setattr(clone, k, dict(v))
    cut = list(_buffer_arrays(buf))
    for p, a in cut:
        _set(clone, p, a[: buf.pos])
    setattr(clone, _CUT, {"capacity": buf.buffer_size, "paths": [p for p, _ in cut]})
    save_to_pkl(path, clone, 0)


def load_replay_buffer(model, path: Path) -> None:
    """Load a replay buffer written by :func:`save_replay_buffer` into ``model``: a cut buffer's empty slots
    made again, then SB3's ``load_replay_buffer`` (which also attaches a HER buffer to the env)."""
    import io

    from stable_baselines3.common.save_util import load_from_pkl

    buf = load_from_pkl(path, 0)
    cut = vars(buf).pop(_CUT, None)
    if cut is None:
        model.load_replay_buffer(path)
        return
    for p in cut["paths"]:
        a = getattr(buf, p[0]) if len(p) == 1 else getattr(buf, p[0])[p[1]]
        full = np.zeros((cut["capacity"], *a.shape[1:]), dtype=a.dtype)
        full[: len(a)] = a
        _set(buf, p, full)
    model.load_replay_buffer(io.BytesIO(pickle.dumps(buf, protocol=pickle.HIGHEST_PROTOCOL)))


def save_checkpoint(run_dir: str | os.PathLike, model, *, replay_buffer: bool = False, extra: dict | None = None,
                    files: dict[str, Callable[[Path], Any]] | None = None, keep: int = DEFAULT_KEEP,
                    learn_time_s: float = 0.0, durable: bool = True) -> Checkpoint:
    """Save a checkpoint of ``model`` (at its ``num_timesteps``) into ``run_dir/checkpoints``; return it.

    Parameters
    ----------
    run_dir
        The run's folder.
    model
        An SB3 algorithm; its VecNormalize wrapper (``model.get_vec_normalize_env()``), if any,
        is saved too.
    replay_buffer
        Save an off-policy model's replay buffer (ignored for on-policy ones).
    extra
        JSON-serialisable state of the caller, given back as :attr:`Checkpoint.extra`.
    files
        More files: ``{name: writer}``, each ``writer(path)`` writing the file ``name`` at ``path``
        (a plain write: the folder is renamed into place only when complete).
    keep
        Keep this many newest checkpoints (at least 1), removing older ones after the save.
    learn_time_s
        Seconds trained so far (kept in ``state.json``: a resumed run adds to it).
    durable
        Flush the files to disk before the folder is renamed into place (a power cut as well as a kill).
    """
    ckpt, tmp = write_checkpoint(run_dir, model, replay_buffer=replay_buffer, extra=extra, files=files,
                                 learn_time_s=learn_time_s, keep=keep)
    finish_checkpoint(tmp, ckpt, keep=keep, durable=durable)
    return ckpt


def write_checkpoint(run_dir: str | os.PathLike, model, *, replay_buffer: bool = False, extra: dict | None = None,
                     files: dict[str, Callable[[Path], Any]] | None = None, learn_time_s: float = 0.0,
                     keep: int = DEFAULT_KEEP) -> tuple[Checkpoint, Path]:
    """The first half of :func:`save_checkpoint`: write every file into a temporary folder beside the
    checkpoints; return the checkpoint it will be and that folder, for :func:`finish_checkpoint`."""
    if isinstance(keep, bool) or not isinstance(keep, int) or keep < 1:
        raise ValueError(f"keep (current value: {keep!r}) must be an integer >= 1 (the newest checkpoints kept)")
    root = Path(run_dir) / CHECKPOINTS_DIR
    root.mkdir(parents=True, exist_ok=True)
    steps = int(model.num_timesteps)
    tmp = root / f".step_{steps:012d}.tmp-{secrets.token_hex(4)}"
    tmp.mkdir()
    try:
        model.save(tmp / MODEL_FILE)
        vecnorm = model.get_vec_normalize_env()
        if vecnorm is not None:
            vecnorm.save(str(tmp / VECNORM_FILE))
        state: dict = {"format": FORMAT, "timesteps": steps, "saved": time.strftime("%Y-%m-%d %H:%M:%S"),
                       "learn_time_s": round(float(learn_time_s), 3), "algo": type(model).__name__,
                       "vecnormalize": vecnorm is not None, "replay_buffer": None, "extra": extra or {}}
        if replay_buffer and getattr(model, "replay_buffer", None) is not None:
            save_replay_buffer(model, tmp / REPLAY_FILE)
            state["replay_buffer"] = {**replay_buffer_size(model), "file_bytes": (tmp / REPLAY_FILE).stat().st_size}
        with open(tmp / RNG_FILE, "wb") as fh:
            pickle.dump(_rng_states(), fh)
        for name, writer in (files or {}).items():
            writer(tmp / name)
        (tmp / STATE_FILE).write_text(json.dumps(common.to_jsonable(state), indent=2) + "\n")
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return Checkpoint(root / f"step_{steps:012d}", steps, state), tmp


def finish_checkpoint(tmp: Path, ckpt: Checkpoint, keep: int = DEFAULT_KEEP, durable: bool = True) -> None:
    """The second half of :func:`save_checkpoint`: flush the folder ``tmp`` to disk (``durable``), rename
    it to ``ckpt.path``, and remove all but the newest ``keep`` checkpoints and any half-written folder.
    It touches no model: :class:`CheckpointCallback` runs it in a thread while training goes on."""
    try:
        if durable:
            for p in tmp.iterdir():
                with open(p, "rb") as fh:
                    os.fsync(fh.fileno())
        if ckpt.path.exists():  # the same step saved before (a resume that saves again at once): the new one wins
            shutil.rmtree(ckpt.path)
        os.replace(tmp, ckpt.path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    root = ckpt.path.parent
    if durable and os.name == "posix":
        fd = os.open(root, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    for old in list_checkpoints(root.parent)[:-keep]:
        shutil.rmtree(old.path, ignore_errors=True)
    remove_partial(root.parent)


def remove_partial(run_dir: str | os.PathLike) -> list[Path]:
    """Remove the half-written checkpoint folders that a kill during a save left; return them."""
    root = Path(run_dir) / CHECKPOINTS_DIR
    gone = [p for p in root.glob(".step_*.tmp-*") if p.is_dir()] if root.is_dir() else []
    for p in gone:
        shutil.rmtree(p, ignore_errors=True)
    return gone


class CheckpointCallback(BaseCallback):
    """Save a checkpoint every ``freq`` environment steps (see :func:`save_checkpoint` for the other arguments).

    The save happens at the first rollout start at or after each multiple of ``freq``: after
    the previous update and before the next collection, so a continuation from it loses no
    collected step and counts on from the same step grid as an uninterrupted run.
    ``extra`` and ``files`` are callables, evaluated at each save.  ``learn_time_s`` is the
    time trained before this callback's training started (a resumed run's).  ``saves`` holds
    ``(timesteps, seconds)`` per save and ``seconds`` their sum: the time training waited for
    them.  Training waits while the files are written; with ``background`` (the default) the
    flush to disk, the rename into place and the pruning (:func:`finish_checkpoint`) run in a
    thread meanwhile, and the next save, the end of training and :meth:`wait` wait for it.
    Each save prints one line when ``verbose`` (with the replay buffer's size).
    """

    def __init__(self, run_dir: str | os.PathLike, freq: int, keep: int = DEFAULT_KEEP, replay_buffer: bool = False,
                 extra: Callable[[], dict] | None = None, files: Callable[[], dict] | None = None,
                 learn_time_s: float = 0.0, durable: bool = True, background: bool = True, verbose: int = 1):
        super().__init__(verbose=verbose)
        if isinstance(freq, bool) or not isinstance(freq, int) or freq < 1:
            raise ValueError(f"freq (current value: {freq!r}) must be an integer >= 1 (environment steps)")
        if isinstance(keep, bool) or not isinstance(keep, int) or keep < 1:
            raise ValueError(f"keep (current value: {keep!r}) must be an integer >= 1 (the newest checkpoints kept)")
        self.run_dir = Path(run_dir)
        self.freq, self.keep, self.replay_buffer, self.durable = freq, keep, replay_buffer, durable
        self._extra, self._files = extra, files
        self.learn_time_s = learn_time_s
        self.background = background
        self.saves: list[tuple[int, float]] = []
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        self._last = 0
        self._t0 = time.perf_counter()

    @property
    def seconds(self) -> float:
        """Wall time spent saving, in all."""
        return sum(s for _, s in self.saves)

    def _on_training_start(self) -> None:
        self._last = self.num_timesteps
        self._t0 = time.perf_counter()

    def _on_rollout_start(self) -> None:
        if self.num_timesteps // self.freq > self._last // self.freq:
            self.save()

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        self.wait()

    def wait(self) -> None:
        """Wait until the last save is in place (re-raising an error of its thread)."""
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        if self._error is not None:
            err, self._error = self._error, None
            raise err

    def _finish(self, tmp: Path, ckpt: Checkpoint) -> None:
        try:
            finish_checkpoint(tmp, ckpt, keep=self.keep, durable=self.durable)
        except BaseException as exc:  # raised in the training thread by wait()
            self._error = exc
            return
        if self.verbose:  # the line says the checkpoint is in place
            rb = ckpt.state.get("replay_buffer")
            size = (f" (replay buffer {rb['transitions']:,} of {rb['capacity']:,} transitions, "
                    f"{rb['file_bytes'] / 2**20:.1f} MB)") if rb else ""
            print(f"checkpoint: {ckpt.timesteps} steps in {ckpt.path}{size}", flush=True)

    def save(self) -> Checkpoint:
        """Save a checkpoint now (in place when this returns, unless ``background``: then after :meth:`wait`)."""
        t = time.perf_counter()
        self.wait()
        learned = self.learn_time_s + (t - self._t0) - self.seconds
        ckpt, tmp = write_checkpoint(self.run_dir, self.model, replay_buffer=self.replay_buffer,
                                     extra=self._extra() if self._extra else None,
                                     files=self._files() if self._files else None, learn_time_s=learned, keep=self.keep)
        if self.background:
            self._thread = threading.Thread(target=self._finish, args=(tmp, ckpt), name="checkpoint-finish")
            self._thread.start()
        else:
            self._finish(tmp, ckpt)
            self.wait()
        self.saves.append((ckpt.timesteps, time.perf_counter() - t))
        self._last = self.num_timesteps
        return ckpt


# --------------------------------------------------------------------------- loading
def list_checkpoints(run_dir: str | os.PathLike) -> list[Checkpoint]:
    """The complete checkpoints of ``run_dir``, oldest first (a folder without ``state.json`` is not one)."""
    root = Path(run_dir) / CHECKPOINTS_DIR
    out = []
    if root.is_dir():
        for p in root.iterdir():
            m = _NAME.match(p.name)
            if m and (p / STATE_FILE).is_file() and (p / MODEL_FILE).is_file():
                try:
                    state = json.loads((p / STATE_FILE).read_text())
                except (OSError, ValueError):
                    continue
                out.append(Checkpoint(p, int(m.group(1)), state))
    return sorted(out, key=lambda c: c.timesteps)


def latest_checkpoint(run_dir: str | os.PathLike) -> Checkpoint | None:
    """The newest complete checkpoint of ``run_dir``, or None."""
    cks = list_checkpoints(run_dir)
    return cks[-1] if cks else None


def load_vecnormalize(ckpt: Checkpoint, venv):
    """Wrap the new vector environment ``venv`` in the checkpoint's VecNormalize statistics (training mode);
    return ``venv`` itself when the run did not normalize."""
    from stable_baselines3.common.vec_env import VecNormalize

    f = ckpt.file(VECNORM_FILE)
    if f is None:
        return venv
    env = VecNormalize.load(str(f), venv)
    env.training = True
    return env


def load_checkpoint(ckpt: Checkpoint, algo_class, env, device: str = "cpu", replay_buffer: bool = True,
                    restore_rng: bool = True, **kwargs):
    """Load the checkpoint's model onto ``env`` (from :func:`load_vecnormalize`), with its optimizer state.

    Also loads the replay buffer when the checkpoint holds one and ``replay_buffer``, and puts
    back the global random generators' states (``restore_rng``).  ``kwargs`` go to
    ``algo_class.load`` (``custom_objects``, ``tensorboard_log``).  Continue with
    :func:`continue_learning`.
    """
    model = algo_class.load(str(ckpt.path / MODEL_FILE), env=env, device=device, **kwargs)
    rb = ckpt.file(REPLAY_FILE)
    if replay_buffer and rb is not None and hasattr(model, "load_replay_buffer"):
        load_replay_buffer(model, rb)
    if restore_rng and ckpt.file(RNG_FILE) is not None:
        import torch

        with open(ckpt.path / RNG_FILE, "rb") as fh:
            s = pickle.load(fh)
        random.setstate(s["random"])
        np.random.set_state(s["numpy"])
        torch.random.set_rng_state(s["torch"])
    return model


def continue_learning(model, total_timesteps: int, **learn_kwargs):
    """Train ``model`` on until ``total_timesteps`` environment steps in all (none if it is there already).

    ``model.learn(total_timesteps - model.num_timesteps, reset_num_timesteps=False)``: SB3 then
    counts on from the model's steps and sets the schedules' horizon to ``total_timesteps``, so
    the learning rate follows the curve of an uninterrupted run.
    """
    remaining = int(total_timesteps) - int(model.num_timesteps)
    if remaining <= 0:
        return model
    return model.learn(total_timesteps=remaining, reset_num_timesteps=False, **learn_kwargs)


def differences(saved: dict, now: dict, prefix: str = "") -> list[str]:
    """The dotted keys whose values differ between two nested dicts, each as ``key: saved -> now``."""
    out = []
    for k in sorted(set(saved) | set(now), key=str):
        a, b = saved.get(k, "<unset>"), now.get(k, "<unset>")
        key = f"{prefix}{k}"
        if isinstance(a, dict) and isinstance(b, dict):
            out += differences(a, b, key + ".")
        elif a != b:
            out.append(f"{key}: {a!r} -> {b!r}")
    return out
