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


def _result(family, n, seed, success, variant=""):
    return {"family": family, "variant": variant, "num_levels": n, "seed": seed, "gap": 0.0,
            "train": {"success": success, "spl": 0.5}, "test": {"success": success, "spl": 0.5}}  # fmt: skip


def test_levels_table_keeps_variants_apart(tmp_path):
    import levels_benchmark as lb

    for name, r in {"mazes_n0_s0": _result("mazes", 0, 0, 0.3), "mazes_n0_s1": _result("mazes", 0, 1, 0.5),
                    "mazes-lidar_n0_s0": _result("mazes", 0, 0, 0.9, "lidar")}.items():  # fmt: skip
        (tmp_path / "runs" / name).mkdir(parents=True)
        (tmp_path / "runs" / name / "result.json").write_text(json.dumps(r))
    text = lb.table(tmp_path)
    assert "| mazes | unbounded | 2 | 0.40 +- 0.10 |" in text
    assert "| mazes (lidar) | unbounded | 1 | 0.90 |" in text
    assert lb.run_name(lb.Args(variant="lidar"), "mazes", 100, 2) == "mazes-lidar_n100_s2"


@pytest.mark.parametrize(
    "argv, match",
    [(["--env-kwargs", "lidar_rays=32"], "variant"), (["--variant", "lidar"], "variant"),
     (["--env-kwargs", "lidar_rays", "--variant", "lidar"], "env-kwargs"),
     (["--env-kwargs", "lidar_rays=8", "--variant", "a/b"], "variant"), (["--hp", "gamma=0.999"], "variant"),
     (["--hp", "gamma", "--variant", "far"], "--hp"),
     (["--families", "caves"], "families"), (["--num-levels", "-1"], "num_levels")],
)  # fmt: skip
def test_levels_benchmark_refuses_bad_arguments(tmp_path, argv, match):
    import levels_benchmark as lb

    with pytest.raises(ValueError, match=match):
        lb.main([*argv, "--out", str(tmp_path), "--table-only"])
    assert not (tmp_path / "table.md").exists()
