"""The generalization benchmark of the level families: PPO on num_levels in {100, 1000, 0}, tested on unseen levels.

For each family (``clutter``, ``mazes``, ``rooms``: ``polyworld/NavigateLevels-v0``,
``NavigateMazes-v0``, ``NavigateRooms-v0``), each ``num_levels`` and each seed this
trains ``agents/train.py`` (PPO, the ID's entry of ``agents/hyperparams.yml``) on the
training split ``start_level=0, num_levels=N`` (``N = 0``: unbounded), then evaluates
the deterministic policy with ``agents/evaluate.py``'s :func:`evaluate` on
``--n-eval`` tasks of the training split and on ``--n-eval`` tasks of unseen levels
(``start_level=10**6, num_levels=0``: every episode a new level from 10**6 on),
seeds ``0 .. n_eval - 1``.  Procgen's protocol: train success, test success, their gap,
and SPL (Anderson et al. 2018) on both.

Each run leaves ``<out>/runs/<family>_n<N>_s<seed>/`` with the training folder
(``train/``: the slim model, VecNormalize statistics, configuration, the thinned learning
curve; no checkpoints) and ``result.json``; a run whose ``result.json`` exists is
skipped, and a killed training continues from its last checkpoint, so the command
resumes where it stopped.  Every
invocation rewrites ``<out>/table.md`` (mean +- std over the seeds present) from all
result files.

Examples
--------
::

    python agents/levels_benchmark.py                                     # 27 runs (many hours)
    python agents/levels_benchmark.py --families clutter --num-levels 0   # the unbounded clutter runs
    python agents/levels_benchmark.py --families mazes --num-levels 0 --variant lidar \\
        --env-kwargs lidar_rays=32 lidar_range=8                          # an observation variant, rows of its own
    python agents/levels_benchmark.py --families rooms --num-levels 0 --variant far \\
        --hp gamma=0.999 "normalize={norm_obs: true, norm_reward: true, gamma: 0.999}"  # hyperparameters too
    python agents/levels_benchmark.py --table-only
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import common
import numpy as np
from benchmark import KEEP, finish_run

AGENTS = Path(__file__).resolve().parent
ROOT = AGENTS.parent
IDS = {"clutter": "polyworld/NavigateLevels-v0", "mazes": "polyworld/NavigateMazes-v0", "rooms": "polyworld/NavigateRooms-v0"}
#: First level of the test split: far from every training split's levels.
TEST_START = 10**6


@dataclass
class Args:
    """Train PPO on level splits of each family and evaluate it on unseen levels."""

    families: list[str] = field(default_factory=lambda: list(IDS))
    """the families to run: clutter, mazes, rooms"""
    num_levels: list[int] = field(default_factory=lambda: [100, 1000, 0])
    """the training splits' sizes (0: unbounded)"""
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    """training seeds"""
    total_timesteps: int | None = None
    """environment steps per training run (default: the hyperparameter entry's n_timesteps)"""
    n_envs: int | None = None
    """environments of the training vector env (default: the entry's)"""
    n_eval: int = 100
    """evaluation episodes on each split"""
    env_kwargs: list[str] = field(default_factory=list)
    """NAME=VALUE arguments of the ID for training and both evaluations (an observation variant, e.g. lidar_rays=32)"""
    hp: list[str] = field(default_factory=list)
    """KEY=VALUE hyperparameter overrides of train.py (its --hp) for the variant, e.g. gamma=0.999"""
    variant: str = ""
    """the name of that variant: its runs go to <family>-<variant>_n<N>_s<seed> and its rows say it (required with
    --env-kwargs or --hp)"""
    out: str = str(ROOT / "docs" / "levels_benchmark")
    """the folder of the runs and the table"""
    table_only: bool = False
    """only rebuild the table from the result files present"""


def run_one(a: Args, family: str, n: int, seed: int) -> dict:
    """Train and evaluate one (family, num_levels, seed) run; write and return its result."""
    from evaluate import evaluate

    env_id = IDS[family]
    run = Path(a.out) / "runs" / run_name(a, family, n, seed)
    extra = common.parse_kv(a.env_kwargs, "--env-kwargs")
    train_dir = run / "train"
    cmd = [sys.executable, str(AGENTS / "train.py"), "--env-id", env_id, "--algo", "ppo", "--seed", str(seed),
           "--run-dir", str(train_dir), "--no-progress-bar", "--env-kwargs", f"num_levels={n}", "start_level=0", *a.env_kwargs]  # fmt: skip
    if a.total_timesteps is not None:
        cmd += ["--total-timesteps", str(a.total_timesteps)]
    if a.n_envs is not None:
        cmd += ["--n-envs", str(a.n_envs)]
    if a.hp:
        cmd += ["--hp", *a.hp]
    t0 = time.perf_counter()
    if not (train_dir / "train.json").exists():
        if (train_dir / common.ARGS_FILE).exists():  # started and killed: on from its last checkpoint
            subprocess.run([sys.executable, str(AGENTS / "train.py"), "--resume", str(train_dir), "--no-progress-bar"],
                           check=True)  # fmt: skip
        else:
            subprocess.run(cmd, check=True)
    wall = time.perf_counter() - t0
    splits = {"train": {**extra, "num_levels": n, "start_level": 0},
              "test": {**extra, "num_levels": 0, "start_level": TEST_START}}
    res = {"family": family, "variant": a.variant, "env_id": env_id, "num_levels": n, "seed": seed,
           "train_wall_s": round(wall, 1), "command": " ".join(cmd)}  # fmt: skip
    train_json = train_dir / "train.json"
    if train_json.exists():
        res["timesteps"] = json.loads(train_json.read_text()).get("timesteps")
    for split, kw in splits.items():
        ev = evaluate(env_id, ["model"], n_episodes=a.n_eval, seed=0, model_path=train_dir, algo="ppo", env_kwargs=kw)
        m = ev["policies"]["model"]
        levels = sorted({e["seed"] for e in ev["episodes"]["model"]})
        res[split] = {"success": m["success_rate"], "spl": m["spl"], "collision_rate": m["collision_rate"],
                      "mean_return": m["mean_return"], "episodes": len(levels), "env_kwargs": kw}  # fmt: skip
    res["gap"] = res["train"]["success"] - res["test"]["success"]
    finish_run(train_dir, keep=KEEP + ("learning_curve.png",))
    run.mkdir(parents=True, exist_ok=True)
    (run / "result.json").write_text(json.dumps(res, indent=1))
    return res


def run_name(a: Args, family: str, n: int, seed: int) -> str:
    """The folder of one run under ``<out>/runs``."""
    return f"{family}{'-' + a.variant if a.variant else ''}_n{n}_s{seed}"


def table(out: Path) -> str:
    """The markdown table of every result file under ``out/runs`` (mean +- std over seeds)."""
    rows = {}
    for f in sorted((out / "runs").glob("*/result.json")):
        r = json.loads(f.read_text())
        rows.setdefault((r["family"], r.get("variant", ""), r["num_levels"]), []).append(r)

    def ms(v):
        v = np.asarray(v, dtype=float)
        return f"{v.mean():.2f} +- {v.std():.2f}" if v.size > 1 else f"{v.mean():.2f}"

    lines = ["| family | num_levels | seeds | train success | test success | gap | train SPL | test SPL |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    order = {name: i for i, name in enumerate(IDS)}
    for (family, variant, n), rs in sorted(rows.items(), key=lambda kv: (order.get(kv[0][0], 9), kv[0][1], kv[0][2] == 0,
                                                                           kv[0][2])):
        fam = family + (f" ({variant})" if variant else "")
        lines.append(f"| {fam} | {n if n else 'unbounded'} | {len(rs)} | {ms([r['train']['success'] for r in rs])} | "
                     f"{ms([r['test']['success'] for r in rs])} | {ms([r['gap'] for r in rs])} | "
                     f"{ms([r['train']['spl'] for r in rs])} | {ms([r['test']['spl'] for r in rs])} |")  # fmt: skip
    text = ("# Level families: generalization benchmark\n\n"
            "PPO trained on `start_level=0, num_levels=N`, evaluated deterministically on 100 tasks of the training "
            f"split and on 100 tasks of unseen levels (`start_level={TEST_START}`); `agents/levels_benchmark.py`.\n\n"
            + "\n".join(lines) + "\n")  # fmt: skip
    (out / "table.md").write_text(text)
    return text


def main(argv=None) -> int:
    a = common.parse_args(Args, argv)
    for fam in a.families:
        if fam not in IDS:
            raise ValueError(f"families (current value: {fam!r}) must be among {list(IDS)}")
    for n in a.num_levels:
        if n < 0:
            raise ValueError(f"num_levels (current value: {n!r}) must be integers >= 0 (0: unbounded)")
    common.parse_kv(a.env_kwargs, "--env-kwargs")
    common.parse_kv(a.hp, "--hp")
    if bool(a.env_kwargs or a.hp) != bool(a.variant):
        raise ValueError(f"variant (current value: {a.variant!r}) must name the variant exactly when --env-kwargs or "
                         f"--hp is given (current values: {a.env_kwargs!r}, {a.hp!r})")
    if a.variant and not a.variant.replace("-", "").replace("_", "").isalnum():
        raise ValueError(f"variant (current value: {a.variant!r}) must be letters, digits, '-' and '_' (a folder name)")
    out = Path(a.out)
    if not a.table_only:
        for fam in a.families:
            for n in a.num_levels:
                for seed in a.seeds:
                    if (out / "runs" / run_name(a, fam, n, seed) / "result.json").exists():
                        continue
                    print(f"levels benchmark: {run_name(a, fam, n, seed)}", flush=True)
                    run_one(a, fam, n, seed)
    out.mkdir(parents=True, exist_ok=True)
    print(table(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
