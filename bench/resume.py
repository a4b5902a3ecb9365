"""Checkpoints and resume of agents/train.py: what they cost, and what a kill changes.

Part 1, PPO on polyworld/Navigate-v0 (the ID's entry of ``agents/hyperparams.yml``: the
demo's 600k steps), per seed, in one run, one training at a time:

* ``off``: uninterrupted, ``--checkpoint-freq 0``;
* ``on``: uninterrupted, the default checkpoints (a tenth of the run: 10 saves);
* ``killed``: the same as ``on``, SIGKILLed ``--kill-delay`` seconds after its
  ``--kill-after``-th checkpoint (mid-rollout: the steps since the checkpoint are lost),
  then ``agents/train.py --resume``.

It prints each run's wall time (the ``train.py`` process, imports included) and learn time, the time the
checkpoints took (the callback's own clock) as a share of the learn time, whether ``off`` and
``on`` trained the same weights (checkpoints draw no random number), and the held-out
success of ``off`` and ``killed`` on the same 100 planner tasks (``agents/evaluate.py
--tasks fresh --seed 100000``) with the binomial standard error of a success rate over
100 episodes, the noise of one evaluation.

Part 2, SAC's checkpoint with its replay buffer (Navigate-v0's entry: 8 envs, a 1M-slot
buffer): the time to save a checkpoint with the buffer filled to 200k transitions (a full
run's), against the time SAC takes to train the 20k steps between two default checkpoints
(its rate measured here on 1,600 steps after ``learning_starts``).

Absolute figures depend on the machine's load (printed).  Takes 10-15 minutes with two
seeds.  Run: ``.venv/bin/python bench/resume.py [--seeds 0 1]``.

One run on this project's shared 2-core machine (load average 7-9): the 9 default
checkpoints of PPO took 0.26 s and 0.31 s of 48-51 s of learning (0.54 %, 0.61 %; the
wall times with and without them, 62-67 s against 68-70 s, differ by the load, not by
them); ``off`` and ``on`` trained the same weights; killed after checkpoint 5 (303,104
steps) and resumed, both seeds ended at 606,208 steps like the uninterrupted runs, with
held-out success 1.00 and 0.98 against 0.97 and 0.96 (seeds 0 and 1; binomial s.e.
0.017 and 0.020).  SAC: 205 env-steps/s; a checkpoint with 200,000 of 1,000,000
transitions is 53 MB (267 MB uncut), saved in 0.21 s, 0.22 % of the 98 s between two.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

ROOT = Path(__file__).resolve().parent.parent
AGENTS = ROOT / "agents"
sys.path.insert(0, str(AGENTS))

ENV_ID = "polyworld/Navigate-v0"
EVAL_SEED = 100_000
EPISODES = 100


def _train(run: Path, seed: int, extra: list[str], kill_after: int | None = None, kill_delay: float = 0.0) -> dict:
    cmd = [sys.executable, str(AGENTS / "train.py"), "--env-id", ENV_ID, "--algo", "ppo", "--seed", str(seed),
           "--run-dir", str(run), "--no-progress-bar", *extra]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
    seen, lines = 0, []
    for line in proc.stdout:
        lines.append(line)
        if kill_after is not None and line.startswith("checkpoint: "):
            seen += 1
            if seen == kill_after:
                time.sleep(kill_delay)
                proc.send_signal(signal.SIGKILL)
                break
    proc.wait()
    wall = time.perf_counter() - t0
    if kill_after is not None:
        if proc.returncode != -signal.SIGKILL:
            raise RuntimeError(f"{cmd} was not killed ({proc.returncode}):\n" + "".join(lines))
        return {"wall_s": wall}
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd} failed ({proc.returncode}):\n" + "".join(lines))
    return {"wall_s": wall, **json.loads((run / "train.json").read_text())}


def _resume(run: Path) -> dict:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, str(AGENTS / "train.py"), "--resume", str(run), "--no-progress-bar"], cwd=ROOT,
                   check=True, capture_output=True)
    return {"wall_s": time.perf_counter() - t0, **json.loads((run / "train.json").read_text())}


def _heldout(run: Path) -> float:
    out = run / "heldout.json"
    subprocess.run([sys.executable, str(AGENTS / "evaluate.py"), "--model", str(run), "--policies", "model", "--tasks",
                    "fresh", "--n-episodes", str(EPISODES), "--seed", str(EVAL_SEED), "--output", str(out)],
                   cwd=ROOT, check=True, capture_output=True)
    return json.loads(out.read_text())["policies"]["model"]["success_rate"]


def _same_weights(a: Path, b: Path) -> bool:
    import common
    import torch

    ma, _, _ = common.load_model(a)
    mb, _, _ = common.load_model(b)
    sa, sb = ma.policy.state_dict(), mb.policy.state_dict()
    return sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)


def part1(seeds: list[int], kill_after: int, kill_delay: float, tmp: Path) -> None:
    print(f"Part 1: PPO on {ENV_ID} (its entry), load average {os.getloadavg()[0]:.1f}", flush=True)
    print("| seed | run | wall (s) | learn (s) | checkpoints | their time (s) | share of learn time | held-out success |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for seed in seeds:
        off, on, killed = tmp / f"off_s{seed}", tmp / f"on_s{seed}", tmp / f"killed_s{seed}"
        r_off = _train(off, seed, ["--checkpoint-freq", "0"])
        r_on = _train(on, seed, [])
        t_kill = _train(killed, seed, [], kill_after=kill_after, kill_delay=kill_delay)
        r_res = _resume(killed)
        s_off, s_killed = _heldout(off), _heldout(killed)
        ck = r_on["checkpoints"]
        print(f"| {seed} | off | {r_off['wall_s']:.1f} | {r_off['learn_time_s']:.1f} | 0 | - | - | {s_off:.2f} |")
        print(f"| {seed} | on | {r_on['wall_s']:.1f} | {r_on['learn_time_s']:.1f} | {ck['saved']} | {ck['seconds']:.2f} | "
              f"{100 * ck['seconds'] / r_on['learn_time_s']:.2f} % | (same weights as off: {_same_weights(off, on)}) |")
        print(f"| {seed} | killed + resumed | {t_kill['wall_s']:.1f} + {r_res['wall_s']:.1f} | {r_res['learn_time_s']:.1f} "
              f"| {r_res['checkpoints']['saved']} (resumed) | {r_res['checkpoints']['seconds']:.2f} | - | {s_killed:.2f} |")
        se = (max(s_off * (1 - s_off), 1e-12) / EPISODES) ** 0.5
        print(f"seed {seed}: killed after checkpoint {kill_after} (+{kill_delay:g} s), resumed from "
              f"{r_res['resumed_from']}, ended at {r_res['timesteps']} steps (uninterrupted: {r_off['timesteps']}); "
              f"held-out {s_killed:.2f} against {s_off:.2f} (binomial s.e. of one evaluation: {se:.3f}); "
              f"wall time with checkpoints / without: {r_on['wall_s'] / r_off['wall_s']:.3f}", flush=True)


def part2(tmp: Path, filled: int = 200_000, steps: int = 1600) -> None:
    import checkpoint
    import common
    import numpy as np
    import torch

    torch.set_num_threads(1)  # as agents/train.py (--torch-threads 1)
    print(f"\nPart 2: SAC on {ENV_ID} (its entry), load average {os.getloadavg()[0]:.1f}", flush=True)
    hp, _ = common.load_hyperparams("sac", ENV_ID)
    env = common.make_vec(ENV_ID, hp["n_envs"], 0, dict(hp.get("train_env_kwargs") or {}))
    from stable_baselines3 import SAC

    model = SAC("MlpPolicy", env, seed=0, device="cpu", **common.algo_kwargs(hp, "sac", env))
    model.learn(hp["learning_starts"] + 8)
    t0 = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    rate = steps / (time.perf_counter() - t0)
    buf = model.replay_buffer
    rng = np.random.default_rng(0)
    per_env = filled // buf.n_envs
    for name in ("observations", "next_observations", "actions", "rewards"):
        a = getattr(buf, name)
        a[:per_env] = rng.standard_normal(a[:per_env].shape).astype(a.dtype)
    buf.pos = per_env
    freq = max(10_000, -(-hp["n_timesteps"] // 10))
    times = []
    for _ in range(3):
        t = time.perf_counter()
        ck = checkpoint.save_checkpoint(tmp / "sac", model, replay_buffer=True)
        times.append(time.perf_counter() - t)
    rb = ck.state["replay_buffer"]
    save = float(np.median(times))
    between = freq / rate
    print(f"SAC trains {rate:.0f} env-steps/s here; a checkpoint every {freq:,} steps = every {between:.0f} s")
    print(f"a checkpoint with the replay buffer at {rb['transitions']:,} of {rb['capacity']:,} transitions: "
          f"{rb['file_bytes'] / 2**20:.0f} MB on disk (the full capacity: {rb['bytes'] / 2**20:.0f} MB), saved in "
          f"{save:.2f} s (median of {', '.join(f'{t:.2f}' for t in times)}): {100 * save / between:.2f} % of the time between two")
    env.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--kill-after", type=int, default=5, help="the checkpoint after which the run is killed")
    ap.add_argument("--kill-delay", type=float, default=1.0, help="seconds after that checkpoint")
    ap.add_argument("--part", choices=["1", "2", "both"], default="both")
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="polyworld-resume-"))
    try:
        if a.part in ("1", "both"):
            part1(a.seeds, a.kill_after, a.kill_delay, tmp)
        if a.part in ("2", "both"):
            part2(tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
