"""Compile polyworld's numba kernels into the on-disk cache ahead of use: ``python -m polyworld.warmup``.

polyworld's hot paths are numba kernels, compiled on first use and cached on disk
(:mod:`polyworld._numba` says where, and why an edit to any source file compiles them
again).  A first use on an empty cache compiles for about a minute of CPU before an
environment's first step; this command pays that ahead of time, for everything, with a
progress bar on stderr::

    python -m polyworld.warmup              # every group below, native code for this CPU
    python -m polyworld.warmup --list       # the groups
    python -m polyworld.warmup --only navigate navigate-vector planner
    python -m polyworld.warmup --jobs 2     # groups in 2 processes at once (see below)

The groups: each registered environment ID made with ``gym.make`` and with
``gym.make_vec``, reset and stepped (float32 actions, as ``action_space.sample()`` and
stable-baselines3 give them); the planner behind ``expert_action``,
``shortest_path_length`` and resets on a task of the caller's; the image observation;
the multi-robot environments; and the geometry functions of the public API, in 2D and
3D.

Groups share kernels (the task tables, the pair distances), and processes do not share
what they compile, so ``--jobs`` pays for the shared ones once per process: on the 2
shared cores of the project's machine, ``--only navigate navigate-vector planner`` took
110 s of CPU and 389 s with ``--jobs 2`` against 79 s of CPU and 281 s with one job (load
5-11).  It shortens the wait only on idle cores.

Kernels compiled here are native code for this machine's CPU.  A wheel also ships the
everyday groups compiled for any CPU of its platform (``--portable DIR`` writes them for
CPU levels, ``x86-64-v3`` and ``generic`` on x86-64; the wheel's build runs it): those
serve a first use that finds nothing here, and this command replaces them with native
code.

Returns (as a process) 0 when every group compiled, 1 otherwise.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time

#: the groups a wheel ships compiled for any CPU (``--portable``): what the README's first lines
#: (the geometry calls and Navigate-v0), ``gym.make_vec`` and the demo's evaluation use
EVERYDAY = ("geometry", "navigate", "navigate-vector", "planner")


def _env_ids() -> list[str]:
    import gymnasium as gym

    import polyworld  # noqa: F401  (registers the IDs)

    return sorted(k for k in gym.registry if k.startswith("polyworld/"))


def _single(env_id: str, **kwargs) -> None:
    import gymnasium as gym

    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()


def _vector(env_id: str, **kwargs) -> None:
    import gymnasium as gym

    envs = gym.make_vec(env_id, num_envs=2, **kwargs)
    envs.reset(seed=0)
    envs.step(envs.action_space.sample())
    envs.close()


def _planner() -> None:
    import gymnasium as gym
    import numpy as np

    env = gym.make("polyworld/Navigate-v0")
    env.reset(seed=0)
    base = env.unwrapped
    base.expert_action()
    base.shortest_path_length()
    # a task of the caller's, as agents/evaluate.py passes its held-out tasks (reset options)
    start, goal, _ = base.planner.sample_task(np.random.default_rng(0), min_distance=base.min_goal_distance)
    env.reset(seed=1, options={"start": start, "goal": goal})
    env.step(env.action_space.sample())


def _images() -> None:
    _single("polyworld/Navigate-v0", observation_mode="image")
    _vector("polyworld/Navigate-v0", observation_mode="image")


def _multi() -> None:
    import numpy as np

    import polyworld.multi

    venv = polyworld.multi.vector_env(num_envs=2, num_robots=2)
    venv.reset(seed=0)
    venv.step(venv.action_space.sample())
    try:
        penv = polyworld.multi.parallel_env(num_robots=2)
    except ImportError:  # pettingzoo is optional (the multi extra): the vector env runs the same kernels
        return
    penv.reset(seed=0)
    penv.step({a: np.asarray(penv.action_space(a).sample()) for a in penv.agents})


def _geometry2d() -> None:
    import numpy as np

    import polyworld as pw

    t = np.linspace(0, 2 * np.pi, 9)[:-1]
    A = pw.Polygon(np.c_[np.cos(t), np.sin(t)])
    B = pw.Polygon(np.c_[np.cos(t) + 3.0, np.sin(t) + 0.5])
    L = pw.Polygon([(0, 0), (3, 0), (3, 1), (1, 1), (1, 3), (0, 3)])  # non-convex: its convex parts
    for P, Q in ((A, B), (A, L), (L, B)):
        pw.intersects(P, Q)
        pw.intersects(P, Q, pose=(0.5, 0.5, 0.3))
        pw.distance(P, Q)
        pw.distance(P, Q, pose=(0.5, 0.5, 0.3))
        pw.closest_points(P, Q)
        pw.signed_distance(P, Q)
        pw.signed_distance(P, Q, pose=(2.5, 0.5, 0.3))
    pw.contacts(A, B, 0.3)
    pw.cobstacle(A, B, 0.3)
    pw.cobstacle_slices(A, B, np.linspace(0, np.pi, 4))
    S, T = pw.PolygonSet([A, L]), pw.PolygonSet([B, B])
    pw.batch_distance(S, T)
    pw.batch_intersects(S, T)


def _geometry3d() -> None:
    import numpy as np

    import polyworld as pw

    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    A, B = pw.Polyhedron(cube), pw.Polyhedron(cube + (2.0, 0.5, 0.25))
    pw.distance(A, B)
    pw.closest_points(A, B)
    pw.signed_distance(A, pw.Polyhedron(cube + 0.5))
    S, T = pw.PolyhedronSet([A, B]), pw.PolyhedronSet([B, A])
    pw.batch_distance(S, T)
    pw.batch_intersects(S, T)


def groups() -> dict:
    """``{name: (what it compiles, function)}`` in the order the warm-up runs them."""
    out = {
        "navigate": ("polyworld/Navigate-v0: gym.make, reset, step", lambda: _single("polyworld/Navigate-v0")),
        "navigate-vector": ("polyworld/Navigate-v0: gym.make_vec, reset, step",
                            lambda: _vector("polyworld/Navigate-v0")),  # fmt: skip
        "planner": ("the planner: expert_action, shortest_path_length, reset on a caller's task", _planner),
    }
    for env_id in _env_ids():
        if env_id == "polyworld/Navigate-v0":
            continue
        name, version = env_id.split("/")[1].rsplit("-", 1)
        short = name.removeprefix("Navigate").lower() + ("" if version == "v0" else f"-{version}")  # "corridor-v1"
        out[short] = (f"{env_id}: gym.make and gym.make_vec, reset, step",
                      lambda i=env_id: (_single(i), _vector(i)))  # fmt: skip
    out["images"] = ('observation_mode="image": single and vector', _images)
    out["multi"] = ("polyworld.multi: vector_env and parallel_env", _multi)
    out["geometry"] = ("the 2D geometry API: intersects, distance, cobstacle, batches", _geometry2d)
    out["geometry3d"] = ("the 3D geometry API: Polyhedron, distance, batches", _geometry3d)
    return out


def _cpu() -> float:
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


class _Bar:
    """A progress bar on stderr: redrawn in place on a terminal, one line per group elsewhere."""

    def __init__(self, total: int, width: int = 24):
        self.total, self.width, self.done = total, width, 0
        self.tty = sys.stderr.isatty()
        self.t0, self.cpu0 = time.perf_counter(), _cpu()
        self.last = None

    def show(self, label: str, finished: bool = False) -> None:
        filled = round(self.width * self.done / self.total) if self.total else self.width
        bar = "#" * filled + "." * (self.width - filled)
        elapsed = f"{time.perf_counter() - self.t0:5.0f} s, {_cpu() - self.cpu0:4.0f} s CPU"
        line = f"[{bar}] {self.done}/{self.total} {elapsed}  {label}"
        if self.tty:
            sys.stderr.write("\r\033[K" + line + ("\n" if finished else ""))
        elif label != self.last:  # a log, not a terminal: a line when something new starts or ends
            sys.stderr.write(line + "\n")
        self.last = label
        sys.stderr.flush()

    def step(self, label: str) -> None:
        self.done += 1
        self.show(label, finished=self.done == self.total)


def _run_here(names: list[str], bar: _Bar | None) -> list[str]:
    """Run the groups in this process; returns those that failed."""
    from polyworld import _numba

    _numba.quiet_compiles()
    _numba.ignore_shipped()  # native code: what the shipped cache holds is compiled here too
    table, failed = groups(), []
    for name in names:
        what, fn = table[name]
        if bar is not None:
            bar.show(f"compiling {name}: {what}")
        try:
            fn()
        except Exception as exc:  # report it, and go on with the other groups
            failed.append(name)
            print(f"\npolyworld.warmup: {name} failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        if bar is not None:
            bar.step(f"{name} done")
    return failed


def _run_jobs(names: list[str], jobs: int, bar: _Bar | None, env: dict | None = None) -> list[str]:
    """Run each group in a process of its own, ``jobs`` at a time; returns those that failed."""
    pending, running, failed = list(names), {}, []
    cmd = [sys.executable, "-m", "polyworld.warmup", "--quiet", "--only"]
    while pending or running:
        while pending and len(running) < jobs:
            name = pending.pop(0)
            running[name] = subprocess.Popen([*cmd, name], env=env)
        if bar is not None:
            bar.show("compiling " + ", ".join(running))
        time.sleep(0.2)
        for name, p in list(running.items()):
            if p.poll() is not None:
                del running[name]
                if p.returncode != 0:
                    failed.append(name)
                if bar is not None:
                    bar.step(f"{name} done")
    return failed


def _run_levels(names: list[str], out: str, bar: _Bar | None) -> list[str]:
    """Compile the groups for every portable CPU level into ``out``: one process per level, all at once
    (they share no work); returns the levels that failed."""
    from polyworld import _numba

    cmd = [sys.executable, "-m", "polyworld.warmup", "--quiet", "--only", *names]
    running = {}
    for cpu in _numba.portable_cpus():
        env = dict(os.environ, NUMBA_CPU_NAME=cpu, NUMBA_CPU_FEATURES="", **{_numba._PORTABLE_OUT: out})
        running[cpu] = subprocess.Popen(cmd, env=env)
    if bar is not None:
        bar.show(f"compiling {', '.join(names)} for CPU levels {', '.join(running)}")
    failed = []
    for cpu, p in running.items():
        if p.wait() != 0:
            failed.append(cpu)
        if bar is not None:
            bar.step(f"CPU level {cpu} done")
    return failed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m polyworld.warmup", description=__doc__.split("\n")[0])
    ap.add_argument("--only", nargs="+", metavar="GROUP", help="these groups only (see --list)")
    ap.add_argument("--list", action="store_true", help="list the groups and exit")
    ap.add_argument("--jobs", type=int, default=1, help="groups compiled in this many processes at once (default 1)")
    ap.add_argument("--portable", metavar="DIR",
                    help="compile the everyday groups (or --only's) for each portable CPU level into DIR, in the "
                         "layout of a wheel's polyworld/_cache, one process per level (the wheel's build uses it)")  # fmt: skip
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    table = groups()
    if a.list:
        for name, (what, _) in table.items():
            print(f"{name:16s} {what}")
        return 0
    names = a.only or (list(EVERYDAY) if a.portable else list(table))
    unknown = sorted(set(names) - set(table))
    if unknown:
        ap.error(f"unknown groups {unknown}: the choices are {list(table)}")
    if a.jobs < 1:
        ap.error(f"--jobs (current value: {a.jobs}) must be at least 1")

    from polyworld import _numba

    if a.portable:
        failed = _run_levels(names, os.path.abspath(a.portable), None if a.quiet else _Bar(len(_numba.portable_cpus())))
        where = os.path.abspath(a.portable)
    else:
        bar = None if a.quiet else _Bar(len(names))
        failed = _run_jobs(names, a.jobs, bar) if a.jobs > 1 else _run_here(names, bar)
        where = _numba.cache_location()
    if not a.quiet:
        status = f"failed: {', '.join(failed)}" if failed else "all compiled"
        print(f"polyworld.warmup: {len(names)} groups, {status}; kernels cached in {where}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
