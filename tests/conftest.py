"""Shared test configuration: headless pygame, deterministic hypothesis."""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
sys.path.insert(0, str(Path(__file__).resolve().parent))  # `import naive`

from hypothesis import HealthCheck, settings  # noqa: E402

try:  # torch on one thread, as agents/train.py runs it (--torch-threads 1)
    import torch
except ImportError:  # the package's own tests need no torch
    pass
else:
    # make test runs two xdist workers on the two cores: torch's default of a thread per
    # core in both oversubscribes them, and its small ops then wait for each other's
    # threads (a PPO test of 1536 steps: 7-11 s on two threads beside a busy process,
    # 0.7 s on one; tests/envs/test_image.py's SB3 training took 74 s in a CI run)
    torch.set_num_threads(1)

# numba compiles on first call: no per-example deadline; derandomized for CI.
settings.register_profile(
    "polyworld", deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow], max_examples=200
)
settings.load_profile("polyworld")
