"""The wheel's build step beyond pyproject.toml: the numba kernels it ships compiled (``polyworld/_cache``).

After setuptools copies the sources into the build folder, ``python -m polyworld.warmup
--portable`` compiles the everyday kernels there for portable CPU levels (on x86-64,
``x86-64-v3`` and numba's ``generic``), so that a first use of the installed wheel loads
them instead of compiling for a minute (:mod:`polyworld._numba`, "The shipped cache").
The wheel is then specific to the platform and the Python version that compiled them.
Editable installs skip it (a checkout compiles into its ``__pycache__``, or
``python -m polyworld.warmup`` compiles native code); so does a build with
``POLYWORLD_SHIP_KERNELS=0``, which gives a pure wheel without ``_cache``.
The build backend (``build_backend.py``) adds numba, numpy and gymnasium to what a
wheel's build installs, for this step alone.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.dist import Distribution


def _ship_kernels() -> bool:
    return os.environ.get("POLYWORLD_SHIP_KERNELS", "1") != "0"


class BuildWithKernels(build_py):
    def run(self):
        super().run()
        if not _ship_kernels() or getattr(self, "editable_mode", False):
            return
        lib = Path(self.build_lib).resolve()
        cache = lib / "polyworld" / "_cache"
        shutil.rmtree(cache, ignore_errors=True)  # a previous build's kernels, for other sources
        env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "POLYWORLD_"))}
        env["PYTHONPATH"] = str(lib)
        subprocess.run([sys.executable, "-m", "polyworld.warmup", "--portable", str(cache)], env=env, cwd=lib,
                       check=True)  # fmt: skip


class KernelDistribution(Distribution):
    """A platform wheel when it ships compiled kernels (they are machine code for one platform and Python)."""

    def has_ext_modules(self):
        return _ship_kernels()


setup(cmdclass={"build_py": BuildWithKernels}, distclass=KernelDistribution)
