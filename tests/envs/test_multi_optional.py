"""Without pettingzoo (the optional "multi" extra), polyworld.envs.multi still imports and making the env says what to install."""

from __future__ import annotations

import subprocess
import sys


def test_missing_pettingzoo_raises_dependency_not_installed():
    code = (
        "import sys\n"
        "sys.modules['pettingzoo'] = None\n"  # import pettingzoo now raises ModuleNotFoundError
        "import polyworld.envs.multi, polyworld.multi\n"
        "from gymnasium.error import DependencyNotInstalled\n"
        "try:\n"
        "    polyworld.multi.parallel_env(num_robots=2)\n"
        "except DependencyNotInstalled as e:\n"
        "    print('raised:', e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True)
    assert 'raised: pettingzoo is not installed: pip install "polyworld[multi]"' in out.stdout
