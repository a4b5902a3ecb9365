"""Bad input of agents/rllib_train.py: one clear line naming the value and the fix, exit status 2.

These run without ray too (the main ``.venv``): the environment ID and the address are
checked before ray is imported, and a missing ray is simulated by a ``ray`` package
that fails to import, placed first on the subprocess's path.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "agents" / "rllib_train.py"


def run(*args, env=None, timeout=60):
    e = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    e.update(env or {})
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, env=e, timeout=timeout,
                          cwd=REPO)  # fmt: skip


def one_line(r) -> str:
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    return lines[0]


def test_unknown_env_id_names_it_and_lists_the_valid_ones():
    line = one_line(run("--env-id", "polyworld:polyworld/Nope-v0"))
    assert "'polyworld:polyworld/Nope-v0'" in line
    assert "polyworld:polyworld/Navigate-v0" in line and "polyworld:polyworld/NavigateGoal-v0" in line


def test_unknown_module_prefix():
    line = one_line(run("--env-id", "nosuchmodule:polyworld/Navigate-v0"))
    assert "'nosuchmodule'" in line and "polyworld:polyworld/Navigate-v0" in line


def test_unreachable_address_names_it_and_the_fix():
    line = one_line(run("--address", "127.0.0.1:1"))
    assert "'127.0.0.1:1'" in line and "ray start --head" in line


def test_unreachable_ray_address_variable():
    line = one_line(run(env={"RAY_ADDRESS": "127.0.0.1:1"}))
    assert "'127.0.0.1:1'" in line


def test_bad_address_form():
    line = one_line(run("--address", "localhost"))
    assert "'localhost'" in line and "HOST:PORT" in line


def test_missing_ray_gives_the_pip_command(tmp_path):
    fake = tmp_path / "ray"
    fake.mkdir()
    (fake / "__init__.py").write_text('raise ImportError("No module named \'ray\'")\n')
    path = os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])
    line = one_line(run("--iterations", "1", env={"PYTHONPATH": path}))
    assert 'pip install -c constraints-rllib.txt -e ".[rllib]"' in line and "No module named 'ray'" in line


def test_bad_counts():
    line = one_line(run("--num-envs-per-env-runner", "0"))
    assert "num_envs_per_env_runner (current value: 0)" in line


def test_numba_cache_dir_reaches_the_workers_only_when_asked_for(tmp_path):
    sys.path.insert(0, str(REPO / "agents"))
    import rllib_train

    assert rllib_train.numba_cache_dir(None) is None
    assert rllib_train.worker_env_vars(None, 2) == {"NUMBA_NUM_THREADS": "2"}  # polyworld's own cache
    d = rllib_train.numba_cache_dir(str(tmp_path / "x" / ".." / "cache"))
    assert d == str((tmp_path / "cache").resolve())
    assert rllib_train.worker_env_vars(d, 1) == {"NUMBA_NUM_THREADS": "1", "NUMBA_CACHE_DIR": d, "POLYWORLD_CACHE_DIR": d}
