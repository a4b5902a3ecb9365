"""Fixtures of the Ray RLlib tests: a two-node Ray cluster on 127.0.0.1, torn down afterwards.

Nothing here imports ray: the test modules that need it skip themselves
(``pytest.importorskip("ray")``) in an environment without it (the main ``.venv``;
``make test-rllib`` makes ``.venv-rllib``).

The cluster is two ``ray start --block`` processes, a head and a worker node, each with
its own temporary directory, its own ports (free ones, picked here, so that it meets no
other Ray instance of the machine) and one CPU, both listening on 127.0.0.1 only. Each
is started in a session of its own; teardown signals exactly the processes of those two
sessions (found by their session id in ``/proc``: the raylets, GCS, workers ...), never
by name, SIGTERM then SIGKILL, and removes the temporary directories, whatever the test
did.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
#: Seconds for a node to come up (GCS listening, both raylets registered).
START_TIMEOUT_S = 90.0
#: Seconds between SIGTERM and SIGKILL at teardown.
GRACE_S = 10.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _session_pids(sid: int) -> list[int]:
    """Every live process whose session id is ``sid`` (a node started with ``start_new_session``)."""
    pids = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                if os.getsid(int(d)) == sid:
                    pids.append(int(d))
            except (ProcessLookupError, PermissionError):
                pass
    return pids


def stop_session(proc: subprocess.Popen) -> None:
    """SIGTERM then SIGKILL every process of ``proc``'s session (``proc`` leads it)."""
    sid = proc.pid
    for sig, wait in ((signal.SIGTERM, GRACE_S), (signal.SIGKILL, 5.0)):
        pids = _session_pids(sid)
        if not pids:
            break
        for pid in pids:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        t = time.monotonic()
        while time.monotonic() - t < wait and _session_pids(sid):
            try:
                proc.wait(timeout=0.2)
            except subprocess.TimeoutExpired:
                pass
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:  # pragma: no cover - SIGKILL went out
        pass


def _node_args(temp_dir: str) -> list[str]:
    return [
        "--block", "--node-ip-address=127.0.0.1", "--num-cpus=1", "--num-gpus=0", f"--temp-dir={temp_dir}",
        f"--dashboard-agent-listen-port={free_port()}", f"--dashboard-agent-grpc-port={free_port()}",
        f"--runtime-env-agent-port={free_port()}", f"--metrics-export-port={free_port()}",
        f"--node-manager-port={free_port()}", f"--object-manager-port={free_port()}",
        "--disable-usage-stats",
    ]  # fmt: skip


def _log_tail(path: str, n: int = 15) -> str:
    try:
        return "\n".join(Path(path).read_text(errors="replace").splitlines()[-n:])
    except OSError:
        return ""


def _check_alive(procs, logs) -> None:
    for p, log in zip(procs, logs):
        if p.poll() is not None:
            raise RuntimeError(f"a ray node exited while starting (status {p.returncode}); its log ends:\n{_log_tail(log)}")


def _wait_port(port: int, procs, logs, deadline: float) -> None:
    while time.monotonic() < deadline:
        _check_alive(procs, logs)
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return
        except OSError:
            time.sleep(0.5)
    raise RuntimeError(f"the head's GCS did not listen on 127.0.0.1:{port} within {START_TIMEOUT_S} s")


def _alive_nodes(address: str, env: dict) -> int:
    code = f"import ray; ray.init(address={address!r}, log_to_driver=False); print(sum(n['Alive'] for n in ray.nodes()))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60)
    try:
        return int(r.stdout.strip().splitlines()[-1])
    except (IndexError, ValueError):
        return 0


@pytest.fixture(scope="module")
def ray_cluster():
    """A two-node Ray cluster on 127.0.0.1: yields ``{"address", "env", "logs"}``."""
    ray_bin = Path(sys.executable).with_name("ray")
    if not ray_bin.exists():
        pytest.skip(f"no ray command beside {sys.executable}")
    # short paths: Ray's unix sockets live under the temp dir (108-byte limit)
    base = tempfile.mkdtemp(prefix="pwray-", dir="/tmp")
    head_dir, worker_dir = os.path.join(base, "h"), os.path.join(base, "w")
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
    env["RAY_USAGE_STATS_ENABLED"] = "0"
    port = free_port()
    address = f"127.0.0.1:{port}"
    procs: list[subprocess.Popen] = []
    logs = {"head": os.path.join(base, "head.log"), "worker": os.path.join(base, "worker.log")}
    try:
        with open(logs["head"], "w") as log:
            procs.append(subprocess.Popen(
                [str(ray_bin), "start", "--head", f"--port={port}",
                 "--include-dashboard=false", *_node_args(head_dir)],
                stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True, cwd=base,
            ))  # fmt: skip
        deadline = time.monotonic() + START_TIMEOUT_S
        _wait_port(port, procs, [logs["head"]], deadline)
        with open(logs["worker"], "w") as log:
            procs.append(subprocess.Popen(
                [str(ray_bin), "start", f"--address={address}", *_node_args(worker_dir)],
                stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True, cwd=base,
            ))  # fmt: skip
        while _alive_nodes(address, env) < 2:
            if time.monotonic() > deadline:
                raise RuntimeError(f"the worker node did not join {address} within {START_TIMEOUT_S} s")
            _check_alive(procs, [logs["head"], logs["worker"]])
            time.sleep(1.0)
        yield {"address": address, "env": env, "logs": logs, "temp_dirs": [head_dir, worker_dir]}
    finally:
        for p in reversed(procs):  # the worker node first, then the head
            stop_session(p)
        shutil.rmtree(base, ignore_errors=True)
