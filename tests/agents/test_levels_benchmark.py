"""agents/levels_benchmark.py end to end with a tiny budget: trains, evaluates both splits, tabulates, resumes."""

from __future__ import annotations

import json

import pytest


@pytest.mark.slow
def test_levels_benchmark_trains_evaluates_tabulates_and_resumes(tmp_path, run_main):
    out = tmp_path / "levels"
    argv = ["--families", "clutter", "--num-levels", "8", "--seeds", "0", "--total-timesteps", "256", "--n-envs", "2",
            "--n-eval", "2", "--out", str(out)]  # fmt: skip
    run_main("levels_benchmark.py", *argv)
    run = out / "runs" / "clutter_n8_s0"
    res = json.loads((run / "result.json").read_text())
    assert res["num_levels"] == 8 and res["train"]["episodes"] == 2 and res["test"]["episodes"] == 2
    assert res["test"]["env_kwargs"] == {"num_levels": 0, "start_level": 10**6}
    assert res["gap"] == pytest.approx(res["train"]["success"] - res["test"]["success"])
    assert (run / "train" / "model.zip").exists()
    import slim

    assert slim.is_slim(run / "train" / "model.zip") and not (run / "train" / "checkpoints").exists()
    text = (out / "table.md").read_text()
    assert "| clutter | 8 | 1 |" in text
    stamp = (run / "result.json").stat().st_mtime_ns
    run_main("levels_benchmark.py", *argv)  # resuming trains nothing
    assert (run / "result.json").stat().st_mtime_ns == stamp
