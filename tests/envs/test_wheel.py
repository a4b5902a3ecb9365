"""The package as users install it: a wheel built from the repository, used outside it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

PROBE = r"""
import json, os, sys
import gymnasium as gym
import polyworld, polyworld.envs
ids = sorted(k for k in gym.registry if k.startswith("polyworld/"))
for i in ids:
    env = gym.make(i)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    envs = gym.make_vec(i, num_envs=2)
    envs.reset(seed=0)
    envs.step(envs.action_space.sample())
from polyworld import gjk
print(json.dumps({"ids": ids, "package": polyworld.__file__, "envs": polyworld.envs.__file__,
                  "cache": gjk._gjk2d_range.stats.cache_path}))
"""


@pytest.mark.slow
def test_wheel_installs_and_serves_every_id_from_outside_the_repository(tmp_path):
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(wheels),
                    str(ROOT)], check=True, capture_output=True, timeout=600)
    (whl,) = wheels.glob("polyworld-*.whl")
    names = zipfile.ZipFile(whl).namelist()
    assert "polyworld/py.typed" in names and "polyworld/envs/navigate.py" in names
    assert not any(n.startswith(("envs/", "tests/", "agents/")) for n in names)
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(whl)],
                   check=True, capture_output=True, timeout=600)
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_CACHE", "POLYWORLD_"))}
    env.update(PYTHONPATH=str(site), XDG_CACHE_HOME=str(tmp_path / "xdg"), SDL_VIDEODRIVER="dummy")
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=cwd, env=env, capture_output=True, text=True, timeout=1200)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert len(r["ids"]) >= 8
    assert r["package"].startswith(str(site)) and r["envs"].startswith(str(site / "polyworld" / "envs"))
    assert r["cache"].startswith(str(site))  # site-packages writable here: the cache sits beside the sources


def test_read_only_package_folder_caches_in_the_user_cache(tmp_path, monkeypatch):
    """Where the package's own folder is not writable, the kernels go to the user's cache."""
    from polyworld import _numba, gjk

    monkeypatch.delenv("POLYWORLD_CACHE_DIR", raising=False)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    real = _numba._writable
    monkeypatch.setattr(_numba, "_writable", lambda p: "__pycache__" not in p.parts and real(p))
    py_func = getattr(gjk._gjk2d_range, "py_func", gjk._gjk2d_range)
    loc = _numba._StampedLocator.from_function(py_func, gjk.__file__)
    assert Path(loc.get_cache_path()).is_relative_to(tmp_path / "polyworld" / "numba")
    monkeypatch.setattr(_numba, "_writable", lambda p: False)
    assert _numba._StampedLocator.from_function(py_func, gjk.__file__) is None  # numba's own locators then
