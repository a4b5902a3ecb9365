"""polyworld._io: a write that fails or is killed halfway leaves the previous file whole."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import polyworld as pw
from polyworld import _io


def _names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_whole_writes_replace_the_file(tmp_path):
    f = tmp_path / "a.json"
    assert _io.atomic_write_text(f, "one\n") == f
    _io.atomic_write_text(f, "two\n")
    assert f.read_text() == "two\n"
    _io.atomic_write_bytes(tmp_path / "b.bin", b"\x00\x01")
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    assert _names(tmp_path) == ["a.json", "b.bin"]  # no temporary file is left


@pytest.mark.parametrize("mode", ["w", "wb"])
def test_a_write_that_fails_halfway_leaves_the_previous_file_whole(tmp_path, mode):
    f = tmp_path / "result.json"
    old = json.dumps({"success_rate": 0.98, "rows": list(range(1000))})
    f.write_text(old)
    new = json.dumps({"success_rate": 0.12, "rows": list(range(2000))})
    data = new if mode == "w" else new.encode()
    with pytest.raises(RuntimeError, match="halfway"):
        with _io.atomic_open(f, mode) as fh:
            fh.write(data[: len(data) // 2])
            fh.flush()
            raise RuntimeError("failed halfway on purpose")
    assert f.read_text() == old
    assert _names(tmp_path) == ["result.json"]


def test_a_path_writer_that_fails_halfway_leaves_the_previous_file_whole(tmp_path):
    """atomic_path: for writers that open the file themselves (numpy.savez, savefig, model.save)."""
    f = tmp_path / "arrays.npz"
    np.savez(f, x=np.arange(3))
    before = f.read_bytes()
    with pytest.raises(OSError):
        with _io.atomic_path(f) as tmp:
            assert tmp.parent == tmp_path and tmp.suffix == ".npz" and not tmp.exists()
            np.savez(tmp, x=np.arange(10_000))
            with open(tmp, "r+b") as fh:  # the writer dies with half its file on disk
                fh.truncate(tmp.stat().st_size // 2)
            raise OSError("disk full, on purpose")
    assert f.read_bytes() == before
    assert _names(tmp_path) == ["arrays.npz"]
    with _io.atomic_path(f) as tmp:
        np.savez(tmp, x=np.arange(5))
    assert list(np.load(f)["x"]) == [0, 1, 2, 3, 4]


def test_a_writer_that_makes_no_file_is_an_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="made no file"):
        with _io.atomic_path(tmp_path / "x.txt"):
            pass
    assert not (tmp_path / "x.txt").exists()


def test_permissions_of_a_replaced_file_are_kept(tmp_path):
    f = tmp_path / "table.md"
    f.write_text("old")
    os.chmod(f, 0o640)
    _io.atomic_write_text(f, "new")
    assert stat.S_IMODE(f.stat().st_mode) == 0o640 and f.read_text() == "new"


def test_bad_mode_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"mode \(current value: 'a'\) must be 'w' or 'wb'"):
        with _io.atomic_open(tmp_path / "x", "a"):
            pass


_KILLED_WRITER = """
import sys, time
from polyworld import _io
with _io.atomic_open(sys.argv[1]) as fh:
    fh.write("x" * 50_000)
    fh.flush()
    print("halfway", flush=True)
    time.sleep(60)
    fh.write("y" * 50_000)
"""


def test_a_writer_killed_halfway_leaves_the_previous_file_whole(tmp_path):
    """SIGKILL in the middle of a write: the destination is still the old file; the temporary is
    recognizable and remove_stale_temporaries clears it."""
    f = tmp_path / "result.json"
    f.write_text('{"finished": true}\n')
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_WRITER, str(f)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "halfway"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert f.read_text() == '{"finished": true}\n'
    (left,) = [p for p in tmp_path.iterdir() if p != f]
    assert left.name.startswith(".result.") and left.name.endswith(".tmp.json") and left.stat().st_size == 50_000
    (tmp_path / "notes.tmp.json").write_text("not ours")  # a user's file of a similar name stays
    assert _io.remove_stale_temporaries(tmp_path) == [left]
    assert _names(tmp_path) == ["notes.tmp.json", "result.json"]


def test_world_save_is_atomic(tmp_path, monkeypatch):
    """World.save writes a temporary file and renames it: a failure before the rename leaves the old world."""
    w = pw.World.layout("corridor")
    f = tmp_path / "world.json"
    w.save(f)
    before = f.read_text()
    assert pw.World.load(f) == w

    def fail(*a, **k):
        raise OSError("killed before the rename, on purpose")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="on purpose"):
        w.save(f)
    assert f.read_text() == before
    assert _names(tmp_path) == ["world.json"]
    monkeypatch.undo()
    pw.World.layout("maze", seed=1).save(tmp_path / "world.toml")
    assert pw.World.load(tmp_path / "world.toml") == pw.World.layout("maze", seed=1)
