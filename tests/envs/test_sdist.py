"""The sdist and the wheel carry the package only: no trained model, statistics, run log or cached kernel.

The trained models live in the git checkout (``docs/benchmark/runs/``); both distributions
are built here from a copy of every tracked file, models included, through setuptools'
PEP 517 hooks (what ``python -m build`` calls), with cached kernels planted beside the
sources as a checkout that ran has them.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: Suffixes of files that must stay out of both distributions.
HEAVY = (".zip", ".pkl", ".pth", ".npz", ".nbi", ".nbc")
#: Largest distribution, in bytes (the package's sources and README: about 0.3 MB each today).
MAX_BYTES = 2_000_000

BUILD = r"""
import sys
from setuptools import build_meta
out = sys.argv[1]
print(build_meta.build_sdist(out))
print(build_meta.build_wheel(out))
"""


@pytest.mark.slow
def test_sdist_and_wheel_carry_no_models(tmp_path):
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs a git checkout (the tracked files)")
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout.decode().split("\0")
    src = tmp_path / "src"
    for name in filter(None, files):
        if (ROOT / name).is_file():
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(ROOT / name, src / name)
    models = list((src / "docs").rglob("model.zip"))
    assert models, "the checkout has trained models under docs/ (the case this test is about)"
    (src / "polyworld" / "__pycache__").mkdir(exist_ok=True)
    (src / "polyworld" / "__pycache__" / "gjk._gjk2d-1.py311.nbi").write_bytes(b"planted")
    out = tmp_path / "dist"
    out.mkdir()
    # a pure wheel (POLYWORLD_SHIP_KERNELS=0, setup.py): the kernels a release ships are compiled on purpose,
    # and what this test looks for is the checkout's own cache files leaking into a distribution
    env = dict(os.environ, POLYWORLD_SHIP_KERNELS="0")
    r = subprocess.run([sys.executable, "-c", BUILD, str(out)], cwd=src, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    (sdist,) = out.glob("*.tar.gz")
    (wheel,) = out.glob("*.whl")
    in_sdist = tarfile.open(sdist).getnames()
    in_wheel = zipfile.ZipFile(wheel).namelist()
    for names in (in_sdist, in_wheel):
        assert not [n for n in names if n.endswith(HEAVY)]
        assert not [n for n in names if "/docs/" in n or n.startswith("docs/") or "/runs/" in n]
    assert any(n.endswith("/polyworld/__init__.py") for n in in_sdist) and "polyworld/envs/navigate.py" in in_wheel
    assert sdist.stat().st_size < MAX_BYTES and wheel.stat().st_size < MAX_BYTES
