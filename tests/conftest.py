"""Shared test configuration: headless pygame, deterministic hypothesis."""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
sys.path.insert(0, str(Path(__file__).resolve().parent))  # `import naive`

from hypothesis import HealthCheck, settings  # noqa: E402

# numba compiles on first call: no per-example deadline; derandomized for CI.
settings.register_profile(
    "polyworld", deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow], max_examples=200
)
settings.load_profile("polyworld")
