"""polyworld's own threads for batched kernels: one kernel call run by several Python threads at once.

The vector environments step thousands of independent environments per call.  They
do not use numba's ``prange``: omp's spinning threads stall whenever another process
holds a core, and workqueue's pool wakes its workers while the calling thread sleeps
(``bench/vector.py --threading-layers`` compares them with this team).  Here the
calling thread works too, and the threads share the work out as they go:

* the batched kernel is compiled with ``nogil=True`` (:func:`polyworld._numba.kernel`)
  and takes a *counter*, an int64 array of one element that is zero when the call
  starts; it claims runs of work with :func:`_claim_run` (an atomic fetch-and-add,
  :func:`polyworld._numba._fetch_add`) until none is left, in the one loop every
  batched kernel has::

      while True:
          lo, hi = _claim_run(counter, n, CHUNK)
          if lo >= hi:
              return
          for i in range(lo, hi):
              ...  # item i
* :meth:`Team.run` has ``threads - 1`` workers and the calling thread make the very
  same call at once, and returns when every one of them has returned.

Each run goes to exactly one thread, whichever claims it, and a thread that is slow
(another process holds its core) simply claims fewer: one thread alone does all of
them.  So the results are those of the serial call whenever the runs are independent
(the vector environments' environments are), and the call is correct whatever number
of threads makes it.  That is also what happens when the team is busy, because
another Python thread is running it, or a worker calls it: the caller then runs the
call alone, at once, instead of waiting.

One team serves the process (:func:`team`); its workers are daemon threads, started on
first use.  A forked child starts a team of its own (the parent's workers do not exist
there).
"""

from __future__ import annotations

import functools
import os
import threading

import numba
import numpy as np

from polyworld._numba import _fetch_add, kernel

__all__ = ["Team", "team", "launch", "default_threads"]


@kernel(inline=True, numpy_errors=True, allocates=False)
def _claim_run(counter, n, chunk):
    """The next unclaimed run ``[lo, hi)`` of ``chunk`` of the ``n`` items; empty (``lo >= hi``) once none is left.

    ``counter`` (int64, one element, zero when the batched call starts) counts the runs
    claimed so far by all the threads: each call returns a distinct run, and the runs
    of all the calls cover ``[0, n)`` once.
    """
    lo = _fetch_add(counter, 0, 1) * chunk
    return lo, min(n, lo + chunk)


def default_threads() -> int:
    """Threads a batched call runs on by default: numba's ``NUMBA_NUM_THREADS`` (``$NUMBA_NUM_THREADS``,
    else the number of CPUs), so that the setting that sizes numba's own pool sizes this one too."""
    return int(numba.config.NUMBA_NUM_THREADS)


class Team:
    """Worker threads that run a kernel call together with the calling thread (see the module docstring)."""

    def __init__(self):
        self._lock = threading.Lock()  # held while a call runs on the team
        self._go: list[threading.Semaphore] = []  # one per worker
        self._done = threading.Semaphore(0)
        self._call = None
        self._errors: list[BaseException] = []

    @property
    def workers(self) -> int:
        """Worker threads started so far (the calling thread is not one of them)."""
        return len(self._go)

    def _work(self, go: threading.Semaphore) -> None:
        while True:
            go.acquire()
            try:
                self._call()
            except BaseException as e:  # reported by run(), in the calling thread
                self._errors.append(e)
            finally:
                self._done.release()

    def run(self, call, threads: int) -> None:
        """Run ``call()`` on ``threads`` threads at once, the calling thread among them.

        ``call`` is a call of a ``nogil`` kernel that claims its work through a counter
        (module docstring), with every argument bound (``functools.partial`` or
        :func:`polyworld._numba.bound`).  Returns when every thread has returned; an
        exception raised in a worker is raised here (the first one), after all of them
        have returned.  With ``threads <= 1``, or while the team is running another call,
        ``call()`` runs on the calling thread alone.
        """
        if threads <= 1 or not self._lock.acquire(blocking=False):
            call()
            return
        try:
            while len(self._go) < threads - 1:
                go = threading.Semaphore(0)
                threading.Thread(target=self._work, args=(go,), name=f"polyworld-team-{len(self._go) + 1}", daemon=True).start()
                self._go.append(go)
            self._call = call
            self._errors = []
            for go in self._go[: threads - 1]:
                go.release()
            try:
                call()
            finally:
                self._join(threads - 1)
            if self._errors:
                raise self._errors[0]
        finally:
            self._call = None
            self._lock.release()

    def _join(self, n: int) -> None:
        """Wait for ``n`` workers to finish; an interrupt (Ctrl-C) waits for them too, then is raised.

        They write into the caller's arrays: returning before they end would let the next
        call, or the caller, meet their writes.
        """
        interrupted = None
        while n:
            try:
                self._done.acquire()
                n -= 1
            except KeyboardInterrupt as e:
                interrupted = e
        if interrupted is not None:
            raise interrupted


def launch(kernel, threads: int, *args) -> None:
    """Run the batched ``kernel(counter, *args)`` on ``threads`` threads of the process's team, with a fresh
    counter (zero: no run claimed yet); see :meth:`Team.run`."""
    team().run(functools.partial(kernel, np.zeros(1, dtype=np.int64), *args), threads)


_TEAM: Team | None = None
_TEAM_LOCK = threading.Lock()


def team() -> Team:
    """The process's team (made on first use)."""
    global _TEAM
    if _TEAM is None:
        with _TEAM_LOCK:
            if _TEAM is None:
                _TEAM = Team()
    return _TEAM


def _forget_team() -> None:
    """In a forked child: the parent's workers do not exist here, nor may its locks be free."""
    global _TEAM, _TEAM_LOCK
    _TEAM = None
    _TEAM_LOCK = threading.Lock()


os.register_at_fork(after_in_child=_forget_team)
