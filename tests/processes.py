"""Subprocess helpers of the tests that kill a training on purpose (fault injection)."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def kill_after_checkpoints(cmd: list[str], env: dict, n: int = 2, timeout: float = 240) -> subprocess.CompletedProcess:
    """Run ``cmd`` (in the checkout, with ``env``), SIGKILL it as soon as it has printed ``n`` checkpoint lines;
    return it (killed)."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, cwd=ROOT)
    out, seen, t0 = [], 0, time.monotonic()
    try:
        for line in proc.stdout:
            out.append(line)
            if line.startswith("checkpoint: "):
                seen += 1
                if seen == n:
                    proc.send_signal(signal.SIGKILL)
                    break
            assert time.monotonic() - t0 < timeout, "".join(out)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, f"not killed ({proc.returncode}):\n" + "".join(out)
    return subprocess.CompletedProcess(cmd, proc.returncode, "".join(out))
