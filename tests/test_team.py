"""polyworld._team: one nogil kernel call made by several threads that claim runs of work atomically."""

from __future__ import annotations

import functools
import os
import threading

import numba
import numpy as np
import pytest

from polyworld._numba import _fetch_add
from polyworld._team import Team, _claim_run, default_threads, team


@numba.njit(nogil=True)
def _count_runs(counter, entered, hits, chunk, spin):
    """Claim runs of ``chunk`` of ``hits``' items and add 1 to each item of the runs claimed (after ``spin`` work)."""
    _fetch_add(entered, 0, 1)
    n = hits.shape[0]
    acc = 0.0
    while True:
        lo, hi = _claim_run(counter, n, chunk)
        if lo >= hi:
            return acc
        for i in range(lo, hi):
            for k in range(spin):
                acc += np.sqrt(k + i)
            hits[i] += 1


@numba.njit(nogil=True)
def _add_many(counter, times):
    for _ in range(times):
        _fetch_add(counter, 0, 1)


def _job(n=1000, chunk=7, spin=200):
    counter = np.zeros(1, dtype=np.int64)
    entered = np.zeros(1, dtype=np.int64)
    hits = np.zeros(n, dtype=np.int64)
    return functools.partial(_count_runs, counter, entered, hits, chunk, spin), entered, hits


@pytest.mark.parametrize("threads", [1, 2, 3, 5])
def test_every_run_goes_to_exactly_one_thread(threads):
    """Every item is done once, whatever the number of threads, and every thread made the call."""
    call, entered, hits = _job()
    team().run(call, threads)
    assert entered[0] == threads
    assert np.all(hits == 1)
    assert team().workers >= threads - 1


def test_fetch_add_is_atomic_under_contention():
    """Two threads adding 1 a million times each to one counter: not one increment lost."""
    counter = np.zeros(1, dtype=np.int64)
    t = Team()
    t.run(functools.partial(_add_many, counter, 1_000_000), 2)
    assert counter[0] == 2_000_000
    c = np.array([4], dtype=np.int64)
    assert _claim_run(c, 70, 16) == (64, 70) and c[0] == 5  # run 4 of 16 items, cut at the 70th item
    assert _claim_run(c, 70, 16) == (80, 70) and c[0] == 6  # past the last item: an empty run


def test_a_busy_team_runs_the_call_on_the_caller_alone():
    """While the team runs a call, another call from another thread does not wait: it runs alone, completely."""
    t = Team()
    started = threading.Event()
    release = threading.Event()

    def long_call():
        started.set()
        release.wait(10)

    holder = threading.Thread(target=t.run, args=(long_call, 2))
    holder.start()
    assert started.wait(10)
    call, entered, hits = _job()
    t.run(call, 3)  # the team is busy: this thread alone
    assert entered[0] == 1 and np.all(hits == 1)
    release.set()
    holder.join(10)
    call, entered, hits = _job()
    t.run(call, 3)  # free again: all three
    assert entered[0] == 3 and np.all(hits == 1)


@pytest.mark.parametrize("failing", ["worker", "caller"])
def test_an_exception_is_raised_after_the_other_share_ended_and_the_team_stays_usable(failing):
    """An exception in a worker's share or in the calling thread's is raised by ``run`` only after the other share
    ran to its end (the workers write the caller's arrays); the team then runs calls with all its threads."""
    t = Team()
    main = threading.get_ident()
    finished = []

    def call():
        me = "caller" if threading.get_ident() == main else "worker"
        if me == failing:
            raise ValueError(f"{me} failed")
        if me == "worker":
            threading.Event().wait(0.2)  # a slow worker: the caller's exception must wait for it
        finished.append(me)

    with pytest.raises(ValueError, match=f"{failing} failed"):
        t.run(call, 2)
    assert finished == ["caller" if failing == "worker" else "worker"]
    call, entered, hits = _job()
    t.run(call, 2)
    assert entered[0] == 2 and np.all(hits == 1)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_a_forked_child_gets_a_team_of_its_own():
    team().run(_job()[0], 2)  # the parent's workers exist now
    pid = os.fork()
    if pid == 0:  # the child: the parent's worker threads are gone; a new team starts its own
        try:
            call, entered, hits = _job()
            team().run(call, 2)
            os._exit(0 if entered[0] == 2 and np.all(hits == 1) else 1)
        except BaseException:
            os._exit(2)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0


def test_default_threads_follows_numba_num_threads():
    """``NUMBA_NUM_THREADS`` in the environment sizes the team's default, as it sizes numba's own pool."""
    import subprocess
    import sys

    code = "from polyworld._team import default_threads; print(default_threads())"
    for n in ("1", "3"):
        env = {**os.environ, "NUMBA_NUM_THREADS": n}
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True, timeout=120)
        assert out.stdout.strip() == n
    assert default_threads() == numba.config.NUMBA_NUM_THREADS >= 1
