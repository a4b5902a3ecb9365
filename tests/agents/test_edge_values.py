"""Edge values of the arguments of demo.py, evaluate.py and record.py: each runs, or is refused up front.

A refused value fails with a ``ValueError`` that names the argument, the value given and
what is allowed, before anything trains, loads or writes; an allowed edge (one episode,
no recording, no held frames, no witness segments) runs.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "agents"))

NAV = "polyworld/Navigate-v0"


#: Refusals of every script: (bad arguments, message).
COMMON_REFUSALS = [
    (["--n-episodes", "0"], "n_episodes (current value: 0) must be at least 1"),
    (["--seed", "-1"], "seed (current value: -1) must be at least 0"),
]
#: Each script's refusals: its output argument and a name for it in the test's folder, its other arguments, then its
#: own (bad arguments, message) pairs besides COMMON_REFUSALS; every one is refused before anything is written there.
REFUSALS = {
    "demo.py": ("--out", "demo", ["--no-progress-bar"], [
        (["--record-episodes", "-1"], "record_episodes (current value: -1) must be at least 0"),
        (["--eval-seed", "-3"], "eval_seed (current value: -3) must be at least 0"),
        (["--eval-freq", "-1"], "eval_freq (current value: -1) must be at least 0"),
        (["--torch-threads", "0"], "torch_threads (current value: 0) must be at least 1"),
        (["--total-timesteps", "0"], "total_timesteps (current value: 0) must be at least 1"),
    ]),
    "evaluate.py": ("--output", "eval.json", ["--env-id", "CartPole-v1", "--policies", "random"], [
        (["--plot-episodes", "0"], "plot_episodes (current value: 0) must be at least 1"),
        (["--tasks", "pool"], "tasks (current value: 'pool') must be one of ['env', 'fresh']"),
        (["--policies", "expert"], "policy (current value: 'expert') must be one of ['model', 'planner', 'random', 'waypoint']"),
    ]),
    "record.py": ("--output", "clip", ["--policy", "random", "--env-id", NAV], [
        (["--size", "8"], "size (current value: 8) must be at least 16"),
        (["--fps", "0"], "fps (current value: 0) must be at least 1"),
        (["--frame-skip", "0"], "frame_skip (current value: 0) must be at least 1"),
        (["--hold", "-1"], "hold (current value: -1) must be at least 0"),
        (["--n-witnesses", "-1"], "n_witnesses (current value: -1) must be at least 0"),
        (["--max-steps", "0"], "max_steps (current value: 0) must be at least 1"),
        (["--formats", "webm"], "format (current value: 'webm') must be 'gif' or 'mp4'"),
    ]),
}  # fmt: skip


@pytest.mark.parametrize("script, args, message", [
    (script, args, message) for script, (*_, own) in REFUSALS.items() for args, message in COMMON_REFUSALS + own
])  # fmt: skip
def test_scripts_refuse_before_writing(tmp_path, run_main, script, args, message):
    flag, name, fixed, _ = REFUSALS[script]
    with pytest.raises(ValueError) as e:
        run_main(script, flag, tmp_path / name, *fixed, *args)
    assert message in str(e.value)
    assert not list(tmp_path.iterdir())  # refused before the run folder or any output was made


@pytest.mark.slow
def test_demo_without_recording(tmp_path, run_main):
    """``--record-episodes 0`` trains and evaluates, then skips the recording (no rollout files, none listed)."""
    out = tmp_path / "demo"
    ran = run_main("demo.py", "--out", out, "--total-timesteps", 512, "--n-episodes", 1, "--record-episodes", 0,
                   "--eval-freq", 0, "--no-progress-bar", "--no-warmup")  # fmt: skip
    assert "recording skipped" in ran.stdout and "[0/3]" not in ran.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_episodes"] == 1 and "record_s" not in summary and "compile_s" not in summary
    assert not any(k.startswith("rollout") for k in summary["files"])
    assert not list(out.glob("rollout*"))
    for path in summary["files"].values():
        assert Path(path).exists(), path


def test_evaluate_one_episode(tmp_path, run_main):
    out = tmp_path / "eval.json"
    run_main("evaluate.py", "--env-id", "CartPole-v1", "--policies", "random", "--n-episodes", 1, "--seed", 0,
             "--output", out)  # fmt: skip
    result = json.loads(out.read_text())
    assert result["policies"]["random"]["n_episodes"] == 1 and [e["seed"] for e in result["episodes"]["random"]] == [0]


def test_record_at_the_smallest_allowed_values(tmp_path, run_main):
    """One episode, the smallest frame, no held frames, no witness segments, a one-step cap: 2 frames."""
    import imageio.v3 as iio

    out = tmp_path / "clip"
    ran = run_main("record.py", "--policy", "planner", "--env-id", NAV, "--output", out, "--n-episodes", 1, "--size", 16,
                   "--hold", 0, "--n-witnesses", 0, "--max-steps", 1, "--fps", 1, "--seed", 0)  # fmt: skip
    assert ran.result["frames"] == 2 and ran.result["episodes"][0]["length"] == 1
    gif = iio.imread(out.with_suffix(".gif"))
    assert gif.shape[:3] == (2, 16, 16)
    assert out.with_suffix(".mp4").stat().st_size > 0


@pytest.mark.slow
def test_demo_seeds_tabulates_and_reports_a_missed_margin(tmp_path, run_main):
    """demo_seeds.py on one seed with a smoke budget: the table and figures are written, and the missed
    margin (an untrained policy) is the exit status 1."""
    out = tmp_path / "seeds"
    with pytest.raises(SystemExit) as e:
        run_main("demo_seeds.py", "--seeds", 3, "--out", out, "--total-timesteps", 512, "--n-episodes", 1)
    assert e.value.code == 1
    data = json.loads((out / "seeds.json").read_text())
    (row,) = data["rows"]
    assert row["seed"] == 3 and not row["meets_margin"] and data["total_timesteps_override"] == 512
    assert 0 < row["train_cpu_s"] and row["train_s"] > 0
    table = (out / "seeds.md").read_text()
    assert "| 3 |" in table and "cores" in table and "smoke budget" in table
    assert (out / "s3" / "summary.json").exists() and not list((out / "s3").glob("rollout*"))


@pytest.mark.parametrize("args, message", [
    (["--seeds"], "seeds (current value: []) must name at least one training seed"),
    (["--seeds", "-1"], "seeds (current value: [-1]) must be at least 0"),
    (["--n-episodes", "0"], "n_episodes (current value: 0) must be at least 1"),
])  # fmt: skip
def test_demo_seeds_refuses(tmp_path, run_main, args, message):
    with pytest.raises(SystemExit, match=re.escape(message)):
        run_main("demo_seeds.py", "--out", tmp_path / "x", *args)
    assert not (tmp_path / "x").exists()
