"""The package as users install it: a wheel built from the repository, used outside it."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]

PROBE = r"""
import json, os, sys
import gymnasium as gym
import numpy as np
import polyworld, polyworld.envs
from numba.core.dispatcher import Dispatcher
from polyworld.geometry import gjk
# first of all, the kernel that the test made sure the checkout had cached
square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
dist = float(gjk._gjk2d(square, square + 2.0)[0])
st = gjk._gjk2d.stats
gjk2d = {"dist": dist, "cache": st.cache_path, "hits": sum(st.cache_hits.values()), "misses": sum(st.cache_misses.values())}
ids = sorted(k for k in gym.registry if k.startswith("polyworld/"))
for i in ids:
    env = gym.make(i)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    envs = gym.make_vec(i, num_envs=2)
    envs.reset(seed=0)
    envs.step(envs.action_space.sample())
kernels = {id(d): d for m in list(sys.modules.values()) if getattr(m, "__name__", "").startswith("polyworld")
           for d in vars(m).values() if isinstance(d, Dispatcher)}.values()
print(json.dumps({"ids": ids, "package": polyworld.__file__, "envs": polyworld.envs.__file__,
                  "cache": gjk._gjk2d_range.stats.cache_path,
                  "gjk2d": gjk2d,
                  "hits": sum(sum(d.stats.cache_hits.values()) for d in kernels),
                  "misses": sum(sum(d.stats.cache_misses.values()) for d in kernels)}))
"""


def copy_kernel_cache(site: Path) -> int:
    """Copy the checkout's cached kernels (``__pycache__/*.nbi``, ``*.nbc`` of ``polyworld/`` and
    of ``envs/``, which installs as ``polyworld/envs``) beside the same sources under ``site``.

    The installed sources are the checkout's, and the stamp hashes the sources by their
    installed paths (``polyworld._numba.source_stamp``): the installed copy loads these
    kernels instead of compiling them.  Kernels the checkout has not cached (a cold cache),
    or cached for other sources, are compiled by the installed copy as before.  The index
    files are copied first: numba writes a kernel's data file before the index that names it,
    so a kernel cached meanwhile by another test process is either whole or absent here.
    """
    pairs = [(ROOT / "polyworld", site / "polyworld"), (ROOT / "envs", site / "polyworld" / "envs")]
    copied = 0
    for ext in ("nbi", "nbc"):
        for src, dst in pairs:
            for f in src.glob(f"**/__pycache__/*.{ext}"):
                target = dst / f.relative_to(src)
                if target.parent.parent.is_dir():  # beside sources that the wheel installed
                    target.parent.mkdir(exist_ok=True)
                    shutil.copyfile(f, target)
                    copied += 1
    return copied


@pytest.mark.slow
def test_wheel_installs_and_serves_every_id_from_outside_the_repository(tmp_path):
    wheels = tmp_path / "wheels"
    # a pure wheel, without the shipped kernels (setup.py; their loading is tested in tests/test_numba.py):
    # compiling them for every CPU level would take minutes; this test copies the checkout's cache instead
    build_env = dict(os.environ, POLYWORLD_SHIP_KERNELS="0")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(wheels),
                    str(ROOT)], check=True, capture_output=True, timeout=600, env=build_env)  # fmt: skip
    (whl,) = wheels.glob("polyworld-*.whl")
    assert whl.name.endswith("-py3-none-any.whl"), whl.name
    names = zipfile.ZipFile(whl).namelist()
    assert "polyworld/py.typed" in names and "polyworld/envs/navigate.py" in names
    assert not any(n.startswith("polyworld/_cache/") for n in names)
    assert not any(n.startswith(("envs/", "tests/", "agents/")) for n in names)
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(whl)],
                   check=True, capture_output=True, timeout=600)
    # One kernel surely in the checkout's cache (this process compiles or loads it), for the probe
    # to load from its own copy; then every kernel the checkout has cached so far.
    from numba.core.dispatcher import Dispatcher

    from polyworld.geometry import gjk

    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    gjk._gjk2d(square, square + 2.0)
    cached_here = isinstance(gjk._gjk2d, Dispatcher) and (
        Path(gjk._gjk2d.stats.cache_path).resolve() == (ROOT / "polyworld" / "__pycache__").resolve())
    copied = copy_kernel_cache(site)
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
    assert r["gjk2d"]["dist"] == pytest.approx(math.sqrt(2.0))
    assert r["gjk2d"]["cache"].startswith(str(site))
    if cached_here:  # (not when POLYWORLD_CACHE_DIR or NUMBA_CACHE_DIR moves the checkout's cache)
        # the installed copy loaded machine code from its own folder, copied from the checkout's
        assert copied > 0 and r["gjk2d"]["hits"] == 1 and r["gjk2d"]["misses"] == 0, (copied, r)


def test_read_only_package_folder_caches_in_the_user_cache(tmp_path, monkeypatch):
    """Where the package's own folder is not writable, the kernels go to the user's cache."""
    from polyworld import _numba
    from polyworld.geometry import gjk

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
