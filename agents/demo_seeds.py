"""The demo on several training seeds (``make demo-seeds``): its margin on this machine.

Runs ``agents/demo.py --seed k`` for each seed, one after the other, each as ``make demo``
runs it (a fresh process) into ``<out>/s<k>/``, without the recording
(``--record-episodes 0``), and prints one table: per seed the held-out success (100
planner tasks), the success on the env's own ``reset(seed)`` episodes, the held-out SPL,
the kernel warm-up before training (demo.py's step 0: the first compile of a fresh clone, a
cache load after it), the training time (wall and CPU seconds: the CPU time is about the wall
time the training takes on a core of its own) and the load average at the run's end, with the
host (CPU, cores, load average at the start) and the date stated once.
It writes the table to ``<out>/seeds.md`` and the figures to ``<out>/seeds.json``, and exits
with status 1 when a seed misses the margin: held-out success at least
:data:`MARGIN_SUCCESS`, the env's own at least :data:`MARGIN_ENV_TASKS`, training at most
:data:`MAX_TRAIN_S` seconds.

Examples
--------
::

    python agents/demo_seeds.py                    # seeds 0-4
    python agents/demo_seeds.py --seeds 5 6 --out runs/more_seeds
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import common

AGENTS = Path(__file__).resolve().parent
#: Held-out success every seed must reach (the demo's target, 0.95, with a margin).
MARGIN_SUCCESS = 0.96
#: Success on the env's own episodes every seed must reach.
MARGIN_ENV_TASKS = 0.93
#: Training seconds (demo.py's train_s: imports aside, env making, learning, periodic evaluations).
MAX_TRAIN_S = 60.0


@dataclass
class Args:
    """Run the demo on several training seeds and tabulate held-out and own-task success and training time."""

    seeds: list[int] = field(default_factory=lambda: [0, 1, 2, 3, 4])
    """training seeds (each a demo run of its own)"""
    out: str = str(common.RUNS_ROOT / "demo_seeds")
    """folder of the runs (one sub-folder per seed) and of the table"""
    total_timesteps: int | None = None
    """override the demo's training steps (smoke tests; the table then says so)"""
    n_episodes: int = 100
    """evaluation episodes per policy and task set"""


def host() -> str:
    """This machine in one phrase: CPU model, cores, load average now."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"
    return f"{cpu}, {os.cpu_count()} cores, load average {load}"


def markdown(rows: list[dict], where: str, date: str, override: int | None) -> str:
    lines = [f"Demo seeds on {where}, {date}" + (f" (smoke budget: {override} steps)" if override else "") + ":", "",
             "| training seed | held-out success | own-task success | held-out SPL | kernel warm-up (s) | training (s) "
             "| its CPU time (s) | load average |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        warm = "-" if r["compile_s"] is None else f"{r['compile_s']:.0f}"
        lines.append(f"| {r['seed']} | {r['success_rate']:.2f} | {r['env_tasks_success_rate']:.2f} | {r['spl']:.2f} | "
                     f"{warm} | {r['train_s']:.0f} | {r['train_cpu_s']:.0f} | {r['load']:.1f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> list[dict]:
    args = common.parse_args(Args, argv)
    if not args.seeds:
        raise SystemExit("seeds (current value: []) must name at least one training seed")
    if min(args.seeds) < 0:
        raise SystemExit(f"seeds (current value: {args.seeds}) must be at least 0")
    if args.n_episodes < 1:
        raise SystemExit(f"n_episodes (current value: {args.n_episodes}) must be at least 1")
    if args.total_timesteps is not None and args.total_timesteps < 1:
        raise SystemExit(f"total_timesteps (current value: {args.total_timesteps}) must be at least 1")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    where, date = host(), time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    rows = []
    for seed in args.seeds:
        run = out / f"s{seed}"
        cmd = [sys.executable, str(AGENTS / "demo.py"), "--seed", str(seed), "--out", str(run), "--record-episodes", "0",
               "--n-episodes", str(args.n_episodes), "--no-progress-bar"]
        if args.total_timesteps is not None:
            cmd += ["--total-timesteps", str(args.total_timesteps)]
        print(f"seed {seed}: {' '.join(cmd[1:])}", flush=True)
        res = subprocess.run(cmd, capture_output=True, text=True)
        (run / "demo.log").write_text(res.stdout + res.stderr)
        if res.returncode != 0:
            raise SystemExit(f"demo.py --seed {seed} failed (exit {res.returncode}); see {run / 'demo.log'}:\n"
                             + "\n".join((res.stdout + res.stderr).strip().splitlines()[-5:]))
        s = json.loads((run / "summary.json").read_text())
        row = {k: s[k] for k in ("success_rate", "env_tasks_success_rate", "spl", "train_s", "train_cpu_s", "timesteps")}
        row["seed"] = seed
        row["compile_s"] = s.get("compile_s")  # demo.py's kernel warm-up before training (not in train_s)
        row["load"] = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")  # 1-minute, at the run's end
        row["meets_success_margin"] = (row["success_rate"] >= MARGIN_SUCCESS
                                       and row["env_tasks_success_rate"] >= MARGIN_ENV_TASKS)  # fmt: skip
        row["within_time"] = row["train_s"] <= MAX_TRAIN_S
        row["meets_margin"] = row["meets_success_margin"] and row["within_time"]
        rows.append(row)
        print(f"seed {seed}: held-out {row['success_rate']:.2f}, own tasks {row['env_tasks_success_rate']:.2f}, "
              f"training {row['train_s']:.0f} s", flush=True)
    table = markdown(rows, where, date, args.total_timesteps)
    (out / "seeds.md").write_text(table)
    met = all(r["meets_margin"] for r in rows)
    (out / "seeds.json").write_text(json.dumps({"host": where, "date": date, "rows": rows, "margin": {
        "success_rate": MARGIN_SUCCESS, "env_tasks_success_rate": MARGIN_ENV_TASKS, "train_s": MAX_TRAIN_S},
        "meets_margin": met, "total_timesteps_override": args.total_timesteps}, indent=2) + "\n")  # fmt: skip
    print(table)
    print(f"{sum(r['meets_success_margin'] for r in rows)} of {len(rows)} seeds meet the success margin (held-out >= "
          f"{MARGIN_SUCCESS}, own tasks >= {MARGIN_ENV_TASKS}); {sum(r['within_time'] for r in rows)} of {len(rows)} "
          f"train within {MAX_TRAIN_S:.0f} s (the training time grows with the machine's load: see the last column)")
    if not met:
        sys.exit(1)
    return rows


if __name__ == "__main__":
    main()
