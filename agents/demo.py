"""The demo (``make demo``): train PPO on polyworld/Navigate-v0, evaluate it, record a rollout.

Steps, all into ``runs/demo/`` (``--out``):

0. compile polyworld's kernels that the demo runs (``python -m polyworld.warmup``'s groups
   :data:`WARMUP_GROUPS`, in this process; on a filled cache it only loads them) and import
   the libraries the training imports on first use (torch, stable-baselines3, matplotlib),
   so that the training's time counts no compilation and no imports (``compile_s`` in the
   summary; skipped with ``--no-warmup``);
1. train PPO with the tuned defaults of ``agents/hyperparams.yml`` (``train.py``'s run
   files: model.zip, vecnormalize.pkl, config.yml, args.json, command.txt, progress.csv,
   learning_curve.png);
2. evaluate the model (deterministic actions) beside the planner (scripted expert) and a
   random policy on the ID as registered, over the same 100 held-out tasks (drawn by the
   planner, ``evaluate.fresh_task``; ``eval.json``) and over the ID's own 100 seeded
   episodes (fresh tasks of the env's own distribution, the one training draws from;
   ``eval_env_tasks.json``): the two success rates agree when the policy learned the
   distribution rather than a set of tasks;
3. record a rollout of the model (``rollout.gif``, ``rollout.mp4``, ``rollout_frame.png``;
   skipped with ``--record-episodes 0``);
4. write ``summary.json``: the model's ``success_rate`` over the held-out episodes, its
   other metrics, the planner's and the random policy's, the time of each step and the
   demo's wall time, and print where everything is.

The targets: success rate at least 0.95 on the held-out tasks, within 0.03 of the
success on the env's own episodes; training within a minute on 2 cores (polyworld's native
vector env, ``vec_env: native``), the whole demo within 3 minutes including the install.
``--total-timesteps`` and ``--n-episodes`` shrink it for smoke tests.  Values it cannot run
with (0 evaluation episodes, a negative seed, ...) are refused before anything trains.
"""

from __future__ import annotations

import json
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import common
import evaluate
import record
import train

#: The held-out success rate the demo must reach.
TARGET_SUCCESS = 0.95
#: Largest gap between the held-out success rate and the success on the env's own episodes.
TARGET_GAP = 0.03
#: The warm-up groups (:func:`polyworld.warmup.groups`) of the demo's kernels: the training's vector env, the
#: evaluation's single env and its planner.
WARMUP_GROUPS = ("navigate-vector", "navigate", "planner")


@dataclass
class Args:
    """Train PPO on polyworld/Navigate-v0, evaluate it beside the planner and a random policy, record a GIF."""

    env_id: str = "polyworld/Navigate-v0"
    """the environment ID"""
    out: str = str(common.RUNS_ROOT / "demo")
    """the demo's folder"""
    seed: int = 0
    """training seed"""
    total_timesteps: int | None = None
    """training steps (default: the tuned n_timesteps of hyperparams.yml)"""
    n_episodes: int = 100
    """evaluation episodes per policy"""
    eval_seed: int = 10_000
    """evaluation episode i is reset with eval_seed + i"""
    eval_freq: int = 300_000
    """during training, evaluate the deterministic policy every this many steps (drawn on the learning curve; 0: never)"""
    record_episodes: int = 2
    """episodes in the rollout GIF (0: no recording)"""
    progress_bar: bool = True
    """show the training progress bar"""
    torch_threads: int = 1
    """torch CPU threads"""
    warmup: bool = True
    """compile (or load from the cache) the demo's kernels and import torch and stable-baselines3 before training, so
    that its time counts neither"""


def check_args(args: Args) -> None:
    """Refuse, before anything trains, the values the demo cannot run with (naming the value and what is allowed)."""
    for name, low in (("seed", 0), ("n_episodes", 1), ("eval_seed", 0), ("eval_freq", 0), ("record_episodes", 0),
                      ("torch_threads", 1)):
        value = getattr(args, name)
        if value < low:
            raise ValueError(f"{name} (current value: {value!r}) must be at least {low}")
    if args.total_timesteps is not None and args.total_timesteps < 1:
        raise ValueError(f"total_timesteps (current value: {args.total_timesteps!r}) must be at least 1 (or left out: "
                         "the tuned n_timesteps of hyperparams.yml)")


def main(argv=None) -> dict:
    args = common.parse_args(Args, argv)
    check_args(args)
    t0 = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    times = {}

    if args.warmup:
        from polyworld import warmup

        print(f"[0/3] compiling polyworld's kernels ({', '.join(WARMUP_GROUPS)}): once per install, then cached",
              flush=True)
        t, cpu = time.perf_counter(), time.process_time()
        if warmup.main(["--only", *WARMUP_GROUPS]) != 0:
            raise RuntimeError(f"python -m polyworld.warmup --only {' '.join(WARMUP_GROUPS)} failed (its message above)")
        import matplotlib

        matplotlib.use("Agg")  # as common.plot_curve sets it
        import matplotlib.pyplot  # noqa: F401
        import stable_baselines3.common.callbacks  # noqa: F401  (train.py's EvalCallback; it imports torch and PPO)
        times["compile_s"] = round(time.perf_counter() - t, 2)
        times["compile_cpu_s"] = round(time.process_time() - cpu, 2)
    print(f"[1/3] training PPO on {args.env_id} -> {out}", flush=True)
    t, cpu = time.perf_counter(), time.process_time()
    targs = train.Args(env_id=args.env_id, algo="ppo", seed=args.seed, total_timesteps=args.total_timesteps,
                       run_dir=str(out), progress_bar=args.progress_bar, torch_threads=args.torch_threads,
                       eval_freq=args.eval_freq, eval_episodes=20)
    train.train(targs, command=shlex.join([sys.executable, *sys.argv]))
    times["train_s"] = round(time.perf_counter() - t, 2)
    # CPU seconds of this process (torch on torch_threads threads, the env's kernels serial): about the
    # wall time on a core of its own, whatever else loads the machine
    times["train_cpu_s"] = round(time.process_time() - cpu, 2)
    tstats = json.loads((out / "train.json").read_text())
    print(f"      {tstats['timesteps']} steps in {tstats['learn_time_s']} s ({tstats['steps_per_s']} steps/s)", flush=True)

    print(f"[2/3] evaluating model, planner and random policy over {args.n_episodes} episodes", flush=True)
    t = time.perf_counter()
    # Evaluated on the task the model was trained for (for the demo: the ID as registered);
    # train_env_kwargs (reward shaping, termination at a collision; see hyperparams.yml) change
    # rewards and episode ends during training only.
    run_args = json.loads((out / common.ARGS_FILE).read_text())
    env_kwargs = run_args.get("env_kwargs_resolved") or {}
    train_env_kwargs = run_args.get("train_env_kwargs_resolved") or {}
    policies = ["model", "planner", "random"]
    # 1. held-out tasks: 100 distinct tasks drawn by the planner (evaluate.fresh_task)
    result = evaluate.evaluate(args.env_id, policies, args.n_episodes, args.eval_seed, model_path=out,
                               env_kwargs=env_kwargs, tasks="fresh")
    common.atomic_write_text(out / "eval.json", json.dumps(result, indent=2) + "\n")
    print(evaluate.format_table(result), flush=True)
    # 2. the ID's own episodes: reset(seed) draws a fresh task of the env's own distribution
    env_tasks = evaluate.evaluate(args.env_id, policies, args.n_episodes, args.eval_seed, model_path=out,
                                  env_kwargs=env_kwargs, tasks="env")
    common.atomic_write_text(out / "eval_env_tasks.json", json.dumps(env_tasks, indent=2) + "\n")
    n_distinct = len({round(e["shortest_path_length"], 9) for e in env_tasks["episodes"]["planner"]})
    print(f"the ID's own reset(seed) episodes ({n_distinct} distinct tasks drawn by the env):", flush=True)
    print(evaluate.format_table(env_tasks), flush=True)
    times["evaluate_s"] = round(time.perf_counter() - t, 2)

    rec = {"files": {}}
    if args.record_episodes > 0:
        print(f"[3/3] recording {args.record_episodes} held-out episode(s) of the model", flush=True)
        t = time.perf_counter()
        rec = record.record(args.env_id, "model", out / "rollout", model_path=out, n_episodes=args.record_episodes,
                            seed=args.eval_seed, env_kwargs=env_kwargs, size=400, fps=20, frame_skip=1,
                            tasks="fresh")
        times["record_s"] = round(time.perf_counter() - t, 2)
    else:
        print("[3/3] recording skipped (--record-episodes 0)", flush=True)

    m = result["policies"]["model"]
    summary = {
        "env_id": args.env_id,
        "algo": "ppo",
        "n_episodes": args.n_episodes,
        "eval_seeds": [args.eval_seed, args.eval_seed + args.n_episodes - 1],
        "deterministic": True,
        "train_env_kwargs": train_env_kwargs,
        "eval_env_kwargs": env_kwargs,
        "tasks": "held-out: planner.sample_task(default_rng(seed)) per episode, passed as reset options",
        "success_rate": m["success_rate"],
        "spl": m["spl"],
        "mean_return": m["mean_return"],
        "std_return": m["std_return"],
        "mean_length": m["mean_length"],
        "collision_rate": m["collision_rate"],
        "mean_collisions": m["mean_collisions"],
        "target_success_rate": TARGET_SUCCESS,
        "env_tasks_success_rate": env_tasks["policies"]["model"]["success_rate"],
        "target_gap": TARGET_GAP,
        "meets_target": m["success_rate"] is not None and m["success_rate"] >= TARGET_SUCCESS
        and abs(m["success_rate"] - env_tasks["policies"]["model"]["success_rate"]) <= TARGET_GAP,
        "planner": result["policies"]["planner"],
        "random": result["policies"]["random"],
        "env_tasks": {"note": f"reset(seed) episodes of the ID: fresh tasks of its own distribution, {n_distinct} distinct",
                      **{k: v for k, v in env_tasks["policies"].items()}},
        "timesteps": tstats["timesteps"],
        "train_steps_per_s": tstats["steps_per_s"],
        **times,
        "wall_time_s": round(time.perf_counter() - t0, 2),
        "files": {
            "model": str(out / common.MODEL_FILE),
            "vecnormalize": str(out / common.VECNORM_FILE),
            "config": str(out / common.CONFIG_FILE),
            "learning_curve": str(out / common.CURVE_PNG),
            "eval": str(out / "eval.json"),
            "eval_env_tasks": str(out / "eval_env_tasks.json"),
            **{f"rollout_{k}": v for k, v in rec["files"].items()},
        },
    }
    common.atomic_write_text(out / "summary.json", json.dumps(common.to_jsonable(summary), indent=2) + "\n")

    verdict = "meets" if summary["meets_target"] else "MISSES"
    print(f"\nsuccess rate {m['success_rate']:.2f} over {args.n_episodes} held-out episodes, "
          f"{summary['env_tasks_success_rate']:.2f} over the env's own ({verdict} the target >= {TARGET_SUCCESS}, gap <= "
          f"{TARGET_GAP}); training {times['train_s']:.0f} s, demo wall time {summary['wall_time_s']:.0f} s")
    print(f"summary:        {out / 'summary.json'}")
    for k, v in summary["files"].items():
        print(f"{k + ':':<15} {v}")
    return summary


if __name__ == "__main__":
    main()
