"""Baselines for every polyworld ID: train, evaluate on held-out tasks, and tabulate.

For each environment ID, algorithm and seed this trains ``agents/train.py`` with the
entry of ``agents/hyperparams.yml`` and evaluates the deterministic policy with
``agents/evaluate.py`` on ``--n-episodes`` held-out planner tasks (``--tasks fresh``,
seeds ``--eval-seed`` on, the same tasks for every algorithm and seed); once per ID it
evaluates the planner (scripted expert) and a random policy on the same tasks.  Each
finished run leaves a folder ``<out>/runs/<ID>/<algo>_s<seed>/`` with the model
(``model.zip``, slim: the weights that act, without optimizer state or critics, see
``agents/slim.py``; ``vecnormalize.pkl``: ``agents/evaluate.py --model FOLDER`` re-scores
it), its configuration, learning curve data and ``result.json``.  A run whose
``result.json`` is complete is not trained again, so the script resumes where it stopped;
a run killed during training continues from its last checkpoint (``train.py --resume``,
checkpoints every ``--checkpoint-freq`` steps), and one killed after training is evaluated
again.  Every file is written atomically (a temporary file, then a rename), and a
``result.json`` that does not parse or lacks a field is not taken for a finished run.
Every invocation rewrites the table from all result files present:

* ``docs/benchmark.md``: success rate (mean ± std over seeds), SPL, collision rate, mean
  return, training steps, wall and CPU time per (ID, algorithm), a planner and a random row
  per ID, the command in the header;
* ``docs/benchmark.json``: the same rows and every run's figures;
* ``docs/img/benchmark_curves.png``: success rate of the training episodes against
  environment steps, mean and min-max band over seeds, one panel per ID.

Examples
--------
::

    python agents/benchmark.py                                   # everything (many hours)
    python agents/benchmark.py --env-ids polyworld/Navigate-v0 --algos ppo --seeds 0 1 2
    python agents/benchmark.py --table-only                      # rebuild the table
"""

from __future__ import annotations

import json
import math
import os
import shlex
import shutil
import subprocess
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import common
import numpy as np
import slim

AGENTS = Path(__file__).resolve().parent
ROOT = AGENTS.parent

#: The algorithms benchmarked on each ID by default: PPO and the fitting off-policy one.
DEFAULT_ALGOS = {
    "polyworld/Navigate-v0": ("ppo", "sac"),
    "polyworld/NavigateUnicycle-v0": ("ppo", "sac"),
    "polyworld/NavigateDiscrete-v0": ("ppo", "dqn"),
    "polyworld/NavigateLidar-v0": ("ppo", "sac"),
    "polyworld/NavigateGoal-v0": ("ppo", "her"),
    "polyworld/NavigateCorridor-v0": ("ppo", "sac"),
    "polyworld/NavigateMaze-v0": ("ppo", "sac"),
    "polyworld/NavigateCorridor-v1": ("ppo",),
    "polyworld/NavigateMaze-v1": ("ppo",),
    "polyworld/NavigatePiano-v0": ("ppo", "sac"),
    "polyworld/NavigateDynamic-v0": ("ppo", "sac"),
}
#: The goal of the table: held-out success of the best algorithm of an ID, per seed ...
GOAL_SUCCESS = 0.9
#: ... within this many minutes of training per seed.
GOAL_MINUTES = 20
#: First seed of the held-out evaluation tasks (far from every training seed).
EVAL_SEED = 100_000
#: Rows a kept learning curve is thinned to (means over runs of consecutive episodes).
CURVE_ROWS = 500
#: Files of a run folder kept in the repository (the rest is removed when it finishes).
KEEP = ("model.zip", "vecnormalize.pkl", "config.yml", "args.json", "command.txt", "progress.csv", "train.json",
        "eval.json", "result.json")
#: The fields of a finished run's result.json (one without them is a half-written or foreign file).
RESULT_KEYS = ("env_id", "algo", "seed", "success_rate", "spl", "collision_rate", "mean_return", "timesteps",
               "train_wall_time_s", "n_episodes", "eval_seed", "total_timesteps_override", "commit", "finished")


@dataclass
class Args:
    """Train, evaluate and tabulate baselines on polyworld IDs (resumable: finished runs are kept)."""

    env_ids: list[str] = field(default_factory=list)
    """environment IDs (default: every polyworld/ ID of DEFAULT_ALGOS)"""
    algos: list[str] = field(default_factory=list)
    """algorithms (default: each ID's DEFAULT_ALGOS)"""
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    """training seeds"""
    n_episodes: int = 100
    """held-out evaluation episodes per run (and for the planner and random rows)"""
    eval_seed: int = EVAL_SEED
    """first seed of the held-out tasks"""
    total_timesteps: int | None = None
    """override every entry's n_timesteps (smoke tests); the table then says so"""
    out: str = str(ROOT / "docs" / "benchmark")
    """folder of the run folders"""
    table: str = str(ROOT / "docs" / "benchmark.md")
    """Markdown table to write (the JSON goes beside it, with .json)"""
    curves: str = str(ROOT / "docs" / "img" / "benchmark_curves.png")
    """learning-curve grid to write"""
    table_only: bool = False
    """only rebuild the table and the picture from the result files present"""
    checkpoint_freq: int | None = None
    """train.py's --checkpoint-freq: a killed run continues from its last checkpoint (default: train.py's, a tenth of the run)"""


# ----------------------------------------------------------------------------- running
def _slug(env_id: str) -> str:
    return env_id.replace("/", "_")


def _run(cmd: list[str], log: Path) -> None:
    """Run ``cmd`` with its output appended to ``log``; raise naming the log on failure."""
    log.parent.mkdir(parents=True, exist_ok=True)
    with open(log, "a") as fh:
        fh.write(f"$ {shlex.join(cmd)}\n")
        fh.flush()
        res = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT, cwd=ROOT)
    if res.returncode != 0:
        tail = log.read_text().strip().splitlines()[-5:]
        raise RuntimeError(f"{shlex.join(cmd[:4])} ... failed (exit {res.returncode}); see {log}:\n" + "\n".join(tail))


def _git_commit() -> str:
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
        # the benchmark's own outputs (docs/) do not make the code dirty
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".", ":!docs"], cwd=ROOT,
                               capture_output=True, text=True).stdout.strip()
        return head + ("+changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def read_result(path: Path) -> dict | None:
    """A finished run's ``result.json``, or None when it is missing, does not parse or lacks a field."""
    try:
        r = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return r if isinstance(r, dict) and all(k in r for k in RESULT_KEYS) else None


def train_and_evaluate(env_id: str, algo: str, seed: int, a: Args) -> dict:
    """One run: train, evaluate on the held-out tasks, write ``result.json``; skip a finished one.

    A run folder without a complete ``result.json`` is continued: training from its last
    checkpoint (``train.py --resume``; from the start when it has none), or, when training
    finished (``train.json``), the evaluation again.
    """
    run = Path(a.out) / "runs" / _slug(env_id) / f"{algo}_s{seed}"
    done = run / "result.json"
    result = read_result(done)
    if result is not None:
        return result
    log = run.parent / f"{algo}_s{seed}.log"
    commit_file = run / "commit.txt"  # the code the run started with (a commit during a long run must not relabel it)
    commit = commit_file.read_text().strip() if commit_file.exists() else _git_commit()
    py = sys.executable
    if not (run / "train.json").exists():
        if (run / common.ARGS_FILE).exists():  # started and killed: on from its last checkpoint
            cmd = [py, str(AGENTS / "train.py"), "--resume", str(run), "--no-progress-bar"]
        else:
            run.mkdir(parents=True, exist_ok=True)
            common.atomic_write_text(commit_file, commit + "\n")
            cmd = [py, str(AGENTS / "train.py"), "--env-id", env_id, "--algo", algo, "--seed", str(seed),
                   "--run-dir", str(run), "--no-progress-bar"]
        if a.total_timesteps is not None:  # a resumed run refuses another budget than its own, naming it
            cmd += ["--total-timesteps", str(a.total_timesteps)]
        if a.checkpoint_freq is not None:
            cmd += ["--checkpoint-freq", str(a.checkpoint_freq)]
        _run(cmd, log)
    _run([py, str(AGENTS / "evaluate.py"), "--model", str(run), "--policies", "model", "--tasks", "fresh",
          "--n-episodes", str(a.n_episodes), "--seed", str(a.eval_seed), "--output", str(run / "eval.json")], log)
    ev = json.loads((run / "eval.json").read_text())["policies"]["model"]
    tr = json.loads((run / "train.json").read_text())
    result = {
        "env_id": env_id, "algo": algo, "seed": seed,
        "success_rate": ev["success_rate"], "spl": ev["spl"], "collision_rate": ev["collision_rate"],
        "mean_return": ev["mean_return"], "timesteps": tr["timesteps"], "train_wall_time_s": tr["wall_time_s"],
        "train_cpu_time_s": tr.get("cpu_time_s"),
        "n_episodes": a.n_episodes, "eval_seed": a.eval_seed, "total_timesteps_override": a.total_timesteps,
        "commit": commit, "finished": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    finish_run(run)
    common.atomic_write_text(done, json.dumps(result, indent=2) + "\n")  # last: the mark of a finished run
    log.unlink(missing_ok=True)  # the run's output: kept only where a run failed
    return result


def finish_run(run: Path, keep=KEEP) -> None:
    """Leave in a finished training folder what the repository keeps: the files of ``keep``, the model slim.

    Everything else goes, the checkpoints too (a finished run needs none); the model keeps the weights that
    act, without optimizer state or critics (``agents/slim.py``), and the learning curve is thinned.
    """
    for f in run.iterdir():
        if f.name not in keep:
            shutil.rmtree(f) if f.is_dir() else f.unlink()
    slim.slim_model(run / common.MODEL_FILE)
    if (run / common.CURVE_CSV).exists():
        thin_curve(run / common.CURVE_CSV)


def thin_curve(path: Path, rows: int = CURVE_ROWS) -> None:
    """Thin a learning curve (one row per training episode) in place to at most ``rows`` rows.

    Each kept row is the mean over a run of ``ceil(n / rows)`` consecutive episodes
    (return, length, success; success over the episodes that report it), at the
    timestep of its last episode: equal-weight rows, so a plot's bin means change little,
    and a run's folder stays small in the repository.
    """
    c = common.read_curve(path)
    n = len(c["timesteps"])
    if n <= rows:
        return
    k = math.ceil(n / rows)
    lines = ["timesteps,return,length,success"]
    for i in range(0, n, k):
        sl = slice(i, min(n, i + k))
        s = c["success"][sl]
        s = s[~np.isnan(s)]
        lines.append(f"{int(c['timesteps'][sl][-1])},{c['return'][sl].mean():.6g},{c['length'][sl].mean():.6g},"
                     + (f"{s.mean():.6g}" if len(s) else ""))
    common.atomic_write_text(path, "\n".join(lines) + "\n")


def reference_policies(env_id: str, a: Args) -> dict:
    """The planner's and the random policy's figures on the held-out tasks (once per ID)."""
    path = Path(a.out) / "runs" / _slug(env_id) / f"reference_e{a.n_episodes}_s{a.eval_seed}.json"
    if not path.exists():
        _run([sys.executable, str(AGENTS / "evaluate.py"), "--env-id", env_id, "--policies", "planner", "random",
              "--tasks", "fresh", "--n-episodes", str(a.n_episodes), "--seed", str(a.eval_seed), "--output", str(path)],
             path.with_suffix(".log"))
        path.with_suffix(".log").unlink()
    return json.loads(path.read_text())["policies"]


# ----------------------------------------------------------------------------- the table
def _mean_std(xs) -> tuple[float, float]:
    x = np.asarray(xs, dtype=float)
    return float(x.mean()), float(x.std(ddof=0))


def collect(out: Path) -> tuple[list[dict], dict]:
    """Every run's result and every ID's reference policies found under ``out``."""
    runs, refs = [], {}
    for f in sorted((out / "runs").glob("*/*/result.json")):
        r = read_result(f)
        if r is None:
            print(f"skipped {f}: not a complete result (a run that did not finish)", file=sys.stderr)
            continue
        runs.append(r)
    for f in sorted((out / "runs").glob("*/reference_*.json")):
        data = json.loads(f.read_text())
        refs[data["env_id"]] = {"policies": data["policies"], "n_episodes": data["n_episodes"], "seed": data["seed"]}
    return runs, refs


def rows(runs: list[dict], refs: dict) -> list[dict]:
    """Table rows: one per (ID, algorithm) over its seeds, then the planner and random rows."""
    out = []
    ids = sorted({r["env_id"] for r in runs} | set(refs), key=lambda i: (list(DEFAULT_ALGOS).index(i)
                                                                        if i in DEFAULT_ALGOS else 99, i))
    for env_id in ids:
        group = {}
        for r in runs:
            if r["env_id"] == env_id:
                group.setdefault(r["algo"], []).append(r)
        for algo, rs in sorted(group.items()):
            rs = sorted(rs, key=lambda r: r["seed"])
            sm, ss = _mean_std([r["success_rate"] for r in rs])
            out.append({
                "env_id": env_id, "algo": algo, "success_mean": sm, "success_std": ss,
                "spl": _mean_std([r["spl"] for r in rs])[0],
                "collision_rate": _mean_std([r["collision_rate"] for r in rs])[0],
                "mean_return": _mean_std([r["mean_return"] for r in rs])[0],
                "timesteps": int(round(_mean_std([r["timesteps"] for r in rs])[0])),
                "train_wall_time_s": _mean_std([r["train_wall_time_s"] for r in rs])[0],
                "train_cpu_time_s": (_mean_std([r["train_cpu_time_s"] for r in rs])[0]
                                     if all(r.get("train_cpu_time_s") is not None for r in rs) else None),
                "seeds": [r["seed"] for r in rs], "n_episodes": rs[0]["n_episodes"],
                "override": any(r["total_timesteps_override"] is not None for r in rs),
                "commits": sorted({r["commit"] for r in rs}),
            })
        for name in ("planner", "random"):
            if env_id in refs and name in refs[env_id]["policies"]:
                p = refs[env_id]["policies"][name]
                out.append({"env_id": env_id, "algo": name, "success_mean": p["success_rate"], "success_std": 0.0,
                            "spl": p["spl"], "collision_rate": p["collision_rate"], "mean_return": p["mean_return"],
                            "timesteps": 0, "train_wall_time_s": 0.0, "train_cpu_time_s": None, "seeds": [],
                            "n_episodes": refs[env_id]["n_episodes"],
                            "override": False, "commits": []})
    return out


def training_time(r: dict) -> float:
    """A row's training time per seed: its wall time, or its CPU time where that is smaller.  Other jobs on the
    host stretch the wall time; a training keeps at least one core busy, so on an idle host it takes no longer
    than its CPU time."""
    cpu = r.get("train_cpu_time_s")
    return r["train_wall_time_s"] if cpu is None else min(r["train_wall_time_s"], cpu)


def best(table: list[dict]) -> list[dict]:
    """Per ID, the trained row of highest mean success (ties: the faster), against :data:`GOAL_SUCCESS`
    within :data:`GOAL_MINUTES` per seed (:func:`training_time`)."""
    out = {}
    for r in table:
        if r["algo"] in ("planner", "random"):
            continue
        b = out.get(r["env_id"])
        if b is None or (r["success_mean"], -training_time(r)) > (b["success_mean"], -training_time(b)):
            out[r["env_id"]] = r
    return [{"env_id": i, "algo": r["algo"], "success_mean": r["success_mean"], "success_std": r["success_std"],
             "train_wall_time_s": r["train_wall_time_s"], "train_cpu_time_s": r.get("train_cpu_time_s"),
             "training_time_s": training_time(r), "seeds": r["seeds"],
             "meets_goal": r["success_mean"] >= GOAL_SUCCESS and training_time(r) <= 60 * GOAL_MINUTES}
            for i, r in out.items()]


def _trained_when(runs: list[dict]) -> str:
    """The days the runs finished on, as a phrase: "on 2026-12-15" or "from 2026-12-10 to 2026-12-22"."""
    days = sorted({str(r["finished"])[:10] for r in runs if r.get("finished")})
    if not days:
        return ""
    return f" on {days[0]}" if len(days) == 1 else f" from {days[0]} to {days[-1]}"


def markdown(table: list[dict], command: str, when: str = "") -> str:
    """The baselines table in Markdown; ``when`` (:func:`_trained_when`) says when the runs were trained."""
    lines = [
        "# Baselines",
        "",
        f"Made by `{command}`; trained{when} on the project's 2-core host (2 cores of an AMD EPYC), "
        "which other jobs shared, so the wall times are upper bounds.",
        "Success, SPL, collisions and return over held-out planner tasks (`agents/evaluate.py --tasks fresh`, deterministic",
        "policy), mean ± std over the seeds; training steps, wall time and CPU time per seed (CPU time: recorded "
        "since 2026-12-22). Models: "
        "`docs/benchmark/runs/<ID>/<algo>_s<seed>/` (`agents/evaluate.py --model FOLDER` re-scores one).",
        "",
        "| env_id | algo | success | SPL | collisions | mean return | training steps | wall time (s) | CPU time (s) "
        "| seeds | episodes |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---|---:|",
    ]
    for r in table:
        ref = r["algo"] in ("planner", "random")
        success = f"{r['success_mean']:.2f}" if ref else f"{r['success_mean']:.2f} ± {r['success_std']:.2f}"
        steps = "-" if ref else f"{r['timesteps']:,}" + (" (smoke budget)" if r["override"] else "")
        wall = "-" if ref else f"{r['train_wall_time_s']:.0f}"
        cpu = "-" if r.get("train_cpu_time_s") is None else f"{r['train_cpu_time_s']:.0f}"
        seeds = "-" if ref else " ".join(map(str, r["seeds"]))
        lines.append(f"| `{r['env_id']}` | {r['algo']} | {success} | {r['spl']:.2f} | {r['collision_rate']:.2f} | "
                     f"{r['mean_return']:.1f} | {steps} | {wall} | {cpu} | {seeds} | {r['n_episodes']} |")
    tops = best(table)
    lines += [
        "",
        f"Each ID's best algorithm against the goal: held-out success of at least {GOAL_SUCCESS} within "
        f"{GOAL_MINUTES} minutes of training per seed (the mean over the seeds of the wall time, or of the CPU time "
        "where that is smaller: other jobs stretch the wall time, and a training that keeps a core busy takes no "
        "longer than its CPU time on an idle host).",
        "",
        "| env_id | best algo | success | training time (min) | seeds | goal met |",
        "|---|---|---|---:|---|---|",
    ]
    for r in tops:
        lines.append(f"| `{r['env_id']}` | {r['algo']} | {r['success_mean']:.2f} ± {r['success_std']:.2f} | "
                     f"{r['training_time_s'] / 60:.1f} | {' '.join(map(str, r['seeds']))} | {'yes' if r['meets_goal'] else 'no'} |")
    met = sum(r["meets_goal"] for r in tops)
    lines += ["", f"{met} of {len(tops)} IDs meet the goal."]
    return "\n".join(lines) + "\n"


def _algo_color(algo: str) -> str:
    """One colour per algorithm in every panel (matplotlib's cycle, in the order of ``common.ALGOS``)."""
    names = list(common.ALGOS)
    return f"C{names.index(algo) % 10}" if algo in names else "C9"


def plot_curves(out: Path, runs: list[dict], png: Path, bins: int = 25) -> None:
    """Success rate of training episodes against env steps: mean and min-max band over seeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    ids = [i for i in DEFAULT_ALGOS if any(r["env_id"] == i for r in runs)]
    ids += sorted({r["env_id"] for r in runs} - set(ids))
    if not ids:
        return
    ncol = min(4, len(ids))
    nrow = math.ceil(len(ids) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4 * ncol, 3.2 * nrow), squeeze=False)
    for ax, env_id in zip(axes.flat, ids):
        for algo in sorted({r["algo"] for r in runs if r["env_id"] == env_id}):
            curves = []
            rs = [r for r in runs if r["env_id"] == env_id and r["algo"] == algo]
            top = max(r["timesteps"] for r in rs)
            edges = np.linspace(0, top, bins + 1)
            for r in rs:
                c = common.read_curve(out / "runs" / _slug(env_id) / f"{algo}_s{r['seed']}" / common.CURVE_CSV)
                y = np.full(bins, np.nan)
                for b in range(bins):
                    m = (c["timesteps"] > edges[b]) & (c["timesteps"] <= edges[b + 1]) & ~np.isnan(c["success"])
                    if m.any():
                        y[b] = c["success"][m].mean()
                curves.append(y)
            Y = np.array(curves)
            x = 0.5 * (edges[1:] + edges[:-1])
            with warnings.catch_warnings():  # bins no run reached: NaN, not drawn (numpy warns, not errstate)
                warnings.simplefilter("ignore", RuntimeWarning)
                mean = np.nanmean(Y, axis=0)
                lo, hi = np.nanmin(Y, axis=0), np.nanmax(Y, axis=0)
            line, = ax.plot(x, mean, label=f"{algo} ({len(rs)} seeds)", color=_algo_color(algo))
            ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2)
        ax.set_title(env_id.split("/")[-1], fontsize=10)
        ax.set_ylim(-0.02, 1.02)
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v / 1e6:g}M" if v >= 1e6 else f"{v / 1e3:.0f}k"))
        ax.set_xlabel("environment steps")
        ax.set_ylabel("training success rate")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    for ax in list(axes.flat)[len(ids):]:
        ax.set_visible(False)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    with common.atomic_path(png) as tmp:
        fig.savefig(tmp, dpi=90)
    plt.close(fig)


def write_table(a: Args, command: str) -> list[dict]:
    out = Path(a.out)
    runs, refs = collect(out)
    table = rows(runs, refs)
    commit = _git_commit()
    md = Path(a.table)
    md.parent.mkdir(parents=True, exist_ok=True)
    common.atomic_write_text(md, markdown(table, "python agents/benchmark.py", _trained_when(runs)))
    common.atomic_write_text(md.with_suffix(".json"), json.dumps({"command": command, "commit": commit, "rows": table, "best": best(table),
                                                   "runs": runs}, indent=2) + "\n")  # fmt: skip
    plot_curves(out, runs, Path(a.curves))
    return table


def main(argv=None) -> list[dict]:
    a = common.parse_args(Args, argv)
    ids = a.env_ids or list(DEFAULT_ALGOS)
    for env_id in ids:
        if not env_id.startswith("polyworld/"):
            raise SystemExit(f"env_ids (current value: {env_id!r}) must be polyworld IDs, e.g. {list(DEFAULT_ALGOS)[:2]}")
    command = shlex.join(["python", "agents/benchmark.py", *(sys.argv[1:] if argv is None else argv)])
    previous = Path(a.table).with_suffix(".json")
    if a.table_only and previous.exists():  # the rows come from the last run that trained
        command = json.loads(previous.read_text()).get("command", command)
    if not a.table_only:
        for env_id in ids:
            reference_policies(env_id, a)
            for algo in a.algos or DEFAULT_ALGOS.get(env_id, ("ppo",)):
                for seed in a.seeds:
                    t0 = time.perf_counter()
                    r = train_and_evaluate(env_id, algo, seed, a)
                    print(f"{env_id} {algo} seed {seed}: success {r['success_rate']:.2f}, SPL {r['spl']:.2f} "
                          f"({time.perf_counter() - t0:.0f} s)", flush=True)
                    write_table(a, command)
    table = write_table(a, command)
    print(Path(a.table).read_text())
    return table


if __name__ == "__main__":
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    main()
