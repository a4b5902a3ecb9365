"""agents/benchmark.py end to end with a tiny budget (its main, in this process), and a committed model re-scored."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parents[1]
sys.path.insert(0, str(ROOT / "agents"))

import benchmark  # noqa: E402
import evaluate  # noqa: E402
import slim  # noqa: E402

NAV = "polyworld/Navigate-v0"


@pytest.mark.slow
def test_benchmark_trains_evaluates_tabulates_and_resumes(tmp_path, run_main):
    out, md, png = tmp_path / "bench", tmp_path / "benchmark.md", tmp_path / "curves.png"
    argv = ["--env-ids", NAV, "--algos", "ppo", "--seeds", "0", "1", "--total-timesteps", "1024", "--n-episodes", "3",
            "--out", str(out), "--table", str(md), "--curves", str(png)]
    run_main("benchmark.py", *argv)
    runs = out / "runs" / "polyworld_Navigate-v0"
    for seed in (0, 1):
        files = {p.name for p in (runs / f"ppo_s{seed}").iterdir()}
        assert {"model.zip", "vecnormalize.pkl", "result.json", "eval.json", "progress.csv"} <= files
        assert files <= set(benchmark.KEEP)
        assert slim.is_slim(runs / f"ppo_s{seed}" / "model.zip")  # no optimizer state, no value network
    assert not list(runs.glob("*.log"))  # the runs' output goes once they have finished
    data = json.loads(md.with_suffix(".json").read_text())
    algos = [r["algo"] for r in data["rows"]]
    assert algos == ["ppo", "planner", "random"]
    ppo = data["rows"][0]
    assert ppo["seeds"] == [0, 1] and ppo["override"] and ppo["n_episodes"] == 3
    succ = [r["success_rate"] for r in data["runs"]]
    assert ppo["success_mean"] == pytest.approx(sum(succ) / 2)
    assert data["rows"][1]["success_mean"] == 1.0  # the planner solves its own held-out tasks
    text = md.read_text()
    assert "| `polyworld/Navigate-v0` | ppo |" in text and "(smoke budget)" in text and "benchmark.py" in text
    assert png.stat().st_size > 10_000
    # resuming trains nothing: the result files stay as they are
    stamp = (runs / "ppo_s0" / "result.json").stat().st_mtime_ns
    run_main("benchmark.py", *argv)
    assert (runs / "ppo_s0" / "result.json").stat().st_mtime_ns == stamp


def _committed_runs():
    path = ROOT / "docs" / "benchmark.json"
    if not path.exists():
        return []
    return [r for r in json.loads(path.read_text())["runs"] if r["total_timesteps_override"] is None]


@pytest.mark.slow
@pytest.mark.skipif(not _committed_runs(), reason="no benchmark run committed in docs/benchmark.json yet")
def test_a_committed_model_rescores_as_the_table_says():
    """Re-evaluating a committed model on the first held-out tasks of its row repeats
    the episodes recorded when the table was made (deterministic policy, same tasks)."""
    r = _committed_runs()[0]
    run = ROOT / "docs" / "benchmark" / "runs" / benchmark._slug(r["env_id"]) / f"{r['algo']}_s{r['seed']}"
    k = 5
    res = evaluate.evaluate(r["env_id"], ["model"], n_episodes=k, seed=r["eval_seed"], model_path=run, tasks="fresh")
    again = [e["success"] for e in res["episodes"]["model"]]
    recorded = [e["success"] for e in json.loads((run / "eval.json").read_text())["episodes"]["model"][:k]]
    assert again == recorded
    rows = json.loads((ROOT / "docs" / "benchmark.json").read_text())["rows"]
    row = next(x for x in rows if x["env_id"] == r["env_id"] and x["algo"] == r["algo"])
    assert abs(sum(again) / k - row["success_mean"]) <= max(3 * row["success_std"], 0.4)


def test_thin_curve_keeps_equal_weight_means(tmp_path):
    """A long curve becomes at most CURVE_ROWS rows of means over consecutive episodes; a short one is kept."""
    import numpy as np

    rng = np.random.default_rng(0)
    n = 1234
    t = np.cumsum(rng.integers(1, 300, n))
    ret, length = rng.normal(size=n), rng.integers(1, 250, n).astype(float)
    succ = (rng.random(n) < 0.3).astype(float)
    succ[::7] = np.nan  # episodes that report no success
    path = tmp_path / "progress.csv"
    fmt = lambda v: "" if np.isnan(v) else repr(float(v))  # noqa: E731
    path.write_text("timesteps,return,length,success\n"
                    + "".join(f"{a},{float(b)!r},{float(c)!r},{fmt(d)}\n" for a, b, c, d in zip(t, ret, length, succ)))
    benchmark.thin_curve(path, rows=100)
    c = benchmark.common.read_curve(path)
    k = 13  # ceil(1234 / 100)
    assert len(c["timesteps"]) == 95 and c["timesteps"][-1] == t[-1] and c["timesteps"][0] == t[k - 1]
    np.testing.assert_allclose(c["return"][1], ret[k:2 * k].mean(), rtol=1e-5)
    np.testing.assert_allclose(c["success"][0], np.nanmean(succ[:k]), rtol=1e-5)
    np.testing.assert_allclose(c["length"][-1], length[94 * k:].mean(), rtol=1e-5)
    before = path.read_text()
    benchmark.thin_curve(path, rows=100)  # already short: unchanged
    assert path.read_text() == before


def _row(env_id, algo, success, minutes, seeds=(0, 1, 2), cpu_minutes=None):
    return {"env_id": env_id, "algo": algo, "success_mean": success, "success_std": 0.01, "spl": 0.5,
            "collision_rate": 0.0, "mean_return": 1.0, "timesteps": 1000, "train_wall_time_s": 60.0 * minutes,
            "train_cpu_time_s": None if cpu_minutes is None else 60.0 * cpu_minutes,
            "seeds": list(seeds), "n_episodes": 100, "override": False, "commits": ["abc"]}


def test_best_row_per_id_against_the_goal():
    """best(): the trained row of highest success per ID (the planner's never counts; ties: the faster),
    the goal met at success >= 0.9 within 20 minutes, both bounds inclusive; the table says how many meet it."""
    table = [
        _row("A", "ppo", 0.9, 20.0), _row("A", "sac", 0.5, 1.0), _row("A", "planner", 1.0, 0.0, ()),
        _row("B", "ppo", 0.95, 21.0), _row("B", "sac", 0.95, 25.0),
        _row("C", "ppo", 0.89, 1.0), _row("C", "random", 0.0, 0.0, ()),
        _row("D", "ppo", 0.93, 32.0, cpu_minutes=6.5), _row("E", "ppo", 0.93, 19.0, cpu_minutes=25.0),
    ]
    got = {r["env_id"]: r for r in benchmark.best(table)}
    assert [got[i]["algo"] for i in "ABCDE"] == ["ppo"] * 5
    # a busy host's wall time is bounded by the CPU time where that is smaller, and only then
    assert [got[i]["meets_goal"] for i in "ABCDE"] == [True, False, False, True, True]
    text = benchmark.markdown(table, "python agents/benchmark.py", benchmark._trained_when(
        [{"finished": "2026-12-10 10:00:00"}, {"finished": "2026-12-22 09:00:00"}, {}]))
    assert "trained from 2026-12-10 to 2026-12-22 on" in text
    assert "| `A` | ppo | 0.90 ± 0.01 | 20.0 | 0 1 2 | yes |" in text
    assert "| `C` | ppo | 0.89 ± 0.01 | 1.0 | 0 1 2 | no |" in text
    assert "| `D` | ppo | 0.93 ± 0.01 | 6.5 | 0 1 2 | yes |" in text and "| 1,000 | 1920 | 390 | 0 1 2 | 100 |" in text
    assert "| 1,000 | 1200 | - | 0 1 2 | 100 |" in text  # no CPU time on record
    assert "3 of 5 IDs meet the goal." in text
