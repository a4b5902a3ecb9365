"""setuptools' build backend, with what the wheel's kernels need to compile (see setup.py).

A wheel's build runs ``python -m polyworld.warmup --portable`` on the built package, which
imports numba, numpy and gymnasium: they are added to the wheel's build requirements
only (an editable install, ``pip install -e .``, compiles nothing at build time and
installs no more than setuptools' own).
"""

from __future__ import annotations

from setuptools import build_meta as _meta
from setuptools.build_meta import *  # noqa: F403  (the whole PEP 517 interface)

#: the runtime bounds of pyproject.toml's dependencies: the shipped kernels are read only by the
#: numba version that compiled them, so a build installs one the package admits
KERNEL_BUILD_REQUIRES = ["numba>=0.68,<0.69", "numpy>=1.24,<2.6", "gymnasium>=1.0"]


def get_requires_for_build_wheel(config_settings=None):
    return _meta.get_requires_for_build_wheel(config_settings) + KERNEL_BUILD_REQUIRES
