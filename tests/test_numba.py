"""The kernel presets and the package-wide numba cache (polyworld/_numba.py)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numba
import pytest

import polyworld
import polyworld.envs
from polyworld import _numba

ROOT = Path(__file__).resolve().parents[1]

# One process: a batch GJK over two far-apart 8-gons.  _batch_distance_convex (batch.py)
# calls _gjk2d_range (gjk.py), whose iteration cap is constants.GJK_MAX_ITERS.
PROBE = textwrap.dedent(
    """
    import json, math
    import numpy as np
    import polyworld, polyworld.envs
    import polyworld as pw
    from polyworld.geometry import batch

    t = np.linspace(0, 2 * math.pi, 9)[:-1]
    A = pw.Polygon(np.c_[np.cos(t), np.sin(t)])
    B = pw.Polygon(np.c_[np.cos(t + 0.2) + 3.7, np.sin(t + 0.2) + 1.3])
    d = float(pw.batch_distance(pw.PolygonSet([A]), pw.PolygonSet([B]))[0])
    stats = batch._batch_distance_convex.stats
    print(json.dumps({
        "d": d,
        "hits": sum(stats.cache_hits.values()),
        "misses": sum(stats.cache_misses.values()),
        "cache_path": stats.cache_path,
        "package": polyworld.__file__,
        "envs": polyworld.envs.__file__,
    }))
    """
)


def _run(pkg_root: Path, cache: Path, cwd: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "POLYWORLD_"))}
    env.update(PYTHONPATH=str(pkg_root), POLYWORLD_CACHE_DIR=str(cache), PYTHONDONTWRITEBYTECODE="1")
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="the cache needs the JIT")
def test_an_edit_to_a_constant_read_by_another_module_reaches_the_next_process(tmp_path):
    """numba's own cache checks only the kernel's file; polyworld's stamp covers every
    source file, so an edit to constants.py recompiles batch.py's kernel (which inlines
    gjk.py's, which reads the constant) in the next process."""
    pkg = tmp_path / "site"
    shutil.copytree(Path(polyworld.__file__).parent, pkg / "polyworld",
                    ignore=shutil.ignore_patterns("__pycache__"))
    if not (pkg / "polyworld" / "envs").exists():  # a checkout: polyworld.envs lives in envs/
        shutil.copytree(ROOT / "envs", pkg / "polyworld" / "envs", ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()

    first = _run(pkg, cache, cwd)
    assert first["package"].startswith(str(pkg)) and first["envs"].startswith(str(pkg))
    assert first["cache_path"].startswith(str(cache))
    assert first["misses"] == 1 and first["hits"] == 0
    again = _run(pkg, cache, cwd)
    assert again["hits"] == 1 and again["misses"] == 0 and again["d"] == first["d"]

    constants = pkg / "polyworld" / "constants.py"
    text = constants.read_text()
    assert "\nGJK_MAX_ITERS = 64\n" in text
    constants.write_text(text.replace("\nGJK_MAX_ITERS = 64\n", "\nGJK_MAX_ITERS = 1\n"))
    edited = _run(pkg, cache, cwd)
    assert edited["misses"] == 1 and edited["hits"] == 0
    assert edited["d"] > first["d"]  # one GJK iteration: only an upper bound of the distance


def test_source_stamp_covers_both_package_folders():
    roots = _numba._package_roots()
    assert Path(polyworld.__file__).resolve().parent in roots
    envs_dir = Path(polyworld.envs.__file__).resolve().parent
    assert any(r == envs_dir or r in envs_dir.parents for r in roots)
    files = {p.name for p in _numba._sources()}
    assert {"constants.py", "gjk.py", "navigate.py", "vector.py"} <= files
    assert len(_numba.source_stamp()) == 64


def test_kernels_use_the_stamped_locator():
    if os.environ.get("NUMBA_DISABLE_JIT") == "1":
        pytest.skip("no dispatchers without the JIT")
    from polyworld.geometry import batch, gjk

    for dispatcher in (gjk._gjk2d_range, batch._batch_distance_convex):
        assert isinstance(dispatcher._cache._impl.locator, _numba._StampedLocator)
        assert dispatcher._cache._impl.locator.get_source_stamp() == _numba.source_stamp()


def test_batched_kernels_release_the_gil():
    """The kernels that polyworld._team's threads run together are compiled nogil (else they would take turns)."""
    if os.environ.get("NUMBA_DISABLE_JIT") == "1":
        pytest.skip("no dispatchers without the JIT")
    from polyworld.envs import dynamic, vector
    from polyworld.geometry import batch

    for k in (batch._batch_distance_convex, batch._batch_distance, batch._batch_intersects_convex,
              batch._batch_intersects, batch._batch_distance3d, batch._batch_intersects3d, vector._vector_step,
              vector._vector_reset, vector._vector_images, dynamic._dyn_vector_step, dynamic._dyn_vector_reset):  # fmt: skip
        assert k.targetoptions.get("nogil") is True, k
        assert not k.targetoptions.get("parallel"), k


def test_presets_map_to_numba_flags():
    assert _numba._flags(False, False, True, False) == {"cache": True}
    assert _numba._flags(True, True, False, True) == {
        "cache": True, "inline": "always", "nogil": True, "error_model": "numpy", "_nrt": False
    }


def test_numba_is_within_the_tested_range():
    """Kernels compiled with allocates=False use numba's private _nrt option, tested on
    the versions pyproject.toml admits."""
    lo, hi = _numba.TESTED_NUMBA
    assert lo <= _numba._numba_version() < hi, numba.__version__
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert f'"numba>={lo[0]}.{lo[1]},<{hi[0]}.{hi[1]}"' in pyproject


def test_cache_dir_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("POLYWORLD_CACHE_DIR", str(tmp_path / "pw"))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "nb"))
    assert _numba._explicit_root() == tmp_path / "pw"
    monkeypatch.delenv("POLYWORLD_CACHE_DIR")
    assert _numba._explicit_root() == tmp_path / "nb"
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    assert _numba._explicit_root() is None
    assert all(d.name == "__pycache__" or "polyworld" in d.parts for d in _numba.cache_dirs())


def test_clear_cache_deletes_cache_files_from_every_place(tmp_path, monkeypatch):
    src = tmp_path / "pkg" / "mod.py"
    src.parent.mkdir()
    src.write_text("")
    monkeypatch.setattr(_numba, "_sources", lambda: [src])
    monkeypatch.setattr(_numba, "_user_cache_root", lambda: tmp_path / "user")
    monkeypatch.setenv("POLYWORLD_CACHE_DIR", str(tmp_path / "explicit"))
    places = [tmp_path / "explicit" / _numba._subdir(src), src.parent / "__pycache__",
              tmp_path / "user" / _numba._subdir(src)]
    assert sorted(_numba.cache_dirs()) == sorted(places)
    for d in places:
        d.mkdir(parents=True)
        for name in ("mod._k-3.py311.nbi", "mod._k-3.py311.1.nbc", "mod.cpython-311.pyc"):
            (d / name).write_text("x")
    assert _numba.clear_cache() == 6
    for d in places:
        assert [p.name for p in d.iterdir()] == ["mod.cpython-311.pyc"]
    assert _numba.clear_cache() == 0
    assert polyworld.clear_cache is _numba.clear_cache


NOTICE = "polyworld: compiling numba kernels"
# One small kernel: the shape test behind pw.Polygon
SHAPE = "import polyworld as pw\nprint(pw.Polygon([(0, 0), (2, 0), (1, 1)]).is_convex)\n"


def _python(code: str, env_update: dict, pkg_root: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter outside the checkout (polyworld from ``pkg_root`` when given)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "POLYWORLD_", "_POLYWORLD"))}
    if pkg_root is not None:
        env["PYTHONPATH"] = str(pkg_root)
    env.update(env_update)
    cwd = (pkg_root or Path(env_update.get("POLYWORLD_CACHE_DIR", ROOT))).parent
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=cwd, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return out


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="nothing compiles without the JIT")
def test_a_cold_start_says_what_compiles_once_and_a_warm_one_nothing(tmp_path):
    """The first compilation of a process prints one line on stderr: what compiles, how long, that it is
    once, where the cache lives; the next process loads the kernel from that cache and prints nothing."""
    cache = tmp_path / "cache"
    cold = _python(SHAPE, {"POLYWORLD_CACHE_DIR": str(cache), "POLYWORLD_SHIPPED_CACHE": "0"})
    lines = [line for line in cold.stderr.splitlines() if NOTICE in line]
    assert len(lines) == 1, cold.stderr
    assert "_shape_kernel" in lines[0] and "once" in lines[0] and str(cache) in lines[0] and " s " in lines[0]
    assert any(cache.rglob("*.nbi"))
    warm = _python(SHAPE, {"POLYWORLD_CACHE_DIR": str(cache), "POLYWORLD_SHIPPED_CACHE": "0"})
    assert NOTICE not in warm.stderr and warm.stdout == cold.stdout


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="nothing compiles without the JIT")
def test_quiet_compiles_silences_the_notice(tmp_path):
    code = "from polyworld import _numba\n_numba.quiet_compiles()\n" + SHAPE
    out = _python(code, {"POLYWORLD_CACHE_DIR": str(tmp_path), "POLYWORLD_SHIPPED_CACHE": "0"})
    assert NOTICE not in out.stderr and any(tmp_path.rglob("*.nbi"))


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="the cache needs the JIT")
def test_the_shipped_kernels_serve_an_empty_cache_and_native_code_comes_first(tmp_path):
    """Kernels compiled for the generic CPU into the package's _cache folder (as ``--portable`` does for
    a wheel) load in a process of the native CPU whose own cache is empty: no compilation, no notice.
    POLYWORLD_SHIPPED_CACHE=0 ignores them; once the native kernel is cached, it is the one loaded."""
    pkg = tmp_path / "site"
    shutil.copytree(Path(polyworld.__file__).parent, pkg / "polyworld", ignore=shutil.ignore_patterns("__pycache__", "_cache"))
    if not (pkg / "polyworld" / "envs").exists():
        shutil.copytree(ROOT / "envs", pkg / "polyworld" / "envs", ignore=shutil.ignore_patterns("__pycache__"))
    shipped = pkg / "polyworld" / "_cache"
    build = {"NUMBA_CPU_NAME": "generic", _numba._PORTABLE_OUT: str(shipped), "POLYWORLD_CACHE_DIR": str(tmp_path / "x")}
    _python(PROBE, build, pkg)
    assert {p.parent.relative_to(shipped).as_posix() for p in shipped.rglob("*.nbi")} >= {"polyworld/geometry"}
    assert not (tmp_path / "x").exists()  # the portable build writes into its own folder only

    user = tmp_path / "user"
    first = _python(PROBE, {"POLYWORLD_CACHE_DIR": str(user)}, pkg)
    got = json.loads(first.stdout.strip().splitlines()[-1])
    assert got["hits"] == 1 and got["misses"] == 0 and NOTICE not in first.stderr
    assert not any(user.rglob("*.nbc"))  # nothing compiled, nothing saved

    off = _python(PROBE, {"POLYWORLD_CACHE_DIR": str(user), "POLYWORLD_SHIPPED_CACHE": "0"}, pkg)
    native = json.loads(off.stdout.strip().splitlines()[-1])
    assert native["misses"] == 1 and NOTICE in off.stderr and native["d"] == got["d"]
    # the native entry is cached now, beside nothing else: the next process loads it, not the shipped one
    for f in shipped.rglob("*.nbc"):
        f.write_bytes(b"not a kernel")  # would fail to load if it were read
    again = json.loads(_python(PROBE, {"POLYWORLD_CACHE_DIR": str(user)}, pkg).stdout.strip().splitlines()[-1])
    assert again["hits"] == 1 and again["misses"] == 0 and again["d"] == got["d"]


def test_shipped_folders_follow_the_installed_layout():
    from polyworld.envs import _kernels
    from polyworld.geometry import gjk

    assert _numba._installed_folder(Path(_numba.__file__).resolve()) == "polyworld"
    assert _numba._installed_folder(Path(gjk.__file__).resolve()) == "polyworld/geometry"
    assert _numba._installed_folder(Path(_kernels.__file__).resolve()) == "polyworld/envs"
    with pytest.raises(ValueError):
        _numba._installed_folder(ROOT / "bench" / "ab.py")


def test_the_shipped_levels_this_cpu_runs_end_with_the_baseline():
    levels = _numba._host_levels()
    assert levels and levels[-1] == "generic" and set(levels) <= set(_numba.portable_cpus())
    assert _numba.portable_cpus("x86_64") == ("x86-64-v3", "generic")
    assert _numba.portable_cpus("aarch64") == ("generic",)
    assert all(cpu in _numba._LEVEL_FEATURES for cpu in _numba.portable_cpus("x86_64"))
