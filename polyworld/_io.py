"""Atomic file writes: a file is either its previous content or its new content, never half of one.

Every writer here writes to a temporary file in the destination's own folder (so that the
rename never crosses a file system), flushes it to disk, and then puts it in place with
:func:`os.replace`, which POSIX and Windows perform atomically.  A process killed at any
moment (SIGKILL, a power cut after the flush) leaves the destination whole: the old file
until the rename, the new one after it.  What a kill can leave behind is a temporary file,
named ``.<stem>.<random>.tmp<suffix>`` beside the destination (hidden, and ending in the
destination's suffix, since some writers choose the format by it: matplotlib's
``savefig``, SB3's ``model.save`` and ``numpy.savez`` append ``.zip`` / ``.npz`` to a
name without it); :func:`remove_stale_temporaries` clears those of a folder.

* :func:`atomic_write_text`, :func:`atomic_write_bytes`: a whole content at once;
* :func:`atomic_open`: a context manager yielding an open file to write into;
* :func:`atomic_path`: a context manager yielding a temporary *path*, for writers that take a
  path and open it themselves (``fig.savefig(tmp)``, ``model.save(tmp)``, ``imageio.imwrite(tmp, ...)``).

If the body of a context manager raises, the temporary file is removed and the destination is
left as it was; the exception propagates.

Examples
--------
>>> import pathlib, tempfile
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> atomic_write_text(d / "a.txt", "old\\n").read_text()
'old\\n'
>>> try:
...     with atomic_open(d / "a.txt") as fh:
...         _ = fh.write("new, but")
...         raise RuntimeError("killed halfway")
... except RuntimeError:
...     pass
>>> (d / "a.txt").read_text(), sorted(p.name for p in d.iterdir())
('old\\n', ['a.txt'])
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path
from typing import IO

__all__ = ["atomic_write_text", "atomic_write_bytes", "atomic_open", "atomic_path", "remove_stale_temporaries",
           "temporary_name"]

#: The infix of the temporary files' names (``.<stem>.<random>.tmp<suffix>``).
TMP_MARK = ".tmp"


def temporary_name(path: str | os.PathLike) -> Path:
    """A fresh temporary path beside ``path``: ``.<stem>.<8 hex digits>.tmp<suffix>`` in the same folder."""
    p = Path(path)
    return p.with_name(f".{p.stem}.{secrets.token_hex(4)}{TMP_MARK}{p.suffix}")


def _fsync_dir(folder: Path) -> None:
    """Make a rename in ``folder`` durable (POSIX; Windows has no directory handles to flush)."""
    if os.name != "posix":
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _commit(tmp: Path, dest: Path, durable: bool) -> None:
    """Flush ``tmp`` to disk (if ``durable``), give it ``dest``'s permissions or the umask's, and rename it over ``dest``."""
    if not tmp.exists():
        raise FileNotFoundError(f"the writer made no file at the temporary path {str(tmp)!r} (meant for {str(dest)!r})")
    if durable and tmp.is_file():
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
    if dest.exists():
        os.chmod(tmp, dest.stat().st_mode & 0o7777)
    os.replace(tmp, dest)
    if durable:
        _fsync_dir(dest.parent)


def _discard(tmp: Path) -> None:
    with contextlib.suppress(FileNotFoundError):
        tmp.unlink()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, durable: bool = True) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` to write a file at; on success, rename it over ``path``.

    For writers that open the file themselves.  The temporary name keeps ``path``'s suffix
    (see the module docstring), and does not exist yet: the writer creates it, with the
    permissions its own ``open`` gives.  ``durable`` flushes the file and the folder to disk
    before and after the rename (what a power cut needs; a killed process needs only the rename).

    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(d / "x.bin") as tmp:
    ...     _ = tmp.write_bytes(b"abc")
    >>> (d / "x.bin").read_bytes()
    b'abc'
    """
    dest = Path(path)
    tmp = temporary_name(dest)
    try:
        yield tmp
        _commit(tmp, dest, durable)
    except BaseException:
        _discard(tmp)
        raise


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w", durable: bool = True, **kwargs) -> Iterator[IO]:
    """Open a temporary file beside ``path`` for writing; on success, rename it over ``path``.

    ``mode`` is ``"w"`` (text, UTF-8 unless ``encoding`` is given) or ``"wb"``; ``kwargs`` go to
    :func:`open` (``encoding``, ``newline``).  A new file gets the permissions of the umask,
    as ``open`` gives; a replaced file keeps its own.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode (current value: {mode!r}) must be 'w' or 'wb'")
    if mode == "w":
        kwargs.setdefault("encoding", "utf-8")
    with atomic_path(path, durable=durable) as tmp:
        with open(tmp, mode.replace("w", "x"), **kwargs) as fh:  # "x": a name no one else writes
            yield fh
            fh.flush()


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8", durable: bool = True) -> Path:
    """Write ``text`` to ``path`` atomically (see the module docstring); return the path."""
    with atomic_open(path, "w", durable=durable, encoding=encoding) as fh:
        fh.write(text)
    return Path(path)


def atomic_write_bytes(path: str | os.PathLike, data: bytes, durable: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically (see the module docstring); return the path."""
    with atomic_open(path, "wb", durable=durable) as fh:
        fh.write(data)
    return Path(path)


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Remove the temporary files that killed writers left in ``folder`` (not its sub-folders); return them.

    Only names of the form ``.<stem>.<8 hex digits>.tmp<suffix>`` are touched.  Call it when no
    other process writes into the folder (a resumed run does, before it starts writing).
    """
    import re

    pattern = re.compile(r"^\..*\.[0-9a-f]{8}" + re.escape(TMP_MARK) + r"(\.[^.]*)?$")
    removed = []
    folder = Path(folder)
    if not folder.is_dir():
        return removed
    for p in folder.iterdir():
        if pattern.match(p.name) and p.is_file():
            _discard(p)
            removed.append(p)
    return removed
