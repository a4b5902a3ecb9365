"""python -m polyworld.warmup: its groups, its arguments, and a run that fills an empty cache."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest

import polyworld  # noqa: F401  (registers the IDs)
from polyworld import warmup

ROOT = Path(__file__).resolve().parents[1]


def _warmup(args: list[str], tmp_path: Path, **extra) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "POLYWORLD_", "_POLYWORLD"))}
    env.update(POLYWORLD_CACHE_DIR=str(tmp_path / "cache"), SDL_VIDEODRIVER="dummy", **extra)
    return subprocess.run([sys.executable, "-m", "polyworld.warmup", *args], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=1200)  # fmt: skip


def test_the_groups_cover_every_registered_id_and_the_shipped_ones_exist():
    table = warmup.groups()
    ids = sorted(k for k in gym.registry if k.startswith("polyworld/"))
    described = " ".join(what for what, _ in table.values())
    assert all(i in described for i in ids)
    assert set(warmup.EVERYDAY) <= set(table) and {"images", "multi", "geometry", "geometry3d"} <= set(table)
    assert all(callable(fn) for _, fn in table.values())


def test_list_and_bad_arguments(tmp_path):
    out = _warmup(["--list"], tmp_path)
    assert out.returncode == 0 and out.stdout.split()[0] == "navigate"
    assert [line.split()[0] for line in out.stdout.splitlines()] == list(warmup.groups())
    bad = _warmup(["--only", "no-such-group"], tmp_path)
    assert bad.returncode == 2 and "unknown groups ['no-such-group']" in bad.stderr
    zero = _warmup(["--jobs", "0"], tmp_path)
    assert zero.returncode == 2 and "--jobs (current value: 0) must be at least 1" in zero.stderr
    assert not (tmp_path / "cache").exists()


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="nothing compiles without the JIT")
def test_a_group_fills_an_empty_cache_with_a_progress_bar_and_no_notice(tmp_path):
    out = _warmup(["--only", "geometry3d"], tmp_path)
    assert out.returncode == 0, out.stderr
    assert "[" + "#" * 24 + "] 1/1" in out.stderr and "geometry3d done" in out.stderr
    assert "1 groups, all compiled; kernels cached in " + str(tmp_path / "cache") in out.stderr
    assert "polyworld: compiling numba kernels" not in out.stderr  # the bar says it; no first-use notice
    assert any((tmp_path / "cache").rglob("polyhedron.*.nbi"))
